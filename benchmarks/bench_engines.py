"""Cost per simulated second of every installed engine, in one run.

Usage::

    python benchmarks/bench_engines.py                 # every installed engine
    python benchmarks/bench_engines.py --engines mujoco,mjx --duration 0.5

Each engine of the registry (:data:`whipple.sim.engines.REGISTRY`) runs the benchmark
bicycle at 5 m/s with a 0.5 rad/s roll-rate kick at each of its leaderboard steps
(:func:`whipple.compare.leaderboard.engine_steps`: an engine with its own
``EngineSpec.timesteps`` through its ``timestep`` setting, the MuJoCo family through the
MJCF profile :func:`~whipple.compare.leaderboard.step_profile`, the exact model once,
adaptive). One warm-up run of ``--warmup`` simulated seconds first (JIT compilation of
MJX and MuJoCo Warp is paid there, reported as ``first run``); then CPU time
(``time.process_time``) and wall time of a run of ``--duration`` simulated seconds, per
simulated second, and the ratio of the CPU cost to MuJoCo C's at the same step (MuJoCo C
is also run at every step another engine uses). Engines not installed are listed with the
extra that installs them; ``mjwarp`` without CUDA is skipped unless named (about 60 ms a
step on the CPU).
"""

from __future__ import annotations

import argparse
import time

from whipple.compare.leaderboard import FULL, engine_steps, make_at_step
from whipple.linear.parameters import load
from whipple.sim.engines import REGISTRY, engine_version, installed
from whipple.sim.state import Perturbation


def _cost(name, p, h, how, duration, warmup):
    t0 = time.perf_counter()
    engine = make_at_step(name, p, h, how)
    start = Perturbation.kick(0.5)
    engine.run(5.0, warmup, start)
    first = time.perf_counter() - t0
    c0, w0 = time.process_time(), time.perf_counter()
    engine.run(5.0, duration, start)
    return first, (time.process_time() - c0) / duration, (time.perf_counter() - w0) / duration


def main() -> None:
    """Run the benchmark and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engines", default=None, help="comma list (default: all installed)")
    ap.add_argument("--duration", type=float, default=0.5, help="simulated seconds (s)")
    ap.add_argument("--warmup", type=float, default=0.01, help="warm-up run (s)")
    args = ap.parse_args()
    named = args.engines is not None
    names = args.engines.split(",") if named else list(REGISTRY)
    p = load("benchmark")
    rows, skipped, mujoco = [], [], {}
    plan = []
    for name in names:
        if not installed(name):
            skipped.append(f"| {name} | not installed ([{REGISTRY[name].extra}]) |" + " |" * 6)
            continue
        if name == "mjwarp" and not named:
            from whipple.sim.engines.mjwarp import default_device

            if default_device() == "cpu":
                skipped.append("| mjwarp | skipped: no CUDA (about 60 ms a step on the CPU) |"
                               + " |" * 6)  # fmt: skip
                continue
        steps, how = engine_steps(name, FULL)
        plan += [(name, h, how) for h in steps]
    for h in sorted({h for _, h, _ in plan if h is not None}, reverse=True):
        if ("mujoco", h) not in {(n, s) for n, s, _ in plan}:
            plan.insert(0, ("mujoco", h, "profile"))
    for name, h, how in plan:
        try:
            first, cpu, wall = _cost(name, p, h, how, args.duration, args.warmup)
        except Exception as exc:  # a failing engine is a row
            rows.append((name, h, None, None, None, f"{type(exc).__name__}: {exc}"[:80]))
            continue
        if name == "mujoco":
            mujoco[h] = cpu
        rows.append((name, h, first, cpu, wall, None))
    print(
        f"benchmark bicycle, 5 m/s, kick 0.5 rad/s, {args.duration:g} s simulated per run "
        "(CPU time, one process)"
    )
    print("| engine | version | step (s) | first run (s) | CPU s / sim s | wall s / sim s | "
          "CPU ratio to MuJoCo C | note |")  # fmt: skip
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, h, first, cpu, wall, note in rows:
        step = "adaptive" if h is None else f"{h:g}"
        ref = mujoco.get(h)
        ratio = f"{cpu / ref:.3g}" if cpu is not None and ref else "—"
        fmt = lambda x: "—" if x is None else f"{x:.3g}"  # noqa: E731
        print(
            f"| {name} | {engine_version(name)} | {step} | {fmt(first)} | {fmt(cpu)} | "
            f"{fmt(wall)} | {ratio} | {note or ''} |"
        )
    for line in skipped:
        print(line)


if __name__ == "__main__":
    main()
