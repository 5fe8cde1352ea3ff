"""Plots of the design studies; every function draws on a given Matplotlib ``ax``."""

from __future__ import annotations

import numpy as np

from .optimise import Step
from .sensitivity import SensitivityRow

__all__ = [
    "plot_sensitivity",
    "plot_history",
    "plot_high_speed",
    "sensitivity_figure",
    "study_figure",
]


def plot_sensitivity(ax, rows: list[SensitivityRow], elasticity: bool = True, title: str = ""):
    """Horizontal bars: effect of each parameter on the low end, high end and width.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    rows : list of SensitivityRow
        From :func:`linear.sensitivity.sensitivity` (any level).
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
        From :class:`linear.optimise.OptimisationResult`.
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
        :func:`linear.papadopoulos.high_speed_roots` (1/s).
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
        From :mod:`linear.studies` (a misalignment report has no figure).

    Returns
    -------
    matplotlib.figure.Figure
        Laid out (``tight_layout``), not saved.
    """
    from . import steady_plotting as sp
    from . import studies as s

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
        From :func:`linear.sensitivity.sensitivity_table`.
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
