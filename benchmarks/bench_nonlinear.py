"""Benchmarks of the exact nonlinear model (whipple.nonlinear); prints one table.

Run with ``python benchmarks/bench_nonlinear.py`` (``--no-mujoco`` skips the MuJoCo rows,
which cost about 5 CPU-s). Rows, all measured in this one process:

* an 8 s rollout of the benchmark bicycle at 5 m/s after a 0.5 rad/s roll-rate kick, at
  the default tolerances (``rtol = atol = 1e-10``, which meet the checks of
  ``tests/test_nonlinear.py``) and at 1e-12, on the pure-Python path (``fast=False``,
  the path before issue 24) and on the compiled fast path (``whipple.nonlinear.fast``,
  numba; compiled and cached before the timing) — process CPU time of the whole
  ``simulate`` call, records and traces included (best of 3), evaluations of the
  derivative, the relative energy error, the largest front contact height, and the
  largest roll and steer deviation from a 1e-13 reference run;
* the same motion in MuJoCo's ``accurate`` and ``fast`` profiles
  (``whipple.sim.rollout.simulate``), with the same deviations from the exact 1e-13 run;
* the fast path's largest state difference from the pure path (same tolerance);
* batched throughput: 1,000 8 s rollouts from seeded random starts in one
  ``simulate_many`` call (final states only);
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
from whipple.nonlinear import Whipple, simulate, simulate_many
from whipple.nonlinear.fast import available as fast_available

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
    ref = simulate(model, SPEED, DURATION, roll_rate=KICK, rtol=1e-13, atol=1e-13, fast=False)
    fast = fast_available()
    if fast:
        simulate(model, SPEED, 0.1, roll_rate=KICK, fast=True)  # compile or load the cache
    rows = []
    runs = {}
    for tol in (1e-10, 1e-12):
        for path in (False, True) if fast else (False,):
            cpu, r = _cpu_best(
                lambda tol=tol, path=path: simulate(
                    model, SPEED, DURATION, roll_rate=KICK, rtol=tol, atol=tol, fast=path
                )
            )
            runs[tol, path] = r
            e = r["energy"]
            rows.append(
                (
                    f"exact {'fast (numba)' if path else 'pure Python'} rtol=atol={tol:g}",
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
        for profile in ("accurate", "fast") if mj_simulate is not None else ():
            cpu, r = _cpu_best(
                lambda profile=profile: mj_simulate(
                    p, SPEED, DURATION, Perturbation.kick(KICK), profile=profile
                ),
                repeat=1,
            )
            e = r["energy"]
            rows.append(
                (
                    f"MuJoCo {profile}",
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
    ex = rows[0]
    mj = next((r for r in rows if r[0] == "MuJoCo accurate"), None)
    if mj is not None:
        print()
        print("Ratios, MuJoCo accurate over the exact pure-Python default, this run (issue 11:")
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
    if fast:
        print()
        print("| fast path against the pure path (same tolerance) | largest state difference "
              "| fall or end time difference (s) | evaluations |")  # fmt: skip
        print("|---|---|---|---|")
        for tol in (1e-10, 1e-12):
            a, b = runs[tol, False], runs[tol, True]
            print(
                f"| rtol=atol={tol:g} | {np.max(np.abs(a.states - b.states)):.1e} | "
                f"{abs(a.t[-1] - b.t[-1]):.1e} | {a.nfev} vs {b.nfev} |"
            )
        for kick in (0.05, 0.5):  # the slow falls through 90 degrees of steer
            a = simulate(p, 1.0, 10.0, roll_rate=kick, fast=False)
            b = simulate(p, 1.0, 10.0, roll_rate=kick, fast=True)
            print(
                f"| 1 m/s fall, kick {kick:g} (fall at {a.fall_time:.10f} s) | "
                f"{np.max(np.abs(a.states - b.states)):.1e} | "
                f"{abs(a.fall_time - b.fall_time):.1e} | {a.nfev} vs {b.nfev} |"
            )

    # batched rollouts
    rng = np.random.default_rng(24)
    nb = 1000 if fast else 20
    t0 = time.process_time()
    batch = simulate_many(
        p,
        rng.uniform(0.3, 8.0, nb),
        DURATION,
        roll=rng.uniform(-0.4, 0.4, nb),
        steer=rng.uniform(-0.6, 0.6, nb),
        roll_rate=rng.uniform(-1.0, 1.0, nb),
        steer_rate=rng.uniform(-1.0, 1.0, nb),
    )
    cpu_b = time.process_time() - t0
    st = {s: batch.status.count(s) for s in sorted(set(batch.status))}
    print()
    print("| batched (simulate_many, random starts, 8 s each) | runs | CPU s | runs per CPU s "
          "| statuses | runs that changed chart |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    print(
        f"| {'fast' if batch.fast else 'pure'} path | {nb} | {cpu_b:.2f} | {nb / cpu_b:,.0f} | "
        f"{st} | {int((batch.chart_changes > 0).sum())} |"
    )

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
