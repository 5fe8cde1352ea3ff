"""Rollouts of the exact nonlinear Whipple bicycle (SciPy ``solve_ivp``).

Charts of the speeds
    The state's speeds are roll', steer' and theta_R' (:data:`~.model.STATE_NAMES`), and
    the other rates follow from the contact constraints by a 3x3 solve. That solve is
    singular where theta_R' cannot be chosen freely (the front wheel turned across the
    rear frame, steer near 90 degrees, the front contact on the rear wheel's line), though
    the bicycle moves through such states with finite rates. The run therefore integrates
    in *charts* (:data:`~.model.CHARTS`): the third speed is theta_R', theta_F' or yaw',
    and when the current chart's conditioning (:meth:`~.model.Whipple.conditioning`) falls
    below :data:`SWITCH_CONDITIONING` the integration stops at that instant (an event),
    converts the state exactly to the best-conditioned chart, and goes on. The records
    are in the standard chart whatever chart integrated them. Only where every chart is
    singular (conditioning below :data:`SINGULAR_CONDITIONING`), or the front wheel lies
    flat (:meth:`~.model.Whipple.front_axle_tilt` below :data:`FLAT_TILT`: the knife-edge
    contact point is undefined), does the run stop with :class:`SingularConfiguration`.
    A run that never leaves the standard chart is unchanged, number for number.

Integrator
    DOP853 (Dormand-Prince 8(5,3)): the equations are not stiff (the fastest linear
    eigenvalue of the benchmark at 0-10 m/s is the castor mode, |s| < 20 1/s, and the
    exact model adds only the wheel spins, which are cyclic and enter no equation), so an
    explicit high-order method is the cheapest way to the accuracy asked for. The default
    tolerances ``rtol = atol = 1e-10`` keep the relative energy error of a 10 s rollout
    of the benchmark below 1e-10 and the front-contact height below 1e-12 m (see
    ``tests/test_nonlinear.py``); ``atol`` applies to every state entry (m, rad, rad/s),
    all of order 0.1-100 here.

Recorded traces
    The names, units and signs of the MuJoCo engine's :data:`whipple.sim.rollout.TRACE_NAMES`
    (Meijaard axes; ``speed`` the forward speed of the rear contact point, ``x``, ``y`` the
    rear contact point, ``energy`` kinetic plus gravitational with zero at ground level),
    the slip speeds being the material contact-point speeds of this model (zero to
    rounding), the wheel angles ``rear_wheel``, ``front_wheel`` (rad, relative to their
    frames), and in addition ``pitch_rate``, ``rear_wheel_rate``, ``front_wheel_rate``
    (rad/s, relative to their frames),
    ``lean_torque`` (N m), ``front_x``, ``front_y`` (m, front contact point) and
    ``constraint`` (m, the front contact height, zero to rounding).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from whipple.errors import InputError, RunError
from whipple.linear.conventions import (
    DEFAULT_FALL_ANGLE,
    TRACE_NAMES,
    TRACE_UNITS,
    TraceAccess,
)
from whipple.linear.parameters import ParameterSet

from .model import CHART_NAMES, CHARTS, COORDINATE_NAMES, ROLL, STATE_NAMES, THR, Whipple

__all__ = [
    "DEFAULT_FALL_ANGLE",
    "DEFAULT_RTOL",
    "DEFAULT_ATOL",
    "TRACE_UNITS",
    "TRACE_NAMES",
    "EXTRA_TRACE_UNITS",
    "SolverError",
    "SingularConfiguration",
    "SINGULAR_CONDITIONING",
    "SWITCH_CONDITIONING",
    "FLAT_TILT",
    "BatchRollouts",
    "ExactRollout",
    "simulate",
    "simulate_many",
    "traces",
]

#: Default relative and absolute tolerances of ``solve_ivp`` (see the module docstring).
DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-10
#: The integration changes chart when the current chart's conditioning
#: (:meth:`~whipple.nonlinear.model.Whipple.conditioning`) falls below this.
SWITCH_CONDITIONING = 0.02
#: The run stops with :class:`SingularConfiguration` where every chart's conditioning is
#: below this.
SINGULAR_CONDITIONING = 1e-3
#: ... or where the front wheel lies flat: the horizontal length of its axle's unit vector
#: (:meth:`~whipple.nonlinear.model.Whipple.front_axle_tilt`) below this.
FLAT_TILT = 1e-3

#: Traces only the exact model records.
EXTRA_TRACE_UNITS: dict[str, str] = {
    "pitch_rate": "rad/s",
    "rear_wheel_rate": "rad/s",
    "front_wheel_rate": "rad/s",
    "lean_torque": "N m",
    "front_x": "m",
    "front_y": "m",
    "constraint": "m",
}

Torque = Callable[[float], float] | float | None


class SolverError(RunError):
    """The integrator failed (step size underflow, non-finite state)."""


class SingularConfiguration(SolverError):
    """The motion reached a configuration where the contact constraints are singular.

    Parameters
    ----------
    message : str
        What happened, where.
    rollout : ExactRollout
        The records up to the singular configuration.

    Attributes
    ----------
    rollout : ExactRollout
        The records up to the singular configuration.
    """

    def __init__(self, message: str, rollout: ExactRollout) -> None:
        super().__init__(message)
        self.rollout = rollout


class _NonFinite(RunError, ArithmeticError):
    """Raised inside the right-hand side to stop ``solve_ivp`` at a non-finite derivative."""


@dataclass
class ExactRollout(TraceAccess):
    """Result of one exact rollout.

    Attributes
    ----------
    traces : dict of str to ndarray
        :data:`TRACE_NAMES` and :data:`EXTRA_TRACE_UNITS`, one value per record.
    states : ndarray, shape (n_records, 11)
        The state at each record (:data:`whipple.nonlinear.model.STATE_NAMES`).
    status : str
        ``"completed"``, ``"fallen"`` or (with ``on_singular="stop"``) ``"singular"``.
    fall_time : float or None
        Time (s) at which ``|roll|`` reached the fall angle (located by the event
        function to the integrator's accuracy); the last record is at that time.
    speed : float
        Initial forward speed of the rear contact (m/s).
    duration : float
        Requested duration (s).
    rtol, atol : float
        Integrator tolerances.
    nfev : int
        Evaluations of the state derivative.
    cpu_time : float
        Process CPU time of the integration (s), without the trace computation.
    record_rate : float
        Records per second (Hz).
    wall_time : float
        Wall-clock time of the integration (s).
    metadata : dict
        ``engine`` (``"exact"``), ``method``, ``coordinates``, tolerances, ``fast``
        (whether the compiled path ran) and ``chart_changes`` (``t``, ``from``, ``to``
        of each change of the third independent speed).
    """

    traces: dict[str, np.ndarray]
    states: np.ndarray
    status: str
    fall_time: float | None
    speed: float
    duration: float
    rtol: float
    atol: float
    nfev: int
    cpu_time: float
    record_rate: float = 200.0
    wall_time: float = 0.0
    metadata: dict = field(default_factory=dict)


def _as_function(torque: Torque, name: str) -> Callable[[float], float] | None:
    if torque is None:
        return None
    if callable(torque):
        return torque
    value = float(torque)
    if not math.isfinite(value):
        raise InputError(f"{name}: must be finite, got {torque!r}")
    return lambda _t: value


def traces(
    model: Whipple,
    t: np.ndarray,
    states: np.ndarray,
    lean_torque: np.ndarray | None = None,
    steer_torque: np.ndarray | None = None,
    charts: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Recorded quantities of a batch of states (vectorised).

    Parameters
    ----------
    model : Whipple
    t : ndarray, shape (n,)
        Times (s).
    states : ndarray, shape (n, 11)
        States.
    lean_torque, steer_torque : ndarray, shape (n,), optional
        Applied torques (N m); zero when omitted.
    charts : ndarray of int, shape (n,), optional
        The chart of each state's third speed (:data:`~.model.CHARTS`); the standard
        chart (theta_R') when omitted.

    Returns
    -------
    dict of str to ndarray, shape (n,)
        :data:`TRACE_NAMES` and :data:`EXTRA_TRACE_UNITS` (see the module docstring).
    """
    s = np.asarray(states, dtype=float)
    y = tuple(s[:, i] for i in range(s.shape[1]))
    zero = np.zeros(s.shape[0])
    lt = zero if lean_torque is None else np.asarray(lean_torque, dtype=float)
    st = zero if steer_torque is None else np.asarray(steer_torque, dtype=float)
    ch = np.full(s.shape[0], THR) if charts is None else np.asarray(charts)
    qd = [np.zeros(s.shape[0]) for _ in range(8)]
    vf = [np.zeros(s.shape[0]) for _ in range(3)]
    energy = np.zeros(s.shape[0])
    for c in np.unique(ch):
        sel = ch == c
        ys = tuple(v[sel] for v in y)
        for dst, src in zip(qd, model.rates(ys, int(c)), strict=True):
            dst[sel] = src
        for dst, src in zip(vf, model.front_contact_velocity(ys, int(c)), strict=True):
            dst[sel] = src
        energy[sel] = model.energy(ys, int(c))
    pts = model.points(y)
    slip_front = np.hypot(vf[0], vf[1])
    slip_rear = np.zeros_like(slip_front)  # the rear contact rates are solved exactly
    out = {
        "t": np.asarray(t, dtype=float),
        "roll": s[:, 3].copy(),
        "steer": s[:, 5].copy(),
        "roll_rate": s[:, 8].copy(),
        "steer_rate": s[:, 9].copy(),
        "yaw": s[:, 2].copy(),
        "yaw_rate": np.asarray(qd[2], dtype=float),
        "pitch": s[:, 4].copy(),
        "speed": -model.rR * (qd[4] + qd[6]),
        "x": s[:, 0].copy(),
        "y": s[:, 1].copy(),
        "energy": energy,
        "slip_rear": slip_rear,
        "slip_front": slip_front,
        "slip": np.maximum(slip_rear, slip_front),
        "steer_torque": st + zero,
        "pitch_rate": np.asarray(qd[4], dtype=float),
        "rear_wheel": s[:, 6].copy(),
        "front_wheel": s[:, 7].copy(),
        "rear_wheel_rate": np.asarray(qd[THR], dtype=float),
        "front_wheel_rate": np.asarray(qd[7], dtype=float),
        "lean_torque": lt + zero,
        "front_x": np.asarray(pts["front_contact"][0], dtype=float),
        "front_y": np.asarray(pts["front_contact"][1], dtype=float),
        "constraint": np.asarray(pts["front_contact"][2], dtype=float),
    }
    return out


def simulate(
    p: ParameterSet | Whipple,
    speed: float,
    duration: float,
    perturbation: Any = None,
    *,
    roll: float = 0.0,
    steer: float = 0.0,
    roll_rate: float = 0.0,
    steer_rate: float = 0.0,
    state: np.ndarray | None = None,
    lean_torque: Torque = None,
    steer_torque: Torque = None,
    fall_angle: float = DEFAULT_FALL_ANGLE,
    record_rate: float = 200.0,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    method: str = "DOP853",
    on_singular: str = "raise",
    max_step: float = 0.2,
    fast: bool | None = None,
) -> ExactRollout:
    """Integrate the exact model from a constraint-consistent start and record.

    Parameters
    ----------
    p : ParameterSet or Whipple
        The bicycle.
    speed : float
        Initial forward speed of the rear contact point (m/s).
    duration : float
        Simulated time (s), positive.
    perturbation : object, optional
        Anything with ``roll``, ``steer``, ``roll_rate`` and ``steer_rate`` attributes
        (e.g. ``whipple.sim.state.Perturbation``, as the MuJoCo engine takes): the start,
        in place of the four keywords below.
    roll, steer, roll_rate, steer_rate : float
        Initial roll and steer (rad) and their rates (rad/s); the pitch is solved from
        the front contact and the rear-wheel rate set to give ``speed``.
    state : ndarray, shape (11,), optional
        Start from this state instead (its pitch must satisfy the constraint; ``speed``
        and the angles above are then ignored except for the record).
    lean_torque, steer_torque : callable or float, optional
        ``T(t)`` (N m) as functions of time (s), or constants: the lean torque on the
        rear frame about its roll axis and the steer torque between the frames, both
        positive to the right. A ``steer_torque`` with ``needs_state = True`` (a state
        feedback, the protocol of :mod:`whipple.sim.inputs`) is called as
        ``fn(t, roll, steer, roll_rate, steer_rate)`` (s, rad, rad, rad/s, rad/s) with
        the integrator's state at every evaluation of the derivative.
    fall_angle : float
        The run stops when ``|roll|`` reaches this lean (rad).
    record_rate : float
        Records per second (Hz); records at ``k / record_rate`` plus the end.
    rtol, atol : float
        Tolerances of ``solve_ivp``.
    method : str
        ``solve_ivp`` method (``"DOP853"``, ``"Radau"``, ...).
    max_step : float
        Largest integrator step (s). The records are read from the integrator's dense
        output, whose error grows with the step: in a steady motion (a steady turn) the
        steps would grow to seconds and the records err by up to 4e-7 rad at the default
        tolerance; 0.2 s keeps them at rounding (5e-14 rad) and is longer than the steps
        of any rollout with motion in it (which it then leaves unchanged).
    on_singular : str
        Where the motion reaches a genuine singularity before a fall (the front wheel flat
        on the ground, or no chart of the speeds regular: see the module docstring; the
        steer passing 90 degrees is not one): ``"raise"`` :class:`SingularConfiguration`
        carrying the records, or ``"stop"`` and return them with ``status == "singular"``.
    fast : bool or None
        Use the compiled derivative of :mod:`whipple.nonlinear.fast` (needs the ``fast``
        extra, numba): ``None`` where it is installed, ``True`` always (an
        :class:`~whipple.errors.InputError` without numba), ``False`` never (the pure
        Python path). Both give the same motion to about 1e-12 (rounding).

    Returns
    -------
    ExactRollout

    Raises
    ------
    InputError
        A bad argument (the message names it) or a state the constraints cannot
        satisfy (:class:`~whipple.nonlinear.model.ConstraintError`); both are also
        ``ValueError``.
    SolverError
        (a :class:`~whipple.errors.RunError`) The integrator failed, or
        (:class:`SingularConfiguration`, with the records so far) the motion reached a
        genuine singularity (the front wheel flat) before falling.
    """
    model = p if isinstance(p, Whipple) else Whipple(p)
    for name, value in (("duration", duration), ("record_rate", record_rate),
                        ("fall_angle", fall_angle), ("rtol", rtol), ("atol", atol),
                        ("max_step", max_step)):  # fmt: skip
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise InputError(f"{name}: must be a positive finite number, got {value!r}")
    if not math.isfinite(float(speed)):
        raise InputError(f"speed: must be finite, got {speed!r}")
    if on_singular not in ("raise", "stop"):
        raise InputError(f"on_singular: must be 'raise' or 'stop', got {on_singular!r}")
    if perturbation is not None:
        if roll or steer or roll_rate or steer_rate:
            raise InputError("perturbation: give either a perturbation or roll/steer keywords")
        roll, steer = float(perturbation.roll), float(perturbation.steer)
        roll_rate, steer_rate = float(perturbation.roll_rate), float(perturbation.steer_rate)
    lt = _as_function(lean_torque, "lean_torque")
    st = _as_function(steer_torque, "steer_torque")
    if state is None:
        y0 = model.initial_state(roll, steer, roll_rate, steer_rate, speed)
    else:
        y0 = np.asarray(state, dtype=float)
        if y0.shape != (len(STATE_NAMES),) or not np.all(np.isfinite(y0)):
            raise InputError(f"state: must be {len(STATE_NAMES)} finite numbers")
        res = model.holonomic(y0[3], y0[4], y0[5])
        if abs(res) > 1e-9:
            raise InputError(
                f"state: the front wheel is {res:.3g} m from the ground (pitch inconsistent)"
            )
    if abs(y0[ROLL]) >= fall_angle:
        raise InputError(f"roll: initial |roll| {abs(y0[ROLL]):.6g} rad is past fall_angle")

    lt_ = lt or (lambda _t: 0.0)
    st_ = st or (lambda _t: 0.0)
    torqued = lt is not None or st is not None
    # A state feedback (whipple.sim.inputs protocol): fn(t, roll, steer, roll_rate,
    # steer_rate), here from the integrator's state (the same entries in every chart).
    st_state = bool(getattr(steer_torque, "needs_state", False))

    def steer_at(t: float, y) -> float:
        if st_state:
            return float(st_(t, y[ROLL], y[5], y[8], y[9]))
        return float(st_(t))

    use_fast = _use_fast(fast)

    def make_fun(chart: int) -> Callable[[float, np.ndarray], Any]:
        if use_fast:  # solve_ivp on the compiled derivative (time-dependent torques)
            from . import fast as _fast

            dfast, params = _fast.compiled().deriv, _fast.pack(model)

            def fun_fast(t: float, y: np.ndarray) -> np.ndarray:
                d = dfast(chart, y, float(lt_(t)), steer_at(t, y), params)
                if not math.isfinite(d[11]):
                    raise _NonFinite(f"solver: the state derivative is not finite at t = {t:.6g} s")
                return d[:11]

            return fun_fast
        deriv = model.derivative

        def fun(t: float, y: np.ndarray) -> list[float]:
            if torqued:
                d = deriv(y.tolist(), float(lt_(t)), steer_at(t, y), chart)
            else:
                d = deriv(y.tolist(), 0.0, 0.0, chart)
            if not math.isfinite(math.fsum(d)):  # a NaN step would stall solve_ivp
                raise _NonFinite(f"solver: the state derivative is not finite at t = {t:.6g} s")
            return d

        return fun

    def fall(_t: float, y: np.ndarray) -> float:
        return fall_angle - abs(y[ROLL])

    fall.terminal = True  # type: ignore[attr-defined]

    def flat(_t: float, y: np.ndarray) -> float:
        return model.front_axle_tilt(y.tolist()) - FLAT_TILT

    flat.terminal = True  # type: ignore[attr-defined]
    n = math.floor(duration * record_rate + 1e-9)
    t_eval = np.arange(n + 1) / record_rate
    if t_eval[-1] < duration - 1e-12:
        t_eval = np.append(t_eval, duration)

    def best_chart(y: list[float]) -> tuple[int, float]:
        conds = [float(model.conditioning(y, c)) for c in CHARTS]
        i = int(np.argmax(conds))
        return CHARTS[i], conds[i]

    chart = THR
    y = y0.tolist()
    if model.conditioning(y, THR) < SWITCH_CONDITIONING:
        chart, _ = best_chart(y)
        y = model.to_chart(y, chart)
    t0 = 0.0
    ts: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    cs: list[np.ndarray] = []
    changes: list[dict[str, Any]] = []
    nfev = 0
    fall_time = None
    status = "completed"
    singular_reason = ""
    compiled_run = use_fast and not (callable(lean_torque) or callable(steer_torque))
    cpu0, wall0 = time.process_time(), time.perf_counter()
    if compiled_run:
        from . import fast as _fast

        code, t, internal, charts, nfev, ch = _fast.run(
            _fast.pack(model), np.array(y), chart, duration, t_eval, fall_angle,
            float(lt_(0.0)), float(st_(0.0)), rtol, atol, max_step,
            SWITCH_CONDITIONING, SINGULAR_CONDITIONING, FLAT_TILT,
        )  # fmt: skip
        if code == -2:
            raise SolverError("solver: the state derivative is not finite")
        if code == -1:
            raise SolverError("solver: Required step size is less than spacing between numbers.")
        changes = [{"t": float(r[0]), "from": CHART_NAMES[int(r[1])],
                    "to": CHART_NAMES[int(r[2])]} for r in ch]  # fmt: skip
        if code == 1:
            fall_time, status = float(t[-1]), "fallen"
        elif code in (2, 3):
            status = "singular"
            singular_reason = _REASONS[code]
        ts, ys, cs = [t], [internal], [charts]
        if t.size == 0 or not np.all(np.isfinite(internal)):
            raise SolverError("solver: the state became non-finite")
    while not compiled_run:

        def switch(_t: float, yy: np.ndarray, chart: int = chart, cond=model.conditioning) -> float:
            return cond(yy.tolist(), chart) - SWITCH_CONDITIONING

        switch.terminal = True  # type: ignore[attr-defined]
        te = t_eval[t_eval > t0] if ts else t_eval
        try:
            sol = solve_ivp(make_fun(chart), (t0, duration), np.array(y), method=method, t_eval=te,
                            events=(fall, switch, flat), rtol=rtol, atol=atol,
                            max_step=max_step)  # fmt: skip
        except _NonFinite as exc:
            raise SolverError(str(exc)) from None
        except (ZeroDivisionError, OverflowError) as exc:
            raise SolverError(f"solver: the integration failed ({exc})") from None
        if sol.status == -1:
            raise SolverError(f"solver: {sol.message}")
        nfev += int(sol.nfev)
        ts.append(sol.t)
        ys.append(sol.y.T)
        cs.append(np.full(sol.t.size, chart))
        if sol.status != 1:
            break
        k = next(i for i in range(3) if len(sol.t_events[i]))
        te_, ye_ = float(sol.t_events[k][0]), sol.y_events[k][0]
        if k == 1:
            new, c_new = best_chart(ye_.tolist())
            if c_new >= 2.0 * SWITCH_CONDITIONING:
                changes.append({"t": te_, "from": CHART_NAMES[chart], "to": CHART_NAMES[new]})
                y = model.to_chart(ye_.tolist(), new, chart)
                chart, t0 = new, te_
                continue
            singular_reason = _REASONS[3]
        elif k == 2:
            singular_reason = _REASONS[2]
        ts.append(np.array([te_]))
        ys.append(ye_[None, :])
        cs.append(np.array([chart]))
        if k == 0:
            fall_time, status = te_, "fallen"
        else:
            status = "singular"
        break

    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    t = np.concatenate(ts)
    internal = np.vstack(ys)
    charts = np.concatenate(cs)
    if not np.all(np.isfinite(internal)):
        raise SolverError("solver: the state became non-finite")
    states = internal.copy()
    for c in CHARTS:
        sel = charts == c
        if c != THR and sel.any():
            states[sel, 10] = model.rates(tuple(internal[sel].T), c)[THR]
    ltv = None if lt is None else np.array([float(lt(x)) for x in t])
    if st is None:
        stv = None
    elif st_state:
        stv = np.array([steer_at(x, row) for x, row in zip(t, internal, strict=True)])
    else:
        stv = np.array([float(st(x)) for x in t])
    tr = traces(model, t, internal, ltv, stv, charts)
    out = ExactRollout(
        traces=tr,
        states=states,
        status=status,
        fall_time=fall_time,
        speed=float(speed),
        duration=float(duration),
        rtol=float(rtol),
        atol=float(atol),
        nfev=nfev,
        cpu_time=cpu,
        record_rate=float(record_rate),
        wall_time=wall,
        metadata={
            "engine": "exact",
            "method": method,
            "rtol": float(rtol),
            "atol": float(atol),
            "max_step": float(max_step),
            "coordinates": list(COORDINATE_NAMES),
            "chart_changes": changes,
            "fast": use_fast,
            "parameters": dict(model.parameters),
        },
    )
    if status == "singular" and on_singular == "raise":
        y = states[-1]
        raise SingularConfiguration(
            f"solver: singular contact constraints at t = {t[-1]:.6g} s (steer {y[5]:.4g} "
            f"rad, roll {y[3]:.4g} rad: {singular_reason})",
            out,
        )
    return out


_REASONS = {
    2: "the front wheel lies flat on the ground",
    3: "no chart of the contact constraints is regular",
}


def _use_fast(fast: bool | None) -> bool:
    """Whether to use the compiled derivative (:mod:`.fast`): ``None`` where available."""
    if fast is False:
        return False
    from . import fast as _fast

    if _fast.available():
        return True
    if fast:
        raise InputError("fast: the compiled path needs numba (pip install 'whipple-rig[fast]')")
    return False


@dataclass
class BatchRollouts:
    """Results of :func:`simulate_many`, one entry per rollout.

    Attributes
    ----------
    status : list of str
        ``"completed"``, ``"fallen"``, ``"singular"`` (a genuine singularity: the front
        wheel flat, or no regular chart) or ``"failed"`` (the integrator gave up; see
        ``messages``).
    fall_time : ndarray, shape (n,)
        Time (s) of the fall event, NaN where none.
    t_end : ndarray, shape (n,)
        Time (s) of the last state.
    final : ndarray, shape (n, 11)
        The last state (:data:`~.model.STATE_NAMES`, standard chart).
    nfev : ndarray of int, shape (n,)
        Derivative evaluations.
    chart_changes : ndarray of int, shape (n,)
        How often each run changed chart.
    messages : list of str
        Why a run stopped short ("" for completed and fallen runs).
    t : ndarray, shape (m,) or None
        Record times (s), with ``record_rate``.
    states : ndarray, shape (n, m, 11) or None
        Records (standard chart), NaN after a run's stop; the stop itself is in ``final``.
    cpu_time : float
        Process CPU time of the whole batch (s).
    fast : bool
        Whether the compiled path ran.
    """

    status: list[str]
    fall_time: np.ndarray
    t_end: np.ndarray
    final: np.ndarray
    nfev: np.ndarray
    chart_changes: np.ndarray
    messages: list[str]
    t: np.ndarray | None
    states: np.ndarray | None
    cpu_time: float
    fast: bool


def _standard(model: Whipple, internal: np.ndarray, charts: np.ndarray) -> np.ndarray:
    out = internal.copy()
    for c in CHARTS:
        sel = charts == c
        if c != THR and sel.any():
            out[sel, 10] = model.rates(tuple(internal[sel].T), c)[THR]
    return out


def simulate_many(
    bicycles: ParameterSet | Whipple | list,
    speed: Any,
    duration: float,
    *,
    roll: Any = 0.0,
    steer: Any = 0.0,
    roll_rate: Any = 0.0,
    steer_rate: Any = 0.0,
    lean_torque: Any = 0.0,
    steer_torque: Any = 0.0,
    fall_angle: float = DEFAULT_FALL_ANGLE,
    record_rate: float | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    max_step: float = 0.2,
    fast: bool | None = None,
) -> BatchRollouts:
    """Many exact rollouts in one call: bicycles and starts broadcast against each other.

    Each run is the rollout of :func:`simulate` (the same charts, events and integrator;
    on the compiled path the loop stays in compiled code but for the start and the
    record conversion), and each has its own status and events: a run that fails or meets
    a genuine singularity is reported in ``status`` and ``messages``, not raised.

    Parameters
    ----------
    bicycles : ParameterSet, Whipple, or a sequence of them
        One bicycle for every run, or one per run.
    speed, roll, steer, roll_rate, steer_rate : float or array_like
        Starts as in :func:`simulate` (m/s, rad, rad/s), broadcast to the number of runs.
    lean_torque, steer_torque : float or array_like
        Constant torques (N m), broadcast likewise.
    duration : float
        Simulated time of each run (s).
    fall_angle : float
        Lean (rad) at which a run stops as fallen, as in :func:`simulate`.
    rtol, atol : float
        Integrator tolerances, as in :func:`simulate` (relative; absolute in the
        states' units).
    max_step : float
        Largest integrator step (s), as in :func:`simulate`.
    fast : bool or None
        The compiled path, as in :func:`simulate`.
    record_rate : float, optional
        Records per second (Hz) on a grid shared by all runs; only the final states when
        omitted.

    Returns
    -------
    BatchRollouts

    Raises
    ------
    InputError
        A bad argument, or a start the constraints cannot satisfy (the message names
        the run).
    """
    models = [bicycles] if isinstance(bicycles, ParameterSet | Whipple) else list(bicycles)
    models = [m if isinstance(m, Whipple) else Whipple(m) for m in models]
    cols = [np.atleast_1d(np.asarray(v, dtype=float)) for v in
            (speed, roll, steer, roll_rate, steer_rate, lean_torque, steer_torque)]  # fmt: skip
    try:
        n = int(np.broadcast_shapes(*(c.shape for c in cols), (len(models),))[0])
    except ValueError:
        raise InputError("simulate_many: the bicycles and starts do not broadcast") from None
    cols = [np.broadcast_to(c, (n,)) for c in cols]
    if len(models) == 1:
        models = models * n
    elif len(models) != n:
        raise InputError("simulate_many: give one bicycle or one per run")
    for name, value in (("duration", duration), ("fall_angle", fall_angle), ("rtol", rtol),
                        ("atol", atol), ("max_step", max_step)):  # fmt: skip
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise InputError(f"{name}: must be a positive finite number, got {value!r}")
    if not all(np.all(np.isfinite(c)) for c in cols):
        raise InputError("simulate_many: starts and torques must be finite")
    use_fast = _use_fast(fast)
    if record_rate is not None:
        m = math.floor(duration * record_rate + 1e-9)
        t_rec = np.arange(m + 1) / record_rate
        if t_rec[-1] < duration - 1e-12:
            t_rec = np.append(t_rec, duration)
    else:
        t_rec = np.array([0.0, float(duration)])
    states = np.full((n, t_rec.size, 11), np.nan) if record_rate is not None else None
    status: list[str] = []
    messages: list[str] = []
    fall_time = np.full(n, np.nan)
    t_end = np.zeros(n)
    final = np.zeros((n, 11))
    nfev = np.zeros(n, dtype=int)
    nch = np.zeros(n, dtype=int)
    packed: dict[int, np.ndarray] = {}
    cpu0 = time.process_time()
    for i in range(n):
        model = models[i]
        sp, r0, s0, rr, sr, lt, st = (float(c[i]) for c in cols)
        try:
            y0 = model.initial_state(r0, s0, rr, sr, sp)
        except InputError as exc:
            raise InputError(f"run {i}: {exc}") from None
        if abs(y0[ROLL]) >= fall_angle:
            raise InputError(f"run {i}: initial |roll| {abs(y0[ROLL]):.6g} rad is past fall_angle")
        msg = ""
        if use_fast:
            from . import fast as _fast

            p = packed.setdefault(id(model), _fast.pack(model))
            y = y0.tolist()
            chart = THR
            if model.conditioning(y, THR) < SWITCH_CONDITIONING:
                conds = [float(model.conditioning(y, c)) for c in CHARTS]
                chart = CHARTS[int(np.argmax(conds))]
                y = model.to_chart(y, chart)
            code, t, internal, charts, ne, ch = _fast.run(
                p, np.array(y), chart, duration, t_rec, fall_angle, lt, st, rtol, atol,
                max_step, SWITCH_CONDITIONING, SINGULAR_CONDITIONING, FLAT_TILT,
            )  # fmt: skip
            nfev[i], nch[i] = ne, len(ch)
            if code < 0 or t.size == 0:
                status.append("failed")
                messages.append("solver: the integration failed")
                continue
            st_ = {0: "completed", 1: "fallen"}.get(code, "singular")
            if code in (2, 3):
                msg = f"solver: singular contact constraints ({_REASONS[code]})"
            std = _standard(model, internal, charts)
            t_end[i], final[i] = t[-1], std[-1]
            if code == 1:
                fall_time[i] = t[-1]
            if states is not None:
                k = t.size - (0 if code == 0 else 1)  # the event record is not on the grid
                states[i, :k] = std[:k]
        else:
            try:
                r = simulate(model, sp, duration, state=y0, lean_torque=lt or None,
                             steer_torque=st or None, fall_angle=fall_angle,
                             record_rate=record_rate or 1.0 / duration, rtol=rtol, atol=atol,
                             max_step=max_step, on_singular="stop", fast=False)  # fmt: skip
            except SolverError as exc:
                status.append("failed")
                messages.append(str(exc))
                continue
            st_ = r.status
            nfev[i] = r.nfev
            nch[i] = len(r.metadata["chart_changes"])
            t_end[i], final[i] = r.t[-1], r.states[-1]
            if r.fall_time is not None:
                fall_time[i] = r.fall_time
            if st_ == "singular":
                msg = "solver: singular contact constraints"
            if states is not None:
                k = r.t.size - (0 if st_ == "completed" else 1)
                states[i, :k] = r.states[:k]
        status.append(st_)
        messages.append(msg)
    return BatchRollouts(
        status=status,
        fall_time=fall_time,
        t_end=t_end,
        final=final,
        nfev=nfev,
        chart_changes=nch,
        messages=messages,
        t=t_rec if record_rate is not None else None,
        states=states,
        cpu_time=time.process_time() - cpu0,
        fast=use_fast,
    )
