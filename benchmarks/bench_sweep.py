"""Throughput of ``whipple sweep`` on Dask: cases per second on 1 and 2 local workers.

Run with ``python benchmarks/bench_sweep.py [BIKES]`` from the repository root (default 8
random bicycles). Three workloads, each the same cases four ways:

* ``bare loop``: :func:`whipple.compare.sweep_dask.run_case` called in a plain loop in
  this process (no table, no Dask);
* ``serial engine``: :func:`run_sweep` with ``scheduler="serial"`` (the table written
  row by row, no Dask);
* ``dask, 1 worker`` and ``dask, 2 workers``: a ``LocalCluster`` of single-threaded
  worker processes, started (and warmed up with one case per worker) before the clock
  starts, so the times are the sweep's, not the cluster's start-up (reported apart).

Dask tasks carry chunks of cases (the default of :func:`run_sweep`: about eight tasks per
worker). Workloads: ``linearise`` (BIKES x 10 speeds, ~10 ms a case with the model kept
between one bicycle's speeds: the per-case overhead shows),
``critical`` (BIKES cases of ~0.1 s) and ``rollout`` (8 rollouts of 4 s with fits, ~0.5
s a case: a realistic load). Each time is the best of two runs. Overhead is the time per
case beyond the bare loop's; scaling efficiency is ``t(1 worker) / (2 t(2 workers))``.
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


def _timed_sweep(cases, scheduler) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        s = run_sweep(cases, tmp, scheduler=scheduler, progress=False)
        assert s.computed == len(cases) and s.lost == 0
        return time.perf_counter() - t0


def _cluster(n: int, warm) -> tuple[object, object, float]:
    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, dashboard_address="127.0.0.1:0",
        silence_logs=40,
    )  # fmt: skip
    client = Client(cluster)
    client.gather(client.map(run_case, warm[:n], pure=False))  # imports, first model
    return cluster, client, time.perf_counter() - t0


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
            f"sweep engine, {n_bikes} random bicycles, profile fast; {os.cpu_count()} cores, "
            f"load average {os.getloadavg()[0]:.1f} at the start"
        )
        for n, (_, _, start) in clusters.items():
            print(f"LocalCluster start-up with {n} worker(s), warmed: {start:.2f} s")
        print(
            f"{'workload':<10} {'how':<16} {'cases':>5} {'time (s)':>9} {'cases/s':>8} "
            f"{'overhead/case (ms)':>19} {'overhead':>9}"
        )
        for name, cases in loads.items():

            def bare_loop(cases=cases) -> None:
                for c in cases:
                    run_case(c)

            bare_loop()  # warm this process (theory speeds, imports)
            bare = best_of(bare_loop, repeat=2)
            times = {
                "bare loop": bare,
                "serial engine": min(_timed_sweep(cases, "serial") for _ in range(2)),
            }
            for n, (cluster, _, _) in clusters.items():
                times[f"dask, {n} worker{'s' if n > 1 else ''}"] = min(
                    _timed_sweep(cases, cluster.scheduler_address) for _ in range(2)
                )
            n_c = len(cases)
            for how, t in times.items():
                per = (t - bare) / n_c * 1e3
                print(
                    f"{name:<10} {how:<16} {n_c:5d} {t:9.3f} {n_c / t:8.2f} {per:19.2f} "
                    f"{100 * (t / bare - 1):8.1f}%"
                )
            eff = times["dask, 1 worker"] / (2 * times["dask, 2 workers"])
            print(f"{name:<10} scaling efficiency at 2 workers: {eff:.2f}")
    finally:
        for cluster, client, _ in clusters.values():
            client.close()
            cluster.close()


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 8)
