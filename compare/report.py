"""Write a comparison as ``report.md``, ``report.json`` and PNG plots."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from whipple.linear.eigen import eigenvalues
from whipple.pictures.save import atomic_write, save_figure

from .pipeline import Comparison, within

__all__ = ["write_report", "report_dict"]


def _c(z: complex | None) -> list[float] | None:
    return None if z is None else [float(z.real), float(z.imag)]


def _speed(v: float | None, theory: float | None = None) -> str:
    """A critical speed (m/s) for the summary table, with its error against theory."""
    if v is None:
        return "none"
    return f"{v:.6f}" + (f" ({v - theory:+.1e})" if theory is not None else "")


def _mujoco_range_text(ms: dict, th) -> str:
    r = _mujoco_range(ms, th)
    if r is None:
        return "nowhere stable" if not th.stable_range else "not derived (see the theory's limits)"
    return _range(r)


def _range(r) -> str:
    if not r:
        return "nowhere stable"
    return f"{r[0]:.6f} – {'∞' if r[1] is None else f'{r[1]:.6f}'}"


def _same(a: float | None, b: float) -> bool:
    """The same root of a stability test (m/s), to rounding."""
    return a is not None and math.isclose(a, b, rel_tol=1e-12)


def _mujoco_range(ms: dict, th) -> list | None:
    """The MuJoCo model's stable range (m/s), where its own crossings give it.

    The theory's lowest stable range ``th.stable_range`` with the ends that its limiting
    tests tie to a crossing the MuJoCo model was searched for replaced by the model's:
    a low end set by ``RH`` (the weave speed) and a high end set by ``E`` (the capsize
    speed), or no high end. ``None`` when the theory is nowhere stable or an end is set
    by another test (the model's value for it is not computed).
    """
    rng = th.stable_range
    if not rng or not th.limiting_tests:
        return None
    lo_test, hi_test = th.limiting_tests[0]
    if lo_test != "RH" or ms.get("weave") is None or not _same(th.weave_speed, rng[0]):
        return None
    if rng[1] is None:
        return [ms["weave"], None]
    if hi_test != "E" or ms.get("capsize") is None or not _same(th.capsize_speed, rng[1]):
        return None
    return [ms["weave"], ms["capsize"]] if ms["capsize"] > ms["weave"] else None


def report_dict(c: Comparison) -> dict:
    """The machine-readable report (``report.json``).

    Parameters
    ----------
    c : Comparison
        The comparison.
    """
    th = c.theory
    ms = c.mujoco_speeds or {}
    sim_range = _mujoco_range(ms, th)
    return {
        "bike": c.bike.name,
        "source": c.bike.source,
        "profile": c.profile,
        "tolerance": c.tolerance,
        "rtol": c.rtol,
        "passed": c.passed,
        "wall_time_s": c.wall_time,
        "fit_settings": c.settings.__dict__,
        "theory": {
            "stable_range": list(th.stable_range) if th.stable_range else None,
            "limiting_tests": [list(t) for t in th.limiting_tests],
            "weave_speed": th.weave_speed,
            "capsize_speed": th.capsize_speed,
        },
        "mujoco": {"stable_range": sim_range, **ms},
        "speeds": [
            {
                "speed": s.speed,
                "passed": s.passed,
                "status": s.status,
                "kick_roll_rate": s.kick,
                "window": list(s.window) if s.window else None,
                "refused": s.refused,
                "reused_rollout": s.reused,
                "log": s.log,
                "drift": s.drift,
                "modes": [m.as_dict() for m in s.modes],
            }
            for s in c.speeds
        ],
    }


def _fmt(z: complex | None, digits: int = 5) -> str:
    if z is None:
        return "—"
    if z.imag == 0:
        return f"{z.real:.{digits}f}"
    return f"{z.real:.{digits}f} {'+' if z.imag >= 0 else '−'} {abs(z.imag):.{digits}f}i"


def _err(z: complex | None) -> str:
    if z is None:
        return "—"
    return f"{z.real:+.2e}" + (f", {z.imag:+.2e}i" if z.imag else "")


def _markdown(c: Comparison, plots: list[str]) -> str:
    th = c.theory
    ms = c.mujoco_speeds or {}
    lines = [f"# whipple-rig comparison: {c.bike.name}", ""]
    verdict = "PASS" if c.passed else "FAIL"
    n_ok = sum(s.passed for s in c.speeds)
    lines += [
        f"**{verdict}**: {n_ok} of {len(c.speeds)} speeds within ±({c.tolerance:g} + "
        f"{c.rtol:g}·|λ|) 1/s on real and imaginary parts — profile `{c.profile}`, "
        f"{c.wall_time:.1f} s ({sum(s.reused for s in c.speeds)} of {len(c.speeds)} "
        "rollouts reused from an earlier run).",
        "",
        f"Bicycle: {c.bike.name} ({c.bike.source}).",
        "",
        "| | weave speed (m/s) | capsize speed (m/s) | self-stable range (m/s) |",
        "|---|---|---|---|",
    ]
    lines.append(
        f"| linear theory | {_speed(th.weave_speed)} | {_speed(th.capsize_speed)} | "
        f"{_range(th.stable_range)} |"
    )
    if "error" not in ms and ms:
        lines.append(
            "| MuJoCo (finite-difference linearisation) | "
            f"{_speed(ms.get('weave'), th.weave_speed)} | "
            f"{_speed(ms.get('capsize'), th.capsize_speed)} | {_mujoco_range_text(ms, th)} |"
        )
    else:
        lines.append(f"| MuJoCo | {ms.get('error', 'not computed')} | | |")
    lines += ["", "## Eigenvalues per speed (1/s)", ""]
    lines += [
        "Fit: variable projection on roll and steer (± 1σ); cross-check: matrix pencil. "
        f"Window from t = {c.settings.t_start:g} s to the end of the run or the first "
        f"|roll| or |steer| above {c.settings.amplitude_limit:g} rad.",
        "",
        "| v (m/s) | mode | linear | fitted (varpro) | σ | error | pencil | methods agree "
        "| result |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for s in c.speeds:
        if s.refused is not None:
            lines.append(f"| {s.speed:g} | all | | | | | | | **FAIL**: {s.refused} |")
            continue
        for m in s.modes:
            if m.error is None:
                res = f"not compared: {m.reason}" if m.name != "weave" else f"**FAIL**: {m.reason}"
            else:
                res = "pass" if within(m, c.tolerance, c.rtol) else "**FAIL**"
            agree = {True: "yes", False: "no", None: "—"}[m.methods_agree]
            sig = (
                "—"
                if m.varpro_sigma is None
                else (
                    f"{m.varpro_sigma.real:.1e}"
                    + (f", {m.varpro_sigma.imag:.1e}i" if m.varpro_sigma.imag else "")
                )
            )
            lines.append(
                f"| {s.speed:g} | {m.name} | {_fmt(m.linear)} | {_fmt(m.varpro)} | {sig} | "
                f"{_err(m.error)} | {_fmt(m.pencil)} | {agree} | {res} |"
            )
    lines += [
        "",
        "## Runs",
        "",
        "| v (m/s) | status | kick (rad/s) | window (s) | speed change (m/s) | "
        "energy change (J) | max slip (m/s) | log |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in c.speeds:
        w = "—" if s.window is None else f"{s.window[0]:.2f} – {s.window[1]:.2f}"
        d = s.drift
        lines.append(
            f"| {s.speed:g} | {s.status}{' (reused)' if s.reused else ''} | {s.kick:.2e} | {w} "
            f"| {d['speed_change']:+.2e} | {d['energy_change']:+.2e} | {d['max_slip']:.1e} | "
            f"`{Path(s.log).relative_to(Path(s.log).parents[1])}` |"
        )
    lines += ["", "## Plots", ""] + [f"![{p}]({p})" for p in plots] + [""]
    return "\n".join(lines)


def write_report(c: Comparison, out: str | Path, convergence=None) -> dict:
    """Write ``report.md``, ``report.json`` and the plots into ``out``.

    Parameters
    ----------
    c : Comparison
    out : str or Path
    convergence : compare.convergence.ConvergenceStudy, optional
        Adds ``convergence.png`` and its section.

    Returns
    -------
    dict
        The contents of ``report.json``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from whipple.pictures.report_plots import (
        plot_convergence,
        plot_errors,
        plot_fitted_over_theory,
        plot_trace_fit,
    )

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    vmax = max(10.0, max(s.speed for s in c.speeds) * 1.1)
    dense = np.linspace(0.0, vmax, 1001)
    fig, ax = plt.subplots(figsize=(8, 5), dpi=110)
    plot_fitted_over_theory(ax, c, dense, eigenvalues(c.bike, dense))
    fig.tight_layout()
    save_figure(fig, out / "eigenvalues.png", None, atomic=True)

    fig, ax = plt.subplots(figsize=(7.4, 4), dpi=110)
    plot_errors(ax, c)
    fig.tight_layout()
    save_figure(fig, out / "errors.png", None, atomic=True)

    n = len(c.speeds)
    fig, axes = plt.subplots(
        2,
        n,
        figsize=(3.2 * n, 5),
        dpi=100,
        squeeze=False,
        sharex="col",
        gridspec_kw={"height_ratios": [2, 1]},
    )
    for j, s in enumerate(c.speeds):
        plot_trace_fit(axes[0, j], axes[1, j], s)
    fig.tight_layout()
    save_figure(fig, out / "traces.png", None, atomic=True)

    plots = ["eigenvalues.png", "errors.png", "traces.png"]
    data = report_dict(c)
    md = _markdown(c, plots)
    if convergence is not None:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4), dpi=110)
        plot_convergence(axes[0], axes[1], convergence)
        fig.tight_layout()
        save_figure(fig, out / "convergence.png", None, atomic=True)
        data["convergence"] = convergence.as_dict()
        md += _convergence_markdown(convergence)
    # The verdict files last, each complete under its final name or not there at all.
    atomic_write_text(out / "report.json", json.dumps(data, indent=1))
    atomic_write_text(out / "report.md", md)
    return data


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, then rename it over ``path``.

    A failure (a full disk) leaves no partial file; the error names ``path``.

    Parameters
    ----------
    path : Path
        The file.
    text : str
        Its text.
    """
    atomic_write(path, lambda f: f.write(text.encode("utf-8")))


def _convergence_markdown(s) -> str:
    lines = [
        "## Convergence",
        "",
        f"Fitted weave minus theory at {s.speed:g} m/s (1/s). Amplitude (accurate profile):",
        "",
        "| kick (rad/s) | largest angle (rad) | Re error | Im error |",
        "|---|---|---|---|",
    ]
    for k, a, e in zip(s.kicks, s.peaks, s.amplitude_errors, strict=True):
        lines.append(f"| {k:g} | {a:.4f} | {e.real:+.2e} | {e.imag:+.2e} |")
    lines += [
        "",
        f"Friction time constant τ = 2 dt (kick {s.kicks.min():g} rad/s):",
        "",
        "| τ (s) | Re error | Im error |",
        "|---|---|---|",
    ]
    for t, e in zip(s.taus, s.tau_errors, strict=True):
        lines.append(f"| {t:.0e} | {e.real:+.2e} | {e.imag:+.2e} |")
    x, sx = s.extrapolated_error, s.extrapolated_sigma
    lines += [
        "",
        f"Richardson (straight line in τ through all points) to τ = 0: "
        f"{x.real:+.2e} ± {sx.real:.0e}, {x.imag:+.2e} ± {sx.imag:.0e} i 1/s — the "
        "contact-free MuJoCo model on the theory up to the amplitude error of the "
        "smallest kick.",
        "",
        "![convergence](convergence.png)",
        "",
    ]
    return "\n".join(lines)
