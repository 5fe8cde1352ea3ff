"""Plots of the linear theory; every function draws on a given Matplotlib ``ax``."""

from __future__ import annotations

import numpy as np

from .eigen import MODE_NAMES
from .stability import StabilitySummary

__all__ = ["plot_eigenvalues", "MODE_COLOURS"]

MODE_COLOURS = {"weave": "tab:blue", "capsize": "tab:red", "castor": "tab:green"}


def plot_eigenvalues(
    ax,
    speeds: np.ndarray,
    eigenvalues: np.ndarray,
    stability: StabilitySummary | None = None,
    title: str | None = None,
    ylim: tuple[float, float] | None = (-10.0, 10.0),
):
    """Draw the assignment's figure (b): eigenvalues against speed.

    Real parts solid, imaginary parts dashed (one colour per mode), the self-stable
    band shaded, the weave and capsize speeds marked.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes to draw on.
    speeds : ndarray, shape (n,)
        Forward speeds (m/s).
    eigenvalues : ndarray of complex, shape (n, 4)
        Eigenvalues (1/s), columns as :data:`linear.eigen.MODE_NAMES`.
    stability : StabilitySummary, optional
        For the stable band and the critical speeds.
    title : str, optional
    ylim : (float, float) or None
        Limits of the eigenvalue axis (1/s).

    Returns
    -------
    matplotlib.axes.Axes
    """
    seen: set[str] = set()
    for k, name in enumerate(MODE_NAMES):
        colour = MODE_COLOURS[name]
        label = None if name in seen else f"{name} (Re)"
        ax.plot(speeds, eigenvalues[:, k].real, "-", color=colour, lw=1.8, label=label)
        seen.add(name)
    ax.plot(
        speeds,
        np.abs(eigenvalues[:, 0].imag),
        "--",
        color=MODE_COLOURS["weave"],
        lw=1.4,
        label="weave |Im|",
    )
    im_other = np.abs(eigenvalues[:, 2].imag)
    if np.any(im_other > 0):
        ax.plot(
            speeds,
            im_other,
            "--",
            color=MODE_COLOURS["capsize"],
            lw=1.4,
            label="capsize-castor |Im|",
        )
    ax.axhline(0.0, color="k", lw=0.8)
    vmax = float(np.max(speeds))
    if stability is not None:
        for lo, hi in stability.stable_ranges:
            ax.axvspan(
                lo,
                vmax if hi is None else hi,
                color="0.85",
                zorder=0,
                label="self-stable" if lo == stability.stable_ranges[0][0] else None,
            )
        marks = (("weave", stability.weave_speed), ("capsize", stability.capsize_speed))
        for name, speed in marks:
            if speed is not None and speed <= vmax:
                ax.axvline(speed, color=MODE_COLOURS[name], lw=0.8, ls=":")
                ax.annotate(
                    f"$v_{{{name[0]}}}$ = {speed:.4f} m/s",
                    (speed, 0.0),
                    xytext=(4, 6),
                    textcoords="offset points",
                    rotation=90,
                    fontsize=8,
                    color=MODE_COLOURS[name],
                )
    ax.set_xlim(float(np.min(speeds)), vmax)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_xlabel("forward speed v (m/s)")
    ax.set_ylabel("eigenvalue (1/s): Re solid, Im dashed")
    if title:
        ax.set_title(title)
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(alpha=0.3)
    return ax
