"""Comparison of simulated rollouts with linear theory: modal fits, reports, convergence.

Fits, comparisons, reports and sweeps; the plots are :mod:`whipple.pictures`' (results
are passed to them).

* :mod:`.fit` - modal eigenvalues fitted from lean and steer traces.
* :mod:`.modal` - from traces to named modal eigenvalues beside the linear prediction.
* :mod:`.growth` - growth-rate fits where the linear spectrum is not the usual one.
* :mod:`.pipeline` - the comparison run: rollouts per speed, fits, critical speeds,
  resumable on disk.
* :mod:`.report` - a comparison written as ``report.md``, ``report.json`` and figures.
* :mod:`.convergence` - fitted-weave errors against perturbation size and contact
  stiffness.
* :mod:`.trajectory` - trajectory errors of one simulator against another.
* :mod:`.nonlinear` - MuJoCo against the exact nonlinear model: trajectories, error
  split, IFToMM manoeuvres, turns.
* :mod:`.nonlinear_report` - Markdown and JSON of the nonlinear comparison and of
  foreign logs.
* :mod:`.foreign` - rollouts from any simulator: read, check, fit, compare.
* :mod:`.mcapfit` - the ``/compare/fit`` topic stored in a rollout's MCAP log.
* :mod:`.design_check` - MuJoCo checks of optimised and special designs.
* :mod:`.steer_torque` - steer-torque response: linear theory beside a driven rollout.
* :mod:`.sweep` - sweeps of many (bicycle, speed) cases on Dask: ``cases``, ``table``,
  ``run``, ``schedule``, ``stats`` (one resumable ``results.csv`` and its report).
"""
