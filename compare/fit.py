"""Modal eigenvalues fitted from simulated lean and steer traces.

Two independent estimators of the continuous-time eigenvalues ``s_k`` (1/s) of a
multichannel signal ``y_c(t) = sum_k Re(a_ck exp(s_k t))``:

* :func:`fit_varpro` — variable-projection nonlinear least squares: for given ``s`` the
  complex amplitudes of every channel follow by linear least squares, leaving only the
  eigenvalues as unknowns (Golub & Pereyra). Uncertainty from the Gauss-Newton
  covariance ``sigma^2 (J^T J)^-1`` of the projected residual.
* :func:`fit_weave` — the one-channel special case of :func:`fit_varpro` for tests and
  quick checks: the weave pair, optionally a slow real mode and an offset.
* :func:`fit_pencil` — multichannel matrix pencil (Hua & Sarkar): the eigenvalues of the
  pencil of shifted block-Hankel matrices, truncated to the model order by SVD.
  Uncertainty from the spread of re-estimates on other decimation phases and on
  windows shortened at the end, independent of the first method's error model.

Neither method uses the linear prediction except :func:`fit_varpro`'s starting point,
which the pencil estimate can supply instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from whipple.errors import RunError

__all__ = [
    "ModalFit",
    "FitRefused",
    "fit_varpro",
    "fit_pencil",
    "model_signal",
    "WeaveFit",
    "fit_weave",
]


class FitRefused(RunError):
    """The data cannot support the requested fit; the message says why."""


@dataclass(frozen=True)
class ModalFit:
    """Fitted eigenvalues of a multichannel trace.

    Attributes
    ----------
    method : str
        ``"varpro"`` or ``"pencil"``.
    eigenvalues : ndarray of complex, shape (k,)
        One entry per real mode and one (``Im > 0``) per oscillatory pair (1/s).
    sigma : ndarray of complex, shape (k,)
        One-standard-deviation uncertainty of the real and imaginary parts (1/s),
        as ``sigma_re + 1j sigma_im``.
    amplitudes : ndarray of complex, shape (channels, k)
        Complex amplitudes at the window start (channel units).
    t0 : float
        Start of the fit window (s); the model is ``Re(a exp(s (t - t0)))``.
    rms_residual : float
        Root-mean-square residual (channel units).
    extra : dict
        Method-specific diagnostics.
    """

    method: str
    eigenvalues: np.ndarray
    sigma: np.ndarray
    amplitudes: np.ndarray
    t0: float
    rms_residual: float
    extra: dict = field(default_factory=dict)


def _basis(t: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Real basis: for real s one column exp(st); for complex s, Re and Im of exp(st)."""
    cols = []
    for sk in s:
        e = np.exp(sk * t)
        if sk.imag == 0:
            cols.append(e.real)
        else:
            cols.extend([e.real, e.imag])
    return np.stack(cols, axis=1)


def _unpack(x: np.ndarray, n_pairs: int, n_real: int) -> np.ndarray:
    pairs = x[: 2 * n_pairs].reshape(n_pairs, 2)
    return np.concatenate([pairs[:, 0] + 1j * np.abs(pairs[:, 1]), x[2 * n_pairs :] + 0j])


def _amplitudes(coef: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Complex amplitudes a with y = Re(a exp(st)) from the real basis coefficients."""
    out, i = [], 0
    for sk in s:
        if sk.imag == 0:
            out.append(coef[i] + 0j)
            i += 1
        else:
            out.append(coef[i] - 1j * coef[i + 1])
            i += 2
    return np.array(out).T  # (channels, k)


def model_signal(t: np.ndarray, fit: ModalFit) -> np.ndarray:
    """Evaluate a fit at times ``t`` (s); returns shape (channels, len(t)).

    Parameters
    ----------
    t : ndarray
        Times (s).
    fit : ModalFit
        The fit.
    """
    tt = np.asarray(t, dtype=float) - fit.t0
    e = np.exp(np.outer(fit.eigenvalues, tt))  # (k, n)
    return (fit.amplitudes @ e).real


def _check_window(t: np.ndarray, y: np.ndarray, min_samples: int) -> None:
    if t.ndim != 1 or y.ndim != 2 or y.shape[1] != t.size:
        raise FitRefused("traces: expected y of shape (channels, samples) matching t")
    if t.size < min_samples:
        raise FitRefused(f"window: only {t.size} samples in the fit window (need {min_samples})")
    if not np.all(np.isfinite(y)):
        raise FitRefused("traces: non-finite samples in the fit window")


def fit_varpro(
    t: np.ndarray,
    y: np.ndarray,
    guess: np.ndarray,
    weights: np.ndarray | None = None,
    *,
    offset: bool = False,
) -> ModalFit:
    """Variable-projection least-squares fit of damped modes to several channels.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times (s), uniformly spaced or not.
    y : ndarray, shape (channels, n)
        Traces (e.g. roll and steer, rad).
    guess : array_like of complex
        Starting eigenvalues (1/s): one ``Im > 0`` entry per oscillatory pair, real
        entries for real modes. The structure (which are complex) is kept.
    weights : ndarray, shape (channels,), optional
        Channel weights; default ``1 / rms`` of each channel so both count equally.
    offset : bool
        Also fit a constant offset per channel (linear, not iterated); reported in
        ``extra["offset"]`` (channel units) and left out of ``amplitudes``.

    Returns
    -------
    ModalFit

    Raises
    ------
    FitRefused
        Too few samples, non-finite data, or a singular fit.
    """
    t = np.asarray(t, dtype=float)
    y = np.atleast_2d(np.asarray(y, dtype=float))
    guess = np.asarray(guess, dtype=complex)
    _check_window(t, y, 4 * (2 * guess.size + 1))
    t0 = t[0]
    tt = t - t0
    if weights is None:
        rms = np.sqrt(np.mean(y * y, axis=1))
        weights = 1.0 / np.where(rms > 0, rms, 1.0)
    yw = y * weights[:, None]
    pairs = guess[guess.imag > 0]
    reals = guess[guess.imag == 0].real
    x0 = np.concatenate([np.column_stack([pairs.real, pairs.imag]).ravel(), reals])

    def full_basis(s: np.ndarray) -> np.ndarray:
        basis = _basis(tt, s)
        return np.column_stack([basis, np.ones_like(tt)]) if offset else basis

    def residual(x: np.ndarray) -> np.ndarray:
        s = _unpack(x, pairs.size, reals.size)
        basis = full_basis(s)
        if not np.all(np.isfinite(basis)):
            return np.full(yw.size, 1e150)
        coef, *_ = np.linalg.lstsq(basis, yw.T, rcond=None)
        return (yw.T - basis @ coef).ravel()

    # Bounds only keep the search away from overflow (|Re s| t of several hundred); they
    # are far outside any bicycle mode in the window.
    span = max(float(tt[-1]), 1e-9)
    re_max = 200.0 / span
    lo = np.concatenate([np.tile([-1e3, 0.0], pairs.size), np.full(reals.size, -1e3)])
    hi = np.concatenate([np.tile([re_max, 1e3], pairs.size), np.full(reals.size, re_max)])
    x0 = np.clip(x0, lo + 1e-9, hi - 1e-9)
    with np.errstate(over="ignore", invalid="ignore"):
        try:
            sol = least_squares(
                residual,
                x0,
                method="trf",
                bounds=(lo, hi),
                x_scale="jac",
                xtol=1e-15,
                ftol=1e-15,
                gtol=1e-15,
                max_nfev=2000,
            )
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise FitRefused(f"fit: least squares failed ({exc})") from None
    if not np.all(np.isfinite(sol.fun)):
        raise FitRefused("fit: least squares left a non-finite residual")
    s = _unpack(sol.x, pairs.size, reals.size)
    basis = full_basis(s)
    coef, *_ = np.linalg.lstsq(basis, y.T, rcond=None)
    amps = _amplitudes(coef[: basis.shape[1] - offset], s)
    dof = max(sol.fun.size - sol.x.size - basis.shape[1] * y.shape[0], 1)
    s2 = float(sol.fun @ sol.fun) / dof
    jtj = sol.jac.T @ sol.jac
    try:
        cov = np.linalg.inv(jtj) * s2
    except np.linalg.LinAlgError:
        raise FitRefused("fit: singular Jacobian (modes not separable in this window)") from None
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    sd_pairs = sd[: 2 * pairs.size].reshape(-1, 2)
    sigma = np.concatenate([sd_pairs[:, 0] + 1j * sd_pairs[:, 1], sd[2 * pairs.size :] + 0j])
    resid = y.T - basis @ coef
    return ModalFit(
        method="varpro",
        eigenvalues=s,
        sigma=sigma,
        amplitudes=amps,
        t0=float(t0),
        rms_residual=float(np.sqrt(np.mean(resid**2))),
        extra={
            "nfev": int(sol.nfev),
            "status": int(sol.status),
            **({"offset": coef[-1].copy()} if offset else {}),
        },
    )


def _pencil_once(y: np.ndarray, dt: float, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (1/s) and singular values of one multichannel matrix pencil."""
    n = y.shape[1]
    rows = n // 3  # pencil parameter L ~ n/3 (Hua & Sarkar)
    cols = n - rows
    # Block-Hankel: rows = channels x lags, columns = time.
    idx = np.arange(rows + 1)[:, None] + np.arange(cols)[None, :]
    hank = np.concatenate([yc[idx] for yc in y], axis=0)  # (ch*(rows+1), cols)
    # Shifted pencils along time: Y0 = columns 0..cols-2, Y1 = 1..cols-1.
    y0, y1 = hank[:, :-1], hank[:, 1:]
    u, sv, vh = np.linalg.svd(y0, full_matrices=False)
    u, sv, vh = u[:, :order], sv[:order], vh[:order]
    a = (u.conj().T @ y1 @ vh.conj().T) / sv[None, :]
    z = np.linalg.eigvals(a)
    return np.log(z.astype(complex)) / dt, sv


def _reduce(s: np.ndarray) -> np.ndarray:
    """Keep one member (Im > 0) of each conjugate pair, real roots as real."""
    out = []
    for sk in s:
        if abs(sk.imag) < 1e-9 * max(1.0, abs(sk)):
            out.append(complex(sk.real, 0.0))
        elif sk.imag > 0:
            out.append(sk)
    return np.array(sorted(out, key=lambda z: (-abs(z.imag), z.real)))


def fit_pencil(t: np.ndarray, y: np.ndarray, order: int, decimate_to: int = 600) -> ModalFit:
    """Multichannel matrix-pencil estimate of ``order`` real-signal poles.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Uniformly spaced sample times (s).
    y : ndarray, shape (channels, n)
        Traces.
    order : int
        Number of poles (a conjugate pair counts two).
    decimate_to : int, optional
        The window is decimated to at most this many samples (the SVD is O(n^3)).

    Returns
    -------
    ModalFit
        Uncertainty: root-mean-square deviation of re-estimates from the other
        decimation phases and from windows shortened to 5/6 and 2/3 at the end (the
        start, where fast-decaying modes are visible, is always kept).
    """
    t = np.asarray(t, dtype=float)
    y = np.atleast_2d(np.asarray(y, dtype=float))
    _check_window(t, y, 6 * order)
    dts = np.diff(t)
    if np.ptp(dts) > 1e-6 * dts.mean():
        raise FitRefused("traces: the matrix pencil needs uniformly spaced samples")
    step = max(1, t.size // decimate_to)
    t_all, y_all = t, y
    t, y = t[::step], y[:, ::step]
    dt = float(t[1] - t[0])
    rms = np.sqrt(np.mean(y * y, axis=1))
    yw = y / np.where(rms > 0, rms, 1.0)[:, None]
    s_full, sv = _pencil_once(yw, dt, order)
    s = _reduce(s_full)
    # Uncertainty: the spread over re-estimates from the other decimation phases and from
    # windows shortened at the end (all keep the start, where fast modes live).
    subs = []
    for phase in range(min(step, 3)):
        tp = np.asarray(t_all[phase::step], dtype=float)
        yp = y_all[:, phase::step] / np.where(rms > 0, rms, 1.0)[:, None]
        for frac in (1.0, 5 / 6, 2 / 3):
            if phase == 0 and frac == 1.0:
                continue
            m = int(frac * tp.size)
            if m < 6 * order:
                continue
            ss = _reduce(_pencil_once(yp[:, :m], dt, order)[0])
            if ss.size == s.size and np.sum(ss.imag > 0) == np.sum(s.imag > 0):
                subs.append(ss)
    if len(subs) >= 2:
        arr = np.array(subs)
        dev = arr - s[None, :]
        spread = np.sqrt(np.mean(dev.real**2, axis=0)) + 1j * np.sqrt(np.mean(dev.imag**2, axis=0))
    else:
        spread = np.full(s.shape, np.nan + 1j * np.nan)
    basis = _basis(t - t[0], s)
    coef, *_ = np.linalg.lstsq(basis, y.T, rcond=None)
    resid = y.T - basis @ coef
    return ModalFit(
        method="pencil",
        eigenvalues=s,
        sigma=spread,
        amplitudes=_amplitudes(coef, s),
        t0=float(t[0]),
        rms_residual=float(np.sqrt(np.mean(resid**2))),
        extra={"singular_values": sv.tolist(), "decimation": step},
    )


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
    """Fit the weave eigenvalue to one trace (e.g. steer angle) by :func:`fit_varpro`.

    The model after the transient is ``exp(sigma s) (a cos(omega s) + b sin(omega s))
    + c exp(mu s) + e`` with ``s = t - t_start``.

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
        Fit a constant offset ``e`` too.

    Returns
    -------
    WeaveFit

    Raises
    ------
    FitRefused
        Fewer than 10 samples in the window, non-finite data, or a singular fit.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    t_end = float(t[-1]) if t_end is None else float(t_end)
    sel = (t >= t_start) & (t <= t_end)
    if sel.sum() < 10:
        raise FitRefused("t_start: fewer than 10 samples in the fit window")
    guess = complex(guess)
    modes = [complex(guess.real, abs(guess.imag))]
    if slow_guess is not None:
        modes.append(complex(float(slow_guess), 0.0))
    fit = fit_varpro(t[sel], y[sel][None, :], np.array(modes), offset=offset)
    return WeaveFit(
        eigenvalue=complex(fit.eigenvalues[0]),
        slow_rate=float(fit.eigenvalues[1].real) if slow_guess is not None else float("nan"),
        amplitude=float(abs(fit.amplitudes[0, 0])),
        rms=fit.rms_residual,
        t_start=float(t[sel][0]),
        t_end=t_end,
    )
