"""Plots of the design toolkit and of its MuJoCo checks; each draws on a Matplotlib ``ax``.

Studies of the linear theory (results of :mod:`design.sensitivity`, :mod:`design.optimise`
and :mod:`design.papadopoulos`)
    :func:`plot_sensitivity` (effect of each parameter on the stable range),
    :func:`plot_history` (stable range of each optimisation step), :func:`plot_high_speed`
    (exact real parts against Appendix C's approximations). Each draws on the given ``ax``.

MuJoCo checks of the designs (results of :mod:`whipple.compare.design_check` and
:mod:`whipple.compare.steer_torque`, read by attribute: this room does not import
:mod:`whipple.compare`)
    :func:`plot_max_re`, :func:`plot_steer_torque`, :func:`plot_steer_torque_difference`.
    Each draws on the given ``ax`` or a new figure's.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from whipple.design.optimise import Step
    from whipple.design.sensitivity import SensitivityRow

__all__ = [
    "sensitivity_figure",
    "study_figure",
    "plot_sensitivity",
    "plot_history",
    "plot_high_speed",
    "plot_max_re",
    "plot_steer_torque",
    "plot_steer_torque_difference",
    "mujoco_check_figures",
]


def plot_sensitivity(ax, rows: list[SensitivityRow], elasticity: bool = True, title: str = ""):
    """Horizontal bars: effect of each parameter on the low end, high end and width.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    rows : list of SensitivityRow
        From :func:`design.sensitivity.sensitivity` (any level).
    elasticity : bool
        Plot elasticities ``(q/v) dv/dq`` (dimensionless, comparable across units;
        missing for a zero parameter); otherwise ``dv/dq`` ((m/s) per unit).
    title : str
    """
    names = [r.name for r in rows]
    sets = (
        ("low", "tab:blue", "low end (weave)"),
        ("high", "tab:red", "high end (capsize)"),
        ("width", "tab:green", "width"),
    )
    y = np.arange(len(rows))
    h = 0.27
    for i, (end, colour, label) in enumerate(sets):
        vals = np.array(
            [getattr(r, f"el_{end}" if elasticity else f"d_{end}") for r in rows], dtype=float
        )
        if np.all(np.isnan(vals)):
            continue
        ax.barh(y + (i - 1) * h, np.nan_to_num(vals), height=h, color=colour, label=label)
    ax.set_yticks(y, names)
    ax.invert_yaxis()
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_xlabel("elasticity (q/v) dv/dq (-)" if elasticity else "dv/dq ((m/s) per unit)")
    ax.legend(loc="best", fontsize=8)
    ax.grid(True, axis="x", alpha=0.3)
    if title:
        ax.set_title(title)
    return ax


def plot_history(ax, steps: list[Step], vcap: float | None = None, title: str = ""):
    """Stable range (m/s) of each recorded optimisation step.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    steps : list of Step
        From :class:`design.optimise.OptimisationResult`.
    vcap : float, optional
        Where to draw an unbounded upper end (m/s).
    title : str
    """
    it = np.array([s.iteration for s in steps])
    lo = np.array([s.low for s in steps])
    hi = np.array([s.high for s in steps])
    top = vcap if vcap is not None else np.nanmax(np.where(np.isfinite(hi), hi, np.nan)) * 1.2
    hi_plot = np.where(np.isfinite(hi), np.minimum(hi, top), top)
    ax.fill_between(it, lo, hi_plot, color="tab:green", alpha=0.25, step="mid", label="stable")
    ax.plot(it, lo, "o-", color="tab:blue", ms=3, label="low end")
    ax.plot(it, hi_plot, "s-", color="tab:red", ms=3, label="high end (capped)")
    ax.set_xlabel("step")
    ax.set_ylabel("speed (m/s)")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
    return ax


def plot_high_speed(ax, speeds: np.ndarray, exact: np.ndarray, approx: np.ndarray, title: str = ""):
    """Exact real parts against Appendix C's high-speed approximations.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    speeds : ndarray, shape (n,)
        Speeds (m/s).
    exact : ndarray of complex, shape (n, 4)
        Exact eigenvalues (1/s).
    approx : ndarray of complex, shape (n, 4)
        :func:`design.papadopoulos.high_speed_roots` (1/s).
    title : str
    """
    ax.plot(speeds, exact.real, "k-", lw=1.2)
    ax.plot([], [], "k-", label="exact (real parts)")
    labels = ["cubic pair V x", "", "cubic real root V x", "small root -E/D"]
    colours = ["tab:blue", "tab:blue", "tab:green", "tab:red"]
    for k in range(4):
        ax.plot(speeds, approx[:, k].real, "--", color=colours[k], label=labels[k] or None)
    ax.set_xlabel("speed V (m/s)")
    ax.set_ylabel("Re(s) (1/s)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    return ax


# ---------------------------------------------------------------- MuJoCo checks

_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:purple")


def plot_max_re(checks: Sequence[Any], ax: Axes | None = None, title: str | None = None) -> Axes:
    """Largest real part against speed: theory lines, FD and fitted markers.

    Parameters
    ----------
    checks : sequence of compare.design_check.DesignCheck
        One or more bicycles (one colour each).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure's when ``None``.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(8, 5)).add_subplot()
    for c, colour in zip(checks, _COLOURS, strict=False):
        curve = c.theory_curve
        ax.plot(curve["speed"], curve["max_re"], "-", color=colour, lw=1.5, label=f"{c.name}")
        v = [s.speed for s in c.speeds]
        fd = [np.nan if s.fd_max_re is None else s.fd_max_re for s in c.speeds]
        fit = [np.nan if s.fit.max_re is None else s.fit.max_re for s in c.speeds]
        ax.plot(v, fd, "x", color=colour, ms=9, mew=1.8)
        ax.plot(v, fit, "o", mfc="none", mec=colour, ms=11, mew=1.5)
        for lo, hi in c.stable_ranges:
            ax.axvspan(lo, hi if hi is not None else curve["speed"][-1], color=colour, alpha=0.06)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.plot([], [], "kx", ms=9, mew=1.8, label="MuJoCo FD linearisation")
    ax.plot([], [], "ko", mfc="none", ms=11, mew=1.5, label="fitted to MuJoCo rollout")
    ax.set_xlabel("speed v (m/s)")
    ax.set_ylabel("largest Re(s) (1/s)")
    ax.set_title(title or "max Re: theory (lines), MuJoCo (markers); shaded = linear stable range")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def plot_steer_torque(check: Any, ax: Axes | None = None) -> Axes:
    """Roll and steer under the pulse: linear (dashed) and MuJoCo (solid), in mrad.

    Parameters
    ----------
    check : compare.steer_torque.SteerTorqueCheck
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure's when ``None``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(8, 4.5)).add_subplot()
    for ch, colour in (("roll", "k"), ("steer", "tab:orange")):
        ax.plot(
            check.t,
            1e3 * check.mujoco[ch],
            "-",
            color=colour,
            lw=2.2,
            alpha=0.6,
            label=f"{ch} MuJoCo ({check.profile})",
        )
        ax.plot(
            check.t,
            1e3 * check.linear[ch],
            "--",
            color=colour,
            lw=1.2,
            label=f"{ch} linear (max diff {100 * check.relative_difference(ch):.2f} % of peak)",
        )
    ax.axvspan(
        0.0, check.width, color="tab:grey", alpha=0.15, label=f"T_delta = {check.amplitude:g} N m"
    )
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("angle (mrad)")
    ax.set_title(
        f"{check.amplitude:g} N m steer-torque pulse for {check.width:g} s at {check.speed:g} m/s"
    )
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def plot_steer_torque_difference(check: Any, ax: Axes | None = None) -> Axes:
    """MuJoCo minus linear response of roll and steer under the pulse (mrad).

    Parameters
    ----------
    check : compare.steer_torque.SteerTorqueCheck
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure's when ``None``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(8, 3)).add_subplot()
    for ch, colour in (("roll", "k"), ("steer", "tab:orange")):
        diff = check.mujoco[ch] - check.linear[ch]
        ax.plot(check.t, 1e3 * diff, "-", color=colour, lw=1.0, label=f"{ch}: MuJoCo - linear")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("difference (mrad)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


# ----------------------------------------------------------- the commands' figures


def _figure(nrows: int = 1, height: float = 4.0, width: float = 7.5, dpi: float | None = None):
    """A new figure (no pyplot, no backend change) with ``nrows`` axes in one column.

    Parameters
    ----------
    nrows : int
        Number of axes.
    height : float
        Height of each axes' row (inches).
    width : float
        Figure width (inches).
    dpi : float, optional
        Dots per inch (Matplotlib's default where ``None``).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height * nrows), dpi=dpi)
    axes = fig.subplots(nrows, 1, squeeze=False)
    return fig, list(axes[:, 0])


def study_figure(report):
    """The figure of one section V / Appendix B study report (``--plot``).

    Parameters
    ----------
    report : SteadyTurningReport, ResponseReport, SidewindReport, TricycleReport,
             SideForcesReport or LeanSteerReport
        From :mod:`design.studies` (a misalignment report has no figure).

    Returns
    -------
    matplotlib.figure.Figure
        Laid out (``tight_layout``), not saved.
    """
    from whipple.design import studies as s
    from whipple.pictures import steady_plots as sp

    if isinstance(report, s.SteadyTurningReport):
        fig, (ax,) = _figure()
        sp.plot_steady_turning(report.speeds, report.turning, report.det_k_zeros["speeds"], ax=ax)
    elif isinstance(report, s.ResponseReport):
        fig, (ax,) = _figure()
        sp.plot_moment_response(report.response, ax=ax)
    elif isinstance(report, s.SidewindReport):
        fig, (ax,) = _figure(height=5.0)
        sp.plot_fixed_lines(
            report.fixed_lines, {"front": report.front_point, "rear": report.rear_point}, ax=ax
        )
    elif isinstance(report, s.TricycleReport):
        fig, (a1, a2) = _figure(2)
        sp.plot_tricycle_roots(report.speeds, report.tricycle.eigenvalues, ax=a1)
        sp.plot_tricycle_torque(report.t, report.psi, report.moments, ax=a2)
    elif isinstance(report, s.SideForcesReport):
        fig, (a1, a2) = _figure(2)
        r = report.transient.response
        sp.plot_side_forces(report.speeds, report.forces, report.steer, ax=a1)
        sp.plot_side_force_history(r.history.t, r.history.forces, ax=a2)
        a2.set_title(
            f"Transient: constant {report.moment_name} = {r.magnitude:g} N m at {r.speed:g} m/s"
        )
    elif isinstance(report, s.LeanSteerReport):
        fig, (ax,) = _figure()
        sp.plot_lean_steer_gains(report.speeds, report.stable_gains, report.gain, ax=ax)
    else:
        raise TypeError(f"no study figure for {type(report).__name__}")
    fig.tight_layout()
    return fig


def sensitivity_figure(rows: list[SensitivityRow], title: str = ""):
    """The bar chart of ``whipple design sensitivity --plot``: elasticities per parameter.

    Parameters
    ----------
    rows : list of SensitivityRow
        From :func:`design.sensitivity.sensitivity_table`.
    title : str

    Returns
    -------
    matplotlib.figure.Figure
        Laid out (``tight_layout``), not saved.
    """
    fig, (ax,) = _figure(height=max(4.0, 0.27 * len(rows) + 1.5), width=7.0, dpi=110)
    plot_sensitivity(ax, rows, title=title)
    fig.tight_layout()
    return fig


def mujoco_check_figures(checks: dict[str, Any], steer_torque: Any) -> dict[str, Any]:
    """The three figures of ``whipple design mujoco-check`` (no pyplot), by file name.

    Parameters
    ----------
    checks : dict of str to DesignCheck
        :func:`whipple.compare.design_check.run_all`'s ``checks`` (keys ``benchmark``,
        ``benchmark_widened``, ``gyro_free_stable``, ``negative_trail_stable``).
    steer_torque : SteerTorqueCheck
        Its ``steer_torque``.

    Returns
    -------
    dict of str to matplotlib.figure.Figure
        ``mujoco_widened.png``, ``mujoco_special.png``, ``mujoco_steer_torque.png``, laid
        out, not saved.
    """
    from matplotlib.figure import Figure

    figures = {}
    fig, (ax,) = _figure(height=5.0, width=8.0)
    plot_max_re([checks["benchmark"], checks["benchmark_widened"]], ax=ax)
    ax.set_yscale("symlog", linthresh=0.1)
    ax.set_xlim(0.5, 10.0)
    fig.tight_layout()
    figures["mujoco_widened.png"] = fig
    fig, (ax,) = _figure(height=5.0, width=8.0)
    plot_max_re(
        [checks["gyro_free_stable"], checks["negative_trail_stable"]],
        ax=ax,
        title="special designs: max Re, theory (lines) and MuJoCo (markers)",
    )
    ax.set_yscale("symlog", linthresh=0.1)
    fig.tight_layout()
    figures["mujoco_special.png"] = fig
    fig = Figure(figsize=(8, 6.5))
    ax, ax_d = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2.2, 1]})
    plot_steer_torque(steer_torque, ax=ax)
    plot_steer_torque_difference(steer_torque, ax=ax_d)
    ax.set_xlabel("")
    fig.tight_layout()
    figures["mujoco_steer_torque.png"] = fig
    return figures
