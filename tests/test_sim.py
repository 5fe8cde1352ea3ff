"""Rollouts: start state, observables, determinism, warnings, falls, agreement with theory.

Fast tests use the ``fast`` profile (and the cheap finite-difference linearisation of the
``accurate`` one); the rollout agreement test of the ``accurate`` profile is ``slow``.
Reference eigenvalues come from the canonical matrices (``linear.canonical``) via NumPy.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from whipple.compare.fit import fit_weave
from whipple.linear.canonical import canonical
from whipple.linear.parameters import load
from whipple.sim.kinematics import observe
from whipple.sim.linearize import critical_speeds, linearise
from whipple.sim.richardson import extrapolated_rollout, lagrange_weights
from whipple.sim.rollout import SimulationError, Simulator
from whipple.sim.state import Perturbation
from whipple.sim.sweep import EigenmodeStart, sweep
from whipple.sim.theory import linear_eigenvalues

WEAVE_SPEED = 4.29238253634111  # Meijaard et al. 2007, Table 2 / section 6
CAPSIZE_SPEED = 6.02426201538837
TABLE2_V5 = {
    "weave": complex(-0.77534188219585, 4.46486771378823),
    "capsize": -0.32286642900409,
    "castor": -14.0783896927982,
}

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def bench():
    return load("benchmark")


@pytest.fixture(scope="module")
def fast(bench):
    return Simulator(bench, "fast")


def reference_eigenvalues(p, v: float) -> np.ndarray:
    """[weave (Im > 0), capsize, castor] from the canonical matrices."""
    cm = canonical(p)
    minv = np.linalg.inv(cm.M)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ cm.stiffness(v), -minv @ cm.damping(v)]])
    lam = np.linalg.eigvals(a)
    weave = lam[np.argmax(lam.imag)]
    real = np.sort(lam[np.abs(lam.imag) < 1e-9].real)
    return np.array([weave, real[-1], real[0]])


def test_reference_matches_table2(bench) -> None:
    lam = reference_eigenvalues(bench, 5.0)
    assert abs(lam[0] - TABLE2_V5["weave"]) < 1e-10
    assert abs(lam[1] - TABLE2_V5["capsize"]) < 1e-10
    assert abs(lam[2] - TABLE2_V5["castor"]) < 1e-9


def test_initial_state_rolls_without_slip(fast) -> None:
    pert = Perturbation(roll=0.05, steer=-0.03, roll_rate=0.2, steer_rate=-0.4)
    qpos, qvel = fast.initial_state(4.5, pert)
    obs = observe(fast.geometry, qpos[None], qvel[None])
    for key in ("roll", "steer", "roll_rate", "steer_rate"):
        assert obs[key][0] == pytest.approx(getattr(pert, key), abs=1e-12)
    assert obs["speed"][0] == pytest.approx(4.5, abs=1e-12)
    assert obs["slip"][0] < 1e-12
    assert abs(obs["x"][0]) < 1e-15 and abs(obs["y"][0]) < 1e-15
    # Both tyres touch the ground.
    d = fast.data
    fast.reset(qpos, qvel)
    assert d.ncon == 2 and max(abs(c.dist) for c in d.contact) < 1e-6


def test_observables_match_mujoco_and_signs(fast) -> None:
    m, d = fast.model, fast.data
    qpos, qvel = fast.initial_state(5.0, Perturbation(roll=0.1, steer=0.05, roll_rate=0.3))
    fast.reset(qpos, qvel)
    mujoco.mj_step(m, d, 500)
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    try:
        mujoco.mj_forward(m, d)
        obs = observe(fast.geometry, d.qpos[None], d.qvel[None])
        assert obs["energy"][0] == pytest.approx(d.energy.sum(), rel=1e-12)
    finally:
        m.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    # Contact point of the rear tyre: MuJoCo's contact position (Meijaard y = -y_mj).
    rear_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "rear_tyre")
    (c,) = [c for c in d.contact if rear_geom in (c.geom1, c.geom2)]
    assert obs["x"][0] == pytest.approx(c.pos[0], abs=1e-6)
    assert obs["y"][0] == pytest.approx(-c.pos[1], abs=1e-6)
    # Lean to the right (positive roll) puts the rear frame's mass centre to the right,
    # i.e. at negative MuJoCo y relative to the rear contact.
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "rear_frame")
    assert obs["roll"][0] > 0 and d.xipos[b, 1] < c.pos[1]


def test_turning_right_signs(fast) -> None:
    # Steer right at speed: the bicycle yaws right (psi increases) and moves right (y > 0).
    r = fast.run(5.0, 0.5, Perturbation(steer=0.02))
    assert r["yaw_rate"][1] > 0
    assert r["yaw"][-1] > 0 and r["y"][-1] > 0


def test_determinism(bench, fast) -> None:
    pert = Perturbation.kick(0.3)
    a = fast.run(4.0, 1.0, pert)
    b = Simulator(bench, "fast").run(4.0, 1.0, pert)
    assert a.traces.keys() == b.traces.keys()
    for key in a.traces:
        assert np.array_equal(a.traces[key], b.traces[key]), key
    assert np.array_equal(a.qpos, b.qpos) and np.array_equal(a.qvel, b.qvel)


def test_parallel_sweep_is_bitwise_serial(bench) -> None:
    speeds = [3.0, 5.0]
    start = EigenmodeStart("weave", 1e-3)
    par = sweep(bench, speeds, 0.5, start, profile="fast", jobs=2, progress=False)
    ser = sweep(bench, speeds, 0.5, start, profile="fast", jobs=1, progress=False)
    for a, b in zip(par, ser, strict=True):
        assert a.speed == b.speed
        assert np.array_equal(a.qpos, b.qpos)


@pytest.mark.slow
def test_dask_sweep_is_bitwise_serial(bench) -> None:
    # The same sweep on a Dask LocalCluster (whipple.sim.executor's third backend).
    pytest.importorskip("distributed")
    speeds = [3.0, 5.0]
    start = EigenmodeStart("weave", 1e-3)
    dask = sweep(bench, speeds, 0.5, start, jobs=2, backend="dask", progress=False)
    ser = sweep(bench, speeds, 0.5, start, jobs=1, progress=False)
    for a, b in zip(dask, ser, strict=True):
        assert a.speed == b.speed
        assert np.array_equal(a.qpos, b.qpos) and np.array_equal(a.qvel, b.qvel)


def test_sweep_extrapolated_serial(bench) -> None:
    (r,) = sweep(bench, [5.0], 0.2, Perturbation.kick(0.2), method="extrapolated", progress=False)
    assert r.profile.name.startswith("extrapolated") and len(r.t) == 41
    assert r.metadata["richardson"]["weights"] == [2.0, -1.0]
    with pytest.raises(ValueError, match="method"):
        sweep(bench, [5.0], 0.2, method="magic", progress=False)


def test_warnings_are_errors(fast) -> None:
    qpos, qvel = fast.initial_state(5.0)
    qvel = qvel.copy()
    qvel[fast.geometry.vadr["steer"]] = 1e12
    with pytest.raises(SimulationError, match="mjWARN_BAD"):
        fast.run(5.0, 0.1, state=(qpos, qvel))
    # Auto-reset is disabled: the bad state is still there, not silently replaced.
    bad = fast.data.qpos, fast.data.qacc
    assert any(not np.isfinite(x).all() or np.abs(x).max() > 1e6 for x in bad)


@pytest.mark.parametrize(
    ("speed", "kick", "angle"), [(2.0, 0.5, 45.0), (0.5, 0.2, 45.0), (0.1, 1.0, 85.0)]
)
def test_fallen_bicycle_stops_cleanly(fast, speed: float, kick: float, angle: float) -> None:
    r = fast.run(speed, 10.0, Perturbation.kick(kick), fall_angle=math.radians(angle))
    assert r.fallen and r.status == "fallen"
    assert 0.0 < r.fall_time < 10.0
    assert r.t[-1] == pytest.approx(r.fall_time)
    assert abs(r["roll"][-1]) > math.radians(angle)
    assert np.all(np.abs(r["roll"][:-1]) <= math.radians(angle))
    with pytest.raises(ValueError, match="fall_angle"):
        fast.run(speed, 1.0, fall_angle=math.pi / 2)


def test_steer_torque_input(fast) -> None:
    def pulse(t: float) -> float:
        return 2.0 if 0.1 <= t < 0.2 else 0.0

    r = fast.run(5.0, 0.5, steer_torque=pulse, record_rate=100)
    assert r["steer_torque"].max() == 2.0
    before = r.t < 0.1
    assert np.all(np.abs(r["steer"][before]) < 1e-12)
    assert abs(r["steer"][r.t > 0.25]).max() > 1e-3


def test_bad_arguments(fast) -> None:
    with pytest.raises(ValueError, match="speed"):
        fast.run(-1.0, 1.0)
    with pytest.raises(ValueError, match="duration"):
        fast.run(5.0, math.nan)
    with pytest.raises(ValueError, match="roll"):
        Perturbation(roll=2.0)
    with pytest.raises(ValueError, match="mode"):
        Perturbation.eigenmode(load("benchmark"), 5.0, "wobble")


def test_weave_fit_fast_profile(bench, fast) -> None:
    ref = reference_eigenvalues(bench, 5.0)
    r = fast.run(5.0, 5.0, Perturbation.eigenmode(bench, 5.0, "weave", 1e-3))
    fit = fit_weave(r.t, r["steer"], ref[0], t_start=1.0, slow_guess=ref[1].real)
    err = fit.eigenvalue - ref[0]
    assert abs(err.real) < 2.5e-3 and abs(err.imag) < 2.5e-3
    # Speed, slip and energy over a stable 5 s run.
    assert abs(r["speed"][-1] - 5.0) < 1e-4
    assert r["slip"].max() < 1e-3
    assert abs(r["energy"][-1] - r["energy"][0]) < 1e-2


def test_richardson_extrapolation(bench) -> None:
    np.testing.assert_allclose(lagrange_weights([1.0, 2.0]), [2.0, -1.0])
    ref = reference_eigenvalues(bench, 5.0)
    pert = Perturbation.eigenmode(bench, 5.0, "weave", 1e-3)
    r = extrapolated_rollout(bench, 5.0, 5.0, pert, profile="coarse")
    fit = fit_weave(r.t, r["steer"], ref[0], t_start=1.0, slow_guess=ref[1].real)
    err = fit.eigenvalue - ref[0]
    assert abs(err.real) < 1e-3 and abs(err.imag) < 1e-3
    # The cost is the steps (no wall-clock bound: a busy machine would fail it): one run
    # per friction time constant at the coarse profile's step, nothing more.
    from whipple.models.profiles import PROFILES
    from whipple.sim.richardson import DEFAULT_FACTORS

    steps_per_run = round(5.0 / PROFILES["coarse"].timestep)
    assert r.n_steps == len(DEFAULT_FACTORS) * steps_per_run


def test_fd_linearisation_fast(bench, fast) -> None:
    for v in (3.0, 5.0, 7.0):
        lin = linearise(fast, v)
        ref = reference_eigenvalues(bench, lin.speed)
        assert abs(lin.speed - v) < 1e-6
        assert lin.cyclic_residual < 1e-8
        assert abs(lin.eigenvalues[0] - ref[0]) < 4e-3
        assert lin.eigenvalues[0].imag > 0 and lin.eigenvalues[1] == np.conj(lin.eigenvalues[0])
        assert abs(lin.eigenvalues[2] - ref[1]) < 1e-3
        assert abs(lin.eigenvalues[3] - ref[2]) < 5e-2
        assert np.all(np.abs(lin.stiff) > 1e3)


def test_fd_linearisation_accurate(bench) -> None:
    sim = Simulator(bench, "accurate")
    for v in (3.0, 4.0, 5.0, 6.0, 7.0):
        lin = linearise(sim, v)
        ref = reference_eigenvalues(bench, lin.speed)
        err = lin.eigenvalues[[0, 2]] - ref[:2]
        assert np.all(np.abs(err.real) < 2e-3) and np.all(np.abs(err.imag) < 2e-3), (v, err)


def test_full_spectrum_structure(bench) -> None:
    # 18 states: six neutral (x, y, heading, two wheel angles, speed), the four physical
    # modes, and eight stiff contact modes (normal and friction rows of two contacts).
    lin = linearise(Simulator(bench, "accurate"), 5.0)
    mag = np.sort(np.abs(lin.full_spectrum))
    assert mag.size == 18
    assert np.all(mag[:6] < 0.05) and np.all(mag[10:] > 1e3)
    ref = reference_eigenvalues(bench, lin.speed)
    np.testing.assert_allclose(
        mag[6:10], np.sort(np.abs([ref[1], ref[0], ref[0], ref[2]])), rtol=1e-3
    )


def test_euler_angles_follow_meijaard(fast) -> None:
    # R_mj = Rz(-psi) Rx(phi) Ry(-theta) for Meijaard yaw psi, roll phi, pitch theta.
    def rz(a):
        return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])

    def rx(a):
        return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])

    def ry(a):
        return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])

    psi, phi, theta = 0.7, -0.3, 0.2
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, (rz(-psi) @ rx(phi) @ ry(-theta)).ravel())
    qpos = np.zeros(fast.model.nq)
    qpos[3:7] = quat
    qvel = np.zeros(fast.model.nv)
    qvel[3:6] = [0.1, 0.2, 0.3]  # local angular velocity
    obs = observe(fast.geometry, qpos[None], qvel[None])
    assert obs["yaw"][0] == pytest.approx(psi, abs=1e-14)
    assert obs["roll"][0] == pytest.approx(phi, abs=1e-14)
    assert obs["pitch"][0] == pytest.approx(theta, abs=1e-14)
    # Rates: numerical derivative of the angles along the same angular velocity.
    h = 1e-7
    q2 = qpos.copy()
    m = fast.model
    mujoco.mj_integratePos(m, q2, qvel, h)
    obs2 = observe(fast.geometry, q2[None], qvel[None])
    assert obs["roll_rate"][0] == pytest.approx((obs2["roll"][0] - phi) / h, abs=1e-6)
    assert obs["yaw_rate"][0] == pytest.approx((obs2["yaw"][0] - psi) / h, abs=1e-6)


def test_critical_speeds_accurate(bench) -> None:
    cs = critical_speeds(bench, "accurate")
    assert cs.weave_theory == pytest.approx(WEAVE_SPEED, abs=1e-10)
    assert cs.capsize_theory == pytest.approx(CAPSIZE_SPEED, abs=1e-10)
    assert abs(cs.weave - WEAVE_SPEED) < 5e-3
    assert abs(cs.capsize - CAPSIZE_SPEED) < 5e-3


@pytest.mark.slow
@pytest.mark.parametrize("speed", [4.0, 5.0, 6.0])
def test_weave_from_rollouts_accurate(bench, speed: float) -> None:
    sim = Simulator(bench, "accurate")
    ref0 = reference_eigenvalues(bench, speed)
    r = sim.run(speed, 5.0, Perturbation.eigenmode(bench, speed, "weave", 1e-3))
    assert not r.fallen
    # Compare with the theory at the mean speed of the fit window.
    mean_speed = float(np.mean(r["speed"][r.t >= 1.0]))
    ref = reference_eigenvalues(bench, mean_speed)
    fit = fit_weave(r.t, r["steer"], ref0[0], t_start=1.0, slow_guess=ref0[1].real)
    err = fit.eigenvalue - ref[0]
    assert abs(err.real) < 2e-3 and abs(err.imag) < 2e-3, err


def test_critical_speeds_without_capsize() -> None:
    """A bicycle stable at all high speeds has a weave speed and no capsize speed.

    The built-in benchmark_widened (linear/data/designs) is the optimised benchmark
    (stable from about 2.01 m/s upwards, linear.stability); the MuJoCo weave speed is
    searched near the theory's and the missing capsize speed is None, not an error.
    """
    from whipple.linear.stability import summary

    p = load("benchmark_widened")
    th = summary(p)
    assert th.capsize_speed is None and th.stable_range[1] is None
    cs = critical_speeds(p, "fast")
    assert cs.capsize is None and cs.capsize_theory is None
    assert cs.weave_theory == pytest.approx(th.weave_speed, abs=1e-12)
    assert abs(cs.weave - th.weave_speed) < 5e-3


def test_linearisation_names_follow_theory_with_four_real_roots() -> None:
    # The benchmark variant of tests/test_eigen.py whose two smallest real roots form the
    # weave: below its bifurcation (0.656 m/s) MuJoCo's four real eigenvalues must come
    # out in the theory's columns, not by size.
    p = load("benchmark").replace(
        mB=85.14, xB=0.28, mH=3.787, xH=0.765, IBxx=9.258, IHxx=0.057, IFyy=0.26,
        IRyy=0.116, mF=2.794, mR=1.51, w=1.161, c=0.073, **{"lambda": 0.288},
    )  # fmt: skip
    lin = linearise(Simulator(p, "fast"), 0.5)
    ref = linear_eigenvalues(p, lin.speed)[0]
    # Theory (linear.eigen): weave = the two smallest roots -2.77, -2.98 at 0.5 m/s.
    assert np.all(ref.imag == 0) and ref[0].real < 0 and ref[1].real < 0
    assert np.all(lin.eigenvalues.imag == 0)
    assert np.abs(lin.eigenvalues - ref).max() < 1e-3


def test_critical_speeds_skip_a_hurwitz_zero_of_two_real_roots() -> None:
    # tests/data/variant_real_r0.toml has R = 0 only where two real roots are s, -s: no
    # weave speed; its capsize speed (E = 0) is still found in the MuJoCo model.
    import warnings

    from whipple.linear.parameters import InertiaWarning
    from whipple.models.inertia import InertiaAdjustedWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        warnings.simplefilter("ignore", InertiaAdjustedWarning)
        p = load(ROOT / "tests" / "data" / "variant_real_r0.toml")
        cs = critical_speeds(p, "fast")
    assert cs.weave is None and cs.weave_theory is None
    from whipple.linear.polynomial import coefficients

    c = coefficients(p)
    assert cs.capsize_theory == pytest.approx(np.sqrt(-c.e0 / c.e2), rel=1e-12)  # E = 0
    assert abs(cs.capsize - cs.capsize_theory) < 5e-3
