"""Throughput of stable ranges from the coefficient polynomials; prints one table.

Run with ``python benchmarks/bench_design.py [N]`` (default N = 100,000 designs). Rows:

* closed-form coefficients (Papadopoulos 1987, supplement sheets 23.1-23.2) of N random
  bicycles from their 17-parameter form, then :func:`linear.stability.stable_ranges` on
  all of them at once;
* the same from the 25 benchmark parameters (:func:`linear.polynomial.coefficients`);
* baseline: a plain Python loop calling the same two functions per bicycle (timed on
  2,000 designs and scaled per design).

The ratio column is designs per second divided by the loop's. Times are the best of
three repeats (``time.perf_counter``).
"""

from __future__ import annotations

import sys

import numpy as np
from timing import best_of

from whipple.design import papadopoulos as pap
from whipple.linear.parameters import load
from whipple.linear.polynomial import coefficients
from whipple.linear.stability import stable_ranges


def random_designs(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Benchmark parameters each scaled by an independent factor in [0.9, 1.1]."""
    rng = np.random.default_rng(seed)
    return {k: v * rng.uniform(0.9, 1.1, n) for k, v in load("benchmark").as_dict().items()}


def main(n: int = 100_000) -> None:
    q = random_designs(n)
    q17 = {k: np.asarray(v) for k, v in pap.from_benchmark(q).items()}
    t17 = best_of(lambda: stable_ranges(pap.coefficients(q17)))
    t25 = best_of(lambda: stable_ranges(coefficients(q)))
    m = 2000
    rows = [{k: float(v[i]) for k, v in q.items()} for i in range(m)]
    tloop = best_of(lambda: [stable_ranges(coefficients(r)) for r in rows], repeat=1) / m
    r = stable_ranges(pap.coefficients(q17))
    frac = float(np.mean(np.isfinite(r.low[:, 0])))
    print(f"stable ranges of {n:,} random bicycles ({100 * frac:.1f} % self-stable somewhere)")
    print(f"{'method':<52} {'time (s)':>10} {'designs/s':>12} {'ratio':>8}")
    for label, t in (
        ("17-parameter closed form + stable_ranges (vector)", t17),
        ("benchmark params -> coefficients + stable_ranges", t25),
    ):
        print(f"{label:<52} {t:10.4f} {n / t:12.4g} {tloop * n / t:8.1f}")
    print(f"{'plain loop, one bicycle at a time (scaled)':<52} {tloop * n:10.4f} "
          f"{1 / tloop:12.4g} {1.0:8.1f}")  # fmt: skip


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
