"""Plots of a comparison report; every function draws on a given Matplotlib ``ax``.

The results are passed in and read by attribute only (this room does not import
:mod:`whipple.compare`): a :class:`whipple.compare.pipeline.Comparison` and its
``SpeedResult`` objects (:func:`plot_fitted_over_theory`, :func:`plot_trace_fit`,
:func:`plot_errors`), a :class:`whipple.compare.convergence.ConvergenceStudy`
(:func:`plot_convergence`) and a :class:`whipple.compare.nonlinear.NonlinearStudy`
(:func:`plot_split`, :func:`plot_iftomm`). :func:`whipple.compare.report.write_report`
and :func:`whipple.compare.nonlinear_report.add_to_report` lay the figures out and save
them.
"""

from __future__ import annotations

import numpy as np

from whipple.pictures.linear_plots import MODE_COLOURS, plot_eigenvalues

__all__ = [
    "figure_sweep_errors",
    "plot_fitted_over_theory",
    "plot_trace_fit",
    "plot_errors",
    "ERROR_OFFSETS",
    "plot_convergence",
    "plot_split",
    "plot_iftomm",
]


def plot_fitted_over_theory(ax, comparison, speeds: np.ndarray, lam: np.ndarray):
    """Linear eigenvalues against speed with the fitted points overlaid.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    comparison : compare.pipeline.Comparison
    speeds : ndarray
        Dense speeds for the theory curves (m/s).
    lam : ndarray of complex, shape (n, 4)
        Linear eigenvalues at ``speeds`` (1/s).
    """
    plot_eigenvalues(
        ax,
        speeds,
        lam,
        comparison.theory,
        title=f"{comparison.bike.name}: linear theory (lines) and MuJoCo fits (markers)\n"
        f"profile {comparison.profile}",
    )
    for s in comparison.speeds:
        for m in s.modes:
            if m.varpro is None:
                continue
            c = MODE_COLOURS[m.name]
            ax.plot(s.speed, m.varpro.real, "o", mfc="none", mec=c, ms=7, mew=1.5)
            if m.varpro.imag:
                ax.plot(s.speed, abs(m.varpro.imag), "s", mfc="none", mec=c, ms=7, mew=1.5)
    ax.plot([], [], "ko", mfc="none", label="fit Re")
    ax.plot([], [], "ks", mfc="none", label="fit |Im|")
    _legend(ax, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    return ax


def _legend(ax, **kwargs) -> None:
    """A legend where the axes have labelled artists (none: no legend, no warning).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    **kwargs
        Keywords of :meth:`matplotlib.axes.Axes.legend`.
    """
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kwargs)


def _window_ylim(values: list[np.ndarray], margin: float = 0.08) -> tuple[float, float]:
    v = np.concatenate([np.asarray(x, dtype=float).ravel() for x in values])
    v = v[np.isfinite(v)]
    if not v.size:
        return -1.0, 1.0
    lo, hi = float(v.min()), float(v.max())
    span = hi - lo if hi > lo else max(abs(hi), 1e-12)
    return lo - margin * span, hi + margin * span


#: Room above the traces of :func:`plot_trace_fit` for the legend, as a fraction of the
#: data's range (dimensionless).
LEGEND_ROOM = 0.45


def plot_trace_fit(ax_trace, ax_resid, result):
    """One rollout's roll and steer with the fitted curve (top) and the residual (bottom).

    The fit window is shaded and named in the legend (``fit window t0-t1 s``); both
    panels are scaled to what lies inside it (the run, the fit and the residual there),
    so a rollout that falls over after the window does not flatten the fitted part. A
    run that leaves the scale outside the window says so in the legend.

    Parameters
    ----------
    ax_trace, ax_resid : matplotlib.axes.Axes
    result : compare.pipeline.SpeedResult
        Uses ``traces`` (``t``, ``roll``, ``steer``), ``fit_curves`` (``t``, ``y``),
        ``window``, ``speed`` and ``refused``.

    Returns
    -------
    (matplotlib.axes.Axes, matplotlib.axes.Axes)
    """
    tr = result.traces
    t = np.asarray(tr["t"], dtype=float)
    lines = [
        ax_trace.plot(t, tr["roll"], color="k", lw=1.0, label="roll")[0],
        ax_trace.plot(t, tr["steer"], color="tab:orange", lw=1.0, label="steer")[0],
    ]
    window = getattr(result, "window", None)
    if window is not None:
        lab = f"fit window {window[0]:.2f}-{window[1]:.2f} s"
        for ax in (ax_trace, ax_resid):
            ax.axvspan(*window, color="0.9", zorder=0, label=lab)
            lab = None
        inside = (t >= window[0]) & (t <= window[1])
    else:
        inside = np.ones(t.shape, dtype=bool)
    shown = [np.asarray(tr["roll"])[inside], np.asarray(tr["steer"])[inside]]
    if result.fit_curves:
        tf, y = result.fit_curves["t"], result.fit_curves["y"]
        ax_trace.plot(tf, y[0], "--", color="tab:blue", lw=1.2, label="fit")
        ax_trace.plot(tf, y[1], "--", color="tab:blue", lw=1.2)
        sel = np.clip(np.searchsorted(t, tf), 0, t.size - 1)
        r0, r1 = np.asarray(tr["roll"])[sel] - y[0], np.asarray(tr["steer"])[sel] - y[1]
        ax_resid.plot(tf, r0, color="k", lw=0.8, label="roll")
        ax_resid.plot(tf, r1, color="tab:orange", lw=0.8, label="steer")
        shown += [y[0], y[1]]
        ax_resid.set_ylim(*_window_ylim([r0, r1]))
    lo, hi = _window_ylim(shown)
    # A band above the data for the legend (LEGEND_ROOM of the data's range), so that it
    # never covers a trace (it sat on the 3 m/s run). A run that leaves the scale upwards
    # after the window is not drawn above ``hi`` (it crossed the band, under the legend,
    # in the 3 m/s run that falls after its window); the legend says where it goes.
    ax_trace.set_ylim(lo, hi + LEGEND_ROOM * (hi - lo))
    for line, key in zip(lines, ("roll", "steer"), strict=True):
        y = np.asarray(tr[key], dtype=float)
        line.set_ydata(np.where(y > hi, np.nan, y))
    every = np.concatenate([np.asarray(tr["roll"]), np.asarray(tr["steer"])])
    if every.size and (every.min() < lo or every.max() > hi):
        ax_trace.plot([], [], " ", label=f"(off scale: to {every[np.argmax(np.abs(every))]:.2g})")
    ax_trace.set_xlim(float(t.min()), float(t.max()))
    # The refusal's first clause only (the whole reason is in the report's table): the
    # full text ran across the neighbouring panels.
    why = None if result.refused is None else str(result.refused).split(":")[0]
    ax_trace.set_title(
        f"v = {result.speed:g} m/s" + ("" if why is None else f" (refused: {why})"),
        fontsize=9,
    )
    ax_trace.set_ylabel("MuJoCo angle (rad)")
    _legend(ax_trace, fontsize=6, loc="upper center", ncol=2, framealpha=0.85, columnspacing=1.0)
    ax_trace.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    ax_resid.set_ylabel("residual (rad)")
    ax_resid.set_xlabel("time (s)")
    ax_resid.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    return ax_trace, ax_resid


#: Sideways offset of each mode's points and gate bars in :func:`plot_errors`, as a
#: fraction of the speed span (at least 1 m/s): each mode's error sits under its own bar.
ERROR_OFFSETS = {"weave": -0.03, "capsize": 0.0, "castor": 0.03}


def plot_errors(ax, comparison):
    """Absolute errors of the fitted eigenvalues against speed, with each one's gate.

    Each mode's points and its gate bar (``tol + rtol |λ|``, in the mode's colour) are
    moved sideways by :data:`ERROR_OFFSETS` of the speed span, so a point is read against
    its own bar only (at 5 m/s the capsize's bar, 2.0e-3 1/s, lay under the castor's
    passing error, 2.2e-3, whose own bar is 3.4e-3).

    Parameters
    ----------
    ax : matplotlib Axes
        Axes to draw on.
    comparison : Comparison
        The comparison.
    """
    speeds = [s.speed for s in comparison.speeds]
    span = max(1.0, (max(speeds) - min(speeds)) if speeds else 1.0)

    def shift(name: str) -> float:
        return ERROR_OFFSETS.get(name, 0.0) * span

    for name, marker in (("weave", "o"), ("capsize", "s"), ("castor", "^")):
        v, re, im = [], [], []
        for s in comparison.speeds:
            m = next((m for m in s.modes if m.name == name), None)
            if m is not None and m.error is not None:
                v.append(s.speed + shift(name))
                re.append(abs(m.error.real))
                im.append(abs(m.error.imag))
        if v:
            c = MODE_COLOURS[name]
            ax.semilogy(v, np.maximum(re, 1e-12), marker, color=c, label=f"{name} |Re err|")
            if any(im):
                ax.semilogy(
                    v, np.maximum(im, 1e-12), marker, color=c, mfc="none", label=f"{name} |Im err|"
                )
    # The gate is tol + rtol |lambda| per eigenvalue: a bar above each compared point (no
    # line at tol alone: a passing castor error sat above it and looked like a failure).
    rtol = float(getattr(comparison, "rtol", 0.0) or 0.0)
    first = True
    for s in comparison.speeds:
        for m in s.modes:
            if m.error is None:
                continue
            bound = comparison.tolerance + rtol * abs(m.linear)
            lab = "gate tol + rtol |λ|\n(bar over each point)" if first else None
            ax.plot([s.speed + shift(m.name)], [bound], "_", color=MODE_COLOURS.get(m.name, "r"),
                    ms=10, mew=1.5, label=lab, gid=f"gate-{m.name}")  # fmt: skip
            first = False
    n_ok = sum(bool(getattr(s, "passed", False)) for s in comparison.speeds)
    ax.set_title(
        f"Fitted minus linear eigenvalues: {n_ok} of {len(comparison.speeds)} speeds "
        "within the gate",
        fontsize=9,
    )
    ax.set_xlabel("speed (m/s)")
    ax.set_ylabel("|fit - linear| (1/s)")
    # Outside the axes, to the right: inside, it covered the 5 m/s capsize point.
    _legend(ax, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    ax.grid(alpha=0.3, which="both")
    return ax


def plot_convergence(ax_amp, ax_tau, study):
    """Fitted-weave errors against perturbation size (left) and friction time constant.

    Parameters
    ----------
    ax_amp, ax_tau : matplotlib.axes.Axes
    study : compare.convergence.ConvergenceStudy
    """
    e = study.amplitude_errors
    ax_amp.loglog(study.peaks, np.abs(e.real), "o-", color="tab:blue", label="|Re error|")
    ax_amp.loglog(
        study.peaks, np.abs(e.imag), "s--", color="tab:blue", mfc="none", label="|Im error|"
    )
    ref = np.abs(e.imag[-1]) * (study.peaks / study.peaks[-1]) ** 2
    ax_amp.loglog(study.peaks, ref, ":", color="0.5", label="∝ amplitude²")
    from matplotlib.ticker import NullFormatter

    ax_amp.xaxis.set_minor_formatter(NullFormatter())
    # One labelled tick per run: the decade ticks alone left a single label on this axis.
    ax_amp.set_xticks(study.peaks, [f"{x:.2g}" for x in study.peaks])
    ax_amp.set_xlabel("largest |roll|, |steer| of the run (rad)")
    ax_amp.set_ylabel("fitted weave − theory (1/s)")
    ax_amp.set_title(f"amplitude, accurate profile, v = {study.speed:g} m/s", fontsize=9)
    _legend(ax_amp, fontsize=7)
    ax_amp.grid(alpha=0.3, which="both")
    t = study.taus * 1e3
    ax_tau.plot(t, study.tau_errors.real, "o", color="tab:blue", label="Re error")
    ax_tau.plot(t, study.tau_errors.imag, "s", color="tab:blue", mfc="none", label="Im error")
    x0 = study.extrapolated_error
    ax_tau.plot(
        [0], [x0.real], "*", color="tab:red", ms=10, label=f"τ→0: {x0.real:+.1e}, {x0.imag:+.1e}i"
    )
    ax_tau.plot([0], [x0.imag], "*", color="tab:red", ms=10, mfc="none")
    ax_tau.axhline(0.0, color="k", lw=0.8)
    ax_tau.set_xlim(left=-0.02 * t.max())
    ax_tau.set_xlabel("friction time constant τ = 2 dt (ms)")
    ax_tau.set_ylabel("fitted weave − theory (1/s)")
    ax_tau.set_title("contact time constant, Richardson extrapolation to τ = 0", fontsize=9)
    _legend(ax_tau, fontsize=7)
    ax_tau.grid(alpha=0.3)
    return ax_amp, ax_tau


def plot_split(ax, s):
    """|exact − linear| and |MuJoCo − exact| of the weave against amplitude, per speed.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    s : compare.nonlinear.NonlinearStudy
        Uses ``speeds``, ``cases`` (``kind``, ``speed``, ``amplitude``, ``nonlinearity``,
        ``softness``, ``linear``), ``tolerance``, ``rtol``, ``gate`` and ``profile``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    colours = ["C0", "C1", "C2", "C3", "C4"]
    for i, v in enumerate(s.speeds):
        cs = [c for c in s.cases if c.kind == "kick" and c.speed == v]
        col = colours[i % len(colours)]
        a = np.array([c.amplitude for c in cs])
        nl = np.array([np.nan if c.nonlinearity is None else abs(c.nonlinearity) for c in cs])
        so = np.array([np.nan if c.softness is None else abs(c.softness) for c in cs])
        ax.loglog(a, nl, "o-", color=col, label=f"{v:g} m/s: exact − linear")
        ax.loglog(a, so, "s--", color=col, mfc="none", label=f"{v:g} m/s: MuJoCo − exact")
        bound = s.tolerance + s.rtol * abs(cs[0].linear)
        ax.axhline(bound, color=col, lw=0.6, ls=":")
        if s.gate.get(v):
            ax.axvline(s.gate[v], color=col, lw=0.6, ls=":")
    ax.set_xlabel("amplitude: largest |roll|, |steer| in the fit window (rad)")
    ax.set_ylabel("|weave difference| (1/s)")
    ax.set_title(f"nonlinearity vs contact softness ({s.profile}); dotted: gate")
    _legend(ax, fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_iftomm(axes, s, error_axes=None):
    """Roll and steer (rad) of the exact model and MuJoCo in each IFToMM case, one per axes.

    The exact model is drawn thick and light, MuJoCo thin, dashed and dark on top, so
    both show where they coincide; ``error_axes`` get MuJoCo minus exact.

    Parameters
    ----------
    axes : sequence of matplotlib.axes.Axes
        One per ``iftomm`` case of ``s`` (extra axes are left empty).
    s : compare.nonlinear.NonlinearStudy
        Uses ``cases`` (``kind``, ``traces``, ``label``, ``speed``, ``kick``).
    error_axes : sequence of matplotlib.axes.Axes, optional
        One per case, below ``axes``: MuJoCo minus the exact model (rad) at the exact
        model's record times.

    Returns
    -------
    sequence of matplotlib.axes.Axes
        ``axes``.
    """
    ift = [c for c in s.cases if c.kind == "iftomm"]
    errs = list(error_axes) if error_axes is not None else [None] * len(ift)
    for ax, eax, c in zip(axes, errs, ift, strict=False):
        ex, mj = c.traces["exact"], c.traces["mujoco"]
        for q, light, dark in (("roll", "C0", "navy"), ("steer", "C1", "saddlebrown")):
            ax.plot(ex["t"], ex[q], "-", color=light, lw=3.0, alpha=0.45, label=f"{q} (exact)")
            ax.plot(mj["t"], mj[q], "--", color=dark, lw=1.0, label=f"{q} (MuJoCo)", zorder=3)
            if eax is not None:
                t = np.asarray(ex["t"])
                keep = t <= np.asarray(mj["t"])[-1]  # up to the earlier end
                diff = np.interp(t[keep], mj["t"], mj[q]) - np.asarray(ex[q])[keep]
                eax.plot(t[keep], diff, color=dark, lw=1.0, label=q)
        ax.set_title(f"{c.label}: {c.speed:g} m/s, {c.kick:g} rad/s")
        ax.set_ylabel("rad")
        _legend(ax, fontsize=7, ncol=2)
        ax.grid(True, alpha=0.3)
        if eax is None:
            ax.set_xlabel("t (s)")
        else:
            eax.set_xlabel("t (s)")
            eax.set_ylabel("MuJoCo − exact (rad)", fontsize=8)
            eax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
            _legend(eax, fontsize=7)
            eax.grid(True, alpha=0.3)
    return axes


def figure_sweep_errors(features, err, speed, corr, units):
    """The sweep report's figure: the normalised weave error against the top parameters.

    Parameters
    ----------
    features : mapping of str to ndarray
        Each design parameter's value per row (in its unit, ``units``).
    err : ndarray
        Weave error of each row divided by the median at its speed (dimensionless).
    speed : ndarray
        Forward speed of each row (m/s), the colour.
    corr : sequence of (str, float)
        The parameters to plot with their Spearman rank correlation (dimensionless).
    units : mapping of str to str
        Unit of each parameter, for the axis labels.

    Returns
    -------
    matplotlib.figure.Figure
        Laid out (``constrained``), not saved.
    """
    import math

    from matplotlib.figure import Figure

    n = max(len(corr), 1)
    cols = min(3, n)
    nrows = math.ceil(n / cols)
    fig = Figure(figsize=(4.2 * cols, 3.4 * nrows), layout="constrained")
    axes = fig.subplots(nrows, cols, squeeze=False)
    sc = None
    for ax, (k, rho) in zip(axes.flat, corr, strict=False):
        sc = ax.scatter(features[k], err, c=speed, s=8, cmap="viridis")
        ax.set_yscale("log")
        ax.set_xlabel(f"{k} ({units.get(k, '1/s')})")
        ax.set_ylabel("weave error / median at its speed")
        ax.set_title(f"ρ = {rho:+.2f}", fontsize=9)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(corr) :]:
        ax.set_visible(False)
    if sc is not None:
        fig.colorbar(sc, ax=axes, label="speed (m/s)", shrink=0.8)
    return fig
