"""Characteristic polynomial of the linear bicycle as polynomials in speed.

``det(M s^2 + v C1 s + g K0 + v^2 K2) = A s^4 + B s^3 + C s^2 + D s + E`` with
(Papadopoulos 1987, Appendix C)::

    A = a0            B = b1 v          C = c0 + c2 v^2
    D = d1 v + d3 v^3                   E = e0 + e2 v^2

The ``v^4`` term of ``E`` is ``det K2``, which vanishes identically because the first
column of ``K2`` is zero (Meijaard 2007, eq. A28). All functions broadcast over bicycles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .canonical import CanonicalMatrices, Params, canonical

__all__ = ["StabilityCoefficients", "coefficients", "mixed_det"]


def mixed_det(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Mixed determinant of 2x2 matrices: ``det(X + Y) - det X - det Y``."""
    return (
        x[..., 0, 0] * y[..., 1, 1]
        + x[..., 1, 1] * y[..., 0, 0]
        - x[..., 0, 1] * y[..., 1, 0]
        - x[..., 1, 0] * y[..., 0, 1]
    )


def _det(x: np.ndarray) -> np.ndarray:
    return x[..., 0, 0] * x[..., 1, 1] - x[..., 0, 1] * x[..., 1, 0]


@dataclass(frozen=True)
class StabilityCoefficients:
    """The eight coefficients of the characteristic polynomial (Papadopoulos's notation).

    Attributes
    ----------
    a0 : ndarray
        ``det M`` (kg^2 m^4).
    b1 : ndarray
        Coefficient of ``v s^3`` (kg^2 m^3).
    c0, c2 : ndarray
        Coefficients of ``s^2`` and ``v^2 s^2`` (kg^2 m^3 s^-2... i.e. SI of ``det``).
    d1, d3 : ndarray
        Coefficients of ``v s`` and ``v^3 s``.
    e0, e2 : ndarray
        Coefficients of ``1`` and ``v^2``.

    Notes
    -----
    Units follow from ``det`` of a matrix with entries in N m/rad; only ratios matter
    for the roots, which are in 1/s.
    """

    a0: np.ndarray
    b1: np.ndarray
    c0: np.ndarray
    c2: np.ndarray
    d1: np.ndarray
    d3: np.ndarray
    e0: np.ndarray
    e2: np.ndarray

    def quartic(self, v: float | np.ndarray) -> np.ndarray:
        """Coefficients ``[A, B, C, D, E]`` at speed ``v`` (m/s), stacked on the last axis."""
        v = np.asarray(v, dtype=float)
        u = v * v
        a = np.broadcast_to(self.a0, np.broadcast_shapes(np.shape(self.a0), v.shape))
        return np.stack(
            [
                a,
                self.b1 * v,
                self.c0 + self.c2 * u,
                v * (self.d1 + self.d3 * u),
                self.e0 + self.e2 * u,
            ],
            axis=-1,
        )

    def hurwitz_factor(self, u: float | np.ndarray) -> np.ndarray:
        """``R(u) = (B C D - A D^2 - B^2 E) / v^2`` as a function of ``u = v^2`` (m^2/s^2).

        ``R`` vanishes where a complex pair crosses the imaginary axis (the weave
        speed); with all coefficients positive, ``R > 0`` is the remaining Hurwitz test.
        """
        r0, r1, r2 = self.hurwitz_poly()
        u = np.asarray(u, dtype=float)
        return r0 + u * (r1 + u * r2)

    def hurwitz_poly(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Coefficients ``(r0, r1, r2)`` of ``R(u) = r0 + r1 u + r2 u^2``."""
        a0, b1, c0, c2, d1, d3, e0, e2 = (
            self.a0, self.b1, self.c0, self.c2, self.d1, self.d3, self.e0, self.e2,
        )  # fmt: skip
        r2 = b1 * c2 * d3 - a0 * d3 * d3
        r1 = b1 * (c0 * d3 + c2 * d1) - 2.0 * a0 * d1 * d3 - b1 * b1 * e2
        r0 = b1 * c0 * d1 - a0 * d1 * d1 - b1 * b1 * e0
        return r0, r1, r2

    def as_dict(self) -> dict[str, np.ndarray]:
        """The coefficients keyed by name."""
        return {k: getattr(self, k) for k in ("a0", "b1", "c0", "c2", "d1", "d3", "e0", "e2")}


def coefficients(p: Params | CanonicalMatrices) -> StabilityCoefficients:
    """Coefficients of the characteristic polynomial from parameters or matrices.

    Parameters
    ----------
    p : ParameterSet, mapping of arrays, or CanonicalMatrices
        One bicycle or many (broadcast arrays).

    Returns
    -------
    StabilityCoefficients
    """
    m = p if isinstance(p, CanonicalMatrices) else canonical(p)
    g = np.asarray(m.g, dtype=float)
    return StabilityCoefficients(
        a0=_det(m.M),
        b1=mixed_det(m.M, m.C1),
        c0=g * mixed_det(m.M, m.K0),
        c2=_det(m.C1) + mixed_det(m.M, m.K2),
        d1=g * mixed_det(m.C1, m.K0),
        d3=mixed_det(m.C1, m.K2),
        e0=g * g * _det(m.K0),
        e2=g * mixed_det(m.K0, m.K2),
    )
