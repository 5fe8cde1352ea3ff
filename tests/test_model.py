"""The MJCF model: parameter round trip, generated files, inertia adjustments, contacts."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from whipple.linear.conventions import MEIJAARD_TO_MUJOCO
from whipple.linear.parameters import InertiaWarning, load
from whipple.models.generate import expected
from whipple.models.inertia import InertiaAdjustedWarning
from whipple.models.mjcf import build, build_mjcf, build_model
from whipple.models.profiles import PROFILES, get_profile
from whipple.sim.kinematics import quat_to_mat


def _body(m: mujoco.MjModel, name: str) -> int:
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)


def _world_inertial(m: mujoco.MjModel, name: str) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, mass centre and inertia (about it) in Meijaard axes from the compiled model."""
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    b = _body(m, name)
    rot = d.ximat[b].reshape(3, 3)  # principal axes in world (upright reference state)
    inertia_mj = rot @ np.diag(m.body_inertia[b]) @ rot.T
    r = MEIJAARD_TO_MUJOCO
    return float(m.body_mass[b]), r.T @ d.xipos[b], r.T @ inertia_mj @ r


@pytest.mark.parametrize("name", ["benchmark", "assignment"])
def test_round_trip(name: str) -> None:
    p = load(name)
    q = p.values
    m = build_model(p, "fast")
    assert m.nbody == 5 and m.nq == 10 and m.nv == 9

    def frame(b: str) -> np.ndarray:
        return np.array(
            [
                [q[f"I{b}xx"], 0.0, q[f"I{b}xz"]],
                [0.0, q[f"I{b}yy"], 0.0],
                [q[f"I{b}xz"], 0.0, q[f"I{b}zz"]],
            ]
        )

    expect = {
        "rear_frame": ("mB", [q["xB"], 0.0, q["zB"]], frame("B")),
        "front_frame": ("mH", [q["xH"], 0.0, q["zH"]], frame("H")),
        "rear_wheel": ("mR", [0.0, 0.0, -q["rR"]], np.diag([q["IRxx"], q["IRyy"], q["IRxx"]])),
        "front_wheel": ("mF", [q["w"], 0.0, -q["rF"]], np.diag([q["IFxx"], q["IFyy"], q["IFxx"]])),
    }
    for body, (mass_key, com, inertia) in expect.items():
        mass, xipos, full = _world_inertial(m, body)
        assert mass == pytest.approx(q[mass_key], rel=1e-15)
        np.testing.assert_allclose(xipos, com, atol=1e-15)
        np.testing.assert_allclose(full, inertia, atol=1e-13 * np.abs(inertia).max())
    # The product of inertia changes sign in MuJoCo axes.
    b = _body(m, "rear_frame")
    rq = quat_to_mat(m.body_iquat[b])
    i_mj = rq @ np.diag(m.body_inertia[b]) @ rq.T
    assert i_mj[0, 2] == pytest.approx(-q["IBxz"], rel=1e-12)
    # Steer axis: tilt lambda from the vertical, meeting the ground at w + c.
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "steer")
    axis, anchor = d.xaxis[j], d.xanchor[j]
    assert math.atan2(axis[0], -axis[2]) == pytest.approx(q["lambda"], abs=1e-15)
    s = -anchor[2] / axis[2]
    np.testing.assert_allclose(anchor + s * axis, [q["w"] + q["c"], 0.0, 0.0], atol=1e-15)
    # Wheel radii.
    for geom, key in (("rear_tyre", "rR"), ("front_tyre", "rF")):
        g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, geom)
        assert m.geom_size[g, 0] == q[key] and m.geom_size[g, 2] == q[key]
        assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_ELLIPSOID


def test_xml_settings() -> None:
    xml = build_mjcf(load("benchmark"), "accurate")
    assert '<compiler angle="radian"' in xml
    assert "balanceinertia" not in xml
    m = mujoco.MjModel.from_xml_string(xml)
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET
    assert m.opt.timestep == PROFILES["accurate"].timestep
    # Only the two tyre-ground pairs, point contacts (condim 3).
    assert m.npair == 2 and set(m.pair_dim) == {3}
    assert not m.geom_contype.any() and not m.geom_conaffinity.any()


def test_upright_contacts() -> None:
    m = build_model(load("benchmark"), "fast")
    d = mujoco.MjData(m)
    d.qpos[:] = [0, 0, 0.3, 1, 0, 0, 0, 0, 0, 0]
    mujoco.mj_forward(m, d)
    assert d.ncon == 2
    assert all(abs(d.contact[i].dist) < 1e-12 for i in range(d.ncon))
    np.testing.assert_allclose(sorted(d.contact.pos[:, 0]), [0.0, 1.02], atol=1e-12)


def test_generated_files_up_to_date() -> None:
    for path, text in expected().items():
        assert path.exists(), f"{path.name} missing: run python -m whipple.models.generate"
        assert path.read_text("utf-8") == text, (
            f"{path.name} stale: run python -m whipple.models.generate"
        )
        mujoco.MjModel.from_xml_path(str(path))


@pytest.mark.parametrize(("iyy", "target"), [(12.2, 12.0), (7.8, 8.0)])
def test_inertia_adjustment(iyy: float, target: float) -> None:
    # Benchmark rear frame: principal moments in the xz plane are 10 and 2 kg m^2, so the
    # pitch inertia must lie in [8, 12]; 12.2 and 7.8 break the triangle inequality by
    # ~1.6 % and 2 % (accepted by linear.parameters with a warning).
    with pytest.warns(InertiaWarning):
        p = load("benchmark").replace(IByy=iyy)
    with pytest.warns(InertiaAdjustedWarning, match="IByy"):
        built = build(p, "fast")
    (adj,) = built.adjustments
    assert adj.parameter == "IByy" and adj.original == iyy
    assert adj.adjusted == pytest.approx(target, rel=1e-8)
    assert built.values["IByy"] == adj.adjusted
    _, _, full = _world_inertial(built.model, "rear_frame")
    assert full[1, 1] == pytest.approx(adj.adjusted, rel=1e-12)
    # Lateral parameters untouched.
    for key in ("IBxx", "IBzz", "IBxz", "IHyy"):
        assert built.values[key] == p.values[key]


def test_no_adjustment_for_builtins() -> None:
    for name in ("benchmark", "assignment"):
        assert build(load(name), "fast").adjustments == []


def test_profile_errors() -> None:
    with pytest.raises(ValueError, match="profile"):
        get_profile("nope")
    with pytest.raises(ValueError, match="timeconst_friction"):
        get_profile(PROFILES["fast"].with_(timeconst_friction=1e-4))
