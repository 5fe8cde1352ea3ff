"""The comparison layer end to end: report, resume, MCAP fit topic, and the CI gate."""

from __future__ import annotations

import dataclasses
import json
import shutil

import numpy as np
import pytest

from whipple.cli import main
from whipple.compare.mcapfit import FIT_TOPIC, read_fit
from whipple.compare.pipeline import DEFAULT_TOLERANCE, log_path, run_comparison
from whipple.compare.report import write_report
from whipple.linear.parameters import load
from whipple.models.mjcf import build_mjcf
from whipple.sim.mcaplog import read_log

# The fast profile's soft contact errs by up to ~2.5e-3 1/s on the weave at 5-6 m/s
# (docs/sim.md) and by ~7e-4 |lambda| on the castor, so the fast tests gate at
# 5e-3 + 1e-3 |lambda|; the accurate profile's defaults are tested below.
FAST_TOL = 5e-3
FAST_RTOL = 1e-3


def _fast(p, speeds, out, duration):
    """A fast-profile comparison gated at FAST_TOL + FAST_RTOL |lambda|, one process."""
    return run_comparison(
        p,
        speeds,
        out,
        profile="fast",
        tolerance=FAST_TOL,
        rtol=FAST_RTOL,
        duration=duration,
        jobs=1,
        progress=False,
    )


@pytest.fixture(scope="module")
def fast_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cmp")
    comp = _fast(load("benchmark"), np.array([5.0, 6.0]), out, 5.0)
    return out, comp


def test_fast_comparison_passes_and_reports(fast_run):
    out, comp = fast_run
    assert comp.passed
    data = write_report(comp, out)
    for name in ("report.md", "report.json", "eigenvalues.png", "errors.png", "traces.png"):
        assert (out / name).stat().st_size > 500, name
    assert json.loads((out / "report.json").read_text()) == json.loads(json.dumps(data))
    weave5 = data["speeds"][0]["modes"][0]
    assert weave5["name"] == "weave" and weave5["error"] is not None
    # Meijaard 2007 Table 2 at 5 m/s: weave -0.77534188219585 +- 4.46486771378823i.
    assert weave5["linear"] == pytest.approx([-0.77534188219585, 4.46486771378823], abs=1e-12)
    assert abs(weave5["error"][0]) < FAST_TOL and abs(weave5["error"][1]) < FAST_TOL
    md = (out / "report.md").read_text()
    assert md.startswith("# whipple-rig comparison: benchmark") and "**PASS**" in md
    assert data["theory"]["stable_range"] == pytest.approx([4.29238253634111, 6.02426201538837])
    # The MuJoCo model's critical speeds are within 5e-3 m/s of theory even on fast.
    assert abs(data["mujoco"]["weave"] - 4.29238253634111) < 5e-3
    assert abs(data["mujoco"]["capsize"] - 6.02426201538837) < 5e-3


def test_logs_carry_prediction_and_fit(fast_run):
    out, comp = fast_run
    path = log_path(out, 5.0)
    log = read_log(path)
    assert log.complete
    np.testing.assert_allclose(log.eigenvalues, comp.speeds[0].linear, atol=1e-14)
    fit = read_fit(path)
    assert fit["speed"] == 5.0 and fit["passed"] is True
    assert [m["name"] for m in fit["modes"]] == ["weave", "capsize", "castor"]
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert {"/sim/state", "/linear/eigenvalues", FIT_TOPIC} <= topics


def test_rerun_resumes_without_recomputing(fast_run):
    out, _ = fast_run
    before = {v: log_path(out, v).read_bytes() for v in (5.0, 6.0)}
    # An interrupted earlier run of another speed left a partial log behind.
    partial = log_path(out, 4.5).with_suffix(".mcap.partial")
    partial.write_bytes(b"\x89MCAP0\r\n garbage of a killed writer")
    comp = _fast(load("benchmark"), np.array([5.0, 6.0, 4.5]), out, 5.0)
    assert [s.reused for s in comp.speeds] == [True, True, False]
    for v in (5.0, 6.0):
        assert log_path(out, v).read_bytes() == before[v]  # untouched, fit already stored
    assert not partial.exists() and read_log(log_path(out, 4.5)).complete


def test_changed_request_is_not_reused(tmp_path):
    p = load("benchmark")
    _fast(p, np.array([6.0]), tmp_path, 2.0)
    comp = _fast(p, np.array([6.0]), tmp_path, 2.5)
    assert not comp.speeds[0].reused
    assert read_log(log_path(tmp_path, 6.0)).metadata["run"]["duration"] == 2.5


def test_valid_log_under_another_speeds_name_is_not_reused(fast_run, tmp_path):
    # issue 22 item 1: a complete, verified log of 6 m/s saved as v5.mcap was reused at
    # 5 m/s (FAIL, weave error -0.75 + 1.41i): the log's own speed must match.
    out, _ = fast_run
    (tmp_path / "rollouts").mkdir()
    shutil.copy(log_path(out, 6.0), log_path(tmp_path, 5.0))
    comp = _fast(load("benchmark"), np.array([5.0]), tmp_path, 5.0)
    assert not comp.speeds[0].reused and comp.passed
    assert read_log(log_path(tmp_path, 5.0)).metadata["run"]["speed"] == 5.0


def test_reuse_needs_every_input_to_match(fast_run):
    from whipple.compare.modal import FitSettings
    from whipple.compare.pipeline import kick_for, mismatch
    from whipple.models.mjcf import build_mjcf
    from whipple.sim.rollout import mjcf_digest

    out, _ = fast_run
    p = load("benchmark")
    digest = mjcf_digest(build_mjcf(p, "fast", warn=False))
    kick = kick_for(p, 5.0, 5.0, FitSettings().amplitude_limit)
    log = read_log(log_path(out, 5.0))
    assert mismatch(log, p, 5.0, "fast", 5.0, kick, digest) is None
    assert "speed" in mismatch(log, p, 6.0, "fast", 5.0, kick, digest)
    assert "duration" in mismatch(log, p, 5.0, "fast", 5.5, kick, digest)
    assert "perturbation" in mismatch(log, p, 5.0, "fast", 5.0, kick / 2, digest)
    assert "model digest" in mismatch(log, p, 5.0, "fast", 5.0, kick, "0" * 64)
    assert "engine" in mismatch(log, p, 5.0, "exact", 5.0, kick, "exact")
    other = p.replace(mB=p.values["mB"] * 1.1)
    assert "bicycle" in mismatch(log, other, 5.0, "fast", 5.0, kick, digest)
    # One profile setting changed under the same name: not the same run.
    log.metadata["run"]["profile"] = dict(log.metadata["run"]["profile"], timestep=1.0)
    assert "profile" in mismatch(log, p, 5.0, "fast", 5.0, kick, digest)


@pytest.mark.parametrize(
    "damage",
    ["flip", "list", "null", "no_sum", "bad_utf8", "empty", "value_list"],
)
def test_critical_speeds_cache_is_verified_or_redone(tmp_path, monkeypatch, damage):
    # issue 22 item 2: one changed digit of critical_speeds.json was used (PASS, the report
    # printed "4.393122 (+1.0e-01)"); "[1]" gave an AttributeError (exit 3) on every run.
    import whipple.sim.linearize as lin
    from whipple.compare import pipeline

    calls = []

    class _Speeds:
        def as_dict(self):
            calls.append(1)
            return {"weave": 4.29238253634111, "capsize": 6.02426201538837}

    monkeypatch.setattr(lin, "critical_speeds", lambda p, profile: _Speeds())
    p = load("benchmark")
    first = pipeline._critical(p, "fast", tmp_path, None, "d" * 64)
    assert pipeline._critical(p, "fast", tmp_path, None, "d" * 64) == first
    assert len(calls) == 1  # an intact cache is used
    cache = tmp_path / "critical_speeds.json"
    text = cache.read_text()
    bad = {
        "flip": text.replace('"weave": 4.29', '"weave": 4.39'),
        "list": "[1]",
        "null": "null",
        "no_sum": json.dumps({k: v for k, v in json.loads(text).items() if k != "sha256"}),
        "bad_utf8": b"\xff\xfe{".decode("latin-1"),
        "empty": "",
        "value_list": json.dumps({"key": 1, "value": [1], "sha256": "0"}),
    }[damage]
    assert bad != text
    cache.write_text(bad, encoding="latin-1")
    assert pipeline._critical(p, "fast", tmp_path, None, "d" * 64) == first
    assert len(calls) == 2  # redone, and the file rewritten intact
    assert pipeline._critical(p, "fast", tmp_path, None, "d" * 64) == first
    assert len(calls) == 2


_COMPARE_6 = [
    "compare",
    "--bike",
    "benchmark",
    "--speeds",
    "6",
    "--profile",
    "fast",
    "--duration",
    "3",
    "--tolerance",
    "1e-9",
    "--rtol",
    "0",
    "--jobs",
    "1",
    "--quiet",
]


def test_gate_fails_for_impossible_tolerance(tmp_path, capsys):
    code = main([*_COMPARE_6[:3], "--out", str(tmp_path), *_COMPARE_6[3:]])
    out = capsys.readouterr()
    assert code == 1
    assert out.out.startswith("FAIL: 0/1 speeds within 1e-09 + 0 |lambda| 1/s")
    assert "weave error" in out.err
    # --rtol reaches the gate: the same logs (reused) pass within 1e-9 + 1 |lambda|.
    argv = [a if a != "0" else "1" for a in _COMPARE_6]
    code = main([*argv[:3], "--out", str(tmp_path), *argv[3:]])
    out = capsys.readouterr()
    assert code == 0, out.err
    assert out.out.startswith("PASS: 1/1 speeds within 1e-09 + 1 |lambda| 1/s")
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["speeds"][0]["reused_rollout"]


def test_gate_catches_a_corrupted_inertia(fast_run, tmp_path, capsys):
    # The rear frame's roll inertia IBxx 9.2 -> 11.0 kg m^2 in the MJCF only; the theory
    # still uses 9.2: the report must fail, also in a directory that holds the good
    # model's logs of the same request (they must not be reused).
    shutil.copytree(fast_run[0] / "rollouts", tmp_path / "r" / "rollouts")
    xml = build_mjcf(load("benchmark"), "fast")
    good = 'fullinertia="9.2 11.0 2.8 0 -2.4 0"'
    assert xml.count(good) == 1
    bad = tmp_path / "corrupt.xml"
    bad.write_text(xml.replace(good, 'fullinertia="11.0 11.0 2.8 0 -2.4 0"'))
    code = main(
        [
            "compare",
            "--bike",
            "benchmark",
            "--speeds",
            "5,6",
            "--out",
            str(tmp_path / "r"),
            "--profile",
            "fast",
            "--duration",
            "5",
            "--jobs",
            "1",
            "--tolerance",
            str(FAST_TOL),
            "--rtol",
            str(FAST_RTOL),
            "--mjcf",
            str(bad),
            "--quiet",
        ]
    )
    assert code == 1
    data = json.loads((tmp_path / "r" / "report.json").read_text())
    assert not any(s["reused_rollout"] for s in data["speeds"])
    errs = [abs(complex(*s["modes"][0]["error"])) for s in data["speeds"]]
    assert min(errs) > 10 * FAST_TOL


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--tolerance", "-1"], "whipple: tolerance: must be a positive number"),
        (["--profile", "bogus"], "whipple: profile"),
        (["--speeds", "0,5"], "whipple: speeds: the comparison needs positive"),
        (["--mjcf", "/no/such.xml"], "whipple: mjcf: cannot read"),
        (["--speeds", "5,6,5"], "whipple: speeds: 5 m/s is given twice"),
        (["--speeds", "0.5,5"], "whipple: speeds: at 0.5 m/s the linear weave is not"),
    ],
)
def test_compare_bad_input(tmp_path, capsys, argv, message):
    base = ["compare", "--bike", "benchmark", "--speeds", "5", "--out", str(tmp_path), "--quiet"]
    args = base + argv
    if "--speeds" in argv:
        args = ["compare", "--bike", "benchmark", "--out", str(tmp_path), "--quiet", *argv]
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2 and err.startswith(message) and err.count("\n") == 1, err


@pytest.mark.slow
def test_accurate_profile_meets_the_must_show_numbers(tmp_path):
    # Issue: on the benchmark at 3-7 m/s the fitted weave within 2e-3 1/s of theory, the
    # two methods within their uncertainty, capsize and castor where the data supports.
    comp = run_comparison(load("benchmark"), np.arange(3.0, 8.0), tmp_path, progress=False)
    assert comp.passed and comp.tolerance == DEFAULT_TOLERANCE
    for s in comp.speeds:
        w = s.modes[0]
        assert abs(w.error.real) < 2e-3 and abs(w.error.imag) < 2e-3, (s.speed, w.error)
        assert w.methods_agree, s.speed
    compared = {(s.speed, m.name) for s in comp.speeds for m in s.modes if m.error is not None}
    assert {(5.0, "capsize"), (6.0, "capsize"), (7.0, "capsize"), (5.0, "castor")} <= compared


def test_report_of_a_bicycle_without_capsize_speed(tmp_path):
    # Built-in benchmark_widened: stable from its weave speed to all higher speeds.
    p = load("benchmark_widened")
    comp = _fast(p, np.array([5.0]), tmp_path, 3.0)
    data = write_report(comp, tmp_path)
    ms = data["mujoco"]
    assert ms["capsize"] is None and ms["stable_range"][1] is None
    assert abs(ms["weave"] - comp.theory.weave_speed) < 5e-3
    md = (tmp_path / "report.md").read_text()
    summary_rows = [ln for ln in md.splitlines() if ln.startswith(("| linear theory", "| MuJoCo"))]
    assert len(summary_rows) == 2
    for row in summary_rows:
        assert "None" not in row and "∞" in row and "| none |" in row, row


def test_mujoco_stable_range_only_where_its_crossings_set_the_ends():
    from whipple.compare.report import _mujoco_range
    from whipple.linear.stability import summary

    bench = summary(load("benchmark"))  # RH at the low end, E at the high end
    ms = {"weave": 4.2925, "capsize": 6.0242}
    assert _mujoco_range(ms, bench) == [4.2925, 6.0242]
    assert _mujoco_range({"weave": 4.2925, "capsize": None}, bench) is None
    assert _mujoco_range({"weave": 6.1, "capsize": 6.0}, bench) is None  # reversed
    nowhere = dataclasses.replace(bench, stable_ranges=[], limiting_tests=[])
    assert _mujoco_range(ms, nowhere) is None
    widened = summary(load("benchmark_widened"))
    assert _mujoco_range({"weave": 2.0, "capsize": None}, widened) == [2.0, None]


# Issue 26 item 15: numbers in the verdict lines.


def test_disagreeing_methods_are_printed_apart():
    from whipple.compare.modal import distinct

    assert distinct(-1.4306, -1.4304) == ("-1.431", "-1.430")  # not "-1.431" / "-1.43"
    assert distinct(-1.43004, -1.43001) == ("-1.43004", "-1.43001")
    a, b = distinct(3.0e-5, 3.1e-5)
    assert a != b and len(a) == len(b)


def test_real_errors_are_printed_without_an_imaginary_zero():
    from whipple.cli.compare import _complex_text

    assert _complex_text(complex(-8.28e-3, 0.0)) == "-8.28e-03"
    assert _complex_text(complex(-8.28e-3, 1.2e-3)) == "-8.28e-03 +1.20e-03i"
