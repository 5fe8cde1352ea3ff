"""Plots of the uncertainty of a measured bicycle (:mod:`whipple.design.uncertainty`).

Each ``plot_*`` function takes a :class:`whipple.design.uncertainty.Uncertainty` and an
optional ``ax`` (a new figure's axes when ``None``) and returns the axes:
:func:`plot_bands` (eigenvalues against speed with their 95 % bands),
:func:`plot_stability_probability` (probability of self-stability against speed),
:func:`plot_speed_histograms` (the weave and capsize speeds of the draws).
:func:`figure_uncertainty` lays the three out as the figure of ``whipple uncertainty
--plot``.
"""

from __future__ import annotations

import math

import numpy as np

from whipple.design.uncertainty import Z95, Uncertainty, critical_speeds, draw
from whipple.linear.eigen import MODE_NAMES
from whipple.pictures.linear_plots import MODE_COLOURS, data_ylim, plot_eigenvalues

__all__ = [
    "plot_bands",
    "plot_stability_probability",
    "plot_speed_histograms",
    "figure_uncertainty",
]


def plot_bands(u: Uncertainty, ax=None, *, first_order: bool = True):
    """Nominal eigenvalues against speed with their 95 % bands.

    Monte Carlo bands shaded (real parts; the weave's imaginary part lighter); the
    first-order bands (``nominal +- 1.96 std``) as thin dotted lines. Both only at speeds
    where the nominal roots are two real and a complex pair (where the draws' structural
    column order is the mode order; not near the bifurcations at low speed).

    Parameters
    ----------
    u : Uncertainty
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (default a new figure's).
    first_order : bool
        Also draw the first-order bands.

    Returns
    -------
    matplotlib.axes.Axes
    """
    from whipple.linear.stability import summary

    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(8, 5))
    v = u.speeds
    ylim = data_ylim(v, u.eigenvalues)
    plot_eigenvalues(ax, v, u.eigenvalues, summary(u.bike), ylim=ylim)
    # Bands only where the nominal roots are two real and a pair: there the structural
    # order of the draws is the mode order (module docstring).
    ok = np.sum(u.eigenvalues.imag == 0.0, axis=-1) == 2
    for k, name in enumerate(MODE_NAMES):
        if k == 1:
            continue  # the conjugate of column 0
        colour = MODE_COLOURS[name]
        lo, hi = u.band_low[:, k], u.band_high[:, k]
        ax.fill_between(v, lo.real, hi.real, where=ok, color=colour, alpha=0.25, lw=0)
        if k == 0:
            ax.fill_between(v, lo.imag, hi.imag, where=ok, color=colour, alpha=0.12, lw=0)
        if first_order:
            re, sd = u.eigenvalues[:, k].real, u.eig_std[:, k].real
            for sign in (-1, 1):
                ax.plot(v, np.where(ok, re + sign * Z95 * sd, np.nan), ":", color=colour, lw=0.9)
    ax.set_ylim(*ylim)
    ax.text(
        0.01,
        0.01,
        f"{u.bike.name}: 95 % bands; shaded: Monte Carlo ({u.band_samples} draws), "
        "dotted: first order",
        transform=ax.transAxes,
        fontsize=8,
        va="bottom",
    )
    return ax


def plot_stability_probability(u: Uncertainty, ax=None):
    """Probability of self-stability against speed (Monte Carlo and first order).

    Parameters
    ----------
    u : Uncertainty
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(8, 3))
    ax.plot(u.speeds, u.p_stable, "-", color="k", lw=1.6, label=f"Monte Carlo ({u.samples})")
    ax.plot(u.speeds, u.p_stable_first_order, "--", color="tab:orange", lw=1.2, label="first order")
    ax.set_xlabel("speed v (m/s)")
    ax.set_ylabel("P(self-stable)")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return ax


def plot_speed_histograms(u: Uncertainty, ax=None, *, bins: int = 80):
    """Histograms of the Monte Carlo weave and capsize speeds with first-order normals.

    Recomputes the draws (same seed, so the same draws) to histogram them.

    Parameters
    ----------
    u : Uncertainty
    ax : matplotlib.axes.Axes, optional
    bins : int

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(8, 3))
    x = draw(u.bike, u.samples, u.seed, u.covariance)
    weave, capsize, _ = critical_speeds(x)
    for key, vals, colour in (
        ("weave", weave, MODE_COLOURS["weave"]),
        ("capsize", capsize, MODE_COLOURS["capsize"]),
    ):
        ok = vals[np.isfinite(vals)]
        if ok.size == 0:
            continue
        ax.hist(ok, bins=bins, density=True, color=colour, alpha=0.45, label=f"{key} (MC)")
        e = u.first_order[key]
        if np.isfinite(e.mean) and e.std > 0:
            g = np.linspace(e.mean - 4 * e.std, e.mean + 4 * e.std, 200)
            pdf = np.exp(-0.5 * ((g - e.mean) / e.std) ** 2) / (e.std * math.sqrt(2 * math.pi))
            ax.plot(g, pdf, "-", color=colour, lw=1.2, label=f"{key} (first order)")
    ax.set_xlabel("speed (m/s)")
    ax.set_ylabel("density (s/m)")
    ax.legend(fontsize=8)
    return ax


def figure_uncertainty(u: Uncertainty):
    """Three panels: eigenvalue bands, P(self-stable), weave and capsize histograms.

    Parameters
    ----------
    u : Uncertainty

    Returns
    -------
    matplotlib.figure.Figure
        9 x 10 in, constrained layout; the second panel shares the first's speed range.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        3, 1, figsize=(9, 10), height_ratios=(3, 1.3, 1.3), layout="constrained"
    )
    plot_bands(u, axes[0])
    plot_stability_probability(u, axes[1])
    axes[1].set_xlim(axes[0].get_xlim())
    plot_speed_histograms(u, axes[2])
    return fig
