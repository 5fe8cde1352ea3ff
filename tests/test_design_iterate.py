"""``whipple design sensitivity`` and ``design optimise`` as a designer uses them.

Papadopoulos (1987), section IV, "Computer evaluation", program (c): "Starting with an
initial file at the F1 level or the F2 level ... choose a more stable design which is
slightly altered from the initial case, and repeat the process." The optimiser runs at
each level (25 benchmark parameters, 17 per-assembly, F1 design) with variables named in
that level, writes its result at that level, and says which variables ended on a bound.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
import tomllib

import numpy as np
import pytest

from tests.cli_helpers import run, strict_json
from whipple.cli import main
from whipple.design.loading import load, load_assemblies
from whipple.design.optimise import (
    OBJECTIVES,
    load_config,
    optimise,
    parse_vary,
    resolve_bounds,
)
from whipple.design.parameterisation import design_to_toml, resolve
from whipple.design.physical import design_to_parameters, load_design
from whipple.design.sensitivity import range_ends
from whipple.linear.parameters import file_kind

BENCH_LOW, BENCH_HIGH = 4.29238253634111, 6.02426201538837


@pytest.fixture(scope="module")
def file17(tmp_path_factory):
    from whipple.design import assemblies as asm

    path = tmp_path_factory.mktemp("p17") / "bench17.toml"
    path.write_text(asm.to_toml(asm.from_parameter_set(load("benchmark"))))
    return path


def _check_on_bound(res) -> None:
    final = res.final
    for k, (lo, hi) in res.bounds.items():
        v = final.values[k]
        assert lo - 1e-12 <= v <= hi + 1e-12
        side = res.on_bound.get(k)
        if side == "lower":
            assert v == pytest.approx(lo, abs=1e-9 * (hi - lo))
        elif side == "upper":
            assert v == pytest.approx(hi, abs=1e-9 * (hi - lo))
        else:
            assert lo + 1e-9 * (hi - lo) < v < hi - 1e-9 * (hi - lo), k


# ------------------------------------------------------------------ the library, each level


def test_optimise_25_widens_and_names_the_bound_variables():
    # Benchmark 4.2924-6.0243 m/s (width 1.7319); default variables w, c, lambda, xB,
    # zB, xH, zH (docs/design.md). Measured (10 steps): 2.018 m/s to no upper end, with
    # w, lambda at their lower and c, xB, zB at their upper bounds.
    res = optimise(load("benchmark"), "widen", steps=10)
    assert res.level.kind == "benchmark"
    assert res.steps[0].objective == pytest.approx(-(BENCH_HIGH - BENCH_LOW), rel=1e-10)
    assert res.final.objective < res.steps[0].objective - 5.0
    e = range_ends(res.best)
    assert e.low < 2.1 and math.isinf(e.high)
    assert {"w", "c", "lambda"} <= set(res.on_bound)
    assert res.on_bound["c"] == "upper" and res.on_bound["w"] == "lower"
    _check_on_bound(res)


def test_optimise_17_in_its_own_names(file17):
    # Default 17-level variables c_r, c_f, lambda, l_r, h_r. Measured (10 steps):
    # 1.87 m/s to no upper end; c_f and l_r upper, h_r lower.
    lv = resolve(file17)
    assert lv.kind == "assemblies17"
    res = optimise(lv, "widen", steps=10)
    assert set(res.bounds) == {"c_r", "c_f", "lambda", "l_r", "h_r"}
    assert res.final.objective < res.steps[0].objective - 3.0
    assert res.on_bound.get("c_f") == "upper"
    _check_on_bound(res)
    assert set(res.level.values) == set(lv.values)  # still the 17 and g


def test_optimise_f1_lowers_the_weave_with_user_variables():
    # Typical F1 design: weave 6.159 m/s. Head angle and fork offset only.
    lv = resolve("typical")
    bounds = {"frame.head_angle": (66.0, 76.0), "frame.fork_offset": (0.02, 0.06)}
    res = optimise(lv, "lower-weave", steps=15, bounds=bounds)
    assert res.steps[0].low == pytest.approx(6.158890455597569, rel=1e-9)
    assert res.final.low < res.steps[0].low - 0.3
    assert res.final.high - res.final.low >= 0.45
    _check_on_bound(res)
    # The result is an F1 design with only the two entries changed.
    changed = {k for k in lv.values if res.level.values[k] != lv.values[k]}
    assert changed <= set(bounds) and changed


@pytest.mark.parametrize("objective", ["raise-capsize", "cover"])
def test_other_objectives_improve(objective):
    res = optimise(
        load("benchmark"), objective, steps=8, vcap=20.0, target=(3.0, 8.0), min_width=0.5
    )
    assert res.final.objective < res.steps[0].objective
    if objective == "raise-capsize":
        assert res.final.high > BENCH_HIGH + 1.0
    else:  # target 3-8 m/s: start misses 1.29 below and 1.98 above, objective 5.58 m^2/s^2
        assert res.steps[0].objective == pytest.approx(
            (BENCH_LOW - 3) ** 2 + (8 - BENCH_HIGH) ** 2, rel=1e-9
        )
        assert res.final.objective < 0.1


# ------------------------------------------------------------------ variables, bounds, errors


def test_variables_defaults_and_errors_name_the_option_and_variable():
    lv = resolve("typical")
    b = resolve_bounds(lv, {"extra.0.mass": None, "frame.head_angle": None})
    assert b["extra[0].mass"] == pytest.approx((1.8, 2.2))  # +-10 % of 2 kg
    assert b["frame.head_angle"] == (64.0, 84.0)  # the level's default
    with pytest.raises(ValueError, match=r"^--vary: variable 'frame.angle': not a parameter"):
        resolve_bounds(lv, {"frame.angle": None}, "--vary")
    with pytest.raises(ValueError, match=r"^--vary: variable 'c': LO 0.2 must be below HI 0.1"):
        resolve_bounds(resolve("benchmark"), {"c": (0.2, 0.1)}, "--vary")
    with pytest.raises(ValueError, match=r"^--vary: variable 'c': given bounds .* exclude"):
        resolve_bounds(resolve("benchmark"), {"c": (0.1, 0.2)}, "--vary")
    with pytest.raises(ValueError, match=r"^--vary: variable 'c': '1:1': LO 1.0 must be below"):
        parse_vary(["c=1:1"])
    with pytest.raises(ValueError, match=r"^--vary: variable 'c': '0.1' must be LO:HI"):
        parse_vary(["c=0.1"])
    with pytest.raises(ValueError, match=r"^--vary: variable 'c' given twice"):
        parse_vary(["c", "c=0:1"])
    with pytest.raises(ValueError, match=r"^target:"):
        optimise(load("benchmark"), "cover")
    # Default bounds that exclude the start say so and how to give others.
    wide = load("benchmark").replace(c=0.2)
    with pytest.raises(ValueError, match=r"variable 'c': default bounds .* give c=LO:HI"):
        optimise(wide)


def test_config_file_sets_variables_objective_and_steps(tmp_path):
    cfg = tmp_path / "opt.toml"
    cfg.write_text(
        "[optimise]\n"
        'objective = "lower-weave"\nsteps = 4\nmin_width = 0.8\n'
        'vary = {frame.head_angle = [66, 76], "frame.fork_offset" = [0.02, 0.06], '
        "fork.cm.x = true}\n"
    )
    c = load_config(cfg)
    assert c["vary"] == {
        "frame.head_angle": (66.0, 76.0),
        "frame.fork_offset": (0.02, 0.06),
        "fork.cm.x": None,
    }
    assert (c["objective"], c["steps"], c["min_width"]) == ("lower-weave", 4, 0.8)
    bad = tmp_path / "bad.toml"
    bad.write_text("[optimise]\nvary = {c = [0.1]}\n")
    with pytest.raises(ValueError, match=r"^--config: .* \[optimise\] vary: variable 'c' must"):
        load_config(bad)
    bad.write_text("[optimise]\nspeed = 3\n")
    with pytest.raises(ValueError, match=r"unknown key 'speed'"):
        load_config(bad)


def test_design_toml_round_trips():
    doc = load_design("typical")
    assert tomllib.loads(design_to_toml(doc, ["a comment"])) == doc


# ------------------------------------------------------------------ the commands


def test_cli_sensitivity_text_csv_json_at_each_level(capsys, tmp_path, file17):
    code, out, _ = run(capsys, "design", "sensitivity", "--bike", "typical")
    assert code == 0 and "level design" in out and "frame.head_angle" in out
    assert "per unit" in out and "elasticity" in out
    assert " NO" not in out.split("fd ok", 1)[1]
    table = tmp_path / "s.csv"
    code, out, _ = run(capsys, "design", "sensitivity", "--bike", str(file17), "--out", str(table))
    assert code == 0
    rows = list(csv.DictReader(io.StringIO(table.read_text())))
    assert [r["parameter"] for r in rows][:3] == ["m_r", "l_r", "h_r"] and len(rows) == 18
    assert {"per_unit_dwidth_dq", "elasticity_width"} <= set(rows[0])
    code, out, _ = run(capsys, "design", "sensitivity", "--bike", "benchmark", "--json")
    d = strict_json(out)
    assert d["level"] == "benchmark" and len(d["rows"]) == 26
    assert set(d["rows"][0]) >= {"per_unit", "elasticity", "finite_difference"}
    assert "per unit" in d["labels"]["per_unit"] and "(q/v)" in d["labels"]["elasticity"]
    code, out, _ = run(
        capsys, "design", "sensitivity", "--bike", "typical", "--level", "benchmark", "--json"
    )
    assert strict_json(out)["level"] == "benchmark"


def test_cli_sensitivity_no_upper_end_is_infinity_and_null(capsys):

    widened = "benchmark_widened"
    code, out, _ = run(capsys, "design", "sensitivity", "--bike", str(widened))
    assert code == 0 and "∞" in out and "nan" not in out and "inf" not in out
    code, out, _ = run(capsys, "design", "sensitivity", "--bike", str(widened), "--json")
    assert strict_json(out)["stable_range"]["high"] is None


@pytest.mark.parametrize("level", ["benchmark", "assemblies17", "design"])
def test_cli_optimise_writes_its_level(capsys, tmp_path, file17, level):
    bike = {"benchmark": "benchmark", "assemblies17": str(file17), "design": "typical"}[level]
    best = tmp_path / "best.toml"
    code, out, err = run(
        capsys, "design", "optimise", "--bike", bike, "--out", str(best), "--steps", "5", "--json"
    )
    assert code == 0, err
    d = strict_json(out)
    assert d["level"] == level
    assert d["final"]["objective"] < d["start"]["objective"]
    assert sorted(k for k, v in d["variables"].items() if v["on_bound"]) == d["on_bound"]
    text = best.read_text()
    assert "# ended on a bound: " in text and text.count("\n#    ") >= 3
    doc = tomllib.loads(text)
    kind = file_kind(doc)
    if level == "benchmark":
        assert kind == "parameters"
        p = load(best)
    elif level == "assemblies17":
        from whipple.design import assemblies as asm

        assert kind == "assemblies17"
        p = asm.to_parameter_set(load_assemblies(best))
    else:
        assert kind == "design"
        p = design_to_parameters(load_design(best))
    e = range_ends(p)
    assert e.low == pytest.approx(d["final"]["low"], rel=1e-9)
    # The written file is a valid --bike of the same level.
    code, out, _ = run(capsys, "design", "sensitivity", "--bike", str(best), "--json")
    assert code == 0 and strict_json(out)["level"] == level


def test_cli_optimise_vary_and_config(capsys, tmp_path):
    cfg = tmp_path / "opt.toml"
    cfg.write_text('[optimise]\nobjective = "cover"\ntarget = [3.0, 7.0]\nvary = {c = [0, 0.12]}\n')
    best = tmp_path / "b.toml"
    argv = ["design", "optimise", "--bike", "benchmark", "--out", str(best), "--json"]
    code, out, err = run(capsys, *argv, "--config", str(cfg), "--steps", "6")
    assert code == 0, err
    d = strict_json(out)
    assert d["objective"] == "cover" and list(d["variables"]) == ["c"]
    assert d["settings"]["target"] == [3.0, 7.0] and d["settings"]["steps"] == 6
    # --vary overrides the config's vary.
    code, out, err = run(capsys, *argv, "--config", str(cfg), "--vary", "lambda=0.2:0.4")
    assert code == 0 and list(strict_json(out)["variables"]) == ["lambda"]


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--vary", "nope"], "whipple: --vary: variable 'nope': not a parameter"),
        (["--vary", "c=0.2:0.1"], "whipple: --vary: variable 'c': '0.2:0.1': LO 0.2 must"),
        (["--vary", "c=0.1:0.2"], "whipple: --vary: variable 'c': given bounds [0.1, 0.2]"),
        (["--objective", "cover"], "whipple: --target: the cover objective needs"),
        (["--target", "5:1", "--objective", "cover"], "whipple: --target: '5:1': LO 5.0"),
    ],
)
def test_cli_optimise_bad_input_is_one_line_exit_2(capsys, tmp_path, extra, message):
    out = tmp_path / "x.toml"
    code, _, err = run(
        capsys, "design", "optimise", "--bike", "benchmark", "--out", str(out), *extra
    )
    assert code == 2 and err.startswith(message) and err.count("\n") == 1, err
    assert not out.exists()


def test_cli_refuses_the_whole_bicycle_17_file(capsys, tmp_path):
    from whipple.design import papadopoulos as pap

    old = tmp_path / "old17.toml"
    old.write_text(pap.to_toml(pap.from_parameter_set(load("benchmark"))))
    code, _, err = run(capsys, "design", "sensitivity", "--bike", str(old))
    assert code == 2 and "whole-bicycle 17-parameter file" in err


def test_invalid_toml_is_the_same_one_line_as_for_every_other_command(capsys, tmp_path):
    # resolve() used to parse the file itself and said "cannot read" where every
    # load-based command says "is not valid TOML".
    bad = tmp_path / "bad.toml"
    bad.write_text("[rear\n")
    errs = []
    optimise = ("design", "optimise", "--out", str(tmp_path / "x.toml"))
    for argv in (("design", "sensitivity"), optimise, ("stability",)):
        code, _, err = run(capsys, *argv, "--bike", str(bad))
        assert code == 2 and err.count("\n") == 1, err
        errs.append(err)
    assert errs[0].startswith(f"whipple: bike: {bad} is not valid TOML (")
    assert errs[0] == errs[1] == errs[2]


def test_objectives_are_documented():
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "design_iteration.md").read_text()
    for name in OBJECTIVES:
        assert f"`{name}`" in doc


def test_builtin_designs_keep_their_level(capsys):
    # linear/data/designs/skate.toml is a per-assembly file (Fig. 3 skate bicycle,
    # m_f = 0): its table is in the 17, not in the 26 it converts to.
    from whipple.linear.parameters import builtin_names

    if "skate" not in builtin_names():
        pytest.skip("no built-in skate design")
    assert resolve("skate").kind == "assemblies17"
    assert resolve("benchmark_widened").kind == "benchmark"
    code, _, err = run(
        capsys, "design", "sensitivity", "--bike", "benchmark", "--json", "--out", "-"
    )
    assert code == 2 and err.startswith("whipple: --json: ")


# ----------------------------------------------------------- issue 13 review defects


def _coeff_ranges(bike: str):
    """Every stable range from ``linear.stability.stable_ranges`` directly (m/s)."""
    from whipple.linear.polynomial import coefficients
    from whipple.linear.stability import stable_ranges

    r = stable_ranges(coefficients(resolve(bike, None).benchmark_values()))
    return [(float(a), float(b)) for a, b in zip(r.low, r.high, strict=True) if math.isfinite(a)]


def test_sensitivity_beyond_physical_limit_warns_flags_and_summarises_fd(capsys):
    ranges = _coeff_ranges("benchmark_gyro_free")
    assert ranges[0][0] > 100.0  # 1438404.93 m/s, far beyond PHYSICAL_SPEED_LIMIT
    code, out, err = run(capsys, "design", "sensitivity", "--bike", "benchmark_gyro_free")
    assert code == 0
    assert "beyond the physical speed limit" in out
    assert "physical speed limit of 100 m/s" in err and "warning" in err
    n_no = sum(1 for line in out.splitlines() if line.rstrip().endswith("NO"))
    # 2 of 26 measured (IBxx, IHxx: derivatives ~0 beside the low end's D/RH kink); 18
    # before issue 27, when stability's e2 kept 3 digits (Appendix C closed form now).
    assert 1 <= n_no <= 4
    assert f"warning: finite-difference check failed for {n_no} of 26 rows" in err
    assert "beyond the physical speed limit" in err.splitlines()[-1]  # the cause, same line
    code, out, err = run(capsys, "design", "sensitivity", "--bike", "benchmark_gyro_free", "--json")
    doc = json.loads(out)
    assert doc["beyond_physical_limit"] is True and doc["physical_speed_limit"] == 100.0
    assert doc["fd_check"]["rows_failed"] == n_no
    assert doc["fd_check"]["max_relative_difference"] > 0.05
    assert "finite-difference check failed" in err


def test_gyro_free_derivatives_are_right_and_so_are_the_small_step_differences():
    # The exact d high/dq of w and c against central differences: 1e-2 agrees within 2 %;
    # since issue 27 e2 (~1e-10) keeps all its digits (Appendix C's closed form where the
    # matrices' mixed determinant cancels), so the 1e-6 step agrees too (noise before).
    from whipple.design.sensitivity import sensitivity_table

    lv = resolve("benchmark_gyro_free", None)
    big = sensitivity_table(lv, names=("w", "c"), rel_step=1e-2)
    for r in big.rows:
        assert r.fd_high == pytest.approx(r.d_high, rel=0.02)
    small = sensitivity_table(lv, names=("w", "c"), rel_step=1e-6)
    for r in small.rows:
        assert r.fd_high == pytest.approx(r.d_high, rel=1e-4)


def test_two_ranges_sensitivity_says_which_range_and_lets_the_user_choose(capsys):
    ranges = _coeff_ranges("two_stable_ranges")
    assert len(ranges) == 2
    assert ranges[0] == pytest.approx((3.277590, 4.345530), abs=1e-6)
    assert ranges[1][0] == pytest.approx(6.410484, abs=1e-6) and math.isinf(ranges[1][1])
    code, out, _ = run(capsys, "design", "sensitivity", "--bike", "two_stable_ranges")
    assert "range used: 1 of 2 stable ranges" in out and "2: 6.410484 m/s (RH)" in out
    code, out, _ = run(
        capsys, "design", "sensitivity", "--bike", "two_stable_ranges", "--json", "--range", "2"
    )
    doc = json.loads(out)
    assert doc["range_used"]["number"] == 2 and doc["range_used"]["index"] == 1
    assert doc["range_used"]["low"] == pytest.approx(ranges[1][0], rel=1e-12)
    assert doc["range_used"]["high"] is None
    assert doc["other_ranges"][0]["low"] == pytest.approx(ranges[0][0], rel=1e-12)
    assert doc["fd_check"]["rows_failed"] == 0
    # d low/d w of range 2 against central differences of stable_ranges (step 1e-6 m).
    from whipple.linear.polynomial import coefficients
    from whipple.linear.stability import stable_ranges

    b = resolve("two_stable_ranges", None).benchmark_values()
    h = 1e-6
    lows = [float(stable_ranges(coefficients(b | {"w": b["w"] + s * h})).low[1]) for s in (1, -1)]
    row = next(r for r in doc["rows"] if r["parameter"] == "w")
    assert row["per_unit"]["low"] == pytest.approx((lows[0] - lows[1]) / (2 * h), rel=1e-4)
    code, _, err = run(
        capsys, "design", "sensitivity", "--bike", "two_stable_ranges", "--range", "3"
    )
    assert code == 2 and "--range" in err and "2 stable range" in err


def test_optimise_abnormal_end_is_explained_and_the_fallback_improves(capsys, tmp_path):
    t17 = tmp_path / "t17.toml"
    assert main(["params", "--template", "--format", "17", "--out", str(t17)]) == 0
    capsys.readouterr()
    best = tmp_path / "best.toml"
    code, out, _ = run(
        capsys, "design", "optimise", "--bike", str(t17), "--out", str(best), "--json"
    )
    assert code == 0
    doc = json.loads(out)
    assert doc["scipy_status"] == 2 and doc["scipy_message"].startswith("ABNORMAL")
    assert "line search" in doc["message"] and "kink" in doc["message"]
    lb = [s["objective"] for s in doc["steps"] if s["method"] == "L-BFGS-B"]
    assert doc["fallback"]["used"] is True
    assert doc["final"]["objective"] < min(lb) - 0.05  # -8.2248 vs -8.1332 measured
    # The written design's range, recomputed from the file, is the reported final one.
    ends = range_ends(resolve(str(best), None).benchmark_values())
    assert ends.low == pytest.approx(doc["final"]["low"], rel=1e-9)
    assert doc["final"]["low"] < 1.80  # 1.774346 m/s; L-BFGS-B alone stops near 1.87
    # Independent check: c_f, lambda, l_r, h_r end on (within 1e-5 of) bounds 0.14 m,
    # 0.1 rad, 0.5 m, 0.8 m; scan c_r over its range with those fixed: the lowest low end
    # is the fallback's, to 1e-4 m/s.
    fixed = {"c_f": 0.14, "lambda": 0.1, "l_r": 0.5, "h_r": 0.8}
    for k, b in fixed.items():
        var = doc["variables"][k]
        assert abs(var["final"] - b) <= 1e-5 * (var["upper"] - var["lower"]), k
    lv = resolve(str(t17), None)
    from scipy.optimize import minimize_scalar

    def low(c: float) -> float:
        return range_ends(lv.benchmark_values(fixed | {"c_r": float(c)})).low

    grid = np.linspace(0.85, 1.25, 401)
    c0 = grid[int(np.argmin([low(c) for c in grid]))]
    one_d = minimize_scalar(
        low, bounds=(c0 - 1e-3, c0 + 1e-3), method="bounded", options={"xatol": 1e-10}
    )
    assert doc["final"]["low"] == pytest.approx(one_d.fun, abs=1e-5)


def test_lbfgsb_stops_where_three_tests_vanish_together(capsys, tmp_path):
    # Without the fallback, L-BFGS-B ends (status 2) at a kink: D = d1 + d3 v^2,
    # E = e0 + e2 v^2 and RH all vanish at the low end, checked from the coefficients.
    # With c_f, l_r, h_r on their bounds the kinks form a curve in (c_r, lambda) along
    # which the low end falls to 1.774343 m/s (lambda on its bound 0.1; the fallback
    # test's 1-D scan). WHERE on that curve L-BFGS-B stops is not determined by the code:
    # rounding in the last bit of the BLAS kernel changes its third iterate, and it ends
    # at 1.866809 m/s with OpenBLAS's kernels without FMA (OPENBLAS_CORETYPE=Sandybridge,
    # Nehalem, Prescott, Core2) and at 1.878755 m/s with the FMA kernels (Haswell, Zen:
    # the default on AVX2 machines). So the test asserts the kink and a band, not a value.
    from whipple.linear.polynomial import coefficients

    t17 = tmp_path / "t17.toml"
    assert main(["params", "--template", "--format", "17", "--out", str(t17)]) == 0
    capsys.readouterr()
    res = optimise(resolve(str(t17), None), fallback=False)
    assert res.scipy_status == 2 and res.fallback == {"used": False}
    v = res.final.low
    # Well below the start (BENCH_LOW) and short of the curve's lowest point (what the
    # fallback is for): 1.80 is the fallback test's bound.
    assert 1.80 < v < 1.90
    assert res.final.objective < res.steps[0].objective - 6.0  # -8.13 or -8.12 vs -1.73
    c = coefficients(res.best)
    assert math.sqrt(-c.d1 / c.d3) == pytest.approx(v, rel=1e-6)
    assert math.sqrt(-c.e0 / c.e2) == pytest.approx(v, rel=1e-6)
    assert c.hurwitz_factor(v * v) == pytest.approx(0.0, abs=1e-6 * abs(c.hurwitz_poly()[0]))
    assert res.kinks == {"low": ("D", "E", "RH")}


def test_optimise_two_ranges_range_choice_and_beyond_limit_flag(capsys, tmp_path):
    ranges = _coeff_ranges("two_stable_ranges")
    out_toml = tmp_path / "b.toml"
    argv = ["design", "optimise", "--bike", "two_stable_ranges", "--out", str(out_toml)]
    argv += ["--vary", "w=0.8:1.2", "--vary", "c=0.01:0.1", "--steps", "3", "--json"]
    code, out, _ = run(capsys, *argv)
    doc = json.loads(out)
    assert doc["range_used"]["number"] == 1
    assert doc["other_ranges"][0]["low"] == pytest.approx(ranges[1][0], rel=1e-12)
    assert doc["start"]["low"] == pytest.approx(ranges[0][0], rel=1e-12)
    code, out, _ = run(capsys, *argv, "--range", "2", "--objective", "lower-weave")
    doc = json.loads(out)
    assert doc["range_used"]["number"] == 2
    assert doc["start"]["low"] == pytest.approx(ranges[1][0], rel=1e-12)
    assert doc["final"]["low"] < doc["start"]["low"]
    argv = ["design", "optimise", "--bike", "benchmark_gyro_free", "--out", str(out_toml)]
    code, out, err = run(capsys, *argv, "--steps", "2", "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["beyond_physical_limit"] is True and doc["start"]["beyond_physical_limit"]
    assert "physical speed limit of 100 m/s" in err


# ------------------------------------------------------------------ issue 13 review fixes

_NEG_ZERO = r"(?<![\w.])-0(\.0*)?(?![\d.e])"  # "-0", "-0.000" as a whole token


@pytest.mark.slow  # 9.5 s; the default set keeps the other optimise tests (issue 21: < 4 min)
def test_optimise_never_returns_a_design_without_the_range_gyro_free(capsys, tmp_path):
    # benchmark_gyro_free (Papadopoulos 1987, section IV, first special case: no
    # gyroscopic effect) is stable only at 1.44e6-3.33e6 m/s, far above vcap = 10 m/s,
    # so the start's widen objective is +1438394.9; the old fixed penalty 1000 for a
    # design nowhere stable was lower, and the optimiser returned such a design. Now a
    # design with the range always beats one without, and the search improves the start.
    from whipple.design.optimise import Step

    start_low = _coeff_ranges("benchmark_gyro_free")[0][0]
    assert start_low > 1e6
    for objective in ("widen", "lower-weave"):
        res = optimise(resolve("benchmark_gyro_free", None), objective, steps=30)
        final = res.final
        assert math.isfinite(final.low) and final.objective <= res.steps[0].objective
        # The returned design, checked independently from its coefficients.
        path = tmp_path / f"{objective}.toml"
        path.write_text(res.level.to_toml([]))
        ranges = _coeff_ranges(str(path))
        assert ranges and ranges[0][0] == pytest.approx(final.low, rel=1e-9)
        assert final.low < start_low
    # Lexicographic choice: a lower objective without a range never wins.
    s0 = Step(0, {"c": 0.08}, 5.0, 6.0, "RH", "E", 1e6)
    s1 = Step(1, {"c": 0.1}, math.nan, math.nan, None, None, -1e9)
    assert type(res)(best=res.best, steps=[s0, s1]).final is s0
    # The CLI: the written design is stable somewhere; no nan/None in the text.
    out_toml = tmp_path / "g.toml"
    code, out, _ = run(
        capsys, "design", "optimise", "--bike", "benchmark_gyro_free", "--out", str(out_toml)
    )
    assert code == 0
    assert "nan" not in out and "None" not in out
    lines = [line for line in out.splitlines() if line.startswith("final:")]
    assert lines and "nowhere" not in lines[0]
    written = _coeff_ranges(str(out_toml))
    assert written and written[0][0] < 100.0  # 7.01 m/s measured


@pytest.mark.parametrize(
    "argv",
    [
        ["--bike", "benchmark", "--steps", "3"],
        ["--bike", "assignment", "--steps", "3"],
        ["--bike", "two_stable_ranges", "--range", "2", "--vary", "w=0.8:1.2", "--steps", "3"],
    ],
)
def test_optimise_step_table_prints_dash_for_no_end_never_none(capsys, tmp_path, argv):
    out_toml = tmp_path / "b.toml"
    code, out, _ = run(capsys, "design", "optimise", *argv, "--out", str(out_toml))
    assert code == 0
    assert "None" not in out and "nan" not in out
    assert not re.search(_NEG_ZERO, out)
    rows = [line for line in out.splitlines() if re.match(r"^\s+\d+\s", line)]
    assert rows
    no_end = [line for line in rows if " ∞ " in line]
    assert all(" ∞ -  " in line for line in no_end)
    # The step table in the written file's comments too.
    assert "None" not in out_toml.read_text()


def test_optimise_bound_error_rounds_the_start_value():
    lv = resolve("benchmark").with_values({"c": -0.008130847484616427})
    with pytest.raises(
        ValueError,
        match=r"default bounds \[0, 0\.15\] m exclude its start value "
        r"-0\.00813085; give c=LO:HI$",
    ):
        resolve_bounds(lv, {"c": None}, "--vary")


def test_sensitivity_text_has_no_negative_zero_and_shows_noise_as_zero(capsys):
    for bike in ("skate", "benchmark", "assignment", "benchmark_gyro_free"):
        code, out, _ = run(capsys, "design", "sensitivity", "--bike", bike)
        assert code == 0
        assert not re.search(_NEG_ZERO, out), bike
        assert "rounding noise, shown as 0" in out
    code, out, _ = run(capsys, "design", "sensitivity", "--bike", "skate")
    rows = {line.split()[0]: line.split() for line in out.splitlines() if "|" in line}
    # The skate's front assembly is empty (m_f = l_f = h_f = 0): a 1 kg point mass at its
    # front contact (h_f = 1e-12 m) moves the low end by < 1e-14 m/s (measured 5.6e-16),
    # so d low/d m_f is 0; the complex step gives 8.3e-18 (m/s)/kg, rounding noise.
    lv = resolve("skate", None)
    e0 = range_ends(lv.benchmark_values()).low
    e1 = range_ends(lv.benchmark_values({"m_f": 1.0, "h_f": 1e-12})).low
    assert abs(e1 - e0) < 1e-14
    for name in ("m_f", "l_f", "h_f"):
        assert rows[name][4] == "0", rows[name]
    code, out, _ = run(capsys, "design", "sensitivity", "--bike", "skate", "--json")
    full = {r["parameter"]: r for r in json.loads(out)["rows"]}
    assert 0 < abs(full["m_f"]["per_unit"]["low"]) < 1e-15  # JSON keeps the full value


def test_sensitivity_fd_legend_does_not_claim_agreement_when_rows_fail(capsys):
    code, out, _ = run(capsys, "design", "sensitivity", "--bike", "benchmark_gyro_free")
    n_no = sum(1 for line in out.splitlines() if line.rstrip().endswith("NO"))
    assert code == 0 and n_no > 0
    assert "central differences agree (" not in out
    assert f"({n_no} of 26 rows disagree)" in out
    _, out, _ = run(capsys, "design", "sensitivity", "--bike", "benchmark")
    assert "rows disagree" not in out and "whether central differences agree" in out
