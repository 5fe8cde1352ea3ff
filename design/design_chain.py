"""Papadopoulos's program F1 -> F2 as a result object (``whipple design params``).

:func:`params_report` turns an F1 physical design into the benchmark parameters (F2)
and the report's 17 per-assembly parameters; :class:`ParamsReport` gives both files'
text and the warnings met on the way.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

__all__ = ["ParamsReport", "params_report"]


@dataclass(frozen=True, eq=False)
class ParamsReport:
    """An F1 design converted to F2 (benchmark) and to the 17 per-assembly parameters.

    Attributes
    ----------
    design : str
        The F1 design file, or ``typical``.
    parameters : whipple.linear.parameters.ParameterSet
        The benchmark parameters (Meijaard 2007 Table 1; SI).
    warnings : tuple of str
        The conversion's warnings (inertias within the triangle-inequality tolerance).
    """

    design: str
    parameters: Any
    warnings: tuple[str, ...]

    def notes(self) -> list[str]:
        """The comment lines of the F2 file: origin, warnings, the 17-parameter form (SI)."""
        from whipple.design import papadopoulos as pap

        q = pap.from_parameter_set(self.parameters)
        notes = [f"F2 (benchmark parameters, Meijaard 2007 Table 1) from F1 design {self.design}"]
        notes += [f"warning: {w}" for w in self.warnings]
        notes += ["17-parameter form (Papadopoulos 1987; SI):"]
        notes += [f"  {k} = {q.values[k]!r}" for k in pap.NAMES]
        return notes

    def benchmark_toml(self) -> str:
        """The F2 file: benchmark parameters, readable by ``--bike``."""
        from whipple.design.physical import parameters_to_toml

        return parameters_to_toml(self.parameters, self.notes())

    def assemblies_toml(self) -> str:
        """The 17 per-assembly parameters file (:mod:`whipple.design.assemblies`)."""
        from whipple.design import assemblies

        return assemblies.to_toml(assemblies.from_parameter_set(self.parameters))


def params_report(design: str) -> ParamsReport:
    """Convert an F1 design (a file, or ``typical``) to F2: ``whipple design params``.

    Parameters
    ----------
    design : str
        F1 TOML file, or ``typical``.

    Returns
    -------
    ParamsReport
        Its ``warnings`` hold each :class:`~whipple.linear.parameters.InertiaWarning`
        (recorded, not re-issued).
    """
    from whipple.design.physical import design_from_file
    from whipple.linear.parameters import InertiaWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InertiaWarning)
        p = design_from_file(design)
    return ParamsReport(design, p, tuple(str(w.message) for w in caught))
