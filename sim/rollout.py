"""No-hands coasting rollouts of the MuJoCo bicycle.

A rollout starts from :func:`sim.state.initial_state` (upright at speed ``v`` with the
wheels rolling, plus a :class:`~sim.state.Perturbation`), steps MuJoCo in C with
``mj_step(m, d, nstep)`` between records, keeps the raw ``qpos``/``qvel`` of each record and
computes the observables of :func:`sim.kinematics.observe` once at the end (or per block
for streaming), so recording costs a few percent of stepping.

Safety: every MuJoCo warning (bad ``qpos``/``qvel``/``qacc``, full contact or constraint
buffers, bad inertia or control) raises :class:`SimulationError`; the model disables
MuJoCo's auto-reset, so a blown-up state is never silently replaced. A bicycle whose lean
exceeds ``fall_angle`` stops the rollout cleanly with ``status == "fallen"``.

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

from whipple.linear.parameters import ParameterSet
from whipple.models.mjcf import BuiltModel, build, build_from_xml
from whipple.models.profiles import Profile

from .kinematics import Geometry, observe
from .state import Perturbation, initial_state

__all__ = [
    "SimulationError",
    "Rollout",
    "Simulator",
    "simulate",
    "TRACE_NAMES",
    "TRACE_UNITS",
    "DEFAULT_FALL_ANGLE",
]

#: Lean (rad) beyond which a bicycle counts as fallen.
DEFAULT_FALL_ANGLE = math.radians(60.0)

#: Recorded traces and their units.
TRACE_UNITS: dict[str, str] = {
    "t": "s",
    "roll": "rad",
    "steer": "rad",
    "roll_rate": "rad/s",
    "steer_rate": "rad/s",
    "yaw": "rad",
    "yaw_rate": "rad/s",
    "pitch": "rad",
    "speed": "m/s",
    "x": "m",
    "y": "m",
    "energy": "J",
    "slip_rear": "m/s",
    "slip_front": "m/s",
    "slip": "m/s",
    "steer_torque": "N m",
}
TRACE_NAMES: tuple[str, ...] = tuple(TRACE_UNITS)

_WARNINGS = tuple(mujoco.mjtWarning(i).name for i in range(int(mujoco.mjtWarning.mjNWARNING)))


class SimulationError(RuntimeError):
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
class Rollout:
    """Result of one rollout.

    Attributes
    ----------
    traces : dict of str to ndarray
        Recorded signals of :data:`TRACE_NAMES` (units in :data:`TRACE_UNITS`), one
        value per record.
    qpos, qvel : ndarray, shape (n_records, nq) and (n_records, nv)
        Raw MuJoCo state at each record.
    status : str
        ``"completed"`` or ``"fallen"``.
    fall_time : float or None
        Time (s) of the first record with ``|roll| > fall_angle``.
    speed : float
        Initial rolling speed (m/s).
    duration : float
        Requested duration (s).
    perturbation : Perturbation
    profile : Profile
    record_rate : float
        Records per second (Hz).
    n_steps : int
        MuJoCo steps taken (falls are detected once per check block, so this may exceed
        the steps up to the last record).
    wall_time : float
        Wall-clock time of the stepping loop (s).
    metadata : dict
        Parameters, profile, inertia adjustments, versions (see :func:`run_metadata`).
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

    @property
    def fallen(self) -> bool:
        """True if the bicycle fell over before ``duration``."""
        return self.status == "fallen"

    @property
    def t(self) -> np.ndarray:
        """Record times (s)."""
        return self.traces["t"]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.traces[name]


#: Largest memory (bytes) that the records of one rollout may take.
_MAX_TRACE_BYTES = 4 * 2**30


def mjcf_digest(xml: str) -> str:
    """SHA-256 (hex) of an MJCF text: identifies the model a run simulated."""
    return hashlib.sha256(xml.encode("utf-8")).hexdigest()


def run_metadata(built: BuiltModel, p: ParameterSet) -> dict:
    """Metadata of a run: bicycle, profile, inertia adjustments, MuJoCo version, git revision."""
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
        "git_revision": git_revision(),
    }


class Simulator:
    """A compiled bicycle model with a reusable ``MjData``.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    profile : str or Profile
        Numerical settings (:data:`models.profiles.PROFILES`).
    warn : bool
        Warn if inertias had to be adjusted for MuJoCo.
    mjcf : str, optional
        Simulate this MJCF text instead of the model generated from ``p`` (which still
        supplies the metadata and the theory).
    """

    def __init__(
        self,
        p: ParameterSet,
        profile: str | Profile = "fast",
        *,
        warn: bool = True,
        mjcf: str | None = None,
    ):
        self.params = p
        self.built = (
            build(p, profile, warn=warn) if mjcf is None else build_from_xml(p, mjcf, profile)
        )
        self.model = self.built.model
        self.data = mujoco.MjData(self.model)
        self.geometry = Geometry.from_model(self.model)
        self._steer_act = mujoco.mj_name2id(
            self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, "steer_torque"
        )

    @property
    def profile(self) -> Profile:
        """The numerical settings of the model."""
        return self.built.profile

    def initial_state(
        self, speed: float, perturbation: Perturbation | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Contact-consistent start (see :func:`sim.state.initial_state`)."""
        m = self.model
        return initial_state(self.geometry, m.nq, m.nv, speed, perturbation)

    @_collecting
    def reset(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Reset the data to a state at ``t = 0`` (clears warm start and warnings)."""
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
        **_ignored,
    ) -> tuple[int, int]:
        """Check the arguments of :meth:`run` (same names) before anything is written.

        Returns
        -------
        (int, int)
            Steps per record and per control update (0 without ``steer_torque``).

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
            raise ValueError(f"fall_angle: must lie in (0, pi/2) rad, got {fall_angle!r}")
        if record_rate * dt > 1.0 + 1e-9:
            raise ValueError(
                f"record_rate: at most one record per time step ({1.0 / dt:g} Hz for profile "
                f"{self.profile.name!r}), got {record_rate:g} Hz"
            )
        n_rec = max(1, round(1.0 / (record_rate * dt)))
        size = (duration / (n_rec * dt) + 1) * (m.nq + m.nv + 1) * 8
        if size > _MAX_TRACE_BYTES:
            raise ValueError(
                f"duration: {duration:g} s at {1.0 / (n_rec * dt):g} Hz would hold "
                f"{size / 2**30:.1f} GiB of records (limit {_MAX_TRACE_BYTES / 2**30:g} GiB); "
                "lower duration or record_rate"
            )
        n_ctl = 0
        if steer_torque is not None:
            _check_positive("control_rate", control_rate or record_rate)
            n_ctl = max(1, round(1.0 / ((control_rate or record_rate) * dt)))
        _check_positive("block_duration", block_duration)
        return n_rec, n_ctl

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
            Simulated time (s).
        perturbation : Perturbation, optional
            Start deviation; ``None`` is exactly upright.
        record_rate : float
            Records per second (Hz); the record interval is rounded to whole steps.
        steer_torque : callable, optional
            ``T(t)`` steer torque (N m) as a function of time (s), held constant over each
            control interval (zero-order hold).
        control_rate : float, optional
            Control updates per second (Hz) for ``steer_torque``; default ``record_rate``.
        fall_angle : float
            Lean (rad) beyond which the bicycle counts as fallen and the run stops.
        state : (qpos, qvel), optional
            Start from this raw MuJoCo state instead of :meth:`initial_state`.
        on_block : callable, optional
            Called with the traces of each block of ``block_duration`` simulated seconds
            as they are produced (streaming, e.g. to an MCAP file). Blocks hold ``t``,
            ``steer_torque`` and :data:`sim.kinematics.LITE_FIELDS` (no energy or slip,
            which cost three times as much); the returned rollout has all traces.
        block_duration : float
            Simulated seconds per block for ``on_block`` (s).

        Returns
        -------
        Rollout

        Raises
        ------
        ValueError
            For bad arguments (message names the argument).
        SimulationError
            On any MuJoCo warning or a non-finite state.
        """
        m, d = self.model, self.data
        dt = m.opt.timestep
        n_rec, n_ctl = self.plan(
            speed,
            duration,
            record_rate=record_rate,
            steer_torque=steer_torque,
            control_rate=control_rate,
            fall_angle=fall_angle,
            block_duration=block_duration,
        )
        n_records = round(duration / dt) // n_rec + 1
        perturbation = perturbation or Perturbation()
        qpos0, qvel0 = state if state is not None else self.initial_state(speed, perturbation)
        self.reset(qpos0, qvel0)
        qpos = np.empty((n_records, m.nq))
        qvel = np.empty((n_records, m.nv))
        torque = np.zeros(n_records)
        qpos[0], qvel[0] = d.qpos, d.qvel
        ctrl, act = d.ctrl, self._steer_act
        if n_ctl:
            ctrl[act] = torque[0] = float(steer_torque(0.0))
        times = np.arange(n_records) * (n_rec * dt)
        rec_per_block = max(1, round(block_duration / (n_rec * dt)))
        streamed = False
        yaw_ref: float | None = None
        status, fall_time = "completed", None
        last = n_records - 1
        k = 0  # last record filled
        checked = 0  # records 0..checked have been checked
        step = 0
        t0 = time.perf_counter()
        while k < last:
            if n_ctl:
                end = step + n_rec
                while step < end:
                    if step % n_ctl == 0:
                        ctrl[act] = float(steer_torque(step * dt))
                    n = min(end - step, n_ctl - step % n_ctl)
                    mujoco.mj_step(m, d, n)
                    step += n
                torque[k + 1] = ctrl[act]
            else:
                mujoco.mj_step(m, d, n_rec)
                step += n_rec
            k += 1
            qpos[k] = d.qpos
            qvel[k] = d.qvel
            if k - checked >= rec_per_block or k == last:
                fell = self._check_block(qpos, checked + 1, k + 1, fall_angle)
                if fell is not None:
                    k = fell
                    status, fall_time = "fallen", float(times[fell])
                if on_block is not None:
                    start = checked + 1 if streamed else 0
                    block = self._traces(
                        qpos, qvel, times, torque, start, k + 1, yaw_ref, full=False
                    )
                    yaw_ref = float(block["yaw"][-1])
                    streamed = True
                    on_block(block)
                checked = k
                if fell is not None:
                    break
        wall = time.perf_counter() - t0
        n = k + 1
        traces = self._traces(qpos, qvel, times, torque, 0, n)
        return Rollout(
            traces=traces,
            qpos=qpos[:n].copy(),
            qvel=qvel[:n].copy(),
            status=status,
            fall_time=fall_time,
            speed=float(speed),
            duration=float(duration),
            perturbation=perturbation,
            profile=self.profile,
            record_rate=1.0 / (n_rec * dt),
            n_steps=step,
            wall_time=wall,
            metadata=run_metadata(self.built, self.params),
        )

    def _check_block(self, qpos: np.ndarray, a: int, b: int, fall_angle: float) -> int | None:
        """Raise on MuJoCo warnings or non-finite records ``a:b``; return the first fallen one."""
        self._check()
        block = qpos[a:b]
        if not np.isfinite(block).all():
            raise SimulationError(f"non-finite state in records {a} to {b - 1}")
        f = self.geometry.qadr["rear_frame"] + 3
        w, x, y, z = block[:, f], block[:, f + 1], block[:, f + 2], block[:, f + 3]
        fallen = np.flatnonzero(np.abs(2.0 * (y * z + w * x)) > math.sin(fall_angle))
        return int(a + fallen[0]) if fallen.size else None

    def _traces(
        self,
        qpos,
        qvel,
        times,
        torque,
        a: int,
        b: int,
        yaw_ref: float | None = None,
        *,
        full: bool = True,
    ) -> dict[str, np.ndarray]:
        """Observables of records ``a:b``; yaw unwrapped continuing from ``yaw_ref`` (rad)."""
        obs = observe(self.geometry, qpos[a:b], qvel[a:b], full=full)
        yaw = obs["yaw"]
        ref = yaw[0] if yaw_ref is None else yaw_ref
        obs["yaw"] = np.unwrap(np.concatenate([[ref], yaw]))[1:]
        out = {"t": times[a:b].copy()}
        out.update(obs)
        out["steer_torque"] = torque[a:b].copy()
        return out


def _check_positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name}: must be a positive finite number, got {value!r}")


def simulate(
    p: ParameterSet,
    speed: float,
    duration: float,
    perturbation: Perturbation | None = None,
    *,
    profile: str | Profile = "fast",
    **kwargs,
) -> Rollout:
    """Build the model and run one rollout (see :meth:`Simulator.run`)."""
    return Simulator(p, profile).run(speed, duration, perturbation, **kwargs)
