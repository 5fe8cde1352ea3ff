"""Exact stable speed range (Routh-Hurwitz) against Meijaard 2007 and eigenvalue signs."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from whipple.linear.eigen import eigenvalues, quartic_roots
from whipple.linear.parameters import load
from whipple.linear.polynomial import coefficients
from whipple.linear.stability import TESTS, stable_ranges, summary


def test_benchmark_critical_speeds(meijaard2007):
    # Meijaard et al. 2007, section 5: v_w = 4.29238253634111, v_c = 6.02426201538837,
    # v_d = 0.68428307889246 m/s.
    s = summary(load("benchmark"))
    ref = meijaard2007["speeds"]
    assert abs(s.weave_speed - ref["weave"]) < 1e-10
    assert abs(s.capsize_speed - ref["capsize"]) < 1e-10
    assert abs(s.bifurcation_speed - ref["bifurcation"]) < 1e-10
    assert s.stable_range == (s.weave_speed, s.capsize_speed)
    assert s.limiting_tests == [("RH", "E")]


def test_weave_frequency_at_weave_speed(meijaard2007):
    # Meijaard et al. 2007: weave frequency 3.43503384866144 rad/s at v_w.
    s = summary(load("benchmark"))
    lam = eigenvalues(load("benchmark"), s.weave_speed)[0, 0]
    assert abs(lam.real) < 1e-12
    assert abs(lam.imag - meijaard2007["speeds"]["weave_frequency_at_weave_speed"]) < 1e-10


def test_coefficients_are_those_of_the_determinant():
    # det(M s^2 + v C1 s + g K0 + v^2 K2) expanded numerically at random (s, v).
    from whipple.linear.canonical import canonical

    p = load("benchmark")
    m = canonical(p)
    c = coefficients(p)
    rng = np.random.default_rng(3)
    for s, v in rng.uniform(-5, 5, (10, 2)):
        det = np.linalg.det(m.M * s * s + v * m.C1 * s + m.g * m.K0 + v * v * m.K2)
        assert np.polyval(c.quartic(v), s) == pytest.approx(det, rel=1e-12, abs=1e-9)


def test_assignment_stable_range_three_digits():
    # Assignment task (c): bounds with at least 3 significant digits, confirmed by signs.
    p = load("assignment")
    s = summary(p)
    lo, hi = s.stable_range
    for v, stable in ((lo - 1e-6, False), (lo + 1e-6, True), (hi - 1e-6, True), (hi + 1e-6, False)):
        assert np.all(eigenvalues(p, v).real < 0) == stable
    assert (round(lo, 2), round(hi, 2)) == (4.30, 6.06)


def _random_bikes(n, seed, spread):
    rng = np.random.default_rng(seed)
    base = load("benchmark").values
    return {k: v * rng.uniform(1 - spread, 1 + spread, n) for k, v in base.items()}


def test_ranges_agree_with_eigenvalue_signs_on_a_sweep():
    bikes = _random_bikes(1000, 11, 0.4)
    r = stable_ranges(bikes)
    v = np.linspace(0.05, 25.0, 300)
    lam = quartic_roots(coefficients(bikes).quartic(v[:, None]))
    stable = np.all(lam.real < 0, axis=-1)
    inside = np.zeros_like(stable)
    for j in range(r.low.shape[-1]):
        inside |= (v[:, None] > r.low[:, j]) & (v[:, None] < r.high[:, j])
    # Points within 1e-9 of an end can go either way by rounding; none here.
    assert np.array_equal(stable, inside)
    assert 0 < np.mean(r.count > 0) < 1  # both stable and never-stable bicycles occur


def test_empty_range_negative_trail():
    s = summary(load("benchmark").replace(c=-0.08))
    assert s.stable_range is None and s.stable_ranges == []
    assert not np.any(
        np.all(
            eigenvalues(load("benchmark").replace(c=-0.08), np.linspace(0, 50, 1001)).real < 0,
            axis=1,
        )
    )


def test_range_without_upper_end():
    # Benchmark coefficients with e2 made positive: E never vanishes, stable above v_w.
    c = coefficients(load("benchmark"))
    c2 = dataclasses.replace(c, e2=np.float64(10.0))
    r = stable_ranges(c2)
    assert np.isinf(r.high[0]) and r.high_test[0] == -1 and TESTS[r.low_test[0]] == "RH"
    lo = r.low[0]
    from whipple.linear.stability import _tests_at

    assert np.all(_tests_at(c2, np.array([lo * lo * 1.01, 1e4, 1e8])) > 0)
    assert np.all(_tests_at(c2, np.array([lo * lo * 0.99]))[4] < 0)


def test_vmax_caps_the_range():
    r = stable_ranges(load("benchmark"), vmax=5.0)
    assert r.high[0] == 5.0 and r.high_test[0] == -1


def test_limiting_test_names_and_json_contract():
    d = summary(load("benchmark")).as_dict()
    assert set(d) >= {"stable_range", "weave_speed", "capsize_speed"}
    assert d["limiting_tests"] == [["RH", "E"]]
    assert TESTS == ("B", "C", "D", "E", "RH")


def test_r_zero_with_two_real_roots_is_no_weave_speed():
    # tests/data/variant_real_r0.toml: R = 0 at 1.83 and 2.63 m/s where two real roots
    # are s and -s (their sum vanishes, no oscillation crosses the imaginary axis): both
    # stay in rh_zero_speeds, neither is the weave speed; the bicycle is nowhere stable.
    import warnings

    from whipple.linear.eigen import eigenvalues
    from whipple.linear.parameters import InertiaWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        p = load(Path(__file__).parent / "data" / "variant_real_r0.toml")
    s = summary(p)
    assert len(s.rh_zero_speeds) == 2 and s.weave_speed is None and s.stable_ranges == []
    assert s.weave_stabilising_speeds == [] and s.oscillation_destabilising_speeds == []
    for v in s.rh_zero_speeds:
        lam = eigenvalues(p, v)[0]
        assert np.all(lam.imag == 0)
        i, j = np.triu_indices(4, 1)
        assert np.min(np.abs(lam[i] + lam[j])) < 1e-9  # a pair s, -s


# --- the general range finder (tests as polynomials in V) -----------------------------

TWO_RANGES = "two_stable_ranges"  # built-in: linear/data/designs/two_stable_ranges.toml


def _check_same(c, tol=1e-12):
    from whipple.linear.stability import general_ranges

    r = stable_ranges(c)
    g = general_ranges(c)
    n = int(r.count)
    assert len(g) == n
    for j, (lo, hi, lt, ht) in enumerate(g):
        assert abs(lo - r.low[j]) <= tol * max(lo, 1e-300)
        assert (np.isinf(hi) and np.isinf(r.high[j])) or abs(hi - r.high[j]) <= tol * hi
        assert lt == (TESTS[r.low_test[j]] if r.low_test[j] >= 0 else None)
        assert ht == (TESTS[r.high_test[j]] if r.high_test[j] >= 0 else None)
    return n


def test_general_ranges_reproduce_stable_ranges():
    # Without devices the polynomial-in-V finder gives the closed-form u = V^2 ranges to
    # 1e-12 (measured 5.6e-16 on 2000 random bicycles), with the same limiting tests.
    for name in ("benchmark", "assignment"):
        assert _check_same(coefficients(load(name))) == 1
    assert _check_same(coefficients(load(TWO_RANGES))) == 2
    bikes = _random_bikes(300, 11, 0.4)
    c = coefficients(bikes)
    from whipple.linear.stability import _field_at

    counts = [_check_same(_field_at(c, (i,))) for i in range(300)]
    assert 0 in counts and 1 in counts
    # Unbounded range (e2 > 0) and vmax.
    c2 = dataclasses.replace(coefficients(load("benchmark")), e2=np.float64(10.0))
    assert _check_same(c2) == 1


def test_hurwitz_polynomial_is_v2_times_r():
    from whipple.linear.stability import hurwitz_polynomials

    c = coefficients(load("benchmark"))
    h = hurwitz_polynomials(c)["RH"]
    r0, r1, r2 = c.hurwitz_poly()
    assert np.allclose(h, [0, 0, r0, 0, r1, 0, r2], rtol=1e-13, atol=0)


def test_two_stable_ranges_name_their_tests_per_range():
    # Appendix C footnote: "Theoretically it appears that two stable speed ranges might be
    # possible." linear/data/designs/two_stable_ranges.toml (a valid benchmark-form bicycle with a
    # forward-tilted steer axis): 3.27759-4.34553 m/s (E = 0 to RH = 0) and from
    # 6.41048 m/s (RH = 0) up; every end confirmed by LAPACK eigenvalues and bisection.
    from scipy.optimize import brentq

    from whipple.design.steer_devices import state_matrix

    p = load(TWO_RANGES)
    s = summary(p)
    assert s.limiting_tests == [("E", "RH"), ("RH", None)]
    (a, b), (c, d) = s.stable_ranges
    assert d is None
    assert (a, b, c) == pytest.approx((3.27759, 4.34553, 6.41048), abs=1e-5)

    def max_re(v):
        return float(np.max(np.linalg.eigvals(state_matrix(p, v)).real))

    for end, (x0, x1) in ((a, (3.0, 3.5)), (b, (4.0, 4.6)), (c, (6.0, 7.0))):
        assert end == pytest.approx(brentq(max_re, x0, x1, xtol=1e-14), rel=1e-9)
    assert max_re(3.8) < 0 < max_re(5.0) and max_re(50.0) < 0


def test_gyro_free_benchmark_range_beyond_physical_limit():
    # The benchmark with IRyy = IFyy = 1e-12 kg m^2 is stable only at 1.438e6-3.327e6 m/s:
    # flagged as beyond PHYSICAL_SPEED_LIMIT = 100 m/s; the benchmark itself is not. The
    # upper end is e2's cancellation-free value (issue 27; 3.3288e6 from the matrices'
    # mixed determinant before), equal to design.steady's closed form.
    from whipple.linear.stability import PHYSICAL_SPEED_LIMIT

    s = summary(load("benchmark").replace(IRyy=1e-12, IFyy=1e-12))
    ((lo, hi),) = s.stable_ranges
    assert lo == pytest.approx(1.4384e6, rel=1e-4) and hi == pytest.approx(3.32720e6, rel=1e-5)
    assert PHYSICAL_SPEED_LIMIT == 100.0
    assert s.beyond_physical_limit and s.as_dict()["ranges"][0]["beyond_physical_limit"]
    assert not summary(load("benchmark")).beyond_physical_limit


def test_crossing_names_what_happens_at_a_zero():
    # Papadopoulos 1987 section III: where RH = 0 the quartic is (s^2 + D/B)(A s^2 + B s
    # + E B/D), a pair on the imaginary axis when D/B > 0 and real roots s, -s when
    # D/B < 0. Checked by LAPACK eigenvalues (np.linalg.eigvals of the state matrix):
    # benchmark at its weave speed 4.292383 m/s has a pair with |Re| < 1e-9 and
    # Im = 3.4 1/s; variant_real_r0 at its R = 0 speeds (1.83, 2.63 m/s) has only real
    # roots, two summing to zero (test above).
    import warnings

    from whipple.design import steer_devices as sd
    from whipple.linear.parameters import InertiaWarning
    from whipple.linear.stability import CROSSINGS, crossing

    p = load("benchmark")
    s = summary(p)
    c = coefficients(p)
    v = s.weave_speed
    lam = np.linalg.eigvals(sd.state_matrix(p, v, sd.SteerDevices()))
    pair = lam[np.abs(lam.real) < 1e-9]
    assert pair.size == 2 and 3.0 < abs(pair[0].imag) < 4.0
    assert crossing(c, v, "RH", True) == "weave_stabilising"
    assert crossing(c, v, "RH", False) == "oscillation_destabilising"
    assert crossing(c, s.capsize_speed, "E", False) == "capsize"
    assert crossing(c, s.capsize_speed, "E", True) == "real_root_stabilising"
    assert crossing(c, 1.0, None, True) is None
    assert s.end_crossings == [("weave_stabilising", "capsize")]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        q = load(Path(__file__).parent / "data" / "variant_real_r0.toml")
    sq = summary(q)
    for vq in sq.rh_zero_speeds:
        assert crossing(coefficients(q), vq, "RH", True) == "real_pair"
    assert set(CROSSINGS) >= {"weave_stabilising", "real_pair", "capsize"}


def test_speed_keys_are_named_for_what_they_hold(capsys):
    # Issue 26 item 16. two_stable_ranges (linear/data/designs/two_stable_ranges.toml),
    # eigenvalues from linear.eigen: the complex pair has a negative real part at every
    # speed in (0, 4.3455) m/s (-0.606 at 0.5, -1.730 at 2, -0.010 at 4 m/s; 0 at v = 0),
    # but a real root is positive up to 3.2776 m/s (E < 0); R turns negative at 4.3455
    # (the pair destabilises: +0.001 at 4.4 m/s) and positive again at 6.4105 m/s (the
    # weave speed: the lowest speed where the pair becomes stable with rising speed).
    # The old keys weave_speeds / capsize_speeds held every zero of R / E and are gone.
    import json

    from tests.cli_helpers import run

    code, out, err = run(capsys, "stability", "--bike", "two_stable_ranges", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert "weave_speeds" not in d and "capsize_speeds" not in d
    assert d["rh_zero_speeds"] == pytest.approx([4.345530, 6.410484], abs=1e-6)
    assert d["oscillation_destabilising_speeds"] == pytest.approx([4.345530], abs=1e-6)
    assert d["weave_stabilising_speeds"] == pytest.approx([6.410484], abs=1e-6)
    assert d["weave_speed"] == d["weave_stabilising_speeds"][0]
    assert d["e_zero_speeds"] == pytest.approx([3.277590], abs=1e-6)
    assert d["capsize_destabilising_speeds"] == [] and d["capsize_speed"] is None
    lam = eigenvalues(load("two_stable_ranges"), np.array([0.5, 2.0, 4.0, 4.4]))[:, 0]
    assert np.all(lam[:3].real < 0) and lam[3].real > 0 and np.all(lam.imag != 0)
    # With a steer damper of 2 N m s/rad (design.steer_devices, eigenvalues of the
    # 4x4 state matrix): the pair exists below the bifurcation at 0.1674 m/s, real roots
    # between, a pair again from 3.5169 m/s, unstable, which R = 0 stabilises at 4.8873
    # m/s (the weave speed); R = 0 at 0.5087 m/s is two real roots s, -s (no crossing).
    code, out, err = run(
        capsys, "stability", "--bike", "two_stable_ranges", "--steer-damper", "2", "--json"
    )
    assert code == 0, err
    d = json.loads(out)
    assert "weave_speeds" not in d and "capsize_speeds" not in d
    assert d["rh_zero_speeds"] == pytest.approx([0.508670, 4.887294], abs=1e-6)
    assert d["weave_stabilising_speeds"] == pytest.approx([4.887294], abs=1e-6)
    assert d["oscillation_destabilising_speeds"] == []
    assert d["bifurcation_speeds"] == pytest.approx([0.167431, 3.516883], abs=1e-6)
    assert d["stable_ranges"] == [[d["weave_speed"], None]]
    # The "with --steer-damper 2 it starts at 0.032": the benchmark with that
    # damper. R = 0 at 0.032185 m/s where two real roots are s and -s (+-3.1319 1/s; no
    # oscillation crosses), and at 4.514848 m/s, the weave speed.
    from whipple.design import steer_devices as sd

    code, out, err = run(
        capsys, "stability", "--bike", "benchmark", "--steer-damper", "2", "--json"
    )
    assert code == 0, err
    d = json.loads(out)
    assert "weave_speeds" not in d and "capsize_speeds" not in d
    assert d["rh_zero_speeds"] == pytest.approx([0.032185, 4.514848], abs=1e-6)
    assert d["weave_stabilising_speeds"] == pytest.approx([4.514848], abs=1e-6)
    assert d["oscillation_destabilising_speeds"] == []
    assert d["weave_speed"] == d["stable_range"][0]
    lam = np.sort(sd.eigenvalues(load("benchmark"), d["rh_zero_speeds"][0],
                                 sd.SteerDevices(damper=2.0)).ravel())  # fmt: skip
    assert np.all(lam.imag == 0) and abs(lam[1].real + lam[3].real) < 1e-6
    s = summary(load("two_stable_ranges"))
    assert not hasattr(s, "weave_speeds") and not hasattr(s, "capsize_speeds")
