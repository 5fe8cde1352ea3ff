"""MuJoCo against the exact nonlinear Whipple model: trajectories, error split, IFToMM, turns.

Every case starts both engines (:mod:`whipple.sim.engines`) from the same state and
records both at the same times:

* **Kicks**: at each speed a roll-rate kick of each size (rad/s) from upright, run for
  ``duration`` or until the fall. Trajectory errors (:mod:`.trajectory`) of MuJoCo in the
  profile and of its Richardson extrapolation ``2 X(tau) - X(2 tau)`` in the friction time
  constant (a second run at ``2 tau``, not logged). **Error split**: the weave fitted
  (:func:`.modal.fit_traces`, amplitude limit :data:`SPLIT_AMPLITUDE_LIMIT`) from the
  exact and the MuJoCo traces beside linear theory: *nonlinearity* = exact - linear
  (grows with the amplitude), *contact softness* = MuJoCo - exact (proportional to
  ``tau``). The amplitude of a case is the largest ``|roll|`` or ``|steer|`` of the exact
  run in the fit window. The **gate amplitude** of a speed is where the nonlinearity
  first reaches the eigenvalue gate ``tolerance + rtol |lambda|`` (1/s), interpolated
  in log-log between the two kicks that bracket it (the error grows as a power of the
  amplitude, the square for small ones).
* **IFToMM M1-M3** (:mod:`whipple.nonlinear.manoeuvres`): 5 s each, trajectory errors.
* **Fall**: an unstable start run until both fall (:data:`DEFAULT_FALL`): trajectory
  errors up to the earlier fall and the time-to-fall error.
* **Steady turn**: MuJoCo started on the exact model's steady circular motion
  (:func:`whipple.nonlinear.steady.steady_turn`) at a speed and lean, with its constant
  steer torque, for 10 s: drift of radius, lean and steer (the exact model beside it).

Gate: a case passes when the larger of its roll and steer errors relative to peak is at
most ``trajectory_tolerance`` (default :data:`DEFAULT_TRAJECTORY_TOLERANCE`).

Logs: ``DIR/nonlinear/<case>_mujoco.mcap`` and ``<case>_exact.mcap``, written by
:func:`whipple.sim.engines.record_run` (same topics and fields).
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from whipple.errors import InputError
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import ParameterSet
from whipple.models.profiles import VERDICT_PROFILE

from .defaults import DEFAULT_KICKS, DEFAULT_RTOL, DEFAULT_TOLERANCE, DEFAULT_TRAJECTORY_TOLERANCE
from .modal import FitSettings, fit_traces
from .trajectory import TrajectoryError, richardson_traces, trajectory_errors

__all__ = [
    "DEFAULT_KICKS",
    "DEFAULT_TRAJECTORY_TOLERANCE",
    "SPLIT_AMPLITUDE_LIMIT",
    "ConstantTorque",
    "CaseResult",
    "TurnResult",
    "NonlinearStudy",
    "run_nonlinear_study",
    "gate_amplitude",
]

#: Amplitude limit (rad) of the error-split fits: large motions are the point.
SPLIT_AMPLITUDE_LIMIT = 0.6
#: Duration (s) of the kick cases and of the IFToMM manoeuvres.
DEFAULT_DURATION = 5.0
#: Records per second (Hz) of every case.
RECORD_RATE = 200.0
#: The steady turn: speed (m/s), lean (rad), duration (s).
DEFAULT_TURN = (5.0, 0.2, 10.0)
#: The fall: speed (m/s), roll-rate kick (rad/s), longest duration (s); at 2.5 m/s, far
#: below the weave speed, a 0.5 rad/s kick falls (60 degrees) in about 1.9 s, before the
#: steer turns across the frame (which the exact model passes since issue 24).
DEFAULT_FALL = (2.5, 0.5, 10.0)


class ConstantTorque:
    """A constant steer torque (N m), as a picklable input for both engines.

    Parameters
    ----------
    torque : float
        The steer torque (N m).
    """

    def __init__(self, torque: float):
        self.torque = float(torque)

    def __call__(self, t):
        return np.zeros_like(np.asarray(t, dtype=float)) + self.torque

    def as_dict(self) -> dict:
        """Description for the run metadata."""
        return {"kind": "constant", "torque": self.torque}

    def __repr__(self) -> str:
        return f"ConstantTorque({self.torque!r})"


@dataclass
class CaseResult:
    """One case (kick, IFToMM manoeuvre, fall or steady turn).

    Attributes
    ----------
    label : str
        ``v5_k0.1``, ``M1``, ``fall``, ``turn``.
    kind : str
        ``kick``, ``iftomm``, ``fall`` or ``turn``.
    speed, kick : float
        Initial speed (m/s) and roll rate (rad/s).
    status : dict of str to str
        Status of the ``exact`` and ``mujoco`` runs.
    trajectory : TrajectoryError
        MuJoCo against the exact model.
    extrapolated : TrajectoryError or None
        Richardson-extrapolated MuJoCo against the exact model.
    linear : complex
        Linear weave eigenvalue (1/s).
    weave : dict of str to complex or None
        Fitted weave of ``exact`` and ``mujoco`` (1/s), ``None`` where refused.
    capsize : dict of str to complex or None
        Fitted capsize where the fit supports it (1/s).
    refused : dict of str to str or None
        Why a weave fit was refused.
    amplitude : float
        Largest ``|roll|`` or ``|steer|`` of the exact run in the fit window (rad).
    logs : dict of str to str
        Log paths per engine.
    passed : bool
        Roll and steer errors within the trajectory tolerance.
    traces : dict of str to dict of str to ndarray
        The kept traces of each engine's run (``t`` in s, angles in rad, ``speed`` in m/s,
        ``energy`` in J), for the plots.
    """

    label: str
    kind: str
    speed: float
    kick: float
    status: dict[str, str]
    trajectory: TrajectoryError
    extrapolated: TrajectoryError | None
    linear: complex
    weave: dict[str, complex | None]
    capsize: dict[str, complex | None]
    refused: dict[str, str | None]
    amplitude: float
    logs: dict[str, str]
    passed: bool = True
    traces: dict[str, dict[str, np.ndarray]] = field(default_factory=dict, repr=False)

    @property
    def nonlinearity(self) -> complex | None:
        """Exact minus linear weave (1/s)."""
        w = self.weave.get("exact")
        return None if w is None else w - self.linear

    @property
    def softness(self) -> complex | None:
        """MuJoCo minus exact weave (1/s)."""
        a, b = self.weave.get("mujoco"), self.weave.get("exact")
        return None if a is None or b is None else a - b

    def as_dict(self) -> dict:
        """JSON-ready dict; complex numbers as ``[re, im]``."""

        def c(z):
            return None if z is None else [float(z.real), float(z.imag)]

        return {
            "label": self.label,
            "kind": self.kind,
            "speed": self.speed,
            "kick_roll_rate": self.kick,
            "status": self.status,
            "passed": self.passed,
            "trajectory": self.trajectory.as_dict(),
            "extrapolated": None if self.extrapolated is None else self.extrapolated.as_dict(),
            "linear_weave": c(self.linear),
            "weave": {k: c(v) for k, v in self.weave.items()},
            "capsize": {k: c(v) for k, v in self.capsize.items()},
            "refused": self.refused,
            "amplitude": self.amplitude,
            "nonlinearity": c(self.nonlinearity),
            "softness": c(self.softness),
            "logs": self.logs,
        }


@dataclass
class TurnResult:
    """MuJoCo held on the exact model's steady turn.

    Attributes
    ----------
    speed, roll, steer, steer_torque, radius : float
        The steady turn (m/s, rad, rad, N m, m).
    duration : float
        Simulated time (s).
    drift : dict of str to dict of str to float
        Per engine (``mujoco``, ``exact``): ``radius``, ``roll``, ``steer``: the largest
        deviation from the steady value over the run (m, rad, rad), and ``*_end``: the
        deviation at the end.
    logs : dict of str to str
    """

    speed: float
    roll: float
    steer: float
    steer_torque: float
    radius: float
    duration: float
    drift: dict[str, dict[str, float]]
    logs: dict[str, str]

    def as_dict(self) -> dict:
        """JSON-ready dict."""
        return dict(self.__dict__)


@dataclass
class NonlinearStudy:
    """All cases of :func:`run_nonlinear_study`.

    Attributes
    ----------
    profile : str
        MuJoCo profile.
    speeds, kicks : list of float
        Speeds (m/s) and kicks (rad/s) of the kick cases.
    cases : list of CaseResult
        Kick cases, then M1-M3 and the fall.
    turn : TurnResult or None
    gate : dict of float to float or None
        Per speed, the amplitude (rad) at which linear theory's weave leaves the gate
        (``None``: not reached within the kicks).
    tolerance, rtol, trajectory_tolerance : float
        Eigenvalue gate (1/s, relative) and trajectory gate (relative to peak).
    wall_time : float
        Seconds for the study.
    engine : str
        The engine against the exact model (:data:`whipple.sim.engines.REGISTRY`); its
        traces, statuses and fits are under the key ``mujoco`` of each case whatever it is.
    """

    profile: str
    speeds: list[float]
    kicks: list[float]
    cases: list[CaseResult]
    turn: TurnResult | None
    gate: dict[float, float | None]
    tolerance: float
    rtol: float
    trajectory_tolerance: float
    wall_time: float
    engine: str = "mujoco"

    @property
    def passed(self) -> bool:
        """Every case within the trajectory tolerance."""
        return all(c.passed for c in self.cases)

    def as_dict(self) -> dict:
        """JSON-ready dict (``report.json``'s ``nonlinear``)."""
        return {
            "profile": self.profile,
            "engine": self.engine,
            "speeds": self.speeds,
            "kicks": self.kicks,
            "tolerance": self.tolerance,
            "rtol": self.rtol,
            "trajectory_tolerance": self.trajectory_tolerance,
            "passed": self.passed,
            "wall_time_s": self.wall_time,
            "gate_amplitude": {f"{v:g}": a for v, a in self.gate.items()},
            "cases": [c.as_dict() for c in self.cases],
            "turn": None if self.turn is None else self.turn.as_dict(),
        }


def _fit(tr: dict, lam: np.ndarray, settings: FitSettings):
    fit = fit_traces(tr["t"], tr["roll"], tr["steer"], lam, settings)
    if fit.refused:
        return None, None, fit.refused, fit.window
    weave = fit.mode("weave")
    caps = fit.mode("capsize")
    return weave.varpro, caps.varpro if caps.error is not None else None, weave.reason, fit.window


_KEEP = ("t", "roll", "steer", "yaw", "speed", "x", "y", "energy", "yaw_rate")
#: The error-split fits use every ``_FIT_STRIDE``-th record.
_FIT_STRIDE = 2


def _case(task: dict) -> dict:
    """Worker: both engines (and MuJoCo at 2 tau) for one case; logs; fits."""
    from whipple.models.profiles import get_profile
    from whipple.sim.engines import ExactEngine, MujocoEngine, record_run
    from whipple.sim.state import Perturbation

    p: ParameterSet = task["p"]
    prof = get_profile(task["profile"])
    pert = Perturbation(**task["perturbation"])
    kw = {"record_rate": RECORD_RATE}
    if task.get("torque") is not None:
        kw["steer_torque"] = ConstantTorque(task["torque"])
    speed, duration = task["speed"], task["duration"]
    out = {}
    logs = {}
    tested = task.get("engine", "mujoco")
    if tested == "mujoco":
        engine_under_test = MujocoEngine(p, prof)
    else:
        from whipple.sim.engines import make_engine

        engine_under_test = make_engine(tested, p, profile=prof)
    for name, engine in (("exact", ExactEngine(p)), ("mujoco", engine_under_test)):
        # the tested engine's results go under "mujoco"; its log is named after it
        stem = "exact" if name == "exact" else tested
        path = Path(task["dir"]) / f"{task['label']}_{stem}.mcap"
        extra = {"on_singular": "stop"} if name == "exact" else {}
        r = record_run(path, engine, speed, duration, pert, **kw, **extra)
        out[name] = r
        logs[name] = str(path)
    runs = {k: {n: np.asarray(r.traces[n]) for n in _KEEP} for k, r in out.items()}
    res = {
        "logs": logs,
        "traces": runs,
        "status": {k: r.status for k, r in out.items()},
        "fall": {k: r.fall_time for k, r in out.items()},
    }
    if task["richardson"]:
        tau = prof.timeconst_friction or prof.timeconst
        prof2 = prof.with_(name=f"{prof.name}x2", timeconst_friction=2 * tau)
        if tested == "mujoco":
            r2 = MujocoEngine(p, prof2).run(speed, duration, pert, **kw)
        else:
            from whipple.sim.engines import make_engine

            r2 = make_engine(tested, p, profile=prof2).run(speed, duration, pert, **kw)
        res["richardson"] = richardson_traces(runs["mujoco"], dict(r2.traces))
    if task["fit"]:
        lam = eigenvalues(p, speed)[0]
        settings = FitSettings(amplitude_limit=SPLIT_AMPLITUDE_LIMIT)
        # every other record (100 Hz): the matrix pencil's SVD grows as the cube of the
        # samples, and 500 samples over 5 s resolve the weave and the castor amply
        fits = {
            k: _fit({n: v[::_FIT_STRIDE] for n, v in runs[k].items()}, lam, settings) for k in runs
        }
        res["fits"] = fits
        window = fits["exact"][3]
        tr = runs["exact"]
        sel = (
            (tr["t"] >= window[0]) & (tr["t"] <= window[1])
            if window
            else np.ones(tr["t"].size, bool)
        )
        res["amplitude"] = float(
            max(np.max(np.abs(tr["roll"][sel])), np.max(np.abs(tr["steer"][sel])))
        )
    return res


def _cost(task: dict) -> float:
    """Expected MuJoCo seconds of a case (a fall ends after about 2 s)."""
    seconds = 2.0 if task["kind"] == "fall" else task["duration"]
    return seconds * (2 if task["richardson"] else 1)


def gate_amplitude(
    amplitudes: np.ndarray, errors: np.ndarray, bound: float
) -> tuple[float | None, str]:
    """Amplitude (rad) at which ``errors`` first reaches ``bound`` (log-log interpolation).

    Parameters
    ----------
    amplitudes : ndarray
        Amplitudes of the cases (rad), any order.
    errors : ndarray
        ``max(|Re|, |Im|)`` of the nonlinearity (1/s); NaN where not fitted.
    bound : float
        The gate (1/s).

    Returns
    -------
    amplitude : float or None
        ``None`` when no fitted case reaches the bound, or the smallest already does.
    note : str
        How it was found.
    """
    a, e = np.asarray(amplitudes, float), np.asarray(errors, float)
    ok = np.isfinite(a) & np.isfinite(e) & (a > 0) & (e > 0)
    a, e = a[ok], e[ok]
    order = np.argsort(a)
    a, e = a[order], e[order]
    if a.size == 0:
        return None, "no fitted case"
    above = np.nonzero(e >= bound)[0]
    if above.size == 0:
        return None, f"not reached up to {a[-1]:.3g} rad"
    i = int(above[0])
    if i == 0:
        return None, f"already at the smallest amplitude {a[0]:.3g} rad"
    la, le = np.log(a[i - 1 : i + 1]), np.log(e[i - 1 : i + 1])
    x = la[0] + (math.log(bound) - le[0]) * (la[1] - la[0]) / (le[1] - le[0])
    return float(math.exp(x)), f"between {a[i - 1]:.3g} and {a[i]:.3g} rad"


def run_nonlinear_study(
    p: ParameterSet,
    speeds,
    out: str | Path,
    *,
    profile: str = VERDICT_PROFILE,
    kicks=DEFAULT_KICKS,
    duration: float = DEFAULT_DURATION,
    tolerance: float = DEFAULT_TOLERANCE,
    rtol: float = DEFAULT_RTOL,
    trajectory_tolerance: float = DEFAULT_TRAJECTORY_TOLERANCE,
    iftomm: bool = True,
    turn: tuple[float, float, float] | None = DEFAULT_TURN,
    fall: tuple[float, float, float] | None = DEFAULT_FALL,
    jobs: int | None = None,
    progress: bool = False,
    engine: str = "mujoco",
) -> NonlinearStudy:
    """Run every case of the module docstring and collect the results.

    Parameters
    ----------
    p : ParameterSet
    speeds : sequence of float
        Speeds of the kick cases (m/s), positive.
    out : str or Path
        Output directory; logs go to ``out/nonlinear/``.
    profile : str
        MuJoCo profile.
    kicks : sequence of float
        Roll-rate kicks (rad/s), positive.
    duration : float
        Seconds per kick case and IFToMM manoeuvre.
    tolerance, rtol : float
        Eigenvalue gate (1/s; relative), for the gate amplitude.
    trajectory_tolerance : float
        Largest roll/steer error relative to peak that passes.
    iftomm : bool
        Run M1-M3 (benchmark manoeuvres; on this bicycle).
    turn : (speed, roll, duration) or None
        The steady turn (m/s, rad, s), or none.
    fall : (speed, kick, duration) or None
        The falling case (m/s, rad/s, s), or none.
    jobs : int, optional
        Worker processes (default: CPUs available).
    progress : bool
        Progress bar on stderr.
    engine : str
        The engine against the exact model (default ``mujoco``); the Richardson
        extrapolation in the friction time constant is run for the MuJoCo family only.

    Returns
    -------
    NonlinearStudy

    Raises
    ------
    ValueError
        For bad speeds, kicks or tolerances (the message names the option).
    """
    from whipple.nonlinear.manoeuvres import IFTOMM
    from whipple.sim.executor import open_executor
    from whipple.sim.progress import Progress

    t0 = time.perf_counter()
    speeds = [float(v) for v in np.atleast_1d(np.asarray(speeds, dtype=float))]
    kicks = [float(k) for k in kicks]
    if not kicks or not all(math.isfinite(k) and k > 0 for k in kicks):
        raise InputError(f"kicks: must be positive roll rates (rad/s), got {kicks!r}")
    if not (math.isfinite(trajectory_tolerance) and trajectory_tolerance > 0):
        raise InputError(f"trajectory-tolerance: must be positive, got {trajectory_tolerance!r}")
    if not all(math.isfinite(v) and v > 0 for v in speeds):
        raise InputError("speeds: the nonlinear comparison needs positive speeds")
    from whipple.sim.engines import REGISTRY, engine_class

    engine_class(engine)  # unknown or not installed: refused before any work
    mjcf_family = "profile" in REGISTRY[engine].defaults
    logdir = Path(out) / "nonlinear"
    logdir.mkdir(parents=True, exist_ok=True)
    tasks = []
    base = {"p": p, "profile": profile, "dir": str(logdir), "duration": duration, "engine": engine}
    for v in speeds:
        for k in kicks:
            tasks.append(
                {
                    **base,
                    "label": f"v{v:g}_k{k:g}",
                    "kind": "kick",
                    "speed": v,
                    "kick": k,
                    "perturbation": {"roll_rate": k, "label": f"kick {k:g}"},
                    "richardson": mjcf_family,
                    "fit": True,
                }
            )
    if iftomm:
        for name, (v, k) in IFTOMM.items():
            tasks.append(
                {
                    **base,
                    "label": name,
                    "kind": "iftomm",
                    "speed": v,
                    "kick": k,
                    "perturbation": {"roll_rate": k, "label": f"IFToMM {name}"},
                    "richardson": mjcf_family,
                    "fit": False,
                }
            )
    if fall is not None:
        fv, fk, fdur = fall
        tasks.append(
            {
                **base,
                "duration": fdur,
                "label": "fall",
                "kind": "fall",
                "speed": fv,
                "kick": fk,
                "perturbation": {"roll_rate": fk, "label": f"kick {fk:g} (fall)"},
                "richardson": mjcf_family,
                "fit": False,
            }
        )
    steady = None
    if turn is not None:
        from whipple.nonlinear.steady import steady_turn

        tv, troll, tdur = turn
        steady = steady_turn(p, tv, troll)
        tasks.append(
            {
                **base,
                "duration": tdur,
                "label": "turn",
                "kind": "turn",
                # the engines take the rear wheel's rolling speed (sim.engines)
                "speed": tv - float(p.values["rR"]) * steady.yaw_rate * math.sin(troll),
                "kick": 0.0,
                "perturbation": {"roll": troll, "steer": steady.steer, "label": "steady turn"},
                "torque": steady.steer_torque,
                "richardson": False,
                "fit": False,
            }
        )
    # the costliest first (MuJoCo seconds), so that the workers finish together
    order = sorted(range(len(tasks)), key=lambda i: -_cost(tasks[i]))
    workers = max(1, min(jobs or len(os.sched_getaffinity(0)), len(tasks)))
    n_turn = sum(t["kind"] == "turn" for t in tasks)
    label = f"nonlinear ({len(tasks) - n_turn} trajectories" + (
        " + the steady turn)" if n_turn else ")"
    )
    bar = Progress(len(tasks), label) if progress else None
    results: dict[int, dict] = {}
    with open_executor("processes", workers) as ex:  # serial for one worker
        for done in ex.run(_case, [tasks[i] for i in order]):
            results[order[done.index]] = done.result()
            if bar:
                bar.update()

    cases: list[CaseResult] = []
    turn_result = None
    for i, task in enumerate(tasks):
        res = results[i]
        tr = res["traces"]
        if task["kind"] == "turn":
            turn_result = _turn_result(p, steady, task, res)
            continue
        traj = trajectory_errors(
            tr["exact"], tr["mujoco"], fall_time_ref=res["fall"]["exact"],
            fall_time_test=res["fall"]["mujoco"],
        )  # fmt: skip
        rich = trajectory_errors(tr["exact"], res["richardson"]) if "richardson" in res else None
        lam = eigenvalues(p, task["speed"])[0]
        fits = res.get("fits", {})
        cases.append(
            CaseResult(
                label=task["label"],
                kind=task["kind"],
                speed=task["speed"],
                kick=task["kick"],
                status=res["status"],
                trajectory=traj,
                extrapolated=rich,
                linear=complex(lam[0]),
                weave={k: (None if f[0] is None else complex(f[0])) for k, f in fits.items()},
                capsize={k: (None if f[1] is None else complex(f[1])) for k, f in fits.items()},
                refused={k: f[2] for k, f in fits.items()},
                amplitude=float(res.get("amplitude", math.nan)),
                logs=res["logs"],
                passed=traj.worst <= trajectory_tolerance,
                traces=tr,
            )
        )
    gate = {}
    for v in speeds:
        cs = [c for c in cases if c.kind == "kick" and c.speed == v]
        bound = tolerance + rtol * abs(cs[0].linear)
        errs = [
            math.nan if c.nonlinearity is None
            else max(abs(c.nonlinearity.real), abs(c.nonlinearity.imag))
            for c in cs
        ]  # fmt: skip
        gate[v] = gate_amplitude(np.array([c.amplitude for c in cs]), np.array(errs), bound)
    return NonlinearStudy(
        profile=profile,
        speeds=speeds,
        kicks=kicks,
        cases=cases,
        turn=turn_result,
        gate={v: g[0] for v, g in gate.items()},
        tolerance=tolerance,
        rtol=rtol,
        trajectory_tolerance=trajectory_tolerance,
        wall_time=time.perf_counter() - t0,
        engine=engine,
    )


def _turn_result(p: ParameterSet, steady, task: dict, res: dict) -> TurnResult:
    rr = float(p.values["rR"])
    drift = {}
    for name, tr in res["traces"].items():
        # radius of the rear contact's circle: contact speed over yaw rate
        contact = tr["speed"] + rr * tr["yaw_rate"] * np.sin(tr["roll"])
        radius = contact / tr["yaw_rate"]
        d = {}
        for key, series, ref in (
            ("radius", radius, steady.radius),
            ("roll", tr["roll"], steady.roll),
            ("steer", tr["steer"], steady.steer),
        ):
            dev = np.asarray(series) - ref
            d[key] = float(np.max(np.abs(dev)))
            d[f"{key}_end"] = float(dev[-1])
        drift[name] = d
    return TurnResult(
        speed=float(steady.speed),
        roll=float(steady.roll),
        steer=float(steady.steer),
        steer_torque=float(steady.steer_torque),
        radius=float(steady.radius),
        duration=float(task["duration"]),
        drift=drift,
        logs=res["logs"],
    )
