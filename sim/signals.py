"""SIGTERM as an interruption, and interruptions held off where they would break things.

``timeout``, CI cancellation and ``kill`` send SIGTERM, whose default action ends the
process at once and leaves an MCAP log without its summary. Within
:func:`terminate_as_interrupt`, SIGTERM raises :class:`Terminated` (a
``KeyboardInterrupt``) in the main thread instead; the rollout steps MuJoCo in chunks of
at most 1000 steps (:data:`sim.rollout._CHUNK_STEPS`), so the exception arrives within
milliseconds, and :func:`sim.mcaplog.record` closes the log with
``result.status = "terminated"`` (``"interrupted"`` for Ctrl-C).

Python raises the exception of a signal at whatever line runs when it arrives. Two
places must not be cut there, and hold it off with :func:`deferred_signals` until they
end:

- a log's writer (:class:`sim.mcaplog.LogWriter`): cut while it opens the file, it would
  leave a log that no one closes; cut within a record, a torn one;
- a chunk of MuJoCo steps: MuJoCo's bindings call Python (``mujoco.rollout``), and an
  interruption raised inside them comes out as ``mujoco.UnexpectedError: cannot find
  `callable```, an internal error (exit 70) where Ctrl-C was meant (exit 130).
"""

from __future__ import annotations

import signal
import threading

__all__ = [
    "Terminated",
    "terminate_as_interrupt",
    "deferred_signals",
    "run_status",
    "EXIT_TERMINATED",
]

#: Exit status of a process ended by SIGTERM (128 + 15), the shell's convention.
EXIT_TERMINATED = 128 + int(signal.SIGTERM)

#: The signals that :func:`terminate_as_interrupt` turns into :class:`Terminated`.
_TERMINATING = (signal.SIGTERM, signal.SIGHUP)

_depth = 0  # how many deferred_signals blocks the main thread is in
_pending: int | None = None  # the first signal that arrived within them


class Terminated(KeyboardInterrupt):
    """SIGTERM was received."""


def _exception(signum: int) -> KeyboardInterrupt:
    if signum == signal.SIGINT:
        return KeyboardInterrupt()
    return Terminated(f"terminated by signal {signal.Signals(signum).name}")


def _handle(signum, frame) -> None:
    """The handler of SIGINT, SIGTERM and SIGHUP: raise now, or at the end of the block."""
    global _pending
    if _depth > 0:
        if _pending is None:
            _pending = signum
        return
    raise _exception(signum)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def terminate_as_interrupt() -> _TerminateAsInterrupt:
    """Within the block, SIGTERM (and SIGHUP) raise :class:`Terminated`.

    Ctrl-C raises ``KeyboardInterrupt`` as usual (unless it is ignored or has a handler
    of its own, which are kept). Within :func:`deferred_signals` blocks all three wait
    for the block's end. Outside the main thread (where Python cannot install handlers)
    it does nothing. The previous handlers are restored on exit.

    Returns
    -------
    context manager
        For ``with terminate_as_interrupt(): ...``.
    """
    return _TerminateAsInterrupt()


class _TerminateAsInterrupt:
    def __enter__(self) -> None:
        self._saved: dict[int, object] = {}
        if not _main_thread():
            return
        for sig in _TERMINATING:
            self._saved[sig] = signal.signal(sig, _handle)
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self._saved[signal.SIGINT] = signal.signal(signal.SIGINT, _handle)

    def __exit__(self, *exc) -> None:
        for sig, handler in self._saved.items():
            signal.signal(sig, handler)


def deferred_signals() -> _Deferred:
    """Hold off Ctrl-C and :func:`terminate_as_interrupt`'s signals until the block ends.

    A signal that arrives within the block is remembered; the block runs to its end, and
    then its exception (``KeyboardInterrupt``, :class:`Terminated`) is raised. Blocks
    nest (the outermost raises). Ctrl-C is held off also outside
    :func:`terminate_as_interrupt` where it has Python's default handler; a signal that
    is ignored or has a handler of its own is left alone. Outside the main thread (where
    no signal handler runs) it does nothing.

    Keep the blocks short: they are how long an interruption waits.

    Returns
    -------
    context manager
        For ``with deferred_signals(): ...``.
    """
    return _Deferred()


class _Deferred:
    def __enter__(self) -> None:
        global _depth
        self._saved = None
        self._counted = _main_thread()
        if not self._counted:
            return
        if _depth == 0 and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self._saved = signal.signal(signal.SIGINT, _handle)
        _depth += 1

    def __exit__(self, *exc) -> None:
        global _depth, _pending
        if not self._counted:
            return
        _depth -= 1
        if self._saved is not None:
            signal.signal(signal.SIGINT, self._saved)
        if _depth == 0 and _pending is not None:
            signum, _pending = _pending, None
            raise _exception(signum)


def run_status(exc: BaseException) -> str:
    """The ``result.status`` of a log whose run ended with ``exc``.

    Parameters
    ----------
    exc : BaseException
        What ended the run.

    Returns
    -------
    str
        ``"terminated"`` (SIGTERM, SIGHUP: :class:`Terminated`), ``"interrupted"``
        (Ctrl-C) or ``"error"``.
    """
    if isinstance(exc, Terminated):
        return "terminated"
    if isinstance(exc, KeyboardInterrupt):
        return "interrupted"
    return "error"
