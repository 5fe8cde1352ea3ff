"""Papadopoulos's 17-parameter bicycle and his lean and steer equations (1987 report).

Source: J. M. Papadopoulos, *Bicycle steering dynamics and self-stability: a summary
report on work in progress* (Cornell, 1987), Appendix A (equations of motion), Appendix C
(stability coefficients, high-speed approximations) and the supplement sheets 23.1-23.2
(closed forms of A-E, steer spring ``k``).

Coordinates of the report
    ``y`` forward along the ground and ``z`` up, both fixed in the rear assembly at the
    rear contact ``P_r``; ``chi`` is the lean of the rear assembly to the *right*, ``psi``
    the steer of the front assembly to the *left*, ``M_chi`` and ``M_psi`` the lean and
    steer moments with those senses. With Meijaard's ``phi`` (lean right) and ``delta``
    (steer right), ``chi = phi`` and ``psi = -delta``: the report's matrices are
    ``S M S`` with ``S = diag(1, -1)``, and the characteristic polynomial is the same.

The 17 defining parameters (:data:`NAMES`, SI units in :data:`UNITS`)
    ``m_t, h_t, l_t``: total mass and the height and forward distance of its mass centre
    from ``P_r``; ``m_f, h_f, l_f``: the same for the front assembly (fork, handlebar,
    front wheel), ``l_f`` measured forward from the front contact ``P_f``; ``T_yy, T_yz,
    T_zz``: inertia tensor of the whole bicycle (steering locked) about ``P_r`` in ``yz``
    (tensor components, so ``T_yz = -sum(m y z) + ...``); ``F_ll = F'_{lambda lambda}``,
    ``F_ly = F'_{lambda y}``, ``F_lz = F''_{lambda z}``: front-assembly inertias about the
    steer axis (Fig. A5); ``S_f = H_f / V`` and ``S_r = H_r / V``: spin angular momenta
    of the front and rear wheels per unit speed; ``lambda`` (steer-axis tilt back from
    vertical), ``c_f`` (mechanical trail: perpendicular distance of ``P_f`` behind the
    steer axis) and ``c_w`` (wheelbase). Gravity ``g`` is carried as an 18th entry.

    From these, ``d = l_f cos(lambda) + h_f sin(lambda) - c_f`` (perpendicular distance of
    ``m_f`` ahead of the steer axis), ``nu = m_f d + m_t l_t c_f / c_w`` (eq. 2a) and
    ``H_t = H_f + H_r``.

A dependency the report does not state
    The three front-assembly terms are not independent: both ``F'`` and ``F''`` act on
    the steer-axis direction, and projecting gives exactly
    ``F_ll = -sin(lambda) F_ly + cos(lambda) F_lz - m_f d (c_w cos(lambda) + c_f)``.
    :func:`validate` checks it (a file that breaks it describes no rigid front assembly).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from whipple.jsonsafe import finite_or_none
from whipple.linear.canonical import CanonicalMatrices, Params, assembly
from whipple.linear.parameters import ParameterError, ParameterSet, _as_float, _fail, read_toml
from whipple.linear.polynomial import DeviceCoefficients, StabilityCoefficients

__all__ = [
    "NAMES",
    "UNITS",
    "Papadopoulos17",
    "from_benchmark",
    "from_parameter_set",
    "validate",
    "front_distance",
    "nu",
    "appendix_a",
    "to_canonical",
    "coefficients",
    "routh_hurwitz",
    "characteristic_speeds",
    "high_speed_roots",
    "high_speed_condition",
    "large_root",
    "index_of_merit",
    "sign_table",
    "load",
    "to_toml",
]

#: The 17 defining parameters, then gravity.
NAMES: tuple[str, ...] = (
    "m_t", "h_t", "l_t", "m_f", "h_f", "l_f",
    "T_yy", "T_yz", "T_zz", "F_ll", "F_ly", "F_lz",
    "S_f", "S_r", "lambda", "c_f", "c_w", "g",
)  # fmt: skip

#: SI unit of each parameter.
UNITS: dict[str, str] = {
    "m_t": "kg", "h_t": "m", "l_t": "m", "m_f": "kg", "h_f": "m", "l_f": "m",
    "T_yy": "kg m^2", "T_yz": "kg m^2", "T_zz": "kg m^2",
    "F_ll": "kg m^2", "F_ly": "kg m^2", "F_lz": "kg m^2",
    "S_f": "kg m", "S_r": "kg m", "lambda": "rad", "c_f": "m", "c_w": "m", "g": "m/s^2",
}  # fmt: skip

#: Relative tolerance of the front-assembly identity and of positive semi-definiteness.
IDENTITY_TOLERANCE = 1e-9

_S = np.diag([1.0, -1.0])


@dataclass(frozen=True)
class Papadopoulos17:
    """A validated 17-parameter bicycle (plus ``g``) in the report's notation.

    Attributes
    ----------
    values : dict of str to float
        Keyed by :data:`NAMES`; SI units of :data:`UNITS`.
    name, source : str
        Descriptive metadata.
    """

    values: dict[str, float]
    name: str = "unnamed"
    source: str = ""

    def __getitem__(self, key: str) -> float:
        return self.values[key]

    def as_dict(self) -> dict[str, float]:
        """A copy of the 18 values keyed by :data:`NAMES`."""
        return dict(self.values)

    def replace(self, **changes: float) -> Papadopoulos17:
        """A validated copy with some values changed (``lam`` accepted for ``lambda``).

        Parameters
        ----------
        **changes
            New values by name (SI, as the fields).
        """
        values = self.as_dict()
        for key, value in changes.items():
            values["lambda" if key == "lam" else key] = value
        return Papadopoulos17(validate(values), name=self.name, source=self.source)


P17 = Papadopoulos17 | Mapping[str, "float | np.ndarray"]


def _vals(p: P17) -> Mapping[str, float | np.ndarray]:
    return p.values if isinstance(p, Papadopoulos17) else p


def front_distance(p: P17) -> float | np.ndarray:
    """``d``: perpendicular distance (m) of the front mass centre ahead of the steer axis.

    Parameters
    ----------
    p : Papadopoulos17
        The bicycle.
    """
    q = _vals(p)
    return q["l_f"] * np.cos(q["lambda"]) + q["h_f"] * np.sin(q["lambda"]) - q["c_f"]


def nu(p: P17) -> float | np.ndarray:
    """``nu = m_f d + m_t l_t c_f / c_w`` (kg m), the report's eq. (2a).

    Parameters
    ----------
    p : Papadopoulos17
        The bicycle.
    """
    q = _vals(p)
    return q["m_f"] * front_distance(q) + q["m_t"] * q["l_t"] * q["c_f"] / q["c_w"]


def from_benchmark(p: Params) -> dict[str, float | np.ndarray]:
    """The 17 parameters (and ``g``) from the 25 benchmark parameters of Meijaard 2007.

    Vectorised (arrays broadcast) and free of float casts, so complex-step
    differentiation passes through it.

    Parameters
    ----------
    p : ParameterSet or mapping of str to float or ndarray
        Benchmark parameters (SI, Meijaard axes: ``x`` forward, ``z`` down).

    Returns
    -------
    dict of str to float or ndarray
        Keyed by :data:`NAMES` (not validated; see :func:`validate`).
    """
    q = p.values if isinstance(p, ParameterSet) else p
    a = assembly(q)
    w, c, lam = q["w"], q["c"], q["lambda"]
    cl = np.cos(lam)
    mT, xT, zT, mA, xA, zA = (a[k] for k in ("mT", "xT", "zT", "mA", "xA", "zA"))
    IRyy, rR, IFyy, rF = q["IRyy"], q["rR"], q["IFyy"], q["rF"]
    ITxx, ITxz, ITzz = a["ITxx"], a["ITxz"], a["ITzz"]
    return {
        "m_t": mT,
        "h_t": -zT,
        "l_t": xT,
        "m_f": mA,
        "h_f": -zA,
        "l_f": xA - w,
        "T_yy": ITxx,
        "T_yz": -ITxz,
        "T_zz": ITzz,
        "F_ll": a["IAll"],
        "F_ly": -a["IAlx"],
        "F_lz": a["IAlz"],
        "S_f": IFyy / rF,
        "S_r": IRyy / rR,
        "lambda": lam,
        "c_f": c * cl,
        "c_w": w,
        "g": q["g"],
    }


def validate(values: Mapping[str, object]) -> dict[str, float]:
    """Check the physical limits of a 17-parameter bicycle and return it as floats.

    Parameters
    ----------
    values : mapping of str to number
        Keyed by :data:`NAMES` (``g`` optional, default 9.81 m/s^2; ``lam`` accepted).

    Returns
    -------
    dict of str to float

    Raises
    ------
    ParameterError
        For a missing, unknown or non-finite entry; ``m_t <= 0``; ``m_f`` outside
        ``[0, m_t)`` (``m_f = 0`` is the report's massless-front 'skate' bicycle);
        ``h_t <= 0``; ``h_f <= 0`` with ``m_f > 0``; ``c_w <= 0``; ``lambda`` outside
        (-pi/2, pi/2); ``g <= 0``; a whole-bicycle inertia ``T`` whose central part
        (``T`` less the parallel-axis terms of ``m_t``) is not positive semi-definite;
        front-assembly terms with a negative central moment about the steer axis,
        ``F_ll - m_f d^2 < 0``; or terms that break the front-assembly identity of the
        module docstring.
    """
    raw = {("lambda" if k == "lam" else k): v for k, v in values.items()}
    raw.setdefault("g", 9.81)
    for key in raw:
        if key not in NAMES:
            raise _fail(key, "unknown parameter (expected the 17 of Papadopoulos 1987 and g)")
    for key in NAMES:
        if key not in raw:
            raise _fail(key, "missing")
    q = {k: _as_float(k, raw[k]) for k in NAMES}
    for key in ("m_t", "h_t", "c_w", "g"):
        if q[key] <= 0.0:
            raise _fail(key, f"must be positive, got {q[key]!r} {UNITS[key]}")
    if not 0.0 <= q["m_f"] < q["m_t"]:
        raise _fail("m_f", f"front-assembly mass must lie in [0, m_t), got {q['m_f']!r} kg")
    if q["m_f"] > 0.0 and q["h_f"] <= 0.0:
        raise _fail("h_f", f"front mass centre must be above the ground, got {q['h_f']!r} m")
    if not -math.pi / 2 < q["lambda"] < math.pi / 2:
        raise _fail("lambda", f"steer-axis tilt must lie in (-pi/2, pi/2) rad, got {q['lambda']}")
    m, h, l = q["m_t"], q["h_t"], q["l_t"]
    cyy = q["T_yy"] - m * h * h
    czz = q["T_zz"] - m * l * l
    cyz = q["T_yz"] + m * h * l
    scale = max(abs(q["T_yy"]), abs(q["T_zz"]), 1e-300)
    tol = IDENTITY_TOLERANCE * scale
    if cyy < -tol:
        raise _fail("T_yy", f"smaller than m_t h_t^2 = {m * h * h:.6g} kg m^2")
    if czz < -tol:
        raise _fail("T_zz", f"smaller than m_t l_t^2 = {m * l * l:.6g} kg m^2")
    if cyy * czz - cyz * cyz < -tol * scale:
        raise _fail("T_yz", "central inertia of the whole bicycle is not positive semi-definite")
    if q["T_yy"] * q["T_zz"] - q["T_yz"] ** 2 <= 0.0:
        raise _fail("T_yz", "inertia T about the rear contact is not positive definite")
    sl, cl = math.sin(q["lambda"]), math.cos(q["lambda"])
    d = float(front_distance(q))
    mf = q["m_f"]
    fscale = max(abs(q["F_ll"]), abs(q["F_ly"]), abs(q["F_lz"]), mf * d * q["c_w"], 1e-12 * scale)
    ident = -sl * q["F_ly"] + cl * q["F_lz"] - mf * d * (q["c_w"] * cl + q["c_f"])
    if abs(q["F_ll"] - ident) > IDENTITY_TOLERANCE * fscale:
        raise _fail(
            "F_ll",
            f"must equal -sin(lambda) F_ly + cos(lambda) F_lz - m_f d (c_w cos(lambda) + c_f) "
            f"= {ident:.12g} kg m^2 for a rigid front assembly, got {q['F_ll']!r}",
        )
    central = q["F_ll"] - mf * d * d
    if central < -IDENTITY_TOLERANCE * fscale:
        raise _fail(
            "F_ll",
            f"moment about the steer axis {q['F_ll']!r} kg m^2 is below m_f d^2 = "
            f"{mf * d * d:.6g} kg m^2 (negative central inertia)",
        )
    if central <= IDENTITY_TOLERANCE * fscale:
        # The central steer-axis moment is zero: so must be the product F_lambda,n.
        t_axis = -sl * (q["l_f"] - q["c_f"] / cl) + cl * q["h_f"]
        b_cm = (q["F_ly"] + sl * q["F_ll"]) / cl + mf * d * t_axis
        if abs(b_cm) > IDENTITY_TOLERANCE * fscale:
            raise _fail("F_ly", "non-zero product of inertia with zero moment about the axis")
    return q


def appendix_a(
    p: P17, speed: float | np.ndarray, steer_spring: float = 0.0, steer_damper: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The report's lean and steer equations, Appendix A, at given speeds.

    ``M [chi'', psi''] + C [chi', psi'] + K [chi, psi] = [M_chi, M_psi]`` with
    ``chi`` lean right and ``psi`` steer left (rad), moments in N m.

    Parameters
    ----------
    p : Papadopoulos17 or mapping
        The 17 parameters and ``g`` (arrays broadcast).
    speed : float or ndarray
        Forward speed ``V`` (m/s); wheel momenta ``H = S V``.
    steer_spring : float, optional
        Steer-centering spring stiffness ``k`` (N m/rad), added to ``K_psipsi``
        (Appendix C footnote).
    steer_damper : float, optional
        Steer damper ``c`` (N m s/rad), added to ``C_psipsi``.

    Returns
    -------
    M : ndarray, shape (..., 2, 2)
        Mass matrix (kg m^2).
    C : ndarray, shape (..., 2, 2)
        Damping-like matrix (N m s/rad), ``C_chichi = 0``.
    K : ndarray, shape (..., 2, 2)
        Stiffness matrix (N m/rad).
    """
    q = _vals(p)
    V = speed
    lam, cf, cw, g = q["lambda"], q["c_f"], q["c_w"], q["g"]
    sl, cl = np.sin(lam), np.cos(lam)
    mu, kap = cf / cw, cl / cw
    mh, Tyy, Tyz, Tzz = q["m_t"] * q["h_t"], q["T_yy"], q["T_yz"], q["T_zz"]
    Fll, Fly, Flz = q["F_ll"], q["F_ly"], q["F_lz"]
    Hf, Ht = q["S_f"] * V, (q["S_f"] + q["S_r"]) * V
    n = nu(q)
    Mxp = Fly + mu * Tyz
    M = _stack(Tyy, Mxp, Mxp, Fll + 2 * mu * Flz + mu * mu * Tzz)
    zero = 0.0 * (Tyy + V)
    C = _stack(
        zero,
        -(Hf * cl + mu * Ht) + V * (Tyz * kap - mu * mh),
        Hf * cl + mu * Ht,
        V * (kap * Flz + mu * (kap * Tzz + n)) + steer_damper,
    )
    K = _stack(
        -g * mh + zero,
        g * n - Ht * V * kap - V * V * kap * mh,
        g * n + zero,
        -g * n * sl + V * Hf * sl * kap + V * V * kap * n + steer_spring,
    )
    return M, C, K


def _stack(a, b, c, d) -> np.ndarray:
    a, b, c, d = np.broadcast_arrays(*(np.asarray(x) for x in (a, b, c, d)))
    return np.stack([np.stack([a, b], -1), np.stack([c, d], -1)], -2)


def to_canonical(p: P17) -> CanonicalMatrices:
    """Meijaard's canonical matrices rebuilt from the report's equations.

    ``M = S M_P S``, ``v C1 = S C_P(v) S``, ``g K0 + v^2 K2 = S K_P(v) S`` with
    ``S = diag(1, -1)`` (``chi = phi``, ``psi = -delta``); ``C1``, ``K0`` and ``K2`` are
    read off at ``v = 1`` m/s and ``v = 0``.

    Parameters
    ----------
    p : Papadopoulos17 or mapping
        The 17 parameters and ``g``.

    Returns
    -------
    CanonicalMatrices
        For comparison with :func:`linear.canonical.canonical` on the same bicycle.
    """
    q = _vals(p)
    g = q["g"]
    m0, _, k0 = appendix_a(q, 0.0)
    _, c1, k1 = appendix_a(q, 1.0)
    k2 = k1 - k0
    return CanonicalMatrices(
        M=_S @ m0 @ _S,
        C1=_S @ c1 @ _S,
        K0=_S @ k0 @ _S / np.asarray(g)[..., None, None],
        K2=_S @ k2 @ _S,
        g=np.asarray(g)[()],
    )


def coefficients(
    p: P17, steer_spring: float | np.ndarray = 0.0, steer_damper: float | np.ndarray = 0.0
) -> StabilityCoefficients:
    """Closed-form coefficients ``a0 ... e2`` (Appendix C, supplement sheets 23.1-23.2).

    Written out from the Appendix A coefficients with ``mu = c_f / c_w`` and
    ``kappa = cos(lambda) / c_w``::

        a0 = T_yy M_psipsi - M_chipsi^2
        b1 = kappa (T_yy F_lz - F_ly T_yz) + mu (kappa det T + T_yy m_f d + F_ly m_t h_t)
             + mu^2 (T_yy m_t l_t + T_yz m_t h_t)
        c0 = -g (m_t h_t M_psipsi + (T_yy sin(lambda) + 2 M_chipsi) nu) + k T_yy
        c2 = kappa T_yy (S_f sin(lambda) + nu) + G^2 - G (kappa T_yz - mu m_t h_t)
             + kappa M_chipsi (S_t + m_t h_t)
        d1 = -g kappa (m_t h_t F_lz + nu T_yz + mu m_t h_t T_zz)
        d3 = kappa (m_t h_t + S_t) G,         G = S_f cos(lambda) + mu S_t
        e0 = g^2 nu (m_t h_t sin(lambda) - nu) - k g m_t h_t
        e2 = -g kappa (m_t h_t S_f sin(lambda) - S_t nu)

    with ``S_t = S_f + S_r`` and a steer spring ``k`` (N m/rad) as in the footnote of
    Appendix C ("increases C by k T_yy, and decreases E by k g m_t h_t"). A steer damper
    ``c`` (N m s/rad), added to ``C_psipsi`` as ``k`` is to ``K_psipsi``, adds the terms
    the pure forms lack (``C_chichi = 0`` and ``K_chichi = -g m_t h_t``)::

        b0 = c T_yy,        d0 = -c g m_t h_t      (c1 = d2 = 0)

    Parameters
    ----------
    p : Papadopoulos17 or mapping
        The 17 parameters and ``g`` (arrays and complex values pass through).
    steer_spring : float or ndarray, optional
        Steer-centering stiffness ``k`` (N m/rad).
    steer_damper : float or ndarray, optional
        Steer damper ``c`` (N m s/rad).

    Returns
    -------
    StabilityCoefficients
        Same units as :func:`linear.polynomial.coefficients`; a
        :class:`linear.polynomial.DeviceCoefficients` when any ``steer_damper`` is
        non-zero.
    """
    q = _vals(p)
    lam, cf, cw, g = q["lambda"], q["c_f"], q["c_w"], q["g"]
    sl, cl = np.sin(lam), np.cos(lam)
    mu, kap = cf / cw, cl / cw
    mh, ml = q["m_t"] * q["h_t"], q["m_t"] * q["l_t"]
    Tyy, Tyz, Tzz = q["T_yy"], q["T_yz"], q["T_zz"]
    Fll, Fly, Flz = q["F_ll"], q["F_ly"], q["F_lz"]
    Sf, St = q["S_f"], q["S_f"] + q["S_r"]
    mfd = q["m_f"] * front_distance(q)
    n = mfd + ml * mu
    detT = Tyy * Tzz - Tyz * Tyz
    Mxp = Fly + mu * Tyz
    Mpp = Fll + 2 * mu * Flz + mu * mu * Tzz
    G = Sf * cl + mu * St
    k = steer_spring
    base = dict(
        a0=Tyy * Mpp - Mxp * Mxp,
        b1=kap * (Tyy * Flz - Fly * Tyz)
        + mu * (kap * detT + Tyy * mfd + Fly * mh)
        + mu * mu * (Tyy * ml + Tyz * mh),
        c0=-g * (mh * Mpp + (Tyy * sl + 2 * Mxp) * n) + k * Tyy,
        c2=kap * Tyy * (Sf * sl + n) + G * G - G * (kap * Tyz - mu * mh) + kap * Mxp * (St + mh),
        d1=-g * kap * (mh * Flz + n * Tyz + mu * mh * Tzz),
        d3=kap * (mh + St) * G,
        e0=g * g * n * (mh * sl - n) - k * g * mh,
        e2=-g * kap * (mh * Sf * sl - St * n),
    )
    cd = np.asarray(steer_damper)
    if not np.any(cd != 0):
        return StabilityCoefficients(**base)
    zero = 0.0 * cd
    return DeviceCoefficients(**base, b0=cd * Tyy, c1=zero, d0=-cd * g * mh, d2=zero)


def routh_hurwitz(c: StabilityCoefficients, speed: float | np.ndarray) -> dict[str, np.ndarray]:
    """The Routh-Hurwitz quantities of section III at given speeds.

    Parameters
    ----------
    c : StabilityCoefficients
        One bicycle or many.
    speed : float or ndarray
        Forward speed ``V`` (m/s).

    Returns
    -------
    dict of str to ndarray
        ``A, B, C, D, E`` (the quartic's coefficients, SI units of ``det``), ``RH = C -
        A D / B - E B / D`` (the report's quantity, units of ``C``) and ``R = (B C D - A
        D^2 - B^2 E) / V^2`` (the form :mod:`linear.stability` uses, ``R = RH B D /
        V^2``).
    """
    quart = c.quartic(speed)
    a, b, cc, d, e = np.moveaxis(quart, -1, 0)
    v = np.asarray(speed, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        rh = cc - a * d / b - e * b / d
        r = (b * cc * d - a * d * d - b * b * e) / (v * v)
    return {"A": a, "B": b, "C": cc, "D": d, "E": e, "RH": rh, "R": r}


def characteristic_speeds(c: StabilityCoefficients) -> dict[str, np.ndarray]:
    """The special speeds of Appendix C, "approximate solutions for large velocities".

    Parameters
    ----------
    c : StabilityCoefficients
        The coefficients of the bicycle's characteristic polynomial.

    Returns
    -------
    dict of str to ndarray
        ``V_C, V_D, V_E`` (m/s): ``sqrt(|c0/c2|)``, ``sqrt(|d1/d3|)``, ``sqrt(|e0/e2|)``,
        above which the lower powers of ``V`` in C, D, E are negligible; ``V_sr`` (m/s):
        the largest of ``(c2 e2 / d3^2)^(1/2)``, ``(e2^2 b1 / d3^3)^(1/4)`` and
        ``(e2^3 a0 / d3^4)^(1/6)`` (absolute values), above which the small real root is
        about ``-E/D``.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        vc = np.sqrt(np.abs(c.c0 / c.c2))
        vd = np.sqrt(np.abs(c.d1 / c.d3))
        ve = np.sqrt(np.abs(c.e0 / c.e2))
        v1 = np.abs(c.c2 * c.e2 / c.d3**2) ** 0.5
        v2 = np.abs(c.e2**2 * c.b1 / c.d3**3) ** 0.25
        v3 = np.abs(c.e2**3 * c.a0 / c.d3**4) ** (1.0 / 6.0)
    return {"V_C": vc, "V_D": vd, "V_E": ve, "V_sr": np.maximum(np.maximum(v1, v2), v3)}


def high_speed_roots(c: StabilityCoefficients, speed: float | np.ndarray) -> np.ndarray:
    """High-speed approximations of the four eigenvalues (Appendix C, items 2 and 3).

    Three roots ``s = V x`` with ``x`` a root of the gravity-free cubic
    ``a0 x^3 + b1 x^2 + c2 x + d3 = 0`` and the small real root ``s_sr = -E / D``.

    Parameters
    ----------
    c : StabilityCoefficients
        One bicycle (scalar coefficients).
    speed : float or ndarray
        Forward speeds ``V`` (m/s).

    Returns
    -------
    ndarray of complex, shape (n, 4)
        Columns: the cubic's complex pair (``Im >= 0`` first), its real root, then
        ``-E/D`` (1/s). If the cubic has three real roots the first two columns hold
        the two largest.
    """
    x = np.roots([float(c.a0), float(c.b1), float(c.c2), float(c.d3)])
    x = x[np.argsort(-np.abs(x.imag) - 1e-9 * x.real)]
    if np.all(x.imag == 0):
        x = np.sort(x.real)[::-1].astype(complex)
        pair, real = x[:2], x[2]
    else:
        pair = np.array([x[0].real + 1j * abs(x[0].imag), x[0].real - 1j * abs(x[0].imag)])
        real = x[2].real
    v = np.atleast_1d(np.asarray(speed, dtype=float))
    q = c.quartic(v)
    small = -q[..., 4] / q[..., 3]
    return np.stack([v * pair[0], v * pair[1], v * real + 0j, small + 0j], axis=-1)


def high_speed_condition(c: StabilityCoefficients) -> dict[str, float | bool]:
    """The large-velocity stability condition of Appendix C, item (3).

    "In this velocity range, stability requires a0, b1, c2, d3 to be positive, and
    c2 > a0 (d3 / b1)".

    Parameters
    ----------
    c : StabilityCoefficients
        One bicycle.

    Returns
    -------
    dict
        ``c2`` and ``a0_d3_over_b1`` (both sides, SI units of ``c2``), ``holds``
        (``c2 > a0 d3 / b1``), ``coefficients_positive`` (``a0, b1, c2, d3 > 0``) and
        ``stable_at_high_speed`` (both).
    """
    a0, b1, c2, d3 = (float(getattr(c, k)) for k in ("a0", "b1", "c2", "d3"))
    rhs = a0 * d3 / b1 if b1 != 0.0 else math.nan
    holds = bool(math.isfinite(rhs) and c2 > rhs)
    positive = bool(min(a0, b1, c2, d3) > 0.0)
    return {
        "c2": c2,
        "a0_d3_over_b1": finite_or_none(rhs),
        "holds": holds,
        "coefficients_positive": positive,
        "stable_at_high_speed": holds and positive,
    }


#: A ratio below this counts as "much smaller" in the validity checks of the
#: approximations of Appendix C.
VALIDITY_RATIO = 0.1


def large_root(c: StabilityCoefficients, speed: float | np.ndarray) -> dict[str, np.ndarray]:
    """The large real root ``s_1r ~ -B/A`` of Appendix C, *Study of coefficients*.

    Valid when ``A/B << B/C, (B/D)^(1/2), (B/E)^(1/3)``; the report prints the second as
    a cube root, which is dimensionally inconsistent (``B/D`` is s^2): neglecting ``D s``
    against ``B s^3`` at ``s ~ B/A`` needs ``(A/B)^2 << B/D``.

    Parameters
    ----------
    c : StabilityCoefficients
        One bicycle.
    speed : float or ndarray
        Speeds ``V`` (m/s).

    Returns
    -------
    dict of str to ndarray
        ``approx`` (``-B/A``, 1/s); ``ratio_C = |A C / B^2|``, ``ratio_D = |A/B| /
        |B/D|^(1/2)``, ``ratio_E = |A/B| / |B/E|^(1/3)`` (dimensionless, all << 1 for
        validity); ``valid`` (all below :data:`VALIDITY_RATIO`); ``nearest`` (the exact
        eigenvalue nearest ``-B/A``, complex, 1/s).
    """
    from whipple.linear.eigen import quartic_roots

    v = np.atleast_1d(np.asarray(speed, dtype=float))
    quart = c.quartic(v)
    a, b, cc, d, e = np.moveaxis(quart, -1, 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        approx = -b / a
        t = np.abs(a / b)
        r_c = np.abs(a * cc / (b * b))
        r_d = t / np.sqrt(np.abs(b / d))
        r_e = t / np.cbrt(np.abs(b / e))
    roots = quartic_roots(quart)
    pick = np.argmin(np.abs(roots - approx[:, None]), axis=-1)
    nearest = np.take_along_axis(roots, pick[:, None], -1)[:, 0]
    ratios = np.stack([r_c, r_d, r_e])
    valid = np.all(np.isfinite(ratios) & (ratios < VALIDITY_RATIO), axis=0)
    return {
        "approx": approx,
        "ratio_C": r_c,
        "ratio_D": r_d,
        "ratio_E": r_e,
        "valid": valid,
        "nearest": nearest,
    }


def index_of_merit(v_min: float | None, p: P17) -> dict[str, float | None]:
    """``V_min^2 / (g L)``, the 'index of merit' of Appendix C, *Scaling rules*.

    "where L is a typical length such as wheelbase or c.m. height ... the smaller the
    better".

    Parameters
    ----------
    v_min : float or None
        Lowest self-stable speed (m/s); ``None`` when nowhere stable.
    p : Papadopoulos17 or mapping
        For ``c_w``, ``h_t`` and ``g``.

    Returns
    -------
    dict
        ``V_min`` (m/s), ``wheelbase`` (``c_w``, m), ``index_wheelbase`` (``V_min^2 /
        (g c_w)``), ``cm_height`` (``h_t``, m), ``index_cm_height`` (``V_min^2 /
        (g h_t)``); indices ``None`` without a stable speed.
    """
    q = _vals(p)
    g, cw, ht = float(q["g"]), float(q["c_w"]), float(q["h_t"])
    out: dict[str, float | None] = {"V_min": v_min, "wheelbase": cw, "cm_height": ht}
    out["index_wheelbase"] = None if v_min is None else v_min**2 / (g * cw)
    out["index_cm_height"] = None if v_min is None else v_min**2 / (g * ht)
    return out


def sign_table(c: StabilityCoefficients, speed: np.ndarray) -> dict[str, np.ndarray]:
    """Signs of the Routh-Hurwitz tests ``A, B, C, D, E, RH`` at given speeds.

    Parameters
    ----------
    c : StabilityCoefficients
        One bicycle (with or without steer devices).
    speed : ndarray
        Speeds (m/s), in the order to be shown.

    Returns
    -------
    dict of str to ndarray
        Per test, ``np.sign`` of its value (``RH``: the report's ``C - A D/B - E B/D``,
        NaN where ``B`` or ``D`` vanishes); ``stable``: all positive; ``changed_TEST``:
        whether the sign differs from the previous speed (``False`` at the first).
    """
    rh = routh_hurwitz(c, speed)
    out: dict[str, np.ndarray] = {}
    allpos = np.ones(np.shape(speed), dtype=bool)
    for k in ("A", "B", "C", "D", "E", "RH"):
        sg = np.sign(rh[k])
        out[k] = sg
        allpos &= sg > 0
        prev = np.concatenate([sg[:1], sg[:-1]])
        out[f"changed_{k}"] = ~((sg == prev) | (np.isnan(sg) & np.isnan(prev)))
    out["stable"] = allpos
    return out


def load(spec: str | Path) -> Papadopoulos17:
    """Read a 17-parameter file: TOML with a ``[papadopoulos]`` table.

    Parameters
    ----------
    spec : str or Path
        Path of a ``.toml`` file (``name`` and ``source`` optional at top level).

    Raises
    ------
    ParameterError
        ``bike: ...`` for an unreadable file, ``parameter 'NAME': ...`` for bad values.
    """
    path = Path(spec)
    doc = read_toml(spec)
    table = doc.get("papadopoulos")
    if not isinstance(table, dict):
        raise ParameterError(f"bike: {spec} has no [papadopoulos] table")
    return Papadopoulos17(
        validate(table),
        name=str(doc.get("name", path.stem)),
        source=str(doc.get("source", str(spec))),
    )


def to_toml(p: Papadopoulos17) -> str:
    """TOML text of a 17-parameter bicycle (readable by :func:`load`).

    Parameters
    ----------
    p : Papadopoulos17
        The bicycle.
    """
    lines = [
        "# Papadopoulos (1987) 17-parameter form: report axes y forward, z up, at the rear",
        "# contact; chi lean right, psi steer left. SI units (see design.papadopoulos.UNITS).",
        f"name = {_toml_str(p.name)}",
        f"source = {_toml_str(p.source)}",
        "",
        "[papadopoulos]",
    ]
    for key in NAMES:
        lines.append(f"{key} = {float(p.values[key])!r}  # {UNITS[key]}")
    return "\n".join(lines) + "\n"


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def from_parameter_set(p: ParameterSet) -> Papadopoulos17:
    """The validated 17-parameter form of a benchmark :class:`ParameterSet`.

    Parameters
    ----------
    p : ParameterSet
        The bicycle (25 benchmark parameters).
    """
    raw = {k: float(v) for k, v in from_benchmark(p).items()}
    return Papadopoulos17(validate(raw), name=p.name, source=f"17-parameter form of {p.source}")
