"""Uncertainty of the self-stable speed range and the eigenvalues of a measured bicycle.

Two estimates side by side, from the parameters' standard uncertainties
(:attr:`linear.parameters.ParameterSet.uncertainties`, e.g. the ``+/-`` values of a
BicycleParameters file) or a full covariance (:class:`linear.bicycleparameters.MeasuredBicycle`):

First order (linear propagation)
    The weave speed (the lower end of the lowest stable interval, where the Hurwitz test
    ``R`` vanishes) and the capsize speed (its upper end, where ``E`` vanishes) are roots
    of polynomials in ``u = v^2`` whose coefficients are closed-form functions of the
    parameters; their exact derivatives come from implicit differentiation
    (:func:`design.sensitivity.end_gradients`). An eigenvalue ``s`` is a simple root of
    the characteristic polynomial ``P(s; p) = A s^4 + B s^3 + C s^2 + D s + E``, so
    ``ds/dp = -(dP/dp)(s) / P'(s)``, with the derivatives of the coefficients by
    complex-step differentiation of :func:`design.papadopoulos.coefficients` (exact to
    rounding). Then ``std = sqrt(g^T Sigma g)`` and the 95 % interval is
    ``nominal +- 1.96 std``. The real and imaginary parts of an eigenvalue get their own
    standard deviations; at a double root (the bifurcation, where two real roots meet)
    the derivative is infinite.

Monte Carlo
    ``samples`` draws of the parameters from a normal distribution with mean at the
    nominal values: **independent** errors with the given standard deviations unless a
    covariance is given (``MeasuredBicycle.covariance`` from an ``uncertainties``
    mapping, or ``covariance=``), drawn as ``x = mu + V sqrt(w) z`` from the eigen
    decomposition ``Sigma = V diag(w) V^T`` (valid for a singular covariance). Draws are
    not validated (a sample may break a triangle inequality by a hair: the linear
    equations do not care). Each draw's stable ranges are computed exactly and all at
    once (:func:`linear.stability.stable_ranges` on arrays); the weave and capsize speeds
    are those of the lowest stable interval where its ends are ``R = 0`` and ``E = 0``.
    The statistics are over the draws where the speed exists (``defined`` is that
    fraction; a draw that is nowhere stable has neither); the 95 % interval is the
    2.5 and 97.5 percentiles. The probability of self-stability at a speed is the
    fraction of all draws that are stable there. Eigenvalue bands are the 2.5 and 97.5
    percentiles of the real and imaginary parts over the first ``band_samples`` draws;
    their columns are in the structural order of :func:`linear.eigen.quartic_roots`
    (weave: the complex pair; capsize the larger real root), which agrees with
    :data:`linear.eigen.MODE_NAMES` wherever the roots are two real and a pair.

Everything is vectorised: 10^5 draws of one bicycle take about 0.5 s
(``benchmarks/bench_uncertainty.py``). The random stream depends only on ``seed``: the
same call gives bitwise the same result.

Computing only: the plots are in :mod:`whipple.pictures.uncertainty_plots`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from whipple.design import papadopoulos as pap
from whipple.design.sensitivity import end_gradients
from whipple.errors import InputError
from whipple.jsonsafe import finite_or_none
from whipple.linear.bicycleparameters import MeasuredBicycle
from whipple.linear.eigen import MODE_NAMES, eigenvalues, quartic_roots
from whipple.linear.parameters import PARAMETER_NAMES, ParameterSet
from whipple.linear.polynomial import StabilityCoefficients, coefficients
from whipple.linear.stability import TESTS, stable_ranges

__all__ = [
    "Z95",
    "Estimate",
    "Uncertainty",
    "covariance_of",
    "draw",
    "critical_speeds",
    "eigenvalue_gradients",
    "uncertainty",
]

#: Two-sided 95 % quantile of the standard normal distribution.
Z95 = 1.959963984540054
_RH, _E = TESTS.index("RH"), TESTS.index("E")
_STEP = 1e-30


@dataclass(frozen=True)
class Estimate:
    """Statistics of one uncertain speed (m/s).

    Attributes
    ----------
    mean, std : float
        Mean and standard deviation (m/s); first order: the nominal value and the
        linearly propagated deviation. NaN where the speed does not exist.
    low, high : float
        95 % interval (m/s): first order ``mean -+ 1.96 std``; Monte Carlo the 2.5 and
        97.5 percentiles.
    defined : float
        Fraction of draws in which the speed exists (Monte Carlo); 1 or 0 (first order).
    """

    mean: float
    std: float
    low: float
    high: float
    defined: float

    def as_dict(self) -> dict[str, float | None]:
        """JSON-ready dict (NaN as ``None``)."""
        return {
            k: finite_or_none(getattr(self, k)) for k in ("mean", "std", "low", "high", "defined")
        }


@dataclass(frozen=True)
class Uncertainty:
    """Uncertainty of the stable range and eigenvalues of one bicycle.

    Attributes
    ----------
    bike : ParameterSet
        Nominal bicycle.
    sigmas : dict of str to float
        Standard deviation of each uncertain parameter (its unit).
    correlated : bool
        Whether the Monte Carlo draws carried correlations (else independent errors).
    samples : int
        Number of Monte Carlo draws.
    seed : int
        Seed of the random stream (:func:`numpy.random.default_rng`).
    nominal : dict of str to float
        ``weave`` and ``capsize`` speeds (m/s) of the nominal bicycle, NaN where absent.
    first_order, monte_carlo : dict of str to Estimate
        ``weave`` and ``capsize`` speeds by each method.
    variance_shares : dict of str to dict of str to float
        For ``weave`` and ``capsize``: each parameter's share of the first-order variance
        (independent errors; sums to 1), largest first.
    nowhere_stable : float
        Fraction of draws that are stable at no speed.
    speeds : ndarray, shape (n,)
        Speeds (m/s) of the probabilities and eigenvalue bands.
    p_stable : ndarray, shape (n,)
        Probability (Monte Carlo) that the bicycle is self-stable at each speed.
    p_stable_first_order : ndarray, shape (n,)
        The same from normal weave and capsize speeds of first-order mean and deviation:
        ``Phi((v - v_w) / s_w) - Phi((v - v_c) / s_c)`` (the weave speed below the
        capsize speed in almost every draw).
    eigenvalues : ndarray of complex, shape (n, 4)
        Nominal eigenvalues (1/s), columns :data:`linear.eigen.MODE_NAMES`.
    eig_std : ndarray of complex, shape (n, 4)
        First-order standard deviations: of the real parts in ``.real``, of the
        imaginary parts in ``.imag`` (1/s).
    band_low, band_high : ndarray of complex, shape (n, 4)
        Monte Carlo 2.5 and 97.5 percentiles of the real parts (``.real``) and the
        imaginary parts (``.imag``) (1/s).
    band_samples : int
        Draws used for the bands.
    covariance : ndarray, shape (26, 26)
        Covariance of the parameter errors used (order
        :data:`linear.parameters.PARAMETER_NAMES`).
    """

    bike: ParameterSet
    sigmas: dict[str, float]
    correlated: bool
    samples: int
    seed: int
    nominal: dict[str, float]
    first_order: dict[str, Estimate]
    monte_carlo: dict[str, Estimate]
    variance_shares: dict[str, dict[str, float]]
    nowhere_stable: float
    speeds: np.ndarray
    p_stable: np.ndarray
    p_stable_first_order: np.ndarray
    eigenvalues: np.ndarray
    eig_std: np.ndarray
    band_low: np.ndarray
    band_high: np.ndarray
    band_samples: int
    covariance: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((26, 26)))

    def as_dict(self) -> dict:
        """JSON-ready dict (the ``whipple uncertainty --json`` contract)."""

        def pairs(z: np.ndarray) -> list:
            return [[[finite_or_none(c.real), finite_or_none(c.imag)] for c in row] for row in z]

        return {
            "bike": self.bike.provenance(),
            "errors": "correlated normal" if self.correlated else "independent normal",
            "samples": self.samples,
            "seed": self.seed,
            "sigmas": self.sigmas,
            "nominal": {k: finite_or_none(v) for k, v in self.nominal.items()},
            "first_order": {k: v.as_dict() for k, v in self.first_order.items()},
            "monte_carlo": {k: v.as_dict() for k, v in self.monte_carlo.items()},
            "variance_shares": self.variance_shares,
            "nowhere_stable": self.nowhere_stable,
            "speeds": self.speeds.tolist(),
            "p_stable": self.p_stable.tolist(),
            "p_stable_first_order": self.p_stable_first_order.tolist(),
            "modes": list(MODE_NAMES),
            "eigenvalues": pairs(self.eigenvalues),
            "eigenvalue_std_first_order": pairs(self.eig_std),
            "eigenvalue_band_low": pairs(self.band_low),
            "eigenvalue_band_high": pairs(self.band_high),
            "band_samples": self.band_samples,
        }


def _split(bike: ParameterSet | MeasuredBicycle) -> tuple[ParameterSet, np.ndarray | None]:
    if isinstance(bike, MeasuredBicycle):
        return bike.params, bike.covariance
    if isinstance(bike, ParameterSet):
        return bike, None
    raise InputError(f"bike: expected a ParameterSet or MeasuredBicycle, got {type(bike)!r}")


def covariance_of(
    bike: ParameterSet | MeasuredBicycle, covariance: np.ndarray | None = None
) -> np.ndarray:
    """Covariance (26 x 26, order :data:`linear.parameters.PARAMETER_NAMES`) of the errors.

    ``covariance`` if given, else the bicycle's own (``MeasuredBicycle``), else the
    diagonal of its squared standard uncertainties (independent errors).

    Parameters
    ----------
    bike : ParameterSet or MeasuredBicycle
        The bicycle.
    covariance : ndarray, shape (26, 26), optional
        Covariance of the parameters' errors (SI units squared).

    Raises
    ------
    ValueError
        ``covariance: ...`` for a wrong shape, an asymmetric matrix, or negative
        variances; ``parameter 'NAME': ...`` for a negative or non-finite uncertainty.
    """
    p, own = _split(bike)
    n = len(PARAMETER_NAMES)
    if covariance is None:
        covariance = own
    if covariance is None:
        for k, s in p.uncertainties.items():
            if k not in PARAMETER_NAMES:
                raise InputError(f"parameter '{k}': unknown parameter with an uncertainty")
            if not (math.isfinite(s) and s >= 0.0):
                raise InputError(f"parameter '{k}': uncertainty must be >= 0, got {s!r}")
        sig = np.array([float(p.uncertainties.get(k, 0.0)) for k in PARAMETER_NAMES])
        return np.diag(sig * sig)
    cov = np.asarray(covariance, dtype=float)
    if cov.shape != (n, n):
        raise InputError(f"covariance: must have shape ({n}, {n}), got {cov.shape}")
    if not np.all(np.isfinite(cov)):
        raise InputError("covariance: must be finite")
    if not np.allclose(cov, cov.T, rtol=1e-10, atol=1e-300):
        raise InputError("covariance: must be symmetric")
    if np.any(np.diag(cov) < 0):
        k = PARAMETER_NAMES[int(np.argmin(np.diag(cov)))]
        raise InputError(f"covariance: negative variance of '{k}'")
    return 0.5 * (cov + cov.T)


def _check_count(name: str, n: object, minimum: int) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < minimum:
        raise InputError(f"{name}: must be an integer >= {minimum}, got {n!r}")
    return int(n)


def draw(
    bike: ParameterSet | MeasuredBicycle,
    samples: int,
    seed: int = 0,
    covariance: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Monte Carlo draws of the 26 parameters (normal errors, see the module docstring).

    Parameters
    ----------
    bike : ParameterSet or MeasuredBicycle
    samples : int
        Number of draws (>= 1).
    seed : int
        Seed of :func:`numpy.random.default_rng`.
    covariance : ndarray, shape (26, 26), optional
        Overrides the bicycle's (default: independent errors of its uncertainties).

    Returns
    -------
    dict of str to ndarray, shape (samples,)
        Parameter arrays keyed by symbol, SI units; parameters without uncertainty are
        constant. The draws depend only on ``seed``, ``samples`` and the covariance.
    """
    n = _check_count("samples", samples, 1)
    p, _ = _split(bike)
    cov = covariance_of(bike, covariance)
    mu = np.array([p.values[k] for k in PARAMETER_NAMES])
    rng = np.random.default_rng(seed)
    diag = not np.any(cov - np.diag(np.diag(cov)))
    if diag:
        active = np.flatnonzero(np.diag(cov) > 0)
        z = rng.standard_normal((active.size, n))
        out = {k: np.full(n, mu[i]) for i, k in enumerate(PARAMETER_NAMES)}
        for row, i in enumerate(active):
            out[PARAMETER_NAMES[i]] = mu[i] + math.sqrt(cov[i, i]) * z[row]
        return out
    w, v = np.linalg.eigh(cov)
    keep = w > max(float(w.max()), 0.0) * 1e-14
    z = rng.standard_normal((n, int(keep.sum())))
    x = mu + z @ (v[:, keep] * np.sqrt(w[keep])).T
    return {k: x[:, i] for i, k in enumerate(PARAMETER_NAMES)}


def critical_speeds(values) -> tuple[np.ndarray, np.ndarray, object]:
    """Weave and capsize speeds of many bicycles at once.

    Parameters
    ----------
    values : ParameterSet, mapping of arrays, or StabilityCoefficients

    Returns
    -------
    weave, capsize : ndarray
        Lower and upper end (m/s) of each bicycle's lowest stable interval where that end
        is ``R = 0`` (weave) or ``E = 0`` (capsize); NaN otherwise (nowhere stable, or
        another test limits the range, or no upper end).
    ranges : StabilityRanges
        All stable intervals (:func:`linear.stability.stable_ranges`).
    """
    r = stable_ranges(values)
    lo, hi = r.low[..., 0], r.high[..., 0]
    weave = np.where(r.low_test[..., 0] == _RH, lo, np.nan)
    capsize = np.where((r.high_test[..., 0] == _E) & np.isfinite(hi), hi, np.nan)
    return weave, capsize, r


def _coefficient_gradients(p: ParameterSet) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients ``a0..e2`` (Papadopoulos's scale) and their gradients (8, 26)."""
    n = len(PARAMETER_NAMES)
    base = p.values
    steps = _STEP * np.array([max(abs(base[k]), 1.0) for k in PARAMETER_NAMES])
    pert = {k: np.full(n, float(base[k]), dtype=complex) for k in PARAMETER_NAMES}
    for i, k in enumerate(PARAMETER_NAMES):
        pert[k][i] += 1j * steps[i]
    cc = pap.coefficients(pap.from_benchmark(pert)).as_dict()
    nominal = np.array([np.real(v[0]) for v in cc.values()])
    grads = np.array([np.imag(v) / steps for v in cc.values()])
    return nominal, grads


def eigenvalue_gradients(p: ParameterSet, speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and their exact derivatives with respect to every parameter.

    Parameters
    ----------
    p : ParameterSet
    speeds : ndarray, shape (n,)
        Speeds (m/s).

    Returns
    -------
    lam : ndarray of complex, shape (n, 4)
        Eigenvalues (1/s), columns :data:`linear.eigen.MODE_NAMES`.
    grad : ndarray of complex, shape (n, 4, 26)
        ``d lam / d p_j`` ((1/s) per unit of parameter ``j``, order
        :data:`linear.parameters.PARAMETER_NAMES`); infinite or NaN at a double root.
    """
    v = np.atleast_1d(np.asarray(speeds, dtype=float))
    lam = eigenvalues(p, v)
    (a0, b1, c0, c2, d1, d3, _e0, _e2), g = _coefficient_gradients(p)
    vv, s = v[:, None], lam
    a, b, c, d = a0, b1 * vv, c0 + c2 * vv**2, d1 * vv + d3 * vv**3
    dp_ds = 4 * a * s**3 + 3 * b * s**2 + 2 * c * s + d
    s3 = s[..., None]
    v3 = vv[..., None]
    dp_dp = (
        g[0] * s3**4
        + g[1] * v3 * s3**3
        + (g[2] + g[3] * v3**2) * s3**2
        + (g[4] * v3 + g[5] * v3**3) * s3
        + g[6]
        + g[7] * v3**2
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        grad = -dp_dp / dp_ds[..., None]
    return lam, grad


def _quadratic_form(g: np.ndarray, cov: np.ndarray) -> np.ndarray:
    return np.einsum("...i,ij,...j->...", g, cov, g)


def _std_of(g: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """``sqrt(g^T cov g)``; NaN where ``g`` is not finite (a double root)."""
    with np.errstate(invalid="ignore", over="ignore"):
        out = np.sqrt(np.maximum(_quadratic_form(np.where(np.isfinite(g), g, 0.0), cov), 0.0))
    return np.where(np.all(np.isfinite(g), axis=-1), out, np.nan)


def _normal_cdf(x: np.ndarray) -> np.ndarray:
    from scipy.special import ndtr

    return ndtr(x)


def _first_order_stable(v: np.ndarray, ends: dict[str, Estimate]) -> np.ndarray:
    def below(e: Estimate) -> np.ndarray:  # P(end < v)
        if not np.isfinite(e.mean):
            return np.zeros_like(v)
        if e.std == 0:
            return (v > e.mean).astype(float)
        return _normal_cdf((v - e.mean) / e.std)

    w, c = ends["weave"], ends["capsize"]
    if not np.isfinite(w.mean):
        return np.zeros_like(v)
    return np.clip(below(w) - below(c), 0.0, 1.0)


def _mc_estimate(x: np.ndarray) -> Estimate:
    ok = x[np.isfinite(x)]
    if ok.size == 0:
        return Estimate(math.nan, math.nan, math.nan, math.nan, 0.0)
    lo, hi = np.percentile(ok, [2.5, 97.5])
    return Estimate(
        float(ok.mean()),
        float(ok.std(ddof=1)) if ok.size > 1 else 0.0,
        float(lo),
        float(hi),
        float(ok.size / x.size),
    )


def _stable_at(ranges, speeds: np.ndarray) -> np.ndarray:
    """Fraction of bicycles with ``low <= v < high`` for one of their intervals, per speed."""
    order = np.argsort(speeds, kind="stable")
    v = speeds[order]
    lo, hi = ranges.low.ravel(), ranges.high.ravel()
    ok = np.isfinite(lo)
    start = np.searchsorted(v, lo[ok], side="left")
    stop = np.searchsorted(v, hi[ok], side="left")
    # The intervals of one bicycle are disjoint: counting them counts bicycles.
    diff = np.bincount(start, minlength=v.size + 1) - np.bincount(stop, minlength=v.size + 1)
    count = np.cumsum(diff)[: v.size]
    out = np.empty(v.size)
    out[order] = count / ranges.low.shape[0]
    return out


def uncertainty(
    bike: ParameterSet | MeasuredBicycle,
    samples: int = 100_000,
    seed: int = 0,
    *,
    speeds: np.ndarray | None = None,
    band_samples: int = 500,
    covariance: np.ndarray | None = None,
) -> Uncertainty:
    """First-order and Monte Carlo uncertainty of one bicycle (see the module docstring).

    Parameters
    ----------
    bike : ParameterSet or MeasuredBicycle
        Nominal values and uncertainties (``ParameterSet.uncertainties``: independent
        standard deviations) or a covariance (``MeasuredBicycle.covariance``).
    samples : int
        Monte Carlo draws (>= 2).
    seed : int
        Seed of the random stream.
    speeds : array_like, optional
        Speeds (m/s, >= 0) of the stability probabilities and eigenvalue bands; default
        0 to 10 m/s in steps of 0.1.
    band_samples : int
        Draws used for the eigenvalue bands (the first ones; >= 2).
    covariance : ndarray, shape (26, 26), optional
        Error covariance (order :data:`linear.parameters.PARAMETER_NAMES`), overriding the
        bicycle's.

    Returns
    -------
    Uncertainty

    Raises
    ------
    ValueError
        ``samples:``, ``band_samples:``, ``speeds:``, ``covariance:`` or ``parameter``
        naming the bad input.
    """
    n = _check_count("samples", samples, 2)
    nb = min(_check_count("band_samples", band_samples, 2), n)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed: must be an integer >= 0, got {seed!r}")
    v = np.linspace(0.0, 10.0, 101) if speeds is None else np.atleast_1d(speeds).astype(float)
    if v.ndim != 1 or v.size == 0 or not np.all(np.isfinite(v)) or np.any(v < 0):
        raise InputError("speeds: must be a non-empty list of finite speeds >= 0 m/s")
    p, _ = _split(bike)
    cov = covariance_of(bike, covariance)
    correlated = bool(np.any(cov - np.diag(np.diag(cov))))
    # First order: the range ends.
    ends, d_lo, d_hi = end_gradients(p)
    nominal = {
        "weave": ends.low if ends.low_test == "RH" else math.nan,
        "capsize": ends.high if ends.high_test == "E" and np.isfinite(ends.high) else math.nan,
    }
    first: dict[str, Estimate] = {}
    shares: dict[str, dict[str, float]] = {}
    for key, grad in (("weave", d_lo), ("capsize", d_hi)):
        mean = nominal[key]
        if not np.isfinite(mean):
            first[key] = Estimate(math.nan, math.nan, math.nan, math.nan, 0.0)
            shares[key] = {}
            continue
        std = float(np.sqrt(max(float(_quadratic_form(grad, cov)), 0.0)))
        first[key] = Estimate(mean, std, mean - Z95 * std, mean + Z95 * std, 1.0)
        part = grad * grad * np.diag(cov)
        total = float(part.sum())
        order = np.argsort(-part)
        shares[key] = {
            PARAMETER_NAMES[i]: float(part[i] / total) for i in order if total > 0 and part[i] > 0
        }
    # First order: eigenvalues.
    lam, grad = eigenvalue_gradients(p, v)
    eig_std = _std_of(grad.real, cov) + 1j * _std_of(grad.imag, cov)
    # Monte Carlo.
    x = draw(p, n, seed, cov)
    c = coefficients(x)
    weave, capsize, ranges = critical_speeds(c)
    mc = {"weave": _mc_estimate(weave), "capsize": _mc_estimate(capsize)}
    nowhere = float(np.mean(~np.isfinite(ranges.low[..., 0])))
    p_stable = _stable_at(ranges, v)
    sub = StabilityCoefficients(**{k: a[:nb, None] for k, a in c.as_dict().items()})
    roots = quartic_roots(sub.quartic(v))  # (nb, n_speeds, 4)
    lo_re, hi_re = np.percentile(roots.real, [2.5, 97.5], axis=0)
    lo_im, hi_im = np.percentile(roots.imag, [2.5, 97.5], axis=0)
    sigmas = {k: float(math.sqrt(cov[i, i])) for i, k in enumerate(PARAMETER_NAMES) if cov[i, i]}
    return Uncertainty(
        bike=p,
        sigmas=sigmas,
        correlated=correlated,
        samples=n,
        seed=int(seed),
        nominal=nominal,
        first_order=first,
        monte_carlo=mc,
        variance_shares=shares,
        nowhere_stable=nowhere,
        speeds=v,
        p_stable=p_stable,
        p_stable_first_order=_first_order_stable(v, first),
        eigenvalues=lam,
        eig_std=eig_std,
        band_low=lo_re + 1j * lo_im,
        band_high=hi_re + 1j * hi_im,
        band_samples=nb,
        covariance=cov,
    )
