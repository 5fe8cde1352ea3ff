"""The public functions of :mod:`whipple` that take the command line's defaults and checks.

``whipple.simulate`` and ``whipple.eigenvalues`` agree with ``whipple simulate`` and
``whipple eig``: the same default start (a roll-rate kick of
:data:`whipple.sim.state.DEFAULT_KICK`), the same engines, the same refusal of speeds
that are not finite or negative. The lower-level functions
(:func:`whipple.sim.rollout.simulate`, :func:`whipple.linear.eigen.eigenvalues`) keep
their own conventions (``perturbation=None`` is exactly upright; any real speed).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from whipple.errors import InputError

if TYPE_CHECKING:
    import numpy as np

    from whipple.linear.parameters import ParameterSet
    from whipple.sim.state import Perturbation

__all__ = ["ENGINES", "eigenvalues", "simulate"]

#: The engines of :func:`simulate`, as ``whipple simulate --engine`` (those of
#: :data:`whipple.sim.engines.REGISTRY` registered later are taken as well).
ENGINES = ("mujoco", "exact", "mjx", "mjwarp")


def eigenvalues(p: ParameterSet, speeds: float | np.ndarray) -> np.ndarray:
    """Eigenvalues of the linear bicycle at forward speeds, as ``whipple eig``.

    Parameters
    ----------
    p : ParameterSet
        One bicycle.
    speeds : float or array_like
        Forward speeds ``v`` (m/s), finite and >= 0 (the mode names are those of forward
        running; :func:`whipple.linear.eigen.eigenvalues` takes any real speed).

    Returns
    -------
    ndarray of complex, shape (n_speeds, 4)
        Eigenvalues (1/s) in the column order of :data:`whipple.linear.eigen.MODE_NAMES`.

    Raises
    ------
    InputError
        ``speeds: ...`` for a speed that is not finite or is negative.
    """
    import numpy as np

    from whipple.linear.eigen import eigenvalues as _eigenvalues

    try:
        v = np.atleast_1d(np.asarray(speeds, dtype=float))
    except (TypeError, ValueError):
        raise InputError(f"speeds: expected numbers (m/s), got {speeds!r}") from None
    if v.size == 0 or not np.all(np.isfinite(v)):
        raise InputError(f"speeds: all speeds must be finite numbers, got {speeds!r}")
    if np.min(v) < 0.0:
        raise InputError(
            f"speeds: must be >= 0 m/s (the modes are those of forward running; backward "
            f"running is not modelled), got {np.min(v):g}"
        )
    return _eigenvalues(p, v)


def simulate(
    p: ParameterSet,
    speed: float,
    duration: float,
    perturbation: Perturbation | None = None,
    *,
    engine: str = "mujoco",
    profile: Any = None,
    **kwargs: Any,
):
    """One rollout, as ``whipple simulate``: MuJoCo or the exact nonlinear model.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speed : float
        Initial forward speed (m/s).
    duration : float
        Simulated time (s).
    perturbation : Perturbation, optional
        The start; ``None`` is the command line's default, a roll-rate kick of
        :data:`whipple.sim.state.DEFAULT_KICK` (rad/s). ``Perturbation()`` is exactly
        upright.
    engine : {'mujoco', 'exact', 'mjx', 'mjwarp'}
        MuJoCo (:func:`whipple.sim.rollout.simulate`), the exact nonlinear model
        (:class:`whipple.sim.engines.ExactEngine`) or another engine of
        :data:`whipple.sim.engines.REGISTRY` (MJX, MuJoCo Warp: the same MJCF).
    profile : str or Profile, optional
        MuJoCo's numerical settings (:data:`whipple.models.profiles.PROFILES`) for the
        MJCF engines; not used by the exact engine.
    **kwargs
        The keyword arguments of the engine's ``run`` (``record_rate`` in Hz,
        ``fall_angle`` in rad, ...), among them ``steer_torque`` (N m, positive steering
        right): a number, a function of time (s) or a state feedback such as
        :class:`whipple.sim.inputs.LeanFeedback` (the protocol of
        :mod:`whipple.sim.inputs`, the same on every engine), and ``control_rate`` (Hz)
        for the MJCF engines.

    Returns
    -------
    Rollout or Trace
        Traces by name (``run["roll"]``, rad) and times ``run.t`` (s).

    Raises
    ------
    InputError
        ``engine: ...`` for an unknown engine, or the engine's own message for bad input.
    """
    from whipple.sim.state import DEFAULT_KICK
    from whipple.sim.state import Perturbation as _Perturbation

    if engine not in ENGINES:
        from whipple.sim.engines import REGISTRY

        if engine not in REGISTRY:
            names = ", ".join(dict.fromkeys((*ENGINES, *REGISTRY)))
            raise InputError(f"engine: must be one of {names}, got {engine!r}")
    for name, value in (("speed", speed), ("duration", duration)):
        if not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise InputError(f"{name}: must be a finite number, got {value!r}")
    start = _Perturbation.kick(DEFAULT_KICK) if perturbation is None else perturbation
    if engine == "exact":
        if profile is not None:
            raise InputError("profile: the exact engine has no MuJoCo profile")
        from whipple.sim.engines import ExactEngine

        return ExactEngine(p).run(speed, duration, start, **kwargs)
    if engine != "mujoco":
        from whipple.sim.engines import make_engine

        return make_engine(engine, p, profile=profile).run(speed, duration, start, **kwargs)
    from whipple.sim.rollout import simulate as _simulate

    return _simulate(p, speed, duration, start, profile=profile, **kwargs)
