"""Modal fitting on traces with known eigenvalues (the linear model itself, plus noise)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from whipple.compare.fit import FitRefused, fit_pencil, fit_varpro, model_signal
from whipple.compare.modal import FitSettings, fit_traces
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import load
from whipple.linear.statespace import state_matrices


def linear_rollout(v: float, duration: float = 8.0, dt: float = 2e-3, kick: float = 0.01):
    """Exact discrete-time solution of the linear benchmark after a roll-rate kick."""
    a, _ = state_matrices(load("benchmark"), v)
    ad = expm(a * dt)
    n = round(duration / dt)
    x = np.array([0.0, 0.0, kick, 0.0])
    out = np.empty((n, 4))
    for i in range(n):
        out[i] = x
        x = ad @ x
    return np.arange(n) * dt, out[:, 0], out[:, 1]


@pytest.mark.parametrize("v", [4.0, 5.0, 6.0, 7.0])
def test_noise_free_linear_traces_recover_all_modes(v):
    t, roll, steer = linear_rollout(v)
    lam = eigenvalues(load("benchmark"), v)[0]
    fit = fit_traces(t, roll, steer, lam)
    assert fit.refused is None
    for m in fit.modes:
        assert m.reason is None, (m.name, m.reason)
        assert abs(m.error) < 1e-9, (m.name, m.error)
        assert abs(m.pencil - m.linear) < 1e-9
        assert m.methods_agree


def test_noisy_trace_error_within_a_few_stated_sigmas():
    # The default set's share of the statistical test below (slow): one noisy fit.
    rng = np.random.default_rng(5)
    t, roll, steer = linear_rollout(5.0)
    lam = eigenvalues(load("benchmark"), 5.0)[0]
    noisy_roll = roll + 2e-5 * rng.normal(size=roll.size)
    noisy_steer = steer + 2e-5 * rng.normal(size=steer.size)
    w = fit_traces(t, noisy_roll, noisy_steer, lam).mode("weave")
    assert w.varpro_sigma.real > 0 and w.varpro_sigma.imag > 0
    assert abs(w.error.real / w.varpro_sigma.real) < 5.0
    assert abs(w.error.imag / w.varpro_sigma.imag) < 5.0


@pytest.mark.slow  # 20 fits: 10 CPU-s (180 s of wall time with threaded BLAS, loaded)
def test_noisy_traces_errors_within_stated_uncertainty():
    rng = np.random.default_rng(5)
    t, roll, steer = linear_rollout(5.0)
    lam = eigenvalues(load("benchmark"), 5.0)[0]
    z = []
    for _ in range(20):
        noisy_roll = roll + 2e-5 * rng.normal(size=roll.size)
        noisy_steer = steer + 2e-5 * rng.normal(size=steer.size)
        w = fit_traces(t, noisy_roll, noisy_steer, lam).mode("weave")
        z.append([w.error.real / w.varpro_sigma.real, w.error.imag / w.varpro_sigma.imag])
    z = np.array(z)
    # Standardised errors of an honest uncertainty: rms about 1, none wildly outside.
    assert 0.4 < np.sqrt(np.mean(z**2)) < 2.0
    assert np.max(np.abs(z)) < 5.0


def test_varpro_and_pencil_on_two_channel_sum():
    t = np.arange(0.0, 6.0, 1e-3)
    s_true = np.array([-0.775 + 4.465j, -0.3229])
    a = np.array([[0.01 * np.exp(0.3j), 0.004], [0.012 * np.exp(-1.1j), 0.002]])
    y = (a @ np.exp(np.outer(s_true, t))).real
    vp = fit_varpro(t, y, [-0.7 + 4.4j, -0.3])
    np.testing.assert_allclose(vp.eigenvalues, s_true, atol=1e-10)
    np.testing.assert_allclose(model_signal(t, vp), y, atol=1e-12)
    pc = fit_pencil(t, y, 3)
    np.testing.assert_allclose(pc.eigenvalues, s_true, atol=1e-8)


def test_refuses_short_window_and_says_why():
    t, roll, steer = linear_rollout(2.0, duration=3.0)  # weave unstable: grows out of range
    lam = eigenvalues(load("benchmark"), 2.0)[0]
    fit = fit_traces(t, roll, steer, lam)
    assert fit.refused is not None and fit.refused.startswith("window:")
    assert all(m.varpro is None for m in fit.modes)


def test_refuses_motion_below_noise_floor():
    t, roll, steer = linear_rollout(5.0, kick=1e-10)
    fit = fit_traces(t, roll, steer, eigenvalues(load("benchmark"), 5.0)[0])
    assert fit.refused.startswith("traces: motion below the noise floor")


def test_refuses_data_the_model_cannot_describe():
    t = np.arange(0.0, 8.0, 2e-3)
    rng = np.random.default_rng(0)
    roll, steer = 1e-3 * rng.normal(size=(2, t.size))  # white noise, no modes
    fit = fit_traces(
        t, roll, steer, eigenvalues(load("benchmark"), 5.0)[0], FitSettings(amplitude_limit=1.0)
    )
    assert fit.refused is not None and fit.refused.startswith("fit: residual")


def test_bad_shapes_raise():
    with pytest.raises(FitRefused, match="traces:"):
        fit_varpro(np.arange(10.0), np.zeros((2, 9)), [-1 + 1j])
