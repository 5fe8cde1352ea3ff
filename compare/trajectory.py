"""Trajectory errors of one simulator against another from the same start.

For two traces of the same motion (a *reference*, normally the exact nonlinear model,
and a *test*, e.g. MuJoCo) on the same record times, :func:`trajectory_errors` gives per
channel the largest difference over the common time span relative to the motion's peak:

==========  ======================================================================
channel     error / scale
==========  ======================================================================
``roll``    ``max |roll_test - roll_ref|`` / ``max |roll_ref|``
``steer``   the same for steer
``yaw``     the same for yaw (heading), scale ``max |yaw_ref|``
``speed``   ``max |v_test - v_ref|`` / the initial speed
``path``    largest distance between the rear contact points (m) / ``max |y_ref|``
            (the largest sideways excursion of the reference path)
==========  ======================================================================

plus the time-to-fall error (s; test minus reference, where both fell) and the drift of
speed (m/s) and energy (J) of each over the run. The common span ends at the earlier
end of the two (a fall ends a trace); samples are matched by time to 1e-9 s.

Richardson extrapolation in the contact time constant: MuJoCo's traces are, to first
order, linear in the friction time constant ``tau`` (:mod:`whipple.sim.richardson`), so
``2 X(tau) - X(2 tau)`` estimates the rigid contact; :func:`trajectory_errors` of that
estimate is the extrapolated error.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from whipple.errors import InputError

__all__ = ["CHANNELS", "TrajectoryError", "trajectory_errors", "richardson_traces"]

#: Channels of :func:`trajectory_errors`.
CHANNELS: tuple[str, ...] = ("roll", "steer", "yaw", "speed", "path")


@dataclass
class TrajectoryError:
    """Errors of a test trace against a reference trace (see the module docstring).

    Attributes
    ----------
    errors : dict of str to float
        Largest error over the common span relative to the scale, per :data:`CHANNELS`.
    absolute : dict of str to float
        The same errors in the channel's units (rad, m/s, m).
    scales : dict of str to float
        The scales (rad, m/s, m).
    t_end : float
        End of the common span (s).
    fall_time_ref, fall_time_test : float or None
        Time of the fall (s) of each, ``None`` where it did not fall.
    fall_time_error : float or None
        ``fall_time_test - fall_time_ref`` (s) where both fell.
    speed_drift_ref, speed_drift_test : float
        Speed change over each run (m/s).
    energy_drift_ref, energy_drift_test : float
        Energy change over each run (J).
    energy_offset : float
        Test minus reference energy at the start (J).
    extra : dict
        Further entries of :meth:`as_dict`.
    """

    errors: dict[str, float]
    absolute: dict[str, float]
    scales: dict[str, float]
    t_end: float
    fall_time_ref: float | None
    fall_time_test: float | None
    fall_time_error: float | None
    speed_drift_ref: float
    speed_drift_test: float
    energy_drift_ref: float
    energy_drift_test: float
    energy_offset: float
    extra: dict = field(default_factory=dict)

    @property
    def worst(self) -> float:
        """Largest relative error of roll and steer (the gated quantity)."""
        return max(self.errors["roll"], self.errors["steer"])

    def as_dict(self) -> dict:
        """JSON-ready dict."""
        return {
            "errors": self.errors,
            "absolute": self.absolute,
            "scales": self.scales,
            "t_end": self.t_end,
            "fall_time_ref": self.fall_time_ref,
            "fall_time_test": self.fall_time_test,
            "fall_time_error": self.fall_time_error,
            "speed_drift_ref": self.speed_drift_ref,
            "speed_drift_test": self.speed_drift_test,
            "energy_drift_ref": self.energy_drift_ref,
            "energy_drift_test": self.energy_drift_test,
            "energy_offset": self.energy_offset,
            **self.extra,
        }


def _common(t_ref: np.ndarray, t_test: np.ndarray) -> int:
    """Number of leading samples whose times agree to 1e-9 s."""
    n = min(t_ref.size, t_test.size)
    same = np.abs(t_ref[:n] - t_test[:n]) <= 1e-9
    return n if same.all() else int(np.argmin(same))


def trajectory_errors(
    ref: dict[str, np.ndarray],
    test: dict[str, np.ndarray],
    *,
    fall_time_ref: float | None = None,
    fall_time_test: float | None = None,
) -> TrajectoryError:
    """Errors of ``test`` against ``ref`` (see the module docstring).

    ``ref`` has ``t``, ``roll``, ``steer``, ``yaw``, ``speed``, ``x``, ``y``, ``energy``;
    ``test`` needs ``t``, ``roll``, ``steer``, and a channel it lacks gets NaN.

    Parameters
    ----------
    ref, test : dict of str to ndarray
        Traces on the same record times (s) from the same start.
    fall_time_ref, fall_time_test : float, optional
        Fall times (s) of each run.

    Returns
    -------
    TrajectoryError

    Raises
    ------
    ValueError
        If the two have no record time in common.
    """
    t_ref = np.asarray(ref["t"], dtype=float)
    t_test = np.asarray(test["t"], dtype=float)
    n = _common(t_ref, t_test)
    if n < 2:
        raise InputError("t: the two traces share no record times")
    err, absolute, scales = {}, {}, {}
    tiny = np.finfo(float).tiny
    nan = float("nan")
    for ch in ("roll", "steer", "yaw"):
        a = np.asarray(ref[ch])[:n]
        scales[ch] = float(np.max(np.abs(a)))
        absolute[ch] = float(np.max(np.abs(np.asarray(test[ch])[:n] - a))) if ch in test else nan
    scales["speed"] = float(abs(ref["speed"][0]))
    absolute["speed"] = (
        float(np.max(np.abs(np.asarray(test["speed"])[:n] - ref["speed"][:n])))
        if "speed" in test
        else nan
    )
    scales["path"] = float(np.max(np.abs(np.asarray(ref["y"])[:n])))
    absolute["path"] = nan
    if "x" in test and "y" in test:
        dist = np.hypot(
            np.asarray(test["x"])[:n] - ref["x"][:n], np.asarray(test["y"])[:n] - ref["y"][:n]
        )
        absolute["path"] = float(dist.max())
    for ch in CHANNELS:
        err[ch] = absolute[ch] / max(scales[ch], tiny)
    both = fall_time_ref is not None and fall_time_test is not None

    def drift(tr: dict, key: str) -> float:
        return float(tr[key][-1] - tr[key][0]) if key in tr else nan

    return TrajectoryError(
        errors=err,
        absolute=absolute,
        scales=scales,
        t_end=float(t_ref[n - 1]),
        fall_time_ref=fall_time_ref,
        fall_time_test=fall_time_test,
        fall_time_error=float(fall_time_test - fall_time_ref) if both else None,
        speed_drift_ref=drift(ref, "speed"),
        speed_drift_test=drift(test, "speed"),
        energy_drift_ref=drift(ref, "energy"),
        energy_drift_test=drift(test, "energy"),
        energy_offset=float(test["energy"][0] - ref["energy"][0]) if "energy" in test else nan,
    )


def richardson_traces(
    run_tau: dict[str, np.ndarray], run_2tau: dict[str, np.ndarray]
) -> dict[str, np.ndarray]:
    """``2 X(tau) - X(2 tau)`` for every trace the two share, over their common times.

    Parameters
    ----------
    run_tau, run_2tau : dict of str to ndarray
        Traces of two MuJoCo runs from the same start and time step, at friction time
        constants ``tau`` and ``2 tau``.

    Returns
    -------
    dict of str to ndarray
        The extrapolated traces (``t`` unchanged).
    """
    n = _common(np.asarray(run_tau["t"]), np.asarray(run_2tau["t"]))
    out = {"t": np.asarray(run_tau["t"])[:n].copy()}
    for k in run_tau:
        if k != "t" and k in run_2tau:
            out[k] = 2.0 * np.asarray(run_tau[k])[:n] - np.asarray(run_2tau[k])[:n]
    return out
