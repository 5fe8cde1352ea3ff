"""Sensitivity of the ends of the stable speed range to each parameter.

Papadopoulos (1987), section IV, program (c): "make a small change to each of the input
values in turn ... and note by how much the stable speed range is either widened or
narrowed". Here the change per unit change is exact: an end ``v*`` of the stable range
is a root ``u* = v*^2`` of the test ``f(u; p)`` that vanishes there (``R`` for the weave
end, ``E`` for the capsize end, or ``C``, ``D``), so by implicit differentiation::

    dv*/dp = -(df/dp) / (df/du) / (2 v*)

``df/du`` is the derivative of a polynomial in ``u``; ``df/dp`` is obtained by
complex-step differentiation of the closed-form coefficients
(:func:`linear.papadopoulos.coefficients` of :func:`linear.papadopoulos.from_benchmark`),
exact to rounding (no subtractive cancellation, step 1e-30). Central finite differences
of :func:`linear.stability.stable_ranges` check every entry.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass

import numpy as np

from . import papadopoulos as pap
from .parameters import PARAMETER_NAMES, UNITS, ParameterSet
from .polynomial import StabilityCoefficients, coefficients
from .stability import TESTS, stable_ranges

__all__ = ["Ends", "range_ends", "SensitivityRow", "sensitivity", "end_gradients", "to_csv"]

_COMPLEX_STEP = 1e-30


@dataclass(frozen=True)
class Ends:
    """The lowest stable interval of one bicycle.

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


def range_ends(p: ParameterSet | dict) -> Ends:
    """Lowest stable interval of one bicycle (benchmark parameters)."""
    r = stable_ranges(coefficients(p))
    lo, hi = float(r.low[0]), float(r.high[0])
    lt, ht = int(r.low_test[0]), int(r.high_test[0])
    return Ends(lo, hi, TESTS[lt] if lt >= 0 else None, TESTS[ht] if ht >= 0 else None)


def _test_value(test: str, c: StabilityCoefficients, u: float) -> np.ndarray:
    if test == "C":
        return c.c0 + c.c2 * u
    if test == "D":
        return c.d1 + c.d3 * u
    if test == "E":
        return c.e0 + c.e2 * u
    if test == "RH":
        return c.hurwitz_factor(u)
    raise ValueError(f"test: no derivative for test {test!r}")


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
    p: ParameterSet | dict, names: tuple[str, ...] | None = None
) -> tuple[Ends, np.ndarray, np.ndarray]:
    """Analytic derivatives of the two ends of the lowest stable interval.

    Parameters
    ----------
    p : ParameterSet or mapping of floats
        Benchmark parameters.
    names : tuple of str, optional
        Parameters to differentiate by (default all 26 of
        :data:`linear.parameters.PARAMETER_NAMES`, including ``g``).

    Returns
    -------
    ends : Ends
    d_low, d_high : ndarray, shape (len(names),)
        ``dv/dp`` of each end ((m/s) per unit of the parameter); NaN where the end does
        not exist (nowhere stable, or no upper end).
    """
    base = dict(p.values if isinstance(p, ParameterSet) else p)
    names = tuple(names or PARAMETER_NAMES)
    ends = range_ends(base)
    n = len(names)
    steps = _COMPLEX_STEP * np.array([max(abs(base[k]), 1.0) for k in names])
    pert = {k: np.full(n, float(v), dtype=complex) for k, v in base.items()}
    for i, k in enumerate(names):
        pert[k][i] += 1j * steps[i]
    cc = pap.coefficients(pap.from_benchmark(pert))
    creal = coefficients(base)
    out = []
    for v, test in ((ends.low, ends.low_test), (ends.high, ends.high_test)):
        if not np.isfinite(v) or test is None or test == "B":
            out.append(np.full(n, np.nan))
            continue
        u = v * v
        dfdp = np.imag(_test_value(test, cc, u)) / steps
        out.append(-dfdp / _test_du(test, creal, u) / (2.0 * v))
    return ends, out[0], out[1]


@dataclass(frozen=True)
class SensitivityRow:
    """One parameter's effect on the stable range.

    Attributes
    ----------
    name, unit : str
        Parameter symbol and SI unit.
    value : float
        Its value (unit).
    d_low, d_high : float
        Analytic ``dv/dp`` of the low and high ends ((m/s)/unit).
    fd_low, fd_high : float
        Central finite differences of the same ((m/s)/unit).
    el_low, el_high : float
        Elasticities ``(p / v) dv/dp`` (dimensionless: % change of the end per % change
        of the parameter).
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


def sensitivity(
    p: ParameterSet, names: tuple[str, ...] | None = None, rel_step: float = 1e-6
) -> tuple[Ends, list[SensitivityRow]]:
    """Sensitivity table of the stable range (analytic, checked by finite differences).

    Parameters
    ----------
    p : ParameterSet
        Benchmark parameters of one bicycle with a stable range.
    names : tuple of str, optional
        Parameters (default all 26).
    rel_step : float
        Relative step of the central differences (absolute ``rel_step`` m or kg ...
        for a zero parameter).

    Returns
    -------
    ends : Ends
    rows : list of SensitivityRow
    """
    names = tuple(names or PARAMETER_NAMES)
    base = p.as_dict()
    ends, d_lo, d_hi = end_gradients(base, names)
    rows = []
    for i, k in enumerate(names):
        h = rel_step * abs(base[k]) if base[k] != 0 else rel_step
        up, dn = dict(base), dict(base)
        up[k] += h
        dn[k] -= h
        eu, ed = range_ends(up), range_ends(dn)
        fd_lo = (eu.low - ed.low) / (2 * h)
        fd_hi = (eu.high - ed.high) / (2 * h) if np.isfinite(ends.high) else np.nan
        v = base[k]
        rows.append(
            SensitivityRow(
                name=k,
                unit=UNITS[k],
                value=v,
                d_low=float(d_lo[i]),
                d_high=float(d_hi[i]),
                fd_low=float(fd_lo),
                fd_high=float(fd_hi),
                el_low=float(d_lo[i] * v / ends.low),
                el_high=float(d_hi[i] * v / ends.high),
            )
        )
    return ends, rows


def to_csv(rows: list[SensitivityRow]) -> str:
    """CSV text of a sensitivity table (header row, full precision)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        ["parameter", "unit", "value", "dlow_dp", "dhigh_dp", "fd_dlow_dp", "fd_dhigh_dp",
         "elasticity_low", "elasticity_high"]
    )  # fmt: skip
    for r in rows:
        w.writerow(
            [r.name, r.unit, repr(r.value), repr(r.d_low), repr(r.d_high), repr(r.fd_low),
             repr(r.fd_high), repr(r.el_low), repr(r.el_high)]
        )  # fmt: skip
    return buf.getvalue()
