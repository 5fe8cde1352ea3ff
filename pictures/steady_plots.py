"""Plots of the section V / Appendix B studies; each draws on a Matplotlib ``ax``.

Every function takes the computed results (from :mod:`design.steady` and
:mod:`design.disturbances`) and an optional ``ax`` (a new figure's axes when ``None``)
and returns the axes; none computes dynamics itself.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

__all__ = [
    "plot_steady_turning",
    "plot_moment_response",
    "plot_fixed_lines",
    "plot_tricycle_roots",
    "plot_tricycle_torque",
    "plot_side_forces",
    "plot_side_force_history",
    "plot_lean_steer_gains",
    "plot_linear_comparison",
]


def _ax(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    return ax


def _mark_speeds(ax, speeds: Sequence[float], label: str) -> None:
    for i, v in enumerate(speeds):
        ax.axvline(v, color="0.4", ls=":", lw=1, label=label if i == 0 else None)


def plot_steady_turning(
    speed: np.ndarray,
    turning: Mapping[str, np.ndarray],
    capsize: Sequence[float] = (),
    ax=None,
):
    """Steer torque and lean per unit steer against speed (section V).

    Parameters
    ----------
    speed : ndarray
        m/s.
    turning : mapping
        From :func:`design.steady.steady_turning`.
    capsize : sequence of float
        Speeds where ``det K = 0`` (m/s), drawn as dotted lines.
    ax : matplotlib Axes, optional
        Axes to draw on (default a new figure's).
    """
    ax = _ax(ax)
    ax.plot(speed, turning["torque_per_steer"], color="C0", label="det K / K_χχ (N m/rad)")
    ax.plot(speed, turning["lean_per_steer"], color="C1", label="χ_bal / ψ (rad/rad)")
    ax.axhline(0.0, color="k", lw=0.5)
    _mark_speeds(ax, [v for v in capsize if speed.min() <= v <= speed.max()], "det K = 0")
    ax.set_xlabel("speed V (m/s)")
    ax.set_ylabel("per unit steer ψ")
    ax.set_title("Steady turn (Papadopoulos 1987, section V)")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_moment_response(resp, ax=None):
    """Lean and steer against time under a constant moment, with the steady prediction.

    Parameters
    ----------
    resp : design.steady.MomentResponse
    ax : matplotlib Axes, optional
        Axes to draw on (default a new figure's).
    """
    ax = _ax(ax)
    h = resp.history
    ax.plot(h.t, h.chi, color="C0", label="lean χ (right)")
    ax.plot(h.t, h.psi, color="C1", label="steer ψ (left)")
    if np.isfinite(resp.steady_chi) and np.isfinite(resp.steady_psi):  # none at det K = 0
        ax.axhline(resp.steady_chi, color="C0", ls="--", lw=0.8, label="K⁻¹f: χ")
        ax.axhline(resp.steady_psi, color="C1", ls="--", lw=0.8, label="K⁻¹f: ψ")
    for t in resp.psi_sign_changes:
        ax.axvline(t, color="C1", ls=":", lw=0.8)
    ax.axhline(0.0, color="k", lw=0.5)
    what = "M_ψ" if resp.moment == "steer" else "M_χ"
    ax.set_title(f"Constant {what} = {resp.magnitude:g} N m at {resp.speed:g} m/s")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("angle (rad)")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_fixed_lines(
    lines: Mapping[str, object],
    points: Mapping[str, tuple[float, float]] | None = None,
    ax=None,
):
    """The skeleton frame with the front and rear 'fixed lines' (Fig. 4).

    Parameters
    ----------
    lines : mapping
        From :func:`design.disturbances.fixed_lines`.
    points : mapping, optional
        ``{"front": (y, z), "rear": (y, z)}`` force points (m).
    ax : matplotlib Axes, optional
        Axes to draw on (default a new figure's).
    """
    ax = _ax(ax)
    cw = lines["P_f"][0]
    ay, az, a0 = lines["front_line"]
    pp = lines["P_double_prime"]
    top = 1.3 * (pp[1] if pp is not None else cw)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.plot([0, 0], [0, top], color="C0", lw=2, label="rear fixed line")
    if az != 0:
        ys = np.array([0.0, cw])
        ax.plot(ys, (a0 - ay * ys) / az, color="C1", lw=2, label="front fixed line")
    else:
        ax.plot([a0 / ay] * 2, [0, top], color="C1", lw=2, label="front fixed line")
    yg = lines["steer_axis_ground"]
    if pp is not None:
        ax.plot([yg, 0.0], [0.0, pp[1]], color="0.5", ls="--", label="steer axis")
        ax.plot(*pp, "ko")
        ax.annotate("P''", pp, textcoords="offset points", xytext=(5, 0))
    ax.plot([0, cw], [0, 0], "ks")
    ax.annotate("P_r", (0, 0), textcoords="offset points", xytext=(4, -12))
    ax.annotate("P_f", (cw, 0), textcoords="offset points", xytext=(4, -12))
    for name, pt in (points or {}).items():
        ax.plot(*pt, "x", color="C3", ms=9)
        ax.annotate(f"{name} force", pt, textcoords="offset points", xytext=(5, 5))
    ax.set_xlabel("y forward from P_r (m)")
    ax.set_ylabel("z up (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("'Fixed lines' (Papadopoulos 1987, Fig. 4)")
    ax.legend(loc="upper right", fontsize="small")
    return ax


def plot_tricycle_roots(speed: np.ndarray, roots: np.ndarray, ax=None):
    """Real parts of the tricycle's steer roots against speed (negative: backward).

    Parameters
    ----------
    speed : ndarray
        m/s (negative for backward running).
    roots : ndarray of complex, shape (n, 2)
        1/s.
    ax : matplotlib Axes, optional
        Axes to draw on (default a new figure's).
    """
    ax = _ax(ax)
    order = np.argsort(speed)
    v = speed[order]
    r = roots[order]
    ax.plot(v, r.real.max(axis=1), color="C0", label="largest Re(s)")
    ax.plot(v, r.real.min(axis=1), color="C0", ls="--", label="other Re(s)")
    ax.plot(v, np.abs(r.imag).max(axis=1), color="C2", lw=0.8, label="|Im(s)|")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.axvline(0.0, color="k", lw=0.5)
    ax.set_xlabel("speed V (m/s; < 0 backward)")
    ax.set_ylabel("steer root (1/s)")
    ax.set_title("Tricycle hands-off steer, χ = 0 (Appendix B)")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_tricycle_torque(t: np.ndarray, psi: np.ndarray, moments: Mapping, ax=None):
    """Steer history and the steer and supporting moments it needs (Appendix B).

    Parameters
    ----------
    t : ndarray
        Times (s).
    psi : ndarray
        Steer angle (rad) at those times.
    moments : mapping
        Steer and supporting moments (N m) by name, as :func:`design.steady.tricycle_torque` gives
        them.
    ax : matplotlib Axes, optional
        Axes to draw on (default a new figure's).
    """
    ax = _ax(ax)
    ax.plot(t, moments["M_psi"], color="C0", label="M_ψ steer (N m)")
    ax.plot(t, moments["M_chi"], color="C1", label="M_χ support (N m)")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("moment (N m)")
    ax2 = ax.twinx()
    ax2.plot(t, psi, color="0.3", ls="--", label="ψ (rad)")
    ax2.set_ylabel("steer ψ (rad, left)")
    lines = ax.get_legend_handles_labels()
    l2 = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + l2[0], lines[1] + l2[1], loc="best", fontsize="small")
    ax.set_title("Lean-free turn: moments needed")
    return ax


def plot_side_forces(speed: np.ndarray, forces: Mapping[str, np.ndarray], steer: float, ax=None):
    """Wheel side forces in a steady turn against speed (Appendix B).

    Parameters
    ----------
    speed : ndarray
        Forward speeds (m/s).
    forces : mapping of str to ndarray
        Side forces (N) by name (``F_Xr``, ``F_Xf``, ``lateral_r``, ``lateral_f``, ``m_a``).
    steer : float
        Steer angle of the turn (rad), for the title.
    ax : matplotlib Axes, optional
        Axes to draw on (default a new figure's).
    """
    ax = _ax(ax)
    ax.plot(speed, forces["F_Xr"], color="C0", label="F_Xr horizontal, rear")
    ax.plot(speed, forces["F_Xf"], color="C1", label="F_Xf horizontal, front")
    ax.plot(speed, forces["lateral_r"], color="C0", ls="--", label="rear, ⊥ wheel")
    ax.plot(speed, forces["lateral_f"], color="C1", ls="--", label="front, ⊥ wheel")
    ax.plot(speed, forces["m_a"], color="k", ls=":", label="m_t a (centripetal)")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("speed V (m/s)")
    ax.set_ylabel("force (N, +X right)")
    ax.set_title(f"Steady turn, ψ = {steer:g} rad")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_side_force_history(t: np.ndarray, forces: Mapping[str, np.ndarray], ax=None):
    """Wheel side forces along a transient.

    Parameters
    ----------
    t : ndarray
        Times (s).
    forces : mapping of str to ndarray
        Side forces (N) by name (``F_Xr``, ``F_Xf``, ...), as :mod:`design.steady` gives them.
    ax : matplotlib Axes, optional
        Axes to draw on (default a new figure's).
    """
    ax = _ax(ax)
    ax.plot(t, forces["F_Xr"], color="C0", label="F_Xr")
    ax.plot(t, forces["F_Xf"], color="C1", label="F_Xf")
    ax.plot(t, forces["lateral_r"], color="C0", ls="--", label="rear ⊥ wheel")
    ax.plot(t, forces["lateral_f"], color="C1", ls="--", label="front ⊥ wheel")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("force (N, +X right)")
    ax.legend(loc="best", fontsize="small")
    return ax


#: Largest ``|k0|`` the lean-steer plot shows by default: a steer more than 10 times the
#: lean (0.5 rad of steer at 0.05 rad of lean) is outside the small-angle range.
LEAN_STEER_MAX_GAIN = 10.0


def plot_lean_steer_gains(
    speed: np.ndarray,
    gains: Sequence,
    gain: float | None = None,
    ax=None,
    max_gain: float = LEAN_STEER_MAX_GAIN,
):
    """Band of stabilising gains ``k0`` against speed (law ``psi = -k0 chi``).

    Parameters
    ----------
    speed : ndarray
        m/s.
    gains : sequence
        From :func:`design.disturbances.lean_steer_gains`.
    gain : float, optional
        The chosen gain, drawn as a line.
    ax : matplotlib Axes, optional
        Axes to draw on (default a new figure's).
    max_gain : float, optional
        Thresholds with ``|k0|`` above this (rad/rad) do not set the axis: a band such as
        the benchmark's ``k0 < -34.84`` exists only far outside small angles and would
        bury the useful thresholds (0.42-2.8); the title says when one is cut off.
    """
    ax = _ax(ax)
    every = [x for g in gains for iv in g for x in iv if np.isfinite(x)]
    finite = [x for x in every if abs(x) <= max_gain]
    if gain is not None and np.isfinite(gain):
        finite.append(float(gain))
    beyond = any(hi < -max_gain or lo > max_gain for g in gains for lo, hi in g)
    span = (min([*finite, 0.0]), max([*finite, 1.0])) if finite else (-1.0, 1.0)
    pad = 0.2 * (span[1] - span[0] + 1.0)
    lo_all, hi_all = span[0] - pad, span[1] + pad
    dv = np.diff(speed).min() if speed.size > 1 else 1.0
    for v, g in zip(speed, gains, strict=True):
        for lo, hi in g:
            lo = max(lo, lo_all)
            hi = min(hi, hi_all)
            ax.bar(v, hi - lo, bottom=lo, width=dv, color="C2", alpha=0.5, lw=0)
    if gain is not None:
        ax.axhline(gain, color="C3", label=f"k0 = {gain:g}")
        ax.legend(loc="best", fontsize="small")
    ax.set_ylim(lo_all, hi_all)
    ax.set_xlabel("speed V (m/s)")
    ax.set_ylabel("stabilising gain k0 (rad/rad)")
    title = "Steer law ψ = -k0 χ (section IV): stable gains"
    if beyond:
        title += f"\n(bands beyond |k0| = {max_gain:g}, outside small angles, not shown)"
    ax.set_title(title)
    return ax


def plot_linear_comparison(run, linear: Mapping[str, np.ndarray], engine: str, title: str = ""):
    """Roll, steer and steer torque of an engine's run and of the linear response.

    Parameters
    ----------
    run : mapping or Trace
        The engine's traces (``t`` in s, ``roll``, ``steer`` in rad, ``steer_torque``
        in N m).
    linear : mapping
        The linear response at the same times (:func:`whipple.sim.theory.linear_response`).
    engine : str
        The engine's name (legend).
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7.0, 7.0))
    for ax, name, unit in zip(
        axes, ("roll", "steer", "steer_torque"), ("rad", "rad", "N m"), strict=True
    ):
        ax.plot(run["t"], run[name], color="C0", lw=1.6, label=engine)
        ax.plot(linear["t"], linear[name], color="C1", lw=1.0, ls="--", label="linear")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(f"{name.replace('_', ' ')} ({unit})")
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time t (s)")
    if title:
        axes[0].set_title(title, fontsize="medium")
    fig.tight_layout()
    return fig
