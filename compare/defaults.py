"""The comparison's default tolerances and settings, in a module that imports nothing.

The command line shows these in ``whipple compare --help`` without importing numpy;
:mod:`whipple.compare.pipeline`, :mod:`whipple.compare.nonlinear` and
:class:`whipple.compare.modal.FitSettings` take their defaults from here.
"""

from __future__ import annotations

__all__ = [
    "DEFAULT_AMPLITUDE_LIMIT",
    "DEFAULT_KICKS",
    "DEFAULT_RTOL",
    "DEFAULT_TOLERANCE",
    "DEFAULT_TRAJECTORY_TOLERANCE",
]

#: Pass/fail tolerance of the eigenvalue comparison: ``|Re error|`` and
#: ``|Im error|`` are at most ``DEFAULT_TOLERANCE + DEFAULT_RTOL * |lambda|`` (1/s), as
#: ``numpy.isclose``. The soft contact of the accurate profile errs by up to about 3e-4
#: 1/s on the benchmark's weave and capsize at 3-7 m/s and by about 1e-4 |lambda| on the
#: fast castor (docs/sim.md, and the measured report in the README), so a correct model
#: passes with a margin of several times, while an inertia 10 % off (weave errors of
#: order 1e-2 1/s) fails.
DEFAULT_TOLERANCE = 2e-3
DEFAULT_RTOL = 1e-4
#: Largest ``|roll|`` or ``|steer|`` (rad) in a modal fit window
#: (:attr:`whipple.compare.modal.FitSettings.amplitude_limit`).
DEFAULT_AMPLITUDE_LIMIT = 0.02
#: Roll-rate kicks (rad/s) of the trajectory and error-split cases.
DEFAULT_KICKS: tuple[float, ...] = (0.001, 0.01, 0.1, 0.5, 1.0)
#: Largest roll or steer error relative to the motion's peak that passes. The accurate
#: profile errs by at most about 6e-4 on the benchmark (5 s kicks at 4-6 m/s, M1-M3), the
#: fast profile by about 5e-3 (its friction time constant is 10 times longer).
DEFAULT_TRAJECTORY_TOLERANCE = 1e-2
