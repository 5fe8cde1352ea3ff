"""The engines' leaderboard: every installed engine on the same cases, one report.

For each engine (:data:`whipple.sim.engines.REGISTRY`) and each speed, the bicycle is
kicked from upright (the kick of :func:`compare.pipeline.kick_for`, small enough for the
linear regime) and the weave and capsize eigenvalues are fitted to the roll and steer
traces (:func:`compare.modal.fit_traces`) at two or three time steps. The error against
linear theory of the engines on the soft MJCF contact is first order in the step (the
friction time constant is two steps: :mod:`models.profiles`), so it is
Richardson-extrapolated to a zero step, ``e0 = (r e(h) - e(r h)) / (r - 1)``. Beside
the fits: the trajectory of a larger kick against the exact model (RMS of roll and steer
over the run), the energy drift and slip, the CPU seconds per simulated second, what
broke, and the engine's version and settings. The gate is ``compare``'s
(:func:`compare.pipeline.within` on every fitted mode, the weave required), applied to the
extrapolated errors (to the finest step's with a single step), so CI can hold any engine
to it.

Output (``DIR``): ``leaderboard.json`` and ``leaderboard.md``.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from whipple.jsonsafe import jsonable
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import ParameterSet

from .modal import FitSettings, ModeResult, fit_traces
from .pipeline import DEFAULT_RTOL, DEFAULT_TOLERANCE, kick_for, within

__all__ = [
    "FULL",
    "FAST",
    "Cases",
    "Leaderboard",
    "run_leaderboard",
    "richardson_first_order",
    "step_profile",
]


@dataclass(frozen=True)
class Cases:
    """What every engine is run on.

    Attributes
    ----------
    speeds : tuple of float
        Forward speeds of the eigenvalue fits (m/s).
    timesteps : tuple of float
        Time steps (s), coarsest first, each a whole fraction of the previous.
    duration : float
        Simulated seconds per fit run (s).
    trajectory_kick : float
        Roll-rate kick of the trajectory case against the exact model (rad/s).
    trajectory_speed : float
        Its speed (m/s).
    trajectory_duration : float
        Its length (s).
    """

    speeds: tuple[float, ...] = (4.0, 5.0, 6.0)
    timesteps: tuple[float, ...] = (4e-4, 2e-4, 1e-4)
    duration: float = 6.0
    trajectory_kick: float = 0.5
    trajectory_speed: float = 5.0
    trajectory_duration: float = 3.0


#: The full report (docs/engines/).
FULL = Cases()
#: The subset for CI: one speed, two steps, shorter runs.
FAST = Cases(speeds=(5.0,), timesteps=(4e-4, 2e-4), duration=5.0, trajectory_duration=1.0)


def step_profile(timestep: float):
    """The MJCF profile at ``timestep`` (s): ``fast`` with the friction time constant at
    two steps (the first-order error of :mod:`models.profiles`).

    Parameters
    ----------
    timestep : float
        Integration time step (s).
    """
    from whipple.models.profiles import get_profile

    return get_profile("fast").with_(
        name=f"dt{timestep:g}",
        timestep=float(timestep),
        timeconst_friction=2.0 * float(timestep),
        timeconst=max(1e-3, 2.0 * float(timestep)),
    )


def richardson_first_order(h: np.ndarray, e: np.ndarray) -> complex | None:
    """Error extrapolated to a zero step from the two finest steps, first order.

    Parameters
    ----------
    h : ndarray
        Time steps (s), any order.
    e : ndarray of complex
        Errors at those steps (1/s); ``None`` entries are skipped.
    """
    pairs = sorted(((float(a), b) for a, b in zip(h, e, strict=True) if b is not None))
    if len(pairs) < 2:
        return None
    (h1, e1), (h2, e2) = pairs[0], pairs[1]
    r = h2 / h1
    return complex((r * e1 - e2) / (r - 1.0))


@dataclass
class Leaderboard:
    """The report: rows per engine, speed and step; per-engine summaries.

    Attributes
    ----------
    bike : str
        The bicycle's label.
    cases : Cases
        The speeds (m/s), time steps (s) and kicks (rad/s) run.
    tolerance : float
        Absolute eigenvalue tolerance of the gate (1/s).
    rtol : float
        Relative eigenvalue tolerance of the gate (dimensionless).
    rows : list of dict
        One row per engine, speed and time step.
    engines : dict
        Per engine: version, settings, summary and verdict.
    wall_time : float
        Wall time of the whole leaderboard (s).
    """

    bike: str
    cases: Cases
    tolerance: float
    rtol: float
    rows: list[dict[str, Any]] = field(default_factory=list)
    engines: dict[str, dict[str, Any]] = field(default_factory=dict)
    wall_time: float = 0.0

    @property
    def passed(self) -> bool:
        """Every engine run passed the gate."""
        return bool(self.engines) and all(e.get("passed") for e in self.engines.values())

    def to_json(self) -> dict[str, Any]:
        return jsonable(
            {
                "bike": self.bike,
                "cases": self.cases.__dict__,
                "tolerance": self.tolerance,
                "rtol": self.rtol,
                "passed": self.passed,
                "engines": self.engines,
                "rows": self.rows,
                "wall_time": self.wall_time,
            }
        )

    def lines(self) -> list[str]:
        """The Markdown report."""
        c = self.cases
        out = [
            f"# Engines leaderboard: {self.bike}",
            "",
            f"Weave and capsize fitted at {', '.join(f'{v:g}' for v in c.speeds)} m/s against "
            f"linear theory at time steps {', '.join(f'{h:g}' for h in c.timesteps)} s, "
            "Richardson-extrapolated (first order) to a zero step. Gate (as `compare`): every "
            f"fitted mode's extrapolated error within {self.tolerance:g} + {self.rtol:g}·|λ| 1/s.",
            "",
            "| engine | version | speed (m/s) | step (s) | weave error (1/s) | capsize error "
            "(1/s) | status | CPU s / sim s | energy drift (rel.) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for r in self.rows:
            out.append(
                f"| {r['engine']} | {r['version']} | {r['speed']:g} | {_h(r['timestep'])} | "
                f"{_c(r.get('weave_error'))} | {_c(r.get('capsize_error'))} | {r['status']} | "
                f"{_f(r.get('cpu_per_sim_s'))} | {_f(r.get('energy_drift'))} |"
            )
        out += [
            "",
            "| engine | gate | trajectory vs exact: RMS roll, steer (rad) | what broke |",
            "| --- | --- | --- | --- |",
        ]
        for name, e in self.engines.items():
            traj = e.get("trajectory") or {}
            out.append(
                f"| {name} | {'PASS' if e.get('passed') else 'FAIL'} | "
                f"{_f(traj.get('rms_roll'))}, {_f(traj.get('rms_steer'))} | "
                f"{e.get('broke') or 'nothing'} |"
            )
        out += ["", f"{'PASS' if self.passed else 'FAIL'} ({self.wall_time:.0f} s)."]
        return out


def _c(z) -> str:
    if z is None:
        return "—"
    z = complex(*z) if isinstance(z, list | tuple) else complex(z)
    return f"{z.real:+.2e} {z.imag:+.2e}i"


def _h(h) -> str:
    return h if isinstance(h, str) else f"{h:g}"


def _f(x) -> str:
    return "—" if x is None or not math.isfinite(float(x)) else f"{float(x):.3g}"


def _run_engine(name: str, p: ParameterSet, timestep: float | None, **run):
    from whipple.sim.engines import make_engine

    if timestep is None:
        engine = make_engine(name, p)
    else:
        engine = make_engine(name, p, profile=step_profile(timestep))
    c0 = time.process_time()
    r = engine.run(**run)
    return r, time.process_time() - c0


def _engine_steps(name: str, cases: Cases) -> tuple[float | None, ...]:
    from whipple.sim.engines import REGISTRY

    return cases.timesteps if "profile" in REGISTRY[name].defaults else (None,)


def run_leaderboard(
    p: ParameterSet,
    out: str | Path,
    *,
    engines: list[str] | None = None,
    cases: Cases = FULL,
    tolerance: float = DEFAULT_TOLERANCE,
    rtol: float = DEFAULT_RTOL,
    settings: FitSettings | None = None,
) -> Leaderboard:
    """Run every engine on ``cases`` and write ``leaderboard.json`` and ``.md`` to ``out``.

    Parameters
    ----------
    p : ParameterSet
    out : str or Path
        Output directory (created).
    engines : list of str, optional
        Engine names; default every installed engine except ``exact`` (the reference)
        and ``mjwarp`` on a machine without CUDA (about 60 ms a step on a CPU).
    cases : Cases
    tolerance, rtol : float
        The gate of ``compare`` (1/s and times ``|lambda|``).
    settings : FitSettings, optional

    Returns
    -------
    Leaderboard
    """
    from whipple.sim.engines import REGISTRY, engine_class, engine_version, installed
    from whipple.sim.state import Perturbation

    t_start = time.perf_counter()
    if engines is None:
        engines = [n for n in REGISTRY if n != "exact" and installed(n)]
        if "mjwarp" in engines:
            from whipple.sim.engines.mjwarp import default_device

            if default_device() == "cpu":
                engines.remove("mjwarp")
    for name in engines:
        engine_class(name)  # refuses unknown or missing engines before any work
    settings = settings or FitSettings()
    board = Leaderboard(p.name, cases, tolerance, rtol)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    exact = None
    for name in engines:
        version = engine_version(name)
        summary: dict[str, Any] = {"version": version, "passed": True, "broke": None}
        steps = _engine_steps(name, cases)
        broke: list[str] = []
        for v in cases.speeds:
            lam = eigenvalues(p, v)[0]
            kick = kick_for(p, v, cases.duration, settings.amplitude_limit)
            errors: dict[str, list] = {"weave": [], "capsize": [], "castor": []}
            linear: dict[str, complex] = {}
            for h in steps:
                row: dict[str, Any] = {
                    "engine": name,
                    "version": version,
                    "speed": v,
                    "timestep": "adaptive" if h is None else h,
                }
                try:
                    r, cpu = _run_engine(
                        name,
                        p,
                        h,
                        speed=v,
                        duration=cases.duration,
                        perturbation=Perturbation.kick(kick),
                        record_rate=500.0,
                    )
                except Exception as exc:  # what broke is a result of the leaderboard
                    row.update(status="error", error=f"{type(exc).__name__}: {exc}")
                    broke.append(f"{v:g} m/s, step {h}: {type(exc).__name__}")
                    board.rows.append(row)
                    summary["passed"] = False
                    for k in errors:
                        errors[k].append(None)
                    continue
                tr = r.traces
                fit = fit_traces(tr["t"], tr["roll"], tr["steer"], lam, settings)
                e0 = float(tr["energy"][0])
                row.update(
                    status=r.status,
                    cpu_per_sim_s=cpu / float(tr["t"][-1]),
                    energy_drift=float(np.max(np.abs(tr["energy"] - e0)) / abs(e0)),
                    max_slip=float(np.max(tr["slip"])),
                    refused=fit.refused,
                )
                if r.status != "completed":
                    broke.append(f"{v:g} m/s, step {h}: {r.status}")
                fitted = {m.name: m for m in fit.modes}
                for key in errors:
                    m = fitted.get(key)
                    errors[key].append(None if fit.refused or m is None else m.error)
                    if m is not None:
                        linear[key] = m.linear
                        row[f"{key}_error"] = m.error
                board.rows.append(row)
            # the verdict: the extrapolated errors (the finest step's alone with one step)
            if len(steps) >= 2:
                final = {
                    k: richardson_first_order(np.array(steps, dtype=float), e)
                    for k, e in errors.items()
                }
                board.rows.append(
                    {
                        "engine": name,
                        "version": version,
                        "speed": v,
                        "timestep": "extrapolated",
                        "status": "—",
                        **{f"{k}_error": e for k, e in final.items()},
                    }
                )
            else:
                final = {k: e[-1] for k, e in errors.items()}
            ok = final.get("weave") is not None and all(
                within(ModeResult(k, linear[k], error=e), tolerance, rtol)
                for k, e in final.items()
                if e is not None
            )
            summary["passed"] = summary["passed"] and bool(ok)
            summary.setdefault("verdict_errors", {})[f"{v:g}"] = final
        # the trajectory of a larger kick against the exact model
        run = {
            "speed": cases.trajectory_speed,
            "duration": cases.trajectory_duration,
            "perturbation": Perturbation.kick(cases.trajectory_kick),
            "record_rate": 100.0,
        }
        try:
            if exact is None:
                exact, _ = _run_engine("exact", p, None, **run)
            r, _ = _run_engine(name, p, steps[-1], **run)
            n = min(len(r.t), len(exact.t))
            summary["trajectory"] = {
                "rms_roll": float(np.sqrt(np.mean((r["roll"][:n] - exact["roll"][:n]) ** 2))),
                "rms_steer": float(np.sqrt(np.mean((r["steer"][:n] - exact["steer"][:n]) ** 2))),
                "status": r.status,
            }
        except Exception as exc:
            broke.append(f"trajectory: {type(exc).__name__}: {exc}")
        summary["broke"] = "; ".join(broke) or None
        board.engines[name] = summary
    board.wall_time = time.perf_counter() - t_start
    (out / "leaderboard.json").write_text(json.dumps(board.to_json(), indent=1, allow_nan=False))
    (out / "leaderboard.md").write_text("\n".join(board.lines()) + "\n")
    return board
