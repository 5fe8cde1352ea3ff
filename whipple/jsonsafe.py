"""Numbers made safe for strict JSON (``allow_nan=False``): non-finite becomes ``None``.

A foundation module: it imports only numpy and nothing of the project; every room may
import it. One helper instead of a copy per report.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["finite_or_none", "jsonable"]


def finite_or_none(x: Any) -> float | None:
    """One number as a Python ``float``, or ``None`` where it is not finite (or ``None``).

    Parameters
    ----------
    x : float, numpy scalar or None
        The number, in whatever unit its caller uses (unchanged).

    Returns
    -------
    float or None
    """
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def jsonable(obj: Any) -> Any:
    """A nested structure of numbers, arrays, lists and mappings made safe for strict JSON.

    Floats and numpy floating scalars become ``float`` or ``None`` (non-finite); numpy
    integers and booleans become ``int`` and ``bool``; arrays, tuples and lists become
    lists; mappings become dicts with their keys kept. Strings and ``None`` pass through.

    Parameters
    ----------
    obj : object
        The structure, its numbers in whatever units its caller uses (unchanged).

    Returns
    -------
    object
        The same structure of plain Python types.
    """
    if obj is None or isinstance(obj, str | bool):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return finite_or_none(obj)
    if isinstance(obj, complex | np.complexfloating):
        return [finite_or_none(obj.real), finite_or_none(obj.imag)]
    if isinstance(obj, Mapping):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    return obj
