"""Disturbances, misalignment and steer laws (Papadopoulos 1987, sections IV-V, Appendix B).

Coordinates are the report's: ``y`` forward along the ground from the rear contact
``P_r``, ``z`` up, both in the plane of the upright rear assembly; ``X`` to the right;
``chi`` lean right, ``psi`` steer left (rad); ``M_chi`` tips right, ``M_psi`` turns the
handlebar left (N m). A lateral force ``F`` (N) is positive in ``+X`` (to the right: a
wind blowing from the left).

Generalised forces of a lateral point force
    The lean and steer equations are eq. (2a) and eq. (3) + ``mu`` eq. (2b)
    (``mu = c_f / c_w``), the combinations in which the contact forces do not appear. A
    force ``F`` at ``(y, z)`` adds ``F z`` to the right-hand side of (2a), ``-F y`` to
    (2b) and, on the front assembly only, ``F b`` to (3), where
    ``b = c_w cos(lambda) + c_f - y cos(lambda) - z sin(lambda)`` is the perpendicular
    distance of the point *behind* the steer axis. Hence::

        rear  assembly:  M_chi = F z,   M_psi = -mu y F
        front assembly:  M_chi = F z,   M_psi = (b - mu y) F

"Fixed lines" (section V, Fig. 4)
    ``M_psi = 0``: for the rear the vertical ``y = 0`` through ``P_r``; for the front the
    line ``(cos(lambda) + mu) y + sin(lambda) z = c_w cos(lambda) + c_f`` through
    ``P_f = (c_w, 0)`` and ``P'' = (0, (c_w cos(lambda) + c_f) / sin(lambda))``, where
    the steer axis meets the rear fixed line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from whipple.errors import InputError
from whipple.linear.parameters import ParameterSet

from .papadopoulos import P17, appendix_a
from .steady import _det, _p17, _speed_poly, assemblies, det_k_is_zero, positive_intervals

__all__ = [
    "fixed_lines",
    "point_force_moments",
    "default_points",
    "sidewind",
    "misalignment",
    "LeanSteer",
    "lean_steer",
    "lean_steer_ranges",
    "lean_steer_gains",
    "skateboard",
]


def fixed_lines(p: P17 | ParameterSet) -> dict[str, object]:
    """The front and rear 'fixed lines' of section V (Fig. 4).

    Parameters
    ----------
    p : Papadopoulos17 or ParameterSet
        The bicycle.

    Returns
    -------
    dict
        ``P_r``, ``P_f``: contacts ``(y, z)`` (m); ``P_double_prime``: ``(0, z'')`` where
        the steer axis meets the vertical through ``P_r`` (``None`` for a vertical steer
        axis, when the front line is the vertical through ``P_f``); ``front_line``:
        ``(a_y, a_z, a_0)`` of ``a_y y + a_z z = a_0``; ``steer_axis_ground``: ``y`` (m) of
        ``P'``, where the steer axis meets the ground.
    """
    q = _p17(p)
    lam, cf, cw = float(q["lambda"]), float(q["c_f"]), float(q["c_w"])
    sl, cl = np.sin(lam), np.cos(lam)
    mu = cf / cw
    zpp = (cw * cl + cf) / sl if abs(sl) > 1e-12 else None
    return {
        "P_r": (0.0, 0.0),
        "P_f": (cw, 0.0),
        "P_double_prime": None if zpp is None else (0.0, float(zpp)),
        "front_line": (float(cl + mu), float(sl), float(cw * cl + cf)),
        "steer_axis_ground": float(cw + cf / cl),
    }


def point_force_moments(
    p: P17 | ParameterSet,
    force: float | np.ndarray,
    point: tuple[float, float],
    assembly: str,
) -> tuple[np.ndarray, np.ndarray]:
    """``(M_chi, M_psi)`` (N m) of a lateral force ``F`` (N, ``+X``) at ``point = (y, z)`` (m).

    Parameters
    ----------
    p : Papadopoulos17, mapping or ParameterSet
    force : float or ndarray
        Lateral force (N), positive to the right.
    point : (float, float)
        ``(y, z)`` of the point of application (m): forward of ``P_r``, up.
    assembly : {'front', 'rear'}
        Which body the force acts on.
    """
    if assembly not in ("front", "rear"):
        raise InputError(f"assembly: must be 'front' or 'rear', got {assembly!r}")
    q = _p17(p)
    y, z = point
    lam, cf, cw = q["lambda"], q["c_f"], q["c_w"]
    mu = cf / cw
    f = np.asarray(force, dtype=float)
    m_psi = -mu * y * f
    if assembly == "front":
        b = cw * np.cos(lam) + cf - y * np.cos(lam) - z * np.sin(lam)
        m_psi = m_psi + b * f
    return z * f, m_psi


def default_points(p: P17 | ParameterSet) -> dict[str, tuple[float, float]]:
    """Default points of the side forces (m): the front and rear assemblies' mass centres.

    A massless front assembly has no mass centre: its point is then ``(c_w, h_t / 2)``,
    above the front contact.

    Parameters
    ----------
    p : Papadopoulos17 or ParameterSet
        The bicycle.
    """
    q = _p17(p)
    a = assemblies(q)
    front = (float(q["c_w"] + q["l_f"]), float(q["h_f"]))
    if q["m_f"] == 0.0:
        front = (float(q["c_w"]), 0.5 * float(q["h_t"]))
    return {"front": front, "rear": (a["l_r"], a["h_r"])}


def sidewind(
    p: P17 | ParameterSet,
    speed: float | np.ndarray,
    front_force: float,
    front_point: tuple[float, float],
    rear_force: float,
    rear_point: tuple[float, float],
) -> dict[str, np.ndarray]:
    """Steady and initial response to lateral forces on the two assemblies (section V).

    With ``(M_chi)_w`` and ``(M_psi)_w`` of :func:`point_force_moments` summed::

        steady:   [chi, psi] = K^-1 [(M_chi)_w, (M_psi)_w]
        psi = 0   exactly when K_psichi / K_chichi = (M_psi)_w / (M_chi)_w
        initial:  psi'' / chi'' = ((M_psi)_w M_chichi - (M_chi)_w M_psichi)
                                  / ((M_chi)_w M_psipsi - (M_psi)_w M_chipsi)

    Parameters
    ----------
    p : Papadopoulos17, mapping or ParameterSet
    speed : float or ndarray
        Forward speeds (m/s).
    front_force, rear_force : float
        Lateral forces (N, ``+X``).
    front_point, rear_point : (float, float)
        Their points ``(y, z)`` (m).

    Returns
    -------
    dict of str to ndarray
        ``M_chi``, ``M_psi`` (N m); ``chi``, ``psi`` (rad, steady; NaN where
        ``det K = 0``: no steady state); ``detK_zero`` (bool, see
        :func:`design.steady.det_k_is_zero`); ``bike_ratio`` ``K_psichi / K_chichi``
        and ``wind_ratio`` ``M_psi / M_chi`` (1; ``inf`` for ``M_chi = 0``); ``initial_ratio``
        ``psi'' / chi''`` (1); ``chi_ddot0``, ``psi_ddot0`` (rad/s^2).
    """
    q = _p17(p)
    v = np.asarray(speed, dtype=float)
    xf, pf = point_force_moments(q, front_force, front_point, "front")
    xr, pr = point_force_moments(q, rear_force, rear_point, "rear")
    mx, mp = float(xf + xr), float(pf + pr)
    m, _, k = appendix_a(q, v)
    zero = det_k_is_zero(k)
    det = np.where(zero, np.nan, _det(k))
    with np.errstate(divide="ignore", invalid="ignore"):
        chi = (k[..., 1, 1] * mx - k[..., 0, 1] * mp) / det
        psi = (-k[..., 1, 0] * mx + k[..., 0, 0] * mp) / det
        detm = _det(m)
        chi_dd = (m[..., 1, 1] * mx - m[..., 0, 1] * mp) / detm
        psi_dd = (m[..., 0, 0] * mp - m[..., 1, 0] * mx) / detm
        wind = mp / mx if mx != 0 else np.inf
        init = (mp * m[..., 0, 0] - mx * m[..., 1, 0]) / (mx * m[..., 1, 1] - mp * m[..., 0, 1])
    z = 0 * v
    return {
        "M_chi": mx + z,
        "M_psi": mp + z,
        "chi": chi,
        "psi": psi,
        "bike_ratio": k[..., 1, 0] / k[..., 0, 0] + z,
        "wind_ratio": wind + z,
        "initial_ratio": init + z,
        "chi_ddot0": chi_dd + z,
        "psi_ddot0": psi_dd + z,
        "detK_zero": zero,
    }


def misalignment(
    p: P17 | ParameterSet,
    speed: float | np.ndarray,
    offset: float = 0.0,
    toe: float = 0.0,
) -> dict[str, np.ndarray]:
    """Straight-line trim and hands-off equilibrium of a misaligned bicycle (section V).

    ``offset`` ``e`` (m): the front contact lies ``e`` to the right of the rear
    assembly's centre plane (fork or wheel offset; the front mass is not moved).
    ``toe`` ``alpha`` (rad): the front wheel points ``alpha`` to the left of the fork's
    plane, about a vertical axis through its contact.

    The offset puts the front load ``N_f = m_t g l_t / c_w`` a distance ``e`` to the
    side: on eq. (2a) a moment ``-e N_f`` (about the rear ground line) and on eq. (3)
    ``+e N_f sin(lambda)`` (about the steer axis), nothing on (2b). The toe turns the
    front heading into ``theta + psi cos(lambda) + alpha``; every velocity-dependent
    ``K`` term comes from that heading, so it acts as the forcing
    ``-(K(V) - K(0)) [0, alpha / cos(lambda)]``. The straight-line trim follows the
    report's three steps: (a) ``psi = -alpha / cos(lambda)`` makes the traces parallel;
    (b) the lean that puts the mass centre over the contact line solves the lean
    equation with the static ``K(0)``; (c) the steer moment is what the steer equation
    then lacks.

    Parameters
    ----------
    p : Papadopoulos17, mapping or ParameterSet
    speed : float or ndarray
        Forward speeds (m/s).
    offset : float
        ``e`` (m), to the right.
    toe : float
        ``alpha`` (rad), to the left.

    Returns
    -------
    dict of str to ndarray
        ``straight_psi``, ``straight_chi`` (rad) and ``straight_M_psi`` (N m, the rider's
        steer moment, left positive) with its three parts ``straight_M_psi_lean`` (the
        lean's share ``K_psichi(0) chi``), ``straight_M_psi_steer`` (the steer angle's
        share ``K_psipsi(0) psi``) and ``straight_M_psi_load`` (the offset load's,
        ``-e N_f sin(lambda)``); ``free_chi``, ``free_psi`` (rad): the steady
        hands-off state (a turn; reached only where self-stable; NaN where ``det K = 0``:
        no steady state); ``free_curvature`` (1/m, left positive); ``detK_zero`` (bool,
        see :func:`design.steady.det_k_is_zero`).
    """
    if not np.isfinite(offset):
        raise InputError(f"offset: must be a finite number of metres, got {offset!r}")
    if not (np.isfinite(toe) and abs(toe) < 0.5):
        raise InputError(f"toe: must be a small angle in rad (|toe| < 0.5), got {toe!r}")
    q = _p17(p)
    v = np.asarray(speed, dtype=float)
    a = assemblies(q)
    sl, cl = np.sin(q["lambda"]), np.cos(q["lambda"])
    load = np.array([-offset * a["N_f"], offset * a["N_f"] * sl])
    _, _, k0 = appendix_a(q, 0.0)
    _, _, k = appendix_a(q, v)
    shift = toe / cl
    f = load - (k - k0)[..., :, 1] * shift
    zero = det_k_is_zero(k)
    det = np.where(zero, np.nan, _det(k))
    with np.errstate(divide="ignore", invalid="ignore"):
        chi = (k[..., 1, 1] * f[..., 0] - k[..., 0, 1] * f[..., 1]) / det
        psi = (-k[..., 1, 0] * f[..., 0] + k[..., 0, 0] * f[..., 1]) / det
    psi_s = -shift
    chi_s = (load[0] - k0[0, 1] * psi_s) / k0[0, 0]
    lean_part = k0[1, 0] * chi_s
    steer_part = k0[1, 1] * psi_s
    z = 0 * v
    return {
        "straight_psi": psi_s + z,
        "straight_chi": chi_s + z,
        "straight_M_psi": lean_part + steer_part - load[1] + z,
        "straight_M_psi_lean": lean_part + z,
        "straight_M_psi_steer": steer_part + z,
        "straight_M_psi_load": -load[1] + z,
        "free_chi": chi,
        "free_psi": psi,
        "free_curvature": (psi + shift) * cl / q["c_w"],
        "detK_zero": zero,
    }


# ------------------------------------------------------------------ lean-steer law


@dataclass(frozen=True)
class LeanSteer:
    """The lean equation under the steer law ``psi = -k0 chi`` (section IV, Appendix B).

    ``a chi'' + b chi' + c chi = M_chi`` with ``a = M_chichi - k0 M_chipsi`` (kg m^2),
    ``b = -k0 C_chipsi`` (N m s/rad), ``c = K_chichi - k0 K_chipsi`` (N m/rad); stable
    when all three have one sign. The steer moment that keeps the law is
    ``M_psi = a_s chi'' + b_s chi' + c_s chi`` from the steer equation.

    Attributes
    ----------
    speed : ndarray
        m/s.
    gain : float
        ``k0`` (rad steer left per rad lean right, so ``k0 > 0`` steers into the lean).
    a, b, c : ndarray
        Coefficients above.
    a_s, b_s, c_s : ndarray
        ``M_psichi - k0 M_psipsi``, ``C_psichi - k0 C_psipsi``, ``K_psichi - k0 K_psipsi``.
    eigenvalues : ndarray of complex, shape (n, 2)
        Roots of ``a s^2 + b s + c`` (1/s).
    stable : ndarray of bool
    """

    speed: np.ndarray
    gain: float
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    a_s: np.ndarray
    b_s: np.ndarray
    c_s: np.ndarray
    eigenvalues: np.ndarray
    stable: np.ndarray


def lean_steer(p: P17 | ParameterSet, speed: float | np.ndarray, gain: float) -> LeanSteer:
    """Reduce the lean equation with ``psi = -k0 chi`` (see :class:`LeanSteer`).

    Parameters
    ----------
    p : Papadopoulos17, mapping or ParameterSet
    speed : float or ndarray
        Forward speeds (m/s).
    gain : float
        ``k0`` (rad/rad).
    """
    if not np.isfinite(gain):
        raise InputError(f"gain: must be a finite number (rad/rad), got {gain!r}")
    q = _p17(p)
    v = np.atleast_1d(np.asarray(speed, dtype=float))
    m, c, k = appendix_a(q, v)
    ones = np.ones_like(v)
    a = (m[..., 0, 0] - gain * m[..., 0, 1]) * ones
    b = -gain * c[..., 0, 1] * ones
    cc = (k[..., 0, 0] - gain * k[..., 0, 1]) * ones
    disc = np.sqrt((b * b - 4 * a * cc).astype(complex))
    with np.errstate(divide="ignore", invalid="ignore"):
        roots = np.stack([(-b + disc) / (2 * a), (-b - disc) / (2 * a)], axis=-1)
    stable = ((a > 0) & (b > 0) & (cc > 0)) | ((a < 0) & (b < 0) & (cc < 0))
    return LeanSteer(
        speed=v,
        gain=float(gain),
        a=a,
        b=b,
        c=cc,
        a_s=(m[..., 1, 0] - gain * m[..., 1, 1]) * ones,
        b_s=(c[..., 1, 0] - gain * c[..., 1, 1]) * ones,
        c_s=(k[..., 1, 0] - gain * k[..., 1, 1]) * ones,
        eigenvalues=roots,
        stable=stable,
    )


def lean_steer_ranges(p: P17 | ParameterSet, gain: float) -> list[tuple[float, float]]:
    """Forward speeds (m/s) where the law ``psi = -k0 chi`` is stable: open intervals,
    right end ``inf`` for none. ``a``, ``b``, ``c`` of :class:`LeanSteer` are
    polynomials of degree <= 2 in ``V`` (read off at ``V = 0, +-1``).

    Parameters
    ----------
    p : Papadopoulos17 or ParameterSet
        The bicycle.
    gain : float
        The gain ``k0`` of ``psi = -k0 chi`` (rad of steer per rad of lean).
    """
    q = _p17(p)
    polys = [
        _speed_poly(lambda v, f=f: float(getattr(lean_steer(q, v, gain), f)[0]))
        for f in ("a", "b", "c")
    ]
    return sorted(positive_intervals(polys) + positive_intervals([-x for x in polys]))


def lean_steer_gains(p: P17 | ParameterSet, speed: float | np.ndarray) -> list[list[tuple]]:
    """Gains ``k0`` that stabilise the lean-steer law at each speed.

    Each of ``a, b, c`` is ``alpha + beta k0``; the stable gains are where all three are
    positive or all negative: at most two open intervals (ends ``-inf``/``inf``).

    Parameters
    ----------
    p : Papadopoulos17 or ParameterSet
        The bicycle.
    speed : float or ndarray
        Forward speeds (m/s).

    Returns
    -------
    list (one per speed) of list of (float, float)
        Intervals of ``k0`` (rad/rad).
    """
    q = _p17(p)
    v = np.atleast_1d(np.asarray(speed, dtype=float))
    base, unit = lean_steer(q, v, 0.0), lean_steer(q, v, 1.0)
    out = []
    for i in range(v.size):
        al = np.array([base.a[i], base.b[i], base.c[i]])
        be = np.array([unit.a[i], unit.b[i], unit.c[i]]) - al
        found = []
        for s in (1.0, -1.0):
            lo, hi = -np.inf, np.inf
            for x, y in zip(s * al, s * be, strict=True):
                if y == 0.0:
                    if x <= 0.0:
                        lo, hi = np.inf, -np.inf
                elif y > 0.0:
                    lo = max(lo, -x / y)
                else:
                    hi = min(hi, -x / y)
            if lo < hi:
                found.append((float(lo), float(hi)))
        out.append(sorted(found))
    return out


def skateboard(
    mass: float,
    height: float,
    spacing: float,
    roll_gyration: float = 0.0,
    yaw_gyration: float = 0.0,
    ahead: float = 0.0,
    g: float = 9.81,
) -> dict[str, float]:
    """A skateboard (rider + board) as the report's bicycle about ``P_r^im`` (Appendix B).

    Both trucks steer, opposite and equal, so the imaginary non-steering contact
    ``P_r^im`` is half-way between the axles and the 'wheelbase' is ``spacing / 2``;
    trail, head angle, front mass and wheel spin are taken as zero (the report: "any
    trail is ignored for simplicity"). ``psi`` is then the front truck's steer and the
    truck law ``psi = -k0 chi`` is analysed with :func:`lean_steer`.

    Parameters
    ----------
    mass : float
        Rider and board (kg).
    height : float
        Mass-centre height (m).
    spacing : float
        Distance between the truck axles (m).
    roll_gyration, yaw_gyration : float
        Central radii of gyration about the forward and vertical axes (m).
    ahead : float
        Mass centre ahead of the mid-point ``P_r^im`` (m).
    g : float
        Gravity (m/s^2).

    Returns
    -------
    dict of str to float
        The 17 parameters and ``g`` (for :func:`lean_steer`, not validated).
    """
    for name, x in (("mass", mass), ("height", height), ("spacing", spacing)):
        if not (np.isfinite(x) and x > 0):
            raise InputError(f"skateboard {name}: must be positive, got {x!r}")
    m, h, l = float(mass), float(height), float(ahead)
    return {
        "m_t": m,
        "h_t": h,
        "l_t": l,
        "m_f": 0.0,
        "h_f": 0.0,
        "l_f": 0.0,
        "T_yy": m * (h * h + roll_gyration**2),
        "T_yz": -m * h * l,
        "T_zz": m * (l * l + yaw_gyration**2),
        "F_ll": 0.0,
        "F_ly": 0.0,
        "F_lz": 0.0,
        "S_f": 0.0,
        "S_r": 0.0,
        "lambda": 0.0,
        "c_f": 0.0,
        "c_w": 0.5 * float(spacing),
        "g": float(g),
    }
