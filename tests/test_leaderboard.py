"""The engines' leaderboard (compare/leaderboard.py), generic over the registry.

The engines of other worktrees (PyBullet, Drake, DART) are StepEngine adapters with their
own ``EngineSpec.timesteps``; here a fake one, MuJoCo behind the StepEngine base at the
step it is given (tests/test_engines_multibody.py's adapter with a ``timestep`` setting),
is registered to exercise that path. References: Richardson's extrapolation (error
``e0 + c h^p``: exact for the model), the MuJoCo rows measured in docs/engines/README.md
(weave error +2.93e-3 +2.57e-3i 1/s at 2e-4 s, extrapolated -1.9e-5 +2.0e-5i at 5 m/s).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.fake_step_engine import FakeStep, register_fake
from whipple.compare import leaderboard as lb
from whipple.compare.leaderboard import (
    FAST,
    Cases,
    TrajectoryCase,
    classify,
    engine_steps,
    observed_order,
    richardson,
    richardson_first_order,
    roughness,
    run_leaderboard,
)
from whipple.errors import InputError
from whipple.linear.parameters import load
from whipple.sim import engines


@pytest.fixture
def fake(monkeypatch):
    return register_fake(monkeypatch)


@pytest.fixture(scope="module")
def bike():
    return load("benchmark")


def test_richardson_removes_an_order_p_error_exactly():
    """e(h) = e0 + c h^p at h, h/2, h/4: the extrapolation returns e0 for p = 1 and 2, the
    observed order is p, and richardson_first_order is order 1."""
    e0, c = 1e-5 - 2e-5j, 30.0 + 12.0j
    h = np.array([4e-4, 2e-4, 1e-4])
    for p in (1, 2):
        e = list(e0 + c * h**p)
        assert abs(richardson(h, e, p) - e0) < 1e-15
        assert observed_order(h, e) == pytest.approx(p, abs=1e-9)
    e1 = list(e0 + c * h)
    assert richardson_first_order(h, e1) == richardson(h, e1, 1)
    # order 2 data extrapolated at order 1 keeps a bias of c h1 h2 (h1 = 1e-4, h2 = 2e-4)
    e2 = list(e0 + c * h**2)
    assert abs(richardson(h, e2, 1) - (e0 - c * 1e-4 * 2e-4)) < 1e-15
    assert richardson(h, [None, None, e1[2]]) is None
    assert observed_order(h[:2], e1[:2]) is None


def test_roughness_tells_smooth_from_chatter():
    """A 1 Hz sine sampled at 500 Hz measures 2 pi / 500 = 0.0126; white noise sqrt(3)."""
    t = np.arange(2500) / 500.0
    assert roughness(np.sin(2 * np.pi * t)) == pytest.approx(2 * np.pi / 500, rel=1e-3)
    noise = np.random.default_rng(0).normal(size=20000)
    assert roughness(noise) == pytest.approx(math.sqrt(3.0), rel=0.02)
    assert roughness([1.0, 1.0, 1.0]) == 0.0


def test_classify_names_what_broke_with_the_numbers():
    rows = [
        {"speed": 5.0, "timestep": 2e-4, "status": "completed"},
        {"speed": 4.0, "timestep": 4e-4, "status": "error", "error": "RunError: x"},
        {"speed": 6.0, "timestep": 1e-4, "status": "diverged"},
    ]
    trajectories = [
        {"case": "M2", "status": "fallen", "exact_status": "completed", "fall_time": 2.5},
        {"case": "fall", "status": "completed", "exact_status": "fallen",
         "exact_fall_time": 1.93},
        {"case": "kick", "status": "completed", "exact_status": "completed",
         "lean_offset": 0.05, "lean_offset_spread": 0.001},
        {"case": "M1", "status": "completed", "exact_status": "completed",
         "lean_offset": 0.05, "lean_offset_spread": 0.04},  # an oscillation, not a lean
        {"case": "M3", "status": "fallen", "exact_status": "fallen", "fall_time_error": 0.3,
         "fall_time": 9.3},
        {"case": "x", "status": "completed", "chattered": True, "slip_upright": 0.2,
         "slip_roughness": 1.6, "energy_jump": 1e-3},
    ]  # fmt: skip
    broke = classify(rows, trajectories)
    text = "\n".join(broke)
    assert "error at 4 m/s, step 0.0004: RunError: x" in text
    assert "diverged at 6 m/s, step 0.0001" in text
    assert "fell in M2 at 2.5 s (the exact model does not)" in text
    assert "did not fall in fall (the exact model falls at 1.93 s)" in text
    assert "drifted to a steady lean in kick: +0.05 rad" in text
    assert "M1" not in text
    assert "fall time off by +0.3 s in M3" in text
    assert "chattered in x (slip 0.2 m/s" in text
    assert len(broke) == 7
    assert classify([rows[0]], []) == []


def test_engine_steps_follow_the_registry(fake):
    assert engine_steps("mujoco", lb.FULL) == ((4e-4, 2e-4, 1e-4), "profile")
    assert engine_steps("exact", lb.FULL) == ((None,), None)
    assert engine_steps("fake", lb.FULL) == ((4e-4, 2e-4), "timestep")
    assert engine_steps("fake", Cases(max_steps=1)) == ((4e-4,), "timestep")


def test_fake_step_engine_runs_at_its_own_steps_and_a_failure_is_a_row(fake, bike, tmp_path):
    """The timestep path: the fake is built at 4e-4 and 2e-4 s (its spec's steps, not the
    cases'), the settings in the report are its settings(); runs too short to fit are
    refused rows, and an engine whose step raises is FAIL with the error, not a crash."""
    cases = Cases(
        speeds=(5.0,),
        timesteps=(1e-3,),
        duration=0.2,
        trajectories=(TrajectoryCase("kick", 5.0, 0.5, 0.2),),
        trajectory_record_rate=100.0,
    )
    board = run_leaderboard(bike, tmp_path, engines=["fake"], cases=cases, plots=False)
    assert FakeStep.built_at == [4e-4, 2e-4]
    e = board.engines["fake"]
    assert e["steps"] == [4e-4, 2e-4] and e["step_setting"] == "timestep"
    assert e["settings"]["0.0002"] == {"timestep": 2e-4, "fail": False}
    assert [r["timestep"] for r in board.rows] == [4e-4, 2e-4, "extrapolated"]
    assert all(r.get("refused") for r in board.rows[:2])
    assert not e["passed"] and e["verdict"].startswith("FAIL: 5 m/s: no weave fitted")
    (tr,) = e["trajectories"]
    assert tr["status"] == "completed" and tr["rms_roll"] < 1e-4  # MuJoCo vs exact, 0.2 s
    assert e["cpu_per_sim_s"]["0.0004"] > 0 and e["wall_time_s"] > 0

    FakeStep.fail_all = True
    try:
        board = run_leaderboard(bike, tmp_path / "f", engines=["fake"], cases=cases, plots=False)
    finally:
        FakeStep.fail_all = False
    e = board.engines["fake"]
    assert [r["status"] for r in board.rows[:2]] == ["error", "error"]
    assert "FloatingPointError: fake engine: blew up" in board.rows[0]["error"]
    assert e["trajectories"][0]["status"] == "error"
    assert any("error at 5 m/s, step 0.0004" in b for b in e["broke"])
    assert e["verdict"] == "FAIL: 5 m/s: 2 run(s) failed; 5 m/s: no weave fitted (refused)"
    doc = json.loads((tmp_path / "f" / "leaderboard.json").read_text())
    assert doc["passed"] is False and "error" in (tmp_path / "f" / "leaderboard.md").read_text()


def test_unknown_or_missing_engines_are_refused_before_any_work(bike, tmp_path, monkeypatch):
    with pytest.raises(InputError, match="engine: must be one of"):
        run_leaderboard(bike, tmp_path / "a", engines=["nope"])
    monkeypatch.setattr(engines, "installed", lambda name: name in ("mujoco", "exact"))
    with pytest.raises(InputError, match=r"whipple-rig\[mjx\]"):
        run_leaderboard(bike, tmp_path / "b", engines=["mujoco", "mjx"])
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_fast_subset_mujoco_and_exact(bike, tmp_path):
    """The CI subset: MuJoCo's weave error halves with the step (measured +5.87e-3 +5.13e-3i
    and +2.93e-3 +2.57e-3i 1/s), its extrapolation is within 1e-4 1/s of the exact
    model's own fitted error (the fit's floor, measured -1.3e-5 +1.7e-5i), both PASS; the
    2 rad/s kick and the fall against the exact model (fall at 1.93 s in both, within
    0.01 s; RMS roll error 8e-4 and 1.1e-3 rad, below 5e-3)."""
    board = run_leaderboard(bike, tmp_path, engines=["mujoco", "exact"], cases=FAST)
    assert list(board.engines) == ["exact", "mujoco"]  # the fit's floor first
    rows = [r for r in board.rows if r["engine"] == "mujoco"]
    assert [r["timestep"] for r in rows] == [4e-4, 2e-4, "extrapolated"]
    e1, e2, e0 = (complex(r["weave_error"]) for r in rows)
    assert abs(e2 - 2.93e-3 - 2.57e-3j) < 1e-4 and abs(e1 / e2) == pytest.approx(2.0, rel=0.02)
    (ex,) = [r for r in board.rows if r["engine"] == "exact"]
    assert ex["timestep"] == "adaptive" and abs(complex(ex["weave_error"])) < 1e-4
    assert abs(e0 - complex(ex["weave_error"])) < 1e-4
    for name in ("mujoco", "exact"):
        assert board.engines[name]["passed"], board.engines[name]["verdict"]
        assert board.engines[name]["verdict"].startswith("PASS")
    traj = {t["case"]: t for t in board.engines["mujoco"]["trajectories"]}
    assert traj["fall"]["status"] == traj["fall"]["exact_status"] == "fallen"
    assert traj["fall"]["exact_fall_time"] == pytest.approx(1.93, abs=0.01)
    assert abs(traj["fall"]["fall_time_error"]) < 0.01
    for t in traj.values():
        assert 1e-5 < t["rms_roll"] < 5e-3 and t["rms_steer"] < 5e-3
    assert all(t["rms_roll"] == 0.0 for t in board.engines["exact"]["trajectories"])
    assert board.engines["mujoco"]["broke"] == [] and board.passed
    doc = json.loads((tmp_path / "leaderboard.json").read_text())
    assert doc["passed"] is True and doc["engines"]["mujoco"]["wall_time_s"] > 0
    assert np.isfinite(doc["rows"][0]["cpu_per_sim_s"])
    md = (tmp_path / "leaderboard.md").read_text()
    assert md.startswith("# Engines leaderboard") and "| mujoco | fall |" in md
    for png in ("leaderboard_steps.png", "leaderboard_trajectories.png"):
        assert (tmp_path / png).stat().st_size > 10_000


@pytest.mark.slow
def test_fake_step_engine_reproduces_mujoco_rows(fake, bike, tmp_path):
    """MuJoCo behind the StepEngine base at its own steps gives the MuJoCo engine's fitted
    errors at the same steps (the starts differ by the contact depth: within 1e-5 1/s)."""
    cases = Cases(speeds=(5.0,), duration=5.0, trajectories=(), timesteps=(4e-4, 2e-4))
    board = run_leaderboard(bike, tmp_path, engines=["mujoco", "fake"], cases=cases)
    by = {(r["engine"], r["timestep"]): r for r in board.rows}
    for h in (4e-4, 2e-4, "extrapolated"):
        a, b = complex(by[("mujoco", h)]["weave_error"]), complex(by[("fake", h)]["weave_error"])
        assert abs(a - b) < 1e-5, h
    assert board.engines["fake"]["passed"]


def test_cli_fast_writes_leaderboard_fast_with_progress(bike, tmp_path, monkeypatch, capsys):
    """``whipple engines compare --fast`` writes DIR/leaderboard_fast.* (beside a full
    report's leaderboard.*), one progress line per run on stderr, one verdict line per
    engine, exit 1 when an engine fails the gate (here: runs too short to fit)."""
    from whipple.cli import main

    tiny = Cases(speeds=(5.0,), timesteps=(1e-3, 5e-4), duration=0.2, trajectories=(),
                 max_steps=2)  # fmt: skip
    monkeypatch.setattr(lb, "FAST", tiny)
    code = main(["engines", "compare", "--bike", "benchmark", "--out", str(tmp_path),
                 "--fast", "--engines", "mujoco"])  # fmt: skip
    cap = capsys.readouterr()
    assert code == 1
    assert "engines compare: [1/2] mujoco step 0.001 5 m/s" in cap.err
    assert "engines compare: [2/2] mujoco step 0.0005 5 m/s" in cap.err
    assert "engines compare: mujoco 4" in cap.out and "FAIL: 5 m/s: no weave fitted" in cap.out
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["leaderboard_fast.json", "leaderboard_fast.md", "leaderboard_fast_steps.png"]
    assert "leaderboard_fast_steps.png" in (tmp_path / "leaderboard_fast.md").read_text()


def test_a_mode_the_exact_models_fit_refuses_is_reported_not_gated():
    """DART at 4 m/s (docs/engines/leaderboard.md): its traces yield a capsize that the fit
    refuses on the exact model's run (and on MuJoCo's, Drake's, PyBullet's); the verdict
    names it with its error and judges the modes the exact run resolves."""
    from whipple.compare.leaderboard import _resolved_modes, _verdict

    exact = {"speeds": {"4": {"final": {"weave": -3.2e-5 + 4e-7j, "capsize": None}}}}
    assert _resolved_modes(exact, 4.0) == {"weave"}
    assert _resolved_modes(exact, 5.0) is None and _resolved_modes(None, 4.0) is None
    lin = {"weave": -0.414 + 3.74j, "capsize": -0.206 + 0j}
    speed = {
        "final": {"weave": -1.5e-5 + 1.6e-5j, "capsize": -9.4e-3 + 0j},
        "linear": lin,
        "errors": {"weave": [1.9e-3], "capsize": [-5.7e-3]},
        "not_gated": ["capsize"],
    }
    summary = {"speeds": {"4": speed}, "steps": [2.5e-4], "order": 1, "passed": True}
    text = _verdict("dart", summary, 2e-3, 1e-4, exact)
    assert text.startswith("PASS: every fitted mode within the gate at 4 m/s")
    assert "capsize at 4 m/s fitted (-9.40e-03 +0.00e+00i 1/s) but not gated" in text
    # gated, the same error fails by 4.7 times this gate
    speed["not_gated"], summary["passed"] = [], False
    text = _verdict("dart", summary, 2e-3, 1e-4, exact)
    assert text.startswith("FAIL: capsize at 4 m/s: error -9.40e-03") and "4.7 times" in text
