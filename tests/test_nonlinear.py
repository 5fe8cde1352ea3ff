"""The exact nonlinear Whipple bicycle (whipple.nonlinear) against published numbers and theory.

References
    Meijaard, Papadopoulos, Ruina & Schwab 2007, Proc. R. Soc. A 463:1955-1982 (canonical
    matrices, Appendix A; eigenvalues, Table 2) - ``tests/reference/benchmark_meijaard2007.json``.
    Basu-Mandal, Chatterjee & Papadopoulos 2007, Proc. R. Soc. A 463:1983-2003, Table 1 (one
    state of the nonlinear benchmark bicycle and its accelerations) -
    ``tests/reference/basu_mandal2007_table1.json``.
    IFToMM Technical Committee for Multibody Dynamics, library of computational benchmark
    problems, "uncontrolled bicycle" (manoeuvres M1-M3 on the benchmark bicycle).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from tests.conftest import load_reference
from whipple.compare.fit import fit_weave
from whipple.design.steady import steady_turn_torque
from whipple.linear.canonical import canonical
from whipple.linear.parameters import InertiaWarning, ParameterError, from_mapping, load
from whipple.nonlinear import ConstraintError, SolverError, Whipple, simulate
from whipple.nonlinear import basu_mandal as bm
from whipple.nonlinear.linearize import canonical_matrices, state_matrix
from whipple.nonlinear.manoeuvres import iftomm
from whipple.nonlinear.rollout import (
    DEFAULT_FALL_ANGLE,
    EXTRA_TRACE_UNITS,
    TRACE_UNITS,
)
from whipple.nonlinear.steady import hands_free_turn, linear_limit, steady_turn, turn_family


@pytest.fixture(scope="module")
def bench():
    return load("benchmark")


@pytest.fixture(scope="module")
def model(bench):
    return Whipple(bench)


# --------------------------------------------------------------------------- conventions
def test_traces_and_fall_angle_match_the_mujoco_engine():
    # The exact engine records what the MuJoCo engine records (same names, units), plus
    # its own extras, and counts a fall at the same lean.
    from whipple.sim import rollout

    assert TRACE_UNITS == rollout.TRACE_UNITS
    assert DEFAULT_FALL_ANGLE == rollout.DEFAULT_FALL_ANGLE
    assert not set(EXTRA_TRACE_UNITS) & set(TRACE_UNITS)


def test_traces_agree_with_a_mujoco_rollout_in_sign_and_unit(bench):
    # The same start (lean 0.05, steer 0.02 rad, rates 0.5, -0.3 rad/s, 5 m/s) in MuJoCo's
    # fast profile (soft contact, dt 1e-4; weave error ~1.5e-3 1/s) and in the exact
    # model: every shared trace agrees to MuJoCo's accuracy over 3 s (angles and rates
    # within 0.5 % of their range, positions 1 cm, energy 5e-4 relative); a sign or unit
    # slip would show as an O(1) difference.
    from whipple.sim.rollout import simulate as mujoco_simulate
    from whipple.sim.state import Perturbation

    start = {"roll": 0.05, "steer": 0.02, "roll_rate": 0.5, "steer_rate": -0.3}
    m = mujoco_simulate(bench, 5.0, 3.0, Perturbation(**start), profile="fast")
    e = simulate(bench, 5.0, 3.0, **start)
    assert np.allclose(m.t, e.t, rtol=0, atol=1e-9)
    for key in ("roll", "steer", "roll_rate", "steer_rate", "yaw", "yaw_rate"):
        assert np.max(np.abs(m[key] - e[key])) < 5e-3 * np.max(np.abs(e[key])), key
    assert np.max(np.abs(m["pitch"] - e["pitch"])) < 1e-5
    assert np.max(np.abs(m["speed"] - e["speed"])) < 0.05
    assert np.max(np.abs(m["x"] - e["x"])) < 1e-2
    assert np.max(np.abs(m["y"] - e["y"])) < 1e-2
    assert np.max(np.abs(m["energy"] - e["energy"])) < 5e-4 * e["energy"][0]


def test_vectorised_and_complex_paths_agree_with_the_scalar_path(model):
    # One code path serves floats (math), complex numbers (cmath) and arrays (numpy):
    # the three give the same derivative to rounding (1e-13 absolute on O(1-100) values).
    rng = np.random.default_rng(3)
    n = 200
    roll, steer = rng.uniform(-0.8, 0.8, n), rng.uniform(-0.8, 0.8, n)
    y = [rng.normal(size=n) for _ in range(11)]
    y[3], y[4], y[5] = roll, model.pitch(roll, steer), steer
    y[10] = rng.uniform(-30, 0, n)
    d = np.array(model.derivative(y))
    assert np.max(np.abs(np.array(model.holonomic(y[3], y[4], y[5])))) < 1e-14
    for i in range(0, n, 37):
        yi = [float(v[i]) for v in y]
        ds = np.array(model.derivative(yi), dtype=float)
        dc = np.array(model.derivative([complex(v) for v in yi]))
        assert np.max(np.abs(ds - d[:, i])) < 1e-13
        assert np.max(np.abs(dc - ds)) < 1e-13


def test_upright_straight_running_is_an_equilibrium(model):
    y = model.initial_state(speed=5.0)
    d = np.array(model.derivative(list(y)), dtype=float)
    assert y[10] == pytest.approx(-5.0 / model.rR, rel=1e-15)
    assert d[0] == pytest.approx(5.0, rel=1e-15)
    assert np.all(d[[1, 2, 3, 4, 5, 8, 9, 10]] == 0.0)


# --------------------------------------------------------------------------- Basu-Mandal
def test_basu_mandal_table1_accelerations():
    # Basu-Mandal et al. 2007, Table 1: at the published state, every acceleration to
    # 1e-10 relative (measured: at most 2.0e-12, on phidd = 0.1206 published to 13
    # decimals).
    ref = load_reference("basu_mandal2007_table1.json")
    model = Whipple(load("benchmark"))
    acc = bm.accelerations(ref["state"], model)
    assert set(acc) == set(ref["accelerations"])
    for name, value in ref["accelerations"].items():
        assert acc[name] == pytest.approx(value, rel=1e-10, abs=0.0), name


def test_basu_mandal_conversion_reproduces_their_dependent_rates():
    # The conversion (nonlinear/basu_mandal.py) maps their independent rates to ours; the
    # dependent rates and the wheel-centre position and velocity that our constraints then
    # give are the published ones (13 published digits: 1e-12 absolute), and their pitch
    # satisfies our front-contact condition to 1e-13 m.
    ref = load_reference("basu_mandal2007_table1.json")
    model = Whipple(load("benchmark"))
    y = bm.to_meijaard_state(ref["state"], model)
    assert abs(model.holonomic(y[3], y[4], y[5])) < 1e-13
    back = bm.from_meijaard(model, y)
    for name, value in ref["state"].items():
        assert back[name] == pytest.approx(value, abs=1e-12), name
    assert back["x"] == pytest.approx(0.0, abs=1e-15)
    assert back["y"] == pytest.approx(0.0, abs=1e-15)


# --------------------------------------------------------------------------- linearisation
def _random_bicycles(n: int, seed: int = 11) -> list:
    """``n`` valid bicycles: the benchmark with every parameter scaled by U(0.7, 1.3)."""
    base = load("benchmark").as_dict()
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        values = {k: v * rng.uniform(0.7, 1.3) for k, v in base.items()}
        values["g"] = base["g"]
        values["IBxz"] = base["IBxz"] * rng.uniform(-1.3, 1.3)
        values["IHxz"] = base["IHxz"] * rng.uniform(-1.3, 1.3)
        values["c"] = rng.uniform(-0.05, 0.15)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", InertiaWarning)
                out.append(from_mapping(values, name=f"random {len(out)}"))
        except (ParameterError, InertiaWarning):
            continue
    return out


@pytest.mark.parametrize("name", ["benchmark", "assignment"])
def test_complex_step_linearisation_reproduces_canonical_matrices(name):
    # Meijaard 2007 Appendix A (whipple.linear.canonical): M, C1, K0, K2 to 1e-9 absolute
    # (measured 4e-14 on entries up to 81); the rear-wheel equation decouples.
    p = load(name)
    lin = canonical_matrices(p)
    ref = canonical(p)
    for key in ("M", "C1", "K0", "K2"):
        assert np.max(np.abs(getattr(lin, key) - getattr(ref, key))) < 1e-9, key
    assert np.max(np.abs(lin.rear_wheel_row)) < 1e-12


def test_complex_step_linearisation_of_50_random_bicycles():
    # Same check, 1e-9 absolute, for 50 random valid bicycles (benchmark scaled
    # parameter by parameter, negative trails and both signs of the products of inertia).
    worst = 0.0
    for p in _random_bicycles(50):
        lin = canonical_matrices(p)
        ref = canonical(p)
        for key in ("M", "C1", "K0", "K2"):
            worst = max(worst, float(np.max(np.abs(getattr(lin, key) - getattr(ref, key)))))
    assert worst < 1e-9


def test_eigenvalues_match_meijaard_table2(bench, meijaard2007):
    # Meijaard 2007 Table 2 (published to 14 decimals), v = 1..10 m/s: the eigenvalues of
    # the exact model's complex-step state matrix to 1e-9 (measured about 1e-13).
    rows = np.array(meijaard2007["eigenvalues_table2"]["rows"])
    for v, capsize, weave_re, weave_im, castor in rows:
        ev = np.linalg.eigvals(state_matrix(bench, v))
        weave = ev[np.argmax(ev.imag)]
        reals = np.sort(ev[np.abs(ev.imag) < 1e-9].real)
        assert abs(weave - complex(weave_re, weave_im)) < 1e-9
        assert abs(reals[0] - castor) < 1e-9
        assert abs(reals[1] - capsize) < 1e-9


# --------------------------------------------------------------------------- conservation
def test_energy_and_front_contact_conserved_over_10_s(bench):
    # A 0.5 rad/s kick at 4 m/s (a weave of 0.1 rad), 10 s at rtol = atol = 1e-12:
    # total energy to 1e-9 relative (measured 2e-13), front contact height to 1e-12 m
    # (measured 1.5e-14 m), material contact-point slip zero to rounding. The rear-wheel
    # speed is not conserved (it trades energy with the lean and steer motion): it drifts
    # by -1.8847e-3 m/s over the 10 s, the same at every tolerance (reported here).
    r = simulate(bench, 4.0, 10.0, roll_rate=0.5, rtol=1e-12, atol=1e-12)
    e = r["energy"]
    assert r.status == "completed"
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-9
    assert np.max(np.abs(r["constraint"])) < 1e-12
    assert np.max(r["slip"]) < 1e-12
    assert r["speed"][-1] - r["speed"][0] == pytest.approx(-1.8847e-3, abs=1e-7)


def test_torques_do_the_work_that_changes_the_energy(bench):
    # With a lean torque 0.3 cos(t) and a steer torque 0.5 sin(2 t) N m, the energy
    # changes by the work T_phi roll' + T_delta steer' done on the bicycle (Simpson's rule
    # on 1 kHz records): to 1e-7 J over 3 s (measured 9e-12 J of a 0.42 J change).
    from scipy.integrate import simpson

    r = simulate(bench, 4.0, 3.0, roll_rate=0.2, lean_torque=lambda t: 0.3 * math.cos(t),
                 steer_torque=lambda t: 0.5 * math.sin(2 * t), rtol=1e-12, atol=1e-12,
                 record_rate=1000)  # fmt: skip
    power = r["lean_torque"] * r["roll_rate"] + r["steer_torque"] * r["steer_rate"]
    work = simpson(power, x=r.t)
    change = r["energy"][-1] - r["energy"][0]
    assert abs(change) > 1e-2
    assert change == pytest.approx(work, abs=1e-7)


def test_default_tolerance_meets_the_checks(bench):
    # The default rtol = atol = 1e-10 over 10 s: energy to 1e-10 relative (measured
    # 1.4e-11), front contact to 1e-12 m (measured 8.4e-13 m).
    r = simulate(bench, 4.0, 10.0, roll_rate=0.5)
    e = r["energy"]
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-10
    assert np.max(np.abs(r["constraint"])) < 1e-12


# --------------------------------------------------------------------------- IFToMM
# Regression values: rtol = atol = 1e-13, at t = 1, 2, 3, 4, 5 s.
IFTOMM_REF = {
    "M1": {
        "roll": [-8.124183941419e-03, 7.952196613079e-03, -9.335683689057e-03,
                 8.705421818899e-03, -4.714488990348e-03],
        "steer": [2.722108692056e-03, -7.871832038639e-03, 1.487937710802e-02,
                  -2.691284522315e-02, 4.496097404473e-02],
        "speed": [3.999878515886e00, 3.999301064330e00, 3.998211043808e00,
                  3.996244568178e00, 3.993555587029e00],
    },
    "M2": {
        "roll": [-4.129386971782e-02, 5.618080869603e-02, -2.142711670560e-02,
                 3.669561929076e-03, 1.034244064470e-02],
        "steer": [-3.998848700224e-02, 6.309731908372e-02, -3.510389698822e-02,
                  9.930738452177e-03, 8.185670970258e-03],
        "speed": [4.622256639175e00, 4.637062211819e00, 4.625430506301e00,
                  4.622116322632e00, 4.622560551299e00],
    },
    "M3": {
        "roll": [3.889989374502e-03, 4.031489617931e-03, 4.670277187631e-03,
                 5.390489679024e-03, 6.220791455276e-03],
        "steer": [1.154316482386e-03, 6.264720318921e-04, 7.522756546118e-04,
                  8.691349109656e-04, 1.002817879022e-03],
        "speed": [8.000164614079e00, 8.000153186485e00, 8.000162057572e00,
                  8.000172953127e00, 8.000187410991e00],
    },
}  # fmt: skip


@pytest.mark.parametrize("name", ["M1", "M2", "M3"])
def test_iftomm_manoeuvres(name):
    # Default tolerance against the 1e-13 regression values: 1e-9 absolute (rad, m/s);
    # energy to 1e-10 relative.
    r = iftomm(name, record_rate=10)
    assert r.status == "completed"
    idx = [10, 20, 30, 40, 50]
    assert np.allclose(r.t[idx], [1, 2, 3, 4, 5], rtol=0, atol=1e-12)
    for key, values in IFTOMM_REF[name].items():
        assert np.max(np.abs(r[key][idx] - values)) < 1e-9, key
    e = r["energy"]
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-10
    roll = r["roll"]
    first, last = np.max(np.abs(roll[:20])), np.max(np.abs(roll[-20:]))
    if name == "M1":  # 4 m/s < weave speed 4.29 m/s: the weave grows
        assert last > 3 * first
    elif name == "M2":  # 4.6 m/s, inside the stable band: the weave decays
        assert last < 0.5 * first
    else:  # 8 m/s > capsize speed 6.02 m/s: the lean creeps away, no oscillation
        assert np.all(np.diff(roll[20:]) > 0)


def test_iftomm_m3_until_lean_passes_half_a_radian():
    # M3 carried on: |roll| reaches 0.5 rad at 35.4723924243 s (1e-13 run), steer 0.0728509
    # rad, speed 8.3788436 m/s; compared at 1e-8 s, 1e-9 rad, 1e-9 m/s.
    r = iftomm("M3", 60.0, stop_lean=0.5, record_rate=10)
    assert r.status == "fallen"
    assert r.fall_time == pytest.approx(35.47239242434722, abs=1e-8)
    assert r["roll"][-1] == pytest.approx(0.5, abs=1e-12)
    assert r["steer"][-1] == pytest.approx(0.0728508872966844, abs=1e-9)
    assert r["speed"][-1] == pytest.approx(8.378843597230285, abs=1e-9)
    e = r["energy"]
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-10


# --------------------------------------------------------------------------- weave fit
@pytest.mark.parametrize("speed", [3.0, 4.0, 5.0, 6.0, 7.0])
def test_small_rollouts_fit_the_linear_weave(bench, speed):
    # Rollouts of at most 3e-4 rad lean (cubic terms ~1e-7 relative), rtol 1e-12, atol
    # 1e-14; whipple.compare.fit.fit_weave (variable projection) on the roll trace from
    # 2 s (castor mode decayed by e^-14 or more) to 6 s, weave plus the real slow mode.
    # The weave eigenvalue of linear theory to 1e-5 1/s (measured 3e-7 or better).
    c = canonical(bench)
    a = np.zeros((4, 4))
    a[0, 2] = a[1, 3] = 1.0
    a[2:, :2] = -np.linalg.solve(c.M, c.stiffness(speed))
    a[2:, 2:] = -np.linalg.solve(c.M, c.damping(speed))
    ev = np.linalg.eigvals(a)
    weave = ev[np.argmax(ev.imag)]
    reals = ev[np.abs(ev.imag) < 1e-9].real
    slow = float(np.max(reals))
    kick = 1e-3 * math.exp(-max(0.0, weave.real, slow) * 6.0)
    r = simulate(bench, speed, 6.0, roll_rate=kick, rtol=1e-12, atol=1e-14, record_rate=100)
    assert np.max(np.abs(r["roll"])) < 3e-4
    fit = fit_weave(r.t, r["roll"], weave, t_start=2.0, slow_guess=slow, offset=False)
    assert abs(fit.eigenvalue - weave) < 1e-5


# --------------------------------------------------------------------------- steady turns
def test_steady_turns_tend_to_the_linear_balanced_turn(bench):
    # The steer-torque family at 5 m/s (Basu-Mandal et al. 2007's steady circular
    # motions with a steer torque): lean per steer, steer torque per steer and yaw rate
    # per steer tend to linear theory (whipple.design.steady, steer-left sign undone) with
    # an error of order 6 roll^2: within 1e-6 relative at 1e-4 rad, 1e-3 at 0.01 rad.
    v = 5.0
    lim = linear_limit(bench, v)
    ref = steady_turn_torque(bench, v)
    assert lim["lean_per_steer"] == pytest.approx(-float(ref["lean_per_steer"]), rel=1e-12)
    assert lim["torque_per_steer"] == pytest.approx(float(ref["torque_per_steer"]), rel=1e-12)
    for roll, rel in ((1e-4, 1e-6), (1e-2, 1e-3)):
        s = steady_turn(bench, v, roll)
        assert s.residual < 1e-12
        assert roll / s.steer == pytest.approx(lim["lean_per_steer"], rel=rel)
        assert s.steer_torque / s.steer == pytest.approx(lim["torque_per_steer"], rel=rel)
        assert s.yaw_rate / s.steer == pytest.approx(lim["yaw_rate_per_steer"], rel=rel)
        assert s.radius == pytest.approx(v / s.yaw_rate, rel=1e-15)
        assert s.rear_wheel_rate == pytest.approx(-v / bench["rR"], rel=1e-15)
    # large lean: the torque changes sign (the nonlinear family leaves the linear line)
    family = [steady_turn(bench, v, roll) for roll in (0.1, 0.3, 0.5)]
    assert [s.steer_torque < 0 for s in family] == [True, True, False]
    assert all(s.residual < 1e-12 for s in family)


def test_turn_family_crosses_zero_torque_at_the_hands_free_turns(bench):
    # The 5 m/s family by continuation: the holding steer torque, negative at small lean
    # (linear theory: -2.197 N m/rad), vanishes at 0.41050 and again at 0.70968 rad lean;
    # there the hands-free solver, given that lean, finds the speed 5 m/s (1e-9 m/s) and
    # the same steer (1e-9 rad): the two solvers agree.
    from scipy.optimize import brentq

    fam = turn_family(bench, 5.0, np.linspace(0.05, 0.75, 15))
    sign = np.sign(fam["steer_torque"])
    crossings = np.nonzero(np.diff(sign))[0]
    assert len(crossings) == 2
    assert np.all(np.diff(fam["radius"]) < 0)  # tighter turns at larger lean
    zeros = []
    for i in crossings:
        lo, hi = fam["roll"][i], fam["roll"][i + 1]
        roll = brentq(lambda r: steady_turn(bench, 5.0, r).steer_torque, lo, hi, xtol=1e-14)
        held = steady_turn(bench, 5.0, roll)
        free = hands_free_turn(bench, roll, speed_guess=5.0, steer_guess=held.steer)
        assert free.speed == pytest.approx(5.0, abs=1e-9)
        assert free.steer == pytest.approx(held.steer, abs=1e-9)
        zeros.append(roll)
    assert 0.40 < zeros[0] < 0.42 and 0.70 < zeros[1] < 0.72


def test_steady_turn_is_steady_in_a_rollout(bench):
    # Started in the steady turn at 5 m/s and 0.3 rad lean with its steer torque, the
    # exact model stays there for 2 s (1e-8 rad) and its rear contact runs on a circle
    # of the predicted radius (1e-7 m).
    s = steady_turn(bench, 5.0, 0.3)
    r = simulate(bench, 5.0, 2.0, state=s.state, steer_torque=s.steer_torque, rtol=1e-12,
                 atol=1e-12)  # fmt: skip
    assert np.max(np.abs(r["roll"] - 0.3)) < 1e-8
    assert np.max(np.abs(r["steer"] - s.steer)) < 1e-8
    dist = np.hypot(r["x"], r["y"] - s.radius)
    assert np.max(np.abs(dist - abs(s.radius))) < 1e-7


def test_hands_free_turns_tend_to_the_zero_stiffness_speed(bench):
    # Hands-free circular motions (both torques zero; Basu-Mandal et al. 2007): at small
    # lean the speed tends to linear theory's det(g K0 + v^2 K2) = 0, the capsize speed
    # 6.02426201538837 m/s of Meijaard 2007, within 1e-8 m/s at 1e-6 rad.
    vz = 6.02426201538837
    lim = linear_limit(bench, vz)
    s = hands_free_turn(bench, 1e-6, speed_guess=vz, steer_guess=1e-6 / lim["lean_per_steer"])
    assert s.speed == pytest.approx(vz, abs=1e-8)
    assert 1e-6 / s.steer == pytest.approx(lim["lean_per_steer"], rel=1e-6)
    big = hands_free_turn(bench, 0.3, speed_guess=vz, steer_guess=0.1)
    assert big.residual < 1e-12 and big.steer_torque == 0.0
    assert big.speed < s.speed  # the family bends to lower speeds at larger lean


# --------------------------------------------------------------------------- errors
def test_perturbation_object_is_the_same_start(bench):
    # The MuJoCo engine's Perturbation is accepted as the start (duck-typed).
    from whipple.sim.state import Perturbation

    a = simulate(bench, 5.0, 0.5, Perturbation(roll=0.01, steer_rate=0.2))
    b = simulate(bench, 5.0, 0.5, roll=0.01, steer_rate=0.2)
    assert np.array_equal(a.states, b.states)
    with pytest.raises(ValueError, match=r"^perturbation:"):
        simulate(bench, 5.0, 0.5, Perturbation(roll=0.01), roll=0.01)


def test_unreachable_configuration_raises_constraint_error(model):
    with pytest.raises(ConstraintError, match="front wheel cannot touch the ground"):
        model.initial_state(roll=1.5, steer=1.5, speed=3.0)
    assert issubclass(ConstraintError, ValueError)


def test_bad_arguments_raise_value_error(bench):
    with pytest.raises(ValueError, match=r"^duration:"):
        simulate(bench, 4.0, -1.0)
    with pytest.raises(ValueError, match=r"^speed:"):
        simulate(bench, float("nan"), 1.0)
    with pytest.raises(ValueError, match=r"^state:"):
        simulate(bench, 4.0, 1.0, state=np.zeros(5))
    with pytest.raises(ValueError, match=r"^manoeuvre:"):
        iftomm("M4")
    values = load("benchmark").as_dict()
    values["rF"] = -0.35
    with pytest.raises(ParameterError, match=r"^parameter 'rF':"):
        Whipple(values)


def test_solver_failure_raises_runtime_error(bench):
    def torque(t: float) -> float:
        return float("nan") if t > 0.1 else 0.0

    with pytest.raises(SolverError, match=r"^solver:") as info:
        simulate(bench, 4.0, 1.0, steer_torque=torque)
    assert isinstance(info.value, RuntimeError)


def test_fall_event_stops_at_the_fall_angle(bench):
    # Standing still the benchmark falls like an inverted pendulum (Meijaard 2007, v = 0:
    # real roots 3.13 and 5.53 1/s): it reaches 60 degrees, and the run stops there.
    r = simulate(bench, 0.0, 10.0, roll_rate=0.05)
    assert r.status == "fallen"
    assert r.fall_time == pytest.approx(1.5279, abs=1e-3)
    assert abs(r["roll"][-1]) == pytest.approx(DEFAULT_FALL_ANGLE, abs=1e-9)
    assert r.t[-1] == r.fall_time


def test_slow_falls_pass_90_degrees_of_steer_and_reach_the_fall_angle(bench):
    # At 1 m/s the benchmark steers past 90 degrees (the front wheel across the frame,
    # where theta_R' is no independent speed): the run changes chart and goes on to the
    # 60-degree fall (issue 24; before, SingularConfiguration at 1.8954 s and 0.7658 s).
    for kick, fall, steer in ((0.05, 2.10643589378, 2.06), (0.5, 0.92109844149, 2.43)):
        r = simulate(bench, 1.0, 10.0, roll_rate=kick)
        assert r.status == "fallen"
        assert r.fall_time == pytest.approx(fall, abs=1e-9)
        assert np.max(np.abs(r["steer"])) == pytest.approx(steer, abs=0.01)
        assert len(r.metadata["chart_changes"]) == 1
        e = r["energy"]
        assert np.max(np.abs(e - e[0])) < 1e-9 * abs(e[0])
        assert np.max(np.abs(r["constraint"])) < 1e-9
        assert np.max(r["slip_front"]) < 1e-12
        assert np.max(np.abs(r["yaw_rate"])) < 4.0


def test_torques_act_with_meijaard_signs(bench):
    # A positive steer torque at rest first steers right; a positive lean torque first
    # rolls right (M^-1 of Meijaard 2007 has a positive diagonal).
    model = Whipple(bench)
    y = list(model.initial_state(speed=0.0))
    d = model.derivative(y, 0.0, 1.0)
    assert d[9] > 0
    d = model.derivative(y, 1.0, 0.0)
    assert d[8] > 0
