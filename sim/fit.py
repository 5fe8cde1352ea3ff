"""A simple weave fit: damped sinusoid plus a slow exponential, by variable projection.

For tests and quick checks; a fuller fitting layer lives in ``compare/``. The model of a
trace after the transient is

``y(t) = exp(sigma s) (a cos(omega s) + b sin(omega s)) + c exp(mu s) + e``,
``s = t - t_start``,

with the weave eigenvalue ``sigma + i omega`` and the capsize rate ``mu``. The linear
coefficients ``a, b, c, e`` are solved exactly for each trial ``(sigma, omega, mu)`` and
only those three are iterated (``scipy.optimize.least_squares``), started from the
linear prediction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

__all__ = ["WeaveFit", "fit_weave"]


@dataclass(frozen=True)
class WeaveFit:
    """Result of :func:`fit_weave`.

    Attributes
    ----------
    eigenvalue : complex
        Weave eigenvalue ``sigma + i omega`` (1/s), ``omega > 0``.
    slow_rate : float
        Rate ``mu`` of the slow exponential (1/s), or nan if not fitted.
    amplitude : float
        Weave amplitude at ``t_start`` (trace unit).
    rms : float
        Root-mean-square residual (trace unit).
    t_start, t_end : float
        Fit window (s).
    """

    eigenvalue: complex
    slow_rate: float
    amplitude: float
    rms: float
    t_start: float
    t_end: float


def _design(s: np.ndarray, sigma: float, omega: float, mu: float | None, offset: bool):
    env = np.exp(sigma * s)
    cols = [env * np.cos(omega * s), env * np.sin(omega * s)]
    if mu is not None:
        cols.append(np.exp(mu * s))
    if offset:
        cols.append(np.ones_like(s))
    return np.stack(cols, axis=1)


def fit_weave(
    t: np.ndarray,
    y: np.ndarray,
    guess: complex,
    *,
    t_start: float = 1.0,
    t_end: float | None = None,
    slow_guess: float | None = None,
    offset: bool = True,
) -> WeaveFit:
    """Fit the weave eigenvalue to a trace (e.g. steer angle) of a rollout.

    Parameters
    ----------
    t : ndarray
        Times (s).
    y : ndarray
        Trace (any unit), same shape as ``t``.
    guess : complex
        Starting weave eigenvalue (1/s), e.g. the linear prediction.
    t_start, t_end : float
        Fit window (s); ``t_end`` defaults to the end of the trace. Start after the castor
        transient has died out.
    slow_guess : float, optional
        Starting capsize rate (1/s); ``None`` fits no slow exponential.
    offset : bool
        Fit a constant offset too.

    Returns
    -------
    WeaveFit
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    t_end = float(t[-1]) if t_end is None else float(t_end)
    sel = (t >= t_start) & (t <= t_end)
    if sel.sum() < 10:
        raise ValueError("t_start: fewer than 10 samples in the fit window")
    s = t[sel] - t_start
    ys = y[sel]
    scale = np.max(np.abs(ys)) or 1.0
    use_mu = slow_guess is not None

    def residual(x: np.ndarray) -> np.ndarray:
        a = _design(s, x[0], x[1], x[2] if use_mu else None, offset)
        coef, *_ = np.linalg.lstsq(a, ys / scale, rcond=None)
        return a @ coef - ys / scale

    x0 = [guess.real, abs(guess.imag)] + ([slow_guess] if use_mu else [])
    sol = least_squares(residual, x0, x_scale=1.0, xtol=1e-14, ftol=1e-14, gtol=1e-14)
    sigma, omega = float(sol.x[0]), float(sol.x[1])
    mu = float(sol.x[2]) if use_mu else float("nan")
    a = _design(s, sigma, omega, mu if use_mu else None, offset)
    coef, *_ = np.linalg.lstsq(a, ys, rcond=None)
    rms = float(np.sqrt(np.mean((a @ coef - ys) ** 2)))
    return WeaveFit(
        eigenvalue=complex(sigma, omega),
        slow_rate=mu,
        amplitude=float(np.hypot(coef[0], coef[1])),
        rms=rms,
        t_start=float(t_start),
        t_end=t_end,
    )
