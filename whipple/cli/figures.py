"""Writing figures from the command-line tools, with one-line errors."""

from __future__ import annotations

from pathlib import Path

__all__ = ["save_figure"]


def save_figure(fig, path: str | Path, name: str, *, close: bool = True) -> Path:
    """Save a matplotlib figure; a file that cannot be written is a ``ValueError``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
        Output file (its suffix picks the format).
    name : str
        The command-line parameter that named the file, for the error message.
    close : bool
        Close the figure afterwards, also on error.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        ``"<name>: cannot write '<path>' (<reason>)"`` when the file cannot be written.
    """
    path = Path(path)
    try:
        fig.savefig(path)
    except OSError as exc:
        raise ValueError(f"{name}: cannot write {str(path)!r} ({exc.strerror or exc})") from None
    finally:
        if close:
            import matplotlib.pyplot as plt

            plt.close(fig)
    return path
