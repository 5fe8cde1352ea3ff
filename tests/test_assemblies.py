"""Papadopoulos's per-assembly 17 defining parameters (design/assemblies.py), issue 13.

Report: Papadopoulos 1987, Appendix A, footnote ("Seventeen parameters are used to define
the bicycle mechanically: The front and rear assemblies each need 7 quantities ... In
addition to these 14, we need the head angle, and the distances from the steering axis to
each contact") and Fig. A1 (c_f, c_w, lambda, d), Fig. A5 (F'_ll, F'_ly, F''_lz).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from tests.cli_helpers import run
from whipple.design import assemblies as A
from whipple.design import papadopoulos as pap
from whipple.design.loading import convert, load, load_assemblies
from whipple.linear.canonical import canonical
from whipple.linear.parameters import (
    PARAMETER_NAMES,
    ParameterError,
    file_kind,
)
from whipple.linear.stability import stable_ranges

DATA = Path(__file__).parents[1] / "linear" / "data"
TEMPLATE17 = DATA / "template17.toml"
TYPICAL = DATA / "typical_design.toml"


def _random(n: int, seed: int = 3):
    from whipple.compare.sweep import random_bicycles

    return [p for _, p in random_bicycles(n, seed=seed)]


def _scale(a: A.Assemblies17, key: str) -> float:
    """Error scale of a 25-parameter value rebuilt from the 17: a frame's inertia is the
    assembly's less the wheel's, so its rounding is that of the assembly's inertia."""
    if key.startswith("IH"):
        return max(a["F_yy"], a["F_zz"])
    if key.startswith("IB"):
        return max(a["R_yy"], a["R_zz"])
    return 0.0


def _assert_25_equal(p, back, a, rtol=1e-15):
    for k in PARAMETER_NAMES:
        x, y = p.values[k], back.values[k]
        assert abs(x - y) <= rtol * max(abs(x), _scale(a, k)), (k, x, y)


# ------------------------------------------------------------------ round trips


@pytest.mark.parametrize("name", ["benchmark", "assignment"])
def test_25_file_25_round_trip(tmp_path, name):
    p = load(name)
    a = A.from_parameter_set(p)
    f = tmp_path / f"{name}17.toml"
    f.write_text(A.to_toml(a))
    back = load(f)  # through the file kind detection of linear.parameters.load
    assert back.file == str(f) and back.source.startswith(
        f"converted from per-assembly 17-parameter file {f}"
    )
    _assert_25_equal(p, back, a)
    # The file is read back exactly (repr floats), wheels included.
    again = load_assemblies(f)
    assert again.values == a.values and again.wheels == a.wheels
    # Measured (benchmark): max plain relative error 2.8e-15 on IHzz = 0.00708 kg m^2,
    # i.e. 1.2e-16 of the front assembly's F_zz = 0.172 kg m^2 it is taken from.


def test_200_random_bicycles_round_trip_both_ways():
    worst25, worst17 = 0.0, 0.0
    for p in _random(200):
        a = A.from_parameter_set(p)
        back = A.to_parameter_set(a)
        for k in PARAMETER_NAMES:
            x, y = p.values[k], back.values[k]
            worst25 = max(worst25, abs(x - y) / max(abs(x), _scale(a, k)))
        a2 = A.from_parameter_set(back)
        for k in A.NAMES:
            x, y = a.values[k], a2.values[k]
            worst17 = max(worst17, abs(x - y) / max(abs(x), 1e-300))
    # Measured: 9.1e-16 (25 -> 17 -> 25, scaled as _scale) and 2.1e-14 (17 -> 25 -> 17).
    assert worst25 <= 1e-15
    assert worst17 <= 1e-12


def test_17_25_17_with_default_wheels():
    """A 17 file without [wheels]: the defaults give 25 that give the same 17 back."""
    fitted = 0
    for p in [load("benchmark"), load("assignment"), *_random(40, seed=5)]:
        a = A.from_parameter_set(p)
        bare = A.Assemblies17(a.values)  # no [wheels]
        try:
            q = A.to_parameter_set(bare, strict=True).values
        except ParameterError as exc:
            # The default ring wheel does not fit in a small assembly inertia: the
            # message names the 17-level entry and the 25-level one it would make.
            assert "default ring wheel of radius 0.35 m; give [wheels] entries" in str(exc)
            # Not strict, the notional split gives the same linear equations (issue 27).
            with pytest.warns(A.NotionalSplitWarning, match="split does not fit"):
                notional = A.to_parameter_set(bare)
            assert notional.linear_only
            _same_matrices(notional, p)
            continue
        fitted += 1
        back = A.from_parameter_set(A.to_parameter_set(bare))
        for k in A.NAMES:
            assert back.values[k] == pytest.approx(a.values[k], rel=1e-12, abs=1e-15), k
        assert q["rR"] == q["rF"] == A.DEFAULT_RADIUS
        assert q["mR"] == pytest.approx(a["S_r"] / A.DEFAULT_RADIUS, rel=1e-15)
        assert q["IRyy"] == pytest.approx(2 * q["IRxx"], rel=1e-15)  # a thin ring
    assert fitted >= 30, fitted  # measured: 37 of 42 (5 random fronts too small)


def _splits(a: A.Assemblies17):
    """Different wheel/frame splits of the same assemblies."""
    return [
        {},  # every default
        dict(a.wheels),  # the original wheels
        {"r_R": 0.25, "r_F": 0.30, "m_R": 4.0, "m_F": 2.0, "I_Rxx": 0.1, "I_Fxx": 0.125},
        {"r_R": 0.33, "r_F": 0.33, "I_Byy": a.wheels["I_Byy"] * 1.02},
    ]


def _matrices(p):
    m = canonical(p)
    return [np.asarray(x) for x in (m.M, m.C1, m.K0, m.K2)]


def _same_matrices(p, q, rtol: float = 1e-12) -> None:
    for x, y in zip(_matrices(p), _matrices(q), strict=True):
        err = np.abs(x - y).max() / np.abs(x).max()
        assert err <= rtol, err


@pytest.mark.parametrize("name", ["benchmark", "assignment"])
def test_canonical_matrices_do_not_depend_on_the_wheel_split(name):
    p = load(name)
    a = A.from_parameter_set(p)
    ref = _matrices(p)
    # Independent: the report's Appendix A equations (design.papadopoulos) of the totals.
    appendix = pap.to_canonical(A.to_papadopoulos17(a))
    for x, y in zip(ref, (appendix.M, appendix.C1, appendix.K0, appendix.K2), strict=True):
        assert np.allclose(x, y, rtol=0, atol=1e-12 * np.abs(x).max())
    for wheels in _splits(a):
        q = A.to_parameter_set(A.Assemblies17(a.values, wheels))
        for x, y in zip(ref, _matrices(q), strict=True):
            err = np.abs(x - y).max() / np.abs(x).max()
            assert err <= 1e-12, (wheels, err)


def test_to_papadopoulos17_matches_the_existing_conversion():
    for p in [load("benchmark"), load("assignment"), *_random(50, seed=7)]:
        mine = A.to_papadopoulos17(A.from_parameter_set(p))
        theirs = pap.from_parameter_set(p)
        for k in pap.NAMES:
            x, y = theirs.values[k], mine.values[k]
            assert abs(x - y) <= 1e-12 * max(abs(x), 1.0), (k, x, y)


def test_steer_axis_terms_by_projection():
    """Fig. A5 terms (F'_ll, F'_ly, F''_lz) of the totals, checked against a projection of
    the front assembly's inertia about the rear contact onto the steer-axis direction."""
    a = A.from_parameter_set(load("benchmark"))
    q, t = a.values, A.totals(a.values)
    lam, cw = q["lambda"], a.wheelbase
    axis = np.array([-math.sin(lam), math.cos(lam)])  # (y, z), up and back
    # Front assembly inertia about its own mass centre (tensor, yz) ...
    central = np.array([[q["F_yy"], q["F_yz"]], [q["F_yz"], q["F_zz"]]])
    # ... and the axis's perpendicular distance d to the mass centre (Fig. A1).
    foot = np.array([cw + q["c_f"] / math.cos(lam), 0.0])  # where the axis meets the ground
    rel = np.array([cw + q["l_f"], q["h_f"]]) - foot
    d = rel[0] * axis[1] - rel[1] * axis[0]
    assert d == pytest.approx(
        q["l_f"] * math.cos(lam) + q["h_f"] * math.sin(lam) - q["c_f"], rel=1e-14
    )
    f_ll = q["m_f"] * d * d + axis @ central @ axis
    assert t["F_ll"] == pytest.approx(f_ll, rel=1e-14)
    # Benchmark: F'_ll = 0.25070 kg m^2 (Meijaard's I_All, eq. A14).
    assert f_ll == pytest.approx(float(pap.from_parameter_set(load("benchmark"))["F_ll"]))


def test_complex_step_passes_through_the_17():
    """d b1 / d lambda through totals -> papadopoulos.coefficients (Appendix C closed form),
    by complex step against a central difference (measured 177.678425)."""
    a = A.from_parameter_set(load("benchmark"))
    h = 1e-30
    v = {**a.values, "lambda": a["lambda"] + 1j * h}
    cs = float(np.imag(pap.coefficients(A.totals(v)).b1)) / h
    e = 1e-6
    hi = pap.coefficients(A.totals({**a.values, "lambda": a["lambda"] + e})).b1
    lo = pap.coefficients(A.totals({**a.values, "lambda": a["lambda"] - e})).b1
    assert cs == pytest.approx((hi - lo) / (2 * e), rel=1e-8)
    # The 25 of an array of bicycles at once (vectorised, defaults included).
    va = {k: np.full(3, x) for k, x in a.values.items()} | {"m_r": np.array([80.0, 87.0, 99.0])}
    assert np.allclose(A.benchmark_values(va, a.wheels)["mB"], [78.0, 85.0, 97.0], rtol=1e-15)


def test_wheelbase_from_c_r_and_c_f_is_the_geometry():
    """c_w = (c_r - c_f) / cos(lambda): distances of P_r and P_f from the steer axis."""
    p = load("benchmark")
    a = A.from_parameter_set(p)
    lam = p["lambda"]
    axis = np.array([-math.sin(lam), math.cos(lam)])
    foot = np.array([p["w"] + p["c"], 0.0])
    for point, key in ((np.zeros(2), "c_r"), (np.array([p["w"], 0.0]), "c_f")):
        rel = point - foot
        behind = -(rel[0] * axis[1] - rel[1] * axis[0])  # perpendicular, behind the axis
        assert a[key] == pytest.approx(behind, rel=1e-15)
    assert a.wheelbase == pytest.approx(1.02, rel=1e-15)
    # c_w instead of c_r gives the same bicycle.
    swap = {k: v for k, v in a.values.items() if k != "c_r"} | {"c_w": 1.02}
    assert A.validate(swap)["c_r"] == pytest.approx(a["c_r"], rel=1e-15)


# ------------------------------------------------------------------ file format


def test_template17_is_shipped_current_and_is_the_benchmark():
    assert TEMPLATE17.read_text() == A.template_text()
    text = TEMPLATE17.read_text()
    for key in (*A.NAMES, *A.WHEEL_NAMES):
        line = next(x for x in text.splitlines() if x.startswith(f"{key} = "))
        assert "#" in line  # a comment per entry
    p, bench = load(TEMPLATE17), load("benchmark")
    assert p.name == "my bicycle"
    _assert_25_equal(bench, p, A.from_parameter_set(bench))


def test_file_kinds_are_told_apart(tmp_path):
    a = A.from_parameter_set(load("benchmark"))
    import tomllib

    doc17 = tomllib.loads(A.to_toml(a))
    assert file_kind(doc17) == "assemblies17"  # although it has a [wheels] table
    assert file_kind({k: v for k, v in doc17.items() if k != "wheels"}) == "assemblies17"
    assert file_kind(tomllib.loads(TYPICAL.read_text())) == "design"
    assert file_kind(tomllib.loads(pap.to_toml(pap.from_parameter_set(load("benchmark"))))) == (
        "papadopoulos17"
    )
    # An F1 design reader refuses it, saying what it is and what takes it.
    f = tmp_path / "b17.toml"
    f.write_text(A.to_toml(a))
    from whipple.design.physical import load_design

    with pytest.raises(ParameterError, match=r"is a per-assembly 17-parameter .* --bike takes"):
        load_design(f)


def test_linear_loader_refuses_17_and_f1_naming_the_design_loader():
    """The linear theory imports nothing of the design room: its loader reads the 25 only."""
    import whipple
    from whipple.errors import InputError
    from whipple.linear import parameters as P

    for spec, what in (
        (TEMPLATE17, "a per-assembly 17-parameter"),
        (TYPICAL, "an F1 physical design"),
        ("skate", "a per-assembly 17-parameter"),
        ("typical", "an F1 physical design"),
    ):
        with pytest.raises(InputError) as info:
            P.load(spec)
        message = str(info.value)
        assert "\n" not in message and f"is {what}" in message
        assert "use whipple.design.loading.load (or whipple.load)" in message
        assert load(spec).values == whipple.load(spec).values  # the design room reads it
    assert P.load("benchmark").values == load("benchmark").values
    assert P.load(TEMPLATE17, convert=convert).values == load(TEMPLATE17).values


def test_design_params_refuses_a_17_file_in_one_line(capsys, tmp_path):
    f = tmp_path / "b17.toml"
    f.write_text(A.to_toml(A.from_parameter_set(load("benchmark"))))
    code, out, err = run(capsys, "design", "params", "--design", f, "--out", tmp_path / "o.toml")
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith(
        f"whipple: design: {f} is a per-assembly 17-parameter (Papadopoulos) file, not an F1 "
        "physical design; --bike takes it"
    )


def test_old_totals_file_still_refused_by_bike_and_read_by_coefficients(tmp_path, capsys):
    f = tmp_path / "q.toml"
    f.write_text(pap.to_toml(pap.from_parameter_set(load("benchmark"))))
    with pytest.raises(ParameterError, match="only 'whipple design coefficients"):
        load(f)
    code, out, _ = run(capsys, "design", "coefficients", "--bike", f, "--out", "-")
    assert code == 0 and json.loads(out)["level"] == "papadopoulos17"


def test_builtin_names_include_the_designs_folder(monkeypatch, tmp_path):
    from whipple.linear import parameters as P

    a = A.from_parameter_set(load("assignment"))
    f = tmp_path / "my_special.toml"
    f.write_text(A.to_toml(A.Assemblies17(a.values, a.wheels, name="my_special")))
    monkeypatch.setattr(P, "_design_files", lambda: {"my_special": f})
    assert P.builtin_names() == ["benchmark", "assignment", "typical", "my_special"]
    p = load("my_special")
    assert p.file == "" and p.provenance()["file"] is None
    assert p.source == "converted from per-assembly 17-parameter file built-in 'my_special'"
    _assert_25_equal(load("assignment"), p, a)
    names = r"built-ins: benchmark, assignment, typical, my_special\)"
    with pytest.raises(ParameterError, match=names):
        load("no_such_bike")


def test_designs_folder_is_package_data():
    # The wheel itself is checked in tests/test_install.py (slow).
    import tomllib

    doc = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    setup = doc["tool"]["setuptools"]
    assert "whipple.linear.data.designs" in setup["packages"]
    assert setup["package-data"]["whipple.linear.data.designs"] == ["*.toml"]
    assert sorted((DATA / "designs").glob("*.toml"))


# ------------------------------------------------------------------ editing alone


def _edit(text: str, key: str, value: float) -> str:
    lines = [f"{key} = {value!r}" if ln.startswith(f"{key} = ") else ln for ln in text.split("\n")]
    return "\n".join(lines)


def _range(capsys, f) -> list:
    code, out, err = run(capsys, "stability", "--bike", f, "--json")
    assert code == 0, err
    return json.loads(out)["stable_ranges"]


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("lambda", 0.25),  # head angle 75.7 deg instead of 72
        ("c_f", 0.05),  # mechanical trail (fork offset) 50 mm instead of 76 mm
        ("m_r", 100.0),  # total mass 107 kg instead of 94 kg (a heavier rider)
    ],
)
def test_editing_one_entry_alone_is_accepted_and_moves_the_range(capsys, tmp_path, key, value):
    base = _range(capsys, TEMPLATE17)
    f = tmp_path / "edited.toml"
    f.write_text(_edit(TEMPLATE17.read_text(), key, value))
    new = _range(capsys, f)
    a = load_assemblies(f)
    assert a[key] == value
    # Independent: the report's closed-form coefficients (Appendix C) of the totals.
    r = stable_ranges(pap.coefficients(A.to_papadopoulos17(a)))
    assert new[0][0] == pytest.approx(float(r.low[0]), abs=1e-9)
    assert new[0][1] == pytest.approx(float(r.high[0]), abs=1e-9)
    assert abs(new[0][0] - base[0][0]) > 1e-3 or abs(new[0][1] - base[0][1]) > 1e-3
    # The same edit of the whole-bicycle totals file is refused (identity of F_ll).
    q = pap.from_parameter_set(load("benchmark"))
    old_key = {"m_r": "m_t"}.get(key, key)
    with pytest.raises(ParameterError, match=r"F_ll|T_yz"):
        q.replace(**{old_key: value if key != "m_r" else value + 7.0})


# ------------------------------------------------------------------ commands


@pytest.fixture
def sources(tmp_path):
    """(17 file, its 25 source) and (F1 file, its 25 source), as files."""
    from whipple.design.physical import design_from_file, parameters_to_toml

    bench = load("benchmark")
    f17 = tmp_path / "bench17.toml"
    f17.write_text(A.to_toml(A.from_parameter_set(bench)))
    f25 = tmp_path / "bench25.toml"
    f25.write_text(parameters_to_toml(bench))
    d25 = tmp_path / "typical25.toml"
    d25.write_text(parameters_to_toml(design_from_file(TYPICAL)))
    return [(f17, f25), (TYPICAL, d25)]


def test_linear_commands_take_17_and_f1_files(capsys, tmp_path, sources):
    for new, ref in sources:
        ranges = [_range(capsys, f) for f in (new, ref)]
        assert len(ranges[0]) == len(ranges[1]) >= 1
        for (lo, hi), (lo2, hi2) in zip(ranges[0], ranges[1], strict=True):
            assert lo == pytest.approx(lo2, abs=1e-9)
            assert (hi is None and hi2 is None) or hi == pytest.approx(hi2, abs=1e-9)
        eig = []
        for f in (new, ref):
            code, out, err = run(capsys, "eig", "--bike", f, "--speeds", "1,5,9", "--json")
            assert code == 0, err
            eig.append(np.array(json.loads(out)["eigenvalues"]))
        assert np.allclose(eig[0], eig[1], rtol=1e-9, atol=1e-9)
        mats = []
        for f in (new, ref):
            code, out, err = run(capsys, "matrices", "--bike", f, "--json")
            assert code == 0, err
            mats.append(json.loads(out))
        for k in ("M", "C1", "K0", "K2"):
            assert np.allclose(mats[0][k], mats[1][k], rtol=1e-12, atol=1e-12)
        reps = []
        for f in (new, ref):
            code, out, err = run(capsys, "design", "coefficients", "--bike", f, "--out", "-")
            assert code == 0, err
            reps.append(json.loads(out))
        for (lo, _), (lo2, _) in zip(
            reps[0]["stable_ranges"], reps[1]["stable_ranges"], strict=True
        ):
            assert lo == pytest.approx(lo2, abs=1e-9)
        lines = []
        for f in (new, ref):
            code, out, err = run(capsys, "design", "sensitivity", "--bike", f, "--out", "-")
            assert code == 0, err
            lines.append(err)  # "... stable [range:] LOW [m/s] (TEST) to HIGH m/s (TEST)"
        pattern = re.compile(r"stable[^0-9]*([0-9.]+)[^0-9]+([0-9.]+)")
        ends = [[float(x) for x in pattern.search(text).groups()] for text in lines]
        assert ends[0] == pytest.approx(ends[1], abs=1e-6)  # printed to 6 decimals
        out_toml = tmp_path / f"best_{new.stem}.toml"
        code, out, err = run(
            capsys, "design", "optimise", "--bike", new, "--out", out_toml, "--steps", "1"
        )
        assert code == 0, err
        load(out_toml)


@pytest.mark.slow
def test_simulate_and_compare_take_17_and_f1_files(capsys, tmp_path, sources):
    for new, _ in sources:
        mcap = tmp_path / f"{new.stem}.mcap"
        code, _, err = run(
            capsys, "simulate", "--bike", new, "--speed", "5", "--duration", "0.2", "--out", mcap
        )
        assert code == 0, err
        assert mcap.stat().st_size > 0
        out = tmp_path / f"cmp_{new.stem}"
        code, _, err = run(
            capsys, "compare", "--bike", new, "--speeds", "5", "--duration", "1",
            "--out", out, "--jobs", "1", "--quiet", "--profile", "fast",
        )  # fmt: skip
        # 1: the 1 s window holds too few weave periods to fit (it ran, and says so).
        assert code in (0, 1), err
        assert (out / "report.md").is_file()
        assert "warning" not in err  # both have wheel radii
    # A 17 file without [wheels] simulates on the default wheels, with one warning line.
    a = A.from_parameter_set(load("benchmark"))
    bare = tmp_path / "bare.toml"
    bare.write_text(A.to_toml(A.Assemblies17(a.values, name="bare")))
    mcap = tmp_path / "bare.mcap"
    code, _, err = run(
        capsys, "simulate", "--bike", bare, "--speed", "5", "--duration", "0.2", "--out", mcap
    )
    assert code == 0 and err.startswith("whipple: warning: bike: ") and err.count("\n") == 1


# ------------------------------------------------------------------ defaults warning


def test_file_without_wheels_warns_and_the_cli_shows_one_line(capsys, tmp_path):
    a = A.from_parameter_set(load("benchmark"))
    f = tmp_path / "bare.toml"
    f.write_text(A.to_toml(A.Assemblies17(a.values, name="bare")))
    with pytest.warns(A.DefaultWheelsWarning, match=r"no r_R or r_F in \[wheels\]"):
        p = load(f)
    assert p["rR"] == A.DEFAULT_RADIUS
    code, out, err = run(capsys, "stability", "--bike", f)
    assert code == 0
    assert err.startswith("whipple: warning: bike: ") and err.count("\n") == 1
    # The linear answer is the benchmark's all the same.
    assert "4.292383 m/s (limited by RH = 0) to 6.024262 m/s" in out


# ------------------------------------------------------------------ skate bicycle


def _skate_values() -> dict:
    """The skate bicycle of Fig. 3a per assembly (two 40 kg lumps, massless front, no
    gyros, lambda = 0.02 rad, c_f = 0.05 m, c_w = 1 m): :func:`design.special.skate_assemblies`."""
    from whipple.design.special import skate_assemblies

    return skate_assemblies()


def test_skate_bicycle_at_the_17_level():
    """Section IV, Fig. 3: "stability from a very slow velocity up to infinity"."""
    a = A.Assemblies17(A.validate(_skate_values()), name="skate")
    q = A.to_papadopoulos17(a)
    # Same totals as the skate of tests/test_papadopoulos.py.
    assert q["T_yy"] == pytest.approx(106.8) and q["T_yz"] == pytest.approx(-35.0)
    r = stable_ranges(pap.coefficients(q))
    assert float(r.low[0]) == pytest.approx(0.515386, abs=1e-6)  # measured 0.515386 m/s
    assert math.isinf(float(r.high[0]))
    p = A.to_parameter_set(a)  # massless parts admitted for the linear equations
    assert p.linear_only and p["mH"] == p["mF"] == p["IFyy"] == p["IRyy"] == 0.0
    with pytest.raises(ParameterError, match="parameter 'mF': must be positive"):
        load("benchmark").replace(mF=0.0)  # the strict 25-level rule stands


def test_skate_bicycle_linear_commands(capsys, tmp_path):
    f = tmp_path / "skate17.toml"
    f.write_text(A.to_toml(A.Assemblies17(A.validate(_skate_values()), {"r_R": 0.3, "r_F": 0.3})))
    (lo, hi), *_ = _range(capsys, f)
    assert lo == pytest.approx(0.515386, abs=1e-6) and hi is None
    code, _, err = run(capsys, "eig", "--bike", f, "--speeds", "1,5")
    assert code == 0, err
    code, out, err = run(capsys, "design", "coefficients", "--bike", f, "--out", "-")
    assert code == 0, err
    assert json.loads(out)["stable_ranges"][0][1] is None


# ------------------------------------------------------------------ bad input


def _base() -> dict:
    return A.from_parameter_set(load("benchmark")).as_dict()


BAD = [
    ({"m_r": 0.0}, "parameter 'm_r': must be positive"),
    ({"m_f": -1.0}, "parameter 'm_f': must not be negative"),
    ({"h_r": -0.1}, "parameter 'h_r': rear mass centre must be above the ground"),
    ({"h_f": 0.0}, "parameter 'h_f': front mass centre must be above the ground"),
    ({"R_yy": -1.0}, "parameter 'R_yy': must not be negative"),
    ({"R_yz": 9.0}, "parameter 'R_yz': rear assembly inertia is not positive semi-definite"),
    ({"F_yz": 0.5}, "parameter 'F_yz': front assembly inertia is not positive semi-definite"),
    ({"S_f": -0.1}, "parameter 'S_f': must not be negative"),
    ({"lambda": 1.6}, "parameter 'lambda': steer-axis tilt must lie in (-pi/2, pi/2)"),
    ({"c_r": 0.05}, "parameter 'c_r': must exceed c_f"),
    ({"g": 0.0}, "parameter 'g': must be positive"),
    ({"l_r": math.nan}, "parameter 'l_r': must be finite"),
    ({"F_zz": "x"}, "parameter 'F_zz': must be a number"),
    ({"foo": 1.0}, "parameter 'foo': unknown parameter"),
    ({"c_w": 1.0}, "parameter 'c_w': give c_r or c_w, not both"),
]


@pytest.mark.parametrize(("change", "message"), BAD)
def test_bad_values_name_the_parameter(change, message):
    with pytest.raises(ParameterError) as info:
        A.validate({**_base(), **change})
    assert str(info.value).startswith(message), str(info.value)


def test_missing_entry_is_named():
    values = _base()
    del values["F_zz"]
    with pytest.raises(ParameterError, match=r"^parameter 'F_zz': missing"):
        A.validate(values)


BAD_WHEELS = [
    ({"r_R": 0.0}, "parameter 'r_R': wheel radius must be positive"),
    ({"m_F": 7.0}, "parameter 'm_F': front wheel mass must be below m_f"),
    ({"m_R": 90.0}, "parameter 'm_R': rear wheel mass must be below m_r"),
    ({"I_Fxx": 0.1}, "parameter 'I_Fxx': wheel diametral inertia 0.1 kg m^2 is below half"),
    ({"I_Rxx": 9.9}, "parameter 'R_yy': must be non-negative, got"),  # frame B < 0
    ({"I_Hyy": 5.0}, "parameter 'I_Hyy': inertia of body H breaks the triangle inequality"),
]


@pytest.mark.parametrize(("change", "message"), BAD_WHEELS)
def test_bad_wheels_name_the_entry(change, message):
    a = A.from_parameter_set(load("benchmark"))
    with pytest.raises(ParameterError) as info:
        A.to_parameter_set(A.Assemblies17(a.values, {}).replace(**change), strict=True)
    assert str(info.value).startswith(message), str(info.value)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("m_f", "-2.0"), "whipple: parameter 'm_f': must not be negative"),
        (("c_r", "0.0"), "whipple: parameter 'c_r': must exceed c_f"),
        (("[front]", "[frontt]"), "whipple: bike: {f} has unknown top-level key 'frontt'"),
        (("S_r", "S_f"), "whipple: parameter 'S_f': belongs in [front], not in [rear]"),
    ],
)
def test_cli_one_line_errors(capsys, tmp_path, edit, message):
    old, new = edit
    text = TEMPLATE17.read_text()
    if old.startswith("["):
        text = text.replace(old, new)
    elif old == "S_r" and new == "S_f":
        text = text.replace("\nS_r = ", "\nS_f = ", 1)
    else:
        text = _edit(text, old, float(new))
    f = tmp_path / "bad.toml"
    f.write_text(text)
    code, out, err = run(capsys, "stability", "--bike", f)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith(message.format(f=f)), err


def test_unknown_wheels_entry_is_named():
    values = _base()
    with pytest.raises(ParameterError, match=r"^parameter 'x': unknown \[wheels\] entry"):
        A.validate_wheels({"x": 1.0}, values)


def test_replace_keeps_and_checks():
    a = A.from_parameter_set(load("benchmark"))
    b = a.replace(c_w=1.1)
    assert b.wheelbase == pytest.approx(1.1, rel=1e-15) and b["c_f"] == a["c_f"]
    assert b.wheels == a.wheels
    assert a.replace(lam=0.3)["lambda"] == 0.3
    with pytest.raises(ParameterError, match=r"^parameter 'nope': unknown"):
        a.replace(nope=1.0)


# ------------------------------------------- issue 27 item 1: every single-entry edit

#: The five single-entry edits of the template that a wheel/frame split refused (issue 27).
ISSUE27_EDITS = [("h_f", 0.7), ("l_f", 0.02), ("S_f", 1.2), ("F_yz", 0.0), ("m_f", 12.0)]


def _variant(text: str, variant: str) -> str:
    if variant == "no wheels":
        return text.split("\n[wheels]")[0] + "\n"
    if variant == "0.6 m wheel":
        return _edit(text, "r_F", 0.6)
    return text


def _appendix_a_range(f) -> list:
    """The independent range: the report's closed-form coefficients of the whole bicycle."""
    c = pap.coefficients(A.to_papadopoulos17(load_assemblies(f)))
    r = stable_ranges(c)
    return [[float(lo), float(hi)] for lo, hi in zip(r.low, r.high, strict=True) if lo == lo]


@pytest.mark.parametrize("variant", ["template wheels", "no wheels", "0.6 m wheel"])
@pytest.mark.parametrize(("key", "value"), ISSUE27_EDITS)
def test_every_single_entry_edit_gives_its_stability(capsys, tmp_path, key, value, variant):
    """Papadopoulos 1987, Appendix A footnote: the 17 define the bicycle mechanically.

    A wheel/frame split that does not fit the edited assembly no longer refuses the file:
    the linear equations use a notional split (warned), equal to the report's own
    Appendix A equations of the 17.
    """
    f = tmp_path / "edited.toml"
    f.write_text(_variant(_edit(TEMPLATE17.read_text(), key, value), variant))
    got = _range(capsys, f)
    want = _appendix_a_range(f)
    assert len(got) == len(want) == 1
    assert got[0][0] == pytest.approx(want[0][0], rel=1e-9)
    assert got[0][1] == pytest.approx(want[0][1], rel=1e-9)
    if key == "h_f":  # the audit's independent value (issue 27): 4.6120-6.4139 m/s
        assert round(got[0][0], 4) == 4.6120 and round(got[0][1], 4) == 6.4139


def test_notional_split_is_refused_by_the_nonlinear_models_naming_the_wheel(tmp_path):
    """Only a command that needs the wheel/frame split (MuJoCo, exact model) refuses."""
    from whipple.linear.limits import check_simulable

    f = tmp_path / "edited.toml"
    f.write_text(_edit(TEMPLATE17.read_text(), "h_f", 0.7))
    with pytest.warns(A.NotionalSplitWarning, match=r"need \[wheels\] r_F, m_F, I_Fxx"):
        p = load(f)
    assert p.linear_only and p.source.endswith("linear only: notional wheel/frame split")
    assert p["mF"] == 0.0 and p["mR"] > 0.0  # only the front split is notional
    with pytest.raises(
        ValueError, match=r"^parameter 'mF': 0 kg: .*notional.*give \[wheels\] r_F, m_F, I_Fxx"
    ):
        check_simulable(p)
    with pytest.raises(ParameterError, match=r"^parameter 'F_yy': must be non-negative"):
        A.to_parameter_set(load_assemblies(f), strict=True)


def test_notional_wheels_fit_any_physical_assembly():
    """A spin that a 0.35 m ring cannot carry gets a smaller notional radius."""
    values = A.from_parameter_set(load("benchmark")).values | {"S_f": 5.0}
    wheels = A.notional_wheels(values)
    low = 0.5 * (values["F_yy"] + values["F_zz"]) - math.hypot(
        0.5 * (values["F_yy"] - values["F_zz"]), values["F_yz"]
    )
    assert wheels["r_F"] == pytest.approx(low / 5.0) and wheels["m_F"] == 0.0
    p = A.to_parameter_set(A.Assemblies17(values, wheels))
    assert p.linear_only
    singular = values | {"F_yy": 0.0, "F_yz": 0.0}
    with pytest.raises(ParameterError, match=r"^parameter 'S_f': a spinning wheel"):
        A.notional_wheels(singular)
