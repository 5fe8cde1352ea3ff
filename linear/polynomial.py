"""Characteristic polynomial of the linear bicycle as polynomials in speed.

``det(M s^2 + v C1 s + g K0 + v^2 K2) = A s^4 + B s^3 + C s^2 + D s + E`` with
(Papadopoulos 1987, Appendix C)::

    A = a0            B = b1 v          C = c0 + c2 v^2
    D = d1 v + d3 v^3                   E = e0 + e2 v^2

The ``v^4`` term of ``E`` is ``det K2``, which vanishes identically because the first
column of ``K2`` is zero (Meijaard 2007, eq. A28). All functions broadcast over bicycles.

Steer devices (:mod:`design.steer_devices`)
    A steer spring ``K`` (N m/rad) and damper ``C`` (N m s/rad) make the equations
    ``M q'' + (v C1 + Cd) q' + (g K0 + v^2 K2 + Kd) q = f`` with ``Kd = diag(0, K)``,
    ``Cd = diag(0, C)``. The spring keeps the forms above (it changes ``c0`` by
    ``K M_phiphi`` and ``e0`` by ``g K K0_phiphi``). The damper does not: ``B`` gains a
    constant term ``b0``, ``D`` a constant ``d0`` (and, for general matrices, ``C`` a
    linear ``c1`` and ``D`` a quadratic ``d2``, both zero for a bicycle because
    ``C1_phiphi = K2_phiphi = 0``); :class:`DeviceCoefficients` carries them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from whipple.errors import InputError

from .canonical import CanonicalMatrices, Params, _values, assembly, canonical

__all__ = ["DeviceCoefficients", "StabilityCoefficients", "coefficients", "mixed_det"]


def mixed_det(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Mixed determinant of 2x2 matrices: ``det(X + Y) - det X - det Y``.

    Parameters
    ----------
    x, y : ndarray, shape (..., 2, 2)
        The matrices.
    """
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
        """Coefficients ``[A, B, C, D, E]`` at speed ``v`` (m/s), stacked on the last axis.

        Parameters
        ----------
        v : float or ndarray
            Forward speed (m/s).
        """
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

        Parameters
        ----------
        u : float or ndarray
            Square of the forward speed, ``u = v^2`` (m^2/s^2).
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

    def speed_poly(self) -> dict[str, np.ndarray]:
        """``A ... E`` as polynomials in ``V``: ascending coefficients on the last axis.

        Returns
        -------
        dict of str to ndarray
            ``"A"``: ``[a0]``, ``"B"``: ``[b0, b1]``, ``"C"``: ``[c0, c1, c2]``, ``"D"``:
            ``[d0, d1, d2, d3]``, ``"E"``: ``[e0, e1, e2]`` (coefficient of ``V^k`` at
            index ``k``; the terms absent from the pure forms are exact zeros).
        """
        z = 0.0 * self.a0
        return _speed_poly(self, z, z, z, z)


def _speed_poly(c, b0, c1, d0, d2) -> dict[str, np.ndarray]:
    def st(*xs):
        return np.stack(np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in xs)), -1)

    z = 0.0 * np.asarray(c.a0, dtype=float)
    return {
        "A": st(c.a0),
        "B": st(b0, c.b1),
        "C": st(c.c0, c1, c.c2),
        "D": st(d0, c.d1, d2, c.d3),
        "E": st(c.e0, z, c.e2),
    }


@dataclass(frozen=True)
class DeviceCoefficients(StabilityCoefficients):
    """Coefficients with a steer damper: the terms the pure forms lack.

    ``A = a0``, ``B = b0 + b1 v``, ``C = c0 + c1 v + c2 v^2``, ``D = d0 + d1 v + d2 v^2 +
    d3 v^3``, ``E = e0 + e2 v^2``. For a bicycle with a steer damper ``C_d`` (N m s/rad)
    ``b0 = C_d M_phiphi`` and ``d0 = C_d g K0_phiphi``; ``c1`` and ``d2`` vanish (they
    carry ``C1_phiphi`` and ``K2_phiphi``) but are kept for general matrices.

    Attributes
    ----------
    b0, c1, d0, d2 : ndarray
        The extra coefficients (SI units of ``det``, as the others).
    a0, b1, c0, c2, d1, d3, e0, e2 : ndarray
        As in :class:`StabilityCoefficients`.

    Notes
    -----
    :meth:`hurwitz_poly` is not defined (the Hurwitz quantity is no polynomial in
    ``u = v^2`` here): use :func:`linear.stability.general_ranges`.
    """

    b0: np.ndarray = 0.0
    c1: np.ndarray = 0.0
    d0: np.ndarray = 0.0
    d2: np.ndarray = 0.0

    def quartic(self, v: float | np.ndarray) -> np.ndarray:
        """Coefficients ``[A, B, C, D, E]`` at speed ``v`` (m/s), stacked on the last axis.

        Parameters
        ----------
        v : float or ndarray
            Forward speed (m/s).
        """
        v = np.asarray(v, dtype=float)
        u = v * v
        a = np.broadcast_to(self.a0, np.broadcast_shapes(np.shape(self.a0), v.shape))
        return np.stack(
            [
                a,
                self.b0 + self.b1 * v,
                self.c0 + self.c1 * v + self.c2 * u,
                self.d0 + v * (self.d1 + self.d2 * v + self.d3 * u),
                self.e0 + self.e2 * u,
            ],
            axis=-1,
        )

    def hurwitz_poly(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Not defined with a damper (raises ``ValueError``)."""
        raise InputError(
            "steer damper: the Hurwitz quantity is no polynomial in v^2; "
            "use linear.stability.general_ranges"
        )

    def as_dict(self) -> dict[str, np.ndarray]:
        """All twelve coefficients keyed by name."""
        keys = ("a0", "b0", "b1", "c0", "c1", "c2", "d0", "d1", "d2", "d3", "e0", "e2")
        return {k: getattr(self, k) for k in keys}

    def speed_poly(self) -> dict[str, np.ndarray]:
        """``A ... E`` as ascending polynomials in ``V`` (see the base class)."""
        return _speed_poly(self, self.b0, self.c1, self.d0, self.d2)


#: Relative size of ``e2`` against one of its cancelling terms (``g K0_00 K2_11``) below
#: which :func:`coefficients` takes ``e2`` from the parameters (:func:`_e2_from_parameters`):
#: the matrix form has then lost over 4 of its 16 digits. Ordinary bicycles stay on the
#: matrix form (their floats unchanged); the gyro-free benchmark (ratio 2e-12) does not.
E2_CANCELLATION = 1e-4


def _e2_from_parameters(p: Params) -> np.ndarray:
    """``e2 / g`` without cancellation: ``cos(lambda)/w (mT zT SF sin(lambda) + SA ST)``.

    From the matrices (Meijaard 2007, eqs. A26, A28) the mixed determinant is
    ``K0_00 K2_11 - K0_10 K2_01 = cos(lambda)/w (mT zT (SA + SF sin(lambda)) + SA (ST - mT
    zT))``: its two ``mT zT SA`` terms cancel. Where the gyroscopic terms are tiny (the
    gyro-free benchmark, ``e2 ~ 5e-10`` against ``mT zT SA cos(lambda)/w ~ 2e2``) the matrix
    form keeps only 3 digits (capsize 3328823 m/s instead of 3327198 m/s); this form is the
    report's closed one (Papadopoulos 1987, Appendix C: ``e2 = -g kappa (m_t h_t S_f
    sin(lambda) - S_t nu)``) and agrees with :func:`design.steady.det_k_zero_speeds`.
    """
    q = _values(p)
    a = assembly(q)
    lam = q["lambda"]
    return (a["mT"] * a["zT"] * a["SF"] * np.sin(lam) + a["SA"] * a["ST"]) * np.cos(lam) / q["w"]


def coefficients(
    p: Params | CanonicalMatrices,
    steer_spring: float | np.ndarray = 0.0,
    steer_damper: float | np.ndarray = 0.0,
) -> StabilityCoefficients:
    """Coefficients of the characteristic polynomial from parameters or matrices.

    Parameters
    ----------
    p : ParameterSet, mapping of arrays, or CanonicalMatrices
        One bicycle or many (broadcast arrays).
    steer_spring : float or ndarray, optional
        Steer-centring spring ``K`` (N m/rad): steer torque ``-K delta``, ``Kd = diag(0,
        K)`` added to ``g K0 + v^2 K2``. Negative for a de-centring spring.
    steer_damper : float or ndarray, optional
        Steer damper ``C`` (N m s/rad): steer torque ``-C delta_dot``, ``Cd = diag(0, C)``
        added to ``v C1``.

    Returns
    -------
    StabilityCoefficients
        A :class:`DeviceCoefficients` when any ``steer_damper`` is non-zero. Without
        devices the arithmetic is exactly that of the device-free formulas.
    """
    m = p if isinstance(p, CanonicalMatrices) else canonical(p)
    g = np.asarray(m.g, dtype=float)
    e2 = g * mixed_det(m.K0, m.K2)
    if not isinstance(p, CanonicalMatrices):
        # Where the matrix form's two cancelling terms leave under E2_CANCELLATION of
        # their size, take the cancellation-free form (same value, all digits).
        size = np.abs(np.real(m.K0[..., 0, 0] * m.K2[..., 1, 1]))
        lost = np.abs(np.real(e2)) < E2_CANCELLATION * g * size
        if np.any(lost):
            e2 = np.where(lost, g * _e2_from_parameters(p), e2)
    k = np.asarray(steer_spring, dtype=float)
    cd = np.asarray(steer_damper, dtype=float)
    base = dict(
        a0=_det(m.M),
        b1=mixed_det(m.M, m.C1),
        c0=g * mixed_det(m.M, m.K0),
        c2=_det(m.C1) + mixed_det(m.M, m.K2),
        d1=g * mixed_det(m.C1, m.K0),
        d3=mixed_det(m.C1, m.K2),
        e0=g * g * _det(m.K0),
        e2=e2,
    )
    if np.any(k != 0.0):
        # Kd = diag(0, K): mixed_det(X, Kd) = X_00 K and det Kd = 0.
        base["c0"] = base["c0"] + m.M[..., 0, 0] * k
        base["d1"] = base["d1"] + m.C1[..., 0, 0] * k
        base["e0"] = base["e0"] + g * m.K0[..., 0, 0] * k
        base["e2"] = base["e2"] + m.K2[..., 0, 0] * k
    if not np.any(cd != 0.0):
        return StabilityCoefficients(**base)
    # Cd = diag(0, C): B gains X_00-terms as above; det Cd = 0.
    return DeviceCoefficients(
        **base,
        b0=m.M[..., 0, 0] * cd,
        c1=m.C1[..., 0, 0] * cd,
        d0=g * m.K0[..., 0, 0] * cd,
        d2=m.K2[..., 0, 0] * cd,
    )
