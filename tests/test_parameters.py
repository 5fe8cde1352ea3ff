"""Parameter sets: built-ins, TOML and BicycleParameters files, validation."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings

import pytest

from tests.conftest import REFERENCE, SHARED_REFERENCE
from whipple.linear.parameters import (
    PARAMETER_NAMES,
    TRIANGLE_TOLERANCE,
    InertiaWarning,
    ParameterError,
    from_mapping,
    load,
)


def test_reference_copies_match_shared():
    if not SHARED_REFERENCE.is_dir():
        pytest.skip("../shared/reference not beside this checkout")
    for path in REFERENCE.glob("*.json"):
        assert path.read_text() == (SHARED_REFERENCE / path.name).read_text(), path.name


def test_builtin_benchmark_is_meijaard_table1(meijaard2007):
    # Meijaard et al. 2007, Table 1 (as transcribed in shared/reference).
    p = load("benchmark")
    assert p.values == meijaard2007["parameters"]
    assert p.doi == "10.1098/rspa.2007.1857"


def test_builtin_assignment_is_schwab2005(assignment_ref):
    p = load("assignment")
    assert p.values == assignment_ref["parameters"]
    assert p["lambda"] == pytest.approx(math.atan(1 / 3), abs=1e-16)


def _toml(values: dict, extra: str = "") -> str:
    lines = ['name = "mine"', 'source = "test"', extra, "[parameters]"]
    lines += [f"{k} = {v!r}" for k, v in values.items()]
    return "\n".join(lines) + "\n"


def test_toml_round_trip(tmp_path):
    ref = load("benchmark")
    f = tmp_path / "bike.toml"
    f.write_text(_toml(ref.values))
    p = load(f)
    assert p.values == ref.values
    assert p.name == "mine"


def test_bicycleparameters_text_file_keeps_uncertainties(tmp_path):
    # The format of BicycleParameters' bicycles/*/Parameters/*Benchmark.txt files.
    ref = load("benchmark").values
    lines = [
        f"{'lam' if k == 'lambda' else k} = {v!r}+/-0.0{i + 1}"
        for i, (k, v) in enumerate(ref.items())
    ]
    lines.insert(3, "IRzz = 0.0603+/-0.0")  # redundant key present in some files
    f = tmp_path / "MineBenchmark.txt"
    f.write_text("\n".join(lines) + "\n")
    p = load(f)
    assert p.values == ref
    assert p.name == "Mine"
    assert p.uncertainties["lambda"] == pytest.approx(0.03)
    assert p.uncertainties["IFyy"] == pytest.approx(0.026)


def test_bicycleparameters_redundant_key_must_agree(tmp_path):
    lines = [f"{k} = {v!r}" for k, v in load("benchmark").values.items()] + ["IFzz = 0.2"]
    f = tmp_path / "XBenchmark.txt"
    f.write_text("\n".join(lines))
    with pytest.raises(ParameterError, match=r"^parameter 'IFzz': must equal IFxx"):
        load(f)


BAD_CASES = [
    # (changes, expected message start)
    ({"mB": -1.0}, "parameter 'mB': must be positive"),
    ({"mF": 0.0}, "parameter 'mF': must be positive"),
    ({"rR": 0.0}, "parameter 'rR': must be positive"),
    ({"w": -1.02}, "parameter 'w': must be positive"),
    ({"g": 0.0}, "parameter 'g': must be positive"),
    ({"IBxx": math.nan}, "parameter 'IBxx': must be finite"),
    ({"c": math.inf}, "parameter 'c': must be finite"),
    ({"xH": "abc"}, "parameter 'xH': must be a number"),
    ({"lambda": 2.0}, "parameter 'lambda': steer-axis tilt must lie in (-pi/2, pi/2)"),
    ({"IRyy": 0.2}, "parameter 'IRyy': wheel spin inertia 0.2 kg m^2 is larger than twice"),
    ({"IFyy": 0.3}, "parameter 'IFyy': wheel spin inertia"),
    ({"IFxx": -0.1}, "parameter 'IFxx': must be positive"),
    ({"IBxz": 6.0}, "parameter 'IBxz': inertia of body B is not positive definite"),
    ({"IHzz": -0.01}, "parameter 'IHzz': must be positive"),
    ({"IByy": 20.0}, "parameter 'IByy': inertia of body B breaks the triangle inequality"),
    ({"IHyy": 0.5}, "parameter 'IHyy': inertia of body H breaks the triangle inequality"),
    ({"bogus": 1.0}, "parameter 'bogus': unknown parameter"),
]


@pytest.mark.parametrize(("changes", "message"), BAD_CASES)
def test_invalid_parameters(changes, message):
    values = {**load("benchmark").values, **changes}
    with pytest.raises(ParameterError) as info:
        from_mapping(values)
    assert str(info.value).startswith(message), str(info.value)
    assert "\n" not in str(info.value)
    assert isinstance(info.value, ValueError)


def test_missing_parameter():
    values = load("benchmark").as_dict()
    del values["IHxz"]
    with pytest.raises(ParameterError, match=r"^parameter 'IHxz': missing$"):
        from_mapping(values)


def test_all_names_required_and_units_known():
    from whipple.linear.parameters import UNITS

    assert len(PARAMETER_NAMES) == 26
    assert set(UNITS) == set(PARAMETER_NAMES)


def test_wheel_spin_exactly_twice_diametral_is_accepted():
    # The assignment's rear wheel has IRyy = 2 IRxx exactly (a thin ring or disc limit).
    p = load("assignment")
    assert p["IRyy"] == 2 * p["IRxx"]


def _break_triangle(excess: float) -> dict:
    # Rear frame principal moments 10, 2 (xz plane) and IByy: raise IByy above 12.
    return {**load("benchmark").values, "IByy": 12.0 / (1.0 - excess)}


def test_triangle_violation_within_tolerance_warns():
    with pytest.warns(InertiaWarning, match=r"parameter 'IByy'.*1\.00 %") as rec:
        from_mapping(_break_triangle(0.01))
    assert rec[0].filename == __file__  # points at the caller, not into linear/


def test_triangle_violation_names_the_largest_moment():
    # Rear frame principal moments 10 and 2 in the xz plane; IByy = 7.9 leaves the
    # largest (10, in the xz plane) 1 % above the sum of the others: named IBxx.
    values = {**load("benchmark").values, "IByy": 7.9}
    with pytest.warns(InertiaWarning, match=r"parameter 'IBxx'"):
        from_mapping(values)


def test_triangle_violation_beyond_tolerance_rejected():
    with pytest.raises(ParameterError, match="triangle inequality"):
        from_mapping(_break_triangle(TRIANGLE_TOLERANCE * 1.5))


def test_benchmark_has_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load("benchmark")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[parameters\n", "bike: {f} is not valid TOML"),
        ("name = 'x'\n", "bike: {f} has no [parameters] table"),
        ("colour = 'red'\n[parameters]\nw = 1.0\n", "bike: {f} has unknown top-level key 'colour'"),
        ("[parameters]\nw = 1.0\n", "parameters: missing 'c', 'lambda', 'g'"),
    ],
)
def test_bad_toml_files(tmp_path, text, message):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ParameterError) as info:
        load(f)
    assert str(info.value).startswith(message.format(f=f))


def test_unknown_bike_and_wrong_suffix(tmp_path):
    with pytest.raises(ParameterError, match=r"^bike: no built-in bicycle or file named 'nope'"):
        load("nope")
    f = tmp_path / "bike.json"
    f.write_text("{}")
    with pytest.raises(ParameterError, match=r"must be a \.toml file"):
        load(f)


def test_replace_validates():
    p = load("benchmark")
    assert p.replace(c=0.1)["c"] == 0.1
    assert p.replace(lam=0.2)["lambda"] == 0.2
    with pytest.raises(ParameterError, match=r"^parameter 'mH'"):
        p.replace(mH=-4.0)


def test_cli_bad_bike_file_is_one_line_exit_2(tmp_path):
    f = tmp_path / "neg.toml"
    f.write_text(_toml({**load("benchmark").values, "mR": -2.0}))
    proc = subprocess.run(
        [sys.executable, "-m", "whipple", "stability", "--bike", str(f)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1
    assert proc.stderr.startswith("whipple: parameter 'mR': must be positive, got -2.0 kg")


def test_unchanged_converted_file_is_not_modified(capsys, tmp_path):
    # Issue 26 item 13: design params wrote typical_p17.toml, which loaded back as
    # "typical (modified)": its values are the built-in's to 9e-16 (rounding).
    from tests.cli_helpers import run

    code, _, err = run(capsys, "design", "params", "--design", "typical", "--out",
                       tmp_path / "typical.toml")  # fmt: skip
    assert code == 0, err
    code, out, err = run(capsys, "stability", "--bike", tmp_path / "typical_p17.toml")
    assert code == 0, err
    assert out.splitlines()[0].startswith("bicycle: typical (file ")
    assert "modified" not in out and "values differ" not in out


def test_edited_file_is_still_modified(tmp_path):
    from whipple.linear.parameters import ParameterSet, load, to_toml

    p = load("benchmark")
    f = tmp_path / "b.toml"
    f.write_text(to_toml(ParameterSet(values={**p.values, "w": p["w"] * (1 + 1e-9)},
                                      name="benchmark")))  # fmt: skip
    assert load(f).name == "benchmark (modified)"
