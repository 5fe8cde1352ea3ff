"""The engine adapters against MuJoCo C on the same MJCF, and against a wrong bicycle.

Each test is skipped only when its extra is absent (CI installs ``[engines]``). The first
run of an adapter compiles its kernels (MJX about a minute, MuJoCo Warp about two on two
cores; both cached on disk afterwards), so the adapter tests are marked slow; the
weave fits of MJX at 5 m/s run in the leaderboard (docs/engines/).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from whipple.linear.parameters import load
from whipple.sim.engines import installed, make_engine, record_run
from whipple.sim.mcaplog import read_log
from whipple.sim.state import Perturbation

pytestmark = pytest.mark.slow

NAMES = ("roll", "steer", "roll_rate", "steer_rate", "speed")
#: MJX in float64 against MuJoCo C, same model, 200 steps (measured about 3e-14).
MJX_TOL = 1e-6
#: MuJoCo Warp in float32: 200 steps of the stiff soft contact; measured 6e-9 rad in roll,
#: 5e-8 rad in steer, 6e-4 rad/s in steer rate and m/s in speed (the contact's
#: equilibrium depth, a few nm, is below float32's resolution at the wheel height).
MJWARP_ANGLE_TOL = 1e-6
MJWARP_RATE_TOL = 5e-3


def _need(name: str) -> None:
    if not installed(name):
        pytest.skip(f"engine {name} not installed (pip install 'whipple-rig[{name}]')")


@pytest.fixture(scope="module")
def bike():
    return load("benchmark")


@pytest.fixture(scope="module")
def reference(bike):
    return make_engine("mujoco", bike, profile="fast").run(
        5.0, 0.02, Perturbation.kick(0.5), record_rate=10000
    )


def _swapped(bike):
    """The benchmark with the rear frame's roll and yaw inertias swapped."""
    v = dict(bike.values)
    v["IBxx"], v["IBzz"] = v["IBzz"], v["IBxx"]
    return dataclasses.replace(bike, values=v, name="benchmark-swapped")


@pytest.fixture(scope="module")
def mjx_engine(bike):
    _need("mjx")
    return make_engine("mjx", bike, profile="fast")


def test_mjx_reproduces_mujoco_c_in_float64(mjx_engine, reference, tmp_path):
    r = record_run(
        tmp_path / "x.mcap", mjx_engine, 5.0, 0.02, Perturbation.kick(0.5), record_rate=10000
    )
    for name in NAMES:
        np.testing.assert_allclose(r[name], reference[name], atol=MJX_TOL, rtol=0, err_msg=name)
    log = read_log(tmp_path / "x.mcap")
    assert log.complete and log.metadata["run"]["engine"] == "mjx"
    assert log.metadata["run"]["engine_settings"]["x64"] is True


def test_mjx_follows_the_parameter_set(bike, reference):
    _need("mjx")
    wrong = make_engine("mjx", _swapped(bike), profile="fast").run(
        5.0, 0.02, Perturbation.kick(0.5), record_rate=10000
    )
    assert np.max(np.abs(wrong["roll_rate"] - reference["roll_rate"])) > 100 * MJX_TOL


@pytest.fixture(scope="module")
def mjwarp_run(bike):
    _need("mjwarp")
    return make_engine("mjwarp", bike, profile="fast").run(
        5.0, 0.02, Perturbation.kick(0.5), record_rate=10000
    )


def test_mjwarp_reproduces_mujoco_c_to_float32(mjwarp_run, reference):
    r = mjwarp_run
    for name in ("roll", "steer"):
        np.testing.assert_allclose(r[name], reference[name], atol=MJWARP_ANGLE_TOL, rtol=0)
    for name in ("roll_rate", "steer_rate", "speed"):
        np.testing.assert_allclose(r[name], reference[name], atol=MJWARP_RATE_TOL, rtol=0)
    assert r.metadata["engine"] == "mjwarp"
    assert r.metadata["engine_settings"]["precision"] == "float32"


def test_mjwarp_follows_the_parameter_set(bike, reference, mjwarp_run):
    wrong = make_engine("mjwarp", _swapped(bike), profile="fast").run(
        5.0, 0.02, Perturbation.kick(0.5), record_rate=10000
    )
    own = np.max(np.abs(mjwarp_run["roll"] - reference["roll"]))
    moved = np.max(np.abs(wrong["roll"] - reference["roll"]))
    # the swapped inertia moves the lean 100 times more than float32 does
    assert moved > 100 * own and moved > MJWARP_ANGLE_TOL
