"""First-order state-space forms of the linear bicycle (assignment tasks a and e).

Lateral system (task a), state ``x = [phi, delta, phi_dot, delta_dot]``
(rad, rad, rad/s, rad/s), input ``f = [T_phi, T_delta]`` (N m)::

    x' = A(v) x + Bu f,   A = [[0, I], [-M^-1 (g K0 + v^2 K2), -v M^-1 C1]],
                          Bu = [[0], [M^-1]].

Eigenmotion system (task e) appends the kinematic coordinates: yaw ``psi`` (rad) and
the lateral position ``y`` (m) of the rear contact point, linearised about straight
running along ``x`` (Meijaard 2007 eq. 4, the assignment's eq. 2)::

    psi' = A_k delta' + B_k v delta,    y' = v psi,    x = v t.
"""

from __future__ import annotations

import numpy as np

from whipple.errors import InputError

from .canonical import CanonicalMatrices, Params, canonical, kinematic_coefficients
from .conventions import EIGENMOTION_STATE_NAMES, STATE_NAMES

__all__ = [
    "STATE_NAMES",
    "EIGENMOTION_STATE_NAMES",
    "state_matrices",
    "eigenmotion_matrix",
    "eigenmotion",
]


def _mats(p: Params | CanonicalMatrices) -> CanonicalMatrices:
    return p if isinstance(p, CanonicalMatrices) else canonical(p)


def state_matrices(
    p: Params | CanonicalMatrices, speeds: float | np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """State and input matrices of the lateral system.

    Parameters
    ----------
    p : ParameterSet, mapping or CanonicalMatrices
        One bicycle.
    speeds : float or array_like
        Forward speeds (m/s).

    Returns
    -------
    A : ndarray, shape (..., 4, 4)
        State matrix (1/s and 1/s^2 entries) for the state order of
        :data:`linear.conventions.STATE_NAMES`.
    Bu : ndarray, shape (4, 2)
        Input matrix for ``[T_phi, T_delta]`` (1/(kg m^2)).
    """
    m = _mats(p)
    v = np.asarray(speeds, dtype=float)[..., None, None]
    minv = np.linalg.inv(m.M)
    a = np.zeros((*v.shape[:-2], 4, 4))
    a[..., 0:2, 2:4] = np.eye(2)
    a[..., 2:4, 0:2] = -minv @ (np.asarray(m.g) * m.K0 + v**2 * m.K2)
    a[..., 2:4, 2:4] = -v * (minv @ m.C1)
    bu = np.zeros((4, 2))
    bu[2:4] = minv
    return a, bu


def eigenmotion_matrix(p: Params, speed: float) -> np.ndarray:
    """State matrix (6x6) of the eigenmotion system of task (e).

    Parameters
    ----------
    p : ParameterSet or mapping
        One bicycle.
    speed : float
        Forward speed ``v`` (m/s).

    Returns
    -------
    ndarray, shape (6, 6)
        For the state :data:`linear.conventions.EIGENMOTION_STATE_NAMES`.
    """
    a4, _ = state_matrices(p, speed)
    ak, bk = kinematic_coefficients(p)
    a = np.zeros((6, 6))
    a[:4, :4] = a4
    a[4, 1] = bk * speed  # psi' = B v delta + A delta'
    a[4, 3] = ak
    a[5, 4] = speed  # y' = v psi
    return a


def eigenmotion(
    p: Params,
    speed: float,
    eigenvalue: complex,
    eigenvector: np.ndarray,
    t: np.ndarray,
    amplitude: float = 1.0,
) -> dict[str, np.ndarray]:
    """Time history of one complete eigenmotion (lean, steer, yaw and contact path).

    The lateral motion is ``Re(a q0 e^{s t})``; yaw and lateral position follow from
    integrating the kinematic equations exactly, with ``psi(0)`` and ``y(0)`` chosen so
    that they too are pure exponentials (``s != 0``): ``psi0 = (A_k s + B_k v) delta0 /
    s`` and ``y0 = v psi0 / s``.

    Parameters
    ----------
    p : ParameterSet or mapping
        One bicycle.
    speed : float
        Forward speed ``v`` (m/s).
    eigenvalue : complex
        Eigenvalue ``s`` (1/s), non-zero.
    eigenvector : ndarray, shape (4,)
        State eigenvector ``[phi0, delta0, s phi0, s delta0]``.
    t : ndarray
        Times (s).
    amplitude : float, optional
        Scale ``a`` of the eigenvector (rad of the normalised vector).

    Returns
    -------
    dict of str to ndarray
        ``t`` (s), ``phi``, ``delta``, ``psi`` (rad), ``x``, ``y`` (m) of the rear
        contact point in Meijaard axes (``x = v t``).
    """
    s = complex(eigenvalue)
    if s == 0:
        raise InputError("eigenvalue: must be non-zero for an eigenmotion")
    ak, bk = kinematic_coefficients(p)
    t = np.asarray(t, dtype=float)
    e = amplitude * np.exp(s * t)
    phi0, delta0 = complex(eigenvector[0]), complex(eigenvector[1])
    psi0 = (ak * s + bk * speed) * delta0 / s
    y0 = speed * psi0 / s
    return {
        "t": t,
        "phi": (phi0 * e).real,
        "delta": (delta0 * e).real,
        "psi": (psi0 * e).real,
        "x": speed * t,
        "y": (y0 * e).real,
    }
