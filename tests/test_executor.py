"""whipple.sim.executor: one interface, three backends (serial, processes, dask)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from tests.waiting import HANG_GUARD_S
from whipple.sim.executor import (
    ProcessExecutor,
    SerialExecutor,
    open_executor,
    parse_backend,
)


def _eig(seed: int) -> np.ndarray:
    # A little linear algebra whose result is exact to the bit on any backend.
    a = np.random.default_rng(seed).standard_normal((6, 6))
    return np.sort_complex(np.linalg.eigvals(a))


def _fail_on_three(x: int) -> int:
    if x == 3:
        raise ArithmeticError(f"three is refused ({x})")
    return x * x


def _alive(pid: int) -> bool:
    """Whether the process runs (not gone, not a zombie), from /proc.

    ``Process.is_alive`` can say True for a moment after the pool's manager thread
    reaped the process (its ``waitpid`` races ours).
    """
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_parse_backend():
    assert parse_backend(None) == ("processes", None)
    assert parse_backend(None, "dask") == ("dask", None)
    assert parse_backend("serial") == ("serial", None)
    assert parse_backend("local") == ("dask", None)
    assert parse_backend("tcp://10.0.0.1:8786") == ("dask", "tcp://10.0.0.1:8786")
    with pytest.raises(ValueError, match=r"^--scheduler: 'cluster' is not serial"):
        parse_backend("cluster")
    with pytest.raises(ValueError, match=r"^workers: must be an integer >= 1, got 0"):
        open_executor("processes", 0)


def test_one_worker_runs_serially():
    assert isinstance(open_executor("processes", 1), SerialExecutor)


@pytest.mark.parametrize("backend", ["serial", "processes"])
def test_errors_are_done_items_and_map_raises_them(backend):
    with open_executor(backend, 2) as ex:
        done = sorted(ex.run(_fail_on_three, [1, 2, 3, 4]), key=lambda d: d.index)
        assert [d.value for d in done] == [1, 4, None, 16]
        assert isinstance(done[2].error, ArithmeticError)
        assert ex.map(_fail_on_three, [5, 6]) == [25, 36]
    with pytest.raises(ArithmeticError, match="three is refused"):
        with open_executor(backend, 2) as ex:
            ex.map(_fail_on_three, [3])


def test_processes_equal_serial_bitwise():
    with open_executor("serial") as ex:
        ser = ex.map(_eig, range(6))
    with open_executor("processes", 2) as ex:
        par = ex.map(_eig, range(6))
    assert all(np.array_equal(a, b) for a, b in zip(ser, par, strict=True))


def _sleep_then_mark(path: str) -> None:
    """A long task that leaves a file behind if it is allowed to finish."""
    time.sleep(30.0)
    Path(path).touch()


def test_an_interrupt_terminates_the_pool_at_once(tmp_path):
    marks = [str(tmp_path / f"done{i}") for i in range(3)]
    with pytest.raises(KeyboardInterrupt):
        with ProcessExecutor(2) as ex:
            it = ex.run(_sleep_then_mark, marks)
            procs = []
            deadline = time.monotonic() + HANG_GUARD_S
            while len(procs) < 2 and time.monotonic() < deadline:
                procs = list(ex.pool._processes.values())
                time.sleep(0.05)
            raise KeyboardInterrupt
    # The workers are gone when the block exits, and no task finished: the pool did not
    # wait for the 30 s tasks (no wall-clock bound: a busy machine cannot fail this).
    assert procs and not any(_alive(p.pid) for p in procs)
    assert not any(Path(m).exists() for m in marks)
    del it


def test_workers_die_with_a_killed_parent(tmp_path):
    # The parent is SIGKILLed (no cleanup runs); PR_SET_PDEATHSIG / the watchdog end the
    # workers.
    script = textwrap.dedent(
        """
        import sys, time
        from whipple.sim.executor import ProcessExecutor
        ex = ProcessExecutor(2)
        it = ex.run(time.sleep, [60.0, 60.0])
        while len(ex.pool._processes) < 2:
            time.sleep(0.05)
        print(*ex.pool._processes, flush=True)
        time.sleep(60)
        """
    )
    with subprocess.Popen(
        [sys.executable, "-c", script],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,  # the orphaned resource tracker's note on semaphores
        text=True,
    ) as proc:
        try:
            pids = [int(x) for x in proc.stdout.readline().split()]
            assert len(pids) == 2
        finally:
            proc.kill()
            proc.wait()

    deadline = time.monotonic() + HANG_GUARD_S
    while any(_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(p) for p in pids)


_SPAWN_VARS = ("MALLOC_TRIM_THRESHOLD_", "OPENBLAS_NUM_THREADS", "PYTHONHASHSEED")


def _worker_settings() -> dict[str, object]:
    import dask

    return {
        "env": {k: os.environ.get(k) for k in _SPAWN_VARS},
        "profile": dask.config.get("distributed.worker.profile.enabled"),
        "tick": dask.config.get("distributed.admin.tick.interval"),
    }


@pytest.mark.slow
def test_dask_local_cluster_equals_serial_bitwise(monkeypatch):
    pytest.importorskip("distributed")
    for k in _SPAWN_VARS:
        monkeypatch.delenv(k, raising=False)
    with open_executor("serial") as ex:
        ser = ex.map(_eig, range(6))
    with open_executor("dask", 2) as ex:
        assert ex.workers == 2
        # The nannies' pre-spawn variables are out of this process's environment as
        # soon as the workers have started ...
        running_env = {k: os.environ.get(k) for k in _SPAWN_VARS}
        par = ex.map(_eig, range(6))
        done = sorted(ex.run(_fail_on_three, [2, 3]), key=lambda d: d.index)
        settings = list(ex.client.run(_worker_settings).values())
    assert all(np.array_equal(a, b) for a, b in zip(ser, par, strict=True))
    assert done[0].value == 4 and isinstance(done[1].error, ArithmeticError)
    assert math.isfinite(abs(par[0][0]))
    # The workers run with DASK_CONFIG (no profiler, a 1 s tick, glibc's own memory
    # trimming instead of Dask's 64 kB threshold) and single-threaded BLAS ...
    assert len(settings) == 2
    for s in settings:
        assert s["profile"] is False and s["tick"] == "1s"
        assert s["env"]["MALLOC_TRIM_THRESHOLD_"] is None
        assert s["env"]["OPENBLAS_NUM_THREADS"] == "1"
    # ... and after close.
    assert running_env == dict.fromkeys(_SPAWN_VARS)
    assert {k: os.environ.get(k) for k in _SPAWN_VARS} == dict.fromkeys(_SPAWN_VARS)


@pytest.mark.slow
def test_dask_results_arrive_with_another_client_in_the_process():
    # distributed.as_completed tracks futures on the *default* client's event loop
    # unless told otherwise; another Client made later in the same process (a user's
    # own, or a second cluster's) became the default and our results waited for its
    # loop's next wake-up: 2.0 s for 10 tasks of abs() (distributed 2026.11.0).
    # DaskExecutor passes its own loop.
    distributed = pytest.importorskip("distributed")
    with open_executor("dask", 1) as ex:
        other = distributed.Client(ex.cluster.scheduler_address, timeout="20s")
        try:
            assert distributed.default_client() is other
            loops = []
            real = distributed.as_completed

            def spy(futures, *args, **kwargs):
                loops.append(kwargs.get("loop"))
                return real(futures, *args, **kwargs)

            distributed.as_completed = spy
            try:
                out = ex.map(abs, range(-10, 0))
            finally:
                distributed.as_completed = real
        finally:
            other.close()
    assert out == list(range(10, 0, -1))
    # What makes the results arrive at once (not a wall-clock bound): the executor waits
    # on its own client's loop, not on the default client's.
    assert loops and all(loop is ex.client.loop for loop in loops)
