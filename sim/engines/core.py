"""The engine interface and the two core engines (MuJoCo C and the exact model).

An engine has one small interface (docs/sim.md, architecture): ``run(speed, duration,
perturbation, ...)`` returns an object with ``t``, ``traces`` (the names of
:data:`whipple.sim.rollout.TRACE_NAMES`), ``status``,
``fall_time``, ``wall_time`` and ``metadata``, and indexing by trace name. Two engines:

* :class:`MujocoEngine` - the MuJoCo model of :mod:`whipple.sim.rollout` in a profile;
* :class:`ExactEngine` - the exact nonlinear Whipple model of :mod:`whipple.nonlinear`.

:func:`record_run` streams either engine's run into an MCAP log with the same topics and
fields (:func:`whipple.sim.mcaplog.record` for MuJoCo; the exact model's traces are
written with the same :class:`~whipple.sim.mcaplog.LogWriter`), so every reader, fitter
and report takes either log unchanged. A failure of the exact model
(:class:`~whipple.nonlinear.rollout.SolverError`, including
:class:`~whipple.nonlinear.rollout.SingularConfiguration`, which carries the records
so far) still closes the log with what was computed and ``result.status = "error"``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from whipple.errors import InputError
from whipple.linear.parameters import ParameterSet
from whipple.models.profiles import Profile

from ..state import Perturbation

__all__ = [
    "Trace",
    "Engine",
    "MujocoEngine",
    "ExactEngine",
    "wheel_angles",
    "record_run",
    "EXACT_PROFILE",
]

#: The ``profile`` metadata of an exact-model log: what identifies its numerics.
EXACT_PROFILE = "exact"


class Trace(Protocol):
    """What an engine returns (both :class:`~whipple.sim.rollout.Rollout` and
    :class:`~whipple.nonlinear.rollout.ExactRollout` are one)."""

    traces: dict[str, np.ndarray]
    status: str
    fall_time: float | None
    wall_time: float
    metadata: dict

    @property
    def t(self) -> np.ndarray: ...

    def __getitem__(self, name: str) -> np.ndarray: ...


class Engine(Protocol):
    """Start state and duration to :class:`Trace`."""

    name: str

    def run(
        self,
        speed: float,
        duration: float,
        perturbation: Perturbation | None = None,
        **kwargs: Any,
    ) -> Trace:
        """Run from upright at ``speed`` with a perturbation.

        Parameters
        ----------
        speed : float
            Initial forward speed (m/s).
        duration : float
            Simulated time (s).
        perturbation : Perturbation, optional
            Start deviation; ``None`` is exactly upright.
        **kwargs
            Engine options (``record_rate`` in Hz, ``fall_angle`` in rad, ...), and
            ``steer_torque`` (N m, positive steering right), the input protocol of
            :mod:`whipple.sim.inputs` that every engine follows: ``None``; a number (a
            constant); a callable ``fn(t)`` of the time (s); or an object with
            ``needs_state = True`` (a state feedback such as
            :class:`~whipple.sim.inputs.LeanFeedback`), called as ``fn(t, roll, steer,
            roll_rate, steer_rate)`` (s, rad, rad, rad/s, rad/s, Meijaard signs) at every
            control update with the state at that instant. The engine records the torque
            it applied in the ``steer_torque`` trace and ``describe_input(steer_torque)``
            in its metadata.

        Returns
        -------
        Trace
        """
        ...


def wheel_angles(sim, qpos: np.ndarray) -> dict[str, np.ndarray]:
    """Rear and front wheel angles (rad) of MuJoCo ``qpos`` records, in Meijaard's sign
    (the ``rear_wheel`` and ``front_wheel`` traces of :func:`whipple.sim.kinematics.observe`).

    Parameters
    ----------
    sim : whipple.sim.rollout.Simulator
        The simulator that made the records.
    qpos : ndarray, shape (n, nq)
        Records' ``qpos``.

    Returns
    -------
    dict
        ``rear_wheel`` and ``front_wheel``: rotation of each wheel relative to its frame
        about the Meijaard ``y`` axis (right; forward rolling is negative, as in
        :mod:`whipple.nonlinear`).
    """
    g = sim.geometry
    out = {}
    for name, axle in (("rear_wheel", g.rear_axle), ("front_wheel", g.front_axle)):
        # MuJoCo's y axis points left: a hinge about +y_mujoco turns about -y_meijaard.
        sign = -1.0 if axle[1] >= 0 else 1.0
        out[name] = sign * np.asarray(qpos)[:, g.qadr[name]]
    return out


class SimulatorEngine:
    """Base of the engines that step the MJCF bicycle through a ``Simulator``.

    A subclass sets ``self.params`` and ``self.simulator`` (a
    :class:`whipple.sim.rollout.Simulator`, or one whose steps another engine takes) and
    its ``name``; :meth:`run` is the same for all of them.
    """

    name = ""

    def run(
        self,
        speed: float,
        duration: float,
        perturbation: Perturbation | None = None,
        **kwargs: Any,
    ) -> Trace:
        """One rollout (keywords of :meth:`whipple.sim.rollout.Simulator.run`).

        Parameters
        ----------
        speed : float
            Initial rolling speed (m/s).
        duration : float
            Simulated time (s), a whole number of time steps.
        perturbation : Perturbation, optional
            Start deviation; ``None`` is exactly upright.
        **kwargs
            Keywords of :meth:`whipple.sim.rollout.Simulator.run` (``record_rate`` in Hz,
            ``steer_torque`` in N m, ...).
        """
        return self.simulator.run(speed, duration, perturbation, **kwargs)


class MujocoEngine(SimulatorEngine):
    """The MuJoCo bicycle in one profile.

    Parameters
    ----------
    p : ParameterSet
    profile : Profile, str or None
        Numerical settings: a profile object, a name resolved once by
        :func:`models.profiles.get_profile`, or ``None`` for the one default
        (:data:`models.profiles.DEFAULT_PROFILE`).
    mjcf : str, optional
        MJCF text to simulate instead of the generated model.
    """

    name = "mujoco"

    def __init__(
        self, p: ParameterSet, profile: Profile | str | None = None, mjcf: str | None = None
    ):
        from ..rollout import Simulator

        self.params = p
        self.simulator = Simulator(p, profile, mjcf=mjcf)


class ExactEngine:
    """The exact nonlinear Whipple bicycle (:func:`whipple.nonlinear.simulate`).

    Parameters
    ----------
    p : ParameterSet
    rtol, atol : float
        Integrator tolerances (default those of :mod:`whipple.nonlinear.rollout`).
    """

    name = "exact"

    def __init__(self, p: ParameterSet, rtol: float | None = None, atol: float | None = None):
        import whipple.nonlinear as nl

        self.params = p
        self.model = nl.Whipple(p)
        self.rtol = getattr(nl, "DEFAULT_RTOL", 1e-10) if rtol is None else float(rtol)
        self.atol = getattr(nl, "DEFAULT_ATOL", 1e-10) if atol is None else float(atol)

    def run(
        self,
        speed: float,
        duration: float,
        perturbation: Perturbation | None = None,
        *,
        record_rate: float = 200.0,
        fall_angle: float | None = None,
        steer_torque: Callable[[float], float] | float | None = None,
        on_singular: str = "raise",
        **kwargs: Any,
    ) -> Trace:
        """One rollout (keywords of :func:`whipple.nonlinear.simulate`).

        ``control_rate`` and ``block_duration`` of the MuJoCo engine are not used (the
        torque is a function of time, evaluated by the integrator); others are refused.

        Parameters
        ----------
        speed : float
            Initial rolling speed (m/s).
        duration : float
            Simulated time (s).
        perturbation : Perturbation, optional
            Start deviation; ``None`` is exactly upright.
        record_rate : float
            Records per second (Hz).
        fall_angle : float, optional
            Fall lean (rad); default that of :mod:`whipple.nonlinear.rollout`.
        steer_torque : callable or float, optional
            Steer torque (N m, positive steering right), the protocol of
            :mod:`whipple.sim.inputs`: a constant, a function of time (s), or a state
            feedback (``needs_state = True``) called as ``fn(t, roll, steer, roll_rate,
            steer_rate)`` at the integrator's state. A ``max_step`` attribute (s) of the
            input (:class:`~whipple.sim.inputs.TorqueHistory`) bounds the steps.
        on_singular : str
            What to do where the equations become singular (as :func:`whipple.nonlinear.simulate`).
        **kwargs
            Further keywords of :func:`whipple.nonlinear.simulate`.
        """
        from whipple.nonlinear import DEFAULT_FALL_ANGLE, simulate

        kwargs.pop("block_duration", None)
        if kwargs.pop("control_rate", None) is not None:
            raise InputError("control_rate: the exact engine applies inputs continuously")
        if kwargs:
            raise InputError(f"{next(iter(kwargs))}: not an option of the exact engine")
        from ..inputs import needs_state, steer_input

        torque = None
        fn = steer_input(steer_torque)
        if needs_state(fn):  # a state feedback: evaluated at the integrator's state
            torque = fn
        elif fn is not None:

            def torque(t: float) -> float:
                return float(np.asarray(fn(t), dtype=float))

        # a history with corners (ramp, pulse, table) is resolved by the integrator's steps
        max_step = min(0.2, float(getattr(fn, "max_step", math.inf)))

        pert = perturbation if perturbation is not None else Perturbation()
        r = simulate(
            self.model,
            self.contact_speed(speed, pert),
            duration,
            pert,
            steer_torque=torque,
            fall_angle=DEFAULT_FALL_ANGLE if fall_angle is None else fall_angle,
            record_rate=record_rate,
            rtol=self.rtol,
            atol=self.atol,
            on_singular=on_singular,
            max_step=max_step,
        )
        self.rolling_speed_traces(r.traces)
        return r

    def rolling_speed_traces(self, traces: dict[str, np.ndarray]) -> None:
        """Turn ``speed`` into the MuJoCo engine's rolling speed, in place.

        The MuJoCo engine's ``speed`` is ``rR`` times the rear wheel's absolute angular
        velocity about its axle, ``-rR (pitch' + theta_R' + yaw' sin(roll))``; the exact
        model's is the rear contact's forward speed ``-rR (pitch' + theta_R')``. The
        latter is kept as ``contact_speed`` (m/s).

        Parameters
        ----------
        traces : dict of str to ndarray
            The run's traces; ``speed`` (m/s) is replaced.
        """
        if "contact_speed" in traces:
            return
        traces["contact_speed"] = traces["speed"]
        traces["speed"] = traces["speed"] - self.model.rR * traces["yaw_rate"] * np.sin(
            traces["roll"]
        )

    def contact_speed(self, speed: float, pert: Perturbation) -> float:
        """The rear contact speed (m/s) whose start has rolling speed ``speed`` (m/s).

        They differ only when the start leans and turns; the yaw rate is linear in the
        speeds, so two consistent states give the answer exactly.

        Parameters
        ----------
        speed : float
            Rolling speed of the start (m/s).
        pert : Perturbation
            The start deviation.
        """
        if pert.roll == 0.0:
            return float(speed)
        args = (pert.roll, pert.steer, pert.roll_rate, pert.steer_rate)
        rr = self.model.rR

        def rolling(vc: float) -> float:
            y = self.model.initial_state(*args, vc)
            yaw_rate = float(self.model.rates(tuple(y))[2])
            return vc - rr * yaw_rate * math.sin(pert.roll)

        r0, r1 = rolling(float(speed)), rolling(float(speed) + 1.0)
        return float(speed) + (float(speed) - r0) / (r1 - r0)


def exact_metadata(engine: ExactEngine) -> dict:
    """``run`` metadata of an exact-model log (the keys the MuJoCo logs carry).

    Parameters
    ----------
    engine : ExactEngine
        The engine of the run.
    """
    from ..provenance import git_revision

    p = engine.params
    return {
        "engine": "exact",
        "bike": p.name,
        "bike_source": p.source,
        "mjcf_sha256": "exact",
        "parameters": p.as_dict(),
        "parameters_used": p.as_dict(),
        "inertia_adjustments": [],
        "profile": {
            "name": EXACT_PROFILE,
            "method": "DOP853",
            "rtol": engine.rtol,
            "atol": engine.atol,
        },
        "mujoco_version": None,
        "git_revision": git_revision(),
    }


def record_run(
    path: str | Path,
    engine: Engine,
    speed: float,
    duration: float,
    perturbation: Perturbation | None = None,
    *,
    record_rate: float = 200.0,
    block_duration: float = 0.5,
    on_block: Callable[[dict[str, np.ndarray]], None] | None = None,
    **kwargs: Any,
) -> Trace:
    """Run ``engine`` and write its log (same topics and fields for every engine).

    Parameters
    ----------
    path : str or Path
        Output ``.mcap`` file.
    engine : Engine
        A MuJoCo-family engine (one with a ``simulator``), the exact engine, or any
        engine with a ``log_metadata()`` method returning the ``run`` metadata (the keys
        of :func:`exact_metadata`).
    speed, duration : float
        Initial speed (m/s) and simulated time (s).
    perturbation : Perturbation, optional
    record_rate : float
        Records per second (Hz).
    block_duration : float
        Simulated seconds per chunk of the log (s).
    on_block : callable, optional
        Called with each block of traces after it is written.
    **kwargs
        Passed to the engine's ``run`` (``steer_torque``, ``fall_angle``, ...).

    Returns
    -------
    Trace

    Raises
    ------
    whipple.nonlinear.rollout.SolverError
        From the exact engine, after the records computed so far (those a
        :class:`~whipple.nonlinear.rollout.SingularConfiguration` carries) are written
        and the log closed with ``status = "error"``.
    """
    from ..mcaplog import LogWriter, record

    pert = perturbation or Perturbation()
    if getattr(engine, "simulator", None) is not None:  # MuJoCo, MJX, MuJoCo Warp
        r = record(
            path,
            engine.simulator,
            speed,
            duration,
            pert,
            record_rate=record_rate,
            block_duration=block_duration,
            on_block=on_block,
            **kwargs,
        )
        return r
    if isinstance(engine, ExactEngine):
        meta = exact_metadata(engine)
    elif callable(getattr(engine, "log_metadata", None)):  # PyBullet, Drake, DART, ...
        meta = engine.log_metadata()
    else:
        raise TypeError(f"engine: cannot log a {type(engine).__name__}")
    from whipple.nonlinear import SolverError

    from ..inputs import describe_input
    from ..theory import linear_eigenvalues

    meta.update(
        {
            "speed": float(speed),
            "duration": float(duration),
            "perturbation": pert.as_dict(),
            "record_rate": float(record_rate),
            "steer_torque": describe_input(kwargs.get("steer_torque")),
            "control_rate": "continuous",
            "rig": "whipple-rig",
        }
    )
    writer = LogWriter(path, meta)
    closed = False
    try:
        writer.write_eigenvalues(speed, linear_eigenvalues(engine.params, speed)[0])
        try:
            r = engine.run(speed, duration, pert, record_rate=record_rate, **kwargs)
        except SolverError as exc:
            partial = getattr(exc, "rollout", None)
            if partial is not None:
                _write_blocks(writer, partial.traces, block_duration, on_block)
            writer.close(
                {
                    "status": "error",
                    "error": f"{type(exc).__name__}: {exc}",
                    "n_records": 0 if partial is None else len(partial.t),
                    "t_end": None if partial is None else float(partial.t[-1]),
                }
            )
            closed = True
            raise
        _write_blocks(writer, r.traces, block_duration, on_block)
    except BaseException as exc:
        if not closed:
            writer.close_stopped(exc)
        raise
    tr = r.traces
    checks = {
        "energy_change_relative": float(
            np.max(np.abs(tr["energy"] - tr["energy"][0])) / abs(tr["energy"][0])
        ),
    }
    if "constraint" in tr:  # the exact model's holonomic constraint residual (m)
        checks = {"max_constraint_m": float(np.max(np.abs(tr["constraint"]))), **checks}
    nfev = getattr(r, "nfev", None)
    writer.close(
        {
            "status": r.status,
            "warnings": list(getattr(r, "warnings", []) or []),
            "checks": checks,
            "fall_time": r.fall_time,
            "n_records": len(r.t),
            "n_steps": None if nfev is None else int(nfev),
            "wall_time": r.wall_time,
            "cpu_time": getattr(r, "cpu_time", None),
            "t_end": float(r.t[-1]),
            "speed_start": float(tr["speed"][0]),
            "speed_end": float(tr["speed"][-1]),
            "energy_start": float(tr["energy"][0]),
            "energy_end": float(tr["energy"][-1]),
            "max_slip": float(tr["slip"].max()),
        }
    )
    return r


def _write_blocks(writer, traces: dict, block_duration: float, on_block) -> None:
    """Write ``traces`` in chunks of ``block_duration`` simulated seconds."""
    t = np.asarray(traces["t"], dtype=float)
    if t.size == 0:
        return
    edges = np.searchsorted(t, np.arange(1, math.ceil(t[-1] / block_duration) + 1) * block_duration)
    start = 0
    for stop in [*edges.tolist(), t.size]:
        if stop <= start:
            continue
        block = {k: np.asarray(v)[start:stop] for k, v in traces.items()}
        writer.write_block(block)
        if on_block is not None:
            on_block(block)
        start = stop
