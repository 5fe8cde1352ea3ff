"""The exact nonlinear Whipple bicycle (knife-edge wheels rolling without slip).

NumPy/SciPy at run time (numba, the ``fast`` extra, for the compiled path), taking the
parameter sets of :mod:`whipple.linear.parameters`.

* :mod:`.model` - :class:`Whipple`: state derivative, constraint-consistent states,
  energy, contact points (floats, complex numbers or arrays of states), in three charts
  of the speeds (the third independent speed theta_R', theta_F' or yaw').
* :mod:`.rollout` - :func:`simulate`: rollouts with a fall event and the MuJoCo engine's
  recorded traces, through the whole configuration space (the run changes chart where
  the standard one turns singular, e.g. at 90 degrees of steer; only a flat front wheel
  stops it); :func:`simulate_many`: many bicycles and starts in one call.
* :mod:`.fast` - the model's own equations traced to straight-line code, compiled by
  numba on first use (cached on disk), with a compiled transcription of SciPy's DOP853:
  the same motion as the pure path to rounding, about 20x cheaper.
* :mod:`.linearize` - complex-step linearisation about upright straight running.
* :mod:`.steady` - steady turns (Basu-Mandal, Chatterjee & Papadopoulos 2007).
* :mod:`.manoeuvres` - the IFToMM "uncontrolled bicycle" manoeuvres M1-M3.
* :mod:`.basu_mandal` - Basu-Mandal et al.'s coordinates, converted once.
"""

from .model import COORDINATE_NAMES, SPEED_NAMES, STATE_NAMES, STATE_UNITS, ConstraintError, Whipple
from .rollout import (
    DEFAULT_FALL_ANGLE,
    BatchRollouts,
    ExactRollout,
    SingularConfiguration,
    SolverError,
    simulate,
    simulate_many,
)

__all__ = [
    "BatchRollouts",
    "COORDINATE_NAMES",
    "SPEED_NAMES",
    "STATE_NAMES",
    "STATE_UNITS",
    "ConstraintError",
    "DEFAULT_FALL_ANGLE",
    "ExactRollout",
    "SolverError",
    "SingularConfiguration",
    "Whipple",
    "simulate",
    "simulate_many",
]
