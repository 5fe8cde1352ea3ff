"""The results table ``DIR/results.csv``: its columns, reading it, appending to it.

Every cell is text (floats as their shortest round-trip ``repr``); rows are appended and
flushed one by one and fsynced at least every second (:class:`_Table`), and a torn last
line (a writer killed mid-row) is repaired on the next open.

Every line ends with a checksum cell, :data:`CHECK_COLUMN` (CRC-32 of the row's cells,
:func:`row_check`): :func:`read_results` keeps only rows that verify, so a changed digit,
a blanked cell, NUL bytes or an edited status is found and the case computed again on
resume. Of several verified rows of one case the last wins, as a rerun of a ``lost`` or
(``--retry-failed``) ``failed`` case appends one; but an ``ok`` row followed by another
row that differs is a conflict that no run writes, and the case is computed again. A
resumed sweep first rewrites the table with only the rows that verify (under a temporary
name, then renamed).
"""

from __future__ import annotations

import csv
import io
import math
import os
import time
import zlib
from pathlib import Path

import numpy as np

from whipple.errors import InputError
from whipple.linear.parameters import PARAMETER_NAMES

__all__ = ["COLUMNS", "CHECK_COLUMN", "RESULTS", "read_results", "results_path", "row_check"]

_MODES = (("weave", 0), ("capsize", 2), ("castor", 3))
_EIG = [f"{m}_{part}" for m, _ in _MODES for part in ("re", "im")]
#: Columns of ``results.csv``, in order. Eigenvalues in 1/s, speeds in m/s, the design
#: parameters ``p_<symbol>`` in SI units; ``engine`` the engine of a rollout
#: (:data:`whipple.sim.engines.REGISTRY`, ``mujoco`` for the other tasks); ``err_*`` is
#: MuJoCo minus linear theory;
#: ``max_abs_err`` the largest ``|err|`` of the four modes, ``weave_abs_err`` the weave's,
#: ``max_rel_err`` the largest ``|err| / max(|lambda|, 1 1/s)``; ``exact_*`` the exact
#: model's rollout from the command line's start (a 0.5 rad/s roll-rate kick): its status
#: (completed, fallen, singular), fall and end times (s), final roll (rad) and how often
#: it changed chart.
COLUMNS: tuple[str, ...] = (
    "case", "bike", "digest", "task", "speed", "profile", "engine", "duration", "status",
    "reason",
    *(f"lin_{c}" for c in _EIG), *(f"mj_{c}" for c in _EIG), *(f"err_{c}" for c in _EIG),
    "max_abs_err", "weave_abs_err", "max_rel_err",
    "theory_weave_speed", "theory_capsize_speed", "mj_weave_speed", "mj_capsize_speed",
    "err_weave_speed", "err_capsize_speed",
    "fit_weave_re", "fit_weave_im", "fit_err_weave_re", "fit_err_weave_im",
    "exact_status", "exact_fall_time", "exact_end_time", "exact_final_roll",
    "exact_chart_changes",
    "warnings",
    *(f"p_{k}" for k in PARAMETER_NAMES),
)  # fmt: skip
RESULTS = "results.csv"
#: Last column of every line of ``results.csv``: :func:`row_check` of the row.
CHECK_COLUMN = "crc32"
_HEADER = (*COLUMNS, CHECK_COLUMN)


def row_check(cells) -> str:
    """CRC-32 (8 hex digits) of a row's cells in :data:`COLUMNS` order.

    Parameters
    ----------
    cells : sequence of str
        The row's cells as written (without the checksum cell).
    """
    return f"{zlib.crc32(chr(31).join(cells).encode('utf-8', 'surrogateescape')):08x}"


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
    """Rows of ``out/results.csv`` keyed by case id: complete lines whose checksum verifies.

    Parameters
    ----------
    out : str or PathLike
        The sweep's output folder.

    Raises
    ------
    ValueError
        ``--out: ...`` naming the file when it has other columns than this version
        writes, or a header that is not UTF-8 text.
    """
    return _scan(results_path(out))[0]


def _scan(path: Path) -> tuple[dict[str, dict[str, str]], bool]:
    """The verified rows of ``path`` (see :func:`read_results`) and whether every line
    verified and no case conflicted."""
    if not path.exists():
        return {}, True
    raw = path.read_bytes()
    # an undecodable byte spoils only its own row (its checksum then fails)
    text = raw.decode("utf-8", "surrogateescape").replace("\0", "\ufffd")
    rows: dict[str, dict[str, str]] = {}
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader, None)
    except csv.Error:
        header = []
    if header is None:
        return {}, True
    if tuple(header) != _HEADER:
        raise InputError(
            f"--out: {path} has other columns than this version writes (or a damaged "
            "header); use another --out"
        )
    conflicted: set[str] = set()
    clean = True
    while True:
        try:
            cells = next(reader)
        except StopIteration:
            break
        except csv.Error:
            clean = False
            continue
        if len(cells) != len(_HEADER) or row_check(cells[:-1]) != cells[-1]:
            clean = False  # damaged: the case is computed again
            continue
        row = dict(zip(COLUMNS, cells[:-1], strict=True))
        old = rows.get(row["case"])
        if old is not None and old["status"] == "ok" and old != row:
            conflicted.add(row["case"])
        rows[row["case"]] = row
    for case in conflicted:
        del rows[case]
    return rows, clean and not conflicted


class _Table:
    """Append-only writer of ``results.csv``; repairs a torn last line on open."""

    def __init__(self, out: Path) -> None:
        self.path = results_path(out)
        out.mkdir(parents=True, exist_ok=True)
        if self.path.exists():
            data = self.path.read_bytes()
            if data and not data.endswith(b"\n"):  # a writer died mid-line
                keep = data[: data.rfind(b"\n") + 1]
                tmp = self.path.with_name(RESULTS + ".tmp")
                tmp.write_bytes(keep)
                os.replace(tmp, self.path)
            rows, clean = _scan(self.path)
            if not clean:  # keep only what verifies: a resumed sweep redoes the rest
                tmp = self.path.with_name(RESULTS + ".tmp")
                with open(tmp, "w", encoding="utf-8", newline="") as fh:
                    w = csv.writer(fh, lineterminator="\n")
                    w.writerow(_HEADER)
                    for row in rows.values():
                        cells = [row[k] for k in COLUMNS]
                        w.writerow([*cells, row_check(cells)])
                    fh.flush()
                    os.fsync(fh.fileno())
                os.replace(tmp, self.path)
        new = not self.path.exists() or self.path.stat().st_size == 0
        self._synced = -math.inf
        self.fh = open(self.path, "a", encoding="utf-8", newline="")
        self.writer = csv.writer(self.fh, lineterminator="\n")
        if new:
            self.writer.writerow(_HEADER)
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
        cells = [row[k] for k in COLUMNS]
        self.writer.writerow([*cells, row_check(cells)])
        self.fh.flush()
        if time.monotonic() - self._synced >= self.SYNC_INTERVAL:
            self._sync()

    def close(self) -> None:
        self._sync()
        self.fh.close()
