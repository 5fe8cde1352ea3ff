"""MuJoCo checks of the optimised and special designs and of a steer-torque response.

Everything uses the ``fast`` profile (weave eigenvalue within about 2e-3 1/s of the
theory, ``docs/sim.md``); the sweeps over all documented speeds are ``slow``. The numbers
of ``docs/design.md`` come from ``whipple design mujoco-check`` (accurate profile).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from whipple.compare.design_check import (
    DESIGNS,
    SPECIAL_SPEEDS,
    WIDENED_SPEEDS,
    check_design,
    load_design,
)
from whipple.compare.growth import CHECK_SETTINGS, fit_growth
from whipple.compare.steer_torque import steer_torque_check
from whipple.linear.parameters import InertiaWarning
from whipple.linear.stability import summary

#: Speed (m/s) inside the widened design's linear stable range (2.0145 m/s to infinity)
#: and below the benchmark's (4.2924-6.0243 m/s).
SPEED = 3.0
#: Fast-profile error bound on a fitted real part (1/s): the profile's weave error is
#: about 2e-3 1/s at 3-7 m/s; measured here 2e-4 (benchmark) and 9e-4 (widened).
FIT_TOL = 1e-2
#: Steer-torque response: largest |MuJoCo - linear| relative to the linear peak. Measured
#: 0.19 % (roll) and 0.21 % (steer) with the fast profile; the bound leaves five times that.
STEER_TOL = 1e-2


def _load(name: str):
    """Load a design; an InertiaWarning would be an error (none of them breaks the
    triangle inequality)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", InertiaWarning)
        p, notes = load_design(DESIGNS[name])
    assert notes == []
    return p


@pytest.fixture(scope="module")
def pair():
    """Fast-profile checks of the benchmark and the widened design at :data:`SPEED`."""
    return {
        name: check_design(_load(name), [SPEED], name=name, profile="fast", duration=7.0)
        for name in ("benchmark", "benchmark_widened")
    }


def test_designs_load_and_compile_without_changes() -> None:
    # All four designs satisfy the triangle inequality and compile in MuJoCo as they are.
    for name in DESIGNS:
        c = check_design(_load(name), [], name=name, profile="fast")
        assert c.refused is None, c.refused
        assert c.inertia_adjustments == []
        assert c.inertia_warnings == []


def test_widened_design_is_stable_in_mujoco_where_the_benchmark_is_not(pair) -> None:
    bench, wide = pair["benchmark"].at(SPEED), pair["benchmark_widened"].at(SPEED)
    # The linear theory: 3 m/s is below the benchmark's range and inside the widened one.
    assert summary(pair["benchmark_widened"].params).stable_range[0] < SPEED
    assert summary(pair["benchmark"].params).stable_range[0] > SPEED
    assert bench.theory_max_re > 1.0 and wide.theory_max_re < -0.1
    # Fitted weave growth rates from the rollouts: positive vs negative, as the theory.
    assert bench.fit.method == wide.fit.method == "fit_traces"
    assert bench.fit.weave_re is not None and bench.fit.weave_re > 0.0
    assert wide.fit.weave_re is not None and wide.fit.weave_re < 0.0
    assert wide.fit.max_re is not None and wide.fit.max_re < 0.0  # capsize too
    assert abs(bench.fit.weave_re - bench.theory[0].real) < FIT_TOL
    assert abs(wide.fit.weave_re - wide.theory[0].real) < FIT_TOL
    # MuJoCo's FD linearisation gives the same signs.
    assert bench.fd_max_re > 0.0 and wide.fd_max_re < 0.0
    assert bench.verdict == wide.verdict == "agree"
    # The kicked benchmark grows past the fit's amplitude limit; the widened one settles.
    assert bench.max_roll > CHECK_SETTINGS.amplitude_limit
    assert wide.max_roll < CHECK_SETTINGS.amplitude_limit / 2


def test_steer_torque_pulse_matches_the_linear_response(pair) -> None:
    bench = pair["benchmark"].params
    st = steer_torque_check(bench, 5.0, amplitude=0.1, width=0.5, duration=4.0, profile="fast")
    # The torque MuJoCo applied is the pulse.
    assert np.all(st.torque[st.t < 0.499] == 0.1) and np.all(st.torque[st.t > 0.501] == 0.0)
    # design.steady (DOP853) and the exact zero-order-hold state-space solution agree.
    for ch in ("roll", "steer"):
        assert st.relative_difference(ch, "zoh") < 1e-6
    # Counter-steering: a right steer torque steers right first and leans the bicycle left.
    i = np.searchsorted(st.t, 0.2)
    assert st.mujoco["steer"][i] > 0.0 and st.linear["steer"][i] > 0.0
    assert st.mujoco["roll"].min() < -0.02 and st.linear["roll"].min() < -0.02
    # Whole response within STEER_TOL of the linear peak.
    for ch in ("roll", "steer"):
        assert st.relative_difference(ch) < STEER_TOL, ch


def test_fit_growth_recovers_two_oscillatory_pairs() -> None:
    # The gyro-free design's spectrum at 7 m/s (two pairs, no real root), synthesised.
    lam = np.array([-0.766 + 4.369j, -0.766 - 4.369j, -0.300 + 1.710j, -0.300 - 1.710j])
    t = np.arange(0.0, 12.0, 0.002)
    roll = 1e-3 * np.exp(lam[0].real * t) * np.cos(lam[0].imag * t + 0.3) + 2e-3 * np.exp(
        lam[2].real * t
    ) * np.sin(lam[2].imag * t)
    steer = -3e-3 * np.exp(lam[0].real * t) * np.sin(lam[0].imag * t) + 1e-3 * np.exp(
        lam[2].real * t
    ) * np.cos(lam[2].imag * t + 1.0)
    fit = fit_growth(t, roll, steer, lam + 0.05)  # a prediction slightly off
    assert fit.refused is None and fit.method == "fit_growth"
    assert [m.name for m in fit.modes] == ["weave", "capsize_castor"]
    assert abs(fit.modes[0].fitted - lam[0]) < 1e-8
    assert abs(fit.modes[1].fitted - lam[2]) < 1e-8
    assert fit.max_re == pytest.approx(-0.300, abs=1e-8)


@pytest.mark.slow
def test_widened_sweep_agrees_with_theory() -> None:
    # Every documented speed of both bicycles: theory, FD and fit agree in sign.
    for name in ("benchmark", "benchmark_widened"):
        c = check_design(_load(name), WIDENED_SPEEDS, name=name, profile="fast")
        assert c.all_agree, [(s.speed, s.verdict) for s in c.speeds]


@pytest.mark.slow
def test_special_designs_agree_with_theory() -> None:
    # Gyro-free (stable above 6.257 m/s) and negative-trail (above 4.602 m/s) designs.
    for name, speeds in SPECIAL_SPEEDS.items():
        c = check_design(_load(name), speeds, name=name, profile="fast", duration=12.0)
        assert c.all_agree, [(s.speed, s.verdict) for s in c.speeds]
        stable = [s.speed for s in c.speeds if s.fit.max_re is not None and s.fit.max_re < 0]
        lo = c.stable_ranges[0][0]
        assert stable == [v for v in speeds if v > lo]


def test_mujoco_check_figures_are_drawn_without_pyplot(pair, monkeypatch, tmp_path) -> None:
    # whipple design mujoco-check's three figures come from pictures.design_plots (no
    # pyplot state): each has its axes and the data of its checks drawn.
    import sys

    from whipple.pictures.design_plots import mujoco_check_figures

    st = steer_torque_check(
        pair["benchmark"].params, 5.0, amplitude=0.1, width=0.5, duration=1.0, profile="fast"
    )
    checks = {
        "benchmark": pair["benchmark"],
        "benchmark_widened": pair["benchmark_widened"],
        "gyro_free_stable": pair["benchmark"],
        "negative_trail_stable": pair["benchmark_widened"],
    }
    had_pyplot = "matplotlib.pyplot" in sys.modules
    figs = mujoco_check_figures(checks, st)
    assert sorted(figs) == ["mujoco_special.png", "mujoco_steer_torque.png", "mujoco_widened.png"]
    assert [len(f.axes) for f in figs.values()] == [1, 1, 2]
    assert all(ax.lines or ax.collections for f in figs.values() for ax in f.axes)
    assert figs["mujoco_widened.png"].axes[0].get_yscale() == "symlog"
    assert had_pyplot or "matplotlib.pyplot" not in sys.modules
    # The command saves them with its JSON (run_all replaced by these checks).
    import argparse
    import json

    import whipple.compare.design_check as dc
    from whipple.cli import design_check

    monkeypatch.setattr(dc, "run_all", lambda profile: {"checks": checks, "steer_torque": st})
    out = tmp_path / "check"
    assert design_check.run(argparse.Namespace(profile="fast", out=out)) == 0
    assert sorted(f.name for f in out.iterdir()) == ["mujoco_check.json", *sorted(figs)]
    assert json.loads((out / "mujoco_check.json").read_text())["profile"] == "fast"
