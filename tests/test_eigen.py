"""Eigenvalues, eigenvectors and mode names against Meijaard 2007 Table 2 and numpy."""

from __future__ import annotations

import numpy as np
import pytest

from whipple.linear import eigen as E
from whipple.linear.eigen import MODE_NAMES, eigen, eigenvalues, quartic_roots
from whipple.linear.parameters import load
from whipple.linear.polynomial import coefficients
from whipple.linear.statespace import state_matrices


def _numpy_eigvals(p, v):
    a, _ = state_matrices(p, v)
    return np.linalg.eigvals(a)


def _table2(ref):
    rows = np.array(ref["eigenvalues_table2"]["rows"])
    expected = np.stack(
        [rows[:, 2] + 1j * rows[:, 3], rows[:, 2] - 1j * rows[:, 3], rows[:, 1], rows[:, 4]], 1
    )
    return rows[:, 0], expected


def test_table2_as_sets_to_1e12(meijaard2007):
    # Meijaard et al. 2007, Table 2: v = 1..10 m/s, 14 decimals.
    v, expected = _table2(meijaard2007)
    got = eigenvalues(load("benchmark"), v)
    for g, e in zip(got, expected, strict=True):
        np.testing.assert_allclose(np.sort_complex(g), np.sort_complex(e), rtol=0, atol=1e-12)


def test_table2_mode_columns(meijaard2007):
    # The names: weave = complex pair, capsize = -3.13 ... +0.16, castor = most negative.
    v, expected = _table2(meijaard2007)
    got = eigenvalues(load("benchmark"), v)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    assert MODE_NAMES == ("weave", "weave", "capsize", "castor")


def test_v0_plus_minus_pairs(meijaard2007):
    # Table 2 note: at v = 0 the eigenvalues are +-3.13164324790656 and +-5.53094371765393.
    lam = eigenvalues(load("benchmark"), 0.0)[0]
    assert np.all(lam.imag == 0)
    np.testing.assert_allclose(
        lam.real,
        [5.53094371765393, 3.13164324790656, -3.13164324790656, -5.53094371765393],
        atol=1e-12,
    )
    np.testing.assert_allclose(lam.real[:2], -lam.real[:1:-1], atol=1e-13)


def test_conjugate_pairs_are_exact():
    lam = eigenvalues(load("benchmark"), np.linspace(0, 10, 2001))
    complex_rows = lam[:, 0].imag != 0
    assert np.all(lam[complex_rows, 1] == np.conj(lam[complex_rows, 0]))
    assert np.all(lam[complex_rows, 0].imag > 0)
    assert np.all(lam[:, 2:].imag == 0)  # capsize and castor stay real for the benchmark


@pytest.mark.parametrize("n", [100, 100_001])
def test_sweep_matches_numpy_eig(n):
    # Direct (n <= 512) and factor-Newton (n > 512) paths against LAPACK.
    p = load("benchmark")
    v = np.linspace(0.0, 10.0, n)
    lam = eigenvalues(p, v)
    ref = _numpy_eigvals(p, v)
    err = np.max(np.abs(np.sort_complex(lam) - np.sort_complex(ref)), axis=1)
    near_bif = np.abs(v - 0.68428307889246) < 1e-3  # double root: sqrt(eps) conditioning
    assert err[~near_bif].max() < 2e-12
    assert err.max() < 1e-6


def test_sweep_path_equals_direct_path():
    p = load("benchmark")
    v = np.linspace(0.0, 10.0, 20_001)
    direct = quartic_roots(coefficients(p).quartic(v))
    np.testing.assert_allclose(eigenvalues(p, v), direct, rtol=0, atol=1e-11)


def test_modes_continuous_through_bifurcation_and_zero_crossings():
    p = load("benchmark")
    v = np.linspace(0.0, 10.0, 100_001)
    dv = v[1] - v[0]
    lam = eigenvalues(p, v)
    jump = np.abs(np.diff(lam, axis=0))
    # Away from the double root the branches are smooth: |d lambda / dv| < 10 1/(s m/s).
    far = np.abs(v[1:] - 0.6843) > 0.01
    assert jump[far].max() < 10 * dv
    # At the bifurcation the branches behave like sqrt(v - v_d): bounded by sqrt jumps.
    assert jump.max() < 20 * np.sqrt(dv)
    # The weave pair is real below 0.684 and complex above; capsize crosses zero at 6.024.
    assert np.all(lam[v < 0.684, 0].imag == 0) and np.all(lam[v > 0.685, 0].imag > 0)
    cap = lam[:, 2].real
    assert np.all(cap[v < 6.0242] < 0) and np.all(cap[v > 6.0243] > 0)


def test_weave_is_the_merging_pair_when_it_is_not_the_two_largest():
    # A benchmark variant (parameters rounded from a 12 % random change) whose two
    # *smallest* real roots join into the weave at 0.656 m/s: the weave columns must hold
    # them below that speed, so every column is continuous through the bifurcation.
    p = load("benchmark").replace(
        mB=85.14, xB=0.28, mH=3.787, xH=0.765, IBxx=9.258, IHxx=0.057, IFyy=0.26,
        IRyy=0.116, mF=2.794, mR=1.51, w=1.161, c=0.073, **{"lambda": 0.288},
    )  # fmt: skip
    v = np.linspace(0.3, 0.8, 5001)
    lam = eigenvalues(p, v)
    below = v < 0.65
    assert np.all(lam[below].imag == 0) and np.all(lam[v > 0.66, 0].imag > 0)
    assert np.all(lam[below, 0].real < 0) and np.all(lam[below, 2].real > 0)
    assert np.abs(np.diff(lam, axis=0)).max() < 20 * np.sqrt(v[1] - v[0])
    # The names at a speed do not depend on the other speeds asked for.
    for x in (0.4, 0.6, 0.7, 5.0):
        k = int(np.argmin(np.abs(v - x))) if x < 1 else None
        one = eigenvalues(p, x)[0]
        assert np.abs(one - eigenvalues(p, np.array([x, 12.0]))[0]).max() == 0.0
        if k is not None:
            assert np.abs(one - eigenvalues(p, v[k])[0]).max() < 1e-2


def test_random_bicycles_match_numpy():
    rng = np.random.default_rng(7)
    base = load("benchmark").values
    for _ in range(20):
        p = {k: v * rng.uniform(0.6, 1.4) for k, v in base.items()}
        v = rng.uniform(0.0, 12.0, 50)
        lam = eigenvalues(p, v)
        ref = _numpy_eigvals(p, v)
        err = np.abs(np.sort_complex(lam) - np.sort_complex(ref)).max(axis=1)
        scale = np.abs(ref).max(axis=1)
        assert np.median(err / scale) < 1e-13
        # sort_complex pairs can swap at near-double roots: compare the polynomial instead
        coef = coefficients(p).quartic(v)
        resid = np.abs(E._horner(coef, lam)[0]) / np.abs(coef).sum(axis=1, keepdims=True)
        assert resid.max() < 1e-10


def test_two_complex_pairs_structure():
    # (s^2 + 2s + 5)(s^2 + s + 17): roots -1 +- 2j, -0.5 +- 4.1231j; weave = larger Im.
    coef = np.polymul([1, 2, 5], [1, 1, 17])
    lam = quartic_roots(coef)
    np.testing.assert_allclose(lam[0], -0.5 + 1j * np.sqrt(16.75), atol=1e-13)
    np.testing.assert_allclose(lam[2], -1 + 2j, atol=1e-13)
    assert lam[1] == np.conj(lam[0]) and lam[3] == np.conj(lam[2])


def test_eigenvectors_satisfy_state_equation():
    p = load("benchmark")
    v = np.array([0.0, 1.0, 4.0, 5.0, 6.0, 10.0])
    e = eigen(p, v)
    a, _ = state_matrices(p, v)
    resid = np.einsum("nij,njk->nik", a, e.vectors) - e.vectors * e.values[:, None, :]
    assert np.abs(resid).max() < 1e-11
    q = e.vectors[:, :2, :]
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-14)
    assert np.all(np.abs(q[:, 0, :].imag) < 1e-15) and np.all(q[:, 0, :].real >= 0)


def test_mode_shapes_at_5ms():
    # Capsize is mainly lean with the steer following in the same direction; castor is
    # mainly steer (the front wheel trailing into line), Meijaard 2007 section 5.
    e = eigen(load("benchmark"), 5.0)
    cap, cas = e.vectors[0, :2, 2], e.vectors[0, :2, 3]
    assert abs(cap[0]) > 2 * abs(cap[1]) and (cap[1] / cap[0]).real > 0
    assert abs(cas[1]) > 2 * abs(cas[0])


def _variant(name: str):
    """A random benchmark variant of tests/data (measured-like inertias: warnings off)."""
    import warnings
    from pathlib import Path

    from whipple.linear.parameters import InertiaWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        return load(Path(__file__).parent / "data" / f"{name}.toml")


def _relabels(lam: np.ndarray) -> np.ndarray:
    """Steps where the columns are not the nearest continuation of the previous speed's."""
    import itertools

    perms = np.array(list(itertools.permutations(range(4))))
    a, b = lam[:-1], lam[1:]
    same = np.abs(b - a).sum(axis=1)
    best = np.min(np.abs(b[:, perms] - a[:, None, :]).sum(axis=2), axis=1)
    return np.flatnonzero(same > 10 * best + 1e-9)


@pytest.mark.parametrize(
    ("name", "lo", "hi"), [("variant_cell", 1.70, 1.80), ("variant_two_pairs", 2.40, 2.47)]
)
def test_names_change_only_where_the_structure_changes(name, lo, hi):
    # Each variant's four-real or two-pair interval opens inside a 0.01 m/s cell of the
    # scan grid; inside the interval the names must not swap (they did at the grid
    # node, or half a step into it).
    p = _variant(name)
    v = np.linspace(lo, hi, 2001)
    lam = eigenvalues(p, v)
    changes = set(np.flatnonzero(np.diff(E.structure(coefficients(p).quartic(v)))).tolist())
    assert changes  # the interval does open in this window
    assert set(_relabels(lam).tolist()) <= changes
