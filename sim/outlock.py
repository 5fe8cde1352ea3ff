"""Exclusive locks on output paths: two runs never write the same ``--out``.

:func:`lock_output` takes an ``fcntl.flock`` lock on a lock file beside the output (a
directory's lock is ``DIR/.whipple.lock``, a file's ``.NAME.lock`` in its directory).
The lock belongs to the open file, so the kernel releases it when the process ends,
however it ends (SIGKILL included): a stale lock file never blocks a later run. The lock
file is removed when the block ends (while still locked), so a run leaves none behind;
only a killed run leaves one, which the next run takes over and removes. A lock file
removed by its holder between another run's ``open`` and ``flock`` is noticed (its inode
is no longer the path's) and opened again. A second writer is refused at once with
:class:`OutputLocked` (a ``ValueError``, so the command line exits 2 with one line naming
the path and the holder's process id).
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

    Yields
    ------
    Path
        The lock file (removed when the block ends).

    Raises
    ------
    OutputLocked
        When another process holds the lock.
    """
    path = lock_path(out)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            os.close(fd)
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise
            raise OutputLocked(
                f"{option}: {str(out)!r} is being written by another run (pid {holder}); "
                "wait for it or choose another output"
            ) from None
        if _same_file(fd, path):
            break
        os.close(fd)  # its holder removed it as we opened it: take the new one
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield path
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)  # still locked: no run can hold this file any more
        os.close(fd)  # releases the lock


def _same_file(fd: int, path: Path) -> bool:
    """Whether ``path`` still names the open file ``fd`` (same device and inode)."""
    try:
        now = os.stat(path)
    except FileNotFoundError:
        return False
    held = os.fstat(fd)
    return (now.st_dev, now.st_ino) == (held.st_dev, held.st_ino)
