"""The experiments of docs/engines/pybullet.md: fitted eigenvalue errors of PyBullet set-ups.

Usage::

    python benchmarks/bench_pybullet.py                      # the default set-up, 5 m/s
    python benchmarks/bench_pybullet.py --speeds 4,5,6 \\
        --settings '{"timestep": 5e-4}' '{"timestep": 2.5e-4}'
    python benchmarks/bench_pybullet.py --settings '{"length_scale": 1, "timestep": 5e-4}'

Each set-up (``make_engine("pybullet", p, **settings)``) runs the benchmark bicycle for
``--duration`` s at each speed from the kick of :func:`compare.pipeline.kick_for`; the
weave, capsize and castor eigenvalues are fitted (:func:`compare.modal.fit_traces`) and
their errors against linear theory printed with the CPU seconds per simulated second, the
largest relative change of the energy and the largest tyre slip speed. Then a 0.5 rad/s
kick at 5 m/s for 3 s: whether the bicycle stays up, and its largest lean.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from whipple.compare.modal import FitSettings, fit_traces
from whipple.compare.pipeline import kick_for
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import load
from whipple.sim.engines import make_engine
from whipple.sim.state import Perturbation


def _c(z) -> str:
    return "refused" if z is None else f"{z.real:+.2e} {z.imag:+.2e}i"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", default="5", help="comma list (m/s)")
    ap.add_argument("--duration", type=float, default=6.0, help="simulated seconds (s)")
    ap.add_argument("--settings", nargs="*", default=["{}"], help="JSON engine settings")
    args = ap.parse_args()
    p = load("benchmark")
    fs = FitSettings()
    print(
        "| settings | speed (m/s) | weave error | capsize error | castor error (1/s) "
        "| CPU s / sim s | energy drift | max slip (m/s) | 0.5 rad/s kick: max lean (rad) |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for text in args.settings:
        settings = json.loads(text)
        for v in (float(s) for s in args.speeds.split(",")):
            lam = eigenvalues(p, v)[0]
            kick = kick_for(p, v, args.duration, fs.amplitude_limit)
            c0 = time.process_time()
            r = make_engine("pybullet", p, **settings).run(
                v, args.duration, Perturbation.kick(kick), record_rate=500.0
            )
            cpu = (time.process_time() - c0) / float(r["t"][-1])
            fit = fit_traces(r["t"], r["roll"], r["steer"], lam, fs)
            err = {m.name: m.error for m in fit.modes}
            energy = r["energy"]
            drift = float(np.max(np.abs(energy - energy[0])) / abs(energy[0]))
            big = make_engine("pybullet", p, **settings).run(
                5.0, 3.0, Perturbation.kick(0.5), record_rate=100.0
            )
            print(
                f"| {text} | {v:g} | {_c(err['weave'])} | {_c(err['capsize'])} | "
                f"{_c(err['castor'])} | {cpu:.2f} | {drift:.1e} | {np.max(r['slip']):.1e} | "
                f"{big.status}, {np.max(np.abs(big['roll'])):.4f} |"
                + (f" fit refused: {fit.refused}" if fit.refused else "")
            )


if __name__ == "__main__":
    main()
