"""MuJoCo against the exact nonlinear model (issue 12): error split, trajectories, IFToMM,
steady turn, the report sections. Fast profile (friction time constant 2e-4 s)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from whipple.compare.nonlinear import gate_amplitude, run_nonlinear_study
from whipple.compare.nonlinear_report import add_to_report
from whipple.linear.parameters import load
from whipple.sim.mcaplog import read_log


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("nonlinear")
    s = run_nonlinear_study(
        load("benchmark"), [5.0], out, profile="fast", kicks=(0.01, 0.5), jobs=1
    )
    return s, out


def test_error_split_on_the_benchmark(study):
    s, _ = study
    small, large = (c for c in s.cases if c.kind == "kick")
    # contact softness: the fast profile's weave error at 5 m/s (docs/sim.md: 1.5e-3,
    # 1.3e-3i), the same at both amplitudes
    for c in (small, large):
        assert c.softness.real == pytest.approx(1.47e-3, abs=1e-4)
        assert c.softness.imag == pytest.approx(1.28e-3, abs=1e-4)
    # nonlinearity: negligible at 0.0023 rad, far outside the gate at 0.11 rad
    assert small.amplitude == pytest.approx(2.29e-3, rel=1e-2)
    assert large.amplitude == pytest.approx(0.1126, rel=1e-2)
    assert abs(small.nonlinearity) < 3e-5
    assert large.nonlinearity.real == pytest.approx(-0.0307, abs=1e-3)
    assert large.nonlinearity.imag == pytest.approx(0.0449, abs=1e-3)
    # the gate amplitude lies between the two (log-log interpolation)
    assert small.amplitude < s.gate[5.0] < large.amplitude


def test_trajectories_iftomm_and_turn(study):
    s, _ = study
    by = {c.label: c for c in s.cases}
    assert set(by) == {"v5_k0.01", "v5_k0.5", "M1", "M2", "M3", "fall"}
    # 2.5 m/s, 0.5 rad/s: both fall at 1.93 s; the fast profile 4.8e-4 s early
    fall = by["fall"].trajectory
    assert fall.fall_time_ref == pytest.approx(1.93478, abs=1e-4)
    assert fall.fall_time_error == pytest.approx(-4.8e-4, abs=1.5e-4)
    assert fall.worst == pytest.approx(5.7e-3, rel=0.15)
    # fast profile: roll/steer errors relative to peak about 5e-3 (M1) and 1.6e-3 (5 m/s)
    assert by["M1"].trajectory.worst == pytest.approx(5.2e-3, rel=0.1)
    assert by["v5_k0.5"].trajectory.worst == pytest.approx(1.6e-3, rel=0.1)
    # Richardson in the friction time constant removes most of it
    assert by["M1"].extrapolated.worst < 0.2 * by["M1"].trajectory.worst
    assert s.passed
    # the same start: energies agree to the contact depth's potential energy (2e-9 m)
    assert abs(by["M2"].trajectory.energy_offset) < 1e-5
    # MuJoCo held on the exact steady turn drifts little in 10 s (fast profile)
    d = s.turn.drift["mujoco"]
    assert d["roll"] < 3e-4 and d["steer"] < 1e-4 and d["radius"] < 2e-2
    assert s.turn.drift["exact"]["roll"] < 1e-8
    for c in s.cases:
        for path in c.logs.values():
            assert read_log(path).complete


def test_report_sections(study, tmp_path):
    s, _ = study
    data = add_to_report(tmp_path, s)
    md = (tmp_path / "report.md").read_text()
    assert "IFToMM" in md and "Error split" in md and "Steady turn" in md
    assert json.loads((tmp_path / "report.json").read_text())["nonlinear"]["passed"] is True
    assert data["nonlinear"]["gate_amplitude"]["5"] == pytest.approx(s.gate[5.0])
    assert (tmp_path / "split.png").stat().st_size > 1000


def test_gate_amplitude_interpolates_a_power_law():
    a = np.array([1e-3, 1e-2, 1e-1])
    amp, _ = gate_amplitude(a, 3.0 * a**2, 3.0 * 0.03**2)
    assert amp == pytest.approx(0.03, rel=1e-12)
    assert gate_amplitude(a, 3.0 * a**2, 1.0)[0] is None
    assert "not reached" in gate_amplitude(a, 3.0 * a**2, 1.0)[1]


def _whipple(*args, cwd):
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, "-m", "whipple", *args], cwd=cwd, capture_output=True, text=True
    )


@pytest.mark.slow  # 16 CPU-s; exit 1 of a failed gate: test_compare (eigenvalue gate)
def test_cli_trajectory_gate_fails_with_exit_1(tmp_path):
    # the fast profile errs by about 1.6e-3 of peak at 5 m/s: a 1e-4 tolerance must fail
    res = _whipple(
        "compare", "--bike", "benchmark", "--speeds", "5", "--profile", "fast",
        "--duration", "6", "--reference", "exact", "--kicks", "0.01",
        "--trajectory-tolerance", "1e-4", "--jobs", "1", "--quiet", "--out", "r",
        cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 1, res.stderr
    assert "FAIL: 0/5 trajectories within 0.0001" in res.stdout
    data = json.loads((tmp_path / "r" / "report.json").read_text())
    assert data["nonlinear"]["passed"] is False and data["passed"] is False
    assert (tmp_path / "r" / "nonlinear" / "M1_exact.mcap").is_file()
    assert "## Nonlinear" in (tmp_path / "r" / "report.md").read_text()


def test_exact_engine_in_the_eigenvalue_comparison(tmp_path):
    from whipple.compare.pipeline import run_comparison

    comp = run_comparison(
        load("benchmark"), [5.0], tmp_path, engine="exact", duration=6.0, jobs=1, progress=False
    )
    assert comp.passed and comp.profile == "exact"
    weave = comp.speeds[0].modes[0]
    # the exact model errs only by its nonlinearity at the pipeline's kick (0.0023 rad
    # amplitude: -1.2e-5 + 1.7e-5i 1/s, as in the error split)
    assert weave.error.real == pytest.approx(-1.24e-5, abs=2e-6)
    assert weave.error.imag == pytest.approx(1.66e-5, abs=2e-6)
    assert read_log(comp.speeds[0].log).metadata["run"]["engine"] == "exact"


def test_report_starts_with_one_verdict_for_everything_it_gates():
    # Issue 26 item 18: the eigenvalue verdict came first and the trajectory verdict
    # (19/19) halfway down.
    from types import SimpleNamespace

    from whipple.compare.nonlinear_report import OVERALL, _with_overall_verdict

    md = "# whipple-rig comparison: benchmark\n\n**PASS**: 3 of 3 speeds ...\n\n## Nonlinear\n"
    data = {"passed": False, "speeds": [{"passed": True}] * 3}
    study = SimpleNamespace(
        cases=[SimpleNamespace(passed=True)] * 18 + [SimpleNamespace(passed=False)]
    )
    out = _with_overall_verdict(md, data, study, None)
    lines = out.splitlines()
    assert lines[0].startswith("# ") and lines[1] == ""
    assert lines[2] == (
        f"{OVERALL}: FAIL**: eigenvalues 3 of 3 speeds; nonlinear trajectories 18 of 19 "
        "(the steady turn is reported, not gated)."
    )
    again = _with_overall_verdict(out, data, study, None)
    assert again == out and again.count(OVERALL) == 1
