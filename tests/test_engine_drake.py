"""The Drake adapter (whipple.sim.engines.drake, issue 23).

Numbers are from runs of this adapter (drake 1.51.1, benchmark bicycle) recorded in
docs/engines/drake.md; the linear eigenvalues are those of whipple.linear.eigen
(Meijaard et al. 2007), the reference trajectory that of the exact nonlinear model
(engine ``exact``).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")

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


def _weave(p, timestep, speed=5.0, duration=4.0):
    fs = FitSettings()
    kick = kick_for(p, speed, duration, fs.amplitude_limit)
    r = make_engine("drake", p, timestep=timestep).run(
        speed, duration, Perturbation.kick(kick), record_rate=500.0
    )
    assert r.status == "completed"
    fit = fit_traces(r["t"], r["roll"], r["steer"], eigenvalues(p, speed)[0], fs)
    assert fit.refused is None
    (weave,) = [m for m in fit.modes if m.name == "weave"]
    return weave


def test_registered_with_its_settings(bike):
    """The registry's defaults are the constructor's, and the adapter reports them."""
    spec = REGISTRY["drake"]
    assert spec.extra == "drake" and spec.distribution == "drake"
    assert spec.timesteps == (4e-4, 2e-4, 1e-4) and spec.order == 1
    eng = make_engine("drake", bike)
    assert eng.settings() == spec.defaults


def test_state_round_trip(bike):
    """set_state then get_state returns the MuJoCo-layout state (the body-frame angular
    velocity of the free joint goes through Drake's world-frame one and back)."""
    eng = make_engine("drake", bike, timestep=1e-3)
    pert = Perturbation(roll=0.1, steer=-0.2, roll_rate=0.5, steer_rate=-0.3)
    qpos, qvel = initial_state(eng.geometry, eng.nq, eng.nv, 5.0, pert)
    qpos[eng.geometry.qadr["rear_wheel"]] = 0.7
    eng.set_state(qpos, qvel)
    q, v = eng.get_state()
    assert np.allclose(q, qpos, atol=1e-14) and np.allclose(v, qvel, atol=1e-13)


def test_run_completes_with_every_trace(bike):
    """0.5 s at 5 m/s after a 0.5 rad/s kick at a 0.4 ms step: every trace present and
    finite, the slip below 3 mm/s (measured 1.5 mm/s: the discrete step's creep, first
    order in the step) and the energy within 5e-5 of its start (measured 1.7e-5)."""
    r = make_engine("drake", bike, timestep=4e-4).run(
        5.0, 0.5, Perturbation.kick(0.5), record_rate=100.0
    )
    assert r.status == "completed" and len(r["t"]) == 51
    for name in TRACE_NAMES:
        assert name in r.traces and np.all(np.isfinite(r[name])), name
    assert np.max(r["slip"]) < 3e-3
    e = r["energy"]
    assert np.max(np.abs(e - e[0])) / abs(e[0]) < 5e-5
    # the lean speeds the bicycle up: the exact model's speed at 0.5 s is 5.04948 m/s
    assert abs(r["speed"][-1] - 5.04948) < 1e-3


def _roll_after_1s(p, timestep):
    kick = Perturbation.kick(0.5)
    if timestep is None:
        return make_engine("exact", p).run(5.0, 1.0, kick, record_rate=100.0)["roll"][-1]
    r = make_engine("drake", p, timestep=timestep).run(5.0, 1.0, kick, record_rate=100.0)
    return r["roll"][-1]


def test_a_wrong_parameter_moves_the_result(bike):
    """Kick 0.5 rad/s at 5 m/s, roll after 1 s at a 1 ms step: within 2e-3 rad of the
    exact model (measured 1.49e-3 rad, first order in the step), while swapping the rear
    frame's IBxx and IBzz moves it by more than 5 times that (measured 9.9e-3 rad; the
    exact model moves by 7.7e-3 rad)."""
    exact = _roll_after_1s(bike, None)
    ours = _roll_after_1s(bike, 1e-3)
    wrong = _roll_after_1s(bike.replace(IBxx=bike["IBzz"], IBzz=bike["IBxx"]), 1e-3)
    own, moved = abs(ours - exact), abs(wrong - ours)
    assert own < 2e-3
    assert moved > 5e-3 and moved > 5 * own


@pytest.mark.slow
def test_a_wrong_parameter_moves_the_result_far_beyond_the_error_at_a_finer_step(bike):
    """As above at a 0.1 ms step: the roll after 1 s within 2e-4 rad of the exact model
    (measured 1.49e-4 rad) and the swapped inertia moves it by over 30 times that."""
    exact = _roll_after_1s(bike, None)
    ours = _roll_after_1s(bike, 1e-4)
    wrong = _roll_after_1s(bike.replace(IBxx=bike["IBzz"], IBzz=bike["IBxx"]), 1e-4)
    own, moved = abs(ours - exact), abs(wrong - ours)
    assert own < 2e-4
    assert moved > 5e-3 and moved > 30 * own


@pytest.mark.slow
def test_weave_within_the_gate_at_the_default_step(bike):
    """The weave at 5 m/s fitted from a 4 s run at the default step (5e-5 s) is within
    compare's gate (measured |error| 9.95e-4 of 2.45e-3 1/s; first order in the step)."""
    w = _weave(bike, REGISTRY["drake"].defaults["timestep"])
    assert abs(w.error) <= GATE + GATE_RTOL * abs(w.linear)


@pytest.mark.slow
def test_weave_error_is_first_order_and_extrapolates_to_linear_theory(bike):
    """The weave error at 4e-4 and 2e-4 s halves with the step (first order, measured
    ratio 1.995) and its Richardson extrapolation ``2 e(h/2) - e(h)`` is within a tenth
    of the gate (measured 3.4e-5 1/s: the fit's own error on the exact model is 2e-5)."""
    e1 = _weave(bike, 4e-4).error
    e2 = _weave(bike, 2e-4).error
    assert 1.7 < abs(e1) / abs(e2) < 2.3
    assert abs(2 * e2 - e1) < 0.1 * (GATE + GATE_RTOL * 4.5)


def test_bad_settings_are_refused_in_one_line(bike):
    """A setting the engine does not take, or a bad value, names the setting."""
    with pytest.raises(InputError, match=r"^solver: must be one of sap, tamsi"):
        make_engine("drake", bike, solver="pgs")
    with pytest.raises(InputError, match=r"^stiffness: must be a positive number"):
        make_engine("drake", bike, stiffness=-1.0)
    with pytest.raises(InputError, match=r"^timestep: must be a positive"):
        make_engine("drake", bike, timestep=0.0)
    with pytest.raises(InputError, match=r"^profile_x: not a setting of engine 'drake'") as e:
        make_engine("drake", bike, profile_x=1)
    assert "\n" not in str(e.value)


def test_a_solver_that_gives_up_is_a_run_error_in_one_line(bike):
    """At a 10 ms step TAMSI fails to converge (measured: at 0.17 s after a 0.5 rad/s
    kick): a RunError (exit 3) of one line naming the solver, the time and the step."""
    from whipple.errors import RunError

    eng = make_engine("drake", bike, timestep=1e-2)
    with pytest.raises(RunError, match=r"^drake: the tamsi solver gave up at step \d+") as e:
        eng.run(5.0, 1.0, Perturbation.kick(0.5))
    assert "\n" not in str(e.value) and "step 0.01 s" in str(e.value)


def test_runs_are_logged(bike, tmp_path):
    """record_run writes the run with the engine's settings; read_log gives it back."""
    from whipple.sim.mcaplog import read_log

    eng = make_engine("drake", bike, timestep=1e-3)
    r = record_run(tmp_path / "d.mcap", eng, 5.0, 0.3, Perturbation.kick(0.5))
    log = read_log(tmp_path / "d.mcap")
    run = log.metadata["run"]
    assert run["engine"] == "drake" and run["engine_version"] == "1.51.1"
    assert run["profile"]["solver"] == eng.solver and run["profile"]["timestep"] == 1e-3
    assert log.metadata["result"]["status"] == "completed"
    assert np.allclose(log.traces["roll"], r["roll"])
