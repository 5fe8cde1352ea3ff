"""Inputs of a rollout: steer-torque functions that act at the physics rate.

The steer-torque protocol (every engine follows it: MuJoCo, MJX, MuJoCo Warp, the exact
model, and the adapters of other engines):

* ``None``: no input; a number: a constant torque (N m);
* a plain callable: ``fn(t)`` of the time ``t`` (s), returning the torque (N m);
* an object with the attribute ``needs_state = True`` (a state feedback, e.g.
  :class:`LeanFeedback`): called as ``fn(t, roll, steer, roll_rate, steer_rate)`` (s,
  rad, rad, rad/s, rad/s; Meijaard signs, roll and steer positive to the right) at every
  control update, from the state at that instant, returning the torque (N m). The MuJoCo
  family holds it over the control interval (``control_rate``; default every step); the
  exact model evaluates it at the integrator's state.

The torque is Meijaard's ``T_delta`` (N m, positive steering right), the sign of the
``steer_torque`` trace. :meth:`sim.rollout.Simulator.run` evaluates a time-only input at
every MuJoCo step (unless a ``control_rate`` is given), so a pulse shorter than the record
interval is applied. A function that also accepts an array of times and returns an array
of the same shape (as :class:`TorquePulse` and :class:`TorqueHistory` do) is evaluated once
per chunk of steps; any other callable is called once per step. A feedback is called once
per control update with floats (and, for the records, with arrays where it accepts them).
Inputs with an ``as_dict()`` method are described that way in the run metadata (the
``steer_torque`` entry of the MCAP log), others by their ``repr``.

The input vocabulary of ``whipple simulate`` is that of ``whipple design response``
(:func:`whipple.design.steady.moment_history` parses ``--history``,
:func:`whipple.design.steady.lean_feedback_gains` ``--lean-feedback``): a history's
shape times ``--steer-torque`` (N m, Meijaard's sign), and the law
``T_delta = -(K phi + KD phi')``, which is the report's ``M_psi = K chi + KD chi'``.
"""

from __future__ import annotations

import math

import numpy as np

from whipple.errors import InputError

__all__ = [
    "TorquePulse",
    "ConstantTorque",
    "TorqueHistory",
    "LeanFeedback",
    "steer_input",
    "needs_state",
    "describe_input",
    "input_label",
    "held_impulse",
    "sample_input",
    "sample_state_input",
]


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


class ConstantTorque:
    """A constant steer torque (picklable, vectorised): what a plain number means.

    Parameters
    ----------
    torque : float
        The torque (N m, Meijaard's sign: positive steers right).
    """

    def __init__(self, torque: float):
        self.torque = float(torque)
        if not math.isfinite(self.torque):
            raise InputError(f"steer_torque: must be finite, got {torque!r}")

    def __call__(self, t):
        if np.ndim(t) == 0:
            return self.torque
        return np.full(np.shape(t), self.torque)

    def as_dict(self) -> dict:
        """Plain dict for the run metadata."""
        return {"kind": "constant", "torque": self.torque}

    def __repr__(self) -> str:
        return f"ConstantTorque({self.torque})"


class TorqueHistory:
    """A steer torque with a time history of ``--history`` (picklable, vectorised).

    ``T(t) = torque * shape(t)`` for ``step``, ``ramp:T``, ``pulse:T0,T1`` and ``sine:F``;
    a CSV table gives the torque itself (N m; ``torque`` unused). The parser is that of
    ``whipple design response`` (:func:`whipple.design.steady.moment_history`).

    Parameters
    ----------
    history : str or whipple.design.steady.MomentHistory
        The history (times in s, frequencies in Hz).
    torque : float
        The torque the shape multiplies (N m, Meijaard's sign: positive steers right).
    """

    def __init__(self, history, torque: float = 1.0):
        from whipple.design.steady import moment_history

        self.history = moment_history(history) if isinstance(history, str) else history
        self.torque = float(torque)
        if not math.isfinite(self.torque):
            raise InputError(f"--steer-torque: must be a finite number of N m, got {torque!r}")
        self._scale = 1.0 if self.history.absolute else self.torque

    @property
    def spec(self) -> str:
        """The history's text (``ramp:1``, ``table.csv``, ...)."""
        return self.history.spec

    @property
    def max_step(self) -> float:
        """Largest integration step (s) that resolves the history."""
        return float(self.history.max_step)

    def __call__(self, t):
        out = self._scale * np.asarray(self.history.values(t), dtype=float)
        return float(out) if np.ndim(t) == 0 else out

    def as_dict(self) -> dict:
        """Plain dict for the run metadata (a table's rows included, s and N m)."""
        d = {"kind": "history", "history": self.spec}
        values = self.history.values
        if self.history.absolute:
            d["table"] = np.column_stack([values.ts, values.ms]).tolist()
        else:
            d["torque"] = self.torque
        return d

    def __repr__(self) -> str:
        return f"TorqueHistory({self.spec!r}, {self.torque})"


class LeanFeedback:
    """Lean-to-steer-torque law ``T = -(k_phi phi + k_phidot phi') + history(t)``.

    A state feedback of the protocol in the module docstring (``needs_state = True``):
    called as ``fn(t, roll, steer, roll_rate, steer_rate)`` (s, rad, rad, rad/s, rad/s,
    Meijaard signs), it returns the steer torque (N m, positive steering right); it takes
    arrays as well (vectorised). The gains and signs are those of ``whipple design
    response --lean-feedback K,KD`` (the report's ``M_psi = K chi + KD chi'``, Papadopoulos
    1987 section V: steer torque as a function of the motion), ``K < 0`` steering into
    the lean. Picklable.

    Parameters
    ----------
    k_phi : float
        Lean gain (N m/rad).
    k_phidot : float
        Lean-rate gain (N m s/rad).
    history : callable, float or None
        A time-only input added to the law (:func:`steer_input`: N m, of ``t`` in s).
    """

    needs_state = True

    def __init__(self, k_phi: float, k_phidot: float = 0.0, history=None):
        self.k_phi, self.k_phidot = float(k_phi), float(k_phidot)
        if not (math.isfinite(self.k_phi) and math.isfinite(self.k_phidot)):
            raise InputError(f"--lean-feedback: gains must be finite, got {k_phi!r}, {k_phidot!r}")
        self.history = steer_input(history)
        if needs_state(self.history):
            raise InputError("--lean-feedback: the added history must be a function of time")

    @property
    def max_step(self) -> float:
        """Largest integration step (s) that resolves the added history (inf: any)."""
        return float(getattr(self.history, "max_step", math.inf))

    def __call__(self, t, roll, steer, roll_rate, steer_rate):
        if isinstance(roll, float) and isinstance(roll_rate, float) and np.ndim(t) == 0:
            fb = -(self.k_phi * roll + self.k_phidot * roll_rate)  # one state: plain floats
            return fb if self.history is None else fb + float(self.history(float(t)))
        fb = -(self.k_phi * np.asarray(roll, dtype=float)
               + self.k_phidot * np.asarray(roll_rate, dtype=float))  # fmt: skip
        if self.history is not None:
            fb = fb + (
                sample_input(self.history, t) if np.ndim(t) else float(self.history(float(t)))
            )
        return float(fb) if np.ndim(fb) == 0 else fb

    def as_dict(self) -> dict:
        """Plain dict for the run metadata."""
        return {
            "kind": "lean_feedback",
            "law": "T = -(k_phi*roll + k_phidot*roll_rate) + history(t)",
            "k_phi": self.k_phi,
            "k_phidot": self.k_phidot,
            "history": describe_input(self.history),
        }

    def __repr__(self) -> str:
        return f"LeanFeedback({self.k_phi}, {self.k_phidot}, {self.history!r})"


def needs_state(fn) -> bool:
    """Whether ``fn`` is a state feedback (``fn.needs_state`` is true; see the protocol).

    Parameters
    ----------
    fn : object
        A steer-torque input, or ``None``.
    """
    return bool(getattr(fn, "needs_state", False))


def steer_input(value):
    """The steer-torque input of the protocol (module docstring) for ``value``.

    Parameters
    ----------
    value : None, float, callable
        ``None`` (no input), a constant torque (N m: a :class:`ConstantTorque`), a
        function of time (s) or a state feedback (``needs_state = True``), kept as is.

    Raises
    ------
    InputError
        ``steer_torque: ...`` for anything else, or a non-finite constant.
    """
    if value is None or callable(value):
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InputError(
            f"steer_torque: must be a number (N m), a function of time (s) or a state "
            f"feedback, got {value!r}"
        )
    return ConstantTorque(float(value))


def sample_state_input(fn, t, roll, steer, roll_rate, steer_rate) -> np.ndarray:
    """A state feedback at states (arrays), vectorised where ``fn`` allows it.

    Parameters
    ----------
    fn : callable
        The feedback, ``fn(t, roll, steer, roll_rate, steer_rate)`` (N m).
    t : ndarray
        Times (s).
    roll, steer : ndarray
        Roll and steer (rad), Meijaard signs.
    roll_rate, steer_rate : ndarray
        Their rates (rad/s).

    Raises
    ------
    InputError
        If ``fn`` returns a non-finite value.
    """
    args = [np.asarray(a, dtype=float) for a in (t, roll, steer, roll_rate, steer_rate)]
    times = args[0]
    out = None
    try:
        vals = np.asarray(fn(*args), dtype=float)
        if vals.shape == times.shape:
            out = vals
    except Exception:  # a scalar-only feedback: call it per state below
        out = None
    if out is None:
        out = np.fromiter(
            (float(fn(*(float(a[i]) for a in args))) for i in range(times.size)),
            dtype=float,
            count=times.size,
        )
    if not np.isfinite(out).all():
        bad = times[~np.isfinite(out)][0]
        raise InputError(f"steer_torque: non-finite torque at t = {bad:g} s")
    return out


def describe_input(fn) -> dict | str | None:
    """Metadata description of an input function (``None`` for no input).

    Parameters
    ----------
    fn : callable or None
        The input function (:mod:`sim.inputs`).
    """
    if fn is None:
        return None
    if isinstance(fn, (int, float, np.integer, np.floating)) and not isinstance(fn, bool):
        return ConstantTorque(float(fn)).as_dict()  # a number is a constant torque
    as_dict = getattr(fn, "as_dict", None)
    if callable(as_dict):
        return as_dict()
    return repr(fn)


def input_label(fn) -> str:
    """A short text of a steer-torque input for the command line's summary line.

    Parameters
    ----------
    fn : callable, float or None
        The input (:mod:`sim.inputs`; torques in N m, times in s).
    """
    if fn is None:
        return "no steer torque"
    if isinstance(fn, LeanFeedback):
        law = f"T = -(K phi + KD phi'), K = {fn.k_phi:g} N m/rad, KD = {fn.k_phidot:g} N m s/rad"
        return law if fn.history is None else f"{law} + {input_label(fn.history)}"
    if isinstance(fn, TorqueHistory):
        if fn.history.absolute:
            return f"T from the table {fn.spec}"
        return f"{fn.torque:g} N m x {fn.spec}"
    if isinstance(fn, ConstantTorque):
        return f"{fn.torque:g} N m"
    if isinstance(fn, TorquePulse):
        return f"pulse {fn.torque:g} N m from {fn.start:g} s for {fn.duration:g} s"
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
