"""Steady states and forced responses (Papadopoulos 1987, section V and Appendix B).

All functions take the report's 17-parameter form (:mod:`design.papadopoulos`, or a
benchmark :class:`~linear.parameters.ParameterSet`, converted) and work in the report's
coordinates: ``chi`` lean right, ``psi`` steer *left* (rad), ``M_chi`` lean moment tipping
right, ``M_psi`` steer moment turning the handlebar *left* (N m). Meijaard's steer
``delta = -psi`` and steer torque ``T_delta = -M_psi``.

Steady relations (section V, "Effect of steer torque" and "Effect of lean torque")::

    K [chi, psi] = [M_chi, M_psi],   det K = E (the constant term of the quartic)
    balanced turn:  chi_bal = -K_chipsi psi / K_chichi,
                    M_psi_bal = det K / K_chichi psi      (steady-turn steering stiffness)
    lean moment:    chi = K_psipsi / det K M_chi,  psi = -K_psichi / det K M_chi
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from whipple.errors import InputError
from whipple.linear.parameters import ParameterSet

from .papadopoulos import P17, Papadopoulos17, appendix_a, from_benchmark, front_distance

__all__ = [
    "as_p17",
    "assemblies",
    "eigenvalues",
    "steady_turning",
    "det_k_zero_speeds",
    "det_k_is_zero",
    "positive_intervals",
    "MomentResponse",
    "MomentHistory",
    "moment_history",
    "lean_feedback_gains",
    "HISTORY_KINDS",
    "constant_moment_response",
    "tricycle_ranges",
    "tricycle_torque",
    "smooth_ramp",
    "sine_history",
    "sampled_history",
    "steady_side_forces",
    "steady_turn_torque",
    "steady_response",
    "tricycle",
    "contact_forces",
    "ForcedResponse",
    "steer_torque_response",
]


def _p17(p: P17 | ParameterSet):
    if isinstance(p, ParameterSet):
        return from_benchmark(p)
    return p.values if isinstance(p, Papadopoulos17) else p


def as_p17(p: P17 | ParameterSet) -> dict[str, float]:
    """The 17 parameters (and ``g``) of a bicycle as a plain dict of floats.

    Parameters
    ----------
    p : Papadopoulos17 or ParameterSet
        The bicycle.
    """
    return {k: float(v) for k, v in _p17(p).items()}


def assemblies(p: P17 | ParameterSet) -> dict[str, float]:
    """Per-assembly quantities derived from the 17 parameters (Fig. A1, A4, A7).

    Parameters
    ----------
    p : Papadopoulos17 or ParameterSet
        The bicycle.

    Returns
    -------
    dict of str to float
        ``m_r`` (kg), ``l_r``, ``h_r`` (m): rear-assembly mass and mass centre from
        ``P_r`` (``m_t l_t = m_r l_r + m_f (c_w + l_f)``, ``m_t h_t = m_r h_r + m_f h_f``);
        ``d`` (m): front mass centre ahead of the steer axis; ``nu`` (kg m); ``N_f``,
        ``N_r`` (N): static vertical loads of Fig. A7, ``m_t g l_t / c_w`` and the rest.
    """
    q = as_p17(p)
    mr = q["m_t"] - q["m_f"]
    lr = (q["m_t"] * q["l_t"] - q["m_f"] * (q["c_w"] + q["l_f"])) / mr
    hr = (q["m_t"] * q["h_t"] - q["m_f"] * q["h_f"]) / mr
    nf = q["m_t"] * q["g"] * q["l_t"] / q["c_w"]
    return {
        "m_r": mr,
        "l_r": lr,
        "h_r": hr,
        "d": float(front_distance(q)),
        "nu": float(q["m_f"] * front_distance(q) + q["m_t"] * q["l_t"] * q["c_f"] / q["c_w"]),
        "N_f": nf,
        "N_r": q["m_t"] * q["g"] - nf,
    }


def eigenvalues(p: P17 | ParameterSet, speed: float | np.ndarray) -> np.ndarray:
    """Eigenvalues (1/s) of the unforced lean and steer equations, shape ``(..., 4)``,
    sorted by decreasing real part.

    Parameters
    ----------
    p : Papadopoulos17 or ParameterSet
        The bicycle.
    speed : float or ndarray
        Forward speeds (m/s).
    """
    m, c, k = appendix_a(_p17(p), np.asarray(speed, dtype=float))
    m = np.broadcast_to(m, k.shape)
    minv = np.linalg.inv(m)
    top = np.concatenate([np.zeros_like(k), np.broadcast_to(np.eye(2), k.shape)], axis=-1)
    bot = np.concatenate([-minv @ k, -minv @ c], axis=-1)
    ev = np.linalg.eigvals(np.concatenate([top, bot], axis=-2))
    return np.take_along_axis(ev, np.argsort(-ev.real, axis=-1), axis=-1)


def _det(k: np.ndarray) -> np.ndarray:
    return k[..., 0, 0] * k[..., 1, 1] - k[..., 0, 1] * k[..., 1, 0]


#: Relative size below which ``det K`` counts as zero (see :func:`det_k_is_zero`).
DET_K_RTOL = 1e-9


def det_k_is_zero(k: np.ndarray) -> np.ndarray:
    """Where ``det K = 0`` to rounding: no steady state, and not asymptotically stable.

    ``det K = K_chichi K_psipsi - K_chipsi K_psichi`` is taken as zero where
    ``|det K| <= DET_K_RTOL (|K_chichi K_psipsi| + |K_chipsi K_psichi|)`` (both terms
    in N^2 m^2/rad^2): at a computed capsize speed the two products cancel to
    about 1e-14 of their size, and for designs such as ``primitive_1a`` they cancel at
    every speed. ``K^-1 f`` is then undefined (the linear equations give no steady
    state) and the zero eigenvalue means no asymptotic stability.

    Parameters
    ----------
    k : ndarray, shape (..., 2, 2)
        Stiffness matrices (N m/rad).

    Returns
    -------
    ndarray of bool
        One flag per matrix.
    """
    scale = np.abs(k[..., 0, 0] * k[..., 1, 1]) + np.abs(k[..., 0, 1] * k[..., 1, 0])
    return np.abs(_det(k)) <= DET_K_RTOL * scale


def steady_turning(p: P17 | ParameterSet, speed: float | np.ndarray) -> dict[str, np.ndarray]:
    """Steady turning against speed (section V, "Effect of steer torque" / "lean torque").

    With ``kappa = cos(lambda) / c_w`` the path curvature per unit steer (Appendix A:
    ``theta' = V kappa psi`` in a steady turn), per unit steer ``psi`` (rad) of a
    balanced turn (``M_chi = 0``)::

        M_psi_bal / psi = det K / K_chichi         chi_bal / psi = -K_chipsi / K_chichi

    and per unit curvature (1/m) the same divided by ``kappa``. Under a constant lean
    moment with the handlebar free (``M_psi = 0``)::

        chi / M_chi = K_psipsi / det K             psi / M_chi = -K_psichi / det K

    and, to ride *straight* under ``M_chi`` (``psi = 0``), ``chi = M_chi / K_chichi`` and
    ``M_psi / M_chi = K_psichi / K_chichi`` (section V, bracketed remark).

    Parameters
    ----------
    p : Papadopoulos17, mapping or ParameterSet
        One bicycle.
    speed : float or ndarray
        Forward speeds ``V`` (m/s).

    Returns
    -------
    dict of str to ndarray
        ``K_chichi, K_chipsi, K_psichi, K_psipsi`` (N m/rad), ``detK`` (N^2 m^2/rad^2;
        equal to ``E`` of the quartic; exactly 0 where ``detK_zero``),
        ``torque_per_steer`` (N m/rad),
        ``lean_per_steer`` (rad/rad), ``curvature_per_steer`` (1/(m rad)),
        ``torque_per_curvature`` (N m^2), ``lean_per_curvature`` (rad m),
        ``lean_per_lean_moment``, ``steer_per_lean_moment`` (rad/(N m)),
        ``straight_steer_moment_per_lean_moment`` (1); ``detK_zero`` (bool,
        :func:`det_k_is_zero`). Entries divided by ``det K`` are NaN where ``det K = 0``
        (no steady state).
    """
    q = _p17(p)
    v = np.asarray(speed, dtype=float)
    _, _, k = appendix_a(q, v)
    det = _det(k)
    zero = det_k_is_zero(k)
    det = np.where(zero, 0.0, det)
    det_or_nan = np.where(zero, np.nan, det)
    kap = np.cos(q["lambda"]) / q["c_w"]
    with np.errstate(divide="ignore", invalid="ignore"):
        tps = det / k[..., 0, 0]
        lps = -k[..., 0, 1] / k[..., 0, 0]
        return {
            "K_chichi": k[..., 0, 0] + 0 * v,
            "K_chipsi": k[..., 0, 1],
            "K_psichi": k[..., 1, 0] + 0 * v,
            "K_psipsi": k[..., 1, 1],
            "detK": det,
            "torque_per_steer": tps,
            "lean_per_steer": lps,
            "curvature_per_steer": kap + 0 * v,
            "torque_per_curvature": tps / kap,
            "lean_per_curvature": lps / kap,
            "lean_per_lean_moment": k[..., 1, 1] / det_or_nan,
            "steer_per_lean_moment": -k[..., 1, 0] / det_or_nan,
            "straight_steer_moment_per_lean_moment": k[..., 1, 0] / k[..., 0, 0] + 0 * v,
            "detK_zero": zero,
        }


def positive_intervals(polys: list[np.ndarray], upper: float = np.inf) -> list[tuple[float, float]]:
    """Intervals of ``x`` in ``(0, upper)`` where every polynomial is positive.

    Parameters
    ----------
    polys : list of array_like
        Coefficients, lowest power first (``c0 + c1 x + c2 x^2 ...``).
    upper : float
        Right end of the search (``inf`` for none).

    Returns
    -------
    list of (float, float)
        Open intervals, merged; the right end is ``inf`` where it has none.
    """
    roots: list[float] = []
    for c in polys:
        c = np.trim_zeros(np.asarray(c, dtype=float), "b")
        if c.size > 1:
            for r in np.roots(c[::-1]):
                if abs(r.imag) <= 1e-12 * max(1.0, abs(r)) and 0.0 < r.real < upper:
                    roots.append(float(r.real))
    edges = [0.0, *sorted(set(roots)), float(upper)]
    out: list[tuple[float, float]] = []
    for lo, hi in itertools.pairwise(edges):
        if hi <= lo:
            continue
        mid = 2.0 * lo + 1.0 if not np.isfinite(hi) else 0.5 * (lo + hi)
        if all(np.polyval(np.asarray(c, dtype=float)[::-1], mid) > 0 for c in polys):
            if out and out[-1][1] == lo:
                out[-1] = (out[-1][0], hi)
            else:
                out.append((lo, hi))
    return out


def _speed_poly(f: Callable[[float], float]) -> np.ndarray:
    """Coefficients ``[c0, c1, c2]`` of a quantity quadratic in ``V`` (from V = 0, 1, -1)."""
    f0, f1, fm = f(0.0), f(1.0), f(-1.0)
    return np.array([f0, 0.5 * (f1 - fm), 0.5 * (f1 + fm) - f0])


#: Relative size, against the terms that make it up, below which a closed-form ``det K``
#: coefficient (``e0`` or ``e2``) counts as zero: rounding is ~1e-16 of those terms.
DET_K_COEFF_RTOL = 1e-12


def det_k_zero_speeds(p: P17 | ParameterSet) -> dict[str, object]:
    """Speeds where ``det K`` (= ``E``, section V) changes sign: the capsize speed.

    ``det K = e0 + e2 V^2`` when the wheel momenta are ``H = S V``, with the closed-form
    ``e0, e2`` of :func:`design.papadopoulos.coefficients` (the ones ``whipple
    stability`` uses, so the capsize speed agrees with it). A coefficient counts as zero
    only where it is below :data:`DET_K_COEFF_RTOL` of the terms that make it up
    (``e0 = g^2 nu (m_t h_t sin(lambda) - nu)``, ``e2 = -g kappa (m_t h_t S_f sin(lambda)
    - S_t nu)``): a small but genuine ``e2`` (``benchmark_gyro_free``, ``e2 = -5.06e-10``)
    is kept and gives its zero, however far above
    :data:`linear.stability.PHYSICAL_SPEED_LIMIT` it lies.

    Parameters
    ----------
    p : Papadopoulos17 or ParameterSet
        The bicycle.

    Returns
    -------
    dict
        ``poly``: ``[c0, c1, c2]`` of ``det K = c0 + c1 V + c2 V^2``
        (N^2 m^2/rad^2, per m/s, per m^2/s^2; ``c1 = 0``); ``speeds``: the positive
        zeros (m/s), ascending; ``everywhere``: True where ``det K = 0`` at every speed
        (then ``speeds`` is empty); ``beyond_physical_limit``: True where a zero lies
        above :data:`linear.stability.PHYSICAL_SPEED_LIMIT` (100 m/s).
    """
    from whipple.linear.stability import PHYSICAL_SPEED_LIMIT

    from .papadopoulos import coefficients, nu

    q = _p17(p)
    c = coefficients(q)
    g, lam, cw = float(q["g"]), float(q["lambda"]), float(q["c_w"])
    mh = float(q["m_t"]) * float(q["h_t"])
    sf, st = float(q["S_f"]), float(q["S_f"]) + float(q["S_r"])
    n, sl, kap = float(nu(q)), np.sin(lam), np.cos(lam) / cw
    e0, e2 = float(c.e0), float(c.e2)
    size0 = g * g * abs(n) * (abs(mh * sl) + abs(n))
    size2 = g * abs(kap) * (abs(mh * sf * sl) + abs(st * n))
    e0 = 0.0 if abs(e0) <= DET_K_COEFF_RTOL * size0 else e0
    e2 = 0.0 if abs(e2) <= DET_K_COEFF_RTOL * size2 else e2
    poly = np.array([e0, 0.0, e2])
    everywhere = e0 == 0.0 and e2 == 0.0
    zeros: list[float] = []
    if e2 != 0.0 and e0 != 0.0 and -e0 / e2 > 0.0:
        zeros = [float(np.sqrt(-e0 / e2))]
    return {
        "poly": poly,
        "speeds": zeros,
        "everywhere": bool(everywhere),
        "beyond_physical_limit": any(v > PHYSICAL_SPEED_LIMIT for v in zeros),
    }


def steady_turn_torque(p: P17 | ParameterSet, speed: float | np.ndarray) -> dict[str, np.ndarray]:
    """Steer moment and lean needed per unit steer in a balanced steady turn.

    Parameters
    ----------
    p : Papadopoulos17, mapping or ParameterSet
        One bicycle.
    speed : float or ndarray
        Forward speed ``V`` (m/s).

    Returns
    -------
    dict of str to ndarray
        ``torque_per_steer``: ``M_psi_bal / psi = det K / K_chichi`` (N m/rad; negative
        for a self-stable bicycle: the rider restrains the handlebar), ``lean_per_steer``:
        ``chi_bal / psi = -K_chipsi / K_chichi`` (rad/rad), ``detK`` (N^2 m^2/rad^2, equal
        to ``E``).
    """
    _, _, k = appendix_a(_p17(p), np.asarray(speed, dtype=float))
    det = k[..., 0, 0] * k[..., 1, 1] - k[..., 0, 1] * k[..., 1, 0]
    return {
        "torque_per_steer": det / k[..., 0, 0],
        "lean_per_steer": -k[..., 0, 1] / k[..., 0, 0],
        "detK": det,
    }


def steady_response(
    p: P17 | ParameterSet,
    speed: float | np.ndarray,
    lean_moment: float = 0.0,
    steer_moment: float = 0.0,
) -> dict[str, np.ndarray]:
    """Final lean and steer of a stable bicycle under constant moments (``q = K^-1 f``).

    Parameters
    ----------
    p : Papadopoulos17, mapping or ParameterSet
        One bicycle.
    speed : float or ndarray
        Forward speed (m/s).
    lean_moment : float
        ``M_chi`` (N m, tipping right).
    steer_moment : float
        ``M_psi`` (N m, turning the handlebar left).

    Returns
    -------
    dict of str to ndarray
        ``chi`` and ``psi`` (rad). Meaningful only where the bicycle is self-stable
        (otherwise it never settles there).
    """
    _, _, k = appendix_a(_p17(p), np.asarray(speed, dtype=float))
    det = k[..., 0, 0] * k[..., 1, 1] - k[..., 0, 1] * k[..., 1, 0]
    chi = (k[..., 1, 1] * lean_moment - k[..., 0, 1] * steer_moment) / det
    psi = (-k[..., 1, 0] * lean_moment + k[..., 0, 0] * steer_moment) / det
    return {"chi": chi, "psi": psi}


@dataclass(frozen=True)
class Tricycle:
    """The steer equation with the lean held at zero (section IV, Appendix B "Tricycles").

    Attributes
    ----------
    speed : ndarray
        Speeds (m/s).
    M, C, K : ndarray
        ``M_psipsi`` (kg m^2), ``C_psipsi`` (N m s/rad), ``K_psipsi`` (N m/rad).
    stable : ndarray of bool
        Hands-off stability of the steer (all three positive).
    eigenvalues : ndarray of complex, shape (n, 2)
        Roots of ``M s^2 + C s + K`` (1/s).
    support_per_steer : ndarray
        Steady supporting moment ``M_chi / psi = K_chipsi`` (N m/rad) the rear wheels give.
    """

    speed: np.ndarray
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    stable: np.ndarray
    eigenvalues: np.ndarray
    support_per_steer: np.ndarray


def tricycle(p: P17 | ParameterSet, speed: float | np.ndarray) -> Tricycle:
    """Hands-off steer stability and steady torques of the tricycle (``chi = 0``).

    Parameters
    ----------
    p : Papadopoulos17, mapping or ParameterSet
        One bicycle, supported upright by ``M_chi``.
    speed : float or ndarray
        Forward speeds (m/s).
    """
    v = np.atleast_1d(np.asarray(speed, dtype=float))
    m, c, k = appendix_a(_p17(p), v)
    mm, cc, kk = m[..., 1, 1] * np.ones_like(v), c[..., 1, 1], k[..., 1, 1]
    disc = np.sqrt((cc * cc - 4 * mm * kk).astype(complex))
    roots = np.stack([(-cc + disc) / (2 * mm), (-cc - disc) / (2 * mm)], axis=-1)
    return Tricycle(
        speed=v,
        M=mm,
        C=cc,
        K=kk,
        stable=(mm > 0) & (cc > 0) & (kk > 0),
        eigenvalues=roots,
        support_per_steer=k[..., 0, 1],
    )


def contact_forces(
    p: P17 | ParameterSet,
    speed: float,
    chi: np.ndarray,
    psi: np.ndarray,
    chi_dot: np.ndarray,
    psi_dot: np.ndarray,
    chi_ddot: np.ndarray,
    psi_ddot: np.ndarray,
) -> dict[str, np.ndarray]:
    """Lateral ground forces on the wheels in a motion (Appendix A eqs. 1, 2b; Appendix B).

    With ``theta' = mu psi' + V kappa psi``, ``theta'' = mu psi'' + V kappa psi'`` and
    ``X'' = -V theta'`` (no side slip)::

        F_Xf = -(-m_t l_t X'' + T_yz chi'' + T_zz theta'' + F_lz psi'' + H_t chi'
                 - H_f sin(lambda) psi') / c_w                                   (2b)
        F_Xr = m_t X'' + m_t h_t chi'' - m_t l_t theta'' - m_f d psi'' - F_Xf      (1)

    (``T_zy = T_yz``). The force perpendicular to each wheel adds the tilted vertical
    load (Fig. A7 loads ``N_f = m_t g l_t / c_w``, ``N_r = m_t g - N_f``)::

        rear:  F_Xr - chi N_r;     front:  F_Xf - (chi - psi sin(lambda)) N_f

    Appendix B prints these loads as ``g m_r (c_w - l_r) / c_w`` and ``g m_f l_f / c_w``;
    the vertical loads of its own Fig. A7 are used here.

    Parameters
    ----------
    p : Papadopoulos17, mapping or ParameterSet
        One bicycle.
    speed : float
        Forward speed ``V`` (m/s).
    chi, psi, chi_dot, psi_dot, chi_ddot, psi_ddot : ndarray
        Lean right and steer left (rad) and their rates (rad/s, rad/s^2).

    Returns
    -------
    dict of str to ndarray
        ``F_Xr``, ``F_Xf``: horizontal ground forces (N) in the report's ``+X``
        direction (to the right: Meijaard ``+y``); ``lateral_r``, ``lateral_f``: the
        components perpendicular to the wheel planes (N).
    """
    q = _p17(p)
    V = speed
    lam, cf, cw, g = q["lambda"], q["c_f"], q["c_w"], q["g"]
    sl, cl = np.sin(lam), np.cos(lam)
    mu, kap = cf / cw, cl / cw
    mt, ht, lt = q["m_t"], q["h_t"], q["l_t"]
    Hf, Ht = q["S_f"] * V, (q["S_f"] + q["S_r"]) * V
    th_d = mu * psi_dot + V * kap * psi
    th_dd = mu * psi_ddot + V * kap * psi_dot
    x_dd = -V * th_d
    f_f = (
        -(
            -mt * lt * x_dd
            + q["T_yz"] * chi_ddot
            + q["T_zz"] * th_dd
            + q["F_lz"] * psi_ddot
            + Ht * chi_dot
            - Hf * sl * psi_dot
        )
        / cw
    )
    f_r = (
        mt * x_dd + mt * ht * chi_ddot - mt * lt * th_dd - q["m_f"] * front_distance(q) * psi_ddot
    ) - f_f
    n_f = mt * g * lt / cw
    n_r = mt * g - n_f
    return {
        "F_Xr": f_r,
        "F_Xf": f_f,
        "lateral_r": f_r - chi * n_r,
        "lateral_f": f_f - (chi - psi * sl) * n_f,
    }


@dataclass(frozen=True)
class ForcedResponse:
    """Linear response to a steer torque given as a function of time.

    Attributes
    ----------
    t : ndarray
        Times (s).
    chi, psi : ndarray
        Lean right, steer left (rad).
    chi_dot, psi_dot, chi_ddot, psi_ddot : ndarray
        Rates (rad/s, rad/s^2).
    steer_moment : ndarray
        ``M_psi(t)`` applied (N m).
    forces : dict of str to ndarray
        :func:`contact_forces` along the motion (N).
    """

    t: np.ndarray
    chi: np.ndarray
    psi: np.ndarray
    chi_dot: np.ndarray
    psi_dot: np.ndarray
    chi_ddot: np.ndarray
    psi_ddot: np.ndarray
    steer_moment: np.ndarray
    forces: dict[str, np.ndarray]


def steer_torque_response(
    p: P17 | ParameterSet,
    speed: float,
    steer_moment: Callable[[float], float],
    t_end: float,
    n: int = 501,
    lean_moment: Callable[[float], float] | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> ForcedResponse:
    """Integrate the lean and steer equations from rest under ``M_psi(t)`` (Appendix B).

    Parameters
    ----------
    p : Papadopoulos17, mapping or ParameterSet
        One bicycle.
    speed : float
        Forward speed (m/s).
    steer_moment : callable
        ``M_psi(t)`` (N m, turning the handlebar left) of time ``t`` (s).
    t_end : float
        End time (s).
    n : int
        Number of output times.
    lean_moment : callable, optional
        ``M_chi(t)`` (N m); zero by default.
    rtol, atol : float
        Tolerances of :func:`scipy.integrate.solve_ivp` (DOP853).

    Returns
    -------
    ForcedResponse
    """
    if not t_end > 0:
        raise InputError(f"t_end: must be positive, got {t_end!r}")
    q = _p17(p)
    m, c, k = (np.asarray(x, dtype=float) for x in appendix_a(q, float(speed)))
    minv = np.linalg.inv(m)
    lean = lean_moment or (lambda _t: 0.0)

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        f = np.array([lean(t), steer_moment(t)])
        acc = minv @ (f - c @ x[2:] - k @ x[:2])
        return np.concatenate([x[2:], acc])

    t = np.linspace(0.0, t_end, n)
    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(4), t_eval=t, method="DOP853", rtol=rtol, atol=atol)
    x = sol.y
    fm = np.array([[lean(ti), steer_moment(ti)] for ti in t]).T
    acc = minv @ (fm - c @ x[2:] - k @ x[:2])
    forces = contact_forces(q, float(speed), x[0], x[1], x[2], x[3], acc[0], acc[1])
    return ForcedResponse(t, x[0], x[1], x[2], x[3], acc[0], acc[1], fm[1], forces)


# ------------------------------------------------------------ constant-moment response


@dataclass(frozen=True)
class MomentResponse:
    """Response from rest to a constant lean or steer moment (section V, Appendix B).

    Attributes
    ----------
    speed : float
        Forward speed (m/s).
    moment : str
        ``"steer"`` (``M_psi``) or ``"lean"`` (``M_chi``).
    magnitude : float
        The moment (N m; ``M_psi > 0`` turns the handlebar left, ``M_chi > 0`` tips right).
    history : ForcedResponse
        The motion and the wheel forces along it.
    initial_chi_ddot, initial_psi_ddot : float
        Accelerations at ``t = 0+`` (rad/s^2): ``M^-1 f``.
    steady_chi, steady_psi : float
        The steady prediction ``K^-1 f`` (rad); reached only if ``stable``; NaN where
        ``det K = 0`` (no steady state).
    psi_sign_changes, chi_sign_changes : list of float
        Times (s) where ``psi`` and ``chi`` change sign after ``t = 0``.
    eigenvalues : ndarray of complex
        Of the unforced equations at this speed (1/s).
    stable : bool
        All eigenvalues with negative real part (False where ``det K = 0``: a zero
        eigenvalue).
    detK_zero : bool
        ``det K = 0`` at this speed (:func:`det_k_is_zero`).
    input_history : str
        The moment's time history (:func:`moment_history`): ``"step"`` for a constant.
    lean_feedback : float
        ``k`` (N m/rad) of the lean-to-steer-torque law ``M_psi += k chi``; 0 for none.
        The eigenvalues, ``stable``, ``detK_zero`` and the steady prediction are those
        of the closed loop (``K_psichi`` less ``k``).
    lean_rate_feedback : float
        ``kd`` (N m s/rad) of the rate term ``M_psi += kd chi'``; 0 for none (the closed
        loop's ``C_psichi`` less ``kd``).
    """

    speed: float
    moment: str
    magnitude: float
    history: ForcedResponse
    initial_chi_ddot: float
    initial_psi_ddot: float
    steady_chi: float
    steady_psi: float
    psi_sign_changes: list[float]
    chi_sign_changes: list[float]
    eigenvalues: np.ndarray
    stable: bool
    detK_zero: bool = False
    input_history: str = "step"
    lean_feedback: float = 0.0
    lean_rate_feedback: float = 0.0


def _crossings(sol, index: int, t: np.ndarray) -> list[float]:
    from scipy.optimize import brentq

    y = sol.sol(t)[index]
    out = []
    for i in range(1, len(t) - 1):
        a, b = y[i], y[i + 1]
        if a == 0.0 or a * b < 0.0:
            out.append(float(brentq(lambda s: sol.sol(s)[index], t[i], t[i + 1], xtol=1e-12)))
    return out


@dataclass(frozen=True)
class MomentHistory:
    """A moment's time history for :func:`constant_moment_response` (issue 27).

    Picklable (its ``values`` are small classes, not closures), so the same history can
    travel to a worker process; :class:`whipple.sim.inputs.TorqueHistory` wraps one as the
    steer-torque input of ``whipple simulate``.

    Attributes
    ----------
    spec : str
        As given to :func:`moment_history`.
    values : Callable
        ``t`` (s, array) -> the history: a unit shape that ``magnitude`` multiplies, or
        N m for a table (``absolute``).
    absolute : bool
        True for a CSV table (values in N m; ``magnitude`` unused).
    final_constant : bool
        Constant from some time on (step, ramp, pulse, table): the steady prediction
        ``K^-1 f`` of its final value applies; False for a sine.
    max_step : float
        Largest integration step (s) that resolves it.
    """

    spec: str
    values: Callable[[np.ndarray], np.ndarray]
    absolute: bool = False
    final_constant: bool = True
    max_step: float = np.inf


class _Step:
    """Unit step from ``t = 0`` (a plain class: picklable)."""

    def __call__(self, t):
        return np.ones_like(np.asarray(t, dtype=float))


class _Ramp:
    """0 at ``t = 0`` rising linearly to 1 at ``t = rise`` (s), then held."""

    def __init__(self, rise: float):
        self.rise = float(rise)

    def __call__(self, t):
        return np.clip(np.asarray(t, dtype=float) / self.rise, 0.0, 1.0)


class _Pulse:
    """1 for ``t0 <= t < t1`` (s), 0 elsewhere."""

    def __init__(self, t0: float, t1: float):
        self.t0, self.t1 = float(t0), float(t1)

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        return ((t >= self.t0) & (t < self.t1)).astype(float)


class _Sine:
    """``sin(2 pi f t)`` with ``f`` in Hz."""

    def __init__(self, frequency: float):
        self.frequency = float(frequency)

    def __call__(self, t):
        return np.sin(2 * np.pi * self.frequency * np.asarray(t, dtype=float))


class _Table:
    """Linear between the rows ``(ts, ms)`` (s, N m), 0 before the first, held after."""

    def __init__(self, ts: np.ndarray, ms: np.ndarray):
        self.ts, self.ms = np.asarray(ts, dtype=float), np.asarray(ms, dtype=float)

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        return np.where(t < self.ts[0], 0.0, np.interp(t, self.ts, self.ms))


def _history_numbers(spec: str, text: str, count: int) -> list[float]:
    from whipple.errors import InputError

    try:
        xs = [float(x) for x in text.split(",")]
    except ValueError:
        xs = []
    if len(xs) != count or not all(np.isfinite(x) and x >= 0 for x in xs):
        raise InputError(f"--history: {spec!r} needs {count} non-negative number(s) after ':'")
    return xs


#: The kinds of :func:`moment_history`, as its error message and the help texts list them.
HISTORY_KINDS = "step, ramp:T, pulse:T0,T1, sine:F or a .csv table"


def moment_history(spec: str) -> MomentHistory:
    """Parse a moment history: ``step``, ``ramp:T``, ``pulse:T0,T1``, ``sine:F`` or a CSV.

    * ``step``: the constant moment from ``t = 0`` (the report's case, section V);
    * ``ramp:T``: rising linearly from 0 to the moment over ``T`` s, then held;
    * ``pulse:T0,T1``: the moment from ``T0`` to ``T1`` s, zero before and after;
    * ``sine:F``: the moment times ``sin(2 pi F t)`` (``F`` in Hz);
    * ``FILE.csv``: rows ``t`` (s), moment (N m), an optional header row, times
      increasing; linear between rows, 0 before the first, held after the last.

    The one parser of ``--history`` for ``whipple design response`` and ``whipple
    simulate`` (:class:`whipple.sim.inputs.TorqueHistory`).

    Parameters
    ----------
    spec : str
        The history, as above (times in s, frequencies in Hz).

    Raises
    ------
    InputError
        For a malformed spec or table (``--history: ...``, one line).
    """
    from whipple.errors import InputError

    if not isinstance(spec, str):
        raise InputError(f"--history: expected {HISTORY_KINDS}, got {spec!r}")
    spec = spec.strip()
    kind, _, rest = spec.partition(":")
    if spec == "step":
        return MomentHistory(spec, _Step())
    if kind == "ramp":
        (tr,) = _history_numbers(spec, rest, 1)
        if tr == 0:
            raise InputError(f"--history: {spec!r}: the ramp time must be positive (s)")
        return MomentHistory(spec, _Ramp(tr), max_step=tr / 20)
    if kind == "pulse":
        t0, t1 = _history_numbers(spec, rest, 2)
        if t1 <= t0:
            raise InputError(f"--history: {spec!r}: the pulse must end after it starts")
        return MomentHistory(spec, _Pulse(t0, t1), max_step=(t1 - t0) / 20)
    if kind == "sine":
        (fr,) = _history_numbers(spec, rest, 1)
        if fr == 0:
            raise InputError(f"--history: {spec!r}: the frequency must be positive (Hz)")
        return MomentHistory(spec, _Sine(fr), final_constant=False, max_step=1 / (20 * fr))
    if spec.lower().endswith(".csv"):
        import csv
        from pathlib import Path

        try:
            text = Path(spec).read_text()
        except OSError as exc:
            raise InputError(f"--history: cannot read {spec}: {exc.strerror}") from None
        rows = [r for r in csv.reader(text.splitlines()) if r and any(c.strip() for c in r)]
        try:
            float(rows[0][0])
        except (ValueError, IndexError):
            rows = rows[1:]
        try:
            tab = np.array([[float(r[0]), float(r[1])] for r in rows], dtype=float)
        except (ValueError, IndexError):
            raise InputError(f"--history: {spec}: rows must be t (s), moment (N m)") from None
        if len(tab) < 2 or not np.all(np.isfinite(tab)):
            raise InputError(f"--history: {spec}: need 2 or more rows of finite numbers")
        back = np.flatnonzero(np.diff(tab[:, 0]) <= 0)
        if back.size:
            i = int(back[0])
            raise InputError(
                f"--history: {spec}: times must increase: t = {tab[i + 1, 0]:g} s follows "
                f"t = {tab[i, 0]:g} s"
            )
        ts, ms = tab[:, 0], tab[:, 1]
        return MomentHistory(
            spec, _Table(ts, ms), absolute=True, max_step=float(np.min(np.diff(ts))) / 4
        )
    raise InputError(f"--history: {spec!r}: expected {HISTORY_KINDS}")


def lean_feedback_gains(text: str | float | tuple) -> tuple[float, float]:
    """Parse ``--lean-feedback``: ``K`` or ``K,KD`` (N m/rad, N m s/rad).

    The one parser of the lean-to-steer-torque law of ``whipple design response`` and
    ``whipple simulate``: the steer moment ``M_psi = K chi + KD chi'`` in the report's
    signs, which is the steer torque ``T_delta = -(K phi + KD phi')`` in Meijaard's
    (``chi = phi``, ``T_delta = -M_psi``): the same gains with the same signs on both
    commands (``K < 0`` steers into the lean).

    Parameters
    ----------
    text : str, float or tuple
        ``"K"`` or ``"K,KD"``; a number or a pair is taken as is.

    Returns
    -------
    tuple of float
        ``(K, KD)``: lean gain (N m/rad) and lean-rate gain (N m s/rad).

    Raises
    ------
    InputError
        ``--lean-feedback: ...`` when not one or two finite numbers.
    """
    from whipple.errors import InputError

    if isinstance(text, str):
        parts = [s.strip() for s in text.split(",")]
    elif isinstance(text, (tuple, list)):
        parts = list(text)
    else:
        parts = [text]
    try:
        gains = [float(x) for x in parts]
    except (TypeError, ValueError):
        gains = []
    if len(gains) not in (1, 2) or not all(np.isfinite(g) for g in gains):
        raise InputError(
            f"--lean-feedback: expected K or K,KD as finite numbers (N m/rad, N m s/rad), "
            f"got {text!r}"
        )
    return gains[0], gains[1] if len(gains) == 2 else 0.0


def constant_moment_response(
    p: P17 | ParameterSet,
    speed: float,
    moment: str = "steer",
    magnitude: float = 1.0,
    duration: float = 30.0,
    n: int = 1501,
    history: MomentHistory | str | None = None,
    lean_feedback: float = 0.0,
    lean_rate_feedback: float = 0.0,
) -> MomentResponse:
    """Integrate from rest under a steer or lean moment (section V), constant or not.

    Parameters
    ----------
    p : Papadopoulos17, mapping or ParameterSet
        One bicycle.
    speed : float
        Forward speed (m/s).
    moment : {'steer', 'lean'}
        Which moment is applied: ``M_psi`` or ``M_chi``.
    magnitude : float
        The moment (N m), report's senses (``M_psi`` turns left, ``M_chi`` tips right).
    duration : float
        Time integrated (s).
    n : int
        Output times (at least 3).
    history : MomentHistory or str, optional
        The moment's time history (:func:`moment_history`; default ``step``, the
        report's constant moment): the moment is ``magnitude`` times it (a CSV table
        gives N m itself).
    lean_feedback : float, optional
        ``k`` (N m/rad): a steer moment ``k chi`` added to the input, the report's "steer
        torque as a function of the motion" (section V; ``k < 0`` steers into the lean).
    lean_rate_feedback : float, optional
        ``kd`` (N m s/rad): a steer moment ``kd chi'`` added as well; with ``k`` the law
        ``T_delta = -(k phi + kd phi')`` of ``whipple simulate --lean-feedback K,KD``
        (:func:`lean_feedback_gains`).

    Returns
    -------
    MomentResponse
    """
    hist_in = moment_history(history) if isinstance(history, str) else history
    hist_in = hist_in or moment_history("step")
    if not np.isfinite(lean_feedback):
        raise InputError(f"lean_feedback: must be a finite number, got {lean_feedback!r}")
    if not np.isfinite(lean_rate_feedback):
        raise InputError(f"lean_rate_feedback: must be a finite number, got {lean_rate_feedback!r}")
    if moment not in ("steer", "lean"):
        raise InputError(f"moment: must be 'steer' or 'lean', got {moment!r}")
    if not (np.isfinite(magnitude)):
        raise InputError(f"magnitude: must be a finite number of N m, got {magnitude!r}")
    if not (np.isfinite(duration) and duration > 0):
        raise InputError(f"duration: must be a positive number of seconds, got {duration!r}")
    if n < 3:
        raise InputError(f"n: need at least 3 output times, got {n}")
    q = _p17(p)
    m, c, k = (np.asarray(x, dtype=float) for x in appendix_a(q, float(speed)))
    k = k.copy()
    k[1, 0] -= lean_feedback  # M_psi = ... + k chi moves to the left-hand side
    c = c.copy()
    c[1, 0] -= lean_rate_feedback  # and ... + kd chi' likewise
    unit = np.array([1.0, 0.0]) if moment == "lean" else np.array([0.0, 1.0])
    scale = 1.0 if hist_in.absolute else magnitude

    def moment_at(tt):
        return scale * hist_in.values(tt)

    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ k, -minv @ c]])
    b = np.concatenate([np.zeros(2), minv @ unit])
    t = np.linspace(0.0, duration, n)
    sol = solve_ivp(
        lambda tt, x: a @ x + b * float(moment_at(tt)), (0.0, duration), np.zeros(4),
        method="DOP853", rtol=1e-11, atol=1e-14, dense_output=True,
        max_step=hist_in.max_step,
    )  # fmt: skip
    x = sol.sol(t)
    mt = moment_at(t)
    acc = (a @ x)[2:] + b[2:, None] * mt
    forces = contact_forces(q, float(speed), x[0], x[1], x[2], x[3], acc[0], acc[1])
    steer_moment = (
        (mt if moment == "steer" else 0.0 * t) + lean_feedback * x[0] + lean_rate_feedback * x[2]
    )
    hist = ForcedResponse(t, x[0], x[1], x[2], x[3], acc[0], acc[1], steer_moment, forces)
    eig = np.linalg.eigvals(a)
    zero = bool(det_k_is_zero(k))
    f = unit * float(moment_at(duration))
    final = np.full(2, np.nan) if zero or not hist_in.final_constant else np.linalg.solve(k, f)
    acc0 = minv @ (unit * float(moment_at(0.0)))
    return MomentResponse(
        speed=float(speed),
        moment=moment,
        magnitude=float(magnitude),
        history=hist,
        initial_chi_ddot=float(acc0[0]),
        initial_psi_ddot=float(acc0[1]),
        steady_chi=float(final[0]),
        steady_psi=float(final[1]),
        psi_sign_changes=_crossings(sol, 1, t),
        chi_sign_changes=_crossings(sol, 0, t),
        eigenvalues=eig[np.argsort(-eig.real)],
        stable=bool(np.all(eig.real < 0)) and not zero,
        detK_zero=zero,
        input_history=hist_in.spec,
        lean_feedback=float(lean_feedback),
        lean_rate_feedback=float(lean_rate_feedback),
    )


# ---------------------------------------------------------------------- tricycle


def tricycle_ranges(p: P17 | ParameterSet) -> dict[str, object]:
    """Hands-off steer stability of the tricycle (``chi = 0``) forward and backward.

    The steer row ``M_psipsi psi'' + C_psipsi psi' + K_psipsi psi = 0`` with
    ``C_psipsi = c1 V`` (odd in ``V``) and ``K_psipsi = k0 + k2 V^2`` (even: ``H_f V``
    is ``S_f V^2``) is stable where ``C_psipsi > 0`` and ``K_psipsi > 0``
    (``M_psipsi > 0``). Running backward (``V < 0``, the shopping cart of Appendix B)
    flips the sign of the damping only.

    Parameters
    ----------
    p : Papadopoulos17 or ParameterSet
        The bicycle.

    Returns
    -------
    dict
        ``C_poly``, ``K_poly``: ``[c0, c1, c2]`` in ``V`` (N m s/rad per (m/s)^i,
        N m/rad per (m/s)^i); ``M_psipsi`` (kg m^2); ``forward``: stable intervals of
        forward speed (m/s), ``backward``: of backward speed ``|V|`` (m/s); right ends
        ``inf`` for none. The intervals are open: ``V = 0`` itself is never in one,
        since ``C_psipsi = 0`` at rest. ``rest``: what the steer does at ``V = 0``
        (``C_psipsi = 0``, roots ``+-sqrt(-K_psipsi / M_psipsi)``): ``"undamped
        oscillation"`` (``K_psipsi / M_psipsi > 0``: stable, not asymptotically),
        ``"neutral"`` (``K_psipsi = 0``: a double zero root, the steer drifts),
        ``"unstable"`` (``K_psipsi / M_psipsi < 0``: the steer falls over);
        ``rest_roots``: those two roots (1/s). Never asymptotically stable at rest.
    """
    q = _p17(p)
    cp = _speed_poly(lambda v: float(appendix_a(q, v)[1][1, 1]))
    kp = _speed_poly(lambda v: float(appendix_a(q, v)[2][1, 1]))
    mpp = float(appendix_a(q, 0.0)[0][1, 1])
    flip = np.array([1.0, -1.0, 1.0])
    sgn = 1.0 if mpp > 0 else -1.0
    k0 = float(kp[0])
    if abs(k0) <= 1e-12 * float(np.max(np.abs(kp))):
        k0 = 0.0
    rest = "neutral" if k0 == 0.0 else "undamped oscillation" if sgn * k0 > 0 else "unstable"
    root = np.sqrt(complex(-k0 / mpp))
    return {
        "C_poly": cp,
        "K_poly": kp,
        "M_psipsi": mpp,
        "forward": positive_intervals([sgn * cp, sgn * kp]),
        "backward": positive_intervals([sgn * cp * flip, sgn * kp * flip]),
        "rest": rest,
        "rest_roots": [root + 0.0, -root + 0.0],
    }


def tricycle_torque(
    p: P17 | ParameterSet,
    speed: float,
    psi: np.ndarray,
    psi_dot: np.ndarray,
    psi_ddot: np.ndarray,
) -> dict[str, np.ndarray]:
    """Steer and supporting moments for a lean-free steer history (Appendix B, Tricycles).

    ``M_psi = M_psipsi psi'' + C_psipsi psi' + K_psipsi psi`` (steer equation, ``chi = 0``);
    ``M_chi = M_chipsi psi'' + C_chipsi psi' + K_chipsi psi`` (lean equation: the moment
    the rear wheels must supply).

    Parameters
    ----------
    p : Papadopoulos17, mapping or ParameterSet
    speed : float
        Forward speed, negative backward (m/s).
    psi, psi_dot, psi_ddot : ndarray
        Steer left (rad) and its rates (rad/s, rad/s^2).

    Returns
    -------
    dict of str to ndarray
        ``M_psi`` and ``M_chi`` (N m).
    """
    m, c, k = appendix_a(_p17(p), float(speed))
    return {
        "M_psi": m[1, 1] * psi_ddot + c[1, 1] * psi_dot + k[1, 1] * psi,
        "M_chi": m[0, 1] * psi_ddot + c[0, 1] * psi_dot + k[0, 1] * psi,
    }


def smooth_ramp(t: np.ndarray, amplitude: float, rise: float) -> tuple[np.ndarray, ...]:
    """Minimum-jerk ramp ``psi = A (10 s^3 - 15 s^4 + 6 s^5)``, ``s = t / T``, then ``A``.

    Steer, rate and acceleration are continuous (the acceleration starts and ends at
    zero), so the moments it needs have no jumps.

    Parameters
    ----------
    t : ndarray
        Times (s).
    amplitude : float
        Final steer ``A`` (rad, left positive).
    rise : float
        Ramp time ``T`` (s).

    Returns
    -------
    psi, psi_dot, psi_ddot : ndarray
        rad, rad/s, rad/s^2.
    """
    if not (np.isfinite(rise) and rise > 0):
        raise InputError(f"steer-history: ramp time must be positive, got {rise!r} s")
    t = np.asarray(t, dtype=float)
    s = np.clip(t / rise, 0.0, 1.0)
    on = (t >= 0) & (t < rise)
    psi = amplitude * s**3 * (10 - 15 * s + 6 * s * s)
    dpsi = np.where(on, amplitude * 30 * s * s * (1 - s) ** 2 / rise, 0.0)
    ddpsi = np.where(on, amplitude * 60 * s * (1 - s) * (1 - 2 * s) / rise**2, 0.0)
    return psi, dpsi, ddpsi


def sine_history(t: np.ndarray, amplitude: float, frequency: float) -> tuple[np.ndarray, ...]:
    """``psi = A sin(2 pi f t)``: steer (rad), rate (rad/s) and acceleration (rad/s^2).

    Parameters
    ----------
    t : ndarray
        Times (s).
    amplitude : float
        Steer amplitude ``A`` (rad).
    frequency : float
        Frequency ``f`` (Hz).
    """
    if not (np.isfinite(frequency) and frequency > 0):
        raise InputError(f"steer-history: frequency must be positive, got {frequency!r} Hz")
    w = 2 * np.pi * frequency
    t = np.asarray(t, dtype=float)
    return (
        amplitude * np.sin(w * t),
        amplitude * w * np.cos(w * t),
        -amplitude * w * w * np.sin(w * t),
    )


def sampled_history(t: np.ndarray, psi: np.ndarray) -> tuple[np.ndarray, ...]:
    """Rates of a sampled steer history by a cubic spline (not-a-knot) through the samples.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times (s), increasing.
    psi : ndarray, shape (n,)
        Steer angle at those times (rad).

    Raises
    ------
    ValueError
        ``steer-history: ...`` for fewer than 4 samples or times not increasing.
    """
    from scipy.interpolate import CubicSpline

    t = np.asarray(t, dtype=float)
    psi = np.asarray(psi, dtype=float)
    if t.size < 4 or t.shape != psi.shape:
        raise InputError("steer-history: need at least 4 samples of t,psi")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(psi))):
        raise InputError("steer-history: samples must be finite numbers")
    if np.any(np.diff(t) <= 0):
        raise InputError("steer-history: times must increase strictly")
    s = CubicSpline(t, psi)
    return psi, s(t, 1), s(t, 2)


# ------------------------------------------------------------------ side forces


def steady_side_forces(
    p: P17 | ParameterSet, speed: float | np.ndarray, steer: float = 0.01
) -> dict[str, np.ndarray]:
    """Wheel side forces in a balanced steady turn (Appendix B, "Lateral forces on wheels").

    The turn has steer ``psi`` and the balancing lean ``chi_bal`` of
    :func:`steady_turning`; all rates are zero, so eqs. (1) and (2b) give the horizontal
    forces of :func:`contact_forces`. Also returned are the lateral forces with the
    vertical loads as Appendix B prints them (``g m_r (c_w - l_r) / c_w`` rear,
    ``g m_f l_f / c_w`` front), which are not the loads of Fig. A7.

    Parameters
    ----------
    p : Papadopoulos17, mapping or ParameterSet
    speed : float or ndarray
        Forward speeds (m/s).
    steer : float
        ``psi`` (rad, left positive).

    Returns
    -------
    dict of str to ndarray
        ``chi`` (rad), ``F_Xr``, ``F_Xf``, ``lateral_r``, ``lateral_f``,
        ``lateral_r_printed``, ``lateral_f_printed``, ``total`` (``F_Xr + F_Xf``) and
        ``m_a`` (``m_t`` times the mass centre's lateral acceleration ``-V^2 kappa psi``),
        all in N.
    """
    q = _p17(p)
    v = np.asarray(speed, dtype=float)
    chi = steady_turning(q, v)["lean_per_steer"] * steer
    z = np.zeros_like(v)
    out = {"chi": chi}
    out.update(contact_forces(q, v, chi, steer + z, z, z, z, z))
    a = assemblies(q)
    g, cw, sl = q["g"], q["c_w"], np.sin(q["lambda"])
    out["lateral_r_printed"] = out["F_Xr"] - chi * g * a["m_r"] * (cw - a["l_r"]) / cw
    out["lateral_f_printed"] = out["F_Xf"] - (chi - steer * sl) * g * q["m_f"] * q["l_f"] / cw
    out["total"] = out["F_Xr"] + out["F_Xf"]
    out["m_a"] = -q["m_t"] * v * v * np.cos(q["lambda"]) / cw * steer + z
    return out
