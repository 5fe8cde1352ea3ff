"""From lean and steer traces to named modal eigenvalues beside the linear prediction.

Window
    The fit starts at ``t_start`` (default 0.05 s, about 250 contact time constants of
    the accurate profile, so the stiff contact modes have died out) and stops at the
    first sample where ``|roll|`` or ``|steer|`` exceeds ``amplitude_limit`` (default
    0.02 rad, about 1.1 degrees: the relative size of the neglected cubic terms is then of
    order ``amplitude^2`` ~ 4e-4, which shifts a weave eigenvalue by a few 1e-4 1/s; an
    unstable weave grows into this limit, a stable one starts well below it) or at the
    fall of the bicycle. A fit is refused, with the reason,
    when the window holds fewer than ``min_samples`` samples or less than
    ``min_periods`` weave periods, when the motion is below ``noise_floor`` (rad), or
    when the fitted model leaves a residual above ``max_relative_residual`` of the
    signal.

Modes
    The model has the linear prediction's structure at that speed: one oscillatory pair
    (weave) and the real modes (capsize, castor). A real mode is reported only when the
    data supports it: its fitted contribution in the window is above ``noise_floor`` and
    above ``min_relative_contribution`` of the motion, the uncertainties of both methods
    are below a third of its magnitude, and the two methods agree; otherwise the reason
    is given.
    Fitted modes are matched to the linear ones by name (complex to weave, reals to the
    nearest real prediction).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from whipple.linear.eigen import MODE_NAMES

from .defaults import DEFAULT_AMPLITUDE_LIMIT
from .fit import FitRefused, ModalFit, fit_pencil, fit_varpro

__all__ = [
    "FitSettings",
    "ModeResult",
    "TraceFit",
    "fit_traces",
    "fit_window",
    "choose_window",
    "ResidualTooLarge",
]


@dataclass(frozen=True)
class FitSettings:
    """Settings of the fit window and acceptance (see the module docstring).

    Attributes
    ----------
    t_start : float
        Start of the window (s).
    amplitude_limit : float
        Largest ``|roll|`` or ``|steer|`` (rad) inside the window.
    min_samples : int
        Fewest samples in the window.
    min_periods : float
        Fewest weave periods in the window.
    noise_floor : float
        Smallest motion (rad) a fit may rest on.
    max_relative_residual : float
        Largest rms residual relative to the rms signal.
    agreement_sigmas : float
        The two methods agree when within this many combined standard deviations...
    agreement_floor : float
        ... or within this absolute difference (1/s), which covers noise-free data
        whose statistical uncertainties are at rounding level.
    min_relative_contribution : float
        A real mode is reported only if its largest contribution in the window is at
        least this fraction of the largest motion: smaller ones drown in the neglected
        nonlinear terms (relative size ``amplitude^2``).
    """

    t_start: float = 0.05
    amplitude_limit: float = DEFAULT_AMPLITUDE_LIMIT
    min_samples: int = 200
    min_periods: float = 1.5
    noise_floor: float = 1e-7
    max_relative_residual: float = 0.05
    agreement_sigmas: float = 3.0
    agreement_floor: float = 1e-6
    min_relative_contribution: float = 1e-2


@dataclass
class ModeResult:
    """One mode: linear prediction, the two fits, and the error of the primary fit.

    Attributes
    ----------
    name : str
        ``weave``, ``capsize`` or ``castor``.
    linear : complex
        Linear eigenvalue (1/s); for weave the member with ``Im > 0``.
    varpro, pencil : complex or None
        Fitted eigenvalues (1/s) of the two methods.
    varpro_sigma, pencil_sigma : complex or None
        Their uncertainties (``sigma_re + 1j sigma_im``, 1/s).
    error : complex or None
        ``varpro - linear`` (1/s).
    methods_agree : bool or None
        Whether the two fits lie within ``agreement_sigmas`` combined sigmas.
    reason : str or None
        Why no fit is reported for this mode.
    """

    name: str
    linear: complex
    varpro: complex | None = None
    varpro_sigma: complex | None = None
    pencil: complex | None = None
    pencil_sigma: complex | None = None
    error: complex | None = None
    methods_agree: bool | None = None
    reason: str | None = None

    def as_dict(self) -> dict:
        """JSON-ready dict; complex numbers as ``[re, im]``."""
        out = {}
        for k, v in asdict(self).items():
            out[k] = [v.real, v.imag] if isinstance(v, complex) else v
        return out


@dataclass
class TraceFit:
    """Fit of one rollout.

    Attributes
    ----------
    window : (float, float) or None
        Fit window (s).
    modes : list of ModeResult
    refused : str or None
        Why the whole fit was refused.
    fits : dict of str to ModalFit
        The raw fits, keyed by method.
    """

    window: tuple[float, float] | None
    modes: list[ModeResult]
    refused: str | None = None
    fits: dict[str, ModalFit] = field(default_factory=dict)

    def mode(self, name: str) -> ModeResult:
        """The result of the mode called ``name``.

        Parameters
        ----------
        name : str
            The mode's name (``weave``, ``capsize``, ``castor``).
        """
        return next(m for m in self.modes if m.name == name)


def distinct(a: float, b: float) -> tuple[str, str]:
    """``a`` and ``b`` with the same decimals, as few as tell them apart (4 digits or more).

    ``-1.4306`` and ``-1.4304`` are ``-1.431`` and ``-1.430``, not ``-1.431`` and
    ``-1.43``, which look alike.

    Parameters
    ----------
    a, b : float
        Two numbers (any unit).

    Returns
    -------
    tuple of str
        Their texts; equal only where the numbers agree to 12 significant digits.
    """
    big = max(abs(a), abs(b), 1e-300)
    first = max(0, 3 - math.floor(math.log10(big)))  # 4 significant digits
    for decimals in range(first, first + 9):
        sa, sb = f"{a:.{decimals}f}", f"{b:.{decimals}f}"
        if sa != sb:
            break
    return sa, sb


def choose_window(
    t: np.ndarray, roll: np.ndarray, steer: np.ndarray, settings: FitSettings
) -> slice:
    """Indices of the fit window; raises :class:`FitRefused` with the reason.

    Parameters
    ----------
    t : ndarray
        Times (s).
    roll, steer : ndarray
        Roll and steer angles (rad) at those times.
    settings : FitSettings
        The fit settings.
    """
    start = int(np.searchsorted(t, settings.t_start))
    big = (np.abs(roll) > settings.amplitude_limit) | (np.abs(steer) > settings.amplitude_limit)
    big[:start] = False
    stop = int(np.argmax(big)) if np.any(big) else t.size
    if stop - start < settings.min_samples:
        raise FitRefused(
            f"window: {max(stop - start, 0)} samples between t = {settings.t_start:g} s and the "
            f"amplitude limit {settings.amplitude_limit:g} rad (need {settings.min_samples})"
        )
    return slice(start, stop)


def _linear_modes(linear: np.ndarray) -> list[tuple[str, complex]]:
    """Named linear modes: weave (Im > 0) once, then the real ones."""
    out: list[tuple[str, complex]] = []
    for name, lam in zip(MODE_NAMES, linear, strict=True):
        if name == "weave":
            if lam.imag > 0:
                out.append((name, complex(lam)))
            continue
        out.append((name, complex(lam)))
    return out


class ResidualTooLarge(FitRefused):
    """The fitted model leaves too large a residual; carries the fits for plotting.

    Parameters
    ----------
    message : str
        What was refused and why.
    window : (float, float)
        The fit window (s).
    varpro, pencil : ModalFit
        The two methods' fits.
    """

    def __init__(self, message: str, window, varpro: ModalFit, pencil: ModalFit):
        super().__init__(message)
        self.window, self.varpro, self.pencil = window, varpro, pencil


def fit_window(
    t: np.ndarray, y: np.ndarray, guess: np.ndarray, settings: FitSettings
) -> tuple[tuple[float, float], np.ndarray, np.ndarray, ModalFit, ModalFit]:
    """Choose the window and fit it by both methods (the step shared by all callers).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Times (s).
    y : ndarray, shape (2, n)
        Roll and steer (rad).
    guess : ndarray of complex
        Predicted eigenvalues (1/s), one ``Im > 0`` entry per oscillatory pair; the
        first oscillatory one sets the period test.
    settings : FitSettings

    Returns
    -------
    window : (float, float)
        Fit window (s).
    tw, yw : ndarray
        Times and traces in the window.
    pencil, varpro : ModalFit
        The matrix-pencil fit and the least-squares fit, the best of two starts (the
        pencil estimate reordered to the prediction's structure, so the primary estimate
        does not lean on the prediction it is compared with, and the prediction itself).

    Raises
    ------
    FitRefused
        With the reason (a subclass when the residual is too large).
    """
    win = choose_window(t, y[0], y[1], settings)
    tw, yw = t[win], y[:, win]
    window = (float(tw[0]), float(tw[-1]))
    span = window[1] - window[0]
    osc = [z for z in guess if z.imag > 0]
    if osc and span * osc[0].imag / (2 * np.pi) < settings.min_periods:
        raise FitRefused(
            f"window: {span:.3g} s holds {span * osc[0].imag / (2 * np.pi):.2f} weave "
            f"periods (need {settings.min_periods:g})"
        )
    if np.max(np.abs(yw)) < settings.noise_floor:
        raise FitRefused(f"traces: motion below the noise floor {settings.noise_floor:g} rad")
    order = int(sum(2 if z.imag > 0 else 1 for z in guess))
    pencil = fit_pencil(tw, yw, order)
    candidates, failure = [], None
    for start in (_match(guess, pencil.eigenvalues), guess):
        try:
            candidates.append(fit_varpro(tw, yw, start))
        except FitRefused as exc:
            failure = exc
    if not candidates:
        raise failure
    varpro = min(candidates, key=lambda f: f.rms_residual)
    signal_rms = float(np.sqrt(np.mean(yw**2)))
    if varpro.rms_residual > settings.max_relative_residual * signal_rms:
        raise ResidualTooLarge(
            f"fit: residual {varpro.rms_residual:.3g} rad is above "
            f"{settings.max_relative_residual:g} of the signal rms {signal_rms:.3g} rad",
            window,
            varpro,
            pencil,
        )
    return window, tw, yw, pencil, varpro


def fit_traces(
    t: np.ndarray,
    roll: np.ndarray,
    steer: np.ndarray,
    linear: np.ndarray,
    settings: FitSettings | None = None,
) -> TraceFit:
    """Fit modal eigenvalues to one rollout and set them beside the linear ones.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Times (s), uniformly spaced.
    roll, steer : ndarray, shape (n,)
        Lean and steer angles (rad).
    linear : ndarray of complex, shape (4,)
        Linear eigenvalues at the rollout's speed, columns as
        :data:`linear.eigen.MODE_NAMES`.
    settings : FitSettings, optional

    Returns
    -------
    TraceFit
        Never raises for bad data: a refused fit carries its reason.
    """
    settings = settings or FitSettings()
    names = _linear_modes(np.asarray(linear, dtype=complex))
    modes = [ModeResult(name=n, linear=lam) for n, lam in names]
    t = np.asarray(t, dtype=float)
    y = np.vstack([roll, steer]).astype(float)
    guess = np.array([lam for _, lam in names])
    try:
        window, tw, yw, pencil, varpro = fit_window(t, y, guess, settings)
    except ResidualTooLarge as exc:
        return TraceFit(
            window=exc.window,
            modes=modes,
            refused=str(exc),
            fits={"varpro": exc.varpro, "pencil": exc.pencil},
        )
    except FitRefused as exc:
        return TraceFit(window=None, modes=modes, refused=str(exc))
    vp = _match_fit(names, varpro)
    pc = _match_fit(names, pencil)
    tt = tw - tw[0]
    peak = float(np.max(np.abs(yw)))
    for m in modes:
        k = vp.get(m.name)
        if k is None:
            m.reason = "fit: no fitted mode of this kind"
            continue
        lam, sig = varpro.eigenvalues[k], varpro.sigma[k]
        contribution = np.max(np.abs((varpro.amplitudes[:, k, None] * np.exp(lam * tt)).real))
        if m.name != "weave":
            if contribution < settings.noise_floor:
                m.reason = (
                    f"data: contribution {contribution:.2g} rad is below the noise "
                    f"floor {settings.noise_floor:g} rad"
                )
                continue
            if contribution < settings.min_relative_contribution * peak:
                m.reason = (
                    f"data: contribution {contribution:.2g} rad is below "
                    f"{settings.min_relative_contribution:g} of the motion ({peak:.2g} rad)"
                )
                continue
            j = pc.get(m.name)
            if j is None:
                m.reason = "data: the matrix pencil finds no mode of this kind"
                continue
            worst = max(abs(sig), abs(pencil.sigma[j]))
            if not np.isfinite(worst) or worst > abs(lam) / 3:
                m.reason = (
                    f"data: uncertainty {worst:.2g} 1/s is above a third of "
                    f"|lambda| = {abs(lam):.3g} 1/s"
                )
                continue
            if not _agree(lam, sig, pencil.eigenvalues[j], pencil.sigma[j], settings):
                a, b = distinct(lam.real, pencil.eigenvalues[j].real)
                m.reason = f"data: the two methods disagree (varpro {a}, pencil {b} 1/s)"
                continue
        m.varpro, m.varpro_sigma = complex(lam), complex(sig)
        m.error = complex(lam - m.linear)
        j = pc.get(m.name)
        if j is not None:
            m.pencil, m.pencil_sigma = complex(pencil.eigenvalues[j]), complex(pencil.sigma[j])
            m.methods_agree = _agree(m.varpro, m.varpro_sigma, m.pencil, m.pencil_sigma, settings)
    return TraceFit(window=window, modes=modes, fits={"varpro": varpro, "pencil": pencil})


def _agree(a: complex, sa: complex, b: complex, sb: complex, settings: FitSettings) -> bool:
    """Whether two estimates lie within the combined uncertainty (or the floor)."""
    d = a - b
    sre = np.hypot(sa.real, sb.real)
    sim = np.hypot(sa.imag, sb.imag)
    k_sig, floor = settings.agreement_sigmas, settings.agreement_floor
    if not (np.isfinite(sre) and np.isfinite(sim)):
        return False
    return bool(abs(d.real) <= max(k_sig * sre, floor) and abs(d.imag) <= max(k_sig * sim, floor))


def _match(reference: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """Reorder ``candidates`` to the structure of ``reference`` (complex to complex)."""
    ref_c = [i for i, z in enumerate(reference) if z.imag > 0]
    cand_c = sorted((z for z in candidates if z.imag > 0), key=lambda z: -z.imag)
    cand_r = [z for z in candidates if z.imag <= 0]
    out = np.array(reference, dtype=complex)
    for i, z in zip(ref_c, cand_c, strict=False):
        out[i] = z
    for i in [i for i, z in enumerate(reference) if z.imag <= 0]:
        if not cand_r:
            break
        j = int(np.argmin([abs(z - reference[i]) for z in cand_r]))
        out[i] = complex(cand_r.pop(j).real, 0.0)
    return out


def _match_fit(names: list[tuple[str, complex]], fit: ModalFit) -> dict[str, int]:
    """Map mode names to indices of ``fit.eigenvalues``."""
    out: dict[str, int] = {}
    lam = fit.eigenvalues
    complex_idx = [i for i, z in enumerate(lam) if z.imag > 0]
    real_idx = [i for i, z in enumerate(lam) if z.imag == 0]
    for name, ref in names:
        if ref.imag > 0 and complex_idx:
            out[name] = complex_idx.pop(0)
        elif ref.imag == 0 and real_idx:
            j = int(np.argmin([abs(lam[i] - ref) for i in real_idx]))
            out[name] = real_idx.pop(j)
    return out
