"""Foxglove-native logs: frames match MuJoCo's bodies, every message validates against
Foxglove's published schemas, log times on a real clock with reproducible payloads."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import mujoco
import numpy as np
import pytest
from mcap.reader import make_reader

from whipple.linear.parameters import load
from whipple.models.mjcf import build
from whipple.sim import foxglove as fx
from whipple.sim.kinematics import Geometry, observe
from whipple.sim.mcaplog import (
    SCENE_TOPIC,
    STATE_TOPIC,
    TF_TOPIC,
    read_log,
    record,
    recover,
)
from whipple.sim.state import Perturbation

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def bench():
    return load("benchmark")


@pytest.fixture(scope="module")
def log_path(bench, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("fox") / "run.mcap"
    record(path, bench, 4.0, 1.2, Perturbation.kick(0.5), profile="fast", record_rate=100.0)
    return path


def _messages(path: Path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        yield from reader.iter_messages(log_time_order=False)


def test_frames_are_the_mujoco_bodies(bench) -> None:
    """/tf poses computed from the logged state equal MuJoCo's body poses (xpos, xquat)."""
    built = build(bench, "fast")
    m = built.model
    d = mujoco.MjData(m)
    g = Geometry.from_model(m)
    fg = fx.BikeGeometry.from_values(built.values)
    rng = np.random.default_rng(3)
    ids = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in fx.FRAMES}
    for _ in range(5):
        # a consistent configuration: random lean, heading, steer, wheel angles; pitch and
        # height from MuJoCo's own state (the poses need not touch the ground exactly)
        qpos = m.key_qpos[0].copy() if m.nkey else np.zeros(m.nq)
        roll, yaw, pitch = rng.uniform(-0.4, 0.4, 3)
        half = [0.5 * a for a in (yaw, roll, pitch)]
        qz = np.array([np.cos(half[0]), 0, 0, np.sin(-half[0])])
        qx = np.array([np.cos(half[1]), np.sin(half[1]), 0, 0])
        qy = np.array([np.cos(half[2]), 0, np.sin(-half[2]), 0])
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, qz, qx)
        mujoco.mju_mulQuat(quat, quat.copy(), qy)
        f = g.qadr["rear_frame"]
        qpos[f : f + 3] = [rng.uniform(-2, 2), rng.uniform(-2, 2), 0.0]
        qpos[f + 3 : f + 7] = quat
        for name in ("steer", "rear_wheel", "front_wheel"):
            qpos[g.qadr[name]] = rng.uniform(-0.5, 0.5)
        # rear wheel centre above its contact point: put the contact on the ground
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        obs = observe(g, qpos[None, :], np.zeros((1, m.nv)), full=False)
        # the contact-point height is not a logged field: shift the body by it
        from whipple.sim.kinematics import contact_points

        rear, _ = contact_points(g, qpos[None, :])
        qpos[f + 2] -= rear[0, 2]
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        obs = observe(g, qpos[None, :], np.zeros((1, m.nv)), full=False)
        pose = fx.poses(fg, obs)
        for name in fx.FRAMES:
            pos, q = pose[name]
            np.testing.assert_allclose(pos[0], d.xpos[ids[name]], atol=1e-9, err_msg=name)
            xq = d.xquat[ids[name]]  # (w, x, y, z)
            mine = np.r_[q[0, 3], q[0, :3]]
            assert min(np.abs(mine - xq).max(), np.abs(mine + xq).max()) < 1e-9, name


def test_every_message_validates_against_its_published_schema(log_path: Path) -> None:
    validators = {}
    counts: dict[str, int] = {}
    for schema, channel, message in _messages(log_path):
        assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
        if schema.id not in validators:
            doc = json.loads(schema.data)
            jsonschema.Draft7Validator.check_schema(doc)
            validators[schema.id] = jsonschema.Draft7Validator(doc)
        validators[schema.id].validate(json.loads(message.data))
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
    log = read_log(log_path)
    assert counts[TF_TOPIC] == counts[STATE_TOPIC] == log.t.size
    # bodies, ghost, then one path update per block (0.5 s blocks: 3)
    assert counts[SCENE_TOPIC] == 2 + 3
    assert log.topics == {k: counts[k] for k in log.topics}


def test_schemas_are_the_published_ones() -> None:
    for name in ("FrameTransforms", "SceneUpdate"):
        doc = json.loads(fx.schema_bytes(name))
        assert doc["title"] == f"foxglove.{name}"
    with open(ROOT / "sim" / "schemas" / "README.md") as f:
        assert "MIT" in f.read()


def test_scene_has_bodies_ghost_and_paths(log_path: Path, bench) -> None:
    scenes = [json.loads(msg.data) for _, ch, msg in _messages(log_path) if ch.topic == SCENE_TOPIC]
    bodies = {e["id"]: e for e in scenes[0]["entities"]}
    assert set(bodies) == set(fx.FRAMES)
    assert bodies["rear_wheel"]["cylinders"][0]["size"]["x"] == pytest.approx(2 * bench["rR"])
    assert bodies["front_wheel"]["cylinders"][0]["size"]["x"] == pytest.approx(2 * bench["rF"])
    assert all(e["frame_locked"] and e["frame_id"] == e["id"] for e in bodies.values())
    ghost = scenes[1]["entities"][0]
    assert ghost["id"] == "linear_ghost" and ghost["frame_id"] == "world"
    path = ghost["lines"][0]["points"]
    assert path[0]["x"] == pytest.approx(0.0, abs=1e-6)
    assert path[-1]["x"] == pytest.approx(4.0 * 1.2, rel=1e-6)
    log = read_log(log_path)
    rear = [p for s in scenes[2:] for e in s["entities"] if e["id"].startswith("rear_contact")
            for p in e["lines"][0]["points"]]  # fmt: skip
    # the rear contact path follows the logged x, y (MuJoCo axes: y_mj = -y)
    assert rear[-1]["x"] == pytest.approx(log.traces["x"][-1], abs=1e-5)
    assert rear[-1]["y"] == pytest.approx(-log.traces["y"][-1], abs=1e-5)
    assert abs(rear[-1]["z"]) < 1e-3


def test_log_times_are_real_clock_payloads_reproducible(bench, tmp_path: Path) -> None:
    paths = [tmp_path / "a.mcap", tmp_path / "b.mcap"]
    for i, path in enumerate(paths):
        r = record(path, bench, 5.0, 0.6, Perturbation.kick(0.3), profile="fast",
                   record_rate=50.0)  # fmt: skip
        if i == 0:
            import time

            time.sleep(0.01)
    runs = [read_log(p).metadata["run"] for p in paths]
    assert runs[0]["start_time_ns"] != runs[1]["start_time_ns"]
    msgs = [list(_messages(p)) for p in paths]
    assert [(c.topic, m.data) for _, c, m in msgs[0]] == [(c.topic, m.data) for _, c, m in msgs[1]]
    for run, ms in zip(runs, msgs, strict=True):
        start = run["start_time_ns"]
        assert run["start_time"].startswith(str(np.datetime64(start, "ns"))[:19])
        last: dict[str, int] = {}
        for _, ch, m in ms:
            assert m.log_time == m.publish_time >= start
            assert m.log_time >= last.get(ch.topic, 0), ch.topic  # monotonic per channel
            last[ch.topic] = m.log_time
        states = [m for _, c, m in ms if c.topic == STATE_TOPIC]
        t = [json.loads(m.data)["t"] for m in states]
        assert [m.log_time - start for m in states] == [round(x * 1e9) for x in t]
    assert len(r.t) == len([1 for _, c, _ in msgs[0] if c.topic == STATE_TOPIC])


def test_recover_keeps_log_times_and_topics(log_path: Path, tmp_path: Path) -> None:
    out = tmp_path / "fixed.mcap"
    recover(log_path, out)
    a = {c.topic: [m.log_time for _, cc, m in _messages(log_path) if cc.topic == c.topic]
         for _, c, _ in _messages(log_path)}  # fmt: skip
    b = {c.topic: [m.log_time for _, cc, m in _messages(out) if cc.topic == c.topic]
         for _, c, _ in _messages(out)}  # fmt: skip
    assert set(a) == set(b)
    for topic in (STATE_TOPIC, TF_TOPIC):
        assert a[topic] == b[topic]
    log = read_log(out)
    assert log.verified and log.topics[TF_TOPIC] == log.t.size


def test_layout_file_names_the_topics() -> None:
    layout = json.loads((ROOT / "docs" / "foxglove_layout.json").read_text())
    text = json.dumps(layout)
    assert "3D!" in text and "Plot!" in text
    for path in ("/sim/state.roll", "/sim/state.steer"):
        assert path in text
    three_d = next(v for k, v in layout["configById"].items() if k.startswith("3D!"))
    assert three_d["followTf"] == "rear_frame"


def test_tf_tree_composes_to_the_world_poses(log_path: Path) -> None:
    """/tf holds the frames in world and the wheels in their frames; composed, they are
    the world poses of :func:`sim.foxglove.poses` (to the 9 digits written)."""
    log = read_log(log_path)
    g = fx.BikeGeometry.from_values(log.metadata["run"]["parameters_used"])
    pose = fx.poses(g, log.traces)
    tfs = [json.loads(m.data) for _, c, m in _messages(log_path) if c.topic == TF_TOPIC]
    for i in (0, len(tfs) // 2, len(tfs) - 1):
        by_child = {t["child_frame_id"]: t for t in tfs[i]["transforms"]}
        assert {k: v["parent_frame_id"] for k, v in by_child.items()} == fx.TF_PARENTS
        for wheel, frame in (("rear_wheel", "rear_frame"), ("front_wheel", "front_frame")):
            rf = by_child[frame]["rotation"]
            rw = by_child[wheel]["rotation"]
            q = fx._q_mul(np.array([[rf[k] for k in "xyzw"]]), np.array([[rw[k] for k in "xyzw"]]))[
                0
            ]
            want = pose[wheel][1][i]
            assert min(np.abs(q - want).max(), np.abs(q + want).max()) < 1e-8
            t = by_child[frame]["translation"]
            np.testing.assert_allclose([t[k] for k in "xyz"], pose[wheel][0][i], atol=1e-8)
