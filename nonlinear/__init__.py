"""The exact nonlinear Whipple bicycle (knife-edge wheels rolling without slip).

Pure NumPy/SciPy at run time, taking the parameter sets of :mod:`whipple.linear.parameters`.

* :mod:`.model` - :class:`Whipple`: state derivative, constraint-consistent states,
  energy, contact points (floats, complex numbers or arrays of states).
* :mod:`.simulate` - :func:`simulate`: ``solve_ivp`` rollouts with a fall event and the
  MuJoCo engine's recorded traces.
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
