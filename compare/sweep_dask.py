"""Sweeps of many (bicycle, speed) cases, on Dask distributed: one resumable results table.

A **case** is one bicycle (its 26 parameter values), one task and one speed:

``linearise``
    MuJoCo's finite-difference linearisation about steady upright rolling at the speed
    (:func:`whipple.sim.linearize.linearise`) beside the linear theory's eigenvalues.
``critical``
    The MuJoCo model's weave and capsize speeds by root-finding on its linearisation
    (:func:`whipple.sim.linearize.critical_speeds`) beside the theory's; no speed.
``rollout``
    A no-hands rollout from a small roll-rate kick (:meth:`whipple.sim.rollout.Simulator.run`)
    with the modal eigenvalues fitted from lean and steer
    (:func:`whipple.compare.modal.fit_traces`).

:func:`run_case` computes one case from its inputs alone, so a result is bitwise the
same on any worker and in any order as in a serial run. A worker process keeps the
compiled models of its last four bicycles (keyed by the parameter digest and profile:
one bicycle's speeds, its critical-speed search and rollouts share one model);
:func:`whipple.sim.linearize.linearise` and :meth:`whipple.sim.rollout.Simulator.run`
reset the data before they step, so a row does not depend on what the model computed
before (tested). It never raises: a case that fails (an invalid bicycle, a simulation
that breaks down, a fit that is refused) is a row with ``status = failed`` and a
one-line ``reason``.

:func:`run_sweep` sends the cases that ``DIR/results.csv`` does not hold yet to an
executor of :mod:`whipple.sim.executor` — by default Dask distributed (a
``LocalCluster`` of one single-threaded worker process per core, or
``scheduler=ADDRESS`` / a scheduler file of an existing cluster); ``"processes"``: the
process pool of this machine; ``"serial"``: this process — and appends each row the
moment it arrives (flushed at once, fsynced at least every second and at the end), so a
sweep that is stopped loses nothing but the cases in flight, and the same command
resumes it. Every backend gives the same rows (tested bitwise). Cases travel in chunks
of consecutive cases (one bicycle's speeds together), large first and small last
(:func:`_chunks`). When a Dask worker dies, the scheduler moves its cases to the others
(Dask's ``allowed-failures``, default 3); a case that exhausts them (or whose process
pool broke) is written as ``status = lost`` and computed again by the next run. Rows
are appended in the order they arrive; :func:`read_results` returns them keyed by case
id.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import io
import json
import math
import os
import pickle
import sys
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from whipple.linear.parameters import PARAMETER_NAMES, ParameterSet

__all__ = [
    "TASKS",
    "COLUMNS",
    "Case",
    "SweepSummary",
    "cases_for",
    "random_bicycles",
    "run_case",
    "run_cases",
    "run_sweep",
    "read_results",
    "results_path",
    "SweepProgress",
    "write_report",
]

#: What a case can compute.
TASKS: tuple[str, ...] = ("linearise", "critical", "rollout")
_MODES = (("weave", 0), ("capsize", 2), ("castor", 3))
_EIG = [f"{m}_{part}" for m, _ in _MODES for part in ("re", "im")]
#: Columns of ``results.csv``, in order. Eigenvalues in 1/s, speeds in m/s, the design
#: parameters ``p_<symbol>`` in SI units; ``err_*`` is MuJoCo minus linear theory;
#: ``max_abs_err`` the largest ``|err|`` of the four modes, ``weave_abs_err`` the weave's,
#: ``max_rel_err`` the largest ``|err| / max(|lambda|, 1 1/s)``.
COLUMNS: tuple[str, ...] = (
    "case", "bike", "digest", "task", "speed", "profile", "duration", "status", "reason",
    *(f"lin_{c}" for c in _EIG), *(f"mj_{c}" for c in _EIG), *(f"err_{c}" for c in _EIG),
    "max_abs_err", "weave_abs_err", "max_rel_err",
    "theory_weave_speed", "theory_capsize_speed", "mj_weave_speed", "mj_capsize_speed",
    "err_weave_speed", "err_capsize_speed",
    "fit_weave_re", "fit_weave_im", "fit_err_weave_re", "fit_err_weave_im",
    "warnings",
    *(f"p_{k}" for k in PARAMETER_NAMES),
)  # fmt: skip
RESULTS = "results.csv"


@dataclass(frozen=True)
class Case:
    """One unit of work.

    Attributes
    ----------
    bike : str
        Name of the bicycle (for the table).
    values : tuple of float
        The 26 parameters in the order of :data:`whipple.linear.parameters.PARAMETER_NAMES`
        (SI units).
    task : str
        One of :data:`TASKS`.
    speed : float
        Forward speed (m/s); NaN for ``critical``.
    profile : str
        MuJoCo profile (:data:`whipple.models.profiles.PROFILES`).
    duration : float
        Simulated time of a ``rollout`` (s); 0 otherwise.
    """

    bike: str
    values: tuple[float, ...]
    task: str
    speed: float
    profile: str = "fast"
    duration: float = 0.0

    @functools.cached_property
    def id(self) -> str:
        """16 hex digits of a SHA-256 of the inputs (values, task, speed, profile, duration).

        The name does not enter: equal inputs are one case.
        """
        key = json.dumps(
            [list(map(float, self.values)), self.task, repr(float(self.speed)), self.profile,
             repr(float(self.duration))]
        )  # fmt: skip
        return hashlib.sha256(key.encode()).hexdigest()[:16]

    def mapping(self) -> dict[str, float]:
        """The parameters keyed by symbol."""
        return dict(zip(PARAMETER_NAMES, self.values, strict=True))


def results_path(out: str | os.PathLike) -> Path:
    """``out/results.csv``.

    Parameters
    ----------
    out : str or PathLike
        The sweep's output folder.
    """
    return Path(out) / RESULTS


# ---------------------------------------------------------------------------- cases


def _values_of(p: ParameterSet) -> tuple[float, ...]:
    return tuple(float(p.values[k]) for k in PARAMETER_NAMES)


def _check_task(task: str) -> None:
    if task not in TASKS:
        raise ValueError(f"tasks: unknown task {task!r} (choose from {', '.join(TASKS)})")


def cases_for(
    bikes: Iterable[tuple[str, Sequence[float] | ParameterSet]],
    speeds: Sequence[float],
    tasks: Sequence[str] = ("linearise",),
    *,
    profile: str = "fast",
    duration: float = 6.0,
) -> list[Case]:
    """All cases of some bicycles at some speeds.

    Parameters
    ----------
    bikes : iterable of (str, values or ParameterSet)
        Name and the 26 values (order :data:`whipple.linear.parameters.PARAMETER_NAMES`).
    speeds : sequence of float
        Speeds (m/s, > 0) of ``linearise`` and ``rollout``.
    tasks : sequence of str
        From :data:`TASKS`; ``critical`` is one case per bicycle.
    profile : str
        MuJoCo profile.
    duration : float
        Simulated seconds of a rollout (s).

    Returns
    -------
    list of Case
        Bicycle by bicycle, then task, then speed (duplicates dropped).

    Raises
    ------
    ValueError
        ``tasks:``, ``speeds:``, ``duration:`` or ``profile:`` naming the problem.
    """
    from whipple.models.profiles import PROFILES

    if profile not in PROFILES:
        raise ValueError(f"profile: unknown profile {profile!r} (choose from {sorted(PROFILES)})")
    if not tasks:
        raise ValueError("tasks: give at least one task")
    for t in tasks:
        _check_task(t)
    sp = [float(v) for v in speeds]
    if any(t != "critical" for t in tasks):
        if not sp:
            raise ValueError("speeds: give at least one speed")
        bad = [v for v in sp if not (math.isfinite(v) and v > 0)]
        if bad:
            raise ValueError(f"speeds: must be > 0 m/s (linearisation and rollouts), got {bad[0]}")
    if "rollout" in tasks and not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration: must be positive, got {duration!r}")
    out: list[Case] = []
    seen: set[str] = set()
    for name, vals in bikes:
        values = _values_of(vals) if isinstance(vals, ParameterSet) else tuple(map(float, vals))
        if len(values) != len(PARAMETER_NAMES):
            raise ValueError(f"bike: {name!r} has {len(values)} values, need 26")
        for task in tasks:
            for v in [math.nan] if task == "critical" else sp:
                c = Case(name, values, task, v, profile, duration if task == "rollout" else 0.0)
                if c.id not in seen:
                    seen.add(c.id)
                    out.append(c)
    return out


def random_bicycles(n: int, seed: int = 0, spread: float = 0.4) -> list[tuple[str, ParameterSet]]:
    """``n`` random valid bicycles around the benchmark, reproducible from ``seed``.

    Every parameter but ``g`` is the benchmark's scaled by an independent factor
    ``U(1 - spread, 1 + spread)``; the products of inertia ``IBxz``, ``IHxz`` by
    ``U(-1 - spread, 1 + spread)`` (either sign); the trail is ``U(-0.04, 0.20)`` m.
    Draws that :func:`whipple.linear.parameters.from_mapping` refuses, that break a
    triangle inequality at all, or that :func:`whipple.linear.limits.check_computable`
    refuses are drawn again.

    Parameters
    ----------
    n : int
        Number of bicycles (>= 1).
    seed : int
    spread : float
        Relative half-width of the scale factors, in (0, 1).

    Returns
    -------
    list of (str, ParameterSet)
        Names ``random-SEED-I``.
    """
    from whipple.linear.limits import check_computable
    from whipple.linear.parameters import InertiaWarning, ParameterError, from_mapping, load

    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"random: must be an integer >= 1, got {n!r}")
    if not 0 < spread < 1:
        raise ValueError(f"spread: must lie in (0, 1), got {spread!r}")
    base = load("benchmark").as_dict()
    rng = np.random.default_rng(seed)
    out: list[tuple[str, ParameterSet]] = []
    while len(out) < n:
        values = {k: v * rng.uniform(1 - spread, 1 + spread) for k, v in base.items()}
        values["g"] = base["g"]
        for k in ("IBxz", "IHxz"):
            values[k] = base[k] * rng.uniform(-1 - spread, 1 + spread)
        values["c"] = rng.uniform(-0.04, 0.20)
        name = f"random-{seed}-{len(out)}"
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", InertiaWarning)
                p = from_mapping(values, name=name)
            check_computable(p)
        except (ParameterError, InertiaWarning, ValueError):
            continue
        out.append((name, p))
    return out


# ------------------------------------------------------------------------- one case


def _cell(x) -> str:
    if x is None:
        return ""
    if isinstance(x, (float, np.floating)):
        return repr(float(x)) if math.isfinite(x) else ("nan" if math.isnan(x) else repr(x))
    return str(x)


def _eig_cells(prefix: str, lam) -> dict[str, float]:
    out = {}
    for m, k in _MODES:
        z = complex(lam[k])
        out[f"{prefix}{m}_re"], out[f"{prefix}{m}_im"] = z.real, z.imag
    return out


def _first_line(exc: BaseException) -> str:
    text = (str(exc).strip().splitlines() or [""])[0]
    return f"{type(exc).__name__}: {text}"[:300]


#: Models kept per process, keyed by (values digest, profile): the speeds of one bicycle
#: reuse its compiled model. :func:`whipple.sim.linearize.linearise` resets the data
#: (``mj_resetData``) before it steps, so a result does not depend on what the model
#: computed before (tested: any order of speeds gives bitwise the same rows).
_MODELS: dict[tuple[str, str], object] = {}
_MODELS_KEPT = 4


def _simulator(p: ParameterSet, profile: str):
    from whipple.sim.rollout import Simulator

    key = (p.digest, profile)
    sim = _MODELS.pop(key, None)
    if sim is None:
        sim = Simulator(p, profile)
    _MODELS[key] = sim  # most recently used last
    while len(_MODELS) > _MODELS_KEPT:
        _MODELS.pop(next(iter(_MODELS)))
    return sim


def _linearise(p: ParameterSet, case: Case, row: dict) -> None:
    from whipple.sim.linearize import linearise
    from whipple.sim.theory import linear_eigenvalues

    lin = linearise(_simulator(p, case.profile), case.speed)
    ref = linear_eigenvalues(p, case.speed)[0]
    row.update(_eig_cells("lin_", ref))
    row.update(_eig_cells("mj_", lin.eigenvalues))
    err = np.asarray(lin.eigenvalues) - np.asarray(ref)
    row.update(_eig_cells("err_", err))
    row["max_abs_err"] = float(np.max(np.abs(err)))
    row["weave_abs_err"] = float(abs(err[0]))
    row["max_rel_err"] = float(np.max(np.abs(err) / np.maximum(np.abs(ref), 1.0)))


def _critical(p: ParameterSet, case: Case, row: dict) -> None:
    from whipple.sim.linearize import critical_speeds

    cs = critical_speeds(p, case.profile, sim=_simulator(p, case.profile))
    row["mj_weave_speed"], row["mj_capsize_speed"] = cs.weave, cs.capsize
    for key, mj, th in (
        ("weave", cs.weave, cs.weave_theory),
        ("capsize", cs.capsize, cs.capsize_theory),
    ):
        row[f"err_{key}_speed"] = None if mj is None or th is None else mj - th


def _rollout(p: ParameterSet, case: Case, row: dict) -> None:
    from whipple.compare.modal import FitSettings, fit_traces
    from whipple.compare.pipeline import kick_for
    from whipple.sim.state import Perturbation
    from whipple.sim.theory import linear_eigenvalues

    settings = FitSettings()
    kick = kick_for(p, case.speed, case.duration, settings.amplitude_limit)
    r = _simulator(p, case.profile).run(
        case.speed, case.duration, Perturbation.kick(kick), record_rate=200.0
    )
    ref = linear_eigenvalues(p, case.speed)[0]
    row.update(_eig_cells("lin_", ref))
    fit = fit_traces(r.t, r["roll"], r["steer"], ref, settings)
    if fit.refused:
        raise ValueError(f"fit refused: {fit.refused}")
    weave = fit.mode("weave")
    if weave.varpro is None:
        raise ValueError(f"weave not fitted: {weave.reason}")
    row["fit_weave_re"], row["fit_weave_im"] = weave.varpro.real, weave.varpro.imag
    row["fit_err_weave_re"] = weave.varpro.real - weave.linear.real
    row["fit_err_weave_im"] = weave.varpro.imag - weave.linear.imag
    if r.status != "completed":
        row["warnings"] = "; ".join([f"rollout {r.status}", *r.warnings])[:300]


_THEORY: dict[str, tuple[float | None, float | None]] = {}


def _theory_speeds(p: ParameterSet) -> tuple[float | None, float | None]:
    """Weave and capsize speeds (m/s) of the linear theory, kept per bicycle digest."""
    from whipple.linear.stability import summary

    if p.digest not in _THEORY:
        if len(_THEORY) > 64:
            _THEORY.clear()
        s = summary(p)
        _THEORY[p.digest] = (s.weave_speed, s.capsize_speed)
    return _THEORY[p.digest]


_RUNNERS: dict[str, Callable[[ParameterSet, Case, dict], None]] = {
    "linearise": _linearise,
    "critical": _critical,
    "rollout": _rollout,
}


def run_case(case: Case) -> dict[str, str]:
    """Compute one case; never raises (a failure is a row with its reason).

    Parameters
    ----------
    case : Case

    Returns
    -------
    dict of str to str
        One row of :data:`COLUMNS`, every value as text (floats as their shortest
        round-trip ``repr``; empty where not applicable).
    """
    from whipple.linear.parameters import from_mapping

    row: dict = dict.fromkeys(COLUMNS)
    row.update(
        case=case.id,
        bike=case.bike,
        task=case.task,
        speed=None if math.isnan(case.speed) else case.speed,
        profile=case.profile,
        duration=case.duration,
        status="ok",
        **{f"p_{k}": v for k, v in case.mapping().items()},
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            _check_task(case.task)
            p = from_mapping(case.mapping(), name=case.bike)
            row["digest"] = p.digest
            row["theory_weave_speed"], row["theory_capsize_speed"] = _theory_speeds(p)
            _RUNNERS[case.task](p, case, row)
        except Exception as exc:  # a failed case is a result, never a lost sweep
            row["status"], row["reason"] = "failed", _first_line(exc)
    notes = list(dict.fromkeys((str(w.message).splitlines() or [""])[0] for w in caught))
    if notes:
        row["warnings"] = " | ".join(filter(None, [row.get("warnings"), *notes]))[:500]
    return {k: _cell(row[k]) for k in COLUMNS}


def run_cases(cases: Sequence[Case]) -> list[dict[str, str]]:
    """:func:`run_case` of each case, in order (one Dask task for a chunk of cases).

    Parameters
    ----------
    cases : sequence of Case
        The cases.
    """
    return [run_case(c) for c in cases]


def _run_cases_packed(cases: Sequence[Case]) -> bytes:
    """:func:`run_cases`, its rows pickled into one ``bytes`` (a task's result).

    Dask moves one ``bytes`` as a single frame, but serialises a list of dicts element by
    element: for a chunk of 27 rows (32 kB) that cost 1.3-2.4 ms more of the worker's CPU
    and 0.25-1.1 ms more of the client's per task (3 paired runs of 200 tasks,
    distributed 2026.11.0).
    """
    return pickle.dumps(run_cases(cases), protocol=pickle.HIGHEST_PROTOCOL)


# ------------------------------------------------------------------------ the table


def read_results(out: str | os.PathLike) -> dict[str, dict[str, str]]:
    """Rows of ``out/results.csv`` keyed by case id (complete lines only).

    Parameters
    ----------
    out : str or PathLike
        The sweep's output folder.

    Raises
    ------
    ValueError
        ``--out: ...`` when the file has other columns than :data:`COLUMNS`.
    """
    path = results_path(out)
    if not path.exists():
        return {}
    text = path.read_text("utf-8")
    rows: dict[str, dict[str, str]] = {}
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        return {}
    if tuple(header) != COLUMNS:
        raise ValueError(
            f"--out: {path} has other columns than this version writes; use another --out"
        )
    for cells in reader:
        if len(cells) == len(COLUMNS):
            row = dict(zip(COLUMNS, cells, strict=True))
            rows[row["case"]] = row
    return rows


class _Table:
    """Append-only writer of ``results.csv``; repairs a torn last line on open."""

    def __init__(self, out: Path) -> None:
        self.path = results_path(out)
        out.mkdir(parents=True, exist_ok=True)
        if self.path.exists():
            text = self.path.read_text("utf-8")
            if text and not text.endswith("\n"):  # a writer died mid-line
                keep = text[: text.rfind("\n") + 1]
                tmp = self.path.with_name(RESULTS + ".tmp")
                tmp.write_text(keep, "utf-8")
                os.replace(tmp, self.path)
        new = not self.path.exists() or self.path.stat().st_size == 0
        self._synced = -math.inf
        self.fh = open(self.path, "a", encoding="utf-8", newline="")
        self.writer = csv.writer(self.fh, lineterminator="\n")
        if new:
            self.writer.writerow(COLUMNS)
            self._sync()

    #: Seconds between fsyncs: every row is flushed to the operating system at once (a
    #: killed process loses nothing), and forced to the disk at most this often and on
    #: close (an operating-system crash loses at most this much).
    SYNC_INTERVAL = 1.0

    def _sync(self) -> None:
        self.fh.flush()
        os.fsync(self.fh.fileno())
        self._synced = time.monotonic()

    def write(self, row: dict[str, str]) -> None:
        self.writer.writerow([row[k] for k in COLUMNS])
        self.fh.flush()
        if time.monotonic() - self._synced >= self.SYNC_INTERVAL:
            self._sync()

    def close(self) -> None:
        self._sync()
        self.fh.close()


class SweepProgress:
    """Cases done, failed and an estimated finish, on standard error.

    Redrawn in place (``\\r``) on a terminal at most 10 times a second; elsewhere plain
    lines at most one every ``line_interval`` seconds, and the last.

    Parameters
    ----------
    total : int
        Number of cases.
    stream : file, optional
        Default standard error.
    enabled : bool
        ``False`` writes nothing.
    line_interval : float
        Seconds between plain lines.
    label : str
        What is counted.
    """

    def __init__(
        self,
        total: int,
        stream: TextIO | None = None,
        *,
        enabled: bool = True,
        line_interval: float = 5.0,
        label: str = "sweep",
    ) -> None:
        self.total, self.done, self.failed = total, 0, 0
        self.stream = stream if stream is not None else sys.stderr
        self.enabled, self.label = enabled and total > 0, label
        try:
            self.tty = bool(self.stream.isatty())
        except (AttributeError, ValueError):
            self.tty = False
        self.interval = 0.1 if self.tty else line_interval
        self.t0 = time.perf_counter()
        self._last = -math.inf
        self._draw(force=True)

    def update(self, failed: bool = False) -> None:
        """One more case finished (``failed``: with status failed or lost).

        Parameters
        ----------
        failed : bool
            The case ended with status failed or lost.
        """
        self.done += 1
        self.failed += bool(failed)
        self._draw(force=self.done >= self.total)

    def text(self) -> str:
        """The progress line."""
        el = time.perf_counter() - self.t0
        rate = self.done / el if el > 0 else 0.0
        left = self.total - self.done
        eta = f"{left / rate:.0f} s" if rate > 0 and left else ("0 s" if not left else "?")
        return (
            f"{self.label}: {self.done}/{self.total} done, {self.failed} failed, "
            f"{rate:.2f} cases/s, {el:.0f} s elapsed, ETA {eta}"
        )

    def _draw(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not force and now - self._last < self.interval:
            return
        self._last = now
        end = "\n" if (not self.tty or self.done >= self.total) else ""
        self.stream.write(("\r" if self.tty else "") + self.text() + end)
        self.stream.flush()


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep did.

    Attributes
    ----------
    total : int
        Cases asked for.
    skipped : int
        Already in the table (not recomputed).
    computed : int
        Rows written by this run.
    failed : int
        Of those, rows with ``status = failed``.
    lost : int
        Cases whose workers died too often (rows ``status = lost``; recomputed next run).
    wall : float
        Seconds of this run.
    path : Path
        The table.
    """

    total: int
    skipped: int
    computed: int
    failed: int
    lost: int
    wall: float
    path: Path


def run_sweep(
    cases: Sequence[Case],
    out: str | os.PathLike,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    stream: TextIO | None = None,
    retry_failed: bool = False,
    on_row: Callable[[dict[str, str]], None] | None = None,
    chunk: int | None = None,
) -> SweepSummary:
    """Run the cases not yet in ``out/results.csv`` and append their rows as they arrive.

    Parameters
    ----------
    cases : sequence of Case
    out : path
        Output folder (created; its parent must exist).
    scheduler : str, optional
        Where the cases run (:func:`whipple.sim.executor.open_executor`): ``None`` or
        ``"local"``: a Dask ``LocalCluster`` of ``workers`` single-threaded worker
        processes; the address of a Dask scheduler (``tcp://host:port``) or a scheduler
        file; ``"processes"``: a process pool of ``workers`` on this machine (no Dask);
        ``"serial"``: this process.
    workers : int, optional
        Processes of the ``LocalCluster`` or the pool (default: CPUs).
    progress : bool
        Show :class:`SweepProgress` on ``stream`` (default standard error).
    retry_failed : bool
        Also recompute rows with ``status = failed`` (``lost`` rows always are).
    on_row : callable, optional
        Called with each new row after it is written.
    chunk : int, optional
        Cases per task (consecutive cases: one bicycle's speeds together). Default
        guided: the first tasks about 1/(2 workers) of the work and at most ~2 s of
        it, shrinking to ~0.1 s at the end (:func:`_chunks`), so that scheduling costs
        little per case and the workers finish together. A dead worker loses its
        chunk's work (recomputed elsewhere). ``serial`` runs case by case.
    stream : file, optional
        Where the progress goes (default standard error).

    Returns
    -------
    SweepSummary

    Raises
    ------
    ValueError
        ``--out:`` for a table with other columns; ``workers:`` for a bad count;
        ``--scheduler:`` for an unknown backend, a scheduler that cannot be reached or
        Dask not installed.
    """
    t0 = time.perf_counter()
    out = Path(out)
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise ValueError(f"workers: must be >= 1, got {workers!r}")
    if chunk is not None and (isinstance(chunk, bool) or chunk < 1):
        raise ValueError(f"chunk: must be >= 1, got {chunk!r}")
    from whipple.sim.executor import open_executor, parse_backend

    parse_backend(scheduler, "dask")  # an unknown backend is refused before any work
    have = read_results(out)
    redo = {"lost"} | ({"failed"} if retry_failed else set())
    todo = [c for c in cases if c.id not in have or have[c.id]["status"] in redo]
    table = _Table(out)
    bar = SweepProgress(len(todo), stream, enabled=progress)
    counts = {"computed": 0, "failed": 0, "lost": 0}

    def take(row: dict[str, str]) -> None:
        table.write(row)
        counts["computed"] += 1
        counts["failed"] += row["status"] == "failed"
        counts["lost"] += row["status"] == "lost"
        bar.update(failed=row["status"] != "ok")
        if on_row is not None:
            on_row(row)

    try:
        if todo:
            with open_executor(scheduler, workers, default="dask") as ex:
                _run_on(ex, todo, take, chunk)
    finally:
        table.close()
    return SweepSummary(
        total=len(cases),
        skipped=len(cases) - len(todo),
        computed=counts["computed"],
        failed=counts["failed"],
        lost=counts["lost"],
        wall=time.perf_counter() - t0,
        path=table.path,
    )


def _lost_row(case: Case, exc: BaseException) -> dict[str, str]:
    row = dict.fromkeys(COLUMNS, "")
    row.update(
        case=case.id,
        bike=case.bike,
        task=case.task,
        speed=_cell(None if math.isnan(case.speed) else case.speed),
        profile=case.profile,
        duration=_cell(case.duration),
        status="lost",
        reason=_first_line(exc),
        **{f"p_{k}": _cell(v) for k, v in case.mapping().items()},
    )
    return row


#: Rough cost of one case (s) by task, on one core of a 2020s x86 machine (fast
#: profile): a linearisation, a critical-speed search (about 25 linearisations), and a
#: rollout per simulated second. Only the sizes of the chunks depend on these.
_CASE_COST = {"linearise": 0.006, "critical": 0.1, "rollout": 0.1}
#: Target work per Dask task (s): the first tasks carry about this much, and no task
#: less than :data:`_MIN_TASK` unless the sweep is that small.
_FIRST_TASK, _MIN_TASK = 2.0, 0.1


def _cost(case: Case) -> float:
    per = _CASE_COST.get(case.task, 0.1)
    return per * max(case.duration, 1.0) if case.task == "rollout" else per


def _chunks(todo: Sequence[Case], chunk: int | None, workers: int) -> list[list[Case]]:
    """Consecutive cases (one bicycle's cases together) in tasks.

    ``chunk``: that many cases a task. ``None``: guided self-scheduling — each task
    takes about ``1 / (2 workers)`` of the work still left, at most
    :data:`_FIRST_TASK` s and at least :data:`_MIN_TASK` s of it (estimated with
    :data:`_CASE_COST`), in whole bicycles (runs of consecutive cases with the same
    values) unless one bicycle alone is more than that. The first tasks are large (few
    scheduler round trips per case) and the last small (the workers finish together;
    Dask runs them in the order submitted); a bicycle is split between workers (its
    model built and its theory solved twice) only where it must be.
    """
    if chunk is not None:
        return [list(todo[i : i + chunk]) for i in range(0, len(todo), chunk)]
    units: list[list[Case]] = []  # one bicycle's consecutive cases
    for c in todo:
        if units and units[-1][0].values == c.values:
            units[-1].append(c)
        else:
            units.append([c])
    left = sum(_cost(c) for c in todo)
    share = 2 * max(workers, 1)
    out: list[list[Case]] = []
    current: list[Case] = []
    work = 0.0
    target = min(_FIRST_TASK, max(_MIN_TASK, left / share))
    for unit in units:
        cost = sum(_cost(c) for c in unit)
        if current and work + cost > target:  # close the task before this bicycle
            out.append(current)
            left -= work
            current, work = [], 0.0
            target = min(_FIRST_TASK, max(_MIN_TASK, left / share))
        if not current and cost > target:  # one bicycle is more than a task: split it
            k = 0
            while k < len(unit):
                piece, w = [], 0.0
                while k < len(unit) and (not piece or w + _cost(unit[k]) <= target):
                    piece.append(unit[k])
                    w += _cost(unit[k])
                    k += 1
                if k < len(unit):
                    out.append(piece)
                    left -= w
                    target = min(_FIRST_TASK, max(_MIN_TASK, left / share))
                else:
                    current, work = piece, w
            continue
        current.extend(unit)
        work += cost
    if current:
        out.append(current)
    return out


def _task_key(group: Sequence[Case]) -> str:
    return "whipple-cases-" + hashlib.sha256("".join(c.id for c in group).encode()).hexdigest()[:16]


def _run_on(ex, todo: Sequence[Case], take, chunk: int | None) -> None:
    """Send ``todo`` to the executor in chunks; ``take`` each row as its chunk arrives.

    A chunk that the backend loses (a dead worker: Dask's ``KilledWorker``, a broken
    process pool) gives rows ``status = lost`` (recomputed by the next run).
    """
    if ex.name == "serial":
        groups, fn = [[c] for c in todo], run_cases
    else:
        groups, fn = _chunks(todo, chunk, ex.workers), _run_cases_packed
    for done in ex.run(fn, groups, keys=[_task_key(g) for g in groups]):
        if done.error is not None:
            rows = [_lost_row(c, done.error) for c in groups[done.index]]
        else:
            rows = done.value if fn is run_cases else pickle.loads(done.value)
        for row in rows:
            take(row)


# --------------------------------------------------------------------------- report


def _floats(rows: list[dict[str, str]], key: str) -> np.ndarray:
    return np.array([float(r[key]) if r[key] not in ("", None) else np.nan for r in rows])


def _spearman(x: np.ndarray, y: np.ndarray) -> float:
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3 or np.ptp(x[ok]) == 0 or np.ptp(y[ok]) == 0:
        return math.nan
    from scipy.stats import rankdata

    rx, ry = rankdata(x[ok]), rankdata(y[ok])
    return float(np.corrcoef(rx, ry)[0, 1])


def _features(rows: list[dict[str, str]]) -> dict[str, np.ndarray]:
    """Design parameters ``p_*`` and the linear weave eigenvalue's modulus of each row."""
    out = {k: _floats(rows, f"p_{k}") for k in PARAMETER_NAMES}
    out["abs(λ_weave)"] = np.hypot(_floats(rows, "lin_weave_re"), _floats(rows, "lin_weave_im"))
    return out


def _param_correlations(rows: list[dict[str, str]], err: np.ndarray) -> list[tuple[str, float]]:
    out = []
    for k, x in _features(rows).items():
        rho = _spearman(x, err)
        if math.isfinite(rho):
            out.append((k, rho))
    return sorted(out, key=lambda kv: -abs(kv[1]))


def _per_speed_normalised(err: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """``err`` divided by the median of its speed (removes the growth with speed)."""
    out = np.full_like(err, np.nan)
    for v in np.unique(speed):
        sel = speed == v
        med = np.nanmedian(err[sel])
        out[sel] = err[sel] / med if med > 0 else np.nan
    return out


def write_report(out: str | os.PathLike, *, title: str = "Sweep") -> Path:
    """``out/report.md`` and ``out/errors_vs_parameters.png`` from ``out/results.csv``.

    The report counts the rows by task and status, gives the distribution of MuJoCo's
    linearisation error (``max_abs_err``: the largest ``|lambda_MuJoCo - lambda_linear|``
    over the four modes, 1/s) and of the weave's by speed, ranks the design parameters by
    the Spearman rank correlation with them of the error divided by its speed's median,
    lists the worst cases and the failures' reasons, and summarises the critical-speed
    errors and rollout fits where present. The figure
    plots that normalised weave error against the six parameters of largest ``|rho|``.

    Parameters
    ----------
    out : str or PathLike
        The sweep's output folder.
    title : str
        The report's title.

    Returns
    -------
    Path
        The report.
    """
    out = Path(out)
    rows = sorted(read_results(out).values(), key=lambda r: (r["bike"], r["task"], r["speed"]))
    lines = [f"# {title}", "", f"Results: `{RESULTS}` ({len(rows)} rows).", ""]
    lines += ["| task | ok | failed | lost |", "|---|---:|---:|---:|"]
    for task in TASKS:
        sel = [r for r in rows if r["task"] == task]
        if sel:
            n = {s: sum(r["status"] == s for r in sel) for s in ("ok", "failed", "lost")}
            lines.append(f"| {task} | {n['ok']} | {n['failed']} | {n['lost']} |")
    lin = [r for r in rows if r["task"] == "linearise" and r["status"] == "ok"]
    figure = None
    if lin:
        err = _floats(lin, "max_abs_err")
        speed = _floats(lin, "speed")
        lines += [
            "",
            "## Linearisation error",
            "",
            "`max_abs_err`: largest |λ_MuJoCo − λ_linear| over the four modes (1/s).",
            "",
            "| speed (m/s) | cases | median | 90 % | max |",
            "|---:|---:|---:|---:|---:|",
        ]
        for v in np.unique(speed):
            e = err[speed == v]
            lines.append(
                f"| {v:g} | {e.size} | {np.median(e):.3g} | {np.percentile(e, 90):.3g} | "
                f"{e.max():.3g} |"
            )
        werr = _floats(lin, "weave_abs_err")
        lines += [
            "",
            "| speed (m/s) | weave: median abs error | 90 % | max |",
            "|---:|---:|---:|---:|",
        ]
        for v in np.unique(speed):
            e = werr[speed == v]
            lines.append(
                f"| {v:g} | {np.median(e):.3g} | {np.percentile(e, 90):.3g} | {e.max():.3g} |"
            )
        # The error grows with speed; ranking within each speed (the error divided by its
        # speed's median) shows what else it depends on.
        norm = _per_speed_normalised(werr, speed)
        corr = _param_correlations(lin, norm)
        corr_all = dict(_param_correlations(lin, _per_speed_normalised(err, speed)))
        lines += [
            "",
            "Spearman rank correlation with each design parameter (and the linear weave "
            "eigenvalue's modulus) of the weave error, and of `max_abs_err`, each divided by "
            "the median of its speed:",
            "",
            "| parameter | ρ (weave) | ρ (max_abs_err) |",
            "|---|---:|---:|",
        ]
        lines += [
            f"| {k} | {rho:+.2f} | {corr_all.get(k, math.nan):+.2f} |" for k, rho in corr[:12]
        ]
        worst = sorted(lin, key=lambda r: -float(r["max_abs_err"]))[:10]
        lines += ["", "Worst cases:", "", "| bike | speed | max_abs_err | weave error |"]
        lines += ["|---|---:|---:|---|"]
        for r in worst:
            we = complex(float(r["err_weave_re"]), float(r["err_weave_im"]))
            lines.append(
                f"| {r['bike']} | {r['speed']} | {float(r['max_abs_err']):.3g} | "
                f"{we.real:+.2e} {we.imag:+.2e}j |"
            )
        figure = _error_figure(lin, norm, speed, corr[:6], out / "errors_vs_parameters.png")
        lines += ["", f"![error against parameters]({figure.name})"]
    crit = [r for r in rows if r["task"] == "critical" and r["status"] == "ok"]
    if crit:
        lines += ["", "## Critical speeds (MuJoCo − theory, m/s)", ""]
        lines += ["| speed | cases | median abs | max abs |", "|---|---:|---:|---:|"]
        for key in ("weave", "capsize"):
            e = np.abs(_floats(crit, f"err_{key}_speed"))
            e = e[np.isfinite(e)]
            if e.size:
                lines.append(f"| {key} | {e.size} | {np.median(e):.3g} | {e.max():.3g} |")
    fits = [r for r in rows if r["task"] == "rollout" and r["status"] == "ok"]
    if fits:
        e = np.hypot(_floats(fits, "fit_err_weave_re"), _floats(fits, "fit_err_weave_im"))
        lines += [
            "",
            "## Rollout fits",
            "",
            f"Weave fitted from {len(fits)} rollouts: |fit − linear| median {np.median(e):.3g}, "
            f"max {e.max():.3g} 1/s.",
        ]
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        lines += ["", "## Failures", "", "| bike | task | speed | status | reason |"]
        lines += ["|---|---|---:|---|---|"]
        for r in failed[:50]:
            reason = r["reason"].replace("|", "/")
            lines.append(f"| {r['bike']} | {r['task']} | {r['speed']} | {r['status']} | {reason} |")
        if len(failed) > 50:
            lines.append(f"| … | | | | {len(failed) - 50} more in {RESULTS} |")
    path = out / "report.md"
    tmp = out / "report.md.tmp"
    tmp.write_text("\n".join(lines) + "\n", "utf-8")
    os.replace(tmp, path)
    return path


def _error_figure(rows, err, speed, corr, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from whipple.linear.parameters import UNITS

    feats = _features(rows)
    n = max(len(corr), 1)
    cols = min(3, n)
    nrows = math.ceil(n / cols)
    fig, axes = plt.subplots(
        nrows, cols, figsize=(4.2 * cols, 3.4 * nrows), squeeze=False, layout="constrained"
    )
    sc = None
    for ax, (k, rho) in zip(axes.flat, corr, strict=False):
        sc = ax.scatter(feats[k], err, c=speed, s=8, cmap="viridis")
        ax.set_yscale("log")
        ax.set_xlabel(f"{k} ({UNITS.get(k, '1/s')})")
        ax.set_ylabel("weave error / median at its speed")
        ax.set_title(f"ρ = {rho:+.2f}", fontsize=9)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(corr) :]:
        ax.set_visible(False)
    if sc is not None:
        fig.colorbar(sc, ax=axes, label="speed (m/s)", shrink=0.8)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
