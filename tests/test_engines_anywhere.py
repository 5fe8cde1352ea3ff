"""Sweeps, the Dask executor, ``compare`` and ``compare --reference exact`` take any engine.

The engines besides MuJoCo C are reached through :func:`whipple.sim.engines.make_engine`:
the exact model (``exact``, in every worker process) and, in this process, the fake
StepEngine of tests/fake_step_engine.py (MuJoCo behind the base at its own step, so its
runs equal MuJoCo's to the start's contact depth, 1.9e-8 rad: test_engines_multibody.py).
"""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from tests.fake_step_engine import register_fake
from whipple.cli import main
from whipple.compare.sweep import cases_for, read_results, run_case, run_sweep
from whipple.errors import InputError
from whipple.linear.parameters import load
from whipple.sim.engines import ExactEngine, make_engine
from whipple.sim.state import Perturbation
from whipple.sim.sweep import sweep


@pytest.fixture
def fake(monkeypatch):
    return register_fake(monkeypatch)


@pytest.fixture(scope="module")
def bike():
    return load("benchmark")


def test_sweep_cases_carry_the_engine_and_mujoco_ids_are_unchanged(bike):
    (mj,) = cases_for([("benchmark", bike)], [5.0], ["rollout"])
    (ex,) = cases_for([("benchmark", bike)], [5.0], ["rollout"], engine="exact")
    assert mj.engine == "mujoco" and ex.engine == "exact" and mj.id != ex.id
    old = json.dumps(
        [list(map(float, mj.values)), "rollout", repr(5.0), mj.profile, repr(6.0)]
    )  # the id of a MuJoCo case before engines were added
    assert mj.id == hashlib.sha256(old.encode()).hexdigest()[:16]
    both = cases_for([("benchmark", bike)], [5.0], ["rollout", "exact"], engine="exact")
    assert [c.engine for c in both] == ["exact", "mujoco"]
    with pytest.raises(InputError, match=r"^engine: task 'linearise' takes MuJoCo's"):
        cases_for([("benchmark", bike)], [5.0], ["linearise", "rollout"], engine="exact")
    with pytest.raises(InputError, match=r"^engine: must be one of"):
        cases_for([("benchmark", bike)], [5.0], ["rollout"], engine="nope")


def test_sweep_rollout_on_the_exact_model(bike, tmp_path):
    """A rollout case on ``exact``: the fitted weave error is the fit's floor on the exact
    model (measured -1.3e-5 +1.7e-5i 1/s at 5 m/s; MuJoCo's fast profile errs by 2e-3),
    through run_sweep's serial executor into results.csv with the engine column."""
    cases = cases_for([("benchmark", bike)], [5.0], ["rollout"], engine="exact", duration=5.0)
    summary = run_sweep(cases, tmp_path, scheduler="serial", progress=False)
    assert summary.computed == 1 and summary.failed == 0
    row = read_results(tmp_path)[cases[0].id]
    assert row["engine"] == "exact" and row["status"] == "ok", row["reason"]
    err = complex(float(row["fit_err_weave_re"]), float(row["fit_err_weave_im"]))
    assert abs(err) < 1e-4


def test_sweep_rollout_on_a_step_engine(fake, bike):
    (case,) = cases_for([("benchmark", bike)], [5.0], ["rollout"], engine="fake", duration=0.3)
    row = run_case(case)
    assert row["engine"] == "fake" and row["status"] == "failed"
    assert "fit refused" in row["reason"]  # 0.3 s is too short: the run itself went through


def test_speed_sweep_takes_any_engine(fake, bike):
    start = Perturbation.kick(0.5)
    (a,) = sweep(bike, [5.0], 0.3, start, engine="exact", backend="serial", progress=False)
    b = ExactEngine(bike).run(5.0, 0.3, start)
    assert np.array_equal(a["roll"], b["roll"])
    (c,) = sweep(bike, [5.0], 0.3, start, engine="fake", settings={"timestep": 4e-4},
                 backend="serial", progress=False)  # fmt: skip
    d = make_engine("fake", bike, timestep=4e-4).run(5.0, 0.3, start)
    assert np.array_equal(c["roll"], d["roll"]) and c.metadata["engine"] == "fake"
    with pytest.raises(InputError, match=r"^method: 'extrapolated' is MuJoCo's"):
        sweep(bike, [5.0], 0.3, start, engine="exact", method="extrapolated", progress=False)
    with pytest.raises(InputError, match=r"^timestep: not a setting of engine 'exact'"):
        sweep(bike, [5.0], 0.3, start, engine="exact", settings={"timestep": 1e-3},
              backend="serial", progress=False)  # fmt: skip


def test_compare_rollout_log_of_a_step_engine(fake, bike, tmp_path):
    """compare's worker writes a StepEngine's run with the engines' log writer."""
    from whipple.compare.pipeline import _run_one
    from whipple.sim.mcaplog import read_log

    path = tmp_path / "v5.mcap"
    _run_one((bike, 5.0, 0.3, 0.1, "fast", path, None, "fake"))
    log = read_log(path)
    assert log.complete and log.metadata["run"]["engine"] == "fake"
    r = make_engine("mujoco", bike, profile="fast").run(
        5.0, 0.3, Perturbation.kick(0.1), record_rate=500.0
    )
    assert np.max(np.abs(log.traces["roll"] - r["roll"])) < 1e-5


def test_compare_reference_exact_runs_the_named_engine(fake, bike, tmp_path):
    """The nonlinear study's worker runs the named engine against the exact model (its
    log named after it, its traces in the tested slot; no MuJoCo Richardson pair)."""
    from whipple.compare.nonlinear import _case

    task = {
        "p": bike, "profile": "fast", "dir": str(tmp_path), "duration": 0.3, "engine": "fake",
        "label": "v5_k0.5", "kind": "kick", "speed": 5.0, "kick": 0.5,
        "perturbation": {"roll_rate": 0.5}, "richardson": False, "fit": False,
    }  # fmt: skip
    res = _case(task)
    assert (tmp_path / "v5_k0.5_fake.mcap").exists()
    assert (tmp_path / "v5_k0.5_exact.mcap").exists()
    assert res["status"] == {"exact": "completed", "mujoco": "completed"}
    d = res["traces"]["mujoco"]["roll"] - res["traces"]["exact"]["roll"]
    assert 1e-7 < np.max(np.abs(d)) < 1e-3  # MuJoCo fast against the exact model, 0.3 s


def test_sweep_cli_engine_refusals_exit_2(capsys, tmp_path):
    argv = ["sweep", "--bike", "benchmark", "--speeds", "5", "--out", str(tmp_path / "s"),
            "--scheduler", "serial", "--quiet"]  # fmt: skip
    assert main([*argv, "--engine", "exact", "--tasks", "linearise"]) == 2
    err = capsys.readouterr().err
    assert "--engine: task 'linearise' takes MuJoCo's" in err
    assert main([*argv, "--engine", "nope", "--tasks", "rollout"]) == 2
    assert "engine: must be one of" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


@pytest.mark.slow
def test_dask_sweep_of_exact_rollouts(bike, tmp_path):
    """The Dask executor (a LocalCluster of two workers) computes exact-model rollout cases
    to the serial run's rows, bitwise."""
    pytest.importorskip("distributed")
    cases = cases_for([("benchmark", bike)], [4.5, 5.5], ["rollout"], engine="exact",
                      duration=5.0)  # fmt: skip
    run_sweep(cases, tmp_path / "d", workers=2, progress=False)
    run_sweep(cases, tmp_path / "s", scheduler="serial", progress=False)
    a, b = read_results(tmp_path / "d"), read_results(tmp_path / "s")
    for c in cases:
        assert a[c.id]["status"] == "ok" and a[c.id]["engine"] == "exact"
        assert {k: v for k, v in a[c.id].items() if k != "warnings"} == {
            k: v for k, v in b[c.id].items() if k != "warnings"
        }


def test_simulate_takes_a_step_engine(fake, tmp_path, capsys):
    """``whipple simulate --engine fake`` writes the StepEngine's run with record_run."""
    from whipple.sim.mcaplog import read_log

    out = tmp_path / "f.mcap"
    argv = ["simulate", "--engine", "fake", "--speed", "5", "--duration", "0.2", "--out", str(out)]
    assert main(argv) == 0
    assert "engine fake (timestep 0.0002, fail False)" in capsys.readouterr().out
    log = read_log(out)
    assert log.complete and log.metadata["run"]["engine"] == "fake"
    assert abs(log.traces["t"][-1] - 0.2) < 1e-9


@pytest.mark.slow
def test_compare_reference_exact_with_another_engine_end_to_end(tmp_path, capsys):
    """``whipple compare --engine exact --reference exact``: both studies on the named
    engine (exact against itself: every trajectory error 0), the report names it and shows
    no MuJoCo extrapolation (measured 12 s of nonlinear study)."""
    out = tmp_path / "c"
    argv = ["compare", "--bike", "benchmark", "--speeds", "5", "--engine", "exact",
            "--reference", "exact", "--kicks", "0.1", "--out", str(out), "--quiet"]  # fmt: skip
    assert main(argv) == 0
    md = (out / "report.md").read_text()
    assert "## Nonlinear: engine `exact` against the exact Whipple model" in md
    doc = json.loads((out / "report.json").read_text())["nonlinear"]
    assert doc["engine"] == "exact" and doc["passed"]
    assert (out / "nonlinear" / "M1_exact.mcap").exists()
