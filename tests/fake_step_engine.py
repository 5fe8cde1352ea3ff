"""A fake StepEngine adapter for the tests: MuJoCo C behind the StepEngine base at the
step it is given (the leaderboard's ``step_profile`` at that step), registered as engine
``fake`` with its own steps 4e-4 and 2e-4 s (as the PyBullet, Drake and DART adapters
register theirs), by :func:`register_fake` (the ``fake`` fixture of the tests that use it)."""

from __future__ import annotations

import sys
import types
from typing import ClassVar

import mujoco

from whipple.compare.leaderboard import step_profile
from whipple.sim.engines import REGISTRY, EngineSpec
from whipple.sim.engines.multibody import StepEngine


class FakeStep(StepEngine):
    """MuJoCo C behind the StepEngine base, at the step it is given (the leaderboard's
    :func:`~whipple.compare.leaderboard.step_profile` at that step)."""

    name = "fake"
    built_at: ClassVar[list[float]] = []
    #: every instance's step raises (the failing-engine test)
    fail_all = False

    def __init__(self, p, timestep=2e-4, fail=False):
        from whipple.models.mjcf import build

        super().__init__(p, timestep)
        FakeStep.built_at.append(float(timestep))
        self.fail = fail
        built = build(p, step_profile(timestep), warn=False)
        self.m, self.d = built.model, mujoco.MjData(built.model)
        self.act = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_ACTUATOR, "steer_torque")

    def set_state(self, qpos, qvel):
        self.d.qpos[:], self.d.qvel[:] = qpos, qvel
        mujoco.mj_forward(self.m, self.d)

    def step(self, steer_torque):
        if self.fail or FakeStep.fail_all:
            raise FloatingPointError("fake engine: blew up")
        self.d.ctrl[self.act] = steer_torque
        mujoco.mj_step(self.m, self.d)

    def get_state(self):
        return self.d.qpos.copy(), self.d.qvel.copy()

    def settings(self):
        return {"timestep": self.timestep, "fail": self.fail}

    def version(self):
        return "0-test"


def register_fake(monkeypatch):
    """Register engine ``fake`` (own steps 4e-4, 2e-4 s, first order) for one test.

    Parameters
    ----------
    monkeypatch : pytest.MonkeyPatch
        The test's monkeypatch (undoes the registration).
    """
    mod = types.ModuleType("whipple.sim.engines.fake_step")
    mod.FakeStep = FakeStep
    monkeypatch.setitem(sys.modules, "whipple.sim.engines.fake_step", mod)
    spec = EngineSpec(
        "fake",
        "MuJoCo behind the StepEngine base (test)",
        "fake_step:FakeStep",
        ("mujoco",),
        "mujoco",
        defaults={"timestep": 2e-4, "fail": False},
        timesteps=(4e-4, 2e-4),
        order=1,
    )
    monkeypatch.setitem(REGISTRY, "fake", spec)
    FakeStep.built_at = []
    return spec
