"""Canonical linear equations of the Whipple bicycle (Meijaard et al. 2007, Appendix A).

``M q'' + v C1 q' + (g K0 + v^2 K2) q = f`` with ``q = [phi, delta]`` (rad) and
``f = [T_phi, T_delta]`` (N m). Every function accepts parameters as floats or as
broadcastable arrays (many bicycles at once); results carry the broadcast shape in
front of the matrix axes.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .parameters import ParameterSet

__all__ = ["CanonicalMatrices", "assembly", "canonical", "kinematic_coefficients"]

Params = ParameterSet | Mapping[str, "float | np.ndarray"]


def _values(p: Params) -> Mapping[str, float | np.ndarray]:
    return p.values if isinstance(p, ParameterSet) else p


@dataclass(frozen=True)
class CanonicalMatrices:
    """Coefficient matrices of the canonical linear equations.

    Attributes
    ----------
    M : ndarray, shape (..., 2, 2)
        Mass matrix (kg m^2, kg m^2 on the cross terms as in Meijaard 2007).
    C1 : ndarray, shape (..., 2, 2)
        Velocity-sensitivity matrix, multiplied by ``v`` (kg m).
    K0 : ndarray, shape (..., 2, 2)
        Gravitational stiffness matrix, multiplied by ``g`` (kg m).
    K2 : ndarray, shape (..., 2, 2)
        Velocity-dependent stiffness matrix, multiplied by ``v^2`` (kg).
    g : float or ndarray
        Gravitational acceleration (m/s^2).
    """

    M: np.ndarray
    C1: np.ndarray
    K0: np.ndarray
    K2: np.ndarray
    g: float | np.ndarray

    def stiffness(self, v: float | np.ndarray) -> np.ndarray:
        """Total stiffness ``g K0 + v^2 K2`` (N m/rad) at speed ``v`` (m/s).

        Parameters
        ----------
        v : float or ndarray
            Forward speed (m/s).
        """
        v = np.asarray(v, dtype=float)[..., None, None]
        return np.asarray(self.g)[..., None, None] * self.K0 + v**2 * self.K2

    def damping(self, v: float | np.ndarray) -> np.ndarray:
        """Total damping ``v C1`` (N m s/rad) at speed ``v`` (m/s).

        Parameters
        ----------
        v : float or ndarray
            Forward speed (m/s).
        """
        return np.asarray(v, dtype=float)[..., None, None] * self.C1


def _mat(a, b, c, d) -> np.ndarray:
    a, b, c, d = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (a, b, c, d)))
    return np.stack([np.stack([a, b], -1), np.stack([c, d], -1)], -2)


def assembly(p: Params) -> dict[str, np.ndarray]:
    """Whole-bicycle and front-assembly quantities of Meijaard 2007, eqs. (A1)-(A19).

    Parameters
    ----------
    p : ParameterSet or mapping of str to float or ndarray
        The 26 parameters (SI, Meijaard axes); arrays broadcast.

    Returns
    -------
    dict of str to ndarray
        ``mT`` (kg), ``xT``, ``zT`` (m): total mass and mass centre; ``ITxx``, ``ITxz``,
        ``ITzz`` (kg m^2): total inertia about the rear contact point; ``mA`` (kg),
        ``xA``, ``zA`` (m), ``IAxx``, ``IAxz``, ``IAzz`` (kg m^2): front assembly;
        ``uA`` (m): its mass centre's distance from the steer axis; ``IAll``, ``IAlx``,
        ``IAlz`` (kg m^2): its inertias about the steer axis; ``mu`` (-): ``c cos(lambda)
        / w``; ``SR``, ``SF``, ``ST`` (kg m): gyrostatic coefficients; ``SA`` (kg m).
    """
    q = _values(p)
    w, c, lam = q["w"], q["c"], q["lambda"]
    rR, mR, IRxx, IRyy = q["rR"], q["mR"], q["IRxx"], q["IRyy"]
    xB, zB, mB = q["xB"], q["zB"], q["mB"]
    IBxx, IBzz, IBxz = q["IBxx"], q["IBzz"], q["IBxz"]
    xH, zH, mH = q["xH"], q["zH"], q["mH"]
    IHxx, IHzz, IHxz = q["IHxx"], q["IHzz"], q["IHxz"]
    rF, mF, IFxx, IFyy = q["rF"], q["mF"], q["IFxx"], q["IFyy"]
    sl, cl = np.sin(lam), np.cos(lam)

    # Total mass and mass centre (A1-A3)
    mT = mR + mB + mH + mF
    xT = (xB * mB + xH * mH + w * mF) / mT
    zT = (-rR * mR + zB * mB + zH * mH - rF * mF) / mT
    # Total inertias about the rear contact point (A4-A7); wheels: Izz = Ixx
    ITxx = IRxx + IBxx + IHxx + IFxx + mR * rR**2 + mB * zB**2 + mH * zH**2 + mF * rF**2
    ITxz = IBxz + IHxz - mB * xB * zB - mH * xH * zH + mF * w * rF
    ITzz = IRxx + IBzz + IHzz + IFxx + mB * xB**2 + mH * xH**2 + mF * w**2
    # Front assembly (A8-A12)
    mA = mH + mF
    # A massless front assembly (the skate bicycle, Papadopoulos 1987 Fig. 3a) has no
    # mass centre; every term below weights it by mA = 0, so any finite point will do.
    per_mA = np.where(mA == 0, 1.0, mA)  # a complex step (0 + ih) divides as it should
    xA = (xH * mH + w * mF) / per_mA
    zA = (zH * mH - rF * mF) / per_mA
    IAxx = IHxx + IFxx + mH * (zH - zA) ** 2 + mF * (rF + zA) ** 2
    IAxz = IHxz - mH * (xH - xA) * (zH - zA) + mF * (w - xA) * (rF + zA)
    IAzz = IHzz + IFxx + mH * (xH - xA) ** 2 + mF * (w - xA) ** 2
    # Steer axis quantities (A13-A16)
    uA = (xA - w - c) * cl - zA * sl
    IAll = mA * uA**2 + IAxx * sl**2 + 2 * IAxz * sl * cl + IAzz * cl**2
    IAlx = -mA * uA * zA + IAxx * sl + IAxz * cl
    IAlz = mA * uA * xA + IAxz * sl + IAzz * cl
    mu = c / w * cl
    # Gyrostatic coefficients (A17-A19)
    SR = IRyy / rR
    SF = IFyy / rF
    ST = SR + SF
    SA = mA * uA + mu * mT * xT
    names = (
        "mT", "xT", "zT", "ITxx", "ITxz", "ITzz", "mA", "xA", "zA", "IAxx", "IAxz", "IAzz",
        "uA", "IAll", "IAlx", "IAlz", "mu", "SR", "SF", "ST", "SA",
    )  # fmt: skip
    loc = locals()
    return {k: loc[k] for k in names}


def canonical(p: Params) -> CanonicalMatrices:
    """Compute M, C1, K0, K2 from the benchmark parameters (Meijaard 2007, Appendix A).

    Parameters
    ----------
    p : ParameterSet or mapping of str to float or ndarray
        The 26 parameters (SI, Meijaard axes). Arrays broadcast: pass one array per
        parameter to build the matrices of many bicycles at once.

    Returns
    -------
    CanonicalMatrices
    """
    q = _values(p)
    a = assembly(q)
    w, lam, g = q["w"], q["lambda"], q["g"]
    sl, cl = np.sin(lam), np.cos(lam)
    mT, zT, ITxz, ITzz = a["mT"], a["zT"], a["ITxz"], a["ITzz"]
    IAll, IAlx, IAlz, mu = a["IAll"], a["IAlx"], a["IAlz"], a["mu"]
    SF, ST, SA = a["SF"], a["ST"], a["SA"]

    M = _mat(a["ITxx"], IAlx + mu * ITxz, IAlx + mu * ITxz, IAll + 2 * mu * IAlz + mu**2 * ITzz)
    K0 = _mat(mT * zT, -SA, -SA, -SA * sl)
    zero = np.zeros_like(np.asarray(K0[..., 0, 0]))
    K2 = _mat(zero, (ST - mT * zT) * cl / w, zero, (SA + SF * sl) * cl / w)
    C1 = _mat(
        zero,
        mu * ST + SF * cl + ITxz * cl / w - mu * mT * zT,
        -(mu * ST + SF * cl),
        IAlz * cl / w + mu * (SA + ITzz * cl / w),
    )
    return CanonicalMatrices(M=M, C1=C1, K0=K0, K2=K2, g=np.asarray(g, dtype=float)[()])


def kinematic_coefficients(p: Params) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients of the linearised yaw rate ``psi' = A delta' + B v delta``.

    Parameters
    ----------
    p : ParameterSet or mapping
        Parameters (SI).

    Returns
    -------
    A : float or ndarray
        ``c cos(lambda) / w`` (dimensionless).
    B : float or ndarray
        ``cos(lambda) / w`` (1/m).
    """
    q = _values(p)
    cl = np.cos(q["lambda"])
    return np.asarray(q["c"] * cl / q["w"])[()], np.asarray(cl / q["w"])[()]
