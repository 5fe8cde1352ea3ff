"""PyBullet (Bullet's Featherstone multibody) stepping the Whipple bicycle.

The four bodies of :class:`~whipple.sim.kinematics.Geometry` (generated from the
parameter set through :func:`whipple.models.mjcf.build`) are built with
``createMultiBody`` in a ``p.DIRECT`` client: the rear frame is the floating base, the
rear wheel, the front frame (on the steer hinge) and the front wheel are revolute links,
each with the mass, mass centre and principal inertias of the geometry (PyBullet takes
only a diagonal inertia: the frames' inertial frames are rotated to their principal
axes). The model is described by :attr:`PybulletEngine.model_text` (JSON of the
``createMultiBody`` arguments, whose SHA-256 the run's log records).

Contact set-up (measured in ``docs/engines/pybullet.md``)
    * **Tyres**: a cylinder whose half-width equals Bullet's collision margin. PyBullet
      gives every link shape a fixed 1 mm margin (``changeDynamics(collisionMargin=...)``
      is ignored for links): a cylinder is shrunk by the margin and swept by a sphere of
      the margin's radius, so a thinner cylinder turns its support inside out (the bike
      sits lower when leaned and the weave grows), a wider one has flat shoulders, and a
      cylinder exactly as wide as the margin is a torus of 1 mm crown radius, the best
      point contact PyBullet offers. A 1 mm crown moves the benchmark's weave at 5 m/s by
      ``-1.80e-2 + 2.9e-3i`` 1/s (MuJoCo with the same crown agrees), far outside the gate.
    * **Length unit**: the model is therefore built in engine units of ``1/length_scale``
      m (lengths times ``k``, inertias times ``k**2``, gravity times ``k``, the steer
      torque times ``k**2``; times, angles and masses unchanged, so the dynamics are the
      same), which makes the fixed 1 mm margin a crown of ``1/k`` mm. The default
      ``k = 1000`` leaves a crown of 1 micrometre.
    * **Contact**: Bullet's rigid LCP contact (no stiffness or damping set), friction
      coefficient ``friction`` (two friction directions), no rolling or spinning
      friction, no restitution; sequential-impulse solver with ``iterations``.
    * PyBullet's defaults that would change the Whipple model are switched off: the
      linear and angular damping of every link (0.04), the joints' velocity motors
      (``VELOCITY_CONTROL`` with zero force), sleeping, and the joints' 100 rad/s speed
      limit. ``localInertiaDiagonal`` is set in a ``changeDynamics`` call of its own
      (PyBullet 3.2.7 writes it to the base when it comes with damping in one call).

The integrator is Bullet's semi-implicit Euler: the eigenvalue errors are first order in
the step (the registry's ``timesteps`` and ``order = 1`` let the leaderboard extrapolate).
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
from typing import Any

import numpy as np

from .multibody import StepEngine, choice_setting, positive_setting

__all__ = ["PybulletEngine", "BULLET_LINK_MARGIN"]

#: The collision margin PyBullet 3.2.7 gives every link's shape (engine length units).
BULLET_LINK_MARGIN = 1e-3

_SOLVERS = ("si", "pgs", "dantzig")
_TYRES = ("torus", "cylinder", "sphere")


@contextlib.contextmanager
def _quiet():
    """Send the process's standard output and error (descriptors 1 and 2) to the null device.

    PyBullet prints from C straight to the descriptors (its build time on import, the
    solver it switched to), past Python's ``sys.stdout``: on standard output that would
    corrupt JSON written there. Python exceptions are unaffected (raised, not printed).
    """
    saved = []
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = [(fd, os.dup(fd)) for fd in (1, 2)]
    except (OSError, ValueError):  # no real descriptors (captured): nothing to protect
        for _, copy in saved:
            os.close(copy)
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            for fd, _ in saved:
                os.dup2(null.fileno(), fd)
            yield
    finally:
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)


def _principal(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments and a right-handed rotation whose columns are the principal axes."""
    w, v = np.linalg.eigh(0.5 * (inertia + inertia.T))
    if np.linalg.det(v) < 0:
        v[:, 2] = -v[:, 2]
    return w, v


def _quat_xyzw(r: np.ndarray) -> list[float]:
    """PyBullet's quaternion ``(x, y, z, w)`` of a rotation matrix."""
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(r, dtype=float).ravel())
    return [float(q[1]), float(q[2]), float(q[3]), float(q[0])]


def _mat(q_xyzw) -> np.ndarray:
    """Rotation matrix of a PyBullet quaternion ``(x, y, z, w)``."""
    from ..kinematics import quat_to_mat

    x, y, z, w = q_xyzw
    return quat_to_mat(np.array([w, x, y, z]))


def _z_to(axle: np.ndarray) -> np.ndarray:
    """A rotation whose third column is ``axle`` (a cylinder's axis onto the wheel's)."""
    axle = np.asarray(axle, dtype=float)
    e1 = np.array([1.0, 0.0, 0.0]) - axle[0] * axle
    e1 /= np.linalg.norm(e1)
    return np.column_stack([e1, np.cross(axle, e1), axle])


class PybulletEngine(StepEngine):
    """The Whipple bicycle in PyBullet (the set-up: this module's docstring).

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    timestep : float
        Bullet's fixed time step (s).
    length_scale : float
        Engine length units per metre (dimensionless): the tyres' crown radius is
        ``BULLET_LINK_MARGIN / length_scale`` m.
    tyre : {'torus', 'cylinder', 'sphere'}
        ``torus``: a cylinder as wide as the margin (crown radius ``1 mm / k``);
        ``cylinder``: a cylinder of half-width ``tyre_half_width``; ``sphere``: a ball of
        the wheel's radius (for comparison only: not a Whipple wheel).
    tyre_half_width : float
        Half-width of the ``cylinder`` tyre (m); ignored by the others.
    friction : float
        Friction coefficient of tyre and ground (dimensionless; large: no slip).
    iterations : int
        Iterations of the contact solver per step.
    solver : {'si', 'pgs', 'dantzig'}
        Bullet's constraint solver: sequential impulse, projected Gauss-Seidel, Dantzig
        (``CONSTRAINT_SOLVER_LCP_*``).
    residual : float
        The solver's residual threshold (``solverResidualThreshold``, engine units of
        velocity: m/s times ``length_scale``).
    """

    name = "pybullet"

    def __init__(
        self,
        p,
        timestep: float = 2.5e-4,
        length_scale: float = 1000.0,
        tyre: str = "torus",
        tyre_half_width: float = 1e-3,
        friction: float = 2.0,
        iterations: int = 50,
        solver: str = "si",
        residual: float = 1e-7,
    ):
        with _quiet():
            import pybullet as pb

        super().__init__(p, timestep)
        k = positive_setting("length_scale", length_scale)
        friction = positive_setting("friction", friction)
        iterations = positive_setting("iterations", iterations, integer=True)
        residual = positive_setting("residual", residual)
        tyre_half_width = positive_setting("tyre_half_width", tyre_half_width)
        choice_setting("tyre", tyre, _TYRES)
        choice_setting("solver", solver, _SOLVERS)
        self.k = k
        self.options = {
            "length_scale": k,
            "tyre": tyre,
            "tyre_half_width": tyre_half_width if tyre == "cylinder" else None,
            "crown_radius": {"torus": BULLET_LINK_MARGIN / k, "cylinder": None, "sphere": None}[
                tyre
            ],
            "friction": friction,
            "iterations": iterations,
            "solver": solver,
            "residual": residual,
        }
        self.pb = pb
        self.cid = pb.connect(pb.DIRECT)
        c = self.cid
        g = self.geometry
        pb.setGravity(0.0, 0.0, -g.gravity * k, physicsClientId=c)
        with _quiet():  # a solver other than SI is announced on stdout
            pb.setPhysicsEngineParameter(
                fixedTimeStep=self.timestep,
                numSolverIterations=iterations,
                solverResidualThreshold=residual,
                numSubSteps=0,
                deterministicOverlappingPairs=1,
                constraintSolverType={
                    "si": pb.CONSTRAINT_SOLVER_LCP_SI,
                    "pgs": pb.CONSTRAINT_SOLVER_LCP_PGS,
                    "dantzig": pb.CONSTRAINT_SOLVER_LCP_DANTZIG,
                }[solver],
                physicsClientId=c,
            )
        self.ground = pb.createMultiBody(
            0.0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c), physicsClientId=c
        )
        # Rear frame = base (its link frame at the rear wheel centre, inertial frame on its
        # principal axes); links: rear wheel, front frame (link frame on the steer axis,
        # where Bullet puts the hinge), front wheel.
        w0, v0 = _principal(g.inertia[0])
        w2, v2 = _principal(g.inertia[2])
        self._b_axes = v0
        spec: dict[str, Any] = {
            "length_scale": k,
            "base": {
                "mass": float(g.mass[0]),
                "position": [0.0, 0.0, float(g.r_rear * k)],
                "inertial_position": (g.com[0] * k).tolist(),
                "inertial_orientation": _quat_xyzw(v0),
                "inertia_diagonal": (w0 * k**2).tolist(),
            },
            "links": [
                {
                    "name": "rear_wheel",
                    "parent": 0,
                    "mass": float(g.mass[1]),
                    "position": [0.0, 0.0, 0.0],
                    "inertial_position": [0.0, 0.0, 0.0],
                    "inertial_orientation": [0.0, 0.0, 0.0, 1.0],
                    "inertia_diagonal": (np.diag(g.inertia[1]) * k**2).tolist(),
                    "axis": g.rear_axle.tolist(),
                    "tyre_radius": float(g.r_rear * k),
                },
                {
                    "name": "front_frame",
                    "parent": 0,
                    "mass": float(g.mass[2]),
                    "position": ((g.front_pos + g.steer_anchor) * k).tolist(),
                    "inertial_position": ((g.com[2] - g.steer_anchor) * k).tolist(),
                    "inertial_orientation": _quat_xyzw(v2),
                    "inertia_diagonal": (w2 * k**2).tolist(),
                    "axis": g.steer_axis.tolist(),
                    "tyre_radius": None,
                },
                {
                    "name": "front_wheel",
                    "parent": 2,
                    "mass": float(g.mass[3]),
                    "position": ((g.front_wheel_pos - g.steer_anchor) * k).tolist(),
                    "inertial_position": [0.0, 0.0, 0.0],
                    "inertial_orientation": [0.0, 0.0, 0.0, 1.0],
                    "inertia_diagonal": (np.diag(g.inertia[3]) * k**2).tolist(),
                    "axis": g.front_axle.tolist(),
                    "tyre_radius": float(g.r_front * k),
                },
            ],
            "gravity": [0.0, 0.0, -g.gravity * k],
            "settings": {"timestep": self.timestep, **self.options},
        }
        self.model_text = json.dumps(spec, sort_keys=True)
        links = spec["links"]
        shapes = [
            -1 if lk["tyre_radius"] is None else self._tyre(lk["tyre_radius"], np.array(lk["axis"]))
            for lk in links
        ]
        base = spec["base"]
        b = self.body = pb.createMultiBody(
            baseMass=base["mass"],
            baseCollisionShapeIndex=-1,
            basePosition=base["position"],
            baseInertialFramePosition=base["inertial_position"],
            baseInertialFrameOrientation=base["inertial_orientation"],
            linkMasses=[lk["mass"] for lk in links],
            linkCollisionShapeIndices=shapes,
            linkVisualShapeIndices=[-1] * 3,
            linkPositions=[lk["position"] for lk in links],
            linkOrientations=[[0.0, 0.0, 0.0, 1.0]] * 3,
            linkInertialFramePositions=[lk["inertial_position"] for lk in links],
            linkInertialFrameOrientations=[lk["inertial_orientation"] for lk in links],
            linkParentIndices=[lk["parent"] for lk in links],
            linkJointTypes=[pb.JOINT_REVOLUTE] * 3,
            linkJointAxis=[lk["axis"] for lk in links],
            physicsClientId=c,
        )
        for link, item in zip((-1, 0, 1, 2), [base, *links], strict=True):
            # the inertia in a call of its own (with damping, 3.2.7 writes it to the base)
            pb.changeDynamics(
                b, link, localInertiaDiagonal=item["inertia_diagonal"], physicsClientId=c
            )
            pb.changeDynamics(
                b,
                link,
                linearDamping=0.0,
                angularDamping=0.0,
                jointDamping=0.0,
                maxJointVelocity=1e6,
                activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING,
                physicsClientId=c,
            )
        for body, link in ((b, 0), (b, 2), (self.ground, -1)):
            pb.changeDynamics(
                body,
                link,
                lateralFriction=friction,
                spinningFriction=0.0,
                rollingFriction=0.0,
                restitution=0.0,
                physicsClientId=c,
            )
        pb.setJointMotorControlArray(
            b, [0, 1, 2], pb.VELOCITY_CONTROL, forces=[0.0] * 3, physicsClientId=c
        )
        self._joints = (("rear_wheel", 0), ("steer", 1), ("front_wheel", 2))

    def _tyre(self, radius: float, axle: np.ndarray) -> int:
        """The collision shape of a tyre of ``radius`` (engine units) about ``axle``."""
        pb, c, kind = self.pb, self.cid, self.options["tyre"]
        if kind == "sphere":
            return pb.createCollisionShape(pb.GEOM_SPHERE, radius=radius, physicsClientId=c)
        half = BULLET_LINK_MARGIN if kind == "torus" else self.options["tyre_half_width"] * self.k
        return pb.createCollisionShape(
            pb.GEOM_CYLINDER,
            radius=radius,
            height=2.0 * half,
            collisionFrameOrientation=_quat_xyzw(_z_to(axle)),
            physicsClientId=c,
        )

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Put the engine in the MuJoCo-layout state ``qpos``, ``qvel``.

        Parameters
        ----------
        qpos : ndarray (nq,)
            Positions (m, unit quaternion, rad).
        qvel : ndarray (nv,)
            Velocities (m/s, rad/s).
        """
        pb, c, b, g, k = self.pb, self.cid, self.body, self.geometry, self.k
        f, fv = g.qadr["rear_frame"], g.vadr["rear_frame"]
        w, x, y, z = qpos[f + 3 : f + 7]
        r = _mat([x, y, z, w])
        arm = r @ g.com[0]
        pb.resetBasePositionAndOrientation(
            b,
            ((qpos[f : f + 3] + arm) * k).tolist(),
            _quat_xyzw(r @ self._b_axes),
            physicsClientId=c,
        )
        omega = r @ qvel[fv + 3 : fv + 6]
        v = (qvel[fv : fv + 3] + np.cross(omega, arm)) * k
        pb.resetBaseVelocity(b, v.tolist(), omega.tolist(), physicsClientId=c)
        for name, j in self._joints:
            pb.resetJointState(
                b, j, float(qpos[g.qadr[name]]), float(qvel[g.vadr[name]]), physicsClientId=c
            )

    def step(self, steer_torque: float) -> None:
        """Advance one time step with a steer torque.

        Parameters
        ----------
        steer_torque : float
            Torque on the front frame about the steer axis (N m, Meijaard-positive right).
        """
        pb = self.pb
        pb.setJointMotorControl2(
            self.body,
            1,
            pb.TORQUE_CONTROL,
            force=float(steer_torque) * self.k**2,
            physicsClientId=self.cid,
        )
        pb.stepSimulation(physicsClientId=self.cid)

    def get_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The engine's state in MuJoCo layout: ``qpos`` (nq,), ``qvel`` (nv,)."""
        pb, c, b, g, k = self.pb, self.cid, self.body, self.geometry, self.k
        pos, orn = pb.getBasePositionAndOrientation(b, physicsClientId=c)
        v, omega = pb.getBaseVelocity(b, physicsClientId=c)
        r = _mat(orn) @ self._b_axes.T
        arm = r @ g.com[0]
        omega = np.asarray(omega)
        qpos = np.zeros(self.nq)
        qvel = np.zeros(self.nv)
        f, fv = g.qadr["rear_frame"], g.vadr["rear_frame"]
        qpos[f : f + 3] = np.asarray(pos) / k - arm
        x, y, z, w = _quat_xyzw(r)
        qpos[f + 3 : f + 7] = (w, x, y, z)
        qvel[fv : fv + 3] = np.asarray(v) / k - np.cross(omega, arm)
        qvel[fv + 3 : fv + 6] = r.T @ omega
        states = pb.getJointStates(b, [j for _, j in self._joints], physicsClientId=c)
        for (name, _), s in zip(self._joints, states, strict=True):
            qpos[g.qadr[name]] = s[0]
            qvel[g.vadr[name]] = s[1]
        return qpos, qvel

    def settings(self) -> dict[str, Any]:
        """The engine's numerical settings (for the run metadata and the leaderboard)."""
        return {"timestep": self.timestep, **self.options}

    def close(self) -> None:
        """Disconnect the engine's PyBullet client (the engine is unusable afterwards)."""
        if getattr(self, "cid", None) is not None:
            try:
                self.pb.disconnect(physicsClientId=self.cid)
            except Exception:  # already gone (interpreter shutdown)
                pass
            self.cid = None

    def __del__(self):
        self.close()
