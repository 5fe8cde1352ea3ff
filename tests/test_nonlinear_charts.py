"""Issue 24: exact rollouts through the whole configuration space, the compiled fast path
and batched rollouts (whipple.nonlinear.rollout, .fast, .model charts)."""

from __future__ import annotations

import importlib.util
import math
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import whipple.nonlinear.rollout as R
from whipple.errors import InputError, RunError
from whipple.linear.parameters import load
from whipple.nonlinear import (
    ConstraintError,
    SingularConfiguration,
    SolverError,
    Whipple,
    simulate,
    simulate_many,
)
from whipple.nonlinear.model import CHARTS, THF, THR, YAW

HAS_NUMBA = importlib.util.find_spec("numba") is not None


@pytest.fixture(scope="module")
def bench():
    return load("benchmark")


@pytest.fixture(scope="module")
def model(bench):
    return Whipple(bench)


def _reference_fall(model: Whipple, kick: float, chart: int) -> tuple[float, float]:
    """Fall time (s) of the 1 m/s fall integrated in one other chart all the way (no chart
    change), DOP853 at rtol = atol = 1e-12; and the chart's smallest conditioning."""
    y0 = model.to_chart(list(model.initial_state(roll_rate=kick, speed=1.0)), chart)

    def f(_t, y):
        return model.derivative(y.tolist(), 0.0, 0.0, chart)

    def fall(_t, y):
        return math.pi / 3 - abs(y[3])

    fall.terminal = True
    sol = solve_ivp(f, (0.0, 10.0), y0, method="DOP853", rtol=1e-12, atol=1e-12, events=fall)
    cond = min(model.conditioning(list(y), chart) for y in sol.y.T)
    return float(sol.t_events[0][0]), cond


@pytest.mark.parametrize("kick", [0.05, 0.5])
def test_slow_falls_reach_the_fall_angle_when_an_independent_reference_does(model, kick):
    # Reference: the same fall with theta_F' (not theta_R') as the third independent speed
    # from the start, a chart that stays regular over the whole fall (conditioning >= 0.39),
    # at 1e-12 (measured: 5.8e-11 s and 6.8e-14 s from the default run).
    r = simulate(model, 1.0, 10.0, roll_rate=kick, fast=False)
    ref, cond = _reference_fall(model, kick, THF)
    assert cond > 0.3
    assert r.status == "fallen"
    assert abs(r["roll"][-1]) == pytest.approx(math.pi / 3, abs=1e-9)
    assert abs(r.fall_time - ref) < 1e-6


def test_charts_give_the_same_motion(model):
    # The same state in every regular chart: the same coordinate rates and accelerations.
    y = list(model.initial_state(roll=0.3, steer=0.7, roll_rate=0.4, steer_rate=-0.3, speed=2.0))
    lt, st = 0.3, -0.2
    qd0, qdd0 = model.accelerations(y, lt, st)
    for c in (THF, YAW):
        yc = model.to_chart(y, c)
        qd, qdd = model.accelerations(yc, lt, st, c)
        assert np.allclose(qd, qd0, rtol=0, atol=1e-12)
        assert np.allclose(qdd, qdd0, rtol=0, atol=1e-10)
        assert model.energy(yc, c) == pytest.approx(model.energy(y), rel=1e-14)
        assert model.to_chart(yc, THR, c)[10] == pytest.approx(y[10], rel=1e-13)


def test_the_standard_chart_is_singular_where_the_front_wheel_crosses_the_frame(model):
    # steer near 90 degrees upright: theta_R' is not free (conditioning ~0), theta_F' is
    y = list(model.initial_state(steer=1.5976, speed=0.0))
    assert model.conditioning(y, THR) < 0.01
    assert model.conditioning(y, THF) > 0.9
    # the pitch rate is never an independent speed: not a chart
    assert len(CHARTS) == 3


def test_the_genuine_singularity_is_a_flat_front_wheel(model):
    # Towards roll 90 degrees (both wheels flat, the front axle vertical) the contact point
    # is undefined: the axle's horizontal length vanishes, and a steer rate (which turns
    # the axle's horizontal direction) sends the contact round the rim: the rates grow as
    # 1/tilt and the accelerations as 1/tilt^2 (measured: 22 rad/s, 235 rad/s^2 at 1e-3).
    rates, accs = [], []
    for eps in (1e-3, 1e-6):
        y = [0.0, 0.0, 0.0, math.pi / 2 - eps, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, -1.0]
        assert model.front_axle_tilt(y) == pytest.approx(eps, rel=1e-6)
        rates.append(max(abs(v) for v in model.rates(y)))
        accs.append(max(abs(v) for v in model.derivative(y)[8:]))
    assert rates[1] > 500 * rates[0] and accs[1] > 500 * accs[0]


def test_a_run_stops_at_the_flat_wheel_threshold_naming_it(bench, monkeypatch):
    # The threshold is a module attribute of rollout (no longer shadowed by the function):
    # raised above the start's tilt, the run stops at once with the reason.
    monkeypatch.setattr(R, "FLAT_TILT", 0.95)
    with pytest.raises(SingularConfiguration, match="front wheel lies flat") as info:
        simulate(bench, 1.0, 5.0, roll_rate=0.5, fast=False)
    assert isinstance(info.value, RunError) and isinstance(info.value, SolverError)
    assert info.value.rollout.status == "singular"
    stopped = simulate(bench, 1.0, 5.0, roll_rate=0.5, fast=False, on_singular="stop")
    assert stopped.status == "singular"


def test_module_and_function_no_longer_clash(bench, monkeypatch):
    import whipple.nonlinear as N

    assert callable(N.simulate) and R.__name__ == "whipple.nonlinear.rollout"
    # a higher switch threshold changes chart earlier than the default (1.8822 s)
    monkeypatch.setattr(R, "SWITCH_CONDITIONING", 0.4)
    r = simulate(bench, 1.0, 10.0, roll_rate=0.05, fast=False)
    assert r.status == "fallen" and r.metadata["chart_changes"][0]["t"] < 1.8


def test_errors_belong_to_the_whipple_families(model):
    assert issubclass(ConstraintError, InputError) and issubclass(SolverError, RunError)
    with pytest.raises(InputError, match=r"^duration:"):
        simulate(model, 1.0, -1.0)
    with pytest.raises(InputError, match=r"^simulate_many: the bicycles and starts"):
        simulate_many([model, model], [1.0, 2.0, 3.0], 1.0)


def test_random_starts_never_stop_short(bench):
    # Seeded random starts (speed 0.3-8 m/s, roll, steer, kicks): every run ends at its
    # fall or its duration, none at a singularity or a solver failure.
    rng = np.random.default_rng(24)
    n = 200 if HAS_NUMBA else 6
    b = simulate_many(
        bench,
        rng.uniform(0.3, 8.0, n),
        8.0,
        roll=rng.uniform(-0.4, 0.4, n),
        steer=rng.uniform(-0.6, 0.6, n),
        roll_rate=rng.uniform(-1.0, 1.0, n),
        steer_rate=rng.uniform(-1.0, 1.0, n),
    )
    assert set(b.status) <= {"completed", "fallen"}, set(b.status)
    fell = np.array([s == "fallen" for s in b.status])
    assert np.all(np.abs(np.abs(b.final[fell, 3]) - math.pi / 3) < 1e-9)
    assert np.all(b.t_end[fell] == b.fall_time[fell])
    assert np.all(b.t_end[~fell] == 8.0)
    if HAS_NUMBA:
        assert fell.sum() > 50 and (b.chart_changes > 0).sum() > 20


@pytest.mark.slow
def test_random_bicycles_and_starts_never_stop_short():
    from whipple.linear.parameters import from_mapping

    rng = np.random.default_rng(2024)
    base = load("benchmark").values
    bikes = []
    while len(bikes) < 40:
        v = {k: x * rng.uniform(0.8, 1.25) if k not in ("g", "lambda") else x
             for k, x in base.items()}  # fmt: skip
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:
                bikes.append(Whipple(from_mapping(v, name="random")))
            except (InputError, ValueError, Warning):
                continue  # an invalid or doubtful random bicycle: draw again
    n = 1000
    b = simulate_many(
        [bikes[i % len(bikes)] for i in range(n)],
        rng.uniform(0.3, 8.0, n),
        8.0,
        roll=rng.uniform(-0.4, 0.4, n),
        steer=rng.uniform(-0.6, 0.6, n),
        roll_rate=rng.uniform(-1.0, 1.0, n),
    )
    assert set(b.status) <= {"completed", "fallen"}, set(b.status)


@pytest.mark.skipif(not HAS_NUMBA, reason="the fast extra (numba) is not installed")
def test_fast_path_agrees_with_the_pure_path(model):
    from whipple.nonlinear import fast

    assert fast.available()
    for speed, duration, kick in ((1.0, 10.0, 0.05), (1.0, 10.0, 0.5), (5.0, 8.0, 0.5)):
        a = simulate(model, speed, duration, roll_rate=kick, fast=False)
        b = simulate(model, speed, duration, roll_rate=kick, fast=True)
        assert b.metadata["fast"] and not a.metadata["fast"]
        assert a.status == b.status and a.nfev == b.nfev and a.t.size == b.t.size
        assert np.max(np.abs(a.states - b.states)) < 1e-10
        if a.fall_time is not None:
            assert abs(a.fall_time - b.fall_time) < 1e-12
        for ca, cb in zip(a.metadata["chart_changes"], b.metadata["chart_changes"], strict=True):
            assert ca["to"] == cb["to"] and abs(ca["t"] - cb["t"]) < 1e-12
    # the generated derivative is the model's, operation for operation
    mod = fast.compiled()
    y = model.initial_state(roll=0.2, steer=0.3, roll_rate=0.1, speed=3.0)
    d = mod.deriv(THR, y, 0.0, 0.1, fast.pack(model))
    assert np.max(np.abs(d[:11] - np.array(model.derivative(list(y), 0.0, 0.1)))) < 1e-13


@pytest.mark.skipif(not HAS_NUMBA, reason="the fast extra (numba) is not installed")
def test_batch_records_match_single_rollouts(bench):
    b = simulate_many(bench, [1.0, 5.0], 3.0, roll_rate=[0.5, 0.5], record_rate=50.0)
    for i, speed in enumerate((1.0, 5.0)):
        r = simulate(bench, speed, 3.0, roll_rate=0.5, record_rate=50.0)
        assert b.status[i] == r.status
        k = r.t.size - (1 if r.status == "fallen" else 0)
        assert np.max(np.abs(b.states[i, :k] - r.states[:k])) < 1e-12
        assert np.all(np.isnan(b.states[i, k:]))
        assert np.max(np.abs(b.final[i] - r.states[-1])) < 1e-12


def test_a_start_where_the_standard_chart_is_singular_runs(bench):
    # steer 1.5976 rad at rest: the standard chart's conditioning is 0.004, the run starts
    # in the best chart and records standard states
    r = simulate(bench, 0.0, 1.0, steer=1.5976, roll_rate=0.1, fast=False)
    assert r.status in ("completed", "fallen")
    assert r.metadata["chart_changes"] == [] and np.all(np.isfinite(r.states))
    assert r.states[0, 5] == pytest.approx(1.5976)
    e = r["energy"]
    assert np.max(np.abs(e - e[0])) < 1e-9 * abs(e[0])


def test_without_numba_the_pure_path_runs(bench, monkeypatch):
    from whipple.nonlinear import fast

    monkeypatch.setattr(fast, "available", lambda: False)
    r = simulate(bench, 4.0, 0.2, roll_rate=0.1)
    assert r.metadata["fast"] is False
    b = simulate_many(bench, [4.0], 0.2, roll_rate=0.1)
    assert b.fast is False and b.status == ["completed"]
    with pytest.raises(InputError, match=r"^fast: the compiled path needs numba"):
        simulate(bench, 4.0, 0.2, fast=True)
