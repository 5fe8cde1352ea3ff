"""Plots of the engines' leaderboard (:mod:`whipple.compare.leaderboard`).

* :func:`plot_step_errors`: the weave error against linear theory against the time step,
  per engine, log-log, one axes per speed, with the gate as a line and the
  Richardson-extrapolated error at the left edge.
* :func:`plot_trajectories`: the roll of each engine beside the exact model's in each
  trajectory case, with a panel of the engine minus the exact model.

The data are passed in as plain dicts (the leaderboard's JSON and traces): this room
does not import the comparison.
"""

from __future__ import annotations

import numpy as np

from whipple.pictures.report_plots import _legend

__all__ = ["plot_step_errors", "plot_trajectories", "engine_colours"]

#: Markers and dash patterns by engine order, so engines that coincide (MJX on MuJoCo C)
#: still show: later engines are drawn smaller and with other dashes on top.
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">")
_DASHES = ("--", ":", "-.", (0, (5, 2, 1, 2)), (0, (1, 1)), (0, (8, 3)))


def engine_colours(names) -> dict[str, str]:
    """A fixed colour per engine name (``exact`` black).

    Parameters
    ----------
    names : iterable of str
        Engine names, in order.
    """
    fixed = {"exact": "black", "mujoco": "C0", "mjx": "C1", "mjwarp": "C2"}
    out, k = {}, 3
    for n in names:
        if n in fixed:
            out[n] = fixed[n]
        else:
            out[n] = f"C{k % 10}"
            k += 1
    return out


def _err(z) -> float | None:
    if z is None:
        return None
    z = complex(*z) if isinstance(z, list | tuple) else complex(z)
    return max(abs(z.real), abs(z.imag))


def plot_step_errors(axes, board: dict, speeds):
    """Weave error (the larger of ``|Re|``, ``|Im|``, 1/s) against the time step (s).

    One line per engine with steps; the extrapolated error is drawn as a hollow marker
    at the left edge (a zero step has no place on a log axis), joined by a dotted line;
    the gate ``tolerance + rtol |lambda|`` is a red line; an engine with one adaptive run
    (the exact model: the fit's own floor) is a grey horizontal line.

    Parameters
    ----------
    axes : sequence of matplotlib.axes.Axes
        One per speed.
    board : dict
        The leaderboard's JSON (``rows``, ``engines``, ``tolerance`` in 1/s, ``rtol``).
    speeds : sequence of str
        Speed keys (m/s, as in ``engines[...]["speeds"]``), one per axes.

    Returns
    -------
    sequence of matplotlib.axes.Axes
        ``axes``.
    """
    from matplotlib.ticker import NullLocator

    engines = {n: e for n, e in board["engines"].items() if not e.get("skipped")}
    colours = engine_colours(engines)
    steps = [
        float(r["timestep"])
        for r in board["rows"]
        if not isinstance(r["timestep"], str) and r["timestep"] is not None
    ]
    lo, hi = (min(steps), max(steps)) if steps else (1e-4, 1e-3)
    x0 = lo / 2.5  # where the extrapolated errors are drawn
    for ax, v in zip(axes, speeds, strict=False):
        gate = None
        for name, e in engines.items():
            sp = (e.get("speeds") or {}).get(v)
            if not sp:
                continue
            g = (sp.get("gate") or {}).get("weave")
            gate = g if g is not None else gate
            rows = [
                r
                for r in board["rows"]
                if r["engine"] == name and f"{float(r['speed']):g}" == v and "weave_error" in r
            ]
            pts = [
                (float(r["timestep"]), _err(r["weave_error"]))
                for r in rows
                if not isinstance(r["timestep"], str)
            ]
            pts = [(h, y) for h, y in pts if y is not None and y > 0]
            final = _err((sp.get("final") or {}).get("weave"))
            if not pts:
                if final is not None and final > 0:
                    ax.axhline(final, color=colours[name], lw=1.2, ls="-.", alpha=0.8,
                               label=f"{name} (adaptive: fit floor)")  # fmt: skip
                continue
            h, y = np.array(pts).T
            k = list(engines).index(name)
            ax.loglog(h, y, "-", marker=_MARKERS[k % len(_MARKERS)], color=colours[name],
                      lw=1.4, ms=max(3.0, 8.0 - 1.5 * k), label=name)  # fmt: skip
            if final is not None and final > 0 and len(pts) >= 2:
                ax.loglog([x0, h.min()], [final, y[np.argmin(h)]], ":", color=colours[name])
                ax.loglog([x0], [final], "o", mfc="white", mec=colours[name], ms=7, mew=1.5)
        if gate is not None:
            ax.axhline(gate, color="red", lw=1.2, label=f"gate {gate:.2g} 1/s")
        ax.set_xlim(x0 / 1.6, hi * 1.6)
        ax.axvline(x0 * 1.3, color="0.8", lw=0.8)
        ticks = sorted(set(steps))
        ax.xaxis.set_minor_locator(NullLocator())
        # in units of 1e-4 s, so that neighbouring steps (2 and 2.5, 4 and 5) stay legible
        ax.set_xticks(
            [x0, *ticks], ["0\n(extrap.)", *(f"{h / 1e-4:.3g}" for h in ticks)], fontsize=8
        )
        ax.set_xlabel("time step (1e-4 s)")
        ax.set_ylabel("weave error max(|Re|, |Im|) (1/s)")
        ax.set_title(f"{v} m/s")
        ax.grid(True, which="both", alpha=0.25)
        _legend(ax, fontsize=7, loc="lower right")
    return axes


def plot_trajectories(axes, error_axes, cases, titles):
    """Roll (rad) of each engine against the exact model's in each trajectory case.

    The exact model is drawn thick and light, the engines thin on top; ``error_axes`` get
    each engine's roll minus the exact model's, at the exact model's record times up to
    the earlier end.

    Parameters
    ----------
    axes : sequence of matplotlib.axes.Axes
        One per case.
    error_axes : sequence of matplotlib.axes.Axes
        One per case, below ``axes``.
    cases : sequence of dict
        Per case: engine name to ``{"t": s, "roll": rad}`` arrays, with ``exact``.
    titles : sequence of str
        One title per case.

    Returns
    -------
    sequence of matplotlib.axes.Axes
        ``axes``.
    """
    names = []
    for c in cases:
        names += [n for n in c if n not in names]
    colours = engine_colours(names)
    for k, (ax, eax, c, title) in enumerate(zip(axes, error_axes, cases, titles, strict=False)):
        ex = c.get("exact")
        if ex is not None:
            ax.plot(ex["t"], ex["roll"], "-", color="0.6", lw=3.5, alpha=0.6, label="exact")
        for j, (n, tr) in enumerate((n, tr) for n, tr in c.items() if n != "exact"):
            dash = _DASHES[j % len(_DASHES)]
            ax.plot(tr["t"], tr["roll"], linestyle=dash, color=colours[n], lw=1.0, label=n,
                    zorder=3)  # fmt: skip
            if ex is not None:
                t = np.asarray(ex["t"], dtype=float)
                keep = t <= min(float(np.asarray(tr["t"])[-1]), float(t[-1]))
                diff = np.interp(t[keep], tr["t"], tr["roll"]) - np.asarray(ex["roll"])[keep]
                eax.plot(t[keep], diff, linestyle="-" if j == 0 else dash, color=colours[n],
                         lw=1.6 if j == 0 else 1.0, label=n)  # fmt: skip
        ax.set_title(title, fontsize=9)
        ax.grid(True, alpha=0.3)
        eax.grid(True, alpha=0.3)
        eax.set_xlabel("t (s)")
        eax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
        if k == 0:
            ax.set_ylabel("roll (rad)")
            eax.set_ylabel("engine − exact (rad)", fontsize=8)
            _legend(ax, fontsize=7)
    return axes
