"""Regenerate the table and figure of docs/uncertainty.md (run from the repository root).

``python docs/uncertainty/nine_bicycles.py`` prints the Markdown table of the nine
measured BicycleParameters bicycles (first order and Monte Carlo, 10^5 independent normal
draws, seed 0) and writes ``docs/uncertainty/rigid.png`` and ``docs/uncertainty/browser.png``
(the ``whipple uncertainty --plot`` figure).
"""

from __future__ import annotations

import math
import time
import warnings
from pathlib import Path

import matplotlib

from whipple.design.uncertainty import uncertainty
from whipple.linear.bicycleparameters import read
from whipple.pictures.save import save_figure
from whipple.pictures.uncertainty_plots import figure_uncertainty

matplotlib.use("Agg")

DATA = Path("tests/data/bicycleparameters")
NAMES = {
    "Browser": "Browser",
    "Browserins": "Browserins",
    "Crescendo": "Crescendo",
    "Fisher": "Fisher",
    "Pista": "Pista",
    "Rigid": "RigidMeasured",
    "Silver": "Silver",
    "Yellow": "Yellow",
    "Yellowrev": "Yellowrev",
}


def f(x: float, d: int = 3) -> str:
    return "–" if not math.isfinite(x) else f"{x:.{d}f}"


def iv(e) -> str:
    return "–" if not math.isfinite(e.mean) else f"[{f(e.low)}, {f(e.high)}]"


def main() -> None:
    print(
        "| bicycle | weave nominal | weave 1st order ± σ, 95 % | weave MC mean ± σ, 95 % "
        "| capsize nominal | capsize 1st order ± σ, 95 % | capsize MC mean ± σ, 95 % "
        "| nowhere stable | max P(stable) | largest weave variance shares |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for label, stem in NAMES.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            p = read(DATA / f"{stem}Benchmark.txt")
        t = time.perf_counter()
        u = uncertainty(p, samples=100_000, seed=0)
        dt = time.perf_counter() - t
        row = [label]
        for key in ("weave", "capsize"):
            fo, mc = u.first_order[key], u.monte_carlo[key]
            row += [
                f(u.nominal[key]),
                f"{f(fo.std)} {iv(fo)}" if math.isfinite(fo.mean) else "–",
                (f"{f(mc.mean)} ± {f(mc.std)} {iv(mc)}" if math.isfinite(mc.mean) else "–")
                + (f" (in {100 * mc.defined:.1f} % of draws)" if 0 < mc.defined < 1 else ""),
            ]
        shares = ", ".join(
            f"{k} {100 * s:.0f} %" for k, s in list(u.variance_shares["weave"].items())[:3]
        )
        row += [f"{100 * u.nowhere_stable:.2f} %", f"{u.p_stable.max():.3f}", shares or "–"]
        print("| " + " | ".join(row) + f" |  <!-- {dt:.2f} s -->")
        if label in ("Rigid", "Browser"):
            save_figure(
                figure_uncertainty(u), f"docs/uncertainty/{label.lower()}.png", None, dpi=90
            )


if __name__ == "__main__":
    main()
