"""Sweep cases: one unit of work (:class:`Case`) and the lists of them.

A case is one bicycle (its 26 parameter values), one task of :data:`TASKS` and one
speed; its :attr:`Case.id` is a digest of those inputs alone.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from whipple.errors import InputError
from whipple.linear.parameters import PARAMETER_NAMES, ParameterSet
from whipple.models.profiles import DEFAULT_PROFILE

__all__ = ["TASKS", "TIMED_TASKS", "Case", "cases_for", "random_bicycles"]

#: What a case can compute: MuJoCo's linearisation, MuJoCo's critical speeds, a MuJoCo
#: rollout and its weave fit, or an exact-model rollout (the chunk's exact cases run
#: in one batch, :func:`whipple.nonlinear.simulate_many`).
TASKS: tuple[str, ...] = ("linearise", "critical", "rollout", "exact")
#: Tasks that simulate for the case's ``duration``.
TIMED_TASKS: tuple[str, ...] = ("rollout", "exact")


@dataclass(frozen=True)
class Case:
    """One unit of work.

    Attributes
    ----------
    bike : str
        Name of the bicycle (for the table).
    values : tuple of float
        The 26 parameters in the order of :data:`whipple.linear.parameters.PARAMETER_NAMES`
        (SI units).
    task : str
        One of :data:`TASKS`.
    speed : float
        Forward speed (m/s); NaN for ``critical``.
    profile : str
        MuJoCo profile (:data:`whipple.models.profiles.PROFILES`).
    duration : float
        Simulated time of a ``rollout`` or ``exact`` case (s); 0 otherwise.
    engine : str
        The engine of a ``rollout`` (a name of :data:`whipple.sim.engines.REGISTRY`, in
        its default settings, ``profile`` for the MuJoCo family); ``mujoco`` for the other
        tasks.
    """

    bike: str
    values: tuple[float, ...]
    task: str
    speed: float
    profile: str = DEFAULT_PROFILE
    duration: float = 0.0
    engine: str = "mujoco"

    @functools.cached_property
    def id(self) -> str:
        """16 hex digits of a SHA-256 of the inputs (values, task, speed, profile, duration,
        and the engine where it is not ``mujoco``: the ids of MuJoCo cases are those of
        the sweeps before engines were added).

        The name does not enter: equal inputs are one case.
        """
        inputs = [list(map(float, self.values)), self.task, repr(float(self.speed)),
                  self.profile, repr(float(self.duration))]  # fmt: skip
        if self.engine != "mujoco":
            inputs.append(self.engine)
        return hashlib.sha256(json.dumps(inputs).encode()).hexdigest()[:16]

    def mapping(self) -> dict[str, float]:
        """The parameters keyed by symbol."""
        return dict(zip(PARAMETER_NAMES, self.values, strict=True))


def _values_of(p: ParameterSet) -> tuple[float, ...]:
    return tuple(float(p.values[k]) for k in PARAMETER_NAMES)


def _check_task(task: str) -> None:
    if task not in TASKS:
        raise InputError(f"tasks: unknown task {task!r} (choose from {', '.join(TASKS)})")


def cases_for(
    bikes: Iterable[tuple[str, Sequence[float] | ParameterSet]],
    speeds: Sequence[float],
    tasks: Sequence[str] = ("linearise",),
    *,
    profile: str = DEFAULT_PROFILE,
    duration: float = 6.0,
    engine: str = "mujoco",
) -> list[Case]:
    """All cases of some bicycles at some speeds.

    Parameters
    ----------
    bikes : iterable of (str, values or ParameterSet)
        Name and the 26 values (order :data:`whipple.linear.parameters.PARAMETER_NAMES`).
    speeds : sequence of float
        Speeds (m/s, > 0) of ``linearise`` and ``rollout``.
    tasks : sequence of str
        From :data:`TASKS`; ``critical`` is one case per bicycle.
    profile : str
        MuJoCo profile.
    duration : float
        Simulated seconds of a rollout (s).
    engine : str
        The engine of the ``rollout`` cases (:data:`whipple.sim.engines.REGISTRY`);
        ``linearise`` and ``critical`` take MuJoCo's derivatives and refuse another,
        ``exact`` is the exact model whatever it is.

    Returns
    -------
    list of Case
        Bicycle by bicycle, then task, then speed (duplicates dropped).

    Raises
    ------
    ValueError
        ``tasks:``, ``speeds:``, ``duration:``, ``profile:`` or ``engine:`` naming the
        problem (an engine not installed names its extra).
    """
    from whipple.models.profiles import PROFILES

    if profile not in PROFILES:
        raise InputError(f"profile: unknown profile {profile!r} (choose from {sorted(PROFILES)})")
    if not tasks:
        raise InputError("tasks: give at least one task")
    for t in tasks:
        _check_task(t)
    if engine != "mujoco":
        from whipple.sim.engines import engine_class

        engine_class(engine)  # unknown or not installed: one InputError
        bad = [t for t in tasks if t in ("linearise", "critical")]
        if bad:
            raise InputError(
                f"engine: task {bad[0]!r} takes MuJoCo's finite-difference derivatives; "
                f"only rollout runs on engine {engine!r}"
            )
    sp = [float(v) for v in speeds]
    if any(t != "critical" for t in tasks):
        if not sp:
            raise InputError("speeds: give at least one speed")
        bad = [v for v in sp if not (math.isfinite(v) and v > 0)]
        if bad:
            raise InputError(f"speeds: must be > 0 m/s (linearisation and rollouts), got {bad[0]}")
    if any(t in TIMED_TASKS for t in tasks) and not (math.isfinite(duration) and duration > 0):
        raise InputError(f"duration: must be positive, got {duration!r}")
    out: list[Case] = []
    seen: set[str] = set()
    for name, vals in bikes:
        values = _values_of(vals) if isinstance(vals, ParameterSet) else tuple(map(float, vals))
        if len(values) != len(PARAMETER_NAMES):
            raise InputError(f"bike: {name!r} has {len(values)} values, need 26")
        for task in tasks:
            for v in [math.nan] if task == "critical" else sp:
                c = Case(
                    name, values, task, v, profile, duration if task in TIMED_TASKS else 0.0,
                    engine if task == "rollout" else "mujoco",
                )  # fmt: skip
                if c.id not in seen:
                    seen.add(c.id)
                    out.append(c)
    return out


def random_bicycles(n: int, seed: int = 0, spread: float = 0.4) -> list[tuple[str, ParameterSet]]:
    """``n`` random valid bicycles around the benchmark, reproducible from ``seed``.

    Every parameter but ``g`` is the benchmark's scaled by an independent factor
    ``U(1 - spread, 1 + spread)``; the products of inertia ``IBxz``, ``IHxz`` by
    ``U(-1 - spread, 1 + spread)`` (either sign); the trail is ``U(-0.04, 0.20)`` m.
    Draws that :func:`whipple.linear.parameters.from_mapping` refuses, that break a
    triangle inequality at all, or that :func:`whipple.linear.limits.check_computable`
    refuses are drawn again.

    Parameters
    ----------
    n : int
        Number of bicycles (>= 1).
    seed : int
    spread : float
        Relative half-width of the scale factors, in (0, 1).

    Returns
    -------
    list of (str, ParameterSet)
        Names ``random-SEED-I``.
    """
    from whipple.linear.limits import check_computable
    from whipple.linear.parameters import InertiaWarning, ParameterError, from_mapping, load

    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InputError(f"random: must be an integer >= 1, got {n!r}")
    if not 0 < spread < 1:
        raise InputError(f"spread: must lie in (0, 1), got {spread!r}")
    base = load("benchmark").as_dict()
    rng = np.random.default_rng(seed)
    out: list[tuple[str, ParameterSet]] = []
    while len(out) < n:
        values = {k: v * rng.uniform(1 - spread, 1 + spread) for k, v in base.items()}
        values["g"] = base["g"]
        for k in ("IBxz", "IHxz"):
            values[k] = base[k] * rng.uniform(-1 - spread, 1 + spread)
        values["c"] = rng.uniform(-0.04, 0.20)
        name = f"random-{seed}-{len(out)}"
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", InertiaWarning)
                p = from_mapping(values, name=name)
            check_computable(p)
        except (ParameterError, InertiaWarning, ValueError):
            continue
        out.append((name, p))
    return out
