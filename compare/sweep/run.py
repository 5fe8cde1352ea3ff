"""Computing cases: :func:`run_case` and the rows of cases that could not run.

:func:`run_case` computes one case from its inputs alone and never raises (a failure is a
row with its reason). A worker process keeps the compiled models of its last four
bicycles (:data:`_MODELS`).
"""

from __future__ import annotations

import math
import pickle
import warnings
from collections.abc import Callable, Sequence

import numpy as np

from whipple.errors import RunError
from whipple.linear.parameters import ParameterSet

from .cases import Case, _check_task
from .table import _MODES, COLUMNS, _cell

__all__ = ["run_case", "run_cases"]


def _eig_cells(prefix: str, lam) -> dict[str, float]:
    out = {}
    for m, k in _MODES:
        z = complex(lam[k])
        out[f"{prefix}{m}_re"], out[f"{prefix}{m}_im"] = z.real, z.imag
    return out


def _first_line(exc: BaseException) -> str:
    text = (str(exc).strip().splitlines() or [""])[0]
    return f"{type(exc).__name__}: {text}"[:300]


#: Models kept per process, keyed by (values digest, profile): the speeds of one bicycle
#: reuse its compiled model. :func:`whipple.sim.linearize.linearise` resets the data
#: (``mj_resetData``) before it steps, so a result does not depend on what the model
#: computed before (tested: any order of speeds gives bitwise the same rows).
_MODELS: dict[tuple[str, str], object] = {}
_MODELS_KEPT = 4


def _simulator(p: ParameterSet, profile: str):
    from whipple.sim.rollout import Simulator

    key = (p.digest, profile)
    sim = _MODELS.pop(key, None)
    if sim is None:
        sim = Simulator(p, profile)
    _MODELS[key] = sim  # most recently used last
    while len(_MODELS) > _MODELS_KEPT:
        _MODELS.pop(next(iter(_MODELS)))
    return sim


def _linearise(p: ParameterSet, case: Case, row: dict) -> None:
    from whipple.sim.linearize import linearise
    from whipple.sim.theory import linear_eigenvalues

    lin = linearise(_simulator(p, case.profile), case.speed)
    ref = linear_eigenvalues(p, case.speed)[0]
    row.update(_eig_cells("lin_", ref))
    row.update(_eig_cells("mj_", lin.eigenvalues))
    err = np.asarray(lin.eigenvalues) - np.asarray(ref)
    row.update(_eig_cells("err_", err))
    row["max_abs_err"] = float(np.max(np.abs(err)))
    row["weave_abs_err"] = float(abs(err[0]))
    row["max_rel_err"] = float(np.max(np.abs(err) / np.maximum(np.abs(ref), 1.0)))


def _critical(p: ParameterSet, case: Case, row: dict) -> None:
    from whipple.sim.linearize import critical_speeds

    cs = critical_speeds(p, case.profile, sim=_simulator(p, case.profile))
    row["mj_weave_speed"], row["mj_capsize_speed"] = cs.weave, cs.capsize
    for key, mj, th in (
        ("weave", cs.weave, cs.weave_theory),
        ("capsize", cs.capsize, cs.capsize_theory),
    ):
        row[f"err_{key}_speed"] = None if mj is None or th is None else mj - th


#: Engines other than MuJoCo C kept per process, keyed by (values digest, profile,
#: engine), as :data:`_MODELS`.
_ENGINES: dict[tuple[str, str, str], object] = {}


def _engine(p: ParameterSet, case: Case):
    """The engine of a rollout case: MuJoCo C's cached simulator (the fast path), or
    :func:`whipple.sim.engines.make_engine` of the case's engine in its default settings
    (the case's profile for the MuJoCo family)."""
    if case.engine == "mujoco":
        return _simulator(p, case.profile)
    from whipple.sim.engines import make_engine

    key = (p.digest, case.profile, case.engine)
    eng = _ENGINES.pop(key, None)
    if eng is None:
        eng = make_engine(case.engine, p, profile=case.profile)
    _ENGINES[key] = eng
    while len(_ENGINES) > _MODELS_KEPT:
        _ENGINES.pop(next(iter(_ENGINES)))
    return eng


def _rollout(p: ParameterSet, case: Case, row: dict) -> None:
    from whipple.compare.modal import FitSettings, fit_traces
    from whipple.compare.pipeline import kick_for
    from whipple.sim.state import Perturbation
    from whipple.sim.theory import linear_eigenvalues

    settings = FitSettings()
    kick = kick_for(p, case.speed, case.duration, settings.amplitude_limit)
    r = _engine(p, case).run(case.speed, case.duration, Perturbation.kick(kick), record_rate=200.0)
    ref = linear_eigenvalues(p, case.speed)[0]
    row.update(_eig_cells("lin_", ref))
    fit = fit_traces(r.t, r["roll"], r["steer"], ref, settings)
    if fit.refused:
        raise RunError(f"fit refused: {fit.refused}")
    weave = fit.mode("weave")
    if weave.varpro is None:
        raise RunError(f"weave not fitted: {weave.reason}")
    row["fit_weave_re"], row["fit_weave_im"] = weave.varpro.real, weave.varpro.imag
    row["fit_err_weave_re"] = weave.varpro.real - weave.linear.real
    row["fit_err_weave_im"] = weave.varpro.imag - weave.linear.imag
    if r.status != "completed":
        row["warnings"] = "; ".join([f"rollout {r.status}", *getattr(r, "warnings", [])])[:300]


_THEORY: dict[str, tuple[float | None, float | None]] = {}


def _theory_speeds(p: ParameterSet) -> tuple[float | None, float | None]:
    """Weave and capsize speeds (m/s) of the linear theory, kept per bicycle digest."""
    from whipple.linear.stability import summary

    if p.digest not in _THEORY:
        if len(_THEORY) > 64:
            _THEORY.clear()
        s = summary(p)
        _THEORY[p.digest] = (s.weave_speed, s.capsize_speed)
    return _THEORY[p.digest]


def _exact_cells(batch, i: int) -> dict:
    """The ``exact_*`` cells of run ``i`` of a :class:`whipple.nonlinear.BatchRollouts`."""
    from whipple.nonlinear import STATE_NAMES

    status = batch.status[i]
    if status == "failed":
        raise RunError(f"exact model: {batch.messages[i] or 'the integrator gave up'}")
    fall = float(batch.fall_time[i])
    return {
        "exact_status": status,
        "exact_fall_time": None if math.isnan(fall) else fall,
        "exact_end_time": float(batch.t_end[i]),
        "exact_final_roll": float(batch.final[i][STATE_NAMES.index("roll")]),
        "exact_chart_changes": int(batch.chart_changes[i]),
    }


def _exact_batch(cases: Sequence[Case]):
    """One :func:`whipple.nonlinear.simulate_many` call for ``exact`` cases of one duration."""
    from whipple.linear.parameters import from_mapping
    from whipple.nonlinear import simulate_many
    from whipple.sim.state import DEFAULT_KICK

    bikes = [from_mapping(c.mapping(), name=c.bike) for c in cases]
    return simulate_many(bikes, [c.speed for c in cases], cases[0].duration, roll_rate=DEFAULT_KICK)


def _exact(p: ParameterSet, case: Case, row: dict) -> None:
    row.update(_exact_cells(_exact_batch([case]), 0))


_RUNNERS: dict[str, Callable[[ParameterSet, Case, dict], None]] = {
    "linearise": _linearise,
    "critical": _critical,
    "rollout": _rollout,
    "exact": _exact,
}


def run_case(case: Case, exact: dict | None = None) -> dict[str, str]:
    """Compute one case; never raises (a failure is a row with its reason).

    Parameters
    ----------
    case : Case
        The case.
    exact : dict, optional
        For an ``exact`` case, its ``exact_*`` cells computed already (in a batch by
        :func:`run_cases`); ``None`` runs the case alone.

    Returns
    -------
    dict of str to str
        One row of :data:`COLUMNS`, every value as text (floats as their shortest
        round-trip ``repr``; empty where not applicable).
    """
    from whipple.linear.parameters import from_mapping

    row: dict = dict.fromkeys(COLUMNS)
    row.update(
        case=case.id,
        bike=case.bike,
        task=case.task,
        speed=None if math.isnan(case.speed) else case.speed,
        profile=case.profile,
        engine=case.engine,
        duration=case.duration,
        status="ok",
        **{f"p_{k}": v for k, v in case.mapping().items()},
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            _check_task(case.task)
            p = from_mapping(case.mapping(), name=case.bike)
            row["digest"] = p.digest
            row["theory_weave_speed"], row["theory_capsize_speed"] = _theory_speeds(p)
            if exact is not None and case.task == "exact":
                row.update(exact)
            else:
                _RUNNERS[case.task](p, case, row)
        except Exception as exc:  # a failed case is a result, never a lost sweep
            row["status"], row["reason"] = "failed", _first_line(exc)
    notes = list(dict.fromkeys((str(w.message).splitlines() or [""])[0] for w in caught))
    if notes:
        row["warnings"] = " | ".join(filter(None, [row.get("warnings"), *notes]))[:500]
    return {k: _cell(row[k]) for k in COLUMNS}


def run_cases(cases: Sequence[Case]) -> list[dict[str, str]]:
    """:func:`run_case` of each case, in order (one Dask task for a chunk of cases).

    The chunk's ``exact`` cases of one duration run as one batch
    (:func:`whipple.nonlinear.simulate_many`: one call, each run with its own events and
    status); should the batch fail as a whole, each such case runs alone.

    Parameters
    ----------
    cases : sequence of Case
        The cases.
    """
    cells: dict[str, dict] = {}
    for duration in sorted({c.duration for c in cases if c.task == "exact"}):
        group = [c for c in cases if c.task == "exact" and c.duration == duration]
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # each case's own run_case records them
                batch = _exact_batch(group)
        except Exception:  # a bad case spoils the batch: run_case runs each alone
            continue
        for i, c in enumerate(group):
            try:
                cells[c.id] = _exact_cells(batch, i)
            except Exception:  # this run failed: run_case records why
                continue
    return [run_case(c, cells.get(c.id)) for c in cases]


def _run_cases_packed(cases: Sequence[Case]) -> bytes:
    """:func:`run_cases`, its rows pickled into one ``bytes`` (a task's result).

    Dask moves one ``bytes`` as a single frame, but serialises a list of dicts element by
    element, which costs the worker and the client more CPU per task
    (docs/measurements.md).
    """
    return pickle.dumps(run_cases(cases), protocol=pickle.HIGHEST_PROTOCOL)


def _lost_row(case: Case, exc: BaseException) -> dict[str, str]:
    row = dict.fromkeys(COLUMNS, "")
    row.update(
        case=case.id,
        bike=case.bike,
        task=case.task,
        speed=_cell(None if math.isnan(case.speed) else case.speed),
        profile=case.profile,
        engine=case.engine,
        duration=_cell(case.duration),
        status="lost",
        reason=_first_line(exc),
        **{f"p_{k}": _cell(v) for k, v in case.mapping().items()},
    )
    return row
