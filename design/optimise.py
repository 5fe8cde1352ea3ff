"""Iteration to a more stable design (Papadopoulos 1987, section IV, program (c)).

The report's program changes each input in turn, notes how the stable range widens or
narrows, and steps to a slightly altered, more stable design -- "starting with an
initial file at the F1 level or the F2 level". Here the input may be at any of the
three levels of :mod:`design.parameterisation` (25 benchmark parameters, the 17
per-assembly parameters, an F1 physical design) and the design variables are named in
that level. The changes per unit change come from :mod:`design.sensitivity` (exact
benchmark gradients times the Jacobian of the level's conversion) and the step is taken
by SciPy's bounded quasi-Newton method (L-BFGS-B) on variables scaled to [0, 1], every
iterate recorded. Every trial design is validated by the level's conversion (positive
masses, valid inertias, a buildable F1 design); one that fails, or that is nowhere
stable (or lacks the range optimised), gets a penalty of ``1000 + 10 |f_0|`` (``f_0``
the start's objective), so that it lies above the start even when the start's objective
is large (a range beyond ``v_cap``, e.g. at 1.4e6 m/s); and whatever the penalty, a
design with a stable range always beats one without: the result is the best step *that
has the range*, so when the start has one the result has one too.

Objectives (:data:`OBJECTIVES`; the value minimised, in the unit given)
    ``widen``: ``-(min(v_high, v_cap) - v_low)`` (m/s): widen the lowest stable interval
    (``v_cap`` caps an interval with no upper end or a very high one).
    ``lower-weave``: ``v_low`` (m/s), plus ``200 (w_min - width)^2`` when the width falls
    below ``min_width``.
    ``raise-capsize``: ``-min(v_high, v_cap)`` (m/s), with the same width penalty.
    ``cover``: ``max(0, v_low - t_low)^2 + max(0, t_high - v_high)^2`` (m^2/s^2): make
    the target speeds ``[t_low, t_high]`` stable; zero when they are.

Default variables and bounds (:data:`DEFAULT_BOUNDS`, per level; only those present in
the input are used): the geometry and the two mass centres, within ranges found on
ordinary bicycles (docs/design.md, docs/design_iteration.md).

:func:`search_self_stable` looks for self-stable designs where the report says they
exist but are hard to find (no gyroscopic effect; negative trail): it minimises the
smallest, over a grid of speeds, of the largest real part of the eigenvalues.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

from whipple.errors import InputError
from whipple.jsonsafe import finite_or_none
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import (
    PARAMETER_NAMES,
    InertiaWarning,
    ParameterError,
    ParameterSet,
    from_mapping,
    read_toml,
)
from whipple.linear.stability import PHYSICAL_SPEED_LIMIT

from .objectives import OBJECTIVES
from .parameterisation import Level, benchmark_level
from .sensitivity import (
    Ends,
    chosen_ranges,
    coincident_tests,
    end_gradients,
    range_ends,
)

__all__ = [
    "OBJECTIVES",
    "DEFAULT_BOUNDS",
    "LEVEL_DEFAULT_BOUNDS",
    "RELATIVE_DEFAULT",
    "Step",
    "OptimisationResult",
    "optimise",
    "parse_vary",
    "parse_range",
    "resolve_bounds",
    "load_config",
    "search_self_stable",
]

#: Default design variables and bounds (SI) of the 25-parameter level: wheelbase, trail,
#: steer tilt and the mass centres of the rear and front frames -- geometry a builder
#: can change without touching the inertias -- within ranges found on ordinary bicycles
#: (rear-frame mass centre, i.e. the rider, 0.8-1.1 m high; head angle 64-84 deg; trail
#: 0-150 mm).
DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "w": (0.9, 1.2),
    "c": (0.0, 0.15),
    "lambda": (0.1, 0.45),
    "xB": (0.2, 0.5),
    "zB": (-1.1, -0.8),
    "xH": (0.8, 1.0),
    "zH": (-0.9, -0.6),
}

#: Default variables and bounds of each level (units of the level: m, rad; F1 angles in
#: deg). The 17: steer-axis distances ``c_r``, ``c_f`` (mechanical trail), tilt and the
#: rear assembly's mass centre; not the front mass centre ``l_f, h_f``: with the front
#: inertias ``F`` held, moving it a few cm leaves no valid front frame once the wheel is
#: taken out (the benchmark's frame H is near its triangle inequality). F1: wheelbase,
#: head angle, fork offset, the fork's mass centre and the rider's hip.
LEVEL_DEFAULT_BOUNDS: dict[str, dict[str, tuple[float, float]]] = {
    "benchmark": DEFAULT_BOUNDS,
    "assemblies17": {
        "c_r": (0.85, 1.25),
        "c_f": (0.0, 0.14),
        "lambda": (0.1, 0.45),
        "l_r": (0.2, 0.5),
        "h_r": (0.8, 1.1),
    },
    "design": {
        "frame.wheelbase": (0.9, 1.2),
        "frame.head_angle": (64.0, 84.0),
        "frame.fork_offset": (0.0, 0.08),
        "fork.cm.x": (0.8, 1.1),
        "fork.cm.h": (0.6, 0.9),
        "rider.hip.x": (0.1, 0.45),
        "rider.hip.h": (0.85, 1.1),
    },
}

#: Half-width of the bounds of a variable given without bounds and without a default,
#: as a fraction of its value: ``[v - 0.1 |v|, v + 0.1 |v|]``.
RELATIVE_DEFAULT = 0.1

_PENALTY = 1e3
_WIDTH_WEIGHT = 200.0


@dataclass(frozen=True)
class Step:
    """One recorded iterate.

    Attributes
    ----------
    iteration : int
        0 for the start.
    values : dict of str to float
        The design variables (units of their level).
    low, high : float
        Stable range (m/s), NaN when nowhere stable, ``inf`` without upper end.
    low_test, high_test : str or None
        Limiting tests.
    objective : float
        Objective value (minimised; unit in :data:`OBJECTIVES`).
    method : str
        ``L-BFGS-B``, or ``Nelder-Mead`` for the fallback after an abnormal end.
    """

    iteration: int
    values: dict[str, float]
    low: float
    high: float
    low_test: str | None
    high_test: str | None
    objective: float
    method: str = "L-BFGS-B"


@dataclass(frozen=True)
class OptimisationResult:
    """Result of :func:`optimise`.

    Attributes
    ----------
    best : ParameterSet
        The final (validated) design as benchmark parameters.
    steps : list of Step
        Every iterate, the start first.
    objective : str
    message : str
        What ended the search: SciPy's full L-BFGS-B message with its status and
        counts, explained in words where it ended abnormally, and what the Nelder-Mead
        fallback gave.
    level : Level or None
        The final design at the input's level (write it with :meth:`Level.to_toml`).
    bounds : dict of str to (float, float)
        The variables and their bounds (units of the level).
    on_bound : dict of str to str
        Variables that ended on a bound (within 1e-6 of their range): ``"lower"`` or
        ``"upper"``.
    start_level : Level or None
        The starting design.
    scipy_message : str
        SciPy's message, verbatim.
    scipy_status : int
        SciPy's status (0 converged, 1 iteration limit, 2 abnormal).
    fallback : dict
        The Nelder-Mead fallback (``used``, ``improvement`` of the objective,
        ``evaluations``), ``used`` false when L-BFGS-B ended normally.
    range_index : int
        The stable interval optimised, lowest first (0-based), in every trial design.
    ranges : list of Ends
        Every stable interval of the starting design (m/s).
    kinks : dict of str to tuple of str
        Tests vanishing together at the final range's ``low``/``high`` end (one-sided
        derivatives there), when more than one does.
    """

    best: ParameterSet
    steps: list[Step] = field(default_factory=list)
    objective: str = "widen"
    message: str = ""
    level: Level | None = None
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    on_bound: dict[str, str] = field(default_factory=dict)
    start_level: Level | None = None
    scipy_message: str = ""
    scipy_status: int = 0
    fallback: dict = field(default_factory=dict)
    range_index: int = 0
    ranges: list[Ends] = field(default_factory=list)
    kinks: dict[str, tuple[str, ...]] = field(default_factory=dict)

    @property
    def beyond_physical_limit(self) -> bool:
        """Whether an end of the start or final range exceeds ``PHYSICAL_SPEED_LIMIT``."""
        return any(
            math.isfinite(x) and x > PHYSICAL_SPEED_LIMIT
            for s in (self.steps[0], self.final)
            for x in (s.low, s.high)
        )

    @property
    def final(self) -> Step:
        """The step returned: lowest objective among those with a stable range.

        Lexicographic: a step with the range beats one without whatever the objectives
        (the start has one, so the final step does).
        """
        return _best(self.steps)

    def as_dict(self, min_width: float | None = None, vcap: float | None = None) -> dict:
        """JSON-ready summary (no NaN or inf: ``null`` for no upper end).

        Parameters
        ----------
        min_width : float, optional
            The smallest stable width kept (m/s), recorded in ``settings``.
        vcap : float, optional
            The cap on the upper end (m/s), recorded in ``settings``.
        """
        lv = self.level
        start, final = self.steps[0], self.final

        def rng(s: Step) -> dict:
            return {
                "low": finite_or_none(s.low),
                "high": finite_or_none(s.high),
                "width": finite_or_none(s.high - s.low),
                "low_test": s.low_test,
                "high_test": s.high_test,
                "objective": finite_or_none(s.objective),
                "beyond_physical_limit": any(
                    math.isfinite(x) and x > PHYSICAL_SPEED_LIMIT for x in (s.low, s.high)
                ),
            }

        def ends(i: int, e: Ends) -> dict:
            return {
                "index": i,
                "number": i + 1,
                "low": finite_or_none(e.low),
                "high": finite_or_none(e.high),
                "low_test": e.low_test,
                "high_test": e.high_test,
            }

        return {
            "bike": self.start_level.name if self.start_level else self.best.name,
            "level": lv.kind if lv else "benchmark",
            "objective": self.objective,
            "objective_description": OBJECTIVES[self.objective],
            "settings": {"min_width": min_width, "vcap": vcap},
            "message": self.message,
            "scipy_message": self.scipy_message,
            "scipy_status": self.scipy_status,
            "fallback": self.fallback,
            "range_used": {"index": self.range_index, "number": self.range_index + 1},
            "start_ranges": [ends(i, e) for i, e in enumerate(self.ranges)],
            "other_ranges": [
                ends(i, e) for i, e in enumerate(self.ranges) if i != self.range_index
            ],
            "physical_speed_limit": PHYSICAL_SPEED_LIMIT,
            "beyond_physical_limit": self.beyond_physical_limit,
            "kinks": {k: list(v) for k, v in self.kinks.items()},
            "start": rng(start),
            "final": rng(final),
            "variables": {
                k: {
                    "unit": lv.units[k] if lv else "",
                    "start": start.values[k],
                    "final": final.values[k],
                    "lower": lo,
                    "upper": hi,
                    "on_bound": self.on_bound.get(k),
                }
                for k, (lo, hi) in self.bounds.items()
            },
            "on_bound": sorted(self.on_bound),
            "steps": [
                {"iteration": s.iteration, "method": s.method, **rng(s), "values": s.values}
                for s in self.steps
            ],
        }


def _best(steps: Sequence[Step]) -> Step:
    """Lowest objective, a step with a stable range (finite ``low``) before any without."""
    return min(steps, key=lambda s: (not math.isfinite(s.low), s.objective))


# ------------------------------------------------------------------ variables and bounds


def parse_range(text: str, option: str, what: str = "LO:HI") -> tuple[float, float]:
    """``"LO:HI"`` as two finite floats with ``LO < HI``.

    Parameters
    ----------
    text : str
        The text, ``LO:HI``.
    option : str
        The option, for messages.
    what : str
        What the text must be, for messages.

    Raises
    ------
    ValueError
        ``"<option>: ..."`` naming the text.
    """
    lo_s, sep, hi_s = text.partition(":")
    try:
        if not sep:
            raise ValueError
        lo, hi = float(lo_s), float(hi_s)
    except ValueError:
        raise InputError(f"{option}: {text!r} must be {what} (two numbers)") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise InputError(f"{option}: {text!r}: bounds must be finite")
    if not lo < hi:
        raise InputError(f"{option}: {text!r}: LO {lo!r} must be below HI {hi!r}")
    return lo, hi


def parse_vary(
    specs: Sequence[str], option: str = "--vary"
) -> dict[str, tuple[float, float] | None]:
    """Parse ``NAME`` or ``NAME=LO:HI`` items (``None``: default bounds).

    Parameters
    ----------
    specs : sequence of str
        The items.
    option : str
        The option, for messages.

    Raises
    ------
    ValueError
        ``"<option>: ..."`` naming the item: no name, bad bounds, ``LO >= HI``, a name
        given twice.
    """
    out: dict[str, tuple[float, float] | None] = {}
    for spec in specs:
        name, sep, rng = spec.partition("=")
        name = name.strip()
        if not name:
            raise InputError(f"{option}: {spec!r} must be NAME or NAME=LO:HI")
        if name in out:
            raise InputError(f"{option}: variable {name!r} given twice")
        out[name] = parse_range(rng, f"{option}: variable {name!r}") if sep else None
    return out


def resolve_bounds(
    level: Level,
    vary: Mapping[str, tuple[float, float] | None] | None = None,
    option: str = "bounds",
) -> dict[str, tuple[float, float]]:
    """Variables and bounds in the level's own names, checked against the start.

    Parameters
    ----------
    level : Level
        The starting design.
    vary : mapping of name to (lo, hi) or None, optional
        The variables; ``None`` bounds take the level's default
        (:data:`LEVEL_DEFAULT_BOUNDS`) or ``v +- 0.1 |v|`` (:data:`RELATIVE_DEFAULT`).
        Left out: the level's default variables present in the input.
    option : str
        The option, for messages (``--vary``, ``--config FILE [optimise] vary``).

    Raises
    ------
    ValueError
        ``"<option>: variable 'NAME': ..."``: unknown to the level, ``LO >= HI``, bounds
        that exclude the start value, no bounds for a zero value without a default.
    """
    defaults = LEVEL_DEFAULT_BOUNDS.get(level.kind, {})
    if not vary:
        vary = {k: None for k in defaults if k in level.values}
        if not vary:
            raise InputError(
                f"{option}: none of the default variables ({', '.join(defaults)}) is in "
                f"{level.origin}; name the variables"
            )
    out: dict[str, tuple[float, float]] = {}
    for raw_name, bounds in vary.items():
        name = level.canonical_name(raw_name)
        if name not in level.values:
            known = ", ".join(level.names)
            raise InputError(
                f"{option}: variable {raw_name!r}: not a parameter of the {level.kind} level "
                f"of {level.origin} (its parameters: {known})"
            )
        v = level.values[name]
        unit = level.units.get(name, "")
        source = "given"
        if bounds is None:
            if name in defaults:
                bounds, source = defaults[name], "default"
            elif v != 0.0:
                d = RELATIVE_DEFAULT * abs(v)
                bounds, source = (v - d, v + d), "default (+-10 %)"
            else:
                raise InputError(
                    f"{option}: variable {name!r} is 0 {unit} and has no default bounds; "
                    f"give {name}=LO:HI"
                )
        lo, hi = (float(b) for b in bounds)
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise InputError(f"{option}: variable {name!r}: bounds must be finite")
        if not lo < hi:
            raise InputError(
                f"{option}: variable {name!r}: LO {lo!r} must be below HI {hi!r} {unit}"
            )
        if not lo <= v <= hi:
            hint = f"; give {name}=LO:HI" if source != "given" else ""
            raise InputError(
                f"{option}: variable {name!r}: {source} bounds [{lo:.6g}, {hi:.6g}] {unit} "
                f"exclude its start value {v:.6g}{hint}"
            )
        out[name] = (lo, hi)
    return out


_CONFIG_KEYS = ("vary", "objective", "steps", "target", "min_width", "vcap")


def _flatten_vary(table: Mapping, prefix: str, option: str) -> dict:
    out: dict[str, tuple[float, float] | None] = {}
    for k, v in table.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten_vary(v, name + ".", option))
        elif v is True:
            out[name] = None
        elif (
            isinstance(v, list)
            and len(v) == 2
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
        ):
            out[name] = (float(v[0]), float(v[1]))
        else:
            raise InputError(
                f"{option}: variable {name!r} must be [LO, HI] (numbers) or true (default "
                f"bounds), got {v!r}"
            )
    return out


def load_config(path: str | Path) -> dict:
    """The ``[optimise]`` table of a TOML file.

    Keys: ``vary = {NAME = [LO, HI], ...}`` (``true`` for default bounds; dotted F1 names
    may be quoted or nested), ``objective``, ``steps``, ``target = [LO, HI]`` (m/s, for
    ``cover``), ``min_width`` (m/s), ``vcap`` (m/s).

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    dict
        The keys present; ``vary`` as a mapping of names to (lo, hi) or None.

    Raises
    ------
    ValueError
        ``"--config: ..."`` for an unreadable file, no ``[optimise]`` table, an unknown
        key or a bad value (naming the variable).
    """
    key = str(path)
    doc = read_toml(key, "--config")  # a ParameterError, i.e. a ValueError
    table = doc.get("optimise")
    if not isinstance(table, dict):
        raise InputError(f"--config: {key} has no [optimise] table")
    option = f"--config: {key} [optimise]"
    out: dict = {}
    for k, v in table.items():
        if k not in _CONFIG_KEYS:
            raise InputError(f"{option}: unknown key {k!r} (expected {', '.join(_CONFIG_KEYS)})")
        if k == "vary":
            if not isinstance(v, dict):
                raise InputError(f"{option} vary: must be a table {{NAME = [LO, HI]}}")
            out[k] = _flatten_vary(v, "", f"{option} vary")
        elif k == "objective":
            if v not in OBJECTIVES:
                raise InputError(f"{option} objective: must be one of {', '.join(OBJECTIVES)}")
            out[k] = v
        elif k == "steps":
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InputError(f"{option} steps: must be a positive integer, got {v!r}")
            out[k] = v
        elif k == "target":
            if not (isinstance(v, list) and len(v) == 2):
                raise InputError(f"{option} target: must be [LO, HI] in m/s")
            out[k] = parse_range(f"{v[0]}:{v[1]}", f"{option} target")
        else:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v >= 0:
                raise InputError(f"{option} {k}: must be a non-negative number (m/s)")
            out[k] = float(v)
    return out


# ------------------------------------------------------------------ objective


def _objective(
    ends: Ends,
    d_lo: np.ndarray,
    d_hi: np.ndarray,
    kind: str,
    vcap: float,
    min_width: float,
    target: tuple[float, float] | None,
    penalty: float = _PENALTY,
) -> tuple[float, np.ndarray]:
    if not np.isfinite(ends.low):
        return penalty, np.zeros_like(d_lo)
    hi_capped = min(ends.high, vcap)
    g_hi = np.nan_to_num(d_hi) if ends.high < vcap else np.zeros_like(d_lo)
    if kind == "widen":
        return -(hi_capped - ends.low), -(g_hi - d_lo)
    if kind == "cover":
        assert target is not None
        a = max(ends.low - target[0], 0.0)
        b = max(target[1] - ends.high, 0.0) if math.isfinite(ends.high) else 0.0
        return a * a + b * b, 2 * a * d_lo - 2 * b * np.nan_to_num(d_hi)
    if kind == "lower-weave":
        f, g = ends.low, d_lo.copy()
    else:  # raise-capsize
        f, g = -hi_capped, -g_hi
    short = min_width - (hi_capped - ends.low)
    if short > 0:
        f += _WIDTH_WEIGHT * short**2
        g = g - 2 * _WIDTH_WEIGHT * short * (g_hi - d_lo)
    return f, g


def optimise(
    p: ParameterSet | Level,
    objective: str = "widen",
    steps: int = 30,
    bounds: Mapping[str, tuple[float, float] | None] | None = None,
    vcap: float = 10.0,
    min_width: float = 0.5,
    target: tuple[float, float] | None = None,
    option: str = "bounds",
    range_index: int = 0,
    fallback: bool = True,
) -> OptimisationResult:
    """Iterate to a more stable design under physical constraints.

    Parameters
    ----------
    p : ParameterSet or Level
        Starting design (must have a stable range), at any level.
    objective : str
        One of :data:`OBJECTIVES`.
    steps : int
        Maximum number of L-BFGS-B iterations (>= 1).
    bounds : mapping of name to (lo, hi) or None, optional
        Design variables in the level's names and their bounds (level units); ``None``
        bounds take the default (:func:`resolve_bounds`). Default: the level's default
        variables (:data:`LEVEL_DEFAULT_BOUNDS`).
    vcap : float
        Cap on the upper end (m/s) for ``widen`` and ``raise-capsize``.
    min_width : float
        Smallest stable width kept by ``lower-weave`` and ``raise-capsize`` (m/s).
    target : (float, float), optional
        Target speeds (m/s) of ``cover`` (required there).
    option : str
        Name of the variables' option in messages.
    range_index : int
        Which stable interval to improve, lowest first (0-based; default the lowest):
        interval ``range_index`` of every trial design (a design with fewer intervals
        gets the penalty).
    fallback : bool
        When L-BFGS-B ends abnormally (its line search fails, as it does at a kink of
        the objective, where the test limiting an end changes), continue from the best
        design with bounded Nelder-Mead (no gradients; at most ``100 * len(bounds)``
        iterations) and keep the better design.

    Returns
    -------
    OptimisationResult

    Raises
    ------
    ValueError
        ``objective: ...``, ``steps: ...``, ``vcap: ...``, ``min_width: ...``,
        ``target: ...``, ``<option>: variable 'NAME': ...``, ``bike: ...`` (no stable
        range to start from) or ``range_index: ...`` (no such range).
    """
    if objective not in OBJECTIVES:
        raise InputError(f"objective: must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise InputError(f"steps: must be a positive integer, got {steps!r}")
    if not vcap > 0:
        raise InputError(f"vcap: must be positive, got {vcap!r}")
    if not min_width >= 0:
        raise InputError(f"min_width: must be non-negative, got {min_width!r}")
    if objective == "cover":
        if target is None:
            raise InputError("target: the cover objective needs target speeds LO:HI (m/s)")
        if not 0 <= target[0] < target[1]:
            raise InputError(f"target: must be 0 <= LO < HI (m/s), got {target!r}")
    level = benchmark_level(p) if isinstance(p, ParameterSet) else p
    bnds = resolve_bounds(level, bounds, option)
    names = tuple(bnds)
    lo = np.array([bnds[k][0] for k in names])
    span = np.array([bnds[k][1] - bnds[k][0] for k in names])
    start_ranges = chosen_ranges(
        level.benchmark_values(), level.name, range_index, "nothing to improve"
    )
    direct = level.kind == "benchmark"
    penalty = [_PENALTY]

    def values_of(x: np.ndarray) -> dict[str, float]:
        return {k: float(v) for k, v in zip(names, lo + span * x, strict=True)}

    def evaluate(x: np.ndarray, grad: bool) -> tuple[Ends | None, float, np.ndarray]:
        vals = values_of(x)
        try:
            bench = level.benchmark_values(vals)
        except ParameterError:
            return None, penalty[0], np.zeros_like(x)
        if direct:
            ends, d_lo, d_hi = end_gradients(bench, names, range_index)
        else:
            ends, g_lo, g_hi = end_gradients(bench, PARAMETER_NAMES, range_index)
            if grad and np.isfinite(ends.low):
                try:
                    jac, _ = level.jacobian(names, values=vals)
                except ValueError:
                    jac = np.zeros((len(PARAMETER_NAMES), len(names)))
                d_lo, d_hi = g_lo @ jac, g_hi @ jac
            else:
                d_lo = d_hi = np.zeros(len(names))
        f, g = _objective(ends, d_lo, d_hi, objective, vcap, min_width, target, penalty[0])
        return ends, float(f), g * span

    history: list[Step] = []

    def record(x: np.ndarray, method: str = "L-BFGS-B") -> None:
        ends, f, _ = evaluate(x, grad=False)
        nan = math.nan
        history.append(
            Step(
                len(history),
                values_of(x),
                ends.low if ends else nan,
                ends.high if ends else nan,
                ends.low_test if ends else None,
                ends.high_test if ends else None,
                f,
                method,
            )
        )

    x0 = (np.array([level.values[k] for k in names]) - lo) / span
    record(x0)
    # Above any objective near the start, so that the search never prefers a design
    # without the range (the start's range may lie far above vcap: objective ~1e6).
    penalty[0] = _PENALTY + 10.0 * abs(history[0].objective)
    res = minimize(
        lambda x: evaluate(x, grad=True)[1:],
        x0,
        jac=True,
        method="L-BFGS-B",
        bounds=[(0.0, 1.0)] * len(names),
        callback=lambda xk: record(np.asarray(xk)),
        options={"maxiter": steps, "ftol": 1e-12, "gtol": 1e-9},
    )
    if values_of(np.asarray(res.x)) != history[-1].values:
        record(np.asarray(res.x))
    scipy_message, status = str(res.message), int(res.status)
    message = (
        f"L-BFGS-B: {scipy_message!r} (status {status}, {res.nit} iterations, "
        f"{res.nfev} evaluations)"
    )
    fb: dict = {"used": False}
    if status == 2:
        message += (
            ": ABNORMAL_TERMINATION_IN_LNSRCH, the line search found no lower objective "
            "along the search direction, usually because the objective has a kink there "
            "(the test limiting an end of the range changes, so the gradient jumps)"
        )
        if fallback:
            fb = _nelder_mead(evaluate, record, history, lo, span)
            message += (
                f"; Nelder-Mead fallback ({fb['evaluations']} evaluations): objective "
                f"{fb['before']:.6g} -> {fb['after']:.6g}"
            )
    best_step = _best(history)
    best_x = (np.array([best_step.values[k] for k in names]) - lo) / span
    final_level = level.with_values(best_step.values, name=f"{level.name}-{objective}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        best = final_level.parameter_set()
    best = ParameterSet(
        best.values,
        name=final_level.name,
        source=f"design.optimise ({objective}, {len(history) - 1} steps) from {level.name}",
    )
    final_bench = final_level.benchmark_values()
    fe = range_ends(final_bench, range_index)
    kinks = {}
    for end, v in (("low", fe.low), ("high", fe.high)):
        tests = coincident_tests(final_bench, v)
        if len(tests) > 1:
            kinks[end] = tests
    on_bound = {}
    for k, xk in zip(names, best_x, strict=True):
        if xk <= 1e-6:
            on_bound[k] = "lower"
        elif xk >= 1.0 - 1e-6:
            on_bound[k] = "upper"
    return OptimisationResult(
        best=best,
        steps=history,
        objective=objective,
        message=message,
        level=final_level,
        bounds=bnds,
        on_bound=on_bound,
        start_level=level,
        scipy_message=scipy_message,
        scipy_status=status,
        fallback=fb,
        range_index=range_index,
        ranges=start_ranges,
        kinks=kinks,
    )


def _nelder_mead(evaluate, record, history: list[Step], lo: np.ndarray, span: np.ndarray) -> dict:
    """Bounded Nelder-Mead from the best step so far.

    Iterates that lower the recorded objective by more than 1e-6 (relative, at least
    1e-6 absolute) are recorded, and the best one at the end.
    """
    best = _best(history)
    before = best.objective
    state = {"recorded": before, "f": before, "x": None}
    count = [0]

    def fun(x: np.ndarray) -> float:
        count[0] += 1
        return evaluate(np.clip(x, 0.0, 1.0), grad=False)[1]

    def callback(xk: np.ndarray) -> None:
        x = np.clip(np.asarray(xk), 0.0, 1.0)
        f = fun(x)
        if f < state["f"]:
            state["f"], state["x"] = f, x
            if f < state["recorded"] - 1e-6 * max(1.0, abs(state["recorded"])):
                state["recorded"] = f
                record(x, "Nelder-Mead")
                state["x"] = None

    n = len(lo)
    x0 = np.clip((np.array(list(best.values.values())) - lo) / span, 0.0, 1.0)
    minimize(
        fun,
        x0,
        method="Nelder-Mead",
        bounds=[(0.0, 1.0)] * n,
        callback=callback,
        options={"maxiter": 100 * n, "xatol": 1e-9, "fatol": 1e-10},
    )
    if state["x"] is not None:
        record(state["x"], "Nelder-Mead")
    after = _best(history).objective
    return {"used": True, "before": before, "after": after, "evaluations": count[0]}


def _check_bounds(p: ParameterSet, bounds: dict[str, tuple[float, float]]) -> None:
    resolve_bounds(benchmark_level(p), bounds, "bounds")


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
