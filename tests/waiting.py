"""Waiting in tests without asserting how fast the machine is.

No test asserts a wall-clock bound: a busy machine (CI, other jobs) makes any such bound
flaky. Tests assert what the code guarantees (a signal checked between chunks, a task
never finished, a stage called once for the whole batch) and wait for events by polling.
:data:`HANG_GUARD_S` only ends a wait that would otherwise never end (a real hang), far
beyond any expected duration on a loaded machine; it is not a performance claim.
"""

from __future__ import annotations

import time
from collections.abc import Callable

#: Longest any one wait of the suite may take before it is called a hang (s).
HANG_GUARD_S = 900.0


def wait_until(pred: Callable[[], bool], what: str, poll: float = 0.05) -> None:
    """Poll ``pred`` until it holds; fail only after :data:`HANG_GUARD_S`.

    Parameters
    ----------
    pred : callable
        The condition, called without arguments.
    what : str
        What is waited for, for the failure message.
    poll : float
        Time between two calls of ``pred`` (s).
    """
    deadline = time.monotonic() + HANG_GUARD_S
    while not pred():
        if time.monotonic() > deadline:
            raise AssertionError(f"hung: {what} did not happen in {HANG_GUARD_S:.0f} s")
        time.sleep(poll)
