"""Richardson extrapolation of rollouts in the contact time constant.

The error of the MuJoCo model against the Whipple model comes from the soft friction
constraint: MuJoCo drives the tyres' slip velocity to zero with the reference
acceleration ``-b v_slip`` (``b = 2 / timeconst_friction``) but leaves out the ``dJ/dt
qvel`` term of the constraint acceleration, so the tyres creep sideways by an amount
proportional to ``timeconst_friction``. Every trace is therefore, to first order, linear
in ``timeconst_friction``, and runs at several time constants (same time step, same
start) combine into one with that error removed:

``X(0) ~ sum_i w_i X(tau_i)``, ``w_i = prod_{j != i} tau_j / (tau_j - tau_i)``

(the Lagrange polynomial through the runs, evaluated at ``tau = 0``). Two runs remove the
linear term; the time-step error (first order in ``dt``) is not removed.
"""

from __future__ import annotations

import numpy as np

from whipple.errors import InputError
from whipple.linear.parameters import ParameterSet
from whipple.models.profiles import Profile, get_profile

from .rollout import Rollout, Simulator
from .state import Perturbation

__all__ = ["lagrange_weights", "extrapolate", "extrapolated_rollout", "DEFAULT_FACTORS"]

#: Multiples of the base profile's friction time constant used by default.
DEFAULT_FACTORS: tuple[float, ...] = (1.0, 2.0)


def lagrange_weights(taus) -> np.ndarray:
    """Weights of the values at ``taus`` that extrapolate their interpolating polynomial to 0.

    Parameters
    ----------
    taus : sequence of float
        Friction time constants (s).
    """
    taus = np.asarray(taus, dtype=float)
    if len(set(taus.tolist())) != taus.size:
        raise InputError("factors: the time constants must be distinct")
    w = np.ones_like(taus)
    for i in range(taus.size):
        for j in range(taus.size):
            if i != j:
                w[i] *= taus[j] / (taus[j] - taus[i])
    return w


def extrapolate(runs: list[Rollout], taus) -> Rollout:
    """Combine rollouts made at friction time constants ``taus`` into the ``tau -> 0`` estimate.

    The runs must share time step, start and record times; a run that fell shortens the
    result to the common length, and the result is ``fallen`` if any run fell.

    Parameters
    ----------
    runs : list of Rollout
        Rollouts made at the time constants ``taus``.
    taus : sequence of float
        Friction time constants (s) of the runs.
    """
    w = lagrange_weights(taus)
    n = min(len(r.t) for r in runs)
    traces = {}
    for key in runs[0].traces:
        if key == "t":
            traces[key] = runs[0].t[:n].copy()
        else:
            traces[key] = sum(wi * r.traces[key][:n] for wi, r in zip(w, runs, strict=True))
    qpos = sum(wi * r.qpos[:n] for wi, r in zip(w, runs, strict=True))
    qvel = sum(wi * r.qvel[:n] for wi, r in zip(w, runs, strict=True))
    fallen = [r for r in runs if r.fallen]
    base = runs[0]
    label = ",".join(f"{t:g}" for t in taus)
    meta = dict(base.metadata)
    meta["richardson"] = {"timeconst_friction": list(map(float, taus)), "weights": w.tolist()}
    return Rollout(
        traces=traces,
        qpos=qpos,
        qvel=qvel,
        status="fallen" if fallen else "completed",
        fall_time=min(r.fall_time for r in fallen) if fallen else None,
        speed=base.speed,
        duration=base.duration,
        perturbation=base.perturbation,
        profile=base.profile.with_(name=f"extrapolated({base.profile.name.rstrip('*')}: {label})"),
        record_rate=base.record_rate,
        n_steps=sum(r.n_steps for r in runs),
        wall_time=sum(r.wall_time for r in runs),
        metadata=meta,
    )


def extrapolated_rollout(
    p: ParameterSet,
    speed: float,
    duration: float,
    perturbation: Perturbation | None = None,
    *,
    profile: Profile | str | None = None,
    factors=DEFAULT_FACTORS,
    **run_kwargs,
) -> Rollout:
    """Run at several friction time constants and extrapolate to a rigid contact.

    Parameters
    ----------
    p : ParameterSet
    speed, duration : float
        As in :meth:`sim.rollout.Simulator.run` (m/s, s).
    perturbation : Perturbation, optional
    profile : Profile, str or None
        Numerical settings: a profile object, a name resolved once by
        :func:`models.profiles.get_profile`, or ``None`` for the one default
        (:data:`models.profiles.DEFAULT_PROFILE`).
        The base profile; its ``timeconst_friction`` is multiplied by each factor.
    factors : sequence of float
        Multiples of the base friction time constant (at least two, each >= 1 when the
        base is at MuJoCo's minimum of two time steps).
    **run_kwargs
        Passed to :meth:`~sim.rollout.Simulator.run` (not ``on_block``).

    Returns
    -------
    Rollout
        The extrapolated traces; ``n_steps`` and ``wall_time`` are the totals.
    """
    base = get_profile(profile)
    factors = tuple(float(f) for f in factors)
    if len(factors) < 2:
        raise InputError("factors: need at least two time constants to extrapolate")
    tau0 = base.timeconst_friction or base.timeconst
    taus = [tau0 * f for f in factors]
    runs = []
    for f, tau in zip(factors, taus, strict=True):
        prof = base.with_(name=f"{base.name}x{f:g}", timeconst_friction=tau)
        runs.append(Simulator(p, prof).run(speed, duration, perturbation, **run_kwargs))
    return extrapolate(runs, taus)
