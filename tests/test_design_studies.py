"""Section V and Appendix B of Papadopoulos (1987) as library functions and commands.

Each test that checks a claim of the report names the section and states the numbers
(benchmark bicycle of Meijaard et al. 2007 unless said otherwise). Reference values come
from an independent computation: Meijaard's canonical matrices (published or rebuilt from
the 25 parameters), a matrix exponential, 3-D rigid-body kinematics, or an integration.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from tests.cli_helpers import run, strict_json
from whipple.cli import main
from whipple.design import papadopoulos as pap
from whipple.design.disturbances import (
    default_points,
    fixed_lines,
    lean_steer,
    lean_steer_gains,
    lean_steer_ranges,
    misalignment,
    point_force_moments,
    sidewind,
    skateboard,
)
from whipple.design.loading import load
from whipple.design.steady import (
    as_p17,
    assemblies,
    constant_moment_response,
    det_k_zero_speeds,
    sampled_history,
    sine_history,
    smooth_ramp,
    steady_side_forces,
    steady_turning,
    tricycle_ranges,
    tricycle_torque,
)
from whipple.linear.canonical import canonical

S = np.diag([1.0, -1.0])


@pytest.fixture(scope="module")
def bench():
    return load("benchmark")


@pytest.fixture(scope="module")
def q(bench):
    return as_p17(bench)


def _meijaard_state(ref, v):
    """State matrix of Meijaard's published canonical matrices (phi, delta)."""
    m = np.array(ref["M"])
    c = v * np.array(ref["C1"])
    k = 9.81 * np.array(ref["K0"]) + v * v * np.array(ref["K2"])
    mi = np.linalg.inv(m)
    return np.block([[np.zeros((2, 2)), np.eye(2)], [-mi @ k, -mi @ c]]), mi


# ------------------------------------------------------------------ section V: steady


def test_det_k_is_e_and_vanishes_at_the_capsize_speed(bench, q, meijaard2007):
    # Section V: "the determinant of the K matrix is just E" - the factor is 1 (the report's
    # K is S K_M S, det S = -1 twice). det K = 5607.60 - 154.515 V^2 (N^2 m^2); zero at
    # 6.024262 m/s = the published capsize speed (Meijaard 2007: 6.02426201538837),
    # i.e. 13.5 mph, "between 10-20 mph" as the report says.
    z = det_k_zero_speeds(bench)
    c = pap.coefficients(q)
    assert z["poly"][0] == pytest.approx(float(c.e0), rel=1e-12)
    assert z["poly"][1] == pytest.approx(0.0, abs=1e-9)
    assert z["poly"][2] == pytest.approx(float(c.e2), rel=1e-12)
    assert z["speeds"] == pytest.approx([meijaard2007["speeds"]["capsize"]], rel=1e-9)
    assert 10 * 0.44704 < z["speeds"][0] < 20 * 0.44704
    v = np.linspace(0.5, 9.0, 18)
    ref = meijaard2007["canonical"]
    detm = [np.linalg.det(9.81 * np.array(ref["K0"]) + vi**2 * np.array(ref["K2"])) for vi in v]
    assert np.allclose(steady_turning(bench, v)["detK"], detm, rtol=1e-9)


def test_balanced_turn_stiffness_and_lean_against_speed(bench, meijaard2007):
    # Section V: "K_chichi is always a large negative constant" (-794.12 N m/rad);
    # "K_chipsi is typically positive at very low speeds (25.50 N m/rad at 0), but at
    # normal speeds it is always negative ... proportional to V^2"; M_psi_bal and psi have
    # opposite signs in the stable range (4.29-6.02 m/s) - the rider restrains the bar.
    ref = meijaard2007["canonical"]
    v = np.linspace(4.3, 6.0, 12)
    st = steady_turning(bench, v)
    assert np.all(st["K_chichi"] == pytest.approx(9.81 * ref["K0"][0][0], rel=1e-9))
    assert np.all(st["torque_per_steer"] < 0)
    k0 = steady_turning(bench, 0.0)
    assert float(k0["K_chipsi"]) == pytest.approx(-9.81 * ref["K0"][0][1], rel=1e-9)
    assert float(k0["K_chipsi"]) == pytest.approx(25.501, abs=1e-3)
    hi = steady_turning(bench, np.array([10.0, 20.0]))
    assert np.all(hi["K_chipsi"] < 0)
    ratio = hi["K_chipsi"][1] / hi["K_chipsi"][0]
    assert 3.9 < ratio < 4.1  # ~ V^2 (4.03)
    # Per unit curvature: the path curvature of a steady turn is psi cos(lambda) / c_w.
    kap = np.cos(0.1 * np.pi) / 1.02
    assert np.allclose(st["torque_per_curvature"] * kap, st["torque_per_steer"], rtol=1e-12)
    # Above the capsize speed the handlebar centres itself: M_psi_bal/psi > 0 (+1.159 at 6.5).
    assert float(steady_turning(bench, 6.5)["torque_per_steer"]) == pytest.approx(1.1593, abs=1e-3)


def test_constant_steer_moment_first_the_same_way_finally_the_opposite(bench, meijaard2007):
    # Section V: a right-steering moment (M_psi = -1 N m) on the benchmark at 5 m/s steers
    # right first (psi'' = -4.324 rad/s^2 at t = 0+), the lean goes left and never back,
    # psi reverses at t = 0.5371 s and ends at +0.4552 rad (left) = K^-1 f. Checked against
    # the matrix exponential of Meijaard's published matrices (delta = -psi).
    r = constant_moment_response(bench, 5.0, "steer", -1.0, duration=40.0)
    assert r.stable
    assert r.initial_psi_ddot == pytest.approx(-4.3238, abs=1e-3)
    assert r.initial_psi_ddot < 0 < r.steady_psi
    assert len(r.psi_sign_changes) == 1
    assert r.psi_sign_changes[0] == pytest.approx(0.5371, abs=1e-3)
    assert r.chi_sign_changes == [] and np.all(r.history.chi[1:] < 0)
    a, mi = _meijaard_state(meijaard2007["canonical"], 5.0)
    b = np.concatenate([np.zeros(2), mi @ np.array([0.0, 1.0])])  # T_delta = -M_psi = +1

    def x(t):
        return np.linalg.solve(a, (expm(a * t) - np.eye(4)) @ b)

    assert x(r.psi_sign_changes[0])[1] == pytest.approx(0.0, abs=1e-9)
    assert -x(40.0)[1] == pytest.approx(r.history.psi[-1], rel=1e-7)
    assert r.history.psi[-1] == pytest.approx(r.steady_psi, rel=1e-3)
    # The same holds across the stable range: initial and final steer of opposite signs.
    for v in (4.5, 5.5, 6.0):
        rv = constant_moment_response(bench, v, "steer", -1.0, duration=5.0)
        assert rv.initial_psi_ddot < 0 < rv.steady_psi


def test_constant_lean_moment_response(bench):
    # Section V, "Effect of lean torque": with K_psipsi > 0 (standard bicycle, 5 m/s:
    # 58.48 N m/rad) a rightward tipping moment leans and steers right in the end:
    # chi = +0.03352, psi = -0.01462 rad per N m; and (bracketed remark) with K_psichi > 0 it
    # "will try (initially) to steer to the left": psi''(0+) = +0.1241 rad/s^2 and the
    # straight-running steer moment M_psi/M_chi = K_psichi/K_chichi = -0.03211.
    r = constant_moment_response(bench, 5.0, "lean", 1.0, duration=40.0)
    assert r.steady_chi == pytest.approx(0.033517, rel=1e-4)
    assert r.steady_psi == pytest.approx(-0.014616, rel=1e-4)
    assert r.initial_psi_ddot == pytest.approx(0.12409, rel=1e-3) and r.initial_chi_ddot > 0
    assert r.history.psi[-1] == pytest.approx(r.steady_psi, rel=1e-3)
    st = steady_turning(bench, 5.0)
    assert float(st["straight_steer_moment_per_lean_moment"]) == pytest.approx(-0.032113, rel=1e-4)


def test_constant_and_v_squared_det_k_designs(q):
    # Section V: with det K constant "the equilibrium steer angle for a given steer moment
    # will be independent of speed" - the gyro-free benchmark (S_f = S_r = 0) has
    # det K = e0 = 5607.6 at all speeds and psi/M_psi = K_chichi/det K = -0.14161 rad/(N m);
    # its lean -K_chipsi/det K is affine in V^2 (-g nu/det K = -0.004548 at V = 0), so
    # "proportional to V^2" holds only once V^2 kappa m_t h_t >> g nu. With nu = 0
    # (c_f = 0, d = 0) det K is proportional to V^2 and the lean is independent of speed.
    v = np.array([1.0, 3.0, 6.0, 9.0])
    g0 = dict(q, S_f=0.0, S_r=0.0)
    st = steady_turning(g0, v)
    assert np.allclose(st["detK"], 5607.6037, rtol=1e-7)
    assert np.allclose(st["K_chichi"] / st["detK"], -0.141614, rtol=1e-5)
    assert float(-steady_turning(g0, 0.0)["K_chipsi"] / 5607.6037) == pytest.approx(
        -0.004548, abs=1e-6
    )
    lam = q["lambda"]
    flat = dict(q, c_f=0.0, l_f=-q["h_f"] * np.tan(lam))
    st = steady_turning(flat, v)
    assert np.allclose(st["detK"] / v**2, st["detK"][0], rtol=1e-12)
    chi_per_m = -st["K_chipsi"] / st["detK"]
    assert np.allclose(chi_per_m, chi_per_m[0], rtol=1e-12)


# ---------------------------------------------------------- sidewind and fixed lines


def _front_axis(q):
    lam = q["lambda"]
    p_axis = np.array([0.0, q["c_w"] + q["c_f"] / np.cos(lam), 0.0])
    u = np.array([0.0, -np.sin(lam), np.cos(lam)])
    return p_axis, u


def _steered_positions(q, psi, front_pts, rear_pts):
    """3-D positions (X right, Y forward, Z up) after steering the upright stationary
    bicycle by psi (left) with the rear assembly yawing about the vertical through P_r so
    that the front contact does not move sideways (no side slip)."""
    p_axis, u = _front_axis(q)
    rs = Rotation.from_rotvec(psi * u)
    contact = np.array([0.0, q["c_w"], 0.0])
    moved = p_axis + rs.apply(contact - p_axis)

    def x_of(theta):
        return Rotation.from_rotvec([0, 0, theta]).apply(moved)[0]

    theta = brentq(x_of, -0.1, 0.1, xtol=1e-16)
    rt = Rotation.from_rotvec([0, 0, theta])
    front = rt.apply(p_axis + rs.apply(front_pts - p_axis))
    rear = rt.apply(rear_pts)
    return front, rear


def test_fixed_lines_from_three_dimensional_virtual_work(bench, q):
    # Section V, Fig. 4: the rear fixed line is the vertical through P_r, the front one runs
    # from P_f to P'' = (0, 3.3855 m); lateral forces there give M_psi = 0. Independent:
    # the generalised forces are the virtual work of the force in a steer displacement of
    # the stationary upright bicycle (3-D rotations about the tilted steer axis, rear yaw
    # solved so that the front contact does not slide), and in a lean about the ground line.
    fl = fixed_lines(bench)
    assert fl["P_double_prime"][1] == pytest.approx(3.385452, rel=1e-6)
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(-0.5, 1.5, 6), rng.uniform(0.0, 1.5, 6)])
    ay, az, a0 = fl["front_line"]
    on_front = np.array([[y, (a0 - ay * y) / az] for y in (0.0, 0.4, 0.9, q["c_w"])])
    on_rear = np.array([[0.0, z] for z in (0.3, 1.0, 2.0)])
    allpts = np.vstack([pts, on_front, on_rear])
    xyz = np.column_stack([np.zeros(len(allpts)), allpts])
    h = 1e-6
    fp, rp = _steered_positions(q, h, xyz, xyz)
    fm, rm = _steered_positions(q, -h, xyz, xyz)
    dx_front = (fp[:, 0] - fm[:, 0]) / (2 * h)
    dx_rear = (rp[:, 0] - rm[:, 0]) / (2 * h)
    for i, (y, z) in enumerate(allpts):
        _, mp_f = point_force_moments(bench, 1.0, (y, z), "front")
        mx_r, mp_r = point_force_moments(bench, 1.0, (y, z), "rear")
        assert float(mp_f) == pytest.approx(dx_front[i], abs=1e-7)
        assert float(mp_r) == pytest.approx(dx_rear[i], abs=1e-7)
        # lean: rotation about the ground line through P_r moves the point z per radian
        lean = Rotation.from_rotvec([0, h, 0]).apply(xyz[i])[0] / h
        assert float(mx_r) == pytest.approx(lean, rel=1e-6)
    n = len(pts)
    assert np.allclose(dx_front[n : n + 4], 0.0, atol=1e-7)
    assert np.allclose(dx_rear[n + 4 :], 0.0, atol=1e-9)
    # A force ahead of the front fixed line turns the handlebar away from it (right for a
    # force to the right): M_psi < 0 at the front mass centre, 0.0971 m ahead of the line.
    assert float(point_force_moments(bench, 1.0, default_points(bench)["front"], "front")[1]) < 0


def _add_point_mass(values: dict, body: str, m: float, x: float, z: float) -> dict:
    """Add a point mass at (x, z) (Meijaard axes, z down) to body B or H."""
    v = dict(values)
    m0, x0, z0 = v[f"m{body}"], v[f"x{body}"], v[f"z{body}"]
    mn = m0 + m
    xn, zn = (m0 * x0 + m * x) / mn, (m0 * z0 + m * z) / mn

    def shift(mass, dx, dz):
        return mass * np.array([dz * dz, dx * dx + dz * dz, dx * dx, -dx * dz])

    add = shift(m0, x0 - xn, z0 - zn) + shift(m, x - xn, z - zn)
    for key, d in zip(("xx", "yy", "zz", "xz"), add, strict=True):
        v[f"I{body}{key}"] = v[f"I{body}{key}"] + d
    v[f"m{body}"], v[f"x{body}"], v[f"z{body}"] = mn, xn, zn
    return v


def test_masses_on_the_fixed_lines_leave_the_steer_equation_unchanged(bench, q):
    # Section V footnote: "Masses placed on the front and rear 'fixed lines' leave the full
    # steer equation absolutely unchanged". Independent: Meijaard's canonical matrices from
    # the 25 parameters with a 2 kg point mass added to the front frame on the front fixed
    # line (and to the rear frame on the vertical through P_r); the steer rows of M, C1,
    # K0, K2 stay the same to 1e-12, while a mass 0.1 m ahead of the line changes them.
    fl = fixed_lines(bench)
    ay, az, a0 = fl["front_line"]
    base = canonical(bench.values)
    for y in (0.3, 0.8):
        zf = (a0 - ay * y) / az
        for vals in (
            _add_point_mass(bench.values, "H", 2.0, y, -zf),
            _add_point_mass(bench.values, "B", 2.0, 0.0, -1.3),
        ):
            new = canonical(vals)
            for name in ("M", "C1", "K0", "K2"):
                assert np.allclose(getattr(new, name)[1], getattr(base, name)[1], atol=1e-12)
            assert not np.allclose(new.M[0, 0], base.M[0, 0])
    off = canonical(_add_point_mass(bench.values, "H", 2.0, 0.9, -(a0 - ay * 0.8) / az))
    assert abs(off.K0[1, 1] - base.K0[1, 1]) > 1e-3


def test_sidewind_psi_zero_condition_and_initial_ratio(bench, q, meijaard2007):
    # Section V, "Effect of sidewind": psi = 0 in the steady response exactly when
    # K_psichi/K_chichi = (M_psi)_w/(M_chi)_w; from the published K0 that ratio is
    # K0_dp/K0_pp with the sign of delta = -psi: -0.032113, speed-independent. A rear force
    # at height 1 m placed y = -K_psichi/(K_chichi mu) = 0.4305 m ahead of P_r meets it:
    # then psi = 0 at every speed and the lean is M_chi/K_chichi (into the wind).
    k0 = np.array(meijaard2007["canonical"]["K0"])
    ratio = -k0[1, 0] / k0[0, 0]
    assert ratio == pytest.approx(-0.032113, abs=1e-6)
    st = steady_turning(bench, 5.0)
    assert float(st["K_psichi"] / st["K_chichi"]) == pytest.approx(ratio, rel=1e-9)
    mu = q["c_f"] / q["c_w"]
    y = -1.0 * ratio / mu
    assert y == pytest.approx(0.4305, abs=1e-4)
    v = np.array([4.5, 5.0, 5.5])
    w = sidewind(bench, v, 0.0, (1.0, 0.5), 20.0, (y, 1.0))
    assert np.allclose(w["psi"], 0.0, atol=1e-12)
    assert np.allclose(w["chi"], 20.0 / float(st["K_chichi"]), rtol=1e-10)
    assert np.all(w["chi"] < 0)  # a force to the right: lean left, into the wind
    # psi''/chi'' of the report's formula = (M^-1 f)_psi / (M^-1 f)_chi with Meijaard's M.
    w = sidewind(bench, 5.0, 10.0, (0.95, 0.55), 40.0, (0.29, 0.89))
    f = S @ np.array([float(w["M_chi"]), float(w["M_psi"])])
    acc = S @ np.linalg.solve(np.array(meijaard2007["canonical"]["M"]), f)
    assert float(w["initial_ratio"]) == pytest.approx(acc[1] / acc[0], rel=1e-9)


def test_towing_string_behind_the_front_fixed_line(bench):
    # Section V, "Towing a bicycle": a string pulling towards the desired path (here to
    # the left, F = -10 N) fastened to the front assembly *behind* the fixed line, at
    # (0.6, 0.8) m, turns the handlebar away from the path (M_psi = -1.8356 N m, right) so
    # "the bicycle will eventually steer towards it" (steady psi > 0, left, at 5 m/s); its
    # tipping moment (M_chi = -8 N m, left) "also contributes to steering in the
    # appropriate direction" on a conventional bicycle.
    fl = fixed_lines(bench)
    ay, az, a0 = fl["front_line"]
    assert ay * 0.6 + az * 0.8 < a0  # behind the front fixed line
    mx, mp = (float(x) for x in point_force_moments(bench, -10.0, (0.6, 0.8), "front"))
    assert mp == pytest.approx(-1.8356, abs=1e-4) and mx == pytest.approx(-8.0, rel=1e-12)
    st = steady_turning(bench, 5.0)
    k = np.array([[st["K_chichi"], st["K_chipsi"]], [st["K_psichi"], st["K_psipsi"]]], float)
    from_steer = np.linalg.solve(k, [0.0, mp])[1]
    from_tip = np.linalg.solve(k, [mx, 0.0])[1]
    assert from_steer > 0 and from_tip > 0


# ------------------------------------------------------------------ misalignment


def test_misaligned_front_contact_three_steps(bench, q):
    # Section V, "Qualitative effects of misalignment": front contact 1 cm to the right.
    # (b) lean right until the mass centre is over the contact line: chi = e l_t/(c_w h_t)
    # = 0.003895 rad; (c) the rider steers right, M_psi = -0.8565 N m, of which the lean
    # contributes only +0.0993 ("the effect of this small lean on the steering moment is
    # small"); hands off the benchmark turns right (psi = -0.3898 rad at 5 m/s).
    e = 0.01
    m = misalignment(bench, np.array([5.0]), offset=e)
    assert float(m["straight_chi"][0]) == pytest.approx(
        e * q["l_t"] / (q["c_w"] * q["h_t"]), rel=1e-12
    )
    assert float(m["straight_M_psi"][0]) == pytest.approx(-0.85647, rel=1e-4)
    assert abs(m["straight_M_psi_lean"][0]) < 0.12 * abs(m["straight_M_psi_load"][0])
    assert float(m["free_psi"][0]) == pytest.approx(-0.38983, rel=1e-4)
    # Independent 3-D statics for (c): lean the bicycle by chi about the ground line; the
    # rider's moment cancels the moments about the (leaned) steer axis of the front load
    # N_f at the offset contact and of the front weight (e small, so first order).
    e = 1e-5
    chi = e * q["l_t"] / (q["c_w"] * q["h_t"])
    lean = Rotation.from_rotvec([0, chi, 0])
    p_axis, u = _front_axis(q)
    p_axis, u = lean.apply(p_axis), lean.apply(u)
    a = assemblies(q)
    contact = np.array([e, q["c_w"], 0.0])
    mf_pos = lean.apply(np.array([0.0, q["c_w"] + q["l_f"], q["h_f"]]))
    moment = np.cross(contact - p_axis, [0, 0, a["N_f"]]) @ u
    moment += np.cross(mf_pos - p_axis, [0, 0, -q["m_f"] * q["g"]]) @ u
    rider = float(misalignment(bench, 5.0, offset=e)["straight_M_psi"])
    assert rider == pytest.approx(-moment, rel=1e-4)


def test_gyro_free_misaligned_bicycle_keeps_its_static_steer(q, meijaard2007):
    # Section V: "in the absence of gyroscopic torques, [it] will keep exactly the same steer
    # angle" as the stationary balanced bicycle whose handlebar needs no torque. Benchmark
    # with S_f = S_r = 0, 1 cm offset: psi = -0.12129 rad at 0, 3, 6 and 9 m/s, the static
    # balance K(0)^-1 e N_f [-1, sin(lambda)] with the published K0.
    g0 = dict(q, S_f=0.0, S_r=0.0)
    m = misalignment(g0, np.array([0.0, 3.0, 6.0, 9.0]), offset=0.01)
    assert np.allclose(m["free_psi"], m["free_psi"][0], rtol=1e-10)
    k0 = 9.81 * S @ np.array(meijaard2007["canonical"]["K0"]) @ S
    n_f = q["m_t"] * q["g"] * q["l_t"] / q["c_w"]
    static = np.linalg.solve(k0, 0.01 * n_f * np.array([-1.0, np.sin(q["lambda"])]))
    assert float(m["free_psi"][0]) == pytest.approx(static[1], rel=1e-9)
    assert static[1] == pytest.approx(-0.12129, abs=1e-5)
    # With the wheels' spin the hands-off steer changes with speed.
    spin = misalignment(q, np.array([0.0, 3.0]), offset=0.01)["free_psi"]
    assert abs(spin[1] - spin[0]) > 0.01


def test_toe_acts_through_the_heading_only(bench):
    # Toe alpha: traces parallel at psi = -alpha/cos(lambda); at V = 0 toe has no effect.
    m = misalignment(bench, np.array([0.0, 5.0]), toe=0.01)
    assert float(m["straight_psi"][0]) == pytest.approx(-0.01 / np.cos(0.1 * np.pi), rel=1e-12)
    assert float(m["free_psi"][0]) == 0.0 and float(m["free_chi"][0]) == 0.0
    assert abs(float(m["free_psi"][1])) > 0


# ----------------------------------------------------------------------- tricycle


def test_tricycle_forward_stable_backward_never(bench, meijaard2007):
    # Section IV / Appendix B "Tricycles": chi = 0, steer equation alone. From Meijaard's
    # published numbers the benchmark tricycle steers stably hands-off forward above
    # sqrt(-g K0_dd / K2_dd) = 1.7230 m/s; backward (the shopping cart) the damping
    # v C1_dd changes sign and it is never stable.
    ref = meijaard2007["canonical"]
    rng = tricycle_ranges(bench)
    vmin = math.sqrt(-9.81 * ref["K0"][1][1] / ref["K2"][1][1])
    assert rng["forward"] == [(pytest.approx(vmin, rel=1e-9), math.inf)]
    assert vmin == pytest.approx(1.7230, abs=1e-4)
    assert rng["backward"] == []
    assert rng["C_poly"][1] == pytest.approx(ref["C1"][1][1], rel=1e-9)


def test_tricycle_torque_for_a_lean_free_turn(bench, meijaard2007):
    # Appendix B: "If psi(t) is given, this equation delivers the steering torque M_psi
    # required ... the lean equation gives the supporting moment M_chi". Checked against
    # Meijaard's rows with phi = 0, delta = -psi, T_delta = -M_psi, T_phi = M_chi.
    ref = meijaard2007["canonical"]
    v = 3.0
    t = np.linspace(0, 2, 201)
    psi, dpsi, ddpsi = smooth_ramp(t, 0.1, 1.0)
    mom = tricycle_torque(bench, v, psi, dpsi, ddpsi)
    m, c1, k0, k2 = (np.array(ref[k]) for k in ("M", "C1", "K0", "K2"))
    k = 9.81 * k0 + v * v * k2
    d, dd, ddd = -psi, -dpsi, -ddpsi
    t_delta = m[1, 1] * ddd + v * c1[1, 1] * dd + k[1, 1] * d
    t_phi = m[0, 1] * ddd + v * c1[0, 1] * dd + k[0, 1] * d
    assert np.allclose(mom["M_psi"], -t_delta, atol=1e-9)
    assert np.allclose(mom["M_chi"], t_phi, atol=1e-9)
    # Steady part (t > 1 s): M_psi = K_psipsi psi = 1.6009 N m at 3 m/s, 0.1 rad.
    assert mom["M_psi"][-1] == pytest.approx(16.009 * 0.1, rel=1e-4)
    # The ramp is smooth: psi'' starts and ends at zero and matches the second difference
    # of psi (step 0.01 s) to 4 % of its peak (the jerk jumps at t = 0 and 1 s).
    assert ddpsi[0] == 0.0 and ddpsi[100] == 0.0
    fd = np.diff(psi, 2) / (t[1] - t[0]) ** 2
    assert np.max(np.abs(fd - ddpsi[1:-1])) < 0.04 * np.max(np.abs(ddpsi))


def test_sampled_history_rates():
    t = np.linspace(0, 2, 401)
    psi, dpsi, ddpsi = sine_history(t, 0.05, 0.5)
    _, d1, d2 = sampled_history(t, psi)
    assert np.max(np.abs(d1 - dpsi)) < 1e-6
    assert np.max(np.abs(d2[5:-5] - ddpsi[5:-5])) < 1e-4
    with pytest.raises(ValueError, match="steer-history"):
        sampled_history(t[::-1], psi)


# -------------------------------------------------------------------- side forces


def test_side_forces_sum_to_centripetal_force_in_a_steady_turn(bench, q):
    # Appendix B "Lateral forces on wheels", eqs. (1) and (2b): balanced turn psi = 0.01
    # rad. Sum = m_t V^2 cos(lambda) psi / c_w (centripetal, independent): -21.91 N at 5 m/s
    # (rear -14.56, front -7.35 N). The ground force is nearly in the wheel plane (report,
    # tyre outline: "the force of the ground is nearly in the plane of the wheel"): the
    # components perpendicular to the wheels are +0.019 N rear and +0.965 N front.
    f = steady_side_forces(bench, np.array([3.0, 5.0, 7.0]), 0.01)
    cent = -q["m_t"] * np.array([9.0, 25.0, 49.0]) * np.cos(q["lambda"]) / q["c_w"] * 0.01
    assert np.allclose(f["F_Xr"] + f["F_Xf"], cent, rtol=1e-12)
    assert f["F_Xr"][1] == pytest.approx(-14.562, abs=1e-3)
    assert f["F_Xf"][1] == pytest.approx(-7.3496, abs=1e-3)
    assert abs(f["lateral_r"][1]) < 0.002 * abs(f["F_Xr"][1])
    assert abs(f["lateral_f"][1]) < 0.14 * abs(f["F_Xf"][1])
    # With the loads as Appendix B prints them the front force would not be in-plane.
    assert abs(f["lateral_f_printed"][1]) > 0.9 * abs(f["F_Xf"][1])


def test_side_forces_along_a_transient_equal_mass_centre_acceleration(bench, q):
    # Appendix B: forces from eqs. (1), (2b) along the constant-steer-moment motion (1 N m,
    # 5 m/s). Independent: integrate the heading and the rear-contact path (theta' = mu psi'
    # + V kappa psi, X' = -V theta), place each assembly's mass centre (front: steered about
    # the tilted axis), and differentiate the mass centre's X twice numerically.
    V = 5.0
    r = constant_moment_response(bench, V, "steer", 1.0, duration=3.0, n=3001)
    h = r.history
    a = assemblies(q)
    mu, kap = q["c_f"] / q["c_w"], np.cos(q["lambda"]) / q["c_w"]
    from scipy.interpolate import CubicSpline

    sp = CubicSpline(h.t, h.psi)
    sol = solve_ivp(
        lambda t, y: [mu * sp(t, 1) + V * kap * sp(t), -V * y[0]],
        (0, 3.0), [0.0, 0.0], t_eval=h.t, rtol=1e-11, atol=1e-14, method="DOP853",
    )  # fmt: skip
    theta, x = sol.y
    x_rear = x - a["l_r"] * theta + a["h_r"] * h.chi
    x_front = x - (q["c_w"] + q["l_f"]) * theta + q["h_f"] * h.chi - a["d"] * h.psi
    xg = (a["m_r"] * x_rear + q["m_f"] * x_front) / q["m_t"]
    acc = np.gradient(np.gradient(xg, h.t), h.t)
    total = h.forces["F_Xr"] + h.forces["F_Xf"]
    sl = slice(20, -20)
    assert np.max(np.abs(q["m_t"] * acc[sl] - total[sl])) < 2e-3 * np.max(np.abs(total))


# -------------------------------------------------------------- lean-steer law


def test_steer_proportional_to_lean_stabilises(bench, meijaard2007):
    # Section IV: "a bicycle can be stabilised if the steer angle is controlled to be
    # proportional to the lean, psi ~ -k0 chi". Benchmark, k0 = 1: stable above 3.2711 m/s,
    # from Meijaard's published matrices: (M_pp + k0 M_pd) phi'' + k0 v C1_pd phi' +
    # (g K0_pp + v^2 K2_pp + k0 (g K0_pd + v^2 K2_pd)) phi = 0 with delta = k0 phi.
    ref = meijaard2007["canonical"]
    m, c1, k0m, k2m = (np.array(ref[k]) for k in ("M", "C1", "K0", "K2"))
    k0 = 1.0
    vlow = math.sqrt(-9.81 * (k0m[0, 0] + k0 * k0m[0, 1]) / (k2m[0, 0] + k0 * k2m[0, 1]))
    assert lean_steer_ranges(bench, k0) == [(pytest.approx(vlow, rel=1e-9), math.inf)]
    assert vlow == pytest.approx(3.2711, abs=1e-4)
    ls = lean_steer(bench, 5.0, k0)
    assert float(ls.a[0]) == pytest.approx(m[0, 0] + k0 * m[0, 1], rel=1e-9)
    assert float(ls.b[0]) == pytest.approx(k0 * 5.0 * c1[0, 1], rel=1e-9)
    assert lean_steer_ranges(bench, -1.0) == []  # steering out of the lean never works
    # Gains at 5 m/s: k0 > 0.42030 (and a band of huge negative gains below -34.844 where
    # a, b, c all turn negative); each end is where one coefficient vanishes.
    g = lean_steer_gains(bench, 5.0)[0]
    assert g[-1][0] == pytest.approx(0.42030, abs=1e-4) and g[-1][1] == math.inf
    assert not lean_steer(bench, 5.0, 0.419).stable[0] and lean_steer(bench, 5.0, 0.421).stable[0]


def test_lean_steer_moment_holds_the_law_in_the_full_equations(bench):
    # Appendix B "Steer angle given as function of motion": insert the lean solution into
    # the steer equation to get M_psi. Applying that M_psi(t) to the full two-degree
    # equations reproduces psi = -k0 chi.
    k0, v = 1.0, 5.0
    ls = lean_steer(bench, v, k0)
    a, b, c = float(ls.a[0]), float(ls.b[0]), float(ls.c[0])
    lam = np.roots([a, b, c])
    t = np.linspace(0, 2, 201)
    chi = np.real(np.exp(lam[0] * t))  # one free mode, chi(0) = 1... complex pair
    chi0, dchi0 = 0.01, 0.0
    z = np.linalg.solve(np.array([[1, 1], [lam[0], lam[1]]]), [chi0, dchi0])
    chi = np.real(z[0] * np.exp(lam[0] * t) + z[1] * np.exp(lam[1] * t))
    dchi = np.real(z[0] * lam[0] * np.exp(lam[0] * t) + z[1] * lam[1] * np.exp(lam[1] * t))
    ddchi = np.real(
        z[0] * lam[0] ** 2 * np.exp(lam[0] * t) + z[1] * lam[1] ** 2 * np.exp(lam[1] * t)
    )
    m_psi = float(ls.a_s[0]) * ddchi + float(ls.b_s[0]) * dchi + float(ls.c_s[0]) * chi
    mm, cc, kk = pap.appendix_a(as_p17(bench), v)
    q_ = np.vstack([chi, -k0 * chi])
    qd = np.vstack([dchi, -k0 * dchi])
    qdd = np.vstack([ddchi, -k0 * ddchi])
    res = mm @ qdd + cc @ qd + kk @ q_
    assert np.max(np.abs(res[0])) < 1e-10
    assert np.max(np.abs(res[1] - m_psi)) < 1e-10


def test_skateboard_reading():
    # Appendix B "Skateboards": trucks steering opposite and equal put P_r^im half-way, so
    # c_w = spacing / 2. With psi = -k0 chi the lean equation has c = 0 at V^2 = g c_w / k0
    # (3.1321 m/s for c_w = 0.3 m, k0 = 0.3) and damping b = k0 V m h l / c_w, which needs
    # the mass centre ahead of P_r^im (l > 0); with l = 0 it is never strictly stable.
    sk = skateboard(75.0, 1.0, 0.6, roll_gyration=0.3, yaw_gyration=0.3, ahead=0.05)
    rng = lean_steer_ranges(sk, 0.3)
    assert rng == [(pytest.approx(math.sqrt(9.81 * 0.3 / 0.3), rel=1e-9), math.inf)]
    ls = lean_steer(sk, 4.0, 0.3)
    assert float(ls.b[0]) == pytest.approx(0.3 * 4.0 * 75 * 1.0 * 0.05 / 0.3, rel=1e-12)
    assert lean_steer_ranges(skateboard(75.0, 1.0, 0.6, 0.3, 0.3, ahead=0.0), 0.3) == []


# ------------------------------------------------------------------------ commands


def _run(capsys, *argv):
    return run(capsys, "design", *argv)


@pytest.mark.parametrize(
    "argv",
    [
        ["steady", "--bike", "benchmark", "--speeds", "0:10:21"],
        ["response", "--bike", "benchmark", "--magnitude", "-1", "--duration", "10"],
        ["sidewind", "--bike", "benchmark"],
        ["misalignment", "--bike", "benchmark"],
        ["tricycle", "--bike", "benchmark"],
        ["side-forces", "--bike", "benchmark", "--duration", "2"],
        ["lean-steer", "--bike", "benchmark", "--gain", "1"],
        ["lean-steer", "--skateboard", "75,1,0.6,0.05", "--gain", "0.3"],
    ],
)
def test_commands_print_a_table_and_strict_json(capsys, tmp_path, argv):
    code, out, _ = _run(capsys, *argv)
    assert code == 0 and "bicycle:" in out and "nan" not in out.lower()
    code, out, _ = _run(capsys, *argv, "--json", "--out", str(tmp_path / "r.json"))
    assert code == 0
    data = strict_json(out)
    assert data == strict_json((tmp_path / "r.json").read_text())
    assert "bike" in data and "conventions" in data


def test_steady_command_numbers(capsys):
    code, out, _ = _run(capsys, "steady", "--bike", "benchmark", "--speeds", "5,6.5", "--json")
    assert code == 0
    d = strict_json(out)
    assert d["detK_zero_speeds"] == [pytest.approx(6.024262, abs=1e-6)]
    assert d["rows"][0]["torque_per_steer"] == pytest.approx(-2.1971, abs=1e-4)
    assert d["rows"][0]["detK"] == pytest.approx(d["rows"][0]["E"], rel=1e-12)
    assert d["rows"][0]["self_stable"] and not d["rows"][1]["self_stable"]
    _, out, _ = _run(capsys, "steady", "--bike", "benchmark", "--speeds", "5,6.5")
    assert "det K changed sign" in out and "6.024262 m/s" in out


def test_response_command_csv_and_plot(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    png, csv_path = tmp_path / "r.png", tmp_path / "r.csv"
    code, out, _ = _run(
        capsys, "response", "--bike", "benchmark", "--magnitude", "-1", "--duration", "20",
        "--plot", str(png), "--csv", str(csv_path), "--json",
    )  # fmt: skip
    assert code == 0
    d = strict_json(out)
    assert d["psi_sign_changes"] == [pytest.approx(0.5371, abs=1e-3)]
    assert d["initial_psi_ddot"] < 0 < d["steady_psi"]
    assert png.stat().st_size > 1000
    rows = csv_path.read_text().splitlines()
    assert rows[0].startswith("t_s,chi_rad,psi_rad") and len(rows) == 1502


def test_tricycle_command_backward_and_csv_history(capsys, tmp_path):
    hist = tmp_path / "psi.csv"
    t = np.linspace(0, 2, 81)
    hist.write_text("t,psi\n" + "".join(f"{a},{0.05 * np.sin(np.pi * a)}\n" for a in t))
    code, out, _ = _run(
        capsys, "tricycle", "--bike", "benchmark", "--speeds", "-3,3", "--speed", "-2",
        "--steer-history", str(hist), "--json",
    )  # fmt: skip
    assert code == 0
    d = strict_json(out)
    assert d["backward_ranges"] == [] and d["forward_ranges"][0][1] is None
    assert [r["stable"] for r in d["rows"]] == [False, True]


def test_sidewind_command_on_the_fixed_lines(capsys, bench):
    fl = fixed_lines(bench)
    ay, az, a0 = fl["front_line"]
    z = (a0 - ay * 0.5) / az
    _, out, _ = _run(
        capsys, "sidewind", "--bike", "benchmark", "--front-point", f"0.5,{z}",
        "--rear-point", "0,1.2", "--front-force", "10", "--rear-force", "40", "--json",
    )  # fmt: skip
    d = strict_json(out)
    assert d["M_psi"] == pytest.approx(0.0, abs=1e-12)
    assert d["M_chi"] == pytest.approx(10 * z + 40 * 1.2, rel=1e-12)
    assert d["front_point_ahead_of_fixed_line"] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["steady", "--bike", "benchmark", "--out", "x.txt"], "--out"),
        (["steady", "--bike", "benchmark", "--speeds", "a"], "speeds"),
        (["sidewind", "--bike", "benchmark", "--front-point", "1"], "front-point"),
        (["tricycle", "--bike", "benchmark", "--steer-history", "ramp:1"], "steer-history"),
        (["tricycle", "--bike", "benchmark", "--steer-history", "nofile.csv"], "steer-history"),
        (["response", "--bike", "benchmark", "--moment", "yaw"], "moment"),
        (["lean-steer", "--skateboard", "1,2", "--gain", "1"], "skateboard"),
        (["misalignment", "--bike", "benchmark", "--toe", "2"], "toe"),
        (["steady", "--bike", "nosuchbike"], "bike"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, needle):
    code, _, err = _run(capsys, *argv)
    assert code == 2
    assert needle in err and len(err.strip().splitlines()) == 1


def test_skate_bicycle_needs_only_tiny_steer_torques():
    # Section IV, Fig. 3: the 'skate' bicycle (no front mass, no gyroscopic effects) "would
    # require only tiny handlebar torques to steer it". Its balanced-turn stiffness is
    # det K / K_chichi = -g nu (m_t h_t sin(lambda) - nu) / (m_t h_t), nu = m_t l_t c_f/c_w
    # (from the 25 parameters directly): -0.003853 N m/rad at every speed, against the
    # benchmark's -2.197 N m/rad at 5 m/s - 570 times less.
    from whipple.linear.parameters import builtin_names

    if "skate" not in builtin_names():
        pytest.skip("no built-in skate bicycle")
    sk = load("skate")
    v = sk.values
    masses = {b: v[f"m{b}"] for b in "RBHF"}
    m_t = sum(masses.values())
    h_t = (masses["R"] * v["rR"] + masses["F"] * v["rF"] - masses["B"] * v["zB"]) / m_t
    h_t -= masses["H"] * v["zH"] / m_t
    l_t = (masses["B"] * v["xB"] + masses["H"] * v["xH"] + masses["F"] * v["w"]) / m_t
    nu = m_t * l_t * v["c"] * np.cos(v["lambda"]) / v["w"]
    mh = m_t * h_t
    ref = -v["g"] * nu * (mh * np.sin(v["lambda"]) - nu) / mh
    st = steady_turning(sk, np.array([1.0, 5.0, 20.0]))
    assert np.allclose(st["torque_per_steer"], ref, rtol=1e-9)
    assert ref == pytest.approx(-0.0038527, abs=1e-6)


# ------------------------------------------- issue 13: text output of the study commands

_BAD_WORDS = ("inf", "nan", "None")


def _meijaard_k(p, v: float) -> np.ndarray:
    """Stiffness g K0 + V^2 K2 from the canonical matrices (Meijaard senses, N m/rad)."""
    c = canonical(p)
    return c.g * np.asarray(c.K0) + v * v * np.asarray(c.K2)


def _assert_clean(text: str) -> None:
    """No inf/nan/None anywhere, and no negative zero as a value."""
    import re

    for word in _BAD_WORDS:
        assert word not in text, f"{word!r} in the text output"
    assert not re.search(r"(?<![\w.])-0(\.0*)?(?![\w.])", text), "negative zero in the text"


def _table(out: str, header_start: str = "  V m/s") -> tuple[str, list[str]]:
    lines = out.splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith(header_start))
    rows = []
    for line in lines[i + 1 :]:
        if not line[:8].strip().replace(".", "").replace("-", "").isdigit():
            break
        rows.append(line)
    return lines[i], rows


def _assert_aligned(header: str, rows: list[str]) -> None:
    """Every row, without its trailing note, is exactly as wide as the header."""
    for row in rows:
        body = row.split("  <-")[0].split("  (beyond")[0]
        assert len(body) == len(header), f"misaligned row {row!r} under {header!r}"


@pytest.mark.parametrize("moment", ["steer", "lean"])
def test_response_text_without_steady_state_when_det_k_is_zero(capsys, moment):
    # primitive_1a: det K = K_chichi K_psipsi - K_chipsi K_psichi cancels at every speed
    # (checked on Meijaard's canonical K at 5 m/s: |det| < 1e-12 of the products), so
    # K^-1 f does not exist; the text says so and JSON has null (was "inf  inf").
    p = load("primitive_1a")
    k = _meijaard_k(p, 5.0)
    assert abs(np.linalg.det(k)) <= 1e-12 * (abs(k[0, 0] * k[1, 1]) + abs(k[0, 1] * k[1, 0]))
    argv = ["response", "--bike", "primitive_1a", "--moment", moment, "--duration", "3"]
    code, out, err = _run(capsys, *argv)
    assert code == 0 and "no steady state" in err
    _assert_clean(out)
    assert "steady K^-1 f (rad)                none (det K = 0: no steady state)" in out
    assert "self-stable: no (E = 0)" in out
    code, out, _ = _run(capsys, *argv, "--json")
    d = strict_json(out)
    assert d["steady_chi"] is None and d["steady_psi"] is None
    assert d["detK_zero"] is True and d["self_stable"] is False


@pytest.mark.parametrize("bike", ["primitive_1a", "isolated_wheel"])
def test_steady_text_when_det_k_is_zero_at_every_speed(capsys, bike):
    # det K of the canonical K vanishes to rounding at 0, 3 and 7 m/s for these two
    # designs (relative size < 1e-12); the header says so, rows keep their columns.
    p = load(bike)
    for v in (0.0, 3.0, 7.0):
        k = _meijaard_k(p, v)
        scale = abs(k[0, 0] * k[1, 1]) + abs(k[0, 1] * k[1, 0])
        assert abs(np.linalg.det(k)) <= 1e-12 * scale
    code, out, _ = _run(capsys, "steady", "--bike", bike, "--speeds", "0:3:4")
    assert code == 0
    _assert_clean(out)
    assert "det K = E = 0 at every speed" in out
    assert "det K = E = ;" not in out and "at no positive speed" not in out
    header, rows = _table(out)
    assert len(rows) == 4
    _assert_aligned(header, rows)
    for row in rows:
        assert row.endswith("none            none no (E = 0)")
    d = strict_json(_run(capsys, "steady", "--bike", bike, "--speeds", "0:3:4", "--json")[1])
    assert d["detK_zero_everywhere"] is True and d["detK_poly"] == [0.0, 0.0, 0.0]
    assert all(r["lean_per_lean_moment"] is None and not r["self_stable"] for r in d["rows"])


def test_steady_text_at_the_capsize_speed_is_not_stable(capsys, meijaard2007):
    # At the capsize speed E = det K = 0: a zero root, so not asymptotically stable, and
    # K^-1 does not exist. The speed is found here by brentq on det(g K0 + V^2 K2) of
    # Meijaard's published matrices: 6.02426201538837 m/s (published 6.02426201538837).
    ref = meijaard2007["canonical"]
    k0, k2 = 9.81 * np.array(ref["K0"]), np.array(ref["K2"])
    vc = brentq(lambda v: np.linalg.det(k0 + v * v * k2), 5.0, 7.0, xtol=1e-14)
    assert vc == pytest.approx(meijaard2007["speeds"]["capsize"], rel=1e-9)
    code, out, _ = _run(capsys, "steady", "--bike", "benchmark", "--speeds", f"{vc!r},5")
    assert code == 0
    _assert_clean(out)
    header, rows = _table(out)
    _assert_aligned(header, rows)
    assert rows[0].startswith("  6.024           0") and rows[0].endswith("none no (E = 0)")
    assert rows[1].endswith("yes")  # 5 m/s: inside the benchmark's stable range 4.29-6.02
    argv = ("steady", "--bike", "benchmark", "--speeds", repr(vc), "--json")
    d = strict_json(_run(capsys, *argv)[1])
    row = d["rows"][0]
    assert row["detK_zero"] and not row["self_stable"] and row["detK"] == 0.0
    assert row["lean_per_lean_moment"] is None and row["steer_per_lean_moment"] is None


@pytest.mark.parametrize(
    ("argv", "ncols"),
    [
        (["sidewind", "--bike", "primitive_1a"], 2),
        (["misalignment", "--bike", "primitive_1a"], 3),
    ],
)
def test_sidewind_and_misalignment_rows_keep_their_columns_at_det_k_zero(capsys, argv, ncols):
    code, out, _ = _run(capsys, *argv)
    assert code == 0
    _assert_clean(out)
    header, rows = _table(out)
    assert len(rows) == 6  # default speeds 3:8:6
    _assert_aligned(header, rows)
    for row in rows:
        assert row.split()[1:] == ["none"] * ncols + ["no", "(E", "=", "0)"]
    assert "det K = 0 at every speed" in out
    d = strict_json(_run(capsys, *argv, "--json")[1])
    assert all(r["detK_zero"] and not r["self_stable"] for r in d["rows"])


def test_every_study_command_prints_clean_aligned_text_on_the_builtins(capsys):
    bikes = [
        "benchmark", "primitive_1a", "isolated_wheel", "skate", "two_stable_ranges",
        "benchmark_gyro_free", "gyro_free_stable",
    ]  # fmt: skip
    for bike in bikes:
        for argv in (
            ["steady", "--speeds", "0:10:6"],
            ["sidewind"],
            ["misalignment"],
            ["lean-steer", "--gain", "0.3"],
            ["response", "--duration", "2"],
            ["tricycle"],
        ):
            code, out, _ = _run(capsys, *argv, "--bike", bike)
            assert code == 0, (bike, argv)
            _assert_clean(out)
            if argv[0] not in ("response", "tricycle"):
                header, rows = _table(out)
                assert rows, (bike, argv)
                _assert_aligned(header, rows)


def test_response_sign_change_wording(capsys):
    _, out, _ = _run(capsys, "response", "--bike", "primitive_1a", "--duration", "1", "--json")
    d = strict_json(out)
    # the steer moment turns the bar left first (psi'' = +2.937 rad/s^2 at t = 0+) and the
    # bar swings back once within 1 s; chi'' = 0 at t = 0+ and chi keeps its sign
    assert len(d["psi_sign_changes"]) == 1 and d["chi_sign_changes"] == []
    _, out, _ = _run(capsys, "response", "--bike", "primitive_1a", "--duration", "1")
    assert f"psi changes sign at t = {d['psi_sign_changes'][0]:.4f} s" in out
    assert "chi does not change sign" in out and "at t = none" not in out


def test_tricycle_wording_with_no_backward_range(capsys, q):
    # Appendix B: running backward flips the damping C_psipsi = c1 V; the benchmark's
    # c1 = C1[1,1] of Meijaard (2007) in report senses is 1.6854 N m s/rad > 0, so no
    # backward speed is stable hands-off (the shopping cart).
    c1 = float(pap.appendix_a(q, 1.0)[1][1, 1])
    assert c1 == pytest.approx(1.6854, abs=1e-4)
    code, out, _ = _run(capsys, "tricycle", "--bike", "benchmark")
    assert code == 0
    assert "backward (shopping cart): stable at no backward speed" in out
    assert "none m/s" not in out
    assert "C_psipsi = 1.6854 V (N m s/rad), K_psipsi = -7.88032 + 2.65432 V^2" in out


@pytest.mark.parametrize(
    "who",
    [["--bike", "benchmark", "--gain", "0"], ["--skateboard", "75,1,0.6", "--gain", "0.3"]],
)
def test_lean_steer_wording_when_never_stable(capsys, who):
    # k0 = 0, or a skateboard with AHEAD = 0: the lean-steer coupling has no damping
    # (b = -k0 C_chipsi = 0), so a chi'' + c chi = 0 is never asymptotically stable.
    _, out, _ = _run(capsys, "lean-steer", *who, "--json")
    d = strict_json(out)
    assert d["stable_ranges"] == [] and all(r["b"] == 0.0 for r in d["rows"])
    _, out, _ = _run(capsys, "lean-steer", *who)
    assert "stable at no speed" in out and "none m/s" not in out


def test_lean_steer_speeds_in_six_decimals(capsys, q):
    # With k0 = 0.3 the reduced stiffness c = K_chichi - k0 K_chipsi(V) turns positive at
    # V = 5.906870 m/s (brentq here on the Appendix A K); damping b = -k0 C_chipsi > 0.
    k0 = 0.3
    vlow = brentq(lambda v: (lambda k: k[0, 0] - k0 * k[0, 1])(pap.appendix_a(q, v)[2]), 1.0, 10.0)
    _, out, _ = _run(capsys, "lean-steer", "--bike", "benchmark", "--gain", "0.3")
    assert f"stable for V in {vlow:.6f} to ∞ m/s" in out
    assert vlow == pytest.approx(5.906870, abs=1e-6)


def test_det_k_polynomial_text(capsys, meijaard2007):
    # det(g K0 + V^2 K2) from Meijaard's matrices: c0 = det(g K0) = 5607.6 N^2 m^2/rad^2,
    # c2 = det K(1) - det K(0) = -154.515 (K2 has a zero first row, so no V^4 term).
    ref = meijaard2007["canonical"]
    k0, k2 = 9.81 * np.array(ref["K0"]), np.array(ref["K2"])
    c0 = np.linalg.det(k0)
    c2 = np.linalg.det(k0 + k2) - c0
    _, out, _ = _run(capsys, "steady", "--bike", "benchmark", "--speeds", "5")
    assert f"det K = E = {c0:.6g} - {abs(c2):.6g} V^2 (N^2 m^2/rad^2, V in m/s)" in out
    assert "V^0" not in out and "+ -" not in out


@pytest.mark.parametrize("cmd", ["sidewind", "misalignment"])
def test_steady_angles_beyond_the_small_angle_range_are_flagged(capsys, meijaard2007, cmd):
    # Near the capsize speed (6.0243 m/s) det K -> 0 and K^-1 f grows without bound: at
    # 6 m/s the benchmark's sidewind lean is chi = -33.74 rad and the misalignment lean
    # 51.91 rad - far outside the linear equations. Recomputed here from Meijaard's K in
    # report senses (K_rep = S K_M S, chi = phi, psi = -delta) and the command's moments.
    ref = meijaard2007["canonical"]
    # The issue-27 defaults are 10 times smaller (1 N, 4 N; 1 mm): the old ones given here.
    old = (
        ["--front-force", "10", "--rear-force", "40"] if cmd == "sidewind" else ["--offset", "0.01"]
    )
    _, out, _ = _run(capsys, cmd, "--bike", "benchmark", "--speeds", "3,6", *old, "--json")
    d = strict_json(out)
    k6 = S @ (9.81 * np.array(ref["K0"]) + 36.0 * np.array(ref["K2"])) @ S
    if cmd == "sidewind":
        chi, psi = np.linalg.solve(k6, [d["M_chi"], d["M_psi"]])
        assert chi == pytest.approx(-33.741, abs=1e-3)
        assert d["rows"][1]["chi"] == pytest.approx(chi, rel=1e-9)
        assert d["rows"][1]["psi"] == pytest.approx(psi, rel=1e-9)
    else:
        assert d["rows"][1]["free_chi"] == pytest.approx(51.913, abs=1e-3)
    for r in d["rows"]:
        angles = [r.get("chi", r.get("free_chi")), r.get("psi", r.get("free_psi"))]
        assert r["beyond_small_angles"] == (max(abs(a) for a in angles) > 0.5)
    assert d["rows"][1]["beyond_small_angles"]
    _, out, _ = _run(capsys, cmd, "--bike", "benchmark", "--speeds", "3,6")
    header, rows = _table(out)
    _assert_aligned(header, rows)
    assert rows[1].endswith(
        "(beyond the small-angle range of the linear equations)  (near det K = 0 at "
        "6.0243 m/s: the steady state grows without bound there)"
    )
    assert (
        rows[0].endswith("(beyond the small-angle range of the linear equations)")
        == (d["rows"][0]["beyond_small_angles"])
    )


def test_response_small_angle_flag(capsys, meijaard2007):
    # benchmark, 5 m/s: K^-1 f from Meijaard's K in report senses. M_chi = 1 N m gives
    # (0.0335, -0.0146) rad, small; M_chi = 40 N m gives chi = 1.34 rad, flagged.
    ref = meijaard2007["canonical"]
    k5 = S @ (9.81 * np.array(ref["K0"]) + 25.0 * np.array(ref["K2"])) @ S
    base = ["response", "--bike", "benchmark", "--moment", "lean", "--duration", "2"]
    for mag in (1.0, 40.0):
        chi, psi = np.linalg.solve(k5, [mag, 0.0])
        d = strict_json(_run(capsys, *base, "--magnitude", f"{mag:g}", "--json")[1])
        assert d["steady_chi"] == pytest.approx(chi, rel=1e-9)
        assert d["steady_psi"] == pytest.approx(psi, rel=1e-9)
        assert d["beyond_small_angles"] is bool(max(abs(chi), abs(psi)) > 0.5)
        _, out, _ = _run(capsys, *base, "--magnitude", f"{mag:g}")
        line = next(x for x in out.splitlines() if x.startswith("steady K^-1 f"))
        assert line.endswith("(beyond the small-angle range of the linear equations)") is (
            mag == 40.0
        )
    assert abs(np.linalg.solve(k5, [1.0, 0.0])[0]) == pytest.approx(0.033517, abs=1e-6)


# ------------------------------------------------ issue 13, second review: wording and flags


def _capsize(meijaard2007) -> float:
    ref = meijaard2007["canonical"]
    k0, k2 = 9.81 * np.array(ref["K0"]), np.array(ref["K2"])
    return brentq(lambda v: np.linalg.det(k0 + v * v * k2), 5.0, 7.0, xtol=1e-14)


@pytest.mark.parametrize("cmd", ["sidewind", "misalignment", "steady"])
def test_det_k_zero_at_one_speed_says_that_speed(capsys, meijaard2007, cmd):
    # Section V: det K = E vanishes only at the capsize speed (6.024262 m/s, brentq on
    # det(g K0 + V^2 K2) of Meijaard's published matrices), not at every speed: asked at
    # that one speed, the commands say "at that speed"; at two speeds both rounding to a
    # zero det K, "at these speeds"; only primitive_1a (det K = 0 identically) says
    # "every speed".
    vc = _capsize(meijaard2007)
    _, out, _ = _run(capsys, cmd, "--bike", "benchmark", "--speeds", repr(vc))
    assert "det K = 0 at that speed" in out and "every speed" not in out
    if cmd == "sidewind":
        assert "(but det K = 0 at that speed: no steady state)" in out
    _, out, _ = _run(capsys, cmd, "--bike", "benchmark", "--speeds", f"{vc!r},{vc + 2e-15!r}")
    assert "det K = 0 at these speeds" in out and "every speed" not in out
    _, out, _ = _run(capsys, cmd, "--bike", "primitive_1a", "--speeds", "3")
    assert "det K = 0 at every speed" in out


def _meijaard_history(m, speed: float, t_end: float, steer_torque: float):
    """phi, delta (rad) from rest under a constant T_delta (N m), Meijaard's equations."""
    mm, c, k = m.M, speed * m.C1, m.g * m.K0 + speed**2 * m.K2
    minv = np.linalg.inv(mm)
    f = np.array([0.0, steer_torque])

    def rhs(_t, x):
        return np.concatenate([x[2:], minv @ (f - c @ x[2:] - k @ x[:2])])

    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(4), method="DOP853", rtol=1e-11, atol=1e-13)
    return (
        sol.y[0, -1],
        sol.y[1, -1],
        np.linalg.eigvals(np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ k, -minv @ c]])),
    )


def test_side_forces_transient_is_flagged_and_warns(capsys):
    # Section V ("Effect of steer torque") / Appendix B loads: a constant M_psi = 1 N m
    # (T_delta = -1 N m) at 5 m/s for 5 s. Integrated here from Meijaard's canonical
    # equations: the benchmark (self-stable at 5 m/s) reaches phi = chi = 0.8647 rad at
    # 5 s - beyond the small-angle range; benchmark_gyro_free (roots with Re > 0 at 5 m/s)
    # reaches chi = -7565 rad and a not-self-stable warning line.
    base = ["side-forces", "--speeds", "5", "--speed", "5", "--duration", "5", "--magnitude", "1"]
    for name, stable in (("benchmark", True), ("benchmark_gyro_free", False)):
        phi, delta, ev = _meijaard_history(canonical(load(name)), 5.0, 5.0, -1.0)
        assert bool(np.all(ev.real < 0)) is stable
        _, out, err = _run(capsys, *base, "--bike", name, "--json")
        tr = strict_json(out)["transient"]
        assert tr["peak_angles"]["chi"]["value"] == pytest.approx(phi, rel=1e-6)
        assert tr["peak_angles"]["psi"]["value"] == pytest.approx(-delta, rel=1e-6)
        assert tr["peak_angles"]["chi"]["t"] == pytest.approx(5.0)
        assert tr["beyond_small_angles"] is True and tr["self_stable"] is stable
        assert ("not self-stable at 5 m/s" in err) is (not stable)
        _, out, err = _run(capsys, *base, "--bike", name)
        line = next(x for x in out.splitlines() if x.startswith("transient: self-stable"))
        assert line.endswith("(beyond the small-angle range of the linear equations)")
        assert line.startswith(f"transient: self-stable: {'yes' if stable else 'no'}")
        assert err.startswith("whipple: warning:") is (not stable)
    assert phi == pytest.approx(-7565, rel=1e-3)
    # a 0.01 N m steer moment stays at 0.0086 rad: no flag, no warning
    _, out, err = _run(capsys, *base, "--bike", "benchmark", "--magnitude", "0.01", "--json")
    tr = strict_json(out)["transient"]
    assert tr["beyond_small_angles"] is False and err == ""
    assert abs(tr["peak_angles"]["chi"]["value"]) == pytest.approx(0.008647, abs=1e-6)


def test_gyro_free_capsize_speed_agrees_with_stability(capsys):
    # Section IV, first special case (S_f, S_r ~ 0; benchmark_gyro_free has wheel
    # I_yy = 1e-12 kg m^2): E = e0 + e2 V^2 with e0 = 5607.6 and a tiny e2 = -5.0655e-10
    # (closed form, Appendix C). Meijaard's canonical matrices' mixed determinant cancels
    # to 3-4 digits (3328823 m/s before issue 27); `whipple stability` now takes e2 in the
    # cancellation-free form, so both give 3327197.98 m/s, flagged beyond the 100 m/s
    # limit, and both say plainly that the bicycle is never self-stable below it.
    from whipple.design.steady import det_k_is_zero
    from whipple.linear.stability import PHYSICAL_SPEED_LIMIT

    p = load("benchmark_gyro_free")
    _, out, _ = _run(
        capsys, "steady", "--bike", "benchmark_gyro_free", "--speeds", "0:100:11", "--json"
    )
    d = strict_json(out)
    code = main(["stability", "--bike", "benchmark_gyro_free", "--json"])
    s = strict_json(capsys.readouterr().out)
    assert code == 0
    assert d["detK_zero_speeds"] == [pytest.approx(s["capsize_speed"], rel=1e-12)]
    assert d["detK_poly"][2] == pytest.approx(s["coefficients"]["e2"], rel=1e-12)
    assert round(s["capsize_speed"]) == 3327198
    assert d["never_self_stable_below_physical_limit"] is True
    assert d["detK_zero_beyond_physical_limit"] is True and s["beyond_physical_limit"] is True
    # independently: det(g K0 + V^2 K2) changes sign across the zero
    m = canonical(p)
    vz = d["detK_zero_speeds"][0]
    det = [np.linalg.det(m.g * m.K0 + (f * vz) ** 2 * m.K2) for f in (0.99, 1.01)]
    assert det[0] > 0 > det[1]
    # the det-K-zero rows: never at speeds up to the physical limit (nor at 1e4 m/s)
    assert not any(r["detK_zero"] for r in d["rows"])
    v = np.array([0.0, 1.0, 10.0, PHYSICAL_SPEED_LIMIT, 1e3, 1e4])
    k = np.array([S @ (m.g * m.K0 + vi**2 * m.K2) @ S for vi in v])
    assert not det_k_is_zero(k).any()
    _, out, err = _run(capsys, "steady", "--bike", "benchmark_gyro_free", "--speeds", "5")
    assert "det K = 0 (capsize, E = 0) at 3327197.98" in out
    assert "[beyond the physical speed limit]" in out and "no positive speed" not in out
    assert "never self-stable below the physical speed limit of 100 m/s" in out
    assert err.startswith("whipple: warning: det K = 0 (capsize) at 3.327e+06 m/s")
    assert main(["stability", "--bike", "benchmark_gyro_free"]) == 0
    out = capsys.readouterr().out
    assert "never self-stable below the physical speed limit of 100 m/s" in out
    assert "3327197.984" in out
    _, out, err = _run(capsys, "steady", "--bike", "benchmark", "--speeds", "5")
    assert err == "" and "never self-stable" not in out


@pytest.mark.parametrize("name", ["primitive_1c", "two_stable_ranges"])
def test_tricycle_stable_at_every_forward_speed_but_not_at_rest(capsys, name):
    # Appendix B, tricycle (chi = 0): M_dd delta'' + V C1_dd delta' + (g K0_dd + V^2 K2_dd)
    # delta = 0 from Meijaard's canonical matrices. Both designs: C > 0 and K > 0 for all
    # V > 0, so stable at every forward speed; at V = 0 the damping vanishes:
    # primitive_1c has K0_dd = 0 too (double zero root: neutral, drifts), two_stable_ranges
    # g K0_dd = 2.4574 N m/rad (roots +-2.325j 1/s: undamped, not asymptotically stable).
    m = canonical(load(name))
    mdd, c1, k0, k2 = m.M[1, 1], m.C1[1, 1], m.g * m.K0[1, 1], m.K2[1, 1]
    assert c1 > 0 and k2 > 0 and k0 >= -1e-12
    _, out, _ = _run(capsys, "tricycle", "--bike", name)
    assert "hands-off stable forward: stable at every forward speed (0 < |V| < ∞" in out
    assert "not at V = 0 itself" in out and "0.000000 to" not in out
    d = strict_json(_run(capsys, "tricycle", "--bike", name, "--json")[1])
    assert d["stable_every_forward_speed"] is True and d["rest_asymptotically_stable"] is False
    root = np.sqrt(complex(-k0 / mdd))
    assert d["rest_roots"][0]["im"] == pytest.approx(abs(root.imag), rel=1e-9, abs=1e-12)
    assert d["rest_roots"][0]["re"] == pytest.approx(0.0, abs=1e-12)
    if abs(k0) < 1e-12:
        assert d["rest"] == "neutral" and "double zero root" in out
    else:
        assert k0 == pytest.approx(2.4574, abs=1e-4) and abs(root) == pytest.approx(2.325, abs=1e-3)
        assert d["rest"] == "undamped oscillation" and "+-2.325j 1/s" in out
    rows = strict_json(_run(capsys, "tricycle", "--bike", name, "--speeds", "0,1", "--json")[1])
    assert [r["stable"] for r in rows["rows"]] == [False, True]


def test_tricycle_rest_wording_for_the_benchmark(capsys, meijaard2007):
    # benchmark: g K0_dd = -7.88 N m/rad (K_psipsi < 0 at rest): roots +-sqrt(7.88/0.2978)
    # = +-5.144 1/s, the steer falls over; forward range 1.723042 to ∞ m/s (unchanged).
    ref = meijaard2007["canonical"]
    k0, mdd = 9.81 * ref["K0"][1][1], ref["M"][1][1]
    _, out, _ = _run(capsys, "tricycle", "--bike", "benchmark")
    assert f"+-{math.sqrt(-k0 / mdd):.4g} 1/s" in out and "the steer falls over" in out
    assert "hands-off stable forward: 1.723042 to ∞ m/s" in out


# ------------------------------------------------ issue 27 items 4, 5: defaults, labels


@pytest.mark.parametrize(
    ("cmd", "key"),
    [
        ("response", None),
        ("misalignment", "free_chi"),
        ("sidewind", "chi"),
        ("side-forces", None),
    ],
)
def test_defaults_stay_in_the_small_angle_range(capsys, cmd, key):
    """Section V's disturbance studies: the defaults give linear-range angles.

    1 N m of steer moment gave 1.08 rad of lean, a 1 cm offset 0.93 rad, 10 N / 40 N of
    side force 0.65 rad at 5 m/s (issue 27): now 0.1 N m, 1 mm, 1 N / 4 N. Near det K = 0
    (the capsize speed, 6.0243 m/s) any steady state grows without bound: that row is
    flagged instead, with the zero named.
    """
    _, out, _ = _run(capsys, cmd, "--bike", "benchmark", "--json")
    d = strict_json(out)
    if cmd == "response":
        assert abs(d["final_chi"]) < 0.15 and d["final_beyond_small_angles"] is False
    elif cmd == "side-forces":
        assert d["transient"]["beyond_small_angles"] is False
    else:
        for r in d["rows"]:
            assert r["beyond_small_angles"] is (abs(r["speed"] - 6.0243) < 0.05 * 6.0243)
        _, text, _ = _run(capsys, cmd, "--bike", "benchmark")
        row6 = next(x for x in text.splitlines() if x.startswith("  6.000"))
        assert row6.endswith(
            "(near det K = 0 at 6.0243 m/s: the steady state grows without bound there)"
        )


def test_side_forces_peak_at_the_end_of_the_window_says_so(capsys):
    """Appendix B loads under a constant steer moment: still growing at 5 s."""
    _, out, _ = _run(capsys, "side-forces", "--bike", "benchmark", "--json")
    peaks = strict_json(out)["transient"]["peaks"]
    assert peaks["F_Xr"]["at_end"] is True and peaks["lateral_r"]["at_end"] is False
    _, text, _ = _run(capsys, "side-forces", "--bike", "benchmark")
    line = next(x for x in text.splitlines() if x.startswith("transient: constant"))
    assert (
        "F_Xr 52.87 N at 5.000 s (the end of the window, not a peak: lengthen --duration)" in line
    )
    assert "lateral_r -1.397 N at 0.460 s," in line


def test_misalignment_moment_is_split_into_its_three_shares(capsys):
    """Section V, misalignment (c): the rider's steer moment, lean's share named alone.

    ``--toe 0.01``: the whole 0.074248 N m was labelled 'from the lean'; the lean's share
    K_psichi(0) chi is -0.0086106 N m, the steer angle's K_psipsi(0) psi 0.082859 N m.
    """
    _, out, _ = _run(capsys, "misalignment", "--bike", "benchmark", "--toe", "0.01",
                     "--offset", "0", "--json")  # fmt: skip
    d = strict_json(out)
    total = d["straight_M_psi_lean"] + d["straight_M_psi_steer"] + d["straight_M_psi_load"]
    assert d["straight_M_psi"] == pytest.approx(total, rel=1e-12)
    assert d["straight_M_psi"] == pytest.approx(0.0742481, abs=1e-7)
    assert d["straight_M_psi_lean"] == pytest.approx(-0.0086106, abs=1e-7)
    assert d["straight_M_psi_steer"] == pytest.approx(0.082859, abs=1e-6)
    _, text, _ = _run(
        capsys, "misalignment", "--bike", "benchmark", "--toe", "0.01", "--offset", "0"
    )
    assert "lean's share K_psichi chi -0.0086106" in text


def test_downhill_with_brakes_is_documented_out_of_scope_with_its_derivation():
    """Appendix B, finite fore and aft forces: only the list of changes is given."""
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "design_studies.md").read_text()
    part = text.split("## Downhill with brakes (Appendix B): out of scope, and why")[1]
    assert "N_f = m_t g (l_t cos(alpha) + h_t sin(alpha)) / c_w" in part
    assert "`theta` becomes a state" in part and "quintic" in part
