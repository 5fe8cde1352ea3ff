"""The engines' leaderboard: every installed engine on the same cases, one report.

**Eigenvalues.** For each engine (:data:`whipple.sim.engines.REGISTRY`) and each speed of
the cases, the bicycle is kicked from upright (the kick of
:func:`compare.pipeline.kick_for`, small enough for the linear regime) and the weave,
capsize and castor eigenvalues are fitted to the roll and steer traces
(:func:`compare.modal.fit_traces`) at two or three time steps:

* an engine with its own steps (``EngineSpec.timesteps``: PyBullet, Drake, DART, any
  :class:`~whipple.sim.engines.multibody.StepEngine`) runs at those, passed as its
  ``timestep`` setting;
* the MuJoCo family (an engine with a ``profile`` setting) runs at the cases' steps
  through the MJCF profile :func:`step_profile` (the friction time constant at two steps,
  so its error is first order in the step: :mod:`models.profiles`);
* an engine with neither (the exact model) runs once, adaptive.

The errors against linear theory are Richardson-extrapolated to a zero step in the
engine's order ``p`` (``EngineSpec.order``) from the two finest steps, ``e0 = (r^p e(h) -
e(r h)) / (r^p - 1)`` (:func:`richardson`); with three steps the observed order
``log(|e(h3) - e(h2)| / |e(h2) - e(h1)|) / log r`` is reported beside it.

**Trajectories against the exact model** (:data:`TRAJECTORIES`), at the engine's finest
step: IFToMM M1-M3 (:data:`whipple.nonlinear.manoeuvres.IFTOMM`, 5 s), a large kick
(2 rad/s at 5 m/s, 5 s: the exact model's roll reaches 0.38 rad and steer 0.39 rad) and a
fall at 2.5 m/s (below the weave speed; a 0.5 rad/s kick falls at 1.93 s in the exact
model: :data:`compare.nonlinear.DEFAULT_FALL`). For each: RMS and largest roll and steer
error up to the earlier end (a run stops at its fall), the error relative to the exact
model's peak against ``compare``'s trajectory tolerance, the fall times and their
difference, and the lean offset over the last second.

**Per engine:** energy drift (largest ``|E - E0| / |E0|``), largest contact slip, CPU
seconds per simulated second at each step, version, settings (``settings()`` or the run
metadata's profile), wall time, what broke (:func:`classify`: an error, a diverged state,
a fall the exact model does not make or the reverse, a fall time off by more than
:data:`FALL_TIME_LIMIT`, a drift to a steady lean, chatter) and a verdict sentence.

**The gate** is ``compare``'s (:func:`compare.pipeline.within` on every fitted mode at
every speed, the weave required), applied to the extrapolated errors (to the only step's
with one step), so CI can hold any engine to it. The modes judged at a speed are those
the fit resolves on the exact model's run there (it has no step error): a mode the fit
refuses on the exact model's own traces is not identifiable from the case, and one an
engine's traces yield anyway is named in the verdict, not gated; the trajectory columns are measured
beside it. A failed run is a row of the report, never a crash; ``mjwarp`` is skipped, with
the reason, on a machine without CUDA unless it is named.

Output (``DIR``): ``leaderboard.json``, ``leaderboard.md``, ``leaderboard_steps.png``
(weave error against the step per engine) and ``leaderboard_trajectories.png`` (the
``stem`` ``leaderboard_fast`` for the CI subset).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from whipple.jsonsafe import jsonable
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import ParameterSet

from .defaults import DEFAULT_TRAJECTORY_TOLERANCE
from .modal import FitSettings, ModeResult, fit_traces
from .pipeline import DEFAULT_RTOL, DEFAULT_TOLERANCE, kick_for, within

__all__ = [
    "FULL",
    "FAST",
    "TRAJECTORIES",
    "FALL_TIME_LIMIT",
    "LEAN_OFFSET_LIMIT",
    "Cases",
    "TrajectoryCase",
    "Leaderboard",
    "run_leaderboard",
    "richardson",
    "richardson_first_order",
    "observed_order",
    "step_profile",
    "engine_steps",
    "make_at_step",
    "classify",
    "roughness",
]

#: A fall time (s) further than this from the exact model's is "what broke".
FALL_TIME_LIMIT = 0.1
#: A lean offset (rad) from the exact model's over the last second larger than this, with
#: the difference steady there (its spread below half the offset), is a drift to a
#: steady lean.
LEAN_OFFSET_LIMIT = 0.01
#: :func:`roughness` above this, on a signal above its floor, is chatter (a smooth
#: signal sampled at 200-500 Hz with 1 Hz motion measures about 0.01, white noise 1.7).
ROUGHNESS_LIMIT = 0.5
#: Slip (m/s) below which the contact's slip is not judged for chatter (0.2 % of 5 m/s;
#: MuJoCo's soft contact slips 1-2 mm/s with single-step spikes to 5 mm/s in the 2 rad/s
#: kick at 5 m/s, measured).
SLIP_FLOOR = 1e-2
#: Lean (rad) beyond which the slip is not judged: a tyre that slides in the last
#: hundredths of a second of a fall (MuJoCo: 0.23 m/s above 57 degrees) has not chattered.
CHATTER_LEAN = 0.8
#: Largest relative energy jump between two records below which energy is not judged
#: for chatter (dimensionless).
ENERGY_JUMP_FLOOR = 1e-4


@dataclass(frozen=True)
class TrajectoryCase:
    """One trajectory against the exact model.

    Attributes
    ----------
    name : str
        ``M1``, ``M2``, ``M3``, ``kick``, ``fall``.
    speed : float
        Initial speed (m/s).
    kick : float
        Initial roll rate (rad/s).
    duration : float
        Longest simulated time (s); a run stops at its fall.
    """

    name: str
    speed: float
    kick: float
    duration: float


def _iftomm() -> tuple[TrajectoryCase, ...]:
    from whipple.nonlinear.manoeuvres import IFTOMM

    from .nonlinear import DEFAULT_DURATION

    return tuple(TrajectoryCase(n, v, k, DEFAULT_DURATION) for n, (v, k) in IFTOMM.items())


def _fall() -> TrajectoryCase:
    from .nonlinear import DEFAULT_FALL

    v, k, _ = DEFAULT_FALL
    return TrajectoryCase("fall", v, k, 4.0)  # the exact model falls at 1.93 s


#: The trajectory cases of the full report: IFToMM M1-M3, a 2 rad/s kick at 5 m/s, the
#: fall at 2.5 m/s.
TRAJECTORIES: tuple[TrajectoryCase, ...] = (
    *_iftomm(),
    TrajectoryCase("kick", 5.0, 2.0, 5.0),
    _fall(),
)


@dataclass(frozen=True)
class Cases:
    """What every engine is run on.

    Attributes
    ----------
    speeds : tuple of float
        Forward speeds of the eigenvalue fits (m/s).
    timesteps : tuple of float
        Time steps (s) of the MuJoCo family, coarsest first, each a whole fraction of
        the previous (engines with their own ``EngineSpec.timesteps`` use those).
    duration : float
        Simulated seconds per fit run (s): ``compare``'s 8 s by default (with 6 s the fit
        accepts a castor at 4 m/s that is 1.9e-2 1/s off on the exact model itself, its
        kick being larger; with 8 s it refuses it as below 1 % of the motion, measured).
    trajectories : tuple of TrajectoryCase
        The trajectory cases against the exact model (speeds in m/s, kicks in rad/s,
        durations in s).
    max_steps : int or None
        Use at most this many of an engine's own steps (the coarsest); ``None``: all.
    record_rate : float
        Records per second of the fit runs (Hz).
    trajectory_record_rate : float
        Records per second of the trajectory runs (Hz).
    """

    speeds: tuple[float, ...] = (4.0, 5.0, 6.0)
    timesteps: tuple[float, ...] = (4e-4, 2e-4, 1e-4)
    duration: float = 8.0
    trajectories: tuple[TrajectoryCase, ...] = TRAJECTORIES
    max_steps: int | None = None
    record_rate: float = 500.0
    trajectory_record_rate: float = 200.0

    def as_dict(self) -> dict[str, Any]:
        """The cases as a JSON-ready dict."""
        d = asdict(self)
        d["trajectories"] = [asdict(c) for c in self.trajectories]
        return d


#: The full report (docs/engines/).
FULL = Cases()
#: The subset for CI: 5 m/s, the two coarsest steps, 5 s fit runs, the large kick for
#: 1 s and the fall.
FAST = Cases(
    speeds=(5.0,),
    timesteps=(4e-4, 2e-4),
    duration=5.0,
    trajectories=(TrajectoryCase("kick", 5.0, 2.0, 1.0), _fall()),
    max_steps=2,
)


def step_profile(timestep: float):
    """The MJCF profile at ``timestep`` (s): ``fast`` with the friction time constant at
    two steps (the first-order error of :mod:`models.profiles`).

    Parameters
    ----------
    timestep : float
        Integration time step (s).
    """
    from whipple.models.profiles import get_profile

    return get_profile("fast").with_(
        name=f"dt{timestep:g}",
        timestep=float(timestep),
        timeconst_friction=2.0 * float(timestep),
        timeconst=max(1e-3, 2.0 * float(timestep)),
    )


def richardson(h, e, order: int = 1) -> complex | None:
    """Error extrapolated to a zero step from the two finest steps, in order ``order``.

    ``e0 = (r^p e(h) - e(r h)) / (r^p - 1)`` with ``h`` the finest step and ``r h`` the
    next one.

    Parameters
    ----------
    h : sequence of float
        Time steps (s), any order.
    e : sequence of complex or None
        Errors at those steps (1/s); ``None`` entries are skipped.
    order : int
        Order ``p`` of the error in the step (dimensionless, >= 1).

    Returns
    -------
    complex or None
        ``None`` with fewer than two errors.
    """
    pairs = sorted(((float(a), b) for a, b in zip(h, e, strict=True) if b is not None))
    if len(pairs) < 2:
        return None
    (h1, e1), (h2, e2) = pairs[0], pairs[1]
    rp = (h2 / h1) ** int(order)
    return complex((rp * complex(e1) - complex(e2)) / (rp - 1.0))


def richardson_first_order(h, e) -> complex | None:
    """:func:`richardson` with ``order=1``.

    Parameters
    ----------
    h : sequence of float
        Time steps (s), any order.
    e : sequence of complex or None
        Errors at those steps (1/s); ``None`` entries are skipped.
    """
    return richardson(h, e, 1)


def observed_order(h, e) -> float | None:
    """Order of the error in the step observed from the three finest steps.

    ``log(|e(h3) - e(h2)| / |e(h2) - e(h1)|) / log(h2 / h1)`` with ``h1 < h2 < h3`` in a
    constant ratio.

    Parameters
    ----------
    h : sequence of float
        Time steps (s), any order.
    e : sequence of complex or None
        Errors at those steps (1/s); ``None`` entries are skipped.

    Returns
    -------
    float or None
        ``None`` with fewer than three errors or equal differences of zero.
    """
    pairs = sorted(((float(a), b) for a, b in zip(h, e, strict=True) if b is not None))
    if len(pairs) < 3:
        return None
    (h1, e1), (h2, e2), (_, e3) = pairs[:3]
    d1, d2 = abs(complex(e2) - complex(e1)), abs(complex(e3) - complex(e2))
    if d1 == 0.0 or d2 == 0.0:
        return None
    return float(math.log(d2 / d1) / math.log(h2 / h1))


def engine_steps(name: str, cases: Cases) -> tuple[tuple[float | None, ...], str | None]:
    """The time steps engine ``name`` runs at and how they are set.

    Parameters
    ----------
    name : str
        An engine of :data:`whipple.sim.engines.REGISTRY`.
    cases : Cases
        The cases (their ``timesteps`` in s and ``max_steps``).

    Returns
    -------
    steps : tuple of float or None
        Coarsest first (s); ``(None,)`` for one adaptive run.
    how : str or None
        ``"timestep"`` (the engine's setting), ``"profile"`` (the MJCF profile
        :func:`step_profile`) or ``None`` (adaptive).
    """
    from whipple.sim.engines import REGISTRY

    spec = REGISTRY[name]
    if spec.timesteps:
        steps = tuple(float(h) for h in spec.timesteps)
        if cases.max_steps is not None:
            steps = steps[: max(1, cases.max_steps)]
        return steps, "timestep"
    if "profile" in spec.defaults:
        return tuple(cases.timesteps), "profile"
    return (None,), None


def make_at_step(name: str, p: ParameterSet, h: float | None, how: str | None):
    """Engine ``name`` built for ``p`` at step ``h`` the way :func:`engine_steps` says.

    Parameters
    ----------
    name : str
        An engine of :data:`whipple.sim.engines.REGISTRY`.
    p : ParameterSet
        The bicycle.
    h : float or None
        Time step (s); ``None`` for an adaptive engine.
    how : str or None
        ``"timestep"``, ``"profile"`` or ``None`` (:func:`engine_steps`).
    """
    from whipple.sim.engines import make_engine

    if how == "profile":
        return make_engine(name, p, profile=step_profile(h))
    if how == "timestep":
        return make_engine(name, p, timestep=h)
    return make_engine(name, p)


def _run(engine, **run) -> tuple[Any, float]:
    """One run and its CPU seconds (the engine's own count where it keeps one)."""
    c0 = time.process_time()
    r = engine.run(**run)
    cpu = time.process_time() - c0
    own = getattr(r, "cpu_time", None)
    return r, float(own) if isinstance(own, int | float) and own > 0 else cpu


def _settings(engine, r) -> dict[str, Any]:
    if hasattr(engine, "settings") and callable(engine.settings):
        return dict(engine.settings())
    prof = (getattr(r, "metadata", None) or {}).get("profile")
    if isinstance(prof, dict):
        return dict(prof)
    prof = getattr(engine, "profile", None)
    if prof is not None and hasattr(prof, "as_dict"):
        return prof.as_dict()
    return {k: getattr(engine, k) for k in ("rtol", "atol") if hasattr(engine, k)}


def roughness(x) -> float:
    """RMS of the second difference of ``x`` over the RMS of its first difference.

    About ``omega dt`` for a smooth signal (0.01 for 1 Hz motion at 500 Hz), ``sqrt(3)``
    for white noise: a signal that chatters between records measures near 1.

    Parameters
    ----------
    x : ndarray
        Samples at a constant rate (any unit).

    Returns
    -------
    float
        Dimensionless; 0 for fewer than three samples or a constant signal.
    """
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 3:
        return 0.0
    d1 = np.diff(x)
    r1 = float(np.sqrt(np.mean(d1**2)))
    if r1 == 0.0:
        return 0.0
    return float(np.sqrt(np.mean(np.diff(d1) ** 2)) / r1)


def _run_measures(tr: dict) -> dict[str, float]:
    """Energy drift, slip and chatter measures of one run's traces."""
    e = np.asarray(tr["energy"], dtype=float)
    e0 = abs(float(e[0])) or 1.0
    slip = np.asarray(tr.get("slip", np.zeros(1)), dtype=float)
    t = np.asarray(tr["t"], dtype=float)
    upright = np.abs(np.asarray(tr["roll"], dtype=float)) < CHATTER_LEAN
    judged = slip[upright] if slip.shape == upright.shape else slip
    out = {
        "energy_drift": float(np.max(np.abs(e - e[0])) / e0),
        "energy_jump": float(np.max(np.abs(np.diff(e))) / e0) if e.size > 1 else 0.0,
        "energy_roughness": roughness(e),
        "max_slip": float(np.max(np.abs(slip))) if slip.size else 0.0,
        "slip_upright": float(np.max(np.abs(judged))) if judged.size else 0.0,
        "slip_roughness": roughness(judged),
        "simulated": float(t[-1]) if t.size else 0.0,
    }
    out["chattered"] = bool(
        (out["slip_upright"] > SLIP_FLOOR and out["slip_roughness"] > ROUGHNESS_LIMIT)
        or (out["energy_jump"] > ENERGY_JUMP_FLOOR and out["energy_roughness"] > ROUGHNESS_LIMIT)
    )
    return out


def _trajectory(case: TrajectoryCase, ex, r) -> dict[str, Any]:
    """Errors of run ``r`` against the exact run ``ex`` of one trajectory case."""
    n = min(len(ex.t), len(r.t))
    res: dict[str, Any] = {
        "case": case.name,
        "speed": case.speed,
        "kick": case.kick,
        "duration": case.duration,
        "status": r.status,
        "exact_status": ex.status,
        "fall_time": r.fall_time,
        "exact_fall_time": ex.fall_time,
        "fall_time_error": None
        if r.fall_time is None or ex.fall_time is None
        else float(r.fall_time) - float(ex.fall_time),
        "compared_until": float(np.asarray(ex.t)[n - 1]) if n else 0.0,
    }
    worst = 0.0
    for q in ("roll", "steer"):
        d = np.asarray(r[q])[:n] - np.asarray(ex[q])[:n]
        peak = float(np.max(np.abs(np.asarray(ex[q])[:n]))) if n else 0.0
        res[f"rms_{q}"] = float(np.sqrt(np.mean(d**2))) if n else None
        res[f"max_{q}"] = float(np.max(np.abs(d))) if n else None
        if n and peak > 0:
            worst = max(worst, res[f"max_{q}"] / peak)
    res["relative_error"] = worst
    res["within_tolerance"] = bool(worst <= DEFAULT_TRAJECTORY_TOLERANCE)
    # the lean over the last second, where neither fell
    t = np.asarray(ex.t)[:n]
    last = t >= (t[-1] - 1.0) if n else np.zeros(0, bool)
    res["lean_offset"] = None
    if n and r.status == "completed" and ex.status == "completed" and t[-1] >= 2.0:
        d = np.asarray(r["roll"])[:n][last] - np.asarray(ex["roll"])[:n][last]
        res["lean_offset"] = float(np.mean(d))
        res["lean_offset_spread"] = float(np.std(d))
    res.update({k: v for k, v in _run_measures(r.traces).items() if k != "simulated"})
    return res


def classify(rows: list[dict], trajectories: list[dict]) -> list[str]:
    """What broke, from an engine's fit rows and trajectory results.

    Parameters
    ----------
    rows : list of dict
        Its fit rows (``status``, ``error``, ``chattered``, ``speed`` in m/s,
        ``timestep`` in s).
    trajectories : list of dict
        Its trajectory results (``status``, ``exact_status``, ``fall_time_error`` in s,
        ``lean_offset`` in rad, ``chattered``).

    Returns
    -------
    list of str
        One measured phrase per thing that broke; empty when nothing did.
    """
    out: list[str] = []
    for r in rows:
        where = f"{r['speed']:g} m/s, step {_h(r['timestep'])}"
        if r.get("status") == "error":
            out.append(f"error at {where}: {r.get('error')}")
        elif r.get("status") == "diverged":
            out.append(f"diverged at {where}")
        elif r.get("status") == "fallen":
            out.append(f"fell at {where} (a small kick; linear theory: no fall)")
        if r.get("chattered"):
            out.append(
                f"chattered at {where} (slip {r['slip_upright']:.2g} m/s, roughness "
                f"{r['slip_roughness']:.2f}; energy roughness {r['energy_roughness']:.2f})"
            )
    for tr in trajectories:
        c = tr["case"]
        if tr.get("status") == "error":
            out.append(f"error in {c}: {tr.get('error')}")
            continue
        if tr.get("status") == "diverged":
            out.append(f"diverged in {c}")
        if tr.get("status") == "fallen" and tr.get("exact_status") != "fallen":
            out.append(f"fell in {c} at {tr['fall_time']:.3g} s (the exact model does not)")
        if tr.get("exact_status") == "fallen" and tr.get("status") != "fallen":
            out.append(
                f"did not fall in {c} (the exact model falls at {tr['exact_fall_time']:.3g} s)"
            )
        dt = tr.get("fall_time_error")
        if dt is not None and abs(dt) > FALL_TIME_LIMIT:
            out.append(f"fall time off by {dt:+.3g} s in {c}")
        off = tr.get("lean_offset")
        if (
            off is not None
            and abs(off) > LEAN_OFFSET_LIMIT
            and tr.get("lean_offset_spread", 0.0) < 0.5 * abs(off)
        ):
            out.append(f"drifted to a steady lean in {c}: {off:+.3g} rad from the exact model")
        if tr.get("chattered"):
            out.append(
                f"chattered in {c} (slip {tr['slip_upright']:.2g} m/s, roughness "
                f"{tr['slip_roughness']:.2f}; energy jump {tr['energy_jump']:.2g})"
            )
    return out


def _gate(lam: complex, tolerance: float, rtol: float) -> float:
    return tolerance + rtol * abs(lam)


def _verdict(
    name: str, summary: dict, tolerance: float, rtol: float, floor: dict | None = None
) -> str:
    """The engine's one-sentence verdict, with the measured reason of a failure
    (``floor``: the exact model's summary, whose fitted errors are the fit's own)."""
    if summary.get("skipped"):
        return f"not run: {summary['skipped']}"
    reasons: list[str] = []
    notes: list[str] = []
    worst = (0.0, "")
    for v, speed in summary["speeds"].items():
        if speed.get("failed_runs"):
            reasons.append(f"{v} m/s: {speed['failed_runs']} run(s) failed")
        final, lin = speed["final"], speed["linear"]
        if final.get("weave") is None:
            reasons.append(f"{v} m/s: no weave fitted ({speed.get('weave_reason') or 'refused'})")
        for mode in speed.get("not_gated") or []:
            notes.append(
                f"{mode} at {v} m/s fitted ({_c(final[mode])} 1/s) but not gated: the fit "
                "refuses it on the exact model's run"
            )
        for mode, e in final.items():
            if e is None or mode not in lin or mode in (speed.get("not_gated") or []):
                continue
            e, bound = complex(e), _gate(complex(lin[mode]), tolerance, rtol)
            ratio = max(abs(e.real), abs(e.imag)) / bound
            if ratio > worst[0]:
                worst = (ratio, f"{mode} at {v} m/s")
            if ratio <= 1.0:
                continue
            fine = speed["errors"][mode][-1]
            why = ""
            ref = ((floor or {}).get("speeds", {}).get(v, {}).get("final") or {}).get(mode)
            if name != "exact" and ref is not None:
                ref = complex(ref)
                if max(abs(ref.real), abs(ref.imag)) > bound:
                    why = (
                        f"the exact model's own fit errs by {_c(ref)} 1/s: the fit, not the engine"
                    )
            if not why and fine is not None and len(summary["steps"]) >= 2:
                fine = complex(fine)
                change = abs(fine - e)
                if change < 0.3 * abs(fine):
                    why = (
                        f"converged bias: the finest step's error {_c(fine)} 1/s is within "
                        f"{change / abs(fine):.0%} of the extrapolated one"
                    )
                else:
                    q = speed.get("observed_order", {}).get(mode)
                    why = f"the step's error is not removed (finest step {_c(fine)} 1/s" + (
                        f", observed order {q:.2g} against {summary['order']})" if q else ")"
                    )
            reasons.append(
                f"{mode} at {v} m/s: error {_c(e)} 1/s, {ratio:.2g} times the gate "
                f"{bound:.2g} 1/s" + (f" ({why})" if why else "")
            )
    tail = "".join(f"; {n}" for n in notes)
    if summary.get("passed"):
        return (
            f"PASS: every fitted mode within the gate at "
            f"{', '.join(summary['speeds'])} m/s; largest error {worst[0]:.2g} of the gate "
            f"({worst[1]})" + tail
        )
    return "FAIL: " + "; ".join(reasons or ["no speed passed"]) + tail


def _resolved_modes(exact: dict | None, v: float) -> set[str] | None:
    """The modes the fit resolves on the exact model's run at speed ``v`` (m/s), or
    ``None`` where the exact model was not run (then every fitted mode is gated).

    Parameters
    ----------
    exact : dict or None
        The exact model's summary in the leaderboard.
    v : float
        The speed (m/s).
    """
    if not exact or f"{v:g}" not in exact.get("speeds", {}):
        return None
    return {k for k, e in exact["speeds"][f"{v:g}"]["final"].items() if e is not None}


@dataclass
class Leaderboard:
    """The report: rows per engine, speed and step; per-engine summaries.

    Attributes
    ----------
    bike : str
        The bicycle's label.
    cases : Cases
        The speeds (m/s), time steps (s) and trajectory cases (m/s, rad/s, s) run.
    tolerance : float
        Absolute eigenvalue tolerance of the gate (1/s).
    rtol : float
        Relative eigenvalue tolerance of the gate (dimensionless).
    rows : list of dict
        One row per engine, speed and time step (and the extrapolated one).
    engines : dict
        Per engine: version, steps, settings, trajectories, measures, what broke,
        verdict, wall time (s).
    wall_time : float
        Wall time of the whole leaderboard (s).
    traces : dict
        Per trajectory case, per engine (and ``exact``): ``t`` (s) and ``roll`` (rad),
        for the plots (not in the JSON).
    stem : str
        Stem of the report's file names.
    """

    bike: str
    cases: Cases
    tolerance: float
    rtol: float
    rows: list[dict[str, Any]] = field(default_factory=list)
    engines: dict[str, dict[str, Any]] = field(default_factory=dict)
    wall_time: float = 0.0
    traces: dict[str, dict[str, dict[str, np.ndarray]]] = field(default_factory=dict)
    stem: str = "leaderboard"

    @property
    def passed(self) -> bool:
        """Every engine run passed the gate (skipped engines are not counted)."""
        run = [e for e in self.engines.values() if not e.get("skipped")]
        return bool(run) and all(e.get("passed") for e in run)

    def to_json(self) -> dict[str, Any]:
        """The report as a JSON-ready dict."""
        return jsonable(
            {
                "bike": self.bike,
                "cases": self.cases.as_dict(),
                "tolerance": self.tolerance,
                "rtol": self.rtol,
                "trajectory_tolerance": DEFAULT_TRAJECTORY_TOLERANCE,
                "passed": self.passed,
                "engines": self.engines,
                "rows": self.rows,
                "wall_time": self.wall_time,
            }
        )

    def lines(self) -> list[str]:
        """The Markdown report."""
        c = self.cases
        out = [
            f"# Engines leaderboard: {self.bike}",
            "",
            f"Weave, capsize and castor fitted at {', '.join(f'{v:g}' for v in c.speeds)} m/s "
            f"({c.duration:g} s runs) against linear theory at two or three time steps per "
            "engine (the MuJoCo family at "
            f"{', '.join(f'{h:g}' for h in c.timesteps)} s through the MJCF profile, the "
            "others at their own), Richardson-extrapolated to a zero step in the engine's "
            "order. Gate (as `compare`): every fitted mode's extrapolated error within "
            f"{self.tolerance:g} + {self.rtol:g}·|λ| 1/s, the weave required; the modes "
            "judged at a speed are those the fit resolves on the exact model's run there.",
            "",
            "## Verdicts",
            "",
            "| engine | version | gate | verdict | what broke | wall time (s) |",
            "| --- | --- | --- | --- | --- | --- |",
        ]
        for name, e in self.engines.items():
            gate = "—" if e.get("skipped") else ("PASS" if e.get("passed") else "FAIL")
            broke = "; ".join(e.get("broke") or []) or "nothing"
            out.append(
                f"| {name} | {e.get('version') or '—'} | {gate} | {e.get('verdict')} | "
                f"{broke} | {_f(e.get('wall_time_s'))} |"
            )
        out += [
            "",
            "## Eigenvalues against linear theory",
            "",
            "| engine | speed (m/s) | step (s) | weave error (1/s) | capsize error (1/s) | "
            "castor error (1/s) | status | CPU s / sim s | energy drift (rel.) | max slip (m/s) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for r in self.rows:
            out.append(
                f"| {r['engine']} | {r['speed']:g} | {_h(r['timestep'])} | "
                f"{_c(r.get('weave_error'))} | {_c(r.get('capsize_error'))} | "
                f"{_c(r.get('castor_error'))} | {r['status']} | "
                f"{_f(r.get('cpu_per_sim_s'))} | {_f(r.get('energy_drift'))} | "
                f"{_f(r.get('max_slip'))} |"
            )
        out += [
            "",
            "## Trajectories against the exact model (finest step)",
            "",
            "Errors up to the earlier end (a run stops at its fall, 60°); relative: the "
            "larger of the roll and steer errors over the exact model's peak "
            f"(`compare`'s trajectory tolerance {DEFAULT_TRAJECTORY_TOLERANCE:g}).",
            "",
            "| engine | case | RMS roll (rad) | RMS steer (rad) | max roll (rad) | "
            "max steer (rad) | relative | fall (s): engine, exact, difference | "
            "lean offset (rad) | energy drift | max slip (m/s) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for name, e in self.engines.items():
            for tr in e.get("trajectories") or []:
                if tr.get("status") == "error":
                    out.append(f"| {name} | {tr['case']} | error: {tr.get('error')} |" + " |" * 8)
                    continue
                fall = (
                    f"{_f(tr.get('fall_time'))}, {_f(tr.get('exact_fall_time'))}, "
                    f"{_f(tr.get('fall_time_error'))}"
                )
                out.append(
                    f"| {name} | {tr['case']} | {_f(tr.get('rms_roll'))} | "
                    f"{_f(tr.get('rms_steer'))} | {_f(tr.get('max_roll'))} | "
                    f"{_f(tr.get('max_steer'))} | {_f(tr.get('relative_error'))} | {fall} | "
                    f"{_f(tr.get('lean_offset'))} | {_f(tr.get('energy_drift'))} | "
                    f"{_f(tr.get('max_slip'))} |"
                )
        out += [
            "",
            "## Engines: steps, cost, settings",
            "",
            "| engine | steps (s) | order | CPU s / sim s per step | energy drift | "
            "max slip (m/s) | settings (finest step) |",
            "| --- | --- | --- | --- | --- | --- | --- |",
        ]
        for name, e in self.engines.items():
            if e.get("skipped"):
                out.append(f"| {name} | not run: {e['skipped']} |" + " |" * 5)
                continue
            cost = ", ".join(f"{_h(h)}: {_f(x)}" for h, x in (e.get("cpu_per_sim_s") or {}).items())
            sets = e.get("settings") or {}
            last = sets[list(sets)[-1]] if sets else {}
            short = ", ".join(f"{k}={_v(v)}" for k, v in list(last.items())[:12])
            out.append(
                f"| {name} | {', '.join(_h(h) for h in e['steps'])} | {e['order']} | {cost} | "
                f"{_f(e.get('energy_drift'))} | {_f(e.get('max_slip'))} | {short} |"
            )
        out += [
            "",
            f"![weave error against the step]({self.stem}_steps.png)",
            "",
            f"![trajectories against the exact model]({self.stem}_trajectories.png)",
            "",
            f"{'PASS' if self.passed else 'FAIL'} ({self.wall_time:.0f} s).",
        ]
        return out


def _c(z) -> str:
    if z is None:
        return "—"
    z = complex(*z) if isinstance(z, list | tuple) else complex(z)
    return f"{z.real:+.2e} {z.imag:+.2e}i"


def _h(h) -> str:
    if h is None:
        return "adaptive"
    if isinstance(h, str):
        return h
    return f"{h:g}"


def _f(x) -> str:
    if x is None or isinstance(x, bool):
        return "—"
    x = float(x)
    return "—" if not math.isfinite(x) else f"{x:.3g}"


def _v(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _default_engines() -> tuple[list[str], dict[str, str]]:
    from whipple.sim.engines import REGISTRY, installed

    names = [n for n in REGISTRY if installed(n)]
    skipped: dict[str, str] = {}
    if "mjwarp" in names:
        from whipple.sim.engines.mjwarp import default_device

        if default_device() == "cpu":
            names.remove("mjwarp")
            skipped["mjwarp"] = (
                "no CUDA device: MuJoCo Warp on the CPU costs about 60 ms a step (600 CPU s "
                "per simulated second at 1e-4 s); name it with --engines to run it"
            )
    return names, skipped


def run_leaderboard(
    p: ParameterSet,
    out: str | Path,
    *,
    engines: list[str] | None = None,
    cases: Cases = FULL,
    tolerance: float = DEFAULT_TOLERANCE,
    rtol: float = DEFAULT_RTOL,
    settings: FitSettings | None = None,
    progress: Callable[[str], None] | None = None,
    plots: bool = True,
    stem: str = "leaderboard",
) -> Leaderboard:
    """Run every engine on ``cases`` and write the report to ``out``.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    out : str or Path
        Output directory (created): ``leaderboard.json``, ``.md`` and the plots.
    engines : list of str, optional
        Engine names; default every installed engine (``exact`` included, as the fit's
        own floor) except ``mjwarp`` on a machine without CUDA (skipped with the reason).
    cases : Cases
        What is run (:data:`FULL`, :data:`FAST`).
    tolerance : float
        Absolute eigenvalue tolerance of the gate (1/s).
    rtol : float
        Relative eigenvalue tolerance of the gate (of ``|lambda|``, dimensionless).
    settings : FitSettings, optional
        Fit settings (default :class:`~compare.modal.FitSettings`).
    progress : callable, optional
        Called with one line per run (``print`` to stderr from the command line).
    plots : bool
        Write the two PNG plots.
    stem : str
        File names: ``STEM.json``, ``STEM.md``, ``STEM_steps.png``,
        ``STEM_trajectories.png`` (the command line's ``--fast`` writes
        ``leaderboard_fast.*`` beside the full report).

    Returns
    -------
    Leaderboard

    Raises
    ------
    InputError
        An unknown engine or one not installed (before any work).
    """
    from whipple.sim.engines import engine_class, engine_version
    from whipple.sim.state import Perturbation

    t_start = time.perf_counter()
    skipped: dict[str, str] = {}
    if engines is None:
        engines, skipped = _default_engines()
    for name in engines:
        engine_class(name)  # refuses unknown or missing engines before any work
    # the exact model first: its fitted errors are the fit's floor in the other verdicts
    engines = sorted(engines, key=lambda n: n != "exact")
    settings = settings or FitSettings()
    board = Leaderboard(p.name, cases, tolerance, rtol)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda line: None)
    exact_runs: dict[str, Any] = {}
    n_runs = sum(
        len(engine_steps(n, cases)[0]) * len(cases.speeds) + len(cases.trajectories)
        for n in engines
    )
    done = 0
    for name in engines:
        from whipple.sim.engines import REGISTRY

        w0 = time.perf_counter()
        version = engine_version(name)
        steps, how = engine_steps(name, cases)
        order = int(REGISTRY[name].order)
        summary: dict[str, Any] = {
            "version": version,
            "steps": list(steps),
            "step_setting": how,
            "order": order,
            "settings": {},
            "cpu_per_sim_s": {},
            "speeds": {},
        }
        rows: dict[tuple[float, Any], dict] = {}
        fits: dict[tuple[float, Any], Any] = {}
        engine_at: dict[Any, Any] = {}
        lams = {v: eigenvalues(p, v)[0] for v in cases.speeds}
        for h in steps:
            cpu_total, sim_total = 0.0, 0.0
            try:
                engine_at[h] = make_at_step(name, p, h, how)
            except Exception as exc:  # a failed build is a row of the report
                engine_at[h] = exc
            for v in cases.speeds:
                done += 1
                say(f"engines compare: [{done}/{n_runs}] {name} step {_h(h)} {v:g} m/s")
                row: dict[str, Any] = {
                    "engine": name,
                    "version": version,
                    "speed": v,
                    "timestep": "adaptive" if h is None else h,
                }
                rows[(v, h)] = row
                eng = engine_at[h]
                try:
                    if isinstance(eng, Exception):
                        raise eng
                    kick = kick_for(p, v, cases.duration, settings.amplitude_limit)
                    r, cpu = _run(
                        eng,
                        speed=v,
                        duration=cases.duration,
                        perturbation=Perturbation.kick(kick),
                        record_rate=cases.record_rate,
                    )
                    summary["settings"][_h(h)] = _settings(eng, r)
                    tr = r.traces
                    fit = fit_traces(tr["t"], tr["roll"], tr["steer"], lams[v], settings)
                    m = _run_measures(tr)
                except Exception as exc:  # what broke is a result of the leaderboard
                    row.update(status="error", error=f"{type(exc).__name__}: {exc}"[:300])
                    continue
                row.update(
                    status=r.status,
                    cpu_per_sim_s=cpu / max(m["simulated"], 1e-12),
                    refused=fit.refused,
                    **{k: m[k] for k in m if k != "simulated"},
                )
                cpu_total += cpu
                sim_total += m["simulated"]
                fits[(v, h)] = fit
                for mode in fit.modes:
                    if mode.error is not None and not fit.refused:
                        row[f"{mode.name}_error"] = mode.error
            if sim_total > 0:
                summary["cpu_per_sim_s"][_h(h)] = cpu_total / sim_total
        # per speed: the errors at each step and their extrapolation
        for v in cases.speeds:
            lam = lams[v]
            errors: dict[str, list] = {"weave": [], "capsize": [], "castor": []}
            linear: dict[str, complex] = {}
            weave_reason = None
            failed = 0
            for h in steps:
                row, fit = rows[(v, h)], fits.get((v, h))
                board.rows.append(row)
                if fit is None:
                    failed += 1
                    for k in errors:
                        errors[k].append(None)
                    continue
                fitted = {m.name: m for m in fit.modes}
                for k in errors:
                    mode = fitted.get(k)
                    errors[k].append(None if fit.refused or mode is None else mode.error)
                    if mode is not None:
                        linear[k] = mode.linear
                if fit.refused or "weave" not in fitted or fitted["weave"].error is None:
                    weave_reason = fit.refused or (
                        fitted["weave"].reason if "weave" in fitted else "no weave"
                    )
            hs = [float(h) for h in steps if h is not None]
            observed = {}
            if len(hs) >= 2:
                final = {k: richardson(hs, e, order) for k, e in errors.items()}
                observed = {k: observed_order(hs, e) for k, e in errors.items()}
                board.rows.append(
                    {
                        "engine": name,
                        "version": version,
                        "speed": v,
                        "timestep": "extrapolated",
                        "status": "—",
                        **{f"{k}_error": e for k, e in final.items()},
                    }
                )
            else:
                final = {k: e[-1] for k, e in errors.items()}
            # The modes judged: those the fit resolves on the exact model's run at this
            # speed (no step error there). A mode the fit refuses on the exact model's
            # own traces is not identifiable from this case, and one an engine's traces
            # yield anyway is reported, not gated (DART's capsize at 4 m/s: -9.4e-3 1/s
            # fitted at 2.5e-4 s, 1.6e-3 / -1.9e-3 / -5.7e-3 at the three steps,
            # while the exact model's, MuJoCo's, Drake's and PyBullet's fits refuse it).
            resolved = _resolved_modes(board.engines.get("exact"), v) if name != "exact" else None
            ungated = sorted(
                k for k, e in final.items() if e is not None and resolved is not None
                and k not in resolved
            )  # fmt: skip
            ok = (
                failed == 0
                and final.get("weave") is not None
                and all(
                    within(ModeResult(k, linear[k], error=e), tolerance, rtol)
                    for k, e in final.items()
                    if e is not None and k in linear and k not in ungated
                )
            )
            summary["speeds"][f"{v:g}"] = {
                "passed": bool(ok),
                "final": final,
                "errors": errors,
                "linear": {k: linear[k] for k in linear},
                "gate": {k: _gate(linear[k], tolerance, rtol) for k in linear},
                "observed_order": observed,
                "failed_runs": failed,
                "weave_reason": weave_reason,
                "linear_weave": complex(lam[0]),
                "not_gated": ungated,
            }
        summary["passed"] = bool(summary["speeds"]) and all(
            s["passed"] for s in summary["speeds"].values()
        )
        # the trajectories against the exact model, at the finest step
        h = steps[-1]
        summary["trajectories"] = []
        for case in cases.trajectories:
            done += 1
            say(f"engines compare: [{done}/{n_runs}] {name} trajectory {case.name}")
            run = {
                "speed": case.speed,
                "duration": case.duration,
                "perturbation": Perturbation.kick(case.kick),
                "record_rate": cases.trajectory_record_rate,
            }
            try:
                if case.name not in exact_runs:
                    from whipple.sim.engines import make_engine

                    ex, _ = _run(make_engine("exact", p), on_singular="stop", **run)
                    exact_runs[case.name] = ex
                    board.traces.setdefault(case.name, {})["exact"] = {
                        "t": np.asarray(ex.t),
                        "roll": np.asarray(ex["roll"]),
                    }
                ex = exact_runs[case.name]
                if name == "exact":
                    r = ex
                else:
                    eng = engine_at.get(h)
                    if eng is None or isinstance(eng, Exception):
                        eng = make_at_step(name, p, h, how)
                    r, _ = _run(eng, **run)
                res = _trajectory(case, ex, r)
                board.traces.setdefault(case.name, {})[name] = {
                    "t": np.asarray(r.t),
                    "roll": np.asarray(r["roll"]),
                }
            except Exception as exc:
                res = {
                    "case": case.name,
                    "status": "error",
                    "error": f"{type(exc).__name__}: {exc}"[:300],
                }
            summary["trajectories"].append(res)
        # the engine's measures over every run
        measured = [r for (_, _), r in rows.items() if r.get("status") != "error"]
        measured += [t for t in summary["trajectories"] if t.get("status") != "error"]
        summary["energy_drift"] = max((r["energy_drift"] for r in measured), default=None)
        summary["max_slip"] = max((r["max_slip"] for r in measured), default=None)
        summary["broke"] = classify(list(rows.values()), summary["trajectories"])
        summary["verdict"] = _verdict(name, summary, tolerance, rtol, board.engines.get("exact"))
        summary["wall_time_s"] = time.perf_counter() - w0
        board.engines[name] = summary
        say(f"engines compare: {name} done in {summary['wall_time_s']:.0f} s: {summary['verdict']}")
    for name, why in skipped.items():
        from whipple.sim.engines import engine_version as _ev

        board.engines[name] = {
            "version": _ev(name),
            "skipped": why,
            "passed": None,
            "broke": [],
            "verdict": f"not run: {why}",
        }
    board.wall_time = time.perf_counter() - t_start
    board.stem = stem
    if plots:
        _plots(board, out)
    (out / f"{stem}.json").write_text(json.dumps(board.to_json(), indent=1, allow_nan=False))
    (out / f"{stem}.md").write_text("\n".join(board.lines()) + "\n")
    return board


def _plots(board: Leaderboard, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from whipple.pictures.engine_plots import plot_step_errors, plot_trajectories
    from whipple.pictures.save import save_figure

    data = board.to_json()
    speeds = [f"{v:g}" for v in board.cases.speeds]
    fig, axes = plt.subplots(
        1, len(speeds), figsize=(4.2 * len(speeds) + 1.0, 4.2), dpi=100, squeeze=False
    )
    plot_step_errors(list(axes[0]), data, speeds)
    fig.tight_layout()
    save_figure(fig, out / f"{board.stem}_steps.png", None, atomic=True)
    names = [c.name for c in board.cases.trajectories if c.name in board.traces]
    if names:
        fig, axes = plt.subplots(
            2, len(names), figsize=(3.8 * len(names) + 0.6, 5.6), dpi=100, squeeze=False,
            sharex="col", gridspec_kw={"height_ratios": [2, 1]},
        )  # fmt: skip
        cases = {c.name: c for c in board.cases.trajectories}
        titles = [f"{n}: {cases[n].speed:g} m/s, {cases[n].kick:g} rad/s" for n in names]
        plot_trajectories(list(axes[0]), list(axes[1]), [board.traces[n] for n in names], titles)
        fig.tight_layout()
        save_figure(fig, out / f"{board.stem}_trajectories.png", None, atomic=True)
