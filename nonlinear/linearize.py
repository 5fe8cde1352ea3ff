"""Linearisation of the exact model about upright straight running, by complex step.

With ``f`` the state derivative, the complex step ``Im f(x + i h e_j) / h`` with
``h = 1e-30`` is the partial derivative ``df/dx_j`` to rounding (no subtractive
cancellation, truncation error of order ``h^2``; Squire & Trapp 1998). The pitch follows
the perturbed roll and steer through the holonomic constraint (solved in complex
arithmetic), so the derivatives are those of the constrained system.

About the upright reference state at speed ``v`` (roll, steer and their rates zero,
rear-wheel rate ``-v / rR``) the roll and steer equations of the exact model are, to
first order, Meijaard et al.'s (2007) ``M q'' + v C1 q' + (g K0 + v^2 K2) q = f``:

* ``d(q'')/d(T) = M^-1`` (torques ``f = [T_phi, T_delta]``),
* ``d(q'')/d(q) = -M^-1 (g K0 + v^2 K2)``, evaluated at ``v = 0`` and ``v = 1 m/s``,
* ``d(q'')/d(q') = -M^-1 v C1`` at ``v = 1 m/s``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from whipple.linear.parameters import ParameterSet

from .model import PITCH, ROLL, STEER, Whipple

__all__ = ["STEP", "LinearisedMatrices", "jacobian", "canonical_matrices", "state_matrix"]

#: Complex step (dimensionless in units of each state entry).
STEP = 1e-30


@dataclass(frozen=True)
class LinearisedMatrices:
    """Canonical matrices recovered from the exact model (units as in Meijaard 2007).

    Attributes
    ----------
    M : ndarray, shape (2, 2)
        Mass matrix (kg m^2).
    C1 : ndarray, shape (2, 2)
        Velocity-sensitivity matrix (kg m^2 / m = kg m).
    K0 : ndarray, shape (2, 2)
        Gravity stiffness per unit g (kg m).
    K2 : ndarray, shape (2, 2)
        Velocity-squared stiffness (kg).
    rear_wheel_row : ndarray, shape (12,)
        Derivatives of the rear-wheel acceleration with respect to (roll, steer, roll
        rate, steer rate, T_phi, T_delta), at 0 and at 1 m/s: zero to rounding (the speed
        decouples from roll and steer at first order).
    """

    M: np.ndarray
    C1: np.ndarray
    K0: np.ndarray
    K2: np.ndarray
    rear_wheel_row: np.ndarray


def _model(p: ParameterSet | Whipple) -> Whipple:
    return p if isinstance(p, Whipple) else Whipple(p)


def jacobian(p: ParameterSet | Whipple, speed: float) -> np.ndarray:
    """Derivatives of (roll'', steer'', theta_R'') about upright straight running.

    Parameters
    ----------
    p : ParameterSet or Whipple
    speed : float
        Forward speed (m/s).

    Returns
    -------
    ndarray, shape (3, 6)
        Columns: roll (1/s^2), steer (1/s^2), roll rate (1/s), steer rate (1/s),
        lean torque and steer torque (1/(kg m^2)).
    """
    model = _model(p)
    y = [0.0] * 11
    y[10] = -float(speed) / model.rR
    out = np.zeros((3, 6))
    for j, idx in enumerate((ROLL, STEER, 8, 9)):
        yy = [complex(a) for a in y]
        yy[idx] += 1j * STEP
        if idx in (ROLL, STEER):
            yy[PITCH] = model.pitch(yy[ROLL], yy[STEER])
        d = model.derivative(yy)
        out[:, j] = [d[8].imag / STEP, d[9].imag / STEP, d[10].imag / STEP]
    for j in range(2):
        torque = [0.0, 0.0]
        torque[j] = 1j * STEP
        d = model.derivative([complex(a) for a in y], torque[0], torque[1])
        out[:, 4 + j] = [d[8].imag / STEP, d[9].imag / STEP, d[10].imag / STEP]
    return out


def canonical_matrices(p: ParameterSet | Whipple) -> LinearisedMatrices:
    """M, C1, K0, K2 of the exact model's linearisation (see the module docstring).

    Parameters
    ----------
    p : ParameterSet or Whipple
        The bicycle.
    """
    model = _model(p)
    j0 = jacobian(model, 0.0)
    j1 = jacobian(model, 1.0)
    m = np.linalg.inv(j0[:2, 4:6])
    k0 = -m @ j0[:2, 0:2] / model.g
    k2 = -m @ j1[:2, 0:2] - model.g * k0
    c1 = -m @ j1[:2, 2:4]
    row = np.concatenate([j0[2], j1[2]])
    return LinearisedMatrices(M=m, C1=c1, K0=k0, K2=k2, rear_wheel_row=row)


def state_matrix(p: ParameterSet | Whipple, speed: float) -> np.ndarray:
    """State matrix ``A`` of ``x' = A x``, ``x = [roll, steer, roll rate, steer rate]``.

    Parameters
    ----------
    p : ParameterSet or Whipple
    speed : float
        Forward speed (m/s).

    Returns
    -------
    ndarray, shape (4, 4)
        Directly from the exact model's complex-step Jacobian (1/s^2, 1/s).
    """
    j = jacobian(p, speed)
    a = np.zeros((4, 4))
    a[0, 2] = a[1, 3] = 1.0
    a[2:, :] = j[:2, :4]
    return a
