"""Matplotlib drawings of mode shapes and eigenmotions; every function draws on a given ``ax``.

Views of the displaced bicycle (Meijaard axes, lengths in m)
    * rear view, for the lean: seen from behind, lateral ``y`` (right) horizontal and
      height ``-z`` vertical; the rear-frame plane is drawn from the rear contact point
      through the rear-frame mass centre, with the rear wheel.
    * top view, for the steer: seen from above, lateral ``y`` (right) horizontal and
      forward ``x`` vertical; rear wheel, frame and the front wheel turned by its ground
      steer angle ``delta cos(lambda)``, with the handlebar.

Both views use the same horizontal axis, so a bicycle leaning right and steering right
moves to the right in both.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from whipple.linear.canonical import Params
from whipple.linear.parameters import ParameterSet
from whipple.pictures.linear_plots import MODE_COLOURS

from .modeshapes import DISPLAY_MODES, Eigenmotion, ModeShape, front_contact

__all__ = [
    "pose_colours",
    "draw_rear_view",
    "draw_top_view",
    "draw_phasors",
    "draw_pose_traces",
    "draw_shape_ratio",
    "draw_shape_phase",
    "draw_image",
    "draw_paths",
]


def _values(p: Params) -> dict[str, float]:
    q = p.values if isinstance(p, ParameterSet) else p
    return {k: float(v) for k, v in q.items()}


def pose_colours(n: int, cmap: str = "viridis") -> list:
    """``n`` colours for successive poses (dark first).

    Parameters
    ----------
    n : int
        Number of poses.
    cmap : str
        Matplotlib colour map.
    """
    import matplotlib

    cm = matplotlib.colormaps[cmap]
    return [cm(0.85 * k / max(n - 1, 1)) for k in range(n)]


def draw_rear_view(ax, p: Params, phi: np.ndarray, colours: Sequence | None = None, label=True):
    """Rear view of the bicycle at several lean angles.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    p : ParameterSet or mapping
        For the wheel radius and the rear-frame mass centre.
    phi : ndarray (n,)
        Lean angles (rad, positive to the right).
    colours : sequence, optional
        One colour per pose (default :func:`pose_colours`).
    label : bool
        Label the axes.

    Returns
    -------
    matplotlib.axes.Axes
    """
    q = _values(p)
    phi = np.atleast_1d(np.asarray(phi, dtype=float))
    colours = colours or pose_colours(phi.size)
    h = -q["zB"]
    top = 1.25 * h
    ax.axhline(0.0, color="0.4", lw=1.0)
    ax.plot([0, 0], [0, top], color="0.75", lw=1.0, ls=":")
    for f, col in zip(phi, colours, strict=True):
        s, c = math.sin(f), math.cos(f)
        ax.plot([0, top * s], [0, top * c], color=col, lw=1.8)
        ax.plot([0, 2 * q["rR"] * s], [0, 2 * q["rR"] * c], color=col, lw=4.0, alpha=0.6)
        ax.plot([h * s], [h * c], "o", color=col, ms=5)
    ax.set_aspect("equal")
    ax.set_xlim(-0.75 * top, 0.75 * top)
    ax.set_ylim(-0.05, 1.1 * top)
    if label:
        ax.set_xlabel("y, to the right (m)")
        ax.set_ylabel("height (m)")
    return ax


def draw_top_view(ax, p: Params, delta: np.ndarray, colours: Sequence | None = None, label=True):
    """Top view of the bicycle at several steer angles.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    p : ParameterSet or mapping
        For wheelbase, trail, steer-axis tilt and wheel radii.
    delta : ndarray (n,)
        Steer angles (rad, positive to the right).
    colours : sequence, optional
    label : bool

    Returns
    -------
    matplotlib.axes.Axes
    """
    q = _values(p)
    w, c, lam, rr, rf = q["w"], q["c"], q["lambda"], q["rR"], q["rF"]
    delta = np.atleast_1d(np.asarray(delta, dtype=float))
    colours = colours or pose_colours(delta.size)
    # Rear wheel and frame (fixed).
    ax.plot([0, 0], [-rr, rr], color="0.3", lw=4.0, alpha=0.6)
    head = w + c - rf * math.tan(lam)  # steer axis at hub height (approx.)
    ax.plot([0, 0], [0, head], color="0.3", lw=1.5)
    ax.plot([0, 0], [head, w + 1.4 * rf], color="0.75", lw=1.0, ls=":")
    for d, col in zip(delta, colours, strict=True):
        g = d * math.cos(lam)  # ground steer angle, first order
        # Front hub moves sideways by delta (rF sin(lambda) - c cos(lambda)), first order.
        cy = d * (rf * math.sin(lam) - c * math.cos(lam))
        ex, ey = rf * math.cos(g), rf * math.sin(g)
        ax.plot([cy - ey, cy + ey], [w - ex, w + ex], color=col, lw=4.0, alpha=0.6)
        bx, by = 0.25 * math.sin(g), 0.25 * math.cos(g)
        ax.plot([-by, by], [head + bx, head - bx], color=col, lw=1.8)
    ax.set_aspect("equal")
    ax.set_xlim(-0.6, 0.6)
    ax.set_ylim(-rr - 0.05, w + rf + 0.1)
    if label:
        ax.set_xlabel("y, to the right (m)")
        ax.set_ylabel("x, forward (m)")
    return ax


def draw_phasors(ax, shape: ModeShape):
    """Lean and steer components of the eigenvector as arrows in the complex plane.

    The vector is normalised as in :mod:`pictures.modeshapes` (unit norm, ``phi0`` real);
    the angle between the arrows is the phase of the steer relative to the lean.

    Parameters
    ----------
    ax : matplotlib Axes
        Axes to draw on.
    shape : ModeShape
        The mode shape.

    Returns
    -------
    matplotlib.axes.Axes
    """
    for z, name, col in (
        (shape.phi0, r"$\phi_0$ lean", "k"),
        (shape.delta0, r"$\delta_0$ steer", "tab:orange"),
    ):
        ax.annotate(
            "",
            xy=(z.real, z.imag),
            xytext=(0, 0),
            arrowprops={"arrowstyle": "-|>", "color": col, "lw": 1.6},
        )
        ax.plot([], [], color=col, label=name)
    t = np.linspace(0, 2 * np.pi, 100)
    ax.plot(np.cos(t), np.sin(t), color="0.85", lw=0.8)
    ax.axhline(0, color="0.8", lw=0.6)
    ax.axvline(0, color="0.8", lw=0.6)
    ax.set_aspect("equal")
    ax.set_xlim(-1.1, 1.1)
    ax.set_ylim(-1.1, 1.1)
    ax.set_xticks([-1, 0, 1])
    ax.set_yticks([-1, 0, 1])
    ax.text(
        0.02,
        0.02,
        f"|δ0/φ0| = {shape.ratio:.3g}\nphase {math.degrees(shape.phase):+.0f}°",
        transform=ax.transAxes,
        fontsize=8,
        va="bottom",
    )
    ax.legend(fontsize=7, loc="upper left", frameon=False)
    return ax


def draw_pose_traces(ax, shape: ModeShape, poses: dict[str, np.ndarray], n: int = 200):
    """Lean and steer over one period (oscillatory mode) or one time constant (real mode).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    shape : ModeShape
    poses : dict
        From :func:`pictures.modeshapes.phase_poses` (its markers are drawn).
    n : int
        Samples of the curves.

    Returns
    -------
    matplotlib.axes.Axes
    """
    scale = np.max(np.abs(np.concatenate([poses["phi"], poses["delta"]])))
    big = max(abs(shape.phi0), abs(shape.delta0))
    if shape.oscillatory:
        th = np.linspace(0, 2 * np.pi, n)
        z = np.exp(1j * th) * scale / big
        x = np.degrees(th)
        xp = np.degrees(poses["theta"])
        ax.set_xlabel("phase (deg) over one period")
        ax.set_xticks([0, 90, 180, 270, 360])
    else:
        tt = np.linspace(0, poses["t"][-1] if poses["t"][-1] > 0 else 1.0, n)
        g = np.exp(shape.eigenvalue.real * tt)
        gp = np.exp(shape.eigenvalue.real * poses["t"])
        z = g / np.max(gp) * scale / big
        x, xp = tt, poses["t"]
        ax.set_xlabel("time (s)")
    ax.plot(x, np.degrees((shape.phi0 * z).real), "k-", lw=1.4, label="lean φ")
    ax.plot(
        x, np.degrees((shape.delta0 * z).real), "-", color="tab:orange", lw=1.4, label="steer δ"
    )
    ax.plot(xp, np.degrees(poses["phi"]), "k.", ms=5)
    ax.plot(xp, np.degrees(poses["delta"]), ".", color="tab:orange", ms=5)
    ax.axhline(0, color="0.8", lw=0.6)
    ax.set_ylabel("angle (deg)")
    ax.legend(fontsize=7, loc="best", framealpha=0.8)
    ax.grid(alpha=0.3)
    return ax


def _weave_breaks(ax, v: np.ndarray, y: np.ndarray, breaks: Sequence[float]):
    """The weave curve with gaps at the mode-name switches and open markers there.

    The marker takes the value of the first sample above each break (a sample just above
    it, as :func:`pictures.figures.figure_shape_curves` adds, gives the double root).
    """
    from whipple.pictures.linear_plots import BREAK_GAP

    y = np.array(y, dtype=float)
    gap = BREAK_GAP * float(np.ptp(v)) if v.size > 1 else 0.0
    marks = []
    for b in breaks:
        if not v.min() < b < v.max():
            continue
        near = np.abs(v - b) <= gap
        above = np.flatnonzero(v > b)  # first sample above the break: the double root
        if above.size:
            marks.append((b, y[above[0]]))
        y[near] = np.nan
    for k, (b, yb) in enumerate(marks):
        ax.plot([b], [yb], "o", mfc="white", mec="k", mew=1.2, ms=6, zorder=5, gid="break",
                label="names switch (4 ↔ 2 real roots)" if k == 0 else None)  # fmt: skip
    return y


def _label_breaks(ax, breaks: Sequence[float]) -> None:
    from whipple.pictures.linear_plots import _labels_above

    lo, hi = ax.get_xlim()
    items = [(b, f"$v_b$ = {b:.3f}", "k") for b in breaks if lo < b < hi]
    if items:
        _labels_above(ax, items)


def draw_shape_ratio(ax, curves: dict, marks: Sequence[float] = (), breaks: Sequence[float] = ()):
    """Amplitude ratio ``|delta0 / phi0|`` of each mode against speed (log scale).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    curves : dict
        From :func:`pictures.modeshapes.shape_curves`.
    marks : sequence of float
        Speeds (m/s) to mark with faint vertical lines (the rendered speeds).
    breaks : sequence of float
        Speeds (m/s) where the number of real roots changes
        (:func:`pictures.linear_plots.real_root_breaks`): the weave curve is broken there with
        an open marker, since below it "weave" names one of two real roots.

    Returns
    -------
    matplotlib.axes.Axes
    """
    for name in DISPLAY_MODES:
        c = curves[name]
        y = c["ratio"]
        if name == "weave":
            y = _weave_breaks(ax, c["speed"], y, breaks)
        ax.semilogy(c["speed"], y, color=MODE_COLOURS[name], lw=1.6, label=name, gid=name)
    for v in marks:
        ax.axvline(v, color="0.88", lw=0.8, zorder=0)
    ax.set_xlim(float(curves["weave"]["speed"].min()), float(curves["weave"]["speed"].max()))
    _label_breaks(ax, breaks)
    ax.set_xlabel("forward speed v (m/s)")
    ax.set_ylabel("|δ0 / φ0| (rad/rad)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    return ax


def draw_shape_phase(ax, curves: dict, marks: Sequence[float] = (), breaks: Sequence[float] = ()):
    """Phase ``arg(delta0 / phi0)`` of each mode against speed (deg).

    The real modes are 0 or 180 deg and drawn as points. The weave line is broken where
    the phase wraps between +180 and -180 deg (the same angle: no jump) and at the
    mode-name switches ``breaks`` (open marker, as in :func:`draw_shape_ratio`).

    Parameters
    ----------
    ax : matplotlib Axes
        Axes to draw on.
    curves : dict
        From :func:`pictures.modeshapes.shape_curves`.
    marks : sequence of float
        Speeds (m/s) to mark with faint vertical lines.
    breaks : sequence of float
        Speeds (m/s) where the number of real roots changes (the weave line is broken there).

    Returns
    -------
    matplotlib.axes.Axes
    """
    for name in DISPLAY_MODES:
        c = curves[name]
        ph = np.degrees(c["phase"])
        if name != "weave":  # real modes: 0 or 180 deg; draw as points to avoid jumps
            ax.plot(c["speed"], ph, ".", ms=2, color=MODE_COLOURS[name], label=name)
            continue
        v = c["speed"]
        ph = _weave_breaks(ax, v, ph, breaks)
        wrap = np.flatnonzero(np.abs(np.diff(ph)) > 180.0)
        vv = np.insert(v.astype(float), wrap + 1, np.nan)
        ph = np.insert(ph, wrap + 1, np.nan)
        ax.plot(vv, ph, color=MODE_COLOURS[name], lw=1.6, label=name, gid=name)
    for v in marks:
        ax.axvline(v, color="0.88", lw=0.8, zorder=0)
    ax.set_xlim(float(curves["weave"]["speed"].min()), float(curves["weave"]["speed"].max()))
    _label_breaks(ax, breaks)
    ax.set_yticks([-180, -90, 0, 90, 180])
    ax.set_xlabel("forward speed v (m/s)")
    ax.set_ylabel("phase of steer to lean (deg)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def draw_image(ax, image: np.ndarray, title: str | None = None):
    """Show a rendered frame without axes.

    Parameters
    ----------
    ax : matplotlib Axes
        Axes to draw on.
    image : ndarray, shape (height, width, 3)
        The frame.
    title : str, optional
        Its title.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax.imshow(image, interpolation="nearest")
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=8)
    return ax


def draw_paths(
    ax,
    p: Params,
    motion: Eigenmotion,
    mj_rear: np.ndarray | None = None,
    mj_front: np.ndarray | None = None,
):
    """Top view of the contact paths: linear theory (lines) and MuJoCo model (markers).

    Equal scales on both axes (``set_aspect("equal")``): the path is drawn as it lies on
    the road, not stretched sideways.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    p : ParameterSet or mapping
    motion : Eigenmotion
    mj_rear, mj_front : ndarray (n, 3), optional
        Contact points of the MuJoCo model in MuJoCo axes (m).

    Returns
    -------
    matplotlib.axes.Axes
    """
    xf, yf = front_contact(p, motion)
    ax.plot(motion.y, motion.x, "-", color="tab:green", lw=1.6, label="rear, linear")
    ax.plot(yf, xf, "-", color="yellowgreen", lw=1.2, label="front, linear")
    step = max(1, len(motion) // 15)
    if mj_rear is not None:
        ax.plot(
            -mj_rear[::step, 1],
            mj_rear[::step, 0],
            "o",
            mfc="none",
            color="tab:red",
            ms=4,
            label="MuJoCo",
        )
    if mj_front is not None:
        ax.plot(-mj_front[::step, 1], mj_front[::step, 0], "s", mfc="none", color="tab:red", ms=3)
    ys = np.concatenate([motion.y, yf])
    xs = np.concatenate([motion.x, xf])
    mid = 0.5 * (float(ys.max()) + float(ys.min()))
    half = max(0.6 * float(np.ptp(ys)), 0.3)
    # Equal scales: a sideways metre is as long as a forward metre; the box keeps its
    # size and the data limits widen to fill it. No limit is fixed (that would make
    # Matplotlib ignore it with a warning): invisible corner points set the least range.
    ax.plot([mid - half, mid + half], [float(xs.min()) - 0.2, float(xs.max()) + 0.2], " ")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("y, to the right (m)")
    ax.set_ylabel("x, forward (m)")
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=6, loc="upper left", frameon=False)
    ax.grid(alpha=0.3)
    return ax
