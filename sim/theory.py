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

__all__ = [
    "MODE_NAMES",
    "state_matrix",
    "linear_modes",
    "linear_eigenvalues",
    "linear_response",
    "linear_comparison",
]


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


def linear_response(
    p: ParameterSet,
    speed: float,
    times: np.ndarray,
    perturbation=None,
    steer_torque=None,
    *,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> dict[str, np.ndarray]:
    """The linear bicycle's response to a steer-torque input, from a start state.

    Integrates ``x' = A x + Bu [0, T]`` (:func:`whipple.linear.statespace.state_matrices`,
    Meijaard 2007 eq. 1 in first order) with the input of the protocol of
    :mod:`whipple.sim.inputs` (a constant, ``T(t)``, or a state feedback
    ``T(t, phi, delta, phi', delta')``), which is what ``whipple simulate --linear``
    compares an engine with. From rest this is ``whipple design response`` with
    ``M_psi = -T`` (Papadopoulos 1987, section V; tests/test_inputs.py checks it).

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speed : float
        Forward speed (m/s).
    times : ndarray
        Output times (s), increasing from 0.
    perturbation : Perturbation, optional
        The start's ``roll``, ``steer`` (rad), ``roll_rate``, ``steer_rate`` (rad/s);
        ``None`` is upright at rest.
    steer_torque : callable or float, optional
        Steer torque ``T_delta`` (N m, positive steering right).
    rtol, atol : float
        Tolerances of :func:`scipy.integrate.solve_ivp` (DOP853).

    Returns
    -------
    dict of str to ndarray
        ``t`` (s), ``roll``, ``steer`` (rad), ``roll_rate``, ``steer_rate`` (rad/s) and
        ``steer_torque`` (N m) at ``times``.
    """
    from scipy.integrate import solve_ivp

    from .inputs import needs_state, sample_input, sample_state_input, steer_input

    a, bu = state_matrices(p, float(speed))
    b = bu[:, 1]
    fn = steer_input(steer_torque)
    feedback = needs_state(fn)
    t = np.asarray(times, dtype=float)
    x0 = np.zeros(4)
    if perturbation is not None:
        x0[:] = [perturbation.roll, perturbation.steer, perturbation.roll_rate,
                 perturbation.steer_rate]  # fmt: skip

    def torque(tt: float, x: np.ndarray) -> float:
        if fn is None:
            return 0.0
        return float(fn(tt, x[0], x[1], x[2], x[3]) if feedback else fn(tt))

    max_step = float(getattr(fn, "max_step", np.inf))
    sol = solve_ivp(
        lambda tt, x: a @ x + b * torque(tt, x), (0.0, float(t[-1])), x0, t_eval=t,
        method="DOP853", rtol=rtol, atol=atol, max_step=max_step,
    )  # fmt: skip
    x = sol.y
    if fn is None:
        tq = np.zeros_like(t)
    elif feedback:
        tq = sample_state_input(fn, t, x[0], x[1], x[2], x[3])
    else:
        tq = sample_input(fn, t)
    return {"t": t, "roll": x[0], "steer": x[1], "roll_rate": x[2], "steer_rate": x[3],
            "steer_torque": tq}  # fmt: skip


def linear_comparison(p: ParameterSet, speed: float, run, perturbation=None, steer_torque=None):
    """An engine's run beside the linear response to the same start and input.

    What ``whipple simulate --linear`` prints: the linear response
    (:func:`linear_response`) at the run's record times, and for roll and steer the RMS
    difference (rad), the linear peak ``max |x|`` (rad) and their ratio.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speed : float
        Forward speed of the run's start (m/s).
    run : Trace
        The engine's run (``t`` in s; ``roll``, ``steer`` in rad; ``steer_torque`` N m).
    perturbation : Perturbation, optional
        The run's start.
    steer_torque : callable or float, optional
        The run's input (N m, :mod:`whipple.sim.inputs`).

    Returns
    -------
    dict
        ``linear`` (the traces of :func:`linear_response`) and, per name in ``roll``,
        ``steer``, ``steer_torque``: ``{"rms": ..., "peak": ..., "relative": ...}`` (rad,
        N m; ``relative`` is ``rms / peak``, NaN for a zero peak).
    """
    lin = linear_response(p, speed, np.asarray(run["t"]), perturbation, steer_torque)
    out: dict = {"linear": lin}
    for name in ("roll", "steer", "steer_torque"):
        diff = np.asarray(run[name], dtype=float) - lin[name]
        rms = float(np.sqrt(np.mean(diff**2)))
        peak = float(np.max(np.abs(lin[name])))
        out[name] = {"rms": rms, "peak": peak, "relative": rms / peak if peak > 0 else np.nan}
    return out
