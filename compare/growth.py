"""Growth-rate fits of rollouts whose linear spectrum is not the usual one.

:func:`fit_growth` fits a rollout's lean and steer with the linear theory's structure
(four real roots at low speed, two oscillatory pairs of the gyro-free design, or the usual
pair and two real roots through :func:`whipple.compare.modal.fit_traces`) by the two
estimators of :mod:`whipple.compare.fit`; see :mod:`whipple.compare.design_check`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import ParameterSet

from .fit import FitRefused
from .modal import FitSettings, ResidualTooLarge, fit_traces, fit_window

if TYPE_CHECKING:
    pass


__all__ = [
    "CHECK_SETTINGS",
    "max_real",
    "FittedMode",
    "GrowthFit",
    "named_modes",
    "fit_growth",
    "fit_rollout",
]

#: Fit settings of the check (see the module docstring).
CHECK_SETTINGS = FitSettings(min_periods=0.5)

_IMAG_TOL = 1e-9


def max_real(p: ParameterSet, speeds: float | np.ndarray) -> np.ndarray:
    """Largest real part of the linear eigenvalues (1/s) at each speed (m/s).

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speeds : float or ndarray
        Forward speeds (m/s).
    """
    return eigenvalues(p, np.atleast_1d(np.asarray(speeds, dtype=float))).real.max(axis=-1)


@dataclass
class FittedMode:
    """One mode of a rollout fit.

    Attributes
    ----------
    name : str
        ``weave``, ``capsize``, ``castor``; ``weave_1``/``weave_2`` for the two real
        branches below the weave's bifurcation; ``capsize_castor`` for the second
        oscillatory pair of a spectrum with two pairs.
    linear : complex
        Linear eigenvalue (1/s); for a pair the member with ``Im > 0``.
    fitted : complex or None
        Fitted eigenvalue (1/s), ``None`` where the mode is not visible.
    sigma : complex or None
        Its uncertainty (``sigma_re + 1j sigma_im``, 1/s).
    reason : str or None
        Why the mode is not visible.
    """

    name: str
    linear: complex
    fitted: complex | None = None
    sigma: complex | None = None
    reason: str | None = None

    def as_dict(self) -> dict:
        """JSON-ready dict; complex numbers as ``[re, im]``."""
        out: dict[str, object] = {"name": self.name}
        for key in ("linear", "fitted", "sigma"):
            v = getattr(self, key)
            out[key] = None if v is None else [v.real, v.imag]
        out["reason"] = self.reason
        return out


@dataclass
class GrowthFit:
    """Fit of one rollout's lean and steer.

    Attributes
    ----------
    method : str
        ``fit_traces`` (:func:`compare.modal.fit_traces`) or ``fit_growth``
        (:func:`fit_growth`, other spectral structures).
    window : (float, float) or None
        Fit window (s).
    modes : list of FittedMode
    refused : str or None
        Why the whole fit was refused.
    """

    method: str
    window: tuple[float, float] | None
    modes: list[FittedMode]
    refused: str | None = None

    def _re(self, names: Sequence[str]) -> float | None:
        vals = [m.fitted.real for m in self.modes if m.name in names and m.fitted is not None]
        return max(vals) if vals else None

    @property
    def weave_re(self) -> float | None:
        """Fitted real part (1/s) of the weave (larger of its real branches), or ``None``."""
        return self._re(("weave", "weave_1", "weave_2"))

    @property
    def capsize_re(self) -> float | None:
        """Fitted real part (1/s) of the capsize (or capsize-castor pair), or ``None``."""
        return self._re(("capsize", "capsize_castor"))

    @property
    def max_re(self) -> float | None:
        """Largest fitted real part (1/s) of the visible modes, or ``None``."""
        return self._re([m.name for m in self.modes])

    def as_dict(self) -> dict:
        """JSON-ready dict."""
        return {
            "method": self.method,
            "window": list(self.window) if self.window else None,
            "refused": self.refused,
            "weave_re": self.weave_re,
            "capsize_re": self.capsize_re,
            "max_re": self.max_re,
            "modes": [m.as_dict() for m in self.modes],
        }


def named_modes(linear: np.ndarray) -> list[tuple[str, complex]]:
    """One entry per mode (pairs once, ``Im > 0``), named as :class:`FittedMode`.

    Parameters
    ----------
    linear : ndarray of complex, shape (4,)
        Linear eigenvalues (1/s), columns as :data:`linear.eigen.MODE_NAMES`.
    """
    lam = np.asarray(linear, dtype=complex)
    is_c = np.abs(lam.imag) > _IMAG_TOL * np.maximum(1.0, np.abs(lam))
    if not is_c[0]:  # four real roots: the two weave branches
        names = ("weave_1", "weave_2", "capsize", "castor")
        return [(n, complex(z.real, 0.0)) for n, z in zip(names, lam, strict=True)]
    out = [("weave", complex(lam[0].real, abs(lam[0].imag)))]
    if is_c[2]:
        out.append(("capsize_castor", complex(lam[2].real, abs(lam[2].imag))))
    else:
        out += [("capsize", complex(lam[2].real, 0.0)), ("castor", complex(lam[3].real, 0.0))]
    return out


def _is_standard(linear: np.ndarray) -> bool:
    return [n for n, _ in named_modes(linear)] == ["weave", "capsize", "castor"]


def _varpro_order(guess: np.ndarray) -> np.ndarray:
    """Indices into ``guess`` in the order :func:`compare.fit.fit_varpro` returns modes."""
    return np.concatenate([np.flatnonzero(guess.imag > 0), np.flatnonzero(guess.imag == 0)])


def fit_growth(
    t: np.ndarray,
    roll: np.ndarray,
    steer: np.ndarray,
    linear: np.ndarray,
    settings: FitSettings = CHECK_SETTINGS,
) -> GrowthFit:
    """Fit modal eigenvalues to a rollout whose linear spectrum has any structure.

    The window, the noise and residual checks and the visibility rules are those of
    :func:`compare.modal.fit_traces`; the model has the linear prediction's structure
    (:func:`named_modes`), the least-squares fit starts from the matrix-pencil
    estimate and from the prediction, and the better of the two is kept.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Uniformly spaced times (s).
    roll, steer : ndarray, shape (n,)
        Lean and steer (rad).
    linear : ndarray of complex, shape (4,)
        Linear eigenvalues (1/s), columns as :data:`linear.eigen.MODE_NAMES`.
    settings : FitSettings
        Window and acceptance settings.

    Returns
    -------
    GrowthFit
        Never raises for bad data: a refused fit carries its reason.
    """
    named = named_modes(linear)
    modes = [FittedMode(n, z) for n, z in named]
    guess = np.array([z for _, z in named])
    t = np.asarray(t, dtype=float)
    y = np.vstack([roll, steer]).astype(float)
    try:
        window, tw, yw, _, varpro = fit_window(t, y, guess, settings)
    except ResidualTooLarge as exc:
        return GrowthFit("fit_growth", exc.window, modes, refused=str(exc))
    except FitRefused as exc:
        return GrowthFit("fit_growth", None, modes, refused=str(exc))
    order_idx = _varpro_order(guess)
    fitted = np.empty(guess.size, dtype=complex)
    sigma = np.empty(guess.size, dtype=complex)
    contrib = np.empty(guess.size)
    tt = tw - tw[0]
    for k, i in enumerate(order_idx):
        fitted[i], sigma[i] = varpro.eigenvalues[k], varpro.sigma[k]
        wave = (varpro.amplitudes[:, k, None] * np.exp(varpro.eigenvalues[k] * tt)).real
        contrib[i] = float(np.max(np.abs(wave)))
    # Real modes that swapped places are given back to the nearest prediction.
    real = np.flatnonzero(guess.imag == 0)
    perm = real[np.argsort(-fitted[real].real)]
    ref = real[np.argsort(-guess[real].real)]
    fitted[ref], sigma[ref], contrib[ref] = fitted[perm], sigma[perm], contrib[perm]
    peak = float(np.max(np.abs(yw)))
    for i, m in enumerate(modes):
        if contrib[i] < max(settings.noise_floor, settings.min_relative_contribution * peak):
            m.reason = (
                f"data: contribution {contrib[i]:.2g} rad is below "
                f"{settings.min_relative_contribution:g} of the motion ({peak:.2g} rad)"
            )
        elif abs(sigma[i]) > abs(fitted[i]) / 3 or not np.isfinite(abs(sigma[i])):
            m.reason = (
                f"data: uncertainty {abs(sigma[i]):.2g} 1/s is above a third of "
                f"|lambda| = {abs(fitted[i]):.3g} 1/s"
            )
        else:
            m.fitted, m.sigma = complex(fitted[i]), complex(sigma[i])
    return GrowthFit("fit_growth", window, modes)


def fit_rollout(
    t: np.ndarray, roll: np.ndarray, steer: np.ndarray, linear: np.ndarray, settings: FitSettings
) -> GrowthFit:
    """:func:`compare.modal.fit_traces` for the usual structure, else :func:`fit_growth`.

    Parameters
    ----------
    t : ndarray
        Times (s).
    roll, steer : ndarray
        Roll and steer angles (rad) at those times.
    linear : ndarray of complex, shape (4,)
        Linear eigenvalues (1/s).
    settings : FitSettings
        The fit settings.
    """
    if not _is_standard(linear):
        return fit_growth(t, roll, steer, linear, settings)
    tf = fit_traces(t, roll, steer, linear, settings)
    modes = [FittedMode(m.name, m.linear, m.varpro, m.varpro_sigma, m.reason) for m in tf.modes]
    return GrowthFit("fit_traces", tf.window, modes, tf.refused)
