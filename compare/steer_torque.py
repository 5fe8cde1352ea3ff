"""Steer-torque response: the linear theory beside a MuJoCo rollout driven by a pulse.

A steer-torque pulse on a bicycle rolling upright; the linear response of
:func:`whipple.design.steady.steer_torque_response` (the report's signs converted to
Meijaard's: ``phi = chi``, ``delta = -psi``, ``T_delta = -M_psi``), cross-checked by the
exact zero-order-hold solution of the state-space form
(:func:`whipple.linear.statespace.state_matrices`), beside the MuJoCo rollout driven by
the same torque.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.linalg import expm

from whipple.design.steady import steer_torque_response
from whipple.errors import InputError
from whipple.linear.parameters import ParameterSet
from whipple.linear.statespace import state_matrices
from whipple.models.profiles import DEFAULT_PROFILE

if TYPE_CHECKING:
    pass


__all__ = [
    "steer_pulse",
    "linear_steer_response",
    "zoh_steer_response",
    "SteerTorqueCheck",
    "steer_torque_check",
]


def steer_pulse(amplitude: float, width: float, start: float = 0.0) -> Callable[[float], float]:
    """A rectangular steer-torque pulse ``T_delta(t)`` (N m, Meijaard sign: steer right).

    Parameters
    ----------
    amplitude : float
        Torque during the pulse (N m).
    width : float
        Duration (s).
    start : float
        Start time (s).

    Returns
    -------
    callable
        ``T(t)``: ``amplitude`` for ``start <= t < start + width`` and zero otherwise;
        both edges are moved 1e-9 s earlier, so a zero-order hold sampled at a time
        step that divides them switches at the intended sample despite rounding.
    """
    if not (math.isfinite(width) and width > 0):
        raise InputError(f"width: must be a positive number, got {width!r}")
    lo, hi = start - 1e-9, start + width - 1e-9

    def torque(t: float) -> float:
        return amplitude if lo <= t < hi else 0.0

    return torque


def linear_steer_response(
    p: ParameterSet, speed: float, torque: Callable[[float], float], t: np.ndarray
) -> dict[str, np.ndarray]:
    """Linear lean and steer under ``T_delta(t)`` from upright, by :mod:`design.steady`.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speed : float
        Forward speed (m/s).
    torque : callable
        ``T_delta(t)`` (N m, Meijaard sign) of time (s).
    t : ndarray
        Uniformly spaced output times from 0 (s).

    Returns
    -------
    dict of str to ndarray
        ``t`` (s), ``roll`` phi and ``steer`` delta (rad, Meijaard signs).
    """
    t = np.asarray(t, dtype=float)
    r = steer_torque_response(p, float(speed), lambda s: -torque(s), float(t[-1]), n=t.size)
    return {"t": r.t, "roll": r.chi, "steer": -r.psi}


def zoh_steer_response(
    p: ParameterSet, speed: float, torque: Callable[[float], float], t: np.ndarray
) -> dict[str, np.ndarray]:
    """Exact state-space response to ``T_delta`` held constant over each sample interval.

    ``x_{k+1} = exp(A h) x_k + (int_0^h exp(A s) ds) B T(t_k)`` with ``A, B`` of
    :func:`linear.statespace.state_matrices`; exact for the piecewise-constant torque that
    the MuJoCo rollout applies when its control interval is the sample interval.

    Parameters
    ----------
    p : ParameterSet
    speed : float
        Forward speed (m/s).
    torque : callable
        ``T_delta(t)`` (N m) of time (s).
    t : ndarray
        Uniformly spaced times from 0 (s).

    Returns
    -------
    dict of str to ndarray
        ``t`` (s), ``roll``, ``steer`` (rad).
    """
    t = np.asarray(t, dtype=float)
    a, bu = state_matrices(p, float(speed))
    h = float(t[1] - t[0])
    aug = np.zeros((5, 5))
    aug[:4, :4], aug[:4, 4] = a * h, bu[:, 1] * h
    e = expm(aug)
    phi, gam = e[:4, :4], e[:4, 4]
    x = np.zeros((t.size, 4))
    for k in range(t.size - 1):
        x[k + 1] = phi @ x[k] + gam * torque(float(t[k]))
    return {"t": t, "roll": x[:, 0], "steer": x[:, 1]}


@dataclass
class SteerTorqueCheck:
    """A steer-torque pulse: linear response beside the MuJoCo rollout.

    Attributes
    ----------
    speed : float
        Forward speed (m/s).
    amplitude, width : float
        Pulse torque (N m) and duration (s).
    profile : str
    t : ndarray
        Times (s).
    torque : ndarray
        Torque applied by MuJoCo at each record (N m).
    linear, zoh, mujoco : dict of str to ndarray
        ``roll`` and ``steer`` (rad) of :func:`linear_steer_response`,
        :func:`zoh_steer_response` and the rollout.
    speed_change : float
        Change of the MuJoCo forward speed over the run (m/s).
    """

    speed: float
    amplitude: float
    width: float
    profile: str
    t: np.ndarray
    torque: np.ndarray
    linear: dict[str, np.ndarray]
    zoh: dict[str, np.ndarray]
    mujoco: dict[str, np.ndarray]
    speed_change: float

    def peak(self, channel: str) -> float:
        """Largest ``|linear response|`` of ``roll`` or ``steer`` (rad).

        Parameters
        ----------
        channel : str
            ``roll`` or ``steer``.
        """
        return float(np.max(np.abs(self.linear[channel])))

    def relative_difference(self, channel: str, other: str = "mujoco") -> float:
        """Largest ``|other - linear|`` relative to the linear peak of a channel.

        Parameters
        ----------
        channel : str
            ``roll`` or ``steer``.
        other : str
            The response compared with the linear one: ``mujoco`` or ``zoh``.
        """
        ref = self.linear[channel]
        return float(np.max(np.abs(getattr(self, other)[channel] - ref)) / self.peak(channel))

    def as_dict(self) -> dict:
        """JSON-ready summary (traces decimated to at most 500 samples)."""
        step = max(1, self.t.size // 500)
        out: dict[str, object] = {
            "speed": self.speed,
            "amplitude": self.amplitude,
            "width": self.width,
            "profile": self.profile,
            "speed_change": self.speed_change,
        }
        for ch in ("roll", "steer"):
            out[f"peak_{ch}"] = self.peak(ch)
            out[f"t_peak_{ch}"] = float(self.t[np.argmax(np.abs(self.linear[ch]))])
            out[f"max_rel_diff_{ch}"] = self.relative_difference(ch)
            out[f"zoh_rel_diff_{ch}"] = self.relative_difference(ch, "zoh")
        out["traces"] = {
            "t": self.t[::step].tolist(),
            **{f"linear_{c}": self.linear[c][::step].tolist() for c in ("roll", "steer")},
            **{f"mujoco_{c}": self.mujoco[c][::step].tolist() for c in ("roll", "steer")},
        }
        return out


def steer_torque_check(
    p: ParameterSet,
    speed: float = 5.0,
    *,
    amplitude: float = 0.1,
    width: float = 0.5,
    duration: float = 5.0,
    profile: str = DEFAULT_PROFILE,
    record_rate: float = 1000.0,
) -> SteerTorqueCheck:
    """Drive the linear model and the MuJoCo rollout with the same steer-torque pulse.

    Parameters
    ----------
    p : ParameterSet
        The bicycle, rolling upright at ``speed`` from ``t = 0`` (no kick).
    speed : float
        Forward speed (m/s).
    amplitude, width : float
        Pulse torque (N m, steer right) and duration (s), starting at ``t = 0``.
    duration : float
        Simulated time (s).
    profile : str
        Simulation profile.
    record_rate : float
        Records and control updates per second (Hz); ``width`` should be a multiple
        of the interval so the zero-order hold reproduces the pulse exactly.

    Returns
    -------
    SteerTorqueCheck
    """
    from whipple.sim.rollout import Simulator

    torque = steer_pulse(amplitude, width)
    sim = Simulator(p, profile)
    r = sim.run(float(speed), duration, None, record_rate=record_rate, steer_torque=torque)
    t = r.t
    return SteerTorqueCheck(
        speed=float(speed),
        amplitude=float(amplitude),
        width=float(width),
        profile=profile,
        t=t,
        torque=r["steer_torque"],
        linear=linear_steer_response(p, speed, torque, t),
        zoh=zoh_steer_response(p, speed, torque, t),
        mujoco={"roll": r["roll"], "steer": r["steer"]},
        speed_change=float(r["speed"][-1] - r["speed"][0]),
    )
