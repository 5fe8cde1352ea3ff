"""The comparison run: rollouts per speed, fits, critical speeds, resumable on disk.

Layout of the output directory::

    DIR/rollouts/v5.mcap        one log per speed (written as *.partial, renamed when
                                complete); carries /sim/state, /linear/eigenvalues and,
                                after the fit, /compare/fit
    DIR/critical_speeds.json    weave and capsize speeds of the MuJoCo model (cached with a
                                SHA-256 checksum; redone when it does not verify)
    DIR/report.md, report.json, *.png   written by :mod:`compare.report`

Resuming: a complete log is reused as it is (and its stored fit, if any) only when every
input that made it matches what this run asks for (:func:`mismatch`: its own speed, the
bicycle, the engine, the whole profile, the duration, the perturbation, the record rate
and the model, SHA-256 of the MJCF text), so a valid log under another speed's name is
simulated again; a ``*.partial`` file (interrupted run) is discarded and the speed
simulated again. Every log is verified (:func:`sim.mcaplog.verify_log`: all CRCs)
whenever it is read for reuse or fitting: one that fails is simulated again, and a log
is never rewritten (the fit added) unless it was verified.

A new run first removes the previous report (``report.md``, ``report.json``, plots), so
that no old verdict survives a run that fails; :mod:`compare.report` writes each file
under a temporary name and renames it.

Perturbation: a roll-rate kick sized per speed from the linear prediction so that the
predicted motion stays below a fifth of the fit's amplitude limit over the run (at most
0.01 rad/s, at least 1e-5 rad/s: below that the start transient of the soft contact
is no longer negligible; an unstable run then ends at the amplitude limit).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.linalg import expm

from whipple.errors import InputError, RunError
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import ParameterSet
from whipple.linear.stability import StabilitySummary, summary
from whipple.linear.statespace import state_matrices
from whipple.models.profiles import VERDICT_PROFILE

from .defaults import DEFAULT_RTOL, DEFAULT_TOLERANCE
from .mcapfit import add_fit, read_fit
from .modal import FitSettings, ModeResult, fit_traces

__all__ = [
    "DEFAULT_TOLERANCE",
    "DEFAULT_RTOL",
    "SpeedResult",
    "Comparison",
    "run_comparison",
    "check_comparison",
    "kick_for",
    "within",
    "log_path",
    "mismatch",
]

# DEFAULT_TOLERANCE and DEFAULT_RTOL: see whipple.compare.defaults (re-exported here).
_KICK_MAX = 1e-2
_KICK_MIN = 1e-5
_PEAK_FRACTION = 0.2


def kick_for(p: ParameterSet, speed: float, duration: float, limit: float) -> float:
    """Roll-rate kick (rad/s) whose linear response stays below ``limit / 5`` (rad).

    Parameters
    ----------
    p : ParameterSet
    speed : float
        Forward speed (m/s).
    duration : float
        Length of the run (s).
    limit : float
        Amplitude limit of the fit window (rad).
    """
    a, _ = state_matrices(p, speed)
    t = np.linspace(0.0, duration, 400)
    step = expm(a * (t[1] - t[0]))
    x = np.array([0.0, 0.0, 1.0, 0.0])
    peak = 0.0
    for _ in t:
        peak = max(peak, abs(x[0]), abs(x[1]))
        x = step @ x
    return float(np.clip(_PEAK_FRACTION * limit / max(peak, 1e-12), _KICK_MIN, _KICK_MAX))


def log_path(out: Path, speed: float) -> Path:
    """Path of the log of one speed under ``out``.

    The name holds the speed to 10 significant digits (``v5.mcap``, ``v4.25.mcap``);
    :func:`run_comparison` refuses two speeds that would share a name.

    Parameters
    ----------
    out : Path
        The comparison's output folder.
    speed : float
        The speed (m/s).

    Returns
    -------
    Path
    """
    return Path(out) / "rollouts" / f"v{speed:.10g}.mcap"


@dataclass
class SpeedResult:
    """Comparison at one speed.

    Attributes
    ----------
    speed : float
        Initial forward speed (m/s).
    log : str
        Path of the MCAP log.
    status : str
        Rollout status (``completed`` or ``fallen``).
    kick : float
        Initial roll rate (rad/s).
    linear : ndarray of complex, shape (4,)
        Linear eigenvalues (1/s), columns as :data:`linear.eigen.MODE_NAMES`.
    window : (float, float) or None
        Fit window (s).
    refused : str or None
        Why the whole fit was refused.
    modes : list of ModeResult
    passed : bool
        Every compared eigenvalue within the tolerance, and the weave compared.
    reused : bool
        The rollout came from an earlier run's log.
    drift : dict of str to float
        ``speed_change`` (m/s) over the fit window, ``energy_change`` (J) and
        ``max_slip`` (m/s) over the whole run.
    traces : dict of str to ndarray
        The recorded traces (units in :data:`sim.rollout.TRACE_UNITS`), for the plots.
    fit_curves : dict of str to ndarray
        The fitted curves over the fit window (rad), for the plots.
    """

    speed: float
    log: str
    status: str
    kick: float
    linear: np.ndarray
    window: tuple[float, float] | None
    refused: str | None
    modes: list[ModeResult]
    passed: bool
    reused: bool = False
    drift: dict[str, float] = field(default_factory=dict)
    traces: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    fit_curves: dict[str, np.ndarray] = field(default_factory=dict, repr=False)


@dataclass
class Comparison:
    """A whole comparison.

    Attributes
    ----------
    bike : ParameterSet
    profile : str
    tolerance : float
        Absolute pass/fail tolerance (1/s).
    speeds : list of SpeedResult
    theory : StabilitySummary
    mujoco_speeds : dict or None
        ``weave`` and ``capsize`` speeds of the MuJoCo model (m/s), or ``error``.
    wall_time : float
        Seconds for the whole run.
    settings : FitSettings
        The fit settings used.
    rtol : float
        Relative pass/fail tolerance (of ``|lambda|``, dimensionless).
    """

    bike: ParameterSet
    profile: str
    tolerance: float
    speeds: list[SpeedResult]
    theory: StabilitySummary
    mujoco_speeds: dict | None
    wall_time: float
    settings: FitSettings = field(default_factory=FitSettings)
    rtol: float = DEFAULT_RTOL

    @property
    def passed(self) -> bool:
        """True when every speed passed."""
        return all(s.passed for s in self.speeds)


#: Record rate of the comparison's logs (Hz).
_RECORD_RATE = 500.0


def _run_one(args) -> tuple[float, str]:
    """Worker: simulate one speed into ``path.partial`` and rename it when complete."""
    p, speed, duration, kick, profile, path, mjcf, engine = args
    from whipple.sim.engines import make_engine
    from whipple.sim.mcaplog import record
    from whipple.sim.state import Perturbation

    partial = Path(str(path) + ".partial")
    partial.parent.mkdir(parents=True, exist_ok=True)
    try:
        if profile == "exact":  # the exact nonlinear model (engine "exact")
            from whipple.sim.engines import ExactEngine, record_run

            record_run(partial, ExactEngine(p), speed, duration, Perturbation.kick(kick),
                       record_rate=_RECORD_RATE)  # fmt: skip
        else:
            extra = {} if mjcf is None else {"mjcf": mjcf}
            eng = make_engine(engine, p, profile=profile, **extra)
            sim = getattr(eng, "simulator", None)
            if sim is not None:  # the MuJoCo family: MuJoCo's own log writer
                record(partial, sim, speed, duration, Perturbation.kick(kick),
                       record_rate=_RECORD_RATE)  # fmt: skip
            else:  # any other engine (a StepEngine adapter): the engines' log writer
                from whipple.sim.engines import record_run

                record_run(partial, eng, speed, duration, Perturbation.kick(kick),
                           record_rate=_RECORD_RATE)  # fmt: skip
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    os.replace(partial, path)
    return speed, str(path)


#: Files of a report, removed when a new run starts (a failed run leaves no verdict).
REPORT_FILES = (
    "report.md",
    "report.json",
    "eigenvalues.png",
    "errors.png",
    "traces.png",
    "convergence.png",
    "split.png",
    "iftomm.png",
)


def clear_report(out: Path) -> None:
    """Remove the report files of an earlier run from ``out``.

    Parameters
    ----------
    out : Path
        The comparison's output folder.
    """
    for name in REPORT_FILES:
        (Path(out) / name).unlink(missing_ok=True)


def _expected_profile(profile: str) -> dict:
    """The ``run.profile`` record a log of this run's ``profile`` carries (JSON form)."""
    if profile == "exact":
        from whipple.nonlinear.rollout import DEFAULT_ATOL, DEFAULT_RTOL
        from whipple.sim.engines import EXACT_PROFILE

        return {
            "name": EXACT_PROFILE,
            "method": "DOP853",
            "rtol": DEFAULT_RTOL,
            "atol": DEFAULT_ATOL,
        }
    from whipple.models.profiles import get_profile

    return json.loads(json.dumps(get_profile(profile).as_dict()))


def _same(a: object, b: float) -> bool:
    """Whether the JSON value ``a`` is the number ``b`` exactly (no tolerance)."""
    return isinstance(a, (int, float)) and not isinstance(a, bool) and float(a) == b


def mismatch(
    log,
    p: ParameterSet,
    speed: float,
    profile: str,
    duration: float,
    kick: float,
    digest: str,
    engine: str = "mujoco",
) -> str | None:
    """Why ``log`` was not made by the run asked for (None when every input matches).

    Every input that made a rollout log is compared with what this run asks for: the
    speed (the ``run`` record's and the eigenvalue record's, so a valid log under another
    speed's name is not reused), the bicycle (its 25 parameters), the MJCF digest, the
    engine, the whole profile (every setting, not only its name), the duration, the
    perturbation (every field), the record rate and the absence of a steer torque.

    Parameters
    ----------
    log : McapLog
        A log as :func:`whipple.sim.mcaplog.read_log` returns it.
    p : ParameterSet
    speed, duration, kick : float
        Initial speed (m/s), simulated time (s), roll-rate kick (rad/s).
    profile : str
        Profile name (``"exact"`` for the exact engine).
    digest : str
        SHA-256 of the MJCF text (``"exact"`` for the exact engine).
    engine : str
        The engine asked for (a name of :data:`whipple.sim.engines.REGISTRY`).
    """
    from whipple.sim.state import Perturbation

    run = log.metadata.get("run", {})
    if not isinstance(run, dict):
        return "no run record"
    engine = "exact" if profile == "exact" else engine
    pert = json.loads(json.dumps(Perturbation.kick(kick).as_dict()))
    checks = {
        "speed": _same(run.get("speed"), speed),
        "eigenvalue speed": log.eigen_speed == speed,
        "duration": _same(run.get("duration"), duration),
        "perturbation": run.get("perturbation") == pert,
        "bicycle": run.get("parameters") == p.values,
        "model digest": run.get("mjcf_sha256") == digest,
        "engine": run.get("engine", "mujoco") == engine,
        "profile": run.get("profile") == _expected_profile(profile),
        "record rate": _same(run.get("record_rate"), _RECORD_RATE),
        "steer torque": run.get("steer_torque") is None,
    }
    bad = [k for k, ok in checks.items() if not ok]
    return ", ".join(bad) + " differ" if bad else None


def within(m: ModeResult, tol: float, rtol: float) -> bool:
    """Whether a compared mode's error is inside ``tol + rtol |lambda|`` (1/s).

    Parameters
    ----------
    m : ModeResult
        The compared mode.
    tol : float
        Absolute tolerance (1/s).
    rtol : float
        Relative tolerance (of ``|lambda|``, dimensionless).

    Returns
    -------
    bool
    """
    bound = tol + rtol * abs(m.linear)
    return m.error is not None and abs(m.error.real) <= bound and abs(m.error.imag) <= bound


def _judge(modes: list[ModeResult], refused: str | None, tol: float, rtol: float) -> bool:
    weave = next((m for m in modes if m.name == "weave"), None)
    if refused is not None or weave is None or weave.error is None:
        return False
    return all(within(m, tol, rtol) for m in modes if m.error is not None)


#: Version of the cached critical-speed computation; raise it when the method changes.
_CRITICAL_VERSION = 2


def _checksum(body: dict) -> str:
    """SHA-256 (hex) of ``body`` as canonical JSON (sorted keys; floats round-trip)."""
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _read_cache(path: Path, key: dict) -> dict | None:
    """The value cached in ``path`` for ``key``, None unless it is intact and current.

    A cache file is ``{"key": ..., "value": ..., "sha256": ...}``, the checksum over the
    key and the value (:func:`_checksum`); a file that does not decode, has another shape,
    another key or a checksum that does not verify (one bit changed) is not used.
    """
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):  # unreadable, not UTF-8, not JSON
        return None
    if not isinstance(stored, dict) or set(stored) != {"key", "value", "sha256"}:
        return None
    body = {"key": stored["key"], "value": stored["value"]}
    if not isinstance(stored["value"], dict) or stored["sha256"] != _checksum(body):
        return None
    return stored["value"] if stored["key"] == key else None


def _write_cache(path: Path, key: dict, value: dict) -> None:
    """Write a cache file with its checksum (under a temporary name, then renamed)."""
    body = {"key": key, "value": value}
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps({**body, "sha256": _checksum(body)}), encoding="utf-8")
    os.replace(tmp, path)


def _critical(p: ParameterSet, profile: str, out: Path, mjcf: str | None, digest: str) -> dict:
    """Critical speeds of the MuJoCo model, cached (with a checksum) in ``out``."""
    cache = out / "critical_speeds.json"
    key = {
        "profile": profile,
        "parameters": p.values,
        "mjcf": mjcf is not None,
        "mjcf_sha256": digest,
        "version": _CRITICAL_VERSION,
    }
    if profile == "exact":
        return {
            "error": "not computed for the exact model (its linearisation is linear theory's "
            "to 1e-13: whipple.nonlinear.linearize)"
        }
    stored = _read_cache(cache, key)
    if stored is not None:
        return stored
    try:
        from whipple.sim.linearize import critical_speeds

        value = (
            critical_speeds(p, profile).as_dict()
            if mjcf is None
            else {"error": "not computed for a user-supplied MJCF"}
        )
    except ValueError as exc:
        value = {"error": str(exc)}
    _write_cache(cache, key, value)
    return value


def check_comparison(
    p: ParameterSet,
    speeds: np.ndarray,
    *,
    profile: str = VERDICT_PROFILE,
    tolerance: float = DEFAULT_TOLERANCE,
    rtol: float = DEFAULT_RTOL,
    duration: float = 8.0,
    mjcf: str | None = None,
    engine: str = "mujoco",
) -> tuple[str, str]:
    """Check every input of :func:`run_comparison`; nothing is written.

    ``whipple compare`` calls it before it creates or touches ``--out``, so a refused run
    leaves the folder (and the previous report) as it was.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speeds : ndarray
        Speeds (m/s): positive, finite, each with an oscillatory linear weave, distinct in
        10 digits.
    profile : str
        Simulation profile of :mod:`models.profiles`.
    tolerance : float
        Absolute tolerance (1/s), positive.
    rtol : float
        Relative tolerance (times ``|lambda|``), non-negative.
    duration : float
        Simulated time per speed (s), positive.
    mjcf : str, optional
        MJCF text instead of the generated model (MuJoCo engine only).
    engine : str
        ``"mujoco"`` or ``"exact"``.

    Returns
    -------
    profile : str
        The profile the logs carry (``"exact"`` for the exact engine).
    digest : str
        The model digest the logs carry.

    Raises
    ------
    InputError
        One line naming the input.
    """
    speeds = np.asarray(speeds, dtype=float)
    if np.any(~np.isfinite(speeds)) or np.any(speeds <= 0):
        raise InputError("speeds: the comparison needs positive finite speeds")
    if not (np.isfinite(tolerance) and tolerance > 0):
        raise InputError(f"tolerance: must be a positive number, got {tolerance!r}")
    if not (np.isfinite(rtol) and rtol >= 0):
        raise InputError(f"rtol: must be a non-negative number, got {rtol!r}")
    if not (np.isfinite(duration) and duration > 0):
        raise InputError(f"duration: must be a positive number, got {duration!r}")
    lin = eigenvalues(p, speeds)
    real_weave = speeds[np.abs(lin[:, 0].imag) == 0.0]
    if real_weave.size:
        raise InputError(
            f"speeds: at {real_weave[0]:g} m/s the linear weave is not oscillatory (two real "
            "roots, below the bifurcation speed); the comparison fits the oscillatory weave, "
            "so choose speeds where it is complex"
        )
    names = [log_path(Path(), float(v)).name for v in speeds]
    if len(set(names)) < len(names):
        dup = next(float(v) for v, n in zip(speeds, names, strict=True) if names.count(n) > 1)
        raise InputError(f"speeds: {dup:.10g} m/s is given twice (speeds must differ in 10 digits)")
    from whipple.models.mjcf import build_mjcf
    from whipple.sim.engines import REGISTRY, engine_class
    from whipple.sim.rollout import mjcf_digest

    engine_class(engine)  # an unknown or uninstalled engine is refused before any work
    if mjcf is not None and "profile" not in REGISTRY[engine].defaults:
        raise InputError("mjcf: only for the MuJoCo engines (mujoco, mjx, mjwarp)")
    if engine == "exact":
        if mjcf is not None:
            raise InputError("mjcf: only for the MuJoCo engine")
        profile, digest = "exact", "exact"
    else:
        digest = mjcf_digest(mjcf if mjcf is not None else build_mjcf(p, profile, warn=False))
    return profile, digest


def run_comparison(
    p: ParameterSet,
    speeds: np.ndarray,
    out: str | Path,
    *,
    profile: str = VERDICT_PROFILE,
    tolerance: float = DEFAULT_TOLERANCE,
    rtol: float = DEFAULT_RTOL,
    duration: float = 8.0,
    settings: FitSettings | None = None,
    jobs: int | None = None,
    progress: bool = True,
    mjcf: str | None = None,
    engine: str = "mujoco",
) -> Comparison:
    """Simulate, fit and compare at each speed; resumable (see the module docstring).

    Parameters
    ----------
    p : ParameterSet
        The bicycle (the theory always comes from it).
    speeds : ndarray
        Speeds (m/s), positive.
    out : str or Path
        Output directory.
    profile : str
        Simulation profile of :mod:`models.profiles`.
    tolerance : float
        Absolute pass/fail tolerance on real and imaginary parts (1/s).
    rtol : float
        Relative part of the tolerance (times ``|lambda|``).
    duration : float
        Simulated time per speed (s).
    settings : FitSettings, optional
    jobs : int, optional
        Worker processes (default: CPUs available).
    progress : bool
        Progress bar on stderr.
    mjcf : str, optional
        MJCF text to simulate instead of the model generated from ``p`` (to check that
        the gate catches a mis-built model).
    engine : str
        A name of :data:`whipple.sim.engines.REGISTRY`: ``"mujoco"`` (in ``profile``),
        another engine on the same MJCF (``"mjx"``, ``"mjwarp"``), or ``"exact"``: the
        exact nonlinear model (``profile`` is then ``"exact"``).

    Returns
    -------
    Comparison
    """
    from whipple.sim.mcaplog import read_log
    from whipple.sim.progress import Progress

    settings = settings or FitSettings()
    t_start = time.perf_counter()
    speeds = np.asarray(speeds, dtype=float)
    profile, digest = check_comparison(
        p, speeds, profile=profile, tolerance=tolerance, rtol=rtol, duration=duration,
        mjcf=mjcf, engine=engine,
    )  # fmt: skip
    out = Path(out)
    (out / "rollouts").mkdir(parents=True, exist_ok=True)
    clear_report(out)
    kicks = {float(v): kick_for(p, float(v), duration, settings.amplitude_limit) for v in speeds}

    todo, reused, logs = [], set(), {}
    for v in speeds:
        path = log_path(out, float(v))
        partial = Path(str(path) + ".partial")
        if partial.exists():
            partial.unlink()
        if path.exists():
            log = read_log(path)  # verifies every CRC: a corrupted log is redone
            if log.complete and (
                mismatch(log, p, float(v), profile, duration, kicks[float(v)], digest, engine)
                is None
            ):
                reused.add(float(v))
                logs[float(v)] = log
                continue
            path.unlink()
        todo.append((p, float(v), duration, kicks[float(v)], profile, path, mjcf, engine))

    if todo:
        bar = Progress(len(todo), "rollouts") if progress else None
        workers = min(jobs or len(os.sched_getaffinity(0)), len(todo))
        from whipple.sim.executor import open_executor

        with open_executor("processes", max(1, workers)) as ex:  # serial for one worker
            for done in ex.run(_run_one, todo):
                done.result()
                if bar:
                    bar.update()

    results = []
    for v in speeds:
        v = float(v)
        path = log_path(out, v)
        log = logs.get(v) or read_log(path)
        if not log.verified:
            raise RunError(f"{path}: the log just written fails its check: {log.problem}")
        lam = eigenvalues(p, v)[0]
        tr = log.traces
        fit = fit_traces(tr["t"], tr["roll"], tr["steer"], lam, settings)
        res = log.metadata.get("result", {})
        if res.get("status") not in ("completed", "fallen"):
            why = "; ".join(res.get("warnings") or []) or "no result"
            fit.refused = fit.refused or f"rollout {res.get('status')}: {why}"
        stored = read_fit(path) if v in reused else None
        passed = _judge(fit.modes, fit.refused, tolerance, rtol)
        record = _fit_record(v, fit, tolerance, rtol, passed)
        if stored != record:
            add_fit(path, record)  # verifies the file again before rewriting it
        curves = {}
        if "varpro" in fit.fits and fit.window is not None:
            from .fit import model_signal

            tw = tr["t"][(tr["t"] >= fit.window[0]) & (tr["t"] <= fit.window[1])]
            curves = {"t": tw, "y": model_signal(tw, fit.fits["varpro"])}
        results.append(
            SpeedResult(
                speed=v,
                log=str(path),
                status=str(res.get("status", "unknown")),
                kick=kicks[v],
                linear=lam,
                window=fit.window,
                refused=fit.refused,
                modes=fit.modes,
                passed=passed,
                reused=v in reused,
                drift={
                    "speed_change": _window_change(tr, fit.window),
                    "energy_change": float(res.get("energy_end", np.nan))
                    - float(res.get("energy_start", np.nan)),
                    "max_slip": float(res.get("max_slip", np.nan)),
                },
                traces={k: tr[k] for k in ("t", "roll", "steer")},
                fit_curves=curves,
            )
        )
    return Comparison(
        bike=p,
        profile=profile,
        tolerance=tolerance,
        speeds=results,
        theory=summary(p),
        mujoco_speeds=_critical(p, profile, out, mjcf, digest),
        wall_time=time.perf_counter() - t_start,
        settings=settings,
        rtol=rtol,
    )


def _window_change(tr: dict, window: tuple[float, float] | None) -> float:
    """Change of forward speed (m/s) over the fit window (whole run if none)."""
    t, v = tr["t"], tr["speed"]
    if window is None:
        return float(v[-1] - v[0])
    i, j = np.searchsorted(t, window[0]), np.searchsorted(t, window[1])
    return float(v[min(j, t.size - 1)] - v[i])


def _fit_record(speed: float, fit, tolerance: float, rtol: float, passed: bool) -> dict:
    return {
        "speed": speed,
        "window": list(fit.window) if fit.window else None,
        "refused": fit.refused,
        "tolerance": tolerance,
        "rtol": rtol,
        "passed": passed,
        "modes": [m.as_dict() for m in fit.modes],
    }
