"""The shared adapter base of the other multibody engines (whipple.sim.engines.multibody).

The base is checked with MuJoCo itself behind it: a :class:`StepEngine` that steps the
same MJCF model must give the :class:`MujocoEngine`'s run (the two differ only in the
start, which the MuJoCo engine settles by its soft contact's equilibrium depth, a few
nanometres), so the state translation, the record loop, the traces and the inputs of
the base are those of the MuJoCo engine.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.fake_step_engine import FakeStep
from whipple.compare.leaderboard import step_profile
from whipple.linear.parameters import load
from whipple.sim.engines import make_engine, record_run
from whipple.sim.engines.multibody import StepEngine
from whipple.sim.state import Perturbation

#: the step of the runs (s); MuJoCo's engine runs the same MJCF profile at it
STEP = 2e-4


def _mujoco_behind_the_base(p):
    """The tests' fake adapter (tests/fake_step_engine.py): MuJoCo behind the base."""
    return FakeStep(p, STEP)


def _mujoco_engine(p):
    return make_engine("mujoco", p, profile=step_profile(STEP))


@pytest.fixture(scope="module")
def bike():
    return load("benchmark")


def test_base_reproduces_the_mujoco_engine(bike):
    """Kick 0.5 rad/s at 5 m/s for 1 s: roll and steer within 1e-6 rad of the MuJoCo engine
    (measured 1.8e-8 and 1.7e-7 rad at 2e-4 s: the start's contact depth), every trace present."""
    kw = {"record_rate": 100.0}
    a = _mujoco_behind_the_base(bike).run(5.0, 1.0, Perturbation.kick(0.5), **kw)
    b = _mujoco_engine(bike).run(5.0, 1.0, Perturbation.kick(0.5), **kw)
    assert a.status == "completed" and len(a.t) == len(b.t) == 101
    assert set(b.traces) <= set(a.traces)
    for name in ("roll", "steer"):
        assert np.max(np.abs(a[name] - b[name])) < 1e-6
    assert abs(a["speed"][-1] - b["speed"][-1]) < 1e-5


def test_base_inputs_time_and_state_feedback(bike):
    """A constant torque, the same as a function of time, and a feedback input that
    returns the same constant give identical runs; the feedback sees the roll state."""
    eng = _mujoco_behind_the_base(bike)
    seen = []

    class Feedback:
        needs_state = True

        def __call__(self, t, roll, steer, roll_rate, steer_rate):
            seen.append((t, roll, roll_rate))
            return 0.2

    runs = [
        eng.run(5.0, 0.2, steer_torque=x, record_rate=100.0)
        for x in (0.2, lambda t: 0.2, Feedback())
    ]
    for r in runs[1:]:
        assert np.array_equal(r["roll"], runs[0]["roll"])
    assert np.all(runs[0]["steer_torque"] == 0.2)
    assert seen[0][1] == 0.0 and abs(seen[-1][1] - runs[0]["roll"][-1]) < 1e-3
    with pytest.raises(ValueError, match=r"^steer_torque: must be finite"):
        eng.run(5.0, 0.2, steer_torque=float("nan"))
    with pytest.raises(ValueError, match=r"^timestep: must be a positive"):
        StepEngine(bike, -1.0)


def test_base_runs_are_logged(bike, tmp_path):
    """record_run writes a StepEngine's run with the run metadata of log_metadata()."""
    from whipple.sim.mcaplog import read_log

    eng = _mujoco_behind_the_base(bike)
    r = record_run(tmp_path / "b.mcap", eng, 5.0, 0.5, Perturbation.kick(0.5))
    log = read_log(tmp_path / "b.mcap")
    run = log.metadata["run"]
    assert run["engine"] == eng.name == "fake" and run["profile"]["timestep"] == STEP
    assert run["engine_version"] == "0-test"
    assert log.metadata["result"]["status"] == "completed"
    assert np.allclose(log.traces["roll"], r["roll"])


def test_base_holds_the_input_between_control_updates_as_the_mujoco_engine(bike):
    """A 2 Hz sine of 0.5 N m updated at 50 Hz: the base's run is the MuJoCo engine's
    (roll and steer within 1e-6 rad; measured 3e-15), and differs from the same input
    applied every step by more than 1e-4 rad (the hold matters)."""
    import math

    def sine(t):
        return 0.5 * math.sin(4.0 * math.pi * t)

    kw = {"record_rate": 100.0, "steer_torque": sine}
    a = _mujoco_behind_the_base(bike).run(5.0, 1.0, control_rate=50.0, **kw)
    b = _mujoco_engine(bike).run(5.0, 1.0, control_rate=50.0, **kw)
    every = _mujoco_behind_the_base(bike).run(5.0, 1.0, **kw)
    for name in ("roll", "steer"):
        assert np.max(np.abs(a[name] - b[name])) < 1e-6
    assert np.max(np.abs(a["steer"] - every["steer"])) > 1e-4
    with pytest.raises(ValueError, match=r"^control_rate: must be positive"):
        _mujoco_behind_the_base(bike).run(5.0, 0.1, control_rate=-1.0, **kw)
