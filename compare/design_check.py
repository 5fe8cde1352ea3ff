"""MuJoCo checks of optimised and special designs, and of a forced linear response.

Three checks of the design toolkit (:mod:`linear.optimise`, :mod:`linear.steady`) against
the MuJoCo model (:mod:`sim`):

Stability at a speed (:func:`check_speed`)
    The linear eigenvalues (:func:`linear.eigen.eigenvalues`), MuJoCo's own
    finite-difference linearisation about upright rolling (:func:`sim.linearize.linearise`)
    and a rollout from upright with a roll-rate kick (:func:`compare.pipeline.kick_for`:
    the predicted motion stays below a fifth of the fit's amplitude limit, at least
    1e-5 rad/s). The rollout's lean and steer are fitted by
    :func:`compare.modal.fit_traces` where the linear spectrum has the usual structure
    (one oscillatory pair, two real roots). Other structures (four real roots at low
    speed, two oscillatory pairs of the gyro-free design) go through
    :func:`fit_growth`, the same two estimators (:func:`compare.fit.fit_pencil`,
    :func:`compare.fit.fit_varpro`) with the linear structure. A mode is *visible* when
    the fit reports it (for real modes: contribution above 1 % of the motion, both
    estimators agreeing); the fitted growth rate is the largest real part of the visible
    modes. A speed *agrees* when the linear theory, the FD linearisation and the fitted
    growth rate give the same sign (stable or not).

Window settings (:data:`CHECK_SETTINGS`)
    Those of :class:`compare.modal.FitSettings` except ``min_periods = 0.5``: an
    unstable weave grows from the kick to the amplitude limit in ``ln(limit / kick) / Re``
    seconds, which below 3 m/s is less than the default 1.5 weave periods; the growth
    itself (a factor of about 2000 over the window) fixes the real part.

Forced response (:func:`steer_torque_check`)
    A steer-torque pulse on a bicycle rolling upright; the linear response of
    :func:`linear.steady.steer_torque_response` (the report's signs converted to
    Meijaard's: ``phi = chi``, ``delta = -psi``, ``T_delta = -M_psi``), cross-checked
    by the exact zero-order-hold solution of the state-space form
    (:func:`linear.statespace.state_matrices`), beside the MuJoCo rollout driven by the
    same torque.

Every function computes only; the ``plot_*`` functions draw on a given ``ax``.
``python -m compare.design_check`` writes ``docs/design/mujoco_check.json`` and the
figures ``docs/design/mujoco_widened.png``, ``mujoco_special.png`` and
``mujoco_steer_torque.png``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from scipy.linalg import expm

from linear.eigen import eigenvalues
from linear.parameters import InertiaWarning, ParameterSet, load
from linear.stability import summary
from linear.statespace import state_matrices
from linear.steady import steer_torque_response

from .fit import FitRefused
from .modal import FitSettings, ResidualTooLarge, fit_traces, fit_window
from .pipeline import kick_for

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from sim.rollout import Simulator

__all__ = [
    "DESIGN_DIR",
    "DESIGNS",
    "CHECK_SETTINGS",
    "WIDENED_SPEEDS",
    "SPECIAL_SPEEDS",
    "load_design",
    "max_real",
    "FittedMode",
    "GrowthFit",
    "fit_growth",
    "SpeedCheck",
    "DesignCheck",
    "check_speed",
    "check_design",
    "steer_pulse",
    "linear_steer_response",
    "zoh_steer_response",
    "SteerTorqueCheck",
    "steer_torque_check",
    "plot_max_re",
    "plot_steer_torque",
    "plot_steer_torque_difference",
    "markdown_table",
    "run_all",
]

#: Folder of the saved designs (``docs/design`` of the checkout).
DESIGN_DIR = Path(__file__).resolve().parents[1] / "docs" / "design"

#: The checked bicycles: short name to a source of :func:`linear.parameters.load`.
DESIGNS: dict[str, str] = {
    "benchmark": "benchmark",
    "benchmark_widened": str(DESIGN_DIR / "benchmark_widened.toml"),
    "gyro_free_stable": str(DESIGN_DIR / "gyro_free_stable.toml"),
    "negative_trail_stable": str(DESIGN_DIR / "negative_trail_stable.toml"),
}

#: Fit settings of the check (see the module docstring).
CHECK_SETTINGS = FitSettings(min_periods=0.5)

#: Speeds (m/s) of the benchmark / widened-design check.
WIDENED_SPEEDS: tuple[float, ...] = (1.5, 2.5, 3.0, 3.5, 4.5, 5.5, 7.0, 9.0)

#: Speeds (m/s) of the special designs, inside and outside their stable ranges.
SPECIAL_SPEEDS: dict[str, tuple[float, ...]] = {
    "gyro_free_stable": (3.0, 5.0, 7.0, 9.0, 12.0),
    "negative_trail_stable": (2.5, 4.0, 5.5, 7.0, 9.0),
}

_IMAG_TOL = 1e-9


def load_design(source: str | Path) -> tuple[ParameterSet, list[str]]:
    """Load a bicycle, recording any :class:`~linear.parameters.InertiaWarning`.

    Parameters
    ----------
    source : str or Path
        Built-in name or file (see :func:`linear.parameters.load`).

    Returns
    -------
    ParameterSet
        The bicycle.
    list of str
        Messages of the inertia warnings raised while loading (empty for an inertia
        that satisfies the triangle inequality); other warnings pass through.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InertiaWarning)
        p = load(str(source))
    notes = []
    for w in caught:
        if issubclass(w.category, InertiaWarning):
            notes.append(str(w.message))
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return p, notes


def max_real(p: ParameterSet, speeds: float | np.ndarray) -> np.ndarray:
    """Largest real part of the linear eigenvalues (1/s) at each speed (m/s)."""
    return eigenvalues(p, np.atleast_1d(np.asarray(speeds, dtype=float))).real.max(axis=-1)


# --------------------------------------------------------------------------------------
# Fits
# --------------------------------------------------------------------------------------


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


def _named_modes(linear: np.ndarray) -> list[tuple[str, complex]]:
    """One entry per mode (pairs once, ``Im > 0``), named as :class:`FittedMode`."""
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
    return [n for n, _ in _named_modes(linear)] == ["weave", "capsize", "castor"]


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
    (:func:`_named_modes`), the least-squares fit starts from the matrix-pencil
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
    named = _named_modes(linear)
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


def _fit(
    t: np.ndarray, roll: np.ndarray, steer: np.ndarray, linear: np.ndarray, settings: FitSettings
) -> GrowthFit:
    """:func:`compare.modal.fit_traces` for the usual structure, else :func:`fit_growth`."""
    if not _is_standard(linear):
        return fit_growth(t, roll, steer, linear, settings)
    tf = fit_traces(t, roll, steer, linear, settings)
    modes = [FittedMode(m.name, m.linear, m.varpro, m.varpro_sigma, m.reason) for m in tf.modes]
    return GrowthFit("fit_traces", tf.window, modes, tf.refused)


# --------------------------------------------------------------------------------------
# Stability checks
# --------------------------------------------------------------------------------------


def _sign(x: float | None) -> bool | None:
    return None if x is None or not math.isfinite(x) else bool(x < 0.0)


@dataclass
class SpeedCheck:
    """Theory, FD linearisation and rollout fit of one bicycle at one speed.

    Attributes
    ----------
    speed : float
        Initial forward speed (m/s).
    theory : ndarray of complex, shape (4,)
        Linear eigenvalues (1/s), columns as :data:`linear.eigen.MODE_NAMES`.
    fd : ndarray of complex, shape (4,) or None
        MuJoCo's finite-difference eigenvalues (1/s), same order; ``None`` on failure.
    fd_speed : float or None
        Speed at the FD linearisation point (m/s).
    kick : float
        Initial roll rate of the rollout (rad/s).
    status : str
        Rollout status: ``completed`` or ``fallen`` (lean beyond the fall angle).
    fall_time : float or None
        Time of the fall (s).
    max_roll : float
        Largest ``|roll|`` of the rollout (rad).
    fit : GrowthFit
    error : str or None
        Why the MuJoCo part could not be done (compile error, MuJoCo warning).
    """

    speed: float
    theory: np.ndarray
    fd: np.ndarray | None
    fd_speed: float | None
    kick: float
    status: str
    fall_time: float | None
    max_roll: float
    fit: GrowthFit
    error: str | None = None

    @property
    def theory_max_re(self) -> float:
        """Largest real part of the linear eigenvalues (1/s)."""
        return float(self.theory.real.max())

    @property
    def fd_max_re(self) -> float | None:
        """Largest real part of the FD eigenvalues (1/s)."""
        return None if self.fd is None else float(self.fd.real.max())

    @property
    def theory_stable(self) -> bool:
        """The linear theory says asymptotically stable."""
        return self.theory_max_re < 0.0

    @property
    def fd_agrees(self) -> bool | None:
        """The FD linearisation gives the theory's verdict (``None``: no FD result)."""
        s = _sign(self.fd_max_re)
        return None if s is None else s == self.theory_stable

    @property
    def fit_agrees(self) -> bool | None:
        """The fitted growth rate gives the theory's verdict (``None``: no fit)."""
        s = _sign(self.fit.max_re)
        return None if s is None else s == self.theory_stable

    @property
    def verdict(self) -> str:
        """``agree`` when theory, FD and fit give the same sign, else ``disagree``."""
        return "agree" if self.fd_agrees and self.fit_agrees else "disagree"

    def as_dict(self) -> dict:
        """JSON-ready dict; complex eigenvalues as ``[re, im]``."""

        def cl(z: np.ndarray | None) -> list[list[float]] | None:
            return None if z is None else [[float(x.real), float(x.imag)] for x in z]

        return {
            "speed": self.speed,
            "theory_eigenvalues": cl(self.theory),
            "theory_max_re": self.theory_max_re,
            "theory_stable": self.theory_stable,
            "fd_eigenvalues": cl(self.fd),
            "fd_speed": self.fd_speed,
            "fd_max_re": self.fd_max_re,
            "kick": self.kick,
            "status": self.status,
            "fall_time": self.fall_time,
            "max_roll": self.max_roll if math.isfinite(self.max_roll) else None,
            "fit": self.fit.as_dict(),
            "fitted_weave_re": self.fit.weave_re,
            "fitted_capsize_re": self.fit.capsize_re,
            "fitted_max_re": self.fit.max_re,
            "fd_agrees": self.fd_agrees,
            "fit_agrees": self.fit_agrees,
            "verdict": self.verdict,
            "error": self.error,
        }


def check_speed(
    sim: Simulator,
    speed: float,
    *,
    duration: float = 8.0,
    settings: FitSettings = CHECK_SETTINGS,
    record_rate: float = 500.0,
    fall_angle: float = 0.5,
) -> SpeedCheck:
    """Theory, FD linearisation and a kicked rollout of one bicycle at one speed.

    Parameters
    ----------
    sim : sim.rollout.Simulator
        The compiled bicycle (its data is overwritten).
    speed : float
        Forward speed (m/s).
    duration : float
        Simulated time of the rollout (s).
    settings : FitSettings
        Fit window and acceptance.
    record_rate : float
        Records per second (Hz).
    fall_angle : float
        Lean (rad) at which the rollout stops as ``fallen``; far beyond the fit's
        amplitude limit, so only the cost of unstable runs changes.

    Returns
    -------
    SpeedCheck
        A MuJoCo warning during the rollout or linearisation is reported in ``error``.
    """
    from sim.linearize import linearise
    from sim.rollout import SimulationError
    from sim.state import Perturbation

    p = sim.params
    theory = eigenvalues(p, float(speed))[0]
    kick = kick_for(p, float(speed), duration, settings.amplitude_limit)
    fd = fd_speed = None
    errors = []
    try:
        lin = linearise(sim, float(speed))
        fd, fd_speed = lin.eigenvalues, lin.speed
    except SimulationError as exc:
        errors.append(f"linearise: {exc}")
    try:
        r = sim.run(
            float(speed),
            duration,
            Perturbation.kick(kick),
            record_rate=record_rate,
            fall_angle=fall_angle,
        )
    except SimulationError as exc:
        errors.append(f"rollout: {exc}")
        modes = [FittedMode(n, z) for n, z in _named_modes(theory)]
        fit = GrowthFit("none", None, modes, refused="rollout failed")
        return SpeedCheck(
            float(speed),
            theory,
            fd,
            fd_speed,
            kick,
            "error",
            None,
            math.nan,
            fit,
            "; ".join(errors),
        )
    fit = _fit(r.t, r["roll"], r["steer"], theory, settings)
    return SpeedCheck(
        speed=float(speed),
        theory=theory,
        fd=fd,
        fd_speed=fd_speed,
        kick=kick,
        status=r.status,
        fall_time=r.fall_time,
        max_roll=float(np.max(np.abs(r["roll"]))),
        fit=fit,
        error="; ".join(errors) or None,
    )


@dataclass
class DesignCheck:
    """All speeds of one bicycle.

    Attributes
    ----------
    name : str
        Short name (a key of :data:`DESIGNS` or the bicycle's name).
    params : ParameterSet
    profile : str
        Simulation profile.
    stable_ranges : list of (float, float or None)
        Linear self-stable ranges (m/s); ``None``: no upper end.
    speeds : list of SpeedCheck
    inertia_warnings : list of str
        :class:`~linear.parameters.InertiaWarning` messages of loading the design.
    inertia_adjustments : list of dict
        Inertias the model builder changed for MuJoCo (:mod:`models.inertia`).
    refused : str or None
        Why MuJoCo refused the model (``None`` when it compiled).
    theory_curve : dict of str to ndarray
        ``speed`` (m/s) and ``max_re`` (1/s) of the theory on a fine grid, for plots.
    wall_time : float
        Seconds for the whole check.
    """

    name: str
    params: ParameterSet
    profile: str
    stable_ranges: list[tuple[float, float | None]]
    speeds: list[SpeedCheck]
    inertia_warnings: list[str] = field(default_factory=list)
    inertia_adjustments: list[dict] = field(default_factory=list)
    refused: str | None = None
    theory_curve: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    wall_time: float = 0.0

    @property
    def all_agree(self) -> bool:
        """Every speed agrees and MuJoCo accepted the model."""
        return self.refused is None and all(s.verdict == "agree" for s in self.speeds)

    def at(self, speed: float) -> SpeedCheck:
        """The check at ``speed`` (m/s)."""
        return next(s for s in self.speeds if abs(s.speed - speed) < 1e-9)

    def as_dict(self) -> dict:
        """JSON-ready dict (without the theory curve)."""
        return {
            "name": self.name,
            "bike": self.params.name,
            "source": self.params.source,
            "profile": self.profile,
            "stable_ranges": [list(r) for r in self.stable_ranges],
            "inertia_warnings": self.inertia_warnings,
            "inertia_adjustments": self.inertia_adjustments,
            "refused": self.refused,
            "all_agree": self.all_agree,
            "wall_time": self.wall_time,
            "speeds": [s.as_dict() for s in self.speeds],
        }


def check_design(
    p: ParameterSet,
    speeds: Sequence[float],
    *,
    name: str | None = None,
    profile: str = "fast",
    duration: float = 8.0,
    settings: FitSettings = CHECK_SETTINGS,
    inertia_warnings: Sequence[str] = (),
    curve: tuple[float, float] = (0.5, 12.0),
) -> DesignCheck:
    """Run :func:`check_speed` at each speed for one bicycle.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speeds : sequence of float
        Speeds (m/s).
    name : str, optional
        Short name; default ``p.name``.
    profile : str
        Simulation profile (:data:`models.profiles.PROFILES`).
    duration : float
        Simulated time per rollout (s).
    settings : FitSettings
        Fit window and acceptance.
    inertia_warnings : sequence of str
        Messages from :func:`load_design`, kept in the result.
    curve : (float, float)
        Speed range (m/s) of the theory curve.

    Returns
    -------
    DesignCheck
        With ``refused`` set (and no speeds) when MuJoCo cannot compile the model.
    """
    from models.inertia import InertiaAdjustedWarning
    from sim.rollout import Simulator

    t0 = time.perf_counter()
    grid = np.linspace(curve[0], curve[1], 461)
    base = DesignCheck(
        name=name or p.name,
        params=p,
        profile=profile,
        stable_ranges=summary(p).stable_ranges,
        speeds=[],
        inertia_warnings=list(inertia_warnings),
        theory_curve={"speed": grid, "max_re": max_real(p, grid)},
    )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InertiaAdjustedWarning)  # recorded below
            sim = Simulator(p, profile)
    except ValueError as exc:
        base.refused = str(exc)
        return base
    base.inertia_adjustments = [a.as_dict() for a in sim.built.adjustments]
    base.speeds = [check_speed(sim, v, duration=duration, settings=settings) for v in speeds]
    base.wall_time = time.perf_counter() - t0
    return base


# --------------------------------------------------------------------------------------
# Steer-torque response
# --------------------------------------------------------------------------------------


def steer_pulse(amplitude: float, width: float, start: float = 0.0) -> Callable[[float], float]:
    """A rectangular steer-torque pulse ``T_delta(t)`` (N m, Meijaard sign: steer right).

    Parameters
    ----------
    amplitude : float
        Torque during the pulse (N m).
    width : float
        Duration (s).
    start : float
        Start time (s).

    Returns
    -------
    callable
        ``T(t)``: ``amplitude`` for ``start <= t < start + width`` and zero otherwise;
        both edges are moved 1e-9 s earlier, so a zero-order hold sampled at a time
        step that divides them switches at the intended sample despite rounding.
    """
    if not (math.isfinite(width) and width > 0):
        raise ValueError(f"width: must be a positive number, got {width!r}")
    lo, hi = start - 1e-9, start + width - 1e-9

    def torque(t: float) -> float:
        return amplitude if lo <= t < hi else 0.0

    return torque


def linear_steer_response(
    p: ParameterSet, speed: float, torque: Callable[[float], float], t: np.ndarray
) -> dict[str, np.ndarray]:
    """Linear lean and steer under ``T_delta(t)`` from upright, by :mod:`linear.steady`.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speed : float
        Forward speed (m/s).
    torque : callable
        ``T_delta(t)`` (N m, Meijaard sign) of time (s).
    t : ndarray
        Uniformly spaced output times from 0 (s).

    Returns
    -------
    dict of str to ndarray
        ``t`` (s), ``roll`` phi and ``steer`` delta (rad, Meijaard signs).
    """
    t = np.asarray(t, dtype=float)
    r = steer_torque_response(p, float(speed), lambda s: -torque(s), float(t[-1]), n=t.size)
    return {"t": r.t, "roll": r.chi, "steer": -r.psi}


def zoh_steer_response(
    p: ParameterSet, speed: float, torque: Callable[[float], float], t: np.ndarray
) -> dict[str, np.ndarray]:
    """Exact state-space response to ``T_delta`` held constant over each sample interval.

    ``x_{k+1} = exp(A h) x_k + (int_0^h exp(A s) ds) B T(t_k)`` with ``A, B`` of
    :func:`linear.statespace.state_matrices`; exact for the piecewise-constant torque that
    the MuJoCo rollout applies when its control interval is the sample interval.

    Parameters
    ----------
    p : ParameterSet
    speed : float
        Forward speed (m/s).
    torque : callable
        ``T_delta(t)`` (N m) of time (s).
    t : ndarray
        Uniformly spaced times from 0 (s).

    Returns
    -------
    dict of str to ndarray
        ``t`` (s), ``roll``, ``steer`` (rad).
    """
    t = np.asarray(t, dtype=float)
    a, bu = state_matrices(p, float(speed))
    h = float(t[1] - t[0])
    aug = np.zeros((5, 5))
    aug[:4, :4], aug[:4, 4] = a * h, bu[:, 1] * h
    e = expm(aug)
    phi, gam = e[:4, :4], e[:4, 4]
    x = np.zeros((t.size, 4))
    for k in range(t.size - 1):
        x[k + 1] = phi @ x[k] + gam * torque(float(t[k]))
    return {"t": t, "roll": x[:, 0], "steer": x[:, 1]}


@dataclass
class SteerTorqueCheck:
    """A steer-torque pulse: linear response beside the MuJoCo rollout.

    Attributes
    ----------
    speed : float
        Forward speed (m/s).
    amplitude, width : float
        Pulse torque (N m) and duration (s).
    profile : str
    t : ndarray
        Times (s).
    torque : ndarray
        Torque applied by MuJoCo at each record (N m).
    linear, zoh, mujoco : dict of str to ndarray
        ``roll`` and ``steer`` (rad) of :func:`linear_steer_response`,
        :func:`zoh_steer_response` and the rollout.
    speed_change : float
        Change of the MuJoCo forward speed over the run (m/s).
    """

    speed: float
    amplitude: float
    width: float
    profile: str
    t: np.ndarray
    torque: np.ndarray
    linear: dict[str, np.ndarray]
    zoh: dict[str, np.ndarray]
    mujoco: dict[str, np.ndarray]
    speed_change: float

    def peak(self, channel: str) -> float:
        """Largest ``|linear response|`` of ``roll`` or ``steer`` (rad)."""
        return float(np.max(np.abs(self.linear[channel])))

    def relative_difference(self, channel: str, other: str = "mujoco") -> float:
        """Largest ``|other - linear|`` relative to the linear peak of a channel."""
        ref = self.linear[channel]
        return float(np.max(np.abs(getattr(self, other)[channel] - ref)) / self.peak(channel))

    def as_dict(self) -> dict:
        """JSON-ready summary (traces decimated to at most 500 samples)."""
        step = max(1, self.t.size // 500)
        out: dict[str, object] = {
            "speed": self.speed,
            "amplitude": self.amplitude,
            "width": self.width,
            "profile": self.profile,
            "speed_change": self.speed_change,
        }
        for ch in ("roll", "steer"):
            out[f"peak_{ch}"] = self.peak(ch)
            out[f"t_peak_{ch}"] = float(self.t[np.argmax(np.abs(self.linear[ch]))])
            out[f"max_rel_diff_{ch}"] = self.relative_difference(ch)
            out[f"zoh_rel_diff_{ch}"] = self.relative_difference(ch, "zoh")
        out["traces"] = {
            "t": self.t[::step].tolist(),
            **{f"linear_{c}": self.linear[c][::step].tolist() for c in ("roll", "steer")},
            **{f"mujoco_{c}": self.mujoco[c][::step].tolist() for c in ("roll", "steer")},
        }
        return out


def steer_torque_check(
    p: ParameterSet,
    speed: float = 5.0,
    *,
    amplitude: float = 0.1,
    width: float = 0.5,
    duration: float = 5.0,
    profile: str = "fast",
    record_rate: float = 1000.0,
) -> SteerTorqueCheck:
    """Drive the linear model and the MuJoCo rollout with the same steer-torque pulse.

    Parameters
    ----------
    p : ParameterSet
        The bicycle, rolling upright at ``speed`` from ``t = 0`` (no kick).
    speed : float
        Forward speed (m/s).
    amplitude, width : float
        Pulse torque (N m, steer right) and duration (s), starting at ``t = 0``.
    duration : float
        Simulated time (s).
    profile : str
        Simulation profile.
    record_rate : float
        Records and control updates per second (Hz); ``width`` should be a multiple
        of the interval so the zero-order hold reproduces the pulse exactly.

    Returns
    -------
    SteerTorqueCheck
    """
    from sim.rollout import Simulator

    torque = steer_pulse(amplitude, width)
    sim = Simulator(p, profile)
    r = sim.run(float(speed), duration, None, record_rate=record_rate, steer_torque=torque)
    t = r.t
    return SteerTorqueCheck(
        speed=float(speed),
        amplitude=float(amplitude),
        width=float(width),
        profile=profile,
        t=t,
        torque=r["steer_torque"],
        linear=linear_steer_response(p, speed, torque, t),
        zoh=zoh_steer_response(p, speed, torque, t),
        mujoco={"roll": r["roll"], "steer": r["steer"]},
        speed_change=float(r["speed"][-1] - r["speed"][0]),
    )


# --------------------------------------------------------------------------------------
# Plots
# --------------------------------------------------------------------------------------

_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:purple")


def plot_max_re(
    checks: Sequence[DesignCheck], ax: Axes | None = None, title: str | None = None
) -> Axes:
    """Largest real part against speed: theory lines, FD and fitted markers.

    Parameters
    ----------
    checks : sequence of DesignCheck
        One or more bicycles (one colour each).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure's when ``None``.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(8, 5)).add_subplot()
    for c, colour in zip(checks, _COLOURS, strict=False):
        curve = c.theory_curve
        ax.plot(curve["speed"], curve["max_re"], "-", color=colour, lw=1.5, label=f"{c.name}")
        v = [s.speed for s in c.speeds]
        fd = [np.nan if s.fd_max_re is None else s.fd_max_re for s in c.speeds]
        fit = [np.nan if s.fit.max_re is None else s.fit.max_re for s in c.speeds]
        ax.plot(v, fd, "x", color=colour, ms=9, mew=1.8)
        ax.plot(v, fit, "o", mfc="none", mec=colour, ms=11, mew=1.5)
        for lo, hi in c.stable_ranges:
            ax.axvspan(lo, hi if hi is not None else curve["speed"][-1], color=colour, alpha=0.06)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.plot([], [], "kx", ms=9, mew=1.8, label="MuJoCo FD linearisation")
    ax.plot([], [], "ko", mfc="none", ms=11, mew=1.5, label="fitted to MuJoCo rollout")
    ax.set_xlabel("speed v (m/s)")
    ax.set_ylabel("largest Re(s) (1/s)")
    ax.set_title(title or "max Re: theory (lines), MuJoCo (markers); shaded = linear stable range")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def plot_steer_torque(check: SteerTorqueCheck, ax: Axes | None = None) -> Axes:
    """Roll and steer under the pulse: linear (dashed) and MuJoCo (solid), in mrad.

    Parameters
    ----------
    check : SteerTorqueCheck
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure's when ``None``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(8, 4.5)).add_subplot()
    for ch, colour in (("roll", "k"), ("steer", "tab:orange")):
        ax.plot(
            check.t,
            1e3 * check.mujoco[ch],
            "-",
            color=colour,
            lw=2.2,
            alpha=0.6,
            label=f"{ch} MuJoCo ({check.profile})",
        )
        ax.plot(
            check.t,
            1e3 * check.linear[ch],
            "--",
            color=colour,
            lw=1.2,
            label=f"{ch} linear (max diff {100 * check.relative_difference(ch):.2f} % of peak)",
        )
    ax.axvspan(
        0.0, check.width, color="tab:grey", alpha=0.15, label=f"T_delta = {check.amplitude:g} N m"
    )
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("angle (mrad)")
    ax.set_title(
        f"{check.amplitude:g} N m steer-torque pulse for {check.width:g} s at {check.speed:g} m/s"
    )
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def plot_steer_torque_difference(check: SteerTorqueCheck, ax: Axes | None = None) -> Axes:
    """MuJoCo minus linear response of roll and steer under the pulse (mrad).

    Parameters
    ----------
    check : SteerTorqueCheck
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure's when ``None``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(8, 3)).add_subplot()
    for ch, colour in (("roll", "k"), ("steer", "tab:orange")):
        diff = check.mujoco[ch] - check.linear[ch]
        ax.plot(check.t, 1e3 * diff, "-", color=colour, lw=1.0, label=f"{ch}: MuJoCo - linear")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("difference (mrad)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


# --------------------------------------------------------------------------------------
# The documented run
# --------------------------------------------------------------------------------------


def run_all(profile: str = "accurate", progress: bool = True) -> dict:
    """All checks of ``docs/design.md``: the widened pair, the special designs, the pulse.

    Parameters
    ----------
    profile : str
        Simulation profile.
    progress : bool
        Print one line per design.

    Returns
    -------
    dict
        ``checks`` (name to :class:`DesignCheck`) and ``steer_torque``
        (:class:`SteerTorqueCheck`).
    """
    plan = {name: (WIDENED_SPEEDS, 8.0) for name in ("benchmark", "benchmark_widened")}
    plan.update({name: (v, 12.0) for name, v in SPECIAL_SPEEDS.items()})
    checks = {}
    for name, (speeds, duration) in plan.items():
        p, notes = load_design(DESIGNS[name])
        checks[name] = check_design(
            p, speeds, name=name, profile=profile, duration=duration, inertia_warnings=notes
        )
        if progress:
            print(f"{name}: {checks[name].wall_time:.1f} s, all agree: {checks[name].all_agree}")
    bench, _ = load_design("benchmark")
    return {"checks": checks, "steer_torque": steer_torque_check(bench, profile=profile)}


def _fmt(x: float | None, digits: int = 4) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def markdown_table(check: DesignCheck) -> str:
    """The table of ``docs/design.md`` for one bicycle (speed, max Re, verdict)."""
    rows = [
        "| v (m/s) | theory max Re | FD max Re | fitted weave Re | fitted capsize Re | "
        "rollout | verdict |",
        "|---|---|---|---|---|---|---|",
    ]
    for s in check.speeds:
        status = s.status if s.fall_time is None else f"fell at {s.fall_time:.2f} s"
        rows.append(
            f"| {s.speed:g} | {_fmt(s.theory_max_re)} | {_fmt(s.fd_max_re)} | "
            f"{_fmt(s.fit.weave_re)} | {_fmt(s.fit.capsize_re)} | {status} | {s.verdict} |"
        )
    return "\n".join(rows)


def main(argv: Sequence[str] | None = None) -> int:
    """Write ``mujoco_check.json`` and the figures (``python -m compare.design_check``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="accurate")
    ap.add_argument("--out", type=Path, default=DESIGN_DIR)
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t0 = time.perf_counter()
    res = run_all(args.profile)
    checks, st = res["checks"], res["steer_torque"]
    args.out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(8, 5))
    plot_max_re([checks["benchmark"], checks["benchmark_widened"]], ax=ax)
    ax.set_yscale("symlog", linthresh=0.1)
    ax.set_xlim(0.5, 10.0)
    fig.tight_layout()
    fig.savefig(args.out / "mujoco_widened.png", dpi=120)
    fig, ax = plt.subplots(figsize=(8, 5))
    plot_max_re(
        [checks["gyro_free_stable"], checks["negative_trail_stable"]],
        ax=ax,
        title="special designs: max Re, theory (lines) and MuJoCo (markers)",
    )
    ax.set_yscale("symlog", linthresh=0.1)
    fig.tight_layout()
    fig.savefig(args.out / "mujoco_special.png", dpi=120)
    fig, (ax, ax_d) = plt.subplots(
        2, 1, figsize=(8, 6.5), sharex=True, gridspec_kw={"height_ratios": [2.2, 1]}
    )
    plot_steer_torque(st, ax=ax)
    plot_steer_torque_difference(st, ax=ax_d)
    ax.set_xlabel("")
    fig.tight_layout()
    fig.savefig(args.out / "mujoco_steer_torque.png", dpi=120)
    plt.close("all")
    record = {
        "generated_by": "python -m compare.design_check",
        "profile": args.profile,
        "settings": asdict(CHECK_SETTINGS),
        "wall_time": time.perf_counter() - t0,
        "designs": {k: c.as_dict() for k, c in checks.items()},
        "steer_torque": st.as_dict(),
    }
    (args.out / "mujoco_check.json").write_text(json.dumps(record, indent=1, allow_nan=False))
    for name, c in checks.items():
        print(f"\n{name} {c.stable_ranges}\n{markdown_table(c)}")
    for ch in ("roll", "steer"):
        print(
            f"{ch}: peak {st.peak(ch):.4g} rad, max diff {st.relative_difference(ch):.3%}, "
            f"zoh {st.relative_difference(ch, 'zoh'):.2e}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
