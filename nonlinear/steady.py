"""Steady circular motions of the exact model (Basu-Mandal, Chatterjee & Papadopoulos 2007).

In a steady turn the roll, steer and pitch are constant, the roll and steer rates zero,
and the bicycle's shape is an equilibrium of the reduced equations (yaw, position and
wheel angles are cyclic): ``roll'' = steer'' = 0``; the rear-wheel equation then holds
by itself (energy is conserved and the shape is fixed). Two families are solved here by
Newton's method on the exact equations, with Jacobians by complex step:

* :func:`steady_turn` - for a given speed and lean, the steer and the steer torque that
  hold the turn (no lean torque): the family that tends, at small lean, to the balanced
  turn of linear theory (:func:`whipple.linear.steady.steady_turn_torque`).
* :func:`hands_free_turn` - for a given lean, the speed and steer of a hands-free turn
  (both torques zero), the circular motions of Basu-Mandal et al. (2007); at small lean
  they tend to linear theory's zero-stiffness speed ``det(g K0 + v^2 K2) = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from whipple.errors import InputError
from whipple.linear.canonical import canonical
from whipple.linear.parameters import ParameterSet, from_mapping

from .model import PITCH, Whipple

__all__ = [
    "SteadyTurn",
    "NoSteadyTurn",
    "steady_turn",
    "turn_family",
    "hands_free_turn",
    "linear_limit",
]

_H = 1e-30


class NoSteadyTurn(RuntimeError):
    """Newton's method found no steady turn from the starting guess."""


@dataclass(frozen=True)
class SteadyTurn:
    """One steady circular motion.

    Attributes
    ----------
    speed : float
        Forward speed of the rear contact point (m/s).
    roll, steer, pitch : float
        Lean, steer and rear-frame pitch (rad).
    steer_torque : float
        Steer torque holding the turn (N m; 0 for a hands-free turn).
    yaw_rate : float
        Heading rate (rad/s; positive turning right).
    radius : float
        Radius of the rear contact's circle (m), ``speed / yaw_rate``, signed like the
        yaw rate (positive: centre to the right).
    front_radius : float
        Radius of the front contact's circle (m), unsigned.
    rear_wheel_rate, front_wheel_rate : float
        Wheel spin rates relative to their frames (rad/s).
    state : ndarray, shape (11,)
        The state (:data:`~whipple.nonlinear.model.STATE_NAMES`) at the origin, yaw 0.
    residual : float
        Largest ``|roll''|, |steer''|, |theta_R''|`` left (rad/s^2).
    """

    speed: float
    roll: float
    steer: float
    pitch: float
    steer_torque: float
    yaw_rate: float
    radius: float
    front_radius: float
    rear_wheel_rate: float
    front_wheel_rate: float
    state: np.ndarray
    residual: float


def _state(model: Whipple, speed, roll, steer) -> list:
    th = model.pitch(roll, steer)
    y = [0.0 * roll, 0.0 * roll, 0.0 * roll, roll, th, steer, 0.0, 0.0, 0.0, 0.0, 0.0]
    # speed = -rR (pitch' + theta_R'); pitch' = 0 at zero roll and steer rates
    y[10] = -speed / model.rR
    return y


def _residual(model: Whipple, speed, roll, steer, torque):
    d = model.derivative(_state(model, speed, roll, steer), 0.0, torque)
    return d[8], d[9], d[10]


def _finish(model: Whipple, speed: float, roll: float, steer: float, torque: float) -> SteadyTurn:
    y = _state(model, speed, roll, steer)
    d = model.derivative(y, 0.0, torque)
    pts = model.points(y)
    yaw_rate = float(d[2])
    radius = speed / yaw_rate if yaw_rate != 0.0 else math.inf
    if math.isfinite(radius):
        centre = (0.0, radius)  # yaw 0: the centre lies on the y axis
        fc = pts["front_contact"]
        front_radius = math.hypot(fc[0] - centre[0], fc[1] - centre[1])
    else:
        front_radius = math.inf
    return SteadyTurn(
        speed=float(speed),
        roll=float(roll),
        steer=float(steer),
        pitch=float(y[PITCH]),
        steer_torque=float(torque),
        yaw_rate=yaw_rate,
        radius=radius,
        front_radius=front_radius,
        rear_wheel_rate=float(y[10]),
        front_wheel_rate=float(d[7]),
        state=np.array([float(v) for v in y]),
        residual=float(max(abs(d[8]), abs(d[9]), abs(d[10]))),
    )


def linear_limit(p: ParameterSet, speed: float) -> dict[str, float]:
    """Linear theory's balanced turn per unit steer (Meijaard signs).

    From ``(g K0 + v^2 K2) [phi, delta] = [0, T_delta]``: ``phi / delta = -K_12 / K_11``
    and ``T_delta / delta = K_22 - K_21 K_12 / K_11``, which is
    :func:`whipple.linear.steady.steady_turn_torque` with its steer-left sign undone.

    Returns
    -------
    dict of str to float
        ``lean_per_steer`` (rad/rad), ``torque_per_steer`` (N m/rad), ``yaw_rate_per_steer``
        (1/s per rad: ``v cos(lambda) / w``).
    """
    k = np.asarray(canonical(p).stiffness(speed))
    lean = -k[0, 1] / k[0, 0]
    torque = k[1, 1] - k[1, 0] * k[0, 1] / k[0, 0]
    return {
        "lean_per_steer": float(lean),
        "torque_per_steer": float(torque),
        "yaw_rate_per_steer": float(speed * math.cos(p["lambda"]) / p["w"]),
    }


def steady_turn(
    p: ParameterSet | Whipple,
    speed: float,
    roll: float,
    *,
    steer_guess: float | None = None,
    tol: float = 1e-13,
) -> SteadyTurn:
    """Steady turn at a given speed and lean, held by a steer torque alone.

    Parameters
    ----------
    p : ParameterSet or Whipple
    speed : float
        Forward speed (m/s), positive.
    roll : float
        Lean (rad), positive right.
    steer_guess : float, optional
        Starting steer (rad); by default the linear balanced turn.
    tol : float
        Convergence threshold on the Newton step (rad, N m).

    Returns
    -------
    SteadyTurn

    Raises
    ------
    ValueError
        A non-positive or non-finite speed, or a lean the front wheel cannot reach.
    NoSteadyTurn
        Newton's method did not converge.
    """
    model = p if isinstance(p, Whipple) else Whipple(p)
    if not (math.isfinite(speed) and speed > 0.0):
        raise InputError(f"speed: must be positive and finite, got {speed!r}")
    if steer_guess is None:
        params = p if isinstance(p, ParameterSet) else _as_set(model)
        lim = linear_limit(params, speed)
        steer_guess = roll / lim["lean_per_steer"] if lim["lean_per_steer"] != 0 else 0.0
    x = np.array([float(steer_guess), 0.0])
    for _ in range(50):
        f = np.array([v.real for v in _residual(model, speed, roll, x[0], x[1])[:2]])
        jac = np.empty((2, 2))
        for j in range(2):
            xc = x.astype(complex)
            xc[j] += 1j * _H
            r = _residual(model, speed, complex(roll), xc[0], xc[1])
            jac[:, j] = [r[0].imag / _H, r[1].imag / _H]
        step = np.linalg.solve(jac, f)
        x = x - step
        if abs(step[0]) < tol and abs(step[1]) < tol * max(1.0, abs(x[1])):
            return _finish(model, speed, roll, x[0], x[1])
        if not np.all(np.isfinite(x)):
            break
    raise NoSteadyTurn(f"steady turn: no convergence at speed {speed:g} m/s, roll {roll:g} rad")


def turn_family(
    p: ParameterSet | Whipple, speed: float, rolls: np.ndarray
) -> dict[str, np.ndarray]:
    """The steer-torque family of steady turns at one speed, by continuation in lean.

    Parameters
    ----------
    p : ParameterSet or Whipple
    speed : float
        Forward speed (m/s).
    rolls : ndarray
        Leans (rad), nonzero, in the order to continue along (each solve starts from
        the previous steer scaled by the lean ratio).

    Returns
    -------
    dict of str to ndarray
        ``roll``, ``steer``, ``pitch`` (rad), ``steer_torque`` (N m), ``yaw_rate`` (rad/s),
        ``radius``, ``front_radius`` (m), ``rear_wheel_rate``, ``front_wheel_rate``
        (rad/s), one entry per lean.
    """
    model = p if isinstance(p, Whipple) else Whipple(p)
    params = p if isinstance(p, ParameterSet) else _as_set(model)
    turns: list[SteadyTurn] = []
    guess = None
    prev = None
    for roll in np.asarray(rolls, dtype=float):
        if prev is not None and prev.roll != 0.0:
            guess = prev.steer * roll / prev.roll
        elif guess is None:
            lim = linear_limit(params, speed)
            guess = roll / lim["lean_per_steer"]
        prev = steady_turn(model, speed, float(roll), steer_guess=guess)
        turns.append(prev)
    keys = ("roll", "steer", "pitch", "steer_torque", "yaw_rate", "radius", "front_radius",
            "rear_wheel_rate", "front_wheel_rate")  # fmt: skip
    return {k: np.array([getattr(t, k) for t in turns]) for k in keys}


def hands_free_turn(
    p: ParameterSet | Whipple,
    roll: float,
    *,
    speed_guess: float,
    steer_guess: float,
    tol: float = 1e-13,
) -> SteadyTurn:
    """Hands-free steady turn (no torques) at a given lean: its speed and steer.

    Parameters
    ----------
    p : ParameterSet or Whipple
    roll : float
        Lean (rad).
    speed_guess, steer_guess : float
        Starting speed (m/s) and steer (rad); near zero lean use the linear zero-stiffness
        speed and ``roll / lean_per_steer`` there.
    tol : float
        Convergence threshold on the Newton step (m/s, rad).

    Returns
    -------
    SteadyTurn

    Raises
    ------
    NoSteadyTurn
        Newton's method did not converge.
    """
    model = p if isinstance(p, Whipple) else Whipple(p)
    x = np.array([float(speed_guess), float(steer_guess)])
    for _ in range(50):
        f = np.array([v.real for v in _residual(model, x[0], roll, x[1], 0.0)[:2]])
        jac = np.empty((2, 2))
        for j in range(2):
            xc = x.astype(complex)
            xc[j] += 1j * _H
            r = _residual(model, xc[0], complex(roll), xc[1], 0.0)
            jac[:, j] = [r[0].imag / _H, r[1].imag / _H]
        step = np.linalg.solve(jac, f)
        x = x - step
        if np.max(np.abs(step)) < tol:
            return _finish(model, x[0], roll, x[1], 0.0)
        if not np.all(np.isfinite(x)):
            break
    raise NoSteadyTurn(f"hands-free turn: no convergence at roll {roll:g} rad")


def _as_set(model: Whipple) -> ParameterSet:
    return from_mapping(model.parameters)
