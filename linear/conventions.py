"""Conventions of the rig, stated once.

Axes (Meijaard et al. 2007, section 2)
    Origin at the rear-wheel contact point in the upright reference configuration;
    ``x`` forward, ``y`` to the right, ``z`` down. Roll ``phi`` (rear-frame lean) and
    steer ``delta`` are positive to the right; yaw ``psi`` (heading of the rear frame,
    about the downward ``z`` axis) is positive to the right. ``lambda`` is the steer-axis
    tilt from the vertical, positive with the top of the axis leaning backward.

MuJoCo frame
    The MJCF model uses ``x`` forward, ``y`` to the left, ``z`` up: a rotation of pi
    about ``x``, ``(x, y, z)_mj = (x, -y, -z)_meijaard``. Under it a vector's ``y`` and
    ``z`` change sign, an inertia tensor's ``Ixy`` and ``Ixz`` change sign (``Iyz`` does
    not), roll about ``+x`` keeps its sign, and yaw about ``+z_mj`` is ``-psi``. The steer
    hinge axis is the steer axis pointing *down* in MuJoCo coordinates,
    ``(sin lambda, 0, -cos lambda)``, so a positive hinge angle is a positive (right)
    steer ``delta`` of Meijaard. Angles in the MJCF are radians
    (``<compiler angle="radian"/>``).

Linear state
    Second-order coordinates ``q = [phi, delta]`` (rad). First-order state
    ``x = [phi, delta, phi_dot, delta_dot]`` (rad, rad, rad/s, rad/s) — the assignment's
    ``[rho, omega, phi, delta]`` reordered with ``rho = phi_dot``, ``omega = delta_dot``.
    The eigenmotion system of assignment task (e) appends yaw ``psi`` (rad) and the
    lateral position ``y`` (m) of the rear contact point: ``[phi, delta, phi_dot,
    delta_dot, psi, y]``; the forward position is ``x = v t``.

Recorded traces
    Every engine (MuJoCo, the exact model) records the traces of :data:`TRACE_UNITS`
    (names and units), in Meijaard's axes and signs; a bicycle whose lean exceeds
    :data:`DEFAULT_FALL_ANGLE` counts as fallen in either engine.

Speed
    ``v`` (m/s) is the forward speed of the rear-wheel contact point; the rear wheel spins
    at ``-v / rR`` about its axle ``y`` (Meijaard's ``theta_R`` rate).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np

__all__ = [
    "STATE_NAMES",
    "STATE_UNITS",
    "EIGENMOTION_STATE_NAMES",
    "EIGENMOTION_STATE_UNITS",
    "MEIJAARD_TO_MUJOCO",
    "vector_to_mujoco",
    "inertia_to_mujoco",
    "steer_axis_mujoco",
    "TRACE_UNITS",
    "TRACE_NAMES",
    "DEFAULT_FALL_ANGLE",
    "TraceAccess",
]

STATE_NAMES: tuple[str, ...] = ("phi", "delta", "phi_dot", "delta_dot")
STATE_UNITS: tuple[str, ...] = ("rad", "rad", "rad/s", "rad/s")
EIGENMOTION_STATE_NAMES: tuple[str, ...] = (*STATE_NAMES, "psi", "y")
EIGENMOTION_STATE_UNITS: tuple[str, ...] = (*STATE_UNITS, "rad", "m")

#: Lean (rad) beyond which a bicycle counts as fallen, in every engine.
DEFAULT_FALL_ANGLE = math.radians(60.0)

#: Traces every engine records, and their units.
TRACE_UNITS: dict[str, str] = {
    "t": "s",
    "roll": "rad",
    "steer": "rad",
    "roll_rate": "rad/s",
    "steer_rate": "rad/s",
    "yaw": "rad",
    "yaw_rate": "rad/s",
    "pitch": "rad",
    "speed": "m/s",
    "x": "m",
    "y": "m",
    "rear_wheel": "rad",
    "front_wheel": "rad",
    "energy": "J",
    "slip_rear": "m/s",
    "slip_front": "m/s",
    "slip": "m/s",
    "steer_torque": "N m",
}
TRACE_NAMES: tuple[str, ...] = tuple(TRACE_UNITS)


class TraceAccess:
    """What every engine's result offers over its ``traces`` and ``status`` attributes."""

    traces: dict[str, np.ndarray]
    status: str

    @property
    def fallen(self) -> bool:
        """True if the bicycle fell over before the requested duration."""
        return self.status == "fallen"

    @property
    def t(self) -> np.ndarray:
        """Record times (s)."""
        return self.traces["t"]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.traces[name]


#: Rotation taking Meijaard coordinates to MuJoCo's z-up coordinates (built on first use,
#: so that importing this module does not import numpy).
MEIJAARD_TO_MUJOCO: np.ndarray


def __getattr__(name: str) -> Any:
    if name == "MEIJAARD_TO_MUJOCO":
        import numpy as np

        value = np.diag([1.0, -1.0, -1.0])
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _rotation() -> np.ndarray:
    """:data:`MEIJAARD_TO_MUJOCO` (a global name lookup does not call ``__getattr__``)."""
    r = globals().get("MEIJAARD_TO_MUJOCO")
    return r if r is not None else __getattr__("MEIJAARD_TO_MUJOCO")


def vector_to_mujoco(v: np.ndarray) -> np.ndarray:
    """Express a vector (or array of vectors, last axis 3) of Meijaard axes in MuJoCo axes.

    Parameters
    ----------
    v : ndarray, shape (..., 3)
        Vector in Meijaard's axes (any unit, kept: the rotation is dimensionless).
    """
    import numpy as np

    return np.asarray(v, dtype=float) @ _rotation().T


def inertia_to_mujoco(inertia: np.ndarray) -> np.ndarray:
    """Express a 3x3 inertia tensor (kg m^2) of Meijaard axes in MuJoCo axes.

    Parameters
    ----------
    inertia : ndarray, shape (..., 3, 3)
        Inertia tensor (kg m^2) in Meijaard's axes.
    """
    import numpy as np

    r = _rotation()
    return r @ np.asarray(inertia, dtype=float) @ r.T


def steer_axis_mujoco(lam: float) -> np.ndarray:
    """Unit steer-axis direction, pointing down, in MuJoCo axes.

    Parameters
    ----------
    lam : float
        Steer-axis tilt ``lambda`` (rad).
    """
    import numpy as np

    return vector_to_mujoco(np.array([np.sin(lam), 0.0, np.cos(lam)]))
