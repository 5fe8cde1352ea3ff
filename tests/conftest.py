"""Shared fixtures: the published reference values.

``tests/reference/`` holds copies of ``../shared/reference/`` (published numbers with
their sources; see its README) so that a clone runs its tests on its own;
``test_reference_copies_match_shared`` checks the copies against the originals when
the shared folder is present beside the checkout.
"""

from __future__ import annotations

import json
from pathlib import Path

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
