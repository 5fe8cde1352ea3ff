"""Shared fixtures: the published reference values.

``tests/reference/`` holds copies of ``../shared/reference/`` (published numbers with
their sources; see its README) so that a clone runs its tests on its own;
``test_reference_copies_match_shared`` checks the copies against the originals when
the shared folder is present beside the checkout.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

# One BLAS thread, as ``make test`` and CI run (the Makefile exports it): the suite's
# matrices are small, and on a busy 2-core machine OpenBLAS's threads wait on each other
# (the matrix pencil's SVDs of test_fit took 49 s of wall time for 3 s of work). Set
# before any test module imports NumPy; an explicit setting is kept.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest

REFERENCE = Path(__file__).parent / "reference"
SHARED_REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference"


def load_reference(name: str) -> dict:
    """Load one reference JSON file of ``tests/reference``."""
    return json.loads((REFERENCE / name).read_text())


@pytest.fixture(scope="session")
def meijaard2007() -> dict:
    """Meijaard, Papadopoulos, Ruina & Schwab 2007, Proc. R. Soc. A 463:1955, Tables 1-2."""
    return load_reference("benchmark_meijaard2007.json")


@pytest.fixture(scope="session")
def assignment_ref() -> dict:
    """The assignment's standard bicycle (Schwab et al. 2005) and its printed matrices."""
    return load_reference("assignment_table1.json")
