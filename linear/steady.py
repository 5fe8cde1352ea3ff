"""Steady states and forced responses (Papadopoulos 1987, section V and Appendix B).

All functions take the report's 17-parameter form (:mod:`linear.papadopoulos`, or a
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

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .papadopoulos import P17, Papadopoulos17, appendix_a, from_benchmark, front_distance
from .parameters import ParameterSet

__all__ = [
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
        raise ValueError(f"t_end: must be positive, got {t_end!r}")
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
