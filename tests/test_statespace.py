"""State-space forms (assignment tasks a, e) and the conventions module."""

from __future__ import annotations

import numpy as np
import pytest

from whipple.linear.canonical import kinematic_coefficients
from whipple.linear.conventions import (
    EIGENMOTION_STATE_NAMES,
    STATE_NAMES,
    inertia_to_mujoco,
    steer_axis_mujoco,
    vector_to_mujoco,
)
from whipple.linear.eigen import eigen, eigenvalues
from whipple.linear.parameters import load
from whipple.linear.statespace import eigenmotion, eigenmotion_matrix, state_matrices


def test_state_names():
    assert STATE_NAMES == ("phi", "delta", "phi_dot", "delta_dot")
    assert EIGENMOTION_STATE_NAMES[-2:] == ("psi", "y")


@pytest.mark.parametrize("v", [0.0, 3.0, 5.0, 8.0])
def test_state_matrix_reproduces_second_order_equations(v):
    from whipple.linear.canonical import canonical

    p = load("benchmark")
    m = canonical(p)
    a, bu = state_matrices(p, v)
    rng = np.random.default_rng(int(v))
    x, f = rng.normal(size=4), rng.normal(size=2)
    xdot = a @ x + bu @ f
    q, qd, qdd = x[:2], x[2:], xdot[2:]
    np.testing.assert_allclose(xdot[:2], qd)
    lhs = m.M @ qdd + v * m.C1 @ qd + (m.g * m.K0 + v * v * m.K2) @ q
    np.testing.assert_allclose(lhs, f, atol=1e-12)


def test_eigenmotion_matrix_adds_two_zero_roots():
    p = load("benchmark")
    lam6 = np.linalg.eigvals(eigenmotion_matrix(p, 5.0))
    lam4 = eigenvalues(p, 5.0)[0]
    small = np.sort(np.abs(lam6))[:2]
    assert np.all(small < 1e-12)
    big = lam6[np.abs(lam6) > 1e-9]
    np.testing.assert_allclose(np.sort_complex(big), np.sort_complex(lam4), atol=1e-11)


def test_eigenmotion_obeys_kinematics():
    p = load("benchmark")
    v = 5.0
    e = eigen(p, v)
    t = np.linspace(0.0, 2.0, 20001)
    m = eigenmotion(p, v, e.values[0, 0], e.vectors[0, :, 0], t, amplitude=0.01)
    ak, bk = kinematic_coefficients(p)
    dt = t[1] - t[0]
    psid = np.gradient(m["psi"], dt)
    deld = np.gradient(m["delta"], dt)
    yd = np.gradient(m["y"], dt)
    inner = slice(5, -5)
    np.testing.assert_allclose(psid[inner], (ak * deld + bk * v * m["delta"])[inner], atol=1e-6)
    np.testing.assert_allclose(yd[inner], (v * m["psi"])[inner], atol=1e-6)
    np.testing.assert_allclose(m["x"], v * t)


def test_conversion_to_mujoco_frame():
    # Meijaard (x fwd, y right, z down) -> MuJoCo (x fwd, y left, z up).
    np.testing.assert_array_equal(vector_to_mujoco([1.0, 2.0, 3.0]), [1.0, -2.0, -3.0])
    p = load("benchmark")
    ib = np.array([[p["IBxx"], 0, p["IBxz"]], [0, p["IByy"], 0], [p["IBxz"], 0, p["IBzz"]]])
    im = inertia_to_mujoco(ib)
    assert im[0, 2] == -p["IBxz"] and im[2, 0] == -p["IBxz"]
    np.testing.assert_array_equal(np.diag(im), np.diag(ib))
    axis = steer_axis_mujoco(p["lambda"])
    # Pointing down and forward; tilt lambda from the vertical.
    assert axis[2] < 0 and axis[0] > 0
    assert np.arccos(-axis[2]) == pytest.approx(p["lambda"], abs=1e-15)
