"""Throughput of ``whipple sweep`` on Dask: cases per second on 1 and 2 local workers.

Run with ``python benchmarks/bench_sweep.py [BIKES]`` from the repository root (default 8
random bicycles). Two workloads, each the same cases four ways:

* ``bare loop``: :func:`whipple.compare.sweep_dask.run_case` called in a plain loop in
  this process (no table, no Dask);
* ``serial engine``: :func:`run_sweep` with ``scheduler="serial"`` (the table written and
  fsynced row by row, no Dask);
* ``dask, 1 worker`` and ``dask, 2 workers``: a ``LocalCluster`` of single-threaded
  worker processes, started (and warmed up with one case per worker) before the clock
  starts, so the times are the sweep's, not the cluster's start-up (reported apart).

Workloads: ``linearise`` (BIKES x 5 speeds, ~25 ms a case: the per-case overhead shows)
``critical`` (BIKES cases of ~0.1 s) and ``rollout`` (8 rollouts of 4 s with fits, ~0.5
s a case: a realistic load). Overhead is the time per case
beyond the bare loop's; scaling efficiency is ``t(1 worker) / (2 t(2 workers))``.
"""

from __future__ import annotations

import logging
import os
import sys
import tempfile
import time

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
        "linearise": cases_for(bikes, [2.0, 3.5, 5.0, 6.5, 8.0], ["linearise"]),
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
            for c in cases[:2]:
                run_case(c)  # warm this process too
            t0 = time.perf_counter()
            for c in cases:
                run_case(c)
            bare = time.perf_counter() - t0
            times = {"bare loop": bare, "serial engine": _timed_sweep(cases, "serial")}
            for n, (cluster, _, _) in clusters.items():
                times[f"dask, {n} worker{'s' if n > 1 else ''}"] = _timed_sweep(
                    cases, cluster.scheduler_address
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
