"""Iteration to a more stable design (Papadopoulos 1987, section IV, program (c)).

The report's program changes each input in turn, notes how the stable range widens or
narrows, and steps to a slightly altered, more stable design. Here the changes per unit
change come exactly from :mod:`linear.sensitivity` and the step is taken by SciPy's
bounded quasi-Newton method (L-BFGS-B) on scaled variables, every iterate recorded.
Every trial design is validated by :func:`linear.parameters.from_mapping` (positive
masses, valid inertias); one that fails, or that is nowhere stable, gets a penalty.

Objectives
    ``widen``: maximise ``min(v_high, v_cap) - v_low`` (m/s) of the lowest stable
    interval (``v_cap`` caps an interval with no upper end or a very high one).
    ``lower-weave``: minimise ``v_low`` while keeping at least ``min_width`` m/s of stable
    speeds (quadratic penalty below it).

:func:`search_self_stable` looks for self-stable designs where the report says they
exist but are hard to find (no gyroscopic effect; negative trail): it minimises the
smallest, over a grid of speeds, of the largest real part of the eigenvalues.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from .eigen import eigenvalues
from .parameters import InertiaWarning, ParameterError, ParameterSet, from_mapping
from .sensitivity import Ends, end_gradients

__all__ = [
    "OBJECTIVES",
    "DEFAULT_BOUNDS",
    "Step",
    "OptimisationResult",
    "optimise",
    "search_self_stable",
]

OBJECTIVES = ("widen", "lower-weave")

#: Default design variables and bounds (SI): wheelbase, trail, steer tilt and the mass
#: centres of the rear and front frames -- geometry a builder can change without
#: touching the inertias -- within ranges found on ordinary bicycles (rear-frame mass
#: centre, i.e. the rider, 0.8-1.1 m high; head angle 64-84 deg; trail 0-150 mm).
DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "w": (0.9, 1.2),
    "c": (0.0, 0.15),
    "lambda": (0.1, 0.45),
    "xB": (0.2, 0.5),
    "zB": (-1.1, -0.8),
    "xH": (0.8, 1.0),
    "zH": (-0.9, -0.6),
}

_PENALTY = 1e3


@dataclass(frozen=True)
class Step:
    """One recorded iterate.

    Attributes
    ----------
    iteration : int
        0 for the start.
    values : dict of str to float
        The design variables (SI).
    low, high : float
        Stable range (m/s), NaN when nowhere stable.
    low_test, high_test : str or None
        Limiting tests.
    objective : float
        Objective value (m/s; minimised).
    """

    iteration: int
    values: dict[str, float]
    low: float
    high: float
    low_test: str | None
    high_test: str | None
    objective: float


@dataclass(frozen=True)
class OptimisationResult:
    """Result of :func:`optimise`.

    Attributes
    ----------
    best : ParameterSet
        The final (validated) design.
    steps : list of Step
        Every iterate, the start first.
    objective : str
    message : str
        SciPy's termination message.
    """

    best: ParameterSet
    steps: list[Step] = field(default_factory=list)
    objective: str = "widen"
    message: str = ""


def _check_bounds(p: ParameterSet, bounds: dict[str, tuple[float, float]]) -> None:
    for k, (lo, hi) in bounds.items():
        if k not in p.values:
            raise ValueError(f"variables: unknown parameter {k!r}")
        if not lo < hi:
            raise ValueError(f"bounds: lower bound of {k!r} must be below the upper")
        if not lo <= p[k] <= hi:
            raise ValueError(f"bounds: start value {k} = {p[k]!r} lies outside [{lo}, {hi}]")


def _objective(
    ends: Ends, d_lo: np.ndarray, d_hi: np.ndarray, kind: str, vcap: float, min_width: float
) -> tuple[float, np.ndarray]:
    if not np.isfinite(ends.low):
        return _PENALTY, np.zeros_like(d_lo)
    hi_capped = min(ends.high, vcap)
    g_hi = np.nan_to_num(d_hi) if ends.high < vcap else np.zeros_like(d_lo)
    if kind == "widen":
        return -(hi_capped - ends.low), -(g_hi - d_lo)
    short = min_width - (hi_capped - ends.low)
    if short > 0:
        return ends.low + 200.0 * short**2, d_lo - 400.0 * short * (g_hi - d_lo)
    return ends.low, d_lo.copy()


def optimise(
    p: ParameterSet,
    objective: str = "widen",
    steps: int = 30,
    bounds: dict[str, tuple[float, float]] | None = None,
    vcap: float = 10.0,
    min_width: float = 0.5,
) -> OptimisationResult:
    """Iterate to a more stable design under physical constraints.

    Parameters
    ----------
    p : ParameterSet
        Starting design (must have a stable range).
    objective : {'widen', 'lower-weave'}
        See the module docstring.
    steps : int
        Maximum number of L-BFGS-B iterations (>= 1).
    bounds : dict of str to (float, float), optional
        Design variables and their bounds (SI); default :data:`DEFAULT_BOUNDS`.
    vcap : float
        Cap on the upper end for ``widen`` (m/s).
    min_width : float
        Smallest stable width kept by ``lower-weave`` (m/s).

    Returns
    -------
    OptimisationResult

    Raises
    ------
    ValueError
        ``objective: ...``, ``steps: ...``, ``bounds: ...`` or ``bike: ...`` (no stable
        range to start from).
    """
    if objective not in OBJECTIVES:
        raise ValueError(f"objective: must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ValueError(f"steps: must be a positive integer, got {steps!r}")
    if not vcap > 0:
        raise ValueError(f"vcap: must be positive, got {vcap!r}")
    bounds = dict(bounds or DEFAULT_BOUNDS)
    _check_bounds(p, bounds)
    names = tuple(bounds)
    lo = np.array([bounds[k][0] for k in names])
    span = np.array([bounds[k][1] - bounds[k][0] for k in names])
    base = p.as_dict()
    start_ends, _, _ = end_gradients(base, names)
    if not np.isfinite(start_ends.low):
        raise ValueError(f"bike: {p.name} is nowhere self-stable; nothing to widen")

    def values_of(x: np.ndarray) -> dict[str, float]:
        out = dict(base)
        out.update({k: float(v) for k, v in zip(names, lo + span * x, strict=True)})
        return out

    def valid(vals: dict[str, float]) -> bool:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", InertiaWarning)
                from_mapping(vals)
        except ParameterError:
            return False
        return True

    def fun(x: np.ndarray) -> tuple[float, np.ndarray]:
        vals = values_of(x)
        if not valid(vals):
            return _PENALTY, np.zeros_like(x)
        ends, d_lo, d_hi = end_gradients(vals, names)
        f, g = _objective(ends, d_lo, d_hi, objective, vcap, min_width)
        return float(f), g * span

    history: list[Step] = []

    def record(x: np.ndarray) -> None:
        vals = values_of(x)
        ends, d_lo, d_hi = end_gradients(vals, names)
        f, _ = _objective(ends, d_lo, d_hi, objective, vcap, min_width)
        history.append(
            Step(
                len(history),
                {k: vals[k] for k in names},
                ends.low,
                ends.high,
                ends.low_test,
                ends.high_test,
                float(f),
            )
        )

    x0 = (np.array([base[k] for k in names]) - lo) / span
    record(x0)
    res = minimize(
        fun,
        x0,
        jac=True,
        method="L-BFGS-B",
        bounds=[(0.0, 1.0)] * len(names),
        callback=lambda xk: record(np.asarray(xk)),
        options={"maxiter": steps, "ftol": 1e-12, "gtol": 1e-9},
    )
    best_x = np.asarray(res.x)
    best = min(history, key=lambda s: s.objective)
    if best.objective < fun(best_x)[0]:
        best_x = (np.array([best.values[k] for k in names]) - lo) / span
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        final = from_mapping(
            values_of(best_x),
            name=f"{p.name}-{objective}",
            source=f"linear.optimise ({objective}, {len(history) - 1} steps) from {p.name}",
        )
    return OptimisationResult(best=final, steps=history, objective=objective, message=res.message)


def _margin(vals: dict[str, float], speeds: np.ndarray) -> float:
    """Smallest over ``speeds`` of the largest real part of the eigenvalues (1/s)."""
    lam = eigenvalues(vals, speeds)
    return float(np.min(np.max(lam.real, axis=-1)))


def search_self_stable(
    p: ParameterSet,
    bounds: dict[str, tuple[float, float]],
    speeds: np.ndarray | None = None,
    maxiter: int = 400,
    seed: int = 0,
    starts: int = 3,
) -> tuple[ParameterSet, float]:
    """Search the bounded variables for a design that is self-stable at some speed.

    Minimises ``min_v max Re(eigenvalues)`` over a speed grid by Nelder-Mead on scaled,
    clipped variables from the start and from ``starts - 1`` random points; invalid
    designs are penalised.

    Parameters
    ----------
    p : ParameterSet
        Fixed parameters (e.g. the benchmark with its wheels' spin inertias made tiny).
    bounds : dict of str to (float, float)
        Variables and bounds (SI).
    speeds : ndarray, optional
        Speed grid (m/s); default 0.5 to 10 m/s in 40 steps.
    maxiter : int
        Iterations per start.
    seed : int
        Seed of the random starts.
    starts : int
        Number of starts.

    Returns
    -------
    best : ParameterSet
    margin : float
        Its ``min_v max Re(eigenvalues)`` (1/s); negative means self-stable somewhere.
    """
    speeds = np.linspace(0.5, 10.0, 40) if speeds is None else np.asarray(speeds, dtype=float)
    _check_bounds(p, bounds)
    names = tuple(bounds)
    lo = np.array([bounds[k][0] for k in names])
    span = np.array([bounds[k][1] - bounds[k][0] for k in names])
    base = p.as_dict()

    def vals_of(x: np.ndarray) -> dict[str, float]:
        out = dict(base)
        out.update({k: float(v) for k, v in zip(names, lo + span * np.clip(x, 0, 1), strict=True)})
        return out

    def fun(x: np.ndarray) -> float:
        vals = vals_of(x)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", InertiaWarning)
                from_mapping(vals)
        except ParameterError:
            return 10.0
        return _margin(vals, speeds) + 10.0 * float(np.sum(np.clip(np.abs(x - 0.5) - 0.5, 0, None)))

    rng = np.random.default_rng(seed)
    x_starts = [(np.array([base[k] for k in names]) - lo) / span]
    x_starts += [rng.uniform(0, 1, len(names)) for _ in range(starts - 1)]
    best_x, best_f = x_starts[0], np.inf
    for x0 in x_starts:
        res = minimize(fun, x0, method="Nelder-Mead", options={"maxiter": maxiter, "xatol": 1e-6})
        if res.fun < best_f:
            best_x, best_f = np.clip(res.x, 0, 1), float(res.fun)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        best = from_mapping(vals_of(best_x), name=f"{p.name}-search", source="search_self_stable")
    return best, best_f
