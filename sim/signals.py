"""SIGTERM as an interruption, so that a terminated run closes its outputs like Ctrl-C.

``timeout``, CI cancellation and ``kill`` send SIGTERM, whose default action ends the
process at once and leaves an MCAP log without its summary. Within
:func:`terminate_as_interrupt`, SIGTERM raises :class:`Terminated` (a
``KeyboardInterrupt``) in the main thread instead; the rollout steps MuJoCo in chunks of
at most 1000 steps (:data:`sim.rollout._CHUNK_STEPS`), so the exception arrives within
milliseconds, and :func:`sim.mcaplog.record` closes the log with
``result.status = "terminated"`` (``"interrupted"`` for Ctrl-C).
"""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["Terminated", "terminate_as_interrupt", "EXIT_TERMINATED"]

#: Exit status of a process ended by SIGTERM (128 + 15), the shell's convention.
EXIT_TERMINATED = 128 + int(signal.SIGTERM)


class Terminated(KeyboardInterrupt):
    """SIGTERM was received."""


def _raise(signum, frame) -> None:
    raise Terminated(f"terminated by signal {signal.Signals(signum).name}")


@contextlib.contextmanager
def terminate_as_interrupt():
    """Within the block, SIGTERM (and SIGHUP) raise :class:`Terminated`.

    Outside the main thread (where Python cannot install handlers) it does nothing. The
    previous handlers are restored on exit.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        saved[sig] = signal.signal(sig, _raise)
    try:
        yield
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler)
