"""The experiments behind the DART adapter's contact set-up (docs/engines/dart.md).

Usage::

    python benchmarks/dart_contact.py '{"tyre": "sphere"}' '{"timestep": 5e-4}' ...
    python benchmarks/dart_contact.py --speed 4 --duration 6 '{}'

Each argument is a JSON dict of :class:`whipple.sim.engines.dart.DartEngine` settings
(the rest at their defaults). For each: (1) the weave fit: a run at ``--speed`` with the
linear-range kick of :func:`compare.pipeline.kick_for` for ``--duration`` s, the modes
fitted by :func:`compare.modal.fit_traces` and their errors against linear theory;
(2) the stay-up run: a 0.5 rad/s roll-rate kick at the same speed for ``--hold`` s:
status, largest and last roll, largest slip speed, relative energy drift, the rear
wheel's centre height error (the tyre's sink into the ground); CPU s per simulated s of
both. One JSON line per set-up on stdout.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from whipple.compare.modal import FitSettings, fit_traces
from whipple.compare.pipeline import kick_for
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import load
from whipple.sim.engines.dart import DartEngine
from whipple.sim.state import Perturbation


def _c(z) -> str:
    return f"{z.real:+.3e}{z.imag:+.3e}i"


def experiment(p, settings: dict, speed: float, duration: float, hold: float) -> dict:
    """One set-up's numbers (module docstring).

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    settings : dict
        :class:`DartEngine` settings.
    speed : float
        Forward speed (m/s).
    duration : float
        Length of the weave-fit run (s).
    hold : float
        Length of the 0.5 rad/s stay-up run (s).
    """
    out: dict = {"settings": settings, "speed": speed}
    engine = DartEngine(p, **settings)
    g = engine.geometry
    if duration > 0:
        kick = kick_for(p, speed, duration, FitSettings().amplitude_limit)
        c0 = time.process_time()
        r = engine.run(speed, duration, Perturbation.kick(kick), record_rate=500.0)
        out["fit_cpu_per_s"] = (time.process_time() - c0) / duration
        out["fit_status"] = r.status
        if r.status == "completed":
            fit = fit_traces(r.t, r["roll"], r["steer"], eigenvalues(p, speed)[0])
            out["refused"] = fit.refused
            for m in fit.modes:
                if m.error is not None:
                    out[m.name] = _c(m.error)
    if hold > 0:
        c0 = time.process_time()
        r = engine.run(speed, hold, Perturbation.kick(0.5), record_rate=200.0)
        e = r["energy"]
        sink = g.r_rear * np.cos(r["roll"]) - r.qpos[:, 2]  # centre height error (m)
        out.update(
            hold_cpu_per_s=(time.process_time() - c0) / hold,
            hold_status=r.status,
            fall_time=r.fall_time,
            max_roll=float(np.max(np.abs(r["roll"]))),
            last_roll=float(r["roll"][-1]),
            max_slip=float(np.max(r["slip"])),
            median_slip=float(np.median(r["slip"])),
            energy_drift=float(np.max(np.abs(e - e[0])) / abs(e[0])),
            max_sink=float(np.max(np.abs(sink))),
        )
    return out


def main() -> None:
    """Run the set-ups given on the command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("setups", nargs="+", help="JSON dicts of DartEngine settings")
    ap.add_argument("--speed", type=float, default=5.0, help="forward speed (m/s)")
    ap.add_argument("--duration", type=float, default=6.0, help="weave-fit run (s)")
    ap.add_argument("--hold", type=float, default=5.0, help="0.5 rad/s stay-up run (s)")
    args = ap.parse_args()
    p = load("benchmark")
    for text in args.setups:
        try:
            out = experiment(p, json.loads(text), args.speed, args.duration, args.hold)
        except Exception as exc:  # what broke is a result here
            out = {"settings": text, "error": f"{type(exc).__name__}: {exc}"}
        clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                 for k, v in out.items()}  # fmt: skip
        print(json.dumps(clean), flush=True)


if __name__ == "__main__":
    main()
