"""Parallel speed sweeps: one rollout per speed, on any backend, with a progress bar.

Each worker builds its own model, so results are bitwise those of a serial run (tested on
the ``serial``, ``processes`` and ``dask`` backends of :mod:`whipple.sim.executor`).
Work is sent with the ``spawn`` start method (safe with threads); arguments must be
picklable (module-level functions for ``steer_torque``, :class:`EigenmodeStart` for
per-speed eigenmode starts).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from whipple.errors import InputError
from whipple.linear.parameters import ParameterSet
from whipple.models.profiles import Profile, get_profile

from .executor import default_workers, open_executor, worker_pool
from .progress import Progress
from .richardson import extrapolated_rollout
from .rollout import Rollout, Simulator
from .state import Perturbation

__all__ = ["EigenmodeStart", "sweep", "worker_pool"]


@dataclass(frozen=True)
class EigenmodeStart:
    """Per-speed start in the shape of a linear eigenmode (picklable).

    Attributes
    ----------
    mode : str
        ``weave``, ``capsize`` or ``castor``.
    amplitude : float
        Larger of the lean and steer components (rad).
    phase : float
        Phase of the complex eigenvector (rad).
    """

    mode: str = "weave"
    amplitude: float = 1e-3
    phase: float = 0.0

    def __call__(self, p: ParameterSet, speed: float) -> Perturbation:
        return Perturbation.eigenmode(p, speed, self.mode, self.amplitude, self.phase)


def _one(args) -> tuple[int, Rollout]:
    i, p, speed, duration, start, profile, method, kwargs, engine, settings = args
    pert = start(p, speed) if callable(start) else start
    if method == "extrapolated":
        return i, extrapolated_rollout(p, speed, duration, pert, profile=profile, **kwargs)
    if engine == "mujoco" and not settings:
        return i, Simulator(p, profile).run(speed, duration, pert, **kwargs)
    from .engines import make_engine

    return i, make_engine(engine, p, profile=profile, **settings).run(
        speed, duration, pert, **kwargs
    )


def sweep(
    p: ParameterSet,
    speeds: Sequence[float],
    duration: float,
    start: Perturbation | Callable[[ParameterSet, float], Perturbation] | None = None,
    *,
    profile: Profile | str | None = None,
    method: str = "single",
    jobs: int | None = None,
    backend: str | None = None,
    progress: bool = True,
    engine: str = "mujoco",
    settings: dict | None = None,
    **kwargs,
) -> list[Rollout]:
    """Run one rollout per speed in parallel.

    Parameters
    ----------
    p : ParameterSet
    speeds : sequence of float
        Initial speeds (m/s).
    duration : float
        Simulated time of each run (s).
    start : Perturbation or callable, optional
        The same perturbation for every speed, or ``start(p, speed)`` (picklable), e.g.
        :class:`EigenmodeStart`.
    profile : Profile, str or None
        Numerical settings: a profile object, a name resolved once by
        :func:`models.profiles.get_profile`, or ``None`` for the one default
        (:data:`models.profiles.DEFAULT_PROFILE`).
    method : {'single', 'extrapolated'}
        One run per speed, or a Richardson-extrapolated pair (:mod:`sim.richardson`).
    jobs : int, optional
        Worker processes; default the number of CPUs available. ``1`` runs serially in
        this process.
    backend : str, optional
        :func:`whipple.sim.executor.open_executor`'s ``serial``, ``processes``, ``dask``
        (a ``LocalCluster`` of ``jobs`` workers) or a Dask scheduler address; default
        ``processes`` (``serial`` for one job or one speed). The rollouts are the same
        on every backend.
    progress : bool
        Draw a progress bar on stderr.
    engine : str
        A name of :data:`whipple.sim.engines.REGISTRY`: ``mujoco`` (the
        :class:`~sim.rollout.Simulator` itself, the fast path) or any other engine, built
        in each task by :func:`whipple.sim.engines.make_engine` with ``profile`` (used by
        the MuJoCo family only) and ``settings``.
    settings : dict, optional
        The engine's own settings (e.g. ``timestep`` in s of a
        :class:`~whipple.sim.engines.multibody.StepEngine`).
    **kwargs
        Passed to the engine's ``run`` (:meth:`sim.rollout.Simulator.run` for MuJoCo).

    Returns
    -------
    list of Rollout
        In the order of ``speeds`` (each engine's own result, with the same traces).
    """
    if method not in ("single", "extrapolated"):
        raise InputError(f"method: unknown method {method!r} (single or extrapolated)")
    settings = dict(settings or {})
    if engine != "mujoco" or settings:
        from .engines import engine_class

        engine_class(engine)  # unknown or not installed: refused before any work
        if method == "extrapolated":
            raise InputError(
                "method: 'extrapolated' is MuJoCo's (two friction time constants), "
                f"not engine {engine!r}'s"
            )
    profile = get_profile(profile)  # resolved once here; the object goes to every task
    speeds = [float(v) for v in speeds]
    jobs = jobs or default_workers()
    tasks = [
        (i, p, v, duration, start, profile, method, kwargs, engine, settings)
        for i, v in enumerate(speeds)
    ]
    bar = Progress(len(tasks), "sweep") if progress else None
    if backend is None:
        backend = "serial" if jobs <= 1 or len(tasks) <= 1 else "processes"
    with open_executor(backend, min(jobs, max(1, len(tasks)))) as ex:
        rollouts = ex.map(_one, tasks, on_done=bar.update if bar else None)
    return [r for _, r in rollouts]
