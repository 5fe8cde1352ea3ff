"""Exact self-stable speed range from the Routh-Hurwitz conditions.

With ``u = v^2`` and ``v > 0`` the quartic ``A s^4 + B s^3 + C s^2 + D s + E``
(:mod:`linear.polynomial`) has all roots in the open left half-plane if and only if
(Routh-Hurwitz, with ``A = det M > 0``)::

    B / v = b1 > 0,  C = c0 + c2 u > 0,  D / v = d1 + d3 u > 0,  E = e0 + e2 u > 0,
    R(u) = (B C D - A D^2 - B^2 E) / v^2 = r0 + r1 u + r2 u^2 > 0.

Each test is a polynomial of degree at most two in ``u``, so the stable set is a union
of intervals whose ends are roots found in closed form and polished by Newton's
method — no speed grid. ``R = 0`` is a Hopf crossing (a complex pair, the weave,
crosses the imaginary axis); ``E = 0`` is a real root crossing zero (capsize at the
upper end for a standard bicycle). Everything is vectorised over bicycles.

General coefficients (steer damper)
    With a steer damper (:mod:`design.steer_devices`) ``B`` gains a constant term and
    ``D`` a constant (and in general ``C`` a linear, ``D`` a quadratic) term, so the tests
    are no polynomials in ``u``. :func:`general_ranges` treats ``A, B, C, D, E`` and
    ``H = B C D - A D^2 - B^2 E`` (``= RH B D``, zero where the report's ``RH`` is) as
    polynomials in ``V``: their real positive roots are the candidate ends, each interval
    between them is tested at its midpoint, and each end is named by the test that
    vanishes there. Without devices it gives :func:`stable_ranges` to rounding (tested to
    1e-12). :func:`stable_ranges` and :func:`summary` use it whenever a damper is present.

Physical speed limit
    An end of a stable range above :data:`PHYSICAL_SPEED_LIMIT` (100 m/s) is reported but
    flagged (``beyond_physical_limit``): the model has no air drag, tyre slip or frame
    flexibility, all of which dominate long before, and the fastest bicycle ever ridden
    (motor-paced, 2018) reached 82 m/s. A gyro-free benchmark (``IRyy = IFyy = 1e-12``
    kg m^2) is stable only from 1.44e6 to 3.33e6 m/s: true of the equations, meaningless
    for a bicycle.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as npoly
from scipy.optimize import brentq

from whipple.errors import InputError

from .canonical import Params
from .eigen import _discriminant, quartic_roots, structure
from .polynomial import DeviceCoefficients, StabilityCoefficients, coefficients

__all__ = [
    "CROSSINGS",
    "GENERAL_TESTS",
    "PHYSICAL_SPEED_LIMIT",
    "TESTS",
    "StabilityRanges",
    "StabilitySummary",
    "crossing",
    "general_ranges",
    "hurwitz_polynomials",
    "positive_roots",
    "stable_ranges",
    "summary",
]

#: Names of the Routh-Hurwitz tests, in the order of the boundary codes.
TESTS: tuple[str, ...] = ("B", "C", "D", "E", "RH")
#: All tests checked by :func:`general_ranges` (``A = a0`` never changes sign).
GENERAL_TESTS: tuple[str, ...] = ("A", *TESTS)
#: Speed (m/s) above which an end of a stable range is flagged ``beyond_physical_limit``.
PHYSICAL_SPEED_LIMIT = 100.0
_NONE = -1


def _linear_root(c0: np.ndarray, c1: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        u = -c0 / c1
    return np.where(c1 != 0, u, np.nan)


def _quadratic_roots_u(r0, r1, r2) -> tuple[np.ndarray, np.ndarray]:
    """Real roots of r0 + r1 u + r2 u^2 (NaN where absent), cancellation-free."""
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = r1 * r1 - 4.0 * r0 * r2
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        qq = -0.5 * (r1 + np.copysign(sq, r1))
        u1 = np.where(r2 != 0, qq / r2, _linear_root(r0, r1))
        u2 = np.where((r2 != 0) & (qq != 0), r0 / qq, np.nan)
        # Newton polish (one step is enough from the stable formula; two for safety).
        for _ in range(2):
            for u in (u1, u2):
                f = r0 + u * (r1 + u * r2)
                df = r1 + 2.0 * u * r2
                u -= np.where(np.isfinite(df) & (df != 0), f / df, 0.0)
    return u1, u2


def _tests_at(c: StabilityCoefficients, u: np.ndarray) -> np.ndarray:
    """Values of the five tests at ``u`` (shape ``(5,) + broadcast``)."""
    ones = np.ones_like(u)
    return np.stack(
        [
            c.b1 * ones,
            c.c0 + c.c2 * u,
            c.d1 + c.d3 * u,
            c.e0 + c.e2 * u,
            c.hurwitz_factor(u),
        ]
    )


@dataclass(frozen=True)
class StabilityRanges:
    """Self-stable speed intervals of many bicycles.

    Attributes
    ----------
    low, high : ndarray, shape (..., k)
        Ends (m/s) of up to ``k`` disjoint stable intervals in increasing order, NaN for
        unused slots; ``high`` is ``inf`` for an interval with no upper end.
    low_test, high_test : ndarray of int, shape (..., k)
        Index into :data:`TESTS` of the test that vanishes at each end, -1 where none.
    """

    low: np.ndarray
    high: np.ndarray
    low_test: np.ndarray
    high_test: np.ndarray

    @property
    def count(self) -> np.ndarray:
        """Number of stable intervals of each bicycle."""
        return np.sum(np.isfinite(self.low), axis=-1)


def stable_ranges(p: Params | StabilityCoefficients, vmax: float = np.inf) -> StabilityRanges:
    """Self-stable speed intervals for ``0 < v < vmax``, exact to rounding.

    Parameters
    ----------
    p : ParameterSet, mapping of arrays, or StabilityCoefficients
        One bicycle or many.
    vmax : float, optional
        Upper limit of speeds considered (m/s); default unbounded.

    Returns
    -------
    StabilityRanges
        Up to three intervals per bicycle (the tests allow no more between their at
        most five roots with the required signs); for :class:`DeviceCoefficients` (a
        steer damper) found by :func:`general_ranges`, bicycle by bicycle, with as many
        slots as the most intervals found (at least three).
    """
    c = p if isinstance(p, StabilityCoefficients) else coefficients(p)
    if isinstance(c, DeviceCoefficients):
        return _general_as_ranges(c, vmax)
    r0, r1, r2 = c.hurwitz_poly()
    ra, rb = _quadratic_roots_u(r0, r1, r2)
    nan = np.full(np.shape(ra), np.nan)
    cands = np.stack(
        [
            nan,  # B does not depend on u
            _linear_root(c.c0, c.c2),
            _linear_root(c.d1, c.d3),
            _linear_root(c.e0, c.e2),
            ra,
            rb,
        ],
        axis=-1,
    )
    codes = np.array([0, 1, 2, 3, 4, 4])
    umax = vmax * vmax
    valid = np.isfinite(cands) & (cands > 0) & (cands < umax)
    cands = np.where(valid, cands, np.inf)
    order = np.argsort(cands, axis=-1)
    bnd = np.take_along_axis(cands, order, axis=-1)  # sorted, inf padded
    bcode = np.where(np.isfinite(bnd), codes[order], _NONE)
    # Sample points: one inside each gap between successive boundaries.
    edges = np.concatenate([np.zeros((*bnd.shape[:-1], 1)), bnd], axis=-1)
    nxt = np.concatenate([bnd, np.full((*bnd.shape[:-1], 1), np.inf)], axis=-1)
    fin_next = np.isfinite(nxt)
    top = np.where(np.isfinite(umax), umax, np.maximum(2 * edges, edges + 1.0))
    mid = np.where(fin_next, 0.5 * (edges + nxt), 0.5 * (edges + top))
    mid = np.where(np.isfinite(edges), mid, np.nan)
    tests = _tests_at(c, np.moveaxis(mid, -1, 0))  # (5, n_gaps, ...)
    stable = np.all(tests > 0, axis=0)
    stable = np.moveaxis(stable, 0, -1) & np.isfinite(mid)  # (..., n_gaps)
    # Turn the stable gaps into merged intervals.
    prev = np.concatenate([np.zeros((*stable.shape[:-1], 1), bool), stable[..., :-1]], -1)
    follow = np.concatenate([stable[..., 1:], np.zeros((*stable.shape[:-1], 1), bool)], -1)
    starts = stable & ~prev
    ends = stable & ~follow
    k = 3
    shape = (*stable.shape[:-1], k)
    low = np.full(shape, np.nan)
    high = np.full(shape, np.nan)
    low_test = np.full(shape, _NONE)
    high_test = np.full(shape, _NONE)
    flat_s = starts.reshape(-1, starts.shape[-1])
    flat_e = ends.reshape(-1, ends.shape[-1])
    eflat = edges.reshape(-1, edges.shape[-1])
    nflat = nxt.reshape(-1, nxt.shape[-1])
    codes_lo = np.concatenate([np.full((*bcode.shape[:-1], 1), _NONE), bcode], -1)
    codes_hi = np.concatenate([bcode, np.full((*bcode.shape[:-1], 1), _NONE)], -1)
    clo = codes_lo.reshape(-1, codes_lo.shape[-1])
    chi = codes_hi.reshape(-1, codes_hi.shape[-1])
    lo_f, hi_f = low.reshape(-1, k), high.reshape(-1, k)
    lt_f, ht_f = low_test.reshape(-1, k), high_test.reshape(-1, k)
    rank_s = np.cumsum(flat_s, axis=-1) - 1
    rank_e = np.cumsum(flat_e, axis=-1) - 1
    rows, cols = np.nonzero(flat_s & (rank_s < k))
    lo_f[rows, rank_s[rows, cols]] = np.sqrt(eflat[rows, cols])
    lt_f[rows, rank_s[rows, cols]] = clo[rows, cols]
    rows, cols = np.nonzero(flat_e & (rank_e < k))
    hi_f[rows, rank_e[rows, cols]] = np.sqrt(nflat[rows, cols])
    ht_f[rows, rank_e[rows, cols]] = chi[rows, cols]
    if np.isfinite(vmax):
        hi_f[np.isinf(hi_f)] = vmax
    return StabilityRanges(
        low=lo_f.reshape(shape),
        high=hi_f.reshape(shape),
        low_test=lt_f.reshape(shape),
        high_test=ht_f.reshape(shape),
    )


def _field_at(c: StabilityCoefficients, idx: tuple) -> StabilityCoefficients:
    """The bicycle at index ``idx`` of a vectorised set of coefficients."""
    names = [f.name for f in dataclasses.fields(c)]
    shape = np.broadcast_shapes(*(np.shape(getattr(c, k)) for k in names))
    vals = {k: np.broadcast_to(np.asarray(getattr(c, k), dtype=float), shape)[idx] for k in names}
    return type(c)(**vals)


def hurwitz_polynomials(c: StabilityCoefficients) -> dict[str, np.ndarray]:
    """The Routh-Hurwitz tests of one bicycle as polynomials in the speed ``V``.

    Parameters
    ----------
    c : StabilityCoefficients or DeviceCoefficients
        One bicycle (scalar coefficients).

    Returns
    -------
    dict of str to ndarray
        Keyed by :data:`GENERAL_TESTS`: ascending coefficients (``V^k`` at index ``k``, V
        in m/s) of ``A, B, C, D, E`` and, under ``"RH"``, of ``H = B C D - A D^2 - B^2 E``
        (``= RH B D``: it has the sign and the positive roots of the report's ``RH``
        wherever ``B, D > 0``; without devices ``H = V^2 R(V^2)``).
    """
    sp = {k: np.asarray(v, dtype=float) for k, v in c.speed_poly().items()}
    if any(v.ndim != 1 for v in sp.values()):
        raise InputError("coefficients: hurwitz_polynomials takes one bicycle")
    a, b, cc, d, e = (sp[k] for k in "ABCDE")
    h = npoly.polysub(
        npoly.polysub(
            npoly.polymul(npoly.polymul(b, cc), d), npoly.polymul(a, npoly.polymul(d, d))
        ),
        npoly.polymul(npoly.polymul(b, b), e),
    )
    return {"A": a, "B": b, "C": cc, "D": d, "E": e, "RH": h}


def positive_roots(poly: np.ndarray, vmax: float = np.inf) -> np.ndarray:
    """Real roots in ``(0, vmax)`` of a real polynomial, polished by Newton's method.

    Parameters
    ----------
    poly : ndarray, shape (n,)
        Ascending coefficients.
    vmax : float, optional
        Upper limit (exclusive), in the unit of the polynomial's variable (m/s for the
        stability polynomials in the speed).

    Returns
    -------
    ndarray
        Sorted roots; a root of even multiplicity may be missed or doubled (it changes
        no sign, so no stable range depends on it).
    """
    p = np.trim_zeros(np.asarray(poly, dtype=float), "b")
    nz = np.flatnonzero(p)
    if nz.size < 2:
        return np.zeros(0)
    q = p[nz[0] :]  # roots at V = 0 removed
    z = np.roots(q[::-1])
    x = z.real[(np.abs(z.imag) <= 1e-7 * np.abs(z)) & (z.real > 0)]
    dq = npoly.polyder(q)
    for _ in range(6):
        f = npoly.polyval(x, q)
        df = npoly.polyval(x, dq)
        with np.errstate(divide="ignore", invalid="ignore"):
            nxt = x - f / df
        better = np.isfinite(nxt) & (np.abs(npoly.polyval(nxt, q)) <= np.abs(f))
        x = np.where(better, nxt, x)
    x = np.sort(x[(x > 0) & (x < vmax)])
    return x


def general_ranges(
    c: StabilityCoefficients, vmax: float = np.inf
) -> list[tuple[float, float, str | None, str | None]]:
    """Stable speed intervals of one bicycle whose tests are any polynomials in ``V``.

    The candidate ends are the positive roots of ``A, B, C, D, E`` and ``H`` of
    :func:`hurwitz_polynomials`; between successive candidates (and from 0, and up to
    ``vmax`` or beyond the last) every test is evaluated at the midpoint (above the last
    candidate: at ``max(2 x, x + 1)``), and the bicycle is stable there when all are
    positive. Adjacent stable gaps are merged.

    Parameters
    ----------
    c : StabilityCoefficients or DeviceCoefficients
        One bicycle.
    vmax : float, optional
        Upper limit of speeds considered (m/s).

    Returns
    -------
    list of (low, high, low_test, high_test)
        Ends in m/s (``high = inf`` without upper end, ``vmax`` when cut there), and the
        test of :data:`TESTS` vanishing at each end (``None`` at 0, at ``vmax`` and at
        infinity). Where several tests vanish at one end, the one failing beyond it.
    """
    polys = hurwitz_polynomials(c)
    found: list[tuple[float, str]] = []
    for name in GENERAL_TESTS:
        found += [(float(r), name) for r in positive_roots(polys[name], vmax)]
    found.sort()
    bnd: list[float] = []
    names: list[list[str]] = []
    for x, name in found:
        if bnd and x - bnd[-1] <= 1e-13 * x:
            names[-1].append(name)
        else:
            bnd.append(x)
            names.append([name])
    edges = [0.0, *bnd]
    nexts = [*bnd, float(vmax)]
    mids = [
        0.5 * (e + n) if np.isfinite(n) else max(2.0 * e, e + 1.0)
        for e, n in zip(edges, nexts, strict=True)
    ]

    def values(v: float) -> dict[str, float]:
        return {k: float(npoly.polyval(v, polys[k])) for k in GENERAL_TESTS}

    vals = [values(m) for m in mids]
    stable = [all(x > 0 for x in v.values()) for v in vals]

    def pick(i_bnd: int, gap_out: int) -> str:
        cand = names[i_bnd]
        failing = [t for t in cand if vals[gap_out][t] <= 0]
        return (failing or cand)[0]

    out = []
    i = 0
    n = len(stable)
    while i < n:
        if not stable[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and stable[j + 1]:
            j += 1
        lo_t = pick(i - 1, i - 1) if i > 0 else None
        hi_t = pick(j, j + 1) if j + 1 < n else None
        out.append((edges[i], nexts[j], lo_t, hi_t))
        i = j + 1
    return out


def _general_as_ranges(c: StabilityCoefficients, vmax: float) -> StabilityRanges:
    """:func:`general_ranges` bicycle by bicycle, packed as :class:`StabilityRanges`."""
    names = [f.name for f in dataclasses.fields(c)]
    shape = np.broadcast_shapes(*(np.shape(getattr(c, k)) for k in names))
    per = {idx: general_ranges(_field_at(c, idx), vmax) for idx in np.ndindex(shape)}
    k = max([3, *(len(r) for r in per.values())])
    low = np.full((*shape, k), np.nan)
    high = np.full((*shape, k), np.nan)
    low_test = np.full((*shape, k), _NONE)
    high_test = np.full((*shape, k), _NONE)
    code = {t: i for i, t in enumerate(TESTS)}
    for idx, rows in per.items():
        for j, (lo, hi, lt, ht) in enumerate(rows):
            low[(*idx, j)], high[(*idx, j)] = lo, hi
            low_test[(*idx, j)] = _NONE if lt is None else code[lt]
            high_test[(*idx, j)] = _NONE if ht is None else code[ht]
    return StabilityRanges(low=low, high=high, low_test=low_test, high_test=high_test)


def _crossing_speeds(u_roots: np.ndarray) -> list[float]:
    return sorted(float(np.sqrt(u)) for u in np.atleast_1d(u_roots) if np.isfinite(u) and u > 0)


def _is_hopf_numeric(c: StabilityCoefficients, v: float) -> bool:
    """Whether the computed roots at ``v`` have a complex pair on the imaginary axis."""
    roots = quartic_roots(c.quartic(np.array([v])))[0]
    pair = roots[roots.imag != 0.0]
    scale = max(1.0, float(np.abs(roots).max()))
    return bool(pair.size) and float(np.abs(pair.real).min()) <= 1e-6 * scale


def _is_hopf(c: StabilityCoefficients, v: float) -> bool:
    """Whether a complex pair lies on the imaginary axis at speed ``v`` (where ``R = 0``).

    Where ``H = B C D - A D^2 - B^2 E = 0`` (and ``B, D != 0``) the quartic factors
    exactly as ``(s^2 + D/B) (A s^2 + B s + E B/D)``: the pair is ``±i sqrt(D/B)`` (a
    complex pair on the imaginary axis) when ``D/B > 0``, and the real roots
    ``±sqrt(-D/B)`` (``s`` and ``-s``, no oscillation) when ``D/B < 0``. This sign test
    is scale-free (the gyro-free benchmark's pair at 1.44e6 m/s, of frequency
    ``sqrt(D/B)`` tiny beside its large roots, is lost by a numerical root check); the
    computed roots decide only where ``B`` or ``D`` vanishes.
    """
    sp = c.speed_poly()
    b = float(npoly.polyval(v, np.asarray(sp["B"], dtype=float)))
    d = float(npoly.polyval(v, np.asarray(sp["D"], dtype=float)))
    bscale = float(np.max(np.abs(np.asarray(sp["B"], float) * v ** np.arange(len(sp["B"])))))
    dscale = float(np.max(np.abs(np.asarray(sp["D"], float) * v ** np.arange(len(sp["D"])))))
    if abs(b) > 1e-12 * bscale and abs(d) > 1e-12 * dscale:
        return b * d > 0.0
    return _is_hopf_numeric(c, v)


#: What happens with rising speed at an end of a stable range where a test vanishes
#: (the codes of :meth:`StabilitySummary.range_details`' ``low_crossing``,
#: ``high_crossing``). Inside a range every test is positive, so at its low end the test
#: turns positive and at its high end negative.
CROSSINGS: dict[str, str] = {
    "weave_stabilising": (
        "RH turns positive: a complex pair (the weave) crosses the imaginary axis into "
        "the left half-plane and becomes stable"
    ),
    "oscillation_destabilising": (
        "RH turns negative: a complex pair crosses the imaginary axis into the right "
        "half-plane and becomes unstable"
    ),
    "real_pair": (
        "RH = 0 where two real roots s and -s sum to zero: no oscillation crosses the "
        "imaginary axis there"
    ),
    "real_root_stabilising": (
        "E turns positive: a real root crosses zero into the left half-plane and becomes stable"
    ),
    "capsize": (
        "E turns negative: a real root crosses zero into the right half-plane and "
        "becomes unstable (capsize)"
    ),
    "B_positive": "B turns positive",
    "B_negative": "B turns negative",
    "C_positive": "C turns positive",
    "C_negative": "C turns negative",
    "D_positive": "D turns positive",
    "D_negative": "D turns negative",
}


def crossing(c: StabilityCoefficients, v: float, test: str | None, low: bool) -> str | None:
    """What happens at an end of a stable range (a key of :data:`CROSSINGS`).

    Parameters
    ----------
    c : StabilityCoefficients or DeviceCoefficients
        One bicycle.
    v : float
        The end (m/s).
    test : str or None
        The test of :data:`TESTS` vanishing there (``None``: no end, e.g. ``∞``).
    low : bool
        Whether ``v`` is the range's low end (the test turns positive with rising
        speed) or its high end (it turns negative).

    Returns
    -------
    str or None
    """
    if test is None:
        return None
    if test == "RH":
        if not _is_hopf(c, v):
            return "real_pair"
        return "weave_stabilising" if low else "oscillation_destabilising"
    if test == "E":
        return "real_root_stabilising" if low else "capsize"
    return f"{test}_{'positive' if low else 'negative'}"


def _bifurcation_speeds(c: StabilityCoefficients, vmax: float) -> list[float]:
    """Speeds where two real eigenvalues meet (the discriminant changes sign)."""
    grid = np.linspace(0.0, vmax, 2001)[1:]

    def disc(v: np.ndarray) -> np.ndarray:
        a, b, cc, d, e = np.moveaxis(c.quartic(v), -1, 0)
        return _discriminant(a, b, cc, d, e)

    vals = disc(grid)
    nreal = structure(c.quartic(grid))
    out = []
    for i in np.nonzero(nreal[:-1] != nreal[1:])[0]:
        lo, hi = grid[i], grid[i + 1]
        if np.sign(vals[i]) != np.sign(vals[i + 1]):
            f = lambda x: float(disc(np.array(x)))  # noqa: E731
            try:
                out.append(brentq(f, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=200))
            except RuntimeError:
                # A discriminant that is rounding noise near the root (the isolated wheel
                # of Papadopoulos Fig. 2a, where E = 0): settle for a relative 1e-12.
                out.append(brentq(f, lo, hi, xtol=1e-12 * hi, maxiter=500))
    return out


@dataclass(frozen=True)
class StabilitySummary:
    """Stability of one bicycle in speed.

    Attributes
    ----------
    stable_ranges : list of (float, float or None)
        Stable speed intervals (m/s); ``None`` as upper end when stable at all higher
        speeds.
    limiting_tests : list of (str or None, str or None)
        The test of :data:`TESTS` that vanishes at each end (``None`` for no end).
    rh_zero_speeds : list of float
        Every speed (m/s) where ``R = 0``, whichever way it crosses (for a complex
        pair: it crosses the imaginary axis; also where two real roots ``s``, ``-s``
        sum to zero).
    e_zero_speeds : list of float
        Every speed (m/s) where ``E = 0`` (a real root crosses zero), either way.
    bifurcation_speeds : list of float
        Speeds (m/s) in ``(0, 10 * max(1, stable ends))`` where two real roots meet.
    coefficients : dict of str to float
        ``a0, b1, c0, c2, d1, d3, e0, e2``.
    weave_stabilising_speeds : list of float
        Those of ``rh_zero_speeds`` (m/s) where ``R`` turns positive with rising speed
        and a complex pair crosses the imaginary axis into the left half-plane (not two
        real roots ``s``, ``-s``); the first is :attr:`weave_speed`.
    capsize_destabilising_speeds : list of float
        Those of ``e_zero_speeds`` (m/s) where ``E`` turns negative with rising speed (a
        real root becomes positive); the first is :attr:`capsize_speed`.
    oscillation_destabilising_speeds : list of float
        Those of ``rh_zero_speeds`` (m/s) where ``R`` turns negative with rising speed
        and a complex pair crosses the imaginary axis into the right half-plane (an
        oscillation becoming unstable).
    steer_spring, steer_damper : float
        The steer devices included (N m/rad, N m s/rad; :mod:`design.steer_devices`).
    end_crossings : list of (str or None, str or None)
        What happens at each end of each stable range with rising speed (keys of
        :data:`CROSSINGS`, :func:`crossing`; ``None`` for no end).
    """

    stable_ranges: list[tuple[float, float | None]]
    limiting_tests: list[tuple[str | None, str | None]]
    rh_zero_speeds: list[float]
    e_zero_speeds: list[float]
    bifurcation_speeds: list[float]
    coefficients: dict[str, float]
    weave_stabilising_speeds: list[float]
    capsize_destabilising_speeds: list[float]
    oscillation_destabilising_speeds: list[float] = dataclasses.field(default_factory=list)
    steer_spring: float = 0.0
    steer_damper: float = 0.0
    end_crossings: list[tuple[str | None, str | None]] = dataclasses.field(default_factory=list)

    @property
    def stable_range(self) -> tuple[float, float | None] | None:
        """The lowest stable interval, or ``None`` when nowhere stable."""
        return self.stable_ranges[0] if self.stable_ranges else None

    @property
    def weave_speed(self) -> float | None:
        """Weave speed (m/s): the lowest speed where ``R`` turns positive, or ``None``."""
        return self.weave_stabilising_speeds[0] if self.weave_stabilising_speeds else None

    @property
    def capsize_speed(self) -> float | None:
        """Capsize speed (m/s): the lowest speed where ``E`` turns negative, or ``None``."""
        return self.capsize_destabilising_speeds[0] if self.capsize_destabilising_speeds else None

    @property
    def bifurcation_speed(self) -> float | None:
        """Lowest speed (m/s) where two real roots join, or ``None``."""
        return self.bifurcation_speeds[0] if self.bifurcation_speeds else None

    @property
    def beyond_physical_limit(self) -> bool:
        """Whether a finite end of a stable range lies above :data:`PHYSICAL_SPEED_LIMIT`."""
        return any(_beyond(r) for r in self.stable_ranges)

    def range_details(self) -> list[dict]:
        """Each stable range with its limiting tests, crossings and physical-limit flag.

        ``low_crossing``, ``high_crossing``: keys of :data:`CROSSINGS` (what happens at
        the end with rising speed), ``null`` where there is no end.
        """
        crossings = self.end_crossings or [(None, None)] * len(self.stable_ranges)
        return [
            {
                "low": lo,
                "high": hi,
                "low_test": lt,
                "high_test": ht,
                "beyond_physical_limit": _beyond((lo, hi)),
                "low_crossing": lc,
                "high_crossing": hc,
            }
            for (lo, hi), (lt, ht), (lc, hc) in zip(
                self.stable_ranges, self.limiting_tests, crossings, strict=True
            )
        ]

    def as_dict(self) -> dict:
        """JSON-ready dictionary (the ``whipple stability --json`` contract).

        ``stable_range``, ``stable_ranges``, ``limiting_tests``, ``weave_speed``,
        ``capsize_speed``, ``bifurcation_speed``, ``bifurcation_speeds``,
        ``coefficients``; then ``steer_spring``, ``steer_damper``, ``ranges``
        (:meth:`range_details`), ``physical_speed_limit`` and ``beyond_physical_limit``;
        then the lists of critical speeds, each named for what it holds:
        ``rh_zero_speeds`` and ``e_zero_speeds`` (every speed where ``R`` or ``E``
        vanishes, either way), ``weave_stabilising_speeds`` (``R`` turning positive as
        a complex pair crosses into the left half-plane; the first is ``weave_speed``),
        ``oscillation_destabilising_speeds`` (``R`` turning negative as a complex pair
        crosses into the right half-plane) and ``capsize_destabilising_speeds`` (``E``
        turning negative; the first is ``capsize_speed``). The old keys
        ``weave_speeds`` and ``capsize_speeds``, which held every zero of ``R`` and
        ``E`` (also where the weave destabilises), are gone (issue 26 item 16).
        ``null`` marks a missing value, and an upper end ``null`` means no upper limit.
        """
        return {
            "stable_range": list(self.stable_range) if self.stable_range else None,
            "stable_ranges": [list(r) for r in self.stable_ranges],
            "limiting_tests": [list(t) for t in self.limiting_tests],
            "weave_speed": self.weave_speed,
            "capsize_speed": self.capsize_speed,
            "bifurcation_speed": self.bifurcation_speed,
            "bifurcation_speeds": self.bifurcation_speeds,
            "coefficients": self.coefficients,
            "steer_spring": self.steer_spring,
            "steer_damper": self.steer_damper,
            "ranges": self.range_details(),
            "physical_speed_limit": PHYSICAL_SPEED_LIMIT,
            "beyond_physical_limit": self.beyond_physical_limit,
            "rh_zero_speeds": self.rh_zero_speeds,
            "e_zero_speeds": self.e_zero_speeds,
            "weave_stabilising_speeds": self.weave_stabilising_speeds,
            "oscillation_destabilising_speeds": self.oscillation_destabilising_speeds,
            "capsize_destabilising_speeds": self.capsize_destabilising_speeds,
        }


def _beyond(rng: tuple[float, float | None]) -> bool:
    return any(x is not None and x > PHYSICAL_SPEED_LIMIT for x in rng)


def summary(
    p: Params | StabilityCoefficients,
    steer_spring: float = 0.0,
    steer_damper: float = 0.0,
) -> StabilitySummary:
    """Stable range, limiting tests and critical speeds of one bicycle.

    Parameters
    ----------
    p : ParameterSet, mapping of floats, or StabilityCoefficients
        One bicycle (coefficients: with any devices already included).
    steer_spring : float, optional
        Steer-centring spring ``K`` (N m/rad; negative de-centres).
    steer_damper : float, optional
        Steer damper ``C`` (N m s/rad); non-zero: the ranges come from
        :func:`general_ranges`.

    Returns
    -------
    StabilitySummary
    """
    if isinstance(p, StabilityCoefficients):
        if steer_spring or steer_damper:
            raise InputError("steer_spring: give devices with parameters, not coefficients")
        c = p
    else:
        c = coefficients(p, steer_spring, steer_damper)
    if isinstance(c, DeviceCoefficients):
        polys = hurwitz_polynomials(c)
        ranges, tests = [], []
        for lo, hi, lt, ht in general_ranges(c):
            ranges.append((float(lo), None if np.isinf(hi) else float(hi)))
            tests.append((lt, ht))
        weave = [float(v) for v in positive_roots(polys["RH"])]
        capsize = [float(v) for v in positive_roots(polys["E"])]
        dh, de = npoly.polyder(polys["RH"]), npoly.polyder(polys["E"])
        weave_up = [v for v in weave if npoly.polyval(v, dh) > 0 and _is_hopf(c, v)]
        osc_down = [v for v in weave if npoly.polyval(v, dh) < 0 and _is_hopf(c, v)]
        capsize_down = [v for v in capsize if npoly.polyval(v, de) < 0]
        return _finish(c, ranges, tests, weave, capsize, weave_up, osc_down, capsize_down,
                       steer_spring, steer_damper)  # fmt: skip
    rng = stable_ranges(c)
    ranges, tests = [], []
    for lo, hi, lt, ht in zip(rng.low, rng.high, rng.low_test, rng.high_test, strict=True):
        if not np.isfinite(lo):
            continue
        ranges.append((float(lo), None if np.isinf(hi) else float(hi)))
        tests.append((TESTS[lt] if lt >= 0 else None, TESTS[ht] if ht >= 0 else None))
    r0, r1, r2 = c.hurwitz_poly()
    weave = _crossing_speeds(np.array(_quadratic_roots_u(r0, r1, r2)))
    capsize = _crossing_speeds(_linear_root(c.e0, c.e2))
    # The weave speed is where R turns positive with rising speed (the weave pair
    # becomes stable); the capsize speed is where E turns negative (a real root
    # becomes positive). Other zero crossings stay in the lists.
    slope_r = [float(r1 + 2 * r2 * v * v) for v in weave]
    # R also vanishes where two *real* roots sum to zero (s and -s): no oscillation
    # crosses the imaginary axis there, so it is no weave speed.
    weave_up = [v for v, d in zip(weave, slope_r, strict=True) if d > 0 and _is_hopf(c, v)]
    osc_down = [v for v, d in zip(weave, slope_r, strict=True) if d < 0 and _is_hopf(c, v)]
    capsize_down = [v for v in capsize if float(c.e2) < 0]
    return _finish(c, ranges, tests, weave, capsize, weave_up, osc_down, capsize_down,
                   steer_spring, steer_damper)  # fmt: skip


def _finish(c, ranges, tests, weave, capsize, weave_up, osc_down, capsize_down, spring, damper):
    ends = [x for r in ranges for x in r if x is not None] + weave + capsize
    crossings = [
        (crossing(c, lo, lt, True), None if hi is None else crossing(c, hi, ht, False))
        for (lo, hi), (lt, ht) in zip(ranges, tests, strict=True)
    ]
    vmax = 10.0 * max([1.0, *ends])
    return StabilitySummary(
        stable_ranges=ranges,
        limiting_tests=tests,
        rh_zero_speeds=weave,
        e_zero_speeds=capsize,
        bifurcation_speeds=_bifurcation_speeds(c, vmax),
        coefficients={k: float(v) for k, v in c.as_dict().items()},
        weave_stabilising_speeds=weave_up,
        capsize_destabilising_speeds=capsize_down,
        oscillation_destabilising_speeds=osc_down,
        steer_spring=float(spring),
        steer_damper=float(damper),
        end_crossings=crossings,
    )
