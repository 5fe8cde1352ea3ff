"""Drake (pydrake's ``MultibodyPlant``) stepping the Whipple bicycle.

The four bodies are built through Drake's Python API from the frames, masses, inertias
and joint axes of :class:`whipple.sim.kinematics.Geometry` (itself read from the MJCF
that :func:`whipple.models.mjcf.build` generates from the parameter set), in MuJoCo's
z-up world: the rear frame on Drake's quaternion floating joint, the rear wheel and the
front frame (steer) on revolute joints, the front wheel on a revolute joint of the
front frame, and a joint actuator on the steer hinge (the steer torque, Meijaard
sign, as the MJCF's motor).

Contact (chosen by the experiments of ``docs/engines/drake.md``): each tyre is a thin
ellipsoid of semi-axes ``(r, tyre_half_width, r)`` (the MJCF's tyre) with point contact
on a half space, a stiff tyre (``stiffness``) on a ground ``ground_ratio`` times
stiffer (Drake combines the two in series), Coulomb friction ``friction`` and the
discrete contact solver ``solver`` (``"tamsi"``, the default, ``"sap"``,
``"similar"`` or ``"lagged"``). TAMSI regularises friction with the stiction tolerance
``stiction_tolerance`` (m/s): a sideways creep, measured as a weave bias of about
0.15 1/s per m/s of tolerance (1.4e-5 1/s at the default 1e-4 m/s) that does not
vanish with the step. The error of the default set-up is the step's, first order (it
halves with the step, as MuJoCo's).

State translation (:mod:`whipple.sim.engines.multibody`): Drake's floating joint holds
``(qw, qx, qy, qz, x, y, z)`` and the angular velocity in *world* coordinates, MuJoCo's
free joint the angular velocity in body coordinates; the joint angles are the same
(same axes, same signs).
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from whipple.errors import InputError, RunError
from whipple.linear.parameters import ParameterSet

from .multibody import StepEngine, choice_setting, positive_setting

__all__ = ["DrakeEngine", "DrakeSolverError", "SOLVERS", "TYRES", "CONTACTS"]

#: Discrete contact solvers (``solver`` setting) and Drake's names for them.
SOLVERS = ("sap", "tamsi", "similar", "lagged")
#: Contact models (``contact`` setting): point contact, or compliant-hydroelastic tyres
#: on a rigid-hydroelastic ground (point contact where hydroelastic has no answer).
CONTACTS = ("point", "hydroelastic")
#: Tyre shapes (``tyre`` setting): the thin ellipsoid, a thin cylinder, a sphere.
TYRES = ("ellipsoid", "cylinder", "sphere")


class DrakeSolverError(RunError):
    """Drake's discrete contact solver failed to converge on a step (exit 3)."""


def _rotate(quat, vec, inverse: bool = False) -> tuple[float, float, float]:
    """``R(quat) vec`` (or ``R^T vec``) for a unit quaternion ``(w, x, y, z)``, in floats."""
    w, x, y, z = (float(c) for c in quat)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    if inverse:
        x, y, z = -x, -y, -z
    a, b, c = (float(e) for e in vec)
    # t = 2 q x v; v' = v + w t + q x t
    tx, ty, tz = 2.0 * (y * c - z * b), 2.0 * (z * a - x * c), 2.0 * (x * b - y * a)
    return (
        a + w * tx + (y * tz - z * ty),
        b + w * ty + (z * tx - x * tz),
        c + w * tz + (x * ty - y * tx),
    )


class DrakeEngine(StepEngine):
    """The bicycle in a discrete Drake ``MultibodyPlant`` (point contact, thin tyres).

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    timestep : float
        The plant's discrete step (s).
    solver : {'sap', 'tamsi', 'similar', 'lagged'}
        Drake's discrete contact approximation.
    tyre : {'ellipsoid', 'cylinder', 'sphere'}
        Tyre shape: ellipsoid ``(r, tyre_half_width, r)``, cylinder of radius ``r`` and
        half width ``tyre_half_width``, or sphere of radius ``r``.
    tyre_half_width : float
        Half width of the ellipsoid or cylinder tyre (m).
    stiffness : float
        Point-contact stiffness of the tyres (N/m).
    ground_ratio : float
        Ground stiffness over tyre stiffness (dimensionless; in series with the tyre).
    dissipation : float
        Hunt-Crossley dissipation of the tyres (s/m; TAMSI, similar, lagged).
    relaxation_time : float
        Linear Kelvin-Voigt relaxation time of the contact (s; SAP).
    friction : float
        Coulomb friction coefficient, static and dynamic (dimensionless).
    stiction_tolerance : float
        Friction regularisation speed of TAMSI (m/s).
    near_rigid_threshold : float
        SAP's near-rigid regime threshold (dimensionless; 0 disables).
    contact : {'point', 'hydroelastic'}
        Point contact, or compliant-hydroelastic tyres on a rigid-hydroelastic ground.
    hydroelastic_modulus : float
        Hydroelastic modulus of the tyres (Pa; ``contact='hydroelastic'``).
    resolution_hint : float
        Edge length of the tyres' hydroelastic mesh (m; ``contact='hydroelastic'``).
    """

    name = "drake"

    def __init__(
        self,
        p: ParameterSet,
        timestep: float = 5e-5,
        solver: str = "tamsi",
        tyre: str = "ellipsoid",
        tyre_half_width: float = 1e-4,
        stiffness: float = 1e9,
        ground_ratio: float = 1e6,
        dissipation: float = 1.0,
        relaxation_time: float = 1e-4,
        friction: float = 2.0,
        stiction_tolerance: float = 1e-4,
        near_rigid_threshold: float = 1e-3,
        contact: str = "point",
        hydroelastic_modulus: float = 1e8,
        resolution_hint: float = 5e-3,
    ):
        super().__init__(p, timestep)
        self.solver = choice_setting("solver", solver, SOLVERS)
        self.tyre = choice_setting("tyre", tyre, TYRES)
        self.tyre_half_width = positive_setting("tyre_half_width", tyre_half_width)
        self.stiffness = positive_setting("stiffness", stiffness)
        self.ground_ratio = positive_setting("ground_ratio", ground_ratio)
        self.dissipation = positive_setting("dissipation", dissipation)
        self.relaxation_time = positive_setting("relaxation_time", relaxation_time, zero=True)
        self.friction = positive_setting("friction", friction)
        self.stiction_tolerance = positive_setting("stiction_tolerance", stiction_tolerance)
        self.near_rigid_threshold = positive_setting(
            "near_rigid_threshold", near_rigid_threshold, zero=True
        )
        self.contact = choice_setting("contact", contact, CONTACTS)
        self.hydroelastic_modulus = positive_setting("hydroelastic_modulus", hydroelastic_modulus)
        self.resolution_hint = positive_setting("resolution_hint", resolution_hint)
        # Drake warns that a half space takes no part in deformable contact (there is
        # none here): quiet its logger while the model is built.
        import pydrake.multibody.plant  # noqa: F401  (sets up the "drake" logger)

        drake_log = logging.getLogger("drake")
        level = drake_log.level
        drake_log.setLevel(logging.ERROR)
        try:
            self._build()
        finally:
            drake_log.setLevel(level)

    # -- the model ------------------------------------------------------------------
    def _build(self) -> None:
        from pydrake.geometry import (
            AddCompliantHydroelasticProperties,
            AddRigidHydroelasticProperties,
            Cylinder,
            Ellipsoid,
            HalfSpace,
            ProximityProperties,
            Sphere,
        )
        from pydrake.math import RigidTransform, RotationMatrix
        from pydrake.multibody.plant import (
            AddMultibodyPlantSceneGraph,
            ContactModel,
            CoulombFriction,
            DiscreteContactApproximation,
        )
        from pydrake.multibody.tree import (
            FixedOffsetFrame,
            RevoluteJoint,
            RotationalInertia,
            SpatialInertia,
        )
        from pydrake.systems.analysis import Simulator
        from pydrake.systems.framework import DiagramBuilder

        g = self.geometry
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=self.timestep)
        plant.set_discrete_contact_approximation(
            {
                "sap": DiscreteContactApproximation.kSap,
                "tamsi": DiscreteContactApproximation.kTamsi,
                "similar": DiscreteContactApproximation.kSimilar,
                "lagged": DiscreteContactApproximation.kLagged,
            }[self.solver]
        )
        bodies = []
        for k, name in enumerate(("rear_frame", "rear_wheel", "front_frame", "front_wheel")):
            i = g.inertia[k]
            rot = RotationalInertia(i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])
            m = SpatialInertia.MakeFromCentralInertia(float(g.mass[k]), g.com[k], rot)
            bodies.append(plant.AddRigidBody(name, m))
        rear, rwheel, front, fwheel = bodies

        def frame(body, name, pos):
            x = RigidTransform(np.asarray(pos, dtype=float))
            return plant.AddFrame(FixedOffsetFrame(name, body.body_frame(), x))

        self._joints = {
            "rear_wheel": plant.AddJoint(
                RevoluteJoint("rear_wheel", rear.body_frame(), rwheel.body_frame(), g.rear_axle)
            ),
            "steer": plant.AddJoint(
                RevoluteJoint(
                    "steer",
                    frame(rear, "steer_on_rear", g.front_pos + g.steer_anchor),
                    frame(front, "steer_on_front", g.steer_anchor),
                    g.steer_axis,
                )
            ),
            "front_wheel": plant.AddJoint(
                RevoluteJoint(
                    "front_wheel",
                    frame(front, "front_axle", g.front_wheel_pos),
                    fwheel.body_frame(),
                    g.front_axle,
                )
            ),
        }
        plant.AddJointActuator("steer_torque", self._joints["steer"])
        plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -g.gravity])

        def props(stiffness, tyre=False):
            pp = ProximityProperties()
            if self.contact == "hydroelastic":
                if tyre:
                    AddCompliantHydroelasticProperties(
                        self.resolution_hint, self.hydroelastic_modulus, pp
                    )
                else:
                    AddRigidHydroelasticProperties(pp)
            pp.AddProperty("material", "point_contact_stiffness", stiffness)
            pp.AddProperty("material", "hunt_crossley_dissipation", self.dissipation)
            pp.AddProperty("material", "relaxation_time", self.relaxation_time)
            pp.AddProperty(
                "material", "coulomb_friction", CoulombFriction(self.friction, self.friction)
            )
            return pp

        plant.RegisterCollisionGeometry(
            plant.world_body(),
            RigidTransform(),
            HalfSpace(),
            "ground",
            props(self.stiffness * self.ground_ratio),
        )
        for body, axle, radius in (
            (rwheel, g.rear_axle, g.r_rear),
            (fwheel, g.front_axle, g.r_front),
        ):
            if not np.allclose(axle, [0.0, 1.0, 0.0]):
                raise InputError("bike: the wheel axles must be the bodies' y axes")
            w = self.tyre_half_width
            if self.tyre == "ellipsoid":
                shape, pose = Ellipsoid(radius, w, radius), RigidTransform()
            elif self.tyre == "cylinder":
                # Drake's cylinder is along its z axis: turn it onto the axle (y).
                shape = Cylinder(radius, 2.0 * w)
                pose = RigidTransform(RotationMatrix.MakeXRotation(math.pi / 2))
            else:
                shape, pose = Sphere(radius), RigidTransform()
            plant.RegisterCollisionGeometry(
                body, pose, shape, f"{body.name()}_tyre", props(self.stiffness, tyre=True)
            )
        if self.contact == "hydroelastic":
            plant.set_contact_model(ContactModel.kHydroelasticWithFallback)
        plant.set_stiction_tolerance(self.stiction_tolerance)
        plant.set_sap_near_rigid_threshold(self.near_rigid_threshold)
        plant.Finalize()
        self.plant = plant
        self.diagram = builder.Build()
        self._simulator = Simulator(self.diagram)
        self.context = self._simulator.get_mutable_context()
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self._rear = rear
        self._q0 = rear.floating_positions_start()
        self._v0 = rear.floating_velocities_start_in_v()
        self._qj = {n: j.position_start() for n, j in self._joints.items()}
        self._vj = {n: j.velocity_start() for n, j in self._joints.items()}
        self._actuation = plant.get_actuation_input_port()
        self._nq = plant.num_positions()
        self._k = 0

    # -- the StepEngine interface ---------------------------------------------------
    def set_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Put the plant in the MuJoCo-layout state ``qpos``, ``qvel``.

        Parameters
        ----------
        qpos : ndarray (nq,)
            Positions (m, unit quaternion, rad).
        qvel : ndarray (nv,)
            Velocities (m/s, rad/s; the free joint's angular velocity in body axes).
        """
        g = self.geometry
        f, fv = g.qadr["rear_frame"], g.vadr["rear_frame"]
        q = np.zeros(self.plant.num_positions())
        v = np.zeros(self.plant.num_velocities())
        quat = np.asarray(qpos[f + 3 : f + 7], float)
        q[self._q0 : self._q0 + 4] = quat / np.linalg.norm(quat)
        q[self._q0 + 4 : self._q0 + 7] = qpos[f : f + 3]
        v[self._v0 : self._v0 + 3] = _rotate(quat, qvel[fv + 3 : fv + 6])
        v[self._v0 + 3 : self._v0 + 6] = qvel[fv : fv + 3]
        for n in self._joints:
            q[self._qj[n]] = qpos[g.qadr[n]]
            v[self._vj[n]] = qvel[g.vadr[n]]
        self.context.SetTime(0.0)
        self.plant.SetPositions(self.plant_context, q)
        self.plant.SetVelocities(self.plant_context, v)
        self._fixed = self._actuation.FixValue(self.plant_context, np.zeros(1))
        self._torque = 0.0
        self._simulator.Initialize()
        self._k = 0

    def step(self, steer_torque: float) -> None:
        """Advance one discrete step of the plant with a steer torque.

        Parameters
        ----------
        steer_torque : float
            Torque about the steer axis on the front frame (N m, Meijaard sign).
        """
        tau = float(steer_torque)
        if tau != self._torque:  # writing the port invalidates the plant's caches
            self._fixed.GetMutableData().get_mutable_value().SetAtIndex(0, tau)
            self._torque = tau
        self._k += 1
        try:
            self._simulator.AdvanceTo(self._k * self.timestep)
        except RuntimeError as exc:
            text = str(exc).strip() or type(exc).__name__
            first = text.splitlines()[0].split(". ")[0]
            raise DrakeSolverError(
                f"drake: the {self.solver} solver gave up at step {self._k} "
                f"(t = {self._k * self.timestep:.6g} s, step {self.timestep:g} s): {first}"
            ) from None

    def get_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The plant's state in MuJoCo layout: ``qpos`` (nq,), ``qvel`` (nv,)."""
        g = self.geometry
        x = self.plant.GetPositionsAndVelocities(self.plant_context)
        q, v = x[: self._nq], x[self._nq :]
        f, fv = g.qadr["rear_frame"], g.vadr["rear_frame"]
        qpos, qvel = np.zeros(self.nq), np.zeros(self.nv)
        quat = q[self._q0 : self._q0 + 4]
        qpos[f : f + 3] = q[self._q0 + 4 : self._q0 + 7]
        qpos[f + 3 : f + 7] = quat
        qvel[fv : fv + 3] = v[self._v0 + 3 : self._v0 + 6]
        qvel[fv + 3 : fv + 6] = _rotate(quat, v[self._v0 : self._v0 + 3], inverse=True)
        for n in self._joints:
            qpos[g.qadr[n]] = q[self._qj[n]]
            qvel[g.vadr[n]] = v[self._vj[n]]
        return qpos, qvel

    def settings(self) -> dict[str, Any]:
        """The plant's numerical and contact settings (run metadata, leaderboard)."""
        return {
            "timestep": self.timestep,
            "solver": self.solver,
            "tyre": self.tyre,
            "tyre_half_width": self.tyre_half_width,
            "stiffness": self.stiffness,
            "ground_ratio": self.ground_ratio,
            "dissipation": self.dissipation,
            "relaxation_time": self.relaxation_time,
            "friction": self.friction,
            "stiction_tolerance": self.stiction_tolerance,
            "near_rigid_threshold": self.near_rigid_threshold,
            "contact": self.contact,
            "hydroelastic_modulus": self.hydroelastic_modulus,
            "resolution_hint": self.resolution_hint,
        }
