"""Canonical matrices against Meijaard 2007 and the assignment's printed matrices."""

from __future__ import annotations

from decimal import Decimal

import numpy as np
import pytest

from whipple.linear.canonical import canonical, kinematic_coefficients
from whipple.linear.parameters import load


@pytest.mark.parametrize("name", ["M", "C1", "K0", "K2"])
def test_benchmark_matrices_to_1e12(meijaard2007, name):
    # Meijaard et al. 2007, section 3 / Appendix A, printed to 14 decimals.
    got = getattr(canonical(load("benchmark")), name)
    np.testing.assert_allclose(got, meijaard2007["canonical"][name], rtol=0, atol=1e-12)


# The assignment (wb1443, 2014), eq. (3)-(6), exactly as printed there; K0 is printed
# already multiplied by g.
PRINTED = {
    "M": [["80.81210000000002", "2.32343142623549"], ["2.32343142623549", "0.30126570934256"]],
    "C1": [["0", "33.77386947593010"], ["-0.84823447825693", "1.70696539792387"]],
    "gK0": [["-794.119500000000", "-25.739089291258"], ["-25.739089291258", "-8.139414705882"]],
    "K2": [["0", "76.40620875965657"], ["0", "2.67560553633218"]],
}
PRINTED_AB = {"A": "0.07440653318043", "B": "0.93008166475541"}


def _half_ulp_of_print(text: str) -> float:
    """Half a unit in the last printed decimal (0 printed as exactly 0)."""
    exponent = Decimal(text).as_tuple().exponent
    return 0.5 * 10.0**exponent if text != "0" else 1e-15


@pytest.mark.parametrize("name", list(PRINTED))
def test_assignment_matrices_to_printed_digits(name):
    m = canonical(load("assignment"))
    got = m.g * m.K0 if name == "gK0" else getattr(m, name)
    for i in range(2):
        for j in range(2):
            text = PRINTED[name][i][j]
            # one unit of rounding in the print plus double rounding of the product
            tol = _half_ulp_of_print(text) + 4e-16 * abs(float(text))
            assert abs(got[i, j] - float(text)) <= tol, (name, i, j, got[i, j], text)


def test_assignment_kinematic_coefficients():
    a, b = kinematic_coefficients(load("assignment"))
    assert abs(a - float(PRINTED_AB["A"])) <= _half_ulp_of_print(PRINTED_AB["A"])
    assert abs(b - float(PRINTED_AB["B"])) <= _half_ulp_of_print(PRINTED_AB["B"])


def test_structure_of_matrices():
    m = canonical(load("benchmark"))
    np.testing.assert_array_equal(m.M, m.M.T)
    np.testing.assert_array_equal(m.K0, m.K0.T)
    assert m.K2[0, 0] == 0 and m.K2[1, 0] == 0 and m.C1[0, 0] == 0
    assert np.all(np.linalg.eigvalsh(m.M) > 0)


def test_vectorised_over_bicycles_equals_one_at_a_time():
    rng = np.random.default_rng(1)
    base = load("benchmark").values
    batch = {k: v * rng.uniform(0.9, 1.1, 7) for k, v in base.items()}
    mb = canonical(batch)
    for i in range(7):
        mi = canonical({k: v[i] for k, v in batch.items()})
        for name in ("M", "C1", "K0", "K2"):
            np.testing.assert_allclose(getattr(mb, name)[i], getattr(mi, name), rtol=1e-15)
