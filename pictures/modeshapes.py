"""Mode shapes and complete eigenmotions of the linear bicycle (assignment tasks d and e).

Everything here is plain NumPy on top of :func:`linear.eigen.eigen` and
:func:`linear.statespace.eigenmotion`; drawing is in :mod:`pictures.draw` and
rendering in :mod:`pictures.render`.

Normalisation of a mode shape
    The eigenvector ``q0 = [phi0, delta0]`` is the one of :mod:`linear.eigen`: unit
    Euclidean norm, lean ``phi0`` real and non-negative (the lean is the phase
    reference). The *amplitude ratio* is ``|delta0| / |phi0|`` (rad of steer per rad of
    lean) and the *phase* is ``arg(delta0 / phi0)`` (rad, in ``(-pi, pi]``): positive
    when the steer leads the lean. Where a picture needs a size, the vector is rescaled
    so that the larger of ``|phi0|`` and ``|delta0|`` equals a display amplitude (the
    shape is defined only up to a factor).

Displayed modes
    ``weave`` is column 0 of :data:`linear.eigen.MODE_NAMES` (the upper root of the
    oscillatory pair; below the bifurcation speed, about 0.684 m/s for the benchmark, the
    larger of the two real roots that merge into it), ``capsize`` column 2, ``castor``
    column 3.

Complete eigenmotion
    The lateral motion ``Re(a q0 e^{s t})`` together with the yaw ``psi`` and the rear
    contact point ``(x, y)`` obtained by integrating the kinematic equations
    ``psi' = A delta' + B v delta``, ``y' = v psi``, ``x = v t`` from ``psi(0) = 0``,
    ``y(0) = 0``: the bicycle starts at the origin heading along ``x`` (Meijaard axes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from whipple.errors import InputError
from whipple.linear.canonical import Params
from whipple.linear.eigen import MODE_NAMES, eigen
from whipple.linear.parameters import ParameterSet
from whipple.linear.statespace import eigenmotion

__all__ = [
    "DISPLAY_MODES",
    "MODE_MAX_ANGLE",
    "ModeShape",
    "Eigenmotion",
    "mode_shape",
    "mode_shapes",
    "shape_curves",
    "phase_poses",
    "motion_duration",
    "complete_eigenmotion",
    "front_contact",
    "ghost_polylines",
]

#: Modes drawn, with their column in :data:`linear.eigen.MODE_NAMES`.
DISPLAY_MODES: dict[str, int] = {"weave": 0, "capsize": 2, "castor": 3}

#: Largest lean and steer (rad) of a complete eigenmotion, per mode: the amplitude ``a``
#: is chosen so that the motion is seen in a still. The weave swings both (0.2 rad,
#: 11°); the capsize is nearly pure lean and the castor nearly pure steer, so each may
#: reach 0.3 rad (17°) in its one large angle. Still small enough for the linear theory:
#: the placed MuJoCo model's pitch stays below 1e-2 rad.
MODE_MAX_ANGLE: dict[str, float] = {"weave": 0.2, "capsize": 0.3, "castor": 0.3}


def _values(p: Params) -> dict[str, float]:
    q = p.values if isinstance(p, ParameterSet) else p
    return {k: float(v) for k, v in q.items()}


@dataclass(frozen=True)
class ModeShape:
    """Lean-steer shape of one eigenmode at one speed.

    Attributes
    ----------
    speed : float
        Forward speed ``v`` (m/s).
    mode : str
        ``weave``, ``capsize`` or ``castor``.
    column : int
        Column in :data:`linear.eigen.MODE_NAMES`.
    eigenvalue : complex
        ``s`` (1/s).
    phi0, delta0 : complex
        Lean and steer components of the eigenvector (rad), normalised as in the module
        docstring.
    """

    speed: float
    mode: str
    column: int
    eigenvalue: complex
    phi0: complex
    delta0: complex

    @property
    def oscillatory(self) -> bool:
        """True for a complex eigenvalue."""
        return self.eigenvalue.imag != 0.0

    @property
    def stable(self) -> bool:
        """True if the motion decays (``Re s < 0``)."""
        return self.eigenvalue.real < 0.0

    @property
    def ratio(self) -> float:
        """Amplitude ratio ``|delta0| / |phi0|`` (rad/rad); ``inf`` for a pure steer."""
        a = abs(self.phi0)
        return math.inf if a == 0.0 else abs(self.delta0) / a

    @property
    def phase(self) -> float:
        """Phase of the steer relative to the lean, ``arg(delta0 / phi0)`` (rad).

        Positive: the steer leads. Zero or pi for a real mode (in phase or opposite).
        """
        if self.phi0 == 0 or self.delta0 == 0:
            return 0.0
        return float(np.angle(self.delta0 / self.phi0))

    @property
    def period(self) -> float | None:
        """Oscillation period ``2 pi / |Im s|`` (s), or None for a real mode."""
        return 2.0 * math.pi / abs(self.eigenvalue.imag) if self.oscillatory else None

    @property
    def time_constant(self) -> float:
        """``1 / |Re s|`` (s): time to grow or decay by a factor e; ``inf`` at ``Re s = 0``."""
        r = abs(self.eigenvalue.real)
        return math.inf if r == 0.0 else 1.0 / r

    @property
    def vector(self) -> np.ndarray:
        """State eigenvector ``[phi0, delta0, s phi0, s delta0]`` (complex, shape (4,))."""
        s = self.eigenvalue
        return np.array([self.phi0, self.delta0, s * self.phi0, s * self.delta0])

    def describe(self) -> str:
        """One line: eigenvalue, ratio and phase."""
        s = self.eigenvalue
        lam = f"{s.real:+.3f}{s.imag:+.3f}i" if self.oscillatory else f"{s.real:+.3f}"
        ph = math.degrees(self.phase)
        return (
            f"{self.mode} at {self.speed:g} m/s: s = {lam} 1/s, |delta0/phi0| = "
            f"{self.ratio:.3g}, phase {ph:+.0f} deg"
        )


def mode_shapes(
    p: Params, speeds: float | np.ndarray, modes: tuple[str, ...] = tuple(DISPLAY_MODES)
) -> list[list[ModeShape]]:
    """Mode shapes of one bicycle at many speeds.

    Parameters
    ----------
    p : ParameterSet or mapping
        One bicycle.
    speeds : float or array_like
        Forward speeds (m/s).
    modes : tuple of str
        Names from :data:`DISPLAY_MODES`.

    Returns
    -------
    list of list of ModeShape
        ``out[i][k]`` for ``speeds[i]`` and ``modes[k]``.

    Raises
    ------
    ValueError
        For an unknown mode name (``mode: ...``).
    """
    for name in modes:
        if name not in DISPLAY_MODES:
            raise InputError(f"mode: unknown eigenmode {name!r} (choose weave, capsize, castor)")
    e = eigen(p, speeds)
    out = []
    for i, v in enumerate(e.speeds):
        row = []
        for name in modes:
            k = DISPLAY_MODES[name]
            assert MODE_NAMES[k] == name
            vec = e.vectors[i, :, k]
            row.append(
                ModeShape(
                    speed=float(v),
                    mode=name,
                    column=k,
                    eigenvalue=complex(e.values[i, k]),
                    phi0=complex(vec[0]),
                    delta0=complex(vec[1]),
                )
            )
        out.append(row)
    return out


def mode_shape(p: Params, speed: float, mode: str) -> ModeShape:
    """Mode shape of one mode at one speed (see :func:`mode_shapes`).

    Parameters
    ----------
    p : ParameterSet or mapping
        The bicycle.
    speed : float
        Forward speed (m/s).
    mode : str
        weave, capsize or castor.
    """
    return mode_shapes(p, float(speed), (mode,))[0][0]


def shape_curves(p: Params, speeds: np.ndarray) -> dict[str, dict[str, np.ndarray]]:
    """Amplitude ratio and phase of every displayed mode against speed.

    Parameters
    ----------
    p : ParameterSet or mapping
    speeds : ndarray, shape (n,)
        Speeds (m/s).

    Returns
    -------
    dict
        ``out[mode]`` holds ``speed`` (m/s), ``ratio`` (rad/rad), ``phase`` (rad),
        ``real`` and ``imag`` of the eigenvalue (1/s), arrays of shape (n,).
    """
    rows = mode_shapes(p, speeds)
    out = {}
    for k, name in enumerate(DISPLAY_MODES):
        col = [r[k] for r in rows]
        out[name] = {
            "speed": np.array([m.speed for m in col]),
            "ratio": np.array([m.ratio for m in col]),
            "phase": np.array([m.phase for m in col]),
            "real": np.array([m.eigenvalue.real for m in col]),
            "imag": np.array([m.eigenvalue.imag for m in col]),
        }
    return out


def phase_poses(shape: ModeShape, n: int = 8, amplitude: float = 0.2) -> dict[str, np.ndarray]:
    """Lean and steer of a mode at several phases (oscillatory) or instants (real).

    Parameters
    ----------
    shape : ModeShape
    n : int
        Number of poses.
    amplitude : float
        Display amplitude (rad): the larger of ``|phi0|``, ``|delta0|`` is scaled to it.

    Returns
    -------
    dict of str to ndarray (n,)
        For an oscillatory mode: ``theta`` phases ``2 pi k / n`` (rad) over one period
        (growth or decay left out: this is the shape), ``t`` the matching times
        ``theta / |Im s|`` (s), ``phi = Re(a phi0 e^{i theta})`` and ``delta`` (rad). For a
        real mode: ``t`` the instants ``0 .. tau`` over one time constant ``tau`` (at most
        2 s), ``theta`` zeros, and ``phi``, ``delta = a q0 e^{s t}`` scaled so that the
        largest pose has the display amplitude.
    """
    if n < 1:
        raise InputError(f"n: need at least one pose, got {n}")
    scale = amplitude / max(abs(shape.phi0), abs(shape.delta0))
    if shape.oscillatory:
        theta = 2.0 * np.pi * np.arange(n) / n
        z = scale * np.exp(1j * theta)
        t = theta / abs(shape.eigenvalue.imag)
    else:
        tau = min(shape.time_constant, 2.0)
        t = np.linspace(0.0, tau, n) if n > 1 else np.zeros(1)
        theta = np.zeros(n)
        g = np.exp(shape.eigenvalue.real * t)
        z = scale * g / np.max(g)
    return {
        "theta": theta,
        "t": t,
        "phi": (shape.phi0 * z).real,
        "delta": (shape.delta0 * z).real,
    }


def motion_duration(
    shape: ModeShape,
    periods: float = 2.0,
    growth: float = 20.0,
    t_min: float = 0.4,
    t_max: float = 3.0,
) -> float:
    """Length of a clip of a complete eigenmotion (s).

    Parameters
    ----------
    shape : ModeShape
    periods : float
        Oscillatory modes: number of periods wanted.
    growth : float
        Largest ratio of the largest to the smallest amplitude in the clip (growth for an
        unstable mode, decay for a stable one).
    t_min, t_max : float
        Bounds (s).

    Returns
    -------
    float
        ``clip(min(periods * T, ln(growth) / |Re s|), t_min, t_max)`` for an oscillatory
        mode, ``clip(ln(growth) / |Re s|, t_min, t_max)`` for a real one.
    """
    lim = math.log(growth) * shape.time_constant
    if shape.oscillatory:
        lim = min(lim, periods * shape.period)
    return float(min(max(lim, t_min), t_max))


@dataclass(frozen=True)
class Eigenmotion:
    """Time history of one complete eigenmotion (Meijaard axes).

    Attributes
    ----------
    shape : ModeShape
    amplitude : float
        Factor ``a`` applied to the normalised eigenvector (rad).
    t : ndarray (n,)
        Times (s).
    phi, delta, psi : ndarray (n,)
        Lean, steer and yaw (rad).
    x, y : ndarray (n,)
        Rear contact point (m), ``x`` forward, ``y`` to the right.
    """

    shape: ModeShape
    amplitude: float
    t: np.ndarray
    phi: np.ndarray
    delta: np.ndarray
    psi: np.ndarray
    x: np.ndarray
    y: np.ndarray

    @property
    def speed(self) -> float:
        """Forward speed (m/s)."""
        return self.shape.speed

    def __len__(self) -> int:
        return int(self.t.size)


def complete_eigenmotion(
    p: Params,
    shape: ModeShape,
    duration: float | None = None,
    fps: float = 25.0,
    max_angle: float | None = None,
    max_yaw: float = 0.3,
    max_lateral: float = 1.5,
) -> Eigenmotion:
    """Lean, steer, yaw and rear-contact path of one eigenmode, starting on the x axis.

    The amplitude ``a`` is the factor on the unit eigenvector ``q0`` (``|q0| = 1``, lean
    ``phi0`` real): the motion is ``Re(a q0 e^{s t})``. It is the largest for which, over
    the clip, lean and steer stay within ``max_angle``, the yaw within ``max_yaw`` and the
    lateral excursion within ``max_lateral`` (small enough for the linear theory, large
    enough to see).

    Parameters
    ----------
    p : ParameterSet or mapping
        The bicycle.
    shape : ModeShape
        The mode.
    duration : float, optional
        Clip length (s); default :func:`motion_duration`.
    fps : float
        Samples per second (1/s); the clip has ``round(duration * fps) + 1`` samples.
    max_angle : float, optional
        Bound on lean and steer (rad); default :data:`MODE_MAX_ANGLE` of the mode.
    max_yaw : float
        Bound on the yaw (rad).
    max_lateral : float
        Bound on ``|y|`` (m).

    Returns
    -------
    Eigenmotion
    """
    if duration is None:
        duration = motion_duration(shape)
    if max_angle is None:
        max_angle = MODE_MAX_ANGLE.get(shape.mode, 0.15)
    if not (duration > 0.0 and fps > 0.0):
        raise InputError(f"duration: clip length and fps must be positive, got {duration}, {fps}")
    n = round(duration * fps) + 1
    t = np.linspace(0.0, duration, n)
    v = shape.speed
    m = eigenmotion(p, v, shape.eigenvalue, shape.vector, t, 1.0)
    # Shift yaw and lateral position so that they start at zero (module docstring).
    psi = m["psi"] - m["psi"][0]
    y = m["y"] - m["y"][0] - v * m["psi"][0] * t
    a = max_angle / max(np.max(np.abs(m["phi"])), np.max(np.abs(m["delta"])))
    if np.max(np.abs(psi)) > 0:
        a = min(a, max_yaw / np.max(np.abs(psi)))
    if np.max(np.abs(y)) > 0:
        a = min(a, max_lateral / np.max(np.abs(y)))
    return Eigenmotion(
        shape=shape,
        amplitude=float(a),
        t=t,
        phi=a * m["phi"],
        delta=a * m["delta"],
        psi=a * psi,
        x=m["x"],
        y=a * y,
    )


def front_contact(p: Params, motion: Eigenmotion) -> tuple[np.ndarray, np.ndarray]:
    """Front contact point of the linear eigenmotion, to first order (m, Meijaard axes).

    ``x_F = x + w``, ``y_F = y + w psi - c cos(lambda) delta``: the first-order lateral
    position of the front contact (lean moves the front hub and the contact below it by
    the same amount).

    Parameters
    ----------
    p : ParameterSet or mapping
        The bicycle.
    motion : Eigenmotion
        The linear eigenmotion.
    """
    q = _values(p)
    xf = motion.x + q["w"]
    yf = motion.y + q["w"] * motion.psi - q["c"] * math.cos(q["lambda"]) * motion.delta
    return xf, yf


def _rim(centre: np.ndarray, r: float, k: int = 24) -> np.ndarray:
    a = 2.0 * np.pi * np.arange(k + 1) / k
    return centre + r * np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], -1)


def ghost_polylines(
    p: Params,
    phi: np.ndarray,
    delta: np.ndarray,
    psi: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
) -> list[np.ndarray]:
    """Stick figure of the bicycle placed by the *linearised* kinematics.

    Each point ``r0`` of the upright bicycle (rear contact at the origin) moves to
    ``(x, y, 0) + r0 + theta_B x r0`` on the rear frame and additionally
    ``+ delta s x (r0 - a)`` on the front frame, with ``theta_B = (phi, 0, psi)`` the
    first-order rotation of the rear frame (pitch is second order), ``s`` the unit steer
    axis and ``a`` its ground point: small-angle geometry, independent of MuJoCo's exact
    kinematics, so that the two pictures agree only as far as the linear theory does.

    Parameters
    ----------
    p : ParameterSet or mapping
    phi, delta, psi : ndarray (n,)
        Lean, steer, yaw (rad).
    x, y : ndarray (n,)
        Rear contact (m).

    Returns
    -------
    list of ndarray, each (n, k, 3)
        Polylines in Meijaard axes (m): rear rim, front rim, rear frame (rear hub to the
        top of the head tube), steer axis (from the front hub to the top of the head
        tube), handlebar.
    """
    q = _values(p)
    w, c, lam, rr, rf = q["w"], q["c"], q["lambda"], q["rR"], q["rF"]
    s = np.array([math.sin(lam), 0.0, math.cos(lam)])
    a = np.array([w + c, 0.0, 0.0])
    hub_r = np.array([0.0, 0.0, -rr])
    hub_f = np.array([w, 0.0, -rf])
    # Point of the steer axis nearest the front hub, and the head-tube top 0.3 m above it.
    base = a + ((hub_f - a) @ s) * s
    top = base - 0.3 * s
    side = np.array([0.0, 0.25, 0.0])
    rear_parts = [_rim(hub_r, rr), np.stack([hub_r, np.array([q["xB"], 0.0, q["zB"]]), top])]
    front_parts = [
        _rim(hub_f, rf),
        np.stack([hub_f, base, top]),
        np.stack([top - side, top + side]),
    ]
    phi, delta, psi, x, y = (
        np.asarray(u, dtype=float)[:, None, None] for u in (phi, delta, psi, x, y)
    )
    zero = np.zeros_like(phi)
    theta = np.concatenate([phi, zero, psi], -1)  # (n, 1, 3)
    origin = np.concatenate([x, y, zero], -1)
    out = []
    for r0 in rear_parts:
        out.append(origin + r0 + np.cross(theta, r0))
    for r0 in front_parts:
        out.append(origin + r0 + np.cross(theta, r0) + delta * np.cross(s, r0 - a))
    return [out[0], out[2], out[1], out[3], out[4]]
