"""Foxglove-native logs: frames match MuJoCo's bodies, every message validates against
Foxglove's published schemas, log times on a real clock with reproducible payloads, and
what the viewer loads at any time (the newest message of each topic) draws the whole
bicycle and the contact path up to that time, not past it."""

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
    EIGEN_TOPIC,
    SCENE_TOPICS,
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


@pytest.fixture(scope="module")
def exact_log_path(bench, tmp_path_factory) -> Path:
    """The same run by the exact model (whipple.nonlinear), logged by its engine."""
    from whipple.sim.engines import ExactEngine, record_run

    path = tmp_path_factory.mktemp("fox") / "exact.mcap"
    record_run(path, ExactEngine(bench), 4.0, 1.2, Perturbation.kick(0.5), record_rate=100.0)
    return path


@pytest.fixture(params=["mujoco", "exact"])
def any_log(request, log_path: Path, exact_log_path: Path) -> Path:
    """Every engine that writes MCAP: the same topics, the same 3D view."""
    return log_path if request.param == "mujoco" else exact_log_path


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
    assert counts[TF_TOPIC] == counts[STATE_TOPIC] == counts[fx.PATH_TAIL_TOPIC] == log.t.size
    # bodies and ghost once; the cumulative path with every block but the first (0.5 s
    # blocks: 3)
    assert counts[fx.BODIES_TOPIC] == counts[fx.GHOST_TOPIC] == 1
    assert counts[fx.PATH_TOPIC] == 3 - 1
    assert log.topics == {k: counts[k] for k in log.topics}


def test_schemas_are_the_published_ones() -> None:
    for name in ("FrameTransforms", "SceneUpdate"):
        doc = json.loads(fx.schema_bytes(name))
        assert doc["title"] == f"foxglove.{name}"
    with open(ROOT / "sim" / "schemas" / "README.md") as f:
        assert "MIT" in f.read()


def _scene(path: Path, topic: str) -> list[tuple[int, dict]]:
    return [(m.log_time, json.loads(m.data)) for _, c, m in _messages(path) if c.topic == topic]


def test_scene_has_bodies_ghost_and_paths(log_path: Path, bench) -> None:
    (t_bodies, bodies_msg), = _scene(log_path, fx.BODIES_TOPIC)  # fmt: skip
    start = read_log(log_path).metadata["run"]["start_time_ns"]
    assert t_bodies == start
    bodies = {e["id"]: e for e in bodies_msg["entities"]}
    assert set(bodies) == set(fx.FRAMES)
    assert bodies["rear_wheel"]["cylinders"][0]["size"]["x"] == pytest.approx(2 * bench["rR"])
    assert bodies["front_wheel"]["cylinders"][0]["size"]["x"] == pytest.approx(2 * bench["rF"])
    for e in bodies.values():
        assert e["frame_locked"] and e["frame_id"] == e["id"]
        assert e["lifetime"] == {"sec": 0, "nsec": 0}  # forever: one message serves the run
    (t_ghost, ghost_msg), = _scene(log_path, fx.GHOST_TOPIC)  # fmt: skip
    assert t_ghost == start
    ghost = ghost_msg["entities"][0]
    assert ghost["id"] == "linear_ghost" and ghost["frame_id"] == "world"
    path = ghost["lines"][0]["points"]
    assert path[0]["x"] == pytest.approx(0.0, abs=1e-6)
    assert path[-1]["x"] == pytest.approx(4.0 * 1.2, rel=1e-6)


def _newest(msgs: list[tuple[int, dict]], t_ns: int) -> dict | None:
    """What Foxglove loads after a seek to ``t_ns``: the newest message at or before it."""
    before = [m for lt, m in msgs if lt <= t_ns]
    return before[-1] if before else None


def _points(msg: dict | None, ident: str) -> np.ndarray:
    if msg is None:
        return np.zeros((0, 3))
    (e,) = [e for e in msg["entities"] if e["id"] == ident]
    return np.array([[p[k] for k in "xyz"] for p in e["lines"][0]["points"]])


def test_the_newest_messages_draw_everything_up_to_any_time(any_log: Path) -> None:
    """Seek anywhere (forwards, backwards, to a record or between two): the newest message
    of each topic holds the bodies, the ghost and the contact paths from the start to the
    current record, joined, ending at the bicycle's contact points and never past them."""
    log_path = any_log
    log = read_log(log_path)
    start = log.metadata["run"]["start_time_ns"]
    g = fx.BikeGeometry.from_values(log.metadata["run"]["parameters_used"])
    rear_c, front_c = fx.contact_paths(g, fx.poses(g, log.traces))
    stamps = [start + round(t * 1e9) for t in log.t]
    scenes = {t: _scene(log_path, t) for t in SCENE_TOPICS}
    tfs = [(m.log_time, json.loads(m.data)) for _, c, m in _messages(log_path)
           if c.topic == TF_TOPIC]  # fmt: skip
    picks = [len(stamps) - 1, 0, 1, 37, 49, 50, 51, 99, 100, 101, 60, 5]  # back and forth
    for i in picks:
        for t_ns in (stamps[i], stamps[i] + 3_000_000):  # on a record, and between two
            j = i  # the newest record at or before t_ns
            assert _newest(scenes[fx.BODIES_TOPIC], t_ns) is not None
            assert _newest(scenes[fx.GHOST_TOPIC], t_ns) is not None
            tf = _newest(tfs, t_ns)
            assert {x["child_frame_id"] for x in tf["transforms"]} == set(fx.TF_PARENTS)
            for name, contact in (("rear_contact", rear_c), ("front_contact", front_c)):
                history = _points(_newest(scenes[fx.PATH_TOPIC], t_ns), name + "_path")
                tail = _points(_newest(scenes[fx.PATH_TAIL_TOPIC], t_ns), name + "_tail")
                if len(history):
                    np.testing.assert_allclose(tail[0], history[-1], atol=1e-12)
                    drawn = np.vstack([history, tail[1:]])
                else:
                    drawn = tail
                np.testing.assert_allclose(drawn[0], contact[0], atol=2e-6)
                np.testing.assert_allclose(drawn[-1], contact[j], atol=2e-6)  # at the bicycle
                # every point drawn is a contact point of a record up to now, in order
                d = np.linalg.norm(drawn[:, None, :] - contact[None, : j + 1, :], axis=2)
                assert d.min(axis=1).max() < 2e-6
                assert np.all(np.diff(d.argmin(axis=1)) > 0)


def test_transforms_and_entities_carry_their_log_times(any_log: Path) -> None:
    assert set(read_log(any_log).topics) == {STATE_TOPIC, EIGEN_TOPIC, TF_TOPIC, *SCENE_TOPICS}
    for _, ch, m in _messages(any_log):
        if ch.topic == TF_TOPIC:
            stamps = [x["timestamp"] for x in json.loads(m.data)["transforms"]]
        elif ch.topic in SCENE_TOPICS:
            stamps = [e["timestamp"] for e in json.loads(m.data)["entities"]]
        else:
            continue
        assert stamps and all(s["sec"] * 10**9 + s["nsec"] == m.log_time for s in stamps)
        assert all(0 <= s["nsec"] < 10**9 for s in stamps)


def test_ground_frame_keeps_the_grid_under_the_bicycle(log_path: Path) -> None:
    log = read_log(log_path)
    for _, c, m in _messages(log_path):
        if c.topic != TF_TOPIC:
            continue
        by_child = {t["child_frame_id"]: t for t in json.loads(m.data)["transforms"]}
        ground, rear = by_child[fx.GROUND]["translation"], by_child["rear_frame"]["translation"]
        assert by_child[fx.GROUND]["parent_frame_id"] == "world"
        for k in "xy":
            assert ground[k] == round(ground[k])  # whole grid cells: the lines stay put
            assert abs(ground[k] - rear[k]) <= 0.5 * fx.GROUND_STEP
        assert ground["z"] == 0
    assert log.traces["x"][-1] > 4.0  # the bicycle left the first cells


def test_contact_paths_history_is_thinned() -> None:
    paths = fx.ContactPaths(points_per_block=25)
    rng = np.random.default_rng(0)
    sizes = []
    for b in range(200):
        pts = rng.normal(size=(100, 3))
        history, tails = paths.block(pts, pts, np.arange(100) + 100 * b)
        assert len(tails) == 100
        if history is not None:
            e = json.loads(history)["entities"][0]
            sizes.append(len(e["lines"][0]["points"]))
        assert max(len(json.loads(t)["entities"][0]["lines"][0]["points"]) for t in tails) <= 27
    assert max(sizes) == fx.MAX_HISTORY_POINTS  # 200 blocks of 25 points, thinned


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

    def unstamped(ms, start):
        # the Foxglove payloads carry their log times (checked and taken out here); all
        # else is the same in both runs
        def strip(x, log_time):
            if isinstance(x, dict):
                if "timestamp" in x:
                    ts = x.pop("timestamp")
                    assert ts["sec"] * 10**9 + ts["nsec"] == log_time
                return {k: strip(v, log_time) for k, v in x.items()}
            if isinstance(x, list):
                return [strip(v, log_time) for v in x]
            return x

        return [(c.topic, m.log_time - start, strip(json.loads(m.data), m.log_time))
                for _, c, m in ms]  # fmt: skip

    assert unstamped(msgs[0], runs[0]["start_time_ns"]) == unstamped(
        msgs[1], runs[1]["start_time_ns"]
    )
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
    assert three_d["followMode"] == "follow-position"  # the camera follows, level
    grid = three_d["layers"]["grid"]
    assert grid["layerId"] == "foxglove.Grid" and grid["frameId"] == fx.GROUND
    assert grid["size"] / grid["divisions"] == fx.GROUND_STEP
    assert set(three_d["topics"]) == {TF_TOPIC, *SCENE_TOPICS}
    assert all(v["visible"] for v in three_d["topics"].values())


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
