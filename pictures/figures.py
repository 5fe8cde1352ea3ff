"""Figures of ``whipple render``: mode shapes (task d), eigenmotion stills and the contact
sheet (task e). Each builder returns a :class:`matplotlib.figure.Figure` (constrained
layout, no pyplot); the command saves them.

The amplitude ``a`` of a complete eigenmotion
    The motion drawn is ``Re(a q0 e^{s t})`` with the unit eigenvector ``q0`` (``|q0| = 1``,
    lean ``phi0`` real and positive): ``a`` (rad) is the size of the displayed motion,
    chosen per mode (:data:`pictures.modeshapes.MODE_MAX_ANGLE`) as the largest that keeps
    lean and steer within that angle, the yaw within 0.3 rad and the sideways excursion
    within 1.5 m over the clip. Every figure that prints ``a`` says so in its caption.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "MODES",
    "AMPLITUDE_NOTE",
    "figure_modeshapes",
    "figure_shape_curves",
    "figure_stills",
    "figure_contact_sheet",
    "sheet_label",
]

MODES = ("weave", "capsize", "castor")

#: Caption line explaining ``a``.
AMPLITUDE_NOTE = (
    "a: size of the displayed motion Re(a q0 e^(st)), q0 the unit eigenvector (lean real), "
    "chosen per mode as the largest with lean and steer ≤ {angles}, yaw ≤ 0.3 rad and "
    "sideways excursion ≤ 1.5 m over the clip"
)


def _figure(figsize: tuple[float, float], dpi: float = 100):
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, dpi=dpi, layout="constrained")


def figure_modeshapes(p, speed: float, modes: Sequence[str] = MODES, n_poses: int = 8):
    """Task (d) figure at one speed: one row per mode.

    Columns: eigenvector phasors, rear view (lean), top view (steer), lean and steer
    over one period (or time constant). Poses are coloured dark to light in phase order.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speed : float
        Forward speed (m/s).
    modes : sequence of str
        Modes, one row each.
    n_poses : int
        Poses drawn per mode.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from whipple.pictures import draw as pictures
    from whipple.pictures.modeshapes import mode_shape, phase_poses

    fig = _figure((12.5, 3.0 * len(modes)))
    axes = fig.subplots(len(modes), 4, squeeze=False, width_ratios=[1, 1.3, 1.0, 1.6])
    for row, mode in zip(axes, modes, strict=True):
        shape = mode_shape(p, speed, mode)
        poses = phase_poses(shape, n_poses)
        cols = pictures.pose_colours(n_poses)
        pictures.draw_phasors(row[0], shape)
        pictures.draw_rear_view(row[1], p, poses["phi"], cols)
        pictures.draw_top_view(row[2], p, poses["delta"], cols)
        pictures.draw_pose_traces(row[3], shape, poses)
        s = shape.eigenvalue
        kind = (
            f"period {shape.period:.2f} s, "
            f"{'grows' if s.real > 0 else 'decays'} x e in {shape.time_constant:.2f} s"
            if shape.oscillatory
            else f"{'grows' if s.real > 0 else 'decays'} x e in {shape.time_constant:.3g} s"
        )
        lam = f"{s.real:+.3f} {s.imag:+.3f}i" if shape.oscillatory else f"{s.real:+.3f}"
        note = (
            " (a real root below the bifurcation)"
            if mode == "weave" and not shape.oscillatory
            else ""
        )
        row[0].set_title(f"{mode}{note}: s = {lam} 1/s", fontsize=9, loc="left")
        row[1].set_title("rear view (lean)", fontsize=9)
        row[2].set_title("top view (steer)", fontsize=9)
        row[3].set_title(kind, fontsize=9)
    fig.suptitle(
        f"Mode shapes of the {p.name} bicycle at v = {speed:g} m/s "
        f"(eigenvector |q0| = 1, φ0 real; poses scaled to 0.2 rad)",
        fontsize=11,
    )
    return fig


def figure_shape_curves(p, speeds: np.ndarray, marks: Sequence[float] = ()):
    """Amplitude ratio and phase of the modes against speed.

    The weave curves are broken, with an open marker, where the number of real roots
    changes (:func:`pictures.linear_plots.real_root_breaks`: the bifurcation), since below it
    "weave" names one of two real roots; the phase line is broken where it wraps.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speeds : ndarray
        Forward speeds (m/s).
    marks : sequence of float
        Speeds (m/s) to mark with faint vertical lines.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from whipple.pictures import draw as pictures
    from whipple.pictures.linear_plots import real_root_breaks
    from whipple.pictures.modeshapes import shape_curves

    speeds = np.asarray(speeds, dtype=float)
    breaks = real_root_breaks(p, float(speeds.min()), float(speeds.max()))
    # A sample just above each break, where the weave is the double root (the marker).
    curves = shape_curves(p, np.unique(np.concatenate([speeds, breaks + 1e-9])))
    fig = _figure((11, 4.3))
    a, b = fig.subplots(1, 2)
    pictures.draw_shape_ratio(a, curves, marks, breaks)
    pictures.draw_shape_phase(b, curves, marks, breaks)
    fig.suptitle(
        f"Mode shapes of the {p.name} bicycle: steer relative to lean (grey lines: the "
        "rendered speeds)",
        fontsize=11,
    )
    return fig


def _angles_note() -> str:
    from whipple.pictures.modeshapes import MODE_MAX_ANGLE

    return AMPLITUDE_NOTE.format(
        angles=", ".join(f"{v:g} rad ({k})" for k, v in MODE_MAX_ANGLE.items())
    )


def _eigen_text(shape) -> str:
    s = shape.eigenvalue
    lam = f"{s.real:+.2f} ± {abs(s.imag):.2f}i" if shape.oscillatory else f"{s.real:+.3f}"
    trend = "grows" if s.real > 0 else "decays"
    return f"s = {lam} 1/s ({trend})"


def figure_stills(p, speed: float, rows: list[dict]):
    """Task (e) stills at one speed: one row per mode, frames then the contact paths.

    Each frame shows the MuJoCo model placed on the linear eigenmotion with a strobe of
    earlier poses (carried forward with the bicycle, so the sway is seen), the linear
    prediction (green: stick bicycle and contact paths) and the MuJoCo rear-contact
    trail (red line; front contact red dots). The path panel has equal scales.

    Parameters
    ----------
    p : ParameterSet
    speed : float
        m/s.
    rows : list of dict
        Each with ``motion`` (Eigenmotion), ``frames`` (k, h, w, 3), ``index`` (k,) the
        sample of each frame, ``rear`` and ``front`` MuJoCo contact points (n, 3).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from whipple.pictures import draw as pictures

    k = max(len(r["index"]) for r in rows)
    h, w = rows[0]["frames"].shape[1:3]
    cell = 4.2
    fig = _figure((cell * k + 2.4, len(rows) * (cell * h / w + 0.35) + 0.9))
    axes = fig.subplots(len(rows), k + 1, squeeze=False, width_ratios=[1] * k + [0.5])
    for ax_row, r in zip(axes, rows, strict=True):
        m = r["motion"]
        for j, ax in enumerate(ax_row[:-1]):
            if j < len(r["index"]):
                i = r["index"][j]
                title = f"{m.shape.mode}, t = {m.t[i]:.2f} s"
                if j == 0:
                    title = f"{m.shape.mode}: {_eigen_text(m.shape)}; t = {m.t[i]:.2f} s"
                pictures.draw_image(ax, r["frames"][j], title)
            else:
                ax.set_axis_off()
        pictures.draw_paths(ax_row[-1], p, m, r["rear"], r["front"])
        ax_row[-1].set_title(f"contact paths, a = {m.amplitude:.3g} rad", fontsize=8)
    fig.suptitle(
        f"Complete eigenmotions of the {p.name} bicycle at v = {speed:g} m/s: MuJoCo model "
        "placed on the linear eigenmotion (faded: earlier poses, carried forward with the "
        "bicycle); green: linear prediction (stick bicycle, contact paths); red: the MuJoCo "
        "rear-contact trail and front contacts; yellow balls: mass centres; camera moving "
        "forward at v",
        fontsize=9,
        wrap=True,
    )
    fig.text(0.5, 0.0, _angles_note(), ha="center", va="bottom", fontsize=7.5, wrap=True)
    return fig


def sheet_label(shape, info: dict) -> str:
    """Two-line title of a contact-sheet still: mode, speed, time, eigenvalue, size, camera.

    Parameters
    ----------
    shape : ModeShape
        The mode (its eigenvalue).
    info : dict
        From :func:`pictures.render.render_sheet_still`: ``mode``, ``speed`` (m/s), ``t``
        (s), ``lean_deg``, ``steer_deg`` (degrees) and ``view``.

    Returns
    -------
    str
    """
    return (
        f"{info['mode'].upper()}, v = {info['speed']:g} m/s, t = {info['t']:.2f} s: "
        f"{_eigen_text(shape)}\n"
        f"max lean {info['lean_deg']:.0f}°, steer {info['steer_deg']:.0f}°; {info['view']}"
    )


def figure_contact_sheet(p, cells: dict, speeds, modes):
    """One still per speed (rows) and mode (columns), each labelled.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    cells : dict of (float, str) to (ndarray, dict)
        The still of each (speed in m/s, mode) and its label, from
        :func:`pictures.render.render_sheet_still` (a bare ndarray: titled with the
        speed, mode and eigenvalue only).
    speeds : sequence of float
        Speeds of the rows (m/s).
    modes : sequence of str
        Modes of the columns.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from whipple.pictures import draw as pictures
    from whipple.pictures.modeshapes import mode_shape
    from whipple.pictures.render import (
        SHEET_CAPSIZE_CLIP,
        SHEET_MAX_ANGLE,
        SHEET_MAX_LATERAL,
        SHEET_MAX_YAW,
    )

    def split(cell):
        return cell if isinstance(cell, tuple) else (cell, None)

    h, w = split(next(iter(cells.values())))[0].shape[:2]
    cell = 4.0
    fig = _figure((cell * len(modes), len(speeds) * (cell * h / w + 0.45) + 0.9))
    axes = fig.subplots(len(speeds), len(modes), squeeze=False)
    for i, v in enumerate(speeds):
        for j, mode in enumerate(modes):
            shape = mode_shape(p, v, mode)
            image, info = split(cells[(v, mode)])
            title = (
                sheet_label(shape, info) if info else f"v = {v:g} m/s, {mode}: {_eigen_text(shape)}"
            )
            pictures.draw_image(axes[i, j], image, title)
            axes[i, j].title.set_fontsize(7.5)
    angles = ", ".join(f"{np.degrees(a):.0f}° ({k})" for k, a in SHEET_MAX_ANGLE.items())
    fig.suptitle(
        f"Eigenmotions of the {p.name} bicycle, one still per speed and mode, each at its "
        "largest deflection (the start of a decaying mode, the end of a growing one) and "
        "from its own camera. Amplitudes exaggerated for the picture: lean and steer up "
        f"to {angles}, yaw ≤ {SHEET_MAX_YAW:g} rad, drift ≤ {SHEET_MAX_LATERAL:g} m "
        f"(capsize clip ≤ {SHEET_CAPSIZE_CLIP:g} s), beyond the small angles of the linear "
        "theory. Faded: four other poses of the clip (capsize, castor: moved to the "
        "still's contact point; weave: at their own sideways place); red: the MuJoCo "
        "rear-contact track of the whole clip; green: the linear prediction",
        fontsize=9,
        wrap=True,
    )
    return fig
