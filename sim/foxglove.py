"""Foxglove messages for a rollout log: the bicycle's frames, its bodies, paths and ghost.

Builds the payloads of the Foxglove-native topics that :class:`sim.mcaplog.LogWriter`
adds to every log (and :mod:`sim.live` serves), JSON-encoded against Foxglove's published
JSON schemas (vendored in ``sim/schemas/``, see ``sim/schemas/README.md``).

The design follows how Foxglove reads a file: when it opens a log, when a panel
subscribes and after every seek (backwards too) it clears the 3D scene and loads, for each
topic, **only the newest message at or before the current time**; then, while playing,
every message in time order. So each topic's newest message must hold all that topic
draws at that time, and nothing of the future:

``/tf`` (``foxglove.FrameTransforms``, one message per record)
    Poses of the frames ``rear_frame`` and ``front_frame`` relative to ``world``, of
    ``rear_wheel`` and ``front_wheel`` relative to their frames (MuJoCo's body tree;
    :data:`TF_PARENTS`), and of ``ground`` (``world`` moved by whole metres to under the
    bicycle: the layout's grid is attached to it). Every transform is stamped with its
    record's log time (the viewer files transforms under their ``timestamp``). All in
    **MuJoCo's axes** (x forward, y left, z up: right-handed and z-up, as Foxglove
    expects; :mod:`linear.conventions`), so a Meijaard lateral position ``y`` appears as
    ``-y`` and a yaw ``psi`` as a rotation ``-psi`` about ``z``. The frames are the
    bodies of the MJCF model (:mod:`models.mjcf`): ``rear_frame`` has its origin at the
    rear wheel centre and the orientation ``Rz(-yaw) Rx(roll) Ry(-pitch)``;
    ``front_frame`` turns about the steer axis by ``steer`` and has its origin at the
    front wheel centre; the wheels share their parents' origins and turn by
    ``rear_wheel`` / ``front_wheel`` about their axles. Computed from the ``/sim/state``
    record and the geometry (``w``, ``c``, ``lambda``, ``rR``, ``rF``), vectorised.
``/bicycle`` (``foxglove.SceneUpdate``, one message at ``t = 0``)
    The bodies, drawn as the MJCF model draws them (wheels as cylinders of radius ``rR``
    / ``rF``, the frame tubes, fork and handlebar as lines, mass centres as spheres),
    each entity attached to its frame with ``frame_locked`` and lifetime 0 (forever): the
    one message is the newest of its topic at every time of the run, and the viewer
    draws it at the frames' poses of the current time.
``/linear/ghost`` (``foxglove.SceneUpdate``, one message at ``t = 0``)
    The linear prediction's *ghost* for the whole run: the rear contact path and a lean
    marker of the linear model (:func:`linear.statespace.eigenmotion_matrix`, integrated
    with exact ``expm`` steps from the first record's state), as lines in ``world``. A
    prediction, so drawn whole from the start.
``/contact_path`` and ``/contact_path/tail`` (``foxglove.SceneUpdate``)
    The rear and front contact paths drawn from the start up to the current record and
    not past it (:class:`ContactPaths`): ``/contact_path`` is cumulative, one message per
    block holding the whole path to the previous block's end; ``/contact_path/tail`` has
    one message per record, the path from there to the record. Each message replaces the
    previous one of its topic (same entity ids, lifetime 0).

Scene entities are stamped with their message's log time. Payloads hold the log times
(``run.start_time_ns`` plus the simulated time) and nothing else of the wall clock, so
two runs of the same inputs write the same messages but for those stamps.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

__all__ = [
    "TF_TOPIC",
    "BODIES_TOPIC",
    "GHOST_TOPIC",
    "PATH_TOPIC",
    "PATH_TAIL_TOPIC",
    "SCENE_TOPICS",
    "FRAMES",
    "GROUND",
    "GROUND_STEP",
    "TF_PARENTS",
    "MAX_HISTORY_POINTS",
    "BikeGeometry",
    "ContactPaths",
    "schema_bytes",
    "poses",
    "contact_paths",
    "transforms_payloads",
    "scene_bodies",
    "scene_ghost",
    "path_payload",
    "point_strings",
    "linear_ghost",
]

TF_TOPIC = "/tf"
BODIES_TOPIC = "/bicycle"
GHOST_TOPIC = "/linear/ghost"
PATH_TOPIC = "/contact_path"
PATH_TAIL_TOPIC = "/contact_path/tail"
#: The ``foxglove.SceneUpdate`` topics, in the order the writer registers them.
SCENE_TOPICS = (BODIES_TOPIC, GHOST_TOPIC, PATH_TOPIC, PATH_TAIL_TOPIC)
WORLD = "world"
FRAMES = ("rear_frame", "rear_wheel", "front_frame", "front_wheel")
#: The frame the layout's grid is attached to: ``world`` moved by whole multiples of
#: :data:`GROUND_STEP` (m, the grid's spacing) to under the rear wheel centre, so the
#: grid's lines stay where they are on the ground while the grid follows the bicycle.
GROUND = "ground"
GROUND_STEP = 1.0
#: Most points of each path in one ``/contact_path`` message (evenly thinned beyond).
MAX_HISTORY_POINTS = 2000

_SCHEMA_DIR = Path(__file__).with_name("schemas")


@cache
def schema_bytes(name: str) -> bytes:
    """The published JSON schema ``foxglove.<name>``, whitespace removed.

    The same JSON document as the vendored file (``sim/schemas/<name>.json``), written
    without its indentation: half the bytes (the schemas are most of a short log: each
    is written twice, in the data section and in the summary).
    """
    doc = json.loads((_SCHEMA_DIR / f"{name}.json").read_text(encoding="utf-8"))
    return json.dumps(doc, separators=(",", ":"), ensure_ascii=False).encode()


def _mj(v) -> np.ndarray:
    """Meijaard axes (x forward, y right, z down) to MuJoCo's (x forward, y left, z up)."""
    v = np.asarray(v, dtype=float)
    return v * np.array([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class BikeGeometry:
    """What the drawing needs of a bicycle, in MuJoCo axes (m), as :mod:`models.mjcf`.

    ``front_pos``: front wheel centre minus rear wheel centre (upright); ``anchor``:
    point of the steer axis nearest the front wheel centre, relative to it; ``axis``:
    unit steer axis pointing down; ``b_com``/``h_com``: mass centres of the rear frame
    (from the rear wheel centre) and front frame (from the front wheel centre);
    ``head_top``/``head_low``: ends of the drawn fork (front frame) and frame tube (rear
    frame).

    Attributes
    ----------
    rR, rF : float
        Rear and front wheel radii (m).
    front_pos : ndarray, shape (3,)
        Front wheel centre minus rear wheel centre, upright (m).
    anchor : ndarray, shape (3,)
        Point of the steer axis nearest the front wheel centre, relative to it (m).
    axis : ndarray, shape (3,)
        Unit steer axis, pointing down.
    b_com, h_com : ndarray, shape (3,)
        Mass centres of the rear frame (from the rear wheel centre) and of the front frame (from the
        front wheel centre) (m).
    head_top, head_low : ndarray, shape (3,)
        Ends of the drawn fork and frame tube (m).
    """

    rR: float
    rF: float
    front_pos: np.ndarray
    anchor: np.ndarray
    axis: np.ndarray
    b_com: np.ndarray
    h_com: np.ndarray
    head_top: np.ndarray
    head_low: np.ndarray

    @classmethod
    def from_values(cls, q: Mapping[str, float]) -> BikeGeometry:
        """From a parameter mapping (``w``, ``c``, ``lambda``, ``rR``, ``rF``, ``xB``...).

        Parameters
        ----------
        q : mapping of str to float
            Benchmark parameters (SI).
        """
        w, c, lam, rR, rF = (float(q[k]) for k in ("w", "c", "lambda", "rR", "rF"))
        rear_centre = _mj([0.0, 0.0, -rR])
        front_centre = _mj([w, 0.0, -rF])
        axis = _mj([np.sin(lam), 0.0, np.cos(lam)])
        rel = _mj([w + c, 0.0, 0.0]) - front_centre
        anchor = rel - (rel @ axis) * axis
        return cls(
            rR=rR,
            rF=rF,
            front_pos=front_centre - rear_centre,
            anchor=anchor,
            axis=axis,
            b_com=_mj([float(q.get("xB", 0.0)), 0.0, float(q.get("zB", -rR))]) - rear_centre,
            h_com=_mj([float(q.get("xH", w)), 0.0, float(q.get("zH", -rF))]) - front_centre,
            head_top=anchor - 0.25 * axis,
            head_low=front_centre + anchor + 0.05 * axis - rear_centre,
        )


# Quaternions as (N, 4) arrays (x, y, z, w), Foxglove's order.
def _q_axis(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    h = 0.5 * np.asarray(angle, dtype=float)
    s = np.sin(h)[:, None]
    return np.concatenate([s * np.asarray(axis, dtype=float)[None, :], np.cos(h)[:, None]], 1)


def _q_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a.T
    bx, by, bz, bw = b.T
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        1,
    )


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # np.cross is slow on (N, 3) arrays of a block's size
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], 1)


def _q_rot(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` ((3,) or (N, 3)) by quaternions ``q`` (N, 4)."""
    u, w = q[:, :3], q[:, 3:4]
    v = np.broadcast_to(np.asarray(v, dtype=float), u.shape)
    t = 2.0 * _cross(u, v)
    return v + w * t + _cross(u, t)


_EX, _EY, _EZ = np.eye(3)


def poses(g: BikeGeometry, traces: Mapping[str, np.ndarray]) -> dict[str, tuple]:
    """World poses ``(position (N, 3), quaternion (N, 4))`` of :data:`FRAMES` per record.

    Parameters
    ----------
    g : BikeGeometry
        The bicycle's drawing geometry.
    traces : mapping of str to ndarray
        The run's traces (units in :data:`sim.rollout.TRACE_UNITS`).
    """
    roll = np.asarray(traces["roll"], dtype=float)
    yaw_mj = -np.asarray(traces["yaw"], dtype=float)
    q_yr = _q_mul(_q_axis(_EZ, yaw_mj), _q_axis(_EX, roll))
    q_b = _q_mul(q_yr, _q_axis(_EY, -np.asarray(traces["pitch"], dtype=float)))
    contact = np.stack(
        [np.asarray(traces["x"], float), -np.asarray(traces["y"], float), np.zeros_like(roll)], 1
    )
    c = contact + g.rR * _q_rot(q_yr, _EZ)
    q_h = _q_mul(q_b, _q_axis(g.axis, np.asarray(traces["steer"], dtype=float)))
    o_h = c + _q_rot(q_b, g.front_pos + g.anchor) - _q_rot(q_h, g.anchor)
    # MuJoCo's wheel hinges turn about +y_mujoco = -y_meijaard (sim.kinematics.observe).
    q_rw = _q_mul(q_b, _q_axis(_EY, -np.asarray(traces["rear_wheel"], dtype=float)))
    q_fw = _q_mul(q_h, _q_axis(_EY, -np.asarray(traces["front_wheel"], dtype=float)))
    return {
        "rear_frame": (c, q_b),
        "rear_wheel": (c, q_rw),
        "front_frame": (o_h, q_h),
        "front_wheel": (o_h, q_fw),
    }


def contact_paths(g: BikeGeometry, pose: Mapping[str, tuple]) -> tuple[np.ndarray, np.ndarray]:
    """Knife-edge contact points (N, 3) of the rear and front wheels in ``world``.

    Parameters
    ----------
    g : BikeGeometry
        The bicycle's drawing geometry.
    pose : mapping of str to tuple
        World poses from :func:`poses`.
    """
    out = []
    for frame, radius in (("rear_frame", g.rR), ("front_frame", g.rF)):
        centre, q = pose[frame]
        n = _q_rot(q, _EY)
        down = -_EZ[None, :] + n[:, 2:3] * n
        down /= np.linalg.norm(down, axis=1, keepdims=True)
        out.append(centre + radius * down)
    return out[0], out[1]


_STAMP = '"timestamp": {"sec": %%d, "nsec": %%d}, '
_TF_MOVING = (
    "{" + _STAMP + '"parent_frame_id": "world", "child_frame_id": "%s", '
    '"translation": {"x": %%.9g, "y": %%.9g, "z": %%.9g}, '
    '"rotation": {"x": %%.9g, "y": %%.9g, "z": %%.9g, "w": %%.9g}}'
)
_TF_WHEEL = (
    "{" + _STAMP + '"parent_frame_id": "%s", "child_frame_id": "%s", '
    '"translation": {"x": 0, "y": 0, "z": 0}, '
    '"rotation": {"x": 0, "y": %%.9g, "z": 0, "w": %%.9g}}'
)
_TF_GROUND = (
    "{" + _STAMP + '"parent_frame_id": "world", "child_frame_id": "ground", '
    '"translation": {"x": %%.0f, "y": %%.0f, "z": 0}, '
    '"rotation": {"x": 0, "y": 0, "z": 0, "w": 1}}'
)
#: ``/tf``: the two frames relative to ``world``, each wheel relative to its frame (a
#: turn about the axle, ``y``), as MuJoCo's body tree; and ``ground``: ``world`` moved by
#: whole metres (:data:`GROUND_STEP`) to under the rear contact point, for a grid that
#: stays under the bicycle yet looks fixed to the ground.
TF_PARENTS = {
    "rear_frame": WORLD,
    "rear_wheel": "rear_frame",
    "front_frame": WORLD,
    "front_wheel": "front_frame",
    GROUND: WORLD,
}
_TF_TEMPLATE = (
    '{"transforms": ['
    + ", ".join(
        [
            _TF_MOVING % "rear_frame",
            _TF_WHEEL % ("rear_frame", "rear_wheel"),
            _TF_MOVING % "front_frame",
            _TF_WHEEL % ("front_frame", "front_wheel"),
            _TF_GROUND % (),
        ]
    )
    + "]}"
)


def _sec_nsec(stamps_ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    return stamps // 10**9, stamps % 10**9


def transforms_payloads(
    pose: Mapping[str, tuple], traces: Mapping[str, np.ndarray], stamps_ns: np.ndarray
) -> list[bytes]:
    """One ``foxglove.FrameTransforms`` JSON payload per record (finite values).

    ``rear_frame`` and ``front_frame`` relative to ``world`` (poses from :func:`poses`),
    the wheels relative to their frames (the wheel angle about the axle), ``ground``
    relative to ``world`` (the rear contact rounded to :data:`GROUND_STEP`). Every
    transform carries its record's log time ``stamps_ns`` (ns since the epoch) as its
    ``timestamp``: the viewer files a transform under its timestamp, not its log time.
    Numbers to 9 significant digits (``%.9g``: 0.1 um at 1 km; three times faster to
    format than the 17 digits of ``/sim/state``, which stays exact).

    Parameters
    ----------
    pose : mapping of str to tuple
        World poses from :func:`poses` (m, quaternions).
    traces : mapping of str to ndarray
        The run's traces (units in :data:`sim.rollout.TRACE_UNITS`).
    stamps_ns : ndarray of int
        Log time of each record (ns since the epoch).
    """
    half_r = -0.5 * np.asarray(traces["rear_wheel"], dtype=float)
    half_f = -0.5 * np.asarray(traces["front_wheel"], dtype=float)
    sec, nsec = (a.astype(float)[:, None] for a in _sec_nsec(stamps_ns))
    stamp = np.concatenate([sec, nsec], axis=1)
    ground = GROUND_STEP * np.round(pose["rear_frame"][0][:, :2] / GROUND_STEP)
    cols = np.concatenate(
        [
            stamp,
            *pose["rear_frame"],
            stamp,
            np.stack([np.sin(half_r), np.cos(half_r)], 1),
            stamp,
            *pose["front_frame"],
            stamp,
            np.stack([np.sin(half_f), np.cos(half_f)], 1),
            stamp,
            ground + 0.0,  # no "-0"
        ],
        axis=1,
    )
    template = _TF_TEMPLATE
    return [(template % tuple(row)).encode() for row in cols.tolist()]


def _v(x) -> dict:
    x = np.asarray(x, dtype=float)
    return {"x": float(x[0]), "y": float(x[1]), "z": float(x[2])}


def _pose(position=(0.0, 0.0, 0.0), orientation=(0.0, 0.0, 0.0, 1.0)) -> dict:
    return {
        "position": _v(position),
        "orientation": dict(zip("xyzw", map(float, orientation), strict=True)),
    }


def _color(r, g, b, a=1.0) -> dict:
    return {"r": r, "g": g, "b": b, "a": a}


def _line(points, color: dict, thickness: float = 0.02) -> dict:
    pts = np.round(np.asarray(points, dtype=float), 6)
    return {
        "type": 0,
        "pose": _pose(),
        "thickness": thickness,
        "scale_invariant": False,
        "points": [{"x": p[0], "y": p[1], "z": p[2]} for p in pts.tolist()],
        "color": color,
    }


def _stamp(t_ns: int) -> dict:
    return {"sec": int(t_ns) // 10**9, "nsec": int(t_ns) % 10**9}


def _entity(frame: str, ident: str, t_ns: int, **primitives) -> dict:
    """A SceneEntity that lives until replaced (lifetime 0), attached to ``frame``."""
    return {
        "timestamp": _stamp(t_ns),
        "frame_id": frame,
        "id": ident,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": True,
        "metadata": [],
        **primitives,
    }


def _encode(msg: dict) -> bytes:
    return json.dumps(msg, separators=(",", ":"), sort_keys=True).encode()


# The wheel cylinders' flat faces are perpendicular to their z: turn z onto the axle (y).
_WHEEL_Q = (-np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5))


def scene_bodies(g: BikeGeometry, t_ns: int = 0) -> bytes:
    """``foxglove.SceneUpdate`` of :data:`BODIES_TOPIC`: the four bodies, each attached to
    its frame (``frame_locked``: drawn at the frame's pose at the viewer's current time),
    stamped ``t_ns`` (the log time of the run's start, ns since the epoch).

    Parameters
    ----------
    g : BikeGeometry
        The bicycle's drawing geometry (m).
    t_ns : int
        Log time of the run's start (ns since the epoch).
    """
    tyre = _color(0.15, 0.15, 0.15, 0.9)
    frame = _color(0.8, 0.3, 0.2)
    fork = _color(0.2, 0.4, 0.8)

    def wheel(r: float, name: str) -> dict:
        return _entity(
            name,
            name,
            t_ns,
            cylinders=[
                {
                    "pose": _pose(orientation=_WHEEL_Q),
                    "size": {"x": 2 * r, "y": 2 * r, "z": 0.024},
                    "bottom_scale": 1.0,
                    "top_scale": 1.0,
                    "color": tyre,
                }
            ],
            lines=[_line([[0, 0, -0.95 * r], [0, 0, 0.95 * r]], _color(0.7, 0.7, 0.7), 0.012)],
        )

    def ball(centre, d: float, color: dict) -> dict:
        return {"pose": _pose(centre), "size": {"x": d, "y": d, "z": d}, "color": color}

    side = np.array([0.0, 0.25, 0.0])
    bar_l, bar_r = g.head_top + side, g.head_top - side
    return _encode(
        {
            "deletions": [],
            "entities": [
                _entity(
                    "rear_frame",
                    "rear_frame",
                    t_ns,
                    lines=[
                        _line([[0, 0, 0], g.head_low], frame, 0.03),
                        _line([[0, 0, 0], g.b_com], frame, 0.03),
                    ],
                    spheres=[ball(g.b_com, 0.1, frame)],
                ),
                wheel(g.rR, "rear_wheel"),
                _entity(
                    "front_frame",
                    "front_frame",
                    t_ns,
                    lines=[
                        _line([[0, 0, 0], g.head_top], fork, 0.03),
                        _line([bar_l, bar_r], fork, 0.024),
                    ],
                    spheres=[ball(g.h_com, 0.06, fork)],
                ),
                wheel(g.rF, "front_wheel"),
            ],
        }
    )


def linear_ghost(
    values: Mapping[str, float], speed: float, start: Mapping[str, float], duration: float,
    n: int = 200,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The linear model's rear contact path and lean from the same start (MuJoCo axes).

    Integrates :func:`linear.statespace.eigenmotion_matrix` exactly (one ``expm`` step
    repeated) from ``[roll, steer, roll_rate, steer_rate, yaw, y]`` of ``start``, with
    ``x = x0 + v t``. Returns the contact path and the point ``1 m`` up the leaning
    rear frame above it, both ``(n, 3)``.

    Parameters
    ----------
    values : mapping of str to float
        Benchmark parameters (SI).
    speed : float
        Forward speed (m/s).
    start : mapping of str to float
        Start state: ``roll``, ``steer`` (rad), ``roll_rate``, ``steer_rate`` (rad/s), ``yaw``
        (rad), ``y`` (m).
    duration : float
        Time span (s).
    n : int
        Number of points.
    """
    from scipy.linalg import expm

    from whipple.linear.statespace import eigenmotion_matrix

    a = eigenmotion_matrix(dict(values), float(speed))
    z = np.array(
        [float(start[k]) for k in ("roll", "steer", "roll_rate", "steer_rate", "yaw", "y")]
    )
    dt = max(float(duration), 1e-9) / (n - 1)
    step = expm(a * dt)
    states = np.empty((n, 6))
    states[0] = z
    for i in range(1, n):
        states[i] = step @ states[i - 1]
    t = np.arange(n) * dt
    path = np.stack([float(start["x"]) + speed * t, -states[:, 5], np.zeros(n)], 1)
    roll = states[:, 0]
    lean = path + np.stack([np.zeros(n), -np.sin(roll), np.cos(roll)], 1)
    return path, lean


def scene_ghost(path: np.ndarray, lean: np.ndarray, t_ns: int = 0) -> bytes:
    """``foxglove.SceneUpdate`` of :data:`GHOST_TOPIC`: the linear prediction's path and
    lean marker for the whole run, in ``world``, stamped ``t_ns`` (the run's start).

    Parameters
    ----------
    path : ndarray, shape (n, 3)
        Rear contact path of the linear model (m, world).
    lean : ndarray, shape (n, 3)
        The point 1 m up the leaning rear frame above it (m, world).
    t_ns : int
        Log time of the run's start (ns since the epoch).
    """
    ghost = _color(0.3, 0.8, 0.3, 0.8)
    e = _entity(
        WORLD, "linear_ghost", t_ns,
        lines=[_line(path, ghost, 0.02), _line(lean, _color(0.3, 0.8, 0.3, 0.5), 0.01),
               _line(np.vstack([path[::20], lean[::20]]).reshape(2, -1, 3).transpose(1, 0, 2)
                     .reshape(-1, 3), _color(0.3, 0.8, 0.3, 0.4), 0.005) | {"type": 2}],
        metadata=[{"key": "what", "value": "linear model from the first record's state"}],
    )  # fmt: skip
    return _encode({"deletions": [], "entities": [e]})


#: Colours (r, g, b) of the rear and front contact paths.
PATH_COLORS = {"rear_contact": (0.9, 0.6, 0.1), "front_contact": (0.2, 0.6, 0.9)}
_POINT = '{"x":%.6f,"y":%.6f,"z":%.6f}'
_PATH_HEAD = (
    '{"timestamp":{"sec":%d,"nsec":%d},"frame_id":"world","id":"%s",'
    '"lifetime":{"sec":0,"nsec":0},"frame_locked":false,"metadata":[],'
    '"lines":[{"type":0,"pose":{"position":{"x":0,"y":0,"z":0},'
    '"orientation":{"x":0,"y":0,"z":0,"w":1}},"thickness":0.015,"scale_invariant":false,'
    '"points":['
)
_PATH_END = {
    name: '],"color":{"r":' + f'{r:g},"g":{g:g},"b":{b:g}' + ',"a":1}}]}'
    for name, (r, g, b) in PATH_COLORS.items()
}


def point_strings(points: np.ndarray) -> list[str]:
    """JSON ``foxglove.Point3`` objects (to 1 um) of an ``(n, 3)`` array.

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        Points (m), formatted to 9 significant digits.
    """
    return [_POINT % tuple(p) for p in np.asarray(points, dtype=float).tolist()]


def path_payload(t_ns: int, suffix: str, rear: str, front: str) -> bytes:
    """``foxglove.SceneUpdate``: the rear and front contact paths as two line strips.

    ``rear`` and ``front`` are points from :func:`point_strings` joined by commas; the
    entities' ids are ``rear_contact<suffix>`` and ``front_contact<suffix>`` (each
    message replaces the previous one of the same ids), in ``world``, stamped ``t_ns``.

    Parameters
    ----------
    rear, front : ndarray, shape (n, 3)
        Rear and front contact points to draw (m, world).
    t_ns : int
        Log time of the message (ns since the epoch).
    suffix : str
        Suffix of the entity ids (which topic they belong to).
    """
    sec, nsec = int(t_ns) // 10**9, int(t_ns) % 10**9
    return (
        '{"deletions":[],"entities":['
        + _PATH_HEAD % (sec, nsec, "rear_contact" + suffix)
        + rear
        + _PATH_END["rear_contact"]
        + ","
        + _PATH_HEAD % (sec, nsec, "front_contact" + suffix)
        + front
        + _PATH_END["front_contact"]
        + "]}"
    ).encode()


def thin(points: list[str], most: int) -> list[str]:
    """At most ``most`` of ``points``, evenly spread, the first and last kept.

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        Path points (m).
    most : int
        Largest number of points kept (the first and last always are).
    """
    n = len(points)
    if n <= most:
        return points
    idx = np.unique(np.r_[np.linspace(0, n - 1, most).round().astype(int), n - 1])
    return [points[i] for i in idx]


class ContactPaths:
    """The contact paths of a run as :data:`PATH_TOPIC` and :data:`PATH_TAIL_TOPIC` messages.

    Foxglove shows, after a seek or when a panel subscribes, only the newest message of
    each topic at or before the current time, so every message says all there is to draw
    up to its own time and nothing beyond it:

    * :data:`PATH_TOPIC`, one message per block, at the block's first record: the whole
      path from ``t = 0`` to the end of the previous block (about 25 points per block,
      :data:`MAX_HISTORY_POINTS` at most, evenly thinned beyond that);
    * :data:`PATH_TAIL_TOPIC`, one message per record: the path from the end of the
      previous block (the last point of the :data:`PATH_TOPIC` message) to the record.

    Together they draw the path from the start up to the current record exactly.

    Parameters
    ----------
    points_per_block : int
        Points of one block of the cumulative path (before thinning).
    """

    def __init__(self, points_per_block: int = 25):
        self.points_per_block = int(points_per_block)
        self._history: tuple[list[str], list[str]] = ([], [])
        self._join: tuple[list[str], list[str]] = ([], [])

    def block(
        self, rear: np.ndarray, front: np.ndarray, stamps_ns: np.ndarray
    ) -> tuple[bytes | None, list[bytes]]:
        """Messages of one block: the history message (None for the first block) and one
        tail message per record (contact points ``(n, 3)`` in ``world``, log times in ns).

        Parameters
        ----------
        rear, front : ndarray, shape (n, 3)
            Rear and front contact points of the block (m, world).
        stamps_ns : ndarray of int
            Log time of each point (ns since the epoch).
        """
        n = len(rear)
        step = max(1, n // self.points_per_block)
        history = None
        if self._join[0]:
            history = path_payload(
                int(stamps_ns[0]),
                "_path",
                ",".join(thin(self._history[0], MAX_HISTORY_POINTS)),
                ",".join(thin(self._history[1], MAX_HISTORY_POINTS)),
            )
        pts = (point_strings(rear), point_strings(front))
        on_grid = np.zeros(n, dtype=bool)
        on_grid[::step] = True
        tails: list[bytes] = []
        kept: tuple[list[str], list[str]] = (list(self._join[0]), list(self._join[1]))
        # the kept points joined so far (grows by one point per grid record)
        done = [",".join(kept[0]), ",".join(kept[1])]
        stamps = np.asarray(stamps_ns, dtype=np.int64).tolist()
        for j, grid in enumerate(on_grid.tolist()):
            r, f = pts[0][j], pts[1][j]
            rear_j = done[0] + "," + r if done[0] else r
            front_j = done[1] + "," + f if done[1] else f
            if grid:
                kept[0].append(r)
                kept[1].append(f)
                done = [rear_j, front_j]
            tails.append(path_payload(stamps[j], "_tail", rear_j, front_j))
        ends = ([pts[0][-1]], [pts[1][-1]])
        for h, k, e in zip(self._history, kept, ends, strict=True):
            h.extend(k[1:] if h else k)  # the join is the history's last point already
            if h[-1] != e[0]:
                h.append(e[0])
        self._join = ends
        return history, tails
