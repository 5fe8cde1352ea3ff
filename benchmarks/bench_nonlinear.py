"""Benchmarks of the exact nonlinear model (whipple.nonlinear); prints one table.

Run with ``python benchmarks/bench_nonlinear.py`` (``--no-mujoco`` skips the MuJoCo row,
which costs about 5 CPU-s). Rows, all measured in this one process:

* an 8 s rollout of the benchmark bicycle at 5 m/s after a 0.5 rad/s roll-rate kick, at
  the default tolerances (``rtol = atol = 1e-10``, which meet the checks of
  ``tests/test_nonlinear.py``) and at 1e-12 — process CPU time of the integration (best
  of 3), evaluations of the derivative, the relative energy error, the largest front
  contact height, and the largest roll and steer deviation from a 1e-13 reference run;
* the same motion in MuJoCo's ``accurate`` profile (``whipple.sim.rollout.simulate``),
  with the same deviations from the exact 1e-13 run: the accuracy ratio;
* a table of the ratios (CPU and accuracy) of MuJoCo's accurate profile over the exact
  default, from the same run;
* state-derivative evaluations per second, one state at a time (Python floats) and
  vectorised over 10^4 states (NumPy arrays).
"""

from __future__ import annotations

import sys
import time

import numpy as np

from whipple.linear.parameters import load
from whipple.nonlinear import Whipple, simulate

SPEED, DURATION, KICK = 5.0, 8.0, 0.5


def _cpu_best(fn, repeat: int = 3) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def _deviation(t_ref, ref, t, x) -> float:
    return float(np.max(np.abs(np.interp(t, t_ref, ref) - x)))


def main(argv: list[str]) -> None:
    p = load("benchmark")
    model = Whipple(p)
    ref = simulate(model, SPEED, DURATION, roll_rate=KICK, rtol=1e-13, atol=1e-13)
    rows = []
    for tol in (1e-10, 1e-12):
        cpu, r = _cpu_best(
            lambda tol=tol: simulate(model, SPEED, DURATION, roll_rate=KICK, rtol=tol, atol=tol)
        )
        e = r["energy"]
        rows.append(
            (
                f"exact DOP853 rtol=atol={tol:g}",
                cpu,
                r.nfev,
                float(np.max(np.abs(e - e[0])) / e[0]),
                float(np.max(np.abs(r["constraint"]))),
                _deviation(ref.t, ref["roll"], r.t, r["roll"]),
                _deviation(ref.t, ref["steer"], r.t, r["steer"]),
            )
        )
    if "--no-mujoco" not in argv:
        try:
            from whipple.sim.rollout import simulate as mj_simulate
            from whipple.sim.state import Perturbation
        except ImportError:  # pragma: no cover
            mj_simulate = None
        if mj_simulate is not None:
            cpu, r = _cpu_best(
                lambda: mj_simulate(
                    p, SPEED, DURATION, Perturbation.kick(KICK), profile="accurate"
                ),
                repeat=1,
            )
            e = r["energy"]
            rows.append(
                (
                    "MuJoCo accurate (dt 1e-5)",
                    cpu,
                    0,
                    float(np.max(np.abs(e - e[0])) / e[0]),
                    float("nan"),
                    _deviation(ref.t, ref["roll"], r.t, r["roll"]),
                    _deviation(ref.t, ref["steer"], r.t, r["steer"]),
                )
            )
    print(f"8 s rollout, benchmark bicycle, {SPEED:g} m/s, roll-rate kick {KICK:g} rad/s")
    print(
        "| run | CPU s | evals | energy error (rel) | front contact (m) "
        "| roll dev (rad) | steer dev (rad) |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, cpu, nfev, de, hc, dr, ds in rows:
        print(f"| {name} | {cpu:.3f} | {nfev} | {de:.2e} | {hc:.2e} | {dr:.2e} | {ds:.2e} |")
    if len(rows) == 3:
        ex, mj = rows[0], rows[2]
        print()
        print("Ratios, MuJoCo accurate over exact default, measured in this run (issue 11: ")
        print("the exact rollout at least 8x cheaper and at least 10x as accurate):")
        print()
        print("| quantity | exact default | MuJoCo accurate | ratio | target |")
        print("|---|---|---|---|---|")
        print(
            f"| CPU s per 8 s rollout | {ex[1]:.3f} | {mj[1]:.2f} | {mj[1] / ex[1]:.0f}x | >= 8x |"
        )
        for i, name in ((5, "roll"), (6, "steer")):
            print(
                f"| largest {name} deviation from the 1e-13 run (rad) | {ex[i]:.1e} | "
                f"{mj[i]:.1e} | {mj[i] / ex[i]:.2g}x | >= 10x |"
            )
        print(f"| energy error (relative) | {ex[3]:.1e} | {mj[3]:.1e} | {mj[3] / ex[3]:.2g}x | - |")

    # derivative evaluations per second
    y = [float(v) for v in model.initial_state(roll=0.1, steer=0.1, roll_rate=0.3, speed=4.0)]
    n1 = 2000
    cpu1, _ = _cpu_best(lambda: [model.derivative(y) for _ in range(n1)])
    rng = np.random.default_rng(0)
    n = 10_000
    roll, steer = rng.uniform(-0.5, 0.5, n), rng.uniform(-0.5, 0.5, n)
    ys = [rng.normal(size=n) for _ in range(11)]
    ys[3], ys[4], ys[5] = roll, model.pitch(roll, steer), steer
    cpun, _ = _cpu_best(lambda: model.derivative(ys))
    print()
    print("| state derivative | evaluations per CPU s | CPU per state (us) |")
    print("|---|---|---|")
    print(f"| one state at a time (floats) | {n1 / cpu1:,.0f} | {cpu1 / n1 * 1e6:.1f} |")
    print(f"| vectorised, 10^4 states | {n / cpun:,.0f} | {cpun / n * 1e6:.2f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
