"""Cost and accuracy of the MuJoCo rollouts, per profile.

Usage::

    python benchmarks/bench_sim.py               # cost table
    python benchmarks/bench_sim.py --accuracy    # also errors against linear theory
    python benchmarks/bench_sim.py --writer-only # only the MCAP writer's cost per message

Cost: CPU time (``time.process_time``) per simulated second of (a) MuJoCo's bare stepping,
``mj_step(m, d, n)`` in one call, (b) a rollout recording at 200 Hz (the default) and at
1 kHz, (c) a rollout streamed to MCAP at 100 Hz (the CLI default) and 200 Hz; overheads
are relative to (a) for the same number of steps, fixed per-run costs (start state,
file header) included; (d) the MCAP writer alone (``LogWriter.write_block`` on the
blocks of a recorded 8 s run), per record and per message, with and without the
Foxglove topics ``/tf`` and ``/scene``. Accuracy: weave eigenvalue fitted from
rollouts at 4, 5, 6 m/s and from the finite-difference linearisation at 3-7 m/s,
critical speeds, and speed drift, slip and energy change over a stable 8 s run at 5 m/s.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from whipple.compare.fit import fit_weave
from whipple.linear.parameters import load
from whipple.models.profiles import PROFILES
from whipple.sim.linearize import critical_speeds, linearise
from whipple.sim.mcaplog import LogWriter, read_log, record
from whipple.sim.richardson import extrapolated_rollout
from whipple.sim.rollout import Simulator
from whipple.sim.state import Perturbation
from whipple.sim.theory import linear_eigenvalues

WEAVE_SPEED = 4.29238253634111
CAPSIZE_SPEED = 6.02426201538837


def _cpu(fn) -> float:
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def _paired(sim: Simulator, n: int, fn, repeat: int) -> tuple[float, float]:
    """Least CPU time of ``fn`` and its ratio to the least bare-stepping time.

    Bare stepping and ``fn`` are timed alternately, so slow drifts of the machine affect
    both; the least of several timings is the one least disturbed by other processes.
    """
    pert = Perturbation.kick(0.3)
    times, bares = [], []
    for _ in range(repeat):
        sim.reset(*sim.initial_state(5.0, pert))
        bares.append(_cpu(lambda: mujoco.mj_step(sim.model, sim.data, n)))
        times.append(_cpu(fn))
    return min(times), min(times) / min(bares)


def cost_table(duration: float, repeat: int) -> None:
    p = load("benchmark")
    pert = Perturbation.kick(0.3)
    print(
        f"CPU time per simulated second (benchmark bicycle, 5 m/s, least of {repeat}, "
        f"{duration:g} s runs, accurate {duration / 4:g} s)"
    )
    head = (
        f"{'profile':<13}{'dt (s)':>8}{'us/step':>9}{'bare':>9}{'run 200Hz':>16}"
        f"{'run 1kHz':>16}{'MCAP 100Hz':>16}{'MCAP 200Hz':>16}"
    )
    print(head)
    print("-" * len(head))
    for name in ("accurate", "fast", "coarse"):
        sim = Simulator(p, name)
        dur = duration / 4 if name == "accurate" else duration
        n = round(dur / sim.model.opt.timestep)
        bares = []
        for _ in range(repeat):
            sim.reset(*sim.initial_state(5.0, pert))
            bares.append(_cpu(lambda sim=sim, n=n: mujoco.mj_step(sim.model, sim.data, n)))
        bare = min(bares)
        cells = []
        for rate in (200.0, 1000.0):

            def run(sim=sim, dur=dur, rate=rate):
                return sim.run(5.0, dur, pert, record_rate=rate)

            t, ratio = _paired(sim, n, run, repeat)
            cells.append(f"{t / dur:>8.4f} {100 * (ratio - 1):+5.1f}%")
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "b.mcap"
            for rate in (100.0, 200.0):

                def logged(sim=sim, dur=dur, out=out, rate=rate):
                    return record(out, sim, 5.0, dur, pert, record_rate=rate)

                t, ratio = _paired(sim, n, logged, repeat)
                cells.append(f"{t / dur:>8.4f} {100 * (ratio - 1):+5.1f}%")
        print(
            f"{name:<13}{sim.model.opt.timestep:>8.0e}{bare / n * 1e6:>9.2f}{bare / dur:>9.4f}"
            + "".join(f"{c:>16}" for c in cells)
        )
    sim = Simulator(p, "coarse")
    n = round(duration / sim.model.opt.timestep)

    def extrap():
        return extrapolated_rollout(p, 5.0, duration, pert, profile="coarse")

    t, ratio = _paired(sim, 2 * n, extrap, repeat)
    print(
        f"{'extrapolated':<13}{'2x2e-4':>8}{'':>9}{t / ratio / duration:>9.4f}"
        f"{t / duration:>8.4f} {100 * (ratio - 1):+5.1f}%"
    )
    print("columns: CPU s per simulated s, and overhead over bare mj_step for the same steps")
    print("(timed alternately with bare stepping, least of each; fixed per-run costs such")
    print("as the start state, model build for 'extrapolated' and the MCAP header included)")
    print("extrapolated: two coarse runs (timeconst_friction 4e-4, 8e-4 s) combined")


def writer_cost(repeat: int) -> None:
    """CPU time of the MCAP writer per record and per message, with and without /tf, /scene."""
    p = load("benchmark")
    sim = Simulator(p, "fast")
    r = sim.run(5.0, 8.0, Perturbation.kick(0.3), record_rate=200.0)
    from whipple.sim.rollout import run_metadata

    meta = run_metadata(sim.built, p) | {"speed": 5.0, "duration": 8.0}
    n = len(r.t)
    blocks = [{k: v[i : i + 100] for k, v in r.traces.items()} for i in range(0, n, 100)]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for fox in (False, True):
            best, n_msg = float("inf"), 0
            for _ in range(repeat):
                out = Path(tmp) / "w.mcap"
                t0 = time.process_time()
                w = LogWriter(out, meta, foxglove=fox)
                w.write_eigenvalues(5.0, linear_eigenvalues(p, 5.0)[0])
                for b in blocks:
                    w.write_block(b)
                w.close({"status": "completed"})
                best = min(best, time.process_time() - t0)
            n_msg = sum(read_log(out).topics.values())
            rows.append((fox, best, n_msg))
    print(f"\nMCAP writer, 8 s at 200 Hz ({n} records, blocks of 100; least of {repeat})")
    for fox, best, n_msg in rows:
        what = "with /tf and /scene" if fox else "/sim/state only (as before /tf, /scene)"
        print(
            f"  {what:<40} {best / n * 1e6:6.2f} us per record, "
            f"{best / n_msg * 1e6:6.2f} us per message ({n_msg} messages)"
        )


def accuracy_table() -> None:
    p = load("benchmark")
    print("\nWeave eigenvalue from rollouts (eigenmode start 1e-3 rad, fit of steer, 1-5 s)")
    print(f"{'profile':<13}{'v':>4}{'err Re':>11}{'err Im':>11}{'loop s / 8 sim s':>17}")
    for name in ("accurate", "fast", "coarse", "extrapolated"):
        for v in (4.0, 5.0, 6.0):
            lam0 = linear_eigenvalues(p, v)[0]
            pert = Perturbation.eigenmode(p, v, "weave", 1e-3)
            if name == "extrapolated":
                r = extrapolated_rollout(p, v, 5.0, pert, profile="coarse")
            else:
                r = Simulator(p, name).run(v, 5.0, pert)
            vm = float(np.mean(r["speed"][r.t >= 1.0]))
            ref = linear_eigenvalues(p, vm)[0]
            fit = fit_weave(r.t, r["steer"], lam0[0], t_start=1.0, slow_guess=lam0[2].real)
            e = fit.eigenvalue - ref[0]
            print(f"{name:<13}{v:>4.0f}{e.real:>11.2e}{e.imag:>11.2e}{r.wall_time / 5 * 8:>17.2f}")
    print("\nFinite-difference linearisation (mjd_transitionFD), error vs theory (1/s)")
    print(f"{'profile':<10}{'v':>4}{'weave Re':>11}{'weave Im':>11}{'capsize':>11}{'castor':>11}")
    for name in ("accurate", "fast", "coarse"):
        sim = Simulator(p, name)
        for v in (3.0, 4.0, 5.0, 6.0, 7.0):
            lin = linearise(sim, v)
            e = lin.eigenvalues - linear_eigenvalues(p, lin.speed)[0]
            print(
                f"{name:<10}{v:>4.0f}{e[0].real:>11.2e}{e[0].imag:>11.2e}"
                f"{e[2].real:>11.2e}{e[3].real:>11.2e}"
            )
    print("\nCritical speeds of the MuJoCo model (m/s)")
    for name in ("accurate", "fast", "coarse"):
        cs = critical_speeds(p, name)
        print(
            f"{name:<10} weave {cs.weave:.6f} ({cs.weave - WEAVE_SPEED:+.1e})  "
            f"capsize {cs.capsize:.6f} ({cs.capsize - CAPSIZE_SPEED:+.1e})"
        )
    print("\nStable 8 s run at 5 m/s, weave start 0.01 rad: drift, slip, energy")
    for name in ("accurate", "fast"):
        r = Simulator(p, name).run(5.0, 8.0, Perturbation.eigenmode(p, 5.0, "weave", 0.01))
        late = r.t >= 2.0
        print(
            f"{name:<10} speed {r['speed'][0]:.6f} -> {r['speed'][-1]:.6f} m/s "
            f"(drift after 2 s {r['speed'][-1] - r['speed'][late][0]:+.1e}); "
            f"max slip {r['slip'].max():.1e} m/s (after 2 s {r['slip'][late].max():.1e}); "
            f"energy change {r['energy'][-1] - r['energy'][0]:+.2e} J of "
            f"{r['energy'][0]:.1f} J (after 2 s {r['energy'][-1] - r['energy'][late][0]:+.1e})"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=4.0, help="simulated seconds per timing")
    ap.add_argument("--repeat", type=int, default=7, help="timings per entry (least is kept)")
    ap.add_argument("--accuracy", action="store_true", help="also print the accuracy tables")
    ap.add_argument("--writer-only", action="store_true", help="only the MCAP writer's cost")
    args = ap.parse_args()
    print(f"MuJoCo {mujoco.__version__}; profiles: {', '.join(PROFILES)}")
    if args.writer_only:
        writer_cost(args.repeat)
        return
    cost_table(args.duration, args.repeat)
    writer_cost(args.repeat)
    if args.accuracy:
        accuracy_table()


if __name__ == "__main__":
    main()
