"""Cost of the uncertainty of one measured bicycle; prints one table.

Run with ``python benchmarks/bench_uncertainty.py [N]`` (default N = 100,000 draws) from
the repository root. Rows:

* ``uncertainty(p, samples=N)``: everything (first order, N Monte Carlo draws with their
  stable ranges and P(stable) at 101 speeds, eigenvalue bands from 500 draws);
* the Monte Carlo core alone: the N draws, their coefficients and stable ranges;
* baseline: a plain Python loop, one bicycle per iteration through
  :func:`linear.stability.stable_ranges` (timed on 2,000 draws, scaled to N).

Bicycle: Browser (BicycleParameters 1.5.2, 26 uncertain parameters). Times are the best
of three repeats (``time.perf_counter``).
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

from timing import best_of

from whipple.design.uncertainty import critical_speeds, draw, uncertainty
from whipple.linear.bicycleparameters import read
from whipple.linear.polynomial import coefficients
from whipple.linear.stability import stable_ranges

DATA = Path(__file__).resolve().parent.parent / "tests" / "data" / "bicycleparameters"


def main(n: int = 100_000) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = read(DATA / "BrowserBenchmark.txt")
    uncertainty(p, samples=1000)  # warm up
    t_all = best_of(lambda: uncertainty(p, samples=n, seed=0), repeat=3)
    t_core = best_of(lambda: critical_speeds(coefficients(draw(p, n, seed=0))), repeat=3)
    m = 2000
    x = draw(p, m, seed=0)
    rows = [{k: float(a[i]) for k, a in x.items()} for i in range(m)]
    t0 = time.perf_counter()
    for r in rows:
        stable_ranges(coefficients(r))
    t_loop = (time.perf_counter() - t0) * n / m
    print(f"uncertainty of {p.name}, {n} draws")
    print(f"{'what':<44} {'time (s)':>10} {'draws/s':>12} {'vs loop':>8}")
    for what, t in (
        ("uncertainty() (all of it)", t_all),
        ("draws + coefficients + stable ranges", t_core),
        ("Python loop of stable_ranges (scaled)", t_loop),
    ):
        print(f"{what:<44} {t:10.3f} {n / t:12.0f} {t_loop / t:7.0f}x")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
