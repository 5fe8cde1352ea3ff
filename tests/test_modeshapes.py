"""Mode shapes and complete eigenmotions (assignment tasks d and e), without rendering."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from whipple.linear.canonical import canonical, kinematic_coefficients
from whipple.linear.parameters import load
from whipple.linear.statespace import eigenmotion_matrix
from whipple.pictures.modeshapes import (
    DISPLAY_MODES,
    MODE_MAX_ANGLE,
    complete_eigenmotion,
    front_contact,
    ghost_polylines,
    mode_shape,
    mode_shapes,
    motion_duration,
    phase_poses,
    shape_curves,
)

SPEEDS = [0.0, 1.0, 2.0, 4.0, 5.0, 6.0, 7.0, 10.0]


@pytest.fixture(scope="module")
def bench():
    return load("benchmark")


def test_shapes_are_normalised_eigenvectors(bench):
    m = canonical(bench)
    for row in mode_shapes(bench, SPEEDS):
        assert [s.mode for s in row] == list(DISPLAY_MODES)
        for s in row:
            q0 = np.array([s.phi0, s.delta0])
            assert np.linalg.norm(q0) == pytest.approx(1.0, abs=1e-12)
            assert abs(s.phi0.imag) < 1e-15 and s.phi0.real >= 0.0
            lam, v = s.eigenvalue, s.speed
            pm = m.M * lam**2 + v * m.C1 * lam + m.g * m.K0 + v**2 * m.K2
            assert np.max(np.abs(pm @ q0)) < 1e-9 * np.max(np.abs(pm))
            assert s.ratio == pytest.approx(abs(s.delta0) / abs(s.phi0))
            assert np.exp(1j * s.phase) * s.ratio * s.phi0 == pytest.approx(s.delta0)


def test_shapes_explain_the_names(bench):
    """Weave: lean and steer oscillate together; capsize: mostly lean, slow; castor: mostly
    steer, fastest decay (the facts docs/eigenmotions.md builds on)."""
    for row in mode_shapes(bench, [1.0, 2.0, 4.0, 5.0, 6.0, 7.0, 10.0]):
        weave, capsize, castor = row
        assert weave.oscillatory and not capsize.oscillatory and not castor.oscillatory
        assert 1.0 < weave.ratio < 3.0
        assert capsize.ratio < 0.7
        assert castor.ratio > 30.0
        assert castor.eigenvalue.real < min(weave.eigenvalue.real, capsize.eigenvalue.real)
    w10 = mode_shape(bench, 10.0, "weave")
    assert w10.stable and abs(w10.phase) < math.radians(10)  # nearly in phase at speed
    w1 = mode_shape(bench, 1.0, "weave")
    assert not w1.stable and w1.phase < -math.radians(90)  # steer lags far at low speed
    assert not mode_shape(bench, 7.0, "capsize").stable
    assert mode_shape(bench, 5.0, "capsize").stable


def test_unknown_mode_is_a_value_error(bench):
    with pytest.raises(ValueError, match=r"^mode:"):
        mode_shape(bench, 3.0, "wobble")


def test_phase_poses(bench):
    s = mode_shape(bench, 5.0, "weave")
    poses = phase_poses(s, 8, amplitude=0.2)
    big = max(abs(s.phi0), abs(s.delta0))
    z = 0.2 / big * np.exp(1j * poses["theta"])
    np.testing.assert_allclose(poses["phi"], (s.phi0 * z).real)
    np.testing.assert_allclose(poses["delta"], (s.delta0 * z).real)
    assert poses["t"][-1] < s.period
    r = phase_poses(mode_shape(bench, 5.0, "castor"), 5, amplitude=0.2)
    assert np.max(np.abs(np.concatenate([r["phi"], r["delta"]]))) == pytest.approx(0.2)
    assert np.all(np.diff(np.abs(r["delta"])) < 0)  # castor decays


def test_shape_curves_continuous(bench):
    c = shape_curves(bench, np.linspace(1.0, 10.0, 91))
    for name in DISPLAY_MODES:
        assert np.all(np.isfinite(c[name]["ratio"]))
    assert np.max(np.abs(np.diff(c["weave"]["phase"]))) < 0.2


@pytest.mark.parametrize(
    ("v", "mode"), [(0.0, "capsize"), (2.0, "weave"), (6.0, "capsize"), (10.0, "castor")]
)
def test_complete_eigenmotion_obeys_kinematics(bench, v, mode):
    s = mode_shape(bench, v, mode)
    m = complete_eigenmotion(bench, s, fps=200.0)
    assert m.t[0] == 0.0 and m.t[-1] == pytest.approx(motion_duration(s))
    assert m.psi[0] == 0.0 and m.y[0] == 0.0 and m.x[0] == 0.0
    np.testing.assert_allclose(m.x, v * m.t)
    limit = MODE_MAX_ANGLE[mode]
    assert max(np.abs(m.phi).max(), np.abs(m.delta).max()) == pytest.approx(limit) or (
        max(np.abs(m.phi).max(), np.abs(m.delta).max()) < limit
    )
    assert max(np.abs(m.phi).max(), np.abs(m.delta).max()) <= limit + 1e-12
    assert np.abs(m.psi).max() <= 0.3 + 1e-12 and np.abs(m.y).max() <= 1.5 + 1e-12
    # Exact solution of the 6-state system from the same start.
    x0 = np.array([m.phi[0], m.delta[0], 0, 0, 0.0, 0.0])
    x0[2:4] = (m.amplitude * s.eigenvalue * np.array([s.phi0, s.delta0])).real
    a = eigenmotion_matrix(bench, v)
    ref = np.array([expm(a * t) @ x0 for t in m.t[:: max(1, len(m) // 20)]])
    got = np.stack([m.phi, m.delta, m.psi, m.y], -1)[:: max(1, len(m) // 20)]
    np.testing.assert_allclose(got, ref[:, [0, 1, 4, 5]], atol=1e-9)
    ak, bk = kinematic_coefficients(bench)
    dpsi = np.gradient(m.psi, m.t)
    rhs = ak * np.gradient(m.delta, m.t) + bk * v * m.delta
    assert np.max(np.abs(dpsi - rhs)[2:-2]) < 1e-2 * max(np.abs(dpsi).max(), 1e-3)


def test_ghost_is_the_upright_bicycle_at_rest(bench):
    z = np.zeros(1)
    lines = ghost_polylines(bench, z, z, z, z, z)
    rear_rim, front_rim = lines[0][0], lines[1][0]
    q = bench.values
    np.testing.assert_allclose(rear_rim.max(axis=0)[2], 0.0, atol=1e-12)  # touches ground
    np.testing.assert_allclose(front_rim.mean(axis=0)[[0, 2]], [q["w"], -q["rF"]], atol=0.02)
    # Leaning right by phi moves the top of the rear rim right by about 2 rR phi.
    lean = ghost_polylines(bench, np.array([0.01]), z, z, z, z)[0][0]
    top = np.argmin(rear_rim[:, 2])
    assert lean[top, 1] == pytest.approx(2 * q["rR"] * 0.01, rel=1e-6)


def test_front_contact_first_order(bench):
    m = complete_eigenmotion(bench, mode_shape(bench, 6.0, "weave"))
    xf, yf = front_contact(bench, m)
    q = bench.values
    np.testing.assert_allclose(xf - m.x, q["w"])
    assert np.all(np.isfinite(yf))


def test_amplitude_is_chosen_per_mode(bench):
    """The capsize (nearly pure lean) and castor (nearly pure steer) may swing further
    than the weave; ``a`` scales the unit eigenvector to the motion shown."""
    assert MODE_MAX_ANGLE["capsize"] > MODE_MAX_ANGLE["weave"]
    for mode in DISPLAY_MODES:
        s = mode_shape(bench, 5.0, mode)
        m = complete_eigenmotion(bench, s)
        x0 = m.amplitude * np.array([s.phi0, s.delta0])
        np.testing.assert_allclose([m.phi[0], m.delta[0]], x0.real, atol=1e-12)
        biggest = max(np.abs(m.phi).max(), np.abs(m.delta).max())
        assert biggest <= MODE_MAX_ANGLE[mode] + 1e-12
        # a binding limit: the angle, the yaw (0.3 rad) or the excursion (1.5 m)
        assert (
            biggest == pytest.approx(MODE_MAX_ANGLE[mode])
            or np.abs(m.psi).max() == pytest.approx(0.3)
            or np.abs(m.y).max() == pytest.approx(1.5)
        )
