"""Inputs of a rollout: steer-torque functions that act at the physics rate.

:meth:`sim.rollout.Simulator.run` evaluates ``steer_torque(t)`` at every MuJoCo step
(unless a ``control_rate`` is given), so a pulse shorter than the record interval is
applied. A function that also accepts an array of times and returns an array of the
same shape (as :class:`TorquePulse` does) is evaluated once per chunk of steps; any
other callable is called once per step. Inputs with an ``as_dict()`` method are
described that way in the run metadata, others by their ``repr``.
"""

from __future__ import annotations

import math

import numpy as np

from whipple.errors import InputError

__all__ = ["TorquePulse", "describe_input", "held_impulse", "sample_input"]


class TorquePulse:
    """Rectangular steer-torque pulse ``T(t)`` (picklable, vectorised).

    Parameters
    ----------
    torque : float
        Torque during the pulse (N m).
    start, duration : float
        Start time and length of the pulse (s); the pulse acts on the steps whose
        start time ``t`` satisfies ``start <= t < start + duration``.
    """

    def __init__(self, torque: float, start: float, duration: float):
        self.torque, self.start, self.duration = float(torque), float(start), float(duration)
        if not all(math.isfinite(x) for x in (self.torque, self.start, self.duration)):
            raise InputError("steer_torque: pulse torque, start and duration must be finite")
        if self.duration <= 0.0:
            raise InputError(f"steer_torque: pulse duration must be positive, got {duration!r}")

    def __call__(self, t):
        on = (np.asarray(t) >= self.start) & (np.asarray(t) < self.start + self.duration)
        if np.ndim(on) == 0:
            return self.torque if bool(on) else 0.0
        return np.where(on, self.torque, 0.0)

    def as_dict(self) -> dict:
        """Plain dict for the run metadata."""
        return {
            "kind": "pulse",
            "torque": self.torque,
            "start": self.start,
            "duration": self.duration,
        }

    def __repr__(self) -> str:
        return f"TorquePulse({self.torque}, {self.start}, {self.duration})"


def describe_input(fn) -> dict | str | None:
    """Metadata description of an input function (``None`` for no input).

    Parameters
    ----------
    fn : callable or None
        The input function (:mod:`sim.inputs`).
    """
    if fn is None:
        return None
    as_dict = getattr(fn, "as_dict", None)
    if callable(as_dict):
        return as_dict()
    return repr(fn)


def sample_input(fn, times: np.ndarray) -> np.ndarray:
    """``fn`` at each of ``times`` (s), vectorised where ``fn`` allows it.

    Parameters
    ----------
    fn : callable
        The input function, of time (s).
    times : ndarray
        Times (s).

    Raises
    ------
    ValueError
        If ``fn`` returns a non-finite value.
    """
    times = np.asarray(times, dtype=float)
    out = None
    try:
        vals = np.asarray(fn(times), dtype=float)
        if vals.shape == times.shape:
            out = vals
    except Exception:  # a scalar-only function: call it per time below
        out = None
    if out is None:
        out = np.fromiter((float(fn(float(t))) for t in times), dtype=float, count=times.size)
    if not np.isfinite(out).all():
        bad = times[~np.isfinite(out)][0]
        raise InputError(f"steer_torque: non-finite torque at t = {bad:g} s")
    return out


def held_impulse(pulse: TorquePulse, dt: float, n_ctl: int, n_steps: int) -> float:
    """The impulse (N m s) a pulse delivers when held per control update, as MuJoCo runs it.

    :meth:`whipple.sim.rollout.Simulator.run` applies ``pulse(t)`` at the start of each
    control interval of ``n_ctl`` steps of ``dt`` for the whole interval, so a pulse that
    is not a whole number of intervals long (or does not start on one) delivers another
    impulse than ``torque * duration``: 0.00015 s at a 0.0001 s step acts on 2 steps.

    Parameters
    ----------
    pulse : TorquePulse
        The pulse (N m, s).
    dt : float
        Time step (s).
    n_ctl : int
        Steps per control update (>= 1).
    n_steps : int
        Steps of the run.

    Returns
    -------
    float
        ``sum(pulse(held * dt)) * dt`` over the run's steps (N m s).
    """
    first = max(0, math.floor(pulse.start / dt) - n_ctl - 1)
    last = min(n_steps, math.ceil((pulse.start + pulse.duration) / dt) + n_ctl + 1)
    if last <= first:
        return 0.0
    steps = np.arange(first, last)
    held = (steps // n_ctl) * n_ctl
    return float(sample_input(pulse, held * dt).sum()) * dt
