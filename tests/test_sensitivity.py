"""Sensitivity of the stable range (Papadopoulos 1987, section IV (c)) and the optimiser.

Section IV, "Computer evaluation", program (c): "make a small change to each of the input
values in turn ... and note by how much the stable speed range is either widened or
narrowed", starting "with an initial file at the F1 level or the F2 level". The tables
are checked at the three levels: the 25 benchmark parameters, the 17 per-assembly
parameters and an F1 physical design.
"""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest

from tests.test_design import benchmark_f1
from whipple.design.optimise import DEFAULT_BOUNDS, optimise, search_self_stable
from whipple.design.parameterisation import benchmark_level, design_level, resolve
from whipple.design.sensitivity import range_ends, sensitivity, sensitivity_table, to_csv
from whipple.linear.parameters import PARAMETER_NAMES, load

LENGTHS = ("w", "c", "rR", "rF", "xB", "zB", "xH", "zH")
MASSES = ("mR", "mB", "mH", "mF")
ENDS = ("low", "high", "width")


def assemblies(name: str = "benchmark"):
    from whipple.design import assemblies as asm

    return asm.from_parameter_set(load(name))


def level17(name: str = "benchmark"):
    from whipple.design.parameterisation import assemblies_level

    return assemblies_level(assemblies(name))


def check_fd(table, rtol: float, floor: float = 1e-2) -> None:
    for r in table.rows:
        for a, b in ((r.d_low, r.fd_low), (r.d_high, r.fd_high), (r.d_width, r.fd_width)):
            if math.isnan(a) and math.isnan(b):  # no such end: neither is computed
                continue
            assert abs(a - b) <= rtol * max(abs(a), floor), (table.level, r.name, a, b)


@pytest.mark.parametrize("name", ["benchmark", "assignment"])
def test_analytic_derivatives_match_finite_differences(name):
    ends, rows = sensitivity(load(name))
    assert ends.low_test == "RH" and ends.high_test == "E"
    for r in rows:
        for a, b in ((r.d_low, r.fd_low), (r.d_high, r.fd_high), (r.d_width, r.fd_width)):
            assert abs(a - b) <= 2e-6 * max(abs(a), 1e-2), (r.name, a, b)


def test_17_level_derivatives_match_finite_differences_for_every_entry():
    # Chain rule: exact benchmark gradient x complex-step Jacobian of the 17 -> 25
    # conversion, against central differences of the range ends (relative step 1e-6).
    t = sensitivity_table(level17())
    assert t.level == "assemblies17" and t.jacobian.startswith("complex step")
    assert len(t.rows) == 18  # the 17 and g
    check_fd(t, 2e-6)
    assert t.ends.low == pytest.approx(4.29238253634111, rel=1e-12)


def test_f1_level_derivatives_match_finite_differences_for_every_entry():
    t = sensitivity_table(resolve("typical"))
    assert t.level == "design" and t.jacobian.startswith("central differences")
    assert len(t.rows) == 36  # the numeric entries of linear/data/typical_design.toml
    check_fd(t, 2e-5)


def test_width_is_high_minus_low_and_its_elasticity_uses_the_width():
    t = sensitivity_table(load("benchmark"))
    w = t.ends.high - t.ends.low
    for r in t.rows:
        assert r.d_width == pytest.approx(r.d_high - r.d_low, rel=1e-14, abs=1e-15)
        if r.value != 0:
            assert r.el_width == pytest.approx(r.value / w * r.d_width, rel=1e-14, abs=1e-15)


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


def _elasticities(rows, end: str) -> dict[str, float]:
    # A zero parameter has no elasticity; its term q dv/dq in the sums is 0.
    return {r.name: np.nan_to_num(getattr(r, f"el_{end}")) for r in rows}


def test_elasticities_obey_the_scaling_rules():
    # Appendix C: v^2 / (g L) fixed => d ln v / d ln g = 1/2; lengths x k (masses x k^3,
    # inertias x k^5) => v x sqrt(k), so by Euler's theorem on homogeneous functions
    # sum(el_length) + 3 sum(el_mass) + 5 sum(el_inertia) = 1/2; doubling densities
    # changes nothing => sum(el_mass) + sum(el_inertia) = 0. The width scales as the ends.
    _, rows = sensitivity(load("benchmark"))
    inertias = [k for k in PARAMETER_NAMES if k.startswith("I")]
    for end in ENDS:
        el = _elasticities(rows, end)
        assert el["g"] == pytest.approx(0.5, abs=1e-12)
        homog = sum(el[k] for k in LENGTHS) + 3 * sum(el[k] for k in MASSES)
        homog += 5 * sum(el[k] for k in inertias)
        assert homog == pytest.approx(0.5, abs=1e-10)
        assert sum(el[k] for k in MASSES) + sum(el[k] for k in inertias) == pytest.approx(
            0.0, abs=1e-10
        )


def _degrees(unit: str) -> tuple[int, int]:
    """(length-scaling degree, density-scaling degree) of a unit 'kg^a m^b'."""
    a = b = 0
    for part in unit.split():
        base, _, power = part.partition("^")
        n = int(power or 1)
        if base == "kg":
            a += n
        elif base == "m":
            b += n
        else:
            raise AssertionError(unit)
    return 3 * a + b, a


def test_17_level_scaling_rules_derived_from_the_units():
    # The 17 analogue: scaling lengths by k at fixed density scales a quantity of unit
    # kg^a m^b by k^(3a + b): masses (m_r, m_f) k^3, lengths (l, h, c_f, c_r) k,
    # inertias (R_yy ... F_zz) k^5, spins S = I_yy / r (kg m) k^4, lambda k^0; the range
    # ends scale by sqrt(k), so Euler's theorem gives
    #   sum(el_len) + 3 sum(el_mass) + 5 sum(el_inertia) + 4 (el_S_r + el_S_f) = 1/2,
    # and density x k (a = 1 each) changes nothing:
    #   sum(el_mass) + sum(el_inertia) + el_S_r + el_S_f = 0;  el_g = 1/2.
    t = sensitivity_table(level17())
    units = {r.name: r.unit for r in t.rows}
    assert units["S_r"] == "kg m" and units["R_yz"] == "kg m^2"
    for end in ENDS:
        el = _elasticities(t.rows, end)
        assert el["g"] == pytest.approx(0.5, abs=1e-12)
        deg = {k: _degrees(u) for k, u in units.items() if k not in ("g", "lambda")}
        length = sum(d[0] * el[k] for k, d in deg.items())
        density = sum(d[1] * el[k] for k, d in deg.items())
        assert length == pytest.approx(0.5, abs=1e-10), end
        assert density == pytest.approx(0.0, abs=1e-10), end
    # The rule itself, by scaling the 17 directly: lengths x 1.1 -> ends x sqrt(1.1).
    a = assemblies()
    k = 1.1
    fixed = ("g", "lambda")
    scaled = {n: v * k ** _degrees(units[n])[0] for n, v in a.values.items() if n not in fixed}
    # (unchecked: the [wheels] split is held, so the scaled wheels need not fit; the
    # linear equations depend on the 17 only)
    e0, e1 = t.ends, range_ends(level17().unchecked_values(scaled))
    assert e1.low == pytest.approx(e0.low * math.sqrt(k), rel=1e-12)
    assert e1.high == pytest.approx(e0.high * math.sqrt(k), rel=1e-12)


def test_17_spin_elasticities_equal_the_benchmark_spin_inertias():
    # S_f = I_Fyy / r_F with r_F fixed: d ln v / d ln S_f = d ln v / d ln I_Fyy exactly.
    bench = {r.name: r for r in sensitivity_table(load("benchmark")).rows}
    p17 = {r.name: r for r in sensitivity_table(level17()).rows}
    for s, i in (("S_f", "IFyy"), ("S_r", "IRyy"), ("g", "g")):
        for end in ENDS:
            a, b = getattr(p17[s], f"el_{end}"), getattr(bench[i], f"el_{end}")
            assert a == pytest.approx(b, rel=1e-9), (s, end)
    # Numbers (benchmark, rear spin and front spin): el_low, el_high, el_width.
    assert p17["S_f"].el_low == pytest.approx(-0.378, abs=5e-4)
    assert p17["S_f"].el_width == pytest.approx(-0.909, abs=5e-4)


def test_f1_scaling_rules_and_chain_against_hand_composition():
    # F1 typical design: every inertia is a mass times a squared length (radii of
    # gyration, tyre/rim/spoke/hub wheels, the posture model's cylinders, the bag as a
    # point), so multiplying every mass by k changes nothing: sum of the mass entries'
    # elasticities = 0; and el_g = 1/2. (No length rule: the posture model and the
    # wheel model hold fixed lengths, 0.15 m, 0.07 m, 0.03 m ...)
    t = sensitivity_table(resolve("typical"))
    for end in ENDS:
        el = _elasticities(t.rows, end)
        assert el["g"] == pytest.approx(0.5, abs=1e-7)
        masses = [r.name for r in t.rows if r.unit == "kg"]
        assert len(masses) == 12
        assert sum(el[k] for k in masses) == pytest.approx(0.0, abs=2e-6)
    # F1 of the benchmark (tests/test_design.py): its derivatives composed by hand from
    # the exact benchmark gradient. Wheelbase: only w moves. Front radius: r_F and the
    # trail c = (r_F sin(lam) - offset) / cos(lam), dc/dr_F = tan(lam). Head angle:
    # lam = pi/2 - head (rad), dc/dlam = (r_F - offset sin(lam)) / cos(lam)^2.
    f1 = {r.name: r for r in sensitivity_table(design_level(benchmark_f1())).rows}
    b = {r.name: r for r in sensitivity_table(load("benchmark")).rows}
    lam, rF = math.pi / 10, 0.35
    off = rF * math.sin(lam) - 0.08 * math.cos(lam)
    dc_dlam = (rF - off * math.sin(lam)) / math.cos(lam) ** 2
    for end in ("low", "high"):
        d = {k: getattr(b[k], f"d_{end}") for k in b}
        got = {k: getattr(f1[k], f"d_{end}") for k in f1}
        assert got["frame.wheelbase"] == pytest.approx(d["w"], rel=1e-7)
        assert got["wheels.front.radius"] == pytest.approx(
            d["rF"] + d["c"] * math.tan(lam), rel=1e-7
        )
        assert got["frame.head_angle"] == pytest.approx(
            -math.pi / 180 * (d["lambda"] + d["c"] * dc_dlam), rel=1e-7
        )
        assert got["frame.cm.h"] == pytest.approx(-d["zB"], rel=1e-7)  # height = -z
    # rider.mass = 0 (no rider) cannot be perturbed below zero: no derivatives, said so.
    assert f1["rider.mass"].note.startswith("not differentiable here")
    assert math.isnan(f1["rider.mass"].d_low)


def test_zero_parameter_has_no_elasticity_null_in_json_blank_in_csv():
    p = load("benchmark").replace(IBxz=0.0)
    t = sensitivity_table(p)
    row = next(r for r in t.rows if r.name == "IBxz")
    assert math.isnan(row.el_low) and math.isnan(row.el_high) and math.isnan(row.el_width)
    assert math.isfinite(row.d_low) and row.d_low == pytest.approx(row.fd_low, rel=1e-5)
    doc = json.loads(json.dumps(t.as_dict(), allow_nan=False))
    jrow = next(r for r in doc["rows"] if r["parameter"] == "IBxz")
    assert jrow["elasticity"] == {"low": None, "high": None, "width": None}
    assert jrow["per_unit"]["low"] == pytest.approx(row.d_low)
    rec = {r["parameter"]: r for r in csv.DictReader(io.StringIO(to_csv(t.rows)))}
    assert rec["IBxz"]["elasticity_low"] == "" and rec["IBxz"]["per_unit_dlow_dq"] != ""


def test_no_upper_end_gives_no_high_or_width_derivatives():
    t = sensitivity_table(load("benchmark_widened"))
    assert math.isinf(t.ends.high)
    d = t.as_dict()
    assert d["stable_range"]["high"] is None and d["stable_range"]["width"] is None
    assert all(r["per_unit"]["high"] is None and r["per_unit"]["width"] is None for r in d["rows"])
    check_fd(t, 1e-5)  # IHxz = -0.00756: a step of 8e-9 kg m^2 meets the roots' rounding


def test_level_benchmark_forces_the_26():
    lv = resolve("typical", "benchmark")
    assert lv.kind == "benchmark" and len(lv.values) == 26
    assert range_ends(lv.values).low == pytest.approx(sensitivity_table(lv).ends.low)
    assert benchmark_level(load("benchmark")).jacobian(("c",))[1] == "identity"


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
    with pytest.raises(ValueError, match=r"^bounds: variable 'c': given bounds .* exclude"):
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


def test_range_index_picks_each_stable_interval_and_rejects_a_missing_one():
    # two_stable_ranges: 3.277590-4.345530 and 6.410484-inf m/s (stable_ranges directly).
    from whipple.design.sensitivity import all_ranges
    from whipple.linear.polynomial import coefficients
    from whipple.linear.stability import stable_ranges

    lv = resolve("two_stable_ranges", None)
    b = lv.benchmark_values()
    r = stable_ranges(coefficients(b))
    got = all_ranges(b)
    assert [(e.low, e.high) for e in got] == [(float(r.low[i]), float(r.high[i])) for i in range(2)]
    assert range_ends(b, 1).low == pytest.approx(6.410484, abs=1e-6)
    assert math.isnan(range_ends(b, 2).low)
    t = sensitivity_table(lv, names=("w", "c", "mB"), range_index=1)
    assert t.ends == got[1] and t.ranges == got and t.range_index == 1
    check_fd(t, rtol=1e-4)
    with pytest.raises(ValueError, match="range_index"):
        sensitivity_table(lv, range_index=2)


def test_coincident_tests_finds_the_roots_at_an_end():
    # Benchmark (Meijaard 2007): weave end 4.292383 m/s is a root of RH only, capsize
    # end 6.024262 m/s of E only.
    from whipple.design.sensitivity import coincident_tests

    b = load("benchmark").values
    e = range_ends(b)
    assert coincident_tests(b, e.low) == ("RH",)
    assert coincident_tests(b, e.high) == ("E",)
    assert coincident_tests(b, 5.0) == ()
    assert sensitivity_table(load("benchmark")).kinks == {}


def test_negligible_marks_rounding_noise_relative_to_the_column():
    # Effect |d| |q| (1 unit when q = 0) below NOISE_RTOL (1e-12) of the column's largest.
    from whipple.design.sensitivity import NOISE_RTOL, SensitivityRow, negligible

    nan = math.nan

    def row(name, value, d_low, d_high=nan):
        return SensitivityRow(name, "m", value, d_low, d_high, d_low, d_high, nan, nan)

    rows = [
        row("a", 2.0, 5.0, 1.0),  # effects 10 m/s, 2 m/s: the largest of each column
        row("b", 0.0, 8.3e-18, 1e-11),  # q = 0: effects 8.3e-18 (noise), 1e-11 (kept)
        row("c", 1e-3, 1e-9, -0.0),  # effect 1e-12 m/s = 1e-13 of 10 m/s: noise
        row("d", 0.5, 2e-11),  # effect 1e-11 = 1e-12 of 10: not below the threshold
    ]
    assert NOISE_RTOL == 1e-12
    marks = negligible(rows)
    assert marks[0] == frozenset()
    assert marks[1] == {"d_low"}
    assert marks[2] == {"d_low", "d_high"}
    assert marks[3] == frozenset()
    # Nothing but zeros in a column: nothing marked (the zeros print as 0 anyway).
    assert negligible([row("z", 1.0, 0.0)]) == [frozenset()]
