"""Minimal inertia adjustments that make measured bicycles acceptable to MuJoCo.

MuJoCo refuses a body whose principal moments break the triangle inequality
``A + B >= C``. Measured frames can break it slightly (``linear.parameters`` accepts up to
:data:`linear.parameters.TRIANGLE_TOLERANCE`). The frames' pitch inertias ``IByy`` and
``IHyy`` do not enter the linear lateral dynamics, and ``y`` is a principal axis of each
frame, so the smallest change is to move the pitch moment onto the nearest edge of the
admissible interval ``[|P1 - P3|, P1 + P3]`` (``P1``, ``P3``: principal moments in the
``xz`` plane), with a relative margin so that the eigen-decomposition of the compiler
cannot round it back out. The wheels' spin inertia is clipped to twice the diametral one.
MuJoCo's ``balanceinertia`` is never used: it changes all three moments.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from whipple.linear.parameters import ParameterSet

__all__ = ["InertiaAdjustment", "InertiaAdjustedWarning", "adjust_inertias", "MARGIN"]

#: Relative margin kept inside the triangle inequality after an adjustment.
MARGIN = 1e-9


class InertiaAdjustedWarning(UserWarning):
    """A frame or wheel inertia was changed to satisfy MuJoCo's triangle inequality."""


@dataclass(frozen=True)
class InertiaAdjustment:
    """One changed parameter.

    Attributes
    ----------
    parameter : str
        Symbol of the changed parameter (``IByy``, ``IHyy``, ``IRyy`` or ``IFyy``).
    original, adjusted : float
        Value before and after (kg m^2).
    reason : str
        Why.
    """

    parameter: str
    original: float
    adjusted: float
    reason: str

    def as_dict(self) -> dict[str, object]:
        """Plain dict for metadata records."""
        return {
            "parameter": self.parameter,
            "original": self.original,
            "adjusted": self.adjusted,
            "reason": self.reason,
        }


def _xz_principal(ixx: float, izz: float, ixz: float) -> tuple[float, float]:
    mean = 0.5 * (ixx + izz)
    radius = math.hypot(0.5 * (ixx - izz), ixz)
    return mean + radius, mean - radius


def adjust_inertias(
    p: ParameterSet, *, warn: bool = True
) -> tuple[dict[str, float], list[InertiaAdjustment]]:
    """Return parameter values MuJoCo accepts, and the changes made.

    Parameters
    ----------
    p : ParameterSet
        Validated parameters (SI, Meijaard axes).
    warn : bool
        Issue an :class:`InertiaAdjustedWarning` for each change.

    Returns
    -------
    values : dict of str to float
        The 26 parameters, with ``IByy``, ``IHyy``, ``IRyy``, ``IFyy`` possibly changed.
    changes : list of InertiaAdjustment
        Empty when nothing was changed.
    """
    values = p.as_dict()
    changes: list[InertiaAdjustment] = []
    for body in ("B", "H"):
        key = f"I{body}yy"
        p1, p3 = _xz_principal(values[f"I{body}xx"], values[f"I{body}zz"], values[f"I{body}xz"])
        iyy = values[key]
        hi = (p1 + p3) * (1.0 - MARGIN)
        lo = (p1 - p3) * (1.0 + MARGIN)
        new = min(max(iyy, lo), hi)
        if new != iyy:
            changes.append(
                InertiaAdjustment(
                    key,
                    iyy,
                    new,
                    f"principal moments {p3:.6g}, {iyy:.6g}, {p1:.6g} kg m^2 of body {body} "
                    "break the triangle inequality; pitch inertia moved to the nearest "
                    "admissible value (it does not enter the linear lateral dynamics)",
                )
            )
            values[key] = new
    for wheel in ("R", "F"):
        key = f"I{wheel}yy"
        dia, spin = values[f"I{wheel}xx"], values[key]
        if spin > 2.0 * dia:
            changes.append(
                InertiaAdjustment(
                    key,
                    spin,
                    2.0 * dia,
                    f"wheel spin inertia exceeds twice the diametral inertia I{wheel}xx",
                )
            )
            values[key] = 2.0 * dia
    if warn:
        for ch in changes:
            warnings.warn(
                f"parameter '{ch.parameter}': changed from {ch.original:.9g} to "
                f"{ch.adjusted:.9g} kg m^2 for MuJoCo ({ch.reason})",
                InertiaAdjustedWarning,
                stacklevel=2,
            )
    return values, changes
