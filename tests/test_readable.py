"""Readability of ``whipple stability`` and ``whipple design coefficients`` output.

One "no upper limit" marker (``null`` in JSON, ``∞`` in text; never inf, None, nan or
"no upper end"); the report's RH (section III) with R named as its scaled variant; the
sign table and exact sign changes; the physical speed limit. The quantities are checked
against a numeric determinant of ``M s^2 + v C1 s + g K0 + v^2 K2`` (Vandermonde solve),
independent of the closed forms.
"""

from __future__ import annotations

import itertools
import json
import re
from pathlib import Path

import numpy as np
import pytest

from tests.cli_helpers import run, strict_json
from whipple.design import papadopoulos as pap
from whipple.linear.canonical import canonical
from whipple.linear.parameters import load, to_toml

DATA = Path(__file__).parent / "data"
TWO = "two_stable_ranges"  # built-in: linear/data/designs/two_stable_ranges.toml
GYRO_FREE_STABLE = "gyro_free_stable"  # built-in: linear/data/designs/gyro_free_stable.toml
FORBIDDEN = re.compile(r"\binf\b|\bInfinity\b|\bNone\b|\bnan\b|\bNaN\b|no upper end")


def det_tests(p, v: float) -> dict[str, float]:
    """A ... E and RH at speed v from det(P(s)) at five s."""
    m = canonical(p)
    s = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
    det = [np.linalg.det(m.M * x * x + v * m.C1 * x + m.g * m.K0 + v * v * m.K2) for x in s]
    a, b, c, d, e = np.linalg.solve(np.vander(s, 5), det)
    return {"A": a, "B": b, "C": c, "D": d, "E": e, "RH": c - a * d / b - e * b / d}


@pytest.fixture
def gyro_free(tmp_path) -> str:
    f = tmp_path / "gyro_free.toml"
    f.write_text(to_toml(load("benchmark").replace(IRyy=1e-12, IFyy=1e-12)))
    return str(f)


@pytest.fixture
def skate17(tmp_path) -> str:
    from tests.test_papadopoulos import skate_values

    f = tmp_path / "skate_p17.toml"
    f.write_text(pap.to_toml(pap.Papadopoulos17(pap.validate(skate_values()), name="skate")))
    return str(f)


def test_no_upper_limit_is_null_and_infinity_sign_everywhere(capsys, gyro_free, skate17):
    unbounded = {GYRO_FREE_STABLE, skate17}
    for bike in ("benchmark", "assignment", TWO, GYRO_FREE_STABLE, gyro_free, skate17):
        code, out, err = run(capsys, "design", "coefficients", "--bike", bike, "--out", "-")
        assert code == 0
        rep = strict_json(out)
        assert not FORBIDDEN.search(err), (bike, FORBIDDEN.search(err))
        highs = [r[1] for r in rep["stable_ranges"]]
        assert (None in highs) == (bike in unbounded or bike == TWO)
        assert ("to ∞" in err) == (None in highs)
        if bike == skate17:
            continue  # a 17-parameter file: design coefficients only
        code, out, err = run(capsys, "stability", "--bike", bike)
        assert code == 0 and not FORBIDDEN.search(out), (bike, FORBIDDEN.search(out))
        assert ("to ∞" in out) == (None in highs)
        code, out, _ = run(capsys, "stability", "--bike", bike, "--json")
        d = strict_json(out)
        got = [r[1] for r in d["stable_ranges"]]
        assert [x is None for x in got] == [x is None for x in highs]
        assert [x for x in got if x] == pytest.approx([x for x in highs if x], rel=1e-3)


def test_two_stable_ranges_name_their_tests_per_range(capsys):
    # Appendix C footnote ("two stable speed ranges might be possible"); the ends are
    # confirmed by LAPACK in tests/test_stability.py.
    _, out, _ = run(capsys, "stability", "--bike", TWO)
    assert "self-stable range: 3.277590 m/s (limited by E = 0) to 4.345530 m/s " \
           "(limited by RH = 0)" in out  # fmt: skip
    assert "self-stable range: 6.410484 m/s (limited by RH = 0) to ∞" in out
    _, out, err = run(capsys, "design", "coefficients", "--bike", TWO, "--out", "-")
    rep = strict_json(out)
    assert rep["limiting_tests"] == [["E", "RH"], ["RH", None]]
    assert [(r["low_test"], r["high_test"]) for r in rep["ranges"]] == [("E", "RH"), ("RH", None)]
    assert "stable range: 3.277590 m/s (E = 0) to 4.345530 m/s (RH = 0)" in err
    assert "stable range: 6.410484 m/s (RH = 0) to ∞" in err


def test_rh_is_the_reports_quantity_and_r_is_named_as_scaled(capsys):
    # Section III: RH = C - A D/B - E B/D; R = (BCD - AD^2 - B^2E)/V^2 = RH B D / V^2.
    _, out, err = run(capsys, "design", "coefficients", "--bike", "benchmark", "--out", "-",
                      "--speeds", "3,4.29238253634111,5")  # fmt: skip
    rep = strict_json(out)
    assert "scaled variant" in rep["hurwitz_names"]["R"]
    assert rep["hurwitz_names"]["RH"].startswith("RH = C - A D/B - E B/D")
    p = load("benchmark")
    for row in rep["table"]:
        ref = det_tests(p, row["V"])
        for k in ("A", "B", "C", "D", "E", "RH"):
            assert row[k] == pytest.approx(ref[k], rel=1e-9, abs=1e-7 * abs(ref["C"])), k
        scaled = row["RH"] * row["B"] * row["D"] / row["V"] ** 2
        assert row["R"] == pytest.approx(scaled, rel=1e-12, abs=1e-8 * abs(row["B"] * row["D"]))
    assert abs(rep["table"][1]["RH"]) < 1e-9 * abs(rep["table"][1]["C"])  # the weave speed
    assert "RH = C - A D/B - E B/D" in err and "a scaled RH" in err


def test_sign_table_marks_each_change_and_exact_changes_are_zeros(capsys):
    _, out, err = run(capsys, "design", "coefficients", "--bike", "benchmark", "--out", "-")
    rep = strict_json(out)
    speeds = [row["V"] for row in rep["table"]]
    assert speeds == pytest.approx(np.linspace(0.5, 12.0, 24).tolist(), rel=1e-15)  # default
    p = load("benchmark")
    lines = [ln for ln in err.splitlines() if re.match(r"^\s+\d+\.\d{4}  ", ln)]
    assert len(lines) == 24
    prev = None
    for row, line in zip(rep["table"], lines, strict=True):
        ref = det_tests(p, row["V"])
        signs = {k: "+" if ref[k] > 0 else "-" for k in ref}
        assert row["signs"] == signs
        cells = line.split()[1:7]
        for k, cell in zip(("A", "B", "C", "D", "E", "RH"), cells, strict=True):
            assert cell[0] == signs[k]
            assert cell.endswith("*") == (prev is not None and prev[k] != signs[k]), (line, k)
        assert row["stable"] == all(x == "+" for x in signs.values())
        prev = signs
    # The benchmark's exact changes: D at 2.7608, C at 3.3914, RH at 4.2924 (the weave
    # speed), E at 6.0243 (the capsize speed) m/s; each a sign change of the determinant's
    # coefficients.
    ch = [(d["test"], round(d["speed"], 4)) for d in rep["sign_changes"]]
    assert ch == [("D", 2.7608), ("C", 3.3914), ("RH", 4.2924), ("E", 6.0243)]
    for d in rep["sign_changes"]:
        lo, hi = det_tests(p, d["speed"] * (1 - 1e-6)), det_tests(p, d["speed"] * (1 + 1e-6))
        assert np.sign(lo[d["test"]]) != np.sign(hi[d["test"]])
        assert (d["from"], d["to"]) == (
            "+" if lo[d["test"]] > 0 else "-",
            "+" if hi[d["test"]] > 0 else "-",
        )
    assert "sign changes (exact zeros" in err and "RH - to + at 4.292383 m/s" in err


def test_index_of_merit_large_root_and_high_speed_condition_in_output(capsys):
    _, out, err = run(capsys, "design", "coefficients", "--bike", "benchmark", "--out", "-")
    rep = strict_json(out)
    im = rep["index_of_merit"]
    assert im["index_wheelbase"] == pytest.approx(4.292382536341099**2 / (9.81 * 1.02), rel=1e-12)
    assert "1.8413 with L = wheelbase c_w = 1.02 m" in err
    assert "2.1809 with L = mass-centre height h_t = 0.8612 m" in err
    hs = rep["high_speed_condition"]
    assert hs["holds"] is True and hs["c2"] > hs["a0_d3_over_b1"]
    assert "high-speed condition c2 > a0 d3/b1: 65.652 > 20.416: yes" in err
    row = rep["table"][9]  # 5 m/s
    ref = det_tests(load("benchmark"), 5.0)
    assert row["large_root"]["approx"] == pytest.approx(-ref["B"] / ref["A"], rel=1e-10)
    assert row["large_root"]["ratio_C"] == pytest.approx(
        abs(ref["A"] * ref["C"] / ref["B"] ** 2), rel=1e-9
    )


def test_beyond_physical_limit_flagged_and_warned(capsys, gyro_free):
    # The gyro-free benchmark (IRyy = IFyy = 1e-12 kg m^2): 1.438e6-3.329e6 m/s, above
    # the 100 m/s limit: reported, flagged in JSON, one warning line on stderr.
    code, out, err = run(capsys, "stability", "--bike", gyro_free, "--json")
    d = strict_json(out)
    assert code == 0 and d["beyond_physical_limit"] is True and d["physical_speed_limit"] == 100.0
    assert d["ranges"][0]["beyond_physical_limit"] is True
    assert d["stable_range"][0] == pytest.approx(1.4384e6, rel=1e-4)
    assert err.count("\n") == 1 and err.startswith(
        "whipple: warning: stable range end(s) 1.438e+06"
    )
    code, out, err = run(capsys, "stability", "--bike", gyro_free)
    assert "[beyond the physical speed limit]" in out and err.count("whipple: warning:") == 1
    code, out, err = run(capsys, "design", "coefficients", "--bike", gyro_free, "--out", "-")
    rep = strict_json(out)
    assert rep["beyond_physical_limit"] is True
    assert sum(ln.startswith("whipple: warning:") for ln in err.splitlines()) == 1
    code, out, err = run(capsys, "stability", "--bike", "benchmark", "--json")
    assert strict_json(out)["beyond_physical_limit"] is False and err == ""


def test_stability_json_keeps_its_old_keys(capsys):
    # tests/data/stability_benchmark_pre_devices.json: `whipple stability --bike benchmark
    # --json` before the steer devices were added. Every old key is there, unchanged,
    # except weave_speeds and capsize_speeds (issue 26 item 16: they held every zero of
    # R and E, also where the weave destabilises), whose values are now rh_zero_speeds
    # and e_zero_speeds.
    old = json.loads((DATA / "stability_benchmark_pre_devices.json").read_text())
    renamed = {"weave_speeds": "rh_zero_speeds", "capsize_speeds": "e_zero_speeds"}
    _, out, _ = run(capsys, "stability", "--bike", "benchmark", "--json")
    new = strict_json(out)
    kept = [k for k in old if k not in renamed]
    assert list(new)[: len(kept)] == kept
    for key, value in old.items():
        assert new[renamed.get(key, key)] == value, key  # same arithmetic: identical floats
    assert set(old) - set(new) == set(renamed)
    assert set(new) - set(old) == {
        "steer_spring", "steer_damper", "ranges", "physical_speed_limit", "beyond_physical_limit",
        "rh_zero_speeds", "e_zero_speeds", "weave_stabilising_speeds",
        "oscillation_destabilising_speeds", "capsize_destabilising_speeds",
    }  # fmt: skip


def _lapack(p, v: float) -> np.ndarray:
    from whipple.design import steer_devices as sd

    return np.linalg.eigvals(sd.state_matrix(p, v, sd.SteerDevices()))


def _routh_unstable_count(coeffs) -> int:
    """Right-half-plane roots of ``A s^4 + B s^3 + C s^2 + D s + E``: exact Routh array.

    Fractions throughout, so it holds at 1.4e6 m/s where the gyro-free benchmark's weave
    pair (frequency sqrt(D/B)) is too slow beside its large roots for LAPACK. The first
    column is ``A, B, (B C - A D)/B, (b D - B E)/b with b = (B C - A D)/B, E``; the count
    is its number of sign changes (no zero entries at the speeds used).
    """
    a, b, c, d, e = coeffs
    b1 = (b * c - a * d) / b
    c1 = (b1 * d - b * e) / b1
    first = [a, b, b1, c1, e]
    assert all(x != 0 for x in first)
    return sum((x > 0) != (y > 0) for x, y in itertools.pairwise(first))


def test_single_speed_lines_agree_with_the_ranges(capsys):
    # Papadopoulos 1987 section III (Routh-Hurwitz: E = 0 is a real root at zero, RH = 0 a
    # pair on the imaginary axis) and Appendix C footnote (two stable ranges). Checked by
    # LAPACK: two_stable_ranges has a positive real root just below 3.277590 m/s (E turns
    # positive there: not a capsize), an unstable complex pair just above 4.345530 m/s
    # (RH turns negative: not the weave speed) and just below 6.410484 m/s, the weave
    # speed; E = e0 + e2 V^2 with e2 = 162.4 > 0 never turns negative: no capsize speed.
    _, out, _ = run(capsys, "stability", "--bike", TWO)
    lines = out.splitlines()
    assert "  at 3.277590 m/s: E turns positive: a real root crosses zero into the left " \
           "half-plane and becomes stable" in lines  # fmt: skip
    assert "  at 4.345530 m/s: RH turns negative: a complex pair crosses the imaginary " \
           "axis into the right half-plane and becomes unstable" in lines  # fmt: skip
    assert "weave speed (lowest speed where the weave pair becomes stable, RH turning " \
           "positive): 6.410484 m/s" in lines  # fmt: skip
    assert "capsize speed (lowest speed where E turns negative, a real root becoming " \
           "unstable): none" in lines  # fmt: skip
    assert not any(ln.startswith("  at 6.410484") for ln in lines)  # it is the weave speed
    p = load(TWO)
    d = strict_json(_json_out(capsys, TWO))
    (lo1, hi1), (lo2, _) = d["stable_ranges"]
    assert [(r["low_crossing"], r["high_crossing"]) for r in d["ranges"]] == [
        ("real_root_stabilising", "oscillation_destabilising"), ("weave_stabilising", None)
    ]  # fmt: skip
    below = _lapack(p, lo1 * (1 - 1e-4))
    assert np.all(below[below.real > 0].imag == 0) and np.sum(below.real > 0) == 1
    assert np.all(_lapack(p, lo1 * (1 + 1e-4)).real < 0)
    for v in (hi1 * (1 + 1e-4), lo2 * (1 - 1e-4)):
        lam = _lapack(p, v)
        assert np.sum(lam.real > 0) == 2 and np.all(lam[lam.real > 0].imag != 0)
    assert np.all(_lapack(p, lo2 * (1 + 1e-4)).real < 0)
    assert d["capsize_speed"] is None and d["coefficients"]["e2"] > 0
    assert d["weave_speed"] == lo2


def _json_out(capsys, bike: str) -> str:
    _, out, _ = run(capsys, "stability", "--bike", bike, "--json")
    return out


def test_gyro_free_weave_speed_is_its_range_start(capsys):
    # Papadopoulos 1987 section IV, first special case (gyro-free benchmark, spin inertia
    # 1e-12 kg m^2): stable from 1438404.925 to 3328823.298 m/s. The low end is a weave
    # crossing: exact Routh counts (rational arithmetic) give 2 right-half-plane roots at
    # V (1 - 1e-6) and 0 at V (1 + 1e-6), and E = 4560 > 0 there (no root at zero), so a
    # complex pair crosses the imaginary axis. It is now the weave speed (it was 'none').
    from fractions import Fraction

    _, out, err = run(capsys, "stability", "--bike", "benchmark_gyro_free")
    assert "weave speed (lowest speed where the weave pair becomes stable, RH turning " \
           "positive): 1438404.925284 m/s" in out.splitlines()  # fmt: skip
    assert err.count("whipple: warning:") == 1  # beyond the physical speed limit
    d = strict_json(_json_out(capsys, "benchmark_gyro_free"))
    lo, hi = d["stable_range"]
    assert d["weave_speed"] == lo and d["capsize_speed"] == hi
    assert d["ranges"][0]["low_crossing"] == "weave_stabilising"
    k = {n: Fraction(x) for n, x in d["coefficients"].items()}

    def quartic(v: Fraction) -> list[Fraction]:
        u = v * v
        return [k["a0"], k["b1"] * v, k["c0"] + k["c2"] * u,
                (k["d1"] + k["d3"] * u) * v, k["e0"] + k["e2"] * u]  # fmt: skip

    bench = load("benchmark")
    kb = {
        n: Fraction(x)
        for n, x in strict_json(_json_out(capsys, "benchmark"))["coefficients"].items()
    }
    for vb in (1, 3, 5, 7):  # the exact count agrees with LAPACK where LAPACK is accurate
        u = Fraction(vb * vb)
        q = [kb["a0"], kb["b1"] * vb, kb["c0"] + kb["c2"] * u, (kb["d1"] + kb["d3"] * u) * vb,
             kb["e0"] + kb["e2"] * u]  # fmt: skip
        assert _routh_unstable_count(q) == np.sum(_lapack(bench, vb).real > 0)
    v = Fraction(lo)
    assert _routh_unstable_count(quartic(v * (1 - Fraction(1, 10**6)))) == 2
    assert _routh_unstable_count(quartic(v * (1 + Fraction(1, 10**6)))) == 0
    assert 4500 < float(quartic(v)[4]) < 4600
    mid = Fraction(lo + hi) / 2
    assert _routh_unstable_count(quartic(mid)) == 0
    assert _routh_unstable_count(quartic(Fraction(hi) * (1 + Fraction(1, 10**6)))) == 1
