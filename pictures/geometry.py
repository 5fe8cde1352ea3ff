"""Side-view drawing of a bicycle from its parameters (like BicycleParameters' geometry plot).

:func:`plot_geometry` draws, in the ``x``-height plane (Meijaard axes: ``x`` forward,
height ``-z``), from the 25 parameters of Meijaard et al. (2007) only:

* the wheels (radii ``rR``, ``rF``) on the ground, wheelbase ``w`` between the contacts;
* the steer axis through the ground point ``x = w + c``, tilted back from the vertical by
  the head angle complement ``lambda``, and the trail ``c`` on the ground from the front
  contact to it;
* a schematic frame and fork (the fork runs from the front hub square to the steer axis,
  the head tube along it; the frame tubes join the rear hub to the head tube);
* the mass centres (rear frame ``B``, front frame ``H``, wheels ``R``, ``F``; a body of
  zero mass has none and is not drawn) with
  their masses and *inertia ellipses*.

Inertia ellipse
    For each body, the section in the ``x``-``z`` plane of the **uniform solid
    ellipsoid that has the body's mass and principal moments of inertia** (about its
    mass centre), drawn centred on the mass centre. With principal moments ``I1, I2, I3``
    the ellipsoid's semi-axis along principal axis 1 is
    ``a1 = sqrt(5 (I2 + I3 - I1) / (2 m))`` (and cyclically). The ``x``-``z`` block of the
    tensor ``[[Ixx, Ixz], [Ixz, Izz]]`` gives the two in-plane principal axes; ``Iyy``
    is the third. So the ellipse is long where the mass is spread out: the rider and
    frame give a tall ellipse tilted like the rider's back (``IBxz``); a wheel gives a
    circle of radius ``sqrt(5 Iyy / (2 m))``, larger than the wheel because a rim keeps
    its mass at the outside and a solid keeps it inside. A tensor for which some
    ``I2 + I3 - I1`` is not positive has no such ellipsoid and gets no ellipse.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from whipple.linear.canonical import Params
from whipple.linear.parameters import ParameterSet

__all__ = ["BodyEllipse", "inertia_ellipse", "body_ellipses", "plot_geometry"]

_BODY_COLOURS = {"B": "tab:red", "H": "tab:blue", "R": "0.35", "F": "0.35"}
_BODY_NAMES = {"B": "rear frame + rider", "H": "front frame", "R": "rear wheel", "F": "front wheel"}


def _values(p: Params) -> dict[str, float]:
    q = p.values if isinstance(p, ParameterSet) else p
    return {k: float(v) for k, v in q.items()}


@dataclass(frozen=True)
class BodyEllipse:
    """Inertia ellipse of one body in the side view (see the module docstring).

    Attributes
    ----------
    body : str
        ``B``, ``H``, ``R`` or ``F``.
    centre : (float, float)
        Mass centre ``(x, height)`` (m).
    mass : float
        kg.
    semi_axes : (float, float) or None
        Semi-axes (m) along ``direction`` and perpendicular to it; None where the
        tensor has no equivalent uniform ellipsoid.
    angle : float
        Angle of the first semi-axis from the ``x`` axis towards up (rad).
    """

    body: str
    centre: tuple[float, float]
    mass: float
    semi_axes: tuple[float, float] | None
    angle: float


def inertia_ellipse(m: float, ixx: float, iyy: float, izz: float, ixz: float):
    """Semi-axes and angle of the inertia ellipse in the side view.

    Parameters
    ----------
    m : float
        Mass (kg).
    ixx, iyy, izz, ixz : float
        Inertia tensor about the mass centre in Meijaard axes (kg m^2, ``z`` down).

    Returns
    -------
    (tuple of float or None, float)
        ``((a1, a2), angle)``: semi-axis ``a1`` along the in-plane direction at ``angle``
        (rad from ``x`` towards *up*), ``a2`` perpendicular; ``(None, angle)`` without an
        equivalent ellipsoid (also for ``m <= 0``: no mass, no ellipsoid).
    """
    block = np.array([[ixx, ixz], [ixz, izz]])
    vals, vecs = np.linalg.eigh(block)
    i1, i2 = vals
    e1 = vecs[:, 0]  # (x, z) with z down
    angle = math.atan2(-e1[1], e1[0])
    if not m > 0.0:  # a massless body (the skate's front assembly) has no ellipsoid
        return None, angle
    sq = [5.0 * (i2 + iyy - i1) / (2.0 * m), 5.0 * (i1 + iyy - i2) / (2.0 * m)]
    if min(sq) <= 0.0:
        return None, angle
    return (math.sqrt(sq[0]), math.sqrt(sq[1])), angle


def body_ellipses(p: Params) -> list[BodyEllipse]:
    """Inertia ellipses of the bodies ``B``, ``H``, ``R``, ``F`` that have mass.

    A body of zero mass (the front frame and wheels of the skate bicycle, Papadopoulos
    1987 Fig. 3a) has no mass centre (its benchmark coordinates are placeholders), so it
    is left out of the list: neither its mass centre nor an ellipse is drawn.

    Parameters
    ----------
    p : ParameterSet or mapping
        The bicycle.
    """
    q = _values(p)
    out = []
    for body, centre, tensor in (
        ("B", (q["xB"], -q["zB"]), (q["IBxx"], q["IByy"], q["IBzz"], q["IBxz"])),
        ("H", (q["xH"], -q["zH"]), (q["IHxx"], q["IHyy"], q["IHzz"], q["IHxz"])),
        ("R", (0.0, q["rR"]), (q["IRxx"], q["IRyy"], q["IRxx"], 0.0)),
        ("F", (q["w"], q["rF"]), (q["IFxx"], q["IFyy"], q["IFxx"], 0.0)),
    ):
        m = q[f"m{body}"]
        if not m > 0.0:
            continue
        axes, angle = inertia_ellipse(m, *tensor)
        out.append(BodyEllipse(body, centre, m, axes, angle))
    return out


def _com_symbol(ax, x: float, y: float, r: float, colour, gid: str) -> None:
    """The usual mass-centre sign: a circle with alternate black and white quarters."""
    from matplotlib.patches import Circle, Wedge

    for k in range(4):
        ax.add_patch(
            Wedge(
                (x, y),
                r,
                90 * k,
                90 * (k + 1),
                facecolor=colour if k % 2 == 0 else "white",
                edgecolor=colour,
                lw=0.8,
                zorder=6,
            )
        )
    ax.add_patch(Circle((x, y), r, fill=False, edgecolor=colour, lw=0.8, zorder=6, gid=gid))


def plot_geometry(p: Params, ax=None, ellipses: bool = True, title: str | None = None):
    """Side view of the bicycle: wheels, steer axis, trail, frame, mass centres, inertia.

    Parameters
    ----------
    p : ParameterSet or mapping
        Any parameter set (SI, Meijaard symbols).
    ax : matplotlib.axes.Axes, optional
        Default: a new figure (``ax.figure``).
    ellipses : bool
        Draw the inertia ellipses (module docstring).
    title : str, optional
        Default: the bicycle's name and what the ellipses are.

    Returns
    -------
    matplotlib.axes.Axes
        Artists carry ``gid`` for testing: ``rear_wheel``, ``front_wheel`` (circles),
        ``steer_axis`` and ``trail`` (lines), ``ellipse_B`` ... ``ellipse_F``,
        ``com_B`` ... ``com_F`` (none for a body of zero mass).
    """
    from matplotlib.patches import Arc, Circle, Ellipse

    q = _values(p)
    w, c, lam, rr, rf = q["w"], q["c"], q["lambda"], q["rR"], q["rF"]
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(9.0, 6.0), dpi=120, layout="constrained")
        ax = fig.add_subplot()
    up = np.array([-math.sin(lam), math.cos(lam)])  # steer axis direction, upwards
    ground = np.array([w + c, 0.0])
    hub_r, hub_f = np.array([0.0, rr]), np.array([w, rf])
    # Fork: from the front hub square to the steer axis; head tube along the axis.
    t_f = float((hub_f - ground) @ up)
    crown = ground + t_f * up
    top_h = max(-q["zH"], 2.0 * rf) + 0.1
    t_top = (top_h - ground[1]) / up[1]
    head_top = ground + t_top * up
    head_low = ground + (t_f + 0.08) * up
    # Ground and wheels.
    x0, x1 = -rr - 0.15, max(w + rf, w + c) + 0.25
    ax.axhline(0.0, color="0.3", lw=1.2)
    for name, hub, r, ang in (("rear", hub_r, rr, 2.4), ("front", hub_f, rf, -0.5)):
        ax.add_patch(Circle(tuple(hub), r, fill=False, edgecolor="0.15", lw=2.5,
                            gid=f"{name}_wheel"))  # fmt: skip
        ax.add_patch(Circle(tuple(hub), 0.02, color="0.15"))
        u = np.array([math.cos(ang), math.sin(ang)])
        tip = hub + r * u
        ax.annotate("", tuple(tip), tuple(hub), arrowprops={"arrowstyle": "->", "lw": 0.8,
                    "color": "0.4"})  # fmt: skip
        ax.annotate(f"{name} r = {r:.3g} m", tuple(tip), xytext=tuple(8 * u),
                    textcoords="offset points", ha="left" if u[0] > 0 else "right",
                    va="bottom" if u[1] > 0 else "top", fontsize=8, color="0.3")  # fmt: skip
    # Steer axis (dash-dot, from just below the ground to above the head tube).
    ends = np.stack([ground - 0.08 * up, ground + (t_top + 0.12) * up])
    ax.plot(ends[:, 0], ends[:, 1], "-.", color="tab:purple", lw=1.2, gid="steer_axis",
            label="steer axis")  # fmt: skip
    arc_r = 0.6 * t_top
    ax.plot([ground[0], ground[0]], [0.0, arc_r], ":", color="0.5", lw=0.8)
    lo_deg, hi_deg = sorted((90.0, 90.0 + math.degrees(lam)))
    ax.add_patch(Arc(tuple(ground), 2 * arc_r, 2 * arc_r, theta1=lo_deg, theta2=hi_deg,
                     color="tab:purple", lw=1.0))  # fmt: skip
    back = lam >= 0.0  # the axis leans back: the label goes on the forward side
    ax.text(ground[0] + (0.015 if back else -0.015), arc_r + 0.01,
            f"λ = {math.degrees(lam):.1f}°", ha="left" if back else "right", va="bottom",
            fontsize=8, color="tab:purple")  # fmt: skip
    # Frame and fork (schematic: the parameters fix only the axis and the hubs).
    tube = {"color": "0.55", "lw": 4.0, "solid_capstyle": "round", "zorder": 2}
    seat = np.array([0.3 * w, 0.85 * top_h])
    bracket = np.array([0.35 * w, 0.9 * rr])
    for a, b in ((hub_r, seat), (hub_r, bracket), (bracket, seat), (seat, head_top),
                 (bracket, head_low)):  # fmt: skip
        ax.plot([a[0], b[0]], [a[1], b[1]], **tube)
    ax.plot([head_low[0], head_top[0]], [head_low[1], head_top[1]], color="0.35", lw=6.0,
            solid_capstyle="round", zorder=3)  # fmt: skip
    ax.plot([hub_f[0], crown[0], head_low[0]], [hub_f[1], crown[1], head_low[1]], color="0.25",
            lw=3.0, zorder=3, label="fork (schematic)")  # fmt: skip
    # Trail and wheelbase on the ground.
    ax.plot([w, w + c], [0.0, 0.0], color="tab:orange", lw=4.0, solid_capstyle="butt",
            zorder=4, gid="trail",
            label=f"ground trail c = {c:.3g} m; report's trail c_f = c cos λ = "
                  f"{c * math.cos(lam):.3g} m")  # fmt: skip
    ax.annotate(f"ground c = {c * 1000:.0f} mm (c_f = {c * math.cos(lam) * 1000:.0f} mm)",
                (min(w, w + c), 0.0), xytext=(-4, -4),
                textcoords="offset points", ha="right", va="top", fontsize=8,
                color="tab:orange")  # fmt: skip
    ax.annotate("", (0.0, -0.1), (w, -0.1), arrowprops={"arrowstyle": "<->", "lw": 0.8})
    ax.text(0.5 * w, -0.115, f"wheelbase w = {w:.3g} m", ha="center", va="top", fontsize=8)
    # Mass centres and inertia ellipses (of the bodies with mass).
    bodies = body_ellipses(q)
    for e in bodies:
        col = _BODY_COLOURS[e.body]
        wheel = e.body in "RF"
        if ellipses and e.semi_axes is not None:
            ax.add_patch(Ellipse(e.centre, 2 * e.semi_axes[0], 2 * e.semi_axes[1],
                                 angle=math.degrees(e.angle), facecolor=col,
                                 alpha=0.05 if wheel else 0.14, edgecolor=col, lw=1.0,
                                 ls="--" if wheel else "-", zorder=1,
                                 gid=f"ellipse_{e.body}"))  # fmt: skip
        _com_symbol(ax, *e.centre, 0.025, col, f"com_{e.body}")
        off = {"R": (-8, -16), "F": (-8, -10)}.get(e.body, (8, 6))
        ax.annotate(f"{e.body}: {e.mass:.3g} kg", e.centre, xytext=off,
                    ha="right" if e.body in "RF" else "left", textcoords="offset points",
                    fontsize=8, color=col, zorder=7)  # fmt: skip
    names = ("mass centres " if len(bodies) > 1 else "mass centre ") + ", ".join(
        e.body for e in bodies
    )
    ax.plot([], [], "o", mfc="none", color="0.3", label=names)
    if ellipses:
        ax.add_patch(Ellipse((0, 0), 0, 0, facecolor="0.5", alpha=0.2, edgecolor="0.5",
                             label="inertia ellipse: uniform solid with the\nbody's mass "
                             "and principal inertias"))  # fmt: skip
    ax.set_aspect("equal")
    xs, ys = [x0 - 0.3, x1 + 0.1], [-0.22, head_top[1] + 0.15]
    for e in bodies if ellipses else ():
        if e.semi_axes is not None:
            a, b = e.semi_axes
            cs, sn = math.cos(e.angle), math.sin(e.angle)
            hw, hh = math.hypot(a * cs, b * sn), math.hypot(a * sn, b * cs)
            xs += [e.centre[0] - hw - 0.05, e.centre[0] + hw + 0.05]
            ys += [e.centre[1] + hh + 0.05]
    ax.set_xlim(min(xs), max(xs))
    ax.set_ylim(min(ys), max(ys))
    ax.set_xlabel("x, forward (m)")
    ax.set_ylabel("height (m)")
    ax.grid(alpha=0.25)
    ax.legend(fontsize=7, loc="upper right", frameon=True, framealpha=0.9)
    name = p.name if isinstance(p, ParameterSet) else "given"
    ax.set_title(title or f"Geometry and mass distribution of the {name} bicycle", fontsize=10)
    return ax
