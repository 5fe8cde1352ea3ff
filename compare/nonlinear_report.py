"""Markdown, JSON and plots of the nonlinear comparison and of logs from elsewhere.

:func:`add_to_report` appends the sections to a report written by
:func:`compare.report.write_report` (``report.md``, and a ``nonlinear`` and ``logs`` key in
``report.json``), writing each file whole under a temporary name first.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .nonlinear import NonlinearStudy
from .report import atomic_write_text

__all__ = ["nonlinear_markdown", "logs_markdown", "add_to_report", "PLOTS"]

#: Plots written by :func:`add_to_report`.
PLOTS = ("split.png", "iftomm.png")


def _e(x: float | None, fmt: str = ".1e") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:{fmt}}"


def _z(z: complex | None) -> str:
    if z is None:
        return "—"
    return f"{z.real:+.2e}, {z.imag:+.2e}i"


def nonlinear_markdown(s: NonlinearStudy, plots: bool = True) -> str:
    """The nonlinear sections of ``report.md``.

    Parameters
    ----------
    s : NonlinearStudy
        The study.
    plots : bool
        Refer to the plots.
    """
    verdict = "PASS" if s.passed else "FAIL"
    n_ok = sum(c.passed for c in s.cases)
    lines = [
        "## Nonlinear: "
        + ("MuJoCo" if getattr(s, "engine", "mujoco") == "mujoco" else f"engine `{s.engine}`")
        + " against the exact Whipple model",
        "",
        f"**{verdict}**: {n_ok} of {len(s.cases)} trajectories within {s.trajectory_tolerance:g} "
        f"(largest roll or steer error relative to the motion's peak) — "
        + (
            f"MuJoCo profile `{s.profile}`"
            if getattr(s, "engine", "mujoco") == "mujoco"
            else f"engine `{s.engine}` (under the name MuJoCo below), profile `{s.profile}`"
        )
        + f", exact model DOP853 1e-10; {s.wall_time:.1f} s.",
        "",
        "Same start for both engines (a roll-rate kick from upright), same record times "
        "(up to the earlier fall). "
        "Errors are the largest over the run relative to the peak of the exact motion "
        "(speed: to the initial speed; path: rear-contact distance to the largest sideways "
        "excursion); *extrapolated*: MuJoCo's Richardson extrapolation 2 X(τ) − X(2τ) in the "
        "friction time constant.",
        "",
        "### Trajectories",
        "",
        "| case | v (m/s) | kick (rad/s) | status (exact / MuJoCo) | roll | steer | yaw | speed "
        "| path | extrapolated roll, steer | fall-time error (s) | speed drift exact / MuJoCo "
        "(m/s) | energy drift exact / MuJoCo (J) | result |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in s.cases:
        tr, x = c.trajectory, c.extrapolated
        ex = "—" if x is None else f"{x.errors['roll']:.1e}, {x.errors['steer']:.1e}"
        fall = _e(tr.fall_time_error, "+.2e")
        if tr.fall_time_error is None and (tr.fall_time_ref or tr.fall_time_test):
            fall = f"only {'exact' if tr.fall_time_ref else 'MuJoCo'} fell"
            if c.status["exact"] == "singular":
                fall += " (exact: singular contact constraints)"
        lines.append(
            f"| {c.label} | {c.speed:g} | {c.kick:g} | {c.status['exact']} / "
            f"{c.status['mujoco']} | {tr.errors['roll']:.1e} | {tr.errors['steer']:.1e} | "
            f"{tr.errors['yaw']:.1e} | {tr.errors['speed']:.1e} | {tr.errors['path']:.1e} | "
            f"{ex} | {fall} | {tr.speed_drift_ref:+.2e} / {tr.speed_drift_test:+.2e} | "
            f"{tr.energy_drift_ref:+.1e} / {tr.energy_drift_test:+.1e} | "
            f"{'pass' if c.passed else '**FAIL**'} |"
        )
    ift = [c for c in s.cases if c.kind == "iftomm"]
    if ift:
        lines += [
            "",
            "### IFToMM uncontrolled bicycle M1–M3 (5 s)",
            "",
            "| | v (m/s) | roll rate (rad/s) | roll error / peak | steer error / peak | "
            "extrapolated roll, steer | roll at end exact, MuJoCo (rad) | energy offset at "
            "t = 0 (J) |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for c in ift:
            tr, x = c.trajectory, c.extrapolated
            r_end = (c.traces["exact"]["roll"][-1], c.traces["mujoco"]["roll"][-1])
            # no extrapolation for an engine outside the MuJoCo family (no friction tau)
            ex = "—" if x is None else f"{x.errors['roll']:.1e}, {x.errors['steer']:.1e}"
            lines.append(
                f"| {c.label} | {c.speed:g} | {c.kick:g} | {tr.errors['roll']:.2e} | "
                f"{tr.errors['steer']:.2e} | {ex} | "
                f"{r_end[0]:.6e}, {r_end[1]:.6e} | {tr.energy_offset:+.1e} |"
            )
    lines += [
        "",
        "### Error split: nonlinearity and contact softness (weave, 1/s)",
        "",
        f"Weave fitted with an amplitude limit of 0.6 rad. Nonlinearity = exact − linear; "
        f"softness = MuJoCo − exact. The gate is ±({s.tolerance:g} + {s.rtol:g}·|λ|) 1/s.",
        "",
        "| v (m/s) | kick (rad/s) | amplitude (rad) | linear | exact − linear | "
        "MuJoCo − exact | capsize exact, MuJoCo | note |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in s.cases:
        if c.kind != "kick":
            continue
        caps = c.capsize
        cap = (
            "—"
            if caps.get("exact") is None and caps.get("mujoco") is None
            else f"{_e(None if caps.get('exact') is None else caps['exact'].real, '.4f')}, "
            f"{_e(None if caps.get('mujoco') is None else caps['mujoco'].real, '.4f')}"
        )
        note = "; ".join(f"{k}: {v}" for k, v in c.refused.items() if v) or ""
        lines.append(
            f"| {c.speed:g} | {c.kick:g} | {c.amplitude:.3g} | {c.linear.real:.5f} ± "
            f"{abs(c.linear.imag):.5f}i | {_z(c.nonlinearity)} | {_z(c.softness)} | {cap} | "
            f"{note} |"
        )
    lines += [
        "",
        "Amplitude at which linear theory's weave leaves the gate (exact − linear reaches "
        "the bound; log-log interpolation between the kicks):",
        "",
        "| v (m/s) | amplitude (rad) |",
        "|---|---|",
    ]
    for v, a in s.gate.items():
        lines.append(f"| {v:g} | {'not reached' if a is None else f'{a:.4f}'} |")
    if s.turn is not None:
        t = s.turn
        lines += [
            "",
            f"### Steady turn ({t.speed:g} m/s, lean {t.roll:g} rad, {t.duration:g} s)",
            "",
            f"The exact model's steady circular motion: steer {t.steer:.6f} rad, steer torque "
            f"{t.steer_torque:+.5f} N m, rear-contact radius {t.radius:.4f} m. MuJoCo started "
            "on it with that torque; largest deviation over the run (and at the end):",
            "",
            "| engine | radius (m) | lean (rad) | steer (rad) |",
            "|---|---|---|---|",
        ]
        for name, d in t.drift.items():
            lines.append(
                f"| {name} | {d['radius']:.2e} ({d['radius_end']:+.1e}) | {d['roll']:.2e} "
                f"({d['roll_end']:+.1e}) | {d['steer']:.2e} ({d['steer_end']:+.1e}) |"
            )
    lines += [
        "",
        "Logs of both engines side by side: `nonlinear/<case>_mujoco.mcap`, "
        "`nonlinear/<case>_exact.mcap` (the 2τ runs of the extrapolation are not logged).",
        "",
    ]
    if plots:
        lines += [f"![{p}]({p})" for p in PLOTS] + [""]
    return "\n".join(lines)


def logs_markdown(comparisons: list) -> str:
    """The section on logs given with ``--log``.

    Parameters
    ----------
    comparisons : list of LogComparison
        The logs compared.
    """
    lines = [
        "## Logs",
        "",
        "Each log fitted, beside linear theory and the exact model started from its first "
        "sample; trajectory errors relative to the exact motion's peak.",
        "",
        "| log | samples | v (m/s) | weave (fit) | error vs linear | exact model weave | "
        "roll, steer error vs exact | result |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in comparisons:
        w = c.fit.mode("weave") if not c.fit.refused else None
        we = c.exact_fit.mode("weave") if not c.exact_fit.refused else None
        fit = "—" if w is None or w.varpro is None else f"{w.varpro:.6f}"
        err = c.fit.refused or ("—" if w is None or w.error is None else _z(w.error))
        exw = "—" if we is None or we.varpro is None else f"{we.varpro:.6f}"
        tr = c.trajectory
        lines.append(
            f"| `{Path(c.log.path).name}` ({c.log.kind}) | {c.log.t.size} | {c.log.speed:g} | "
            f"{fit} | {err} | {exw} | {tr.errors['roll']:.1e}, {tr.errors['steer']:.1e} | "
            f"{'pass' if c.passed else '**FAIL**'} |"
        )
    return "\n".join([*lines, ""])


def add_to_report(out: str | Path, study: NonlinearStudy | None, logs: list | None = None) -> dict:
    """Append the nonlinear and log sections to ``out/report.md`` and ``report.json``.

    Parameters
    ----------
    out : str or Path
        A report directory (``report.md`` and ``report.json`` may be absent: then the
        sections are the whole report).
    study : NonlinearStudy or None
    logs : list of compare.foreign.LogComparison, optional

    Returns
    -------
    dict
        The new ``report.json`` contents.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from whipple.pictures.report_plots import plot_iftomm, plot_split
    from whipple.pictures.save import save_figure

    out = Path(out)
    md_path, js_path = out / "report.md", out / "report.json"
    md = md_path.read_text() if md_path.exists() else "# whipple-rig comparison\n"
    data = json.loads(js_path.read_text()) if js_path.exists() else {}
    if study is not None:
        fig, ax = plt.subplots(figsize=(8, 5), dpi=110)
        plot_split(ax, study)
        fig.tight_layout()
        save_figure(fig, out / "split.png", None, atomic=True)
        n = max(1, sum(c.kind == "iftomm" for c in study.cases))
        fig, axes = plt.subplots(
            2, n, figsize=(4.2 * n, 5.4), dpi=100, squeeze=False, sharex="col",
            gridspec_kw={"height_ratios": [2, 1]},
        )  # fmt: skip
        plot_iftomm(axes[0], study, axes[1])
        fig.tight_layout()
        save_figure(fig, out / "iftomm.png", None, atomic=True)
        md = md.rstrip("\n") + "\n\n" + nonlinear_markdown(study)
        data["nonlinear"] = study.as_dict()
        data["passed"] = bool(data.get("passed", True)) and study.passed
    if logs:
        md = md.rstrip("\n") + "\n\n" + logs_markdown(logs)
        data["logs"] = [c.as_dict() for c in logs]
        data["passed"] = bool(data.get("passed", True)) and all(c.passed for c in logs)
    md = _with_overall_verdict(md, data, study, logs)
    atomic_write_text(js_path, json.dumps(data, indent=1, default=_json_default))
    atomic_write_text(md_path, md)
    return data


#: Start of the report's one overall verdict line (under the title).
OVERALL = "**Overall"


def _with_overall_verdict(md: str, data: dict, study, logs) -> str:
    """``md`` with one line under its title giving the verdict of everything it gates."""
    parts = []
    if data.get("speeds"):
        n = len(data["speeds"])
        ok = sum(bool(s.get("passed")) for s in data["speeds"])
        parts.append(f"eigenvalues {ok} of {n} speeds")
    if study is not None:
        ok = sum(c.passed for c in study.cases)
        parts.append(f"nonlinear trajectories {ok} of {len(study.cases)}")
    if logs:
        parts.append(f"logs {sum(c.passed for c in logs)} of {len(logs)}")
    verdict = "PASS" if data.get("passed", True) else "FAIL"
    line = (
        f"{OVERALL}: {verdict}**: "
        + "; ".join(parts)
        + (" (the steady turn is reported, not gated)." if study is not None else ".")
    )
    lines = [x for x in md.split("\n") if not x.startswith(OVERALL)]
    at = 1 if lines and lines[0].startswith("# ") else 0
    return "\n".join([*lines[:at], "", line, *lines[at:]]).replace("\n\n\n", "\n\n", 1)


def _json_default(obj):
    if isinstance(obj, complex):
        return [obj.real, obj.imag]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, tuple):
        return list(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")
