"""No-hands coasting rollouts of the MuJoCo bicycle.

A rollout starts from :func:`sim.state.initial_state` (upright at speed ``v`` with the
wheels rolling, plus a :class:`~sim.state.Perturbation`, lowered by the contacts'
equilibrium depth so both act from the first step), steps MuJoCo in C through
``mujoco.rollout`` in chunks of at most 1000 steps (bitwise the same as ``mj_step``),
which returns the state after every step, keeps the raw ``qpos``/``qvel`` of each record
and computes the observables of :func:`sim.kinematics.observe` per block of records, so
recording costs a few percent of stepping and memory is what :func:`record_bytes` says.

Safety: the fall angle and finiteness are checked at every step, whatever the record
rate; every MuJoCo warning (bad ``qpos``/``qvel``/``qacc``, full contact or constraint
buffers, bad inertia or control) raises :class:`SimulationError`; the model disables
MuJoCo's auto-reset, so a blown-up state is never silently replaced. A bicycle whose lean
exceeds ``fall_angle`` stops the rollout cleanly with ``status == "fallen"``; one that
stays upright but leaves the physical limits (:data:`SLIP_LIMIT`, :data:`ENERGY_LIMIT`,
:data:`CONTACT_LIMIT`) ends ``"suspect"``. Inputs (``steer_torque``, the protocol of
:mod:`sim.inputs`) act at every step: a function of time is sampled per chunk, a state
feedback is evaluated from the state at the start of every control interval, which is
then stepped on its own (:meth:`Simulator._advance_feedback`).
The chunks bound how long Ctrl-C or SIGTERM (:mod:`sim.signals`) wait.

Determinism: the same model, inputs and profile give bitwise-identical traces (MuJoCo is
single-threaded and deterministic; nothing here draws random numbers).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from whipple.errors import InputError, RunError
from whipple.linear.conventions import (
    DEFAULT_FALL_ANGLE,
    TRACE_NAMES,
    TRACE_UNITS,
    TraceAccess,
)
from whipple.linear.parameters import ParameterSet
from whipple.models.mjcf import BuiltModel, build, build_from_xml
from whipple.models.profiles import Profile, get_profile

from .inputs import describe_input, needs_state, sample_input, sample_state_input, steer_input
from .kinematics import Geometry, contact_points, lean_steer_state, observe
from .signals import deferred_signals
from .state import Perturbation, initial_state

__all__ = [
    "SimulationError",
    "Rollout",
    "Simulator",
    "simulate",
    "TRACE_NAMES",
    "TRACE_UNITS",
    "DEFAULT_FALL_ANGLE",
    "SLIP_LIMIT",
    "ENERGY_LIMIT",
    "CONTACT_LIMIT",
    "MEASURED_MUJOCO_VERSIONS",
    "record_bytes",
]


_WARNINGS = tuple(mujoco.mjtWarning(i).name for i in range(int(mujoco.mjtWarning.mjNWARNING)))


class SimulationError(RunError):
    """MuJoCo reported a warning or the state became non-finite: the result would be wrong."""


#: The first MuJoCo warning text since the last reset, collected while a simulator runs
#: (MuJoCo would print it to stderr; here every warning stops the run with a
#: SimulationError that quotes it instead).
_warning_text: list[str] = []


def _on_mujoco_warning(text: str) -> None:
    if not _warning_text:
        _warning_text.append(" ".join(str(text).split()))


@contextlib.contextmanager
def collecting_warnings():
    """Within the block, MuJoCo's warning texts are kept for :class:`SimulationError`.

    The process's previous warning handler (MuJoCo's default prints to stderr) is
    restored on exit, so other users of MuJoCo in the process are unaffected.
    """
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(_on_mujoco_warning)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)


def _collecting(fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with collecting_warnings():
            return fn(*args, **kwargs)

    return wrapper


@dataclass
class Rollout(TraceAccess):
    """Result of one rollout.

    Attributes
    ----------
    traces : dict of str to ndarray
        Recorded signals of :data:`TRACE_NAMES` (units in :data:`TRACE_UNITS`), one
        value per record.
    qpos, qvel : ndarray, shape (n_records, nq) and (n_records, nv)
        Raw MuJoCo state at each record.
    status : str
        ``"completed"``, ``"fallen"`` or ``"suspect"`` (a physical check failed: see
        ``warnings``).
    fall_time : float or None
        Time (s) of the first step with ``|roll| > fall_angle`` (the last record).
    speed : float
        Initial rolling speed (m/s).
    duration : float
        Requested duration (s).
    perturbation : Perturbation
        The start deviation.
    profile : Profile
        The numerical settings.
    record_rate : float
        Records per second (Hz).
    n_steps : int
        MuJoCo steps taken (up to the last record).
    wall_time : float
        Wall-clock time of the stepping loop (s).
    metadata : dict
        Parameters, profile, inertia adjustments, versions (see :func:`run_metadata`),
        the input and its applied impulse, the physical checks.
    warnings : list of str
        Physical checks beyond their limits (:data:`SLIP_LIMIT` and the others).
    """

    traces: dict[str, np.ndarray]
    qpos: np.ndarray
    qvel: np.ndarray
    status: str
    fall_time: float | None
    speed: float
    duration: float
    perturbation: Perturbation
    profile: Profile
    record_rate: float
    n_steps: int
    wall_time: float
    metadata: dict = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


#: Largest memory (bytes) that the records of one rollout may take.
_MAX_TRACE_BYTES = 4 * 2**30

#: Steps per ``mj_step`` call at most: bounds how long Ctrl-C or SIGTERM waits (about
#: 5 ms of CPU) and the per-step buffer of the physics-rate checks.
_CHUNK_STEPS = 1000

#: Calls of :meth:`Simulator._advance` of at most this many steps (a state feedback's
#: control intervals) step with ``mj_step`` directly, which gives the same states bit
#: for bit as ``mujoco.rollout`` (tests/test_inputs.py) at a fifth of the overhead.
_FEW_STEPS = 16

#: A "fall" within this many steps of the start is a breakdown of the integration (a
#: lean of 60 degrees takes a physical bicycle tenths of a second), not a result.
_BREAKDOWN_STEPS = 10

#: Physical limits of a trustworthy run (docs/sim.md, "Checks"): largest tyre slip speed
#: as a fraction of ``max(speed, 1 m/s)``, largest change of the mechanical energy as a
#: fraction of the start energy (plus 1e-6 J), largest height of a contact point above or
#: below the ground (m). A run beyond any of them gets ``status == "suspect"``.
SLIP_LIMIT = 1e-2
ENERGY_LIMIT = 1e-3
CONTACT_LIMIT = 1e-4

#: Fixed memory of a run besides its records (bytes): per-block observables and the
#: step buffer, measured with some margin (tests/test_faults.py checks it).
_FIXED_BYTES = 64 * 2**20


def record_bytes(nq: int, nv: int) -> int:
    """Memory (bytes) one record of a rollout holds: ``qpos``, ``qvel``, step and traces.

    Parameters
    ----------
    nq, nv : int
        Sizes of the model's ``qpos`` and ``qvel``.

    Returns
    -------
    int
    """
    return (nq + nv + 1 + len(TRACE_NAMES)) * 8


def mjcf_digest(xml: str) -> str:
    """SHA-256 (hex) of an MJCF text: identifies the model a run simulated.

    Parameters
    ----------
    xml : str
        The MJCF text.

    Returns
    -------
    str
    """
    return hashlib.sha256(xml.encode("utf-8")).hexdigest()


def run_metadata(built: BuiltModel, p: ParameterSet) -> dict:
    """Metadata of a run: bicycle, profile, inertia adjustments, MuJoCo version, git revision.

    Parameters
    ----------
    built : BuiltModel
        The model simulated (its MJCF, values used, adjustments and profile).
    p : ParameterSet
        The bicycle it was built from.

    Returns
    -------
    dict
    """
    from .provenance import git_revision

    return {
        "bike": p.name,
        "bike_source": p.source,
        "mjcf_sha256": mjcf_digest(built.xml),
        "parameters": p.as_dict(),
        "parameters_used": dict(built.values),
        "inertia_adjustments": [a.as_dict() for a in built.adjustments],
        "profile": built.profile.as_dict(),
        "mujoco_version": mujoco.__version__,
        "mujoco_measured_versions": list(MEASURED_MUJOCO_VERSIONS),
        "git_revision": git_revision(),
    }


#: MuJoCo versions for which the profiles' measured errors (docs/sim.md) were measured.
MEASURED_MUJOCO_VERSIONS = ("4.0.1", "4.1.0")


@dataclass(frozen=True)
class Plan:
    """Steps and records of a run, from :meth:`Simulator.plan`.

    Attributes
    ----------
    n_steps : int
        MuJoCo steps of the run.
    n_rec : int
        Steps per record.
    n_ctl : int
        Steps per control update (1: every step; 0 without a steer torque).
    n_records : int
        Number of records.
    bytes : int
        Memory the records take (bytes).
    """

    n_steps: int
    n_rec: int
    n_ctl: int
    n_records: int
    bytes: int


class Simulator:
    """A compiled bicycle model with a reusable ``MjData``.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    profile : Profile, str or None
        Numerical settings: a profile object, a name resolved once by
        :func:`models.profiles.get_profile`, or ``None`` for the one default
        (:data:`models.profiles.DEFAULT_PROFILE`).
    warn : bool
        Warn if inertias had to be adjusted for MuJoCo.
    mjcf : str, optional
        Simulate this MJCF text instead of the model generated from ``p`` (which still
        supplies the metadata and the theory).
    """

    def __init__(
        self,
        p: ParameterSet,
        profile: Profile | str | None = None,
        *,
        warn: bool = True,
        mjcf: str | None = None,
    ):
        self.params = p
        profile = get_profile(profile)  # a name is resolved here, once; objects go inward
        self.built = (
            build(p, profile, warn=warn) if mjcf is None else build_from_xml(p, mjcf, profile)
        )
        self.model = self.built.model
        self.data = mujoco.MjData(self.model)
        self.geometry = Geometry.from_model(self.model)
        self._steer_act = mujoco.mj_name2id(
            self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, "steer_torque"
        )
        self._spec = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self._nstate = mujoco.mj_stateSize(self.model, self._spec)
        self._rollout = None
        self._depth: float | None = None
        #: Steps per control interval while a state feedback runs (0 otherwise): the
        #: length of each :meth:`_advance` then (engines may compile for it).
        self._step_interval = 0

    #: Name of the engine that steps the model (:mod:`whipple.sim.engines`).
    engine = "mujoco"

    def engine_metadata(self) -> dict:
        """``engine``, ``engine_version`` and ``engine_settings`` of a run's metadata."""
        return {
            "engine": self.engine,
            "engine_version": mujoco.__version__,
            "engine_settings": {"profile": self.profile.name},
        }

    @property
    def profile(self) -> Profile:
        """The numerical settings of the model."""
        return self.built.profile

    @property
    def contact_depth(self) -> float:
        """Penetration (m) of the tyres at rest on the soft contact: the start's offset.

        MuJoCo (4.1) leaves a contact at exactly zero distance out of the constraints of
        the first step ("in gap"), so a start that touches the ground exactly would fall
        freely for one step. Starts are lowered by this depth, where the contact force of
        the standing bicycle balances its weight (found by the secant method on the
        vertical acceleration), so both contacts are active from the first step and
        there is no start transient.
        """
        if self._depth is None:
            self._depth = self._equilibrium_depth()
        return self._depth

    @_collecting
    def _equilibrium_depth(self) -> float:
        m, d = self.model, self.data
        q0, _ = initial_state(self.geometry, m.nq, m.nv, 0.0, None)
        z = self.geometry.qadr["rear_frame"] + 2
        vz = self.geometry.vadr["rear_frame"] + 2

        def acc(depth: float) -> float:
            mujoco.mj_resetData(m, d)
            d.qpos[:] = q0
            d.qpos[z] -= depth
            mujoco.mj_forward(m, d)
            return float(d.qacc[vz])

        x0, x1 = 0.5e-9, 4e-9
        f0, f1 = acc(x0), acc(x1)
        for _ in range(8):
            if f1 == f0:
                break
            x0, x1, f0 = x1, x1 - f1 * (x1 - x0) / (f1 - f0), f1
            f1 = acc(x1)
            if abs(x1 - x0) < 1e-15:
                break
        _warning_text.clear()
        mujoco.mj_resetData(m, d)
        if not (math.isfinite(x1) and 0.0 < x1 < CONTACT_LIMIT):
            x1 = 0.0
        return float(x1)

    def initial_state(
        self, speed: float, perturbation: Perturbation | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Contact-consistent start (see :func:`sim.state.initial_state`).

        Lowered by :attr:`contact_depth` so that both contacts act from the first step.

        Parameters
        ----------
        speed : float
            Initial rolling speed of the rear wheel (m/s).
        perturbation : Perturbation, optional
            Start deviation; ``None`` is exactly upright.

        Returns
        -------
        qpos, qvel : ndarray
            Raw MuJoCo state.
        """
        m = self.model
        qpos, qvel = initial_state(self.geometry, m.nq, m.nv, speed, perturbation)
        qpos[self.geometry.qadr["rear_frame"] + 2] -= self.contact_depth
        return qpos, qvel

    @_collecting
    def reset(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Reset the data to a state at ``t = 0`` (clears warm start and warnings).

        Parameters
        ----------
        qpos, qvel : ndarray
            Raw MuJoCo state (positions in m and rad or quaternions, velocities in m/s
            and rad/s).
        """
        mujoco.mj_resetData(self.model, self.data)
        _warning_text.clear()
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)
        self._check()

    def _check(self) -> None:
        number = self.data.warning.number
        if number.any():
            bad = [f"{_WARNINGS[i]} (x{number[i]})" for i in np.flatnonzero(number)]
            first = f" (first: {_warning_text[0]})" if _warning_text else ""
            raise SimulationError(
                f"MuJoCo warning at t = {self.data.time:.6f} s: {', '.join(bad)}{first}; "
                "the simulation is unstable or the model is wrong"
            )

    def plan(
        self,
        speed: float,
        duration: float,
        *,
        record_rate: float = 200.0,
        steer_torque: Callable[[float], float] | None = None,
        control_rate: float | None = None,
        fall_angle: float = DEFAULT_FALL_ANGLE,
        block_duration: float = 0.1,
        perturbation: Perturbation | None = None,
        **_ignored,
    ) -> Plan:
        """Check the arguments of :meth:`run` (same names) before anything is written.

        Parameters
        ----------
        speed : float
            Initial rolling speed (m/s), as for :meth:`run`.
        duration : float
            Simulated time (s), a whole number of time steps.
        record_rate : float
            Records per second (Hz).
        steer_torque : callable or float, optional
            Steer torque (N m): a constant, a function of time (s) or a state feedback
            (:mod:`sim.inputs`).
        control_rate : float, optional
            Control updates per second (Hz).
        fall_angle : float
            Fall lean (rad), in (0, pi/2).
        block_duration : float
            Simulated seconds per block (s).
        perturbation : Perturbation, optional
            Start deviation; its roll (rad) must be below ``fall_angle``.
        **_ignored
            The other arguments of :meth:`run`, not checked here.

        Returns
        -------
        Plan
            Steps of the run, steps per record and per control update (1: every step;
            0 without ``steer_torque``), number of records and the memory they take.

        Raises
        ------
        ValueError
            Naming the argument and the problem.
        """
        m = self.model
        dt = m.opt.timestep
        _check_positive("speed", speed)
        _check_positive("duration", duration)
        _check_positive("record_rate", record_rate)
        if not 0.0 < fall_angle < math.pi / 2:
            raise InputError(f"fall_angle: must lie in (0, pi/2) rad, got {fall_angle!r}")
        if perturbation is not None and abs(perturbation.roll) >= fall_angle:
            raise InputError(
                f"roll: the start lean {perturbation.roll!r} rad is not below the fall "
                f"angle {fall_angle!r} rad"
            )
        if record_rate * dt > 1.0 + 1e-9:
            raise InputError(
                f"record_rate: at most one record per time step ({1.0 / dt:g} Hz for profile "
                f"{self.profile.name!r}), got {record_rate:g} Hz"
            )
        n_steps = round(duration / dt)
        if n_steps < 1 or abs(n_steps * dt - duration) > 1e-6 * dt + 1e-12 * duration:
            raise InputError(
                f"duration: {duration!r} s is not a whole number of time steps "
                f"(dt = {dt:g} s for profile {self.profile.name!r})"
            )
        n_rec = max(1, round(1.0 / (record_rate * dt)))
        n_records = n_steps // n_rec + 1 + (n_steps % n_rec != 0)
        size = n_records * record_bytes(m.nq, m.nv)
        if size > _MAX_TRACE_BYTES:
            raise InputError(
                f"duration: {duration:g} s at {1.0 / (n_rec * dt):g} Hz would hold "
                f"{size / 2**30:.1f} GiB of records (limit {_MAX_TRACE_BYTES / 2**30:g} GiB); "
                "lower duration or record_rate"
            )
        n_ctl = 0
        steer_torque = steer_input(steer_torque)
        if steer_torque is not None:
            if control_rate is None:
                n_ctl = 1
            else:
                _check_positive("control_rate", control_rate)
                n_ctl = max(1, round(1.0 / (control_rate * dt)))
            short = getattr(steer_torque, "duration", None)
            if isinstance(short, float) and short < dt * n_ctl:
                raise InputError(
                    f"steer_torque: a pulse of {short:g} s is shorter than one control "
                    f"interval ({dt * n_ctl:g} s) and would not be applied"
                )
        _check_positive("block_duration", block_duration)
        return Plan(n_steps, n_rec, n_ctl, n_records, size)

    def _controls(self, fn, n_ctl: int, steps: np.ndarray) -> np.ndarray:
        """Steer torque (N m) applied during each of ``steps`` (zero-order hold)."""
        dt = self.model.opt.timestep
        held = (steps // n_ctl) * n_ctl
        return sample_input(fn, held * dt)

    @_collecting
    def run(
        self,
        speed: float,
        duration: float,
        perturbation: Perturbation | None = None,
        *,
        record_rate: float = 200.0,
        steer_torque: Callable[[float], float] | None = None,
        control_rate: float | None = None,
        fall_angle: float = DEFAULT_FALL_ANGLE,
        state: tuple[np.ndarray, np.ndarray] | None = None,
        on_block: Callable[[dict[str, np.ndarray]], None] | None = None,
        block_duration: float = 0.1,
    ) -> Rollout:
        """Coast from upright at ``speed`` with a perturbation and record.

        Parameters
        ----------
        speed : float
            Initial rolling speed of the rear wheel (m/s), positive.
        duration : float
            Simulated time (s), a whole number of time steps; the run ends exactly there
            (the last record is at ``duration`` even when the record interval does not
            divide it).
        perturbation : Perturbation, optional
            Start deviation; ``None`` is exactly upright.
        record_rate : float
            Records per second (Hz); the record interval is rounded to whole steps.
        steer_torque : callable or float, optional
            Steer torque (N m, positive steering right), the protocol of
            :mod:`sim.inputs`: a constant, ``T(t)`` of the time (s), or a state feedback
            (``needs_state = True``) called as ``fn(t, roll, steer, roll_rate,
            steer_rate)`` with the state at the start of each control interval;
            evaluated at every step, or held over each control interval with
            ``control_rate``. Time-only inputs are sampled per chunk of steps; a
            feedback steps one control interval at a time.
        control_rate : float, optional
            Control updates per second (Hz) for ``steer_torque``; default every step.
        fall_angle : float
            Lean (rad) beyond which the bicycle counts as fallen and the run stops;
            checked at every step, whatever the record rate.
        state : (qpos, qvel), optional
            Start from this raw MuJoCo state instead of :meth:`initial_state`.
        on_block : callable, optional
            Called with the traces of each block of ``block_duration`` simulated seconds
            as they are produced (streaming, e.g. to an MCAP file); blocks hold every
            trace of :data:`TRACE_NAMES`.
        block_duration : float
            Simulated seconds per block (s).

        Returns
        -------
        Rollout

        Raises
        ------
        ValueError
            For bad arguments (message names the argument).
        SimulationError
            On any MuJoCo warning, a non-finite state, or a "fall" that comes with a
            broken physics check (the integration broke down).
        """
        m, d = self.model, self.data
        dt = m.opt.timestep
        perturbation = perturbation or Perturbation()
        steer_torque = steer_input(steer_torque)
        feedback = needs_state(steer_torque)
        plan = self.plan(
            speed,
            duration,
            record_rate=record_rate,
            steer_torque=steer_torque,
            control_rate=control_rate,
            fall_angle=fall_angle,
            block_duration=block_duration,
            perturbation=perturbation if state is None else None,
        )
        n_total, n_rec, n_ctl = plan.n_steps, plan.n_rec, plan.n_ctl
        qpos0, qvel0 = state if state is not None else self.initial_state(speed, perturbation)
        self.reset(qpos0, qvel0)
        rec_steps = np.arange(0, n_total + 1, n_rec, dtype=np.int64)
        if rec_steps[-1] != n_total:
            rec_steps = np.append(rec_steps, n_total)
        n_records = rec_steps.size
        qpos = np.empty((n_records, m.nq))
        qvel = np.empty((n_records, m.nv))
        traces = {name: np.empty(n_records) for name in TRACE_NAMES}
        qpos[0], qvel[0] = d.qpos, d.qvel
        act = self._steer_act
        chunk = min(_CHUNK_STEPS, n_total)
        rec_torque = None
        if feedback:  # chunks of whole control intervals, one interval per _advance
            chunk = min(max(n_ctl, (_CHUNK_STEPS // n_ctl) * n_ctl), n_total)
            rec_torque = np.full(n_records, np.nan)
        self._step_interval = n_ctl if feedback else 0
        buf = np.empty((1, chunk, self._nstate))
        ctl_buf = np.zeros((1, chunk, m.nu))
        state0 = np.empty((1, self._nstate))
        warm = np.empty((1, m.nv))
        q_off = 1 + self.geometry.qadr["rear_frame"] + 3  # quaternion in the state vector
        sin_fall = math.sin(fall_angle)
        rec_per_block = max(1, round(block_duration / (n_rec * dt)))
        status, fall_time = "completed", None
        checks = _Checks(speed)
        yaw_ref: float | None = None
        impulse = 0.0
        k = 0  # records filled: 0..k
        done = 0  # records 0..done-1 have traces
        step = 0
        fell = False
        t0 = time.perf_counter()
        while step < n_total:
            c = min(chunk, n_total - step)
            steps = np.arange(step, step + c)
            control = None
            if feedback:
                with deferred_signals():  # MuJoCo's bindings call Python: not cut in there
                    c = self._advance_feedback(
                        steer_torque, n_ctl, step, c, ctl_buf, buf, state0, warm, sin_fall, q_off
                    )
                u = ctl_buf[0, :c, act]
                impulse += float(u.sum()) * dt
                # the torque acting during the step that starts at each record
                lo, hi = np.searchsorted(rec_steps, [step, step + c])
                rec_torque[lo:hi] = u[rec_steps[lo:hi] - step]
                if hi < n_records and rec_steps[hi] == step + c and (step + c) % n_ctl:
                    rec_torque[hi] = u[c - 1]  # mid-interval: the held torque
                out = buf[:, :c]
            else:
                if n_ctl:
                    u = self._controls(steer_torque, n_ctl, steps)
                    impulse += float(u.sum()) * dt
                    ctl_buf[0, :c, :] = 0.0
                    ctl_buf[0, :c, act] = u
                    control = ctl_buf[:, :c]
                out = buf[:, :c]
                with deferred_signals():  # Ctrl-C waits for the chunk's end (ms)
                    self._advance(control, out, state0, warm)
            self._check()
            states = out[0]
            if not np.isfinite(states).all():
                bad = int(np.flatnonzero(~np.isfinite(states).all(axis=1))[0])
                raise SimulationError(f"non-finite state at t = {(step + bad + 1) * dt:.6f} s")
            quat = states[:, q_off : q_off + 4]
            sin_roll = 2.0 * (quat[:, 2] * quat[:, 3] + quat[:, 0] * quat[:, 1])
            over = np.flatnonzero(np.abs(sin_roll) > sin_fall)
            end = step + c
            if over.size:  # the first step beyond the fall angle ends the run
                end = step + int(over[0]) + 1
                fell = True
            # records in (step, end]
            lo, hi = np.searchsorted(rec_steps, [step + 1, end + 1])
            if hi > lo:
                rows = states[rec_steps[lo:hi] - step - 1]
                qpos[lo:hi] = rows[:, 1 : 1 + m.nq]
                qvel[lo:hi] = rows[:, 1 + m.nq : 1 + m.nq + m.nv]
                k = int(hi) - 1
            if fell and (hi == lo or rec_steps[hi - 1] != end):
                k += 1
                rec_steps[k] = end
                row = states[end - step - 1]
                qpos[k] = row[1 : 1 + m.nq]
                qvel[k] = row[1 + m.nq : 1 + m.nq + m.nv]
                if rec_torque is not None:  # the torque from the fall's step (NaN: the law)
                    rec_torque[k] = u[end - step] if end - step < c else np.nan
            step = end
            if fell:
                status, fall_time = "fallen", end * dt
            if fell or k + 1 - done >= rec_per_block or step >= n_total:
                yaw_ref = self._fill(
                    traces, qpos, qvel, rec_steps, done, k + 1, yaw_ref, steer_torque, n_ctl,
                    rec_torque,
                )  # fmt: skip
                block = {name: arr[done : k + 1] for name, arr in traces.items()}
                checks.update(block, self.geometry, qpos[done : k + 1])
                if fell and end <= _BREAKDOWN_STEPS:
                    raise SimulationError(
                        f"integration broke down: |roll| passed the fall angle after {end} "
                        f"step{'s' if end > 1 else ''} (t = {fall_time:.6f} s), faster than "
                        "any fall; the model or the profile is wrong for this bicycle"
                    )
                if on_block is not None:
                    on_block(block)
                done = k + 1
            if fell:
                break
        wall = time.perf_counter() - t0
        n = k + 1
        # A fall (lift-off, sliding) leaves the limits behind by nature: the checks judge
        # runs that stay upright.
        warnings = list(checks.failed) if status == "completed" else []
        if warnings:
            status = "suspect"
        meta = run_metadata(self.built, self.params)
        meta.update(self.engine_metadata())
        meta["steer_torque"] = describe_input(steer_torque)
        if steer_torque is not None:
            meta["control_rate"] = 1.0 / (n_ctl * dt)
            meta["steer_impulse_applied"] = impulse
        meta["checks"] = checks.as_dict()
        return Rollout(
            traces={name: arr[:n] for name, arr in traces.items()},
            qpos=qpos[:n],
            qvel=qvel[:n],
            status=status,
            fall_time=fall_time,
            speed=float(speed),
            duration=float(duration),
            perturbation=perturbation,
            profile=self.profile,
            record_rate=1.0 / (n_rec * dt),
            n_steps=step,
            wall_time=wall,
            metadata=meta,
            warnings=warnings,
        )

    def _advance_feedback(
        self, fn, n_ctl: int, step: int, c: int, ctl_buf, buf, state0, warm, sin_fall, q_off
    ) -> int:
        """Step up to ``c`` steps from ``step`` under a state feedback, one control
        interval of ``n_ctl`` steps per :meth:`_advance`; return the steps taken.

        The torque of each interval is ``fn(t, roll, steer, roll_rate, steer_rate)`` at
        the state in :attr:`data` when it starts (:func:`sim.kinematics.lean_steer_state`,
        ``t = step * dt``), held over the interval and written to ``ctl_buf``; the states
        go to ``buf``. Stops after the interval in which ``|roll|`` passes the fall angle
        or the state becomes non-finite (the caller handles both).
        """
        m, d = self.model, self.data
        dt = m.opt.timestep
        act = self._steer_act
        ctl_buf[0, :c, :] = 0.0
        j = 0
        while j < c:
            n = min(n_ctl, c - j)
            t = (step + j) * dt
            u = float(fn(t, *lean_steer_state(self.geometry, d.qpos, d.qvel)))
            if not math.isfinite(u):
                raise InputError(f"steer_torque: non-finite torque at t = {t:g} s")
            ctl_buf[0, j : j + n, act] = u
            out = buf[:, j : j + n]
            self._advance(ctl_buf[:, j : j + n], out, state0, warm)
            j += n
            # MuJoCo's warnings and non-finite states are the caller's checks, per chunk
            if n == 1:
                w, x, y, z = out[0, 0, q_off : q_off + 4].tolist()
                if not abs(2.0 * (y * z + w * x)) <= sin_fall:  # also NaN
                    break
                continue
            quat = out[0, :, q_off : q_off + 4]
            sin_roll = 2.0 * (quat[:, 2] * quat[:, 3] + quat[:, 0] * quat[:, 1])
            if not (np.abs(sin_roll) <= sin_fall).all():
                break
        return j

    def _advance(
        self,
        control: np.ndarray | None,
        out: np.ndarray,
        state0: np.ndarray,
        warm: np.ndarray,
    ) -> None:
        """Step ``out.shape[1]`` steps from the state in :attr:`data`.

        The one place where the physics is stepped: engines on the same model
        (:mod:`whipple.sim.engines`) override it and keep everything else of :meth:`run`.

        Parameters
        ----------
        control : ndarray, shape (1, n, nu), or None
            Controls (the steer torque, N m) applied during each step.
        out : ndarray, shape (1, n, nstate)
            Filled with the ``mjSTATE_FULLPHYSICS`` state after each step (time, ``qpos``,
            ``qvel``, ...).
        state0, warm : ndarray, shape (1, nstate) and (1, nv)
            Scratch buffers for the start state and the solver's warm start.

        :attr:`data` is left at the last state (the start of the next call).
        """
        m, d = self.model, self.data
        n = out.shape[1]
        if n <= _FEW_STEPS:  # a feedback's control interval: mj_step, without the set-up
            for i in range(n):
                if control is not None:
                    d.ctrl[:] = control[0, i]
                mujoco.mj_step(m, d)
                mujoco.mj_getState(m, d, out[0, i], self._spec)
            return
        if self._rollout is None:
            from mujoco.rollout import Rollout as _MjRollout

            self._rollout = _MjRollout(nthread=0)
        mujoco.mj_getState(m, d, state0[0], self._spec)
        warm[0] = d.qacc_warmstart
        self._rollout.rollout(
            [m],
            [d],
            state0,
            control,
            control_spec=int(mujoco.mjtState.mjSTATE_CTRL),
            skip_checks=True,
            nstep=out.shape[1],
            initial_warmstart=warm,
            state=out,
        )

    def _fill(
        self,
        traces,
        qpos,
        qvel,
        rec_steps,
        a: int,
        b: int,
        yaw_ref,
        steer_torque,
        n_ctl,
        rec_torque=None,
    ) -> float:
        """Observables of records ``a:b`` into ``traces``; return the last yaw (rad).

        With a feedback, ``rec_torque`` holds the torque applied from each record (NaN
        where the record starts a control interval not yet stepped: the law at the
        record's state, as the next interval computes it).
        """  # fmt: skip
        dt = self.model.opt.timestep
        obs = observe(self.geometry, qpos[a:b], qvel[a:b], full=True)
        yaw = obs["yaw"]
        ref = yaw[0] if yaw_ref is None else yaw_ref
        obs["yaw"] = np.unwrap(np.concatenate([[ref], yaw]))[1:]
        traces["t"][a:b] = rec_steps[a:b] * dt
        for name, val in obs.items():
            traces[name][a:b] = val
        if rec_torque is not None:
            tq = rec_torque[a:b].copy()
            todo = np.isnan(tq)
            if todo.any():
                tq[todo] = sample_state_input(
                    steer_torque, *(traces[n][a:b][todo] for n in _FEEDBACK_ARGS)
                )
            traces["steer_torque"][a:b] = tq
        elif n_ctl:
            traces["steer_torque"][a:b] = self._controls(steer_torque, n_ctl, rec_steps[a:b])
        else:
            traces["steer_torque"][a:b] = 0.0
        return float(traces["yaw"][b - 1])


class _Checks:
    """Running physical checks of a run against :data:`SLIP_LIMIT` and the others."""

    def __init__(self, speed: float):
        self.slip_scale = max(float(speed), 1.0)
        self.energy0: float | None = None
        self.max_slip = 0.0
        self.max_energy_change = 0.0
        self.max_contact = 0.0
        self.failed: list[str] = []

    def update(self, block: dict[str, np.ndarray], g: Geometry, qpos: np.ndarray) -> None:
        if not block["t"].size:
            return
        if self.energy0 is None:
            self.energy0 = float(block["energy"][0])
        rear, front = contact_points(g, qpos)
        self.max_slip = max(self.max_slip, float(block["slip"].max()))
        de = np.abs(block["energy"] - self.energy0)
        self.max_energy_change = max(self.max_energy_change, float(de.max()))
        self.max_contact = max(
            self.max_contact, float(np.abs(rear[:, 2]).max()), float(np.abs(front[:, 2]).max())
        )
        t = block["t"]
        kinds = {f.split(" ")[0] for f in self.failed}
        if "slip" not in kinds and self.max_slip > SLIP_LIMIT * self.slip_scale:
            i = int(np.argmax(block["slip"] > SLIP_LIMIT * self.slip_scale))
            self.failed.append(
                f"slip speed {self.max_slip:.3g} m/s above the limit "
                f"{SLIP_LIMIT * self.slip_scale:.3g} m/s (from t = {t[i]:.4f} s)"
            )
        limit = ENERGY_LIMIT * abs(self.energy0) + 1e-6
        if "energy" not in kinds and self.max_energy_change > limit:
            i = int(np.argmax(de > limit))
            self.failed.append(
                f"energy change {self.max_energy_change:.3g} J above the limit {limit:.3g} J "
                f"(from t = {t[i]:.4f} s)"
            )
        if "contact" not in kinds and self.max_contact > CONTACT_LIMIT:
            self.failed.append(
                f"contact violation {self.max_contact:.3g} m above the limit "
                f"{CONTACT_LIMIT:g} m (by t = {t[-1]:.4f} s)"
            )

    def as_dict(self) -> dict:
        return {
            "max_slip": self.max_slip,
            "max_energy_change": self.max_energy_change,
            "max_contact_violation": self.max_contact,
            "limits": {
                "slip": SLIP_LIMIT * self.slip_scale,
                "energy": ENERGY_LIMIT * abs(self.energy0 or 0.0) + 1e-6,
                "contact": CONTACT_LIMIT,
            },
            "failed": list(self.failed),
        }


#: The arguments of a state feedback (:mod:`sim.inputs`), as trace names.
_FEEDBACK_ARGS = ("t", "roll", "steer", "roll_rate", "steer_rate")


def _check_positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise InputError(f"{name}: must be a positive finite number, got {value!r}")


def simulate(
    p: ParameterSet,
    speed: float,
    duration: float,
    perturbation: Perturbation | None = None,
    *,
    profile: Profile | str | None = None,
    **kwargs,
) -> Rollout:
    """Build the model and run one rollout (see :meth:`Simulator.run`).

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speed : float
        Initial rolling speed of the rear wheel (m/s).
    duration : float
        Simulated time (s), a whole number of time steps.
    perturbation : Perturbation, optional
        Start deviation; ``None`` is exactly upright.
    profile : str or Profile
        Numerical settings (:data:`models.profiles.PROFILES`).
    **kwargs
        The keyword arguments of :meth:`Simulator.run` (``record_rate`` in Hz,
        ``steer_torque`` in N m, ``fall_angle`` in rad, ...).

    Returns
    -------
    Rollout
    """
    return Simulator(p, profile).run(speed, duration, perturbation, **kwargs)
