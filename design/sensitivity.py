"""Sensitivity of the ends of the stable speed range to each parameter.

Papadopoulos (1987), section IV, program (c): "make a small change to each of the input
values in turn ... and note by how much the stable speed range is either widened or
narrowed". Here the change per unit change is exact: an end ``v*`` of the stable range
is a root ``u* = v*^2`` of the test ``f(u; p)`` that vanishes there (``R`` for the weave
end, ``E`` for the capsize end, or ``C``, ``D``), so by implicit differentiation::

    dv*/dp = -(df/dp) / (df/du) / (2 v*)

``df/du`` is the derivative of a polynomial in ``u``; ``df/dp`` is obtained by
complex-step differentiation of the closed-form coefficients
(:func:`design.papadopoulos.coefficients` of :func:`design.papadopoulos.from_benchmark`),
exact to rounding (no subtractive cancellation, step 1e-30). Central finite differences
of :func:`linear.stability.stable_ranges` check every entry.

Three input levels (:mod:`design.parameterisation`): the 26 benchmark values, the 17
per-assembly parameters and an F1 physical design. The table is always in the input's
own parameters ``q``: ``dv/dq = (dv/dp) (dp/dq)``, the exact benchmark gradient times the
Jacobian of the level's conversion to the 25 (:meth:`Level.jacobian`: the identity, or
central differences with a stated step), checked against central differences of the
range ends of the converted design for every entry.

Per unit change and elasticity
    ``dv/dq`` is in (m/s) per unit of ``q``; the elasticity ``(q / v) dv/dq`` is
    dimensionless (% change of ``v`` per % change of ``q``), with ``v`` the low end, the
    high end, or for the width ``w = high - low`` the width itself: ``(q / w) dw/dq``.
    A parameter whose value is zero has no elasticity (NaN here, ``null`` in JSON,
    blank in CSV); without an upper end neither the high end nor the width has
    derivatives.

Rounding noise (text only)
    A derivative that is exactly zero in exact arithmetic (a parameter the end does not
    depend on) comes out as rounding noise, e.g. 8.3e-18 (m/s)/kg. :func:`negligible`
    marks an entry whose effect ``|dv/dq| s_q`` (m/s; ``s_q = |q|``, or 1 unit of ``q``
    when ``q = 0``) is below :data:`NOISE_RTOL` (1e-12) times the largest effect in its
    column; the text table prints such an entry, and its elasticity, as 0. The CSV and
    JSON keep the full-precision values.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field

import numpy as np

from whipple.errors import InputError
from whipple.jsonsafe import finite_or_none
from whipple.linear.parameters import PARAMETER_NAMES, ParameterSet
from whipple.linear.polynomial import StabilityCoefficients, coefficients
from whipple.linear.stability import PHYSICAL_SPEED_LIMIT, TESTS, stable_ranges

from . import papadopoulos as pap
from .parameterisation import Level, benchmark_level

__all__ = [
    "Ends",
    "range_ends",
    "all_ranges",
    "chosen_ranges",
    "coincident_tests",
    "SensitivityRow",
    "SensitivityTable",
    "sensitivity",
    "sensitivity_table",
    "end_gradients",
    "to_csv",
    "CSV_HEADER",
    "NOISE_RTOL",
    "negligible",
]

#: Relative threshold of :func:`negligible` (dimensionless).
NOISE_RTOL = 1e-12

_COMPLEX_STEP = 1e-30


@dataclass(frozen=True)
class Ends:
    """One stable interval of one bicycle.

    Attributes
    ----------
    low, high : float
        Ends (m/s); NaN when nowhere stable; ``high`` is ``inf`` without upper end.
    low_test, high_test : str or None
        Test of :data:`linear.stability.TESTS` vanishing at each end.
    """

    low: float
    high: float
    low_test: str | None
    high_test: str | None

    @property
    def width(self) -> float:
        """``high - low`` (m/s), NaN when nowhere stable."""
        return self.high - self.low


def all_ranges(p: ParameterSet | dict) -> list[Ends]:
    """Every stable interval of one bicycle, lowest first (benchmark parameters).

    Parameters
    ----------
    p : ParameterSet or dict
        The bicycle (benchmark parameters, SI).
    """
    r = stable_ranges(coefficients(p))
    out = []
    for i in range(r.low.shape[-1]):
        lo, hi = float(r.low[i]), float(r.high[i])
        if not math.isfinite(lo):
            continue
        lt, ht = int(r.low_test[i]), int(r.high_test[i])
        out.append(Ends(lo, hi, TESTS[lt] if lt >= 0 else None, TESTS[ht] if ht >= 0 else None))
    return out


def range_ends(p: ParameterSet | dict, index: int = 0) -> Ends:
    """Stable interval number ``index`` (0: the lowest) of one bicycle.

    Parameters
    ----------
    p : ParameterSet or mapping of floats
        Benchmark parameters.
    index : int
        Which interval, lowest first (0-based).

    Returns
    -------
    Ends
        NaN ends and no tests when the bicycle has no such interval.
    """
    ranges = all_ranges(p)
    if 0 <= index < len(ranges):
        return ranges[index]
    return Ends(math.nan, math.nan, None, None)


def coincident_tests(p: ParameterSet | dict, v: float, rtol: float = 1e-6) -> tuple[str, ...]:
    """Tests (``C``, ``D``, ``E``, ``RH``) with a root at the speed ``v`` (m/s).

    An end of a stable range where more than one test vanishes is a kink: the end is the
    larger (or smaller) of several roots, each with its own derivative, so the end has
    only one-sided derivatives there.

    Parameters
    ----------
    p : ParameterSet or mapping of floats
        Benchmark parameters.
    v : float
        Speed (m/s); non-finite gives ``()``.
    rtol : float
        Relative tolerance on the speed (dimensionless).
    """
    if not (math.isfinite(v) and v > 0):
        return ()
    c = coefficients(p)
    roots: list[tuple[str, float]] = []
    for name, a, b in (("C", c.c0, c.c2), ("D", c.d1, c.d3), ("E", c.e0, c.e2)):
        if float(b) != 0.0:
            roots.append((name, -float(a) / float(b)))
    r0, r1, r2 = (float(x) for x in c.hurwitz_poly())
    if r2 != 0.0:
        for u in np.roots([r2, r1, r0]):
            if abs(u.imag) <= 1e-12 * abs(u.real):
                roots.append(("RH", float(u.real)))
    elif r1 != 0.0:
        roots.append(("RH", -r0 / r1))
    hit = {n for n, u in roots if u > 0 and abs(math.sqrt(u) - v) <= rtol * v}
    return tuple(t for t in ("C", "D", "E", "RH") if t in hit)


def _test_value(test: str, c: StabilityCoefficients, u: float) -> np.ndarray:
    if test == "C":
        return c.c0 + c.c2 * u
    if test == "D":
        return c.d1 + c.d3 * u
    if test == "E":
        return c.e0 + c.e2 * u
    if test == "RH":
        return c.hurwitz_factor(u)
    raise InputError(f"test: no derivative for test {test!r}")


def _test_du(test: str, c: StabilityCoefficients, u: float) -> float:
    if test == "C":
        return float(c.c2)
    if test == "D":
        return float(c.d3)
    if test == "E":
        return float(c.e2)
    _, r1, r2 = c.hurwitz_poly()
    return float(r1 + 2.0 * r2 * u)


def end_gradients(
    p: ParameterSet | dict, names: tuple[str, ...] | None = None, index: int = 0
) -> tuple[Ends, np.ndarray, np.ndarray]:
    """Analytic derivatives of the two ends of one stable interval (the lowest by default).

    Parameters
    ----------
    p : ParameterSet or mapping of floats
        Benchmark parameters.
    names : tuple of str, optional
        Parameters to differentiate by (default all 26 of
        :data:`linear.parameters.PARAMETER_NAMES`, including ``g``).
    index : int
        Which stable interval, lowest first (0-based).

    Returns
    -------
    ends : Ends
    d_low, d_high : ndarray, shape (len(names),)
        ``dv/dp`` of each end ((m/s) per unit of the parameter); NaN where the end does
        not exist (nowhere stable, or no upper end).
    """
    base = dict(p.values if isinstance(p, ParameterSet) else p)
    names = tuple(names or PARAMETER_NAMES)
    ends = range_ends(base, index)
    return ends, *_implicit_gradients(
        ends, base, names, lambda q: pap.coefficients(pap.from_benchmark(q)), coefficients(base)
    )


def _implicit_gradients(
    ends: Ends,
    base: dict[str, float],
    names: tuple[str, ...],
    coefficients_of,
    creal: StabilityCoefficients,
) -> tuple[np.ndarray, np.ndarray]:
    """``dv/dq`` of both ends by implicit differentiation, ``df/dq`` by complex step.

    ``coefficients_of`` maps a mapping of complex arrays (keyed as ``base``) to the
    closed-form :class:`StabilityCoefficients` without float casts.
    """
    n = len(names)
    steps = _COMPLEX_STEP * np.array([max(abs(base[k]), 1.0) for k in names])
    pert = {k: np.full(n, float(v), dtype=complex) for k, v in base.items()}
    for i, k in enumerate(names):
        pert[k][i] += 1j * steps[i]
    cc = coefficients_of(pert)
    out = []
    for v, test in ((ends.low, ends.low_test), (ends.high, ends.high_test)):
        if not np.isfinite(v) or test is None or test == "B":
            out.append(np.full(n, np.nan))
            continue
        u = v * v
        dfdp = np.imag(_test_value(test, cc, u)) / steps
        out.append(-dfdp / _test_du(test, creal, u) / (2.0 * v))
    return out[0], out[1]


@dataclass(frozen=True)
class SensitivityRow:
    """One parameter's effect on the stable range.

    Attributes
    ----------
    name, unit : str
        Parameter name at its level and its unit.
    value : float
        Its value (unit).
    d_low, d_high, d_width : float
        Per unit change: exact ``dv/dq`` of the low end, the high end and the width
        ((m/s) per unit); NaN where the end does not exist.
    fd_low, fd_high, fd_width : float
        Central finite differences of the same ((m/s) per unit).
    el_low, el_high, el_width : float
        Elasticities ``(q / v) dv/dq`` (dimensionless; ``v`` the end, or the width for
        ``el_width``); NaN for ``q = 0`` or a missing end.
    note : str
        Why there are no derivatives (the conversion fails next to the value, e.g. an F1
        ``rider.mass = 0`` that cannot go negative), or ``""``.
    """

    name: str
    unit: str
    value: float
    d_low: float
    d_high: float
    fd_low: float
    fd_high: float
    el_low: float
    el_high: float
    d_width: float = math.nan
    fd_width: float = math.nan
    el_width: float = math.nan
    note: str = ""

    def fd_ok(self, rtol: float = 1e-4, atol: float = 1e-6) -> bool:
        """Whether each exact derivative matches its finite difference.

        ``|d - fd| <= rtol |d| + atol`` ((m/s) per unit) for every existing end.

        Parameters
        ----------
        rtol : float
            Relative tolerance (dimensionless).
        atol : float
            Absolute tolerance ((m/s) per unit of the parameter).
        """
        return all(
            (not math.isfinite(a)) or abs(a - b) <= rtol * abs(a) + atol
            for a, b in (
                (self.d_low, self.fd_low),
                (self.d_high, self.fd_high),
                (self.d_width, self.fd_width),
            )
        )


@dataclass(frozen=True)
class SensitivityTable:
    """A sensitivity table at the input's own level.

    Attributes
    ----------
    level : str
        ``benchmark``, ``assemblies17`` or ``design``.
    bike, origin : str
        Name and source of the bicycle.
    ends : Ends
        The stable interval differentiated (m/s).
    rows : list of SensitivityRow
    jacobian : str
        How the conversion to the benchmark parameters was differentiated.
    fd_step : float
        Relative step of the finite-difference check (absolute for a zero value).
    range_index : int
        Which stable interval ``ends`` is, lowest first (0-based).
    ranges : list of Ends
        Every stable interval of the bicycle (m/s), lowest first.
    kinks : dict of str to tuple of str
        ``"low"``/``"high"``: the tests vanishing together at that end when more than
        one does (a kink: one-sided derivatives only); absent otherwise.
    """

    level: str
    bike: str
    origin: str
    ends: Ends
    rows: list[SensitivityRow] = field(default_factory=list)
    jacobian: str = "identity"
    fd_step: float = 1e-6
    range_index: int = 0
    ranges: list[Ends] = field(default_factory=list)
    kinks: dict[str, tuple[str, ...]] = field(default_factory=dict)

    @property
    def beyond_physical_limit(self) -> bool:
        """Whether a finite end of the interval used exceeds ``PHYSICAL_SPEED_LIMIT``."""
        return _beyond(self.ends)

    def fd_failures(self) -> list[str]:
        """Parameters whose exact derivatives disagree with the central differences."""
        return [r.name for r in self.rows if not r.fd_ok()]

    def worst_fd(self) -> tuple[str, str, float]:
        """``(parameter, end, relative difference)`` of the largest disagreement.

        ``end`` is ``low``, ``high`` or ``width``; ``("", "", 0.0)`` without entries.
        """
        worst = ("", "", 0.0)
        for r in self.rows:
            for end, a, b in (
                ("low", r.d_low, r.fd_low),
                ("high", r.d_high, r.fd_high),
                ("width", r.d_width, r.fd_width),
            ):
                if math.isfinite(a):
                    err = abs(a - b) / max(abs(a), 1e-2)
                    if err > worst[2]:
                        worst = (r.name, end, err)
        return worst

    def max_fd_error(self) -> float:
        """Largest ``|d - fd| / max(|d|, 1e-2)`` over all entries (dimensionless)."""
        worst = 0.0
        for r in self.rows:
            for a, b in ((r.d_low, r.fd_low), (r.d_high, r.fd_high), (r.d_width, r.fd_width)):
                if math.isfinite(a):
                    worst = max(worst, abs(a - b) / max(abs(a), 1e-2))
        return worst

    def as_dict(self) -> dict:
        """JSON-ready content: no NaN or inf (``null`` for a missing end or elasticity)."""
        e = self.ends
        worst = self.worst_fd()
        failed = self.fd_failures()
        return {
            "bike": self.bike,
            "origin": self.origin,
            "level": self.level,
            "stable_range": _range_dict(e),
            "range_used": {"index": self.range_index, "number": self.range_index + 1}
            | _range_dict(e),
            "other_ranges": [
                {"index": i, "number": i + 1} | _range_dict(r)
                for i, r in enumerate(self.ranges)
                if i != self.range_index
            ],
            "physical_speed_limit": PHYSICAL_SPEED_LIMIT,
            "beyond_physical_limit": self.beyond_physical_limit,
            "kinks": {k: list(v) for k, v in self.kinks.items()},
            "fd_check": {
                "rows": len(self.rows),
                "rows_failed": len(failed),
                "failed": failed,
                "max_relative_difference": worst[2],
                "worst": {"parameter": worst[0], "end": worst[1]} if worst[0] else None,
            },
            "labels": {
                "per_unit": "dv/dq: (m/s) per unit of the parameter q",
                "elasticity": "(q/v) dv/dq, dimensionless; v the end, or the width for width; "
                "null for q = 0",
                "finite_difference": "central differences of the range ends, relative step "
                f"{self.fd_step:g} (one-sided forward, absolute step, for q = 0), "
                "same unit as per_unit",
            },
            "jacobian": self.jacobian,
            "max_fd_relative_error": self.max_fd_error(),
            "rows": [
                {
                    "parameter": r.name,
                    "unit": r.unit,
                    "value": r.value,
                    "per_unit": {
                        "low": finite_or_none(r.d_low),
                        "high": finite_or_none(r.d_high),
                        "width": finite_or_none(r.d_width),
                    },
                    "elasticity": {
                        "low": finite_or_none(r.el_low),
                        "high": finite_or_none(r.el_high),
                        "width": finite_or_none(r.el_width),
                    },
                    "finite_difference": {
                        "low": finite_or_none(r.fd_low),
                        "high": finite_or_none(r.fd_high),
                        "width": finite_or_none(r.fd_width),
                    },
                    "fd_ok": r.fd_ok(),
                    "note": r.note or None,
                }
                for r in self.rows
            ],
        }


def _beyond(e: Ends) -> bool:
    return any(math.isfinite(x) and x > PHYSICAL_SPEED_LIMIT for x in (e.low, e.high))


def _range_dict(e: Ends) -> dict:
    return {
        "low": finite_or_none(e.low),
        "high": finite_or_none(e.high),
        "width": finite_or_none(e.width),
        "low_test": e.low_test,
        "high_test": e.high_test,
        "beyond_physical_limit": _beyond(e),
    }


def _elasticity(q: float, v: float, d: float) -> float:
    if q == 0.0 or not (math.isfinite(v) and math.isfinite(d)) or v == 0.0:
        return math.nan
    return d * q / v


def chosen_ranges(values, name: str, range_index: int, nothing: str) -> list[Ends]:
    """All stable intervals of one bicycle, refusing none and a range index beyond them.

    Parameters
    ----------
    values : mapping of floats
        Benchmark parameters.
    name : str
        The bicycle's name, for the messages.
    range_index : int
        Which interval the caller works on (0-based).
    nothing : str
        What cannot be done without a stable interval (the message's end).

    Raises
    ------
    ValueError
        ``bike: NAME is nowhere self-stable; NOTHING`` or ``range_index: ...``.
    """
    ranges = all_ranges(values)
    if not ranges:
        raise InputError(f"bike: {name} is nowhere self-stable; {nothing}")
    if isinstance(range_index, bool) or not 0 <= range_index < len(ranges):
        raise InputError(
            f"range_index: {name} has {len(ranges)} stable range(s) (index 0 to "
            f"{len(ranges) - 1}), got {range_index!r}"
        )
    return ranges


def _difference(stencil: tuple[tuple[Ends, float], ...], end: str, h: float) -> float:
    """``sum(weight * end value) / (2 h)`` over a finite-difference stencil ((m/s)/unit)."""
    return sum(w * getattr(e, end) for e, w in stencil) / (2 * h)


def sensitivity_table(
    bike: ParameterSet | Level,
    names: tuple[str, ...] | None = None,
    rel_step: float = 1e-6,
    range_index: int = 0,
) -> SensitivityTable:
    """Sensitivity of a stable range to each parameter of the input's own level.

    Parameters
    ----------
    bike : ParameterSet or Level
        A benchmark parameter set, or any :class:`design.parameterisation.Level`.
    names : tuple of str, optional
        Parameters (default all the level's).
    rel_step : float
        Relative step of the finite-difference check and of a central-difference
        Jacobian (absolute for a zero value).
    range_index : int
        Which stable interval to differentiate, lowest first (0-based; default the
        lowest). The table records every interval (``ranges``).

    Returns
    -------
    SensitivityTable

    Raises
    ------
    ValueError
        ``bike: ...`` when the bicycle is nowhere self-stable; ``range_index: ...`` when
        it has no such interval; ``names: ...`` for an unknown parameter.
    """
    level = benchmark_level(bike) if isinstance(bike, ParameterSet) else bike
    names = tuple(level.canonical_name(k) for k in (names or level.names))
    for k in names:
        if k not in level.values:
            raise InputError(f"names: unknown parameter {k!r} of level {level.kind}")
    base26 = level.benchmark_values()
    ranges = chosen_ranges(base26, level.name, range_index, "no range to differentiate")
    ends, g_lo, g_hi = end_gradients(base26, PARAMETER_NAMES, range_index)
    kinks = {}
    for end, v in (("low", ends.low), ("high", ends.high)):
        tests = coincident_tests(base26, v)
        if len(tests) > 1:
            kinks[end] = tests
    notes: dict[str, str] = {}
    if level.kind == "assemblies17":
        # Directly through the whole-bicycle totals (design.assemblies.totals, free of
        # float casts): the 17 fix the linear equations, however an assembly is split
        # into wheel and frame, so the derivative does not depend on that split (which
        # has a corner at a massless front assembly, the skate bicycle).
        from . import assemblies as asm

        method = "complex step through the totals"
        creal = pap.coefficients(asm.totals(level.values))
        d_lo, d_hi = _implicit_gradients(
            ends,
            dict(level.values),
            names,
            lambda q: pap.coefficients(asm.totals(q)),
            creal,
        )
        if not np.all(np.isfinite(d_hi)):
            d_hi = np.full(len(names), np.nan)
    else:
        jac = np.full((len(PARAMETER_NAMES), len(names)), np.nan)
        method = "identity"
        for i, k in enumerate(names):
            try:
                col, method = level.jacobian((k,), rel_step=rel_step)
            except ValueError as exc:
                notes[k] = f"not differentiable here: {exc}"
                continue
            jac[:, i] = col[:, 0]
        d_lo = g_lo @ jac
        d_hi = g_hi @ jac if np.all(np.isfinite(g_hi)) else np.full(len(names), np.nan)
    rows = []
    for i, k in enumerate(names):
        q = level.values[k]
        h = level.step(k, rel_step)
        if k in notes:
            nan = math.nan
            rows.append(SensitivityRow(k, level.units[k], q, *(nan,) * 6, note=notes[k]))
            continue
        eu = range_ends(level.unchecked_values({k: q + h}), range_index)
        if q == 0.0:
            # A zero mass or spin is a boundary (the skate bicycle's m_f = S_f = 0): the
            # check is one-sided, second order, (-3 f(0) + 4 f(h) - f(2h)) / (2h).
            e2 = range_ends(level.unchecked_values({k: q + 2 * h}), range_index)
            stencil = ((ends, -3.0), (eu, 4.0), (e2, -1.0))
        else:
            ed = range_ends(level.unchecked_values({k: q - h}), range_index)
            stencil = ((eu, 1.0), (ed, -1.0))
        fd_lo = _difference(stencil, "low", h)
        if math.isfinite(ends.high):
            fd_hi, fd_w = _difference(stencil, "high", h), _difference(stencil, "width", h)
        else:
            fd_hi = fd_w = math.nan
        dl, dh = float(d_lo[i]), float(d_hi[i])
        dw = dh - dl
        rows.append(
            SensitivityRow(
                name=k,
                unit=level.units[k],
                value=q,
                d_low=dl,
                d_high=dh,
                fd_low=float(fd_lo),
                fd_high=float(fd_hi),
                el_low=_elasticity(q, ends.low, dl),
                el_high=_elasticity(q, ends.high, dh),
                d_width=dw,
                fd_width=float(fd_w),
                el_width=_elasticity(q, ends.width, dw),
            )
        )
    return SensitivityTable(
        level.kind,
        level.name,
        level.origin,
        ends,
        rows,
        method,
        rel_step,
        range_index=range_index,
        ranges=ranges,
        kinks=kinks,
    )


def sensitivity(
    p: ParameterSet | Level,
    names: tuple[str, ...] | None = None,
    rel_step: float = 1e-6,
    range_index: int = 0,
) -> tuple[Ends, list[SensitivityRow]]:
    """Sensitivity table of the stable range (analytic, checked by finite differences).

    Parameters
    ----------
    p : ParameterSet or Level
        One bicycle with a stable range (benchmark parameters, or any level).
    names : tuple of str, optional
        Parameters (default all of the level).
    rel_step : float
        Relative step of the central differences (absolute ``rel_step`` in the
        parameter's unit for a zero parameter).
    range_index : int
        Which stable interval, lowest first (0-based).

    Returns
    -------
    ends : Ends
    rows : list of SensitivityRow
    """
    t = sensitivity_table(p, names, rel_step, range_index)
    return t.ends, t.rows


#: Header of :func:`to_csv`: per-unit derivatives ((m/s) per unit), their finite
#: differences, and elasticities (dimensionless).
CSV_HEADER: tuple[str, ...] = (
    "parameter", "unit", "value",
    "per_unit_dlow_dq", "per_unit_dhigh_dq", "per_unit_dwidth_dq",
    "fd_per_unit_dlow_dq", "fd_per_unit_dhigh_dq", "fd_per_unit_dwidth_dq",
    "elasticity_low", "elasticity_high", "elasticity_width",
)  # fmt: skip


def negligible(rows: list[SensitivityRow], rtol: float = NOISE_RTOL) -> list[frozenset[str]]:
    """Entries that are rounding noise: per row, the columns shown as 0 in text.

    The effect of an entry is ``|d| s_q`` (m/s), ``s_q = |q|`` or 1 unit of ``q`` when
    ``q = 0``; an entry whose effect is below ``rtol`` times the largest effect in its
    column (``d_low``, ``d_high``, ``d_width``) is negligible. A column whose effects are
    all zero has no negligible entries (its zeros print as 0 anyway).

    Parameters
    ----------
    rows : list of SensitivityRow
    rtol : float
        Relative threshold (dimensionless; default :data:`NOISE_RTOL`).

    Returns
    -------
    list of frozenset of str
        For each row, the negligible columns among ``d_low``, ``d_high``, ``d_width``.
    """
    cols = ("d_low", "d_high", "d_width")

    def effect(r: SensitivityRow, c: str) -> float:
        d = getattr(r, c)
        return abs(d) * (abs(r.value) if r.value != 0.0 else 1.0) if math.isfinite(d) else math.nan

    top = {c: max((e for r in rows if math.isfinite(e := effect(r, c))), default=0.0) for c in cols}
    return [
        frozenset(
            c
            for c in cols
            if top[c] > 0.0 and math.isfinite(e := effect(r, c)) and e < rtol * top[c]
        )
        for r in rows
    ]


def _cell(x: float) -> str:
    return repr(float(x)) if math.isfinite(x) else ""


def to_csv(rows: list[SensitivityRow]) -> str:
    """CSV text of a sensitivity table (header :data:`CSV_HEADER`, full precision).

    A missing value (no upper end; elasticity of a zero parameter) is an empty cell.

    Parameters
    ----------
    rows : list of SensitivityRow
        The table's rows.
    """
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_HEADER)
    for r in rows:
        w.writerow(
            [r.name, r.unit, repr(r.value)]
            + [_cell(x) for x in (r.d_low, r.d_high, r.d_width, r.fd_low, r.fd_high, r.fd_width)]
            + [_cell(x) for x in (r.el_low, r.el_high, r.el_width)]
        )
    return buf.getvalue()
