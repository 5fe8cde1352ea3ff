"""Parameter sets whose results cannot be computed accurately are refused.

Finite but extreme parameters (a frame mass of 1e50 kg beside wheels of a few kg) make
the quartic ``A s^4 + ... + E`` of :mod:`linear.eigen` lose every digit to cancellation
or overflow, and MuJoCo's solver with them. :func:`check_computable` computes the
eigenvalues at a few speeds twice, by the closed-form quartic the rig reports and by a
QZ decomposition of the row-equilibrated pencil ``(M s^2 + v C1 s + g K0 + v^2 K2)``
(which does not form the polynomial's coefficients), and refuses the set when the two
differ by more than :data:`RTOL` relative (or either is not finite), with one line that
names the parameter farthest, in orders of magnitude, from the benchmark bicycle.

Measured on the benchmark with one mass scaled (relative eigenvalue error at 5 m/s):
``mB`` x1e9: 2e-8, x1e12: 2.5e-5, x1e15 and beyond: not finite; ``mH`` x1e12: 1.3e-6,
x1e15: 5.9e-4. :func:`models.mjcf.build` calls the check, so a simulation of such a set
is refused before anything runs.
"""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
from scipy.linalg import eig

from whipple.errors import InputError
from whipple.linear.parameters import UNITS, ParameterSet

__all__ = ["MAX_GYRATION", "RTOL", "check_computable", "check_simulable"]

#: Largest relative difference (to ``max(|lambda|, 1 1/s)``) between the two eigenvalue
#: computations that a parameter set may show.
RTOL = 1e-6
_SPEEDS = (0.5, 2.0, 5.0, 10.0)


def _reference(m, c1, k0, k2, g: float, v: float) -> np.ndarray:
    k = g * k0 + v * v * k2
    c = v * c1
    scale = np.abs(np.hstack([m, c, k])).max(axis=1)
    if not (np.isfinite(scale).all() and (scale > 0).all()):
        return np.full(4, np.nan, dtype=complex)
    s = 1.0 / scale
    m2, c2, k2_ = m * s[:, None], c * s[:, None], k * s[:, None]
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-k2_, -c2]])
    b = np.block([[np.eye(2), np.zeros((2, 2))], [np.zeros((2, 2)), m2]])
    return eig(a, b, right=False)


def _farthest(p: ParameterSet) -> str:
    from whipple.linear.parameters import load

    ref = load("benchmark").values
    best, dist = next(iter(p.values)), -1.0
    for key, val in p.values.items():
        r = ref.get(key)
        if not r or not val or key == "lambda":
            continue
        d = abs(math.log10(abs(val) / abs(r)))
        if d > dist:
            best, dist = key, d
    return best


#: Largest radius of gyration ``sqrt(I / m)`` of a body, in units of the bicycle's size
#: (the largest of ``w``, ``rR``, ``rF``), that a parameter set may give. The built-in
#: bicycles give at most 0.71. A body far beyond it (a mass of 1e-30 kg with an inertia
#: of 9 kg m^2: 3e15 m) carries inertia without mass: its gravity terms vanish beside the
#: inertial ones and the stability tests are decided by rounding ("0 m/s to 0 m/s").
MAX_GYRATION = 1e3

#: Each body's mass and the inertias that bound its radius of gyration.
_BODIES = {
    "mR": ("IRxx", "IRyy"),
    "mB": ("IBxx", "IByy", "IBzz"),
    "mH": ("IHxx", "IHyy", "IHzz"),
    "mF": ("IFxx", "IFyy"),
}


def _check_gyration(p: ParameterSet) -> None:
    """Refuse a body whose inertia needs a radius of gyration beyond :data:`MAX_GYRATION`."""
    v = p.values
    size = max(abs(float(v.get(k, 0.0))) for k in ("w", "rR", "rF"))
    worst, which = 0.0, None
    for mass, inertias in _BODIES.items():
        m = float(v.get(mass, 0.0))
        key = max(inertias, key=lambda k: abs(float(v.get(k, 0.0))))
        inertia = abs(float(v.get(key, 0.0)))
        if m <= 0.0 or inertia == 0.0 or size <= 0.0:
            continue  # a massless body: check_simulable's and validate's business
        ratio = math.sqrt(inertia / m) / size
        if ratio > worst:
            worst, which = ratio, (mass, key, inertia, ratio * size)
    if which is not None and worst > MAX_GYRATION:
        mass, key, inertia, radius = which
        raise InputError(
            f"parameter '{mass}': {v[mass]:g} kg: too small for its inertia ({key} "
            f"{inertia:g} kg m^2 needs a radius of gyration of {radius:.2g} m, over "
            f"{MAX_GYRATION:g} times the bicycle's size of {size:g} m); the stability "
            "results would be decided by rounding"
        )


def check_computable(p: ParameterSet) -> None:
    """Refuse a parameter set whose eigenvalues cannot be computed accurately.

    Also a body with inertia but (next to) no mass: a radius of gyration beyond
    :data:`MAX_GYRATION` times the bicycle's size.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.

    Raises
    ------
    ValueError
        ``parameter 'KEY': VALUE UNIT: ...`` naming the most extreme parameter.
    """
    from whipple.linear.canonical import canonical
    from whipple.linear.eigen import eigenvalues

    _check_gyration(p)
    worst = 0.0
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            cm = canonical(p)
            g = float(p.values["g"])
            fast = eigenvalues(p, np.array(_SPEEDS))
            for i, v in enumerate(_SPEEDS):
                ref = _reference(cm.M, cm.C1, cm.K0, cm.K2, g, v)
                lam = fast[i]
                if not (np.isfinite(ref).all() and np.isfinite(lam).all()):
                    worst = math.inf
                    break
                scale = np.maximum(np.abs(ref), 1.0)
                err = min(  # the best pairing of the two sets of four
                    float((np.abs(ref - lam[list(perm)]) / scale).max())
                    for perm in itertools.permutations(range(4))
                )
                worst = max(worst, err)
        except (ArithmeticError, ValueError, np.linalg.LinAlgError):
            worst = math.inf
    if worst > RTOL:
        key = _farthest(p)
        how = "not finite" if math.isinf(worst) else f"uncertain by {worst:.0e} relative"
        raise InputError(
            f"parameter '{key}': {p.values[key]:g} {UNITS.get(key, '')}".rstrip()
            + f": too extreme to compute accurately (the eigenvalues are {how}, limit "
            f"{RTOL:g}); scale the bicycle's values closer together"
        )


def check_simulable(p: ParameterSet) -> None:
    """Refuse a set that only the linear equations take (a massless or spinless body).

    :func:`linear.parameters.validate` with ``allow_massless=True`` admits a zero front
    mass or a zero wheel inertia (the report's skate bicycle, Papadopoulos 1987 Fig. 3a);
    MuJoCo and the exact model need positive masses and inertias.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.

    Raises
    ------
    ValueError
        ``parameter 'KEY': 0 UNIT: ...`` naming the first zero mass or inertia.
    """
    from whipple.linear.parameters import is_massless

    if not (getattr(p, "linear_only", False) or is_massless(p.values)):
        return
    zeros = [k for k, v in p.values.items() if k[0] in "mI" and k[-2:] != "xz" and v == 0.0]
    zero = zeros[0] if zeros else "mH"
    if str(getattr(p, "source", "")).endswith("linear only: notional wheel/frame split"):
        wheel = "F" if zero in ("mF", "IFxx", "IFyy", "mH") else "R"
        raise InputError(
            f"parameter '{zero}': 0 {UNITS.get(zero, '')}: '{p.name}' has a notional "
            "wheel/frame split (its [wheels] did not fit the 17-parameter assemblies), which "
            "the linear equations take but a nonlinear model (MuJoCo, the exact model) cannot "
            f"simulate; give [wheels] r_{wheel}, m_{wheel}, I_{wheel}xx that fit"
        )
    raise InputError(
        f"parameter '{zero}': 0 {UNITS.get(zero, '')}: '{p.name}' has a massless or "
        "spinless body, which the linear equations take but a nonlinear model (MuJoCo, "
        "the exact model) cannot simulate; give it a positive value"
    )
