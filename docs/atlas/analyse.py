"""Tables and figure of docs/atlas.md from a sweep's results.csv (run from the repository root).

``python docs/atlas/analyse.py DIR`` reads ``DIR/results.csv`` of::

    whipple sweep --random 200 --seed 0 --speeds 2,3.5,5,6.5,8 \\
        --tasks linearise,critical --out DIR

and prints the power-law fits and rank correlations quoted in ``docs/atlas.md``; it writes
``docs/atlas/weave_error.png`` (weave error against the weave eigenvalue's modulus and
against the front wheel radius).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from scipy.stats import spearmanr

from whipple.compare.sweep import read_results
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import PARAMETER_NAMES


def main(folder: str) -> None:
    rows = list(read_results(folder).values())
    lin = [r for r in rows if r["task"] == "linearise" and r["status"] == "ok"]
    speeds = sorted({float(r["speed"]) for r in lin})
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    print(
        "| speed (m/s) | complex weave | exponent of abs(λ) | exponent of rF | R² "
        "| ρ(abs(λ)) | ρ(rF) | ρ(IFyy/rF) | ρ(xH) |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for v in speeds:
        sel = [r for r in lin if float(r["speed"]) == v]
        e = np.array([float(r["weave_abs_err"]) for r in sel])
        lam = np.array([complex(float(r["lin_weave_re"]), float(r["lin_weave_im"])) for r in sel])
        rf = np.array([float(r["p_rF"]) for r in sel])
        spin = np.array([float(r["p_IFyy"]) for r in sel]) / rf
        xh = np.array([float(r["p_xH"]) for r in sel])
        ok = lam.imag != 0
        x = np.column_stack([np.ones(ok.sum()), np.log(np.abs(lam[ok])), np.log(rf[ok])])
        coef, *_ = np.linalg.lstsq(x, np.log(e[ok]), rcond=None)
        resid = np.log(e[ok]) - x @ coef
        r2 = 1 - resid.var() / np.log(e[ok]).var()
        rho = [spearmanr(q[ok], e[ok]).statistic for q in (np.abs(lam), rf, spin, xh)]
        print(
            f"| {v:g} | {ok.sum()} | {coef[1]:.2f} | {coef[2]:.2f} | {r2:.2f} | "
            + " | ".join(f"{p:+.2f}" for p in rho)
            + " |"
        )
        axes[0].loglog(np.abs(lam[ok]), e[ok], ".", ms=4, label=f"{v:g} m/s")
        axes[1].semilogy(rf, e, ".", ms=4, label=f"{v:g} m/s")
    axes[0].set_xlabel("|λ_weave| of the linear theory (1/s)")
    axes[1].set_xlabel("front wheel radius rF (m)")
    for ax in axes:
        ax.set_ylabel("|λ_weave MuJoCo − linear| (1/s)")
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=8, title="speed")
    fig.suptitle("Fidelity atlas: MuJoCo (fast profile) weave error, 200 random bicycles")
    fig.savefig(Path(__file__).with_name("weave_error.png"), dpi=90)
    crit = [r for r in rows if r["task"] == "critical"]
    ok = [r for r in crit if r["status"] == "ok"]
    for key in ("weave", "capsize"):
        e = np.abs([float(r[f"err_{key}_speed"]) for r in ok if r[f"err_{key}_speed"]])
        print(key, "speed error percentiles 50/90/99/max (m/s):", np.percentile(e, [50, 90, 99]),
              e.max())  # fmt: skip
    # Slope of the capsize eigenvalue at the theory's capsize speed, for the worst cases.
    worst = sorted(
        (r for r in ok if r["err_capsize_speed"]), key=lambda r: -abs(float(r["err_capsize_speed"]))
    )[:4]
    for r in worst:
        p = {k: float(r[f"p_{k}"]) for k in PARAMETER_NAMES}
        vc = float(r["theory_capsize_speed"])
        lam = eigenvalues(p, [vc - 1e-4, vc + 1e-4])[:, 2].real
        print(f"{r['bike']}: capsize {vc:.3f} m/s, error {float(r['err_capsize_speed']):+.4f} "
              f"m/s, slope {(lam[1] - lam[0]) / 2e-4:+.4f} 1/s per m/s")  # fmt: skip
    failed = [r for r in crit if r["status"] != "ok"]
    kinds: dict[str, int] = {}
    for r in failed:
        kind = "no MuJoCo crossing in the bracket" if "within" in r["reason"] else "theory: none"
        kinds[kind] = kinds.get(kind, 0) + 1
    print("critical failures:", kinds)
    for r in failed:
        if "within" not in r["reason"]:
            continue
        p = {k: float(r[f"p_{k}"]) for k in PARAMETER_NAMES}
        vc = float(r["theory_capsize_speed"] or "nan")
        if np.isfinite(vc):
            col = eigenvalues(p, [vc])[0]
            print(f"{r['bike']}: theory capsize {vc:.3f} m/s, columns there {np.round(col, 3)}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "atlas")
