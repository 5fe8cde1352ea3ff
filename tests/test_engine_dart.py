"""The DART adapter (whipple.sim.engines.dart, issue 23).

Numbers are from runs of this adapter (dartpy 6.20.0, benchmark bicycle) recorded in
docs/engines/dart.md (``benchmarks/dart_contact.py``); the linear eigenvalues are those
of whipple.linear.eigen (Meijaard et al. 2007: weave -0.7753 +- 4.4649i 1/s at 5 m/s),
the reference trajectory that of the exact nonlinear model (engine ``exact``).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("dartpy")

from whipple.compare.modal import FitSettings, fit_traces
from whipple.compare.pipeline import kick_for
from whipple.errors import InputError
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import load
from whipple.sim.engines import REGISTRY, make_engine, record_run
from whipple.sim.rollout import TRACE_NAMES
from whipple.sim.state import Perturbation, initial_state

#: compare's gate (1/s, and times |lambda|).
GATE, GATE_RTOL = 2e-3, 1e-4


@pytest.fixture(scope="module")
def bike():
    return load("benchmark")


def _fit(p, timestep, speed=5.0, duration=3.0, linear_of=None):
    """The modes fitted to a linear-range kick (compare's kick and fit; 200 Hz records)."""
    fs = FitSettings()
    ref = linear_of if linear_of is not None else p
    kick = kick_for(ref, speed, duration, fs.amplitude_limit)
    r = make_engine("dart", p, timestep=timestep).run(
        speed, duration, Perturbation.kick(kick), record_rate=200.0
    )
    assert r.status == "completed"
    fit = fit_traces(r["t"], r["roll"], r["steer"], eigenvalues(ref, speed)[0], fs)
    assert fit.refused is None
    return {m.name: m for m in fit.modes}


def _gate(mode, error):
    return abs(error) <= GATE + GATE_RTOL * abs(mode.linear)


def test_registered_with_its_settings(bike):
    """The registry's defaults are the constructor's, and the adapter reports them."""
    from whipple.sim.engines.dart import DEFAULTS

    spec = REGISTRY["dart"]
    assert spec.extra == "dart" and spec.distribution == "dartpy"
    assert spec.timesteps == (1e-3, 5e-4, 2.5e-4) and spec.order == 1
    assert spec.defaults == DEFAULTS
    assert make_engine("dart", bike).settings() == spec.defaults


def test_state_round_trip(bike):
    """set_state then get_state returns the MuJoCo-layout state (the body-frame angular
    velocity goes through DART's world-frame free-joint velocity and back)."""
    eng = make_engine("dart", bike, timestep=1e-3)
    pert = Perturbation(roll=0.1, steer=-0.2, roll_rate=0.5, steer_rate=-0.3)
    qpos, qvel = initial_state(eng.geometry, eng.nq, eng.nv, 5.0, pert)
    qpos[eng.geometry.qadr["rear_wheel"]] = 0.7
    eng.set_state(qpos, qvel)
    q, v = eng.get_state()
    assert np.allclose(q, qpos, atol=1e-14) and np.allclose(v, qvel, atol=1e-13)


def test_run_completes_with_every_trace(bike):
    """0.5 s at 5 m/s after a 0.5 rad/s kick at a 1 ms step: every trace present and
    finite, the slip below 1 cm/s (measured 3.8 mm/s: the step's creep, first order in
    the step), the energy within 1e-4 of its start (measured 4.3e-5), and the speed at
    0.5 s within 1e-3 m/s of the exact model's 5.04948 m/s (measured 5.04917)."""
    r = make_engine("dart", bike, timestep=1e-3).run(
        5.0, 0.5, Perturbation.kick(0.5), record_rate=100.0
    )
    assert r.status == "completed" and len(r["t"]) == 51
    for name in TRACE_NAMES:
        assert name in r.traces and np.all(np.isfinite(r[name])), name
    assert np.max(r["slip"]) < 1e-2
    e = r["energy"]
    assert np.max(np.abs(e - e[0])) / abs(e[0]) < 1e-4
    assert abs(r["speed"][-1] - 5.04948) < 1e-3


def test_steer_torque_sign(bike):
    """A constant 0.5 N m steer torque for 0.3 s from upright at 5 m/s (positive: steer
    right, Meijaard): the roll as the exact model's -0.01498 rad (2.5e-4 s step, measured
    1.5e-5 rad off), so the torque acts with the MJCF actuator's sign."""
    kw = {"steer_torque": 0.5, "record_rate": 100.0}
    a = make_engine("dart", bike, timestep=2.5e-4).run(5.0, 0.3, None, **kw)
    b = make_engine("exact", bike).run(5.0, 0.3, None, **kw)
    assert b["roll"][-1] < -0.01
    assert abs(a["roll"][-1] - b["roll"][-1]) < 1e-4


def _roll_after_1s(p, timestep):
    kick = Perturbation.kick(0.5)
    if timestep is None:
        return make_engine("exact", p).run(5.0, 1.0, kick, record_rate=100.0)["roll"][-1]
    r = make_engine("dart", p, timestep=timestep).run(5.0, 1.0, kick, record_rate=100.0)
    return r["roll"][-1]


def test_a_wrong_parameter_moves_the_result(bike):
    """Kick 0.5 rad/s at 5 m/s, roll after 1 s at the default 0.5 ms step: within 1e-3
    rad of the exact model (measured 7.4e-4 rad, first order in the step), while
    swapping the rear frame's IBxx and IBzz moves it by more than 8 times that (measured
    8.1e-3 rad; the exact model moves by 7.7e-3 rad)."""
    h = REGISTRY["dart"].defaults["timestep"]
    exact = _roll_after_1s(bike, None)
    ours = _roll_after_1s(bike, h)
    wrong = _roll_after_1s(bike.replace(IBxx=bike["IBzz"], IBzz=bike["IBxx"]), h)
    own, moved = abs(ours - exact), abs(wrong - ours)
    assert own < 1e-3
    assert moved > 6e-3 and moved > 8 * own


def test_a_wrong_parameter_moves_the_fitted_weave(bike):
    """The weave fitted at 5 m/s (3 s, 1 ms step) of the bicycle with IBxx and IBzz of
    the rear frame swapped moves by the linear theory's shift (0.633 - 1.386i 1/s,
    measured within 0.02 1/s), 75 times the engine's own error at that step (measured
    1.95e-2 1/s)."""
    swapped = bike.replace(IBxx=bike["IBzz"], IBzz=bike["IBxx"])
    right = _fit(bike, 1e-3)["weave"]
    wrong = _fit(swapped, 1e-3, linear_of=bike)["weave"]
    shift = eigenvalues(swapped, 5.0)[0][0] - eigenvalues(bike, 5.0)[0][0]
    moved = wrong.error - right.error
    assert abs(moved - shift) < 0.02
    assert abs(moved) > 50 * abs(right.error)


def test_weave_error_is_first_order_and_extrapolates_within_the_gate(bike):
    """The weave at 5 m/s from 3 s runs at 1 ms and 0.5 ms: the error halves with the
    step (measured +1.474e-2 +1.278e-2i and +7.35e-3 +6.41e-3i 1/s: semi-implicit Euler,
    first order, the contact parameters change it by under 1 %) and the Richardson
    extrapolation ``2 e(h/2) - e(h)`` is within a tenth of compare's gate (measured
    -4.6e-5 +3.7e-5i of 2.45e-3 1/s)."""
    e1 = _fit(bike, 1e-3)["weave"]
    e2 = _fit(bike, 5e-4)["weave"]
    assert abs(e1.error - (0.01474 + 0.01278j)) < 0.03 * abs(e1.error)
    assert 1.95 < abs(e1.error) / abs(e2.error) < 2.05
    assert abs(2 * e2.error - e1.error) < 0.1 * (GATE + GATE_RTOL * abs(e1.linear))


def test_every_mode_within_the_gate_at_the_leaderboard_steps(bike):
    """At the default 0.5 ms step and half of it (the two finest of the leaderboard's
    steps), 3 s runs at 5 m/s: weave, capsize and castor extrapolated (first order) are
    within compare's gate (measured -2.3e-5 +2.2e-5i, +1.3e-5 and -1.44e-3 1/s; the
    castor's is the fit's own: the exact model's castor fits -1.47e-3 off)."""
    h = REGISTRY["dart"].defaults["timestep"]
    a, b = _fit(bike, h), _fit(bike, h / 2)
    for name in ("weave", "capsize", "castor"):
        assert _gate(a[name], 2 * b[name].error - a[name].error), name
    assert abs(2 * b["weave"].error - a["weave"].error) < 1e-4


def test_bad_settings_are_refused_in_one_line(bike):
    """A setting the engine does not take, or a bad value, names the setting."""
    cases = [
        ({"solver": "lemke"}, r"^solver: must be one of dantzig, pgs, nsgs, fbf"),
        ({"tyre": "torus"}, r"^tyre: must be one of ellipsoid, sphere, cylinder"),
        ({"detector": "ode"}, r"^detector: 'ode' has no ellipsoid"),
        ({"friction": -1.0}, r"^friction: must be a positive number"),
        ({"erp": 2.0}, r"^erp: must be at most 1"),
        ({"cfm": 0.0}, r"^cfm: must be at least 1e-9"),
        ({"timestep": 0.0}, r"^timestep: must be a positive"),
        ({"profile_x": 1}, r"^profile_x: not a setting of engine 'dart'"),
        ({"mjcf": "<mujoco/>"}, r"^mjcf: the dart engine builds its model"),
    ]
    for settings, message in cases:
        with pytest.raises(InputError, match=message) as e:
            make_engine("dart", bike, **settings)
        assert "\n" not in str(e.value)


def test_runs_are_logged(bike, tmp_path):
    """record_run writes the run with the engine's settings; read_log gives it back."""
    from whipple.sim.mcaplog import read_log

    eng = make_engine("dart", bike, timestep=1e-3)
    r = record_run(tmp_path / "d.mcap", eng, 5.0, 0.3, Perturbation.kick(0.5))
    log = read_log(tmp_path / "d.mcap")
    run = log.metadata["run"]
    assert run["engine"] == "dart" and run["engine_version"] == "6.20.0"
    assert run["profile"]["timestep"] == 1e-3 and run["profile"]["tyre"] == "ellipsoid"
    assert run["profile"]["detector"] == "fcl" and run["profile"]["solver"] == "dantzig"
    assert log.metadata["result"]["status"] == "completed"
    assert np.allclose(log.traces["roll"], r["roll"])
