"""Offscreen rendering of the eigenmotions (task e) and ``whipple render``.

Frames are small (96x72 to 160x120) and clips short so that the file runs in seconds on
Mesa's software renderer. The GL tests skip with the installer hint where no offscreen
OpenGL exists; the failure path itself is tested in subprocesses with a broken
``MUJOCO_GL``.
"""

from __future__ import annotations

import ctypes.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.waiting import HANG_GUARD_S
from whipple.linear.parameters import load
from whipple.pictures import render as R
from whipple.pictures.modeshapes import complete_eigenmotion, mode_shape

SPEEDS = [0.0, 1.0, 2.0, 4.0, 5.0, 6.0, 7.0, 10.0]
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def bench():
    return load("benchmark")


@pytest.fixture(scope="module")
def model(bench):
    return R.build_render_model(bench)


@pytest.fixture(scope="module")
def renderer(model):
    try:
        R.check_gl()
    except R.RenderUnavailableError as exc:
        pytest.skip(str(exc))
    with R.OffscreenRenderer(model, 160, 120) as r:
        yield r


def _motion(bench, v, mode, fps=25.0):
    return complete_eigenmotion(bench, mode_shape(bench, v, mode), fps=fps)


# --- kinematic placement (MuJoCo, no GL) -------------------------------------------------


@pytest.mark.parametrize(("v", "mode"), [(4.0, "weave"), (6.0, "capsize"), (2.0, "castor")])
def test_qpos_reproduces_the_linear_motion(bench, model, v, mode):
    from whipple.sim.kinematics import Geometry, contact_points, observe

    m = _motion(bench, v, mode)
    q = R.eigenmotion_qpos(model, m)
    g = Geometry.from_model(model)
    obs = observe(g, q, np.zeros((len(m), model.nv)))
    for key, lin in (("roll", m.phi), ("steer", m.delta), ("yaw", m.psi)):
        np.testing.assert_allclose(obs[key], lin, atol=1e-12)
    rear, front = contact_points(g, q)
    np.testing.assert_allclose(rear[:, :2], np.stack([m.x, -m.y], -1), atol=1e-12)
    assert np.max(np.abs(front[:, 2])) < 1e-10  # pitch solved: front tyre on the ground
    assert np.max(np.abs(R.pitch_of(q))) < 3e-3  # second order in the angles


def test_follow_camera_moves_at_v(bench):
    m = _motion(bench, 7.0, "weave")
    view = R.View()
    la = R.follow_lookat(m, view)
    np.testing.assert_allclose(la[:, 0], 7.0 * m.t + view.ahead)
    assert np.all(la[:, 2] == view.height)
    # Sideways: part of the way after the bicycle from the middle of its lateral range.
    mid = 0.5 * (m.y.min() + m.y.max())
    np.testing.assert_allclose(-la[:, 1], mid + view.follow * (m.y - mid))
    fixed = R.follow_lookat(m, R.View(follow=0.0))
    assert np.ptp(fixed[:, 1]) == 0.0


# --- rendering -----------------------------------------------------------------------------


@pytest.mark.slow  # 4.8 s; test_bicycle_in_frame_at_every_speed renders in the default set
def test_frames_are_not_blank_and_repeatable(bench, model, renderer):
    m = _motion(bench, 5.0, "weave")
    idx = [0, len(m) // 2, len(m) - 1]
    a = R.render_eigenmotion(bench, m, idx, renderer=renderer)
    b = R.render_eigenmotion(bench, m, idx, renderer=renderer)
    assert a.shape == (3, 120, 160, 3) and a.dtype == np.uint8
    assert np.array_equal(a, b)
    for f in a:
        assert f.std() > 10.0
        assert len(np.unique(f.reshape(-1, 3), axis=0)) > 50
    # The ghost (linear prediction) is drawn: it changes the picture, in green.
    c = R.render_eigenmotion(bench, m, idx[:1], ghost=False, renderer=renderer)
    diff = np.any(a[0] != c[0], axis=-1)
    assert diff.mean() > 0.002
    assert np.mean(a[0][diff, 1].astype(float) - a[0][diff, 0]) > 10.0  # greener
    # A fresh renderer gives the same bytes.
    d = R.render_eigenmotion(bench, m, idx, size=(160, 120), model=model)
    assert np.array_equal(a, d)


def test_bicycle_in_frame_at_every_speed(bench, model, renderer):
    for v in SPEEDS:
        for mode in ("weave", "capsize", "castor"):
            m = _motion(bench, v, mode)
            q = R.eigenmotion_qpos(model, m)
            la = R.follow_lookat(m)
            for k in (0, len(m) - 1):
                mask = R.bicycle_mask(model, renderer.segment(q[k], la[k]))
                assert mask.mean() > 0.01, (v, mode, k)
                rows, cols = np.nonzero(mask)
                # Inside the frame with a margin: the whole bicycle is seen.
                assert rows.min() > 0 and rows.max() < mask.shape[0] - 1, (v, mode, k)
                assert cols.min() > 0 and cols.max() < mask.shape[1] - 1, (v, mode, k)


def test_camera_follows_the_bicycle(bench, model, renderer):
    m = _motion(bench, 10.0, "weave")
    q = R.eigenmotion_qpos(model, m)
    la = R.follow_lookat(m)
    assert m.x[-1] - m.x[0] > 5.0
    centres = []
    for k in (0, len(m) // 2, len(m) - 1):
        rows, cols = np.nonzero(R.bicycle_mask(model, renderer.segment(q[k], la[k])))
        centres.append((rows.mean(), cols.mean()))
    centres = np.array(centres)
    # Travelling more than 5 m, the bicycle stays within a few pixels of its place.
    assert np.max(np.ptp(centres, axis=0)) < 12.0
    # A fixed camera would lose it.
    fixed = R.bicycle_mask(model, renderer.segment(q[-1], la[0]))
    assert fixed.sum() < 0.2 * R.bicycle_mask(model, renderer.segment(q[-1], la[-1])).sum()


def test_movie_frame_count_and_size(bench, renderer, tmp_path):
    from PIL import Image

    m = _motion(bench, 10.0, "castor")
    frames = R.render_eigenmotion(bench, m, renderer=renderer)
    assert frames.shape == (len(m), 120, 160, 3)
    enc = R.write_movie(tmp_path / "castor.gif", frames, fps=25.0)
    assert enc == "Pillow"
    with Image.open(tmp_path / "castor.gif") as im:
        assert im.size == (160, 120)
        assert im.n_frames == len(m)
        assert im.info["duration"] == 40
    with pytest.raises(ValueError, match=r"^movie:"):
        R.write_movie(tmp_path / "x.avi", frames)


@pytest.mark.slow  # 17 CPU-s; frames, stills and movies are checked by the tests above
def test_render_command(tmp_path, renderer):
    from whipple.cli.render import main

    out = tmp_path / "out"
    args = ["--bike", "benchmark", "--speeds", "2,10", "--out", str(out), "--mode", "castor"]
    rc = main([*args, "--size", "96x72", "--stills", "2", "--movie"])
    assert rc == 0
    names = sorted(f.name for f in out.iterdir())
    assert names == sorted(
        [
            "contact_sheet.png",
            "eigenmotion_v02.00_castor.gif",
            "eigenmotion_v02.00_castor.png",
            "eigenmotion_v10.00_castor.gif",
            "eigenmotion_v10.00_castor.png",
            "modeshape_v02.00.png",
            "modeshape_v10.00.png",
            "modeshapes_vs_speed.png",
        ]
    )
    from PIL import Image

    with Image.open(out / "eigenmotion_v10.00_castor.gif") as im:
        assert im.size == (96, 72) and im.n_frames == len(_motion(load("benchmark"), 10, "castor"))


def test_render_parser_registers_on_whipple(capsys):
    import argparse

    from whipple.cli.render import add_render_parser, main

    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    add_render_parser(sub)
    args = parser.parse_args(["render", "--bike", "benchmark", "--speeds", "1", "--out", "x"])
    assert callable(args.func) and args.mode is None and not args.movie
    assert main(["--bike", "benchmark", "--speeds", "1", "--out", "x", "--size", "9x"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("whipple: size:")


# --- no usable OpenGL ------------------------------------------------------------------------


def _run(code: str, gl: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": gl}
    env.pop("PYOPENGL_PLATFORM", None)
    return subprocess.run(
        [sys.executable, "-c", code],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=HANG_GUARD_S,
    )


def test_no_gl_is_a_clear_error():
    code = (
        "from pictures.render import check_gl, RenderUnavailableError\n"
        "try:\n    check_gl()\nexcept RenderUnavailableError as e:\n    print(e)\n"
        "else:\n    print('rendered')\n"
    )
    res = _run(code, "invalid")
    assert res.returncode == 0, res.stderr
    line = res.stdout.strip()
    assert line.startswith("render: no usable OpenGL") and "MUJOCO_GL='invalid'" in line
    assert R.INSTALL_HINT in line and "\n" not in line


def _render_cli_stderr(tmp_path, gl: str) -> list[str]:
    """Run ``whipple render`` with ``MUJOCO_GL=gl`` in a subprocess; expect exit 2."""
    code = (
        "import sys\nfrom whipple.cli.render import main\n"
        f"sys.exit(main(['--bike', 'benchmark', '--speeds', '1', '--out', {str(tmp_path)!r}]))\n"
    )
    res = _run(code, gl)
    assert res.returncode == 2
    return res.stderr.strip().splitlines()


def test_no_gl_cli_exits_2_with_one_line(tmp_path):
    err = _render_cli_stderr(tmp_path, "invalid")
    assert len(err) == 1 and err[0].startswith("whipple: render: no usable OpenGL")
    assert R.INSTALL_HINT in err[0]


def test_refused_render_creates_no_folder(tmp_path):
    """Issue 26 item 9: no OpenGL is refused (exit 2) before ``--out`` is created."""
    code = (
        "import sys\nfrom whipple.cli.render import main\n"
        f"sys.exit(main(['--bike', 'benchmark', '--speeds', '1', '--out', "
        f"{str(tmp_path / 'new')!r}]))\n"
    )
    assert _run(code, "invalid").returncode == 2
    assert not (tmp_path / "new").exists()


@pytest.mark.skipif(ctypes.util.find_library("OSMesa") is not None, reason="OSMesa installed")
def test_missing_osmesa_is_a_clear_error():
    code = (
        "from pictures.render import check_gl, RenderUnavailableError\n"
        "try:\n    check_gl()\nexcept RenderUnavailableError as e:\n    print(e)\n"
    )
    res = _run(code, "osmesa")
    assert res.returncode == 0, res.stderr
    assert R.INSTALL_HINT in res.stdout
    assert res.stderr == ""  # the half-made OSMesa context is collected quietly


@pytest.mark.skipif(ctypes.util.find_library("OSMesa") is not None, reason="OSMesa installed")
def test_missing_osmesa_cli_exits_2_with_one_line(tmp_path):
    err = _render_cli_stderr(tmp_path, "osmesa")
    assert len(err) == 1 and err[0].startswith("whipple: render: no usable OpenGL"), err


def test_overlay_geoms_do_not_inherit_scene_memory(bench, model, renderer):
    """Fields that ``mjv_initGeom`` leaves alone are set for every overlay geom.

    Left to the scene's memory, ``transparent`` and ``camdist`` of the ghost changed the
    blending of a few pixels in about one frame of a hundred.
    """
    m = _motion(bench, 5.0, "weave")
    q = R.eigenmotion_qpos(model, m)
    prims = R.overlay_primitives(bench, m, q, model, 0)
    renderer._update(q[0], R.follow_lookat(m)[0], R.View())
    scn = renderer._scene
    n0 = scn.ngeom
    for i in range(n0, n0 + len(prims)):  # garbage where the overlay will go
        g = scn.geoms[i]
        g.transparent, g.camdist, g.objid, g.segid = 7, -5.0, 99, 99
    renderer._add(prims)
    cam = 0.5 * (np.asarray(scn.camera[0].pos) + np.asarray(scn.camera[1].pos))
    for prim, i in zip(prims, range(n0, scn.ngeom), strict=True):
        g = scn.geoms[i]
        assert g.transparent == int(prim.rgba[3] < 1.0)
        assert g.camdist == pytest.approx(np.linalg.norm(np.asarray(g.pos) - cam), rel=1e-6)
        assert g.objid == -1 and g.segid == -1


# --- the drawn bicycle, strobe and trail -------------------------------------------------------


def test_render_copy_adds_only_visual_geoms(bench, model):
    """Frame, fork and wheels are drawn by geoms without contact or mass; bodies, joints,
    inertias and tyres are those of the physics model."""
    import mujoco

    from whipple.models.mjcf import build_model
    from whipple.sim.kinematics import Geometry

    phys = build_model(bench, "fast")
    assert model.nbody == phys.nbody and model.njnt == phys.njnt and model.nq == phys.nq
    np.testing.assert_array_equal(model.body_mass, phys.body_mass)
    np.testing.assert_array_equal(model.body_inertia, phys.body_inertia)
    np.testing.assert_array_equal(model.body_ipos, phys.body_ipos)
    g0, g1 = Geometry.from_model(phys), Geometry.from_model(model)
    assert g0.r_rear == g1.r_rear and g0.r_front == g1.r_front
    added = model.geom_group == R.VISUAL_GROUP
    assert added.sum() > 50  # tubes, fork blades, tyre and rim rings, spokes
    assert np.all(model.geom_contype[added] == 0) and np.all(model.geom_conaffinity[added] == 0)
    for name in ("head_tube", "top_tube", "down_tube", "bar"):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name) >= 0
    # the tyres keep their contact pairs with the ground (and are hidden from view)
    tyre = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "rear_tyre")
    assert model.geom_group[tyre] == R.HIDDEN_GROUP
    assert model.npair == phys.npair == 2


def test_strobe_poses_are_carried_forward(bench, model):
    m = _motion(bench, 5.0, "weave")
    q = R.eigenmotion_qpos(model, m)
    k = len(m) - 1
    back = R.strobe_indices(len(m), k)
    assert len(back) == len(R.STROBE_ALPHA) and back == sorted(back, reverse=True)
    assert back[0] < k and back[-1] <= k / 4  # spread over the motion so far
    moved = R.carried_forward(model, m, q[back], back, k)
    np.testing.assert_allclose(moved[:, 0], q[back, 0] + 5.0 * (m.t[k] - m.t[back]))
    np.testing.assert_array_equal(moved[:, 1:], q[back, 1:])  # lean, drift, steer kept
    assert R.strobe_indices(len(m), 0) == []


@pytest.mark.slow  # 4.0 s; strobe_indices is tested in the default set
def test_strobe_changes_the_still(bench, model, renderer):
    m = _motion(bench, 4.0, "capsize")
    k = [len(m) - 1]
    plain = R.render_eigenmotion(bench, m, k, renderer=renderer, strobe=0, ghost=False)
    strobe = R.render_eigenmotion(bench, m, k, renderer=renderer, ghost=False)
    assert np.any(plain[0] != strobe[0], axis=-1).mean() > 0.005
    # movies (the whole clip) have no strobe by default
    c = _motion(bench, 10.0, "castor")
    clip = R.render_eigenmotion(bench, c, None, renderer=renderer, ghost=False, text=False)
    last = [len(c) - 1]
    still = R.render_eigenmotion(
        bench, c, last, renderer=renderer, strobe=0, ghost=False, text=False
    )
    np.testing.assert_array_equal(clip[-1], still[0])
    assert not np.array_equal(
        clip[-1],
        R.render_eigenmotion(bench, c, last, renderer=renderer, ghost=False, text=False)[0],
    )


# --- the contact sheet (issue 26 item 20: "the 24 stills still look alike") ------------


@pytest.mark.parametrize("v", SPEEDS)
def test_sheet_motion_is_large_and_at_its_largest_deflection(bench, v):
    # Each mode drawn with lean or steer of tens of degrees (pictures.render.SHEET_MAX_ANGLE:
    # 0.35 rad = 20.05 deg for the weave, 0.5 rad = 28.65 deg otherwise), the still at the
    # sample of the largest max(|phi|, |delta|). Before the sheet had its own motion, the
    # capsize leaned 2-3 deg at 5-10 m/s (MODE_MAX_ANGLE and the 1.5 m drift bound).
    for mode in ("weave", "capsize", "castor"):
        m = R.sheet_motion(bench, v, mode)
        big = np.maximum(np.abs(m.phi), np.abs(m.delta))
        k, back = R.sheet_frames(m)
        assert big[k] == big.max()
        assert len(back) == len(R.STROBE_ALPHA) and k not in back
        assert np.max(np.abs(m.psi)) <= R.SHEET_MAX_YAW + 1e-12
        assert np.max(np.abs(m.y)) <= R.SHEET_MAX_LATERAL + 1e-12
        # Measured: weave 20.05 deg (its larger angle) at every speed; capsize lean 28.65
        # deg except 24.55 at 5 and 26.46 at 6 m/s (the 0.6 rad yaw bound); castor steer
        # 28.65 deg.
        want = {
            "weave": (big, 20.0),
            "capsize": (np.abs(m.phi), 24.5),
            "castor": (np.abs(m.delta), 28.6),
        }
        angle, lo = want[mode]
        assert np.degrees(angle.max()) >= lo, (mode, np.degrees(angle.max()))


@pytest.mark.parametrize(
    "v",
    [0.0, pytest.param(4.0, marks=pytest.mark.slow)],  # 4 CPU-s each, 12 s wall at load 10
)
def test_sheet_stills_of_the_modes_differ(bench, renderer, v):
    # Mean absolute difference per pixel and channel (0-255) between the stills of two
    # modes at one speed, 160x120 frames on Mesa llvmpipe. Measured with the old sheet
    # (mid-clip frame, one camera for all): 2.1 (weave-castor), 6.7 and 7.3 at 0 m/s;
    # 22.2, 27.7, 29.1 at 4 m/s. With a camera, instant and amplitude per mode: 28.8-47.2
    # at 0 m/s, 41.6-50.4 at 4 m/s (28.8-52.8 over 0, 2, 4, 6 and 10 m/s).
    import itertools

    still = {
        mode: R.render_sheet_still(bench, R.sheet_motion(bench, v, mode), renderer)
        for mode in ("weave", "capsize", "castor")
    }
    for a, b in itertools.combinations(still, 2):
        diff = np.abs(still[a][0].astype(float) - still[b][0].astype(float)).mean()
        assert diff > 25.0, (v, a, b, diff)
    assert still["castor"][1]["view"] == "from above"
    assert still["capsize"][1]["view"] == "from behind"
    assert still["castor"][1]["steer_deg"] == pytest.approx(28.648, abs=1e-3)
