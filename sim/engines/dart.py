"""The DART adapter (dartpy): the four Whipple bodies as a DART skeleton.

The skeleton is built through dartpy's API from :class:`~whipple.sim.kinematics.Geometry`
(the frames, masses, inertias and joint axes of the MJCF that
:func:`whipple.models.mjcf.build` generates from the parameter set), in MuJoCo's z-up
world: the rear frame on a ``FreeJoint``, the wheels on ``RevoluteJoint`` s about their
axles, the front frame on a ``RevoluteJoint`` about the steer axis through the MJCF's
hinge anchor. The ground is a ``PlaneShape`` on a welded body of its own skeleton. Only
the two tyres collide, and only with the ground.

DART's contact is rigid: each step solves a boxed LCP for the contact impulses (normal
and a pyramid of friction directions) after a semi-implicit Euler step of the
articulated dynamics, and corrects the penetration through an error-reduction velocity
(``erp`` of the depth per step, capped at ``max_erv``). Those contact-constraint
parameters are static members of ``dart::constraint::ContactConstraint`` that dartpy
does not bind; the adapter sets them through the exported C++ symbols
(:func:`_contact_params`) before a step whenever the process's last values differ from
its own, so two engines with different settings in one process do not disturb each
other.

State translation (module :mod:`~whipple.sim.engines.multibody`): DART's (6.20)
free-joint coordinates are the exponential coordinates of the rotation and the
translation, its velocities the angular velocity and the origin's linear velocity, both
in *world* coordinates (measured: a unit velocity coordinate gives the same unit world
velocity of the body); the MuJoCo layout has the angular velocity in body coordinates,
so ``omega_world = R omega_body``. The hinge angles and rates are the same numbers (same
axes).

The chosen set-up and the experiments behind it: ``docs/engines/dart.md``.
"""

from __future__ import annotations

import ctypes
import math
from typing import Any

import numpy as np

from whipple.errors import InputError, RunError
from whipple.linear.parameters import ParameterSet

from ..kinematics import quat_to_mat
from .multibody import StepEngine, choice_setting, positive_setting

__all__ = ["DartEngine", "TYRES", "DETECTORS", "SOLVERS", "DEFAULTS"]

#: Tyre shapes: a thin ellipsoid of semi-axes (r, w, r), a sphere of radius r, a
#: cylinder of radius r and width 2 w along the axle.
TYRES = ("ellipsoid", "sphere", "cylinder")
#: Collision detectors of DART (``fcl`` with FCL's primitive shapes and DART's contact
#: points, ``fcl-native`` with FCL's own contact points, ``fcl-mesh`` with meshes, DART's
#: own ``dart``, ``bullet``, ``ode``).
DETECTORS = ("fcl", "fcl-native", "fcl-mesh", "dart", "bullet", "ode")
#: Solvers of the contact problem: DART's boxed-LCP solvers (Dantzig pivoting, with PGS
#: as its fall-back, the default; PGS alone) and its friction-cone solvers (NSGS with
#: the Coulomb cone, FBF).
SOLVERS = ("dantzig", "pgs", "nsgs", "fbf")

#: The adapter's default settings (the ``defaults`` of its registry entry).
DEFAULTS: dict[str, Any] = {
    "timestep": 5e-4,
    "tyre": "ellipsoid",
    "tyre_half_width": 1e-4,
    "detector": "fcl",
    "solver": "dantzig",
    "friction": 2.0,
    "erp": 0.01,
    "max_erv": 1e-3,
    "cfm": 1e-5,
    "error_allowance": 0.0,
}


def _contact_params(erp: float, max_erv: float, cfm: float, allowance: float) -> None:
    """Set DART's (global, static) contact-constraint parameters through its C++ symbols."""
    lib = _library()
    for symbol, value in zip(_SETTERS, (erp, max_erv, cfm, allowance), strict=True):
        getattr(lib, symbol)(ctypes.c_double(value))
    _CURRENT[0] = (erp, max_erv, cfm, allowance)


#: The exported C++ static setters of ``dart::constraint::ContactConstraint`` (Itanium
#: mangling): error reduction parameter, its largest velocity, constraint force mixing,
#: error allowance.
_SETTERS = (
    "_ZN4dart10constraint17ContactConstraint26setErrorReductionParameterEd",
    "_ZN4dart10constraint17ContactConstraint28setMaxErrorReductionVelocityEd",
    "_ZN4dart10constraint17ContactConstraint24setConstraintForceMixingEd",
    "_ZN4dart10constraint17ContactConstraint17setErrorAllowanceEd",
)
_LIB: list = []
#: The contact parameters last set in this process (DART keeps one set for all worlds).
_CURRENT: list = [None]


def _library():
    """dartpy's shared library with the contact-parameter setters typed (loaded once)."""
    if not _LIB:
        import dartpy

        lib = ctypes.CDLL(dartpy.__file__)
        for name in _SETTERS:
            try:
                fn = getattr(lib, name)
            except AttributeError:
                raise RunError(
                    f"engine: this dartpy ({dartpy.__version__}) does not export {name} "
                    "(the adapter sets DART's contact parameters through it; tested with "
                    "dartpy 6.20.0)"
                ) from None
            fn.argtypes, fn.restype = [ctypes.c_double], None
        _LIB.append(lib)
    return _LIB[0]


def _quat_exp(q: np.ndarray) -> np.ndarray:
    """Rotation vector (rad) of a unit quaternion ``(w, x, y, z)``, angle in [0, pi]."""
    q = q if q[0] >= 0.0 else -q
    v = q[1:]
    n = math.sqrt(float(v @ v))
    if n < 1e-12:
        return 2.0 * v
    return (2.0 * math.atan2(n, float(q[0])) / n) * v


def _iso(rotation=None, translation=None):
    import dartpy as dart

    t = dart.math.Isometry3()
    t.set_identity()
    if rotation is not None:
        t.set_rotation(np.asarray(rotation, dtype=float))
    if translation is not None:
        t.set_translation(np.asarray(translation, dtype=float))
    return t


class DartEngine(StepEngine):
    """The Whipple bicycle in DART (dartpy), behind :class:`StepEngine`.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    timestep : float
        DART's time step (s).
    tyre : {'ellipsoid', 'sphere', 'cylinder'}
        Collision shape of the tyres (:data:`TYRES`).
    tyre_half_width : float
        Half width of the ellipsoid's or cylinder's tyre along the axle (m).
    detector : str
        Collision detector (:data:`DETECTORS`).
    solver : {'dantzig', 'pgs', 'nsgs', 'fbf'}
        Solver of the contact impulses (:data:`SOLVERS`).
    friction : float
        Friction coefficient of tyre on ground (dimensionless).
    erp : float
        Error-reduction parameter: fraction of the penetration depth corrected per step
        (dimensionless, in [0, 1]).
    max_erv : float
        Largest error-reduction velocity (m/s).
    cfm : float
        Constraint-force mixing of the contact rows (dimensionless, DART's units).
    error_allowance : float
        Penetration depth left uncorrected (m). The bicycle is put this deep into the
        ground by :meth:`set_state` (and its height read back without it by
        :meth:`get_state`), so that both tyres touch from the first step: DART reports
        no contact at a positive gap, and the first step of a leaning start lifts the
        lowest point of a knife-edge tyre by ``r (phi' h)^2 / 2`` (a free fall of
        ``g h^2`` follows, 9.8 um at 1 ms, measured).
    mjcf : None
        Accepted as :func:`~whipple.sim.engines.make_engine` passes it; a text is refused
        (the model is built from ``p``).
    """

    name = "dart"

    def __init__(
        self,
        p: ParameterSet,
        timestep: float = DEFAULTS["timestep"],
        tyre: str = DEFAULTS["tyre"],
        tyre_half_width: float = DEFAULTS["tyre_half_width"],
        detector: str = DEFAULTS["detector"],
        solver: str = DEFAULTS["solver"],
        friction: float = DEFAULTS["friction"],
        erp: float = DEFAULTS["erp"],
        max_erv: float = DEFAULTS["max_erv"],
        cfm: float = DEFAULTS["cfm"],
        error_allowance: float = DEFAULTS["error_allowance"],
        mjcf: str | None = None,
    ):
        import dartpy as dart

        if mjcf is not None:
            raise InputError(
                "mjcf: the dart engine builds its model from the parameter set; a given "
                "MJCF is only for the MuJoCo-family engines"
            )
        choice_setting("tyre", tyre, TYRES)
        choice_setting("detector", detector, DETECTORS)
        choice_setting("solver", solver, SOLVERS)
        for key, value in (("tyre_half_width", tyre_half_width), ("friction", friction)):
            positive_setting(key, value)
        for key, value in (
            ("erp", erp),
            ("max_erv", max_erv),
            ("cfm", cfm),
            ("error_allowance", error_allowance),
        ):
            positive_setting(key, value, zero=True)
        if erp > 1.0:
            raise InputError(f"erp: must be at most 1, got {erp!r}")
        if cfm < 1e-9:  # DART raises it to 1e-9 with a warning at every contact
            raise InputError(f"cfm: must be at least 1e-9 (DART's floor), got {cfm!r}")
        if detector == "ode" and tyre == "ellipsoid":
            raise InputError(
                "detector: 'ode' has no ellipsoid (DART puts a 1 cm sphere in its place); "
                "use tyre 'sphere' or 'cylinder', or another detector"
            )
        super().__init__(p, timestep)
        self._settings = {
            "timestep": self.timestep,
            "tyre": tyre,
            "tyre_half_width": float(tyre_half_width),
            "detector": detector,
            "solver": solver,
            "friction": float(friction),
            "erp": float(erp),
            "max_erv": float(max_erv),
            "cfm": float(cfm),
            "error_allowance": float(error_allowance),
        }
        self._contact = (float(erp), float(max_erv), float(cfm), float(error_allowance))
        self._sink = float(error_allowance)
        _library()  # a dartpy without the contact setters is refused here
        g = self.geometry
        world = dart.simulation.World()
        world.setTimeStep(self.timestep)
        world.setGravity([0.0, 0.0, -g.gravity])
        bike = dart.dynamics.Skeleton("bicycle")

        def inertia(k):
            return dart.dynamics.Inertia(float(g.mass[k]), g.com[k], g.inertia[k])

        free_props = dart.dynamics.FreeJointProperties()
        free_props.mName = "rear_frame"
        self.free, rear = bike.createFreeJointAndBodyNodePair(None, free_props)
        rear.setName("rear_frame")
        rear.setInertia(inertia(0))

        def hinge(parent, name, axis, parent_to_joint, child_to_joint, k):
            props = dart.dynamics.RevoluteJointProperties()
            props.mName = name
            props.mAxis = np.asarray(axis, dtype=float)
            props.mT_ParentBodyToJoint = _iso(translation=parent_to_joint)
            props.mT_ChildBodyToJoint = _iso(translation=child_to_joint)
            joint, body = bike.createRevoluteJointAndBodyNodePair(parent, props)
            body.setName(name if name != "steer" else "front_frame")
            body.setInertia(inertia(k))
            return joint, body

        zero = np.zeros(3)
        self.rear_wheel, rear_w = hinge(rear, "rear_wheel", g.rear_axle, zero, zero, 1)
        self.steer, front = hinge(
            rear, "steer", g.steer_axis, g.front_pos + g.steer_anchor, g.steer_anchor, 2
        )
        self.front_wheel, front_w = hinge(
            front, "front_wheel", g.front_axle, g.front_wheel_pos, zero, 3
        )
        for body in (rear, front):
            body.setCollidable(False)
        self._tyres = []
        for body, radius, axle in (
            (rear_w, g.r_rear, g.rear_axle),
            (front_w, g.r_front, g.front_axle),
        ):
            node = body.createShapeNode(self._tyre_shape(tyre, radius, tyre_half_width, axle))
            if tyre == "cylinder":  # DART's cylinder is along z: turn it onto the axle (y)
                node.setRelativeRotation(np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]]))
            node.createCollisionAspect()
            node.createDynamicsAspect().setFrictionCoeff(float(friction))
            node.getDynamicsAspect().setRestitutionCoeff(0.0)
            self._tyres.append(node)
        bike.disableSelfCollisionCheck()
        ground = dart.dynamics.Skeleton("ground")
        _, plane = ground.createWeldJointAndBodyNodePair()
        node = plane.createShapeNode(dart.dynamics.PlaneShape([0.0, 0.0, 1.0], 0.0))
        node.createCollisionAspect()
        node.createDynamicsAspect().setFrictionCoeff(float(friction))
        node.getDynamicsAspect().setRestitutionCoeff(0.0)
        ground.setMobile(False)
        world.addSkeleton(bike)
        world.addSkeleton(ground)
        world.setCollisionDetector(self._detector(detector))
        cs = world.getConstraintSolver()
        if solver == "pgs":  # DART's default: Dantzig, with PGS when it fails
            pgs = cs.getSecondaryBoxedLcpSolver()
            cs.setSecondaryBoxedLcpSolver(None)
            cs.setBoxedLcpSolver(pgs)
        elif solver == "nsgs":
            cs.setBoxedLcpSolver(dart.constraint.NsgsFrictionSolver())
        elif solver == "fbf":
            cs.setBoxedLcpSolver(dart.constraint.FbfFrictionSolver())
        self.world, self.bike = world, bike
        self._ndof = int(bike.getNumDofs())
        self._hinges = [
            (name, int(joint.getIndexInSkeleton(0)))
            for name, joint in (
                ("rear_wheel", self.rear_wheel),
                ("steer", self.steer),
                ("front_wheel", self.front_wheel),
            )
        ]
        self._quat = (1.0, 0.0, 0.0, 0.0)

    @staticmethod
    def _tyre_shape(tyre: str, radius: float, half_width: float, axle: np.ndarray):
        import dartpy as dart

        if tyre == "sphere":
            return dart.dynamics.SphereShape(float(radius))
        if tyre == "cylinder":
            if not np.allclose(np.abs(axle), [0.0, 1.0, 0.0]):
                raise InputError("tyre: the cylinder tyre needs the axle along y")
            return dart.dynamics.CylinderShape(float(radius), 2.0 * float(half_width))
        diameters = 2.0 * (float(radius) * (1.0 - np.abs(axle)) + float(half_width) * np.abs(axle))
        return dart.dynamics.EllipsoidShape(diameters)

    @staticmethod
    def _detector(name: str):
        import dartpy as dart

        c = dart.collision
        if name.startswith("fcl"):
            fcl = c.FCLCollisionDetector
            det = fcl()
            det.setPrimitiveShapeType(fcl.MESH if name == "fcl-mesh" else fcl.PRIMITIVE)
            if name == "fcl-native":
                det.setContactPointComputationMethod(fcl.ContactPointComputationMethod.FCL)
            return det
        if name == "dart":
            return c.DARTCollisionDetector()
        if name == "bullet":
            return c.BulletCollisionDetector()
        return c.OdeCollisionDetector()

    # -- the StepEngine interface ------------------------------------------------------
    def set_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Put the skeleton in the MuJoCo-layout state (module docstring).

        Parameters
        ----------
        qpos : ndarray (nq,)
            Positions (m, unit quaternion, rad).
        qvel : ndarray (nv,)
            Velocities (m/s, rad/s).
        """
        g = self.geometry
        f, fv = g.qadr["rear_frame"], g.vadr["rear_frame"]
        quat = np.asarray(qpos[f + 3 : f + 7], dtype=float)
        quat = quat / np.linalg.norm(quat)
        rot = quat_to_mat(quat)
        pos, vel = np.zeros(self._ndof), np.zeros(self._ndof)
        pos[:3], pos[3:6] = _quat_exp(quat), qpos[f : f + 3]
        pos[5] -= self._sink  # the tyres at DART's resting depth (added back on reading)
        vel[:3], vel[3:6] = rot @ qvel[fv + 3 : fv + 6], qvel[fv : fv + 3]
        for name, k in self._hinges:
            pos[k], vel[k] = qpos[g.qadr[name]], qvel[g.vadr[name]]
        self.bike.setPositions(pos)
        self.bike.setVelocities(vel)
        self._quat = tuple(float(c) for c in quat)
        self.world.setTime(0.0)

    def step(self, steer_torque: float) -> None:
        """One DART step with a steer torque.

        Parameters
        ----------
        steer_torque : float
            Torque about the steer axis on the front frame (N m, Meijaard-positive).
        """
        if _CURRENT[0] != self._contact:  # process-wide in DART: set when another differs
            _contact_params(*self._contact)
        self.steer.setForce(0, float(steer_torque))
        self.world.step()

    def get_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The skeleton's state in MuJoCo layout: ``qpos`` (nq,), ``qvel`` (nv,)."""
        g = self.geometry
        pos, vel = self.bike.getPositions().tolist(), self.bike.getVelocities().tolist()
        qpos, qvel = np.empty(self.nq), np.empty(self.nv)
        f, fv = g.qadr["rear_frame"], g.vadr["rear_frame"]
        ex, ey, ez = pos[0], pos[1], pos[2]
        angle = math.sqrt(ex * ex + ey * ey + ez * ez)
        s = math.sin(0.5 * angle) / angle if angle > 1e-12 else 0.5
        w, x, y, z = math.cos(0.5 * angle), s * ex, s * ey, s * ez
        p = self._quat
        if w * p[0] + x * p[1] + y * p[2] + z * p[3] < 0.0:  # keep the quaternion continuous
            w, x, y, z = -w, -x, -y, -z
        self._quat = (w, x, y, z)
        qpos[f : f + 7] = (pos[3], pos[4], pos[5] + self._sink, w, x, y, z)
        # body angular velocity: R^T omega_world (R of the quaternion), written out
        ox, oy, oz = vel[0], vel[1], vel[2]
        qvel[fv : fv + 6] = (
            vel[3],
            vel[4],
            vel[5],
            (1 - 2 * (y * y + z * z)) * ox + 2 * (x * y + w * z) * oy + 2 * (x * z - w * y) * oz,
            2 * (x * y - w * z) * ox + (1 - 2 * (x * x + z * z)) * oy + 2 * (y * z + w * x) * oz,
            2 * (x * z + w * y) * ox + 2 * (y * z - w * x) * oy + (1 - 2 * (x * x + y * y)) * oz,
        )
        for name, k in self._hinges:
            qpos[g.qadr[name]], qvel[g.vadr[name]] = pos[k], vel[k]
        return qpos, qvel

    def settings(self) -> dict[str, Any]:
        """The engine's numerical settings (for the run metadata and the leaderboard)."""
        return dict(self._settings)
