"""The shared part of the adapters of other multibody engines (PyBullet, Drake, DART).

Every such engine simulates the same four bodies as the MJCF bicycle: the rear frame
on a free joint, the rear wheel, the front frame on the steer hinge and the front
wheel, with the frames, masses and inertias of :class:`whipple.sim.kinematics.Geometry`
read from the model :func:`whipple.models.mjcf.build` generates from the parameter set
(so each engine's model is generated from the same parameters, in MuJoCo's z-up axes:
:mod:`whipple.linear.conventions`). An adapter subclasses :class:`StepEngine` and only
translates states: it sets its state from MuJoCo-layout ``qpos``/``qvel``
(:meth:`StepEngine.set_state`), takes one step with a steer torque
(:meth:`StepEngine.step`) and reads its state back in the same layout
(:meth:`StepEngine.get_state`). :meth:`StepEngine.run` is the same for all: the start
of :func:`whipple.sim.state.initial_state`, the inputs of :mod:`whipple.sim.inputs`
(a constant, a function of time, or a state feedback with ``needs_state``), the
records turned into the traces of :data:`whipple.sim.rollout.TRACE_NAMES` by
:func:`whipple.sim.kinematics.observe`, the fall check, and the run metadata that
:func:`whipple.sim.engines.record_run` writes.

MuJoCo-layout state (the ``rear_frame`` free joint first):
``qpos = (x, y, z, qw, qx, qy, qz, rear_wheel, steer, front_wheel)`` with the rear
frame's origin in world coordinates (m) and its orientation quaternion (world from
body); ``qvel = (vx, vy, vz, wx, wy, wz, rear_wheel', steer', front_wheel')`` with the
origin's velocity in world coordinates (m/s) and the angular velocity in the *body*
frame (rad/s), as MuJoCo's free joint; joint angles in rad about the axes of
:class:`~whipple.sim.kinematics.Geometry` (addresses ``Geometry.qadr``/``vadr``).
"""

from __future__ import annotations

import hashlib
import math
import numbers
import time
from typing import Any

import numpy as np

from whipple.errors import InputError
from whipple.linear.conventions import DEFAULT_FALL_ANGLE, TraceAccess
from whipple.linear.parameters import ParameterSet

from ..state import Perturbation

__all__ = ["StepEngine", "EngineRollout", "torque_input", "positive_setting", "choice_setting"]


def positive_setting(name: str, value: Any, *, zero: bool = False, integer: bool = False):
    """An engine setting that must be a positive (or non-negative) number, checked.

    Parameters
    ----------
    name : str
        The setting's name (the message starts with it).
    value : Any
        The value given (its unit is the setting's: s, m, N/m, ...).
    zero : bool
        Zero is allowed too.
    integer : bool
        It must be a whole number (returned as ``int``).

    Raises
    ------
    InputError
        ``NAME: must be a positive number, got VALUE`` (or ``a non-negative number``,
        ``a positive integer``), for anything else, booleans and text included.
    """
    kind = "a positive integer" if integer else "a non-negative number" if zero else (
        "a positive number"
    )  # fmt: skip
    ok = (
        isinstance(value, numbers.Real)
        and not isinstance(value, bool)
        and math.isfinite(value)
        and (value > 0 or (zero and value == 0))
        and (not integer or float(value) == int(value))
    )
    if not ok:
        raise InputError(f"{name}: must be {kind}, got {value!r}")
    return int(value) if integer else float(value)


def choice_setting(name: str, value: Any, allowed) -> Any:
    """An engine setting that must be one of ``allowed``, checked.

    Parameters
    ----------
    name : str
        The setting's name (the message starts with it).
    value : Any
        The value given.
    allowed : sequence of str
        The choices, in the order the message lists them.

    Raises
    ------
    InputError
        ``NAME: must be one of A, B, ..., got VALUE``.
    """
    if value not in allowed:
        raise InputError(f"{name}: must be one of {', '.join(allowed)}, got {value!r}")
    return value


class EngineRollout(TraceAccess):
    """One run of a :class:`StepEngine` (the :class:`~whipple.sim.engines.Trace` interface).

    Parameters
    ----------
    traces : dict of str to ndarray
        The signals of :data:`whipple.sim.rollout.TRACE_NAMES`, one value per record.
    qpos, qvel : ndarray
        MuJoCo-layout states of the records.
    status : str
        ``"completed"`` or ``"fallen"``.
    fall_time : float or None
        Time (s) of the first record with ``|roll| > fall_angle``.
    wall_time, cpu_time : float
        Wall-clock and process CPU time of the stepping loop (s).
    n_steps : int
        Steps taken.
    meta : dict
        The run's settings (:meth:`StepEngine.log_metadata` and the run's arguments).

    Attributes
    ----------
    metadata : dict
        ``meta``.
    warnings : list of str
        What the engine reported.
    """

    def __init__(self, traces, qpos, qvel, status, fall_time, wall_time, cpu_time, n_steps, meta):
        self.traces = traces
        self.qpos, self.qvel = qpos, qvel
        self.status, self.fall_time = status, fall_time
        self.wall_time, self.cpu_time = wall_time, cpu_time
        self.n_steps = n_steps
        self.metadata = meta
        self.warnings: list[str] = []


def torque_input(steer_torque):
    """A steer-torque input as ``f(t, qpos, qvel, geometry) -> N m``.

    Parameters
    ----------
    steer_torque : None, float, callable or state feedback
        ``None`` (no torque), a constant (N m), a function of time ``f(t)`` (s to N m), or
        an input with ``needs_state = True`` called as ``f(t, roll, steer, roll_rate,
        steer_rate)`` (s, rad, rad, rad/s, rad/s, Meijaard signs).
    """
    from ..kinematics import observe

    if steer_torque is None:
        return lambda t, qpos, qvel, g: 0.0
    if not callable(steer_torque):
        value = float(steer_torque)
        if not math.isfinite(value):
            raise InputError(f"steer_torque: must be finite, got {steer_torque!r}")
        return lambda t, qpos, qvel, g: value
    if getattr(steer_torque, "needs_state", False):

        def feedback(t, qpos, qvel, g):
            o = observe(g, qpos[None], qvel[None], full=False)
            return float(
                steer_torque(
                    t,
                    float(o["roll"][0]),
                    float(o["steer"][0]),
                    float(o["roll_rate"][0]),
                    float(o["steer_rate"][0]),
                )
            )

        return feedback
    return lambda t, qpos, qvel, g: float(np.asarray(steer_torque(t), dtype=float))


class StepEngine:
    """Base of the adapters of time-stepping multibody engines.

    A subclass sets :attr:`name`, builds its model in ``__init__`` (after calling
    ``super().__init__``) and implements :meth:`set_state`, :meth:`step`,
    :meth:`get_state`, :meth:`settings` and :meth:`version`.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    timestep : float
        The engine's time step (s).
    """

    name = ""

    def __init__(self, p: ParameterSet, timestep: float):
        from whipple.models.mjcf import build

        from ..kinematics import Geometry

        timestep = positive_setting("timestep", timestep)
        self.params = p
        self.timestep = timestep
        self.built = build(p, warn=False)
        self.geometry = Geometry.from_model(self.built.model)
        self.nq, self.nv = int(self.built.model.nq), int(self.built.model.nv)
        #: the text of the model the engine loads, if it loads one (URDF, SDF, ...)
        self.model_text = ""

    # -- what an adapter implements -------------------------------------------------
    def set_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Put the engine in the MuJoCo-layout state ``qpos``, ``qvel`` (module docstring).

        Parameters
        ----------
        qpos : ndarray (nq,)
            Positions (m, unit quaternion, rad).
        qvel : ndarray (nv,)
            Velocities (m/s, rad/s).
        """
        raise NotImplementedError

    def step(self, steer_torque: float) -> None:
        """Advance one time step with a steer torque.

        Parameters
        ----------
        steer_torque : float
            Torque on the front frame about the steer axis, from the rear frame (N m,
            positive steers right in Meijaard's signs, as the MJCF's actuator).
        """
        raise NotImplementedError

    def get_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The engine's state in MuJoCo layout: ``qpos`` (nq,), ``qvel`` (nv,)."""
        raise NotImplementedError

    def settings(self) -> dict[str, Any]:
        """The engine's numerical settings (for the run metadata and the leaderboard)."""
        return {"timestep": self.timestep}

    def version(self) -> str | None:
        """The engine's version."""
        from . import engine_version

        return engine_version(self.name)

    # -- the same for all ------------------------------------------------------------
    def log_metadata(self) -> dict:
        """The ``run`` metadata of a log of this engine (the keys of ``exact_metadata``)."""
        from ..provenance import git_revision

        p = self.params
        digest = hashlib.sha256(self.model_text.encode()).hexdigest() if self.model_text else None
        return {
            "engine": self.name,
            "engine_version": self.version(),
            "bike": p.name,
            "bike_source": p.source,
            "mjcf_sha256": digest,
            "parameters": p.as_dict(),
            "parameters_used": dict(self.built.values),
            "inertia_adjustments": [a.as_dict() for a in self.built.adjustments]
            if all(hasattr(a, "as_dict") for a in self.built.adjustments)
            else [str(a) for a in self.built.adjustments],
            "profile": {"name": self.name, **self.settings()},
            "mujoco_version": None,
            "git_revision": git_revision(),
        }

    def run(
        self,
        speed: float,
        duration: float,
        perturbation: Perturbation | None = None,
        *,
        record_rate: float = 200.0,
        fall_angle: float | None = None,
        steer_torque=None,
        **kwargs: Any,
    ) -> EngineRollout:
        """One rollout from the contact-consistent start (:func:`~whipple.sim.state.initial_state`).

        Parameters
        ----------
        speed : float
            Initial rolling speed of the rear wheel (m/s).
        duration : float
            Simulated time (s), rounded to whole steps.
        perturbation : Perturbation, optional
            Start deviation; ``None`` is exactly upright.
        record_rate : float
            Records per second (Hz), rounded to whole steps between records.
        fall_angle : float, optional
            Lean (rad) beyond which the run stops as fallen (default 60 degrees).
        steer_torque : None, float, callable or state feedback
            The steer-torque input (N m, :func:`torque_input`), evaluated every step.
        **kwargs
            ``control_rate`` (Hz): the input is evaluated at that rate and held between
            updates, as in the MuJoCo engine (default every step); ``block_duration`` of
            the MuJoCo engine is accepted and ignored; others are refused.
        """
        from ..kinematics import observe
        from ..state import initial_state

        kwargs.pop("block_duration", None)
        control_rate = kwargs.pop("control_rate", None)
        n_ctl = 1
        if control_rate is not None:
            rate = float(control_rate)
            if not (math.isfinite(rate) and rate > 0.0):
                raise InputError(f"control_rate: must be positive (Hz), got {control_rate!r}")
            n_ctl = max(1, round(1.0 / (rate * self.timestep)))
        if kwargs:
            raise InputError(f"{next(iter(kwargs))}: not an option of the {self.name} engine")
        for key, value in (("speed", speed), ("duration", duration), ("record_rate", record_rate)):
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
                raise InputError(f"{key}: must be a positive number, got {value!r}")
        fall = DEFAULT_FALL_ANGLE if fall_angle is None else float(fall_angle)
        torque = torque_input(steer_torque)
        pert = perturbation if perturbation is not None else Perturbation()
        g = self.geometry
        qpos, qvel = initial_state(g, self.nq, self.nv, float(speed), pert)
        self.set_state(qpos, qvel)
        n_steps = max(1, round(float(duration) / self.timestep))
        every = max(1, round(1.0 / (float(record_rate) * self.timestep)))
        n_rec = n_steps // every + 1
        qp = np.empty((n_rec, self.nq))
        qv = np.empty((n_rec, self.nv))
        tau = np.zeros(n_rec)
        qp[0], qv[0] = qpos, qvel
        tau[0] = torque(0.0, qpos, qvel, g)
        status, fall_time, k, rec = "completed", None, 0, 1
        w0, c0 = time.perf_counter(), time.process_time()
        u = tau[0]
        while rec < n_rec:
            for _ in range(every):
                self.step(u)
                k += 1
                qpos, qvel = self.get_state()
                if k % n_ctl == 0:
                    u = torque(k * self.timestep, qpos, qvel, g)
            qp[rec], qv[rec], tau[rec] = qpos, qvel, u
            rec += 1
            if not (np.all(np.isfinite(qpos)) and np.all(np.isfinite(qvel))):
                status = "diverged"
                break
            roll = observe(g, qpos[None], qvel[None], full=False)["roll"][0]
            if abs(roll) > fall:
                status, fall_time = "fallen", k * self.timestep
                break
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        qp, qv, tau = qp[:rec], qv[:rec], tau[:rec]
        if status == "diverged":
            qp, qv, tau = qp[:-1], qv[:-1], tau[:-1]
        traces = observe(g, qp, qv)
        traces["t"] = np.arange(len(qp)) * every * self.timestep
        traces["steer_torque"] = tau
        meta = {
            **self.log_metadata(),
            "speed": float(speed),
            "duration": float(duration),
            "perturbation": pert.as_dict(),
            "record_rate": 1.0 / (every * self.timestep),
        }
        return EngineRollout(traces, qp, qv, status, fall_time, wall, cpu, k, meta)
