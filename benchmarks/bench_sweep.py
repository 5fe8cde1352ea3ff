"""Throughput of ``whipple sweep``: cases per second on 1 and 2 local Dask workers.

Run with ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_sweep.py [BIKES [ROUNDS
[WORKLOADS]]]`` from the repository root (default 8 random bicycles, 3 rounds, all
workloads; docs/atlas.md quotes 40 and 7; WORKLOADS a comma-separated subset of the
names below) on an otherwise idle machine: the 1-minute load average is printed beside
every row. Three workloads, each the same cases six ways:

* ``bare loop``: :func:`whipple.compare.sweep.run_case` called in a plain loop in
  this process (no table, no Dask);
* ``serial engine``: :func:`run_sweep` with ``scheduler="serial"`` (the table written
  row by row, no Dask);
* ``dask, 1 worker`` and ``dask, 2 workers``: a ``LocalCluster`` of single-threaded
  worker processes as ``whipple sweep`` starts it (:class:`whipple.sim.executor.
  DaskExecutor`), started (and warmed up with one case per worker) before the clock
  starts, so the times are the sweep's, not the cluster's start-up (reported apart);
  each sweep connects a client to it through its address, as ``--scheduler`` does;
* ``plain pool, 2``: the control, no Dask: the same chunks of cases sent to a warm
  ``spawn`` pool of two processes (:class:`whipple.sim.executor.ProcessExecutor`,
  started and warmed before the clock), rows taken as they arrive. Its efficiency
  ``t(bare) / (2 t(pool))`` is what two processes reach on this machine at all: the
  ceiling for Dask's;
* ``processes, 2``: ``run_sweep(scheduler="processes")``, the pool started inside the
  clock (spawn and imports, about 1 s), as ``--scheduler processes`` runs.

Dask tasks carry the default chunks of :func:`run_sweep` (guided: large first, small
last). Workloads: ``linearise`` (BIKES x 10 speeds, ~5 ms a case with the model kept
between one bicycle's speeds: the per-case overhead shows), ``critical`` (BIKES cases of
~0.05-0.1 s), ``rollout`` (8 of the bicycles x 2 speeds: 16 rollouts of 4 s with fits,
~0.3 s a case: a realistic load) and ``long``: the linearisations of 5 x BIKES
other bicycles, a sweep long enough (~10 s for 40) that its fixed costs (connecting,
the first and the last tasks) weigh little, as in real sweeps of minutes (best of
min(ROUNDS, 3)).

Timing noise: on a shared virtual machine the same loop's time varies by up to ±25 %
from one second to the next (measured on the 2-core machine of docs/atlas.md), which
would swamp the 5-10 % effects measured here. So each round runs every way once, one
after the other (the terms of each ratio next to each other, every other round in the
reverse order), and the table gives each way's best (minimum) time over ROUNDS rounds;
the summary gives each ratio twice, from the best times and as the median over the
rounds of the ratio within one round (its two times seconds apart), and the spread (max
/ min - 1) of the bare loop over the rounds. Overhead is
the time per case beyond the bare loop's; scaling efficiency is ``t(1 worker) / (2
t(2 workers))``. ``granularity bound`` is the efficiency that the chunks allow at all:
the bare loop's per-case times summed into the chunks, the chunks dealt in order to
whichever of two workers is free first. Five columns are free of the computation's
noise, all from the same chunks sent straight to the cluster with each task timing its
own computation (best of three): ``Dask outside the cases``, the 1-worker wall time
less the task's computing (scheduling, transfers, the gaps between tasks), per case and
as a share of the 1-worker sweep; ``idle share``, on 2 workers the share of ``2 x
wall`` not spent computing (the same, plus a worker waiting for the other at the end);
``useful CPU share``, the tasks' thread CPU seconds over ``workers x wall`` for Dask's 1
and 2 workers and the plain pool of 2 (a compute thread that had no core, while the
scheduler's process or the worker's event loop ran, counts as lost), and ``efficiency
from CPU shares``, Dask's 2-worker share over its 1-worker share: the scaling efficiency
with the machine's noise taken out (not its hardware limits: two processes on two cores
that slow each other down still count their slower seconds as useful; the plain pool's
wall-clock efficiency shows those); ``overhead from the CPU share``, ``1 / share - 1`` of
one worker, the overhead against a bare loop (whose share is 1) with the noise taken
out, but not the sweep's fixed costs (connecting, the first task's start, the last
result's return and closing: ~40 ms) nor the table (~8 ms per 400 rows). The table
is printed in Markdown.
"""

from __future__ import annotations

import logging
import os
import pickle
import sys
import tempfile
import time

import numpy as np

from whipple.compare.sweep import cases_for, random_bicycles, run_case, run_sweep
from whipple.compare.sweep.run import _run_cases_packed
from whipple.compare.sweep.schedule import _chunks
from whipple.sim.executor import DaskExecutor, Executor, ProcessExecutor


def _timed_sweep(cases, scheduler, workers=None) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        s = run_sweep(cases, tmp, scheduler=scheduler, workers=workers, progress=False)
        assert s.computed == len(cases) and s.lost == 0
        return time.perf_counter() - t0


def _busy_cases(cases) -> tuple[bytes, float, float]:
    """The sweep's task (rows packed as it packs them), its seconds and its thread's CPU seconds."""
    t0, c0 = time.perf_counter(), time.thread_time()
    packed = _run_cases_packed(cases)
    return packed, time.perf_counter() - t0, time.thread_time() - c0


def _run_chunks(ex: Executor, cases) -> tuple[float, float, float]:
    """The default chunks straight on ``ex`` (no table): wall, idle time, useful CPU share.

    Returns ``(wall, idle, useful)``: ``wall`` (s); ``idle = workers * wall - sum of the
    tasks' own compute times`` (s); ``useful = sum of the tasks' thread CPU times /
    (workers * wall)``, the share of the workers' cores that computed cases. Both are
    ratios or differences of clocks read in the same run, so the noise of the computation
    (a slow spell of the machine lengthens both terms) cancels: what is left is
    scheduling, transfers and the client on the one hand, workers waiting at the end on
    the other, and, in ``useful``, a compute thread that was runnable but had no core
    (the scheduler's process or the worker's own event loop had it).
    """
    groups = _chunks(cases, None, ex.workers)
    t0 = time.perf_counter()
    results = [done.result() for done in ex.run(_busy_cases, groups)]
    wall = time.perf_counter() - t0
    assert sum(len(pickle.loads(rows)) for rows, _, _ in results) == len(cases)
    busy = sum(b for _, b, _ in results)
    cpu = sum(c for _, _, c in results)
    return wall, ex.workers * wall - busy, cpu / (ex.workers * wall)


def _per_case(cases) -> np.ndarray:
    """Wall time (s) of each case in a bare loop."""
    out = np.empty(len(cases))
    for i, c in enumerate(cases):
        t0 = time.perf_counter()
        run_case(c)
        out[i] = time.perf_counter() - t0
    return out


def _granularity_bound(cases, per_case: np.ndarray, workers: int = 2) -> float:
    """Efficiency the default chunks allow: chunks dealt in order to the first free worker."""
    index = {c.id: i for i, c in enumerate(cases)}
    free = np.zeros(workers)
    for group in _chunks(cases, None, workers):
        free[np.argmin(free)] += sum(per_case[index[c.id]] for c in group)
    return float(per_case.sum() / (workers * free.max()))


def _cluster(n: int, warm) -> tuple[DaskExecutor, float]:
    """A warmed LocalCluster of ``n`` workers, as ``whipple sweep`` starts it."""
    t0 = time.perf_counter()
    ex = DaskExecutor(None, n)
    ex.map(run_case, warm[:n])  # imports, first model
    return ex, time.perf_counter() - t0


def main(n_bikes: int = 8, rounds: int = 3, only: str = "") -> None:
    logging.getLogger("distributed").setLevel(logging.ERROR)
    bikes = random_bicycles(n_bikes, seed=0)
    loads = {
        "linearise": cases_for(bikes, list(np.linspace(1.0, 9.0, 10)), ["linearise"]),
        "critical": cases_for(bikes, [], ["critical"]),
        "rollout": cases_for(bikes[:8], [4.0, 6.0], ["rollout"], duration=4.0),
        "long": cases_for(
            random_bicycles(5 * n_bikes, seed=1), list(np.linspace(1.0, 9.0, 10)), ["linearise"]
        ),
    }
    if only:
        unknown = set(only.split(",")) - set(loads)
        if unknown:
            raise SystemExit(f"WORKLOADS: unknown {sorted(unknown)}; choose from {list(loads)}")
        loads = {k: v for k, v in loads.items() if k in only.split(",")}
    #: Rounds of each workload: the long one (~10 s a run for 40 bicycles) fewer.
    n_rounds = {name: rounds for name in loads} | {"long": min(rounds, 3)}
    warm = cases_for(bikes[:2], [9.0], ["linearise"])
    pool = ProcessExecutor(2)  # the control, warmed like the clusters
    pool.map(run_case, warm)
    clusters = {n: _cluster(n, warm) for n in (1, 2)}
    for name in list(logging.root.manager.loggerDict):
        if name.startswith("distributed"):
            logging.getLogger(name).setLevel(logging.ERROR)
    try:
        print(
            f"sweep engine, {n_bikes} random bicycles, profile fast; {os.cpu_count()} cores "
            f"({len(os.sched_getaffinity(0))} usable); best of {rounds} rounds; load "
            f"average {_load()} at the start"
        )
        for n, (_, start) in clusters.items():
            print(f"LocalCluster start-up with {n} worker(s), warmed: {start:.2f} s")
        print(
            "\nTargets: scaling efficiency >= 0.9 at 2 workers, overhead <= 5 %. The load "
            "column is the 1-minute load average after each row's last run.\n"
        )
        print(
            f"| {'workload':<10} | {'how':<16} | {'cases':>5} | {'best (s)':>9} | "
            f"{'cases/s':>8} | {'overhead/case (ms)':>18} | {'overhead':>8} | load |"
        )
        print("|---|---|---:|---:|---:|---:|---:|---:|")
        summary = []
        for name, cases in loads.items():
            per_case = _per_case(cases)  # also warms this process (theory, imports)
            ways = {
                "bare loop": lambda cases=cases: [run_case(c) for c in cases],
                **{
                    f"dask, {n} worker{'s' if n > 1 else ''}": (
                        lambda cases=cases, a=ex.cluster.scheduler_address: _timed_sweep(cases, a)
                    )
                    for n, (ex, _) in clusters.items()
                },
                "serial engine": lambda cases=cases: _timed_sweep(cases, "serial"),
                "plain pool, 2": lambda cases=cases: _run_chunks(pool, cases),
                "processes, 2": lambda cases=cases: _timed_sweep(cases, "processes", 2),
            }
            times: dict[str, list[float]] = {how: [] for how in ways}
            loads_after: dict[str, str] = {}
            for r in range(n_rounds[name]):
                # The ratios' terms side by side in time, and every other round in the
                # reverse order, so that a drift of the machine's speed cancels.
                for how in list(ways)[:: -1 if r % 2 else 1]:
                    t0 = time.perf_counter()
                    ways[how]()
                    times[how].append(time.perf_counter() - t0)
                    loads_after[how] = _load()
            best = {how: min(ts) for how, ts in times.items()}
            bare = best["bare loop"]
            n_c = len(cases)
            for how, t in best.items():
                per = (t - bare) / n_c * 1e3
                print(
                    f"| {name:<10} | {how:<16} | {n_c:5d} | {t:9.3f} | {n_c / t:8.2f} | "
                    f"{per:18.2f} | {100 * (t / bare - 1):7.1f}% | {loads_after[how]} |"
                )
            # Three straight runs of each cluster and of the pool; the best of each.
            straight = {
                n: [_run_chunks(ex, cases) for _ in range(3)]
                for n, ex in [*((n, ex) for n, (ex, _) in clusters.items()), ("pool", pool)]
            }
            idle = {n: min(r[1] for r in runs) for n, runs in straight.items()}
            useful = {n: max(r[2] for r in runs) for n, runs in straight.items()}
            t = {how: np.array(ts) for how, ts in times.items()}
            b1, b2 = best["dask, 1 worker"], best["dask, 2 workers"]
            paired = {  # one value per round, from runs seconds apart
                "eff": np.median(t["dask, 1 worker"] / (2 * t["dask, 2 workers"])),
                "pool": np.median(t["bare loop"] / (2 * t["plain pool, 2"])),
                "over": np.median(t["dask, 1 worker"] / t["bare loop"] - 1),
            }
            summary.append(
                f"| {name} | {b1 / (2 * b2):.2f} ({paired['eff']:.2f}) | "
                f"{bare / (2 * best['plain pool, 2']):.2f} ({paired['pool']:.2f}) | "
                f"{_granularity_bound(cases, per_case):.2f} | "
                f"{100 * (b1 / bare - 1):+.1f} % ({100 * paired['over']:+.1f} %) | "
                f"{idle[1] / n_c * 1e3:.2f} ms ({100 * idle[1] / b1:.1f} %) | "
                f"{100 * (1 / useful[1] - 1):+.1f} % | "
                f"{100 * idle[2] / (2 * b2):.1f} % | "
                f"{100 * useful[1]:.1f} / {100 * useful[2]:.1f} / {100 * useful['pool']:.1f} % "
                f"| {useful[2] / useful[1]:.2f} | "
                f"{100 * (t['bare loop'].max() / bare - 1):.0f} % |"
            )
        print(
            "\nEach ratio from the best times, and in brackets the median over the rounds "
            "of the ratio within a round.\n\n| workload | efficiency, Dask: t(1) / (2 t(2)) "
            "| efficiency, plain pool: t(bare) / (2 t(pool)) | granularity bound | "
            "overhead, Dask 1 worker | Dask outside the cases, 1 worker (per case) | "
            "overhead from the CPU share, 1 worker | "
            "idle share, 2 workers | useful CPU share: Dask 1 / Dask 2 / pool 2 | "
            "efficiency from CPU shares, Dask | bare-loop spread |"
            "\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        )
        print("\n".join(summary))
        print(f"\nload average at the end: {_load()}")
    finally:
        pool.close()
        for ex, _ in clusters.values():
            ex.close()


def _load() -> str:
    """The 1, 5 and 15-minute load averages of the machine."""
    return " / ".join(f"{x:.1f}" for x in os.getloadavg())


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]), *sys.argv[3:4])
