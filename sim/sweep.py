"""Parallel speed sweeps: one rollout per speed, over processes, with a progress bar.

Each worker builds its own model, so results are bitwise those of a serial run. Work is
sent with the ``spawn`` start method (safe with threads); arguments must be picklable
(module-level functions for ``steer_torque``, :class:`EigenmodeStart` for per-speed
eigenmode starts).
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing import get_context

from whipple.linear.parameters import ParameterSet
from whipple.models.profiles import Profile

from .progress import Progress
from .richardson import extrapolated_rollout
from .rollout import Rollout, Simulator
from .state import Perturbation

__all__ = ["EigenmodeStart", "sweep", "worker_pool"]

#: Thread-count variables of the BLAS libraries numpy may use. Worker processes get 1:
#: the workers already fill the cores, and nested BLAS threads on a loaded 2-core machine
#: were measured to slow small linear algebra down by an order of magnitude.
_BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _die_with_parent(parent: int) -> None:
    """Worker initializer: end this worker when the parent process ends, however it ends.

    On Linux the kernel sends SIGTERM at the parent's death (``PR_SET_PDEATHSIG``); a
    daemon thread also polls the parent's pid (other systems, and a parent that died
    before the call).
    """
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            import signal

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):  # pragma: no cover - exotic libc
            pass
    if os.getppid() != parent:
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(0.25)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _stop_workers(ex: ProcessPoolExecutor) -> None:
    """Cancel queued work and end the worker processes now (interrupted parent)."""
    procs = list((getattr(ex, "_processes", None) or {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    deadline = time.monotonic() + 5.0
    for proc in procs:
        proc.join(max(0.0, deadline - time.monotonic()))
        if proc.is_alive():
            proc.kill()
            proc.join(1.0)


@contextmanager
def worker_pool(workers: int) -> Iterator[ProcessPoolExecutor]:
    """A ``spawn`` process pool whose workers run single-threaded BLAS and die with us.

    Each worker ends when this process ends (:func:`_die_with_parent`), and an exception
    in the block (Ctrl-C, SIGTERM via :func:`sim.signals.terminate_as_interrupt`, an
    error) cancels queued work and terminates the workers instead of waiting for them.

    Parameters
    ----------
    workers : int
        Number of worker processes.
    """
    saved = {k: os.environ.get(k) for k in _BLAS_THREAD_VARS}
    for k in _BLAS_THREAD_VARS:
        os.environ.setdefault(k, "1")
    try:
        ex = ProcessPoolExecutor(
            max_workers=workers,
            mp_context=get_context("spawn"),
            initializer=_die_with_parent,
            initargs=(os.getpid(),),
        )
        try:
            yield ex
        except BaseException:
            _stop_workers(ex)
            raise
        ex.shutdown(wait=True)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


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
    i, p, speed, duration, start, profile, method, kwargs = args
    pert = start(p, speed) if callable(start) else start
    if method == "extrapolated":
        return i, extrapolated_rollout(p, speed, duration, pert, profile=profile, **kwargs)
    return i, Simulator(p, profile).run(speed, duration, pert, **kwargs)


def sweep(
    p: ParameterSet,
    speeds: Sequence[float],
    duration: float,
    start: Perturbation | Callable[[ParameterSet, float], Perturbation] | None = None,
    *,
    profile: str | Profile = "fast",
    method: str = "single",
    jobs: int | None = None,
    progress: bool = True,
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
    profile : str or Profile
    method : {'single', 'extrapolated'}
        One run per speed, or a Richardson-extrapolated pair (:mod:`sim.richardson`).
    jobs : int, optional
        Worker processes; default the number of CPUs available. ``1`` runs serially in
        this process.
    progress : bool
        Draw a progress bar on stderr.
    **kwargs
        Passed to :meth:`sim.rollout.Simulator.run`.

    Returns
    -------
    list of Rollout
        In the order of ``speeds``.
    """
    if method not in ("single", "extrapolated"):
        raise ValueError(f"method: unknown method {method!r} (single or extrapolated)")
    speeds = [float(v) for v in speeds]
    jobs = jobs or len(os.sched_getaffinity(0))
    tasks = [(i, p, v, duration, start, profile, method, kwargs) for i, v in enumerate(speeds)]
    bar = Progress(len(tasks), "sweep") if progress else None
    out: list[Rollout | None] = [None] * len(tasks)
    if jobs <= 1 or len(tasks) <= 1:
        for task in tasks:
            i, r = _one(task)
            out[i] = r
            if bar:
                bar.update()
    else:
        with worker_pool(jobs) as ex:
            futures = [ex.submit(_one, task) for task in tasks]
            for fut in as_completed(futures):
                i, r = fut.result()
                out[i] = r
                if bar:
                    bar.update()
    return out  # type: ignore[return-value]
