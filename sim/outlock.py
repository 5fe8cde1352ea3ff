"""Exclusive locks on output paths: two runs never write the same ``--out``.

:func:`lock_output` takes an ``fcntl.flock`` lock on a lock file beside the output (a
directory's lock is ``DIR/.whipple.lock``, a file's ``.NAME.lock`` in its directory).
The lock belongs to the open file, so the kernel releases it when the process ends,
however it ends (SIGKILL included): a stale lock file never blocks a later run. A second
writer is refused at once with :class:`OutputLocked` (a ``ValueError``, so the command
line exits 2 with one line naming the path and the holder's process id).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
from pathlib import Path

from whipple.errors import InputError

__all__ = ["OutputLocked", "lock_output", "lock_path"]


class OutputLocked(InputError):
    """Another process is writing the same output."""


def lock_path(out: str | Path) -> Path:
    """The lock file of an output path (a directory or a file).

    Parameters
    ----------
    out : str or Path
        The output path.
    """
    out = Path(out)
    if out.is_dir():
        return out / ".whipple.lock"
    return out.with_name(f".{out.name}.lock")


@contextlib.contextmanager
def lock_output(out: str | Path, option: str = "--out"):
    """Hold an exclusive lock on ``out`` for the block.

    Parameters
    ----------
    out : str or Path
        Output directory (must exist) or file (its directory must exist).
    option : str
        Named in the error message.

    Raises
    ------
    OutputLocked
        When another process holds the lock.
    """
    path = lock_path(out)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            raise OutputLocked(
                f"{option}: {str(out)!r} is being written by another run (pid {holder}); "
                "wait for it or choose another output"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield path
    finally:
        os.close(fd)  # releases the lock
