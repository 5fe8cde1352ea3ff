"""Cost per simulated second of every installed engine, in one run.

Usage::

    python benchmarks/bench_engines.py                 # every installed engine
    python benchmarks/bench_engines.py --engines mujoco,mjx --duration 0.5

Each engine (:data:`whipple.sim.engines.REGISTRY`) runs the benchmark bicycle at 5 m/s
with a 0.5 rad/s roll-rate kick in its default settings. One warm-up run of
``--warmup`` simulated seconds first (JIT compilation of MJX and MuJoCo Warp is paid
there, and reported as ``first run``); then CPU time (``time.process_time``) and wall
time of a run of ``--duration`` simulated seconds, per simulated second. Engines not
installed are listed with the extra that installs them.
"""

from __future__ import annotations

import argparse
import time

from whipple.linear.parameters import load
from whipple.sim.engines import REGISTRY, engine_version, installed, make_engine
from whipple.sim.state import Perturbation


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engines", default=None, help="comma list (default: all installed)")
    ap.add_argument("--duration", type=float, default=1.0, help="simulated seconds (s)")
    ap.add_argument("--warmup", type=float, default=0.01, help="warm-up run (s)")
    args = ap.parse_args()
    names = args.engines.split(",") if args.engines else list(REGISTRY)
    p = load("benchmark")
    print("| engine | version | settings | first run (s) | CPU s / sim s | wall s / sim s |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name in names:
        if not installed(name):
            print(f"| {name} | not installed ([{REGISTRY[name].extra}]) | | | | |")
            continue
        t0 = time.perf_counter()
        engine = make_engine(name, p)
        start = Perturbation.kick(0.5)
        engine.run(5.0, args.warmup, start)
        first = time.perf_counter() - t0
        c0, w0 = time.process_time(), time.perf_counter()
        engine.run(5.0, args.duration, start)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        settings = ", ".join(f"{k}={v}" for k, v in REGISTRY[name].defaults.items())
        print(
            f"| {name} | {engine_version(name)} | {settings} | {first:.1f} | "
            f"{cpu / args.duration:.3g} | {wall / args.duration:.3g} |"
        )


if __name__ == "__main__":
    main()
