"""Vectorised kinematics of the MuJoCo bicycle: observables from ``qpos`` and ``qvel``.

Everything here is plain NumPy over arrays of states (leading axis ``N``), using the
geometry of the compiled model (:class:`Geometry`), so traces are computed once after a
rollout instead of calling MuJoCo at every record.

Angles follow :mod:`linear.conventions`: the rear frame's orientation is the yaw-roll-pitch
body-fixed sequence of Meijaard et al. (2007), which in MuJoCo axes reads
``R = Rz(-psi) Rx(phi) Ry(-theta)``. Hence, with ``y_B`` the rear frame's lateral axis in
world coordinates, ``phi = asin(y_B[z])`` and ``psi = atan2(y_B[x], y_B[y])``. Lateral
positions are returned in Meijaard's sign (``y`` to the right, ``y = -y_mujoco``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from whipple.errors import InputError

__all__ = [
    "Geometry",
    "quat_to_mat",
    "axis_angle_mat",
    "observe",
    "lean_steer_state",
    "contact_points",
    "contact_velocities",
    "LITE_FIELDS",
]


def quat_to_mat(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices from unit quaternions ``(w, x, y, z)``.

    Parameters
    ----------
    quat : ndarray, shape (..., 4)

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    q = np.asarray(quat, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty((*q.shape[:-1], 3, 3))
    out[..., 0, 0] = 1 - 2 * (y * y + z * z)
    out[..., 0, 1] = 2 * (x * y - w * z)
    out[..., 0, 2] = 2 * (x * z + w * y)
    out[..., 1, 0] = 2 * (x * y + w * z)
    out[..., 1, 1] = 1 - 2 * (x * x + z * z)
    out[..., 1, 2] = 2 * (y * z - w * x)
    out[..., 2, 0] = 2 * (x * z - w * y)
    out[..., 2, 1] = 2 * (y * z + w * x)
    out[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return out


def axis_angle_mat(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices about a fixed unit ``axis`` (3,) by ``angle`` (N,) rad (Rodrigues).

    Parameters
    ----------
    axis : ndarray, shape (3,)
        Unit rotation axis.
    angle : ndarray, shape (N,)
        Rotation angles (rad).
    """
    k = np.asarray(axis, dtype=float)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    a = np.asarray(angle, dtype=float)[..., None, None]
    return np.eye(3) + np.sin(a) * kx + (1.0 - np.cos(a)) * (kx @ kx)


def _mv(mat: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """Matrix-vector products over leading axes (broadcasting)."""
    return (mat @ np.asarray(vec)[..., None])[..., 0]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products over the last axis (faster than ``np.cross`` for small batches)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


@dataclass(frozen=True)
class Geometry:
    """Constant geometry and inertia of the compiled bicycle model (MuJoCo axes).

    Attributes
    ----------
    qadr, vadr : dict of str to int
        ``qpos`` and ``qvel`` addresses of the joints ``rear_frame`` (free), ``rear_wheel``,
        ``steer``, ``front_wheel``.
    r_rear, r_front : float
        Wheel radii (m).
    front_pos : ndarray (3,)
        Origin of the front frame in rear-frame coordinates at zero steer (m).
    steer_anchor, steer_axis : ndarray (3,)
        A point of the steer axis in front-frame coordinates (m) and its unit direction.
    rear_axle, front_axle : ndarray (3,)
        Spin axes of the wheels in their parents' coordinates.
    front_wheel_pos : ndarray (3,)
        Front wheel centre in front-frame coordinates (m).
    mass : ndarray (4,)
        Masses of rear frame, rear wheel, front frame, front wheel (kg).
    com : ndarray (4, 3)
        Mass centres in body coordinates (m).
    inertia : ndarray (4, 3, 3)
        Inertia tensors about the mass centres in body coordinates (kg m^2).
    gravity : float
        Magnitude of gravity (m/s^2).
    """

    qadr: dict[str, int]
    vadr: dict[str, int]
    r_rear: float
    r_front: float
    front_pos: np.ndarray
    steer_anchor: np.ndarray
    steer_axis: np.ndarray
    rear_axle: np.ndarray
    front_axle: np.ndarray
    front_wheel_pos: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    gravity: float

    @classmethod
    def from_model(cls, m: mujoco.MjModel) -> Geometry:
        """Read the geometry from a model built by :func:`models.mjcf.build`.

        Parameters
        ----------
        m : mujoco.MjModel
            The model.
        """

        def bid(name: str) -> int:
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)

        def jid(name: str) -> int:
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)

        names = ("rear_frame", "rear_wheel", "steer", "front_wheel")
        qadr = {n: int(m.jnt_qposadr[jid(n)]) for n in names}
        vadr = {n: int(m.jnt_dofadr[jid(n)]) for n in names}
        bodies = [bid(n) for n in ("rear_frame", "rear_wheel", "front_frame", "front_wheel")]
        inertia = []
        for b in bodies:
            rq = quat_to_mat(m.body_iquat[b])
            inertia.append(rq @ np.diag(m.body_inertia[b]) @ rq.T)
        for k, axle in ((1, "rear_wheel"), (3, "front_wheel")):
            ax = m.jnt_axis[jid(axle)]
            spin_free = inertia[k] - np.outer(ax, ax) * (ax @ inertia[k] @ ax)
            if np.abs(m.body_ipos[bodies[k]]).max() > 0.0 or not np.allclose(
                spin_free, np.trace(spin_free) / 2 * (np.eye(3) - np.outer(ax, ax)), atol=1e-14
            ):
                raise InputError(f"bike: {axle} must be axisymmetric about its axle")
        rear_tyre = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "rear_tyre")
        front_tyre = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "front_tyre")
        return cls(
            qadr=qadr,
            vadr=vadr,
            r_rear=float(m.geom_size[rear_tyre, 0]),
            r_front=float(m.geom_size[front_tyre, 0]),
            front_pos=m.body_pos[bid("front_frame")].copy(),
            steer_anchor=m.jnt_pos[jid("steer")].copy(),
            steer_axis=m.jnt_axis[jid("steer")].copy(),
            rear_axle=m.jnt_axis[jid("rear_wheel")].copy(),
            front_axle=m.jnt_axis[jid("front_wheel")].copy(),
            front_wheel_pos=m.body_pos[bid("front_wheel")].copy(),
            mass=m.body_mass[bodies].copy(),
            com=m.body_ipos[bodies].copy(),
            inertia=np.array(inertia),
            gravity=float(-m.opt.gravity[2]),
        )


def _steer_rotation(g: Geometry, delta: np.ndarray) -> np.ndarray:
    """Rotations about the steer axis by ``delta`` (N,), Rodrigues with a fixed axis."""
    k = g.steer_axis
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    d = delta[:, None, None]
    return np.eye(3) + np.sin(d) * kx + (1.0 - np.cos(d)) * (kx @ kx)


def _bodies(g: Geometry, qpos: np.ndarray, qvel: np.ndarray):
    """Frames and velocities of the four bodies: lists of (R, origin, omega, v_origin).

    The wheels are returned with their parents' rotation: their inertia is symmetric
    about the axle and their mass centre on it (checked in :class:`Geometry`), so the
    spin angle enters nothing computed here.
    """
    qa, va = g.qadr, g.vadr
    f = qa["rear_frame"]
    c_r = qpos[:, f : f + 3]
    r_b = quat_to_mat(qpos[:, f + 3 : f + 7])
    fv = va["rear_frame"]
    v_r = qvel[:, fv : fv + 3]
    w_b = _mv(r_b, qvel[:, fv + 3 : fv + 6])  # free-joint angular velocity is local
    w_rw = w_b + qvel[:, va["rear_wheel"], None] * (r_b @ g.rear_axle)
    # Front frame: hinge about steer_axis through steer_anchor (front-frame coordinates).
    rot = _steer_rotation(g, qpos[:, qa["steer"]])
    a = g.steer_anchor
    r_h = r_b @ rot
    anchor_w = c_r + r_b @ (g.front_pos + a)
    o_h = anchor_w - r_h @ a
    s_w = r_b @ g.steer_axis
    ddelta = qvel[:, va["steer"], None]
    w_h = w_b + ddelta * s_w
    v_h = v_r + _cross(w_b, o_h - c_r) + ddelta * _cross(s_w, o_h - anchor_w)
    # Front wheel.
    arm_f = r_h @ g.front_wheel_pos
    o_f = o_h + arm_f
    w_fw = w_h + qvel[:, va["front_wheel"], None] * (r_h @ g.front_axle)
    v_f = v_h + _cross(w_h, arm_f)
    return [
        (r_b, c_r, w_b, v_r),
        (r_b, c_r, w_rw, v_r),
        (r_h, o_h, w_h, v_h),
        (r_h, o_f, w_fw, v_f),
    ]


def _contact(centre, axle, omega, v_centre, radius):
    """Knife-edge contact point, its material velocity and the rolling speed of a wheel."""
    n = axle
    down = -np.array([0.0, 0.0, 1.0]) + n[:, 2:3] * n
    down /= np.linalg.norm(down, axis=-1, keepdims=True)
    point = centre + radius * down
    v_mat = v_centre + _cross(omega, radius * down)
    rolling = radius * (omega * n).sum(-1)
    return point, v_mat, rolling


def contact_points(g: Geometry, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Knife-edge contact points of the rear and front wheels, world coordinates (m).

    Parameters
    ----------
    g : Geometry
    qpos : ndarray, shape (N, nq)

    Returns
    -------
    rear, front : ndarray, shape (N, 3)
    """
    qpos = np.atleast_2d(qpos)
    qvel = np.zeros((qpos.shape[0], 9))
    bodies = _bodies(g, qpos, qvel)
    zero = np.zeros((qpos.shape[0], 3))
    rb, c_r = bodies[0][0], bodies[0][1]
    rh, o_f = bodies[2][0], bodies[3][1]
    rear = _contact(c_r, _mv(rb, g.rear_axle), zero, zero, g.r_rear)[0]
    front = _contact(o_f, _mv(rh, g.front_axle), zero, zero, g.r_front)[0]
    return rear, front


#: Observables that :func:`observe` computes with ``full=False`` (rear frame only).
LITE_FIELDS = ("roll", "steer", "roll_rate", "steer_rate", "yaw", "yaw_rate", "pitch", "speed",
               "x", "y", "rear_wheel", "front_wheel")  # fmt: skip


def observe(
    g: Geometry, qpos: np.ndarray, qvel: np.ndarray, *, full: bool = True
) -> dict[str, np.ndarray]:
    """Observables of a batch of states.

    Parameters
    ----------
    g : Geometry
        Geometry of the model.
    qpos : ndarray, shape (N, nq)
    qvel : ndarray, shape (N, nv)
    full : bool
        Also compute ``energy`` and the slip speeds (front-frame kinematics, about three
        times the cost); ``False`` gives only :data:`LITE_FIELDS`.

    Returns
    -------
    dict of str to ndarray (N,)
        ``roll`` phi (rad), ``steer`` delta (rad), ``roll_rate``, ``steer_rate`` (rad/s),
        ``yaw`` psi (rad, in (-pi, pi]), ``yaw_rate`` (rad/s), ``pitch`` theta_B (rad),
        ``speed`` rolling speed ``rR * (omega_R . axle)`` of the rear wheel (m/s), ``x``,
        ``y`` rear contact point (m, Meijaard signs), ``rear_wheel``, ``front_wheel``
        wheel angles relative to their frames (rad, about Meijaard's ``y`` axis: forward
        rolling is negative, as in :mod:`whipple.nonlinear`), ``energy`` total mechanical energy
        (J, gravity potential zero at ground level), ``slip_rear``, ``slip_front``
        tangential speeds of the tyres' material contact points (m/s), ``slip`` the
        larger of the two (m/s).
    """
    qpos = np.atleast_2d(np.asarray(qpos, dtype=float))
    qvel = np.atleast_2d(np.asarray(qvel, dtype=float))
    if full:
        bodies = _bodies(g, qpos, qvel)
        r_b, c_r, w_b, v_r = bodies[0]
        w_rw = bodies[1][2]
    else:
        f, fv = g.qadr["rear_frame"], g.vadr["rear_frame"]
        c_r = qpos[:, f : f + 3]
        r_b = quat_to_mat(qpos[:, f + 3 : f + 7])
        v_r = qvel[:, fv : fv + 3]
        w_b = _mv(r_b, qvel[:, fv + 3 : fv + 6])
        w_rw = w_b + qvel[:, g.vadr["rear_wheel"], None] * (r_b @ g.rear_axle)
    yb = r_b[:, :, 1]
    roll = np.arcsin(np.clip(yb[:, 2], -1.0, 1.0))
    yaw_mj = np.arctan2(-yb[:, 0], yb[:, 1])
    ca, sa = np.cos(yaw_mj), np.sin(yaw_mj)
    cb, sb = np.cos(roll), np.sin(roll)
    # omega = a' e_z + b' Rz(a) e_x + c' y_B (see module docstring)
    roll_rate = w_b[:, 0] * ca + w_b[:, 1] * sa
    pitch_rate_mj = (-w_b[:, 0] * sa + w_b[:, 1] * ca) / cb
    yaw_rate_mj = w_b[:, 2] - pitch_rate_mj * sb
    # Pitch: R = Rz(a) Rx(b) Ry(c): x_B = Rz(a) Rx(b) (cos c, 0, -sin c)
    xb = r_b[:, :, 0]
    pitch_mj = np.arcsin(np.clip(-(xb[:, 2]) / np.maximum(cb, 1e-300), -1.0, 1.0))
    rear_axle_w = r_b @ g.rear_axle
    p_r, vm_r, rolling = _contact(c_r, rear_axle_w, w_rw, v_r, g.r_rear)
    out = {
        "roll": roll,
        "steer": qpos[:, g.qadr["steer"]].copy(),
        "roll_rate": roll_rate,
        "steer_rate": qvel[:, g.vadr["steer"]].copy(),
        "yaw": -yaw_mj,
        "yaw_rate": -yaw_rate_mj,
        "pitch": -pitch_mj,
        "speed": rolling,
        "x": p_r[:, 0],
        "y": -p_r[:, 1],
    }
    for name, axle in (("rear_wheel", g.rear_axle), ("front_wheel", g.front_axle)):
        # MuJoCo's y points left: a hinge about +y_mujoco turns about -y_meijaard
        out[name] = (-1.0 if axle[1] >= 0 else 1.0) * qpos[:, g.qadr[name]]
    if not full:
        return out
    energy = np.zeros(qpos.shape[0])
    for (rot, origin, omega, v_origin), mass, com, inertia in zip(
        bodies, g.mass, g.com, g.inertia, strict=True
    ):
        if com.any():
            arm = rot @ com
            v_com = v_origin + _cross(omega, arm)
        else:  # wheels: mass centre at the body origin
            arm = np.zeros(3)
            v_com = v_origin
        w_body = _mv(np.swapaxes(rot, -1, -2), omega)
        energy += 0.5 * mass * (v_com * v_com).sum(-1)
        energy += 0.5 * ((w_body @ inertia) * w_body).sum(-1)
        energy += mass * g.gravity * (origin[:, 2] + arm[..., 2])
    r_h = bodies[2][0]
    o_f, w_fw, v_f = bodies[3][1], bodies[3][2], bodies[3][3]
    _, vm_f, _ = _contact(o_f, r_h @ g.front_axle, w_fw, v_f, g.r_front)
    slip_rear = np.hypot(vm_r[:, 0], vm_r[:, 1])
    slip_front = np.hypot(vm_f[:, 0], vm_f[:, 1])
    out["energy"] = energy
    out["slip_rear"] = slip_rear
    out["slip_front"] = slip_front
    out["slip"] = np.maximum(slip_rear, slip_front)
    return out


def lean_steer_state(g: Geometry, qpos, qvel) -> tuple[float, float, float, float]:
    """Roll, steer and their rates of one MuJoCo state, as :func:`observe` gives them.

    Plain floating-point arithmetic on one state (a few microseconds): what a state
    feedback (:mod:`whipple.sim.inputs`) is given at every control update.

    Parameters
    ----------
    g : Geometry
        Geometry of the model.
    qpos, qvel : array_like, shape (nq,) and (nv,)
        One raw MuJoCo state.

    Returns
    -------
    tuple of float
        ``roll`` phi (rad), ``steer`` delta (rad), ``roll_rate``, ``steer_rate`` (rad/s),
        Meijaard signs (roll and steer positive to the right).
    """
    f, fv = g.qadr["rear_frame"], g.vadr["rear_frame"]
    w, x, y, z = (float(qpos[f + 3 + i]) for i in range(4))
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    a, b, c = (float(qvel[fv + 3 + i]) for i in range(3))  # body-frame angular velocity
    r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    r10, r11, r12 = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    r21 = 2 * (y * z + w * x)
    roll = math.asin(min(1.0, max(-1.0, r21)))
    yaw_mj = math.atan2(-r01, r11)
    wx = r00 * a + r01 * b + r02 * c
    wy = r10 * a + r11 * b + r12 * c
    roll_rate = wx * math.cos(yaw_mj) + wy * math.sin(yaw_mj)
    return roll, float(qpos[g.qadr["steer"]]), roll_rate, float(qvel[g.vadr["steer"]])


def contact_velocities(
    g: Geometry, qpos: np.ndarray, qvel: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Material velocities of the tyres at their contact points, and the rolling speed.

    Parameters
    ----------
    g : Geometry
    qpos : ndarray, shape (N, nq)
    qvel : ndarray, shape (N, nv)

    Returns
    -------
    v_rear, v_front : ndarray, shape (N, 3)
        Velocity (m/s, world axes) of the tyre material at the contact point; zero when
        rolling without slip.
    speed : ndarray, shape (N,)
        Rolling speed of the rear wheel (m/s), as in :func:`observe`.
    """
    qpos = np.atleast_2d(qpos)
    qvel = np.atleast_2d(qvel)
    bodies = _bodies(g, qpos, qvel)
    r_b, c_r, _, v_r = bodies[0]
    _, vm_r, rolling = _contact(c_r, _mv(r_b, g.rear_axle), bodies[1][2], v_r, g.r_rear)
    r_h = bodies[2][0]
    _, vm_f, _ = _contact(
        bodies[3][1], _mv(r_h, g.front_axle), bodies[3][2], bodies[3][3], g.r_front
    )
    return vm_r, vm_f, rolling
