"""Passive steer devices: a steer spring and a steer damper (Papadopoulos 1987, App. C).

A steer-centring spring of stiffness ``K`` (N m/rad) exerts the steer torque ``-K delta``
and a steer damper ``C`` (N m s/rad) the torque ``-C delta_dot``, both between the front
and the rear assembly. Meijaard's equations become::

    M q'' + (v C1 + Cd) q' + (g K0 + v^2 K2 + Kd) q = f,
    Kd = diag(0, K),  Cd = diag(0, C),  q = [phi, delta].

In the report's coordinates (``psi = -delta``) the spring "is simply added to
``K_psipsi``" and "increases C by k T_yy, and decreases E by k g m_t h_t" (Appendix C,
footnote to *Study of coefficients*; supplement sheets 23.1-23.2); likewise the damper,
added to ``C_psipsi``, increases ``B`` by ``c T_yy`` and decreases ``D`` by
``c g m_t h_t`` — a constant term in ``B`` and in ``D``, which takes the coefficients out
of the pure forms ``b1 V``, ``d1 V + d3 V^3`` (:class:`linear.polynomial.DeviceCoefficients`;
stable ranges by :func:`linear.stability.general_ranges`).

A negative ``K`` is a de-centring spring ("It appears possible to make E more positive by
making k negative"). A negative ``C`` would be an active device (feeding energy into
the steering); it is accepted as mathematics, and the CLI says so in one warning line
(:func:`whipple.cli.design.device_arguments`).

The report's ``30 ft-lbf/rad`` spring (:data:`REPORT_SPRING`, 40.67 N m/rad) "makes
no-hands riding nearly impossible": for the benchmark any spring above
:func:`spring_for_zero_e0` (7.06 N m/rad) leaves ``E < 0`` at every speed, so there is no
self-stable speed at all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from whipple.errors import InputError
from whipple.linear.canonical import Params, canonical
from whipple.linear.eigen import Eigen, null_vectors
from whipple.linear.eigen import eigenvalues as _eigenvalues
from whipple.linear.polynomial import StabilityCoefficients, coefficients

__all__ = [
    "FT_LBF",
    "REPORT_SPRING",
    "SteerDevices",
    "device_coefficients",
    "device_matrices",
    "eigen",
    "eigenvalues",
    "eigenvectors",
    "spring_for_zero_e0",
    "state_matrix",
]

#: One foot-pound-force in newton metres (0.3048 m x 4.4482216152605 N).
FT_LBF = 0.3048 * 4.4482216152605
#: The spring of the report's Appendix C footnote, 30 ft-lbf/rad, in N m/rad (40.67).
REPORT_SPRING = 30.0 * FT_LBF


#: Largest magnitude of a steer spring (N m/rad) or damper (N m s/rad): a million times
#: the benchmark's own steer stiffness, far beyond any device, and far below where the
#: stability polynomials overflow (about 1e40 and beyond).
MAX_DEVICE = 1e9


@dataclass(frozen=True)
class SteerDevices:
    """A steer spring and a steer damper.

    Attributes
    ----------
    spring : float
        ``K`` (N m/rad): steer torque ``-K delta``; negative de-centres.
    damper : float
        ``C`` (N m s/rad): steer torque ``-C delta_dot``.

    Raises
    ------
    ValueError
        ``steer_spring: ...`` / ``steer_damper: ...`` for a value that is not a finite
        number or exceeds :data:`MAX_DEVICE` in magnitude.
    """

    spring: float = 0.0
    damper: float = 0.0

    def __post_init__(self) -> None:
        for name, unit in (("spring", "N m/rad"), ("damper", "N m s/rad")):
            value = getattr(self, name)
            try:
                x = float(value)
            except (TypeError, ValueError):
                raise InputError(
                    f"steer_{name}: expected a number ({unit}), got {value!r}"
                ) from None
            if not math.isfinite(x):
                raise InputError(f"steer_{name}: must be finite ({unit}), got {value!r}")
            if abs(x) > MAX_DEVICE:  # the coefficients' squares overflow near 1e77
                raise InputError(
                    f"steer_{name}: at most {MAX_DEVICE:g} in magnitude ({unit}; stiffer is "
                    f"a locked steering), got {value!r}"
                )
            object.__setattr__(self, name, x)

    @property
    def none(self) -> bool:
        """Whether both devices are absent (zero)."""
        return self.spring == 0.0 and self.damper == 0.0

    def as_dict(self) -> dict[str, float]:
        """``{"steer_spring": K, "steer_damper": C}`` (N m/rad, N m s/rad)."""
        return {"steer_spring": self.spring, "steer_damper": self.damper}


_NONE = SteerDevices()


def device_matrices(devices: SteerDevices) -> tuple[np.ndarray, np.ndarray]:
    """``Kd = diag(0, K)`` (N m/rad) and ``Cd = diag(0, C)`` (N m s/rad), Meijaard order.

    Parameters
    ----------
    devices : SteerDevices
        The steer spring (N m/rad) and damper (N m s/rad).
    """
    return np.diag([0.0, devices.spring]), np.diag([0.0, devices.damper])


def device_coefficients(p: Params, devices: SteerDevices = _NONE) -> StabilityCoefficients:
    """Characteristic-polynomial coefficients with the devices included.

    Parameters
    ----------
    p : ParameterSet or mapping
        One bicycle or many.
    devices : SteerDevices, optional

    Returns
    -------
    StabilityCoefficients
        :class:`linear.polynomial.DeviceCoefficients` when the damper is non-zero.
    """
    return coefficients(p, devices.spring, devices.damper)


def spring_for_zero_e0(p: Params) -> float | np.ndarray:
    """The spring ``K`` (N m/rad) that makes ``e0 = 0``: ``e0 / (g m_t h_t)``.

    A stiffer centring spring makes ``E(0) < 0``; with ``e2 <= 0`` (a standard bicycle)
    ``E < 0`` then holds at every speed and the bicycle is nowhere self-stable.

    Parameters
    ----------
    p : ParameterSet or mapping
        The bicycle.
    """
    m = canonical(p)
    c = coefficients(m)
    # e0(K) = e0 + g K0_phiphi K, K0_phiphi = -m_t h_t.
    return -c.e0 / (np.asarray(m.g) * m.K0[..., 0, 0])


def state_matrix(
    p: Params, speeds: float | np.ndarray, devices: SteerDevices = _NONE
) -> np.ndarray:
    """First-order state matrix with the devices, state ``[phi, delta, phi_dot, delta_dot]``.

    Parameters
    ----------
    p : ParameterSet or mapping
        One bicycle.
    speeds : float or array_like
        Forward speeds (m/s).
    devices : SteerDevices, optional

    Returns
    -------
    ndarray, shape (..., 4, 4)
        ``[[0, I], [-M^-1 (g K0 + v^2 K2 + Kd), -M^-1 (v C1 + Cd)]]`` (1/s, 1/s^2).
    """
    m = canonical(p)
    kd, cd = device_matrices(devices)
    v = np.asarray(speeds, dtype=float)[..., None, None]
    minv = np.linalg.inv(m.M)
    a = np.zeros((*v.shape[:-2], 4, 4))
    a[..., 0:2, 2:4] = np.eye(2)
    a[..., 2:4, 0:2] = -minv @ (np.asarray(m.g) * m.K0 + v**2 * m.K2 + kd)
    a[..., 2:4, 2:4] = -minv @ (v * m.C1 + cd)
    return a


def eigenvalues(p: Params, speeds: float | np.ndarray, devices: SteerDevices = _NONE) -> np.ndarray:
    """Eigenvalues (1/s) with the devices, columns named as :data:`linear.eigen.MODE_NAMES`.

    The roots of the device quartic, by :func:`linear.eigen.eigenvalues` (closed form,
    polished, the same column rules).

    Parameters
    ----------
    p : ParameterSet or mapping
        The bicycle.
    speeds : float or ndarray
        Forward speeds (m/s).
    devices : SteerDevices
        The steer spring (N m/rad) and damper (N m s/rad).

    Returns
    -------
    ndarray of complex, shape (n_speeds, 4)
    """
    return _eigenvalues(device_coefficients(p, devices), speeds)


def eigenvectors(
    p: Params, speeds: np.ndarray, lam: np.ndarray, devices: SteerDevices = _NONE
) -> np.ndarray:
    """State eigenvectors with the devices, normalised as :func:`linear.eigen.eigenvectors`.

    Null vectors of ``P(s) = M s^2 + (v C1 + Cd) s + g K0 + v^2 K2 + Kd``.

    Parameters
    ----------
    p : ParameterSet or mapping
        The bicycle.
    speeds : ndarray
        Forward speeds (m/s).
    lam : ndarray of complex
        Eigenvalues (1/s) at those speeds, from :func:`eigenvalues`.
    devices : SteerDevices
        The steer spring (N m/rad) and damper (N m s/rad).

    Returns
    -------
    ndarray of complex, shape (n, 4, 4)
        ``vec[i, :, k]`` for ``lam[i, k]``, state order ``[phi, delta, phi_dot, delta_dot]``.
    """
    m = canonical(p)
    kd, cd = device_matrices(devices)
    v = np.asarray(speeds, dtype=float)[:, None, None, None]
    s = lam[:, :, None, None]
    pm = m.M * s**2 + (v * m.C1 + cd) * s + np.asarray(m.g) * m.K0 + v**2 * m.K2 + kd
    return null_vectors(pm, lam)


def eigen(p: Params, speeds: float | np.ndarray, devices: SteerDevices = _NONE) -> Eigen:
    """Eigenvalues and eigenvectors with the devices (as :func:`linear.eigen.eigen`).

    Parameters
    ----------
    p : ParameterSet or mapping
        The bicycle.
    speeds : float or ndarray
        Forward speeds (m/s).
    devices : SteerDevices
        The steer spring (N m/rad) and damper (N m s/rad).
    """
    v = np.atleast_1d(np.asarray(speeds, dtype=float))
    lam = eigenvalues(p, v, devices)
    nreal = np.sum(lam.imag == 0, axis=-1)
    return Eigen(speeds=v, values=lam, vectors=eigenvectors(p, v, lam, devices), nreal=nreal)
