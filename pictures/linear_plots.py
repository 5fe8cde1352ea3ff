"""Plots of the linear theory; every function draws on a Matplotlib ``ax`` (given or new).

Eigenvalues against speed (:func:`plot_eigenvalues`, the assignment's figure b)
    Real parts solid, imaginary parts dashed, one colour per mode. The eigenvalue axis is
    chosen from the data (:func:`data_ylim`) unless given. Every label lies outside the
    plotting area, so no curve crosses one: the critical speeds are written above the top
    edge at their speed, the legend stands to the right.

Mode-name switches
    Where the number of real eigenvalues changes (two real roots meet and leave as a
    complex pair: the bifurcation, 0.684 m/s for the benchmark), the names of the columns
    change their meaning (two real "weave" branches become one oscillatory weave). The
    curves of the columns that change are broken there: a short gap in the line and an
    open marker at the double root, with the speed written above the plot
    (:func:`real_root_breaks` finds the speeds). A vertical line would look like a jump
    of the eigenvalues, which are continuous.

Root locus (:func:`plot_locus`)
    The eigenvalues in the complex plane, each one a point coloured by its speed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from whipple.linear.eigen import MODE_NAMES, structure
from whipple.linear.stability import StabilitySummary

__all__ = [
    "MODE_COLOURS",
    "MODE_MARKERS",
    "real_root_breaks",
    "data_ylim",
    "plot_eigenvalues",
    "plot_eigenvalue_figure",
    "plot_locus",
]

MODE_COLOURS = {"weave": "tab:blue", "capsize": "tab:red", "castor": "tab:green"}
MODE_MARKERS = {"weave": "o", "capsize": "s", "castor": "^"}

#: Half-width of the gap drawn at a mode-name switch, as a fraction of the speed range.
BREAK_GAP = 0.008


def _coefficients(p):
    from whipple.linear.polynomial import StabilityCoefficients, coefficients

    return p if isinstance(p, StabilityCoefficients) else coefficients(p)


def real_root_breaks(p, vmin: float, vmax: float, n: int = 2001) -> np.ndarray:
    """Speeds in ``[vmin, vmax]`` where the number of real eigenvalues changes.

    Found on a grid of ``n`` speeds from the signs of the quartic's discriminant
    (:func:`linear.eigen.structure`) and bisected to the resolution of a double.

    Parameters
    ----------
    p : ParameterSet, mapping or StabilityCoefficients
    vmin, vmax : float
        Speed range (m/s).
    n : int
        Grid size.

    Returns
    -------
    ndarray of float
        Ascending speeds (m/s); for the benchmark in 0-10 m/s one, the bifurcation
        speed 0.684283 m/s (Meijaard et al. 2007).
    """
    coef = _coefficients(p)
    grid = np.linspace(float(vmin), float(vmax), int(n))
    s = structure(coef.quartic(grid))
    idx = np.flatnonzero(s[:-1] != s[1:])
    lo, hi, s_lo = grid[idx], grid[idx + 1], s[idx]
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        same = structure(coef.quartic(mid)) == s_lo
        lo = np.where(same, mid, lo)
        hi = np.where(same, hi, mid)
    return 0.5 * (lo + hi)


def _sample_breaks(speeds: np.ndarray, lam: np.ndarray) -> np.ndarray:
    nreal = np.sum(lam.imag == 0, axis=-1)
    k = np.flatnonzero(nreal[:-1] != nreal[1:])
    return 0.5 * (speeds[k] + speeds[k + 1])


def data_ylim(speeds: np.ndarray, eigenvalues: np.ndarray) -> tuple[float, float]:
    """Eigenvalue axis limits chosen from the curves (1/s).

    The limits hold every weave and capsize value (real parts and ``|Im|``), zero, and the
    castor root at the lowest speed, with 6 % margins. The castor curve is held whole
    when that widens the range by at most half of it; otherwise it leaves the plot (it
    falls like ``-v`` and would flatten the others) and the legend says how far it goes.

    Parameters
    ----------
    speeds : ndarray, shape (n,)
        Forward speeds (m/s).
    eigenvalues : ndarray of complex, shape (n, 4)
        Eigenvalues (1/s), columns as :data:`linear.eigen.MODE_NAMES`.
    """
    lam = np.asarray(eigenvalues)
    speeds = np.asarray(speeds, dtype=float)
    core = np.concatenate(
        [
            lam[:, :3].real.ravel(),
            np.abs(lam[:, :3].imag).ravel(),
            [0.0],
            lam[np.argmin(speeds), 3:].real,
        ]
    )
    core = core[np.isfinite(core)]
    lo, hi = float(core.min()), float(core.max())
    span = max(hi - lo, 1e-3)
    rest = np.concatenate([lam[:, 3].real, np.abs(lam[:, 3].imag)])
    rest = rest[np.isfinite(rest)]
    if rest.size and rest.min() >= lo - 0.5 * span and rest.max() <= hi + 0.5 * span:
        lo, hi = min(lo, float(rest.min())), max(hi, float(rest.max()))
        span = hi - lo
    return lo - 0.06 * span, hi + 0.06 * span


def _labels_above(ax, items: Sequence[tuple[float, str, str]], fontsize: float = 8) -> int:
    """Write ``(x, text, colour)`` labels above the top edge of ``ax``; return the rows."""
    from matplotlib.transforms import blended_transform_factory

    tr = blended_transform_factory(ax.transData, ax.transAxes)
    x0, x1 = ax.get_xlim()
    width_in = ax.figure.get_size_inches()[0] * ax.get_position().width
    rows_end: list[float] = []
    for x, text, colour in sorted(items):
        f = (x - x0) / (x1 - x0)
        half = 0.5 * len(text) * 0.55 * fontsize / 72.0 / max(width_in, 1e-3)
        row = next((i for i, end in enumerate(rows_end) if f - half > end + 0.01), None)
        if row is None:
            rows_end.append(f + half)
            row = len(rows_end) - 1
        else:
            rows_end[row] = f + half
        ax.text(
            x,
            1.0,
            text,
            transform=tr,
            ha="center",
            va="bottom",
            fontsize=fontsize,
            color=colour,
            gid="speed_label",
        ).set_y(1.0 + 0.012 + 0.055 * row)
        ax.plot([x, x], [1.0, 1.012], color=colour, lw=1.0, transform=tr, clip_on=False)
    return len(rows_end)


def plot_eigenvalues(
    ax,
    speeds: np.ndarray,
    eigenvalues: np.ndarray,
    stability: StabilitySummary | None = None,
    title: str | None = None,
    ylim: tuple[float, float] | None = None,
    breaks: Sequence[float] | None = None,
    legend: bool = True,
):
    """Draw the assignment's figure (b): eigenvalues against speed.

    Real parts solid, imaginary parts dashed (one colour per mode, an imaginary part only
    where it is not zero), the self-stable band shaded, the weave and capsize speeds
    marked, and the mode-name switches drawn as breaks (module docstring).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes to draw on.
    speeds : ndarray, shape (n,)
        Forward speeds (m/s), ascending.
    eigenvalues : ndarray of complex, shape (n, 4)
        Eigenvalues (1/s), columns as :data:`linear.eigen.MODE_NAMES`.
    stability : StabilitySummary, optional
        For the stable band, the critical speeds and the exact bifurcation speeds.
    title : str, optional
    ylim : (float, float), optional
        Limits of the eigenvalue axis (1/s); default :func:`data_ylim`.
    breaks : sequence of float, optional
        Speeds (m/s) where the number of real roots changes; default the bifurcation
        speeds of ``stability`` in the range, else estimated between samples.
    legend : bool
        Draw the legend (to the right of the axes).

    Returns
    -------
    matplotlib.axes.Axes
    """
    speeds = np.asarray(speeds, dtype=float)
    lam = np.asarray(eigenvalues)
    order = np.argsort(speeds, kind="stable")
    speeds, lam = speeds[order], lam[order]
    vmin, vmax = float(speeds[0]), float(speeds[-1])
    if breaks is None:
        if stability is not None:
            breaks = [b for b in stability.bifurcation_speeds if vmin < b < vmax]
        else:
            breaks = list(_sample_breaks(speeds, lam))
    breaks = [float(b) for b in breaks if vmin <= b <= vmax]
    gap = BREAK_GAP * (vmax - vmin)
    cut = np.zeros(lam.shape, dtype=bool)  # samples left out around a break, per column
    merges: list[tuple[float, float, str]] = []  # (speed, Re of the double root, mode)
    for b in breaks:
        below = np.flatnonzero(speeds < b - gap)
        above = np.flatnonzero(speeds > b + gap)
        if not below.size or not above.size:
            continue
        i, j = below[-1], above[0]
        changed = np.flatnonzero((lam[i].imag == 0) != (lam[j].imag == 0))
        near = np.abs(speeds - b) <= gap
        cut[np.ix_(near, changed)] = True
        side = j if np.any(lam[j, changed].imag != 0) else i
        done: set[int] = set()
        for k in changed:
            if k in done:
                continue
            partner = [
                m
                for m in changed
                if m != k and m not in done and np.isclose(lam[side, m], np.conj(lam[side, k]))
            ]
            pair = [k, partner[0]] if partner else [k]
            done.update(pair)
            mean = lam[:, pair].real.mean(axis=1)
            merges.append((b, float(np.interp(b, speeds, mean)), MODE_NAMES[k]))
    y_lo, y_hi = data_ylim(speeds, lam) if ylim is None else ylim
    seen: set[str] = set()
    for k, name in enumerate(MODE_NAMES):
        colour = MODE_COLOURS[name]
        re = np.where(cut[:, k], np.nan, lam[:, k].real)
        label = None if name in seen else f"{name} (Re)"
        col = lam[:, k].real
        if label and (np.nanmin(col) < y_lo or np.nanmax(col) > y_hi):
            i = int(np.nanargmax(np.abs(col)))
            label = f"{name} (Re) leaves the plot: {col[i]:.1f} at {speeds[i]:g} m/s"
        ax.plot(speeds, re, "-", color=colour, lw=1.8, label=label, gid=f"re_{k}")
        seen.add(name)
    for k, name, text in ((0, "weave", "weave |Im|"), (2, "capsize", "capsize-castor |Im|")):
        im = np.abs(lam[:, k].imag)
        if not np.any(im > 0):
            continue
        im = np.where((im > 0) & ~cut[:, k], im, np.nan)
        ax.plot(speeds, im, "--", color=MODE_COLOURS[name], lw=1.4, label=text, gid=f"im_{k}")
    ax.axhline(0.0, color="k", lw=0.8)
    labels: list[tuple[float, str, str]] = []
    if stability is not None:
        first = True
        for lo, hi in stability.stable_ranges:
            lo_c, hi_c = max(lo, vmin), vmax if hi is None else min(hi, vmax)
            if hi_c <= lo_c:
                continue
            ax.axvspan(lo_c, hi_c, color="0.88", zorder=0, label="self-stable" if first else None)
            first = False
        marks = (("weave", "w", stability.weave_speed), ("capsize", "c", stability.capsize_speed))
        for name, sub, speed in marks:
            if speed is not None and vmin <= speed <= vmax:
                ax.axvline(speed, color=MODE_COLOURS[name], lw=0.7, ls=":", zorder=1)
                labels.append((speed, f"$v_{sub}$ = {speed:.4f}", MODE_COLOURS[name]))
    for n_b, (b, re, _name) in enumerate(merges):
        kw = {"mfc": "white", "mec": "k", "mew": 1.3, "ms": 7, "zorder": 5}
        lab = "double root: the names switch\n(4 ↔ 2 real roots; line broken)"
        ax.plot([b], [re], "o", label=lab if n_b == 0 else None, gid="break", **kw)
        if any(np.any(lam[:, k].imag != 0) for k in range(4)):
            ax.plot([b], [0.0], "o", gid="break_im", **kw)
    for b in sorted({m[0] for m in merges}):
        labels.append((b, f"$v_b$ = {b:.4f}", "k"))
    ax.set_xlim(vmin, vmax)
    ax.set_ylim(y_lo, y_hi)
    ax.set_xlabel("forward speed v (m/s)")
    ax.set_ylabel("eigenvalue (1/s): Re solid, |Im| dashed")
    rows = _labels_above(ax, labels) if labels else 0
    if title:
        ax.set_title(title, pad=8 + 12 * rows)
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(
            fontsize=8,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            borderaxespad=0.0,
            frameon=False,
        )
    return ax


def _new_axes(ax, figsize=(9.0, 5.0)):
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=120, layout="constrained")
    return fig.add_subplot()


def plot_eigenvalue_figure(
    p,
    speeds: np.ndarray,
    ax=None,
    ylim: tuple[float, float] | None = None,
    title: str | None = None,
):
    """Eigenvalues of one bicycle against speed, with its stability summary.

    Parameters
    ----------
    p : ParameterSet
    speeds : ndarray
        Speeds (m/s).
    ax : matplotlib.axes.Axes, optional
        Default: a new figure (``ax.figure``), constrained layout.
    ylim : (float, float), optional
        Eigenvalue axis (1/s); default chosen from the data.
    title : str, optional
        Default ``Eigenvalues of the <name> bicycle``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    from whipple.linear.eigen import eigenvalues
    from whipple.linear.stability import summary

    ax = _new_axes(ax)
    speeds = np.asarray(speeds, dtype=float)
    lam = eigenvalues(p, speeds)
    breaks = real_root_breaks(p, float(speeds.min()), float(speeds.max()))
    name = getattr(p, "name", "")
    return plot_eigenvalues(
        ax,
        speeds,
        lam,
        summary(p),
        title=title or f"Eigenvalues of the {name} bicycle",
        ylim=ylim,
        breaks=breaks,
    )


def _locus_limits(lam: np.ndarray, xlim, ylim) -> tuple[tuple, tuple]:
    """Axis limits (1/s) of the root locus: those given, else all points with a margin."""
    re_all, im_all = lam.real.ravel(), lam.imag.ravel()
    if xlim is None:
        span = max(np.ptp(re_all), 1e-3)
        xlim = (min(re_all.min(), 0.0) - 0.05 * span, max(re_all.max(), 0.0) + 0.05 * span)
    if ylim is None:
        top = max(np.abs(im_all).max(), 1e-3) * 1.08
        ylim = (-top, top)
    return tuple(xlim), tuple(ylim)


def plot_locus(
    p,
    speeds: np.ndarray,
    ax=None,
    cmap: str = "viridis",
    xlim: tuple[float, float] | None = None,
    ylim: tuple[float, float] | None = None,
    title: str | None = None,
):
    """Root locus: the eigenvalues in the complex plane, coloured by speed.

    One point per eigenvalue and speed (marker by mode: weave circle, capsize square,
    castor triangle), joined by a thin grey line per column; the right half-plane
    (unstable) shaded; the eigenvalues at the weave and capsize speeds (on the imaginary
    axis) ringed. Equal scales on both axes.

    Parameters
    ----------
    p : ParameterSet or mapping
    speeds : ndarray
        Speeds (m/s).
    ax : matplotlib.axes.Axes, optional
        Default: a new figure with a colour bar.
    cmap : str
        Colour map of the speed.
    xlim, ylim : (float, float), optional
        Real and imaginary axis limits (1/s); default all points with a margin.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
        The points are the collections with ``gid`` ``locus_<mode>``; their offsets are
        ``(Re, Im)`` of :func:`linear.eigen.eigenvalues`.
    """
    from matplotlib.colors import Normalize

    from whipple.linear.eigen import eigenvalues
    from whipple.linear.stability import summary

    v = np.sort(np.asarray(speeds, dtype=float))
    lam = eigenvalues(p, v)
    xlim, ylim = _locus_limits(lam, xlim, ylim)
    # A figure of our own is as tall as the data's aspect needs (no blank margin).
    ratio = (ylim[1] - ylim[0]) / (xlim[1] - xlim[0])
    ax = _new_axes(ax, (8.0, float(np.clip(5.0 * ratio + 1.6, 3.5, 9.0))))
    norm = Normalize(float(v.min()), float(v.max()))
    sc = None
    for k in range(lam.shape[1]):
        ax.plot(lam[:, k].real, lam[:, k].imag, "-", color="0.75", lw=0.8, zorder=1)
    cols = {"weave": [0, 1], "capsize": [2], "castor": [3]}
    # Every speed as a small dot (the branch, coloured by speed); at each whole speed a
    # larger marker of the mode's shape, edged in black, so the modes and the speeds along
    # them can be told apart where the dots merge into a line.
    whole = np.arange(np.ceil(v.min()), np.floor(v.max()) + 1.0)
    for name, ks in cols.items():
        z = lam[:, ks].T.ravel()
        sc = ax.scatter(
            z.real,
            z.imag,
            c=np.tile(v, len(ks)),
            cmap=cmap,
            norm=norm,
            s=5,
            marker="o",
            edgecolors="none",
            zorder=3,
            gid=f"locus_{name}",
        )
        if whole.size:
            zw = eigenvalues(p, whole)[:, ks].T.ravel()
            ax.scatter(
                zw.real,
                zw.imag,
                c=np.tile(whole, len(ks)),
                cmap=cmap,
                norm=norm,
                s=42,
                marker=MODE_MARKERS[name],
                edgecolors="k",
                linewidths=0.6,
                zorder=3.5,
                label=f"{name} (markers at whole m/s)",
            )
        end = lam[-1, ks[0]]  # the branch's name at its highest speed
        ax.annotate(
            name,
            (end.real, abs(end.imag)),
            xytext=(4, 4),
            textcoords="offset points",
            fontsize=8,
            color="0.2",
            zorder=5,
        )
    st = summary(p)
    for name, speed in (("weave", st.weave_speed), ("capsize", st.capsize_speed)):
        if speed is None or not v.min() <= speed <= v.max():
            continue
        z = eigenvalues(p, speed)[0]
        pick = z[:2] if name == "weave" else z[2:3]
        ax.plot(
            pick.real,
            pick.imag,
            "o",
            mfc="none",
            mec=MODE_COLOURS[name],
            ms=11,
            mew=1.5,
            zorder=4,
            label=f"{name} speed {speed:.3f} m/s",
        )
    for n_b, b in enumerate(real_root_breaks(p, float(v.min()), float(v.max()))):
        z = eigenvalues(p, b)[0]
        d = np.where(np.eye(4, dtype=bool), np.inf, np.abs(z[:, None] - z[None, :]))
        i, j = np.unravel_index(np.argmin(d), d.shape)
        double = 0.5 * (z[i] + z[j])  # the two roots that meet there
        ax.plot(
            [double.real],
            [double.imag],
            "o",
            mfc="white",
            mec="k",
            ms=7,
            mew=1.2,
            zorder=4,
            label=f"double root at v_b = {b:.4f} m/s" if n_b == 0 else None,
            gid="locus_break",
        )
    ax.axvspan(0.0, max(xlim[1], 0.0), color="0.93", zorder=0, label="unstable (Re > 0)")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.axvline(0.0, color="k", lw=0.6)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("Re s (1/s)")
    ax.set_ylabel("Im s (1/s)")
    ax.grid(alpha=0.3)
    ax.set_title(title or f"Root locus of the {getattr(p, 'name', '')} bicycle", fontsize=10)
    leg = ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    for h in leg.legend_handles[:3]:  # the speed colours mean nothing in the legend
        h.set_color("0.35")
    if sc is not None:
        ax.figure.colorbar(sc, ax=ax, label="forward speed v (m/s)", location="bottom", shrink=0.6)
    return ax
