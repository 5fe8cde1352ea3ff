"""Progress of long runs on standard error, fit for terminals and CI logs alike."""

from __future__ import annotations

import math
import sys
import time
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """Progress of a long run on standard error.

    On a terminal the line is redrawn in place (``\\r``) at most ``1/min_interval`` times
    a second; elsewhere (CI logs, files) plain lines are written, at most one every
    ``line_interval`` seconds, plus the last. One class for every
    long run of the rig (rollouts, sweeps, convergence, rendering, ``simulate``).

    Two kinds of line: by default a bar on a terminal (``label [###...] 3/10 0.4 s``) and
    ``label: 3/10 done, 0.4 s`` elsewhere; with ``rate`` (the unit counted, e.g.
    ``"cases"``) the same line everywhere, with the failures, the rate and an estimated
    finish: ``label: 3/10 done, 1 failed, 2.50 cases/s, 1 s elapsed, ETA 3 s``.

    Parameters
    ----------
    total : int
        Number of items.
    label : str
        What is counted, e.g. ``"render"``.
    stream : file, optional
        Default standard error.
    width : int
        Bar width (characters) on a terminal.
    enabled : bool
        ``False`` writes nothing.
    line_interval : float
        Seconds between plain lines (s).
    min_interval : float
        Seconds between redraws on a terminal (s).
    rate : str, optional
        Unit of the rate (``"cases"``): the line counts failures (``update(failed=...)``)
        and gives the rate and the estimated time left.
    """

    def __init__(
        self,
        total: int,
        label: str = "",
        stream: TextIO | None = None,
        width: int = 30,
        *,
        enabled: bool = True,
        line_interval: float = 5.0,
        min_interval: float = 0.1,
        rate: str | None = None,
    ) -> None:
        self.total, self.label, self.width = max(int(total), 0), label, width
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.rate = rate
        self.done = 0
        self.failed = 0
        self.t0 = time.perf_counter()
        self._last = -math.inf
        self._interval = min_interval if self._tty() else line_interval
        self._closed = False
        self._draw(force=True)

    def _tty(self) -> bool:
        try:
            return bool(self.stream.isatty())
        except (AttributeError, ValueError):
            return False

    def update(self, n: int = 1, *, failed: int = 0) -> None:
        """Advance by ``n`` items, ``failed`` of them failed; the last one ends the line.

        Parameters
        ----------
        n : int
            Items done since the last update.
        failed : int
            How many of them failed (counted on the line when ``rate`` is set).
        """
        self.done = min(self.done + n, self.total) if self.total else self.done + n
        self.failed += int(failed)
        self._draw(force=self.done >= self.total)

    def close(self) -> None:
        """End the progress line (also when stopped early)."""
        if not self._closed and self.enabled and self._tty():
            self.stream.write("\n")
            self.stream.flush()
        self._closed = True

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def text(self) -> str:
        """The progress line (without ``\\r`` or newline)."""
        el = time.perf_counter() - self.t0
        if self.rate is None:
            return f"{self.label}: {self.done}/{self.total} done, {el:.1f} s"
        rate = self.done / el if el > 0 else 0.0
        left = self.total - self.done
        eta = f"{left / rate:.0f} s" if rate > 0 and left else ("0 s" if not left else "?")
        return (
            f"{self.label}: {self.done}/{self.total} done, {self.failed} failed, "
            f"{rate:.2f} {self.rate}/s, {el:.0f} s elapsed, ETA {eta}"
        )

    def _draw(self, force: bool = False) -> None:
        if not self.enabled or self._closed:
            return
        now = time.perf_counter()
        if not force and now - self._last < self._interval:
            return
        self._last = now
        finished = self.total and self.done >= self.total
        if self._tty():
            if self.rate is None:
                filled = int(self.width * self.done / max(self.total, 1))
                bar = "#" * filled + "." * (self.width - filled)
                el = now - self.t0
                self.stream.write(f"\r{self.label} [{bar}] {self.done}/{self.total} {el:6.1f} s")
            else:
                self.stream.write("\r" + self.text())
            if finished:
                self.stream.write("\n")
                self._closed = True
        else:
            self.stream.write(self.text() + "\n")
            if finished:
                self._closed = True
        self.stream.flush()
