"""Initial states: upright rolling at speed ``v`` plus a perturbation, consistent with contact.

The initial configuration has the rear contact point at the origin, heading along ``+x``,
the given lean ``phi`` and steer ``delta``, and the rear-frame pitch that puts both tyres
on the ground. The initial velocities satisfy the six no-slip conditions of the two
contact points exactly (knife-edge wheels) together with the given lean rate, steer rate
and rolling speed of the rear wheel, so the rollout starts without a contact transient
(up to the sub-micrometre penetration of the soft contact).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import mujoco
import numpy as np
from scipy.optimize import brentq, newton

from whipple.errors import InputError
from whipple.linear.parameters import ParameterSet

from .kinematics import Geometry, contact_points, contact_velocities, observe
from .theory import MODE_NAMES, linear_modes

__all__ = ["DEFAULT_KICK", "Perturbation", "initial_state"]

#: The start of a rollout where none is given (``whipple simulate`` without a start
#: option, :func:`whipple.simulate` without ``perturbation``): a roll-rate kick (rad/s).
DEFAULT_KICK = 0.5


@dataclass(frozen=True)
class Perturbation:
    """Deviation from upright straight rolling at the start of a rollout.

    Attributes
    ----------
    roll, steer : float
        Lean ``phi`` and steer ``delta`` angles (rad, positive to the right).
    roll_rate, steer_rate : float
        Their rates (rad/s).
    label : str
        How it was made (for metadata), e.g. ``"kick"`` or ``"eigenmode weave 0.01"``.
    """

    roll: float = 0.0
    steer: float = 0.0
    roll_rate: float = 0.0
    steer_rate: float = 0.0
    label: str = "explicit"

    def __post_init__(self) -> None:
        for key in ("roll", "steer", "roll_rate", "steer_rate"):
            val = getattr(self, key)
            if not math.isfinite(val):
                raise InputError(f"{key}: must be finite, got {val!r}")
        if abs(self.roll) >= 1.2:
            raise InputError(f"roll: initial lean {self.roll!r} rad is not below 1.2 rad")
        if abs(self.steer) >= 1.2:
            raise InputError(f"steer: initial steer {self.steer!r} rad is not below 1.2 rad")

    @classmethod
    def kick(cls, roll_rate: float) -> Perturbation:
        """A roll-rate kick from upright.

        Parameters
        ----------
        roll_rate : float
            Initial roll rate (rad/s).

        Returns
        -------
        Perturbation
        """
        return cls(roll_rate=roll_rate, label=f"kick {roll_rate:g} rad/s")

    @classmethod
    def eigenmode(
        cls,
        p: ParameterSet,
        speed: float,
        mode: str = "weave",
        amplitude: float = 0.01,
        phase: float = 0.0,
    ) -> Perturbation:
        """The shape of a linear eigenmode.

        Parameters
        ----------
        p : ParameterSet
        speed : float
            Forward speed (m/s) of the linear model.
        mode : {'weave', 'capsize', 'castor'}
        amplitude : float
            Size of the larger of the lean and steer components (rad).
        phase : float
            Phase of the complex weave eigenvector at ``t = 0`` (rad); 0 puts the larger
            angle component at its maximum.

        Returns
        -------
        Perturbation
            ``amplitude * Re(exp(i phase) v)`` with ``v`` the eigenvector of
            :func:`sim.theory.linear_modes`.
        """
        if mode not in MODE_NAMES:
            raise InputError(f"mode: unknown eigenmode {mode!r} (choose weave, capsize, castor)")
        _, vec = linear_modes(p, speed)
        x = amplitude * np.real(np.exp(1j * phase) * vec[:, MODE_NAMES.index(mode)])
        return cls(*(float(v) for v in x), label=f"eigenmode {mode} {amplitude:g} rad")

    def as_dict(self) -> dict[str, object]:
        """Plain dict for metadata."""
        return asdict(self)


def _orientation(roll: float, pitch: float) -> np.ndarray:
    """Rotation (MuJoCo axes) of the rear frame with zero yaw: ``Rx(roll) Ry(pitch)``."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return rx @ ry


def _qpos(g: Geometry, nq: int, roll: float, steer: float, pitch: float) -> np.ndarray:
    rot = _orientation(roll, pitch)
    n = rot @ g.rear_axle
    down = np.array([0.0, 0.0, -1.0]) + n[2] * n
    down /= np.linalg.norm(down)
    q = np.zeros(nq)
    f = g.qadr["rear_frame"]
    q[f : f + 3] = -g.r_rear * down
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.ravel())
    q[f + 3 : f + 7] = quat
    q[g.qadr["steer"]] = steer
    return q


def initial_state(
    g: Geometry, nq: int, nv: int, speed: float, perturbation: Perturbation | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Contact-consistent ``qpos``, ``qvel`` for rolling at ``speed`` with a perturbation.

    Parameters
    ----------
    g : Geometry
        Geometry of the model.
    nq, nv : int
        Sizes of ``qpos`` and ``qvel``.
    speed : float
        Rolling speed of the rear wheel (m/s).
    perturbation : Perturbation, optional
        Lean, steer and their rates; ``None`` is upright.

    Returns
    -------
    qpos : ndarray (nq,)
    qvel : ndarray (nv,)

    Raises
    ------
    ValueError
        If no pitch puts both wheels on the ground for the given lean and steer.
    """
    pert = perturbation or Perturbation()

    def front_height(pitch: float) -> float:
        return float(contact_points(g, _qpos(g, nq, pert.roll, pert.steer, pitch)[None])[1][0, 2])

    try:
        try:  # secant from upright converges in a few steps for ordinary starts
            pitch = float(newton(front_height, 0.0, x1=1e-3, tol=1e-15, maxiter=30))
            if not (abs(pitch) < 0.6 and abs(front_height(pitch)) < 1e-12):
                raise RuntimeError
        except RuntimeError:
            pitch = brentq(front_height, -0.6, 0.6, xtol=1e-15, rtol=1e-15, maxiter=200)
    except ValueError:
        raise InputError(
            f"roll: no configuration with both wheels on the ground for lean {pert.roll!r} "
            f"rad and steer {pert.steer!r} rad"
        ) from None
    qpos = _qpos(g, nq, pert.roll, pert.steer, pitch)
    # Linear conditions on qvel: six no-slip components, lean rate, steer rate, speed.
    basis = np.eye(nv)
    qp = np.repeat(qpos[None], nv, axis=0)
    vr, vf, roll_speed = contact_velocities(g, qp, basis)
    obs = observe(g, qp, basis)
    a = np.vstack([vr.T, vf.T, obs["roll_rate"], obs["steer_rate"], roll_speed])
    b = np.zeros(a.shape[0])
    b[6:9] = [pert.roll_rate, pert.steer_rate, speed]
    qvel, *_ = np.linalg.lstsq(a, b, rcond=None)
    if np.linalg.norm(a @ qvel - b) > 1e-9 * max(1.0, abs(speed)):
        raise InputError("speed: cannot satisfy the rolling conditions for this start")
    return qpos, qvel
