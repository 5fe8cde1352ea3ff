"""Linear reference used by the simulator, from :mod:`linear` (the one source of truth).

Columns are ordered as ``MODE_NAMES = ("weave", "weave", "capsize", "castor")``
(:mod:`linear.eigen`). :func:`_order` puts an arbitrary numerical spectrum (MuJoCo's
linearisation) into the same order: the oscillatory pair first (``Im >= 0`` first),
then the real eigenvalues, largest first; where all four are real, by real part, largest
first. Where all four are real or form two pairs, :func:`sim.linearize.linearise` then
takes the theory's columns by nearest match, since which ones are the weave is not
structural there (:mod:`linear.eigen`).
"""

from __future__ import annotations

import numpy as np

from whipple.linear.eigen import MODE_NAMES, eigen, eigenvalues
from whipple.linear.parameters import ParameterSet
from whipple.linear.statespace import state_matrices

__all__ = ["MODE_NAMES", "state_matrix", "linear_modes", "linear_eigenvalues"]


def state_matrix(p: ParameterSet, speed: float) -> np.ndarray:
    """First-order state matrix (1/s) of the linear Whipple model at ``speed`` (m/s).

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speed : float
        Forward speed (m/s).
    """
    return state_matrices(p, speed)[0]


def _order(lam: np.ndarray) -> np.ndarray:
    complex_idx = np.flatnonzero(np.abs(lam.imag) > 1e-12 * np.maximum(1.0, np.abs(lam)))
    if complex_idx.size >= 2:
        pos = complex_idx[np.argsort(-lam[complex_idx].imag)]
        real_idx = np.setdiff1d(np.arange(4), pos[:2])
        real_idx = real_idx[np.argsort(-lam[real_idx].real)]
        return np.concatenate([pos[:2], real_idx])
    return np.argsort(-lam.real)


def linear_modes(p: ParameterSet, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and eigenvectors of the linear model at one speed.

    Parameters
    ----------
    p : ParameterSet
    speed : float
        Forward speed (m/s).

    Returns
    -------
    eigenvalues : ndarray, shape (4,), complex (1/s)
        In the order of :data:`MODE_NAMES`.
    eigenvectors : ndarray, shape (4, 4), complex
        Column ``k`` belongs to eigenvalue ``k``; components ``[phi, delta, phi_dot,
        delta_dot]``, rescaled from :func:`linear.eigen.eigen` so that the larger of
        ``|phi|``, ``|delta|`` is 1 and real (the perturbation amplitude is that angle).
    """
    e = eigen(p, speed)
    lam, vec = e.values[0], e.vectors[0].copy()
    for k in range(4):
        j = int(np.argmax(np.abs(vec[:2, k])))
        vec[:, k] /= vec[j, k]
    return lam, vec


def linear_eigenvalues(p: ParameterSet, speeds) -> np.ndarray:
    """Eigenvalues (1/s) at several speeds, shape ``(n_speeds, 4)``, order :data:`MODE_NAMES`.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speeds : sequence of float
        Forward speeds (m/s).
    """
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    return eigenvalues(p, speeds)
