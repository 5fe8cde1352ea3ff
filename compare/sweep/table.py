"""The results table ``DIR/results.csv``: its columns, reading it, appending to it.

Every cell is text (floats as their shortest round-trip ``repr``); rows are appended and
flushed one by one and fsynced at least every second (:class:`_Table`), and a torn last
line (a writer killed mid-row) is repaired on the next open.
"""

from __future__ import annotations

import csv
import io
import math
import os
import time
from pathlib import Path

import numpy as np

from whipple.errors import InputError
from whipple.linear.parameters import PARAMETER_NAMES

__all__ = ["COLUMNS", "RESULTS", "read_results", "results_path"]

_MODES = (("weave", 0), ("capsize", 2), ("castor", 3))
_EIG = [f"{m}_{part}" for m, _ in _MODES for part in ("re", "im")]
#: Columns of ``results.csv``, in order. Eigenvalues in 1/s, speeds in m/s, the design
#: parameters ``p_<symbol>`` in SI units; ``err_*`` is MuJoCo minus linear theory;
#: ``max_abs_err`` the largest ``|err|`` of the four modes, ``weave_abs_err`` the weave's,
#: ``max_rel_err`` the largest ``|err| / max(|lambda|, 1 1/s)``.
COLUMNS: tuple[str, ...] = (
    "case", "bike", "digest", "task", "speed", "profile", "duration", "status", "reason",
    *(f"lin_{c}" for c in _EIG), *(f"mj_{c}" for c in _EIG), *(f"err_{c}" for c in _EIG),
    "max_abs_err", "weave_abs_err", "max_rel_err",
    "theory_weave_speed", "theory_capsize_speed", "mj_weave_speed", "mj_capsize_speed",
    "err_weave_speed", "err_capsize_speed",
    "fit_weave_re", "fit_weave_im", "fit_err_weave_re", "fit_err_weave_im",
    "warnings",
    *(f"p_{k}" for k in PARAMETER_NAMES),
)  # fmt: skip
RESULTS = "results.csv"


def results_path(out: str | os.PathLike) -> Path:
    """``out/results.csv``.

    Parameters
    ----------
    out : str or PathLike
        The sweep's output folder.
    """
    return Path(out) / RESULTS


def _cell(x) -> str:
    if x is None:
        return ""
    if isinstance(x, (float, np.floating)):
        return repr(float(x)) if math.isfinite(x) else ("nan" if math.isnan(x) else repr(x))
    return str(x)


def read_results(out: str | os.PathLike) -> dict[str, dict[str, str]]:
    """Rows of ``out/results.csv`` keyed by case id (complete lines only).

    Parameters
    ----------
    out : str or PathLike
        The sweep's output folder.

    Raises
    ------
    ValueError
        ``--out: ...`` when the file has other columns than :data:`COLUMNS`.
    """
    path = results_path(out)
    if not path.exists():
        return {}
    text = path.read_text("utf-8")
    rows: dict[str, dict[str, str]] = {}
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        return {}
    if tuple(header) != COLUMNS:
        raise InputError(
            f"--out: {path} has other columns than this version writes; use another --out"
        )
    for cells in reader:
        if len(cells) == len(COLUMNS):
            row = dict(zip(COLUMNS, cells, strict=True))
            rows[row["case"]] = row
    return rows


class _Table:
    """Append-only writer of ``results.csv``; repairs a torn last line on open."""

    def __init__(self, out: Path) -> None:
        self.path = results_path(out)
        out.mkdir(parents=True, exist_ok=True)
        if self.path.exists():
            text = self.path.read_text("utf-8")
            if text and not text.endswith("\n"):  # a writer died mid-line
                keep = text[: text.rfind("\n") + 1]
                tmp = self.path.with_name(RESULTS + ".tmp")
                tmp.write_text(keep, "utf-8")
                os.replace(tmp, self.path)
        new = not self.path.exists() or self.path.stat().st_size == 0
        self._synced = -math.inf
        self.fh = open(self.path, "a", encoding="utf-8", newline="")
        self.writer = csv.writer(self.fh, lineterminator="\n")
        if new:
            self.writer.writerow(COLUMNS)
            self._sync()

    #: Seconds between fsyncs: every row is flushed to the operating system at once (a
    #: killed process loses nothing), and forced to the disk at most this often and on
    #: close (an operating-system crash loses at most this much).
    SYNC_INTERVAL = 1.0

    def _sync(self) -> None:
        self.fh.flush()
        os.fsync(self.fh.fileno())
        self._synced = time.monotonic()

    def write(self, row: dict[str, str]) -> None:
        self.writer.writerow([row[k] for k in COLUMNS])
        self.fh.flush()
        if time.monotonic() - self._synced >= self.SYNC_INTERVAL:
            self._sync()

    def close(self) -> None:
        self._sync()
        self.fh.close()
