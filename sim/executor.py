"""One interface for independent tasks on three backends: serial, a process pool, Dask.

Every parallel sweep of the package (:func:`whipple.sim.sweep.sweep`, the studies of
:mod:`whipple.compare.convergence`, :mod:`whipple.compare.nonlinear` and
:mod:`whipple.compare.pipeline`, and ``whipple sweep`` through
:func:`whipple.compare.sweep.run_sweep`) sends its work through an :class:`Executor`:

``serial``
    In this process, in the order given. No extra dependency, no pickling.
``processes``
    A ``spawn`` :class:`~concurrent.futures.ProcessPoolExecutor` on this machine whose
    workers run single-threaded BLAS and die with this process (``PR_SET_PDEATHSIG``
    and a watchdog thread); an exception in the ``with`` block (Ctrl-C, SIGTERM via
    :func:`whipple.sim.signals.terminate_as_interrupt`, an error) cancels queued work and
    terminates the workers instead of waiting for them.
``dask``
    Dask distributed (``pip install 'whipple-rig[cluster]'``): a ``LocalCluster`` of
    single-threaded worker processes, or an existing cluster given by its scheduler's
    address (``tcp://host:8786``) or scheduler file. A worker that dies has its tasks
    moved to the others by the scheduler.

A task's result depends only on its inputs, so all three backends give bitwise the same
results (tested for :func:`whipple.sim.sweep.sweep` and ``whipple sweep``); only the
order in which they finish differs. That needs the same BLAS threading everywhere: a
multi-threaded BLAS splits its sums differently (``fit_weave_*`` of a rollout differed
at 1e-11 relative), so ``serial`` runs each task with BLAS limited to one thread
(:func:`single_threaded_blas`, threadpoolctl), as the workers of the other two run,
whatever ``OPENBLAS_NUM_THREADS`` this process started with.

:meth:`Executor.run` yields each task as it finishes as a :class:`Done` (its index in
the input, its value or the exception it raised); :meth:`Executor.map` returns the
values in input order and raises the first error.

Use::

    with open_executor("processes", workers=4) as ex:
        for done in ex.run(fn, items):
            out[done.index] = done.result()
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import as_completed as _as_completed
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from whipple.errors import InputError

__all__ = [
    "BACKENDS",
    "Done",
    "Executor",
    "SerialExecutor",
    "ProcessExecutor",
    "DaskExecutor",
    "open_executor",
    "parse_backend",
    "single_threaded_blas",
    "default_workers",
    "worker_pool",
]

#: Backend names accepted by :func:`open_executor` (beside a Dask scheduler address).
BACKENDS: tuple[str, ...] = ("serial", "processes", "dask")

#: Thread-count variables of the BLAS libraries numpy may use. Worker processes get 1:
#: the workers already fill the cores, and nested BLAS threads slow small linear algebra
#: down (docs/measurements.md).
_BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

#: Dask settings of a ``LocalCluster`` (the scheduler, nannies and workers) that turn
#: off or slow down periodic work, each pure overhead for these CPU-bound tasks (what
#: each saves: docs/measurements.md, "Dask settings"):
#:
#: * the statistical profiler (samples the running task's stack every 10 ms, holding the
#:   GIL while it does): off;
#: * the event-loop tick (a monitor of blocked loops, 20 ms by default): 1 s (a blocked
#:   loop is still reported, at 1 s resolution);
#: * the nannies' memory monitor (100 ms by default): 500 ms (the cases use tens of MB;
#:   a worker past its limit is stopped up to 0.4 s later);
#: * the system monitor (dashboard plots of CPU and memory, 500 ms by default): 2 s;
#: * ``MALLOC_TRIM_THRESHOLD_=65536``, which the nannies set for their workers (glibc
#:   gives freed memory back to the system above 64 kB): unset, glibc's own default, so
#:   the pages of large arrays are not returned and faulted in again.
DASK_CONFIG: dict[str, object] = {
    "distributed.worker.profile.enabled": False,
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "500ms",
    "distributed.admin.system-monitor.interval": "2s",
}


def _saved_environ(keys: Iterable[str]) -> dict[str, str | None]:
    """The values of these environment variables now (``None`` where unset)."""
    return {k: os.environ.get(k) for k in keys}


def _restore_environ(saved: dict[str, str | None]) -> None:
    """Put back what :func:`_saved_environ` saved (unsetting what was unset)."""
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def default_workers() -> int:
    """CPUs this process may run on (``os.sched_getaffinity`` where available)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class Done:
    """One finished task.

    Attributes
    ----------
    index : int
        Position of its item in the input.
    value : object
        What the function returned (``None`` on error).
    error : BaseException or None
        What it raised, or what the backend raised for it (a dead worker:
        ``BrokenProcessPool``, Dask's ``KilledWorker``, a cancellation).
    """

    index: int
    value: Any = None
    error: BaseException | None = None

    def result(self) -> Any:
        """The value; raises the error if there is one."""
        if self.error is not None:
            raise self.error
        return self.value


class Executor:
    """Runs ``fn(item)`` for many items; a context manager (see the module docstring).

    Attributes
    ----------
    name : str
        ``serial``, ``processes`` or ``dask``.
    workers : int
        Number of tasks that can run at once (for chunking work).
    """

    name = "executor"
    workers = 1

    def run(
        self, fn: Callable[[Any], Any], items: Sequence[Any], *, keys: Sequence[str] | None = None
    ) -> Iterator[Done]:
        """Start ``fn(item)`` for every item now; iterate over them as they finish.

        Parameters
        ----------
        fn : callable
            A module-level function (picklable) of one argument.
        items : sequence
            Its arguments (picklable).
        keys : sequence of str, optional
            Names of the tasks (Dask keys; other backends ignore them). Default unique
            random names.

        Returns
        -------
        iterator of Done
            In the order the tasks finish (the input order for ``serial``, which runs
            each task when the iterator reaches it).
        """
        raise NotImplementedError

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any], on_done=None) -> list[Any]:
        """``[fn(item) for item in items]`` on this backend, in input order.

        Parameters
        ----------
        on_done : callable, optional
            Called with no argument after each task finishes (a progress bar).
        fn : callable
            A module-level function (picklable) of one argument.
        items : iterable
            Its arguments (picklable).

        Raises
        ------
        BaseException
            The first error of a task, in the order they finish.
        """
        items = list(items)
        out: list[Any] = [None] * len(items)
        for done in self.run(fn, items):
            out[done.index] = done.result()
            if on_done is not None:
                on_done()
        return out

    def close(self) -> None:
        """Release the workers (waits for running tasks)."""

    def abort(self) -> None:
        """Release the workers now, cancelling queued tasks (on an error or interrupt)."""
        self.close()

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, typ, exc, tb) -> None:
        if exc is None:
            self.close()
        else:
            self.abort()


_BLAS_CONTROLLER: list[Any] = []


@contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Run the block with every BLAS/OpenMP library of this process on one thread.

    What the workers of ``processes`` and ``dask`` get from their environment
    (:data:`_BLAS_THREAD_VARS`), for this process, whose BLAS started before any such
    variable could be set: threadpoolctl's limit on the libraries loaded now (numpy's
    and scipy's OpenBLAS, MKL, OpenMP), restored when the block ends.
    """
    import numpy  # noqa: F401  (loads numpy's BLAS before the libraries are listed)
    import scipy.linalg  # noqa: F401  (and scipy's)
    from threadpoolctl import ThreadpoolController

    if not _BLAS_CONTROLLER:
        _BLAS_CONTROLLER.append(ThreadpoolController())
    with _BLAS_CONTROLLER[0].limit(limits=1):
        yield


def _call_single_threaded(fn: Callable[[Any], Any], item: Any) -> Any:
    """``fn(item)`` under :func:`single_threaded_blas` (a task on any backend).

    The pools' workers also get one BLAS thread from their environment; this holds where
    the environment says otherwise (a user's ``OPENBLAS_NUM_THREADS``, a Dask cluster
    started elsewhere).
    """
    with single_threaded_blas():
        return fn(item)


class SerialExecutor(Executor):
    """Runs every task in this process, in the order given, with single-threaded BLAS."""

    name = "serial"
    workers = 1

    def run(self, fn, items, *, keys=None) -> Iterator[Done]:
        for i, item in enumerate(items):
            try:
                with single_threaded_blas():  # as the workers of the other backends
                    value = fn(item)
            except Exception as exc:  # a task's error is its result; Ctrl-C is not
                yield Done(i, error=exc)
            else:
                yield Done(i, value)


# ---------------------------------------------------------------------- processes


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


class ProcessExecutor(Executor):
    """A ``spawn`` process pool whose workers run single-threaded BLAS and die with us.

    Parameters
    ----------
    workers : int, optional
        Worker processes (default :func:`default_workers`).
    """

    name = "processes"

    def __init__(self, workers: int | None = None) -> None:
        self.workers = int(workers or default_workers())
        self._saved = _saved_environ(_BLAS_THREAD_VARS)
        for k in _BLAS_THREAD_VARS:  # inherited by the workers, which spawn on demand
            os.environ[k] = "1"  # whatever this process has: rows equal on every backend
        try:
            self.pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=get_context("spawn"),
                initializer=_die_with_parent,
                initargs=(os.getpid(),),
            )
        except BaseException:
            _restore_environ(self._saved)
            raise

    def run(self, fn, items, *, keys=None) -> Iterator[Done]:
        futures = {
            self.pool.submit(_call_single_threaded, fn, item): i for i, item in enumerate(items)
        }
        return self._finished(futures)

    @staticmethod
    def _finished(futures) -> Iterator[Done]:
        for fut in _as_completed(futures):
            exc = fut.exception()
            yield Done(futures[fut], None if exc else fut.result(), exc)

    def close(self) -> None:
        try:
            self.pool.shutdown(wait=True)
        finally:
            _restore_environ(self._saved)

    def abort(self) -> None:
        try:
            _stop_workers(self.pool)
        finally:
            _restore_environ(self._saved)


@contextmanager
def worker_pool(workers: int) -> Iterator[ProcessPoolExecutor]:
    """The bare :class:`~concurrent.futures.ProcessPoolExecutor` of :class:`ProcessExecutor`.

    For code that wants ``submit`` and ``as_completed`` itself; new code uses
    :func:`open_executor`. Workers run single-threaded BLAS and die with this process;
    an exception in the block terminates them.

    Parameters
    ----------
    workers : int
        Number of worker processes.
    """
    ex = ProcessExecutor(workers)
    try:
        yield ex.pool
    except BaseException:
        ex.abort()
        raise
    ex.close()


# ---------------------------------------------------------------------------- Dask


class DaskExecutor(Executor):
    """Dask distributed: a ``LocalCluster``, or an existing cluster.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:port``) or a scheduler file
        (written by ``dask scheduler --scheduler-file FILE``); ``None``: start a
        ``LocalCluster`` of ``workers`` single-threaded worker processes (with
        :data:`DASK_CONFIG`), closed with this executor.
    workers : int, optional
        Workers of the ``LocalCluster`` (default :func:`default_workers`).

    Raises
    ------
    ValueError
        ``--scheduler:`` when Dask is not installed or the scheduler cannot be reached.
    """

    name = "dask"

    def __init__(self, scheduler: str | None = None, workers: int | None = None) -> None:
        try:
            import dask
            from distributed import Client, LocalCluster
        except ImportError:
            raise InputError(
                "--scheduler: Dask distributed is not installed "
                "(pip install 'whipple-rig[cluster]'); --scheduler serial or processes "
                "runs without it"
            ) from None
        self.cluster = None
        # The nannies set their pre-spawn variables (BLAS threads, PYTHONHASHSEED, ...) in
        # this process's environment before each spawn and leave them there. They are put
        # back once the workers have started, and again on close (a nanny that restarts
        # a dead worker sets them anew).
        spawn_env = [*dask.config.get("distributed.nanny.pre-spawn-environ", {}), "PYTHONHASHSEED"]
        self._environ = _saved_environ(spawn_env)
        try:
            if scheduler is None:
                with dask.config.set(DASK_CONFIG):
                    self.cluster = LocalCluster(
                        n_workers=int(workers or default_workers()),
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address="127.0.0.1:0",  # no fixed port (8787 may be taken)
                        silence_logs=40,
                    )
                _restore_environ(self._environ)  # the workers have started
                self.client = Client(self.cluster)
            elif Path(scheduler).is_file():
                self.client = Client(scheduler_file=scheduler, timeout="20s")
            else:
                self.client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError, ValueError, KeyError, AssertionError) as exc:
            # ValueError, KeyError, AssertionError: a scheduler file that is not one
            if self.cluster is not None:
                self.cluster.close()
            _restore_environ(self._environ)
            why = str(exc) or f"{type(exc).__name__}: not a scheduler file?"
            raise InputError(f"--scheduler: cannot reach {scheduler!r} ({why})") from None
        info = self.client.scheduler_info().get("workers", {})
        self.workers = sum(int(w.get("nthreads", 1)) for w in info.values()) or int(workers or 1)

    def run(self, fn, items, *, keys=None) -> Iterator[Done]:
        items = list(items)
        task = partial(_call_single_threaded, fn)  # one BLAS thread on any cluster
        if keys is None:
            futures = self.client.map(task, items, pure=False)
        else:
            # pure=False: the keys are given, and a pure map would also tokenize
            # every item (its cost: docs/measurements.md).
            futures = self.client.map(task, items, key=list(keys), pure=False)
        return self._finished(futures)

    def _finished(self, futures) -> Iterator[Done]:
        from asyncio import CancelledError

        from distributed import as_completed

        # as_completed must run on this client's event loop: by default it takes the
        # *default* client's, which is another one as soon as a later Client exists in
        # this process (a user's, a second cluster's), and then our results wait for
        # that loop's next wake-up. Each result is fetched here, once its task has
        # finished, not gathered with with_results=True (docs/measurements.md).
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in as_completed(futures, loop=self.client.loop):
            i = index[fut.key]
            try:
                done = Done(i, fut.result())
            except (Exception, CancelledError) as exc:  # the task's, KilledWorker, cancelled
                done = Done(i, error=exc)
            fut.release()
            yield done

    def close(self) -> None:
        try:
            self.client.close()
        finally:
            try:
                if self.cluster is not None:
                    self.cluster.close()
            finally:
                _restore_environ(self._environ)


# ------------------------------------------------------------------------ choosing


def parse_backend(spec: str | None, default: str = "processes") -> tuple[str, str | None]:
    """Backend and Dask scheduler of a ``--scheduler``-style choice.

    Parameters
    ----------
    spec : str or None
        ``serial``, ``processes``, ``dask`` (or ``local``: a Dask ``LocalCluster``), a
        Dask scheduler address (``tcp://host:port``, any ``scheme://``) or an existing
        scheduler file; ``None``: ``default``.
    default : str
        One of :data:`BACKENDS`.

    Returns
    -------
    backend : str
        One of :data:`BACKENDS`.
    scheduler : str or None
        The address or file for ``dask``; ``None`` for a ``LocalCluster``.

    Raises
    ------
    ValueError
        ``--scheduler: ...`` for anything else.
    """
    if spec is None:
        spec = default
    spec = str(spec).strip()
    if spec in ("serial", "processes"):
        return spec, None
    if spec in ("dask", "local"):
        return "dask", None
    if "://" in spec or Path(spec).is_file():
        return "dask", spec
    raise InputError(
        f"--scheduler: {spec!r} is not serial, processes, local, a Dask scheduler address "
        "(tcp://host:port) or an existing scheduler file"
    )


def open_executor(
    backend: str | None = None, workers: int | None = None, *, default: str = "processes"
) -> Executor:
    """An :class:`Executor` for a backend name or a Dask scheduler address.

    Parameters
    ----------
    backend : str, optional
        See :func:`parse_backend` (``serial``, ``processes``, ``dask``/``local``, an
        address or scheduler file); ``None``: ``default``.
    workers : int, optional
        Processes of ``processes`` and of a Dask ``LocalCluster`` (default: CPUs);
        ignored for ``serial`` and an existing cluster. ``processes`` with one worker
        runs serially (nothing to gain from a pool).
    default : str
        Backend when ``backend`` is ``None``.

    Returns
    -------
    Executor
        Use it as a context manager.

    Raises
    ------
    ValueError
        ``workers:`` for a bad count; ``--scheduler:`` for an unknown backend or a
        scheduler that cannot be reached.
    """
    if workers is not None and (
        isinstance(workers, bool) or int(workers) != workers or workers < 1
    ):
        raise InputError(f"workers: must be an integer >= 1, got {workers!r}")
    name, scheduler = parse_backend(backend, default)
    if name == "serial" or (name == "processes" and (workers or default_workers()) <= 1):
        return SerialExecutor()
    if name == "processes":
        return ProcessExecutor(workers)
    return DaskExecutor(scheduler, workers)
