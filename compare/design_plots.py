"""Plots of the design checks (:mod:`whipple.compare.design_check`,
:mod:`whipple.compare.steer_torque`); each draws on a given ``ax``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes

from .design_check import DesignCheck
from .steer_torque import SteerTorqueCheck

__all__ = [
    "plot_max_re",
    "plot_steer_torque",
    "plot_steer_torque_difference",
]

_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:purple")


def plot_max_re(
    checks: Sequence[DesignCheck], ax: Axes | None = None, title: str | None = None
) -> Axes:
    """Largest real part against speed: theory lines, FD and fitted markers.

    Parameters
    ----------
    checks : sequence of DesignCheck
        One or more bicycles (one colour each).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure's when ``None``.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(8, 5)).add_subplot()
    for c, colour in zip(checks, _COLOURS, strict=False):
        curve = c.theory_curve
        ax.plot(curve["speed"], curve["max_re"], "-", color=colour, lw=1.5, label=f"{c.name}")
        v = [s.speed for s in c.speeds]
        fd = [np.nan if s.fd_max_re is None else s.fd_max_re for s in c.speeds]
        fit = [np.nan if s.fit.max_re is None else s.fit.max_re for s in c.speeds]
        ax.plot(v, fd, "x", color=colour, ms=9, mew=1.8)
        ax.plot(v, fit, "o", mfc="none", mec=colour, ms=11, mew=1.5)
        for lo, hi in c.stable_ranges:
            ax.axvspan(lo, hi if hi is not None else curve["speed"][-1], color=colour, alpha=0.06)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.plot([], [], "kx", ms=9, mew=1.8, label="MuJoCo FD linearisation")
    ax.plot([], [], "ko", mfc="none", ms=11, mew=1.5, label="fitted to MuJoCo rollout")
    ax.set_xlabel("speed v (m/s)")
    ax.set_ylabel("largest Re(s) (1/s)")
    ax.set_title(title or "max Re: theory (lines), MuJoCo (markers); shaded = linear stable range")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def plot_steer_torque(check: SteerTorqueCheck, ax: Axes | None = None) -> Axes:
    """Roll and steer under the pulse: linear (dashed) and MuJoCo (solid), in mrad.

    Parameters
    ----------
    check : SteerTorqueCheck
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure's when ``None``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(8, 4.5)).add_subplot()
    for ch, colour in (("roll", "k"), ("steer", "tab:orange")):
        ax.plot(
            check.t,
            1e3 * check.mujoco[ch],
            "-",
            color=colour,
            lw=2.2,
            alpha=0.6,
            label=f"{ch} MuJoCo ({check.profile})",
        )
        ax.plot(
            check.t,
            1e3 * check.linear[ch],
            "--",
            color=colour,
            lw=1.2,
            label=f"{ch} linear (max diff {100 * check.relative_difference(ch):.2f} % of peak)",
        )
    ax.axvspan(
        0.0, check.width, color="tab:grey", alpha=0.15, label=f"T_delta = {check.amplitude:g} N m"
    )
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("angle (mrad)")
    ax.set_title(
        f"{check.amplitude:g} N m steer-torque pulse for {check.width:g} s at {check.speed:g} m/s"
    )
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def plot_steer_torque_difference(check: SteerTorqueCheck, ax: Axes | None = None) -> Axes:
    """MuJoCo minus linear response of roll and steer under the pulse (mrad).

    Parameters
    ----------
    check : SteerTorqueCheck
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure's when ``None``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(8, 3)).add_subplot()
    for ch, colour in (("roll", "k"), ("steer", "tab:orange")):
        diff = check.mujoco[ch] - check.linear[ch]
        ax.plot(check.t, 1e3 * diff, "-", color=colour, lw=1.0, label=f"{ch}: MuJoCo - linear")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("difference (mrad)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax
