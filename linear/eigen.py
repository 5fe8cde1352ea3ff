"""Eigenvalues and eigenvectors of the linear bicycle for many speeds at once.

The four eigenvalues at speed ``v`` are the roots of the quartic
``A s^4 + B s^3 + C s^2 + D s + E`` (:mod:`linear.polynomial`). They are computed in
closed form (Ferrari), vectorised over speeds, given their exact real/conjugate
structure from the sign of the discriminant, and polished by Newton's method to full
double precision. Eigenvectors come from the 2x2 matrix ``P(s) = M s^2 + v C1 s +
g K0 + v^2 K2``, whose null space is one-dimensional at a simple root.

Mode names and column order
    Columns are ``MODE_NAMES = ("weave", "weave", "capsize", "castor")``.

    * Two real roots and a complex pair: weave is the pair (column 0 with ``Im > 0``,
      column 1 its conjugate); capsize is the larger real root, castor the smaller.
    * Four real roots (below the bifurcation speed, about 0.684 m/s for the
      benchmark): the weave columns hold the two real branches that join into the weave
      pair at the end of this interval of speeds (for the benchmark the two largest;
      for other bicycles it can be another adjacent pair), column 0 the larger; then
      the other two, larger first, as capsize and castor.
    * Two complex pairs (not met by the benchmark in 0-10 m/s): weave is the pair that
      stays complex where the interval meets one of two real roots and a pair, followed
      continuously through the interval (so the names do not swap where the pairs'
      imaginary parts cross); capsize holds the other with ``Im > 0``, castor its
      conjugate — capsize and castor have merged into one oscillation. Without such an
      end, the pair of larger imaginary part.

    The ends of those intervals are found on a fixed grid of |v| from 0 to 30 m/s
    (0.01 m/s; ``_SCAN``), so the names at a speed never depend on the other speeds asked
    for. The rule makes every column continuous in speed through the bifurcation (two
    real roots meet and leave as a conjugate pair) and through zero crossings (capsize
    near 6.02 m/s for the benchmark), which is tested on a fine sweep. For some
    bicycles far from the benchmark no naming can be continuous at every speed: where
    one pair splits into two real roots and a different pair of real roots later merges,
    the complex pair called weave above the merger is another branch than the one below
    the split, and the names change there (measured: 4 of 150 bicycles with 12 %
    random changes of the benchmark's parameters, 34 of 150 with 35 % changes and
    trail and head angle far from it, all eigenvalues themselves exact).

Eigenvector normalisation
    ``q0 = [phi0, delta0]`` of unit Euclidean norm with ``phi0`` real and non-negative
    (the lean is the phase reference); the state eigenvector is
    ``[phi0, delta0, s phi0, s delta0]`` (:data:`linear.conventions.STATE_NAMES`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .canonical import CanonicalMatrices, Params, canonical
from .polynomial import StabilityCoefficients, coefficients

__all__ = [
    "null_vectors",
    "MODE_NAMES",
    "Eigen",
    "quartic_roots",
    "eigenvalues",
    "eigen",
    "eigenvectors",
    "structure",
]

MODE_NAMES: tuple[str, ...] = ("weave", "weave", "capsize", "castor")


def _cbrt_complex(z: np.ndarray) -> np.ndarray:
    r = np.cbrt(np.abs(z))
    return r * np.exp(1j * np.angle(z) / 3.0)


def _discriminant(a, b, c, d, e):
    """Discriminant of the quartic a s^4 + b s^3 + c s^2 + d s + e."""
    return (
        256 * a**3 * e**3
        - 192 * a**2 * b * d * e**2
        - 128 * a**2 * c**2 * e**2
        + 144 * a**2 * c * d**2 * e
        - 27 * a**2 * d**4
        + 144 * a * b**2 * c * e**2
        - 6 * a * b**2 * d**2 * e
        - 80 * a * b * c**2 * d * e
        + 18 * a * b * c * d**3
        + 16 * a * c**4 * e
        - 4 * a * c**3 * d**2
        - 27 * b**4 * e**2
        + 18 * b**3 * c * d * e
        - 4 * b**3 * d**3
        - 4 * b**2 * c**3 * e
        + b**2 * c**2 * d**2
    )


def structure(coef: np.ndarray) -> np.ndarray:
    """Number of real roots (0, 2 or 4) of quartics ``coef[..., :] = [A, B, C, D, E]``.

    From the signs of the discriminant and of Ferrari's ``P = 8AC - 3B^2`` and
    ``D0 = 64A^3E - 16A^2C^2 + 16AB^2C - 16A^2BD - 3B^4``. A double root (discriminant
    exactly zero) counts as two real roots.

    Parameters
    ----------
    coef : ndarray, shape (..., 5)
        Quartic coefficients ``[A, B, C, D, E]``, highest power first.
    """
    a, b, c, d, e = np.moveaxis(np.asarray(coef, dtype=float), -1, 0)
    disc = _discriminant(a, b, c, d, e)
    p = 8 * a * c - 3 * b * b
    d0 = 64 * a**3 * e - 16 * a * a * c * c + 16 * a * b * b * c - 16 * a * a * b * d - 3 * b**4
    four = (p < 0) & (d0 < 0)
    return np.where(disc < 0, 2, np.where(four, 4, np.where(disc > 0, 0, 2)))


def _ferrari(coef: np.ndarray) -> np.ndarray:
    """Unordered complex roots of quartics (closed form, about 1e-8 relative)."""
    a, b, c, d, e = np.moveaxis(coef.astype(complex), -1, 0)
    b, c, d, e = b / a, c / a, d / a, e / a
    shift = b / 4
    p = c - 3 * b * b / 8
    q = d - b * c / 2 + b**3 / 8
    r = e - b * d / 4 + b * b * c / 16 - 3 * b**4 / 256
    # Resolvent cubic in m: 8 m^3 + 8 p m^2 + (2 p^2 - 8 r) m - q^2 = 0
    aa, bb, cc = p, (p * p / 4 - r), -q * q / 8  # monic: m^3 + aa m^2 + bb m + cc
    pp = bb - aa * aa / 3
    qq = 2 * aa**3 / 27 - aa * bb / 3 + cc
    sq = np.sqrt(qq * qq / 4 + pp**3 / 27)
    u1 = _cbrt_complex(-qq / 2 + sq)
    u2 = _cbrt_complex(-qq / 2 - sq)
    uu = np.where(np.abs(u1) >= np.abs(u2), u1, u2)
    safe = np.where(uu == 0, 1.0, uu)
    omega = np.exp(2j * np.pi / 3)
    cands = np.stack(
        [uu * omega**k - np.where(uu == 0, 0, pp / (3 * safe * omega**k)) for k in range(3)]
    )
    cands = cands - aa / 3
    m = np.take_along_axis(cands, np.argmax(np.abs(cands), axis=0)[None], axis=0)[0]
    m = np.where(m == 0, 1e-300, m)
    s2m = np.sqrt(2 * m)
    t = q / s2m
    r1 = np.sqrt(-(2 * p + 2 * m + 2 * t))
    r2 = np.sqrt(-(2 * p + 2 * m - 2 * t))
    roots = np.stack([(s2m + r1) / 2, (s2m - r1) / 2, (-s2m + r2) / 2, (-s2m - r2) / 2], axis=-1)
    return roots - shift[..., None]


def _horner(coef: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Polynomial value and derivative at ``z`` (coef broadcast against z[..., k])."""
    p = np.zeros_like(z)
    dp = np.zeros_like(z)
    for k in range(coef.shape[-1]):
        dp = dp * z + p
        p = p * z + coef[..., k, None]
    return p, dp


def _polish(coef: np.ndarray, z: np.ndarray, steps: int = 3) -> np.ndarray:
    for _ in range(steps):
        p, dp = _horner(coef, z)
        ok = dp != 0
        step = np.where(ok, p / np.where(ok, dp, 1.0), 0.0)
        z_new = z - step
        p_new, _ = _horner(coef, z_new)
        z = np.where(np.abs(p_new) <= np.abs(p), z_new, z)
    return z


def quartic_roots(coef: np.ndarray) -> np.ndarray:
    """Roots of real quartics in mode order (see the module docstring).

    Parameters
    ----------
    coef : ndarray, shape (..., 5)
        ``[A, B, C, D, E]`` with ``A != 0``.

    Returns
    -------
    ndarray of complex, shape (..., 4)
        Roots in the column order of :data:`MODE_NAMES`, polished to full precision;
        real roots have an imaginary part of exactly zero and complex roots come in
        exact conjugate pairs.
    """
    coef = np.asarray(coef, dtype=float)
    raw = _ferrari(coef)
    nreal = structure(coef)
    # Sort by |Im| so that the nreal most nearly real roots come first.
    order = np.argsort(np.abs(raw.imag), axis=-1, kind="stable")
    z = np.take_along_axis(raw, order, axis=-1)
    out = np.empty_like(z)

    # Four real roots: polish on the real line, sort descending.
    re4 = np.sort(_polish(coef, z.real.copy()), axis=-1)[..., ::-1]
    # Two real roots + one pair.
    re2 = _polish(coef, z[..., :2].real.copy())
    re2 = np.sort(re2, axis=-1)[..., ::-1]
    pair = z[..., 2:]
    top = np.where(pair[..., 0].imag >= 0, pair[..., 0], pair[..., 1])
    top = 0.5 * (top + np.conj(np.where(pair[..., 0].imag >= 0, pair[..., 1], pair[..., 0])))
    top = _polish(coef, top[..., None])[..., 0]
    top = top.real + 1j * np.abs(top.imag)
    # No real roots: two pairs; the upper root of each is among the two of largest Im.
    upper = np.take_along_axis(raw, np.argsort(-raw.imag, axis=-1)[..., :2], axis=-1)
    upper = _polish(coef, upper)
    upper = upper.real + 1j * np.abs(upper.imag)
    big = np.argmax(upper.imag, axis=-1)[..., None]
    w0 = np.take_along_axis(upper, big, axis=-1)[..., 0]
    o0 = np.take_along_axis(upper, 1 - big, axis=-1)[..., 0]

    c4 = nreal == 4
    c2 = nreal == 2
    out[..., 0] = np.where(c4, re4[..., 0], np.where(c2, top, w0))
    out[..., 1] = np.where(c4, re4[..., 1], np.where(c2, np.conj(top), np.conj(w0)))
    out[..., 2] = np.where(c4, re4[..., 2], np.where(c2, re2[..., 0], o0))
    out[..., 3] = np.where(c4, re4[..., 3], np.where(c2, re2[..., 1], np.conj(o0)))
    return out


def _quadratic_roots(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Roots of ``s^2 + p s + q``: (real?, larger or upper root, other root)."""
    disc = p * p - 4.0 * q
    real = disc >= 0
    sq = np.sqrt(np.abs(disc))
    big = -0.5 * (p + np.copysign(sq, p))
    small = np.divide(q, big, out=np.zeros_like(big), where=big != 0)
    hi = np.maximum(big, small)
    lo = np.minimum(big, small)
    upper = np.where(real, hi, -0.5 * p) + 1j * np.where(real, 0.0, 0.5 * sq)
    other = np.where(real, lo, -0.5 * p) - 1j * np.where(real, 0.0, 0.5 * sq)
    return real, upper, other


def _assemble(f1: tuple, f2: tuple) -> np.ndarray:
    """Mode-ordered roots from two quadratic factors (see the module docstring)."""
    real1, u1, o1 = f1
    real2, u2, o2 = f2
    # The pair that is the weave: the complex factor; of two complex factors the one
    # with the larger imaginary part; of two real factors, resolved by sorting below.
    first_is_weave = np.where(real1 == real2, u1.imag >= u2.imag, ~real1)
    wu = np.where(first_is_weave, u1, u2)
    wo = np.where(first_is_weave, o1, o2)
    cu = np.where(first_is_weave, u2, u1)
    co = np.where(first_is_weave, o2, o1)
    out = np.stack([wu, wo, cu, co], axis=-1)
    both_real = real1 & real2
    if np.any(both_real):
        out[both_real] = -np.sort(-out[both_real].real, axis=-1)
    return out


def _factor_newton(
    quart: np.ndarray, p1: np.ndarray, q1: np.ndarray, steps: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Newton's method for ``s^4+b s^3+c s^2+d s+e = (s^2+p1 s+q1)(s^2+p2 s+q2)``."""
    a = quart[..., 0]
    b, c, d, e = (quart[..., k] / a for k in range(1, 5))
    for _ in range(steps):
        p2 = b - p1
        q2 = c - q1 - p1 * p2
        f1 = p1 * q2 + p2 * q1 - d
        f2 = q1 * q2 - e
        j11 = q2 + p1 * (p1 - p2) - q1
        j12 = p2 - p1
        j21 = q1 * (p1 - p2)
        j22 = q2 - q1
        det = j11 * j22 - j12 * j21
        det = np.where(det == 0, np.inf, det)
        p1 = p1 - (f1 * j22 - f2 * j12) / det
        q1 = q1 - (j11 * f2 - j21 * f1) / det
    p2 = b - p1
    q2 = c - q1 - p1 * p2
    scale = np.abs(d) + np.abs(e) + np.abs(c) + 1.0
    resid = (np.abs(p1 * q2 + p2 * q1 - d) + np.abs(q1 * q2 - e)) / scale
    return p1, q1, p2, q2, resid


#: Above this many speeds, :func:`eigenvalues` seeds a quadratic-factor Newton method
#: from exact roots on a coarse grid instead of solving every quartic in closed form.
SWEEP_THRESHOLD = 512
_SWEEP_NODES = 257
_SWEEP_STEPS = 4


def _sweep_roots(coef: StabilityCoefficients, v: np.ndarray, memo: dict) -> np.ndarray:
    nodes = np.linspace(v.min(), v.max(), _SWEEP_NODES)
    z = _relabel(coef, nodes, quartic_roots(coef.quartic(nodes)), memo)
    p1n = -(z[:, 0] + z[:, 1]).real
    q1n = (z[:, 0] * z[:, 1]).real
    quart = coef.quartic(v)
    p1, q1, p2, q2, resid = _factor_newton(
        quart, np.interp(v, nodes, p1n), np.interp(v, nodes, q1n), _SWEEP_STEPS
    )
    out = _assemble(_quadratic_roots(p1, q1), _quadratic_roots(p2, q2))
    bad = ~(resid < 1e-13)
    if np.any(bad):
        out[bad] = quartic_roots(quart[bad])
    return out


#: Speeds (m/s) scanned for the ends of four-real-root intervals: a fixed grid, so that
#: the names at a speed do not depend on which other speeds are asked for.
_SCAN = np.linspace(0.0, 30.0, 3001)


def _four_real_ends(
    coef: StabilityCoefficients, memo: dict
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where on ``_SCAN`` four real roots begin or end.

    Returns the grid cells of the changes (between ``grid[k]`` and ``grid[k+1]``), the
    merging pair at each, and whether each change opens a four-real interval. Kept in
    ``memo`` (one bicycle): a sweep asks for it twice.
    """
    if "four" in memo:
        return memo["four"]
    grid = _SCAN
    four = structure(coef.quartic(grid)) == 4
    change = np.flatnonzero(four[:-1] != four[1:])  # between grid[k] and grid[k+1]
    pair_at = np.zeros(0, dtype=int)
    if change.size:
        lo, hi = grid[change].copy(), grid[change + 1].copy()
        lo_four = four[change]
        for _ in range(12):  # bisect each change of structure to ~2e-6 m/s
            mid = 0.5 * (lo + hi)
            same = (structure(coef.quartic(mid)) == 4) == lo_four
            lo = np.where(same, mid, lo)
            hi = np.where(same, hi, mid)
        inside = np.where(lo_four, lo, hi)  # the four-real side of each end
        r = np.sort(quartic_roots(coef.quartic(inside)).real, axis=-1)[..., ::-1]
        pair_at = np.argmin(-np.diff(r, axis=-1), axis=-1)  # smallest gap: merging pair
    memo["four"] = change, pair_at, ~four[change]
    return memo["four"]


def _weave_pairs(coef: StabilityCoefficients, v: np.ndarray, memo: dict) -> np.ndarray:
    """For speeds with four real roots: which adjacent pair of them is the weave.

    Returns ``i`` per speed such that the weave is the ``i``-th and ``(i+1)``-th largest
    real root: the pair that merges into the complex weave pair at an end of the
    four-real interval of ``|v|`` containing the speed (its upper end when that is a
    merger, else its lower end), found on the fixed grid ``_SCAN`` and bisected. Real
    roots cannot pass each other without merging, so the order found at that end holds
    across the interval. ``0`` (the two largest, as for the benchmark below 0.684 m/s)
    where no end is found. At ``-v`` the roots are those at ``v`` negated (``B`` and
    ``D`` are odd in ``v``), so the index becomes ``2 - i``.
    """
    grid = _SCAN
    change, pair_at, opens = _four_real_ends(coef, memo)
    out = np.zeros(v.shape, dtype=int)
    if change.size == 0:
        return out
    u = np.minimum(np.abs(v), grid[-1])
    k = np.clip(np.searchsorted(grid, u, side="right") - 1, 0, grid.size - 2)
    j_up = np.searchsorted(change, k)  # first end at or above the speed's grid cell
    # A four-real speed in the cell where its interval opens lies above that opening:
    # its interval's upper end is the next change.
    jc = np.minimum(j_up, change.size - 1)
    j_up = j_up + ((j_up < change.size) & (change[jc] == k) & opens[jc])
    has_up = j_up < change.size
    out[has_up] = pair_at[j_up[has_up]]
    use_dn = ~has_up & (j_up >= 1)
    out[use_dn] = pair_at[j_up[use_dn] - 1]
    return np.where(v < 0, 2 - out, out)


def _two_pair_scan(coef: StabilityCoefficients, memo: dict):
    """The two-pair intervals on ``_SCAN``, followed from node to node (see below).

    Returns the two upper roots per node, the parity of their swaps from node 0, the
    interval id per node (0 outside), and per interval its reference node and the
    weave's upper root there (NaN without an end that names it). Kept in ``memo``.
    """
    if "two" in memo:
        return memo["two"]
    grid = _SCAN
    roots = quartic_roots(coef.quartic(grid))
    zero = np.all(roots.imag != 0.0, axis=-1)
    up = roots[:, [0, 2]]  # the two upper roots (Im > 0), ordered by Im
    same = np.abs(up[1:, 0] - up[:-1, 0]) + np.abs(up[1:, 1] - up[:-1, 1])
    cross = np.abs(up[1:, 0] - up[:-1, 1]) + np.abs(up[1:, 1] - up[:-1, 0])
    swap = np.concatenate([[0], np.cumsum(cross < same)])  # parity of swaps from node 0
    # Interval id of each node: consecutive two-pair nodes share one.
    start = zero & ~np.concatenate([[False], zero[:-1]])
    ident = np.cumsum(start) * zero
    n_int = int(ident.max())
    ref = np.full(n_int + 1, np.nan + 0j)  # weave root at each interval's reference node
    ref_node = np.zeros(n_int + 1, dtype=int)
    for j in range(1, n_int + 1):
        nodes = np.flatnonzero(ident == j)
        for end, out_node in ((nodes[-1], nodes[-1] + 1), (nodes[0], nodes[0] - 1)):
            if 0 <= out_node < grid.size and np.sum(roots[out_node].imag == 0.0) == 2:
                w = roots[out_node, 0]  # the complex pair there is the weave
                pick = int(np.argmin(np.abs(up[end] - w)))
                ref[j], ref_node[j] = up[end, pick], end
                break
    memo["two"] = up, swap, ident, ref, ref_node
    return memo["two"]


def _weave_roots_two_pairs(coef: StabilityCoefficients, v: np.ndarray, memo: dict) -> np.ndarray:
    """For speeds with two complex pairs: the weave's upper root at the nearest grid node.

    The weave is the pair that stays complex where the interval of two pairs (of ``|v|``,
    on the grid ``_SCAN``) meets one of two real roots and a pair: its upper end if that
    is such a meeting, else its lower end. Inside the interval the two pairs are followed
    from node to node (each node's two upper roots matched to the previous node's, so a
    crossing of their imaginary parts does not swap the names). NaN where the interval
    has no such end.
    """
    grid = _SCAN
    up, swap, ident, ref, ref_node = _two_pair_scan(coef, memo)
    u = np.minimum(np.abs(v), grid[-1])
    h = grid[1] - grid[0]
    with np.errstate(invalid="ignore"):
        k = np.clip(np.rint(u / h).astype(int), 0, grid.size - 1)
        lower = np.clip(np.floor(u / h).astype(int), 0, grid.size - 1)
    other = np.where(k == lower, np.minimum(lower + 1, grid.size - 1), lower)
    k = np.where(ident[k] > 0, k, other)  # the node of the speed's cell inside an interval
    j = ident[k]
    out = np.full(v.shape, np.nan + 0j)
    ok = (j > 0) & ~np.isnan(ref[j].real)
    if np.any(ok):
        jr, kr = j[ok], k[ok]
        pick_ref = np.argmin(np.abs(up[ref_node[jr]] - ref[jr][:, None]), axis=-1)
        pick = (pick_ref + swap[kr] - swap[ref_node[jr]]) % 2
        w = up[kr, pick]
        out[ok] = np.where(v[ok] < 0, -np.conj(w), w)
    return out


def _relabel(
    coef: StabilityCoefficients, v: np.ndarray, roots: np.ndarray, memo: dict
) -> np.ndarray:
    """Names at speeds where the structure of the roots alone does not give them.

    Four real roots: the weave branches first (:func:`_weave_pairs`). Two complex pairs:
    the weave is the pair followed continuously from where it is the only pair
    (:func:`_weave_roots_two_pairs`).
    """
    out = roots
    # In the structural order four real roots have a real column 0, two pairs a complex
    # column 2 (one column each is enough, and cheap on long sweeps).
    four = roots[..., 0].imag == 0.0
    if np.any(four):
        pair = _weave_pairs(coef, v[four], memo)
        if np.any(pair):
            r = np.sort(roots[four].real, axis=-1)[..., ::-1]
            idx = np.arange(4)
            # the pair first, the rest after, each in descending order
            order = np.where((idx == pair[:, None]) | (idx == pair[:, None] + 1), idx - 10, idx)
            out = out.copy()
            out[four] = np.take_along_axis(r, np.argsort(order, axis=-1, kind="stable"), -1)
    two = roots[..., 2].imag != 0.0
    if np.any(two):
        w = _weave_roots_two_pairs(coef, v[two], memo)
        rows = roots[two]
        upper = rows[:, [0, 2]]
        pick = np.argmin(np.abs(upper - w[:, None]), axis=-1)
        swap = ~np.isnan(w.real) & (pick == 1)
        if np.any(swap):
            out = out.copy()
            idx = np.flatnonzero(two)[swap]
            out[idx] = rows[swap][:, [2, 3, 0, 1]]
    return out


def eigenvalues(p: Params | StabilityCoefficients, speeds: float | np.ndarray) -> np.ndarray:
    """Eigenvalues of the linear bicycle at many speeds.

    Parameters
    ----------
    p : ParameterSet, mapping, or StabilityCoefficients
        One bicycle.
    speeds : float or array_like
        Forward speeds ``v`` (m/s).

    Returns
    -------
    ndarray of complex, shape (n_speeds, 4)
        Eigenvalues (1/s) in the column order of :data:`MODE_NAMES`.
    """
    coef = p if isinstance(p, StabilityCoefficients) else coefficients(p)
    v = np.atleast_1d(np.asarray(speeds, dtype=float))
    memo: dict = {}
    if v.size > SWEEP_THRESHOLD and v.ndim == 1:
        return _relabel(coef, v, _sweep_roots(coef, v, memo), memo)
    return _relabel(coef, v, quartic_roots(coef.quartic(v)), memo)


def eigenvectors(m: CanonicalMatrices, speeds: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """State eigenvectors for given eigenvalues.

    Parameters
    ----------
    m : CanonicalMatrices
        Matrices of one bicycle.
    speeds : ndarray, shape (n,)
        Speeds (m/s).
    lam : ndarray of complex, shape (n, 4)
        Eigenvalues (1/s) at those speeds.

    Returns
    -------
    ndarray of complex, shape (n, 4, 4)
        ``vec[i, :, k]`` is the eigenvector of ``lam[i, k]`` in the state order
        ``[phi, delta, phi_dot, delta_dot]``, normalised as in the module docstring.
    """
    v = np.asarray(speeds, dtype=float)[:, None, None, None]
    s = lam[:, :, None, None]
    g = np.asarray(m.g)
    pm = m.M * s**2 + v * m.C1 * s + g * m.K0 + v**2 * m.K2  # (n, 4, 2, 2)
    return null_vectors(pm, lam)


def null_vectors(pm: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Normalised state eigenvectors from the 2x2 pencils ``P(lam)`` at their roots.

    Parameters
    ----------
    pm : ndarray of complex, shape (n, 4, 2, 2)
        ``P(s) = M s^2 + C s + K`` evaluated at each eigenvalue (N m/rad).
    lam : ndarray of complex, shape (n, 4)
        The eigenvalues (1/s).

    Returns
    -------
    ndarray of complex, shape (n, 4, 4)
        As :func:`eigenvectors`.
    """
    cand1 = np.stack([-pm[..., 0, 1], pm[..., 0, 0]], axis=-1)
    cand2 = np.stack([pm[..., 1, 1], -pm[..., 1, 0]], axis=-1)
    n1 = np.linalg.norm(cand1, axis=-1)
    n2 = np.linalg.norm(cand2, axis=-1)
    q = np.where((n1 >= n2)[..., None], cand1, cand2)
    nrm = np.linalg.norm(q, axis=-1, keepdims=True)
    q = q / np.where(nrm == 0, 1.0, nrm)
    ref = np.where(np.abs(q[..., 0]) > 1e-14, q[..., 0], q[..., 1])
    q = q * (np.abs(ref) / np.where(ref == 0, 1.0, ref))[..., None]
    full = np.concatenate([q, lam[..., None] * q], axis=-1)  # (n, 4, 4): mode, state
    return np.swapaxes(full, -1, -2)


@dataclass(frozen=True)
class Eigen:
    """Eigen-analysis of one bicycle on a set of speeds.

    Attributes
    ----------
    speeds : ndarray, shape (n,)
        Forward speeds (m/s).
    values : ndarray of complex, shape (n, 4)
        Eigenvalues (1/s), columns as :data:`MODE_NAMES`.
    vectors : ndarray of complex, shape (n, 4, 4)
        State eigenvectors, ``vectors[i, :, k]`` for ``values[i, k]``.
    nreal : ndarray of int, shape (n,)
        Number of real eigenvalues at each speed.
    modes : tuple of str
        Mode name of each column of ``values`` (:data:`MODE_NAMES`).
    """

    speeds: np.ndarray
    values: np.ndarray
    vectors: np.ndarray
    nreal: np.ndarray

    modes: tuple[str, ...] = MODE_NAMES


def eigen(p: Params, speeds: float | np.ndarray) -> Eigen:
    """Eigenvalues and eigenvectors of one bicycle at many speeds.

    Parameters
    ----------
    p : ParameterSet or mapping
        One bicycle.
    speeds : float or array_like
        Speeds (m/s).

    Returns
    -------
    Eigen
    """
    m = canonical(p)
    coef = coefficients(m)
    v = np.atleast_1d(np.asarray(speeds, dtype=float))
    lam = eigenvalues(coef, v)
    nreal = np.sum(lam.imag == 0, axis=-1)
    return Eigen(speeds=v, values=lam, vectors=eigenvectors(m, v, lam), nreal=nreal)
