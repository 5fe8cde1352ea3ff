"""The sweep's report: counts, error distributions, rank correlations and a figure.

:func:`write_report` reads ``DIR/results.csv`` and writes ``DIR/report.md`` and
``DIR/errors_vs_parameters.png``.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from whipple.linear.parameters import PARAMETER_NAMES

from .cases import TASKS
from .table import RESULTS, read_results

__all__ = ["write_report"]


def _floats(rows: list[dict[str, str]], key: str) -> np.ndarray:
    return np.array([float(r[key]) if r[key] not in ("", None) else np.nan for r in rows])


def _spearman(x: np.ndarray, y: np.ndarray) -> float:
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3 or np.ptp(x[ok]) == 0 or np.ptp(y[ok]) == 0:
        return math.nan
    from scipy.stats import rankdata

    rx, ry = rankdata(x[ok]), rankdata(y[ok])
    return float(np.corrcoef(rx, ry)[0, 1])


def _features(rows: list[dict[str, str]]) -> dict[str, np.ndarray]:
    """Design parameters ``p_*`` and the linear weave eigenvalue's modulus of each row."""
    out = {k: _floats(rows, f"p_{k}") for k in PARAMETER_NAMES}
    out["abs(λ_weave)"] = np.hypot(_floats(rows, "lin_weave_re"), _floats(rows, "lin_weave_im"))
    return out


def _param_correlations(rows: list[dict[str, str]], err: np.ndarray) -> list[tuple[str, float]]:
    out = []
    for k, x in _features(rows).items():
        rho = _spearman(x, err)
        if math.isfinite(rho):
            out.append((k, rho))
    return sorted(out, key=lambda kv: -abs(kv[1]))


def _per_speed_normalised(err: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """``err`` divided by the median of its speed (removes the growth with speed)."""
    out = np.full_like(err, np.nan)
    for v in np.unique(speed):
        sel = speed == v
        med = np.nanmedian(err[sel])
        out[sel] = err[sel] / med if med > 0 else np.nan
    return out


def write_report(out: str | os.PathLike, *, title: str = "Sweep") -> Path:
    """``out/report.md`` and ``out/errors_vs_parameters.png`` from ``out/results.csv``.

    The report counts the rows by task and status, gives the distribution of MuJoCo's
    linearisation error (``max_abs_err``: the largest ``|lambda_MuJoCo - lambda_linear|``
    over the four modes, 1/s) and of the weave's by speed, ranks the design parameters by
    the Spearman rank correlation with them of the error divided by its speed's median,
    lists the worst cases and the failures' reasons, and summarises the critical-speed
    errors and rollout fits where present. The figure
    plots that normalised weave error against the six parameters of largest ``|rho|``.

    Parameters
    ----------
    out : str or PathLike
        The sweep's output folder.
    title : str
        The report's title.

    Returns
    -------
    Path
        The report.
    """
    out = Path(out)
    rows = sorted(read_results(out).values(), key=lambda r: (r["bike"], r["task"], r["speed"]))
    lines = [f"# {title}", "", f"Results: `{RESULTS}` ({len(rows)} rows).", ""]
    lines += ["| task | ok | failed | lost |", "|---|---:|---:|---:|"]
    for task in TASKS:
        sel = [r for r in rows if r["task"] == task]
        if sel:
            n = {s: sum(r["status"] == s for r in sel) for s in ("ok", "failed", "lost")}
            lines.append(f"| {task} | {n['ok']} | {n['failed']} | {n['lost']} |")
    lin = [r for r in rows if r["task"] == "linearise" and r["status"] == "ok"]
    figure = None
    if lin:
        err = _floats(lin, "max_abs_err")
        speed = _floats(lin, "speed")
        lines += [
            "",
            "## Linearisation error",
            "",
            "`max_abs_err`: largest |λ_MuJoCo − λ_linear| over the four modes (1/s).",
            "",
            "| speed (m/s) | cases | median | 90 % | max |",
            "|---:|---:|---:|---:|---:|",
        ]
        for v in np.unique(speed):
            e = err[speed == v]
            lines.append(
                f"| {v:g} | {e.size} | {np.median(e):.3g} | {np.percentile(e, 90):.3g} | "
                f"{e.max():.3g} |"
            )
        werr = _floats(lin, "weave_abs_err")
        lines += [
            "",
            "| speed (m/s) | weave: median abs error | 90 % | max |",
            "|---:|---:|---:|---:|",
        ]
        for v in np.unique(speed):
            e = werr[speed == v]
            lines.append(
                f"| {v:g} | {np.median(e):.3g} | {np.percentile(e, 90):.3g} | {e.max():.3g} |"
            )
        # The error grows with speed; ranking within each speed (the error divided by its
        # speed's median) shows what else it depends on.
        norm = _per_speed_normalised(werr, speed)
        corr = _param_correlations(lin, norm)
        corr_all = dict(_param_correlations(lin, _per_speed_normalised(err, speed)))
        lines += [
            "",
            "Spearman rank correlation with each design parameter (and the linear weave "
            "eigenvalue's modulus) of the weave error, and of `max_abs_err`, each divided by "
            "the median of its speed:",
            "",
            "| parameter | ρ (weave) | ρ (max_abs_err) |",
            "|---|---:|---:|",
        ]
        lines += [
            f"| {k} | {rho:+.2f} | {corr_all.get(k, math.nan):+.2f} |" for k, rho in corr[:12]
        ]
        worst = sorted(lin, key=lambda r: -float(r["max_abs_err"]))[:10]
        lines += ["", "Worst cases:", "", "| bike | speed | max_abs_err | weave error |"]
        lines += ["|---|---:|---:|---|"]
        for r in worst:
            we = complex(float(r["err_weave_re"]), float(r["err_weave_im"]))
            lines.append(
                f"| {r['bike']} | {r['speed']} | {float(r['max_abs_err']):.3g} | "
                f"{we.real:+.2e} {we.imag:+.2e}j |"
            )
        figure = _error_figure(lin, norm, speed, corr[:6], out / "errors_vs_parameters.png")
        lines += ["", f"![error against parameters]({figure.name})"]
    crit = [r for r in rows if r["task"] == "critical" and r["status"] == "ok"]
    if crit:
        lines += ["", "## Critical speeds (MuJoCo − theory, m/s)", ""]
        lines += ["| speed | cases | median abs | max abs |", "|---|---:|---:|---:|"]
        for key in ("weave", "capsize"):
            e = np.abs(_floats(crit, f"err_{key}_speed"))
            e = e[np.isfinite(e)]
            if e.size:
                lines.append(f"| {key} | {e.size} | {np.median(e):.3g} | {e.max():.3g} |")
    fits = [r for r in rows if r["task"] == "rollout" and r["status"] == "ok"]
    if fits:
        e = np.hypot(_floats(fits, "fit_err_weave_re"), _floats(fits, "fit_err_weave_im"))
        lines += [
            "",
            "## Rollout fits",
            "",
            f"Weave fitted from {len(fits)} rollouts: |fit − linear| median {np.median(e):.3g}, "
            f"max {e.max():.3g} 1/s.",
        ]
    exact = [r for r in rows if r["task"] == "exact" and r["status"] == "ok"]
    if exact:
        by = {s: sum(r["exact_status"] == s for r in exact) for s in ("completed", "fallen")}
        falls = np.array([float(r["exact_fall_time"]) for r in exact if r["exact_fall_time"]])
        changed = sum(int(r["exact_chart_changes"] or 0) > 0 for r in exact)
        lines += [
            "",
            "## Exact-model rollouts",
            "",
            f"{len(exact)} rollouts of the exact model (0.5 rad/s roll-rate kick): "
            f"{by['completed']} completed, {by['fallen']} fell"
            + (f" (fall time median {np.median(falls):.3g} s)" if falls.size else "")
            + f"; {changed} changed chart (steer past the rear frame's line).",
        ]
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        lines += ["", "## Failures", "", "| bike | task | speed | status | reason |"]
        lines += ["|---|---|---:|---|---|"]
        for r in failed[:50]:
            reason = r["reason"].replace("|", "/")
            lines.append(f"| {r['bike']} | {r['task']} | {r['speed']} | {r['status']} | {reason} |")
        if len(failed) > 50:
            lines.append(f"| … | | | | {len(failed) - 50} more in {RESULTS} |")
    path = out / "report.md"
    tmp = out / "report.md.tmp"
    tmp.write_text("\n".join(lines) + "\n", "utf-8")
    os.replace(tmp, path)
    return path


def _error_figure(rows, err, speed, corr, path: Path) -> Path:
    from whipple.linear.parameters import UNITS
    from whipple.pictures.report_plots import figure_sweep_errors
    from whipple.pictures.save import save_figure

    fig = figure_sweep_errors(_features(rows), err, speed, corr, UNITS)
    return save_figure(fig, path, None, dpi=90)
