"""Writing figures from the command-line tools, with one-line errors."""

from __future__ import annotations

from pathlib import Path

from whipple.cli.common import FIGURE_SUFFIXES
from whipple.errors import InputError

__all__ = ["save_figure", "FIGURE_SUFFIXES"]


def save_figure(fig, path: str | Path, name: str = "--out", *, close: bool = True) -> Path:
    """Save a matplotlib figure as PNG, SVG or PDF, picked by the file's suffix.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
        Output file: ``.png``, ``.svg`` or ``.pdf`` (:data:`FIGURE_SUFFIXES`).
    name : str
        The command-line option that named the file, for the error message.
    close : bool
        Close the figure afterwards, also on error.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        ``"<name>: must end in .png, .svg or .pdf, got ..."`` for another suffix;
        ``"<name>: cannot write '<path>' (<reason>)"`` when the file cannot be written.
    """
    path = Path(path)
    try:
        suffix = path.suffix.lower()
        if suffix not in FIGURE_SUFFIXES:
            raise InputError(
                f"{name}: must end in {', '.join(FIGURE_SUFFIXES[:-1])} or "
                f"{FIGURE_SUFFIXES[-1]}, got {str(path)!r}"
            )
        try:
            fig.savefig(path, format=suffix[1:])
        except OSError as exc:
            raise InputError(
                f"{name}: cannot write {str(path)!r} ({exc.strerror or exc})"
            ) from None
    finally:
        if close:
            import matplotlib.pyplot as plt

            plt.close(fig)
    return path
