"""Interruptions held off where they would break a log or a MuJoCo call (sim.signals).

Python raises a signal's exception at whatever line runs when it arrives. Found by
sending Ctrl-C to ``whipple simulate`` while its log was being opened, under load (9 of 80
tries failed): the log was left ``NAME.partial`` (the writer's constructor was cut
before ``record`` could close it), and Ctrl-C inside MuJoCo's bindings came out as
``mujoco.UnexpectedError: cannot find `callable``` (exit 70, or -2). These tests deliver
the signal at those very places with ``signal.raise_signal``, so they do not depend on
timing.
"""

from __future__ import annotations

import signal
import threading

import pytest

from whipple.linear.parameters import load
from whipple.sim import foxglove as fx
from whipple.sim.mcaplog import read_log, record
from whipple.sim.rollout import Simulator
from whipple.sim.signals import Terminated, deferred_signals, run_status, terminate_as_interrupt
from whipple.sim.state import Perturbation


@pytest.fixture(autouse=True)
def default_sigint():
    """Python's own Ctrl-C handler during each test, whatever started the tests."""
    saved = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, saved)


@pytest.fixture(scope="module")
def bench():
    return load("benchmark")


def test_ctrl_c_within_the_block_waits_for_its_end() -> None:
    ran = []
    with pytest.raises(KeyboardInterrupt) as info:
        with deferred_signals():
            signal.raise_signal(signal.SIGINT)
            ran.append("after the signal")
    assert ran == ["after the signal"]
    assert type(info.value) is KeyboardInterrupt
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored


def test_nested_blocks_raise_at_the_outermost_end() -> None:
    ran = []
    with pytest.raises(KeyboardInterrupt):
        with deferred_signals():
            with deferred_signals():
                signal.raise_signal(signal.SIGINT)
            ran.append("inner block ended, outer still running")
    assert ran == ["inner block ended, outer still running"]
    with deferred_signals():  # nothing left pending
        pass


def test_outside_a_block_ctrl_c_is_raised_at_once() -> None:
    ran = []
    with pytest.raises(KeyboardInterrupt):
        signal.raise_signal(signal.SIGINT)
        ran.append("never")
    assert ran == []


def test_sigterm_is_terminated_and_waits_for_the_block() -> None:
    ran = []
    with terminate_as_interrupt():
        with pytest.raises(Terminated, match="SIGTERM"):
            with deferred_signals():
                signal.raise_signal(signal.SIGTERM)
                ran.append("after the signal")
        with pytest.raises(Terminated):
            signal.raise_signal(signal.SIGTERM)  # outside a block: at once
    assert ran == ["after the signal"]
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # restored


def test_a_handler_of_the_users_own_is_left_alone() -> None:
    seen: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, frame: seen.append(signum))
    with terminate_as_interrupt(), deferred_signals():
        signal.raise_signal(signal.SIGINT)
        assert seen == [signal.SIGINT]  # called at once, by its own handler
    assert seen == [signal.SIGINT]


def test_outside_the_main_thread_it_does_nothing() -> None:
    errors: list[BaseException] = []

    def body() -> None:
        try:
            with terminate_as_interrupt(), deferred_signals():
                pass
        except BaseException as exc:  # reported below
            errors.append(exc)

    worker = threading.Thread(target=body)
    worker.start()
    worker.join()
    assert errors == []


def test_run_status_names_what_ended_the_run() -> None:
    assert run_status(Terminated("x")) == "terminated"
    assert run_status(KeyboardInterrupt()) == "interrupted"
    assert run_status(ValueError("x")) == "error"


def test_ctrl_c_while_the_log_opens_closes_it_with_its_status(tmp_path, bench, monkeypatch) -> None:
    # The window the subprocess test hit: the signal arrives within LogWriter's
    # constructor (here, as it draws the bodies), before record() holds a writer.
    drawn = fx.scene_bodies

    def interrupted(*args, **kwargs):
        signal.raise_signal(signal.SIGINT)
        return drawn(*args, **kwargs)

    monkeypatch.setattr(fx, "scene_bodies", interrupted)
    path = tmp_path / "open.mcap"
    with pytest.raises(KeyboardInterrupt):
        record(path, bench, 5.0, 1.0, Perturbation.kick(0.1))
    log = read_log(path)
    assert log.verified and not log.complete
    assert log.metadata["result"]["status"] == "interrupted"
    assert log.topics["/bicycle"] == 1  # the constructor ran to its end first
    assert log.t.size == 0


def test_ctrl_c_within_a_block_leaves_the_block_whole(tmp_path, bench, monkeypatch) -> None:
    # The signal arrives after a block's /sim/state chunk, before its /tf: the block is
    # written whole, then the run stops.
    transforms = fx.transforms_payloads
    calls: list[int] = []

    def interrupted(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            signal.raise_signal(signal.SIGINT)
        return transforms(*args, **kwargs)

    monkeypatch.setattr(fx, "transforms_payloads", interrupted)
    path = tmp_path / "block.mcap"
    with pytest.raises(KeyboardInterrupt):
        record(path, bench, 5.0, 3.0, Perturbation.kick(0.1), block_duration=0.5)
    log = read_log(path)
    assert log.verified and log.metadata["result"]["status"] == "interrupted"
    assert len(calls) == 2  # no block after the signal
    n = log.topics["/sim/state"]
    assert n == log.topics["/tf"] == 201  # two whole blocks: records at 0 to 1 s, 200 Hz


def test_ctrl_c_during_a_mujoco_chunk_lets_it_finish(bench) -> None:
    # MuJoCo's bindings run Python inside their calls (mujoco.rollout); a signal raised
    # there came out as mujoco.UnexpectedError. Here it arrives as the chunk begins: the
    # chunk still runs to its end, then the run stops with KeyboardInterrupt.
    sim = Simulator(bench, "fast")
    stepped: list[int] = []

    class Interrupting:
        def __init__(self, inner) -> None:
            self.inner = inner

        def rollout(self, *args, nstep: int, **kwargs) -> None:
            signal.raise_signal(signal.SIGINT)
            self.inner.rollout(*args, nstep=nstep, **kwargs)
            stepped.append(nstep)

    from mujoco.rollout import Rollout

    sim._rollout = Interrupting(Rollout(nthread=0))
    with pytest.raises(KeyboardInterrupt):
        sim.run(5.0, 10.0, Perturbation.kick(0.1))
    assert len(stepped) == 1 and stepped[0] > 16  # one whole chunk, then no other
