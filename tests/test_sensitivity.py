"""Sensitivity of the stable range (Papadopoulos 1987, section IV (c)) and the optimiser."""

from __future__ import annotations

import numpy as np
import pytest

from whipple.linear.optimise import DEFAULT_BOUNDS, optimise, search_self_stable
from whipple.linear.parameters import PARAMETER_NAMES, load
from whipple.linear.sensitivity import range_ends, sensitivity

LENGTHS = ("w", "c", "rR", "rF", "xB", "zB", "xH", "zH")
MASSES = ("mR", "mB", "mH", "mF")


@pytest.mark.parametrize("name", ["benchmark", "assignment"])
def test_analytic_derivatives_match_finite_differences(name):
    ends, rows = sensitivity(load(name))
    assert ends.low_test == "RH" and ends.high_test == "E"
    for r in rows:
        for a, b in ((r.d_low, r.fd_low), (r.d_high, r.fd_high)):
            assert abs(a - b) <= 2e-6 * max(abs(a), 1e-2), (r.name, a, b)


def test_benchmark_sensitivity_numbers():
    # Implicit differentiation of R(u) = 0 (weave, 4.2924 m/s) and E(u) = 0 (capsize,
    # 6.0243 m/s), Meijaard 2007 benchmark. The capsize end depends on no inertia but
    # the wheels' spin (E holds only masses, geometry and H).
    ends, rows = sensitivity(load("benchmark"))
    by = {r.name: r for r in rows}
    assert ends.low == pytest.approx(4.29238253634111, rel=1e-12)
    assert by["c"].d_low == pytest.approx(11.48, rel=1e-3)
    assert by["c"].d_high == pytest.approx(28.889, rel=1e-4)
    for k in ("IBxx", "IBzz", "IBxz", "IHxx", "IHzz", "IHxz", "IRxx", "IFxx"):
        assert by[k].d_high == 0.0
    for k in ("IByy", "IHyy"):  # never enter the linear equations
        assert by[k].d_low == 0.0 and by[k].d_high == 0.0


def test_elasticities_obey_the_scaling_rules():
    # Appendix C: v^2 / (g L) fixed => d ln v / d ln g = 1/2; lengths x k (masses x k^3,
    # inertias x k^5) => v x sqrt(k), so by Euler's theorem on homogeneous functions
    # sum(el_length) + 3 sum(el_mass) + 5 sum(el_inertia) = 1/2; doubling densities
    # changes nothing => sum(el_mass) + sum(el_inertia) = 0.
    _, rows = sensitivity(load("benchmark"))
    by = {r.name: r for r in rows}
    inertias = [k for k in PARAMETER_NAMES if k.startswith("I")]
    for end in ("el_low", "el_high"):
        el = {k: getattr(by[k], end) for k in by}
        assert el["g"] == pytest.approx(0.5, abs=1e-12)
        homog = sum(el[k] for k in LENGTHS) + 3 * sum(el[k] for k in MASSES)
        homog += 5 * sum(el[k] for k in inertias)
        assert homog == pytest.approx(0.5, abs=1e-10)
        assert sum(el[k] for k in MASSES) + sum(el[k] for k in inertias) == pytest.approx(
            0.0, abs=1e-10
        )


def test_optimiser_widens_the_benchmark_range_within_bounds():
    res = optimise(load("benchmark"), "widen", steps=15)
    first, best = res.steps[0], range_ends(res.best)
    assert first.low == pytest.approx(4.29238253634111, rel=1e-12)
    assert min(best.high, 10.0) - best.low > first.high - first.low + 1.0
    for s in res.steps:
        for k, (lo, hi) in DEFAULT_BOUNDS.items():
            assert lo - 1e-12 <= s.values[k] <= hi + 1e-12
    assert len(res.steps) >= 5


def test_optimiser_lowers_the_weave_speed():
    res = optimise(load("benchmark"), "lower-weave", steps=10)
    best = range_ends(res.best)
    assert best.low < 4.29238253634111 - 0.5
    assert best.high - best.low >= 0.45  # soft (quadratic-penalty) constraint of 0.5 m/s


def test_optimiser_rejects_bad_options():
    with pytest.raises(ValueError, match=r"^objective:"):
        optimise(load("benchmark"), "faster")
    with pytest.raises(ValueError, match=r"^steps:"):
        optimise(load("benchmark"), steps=0)
    with pytest.raises(ValueError, match=r"^bounds:"):
        optimise(load("benchmark"), bounds={"c": (0.1, 0.2)})


def test_search_finds_negative_trail_self_stable_design():
    # Section IV: "stability is possible for ... a negative-trail bicycle" (S. Hand).
    p = load("benchmark").replace(c=-0.04)
    assert not np.isfinite(range_ends(p).low)
    bounds = {"lambda": (-0.4, 0.5), "xH": (0.7, 1.4), "zH": (-1.3, -0.2), "mH": (0.5, 10.0)}
    best, margin = search_self_stable(p, bounds, maxiter=250, starts=1)
    assert margin < 0
    assert best["c"] == -0.04
    assert np.isfinite(range_ends(best).low)
