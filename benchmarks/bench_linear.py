"""Benchmarks of the linear theory; prints one table.

Run with ``make bench`` (or ``python benchmarks/bench_linear.py``). Each row times
this project's way and a baseline doing the same work in the same process:

* sweep: eigenvalues of the benchmark at 10^5 speeds, against BicycleParameters'
  ``Meijaard2007Model.calc_eigen`` (timed on 2,000 speeds and scaled per speed) and
  against batched ``numpy.linalg.eigvals`` of the 4x4 state matrices;
* stable range of one bicycle (exact Routh-Hurwitz) against an eigenvalue grid of
  1,000 speeds refined by ``brentq`` on the largest real part (the usual way);
* stable ranges of 10^4 random bicycles at once against a Python loop over them.

Times are the best of several repeats (``time.perf_counter``).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq
from timing import best_of

from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import load
from whipple.linear.stability import stable_ranges
from whipple.linear.statespace import state_matrices


def _bp_model():
    try:
        from bicycleparameters.models import Meijaard2007Model
        from bicycleparameters.parameter_sets import Meijaard2007ParameterSet
    except ImportError:
        return None
    values = load("benchmark").as_dict()
    values["lam"] = values.pop("lambda")
    values["v"] = 5.0
    return Meijaard2007Model(Meijaard2007ParameterSet(values, True))


def grid_stable_range(p, vmax: float = 10.0, n: int = 1000) -> tuple[float, float]:
    """Baseline: eigenvalue grid plus brentq on the largest real part."""

    def growth(v: float | np.ndarray) -> np.ndarray:
        a, _ = state_matrices(p, v)
        return np.max(np.linalg.eigvals(a).real, axis=-1)

    v = np.linspace(vmax / n, vmax, n)
    g = growth(v)
    idx = np.nonzero(np.diff(np.sign(g)))[0]
    roots = [brentq(lambda x: float(growth(x)), v[i], v[i + 1], xtol=1e-12) for i in idx]
    return roots[0], roots[1]


def main() -> None:
    p = load("benchmark")
    rows: list[tuple[str, float, str, float]] = []

    speeds = np.linspace(0.0, 10.0, 100_000)
    ours = best_of(lambda: eigenvalues(p, speeds))
    a_all, _ = state_matrices(p, speeds)
    lapack = best_of(lambda: np.linalg.eigvals(a_all), repeat=3)
    rows.append(("sweep 10^5 speeds", ours, "numpy.linalg.eigvals (batched)", lapack))
    model = _bp_model()
    if model is not None:
        sub = np.linspace(0.0, 10.0, 2000)
        bp = best_of(lambda: model.calc_eigen(v=sub), repeat=3) * speeds.size / sub.size
        rows.append(("sweep 10^5 speeds", ours, "BicycleParameters calc_eigen", bp))
    else:
        rows.append(("sweep 10^5 speeds", ours, "BicycleParameters (not installed)", np.nan))

    one = best_of(lambda: stable_ranges(p), repeat=50)
    grid = best_of(lambda: grid_stable_range(p), repeat=3)
    rows.append(("stable range, 1 bicycle", one, "eig grid 1000 + brentq", grid))

    rng = np.random.default_rng(0)
    n = 10_000
    bikes = {k: v * rng.uniform(0.7, 1.3, n) for k, v in p.values.items()}
    batch = best_of(lambda: stable_ranges(bikes), repeat=5)
    m = 500
    singles = [{k: float(v[i]) for k, v in bikes.items()} for i in range(m)]
    loop = best_of(lambda: [stable_ranges(b) for b in singles], repeat=2) * n / m
    rows.append(("stable ranges, 10^4 bicycles", batch, "Python loop of the same", loop))

    head = f"{'work':<30} {'whipple-rig':>12} {'baseline':<36} {'baseline':>12} {'ratio':>8}"
    print(head)
    print("-" * len(head))
    for work, t_ours, base, t_base in rows:
        ratio = t_base / t_ours if np.isfinite(t_base) else np.nan
        print(
            f"{work:<30} {t_ours * 1e3:>9.3f} ms {base:<36} {t_base * 1e3:>9.2f} ms {ratio:>7.1f}x"
        )
    print("targets: sweep < 50 ms, one stable range < 1 ms, sweep >= 50x BicycleParameters")


if __name__ == "__main__":
    main()
