"""The one way figures are written to files: :func:`save_figure`.

Every plot of the project draws on a Matplotlib ``ax`` and returns it; whoever made the
figure saves it here: the ``whipple`` commands (errors are one line naming the option,
``--out: ...``, exit status 2) and the library's report writers (``option=None``: a
failed write is the ``OSError`` naming the file; ``atomic=True``: the file is complete
under its final name or not there at all).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import IO

from whipple.errors import InputError

__all__ = ["save_figure", "atomic_write", "FIGURE_SUFFIXES"]

#: Figure formats every plot option accepts (matplotlib picks the format by suffix).
FIGURE_SUFFIXES: tuple[str, ...] = (".png", ".svg", ".pdf")


def save_figure(
    fig,
    path: str | os.PathLike,
    option: str | None = "--out",
    *,
    close: bool = True,
    atomic: bool = False,
    dpi: float | None = None,
) -> Path:
    """Save a matplotlib figure as PNG, SVG or PDF, picked by the file's suffix.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or os.PathLike
        Output file: ``.png``, ``.svg`` or ``.pdf`` (:data:`FIGURE_SUFFIXES`).
    option : str or None
        The command-line option that named the file, for the error messages; ``None``
        for a file the library named itself (a report's plots): then a failed write
        raises the ``OSError`` itself.
    close : bool
        Close the figure afterwards, also on error.
    atomic : bool
        Write to a temporary file beside ``path`` (``.NAME.tmp``) and rename it over
        ``path`` (:func:`atomic_write`): a failure leaves no partial file.
    dpi : float, optional
        Dots per inch of a raster format (the figure's own where ``None``).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        ``"<option>: must end in .png, .svg or .pdf, got ..."`` for another suffix (without
        the ``"<option>: "`` when ``option`` is ``None``); with an ``option``,
        ``"<option>: cannot write '<path>' (<reason>)"`` when the file cannot be written.
    OSError
        With ``option=None``, when the file cannot be written (naming ``path``).
    """
    path = Path(path)
    try:
        suffix = path.suffix.lower()
        if suffix not in FIGURE_SUFFIXES:
            raise InputError(
                ("" if option is None else f"{option}: ")
                + f"must end in {', '.join(FIGURE_SUFFIXES[:-1])} or "
                f"{FIGURE_SUFFIXES[-1]}, got {str(path)!r}"
            )
        kwargs = {"format": suffix[1:]} if dpi is None else {"format": suffix[1:], "dpi": dpi}
        try:
            if atomic:
                atomic_write(path, lambda f: fig.savefig(f, **kwargs))
            else:
                fig.savefig(path, **kwargs)
        except OSError as exc:
            if option is None:
                raise
            raise InputError(
                f"{option}: cannot write {str(path)!r} ({exc.strerror or exc})"
            ) from None
    finally:
        if close:
            import matplotlib.pyplot as plt

            plt.close(fig)
    return path


def atomic_write(path: str | os.PathLike, write: Callable[[IO[bytes]], object]) -> None:
    """Write a file through a temporary one beside it, renamed over it when complete.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    write : callable
        ``write(f)`` writes the contents to the binary file object ``f``.

    Raises
    ------
    OSError
        When the file cannot be written (a full disk); the temporary file is removed and
        the error names ``path``.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if exc.filename is None:
            raise type(exc)(exc.errno, exc.strerror or str(exc), str(path)) from None
        raise
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
