"""The PyBullet adapter (whipple.sim.engines.pybullet_engine), skipped without ``[pybullet]``.

Numbers from docs/engines/pybullet.md (PyBullet 3.2.7, benchmark bicycle): at 5 m/s the
weave error against linear theory is first order in the step, +7.33e-3 +6.41e-3i 1/s at
5e-4 s and +3.64e-3 +3.22e-3i 1/s at the default 2.5e-4 s (3 s and 6 s runs alike), and
the first-order extrapolation of the two is -4.0e-5 +2.5e-5i 1/s (gate 2.45e-3 1/s).
Linear weave of the benchmark at 5 m/s: -0.7753 +4.4649i 1/s (whipple.linear.eigen.eigenvalues).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pybullet")

from whipple.compare.modal import FitSettings, fit_traces
from whipple.compare.pipeline import DEFAULT_RTOL, DEFAULT_TOLERANCE, kick_for
from whipple.errors import InputError
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import load
from whipple.sim.engines import REGISTRY, make_engine, record_run
from whipple.sim.rollout import TRACE_NAMES
from whipple.sim.state import Perturbation, initial_state

SPEED = 5.0
DURATION = 3.0  # 2.1 weave periods: enough for the fit (1.5 periods)


@pytest.fixture(scope="module")
def bike():
    return load("benchmark")


def _weave(p, timestep, duration=DURATION, **engine_settings):
    """Fitted weave error and linear weave (1/s) of a run at SPEED kicked in the linear
    range."""
    settings = FitSettings()
    lam = eigenvalues(p, SPEED)[0]
    kick = kick_for(p, SPEED, duration, settings.amplitude_limit)
    r = make_engine("pybullet", p, timestep=timestep, **engine_settings).run(
        SPEED, duration, Perturbation.kick(kick), record_rate=500.0
    )
    assert r.status == "completed"
    fit = fit_traces(r["t"], r["roll"], r["steer"], lam, settings)
    assert fit.refused is None, fit.refused
    weave = fit.mode("weave")
    return weave.error, weave.linear


@pytest.fixture(scope="module")
def weave_at(bike):
    cache = {}

    def get(timestep):
        if timestep not in cache:
            cache[timestep] = _weave(bike, timestep)
        return cache[timestep]

    return get


def test_run_completes_with_every_trace(bike):
    """A 0.5 rad/s kick at 5 m/s for 0.5 s at the default step: completed, every trace
    present and finite, and close to the exact model: RMS roll and steer below 2e-4 rad
    (measured 8.4e-5 and 1.1e-4 rad), speed within 2e-4 m/s (measured -8.9e-5), slip
    below 2e-3 m/s (measured 9.6e-4 m/s; all halve with the step)."""
    kw = {"record_rate": 100.0}
    r = make_engine("pybullet", bike).run(SPEED, 0.5, Perturbation.kick(0.5), **kw)
    x = make_engine("exact", bike).run(SPEED, 0.5, Perturbation.kick(0.5), **kw)
    assert r.status == "completed" and len(r.t) == len(x.t) == 51
    for name in TRACE_NAMES:
        assert name in r.traces, name
        assert np.all(np.isfinite(r[name])), name
    for name in ("roll", "steer"):
        assert np.sqrt(np.mean((r[name] - x[name]) ** 2)) < 2e-4, name
    assert abs(r["speed"][-1] - x["speed"][-1]) < 2e-4
    assert np.max(r["slip"]) < 2e-3
    assert r["roll_rate"][0] == pytest.approx(0.5, abs=1e-9)


def test_model_matches_mujoco_in_free_flight(bike):
    """In the air (no contact), with a steer torque, PyBullet's model converges to the
    MJCF's (MuJoCo, RK4 at the same step): the state difference after 0.2 s halves with
    the step (first-order integrator: measured 3.3e-3 and 1.7e-3, largest in the steer
    rate, rad/s) and is below 3e-3 at 2.5e-4 s, so masses, inertias, frames and joint
    axes are those of the parameter set."""
    import mujoco

    errors = []
    for h in (5e-4, 2.5e-4):
        eng = make_engine("pybullet", bike, timestep=h)
        g = eng.geometry
        qpos, qvel = initial_state(
            g, eng.nq, eng.nv, SPEED, Perturbation(roll=0.1, steer=0.2, roll_rate=0.3)
        )
        qpos[2] += 2.0
        qvel[3:6] += [0.5, -0.3, 0.8]
        m = eng.built.model
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        m.opt.timestep, m.opt.integrator = h, mujoco.mjtIntegrator.mjINT_RK4
        d = mujoco.MjData(m)
        d.qpos[:], d.qvel[:] = qpos, qvel
        eng.set_state(qpos, qvel)
        for _ in range(round(0.2 / h)):
            d.ctrl[0] = 0.7
            mujoco.mj_step(m, d)
            eng.step(0.7)
        qp, qv = eng.get_state()
        errors.append(max(np.abs(qp - d.qpos).max(), np.abs(qv - d.qvel).max()))
    assert errors[1] < 3e-3
    assert 1.8 < errors[0] / errors[1] < 2.2


@pytest.mark.slow
def test_weave_within_the_gate_extrapolated(weave_at):
    """The weave at 5 m/s: at the default step alone +3.64e-3 +3.22e-3i 1/s (first-order
    step error, outside the gate; asserted within 2e-4); extrapolated from 5e-4 and
    2.5e-4 s (as the leaderboard does, first order) within compare's gate
    (2e-3 + 1e-4 |lambda| = 2.45e-3 1/s; measured -4.0e-5 +2.5e-5i)."""
    e_fine, lam = weave_at(REGISTRY["pybullet"].defaults["timestep"])
    assert abs(e_fine - (3.64e-3 + 3.22e-3j)) < 2e-4
    e_coarse, _ = weave_at(5e-4)
    e0 = 2.0 * e_fine - e_coarse
    bound = DEFAULT_TOLERANCE + DEFAULT_RTOL * abs(lam)
    assert abs(e0.real) <= bound and abs(e0.imag) <= bound, e0
    assert abs(e_coarse - 2.0 * e_fine) < 2e-3  # first order: the error halves


def test_a_wrong_inertia_moves_the_weave(bike, weave_at):
    """Swapping the rear frame's IBxx and IBzz moves linear theory's weave at 5 m/s by
    +0.633 -1.386i 1/s; PyBullet's fitted weave (step 5e-4 s) moves by the same within
    0.02 1/s (measured 4.0e-3), and the move is over 100 times the engine's own error at
    this step (|e| = 9.7e-3 1/s: 157 times)."""
    v = bike.values
    swapped = bike.replace(IBxx=v["IBzz"], IBzz=v["IBxx"])
    e_right, lam_right = weave_at(5e-4)
    e_wrong, lam_wrong = _weave(swapped, 5e-4, duration=4.0)  # its weave period: 2.0 s
    moved = (lam_wrong + e_wrong) - (lam_right + e_right)
    expected = lam_wrong - lam_right
    assert abs(expected - (0.633 - 1.386j)) < 1e-3
    assert abs(moved - expected) < 0.02
    assert abs(moved) > 100 * abs(e_right)


def test_the_margin_is_why_the_length_unit_is_small(bike, weave_at):
    """In metres (length_scale 1) Bullet's fixed 1 mm link margin makes the tyres tori of
    1 mm crown: the weave moves by -1.79e-2 +2.9e-3i 1/s against the default 1/1000 m
    unit at the same step (measured; MuJoCo with 1 mm-crown ellipsoid tyres moves by
    -1.797e-2 +2.88e-3i), seven times the gate; asserted within 1.5e-3 1/s."""
    e_metres, _ = _weave(bike, 5e-4, length_scale=1.0)
    e_default, _ = weave_at(5e-4)
    assert abs((e_metres - e_default) - (-1.79e-2 + 2.9e-3j)) < 1.5e-3


def test_bad_settings_are_one_line_input_errors(bike):
    """A bad value or an unknown setting: an InputError of one line naming it."""
    cases = {
        "timestep": {"timestep": -1.0},
        "length_scale": {"length_scale": 0.0},
        "tyre": {"tyre": "ellipsoid"},
        "solver": {"solver": "nncg"},
        "iterations": {"iterations": 2.5},
        "stiffness": {"stiffness": 1e5},
    }
    for name, setting in cases.items():
        with pytest.raises(InputError) as exc:
            make_engine("pybullet", bike, **setting)
        message = str(exc.value)
        assert message.startswith(f"{name}: ") and "\n" not in message


def test_runs_are_logged_and_read_back(bike, tmp_path):
    """record_run writes a PyBullet run; read_log gives back its traces and settings."""
    from whipple.sim.mcaplog import read_log

    eng = make_engine("pybullet", bike, timestep=5e-4)
    r = record_run(tmp_path / "pb.mcap", eng, SPEED, 0.3, Perturbation.kick(0.5))
    log = read_log(tmp_path / "pb.mcap")
    run = log.metadata["run"]
    assert run["engine"] == "pybullet" and run["engine_version"] == "3.2.7"
    assert run["profile"]["timestep"] == 5e-4 and run["profile"]["length_scale"] == 1000.0
    assert run["mjcf_sha256"] is not None and len(run["mjcf_sha256"]) == 64
    assert log.metadata["result"]["status"] == "completed"
    assert np.allclose(log.traces["roll"], r["roll"])
