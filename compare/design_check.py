"""MuJoCo checks of optimised and special designs, and of a forced linear response.

Three checks of the design toolkit (:mod:`design.optimise`, :mod:`design.steady`) against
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
    :func:`design.steady.steer_torque_response` (the report's signs converted to
    Meijaard's: ``phi = chi``, ``delta = -psi``, ``T_delta = -M_psi``), cross-checked
    by the exact zero-order-hold solution of the state-space form
    (:func:`linear.statespace.state_matrices`), beside the MuJoCo rollout driven by the
    same torque.

Every function computes only; the plots are in :mod:`whipple.pictures.design_plots`.
``whipple design mujoco-check`` writes ``docs/design/mujoco_check.json`` and the
figures ``docs/design/mujoco_widened.png``, ``mujoco_special.png`` and
``mujoco_steer_torque.png``.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from whipple.design.loading import load
from whipple.design.special import design_path
from whipple.jsonsafe import finite_or_none
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import InertiaWarning, ParameterSet
from whipple.linear.stability import summary
from whipple.models.profiles import DEFAULT_PROFILE, VERDICT_PROFILE

from .growth import CHECK_SETTINGS, FittedMode, GrowthFit, fit_rollout, max_real, named_modes
from .modal import FitSettings
from .pipeline import kick_for
from .steer_torque import steer_torque_check

if TYPE_CHECKING:
    from whipple.sim.rollout import Simulator

__all__ = [
    "DESIGN_DIR",
    "DESIGNS",
    "WIDENED_SPEEDS",
    "SPECIAL_SPEEDS",
    "load_design",
    "SpeedCheck",
    "check_speed",
    "DesignCheck",
    "check_design",
    "run_all",
    "markdown_table",
]

DESIGN_DIR = Path(__file__).resolve().parents[1] / "docs" / "design"

#: The checked bicycles: short name to a source of :func:`whipple.design.loading.load`. The
#: designs are the packaged files ``linear/data/designs/NAME.toml``
#: (:func:`design.special.design_path`, through importlib.resources), so the table holds
#: in an installed wheel as in the source tree.
DESIGNS: dict[str, str] = {
    "benchmark": "benchmark",
    **{
        name: str(design_path(name))
        for name in ("benchmark_widened", "gyro_free_stable", "negative_trail_stable")
    },
}


#: Speeds (m/s) of the benchmark / widened-design check.
WIDENED_SPEEDS: tuple[float, ...] = (1.5, 2.5, 3.0, 3.5, 4.5, 5.5, 7.0, 9.0)

#: Speeds (m/s) of the special designs, inside and outside their stable ranges.
SPECIAL_SPEEDS: dict[str, tuple[float, ...]] = {
    "gyro_free_stable": (3.0, 5.0, 7.0, 9.0, 12.0),
    "negative_trail_stable": (2.5, 4.0, 5.5, 7.0, 9.0),
}


def load_design(source: str | Path) -> tuple[ParameterSet, list[str]]:
    """Load a bicycle, recording any :class:`~linear.parameters.InertiaWarning`.

    Parameters
    ----------
    source : str or Path
        Built-in name or file (see :func:`whipple.design.loading.load`).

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
            "max_roll": finite_or_none(self.max_roll),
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
    from whipple.sim.linearize import linearise
    from whipple.sim.rollout import SimulationError
    from whipple.sim.state import Perturbation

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
        modes = [FittedMode(n, z) for n, z in named_modes(theory)]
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
    fit = fit_rollout(r.t, r["roll"], r["steer"], theory, settings)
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
        """The check at ``speed`` (m/s).

        Parameters
        ----------
        speed : float
            One of the checked speeds (m/s).
        """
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
    profile: str = DEFAULT_PROFILE,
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
    from whipple.models.inertia import InertiaAdjustedWarning
    from whipple.sim.rollout import Simulator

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


def run_all(profile: str = VERDICT_PROFILE, progress: bool = True) -> dict:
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
    """The table of ``docs/design.md`` for one bicycle (speed, max Re, verdict).

    Parameters
    ----------
    check : DesignCheck
        The bicycle's check.
    """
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
