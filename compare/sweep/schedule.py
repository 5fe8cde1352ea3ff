"""Running a sweep: which cases are left, in which chunks, on which executor.

:func:`run_sweep` sends the cases that the table does not hold yet to an executor of
:mod:`whipple.sim.executor` in chunks (:func:`_chunks`, guided self-scheduling) and
appends each row as it arrives.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from whipple.errors import InputError
from whipple.sim.progress import Progress

from .cases import Case
from .run import _lost_row, _run_cases_packed, run_cases
from .table import _Table, read_results

__all__ = ["SweepSummary", "run_sweep"]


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
        Show :class:`whipple.sim.progress.Progress` on ``stream`` (default standard error).
    stream : file, optional
        Where the progress goes (default standard error).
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
        raise InputError(f"workers: must be >= 1, got {workers!r}")
    if chunk is not None and (isinstance(chunk, bool) or chunk < 1):
        raise InputError(f"chunk: must be >= 1, got {chunk!r}")
    from whipple.sim.executor import open_executor, parse_backend

    parse_backend(scheduler, "dask")  # an unknown backend is refused before any work
    have = read_results(out)
    redo = {"lost"} | ({"failed"} if retry_failed else set())
    todo = [c for c in cases if c.id not in have or have[c.id]["status"] in redo]
    table = _Table(out)
    bar = Progress(len(todo), "sweep", stream, enabled=progress and bool(todo), rate="cases")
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
