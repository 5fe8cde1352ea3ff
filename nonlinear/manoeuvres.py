"""The IFToMM multibody benchmark "uncontrolled bicycle" manoeuvres on the exact model.

The IFToMM Technical Committee for Multibody Dynamics' library of computational
benchmark problems poses the benchmark bicycle of Meijaard et al. (2007) rolling
hands-free from the upright configuration with zero steer and steer rate, at forward
speed ``v`` and with an initial roll rate:

====  ========  ===============  =====================================================
name  v (m/s)   roll rate (rad/s) behaviour (linear theory, weave 4.29, capsize 6.02 m/s)
====  ========  ===============  =====================================================
M1    4.0       0.05             below the weave speed: a slowly growing weave
M2    4.6       0.5              inside the stable band: a large weave that decays
M3    8.0       0.05             above the capsize speed: the lean diverges slowly
====  ========  ===============  =====================================================

Each is reported over 5 s; M3 is carried on until the lean passes 0.5 rad (about 35 s).
"""

from __future__ import annotations

from whipple.errors import InputError
from whipple.linear.parameters import ParameterSet, load

from .rollout import DEFAULT_ATOL, DEFAULT_FALL_ANGLE, DEFAULT_RTOL, ExactRollout, simulate

__all__ = ["IFTOMM", "iftomm"]

#: Forward speed (m/s) and initial roll rate (rad/s) of each manoeuvre.
IFTOMM: dict[str, tuple[float, float]] = {
    "M1": (4.0, 0.05),
    "M2": (4.6, 0.5),
    "M3": (8.0, 0.05),
}


def iftomm(
    name: str,
    duration: float = 5.0,
    *,
    stop_lean: float = DEFAULT_FALL_ANGLE,
    p: ParameterSet | None = None,
    record_rate: float = 200.0,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> ExactRollout:
    """Run one IFToMM manoeuvre.

    Parameters
    ----------
    name : str
        ``"M1"``, ``"M2"`` or ``"M3"``.
    duration : float
        Simulated time (s); 5 s in the benchmark.
    stop_lean : float
        Stop when ``|roll|`` reaches this lean (rad); ``iftomm("M3", 60.0,
        stop_lean=0.5)`` is the long M3 run.
    p : ParameterSet, optional
        The bicycle; the benchmark bicycle by default.
    record_rate : float
        Records per second (Hz).
    rtol, atol : float
        Integrator tolerances.

    Returns
    -------
    ExactRollout

    Raises
    ------
    ValueError
        For an unknown manoeuvre name.
    """
    if name not in IFTOMM:
        raise InputError(f"manoeuvre: unknown IFToMM manoeuvre {name!r} (expected M1, M2, M3)")
    speed, roll_rate = IFTOMM[name]
    return simulate(
        p if p is not None else load("benchmark"),
        speed,
        duration,
        roll_rate=roll_rate,
        fall_angle=stop_lean,
        record_rate=record_rate,
        rtol=rtol,
        atol=atol,
    )
