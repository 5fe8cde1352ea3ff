"""Convergence evidence: fitted-weave errors against perturbation size and contact stiffness.

Two error sources separate the MuJoCo bicycle from the linear Whipple model:

* **Amplitude.** The linear model neglects terms of relative size ``amplitude^2``; the
  fitted eigenvalue's error from them shrinks quadratically with the perturbation.
* **Contact softness.** MuJoCo's no-slip constraint is soft with friction time constant
  ``tau`` (the profiles keep ``tau = 2 dt``); the error is, to first order, linear in
  ``tau`` (docs/sim.md). Runs at several ``tau`` (same start) are extrapolated to
  ``tau -> 0`` by a least-squares line through the fitted eigenvalues (Richardson
  extrapolation with all points): its intercept is the estimate of the contact-free
  MuJoCo model, which should sit on the theory.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import ParameterSet

from .modal import FitSettings, fit_traces

__all__ = ["ConvergenceStudy", "convergence_study", "DEFAULT_KICKS", "DEFAULT_TIMESTEPS"]

#: Roll-rate kicks (rad/s) of the amplitude study.
DEFAULT_KICKS: tuple[float, ...] = (0.01, 0.03, 0.1, 0.3)
#: Time steps (s) of the time-constant study; friction time constant ``2 dt`` each.
DEFAULT_TIMESTEPS: tuple[float, ...] = (2e-4, 1e-4, 5e-5, 2e-5, 1e-5)


@dataclass
class ConvergenceStudy:
    """Results of :func:`convergence_study` at one speed.

    Attributes
    ----------
    speed : float
        Forward speed (m/s).
    linear : complex
        Linear weave eigenvalue (1/s).
    kicks, peaks : ndarray
        Roll-rate kicks (rad/s) and the largest ``|roll|, |steer|`` of each run (rad).
    amplitude_errors : ndarray of complex
        Fitted weave minus theory (1/s) for each kick (accurate profile).
    taus : ndarray
        Friction time constants (s).
    tau_errors : ndarray of complex
        Fitted weave minus theory (1/s) for each ``tau`` (smallest kick).
    extrapolated_error : complex
        Intercept at ``tau = 0`` of the straight-line fit of ``tau_errors`` (1/s).
    extrapolated_sigma : complex
        Its standard error from the line fit's residuals (1/s).
    """

    speed: float
    linear: complex
    kicks: np.ndarray
    peaks: np.ndarray
    amplitude_errors: np.ndarray
    taus: np.ndarray
    tau_errors: np.ndarray
    extrapolated_error: complex
    extrapolated_sigma: complex

    def as_dict(self) -> dict:
        """JSON-ready dict; complex numbers as ``[re, im]`` lists."""

        def c(z):
            z = np.atleast_1d(z)
            return np.stack([z.real, z.imag], axis=-1).tolist()

        return {
            "speed": self.speed,
            "linear": [self.linear.real, self.linear.imag],
            "kicks": self.kicks.tolist(),
            "peaks": self.peaks.tolist(),
            "amplitude_errors": c(self.amplitude_errors),
            "taus": self.taus.tolist(),
            "tau_errors": c(self.tau_errors),
            "extrapolated_error": c(self.extrapolated_error)[0],
            "extrapolated_sigma": c(self.extrapolated_sigma)[0],
        }


def _run(args) -> tuple[float, complex]:
    p, speed, duration, kick, profile, lam = args
    from whipple.sim.rollout import Simulator
    from whipple.sim.state import Perturbation

    r = Simulator(p, profile).run(speed, duration, Perturbation.kick(kick), record_rate=500.0)
    settings = FitSettings(amplitude_limit=1.0)
    fit = fit_traces(r["t"], r["roll"], r["steer"], lam, settings)
    peak = float(max(np.max(np.abs(r["roll"])), np.max(np.abs(r["steer"]))))
    weave = fit.mode("weave")
    err = complex(np.nan, np.nan) if weave.error is None else weave.error
    return peak, err


def _line_intercept(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Least-squares intercept at x = 0 of y = a + b x and its standard error."""
    a_mat = np.column_stack([np.ones_like(x), x])
    coef, *_ = np.linalg.lstsq(a_mat, y, rcond=None)
    dof = max(x.size - 2, 1)
    s2 = float(np.sum((y - a_mat @ coef) ** 2)) / dof
    cov = s2 * np.linalg.inv(a_mat.T @ a_mat)
    return float(coef[0]), float(np.sqrt(cov[0, 0]))


def convergence_study(
    p: ParameterSet,
    speed: float,
    *,
    kicks: tuple[float, ...] = DEFAULT_KICKS,
    timesteps: tuple[float, ...] = DEFAULT_TIMESTEPS,
    duration: float = 5.0,
    jobs: int | None = None,
    progress: bool = False,
) -> ConvergenceStudy:
    """Fitted-weave error against kick size and against the contact time constant.

    Parameters
    ----------
    p : ParameterSet
    speed : float
        Forward speed (m/s), where the weave is stable for a clean fit.
    kicks : tuple of float
        Roll-rate kicks (rad/s) for the amplitude study (accurate profile).
    timesteps : tuple of float
        Time steps (s) for the time-constant study, friction ``tau = 2 dt``; smallest kick.
    duration : float
        Simulated seconds per run.
    jobs : int, optional
        Worker processes (default: CPUs available).
    progress : bool
        Progress on stderr (:class:`whipple.sim.progress.Progress`: redrawn on a terminal,
        plain lines otherwise).

    Returns
    -------
    ConvergenceStudy
    """
    from whipple.models.profiles import get_profile

    lam = eigenvalues(p, speed)[0]
    acc = get_profile("accurate")
    tasks = [(p, speed, duration, k, acc, lam) for k in kicks]
    profiles = [acc.with_(timestep=dt, timeconst_friction=2 * dt) for dt in timesteps]
    tasks += [(p, speed, duration, min(kicks), prof, lam) for prof in profiles]
    from whipple.sim.executor import open_executor
    from whipple.sim.progress import Progress

    workers = max(1, min(jobs or len(os.sched_getaffinity(0)), len(tasks)))
    bar = Progress(len(tasks), "convergence") if progress else None
    with open_executor("processes", workers) as ex:  # serial for one worker
        out = ex.map(_run, tasks, on_done=bar.update if bar else None)
    n = len(kicks)
    peaks = np.array([o[0] for o in out[:n]])
    amp_err = np.array([o[1] for o in out[:n]])
    taus = np.array([2 * dt for dt in timesteps])
    tau_err = np.array([o[1] for o in out[n:]])
    re0, sre = _line_intercept(taus, tau_err.real)
    im0, sim = _line_intercept(taus, tau_err.imag)
    return ConvergenceStudy(
        speed=float(speed),
        linear=complex(lam[0]),
        kicks=np.asarray(kicks, dtype=float),
        peaks=peaks,
        amplitude_errors=amp_err,
        taus=taus,
        tau_errors=tau_err,
        extrapolated_error=complex(re0, im0),
        extrapolated_sigma=complex(sre, sim),
    )
