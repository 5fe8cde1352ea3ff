"""Steady states and forced responses (Papadopoulos 1987, section V, Appendix B)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from whipple.design import papadopoulos as pap
from whipple.design.steady import (
    contact_forces,
    steady_response,
    steady_turn_torque,
    steer_torque_response,
    tricycle,
)
from whipple.linear.parameters import load
from whipple.linear.polynomial import coefficients
from whipple.linear.statespace import state_matrices


@pytest.fixture(scope="module")
def bench():
    return load("benchmark")


def test_steady_turn_torque_is_det_k_over_k_chichi(bench, meijaard2007):
    # Section V: M_psi_bal = det K / K_chichi psi and det K = E; negative (the rider
    # restrains the handlebar) inside the stable range, positive above capsize.
    v = np.array([3.0, 5.0, 7.0])
    s = steady_turn_torque(bench, v)
    c = coefficients(bench)
    q = pap.from_parameter_set(bench)
    e = c.e0 + c.e2 * v**2
    assert np.allclose(s["detK"], e, rtol=1e-12)
    assert np.allclose(s["torque_per_steer"], e / (-q["g"] * q["m_t"] * q["h_t"]), rtol=1e-12)
    assert s["torque_per_steer"][1] < 0 < s["torque_per_steer"][2]
    # Benchmark at 5 m/s from the published numbers alone: det(g K0 + v^2 K2) of Meijaard
    # et al. 2007 section 3 over -g m_t h_t from Table 1 (total mass and its height).
    ref = meijaard2007["canonical"]
    t1 = meijaard2007["parameters"]
    k = t1["g"] * np.array(ref["K0"]) + 25.0 * np.array(ref["K2"])
    m_t = t1["mR"] + t1["mB"] + t1["mH"] + t1["mF"]
    h_t = t1["mR"] * t1["rR"] - t1["mB"] * t1["zB"] - t1["mH"] * t1["zH"] + t1["mF"] * t1["rF"]
    h_t /= m_t
    assert s["torque_per_steer"][1] == pytest.approx(
        np.linalg.det(k) / (-t1["g"] * m_t * h_t), rel=1e-12
    )


def test_constant_steer_moment_ends_steered_the_other_way(bench):
    # Section V: a constant right-steering moment on a stable bicycle ends with the front
    # wheel steered to the *left*. Integration converges to K^-1 f.
    V, m_psi = 5.0, -0.1  # N m turning the handlebar right (M_psi > 0 turns it left)
    final = steady_response(bench, V, steer_moment=m_psi)
    assert final["psi"] > 0  # steered left
    assert final["chi"] < 0  # leaning left into the left turn
    r = steer_torque_response(bench, V, lambda t: m_psi, t_end=80.0, n=801)
    assert r.psi[-1] == pytest.approx(float(final["psi"]), rel=1e-6)
    assert r.chi[-1] == pytest.approx(float(final["chi"]), rel=1e-6)
    # It first steers with the moment (second-derivative terms: psi'' = (M^-1 f)_psi).
    assert r.psi_ddot[0] < 0


def test_lean_moment_response_of_standard_bicycle(bench):
    # Section V: chi = K_psipsi / det K M_chi, psi = -K_psichi / det K M_chi; a standard
    # bicycle (K_psipsi > 0) leans and steers to the right under a right tipping moment.
    V = 5.0
    _, _, k = pap.appendix_a(pap.from_parameter_set(bench), V)
    assert k[1, 1] > 0
    out = steady_response(bench, V, lean_moment=1.0)
    det = np.linalg.det(k)
    assert float(out["chi"]) == pytest.approx(k[1, 1] / det, rel=1e-12)
    assert float(out["psi"]) == pytest.approx(-k[1, 0] / det, rel=1e-12)
    assert out["chi"] > 0 and out["psi"] < 0  # lean right, steer right (psi is left)


def test_tricycle_is_the_steer_equation_with_chi_zero(bench):
    # Section IV / Appendix B: with chi = 0 the steer equation alone; its roots are those
    # of M_dd s^2 + v C1_dd s + g K0_dd + v^2 K2_dd of Meijaard's canonical form.
    from whipple.linear.canonical import canonical

    v = np.array([0.5, 2.0, 6.0])
    tri = tricycle(bench, v)
    m = canonical(bench)
    for i, vi in enumerate(v):
        poly = [m.M[1, 1], vi * m.C1[1, 1], m.g * m.K0[1, 1] + vi**2 * m.K2[1, 1]]
        ref = np.sort_complex(np.roots(poly))
        assert np.allclose(np.sort_complex(tri.eigenvalues[i]), ref, rtol=1e-10)
    # The benchmark tricycle steers stably hands-off at speed (K_psipsi > 0 once
    # v^2 kappa (S_f sin + nu) exceeds g nu sin): not at 0.5 m/s, yes at 2 and 6 m/s.
    assert tri.stable.tolist() == [False, True, True]


def test_contact_forces_in_a_steady_turn(bench):
    # Eqs. (1) and (2b): in a steady turn the horizontal forces sum to m_t X'' with
    # X'' = -V^2 cos(lambda) psi / c_w, shared as the static loads (front l_t / c_w).
    q = pap.from_parameter_set(bench)
    V, psi = 5.0, 0.02
    chi = float(steady_turn_torque(bench, V)["lean_per_steer"]) * psi
    f = contact_forces(bench, V, chi, psi, 0.0, 0.0, 0.0, 0.0)
    xdd = -V * V * np.cos(q["lambda"]) / q["c_w"] * psi
    assert f["F_Xr"] + f["F_Xf"] == pytest.approx(q["m_t"] * xdd, rel=1e-12)
    assert f["F_Xf"] == pytest.approx(q["m_t"] * xdd * q["l_t"] / q["c_w"], rel=1e-12)


def test_forced_response_matches_meijaard_state_space_and_equation_3(bench):
    # Appendix B "steer moment given as a function of time": the report's equations
    # integrated here equal Meijaard's state space with T_delta = -M_psi, delta = -psi;
    # and the front-assembly equation (3) holds along the motion with F_Xf of (2b).
    V = 4.0

    def pulse(t):
        return 0.5 if 0.1 <= t < 0.4 else 0.0  # N m turning left

    r = steer_torque_response(bench, V, pulse, t_end=3.0, n=301)
    a, bu = state_matrices(bench, V)
    sol = solve_ivp(
        lambda t, x: a @ x + bu @ np.array([0.0, -pulse(t)]),
        (0, 3.0), np.zeros(4), t_eval=r.t, method="DOP853", rtol=1e-10, atol=1e-12,
    )  # fmt: skip
    assert np.max(np.abs(sol.y[0] - r.chi)) < 1e-8
    assert np.max(np.abs(sol.y[1] + r.psi)) < 1e-8
    q = pap.from_parameter_set(bench).values
    sl, cl = np.sin(q["lambda"]), np.cos(q["lambda"])
    mu, kap = q["c_f"] / q["c_w"], cl / q["c_w"]
    thd = mu * r.psi_dot + V * kap * r.psi
    thdd = mu * r.psi_ddot + V * kap * r.psi_dot
    lhs3 = -q["m_f"] * pap.front_distance(q) * (-V * thd) + q["F_ly"] * r.chi_ddot
    lhs3 += q["F_lz"] * thdd + q["F_ll"] * r.psi_ddot + q["S_f"] * V * (r.chi_dot * cl + thd * sl)
    nu = pap.nu(q)
    rhs3 = r.steer_moment + q["c_f"] * r.forces["F_Xf"] - q["g"] * nu * (r.chi - sl * r.psi)
    assert np.max(np.abs(lhs3 - rhs3)) < 1e-9
    # Peak front lateral force of this 0.5 N m, 0.3 s pulse at 4 m/s (N).
    assert 1.0 < np.max(np.abs(r.forces["lateral_f"])) < 50.0


def test_positive_intervals_of_polynomials():
    # (x - 1)(x - 3) > 0 and x - 2 > 0 on (0, inf): (3, inf); 2 - x > 0 alone: (0, 2).
    from whipple.design.steady import positive_intervals

    assert positive_intervals([np.array([3.0, -4.0, 1.0]), np.array([-2.0, 1.0])]) == [
        (pytest.approx(3.0), np.inf)
    ]
    assert positive_intervals([np.array([2.0, -1.0])]) == [(0.0, pytest.approx(2.0))]
    assert positive_intervals([np.array([-1.0])]) == []
    assert positive_intervals([np.array([3.0, -4.0, 1.0])], upper=10.0) == [
        (0.0, pytest.approx(1.0)),
        (pytest.approx(3.0), 10.0),
    ]


def test_steady_turning_per_curvature_and_lean_moment(bench):
    # Section V: per unit path curvature = per unit steer / (cos(lambda) / c_w), the
    # curvature of a steady turn from Appendix A's constraint theta' = V cos(lambda) psi / c_w.
    from whipple.design.steady import steady_turning

    v = np.array([2.0, 5.0])
    st = steady_turning(bench, v)
    q = pap.from_parameter_set(bench)
    kap = np.cos(q["lambda"]) / q["c_w"]
    assert np.allclose(st["curvature_per_steer"], kap)
    assert np.allclose(st["lean_per_curvature"], st["lean_per_steer"] / kap, rtol=1e-12)
    r = steady_response(bench, v, lean_moment=1.0)
    assert np.allclose(st["lean_per_lean_moment"], r["chi"], rtol=1e-12)
    assert np.allclose(st["steer_per_lean_moment"], r["psi"], rtol=1e-12)


def test_json_clean_has_no_non_finite_numbers():
    import json

    from whipple.cli.design_studies import clean

    data = clean({"a": np.array([1.0, np.inf, -np.inf, np.nan]), "b": (np.float64(2.0),)})
    assert json.loads(json.dumps(data, allow_nan=False)) == {
        "a": [1.0, None, None, None],
        "b": [2.0],
    }


def test_det_k_zero_gives_no_steady_state_and_no_stability(bench, meijaard2007):
    # Section V: det K = E; at E = 0 (the capsize speed, found here by brentq on
    # det(g K0 + V^2 K2) of Meijaard's published matrices: 6.024262 m/s) the quartic has
    # a zero root, so the bicycle is not asymptotically stable, and K^-1 does not exist.
    from scipy.optimize import brentq

    from whipple.design.disturbances import misalignment, sidewind
    from whipple.design.steady import (
        constant_moment_response,
        det_k_is_zero,
        det_k_zero_speeds,
        steady_turning,
    )

    ref = meijaard2007["canonical"]
    k0, k2 = 9.81 * np.array(ref["K0"]), np.array(ref["K2"])
    vc = brentq(lambda v: np.linalg.det(k0 + v * v * k2), 5.0, 7.0, xtol=1e-14)
    assert det_k_is_zero(k0 + vc * vc * k2) and not det_k_is_zero(k0 + 25.0 * k2)
    v = np.array([5.0, vc])
    st = steady_turning(bench, v)
    assert list(st["detK_zero"]) == [False, True] and st["detK"][1] == 0.0
    assert np.isfinite(st["lean_per_lean_moment"][0]) and np.isnan(st["lean_per_lean_moment"][1])
    w = sidewind(bench, v, 10.0, (0.95, 0.55), 40.0, (0.29, 0.89))
    assert np.isnan(w["chi"][1]) and np.isfinite(w["chi"][0])
    m = misalignment(bench, v, offset=0.01)
    assert np.isnan(m["free_chi"][1]) and np.isfinite(m["free_chi"][0])
    r = constant_moment_response(bench, vc, "lean", 1.0, duration=1.0)
    assert r.detK_zero and not r.stable and np.isnan(r.steady_chi)
    # primitive_1a and isolated_wheel: det K = 0 at every speed (canonical K at 0, 4 m/s
    # cancels to < 1e-12 of its products)
    for name in ("primitive_1a", "isolated_wheel"):
        z = det_k_zero_speeds(load(name))
        assert z["everywhere"] and z["speeds"] == [] and list(z["poly"]) == [0.0, 0.0, 0.0]
    assert not det_k_zero_speeds(bench)["everywhere"]


def test_text_numbers_are_never_inf_nan_or_negative_zero():
    from whipple.cli.design_studies import _cell, _fmt, _poly_text, beyond_small_angles

    assert _fmt(-0.0) == "0" and _fmt(-1e-20, ".4f") == "0.0000" and _fmt(None) == "none"
    assert _fmt(float("nan")) == "none" and _fmt(float("inf")) == "∞"
    assert _cell(float("-inf"), 6) == "    -∞" and len(_cell(float("nan"), 12)) == 12
    assert _poly_text([5607.6, 0.0, -154.515]) == "5607.6 - 154.515 V^2"
    assert _poly_text([0.0, 1.6854, 0.0]) == "1.6854 V" and _poly_text([0.0, 0.0]) == "0"
    assert beyond_small_angles(0.2, -0.51) and not beyond_small_angles(0.5, float("nan"))


# ------------------------------ issue 27 item 2: steer-moment histories and lean feedback


def _resp(history, **kw):
    from whipple.design.steady import constant_moment_response

    args = {"speed": 5.0, "moment": "steer", "magnitude": 0.1, "duration": 20.0, "n": 2001}
    args.update(kw)
    return constant_moment_response(load("benchmark"), history=history, **args)


def test_pulse_is_the_difference_of_two_steps():
    """Section V, effect of steer torque: linear, so a pulse = step(t) - step(t - T)."""
    step, pulse = _resp("step"), _resp("pulse:0,2")
    t = step.history.t
    late = np.interp(t - 2.0, t, step.history.chi, left=0.0)
    want = step.history.chi - late
    assert np.max(np.abs(pulse.history.chi - want)) < 1e-7 * np.max(np.abs(step.history.chi))
    assert pulse.steady_chi == 0.0 and pulse.history.steer_moment[-1] == 0.0


def test_sine_settles_on_the_harmonic_solution():
    """Section V with M_psi = M sin(w t): after the transient, Re(H(iw) M e^{iwt})."""
    fr, r = 0.5, _resp("sine:0.5", duration=40.0, n=4001)
    m, c, k = (
        np.asarray(x, dtype=float)
        for x in pap.appendix_a(pap.from_parameter_set(load("benchmark")), 5.0)
    )
    w = 2 * np.pi * fr
    h = np.linalg.solve(-(w**2) * m + 1j * w * c + k, [0.0, 0.1])
    t = r.history.t
    tail = t > 30.0
    want = np.imag(h[0] * np.exp(1j * w * t[tail]))
    assert np.max(np.abs(r.history.chi[tail] - want)) < 1e-4 * np.max(np.abs(want))
    assert np.isnan(r.steady_chi)


def test_csv_table_equals_the_built_in_ramp(tmp_path):
    """A table t (s), M_psi (N m) is the moment itself: a 0.1 N m ramp over 1 s."""
    f = tmp_path / "m.csv"
    f.write_text("t,M_psi\n0,0\n1,0.1\n")
    ramp, table = _resp("ramp:1"), _resp(str(f))
    assert np.max(np.abs(ramp.history.chi - table.history.chi)) < 1e-9
    assert table.steady_chi == pytest.approx(ramp.steady_chi, rel=1e-12)
    assert ramp.steady_chi == pytest.approx(_resp("step").steady_chi, rel=1e-12)


def test_lean_feedback_gives_the_closed_loop_of_meijaards_equations():
    """Section V, steer torque as a function of the motion: M_psi = k chi (T_delta = -k phi)."""
    from whipple.linear.canonical import canonical

    k_fb = 30.0
    r = _resp("step", lean_feedback=k_fb, speed=3.0)
    cm = canonical(load("benchmark"))
    kk = cm.g * cm.K0 + 9.0 * cm.K2
    kk[1, 0] += k_fb  # T_delta = -k phi on the right: +k phi on the left
    a = np.block(
        [
            [np.zeros((2, 2)), np.eye(2)],
            [-np.linalg.solve(cm.M, kk), -np.linalg.solve(cm.M, 3.0 * cm.C1)],
        ]
    )
    want = np.sort_complex(np.linalg.eigvals(a))
    assert np.allclose(np.sort_complex(r.eigenvalues), want, rtol=0, atol=1e-9)
    assert r.lean_feedback == k_fb
    assert np.allclose(r.history.steer_moment, 0.1 + k_fb * r.history.chi)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("ramp:0", "ramp time must be positive"),
        ("pulse:2,1", "must end after it starts"),
        ("sine:x", "needs 1 non-negative"),
        ("wobble", "expected step, ramp:T"),
    ],
)
def test_bad_histories_are_refused(spec, message):
    from whipple.design.steady import moment_history
    from whipple.errors import InputError

    with pytest.raises(InputError, match=message):
        moment_history(spec)


def test_response_command_takes_a_history(capsys):
    from tests.cli_helpers import run, strict_json

    code, out, _ = run(capsys, "design", "response", "--bike", "benchmark", "--history",
                       "sine:0.5", "--json")  # fmt: skip
    d = strict_json(out)
    assert code == 0 and d["history"] == "sine:0.5" and d["steady_chi"] is None
    code, out, _ = run(capsys, "design", "response", "--bike", "benchmark", "--history",
                       "ramp:1")  # fmt: skip
    assert "M_psi (steer, + turns left) = 0.1 N m x ramp:1 from rest" in out


def test_lean_steer_plot_shows_the_useful_thresholds():
    """Section IV / Appendix B steer law psi = -k0 chi: the k0 < -34.84 band is cut off."""
    import matplotlib

    matplotlib.use("Agg")
    from whipple.design.studies import lean_steer_report
    from whipple.pictures.steady_plots import plot_lean_steer_gains

    rep = lean_steer_report(load("benchmark"), np.linspace(0.5, 10, 20), 1.0)
    ax = plot_lean_steer_gains(rep.speeds, rep.stable_gains, rep.gain)
    lo, hi = ax.get_ylim()
    assert -5 < lo < 0 < 2.8 < hi < 10  # the thresholds 0.42-2.8 fill the axis
    assert "not shown" in ax.get_title()
