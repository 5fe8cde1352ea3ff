"""The objectives of :func:`whipple.design.optimise.optimise`: name -> what is minimised.

A module of its own, importing nothing, so that the command line can list them in its
help without importing the optimiser (numpy, scipy).
"""

from __future__ import annotations

__all__ = ["OBJECTIVES"]

#: Objective names and what each minimises (in the unit given).
OBJECTIVES: dict[str, str] = {
    "widen": "widen the stable range: minimise -(min(v_high, v_cap) - v_low) (m/s)",
    "lower-weave": "lower the weave (low) end: minimise v_low (m/s), width >= min_width",
    "raise-capsize": "raise the capsize (high) end: minimise -min(v_high, v_cap) (m/s), "
    "width >= min_width",
    "cover": "make the target speeds stable: minimise max(0, v_low - t_low)^2 + "
    "max(0, t_high - v_high)^2 (m^2/s^2)",
}
