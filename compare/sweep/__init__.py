"""Sweeps of many (bicycle, speed) cases, on Dask distributed: one resumable results table.

A **case** is one bicycle (its 26 parameter values), one task and one speed:

``linearise``
    MuJoCo's finite-difference linearisation about steady upright rolling at the speed
    (:func:`whipple.sim.linearize.linearise`) beside the linear theory's eigenvalues.
``critical``
    The MuJoCo model's weave and capsize speeds by root-finding on its linearisation
    (:func:`whipple.sim.linearize.critical_speeds`) beside the theory's; no speed.
``rollout``
    A no-hands rollout from a small roll-rate kick (:meth:`whipple.sim.rollout.Simulator.run`)
    with the modal eigenvalues fitted from lean and steer
    (:func:`whipple.compare.modal.fit_traces`).

:func:`run_case` computes one case from its inputs alone, so a result is bitwise the
same on any worker and in any order as in a serial run. A worker process keeps the
compiled models of its last four bicycles (keyed by the parameter digest and profile:
one bicycle's speeds, its critical-speed search and rollouts share one model);
:func:`whipple.sim.linearize.linearise` and :meth:`whipple.sim.rollout.Simulator.run`
reset the data before they step, so a row does not depend on what the model computed
before (tested). It never raises: a case that fails (an invalid bicycle, a simulation
that breaks down, a fit that is refused) is a row with ``status = failed`` and a
one-line ``reason``.

:func:`run_sweep` sends the cases that ``DIR/results.csv`` does not hold yet to an
executor of :mod:`whipple.sim.executor` — by default Dask distributed (a
``LocalCluster`` of one single-threaded worker process per core, or
``scheduler=ADDRESS`` / a scheduler file of an existing cluster); ``"processes"``: the
process pool of this machine; ``"serial"``: this process — and appends each row the
moment it arrives (flushed at once, fsynced at least every second and at the end), so a
sweep that is stopped loses nothing but the cases in flight, and the same command
resumes it. Every backend gives the same rows (tested bitwise). Cases travel in chunks
of consecutive cases (one bicycle's speeds together), large first and small last
(:func:`.schedule._chunks`). When a Dask worker dies, the scheduler moves its cases to
the others (Dask's ``allowed-failures``, default 3); a case that exhausts them (or whose
process pool broke) is written as ``status = lost`` and computed again by the next run. Rows
are appended in the order they arrive; :func:`read_results` returns them keyed by case
id.

Modules:

============  =============================================================================
module        what it holds
============  =============================================================================
``cases``     :data:`TASKS`, :class:`Case`, :func:`cases_for`, :func:`random_bicycles`
``table``     :data:`COLUMNS`, ``results.csv``: :func:`read_results`, :func:`results_path`,
              the append-only writer
``run``       :func:`run_case`, :func:`run_cases`: one case, its models kept per process
``schedule``  :func:`run_sweep`, :class:`SweepSummary`: cases left, chunks, executors
``stats``     :func:`write_report`: ``report.md`` and ``errors_vs_parameters.png``
============  =============================================================================

Progress on standard error is :class:`whipple.sim.progress.Progress` (``rate="cases"``).
"""

from .cases import TASKS, Case, cases_for, random_bicycles
from .run import run_case, run_cases
from .schedule import SweepSummary, run_sweep
from .stats import write_report
from .table import CHECK_COLUMN, COLUMNS, read_results, results_path, row_check

__all__ = [
    "TASKS",
    "CHECK_COLUMN",
    "COLUMNS",
    "Case",
    "SweepSummary",
    "cases_for",
    "random_bicycles",
    "run_case",
    "run_cases",
    "run_sweep",
    "read_results",
    "row_check",
    "results_path",
    "write_report",
]
