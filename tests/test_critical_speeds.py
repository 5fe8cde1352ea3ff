"""MuJoCo's weave and capsize speeds follow the root that crosses, whatever its name.

docs/atlas.md: 15 of the 200 random bicycles of ``random_bicycles(200, seed=0)`` failed
the critical-speed search with a search on the eigenvalue *named* capsize (or weave);
two of them are tested here (random-0-105: capsize, random-0-93: weave).
"""

from __future__ import annotations

import numpy as np
import pytest

from whipple.compare.sweep import random_bicycles
from whipple.linear.parameters import load
from whipple.sim.linearize import critical_speeds, linearise
from whipple.sim.rollout import Simulator


@pytest.fixture(scope="module")
def atlas_bikes():
    return dict(random_bicycles(106, seed=0))  # the first 106 of the atlas's 200


def _unstable(sim: Simulator, v: float) -> int:
    return int(np.sum(linearise(sim, v).eigenvalues.real > 0))


def test_capsize_root_outside_the_capsize_column(atlas_bikes):
    p = atlas_bikes["random-0-105"]
    cs = critical_speeds(p, "fast")
    assert cs.weave is None and cs.weave_theory is None
    # Theory 1.4650529 m/s; MuJoCo (fast) measured 1.4650511 m/s.
    assert cs.capsize == pytest.approx(cs.capsize_theory, abs=1e-5)
    sim = Simulator(p, "fast")
    # Independently: one eigenvalue changes sign across the speed found (2 -> 1 in the
    # right half-plane), and it is the real one nearest zero, not the column named
    # capsize (index 2, > 1 1/s across the bracket: the old search found no sign change).
    assert (_unstable(sim, cs.capsize - 1e-4), _unstable(sim, cs.capsize + 1e-4)) == (2, 1)
    lam = linearise(sim, cs.capsize).eigenvalues
    k = int(np.argmin(np.abs(lam)))
    assert k != 2 and abs(lam[k]) < 1e-5 and lam[k].imag == 0.0
    for dv in (-0.3, 0.0, 0.3):
        assert linearise(sim, cs.capsize + dv).eigenvalues[2].real > 1.0


def test_weave_root_outside_the_weave_column(atlas_bikes):
    p = atlas_bikes["random-0-93"]
    cs = critical_speeds(p, "fast")
    # Theory: weave 4.4938625, capsize 4.8137093 m/s; MuJoCo: 4.4937279, 4.8137023 m/s.
    assert cs.weave == pytest.approx(cs.weave_theory, abs=5e-4)
    assert cs.capsize == pytest.approx(cs.capsize_theory, abs=1e-4)
    sim = Simulator(p, "fast")
    # A complex pair leaves the right half-plane (2 -> 0 unstable roots); it is the slow
    # pair (|Im| 0.53 1/s) in columns 2, 3, not the one named weave (|Im| 1.05 1/s).
    assert (_unstable(sim, cs.weave - 1e-4), _unstable(sim, cs.weave + 1e-4)) == (2, 0)
    lam = linearise(sim, cs.weave).eigenvalues
    k = int(np.argmin(np.abs(lam.real)))
    assert (
        k in (2, 3)
        and abs(lam[k].real) < 1e-6
        and abs(lam[k].imag) == pytest.approx(0.535, abs=1e-3)
    )


def test_benchmark_speeds_and_a_reused_model():
    # Meijaard 2007 Table 2: weave 4.292382 m/s, capsize 6.024262 m/s; MuJoCo's fast
    # profile within 1e-3 m/s. A reused model gives bitwise the same result.
    p = load("benchmark")
    fresh = critical_speeds(p, "fast")
    assert fresh.weave == pytest.approx(4.292382, abs=1e-3)
    assert fresh.capsize == pytest.approx(6.024262, abs=1e-3)
    sim = Simulator(p, "fast")
    linearise(sim, 7.0)
    assert critical_speeds(p, "fast", sim=sim) == fresh
