"""Throughput of ``whipple sweep``: cases per second on 1 and 2 local Dask workers.

Run with ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_sweep.py [BIKES]`` from the
repository root (default 8 random bicycles; docs/atlas.md quotes 40) on an otherwise idle
machine with at least 4 cores: the 1-minute load average is printed beside every row,
and numbers taken under load measure the other jobs, not the engine. Three workloads,
each the same cases four ways:

* ``bare loop``: :func:`whipple.compare.sweep_dask.run_case` called in a plain loop in
  this process (no table, no Dask);
* ``serial engine``: :func:`run_sweep` with ``scheduler="serial"`` (the table written
  row by row, no Dask);
* ``processes, 2``: ``scheduler="processes"`` with 2 workers (:mod:`whipple.sim.executor`'s
  process pool, no scheduler; its start-up, spawn and imports, inside the time);
* ``dask, 1 worker`` and ``dask, 2 workers``: a ``LocalCluster`` of single-threaded
  worker processes as ``whipple sweep`` starts it (:class:`whipple.sim.executor.
  DaskExecutor`), started (and warmed up with one case per worker) before the clock
  starts, so the times are the sweep's, not the cluster's start-up (reported apart);
  each sweep connects a client to it through its address, as ``--scheduler`` does.

Dask tasks carry the default chunks of :func:`run_sweep` (guided: large first, small
last). Workloads: ``linearise`` (BIKES x 10 speeds, ~6 ms a case with the model kept
between one bicycle's speeds: the per-case overhead shows), ``critical`` (BIKES cases of
~0.05-0.1 s) and ``rollout`` (8 rollouts of 4 s with fits, ~0.5 s a case: a realistic
load). Each time is the best of two runs. Overhead is the time per case beyond the bare
loop's; scaling efficiency is ``t(1 worker) / (2 t(2 workers))``. The table is printed
in Markdown.
"""

from __future__ import annotations

import logging
import os
import sys
import tempfile
import time

import numpy as np
from timing import best_of

from whipple.compare.sweep_dask import cases_for, random_bicycles, run_case, run_sweep


def _timed_sweep(cases, scheduler, workers=None) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        s = run_sweep(cases, tmp, scheduler=scheduler, workers=workers, progress=False)
        assert s.computed == len(cases) and s.lost == 0
        return time.perf_counter() - t0


def _cluster(n: int, warm) -> tuple[object, float]:
    """A warmed LocalCluster of ``n`` workers, as ``whipple sweep`` starts it."""
    from whipple.sim.executor import DaskExecutor

    t0 = time.perf_counter()
    ex = DaskExecutor(None, n)
    ex.map(run_case, warm[:n])  # imports, first model
    return ex, time.perf_counter() - t0


def main(n_bikes: int = 8) -> None:
    logging.getLogger("distributed").setLevel(logging.ERROR)
    bikes = random_bicycles(n_bikes, seed=0)
    loads = {
        "linearise": cases_for(bikes, list(np.linspace(1.0, 9.0, 10)), ["linearise"]),
        "critical": cases_for(bikes, [], ["critical"]),
        "rollout": cases_for(bikes[:4], [4.0, 6.0], ["rollout"], duration=4.0),
    }
    warm = cases_for(bikes[:2], [9.0], ["linearise"])
    clusters = {n: _cluster(n, warm) for n in (1, 2)}
    for name in list(logging.root.manager.loggerDict):
        if name.startswith("distributed"):
            logging.getLogger(name).setLevel(logging.ERROR)
    try:
        print(
            f"sweep engine, {n_bikes} random bicycles, profile fast; {os.cpu_count()} cores "
            f"({len(os.sched_getaffinity(0))} usable); load average {_load()} at the start"
        )
        for n, (_, start) in clusters.items():
            print(f"LocalCluster start-up with {n} worker(s), warmed: {start:.2f} s")
        print(
            "\nThe targets (scaling efficiency >= 0.9 at 2 workers, overhead <= 5 %) need "
            "a machine whose load average stays below about cores - 2 during the run; "
            "the load column is the 1-minute load average right after each row's runs.\n"
        )
        print(
            f"| {'workload':<10} | {'how':<16} | {'cases':>5} | {'time (s)':>9} | "
            f"{'cases/s':>8} | {'overhead/case (ms)':>18} | {'overhead':>8} | load |"
        )
        print("|---|---|---:|---:|---:|---:|---:|---:|")
        effs = []
        for name, cases in loads.items():

            def bare_loop(cases=cases) -> None:
                for c in cases:
                    run_case(c)

            bare_loop()  # warm this process (theory speeds, imports)
            bare = best_of(bare_loop, repeat=2)
            times = {"bare loop": (bare, _load())}
            t = min(_timed_sweep(cases, "serial") for _ in range(2))
            times["serial engine"] = (t, _load())
            for n, (ex, _) in clusters.items():
                address = ex.cluster.scheduler_address
                t = min(_timed_sweep(cases, address) for _ in range(2))
                times[f"dask, {n} worker{'s' if n > 1 else ''}"] = (t, _load())
            # The process pool (no scheduler): its start-up (spawn, imports) is inside.
            t = min(_timed_sweep(cases, "processes", 2) for _ in range(2))
            times["processes, 2"] = (t, _load())
            n_c = len(cases)
            for how, (t, load) in times.items():
                per = (t - bare) / n_c * 1e3
                print(
                    f"| {name:<10} | {how:<16} | {n_c:5d} | {t:9.3f} | {n_c / t:8.2f} | "
                    f"{per:18.2f} | {100 * (t / bare - 1):7.1f}% | {load} |"
                )
            eff = times["dask, 1 worker"][0] / (2 * times["dask, 2 workers"][0])
            eff_p = bare / (2 * times["processes, 2"][0])
            effs.append(f"{eff:.2f} ({name}; process pool {eff_p:.2f})")
        print(
            "\nscaling efficiency at 2 workers, t(1) / (2 t(2)) (process pool: t(bare loop) / "
            f"(2 t(2 processes)), its start-up included): {', '.join(effs)}"
        )
        print(f"load average at the end: {_load()}")
    finally:
        for ex, _ in clusters.values():
            ex.close()


def _load() -> str:
    """The 1, 5 and 15-minute load averages of the machine."""
    return " / ".join(f"{x:.1f}" for x in os.getloadavg())


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 8)
