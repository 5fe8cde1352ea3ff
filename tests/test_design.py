"""Physical designs (F1) -> benchmark and 17-parameter files (F2) -> F_CO, and the CLI."""

from __future__ import annotations

import json
import math
import re
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

from whipple.cli import _Parser
from whipple.cli.design import add_design_parser
from whipple.design import papadopoulos as pap
from whipple.design.loading import load, load_assemblies
from whipple.design.physical import (
    Body,
    combine,
    design_to_parameters,
    typical_design,
    wheel_inertia,
)
from whipple.design.sensitivity import range_ends
from whipple.linear.parameters import InertiaWarning, ParameterError, file_kind


def benchmark_f1() -> dict:
    """An F1 description whose bodies are exactly the benchmark's (Meijaard 2007 Table 1)."""
    lam = math.pi / 10
    rF, c = 0.35, 0.08
    offset = rF * math.sin(lam) - c * math.cos(lam)
    return {
        "name": "benchmark-f1",
        "frame": {
            "wheelbase": 1.02, "head_angle": 90 - 18.0, "fork_offset": offset, "mass": 85.0,
            "cm": [0.3, 0.9], "inertia": {"xx": 9.2, "yy": 11.0, "zz": 2.8, "xz": 2.4},
        },
        "fork": {
            "mass": 4.0, "cm": [0.9, 0.7],
            "inertia": {"xx": 0.05892, "yy": 0.06, "zz": 0.00708, "xz": -0.00756},
        },
        "wheels": {
            "rear": {"radius": 0.3, "mass": 2.0, "inertia": [0.0603, 0.12]},
            "front": {"radius": 0.35, "mass": 3.0, "inertia": [0.1405, 0.28]},
        },
        "rider": {"mass": 0.0},
    }  # fmt: skip


def test_f1_of_the_benchmark_reproduces_table_1():
    # Section IV: F1 (head angle, fork rake, ...) -> F2; trail c = (r_F sin - offset) / cos.
    p = design_to_parameters(benchmark_f1())
    ref = load("benchmark")
    for k, v in ref.values.items():
        assert p[k] == pytest.approx(v, rel=1e-12, abs=1e-15), k
    e = range_ends(p)
    assert e.low == pytest.approx(4.29238253634111, rel=1e-10)
    assert e.high == pytest.approx(6.02426201538837, rel=1e-10)


def test_rider_and_bag_are_added_by_parallel_axes():
    # Two 1 kg points 1 m apart: centre midway, Iyy = 2 * 0.5^2 = 0.5 kg m^2.
    b = combine([Body(1, 0, 0, 0, 0, 0, 0), Body(1, 1, -1, 0, 0, 0, 0)])
    assert (b.mass, b.x, b.z) == (2, 0.5, -0.5)
    assert b.ixx == pytest.approx(0.5) and b.izz == pytest.approx(0.5)
    assert b.iyy == pytest.approx(1.0) and b.ixz == pytest.approx(0.5)  # -sum m dx dz
    doc = benchmark_f1()
    doc["extra"] = [{"mass": 2.0, "cm": [1.0, 1.0], "assembly": "front"}]
    p = design_to_parameters(doc)
    assert p["mH"] == 6.0
    assert p["xH"] == pytest.approx((0.9 * 4 + 1.0 * 2) / 6, rel=1e-13)


def test_wheel_from_tyre_and_rim():
    # A ring only (tyre + rim at r - section/2): spin = m r^2, diametral = spin / 2.
    _, m, dia, spin = wheel_inertia(
        {"radius": 0.35, "tyre_mass": 0.5, "rim_mass": 0.5, "tyre_section": 0.04}
    )
    assert m == 1.0 and spin == pytest.approx(0.33**2, rel=1e-13)
    assert dia == pytest.approx(0.5 * 0.33**2, rel=1e-13)


def test_typical_design_has_orders_of_magnitude_right():
    p = typical_design()
    total = p["mR"] + p["mB"] + p["mH"] + p["mF"]
    assert 80 < total < 110  # kg, bicycle + rider + bag
    assert 0.05 < p["c"] < 0.09  # trail from head angle 71 deg, offset 45 mm
    e = range_ends(p)
    assert 3.0 < e.low < 8.0 and e.low_test == "RH" and e.high_test == "E"


@pytest.mark.parametrize(
    ("path", "value", "name"),
    [
        (("frame", "wheelbase"), 0.6, "frame.wheelbase"),  # wheels would overlap
        (("frame", "head_angle"), 0.0, "frame.head_angle"),
        (("frame", "fork_offset"), 0.4, "frame.fork_offset"),
        (("frame", "mass"), -1.0, "frame.mass"),
        (("fork", "cm"), [0.9, -0.1], "fork.cm"),
        (("wheels", "rear", "radius"), 0.0, "wheels.rear.radius"),
        (("wheels", "front", "inertia"), [0.1, 0.3], "wheels.front.inertia"),
    ],
)
def test_unbuildable_designs_name_the_entry(path, value, name):
    doc = benchmark_f1()
    t = doc
    for key in path[:-1]:
        t = t[key]
    t[path[-1]] = value
    with pytest.raises(ParameterError, match=rf"^parameter '{name}':"):
        design_to_parameters(doc)


def run(argv: list[str]) -> int:
    parser = _Parser(prog="whipple")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    add_design_parser(sub)
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_chain_f1_f2_fco(tmp_path, capsys):
    f2 = tmp_path / "F2.toml"
    assert run(["design", "params", "--design", "typical", "--out", str(f2)]) == 0
    p = load(f2)  # readable by linear.parameters.load
    assert p.values == typical_design().values
    q = load_assemblies(tmp_path / "F2_p17.toml")  # the per-assembly 17 (report, App. A)
    assert q.values["m_r"] + q.values["m_f"] == pytest.approx(
        p["mR"] + p["mB"] + p["mH"] + p["mF"], rel=1e-13
    )
    assert load(tmp_path / "F2_p17.toml").values == pytest.approx(p.values, rel=1e-12, abs=1e-15)
    fco = tmp_path / "FCO.json"
    assert run(["design", "coefficients", "--bike", str(f2), "--out", str(fco)]) == 0
    rep = json.loads(fco.read_text())
    assert rep["limiting_tests"][0] == ["RH", "E"]
    assert rep["stable_ranges"][0][0] == pytest.approx(range_ends(p).low, rel=1e-12)
    # The 17-parameter file gives the same F_CO.
    fco2 = tmp_path / "FCO2.json"
    run(["design", "coefficients", "--bike", str(tmp_path / "F2_p17.toml"), "--out", str(fco2)])
    rep2 = json.loads(fco2.read_text())
    assert rep2["level"] in ("benchmark", "assemblies17")
    assert rep2["stable_ranges"][0][0] == pytest.approx(rep["stable_ranges"][0][0], rel=1e-12)


def test_cli_sensitivity_and_optimise(tmp_path, capsys):
    csv = tmp_path / "s.csv"
    png = tmp_path / "s.png"
    assert run(["design", "sensitivity", "--bike", "benchmark", "--out", str(csv),
                "--plot", str(png)]) == 0  # fmt: skip
    lines = csv.read_text().splitlines()
    assert len(lines) == 27 and lines[0].startswith("parameter,unit")
    assert png.stat().st_size > 10_000
    assert "NO" not in capsys.readouterr().out.split("fd ok")[1]
    best = tmp_path / "best.toml"
    assert run(["design", "optimise", "--bike", "benchmark", "--out", str(best),
                "--steps", "5"]) == 0  # fmt: skip
    text = best.read_text()
    assert text.count("\n#    ") >= 3  # steps recorded as comments
    b = load(best)
    assert range_ends(b).width > range_ends(load("benchmark")).width
    with pytest.raises(SystemExit):  # argparse usage error -> _UsageError in whipple
        pass_through_usage(["design", "optimise", "--bike", "benchmark", "--out", "x.toml",
                            "--steps", "0"])  # fmt: skip


def pass_through_usage(argv):
    import argparse

    parser = argparse.ArgumentParser(prog="whipple", exit_on_error=True)
    sub = parser.add_subparsers(dest="command", required=True)
    add_design_parser(sub)
    parser.parse_args(argv)


def test_cli_errors_name_the_option(tmp_path, capsys):
    with pytest.raises(ValueError, match=r"^parameter 'frame.wheelbase'"):
        doc = tmp_path / "bad.toml"
        doc.write_text(
            (Path(__file__).parents[1] / "linear/data/typical_design.toml")
            .read_text()
            .replace("wheelbase = 1.05", "wheelbase = 0.5")
        )
        run(["design", "params", "--design", str(doc), "--out", str(tmp_path / "o.toml")])
    with pytest.raises(ValueError, match=r"^--out:"):
        run(["design", "coefficients", "--bike", "benchmark", "--out", str(tmp_path / "no/x")])
    capsys.readouterr()
    with pytest.raises(ValueError, match=r"^--plot:"):
        run(["design", "sensitivity", "--bike", "benchmark", "--plot", "x.jpg"])
    assert capsys.readouterr().out == ""  # refused before any table is printed


@pytest.mark.parametrize(
    ("fname", "check"),
    [
        ("gyro_free_stable", "gyro"),
        ("negative_trail_stable", "trail"),
        ("benchmark_widened", "wide"),
    ],
)
def test_special_designs_in_docs_are_self_stable(fname, check):
    # Section IV: Hand showed self-stability without gyroscopic effects and with
    # negative trail; the searched designs are built-ins (linear/data/designs/).
    with warnings.catch_warnings():
        warnings.simplefilter("error", InertiaWarning)
        p = load(fname)
    e = range_ends(p)
    assert np.isfinite(e.low)
    q = pap.from_parameter_set(p)
    if check == "gyro":
        assert q["S_f"] + q["S_r"] < 1e-8  # kg m: no spin momentum to speak of
        assert pap.coefficients(q).d3 < 1e-6
    elif check == "trail":
        assert p["c"] < 0
    else:
        assert e.width > range_ends(load("benchmark")).width


# --- Every table's keys are checked (issue 13 review): a misspelt key is refused, never
# silently ignored. Before, `rim_mas = 0.55` in [wheels.rear] of the typical design gave
# rc = 0 and moved the stable range from 6.158890-11.360985 to 6.170422-10.957501 m/s.

TYPICAL_F1 = Path(__file__).parents[1] / "linear" / "data" / "typical_design.toml"

_WHEEL_EXPECTED = (
    "radius, mass, inertia, tyre_mass, rim_mass, spokes_mass, hub_mass, tyre_section, "
    "hub_radius, hub_width"
)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (  # [wheels.rear], a nested table of [wheels]
            "rim_mass = 0.55",
            "rim_mas = 0.55",
            f"parameter 'wheels.rear.rim_mas': unknown key (expected one of {_WHEEL_EXPECTED})",
        ),
        (
            "wheelbase = 1.05",
            "wheelbse = 1.05",
            "parameter 'frame.wheelbse': unknown key (expected one of wheelbase, head_angle, "
            "fork_offset, mass, cm, inertia, gyration)",
        ),
        (
            "[fork]",
            '[fork]\ncolour = "red"',
            "parameter 'fork.colour': unknown key (expected one of mass, cm, inertia, gyration)",
        ),
        (
            "torso_lean = 20.0",
            "torso_lean = 20.0\ntorso_angle = 20.0",
            "parameter 'rider.torso_angle': unknown key (expected one of mass, cm, inertia, "
            "gyration, height, hip, bottom_bracket, torso_lean)",
        ),
        (  # [[extra]]: the first entry is extra[0]
            'assembly = "front"',
            'assembly = "front"\ncolour = "black"',
            "parameter 'extra[0].colour': unknown key (expected one of name, mass, cm, "
            "assembly, inertia, gyration)",
        ),
        (  # the gyration list written as an inline table of the wrong name
            "gyration = [0.15, 0.15, 0.08]",
            "inertia = { xx = 0.08, yy = 0.08, zz = 0.02, xy = 0.0 }",
            "parameter 'fork.inertia.xy': unknown key (expected one of xx, yy, zz, xz)",
        ),
        (
            "[wheels.front]",
            "[wheels.middle]\nradius = 0.3\n\n[wheels.front]",
            "parameter 'wheels.middle': unknown key (expected one of rear, front)",
        ),
        (
            "g = 9.81",
            "g = 9.81\ngravity = 9.81",
            "parameter 'gravity': unknown key (expected one of name, source, g, frame, fork, "
            "wheels, rider, extra)",
        ),
    ],
)
def test_unknown_keys_in_every_table_are_refused(tmp_path, capsys, old, new, message):
    from whipple.cli import main
    from whipple.design.physical import load_design

    text = TYPICAL_F1.read_text()
    assert text.count(old) == 1
    f = tmp_path / "bad.toml"
    f.write_text(text.replace(old, new))
    doc = tomllib.loads(f.read_text())
    with pytest.raises(ParameterError) as exc:  # the library, on the parsed document
        design_to_parameters(doc)
    assert str(exc.value) == message
    with pytest.raises(ParameterError) as exc:  # ... and on reading the file
        load_design(f)
    assert str(exc.value) == message
    capsys.readouterr()
    assert main(["stability", "--bike", str(f)]) == 2  # the CLI: exit 2, one line
    out = capsys.readouterr()
    assert out.out == ""
    assert out.err == f"whipple: {message}\n"


@pytest.mark.parametrize(
    ("table", "add", "name", "other"),
    [
        # A wheel is mass + inertia or a tyre/rim description: not both.
        (("wheels", "rear"), {"tyre_mass": 0.5}, "wheels.rear.tyre_mass", "wheels.rear.mass"),
        # A rider is lumped or a posture: not both.
        (("rider",), {"cm": [0.3, 1.2], "height": 1.8}, "rider.height", "rider.cm"),
        # A body's inertia is a tensor or radii of gyration: not both.
        (("frame",), {"gyration": [0.3, 0.35, 0.25]}, "frame.gyration", "frame.inertia"),
        (
            ("extra", 0),
            {"inertia": {"xx": 1.0, "yy": 1.0, "zz": 1.0}, "gyration": [0.1, 0.1, 0.1]},
            "extra[0].gyration",
            "extra[0].inertia",
        ),
    ],
)
def test_two_descriptions_in_one_table_are_refused(table, add, name, other):
    doc = benchmark_f1()
    doc["extra"] = [{"mass": 1.0, "cm": [1.0, 1.0]}]
    t = doc
    for key in table:
        t = t[key]
    t.update(add)
    start = f"parameter '{name}': cannot be combined with {other} ("
    with pytest.raises(ParameterError, match="^" + re.escape(start)):
        design_to_parameters(doc)


def test_direct_table_readers_check_their_keys():
    with pytest.raises(ParameterError, match=r"^parameter 'wheel.spoke_mass': unknown key"):
        wheel_inertia({"radius": 0.35, "rim_mass": 0.5, "spoke_mass": 0.3})
    with pytest.raises(ParameterError, match=r"^parameter 'wheel.inertia': missing"):
        wheel_inertia({"radius": 0.35, "mass": 2.0})  # mass alone is not a tyre/rim wheel
    from whipple.design.physical import rider_body

    with pytest.raises(ParameterError, match=r"^parameter 'rider.hip_point': unknown key"):
        rider_body({"mass": 70.0, "hip_point": [0.3, 1.0]})
    # A rider of mass 0 is no rider, but a misspelt key is still refused.
    assert rider_body({"mass": 0.0, "height": 1.8}) is None
    with pytest.raises(ParameterError, match=r"^parameter 'rider.heigth': unknown key"):
        rider_body({"mass": 0.0, "heigth": 1.8})


def test_extra_gyration_is_used_not_ignored():
    # An [[extra]] entry's radii of gyration were ignored (a point mass) unless `inertia`
    # was given. 2 kg at radii 0.1, 0.2, 0.3 m adds m k^2 = 0.02, 0.08, 0.18 kg m^2 about
    # its own centre, on top of the point-mass parallel-axis terms.
    doc = benchmark_f1()
    doc["extra"] = [{"mass": 2.0, "cm": [1.0, 1.0], "assembly": "front"}]
    point = design_to_parameters(doc)
    doc["extra"][0]["gyration"] = [0.1, 0.2, 0.3]
    body = design_to_parameters(doc)
    for k, add in (("IHxx", 0.02), ("IHyy", 0.08), ("IHzz", 0.18)):
        assert body[k] - point[k] == pytest.approx(add, abs=1e-8), k
    assert body["IHxz"] == pytest.approx(point["IHxz"], abs=1e-15)


def _repo_f1_files() -> list[Path]:
    root = Path(__file__).parents[1]
    found = []
    for sub in ("linear/data", "tests/data", "docs"):
        for f in sorted((root / sub).rglob("*.toml")):
            if file_kind(tomllib.loads(f.read_text())) == "design":
                found.append(f)
    return found


def test_every_f1_file_in_the_repo_still_loads():
    from whipple.design.physical import design_from_file

    files = _repo_f1_files()
    assert TYPICAL_F1 in files
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for f in files:
            design_from_file(f)
        p = design_from_file("typical")  # the built-in name
    e = range_ends(p)
    assert e.low == pytest.approx(6.158890, abs=5e-7)
    assert e.high == pytest.approx(11.360985, abs=5e-7)


def test_skate_sensitivity_is_the_closed_form_derivative():
    # docs/design_iteration.md, Limits. Papadopoulos (1987), section IV, Fig. 3: the skate
    # bicycle (m_f = 0, S_f = S_r = 0), stable from 0.515386 m/s (RH) to infinity.
    # Independent check: the report's closed-form coefficients (Appendix C) of the
    # whole-bicycle totals, which do not depend on any wheel/frame split; the low end by
    # central differences in S_f there is -0.4228415 (m/s)/(kg m).
    from whipple.design import assemblies as A
    from whipple.design.parameterisation import resolve
    from whipple.design.sensitivity import sensitivity_table
    from whipple.linear.stability import stable_ranges

    lv = resolve("skate")
    base = dict(lv.values)

    def low(s_f: float) -> float:
        c = pap.coefficients(A.totals({**base, "S_f": s_f}))
        return float(stable_ranges(c).low[0])

    assert low(0.0) == pytest.approx(0.515386155, abs=1e-9)
    h = 1e-5
    closed = (low(h) - low(-h)) / (2 * h)
    assert closed == pytest.approx(-0.4228415, abs=2e-7)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the skate's default wheels
        t = sensitivity_table(lv)
    rows = {r.name: r for r in t.rows}
    assert not [r.name for r in t.rows if not r.fd_ok()]  # through the totals
    assert rows["m_f"].fd_ok()
    # The one-sided finite difference is the closed-form derivative ...
    assert rows["S_f"].fd_low == pytest.approx(closed, rel=1e-6)
    # ... and so is the exact column, taken through the totals (design.assemblies.totals),
    # which no wheel/frame split enters (it was 6.5e-4 off through the 25).
    assert rows["S_f"].d_low == pytest.approx(closed, rel=1e-6)
