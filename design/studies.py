"""Reports of the section V / Appendix B studies (Papadopoulos 1987) as result objects.

One function per ``whipple design`` study command, each returning a frozen dataclass
with ``to_json()`` (the object ``--json`` prints: plain Python types, never NaN or
infinity, ``null`` instead) and ``lines()`` (the readable table the command prints);
where the command warns, ``warnings()`` gives those one-line messages, and where it
writes a CSV, ``csv_text()`` gives that text.

==========================  ==========================  ==============================
command                     function                    result
==========================  ==========================  ==============================
``design steady``           :func:`steady_report`       :class:`SteadyTurningReport`
``design response``         :func:`response_report`     :class:`ResponseReport`
``design sidewind``         :func:`sidewind_report`     :class:`SidewindReport`
``design misalignment``     :func:`misalignment_report` :class:`MisalignmentReport`
``design tricycle``         :func:`tricycle_report`     :class:`TricycleReport`
``design side-forces``      :func:`side_forces_report`  :class:`SideForcesReport`
``design lean-steer``       :func:`lean_steer_report`   :class:`LeanSteerReport`
==========================  ==========================  ==============================

The report's senses throughout: ``chi`` lean right, ``psi`` steer *left* (rad),
``M_chi`` tipping right, ``M_psi`` turning the handlebar left (N m), lateral forces
positive to the right (N). The JSON keys are listed in docs/design_studies.md.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from whipple.errors import InputError
from whipple.jsonsafe import jsonable

__all__ = [
    "BEYOND",
    "CONVENTIONS",
    "NO_STEADY",
    "SMALL_ANGLE",
    "LeanSteerReport",
    "MisalignmentReport",
    "ResponseReport",
    "SideForcesReport",
    "SidewindReport",
    "SteadyTurningReport",
    "TricycleReport",
    "beyond_small_angles",
    "clean",
    "lean_steer_report",
    "misalignment_report",
    "response_report",
    "side_forces_report",
    "sidewind_report",
    "skateboard_from_text",
    "steady_report",
    "steer_history",
    "tricycle_report",
]

#: The report's senses, named in every study's output.
CONVENTIONS = "report senses: chi lean right, psi steer left, M_psi turns left, +X right"
#: Steady angles above this (rad) are flagged: outside the linear equations' range.
SMALL_ANGLE = 0.5
#: The flag appended to a row whose angles exceed :data:`SMALL_ANGLE`.
BEYOND = "(beyond the small-angle range of the linear equations)"
#: The text of a steady state that does not exist.
NO_STEADY = "none (det K = 0: no steady state)"


# ------------------------------------------------------------------------ helpers


def _complex(z: complex) -> dict[str, float | None]:
    """A complex number as the studies' JSON writes it: ``{"re": .., "im": ..}``."""
    z = complex(z)
    return jsonable({"re": z.real, "im": z.imag})


def clean(x: Any) -> Any:
    """JSON-ready copy: numpy to Python, non-finite numbers to ``None``, tuples to lists.

    Complex numbers become ``{"re": RE, "im": IM}`` (the studies' form); everything else
    is :func:`whipple.jsonsafe.jsonable`.

    Parameters
    ----------
    x : object
        A nested structure of numbers (any unit, unchanged), arrays, lists and mappings.

    Returns
    -------
    object
    """
    if isinstance(x, Mapping):
        return {str(k): clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return clean(x.tolist())
    if isinstance(x, complex | np.complexfloating):
        return _complex(x)
    return jsonable(x)


def _fmt(x: float | None, fmt: str = ".5g", none: str = "none") -> str:
    """Text of one number: ``none`` for a missing value, ``∞``/``-∞``, never ``-0``."""
    if x is None:
        return none
    x = float(x)
    if math.isnan(x):
        return none
    if math.isinf(x):
        return "∞" if x > 0 else "-∞"
    text = format(x + 0.0, fmt)
    if text.startswith("-") and float(text) == 0.0:
        text = text[1:]
    return text


def _cell(x: float | None, width: int, fmt: str = ".5g", none: str = "none") -> str:
    """:func:`_fmt` right-aligned in ``width`` characters, whatever the value."""
    return _fmt(x, fmt, none).rjust(width)


def _ranges_text(ranges, digits: int = 6) -> str:
    """``lo to hi, ...`` (``∞`` for no end); empty string for no interval."""
    return ", ".join(f"{_fmt(lo, f'.{digits}f')} to {_fmt(hi, f'.{digits}f')}" for lo, hi in ranges)


def _poly_text(coeffs, var: str = "V") -> str:
    """``c0 + c1 V - c2 V^2`` with zero terms left out (``0`` when all are zero)."""
    terms = []
    for i, c in enumerate(coeffs):
        c = float(c)
        if c == 0.0:
            continue
        mag = _fmt(abs(c), ".6g")
        body = mag if i == 0 else f"{mag} {var}" if i == 1 else f"{mag} {var}^{i}"
        if not terms:
            terms.append(("-" if c < 0 else "") + body)
        else:
            terms.append(("- " if c < 0 else "+ ") + body)
    return " ".join(terms) or "0"


def beyond_small_angles(*angles: float | None) -> bool:
    """True where any finite angle exceeds :data:`SMALL_ANGLE` in size.

    Parameters
    ----------
    *angles : float or None
        Angles (rad); ``None`` and non-finite ones are ignored.

    Returns
    -------
    bool
    """
    return any(
        a is not None and math.isfinite(float(a)) and abs(float(a)) > SMALL_ANGLE for a in angles
    )


def _end_note(d: Mapping[str, Any]) -> str:
    """A note for a largest value that is the last sample (no peak within the window)."""
    return " (the end of the window, not a peak: lengthen --duration)" if d.get("at_end") else ""


#: Relative distance (of the speed) from a ``det K = 0`` speed within which a steady
#: state is flagged: it grows without bound at the zero (Papadopoulos 1987, section V).
NEAR_DET_K_ZERO = 0.05


def _near_det_k_zero(v: float, zeros: Sequence[float]) -> str:
    """A note for a speed within :data:`NEAR_DET_K_ZERO` of a ``det K = 0`` speed."""
    for z in zeros:
        if z > 0 and abs(v - z) <= NEAR_DET_K_ZERO * z:
            return f"  (near det K = 0 at {z:.4f} m/s: the steady state grows without bound there)"
    return ""


def _where_det_zero(det_zero: np.ndarray, everywhere: bool) -> str:
    """``every speed`` only where det K is identically zero, else ``that``/``these speeds``."""
    if everywhere:
        return "every speed"
    return "these speeds" if int(np.count_nonzero(det_zero)) > 1 else "that speed"


def _det_zero_note(det_zero: np.ndarray, everywhere: bool) -> list[str]:
    if np.any(det_zero):
        where = _where_det_zero(det_zero, everywhere)
        return [f"none: det K = 0 at {where} - no steady state (JSON null)"]
    return []


def _det_k_everywhere(p) -> bool:
    from whipple.design.steady import det_k_zero_speeds

    return bool(det_k_zero_speeds(p)["everywhere"])


def _stable_text(stable: bool, det_zero: bool) -> str:
    return "no (E = 0)" if det_zero else "yes" if stable else "no"


def _name(p) -> str:
    label = getattr(p, "label", None)
    return label() if callable(label) else str(getattr(p, "name", "bicycle"))


def _stable_flags(p, v: np.ndarray) -> np.ndarray:
    from whipple.design.steady import eigenvalues

    return np.all(eigenvalues(p, v).real < 0, axis=-1)


def _csv_text(header: list[str], columns: list[np.ndarray]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in zip(*columns, strict=True):
        w.writerow([repr(float(x)) for x in row])
    return buf.getvalue()


def _speeds(speeds) -> np.ndarray:
    return np.atleast_1d(np.asarray(speeds, dtype=float))


# ------------------------------------------------------------------------- steady


_STEADY_KEYS = (
    "detK",
    "torque_per_steer",
    "lean_per_steer",
    "torque_per_curvature",
    "lean_per_curvature",
    "lean_per_lean_moment",
    "steer_per_lean_moment",
)


@dataclass(frozen=True, eq=False)
class SteadyTurningReport:
    """Steady turning against speed (section V), as ``whipple design steady`` prints it.

    Attributes
    ----------
    bike : str
        The bicycle's label.
    speeds : ndarray
        Forward speeds (m/s).
    turning : mapping of str to ndarray
        :func:`whipple.design.steady.steady_turning` at ``speeds`` (``detK`` in
        N^2 m^2/rad^2, ``torque_per_steer`` N m/rad, ``lean_per_steer`` rad/rad,
        ``torque_per_curvature`` N m^2, ``lean_per_curvature`` rad m,
        ``lean_per_lean_moment`` and ``steer_per_lean_moment`` rad/(N m), ...).
    det_k_zeros : mapping
        :func:`whipple.design.steady.det_k_zero_speeds`: ``poly`` (ascending in V, m/s),
        ``speeds`` (m/s), ``everywhere``, ``beyond_physical_limit``.
    self_stable : ndarray of bool
        All eigenvalues with negative real part and ``det K != 0``, per speed.
    never_below_limit : bool
        True where the bicycle has stable ranges but all of them start above
        :data:`linear.stability.PHYSICAL_SPEED_LIMIT` (the gyro-free benchmark,
        Papadopoulos 1987 section IV): never self-stable at a speed a bicycle reaches.
    """

    bike: str
    speeds: np.ndarray
    turning: Mapping[str, np.ndarray]
    det_k_zeros: Mapping[str, Any]
    self_stable: np.ndarray
    never_below_limit: bool = False

    @property
    def det_k_zero(self) -> np.ndarray:
        """``det K = 0`` per speed (bool array)."""
        return np.asarray(self.turning["detK_zero"], dtype=bool)

    def to_json(self) -> dict:
        """The ``--json`` object (see docs/design_studies.md); SI units."""
        st, zeros, det_zero = self.turning, self.det_k_zeros, self.det_k_zero
        rows = []
        for i, vi in enumerate(self.speeds):
            row = {
                "speed": float(vi),
                "E": float(st["detK"][i]),
                "detK_zero": bool(det_zero[i]),
                "self_stable": bool(self.self_stable[i]),
            }
            row.update({k: float(st[k][i]) for k in _STEADY_KEYS})
            rows.append(row)
        return clean(
            {
                "bike": self.bike,
                "conventions": CONVENTIONS,
                "curvature_per_steer": float(st["curvature_per_steer"][0]),
                "K_chichi": float(st["K_chichi"][0]),
                "K_psichi": float(st["K_psichi"][0]),
                "straight_steer_moment_per_lean_moment": float(
                    st["straight_steer_moment_per_lean_moment"][0]
                ),
                "detK_poly": [float(x) for x in zeros["poly"]],
                "detK_zero_speeds": zeros["speeds"],
                "detK_zero_everywhere": zeros["everywhere"],
                "detK_zero_beyond_physical_limit": zeros["beyond_physical_limit"],
                "never_self_stable_below_physical_limit": self.never_below_limit,
                "rows": rows,
            }
        )

    def lines(self) -> list[str]:
        """The readable table of ``whipple design steady`` (one string per line)."""
        zeros, det_zero = self.det_k_zeros, self.det_k_zero
        st = self.turning
        kap = float(st["curvature_per_steer"][0])
        straight = float(st["straight_steer_moment_per_lean_moment"][0])
        if zeros["everywhere"]:
            det_line = (
                "det K = E = 0 at every speed (N^2 m^2/rad^2): K^-1 does not exist, so no "
                "steady state under a lean moment, and the bicycle is never self-stable"
            )
        else:
            det_line = (
                f"det K = E = {_poly_text(zeros['poly'])} (N^2 m^2/rad^2, V in m/s); "
                "det K = 0 (capsize, E = 0) at "
                + (", ".join(f"{s:.6f} m/s" for s in zeros["speeds"]) or "no positive speed")
                + (" [beyond the physical speed limit]" if zeros["beyond_physical_limit"] else "")
            )
        lines = [
            f"bicycle: {self.bike}",
            f"steady turning (Papadopoulos 1987, section V); {CONVENTIONS}",
            f"curvature per unit steer cos(lambda)/c_w = {_fmt(kap, '.6g')} 1/(m rad); "
            f"K_chichi = {_fmt(float(st['K_chichi'][0]), '.6g')} N m/rad; straight-running "
            f"M_psi/M_chi = K_psichi/K_chichi = {_fmt(straight, '.6g')}",
            det_line,
            *self._never_line(),
            f"{'V m/s':>7} {'detK N2m2':>11} {'Mpsi/psi Nm/rad':>15} {'chi/psi':>9} "
            f"{'Mpsi/curv Nm2':>13} {'chi/curv rad m':>14} {'chi/Mchi rad/Nm':>15} "
            f"{'psi/Mchi rad/Nm':>15} {'stable':>10}",
        ]
        last_sign = 0.0
        for i, vi in enumerate(self.speeds):
            r = {k: float(st[k][i]) for k in _STEADY_KEYS}
            flip = ""
            sign = float(np.sign(r["detK"]))
            if sign and last_sign and sign != last_sign:
                flip = "  <- det K changed sign"
            last_sign = sign or last_sign
            lines.append(
                f"{float(vi):7.3f} {_cell(r['detK'], 11)} {_cell(r['torque_per_steer'], 15)} "
                f"{_cell(r['lean_per_steer'], 9, '.4g')} {_cell(r['torque_per_curvature'], 13)} "
                f"{_cell(r['lean_per_curvature'], 14)} {_cell(r['lean_per_lean_moment'], 15)} "
                f"{_cell(r['steer_per_lean_moment'], 15)} "
                f"{_stable_text(bool(self.self_stable[i]), bool(det_zero[i])):>10}" + flip
            )
        if det_zero.any():
            lines.append(
                f"none: det K = 0 at {_where_det_zero(det_zero, zeros['everywhere'])} - K^-1 "
                "does not exist (no steady state under a lean moment; JSON null); E = 0 also "
                "means a zero root, so not self-stable"
            )
        return lines

    def _never_line(self) -> list[str]:
        if not self.never_below_limit:
            return []
        from whipple.linear.stability import PHYSICAL_SPEED_LIMIT

        return [
            f"never self-stable below the physical speed limit of {PHYSICAL_SPEED_LIMIT:g} m/s "
            "(its stable speeds lie beyond it; Papadopoulos 1987, section IV)"
        ]

    def warnings(self) -> list[str]:
        """One-line warnings: capsize speeds above the physical speed limit."""
        if not self.det_k_zeros["beyond_physical_limit"]:
            return []
        from whipple.linear.stability import PHYSICAL_SPEED_LIMIT

        return [
            f"det K = 0 (capsize) at "
            f"{', '.join(f'{x:.4g}' for x in self.det_k_zeros['speeds'])} m/s, above the "
            f"physical speed limit of {PHYSICAL_SPEED_LIMIT:g} m/s (no air drag, tyre slip or "
            "frame flexibility in the model): true of the equations only"
        ]


def steady_report(bike, speeds: Sequence[float] | np.ndarray) -> SteadyTurningReport:
    """Steady turning against speed (section V): ``whipple design steady``.

    Parameters
    ----------
    bike : ParameterSet or Papadopoulos17
        The bicycle.
    speeds : array_like
        Forward speeds (m/s).

    Returns
    -------
    SteadyTurningReport
    """
    from whipple.design.steady import det_k_zero_speeds, steady_turning

    v = _speeds(speeds)
    st = steady_turning(bike, v)
    zeros = det_k_zero_speeds(bike)
    det_zero = np.asarray(st["detK_zero"], dtype=bool)
    stable = _stable_flags(bike, v) & ~det_zero
    return SteadyTurningReport(_name(bike), v, st, zeros, stable, _never_below_limit(bike))


def _never_below_limit(bike) -> bool:
    """Stable ranges exist and all start above the physical speed limit (section IV)."""
    from whipple.design.papadopoulos import coefficients
    from whipple.design.steady import as_p17
    from whipple.linear.stability import PHYSICAL_SPEED_LIMIT, stable_ranges

    low = np.asarray(stable_ranges(coefficients(as_p17(bike))).low, dtype=float)
    low = low[np.isfinite(low)]
    return bool(low.size) and bool(np.all(low > PHYSICAL_SPEED_LIMIT))


# ----------------------------------------------------------------------- response


def _direction(x: float, positive: str, negative: str) -> str:
    if not math.isfinite(x):
        return "none"
    return positive if x > 0 else negative if x < 0 else "neither"


def _sign_changes(name: str, times: list[float]) -> str:
    if not times:
        return f"{name} does not change sign"
    return f"{name} changes sign at t = " + ", ".join(f"{t:.4f}" for t in times) + " s"


def _not_stable_warning(bike: str, r) -> list[str]:
    if r.stable:
        return []
    return [
        f"{bike} is not self-stable at {r.speed:g} m/s: "
        + (
            "det K = 0, so there is no steady state"
            if r.detK_zero
            else "the motion does not settle at K^-1 f"
        )
    ]


def _history_csv(r) -> str:
    h = r.history
    m_chi = np.zeros_like(h.t)
    if r.moment == "lean":  # the lean moment's history (N m), not only its magnitude
        from whipple.design.steady import moment_history

        hist = moment_history(r.input_history)
        m_chi = np.asarray(hist.values(h.t), dtype=float) * (1.0 if hist.absolute else r.magnitude)
    m_psi = np.asarray(h.steer_moment, dtype=float)  # the history and the feedback (N m)
    return _csv_text(
        [
            "t_s", "chi_rad", "psi_rad", "chi_dot_rad_s", "psi_dot_rad_s", "chi_ddot_rad_s2",
            "psi_ddot_rad_s2", "M_chi_Nm", "M_psi_Nm", "F_Xr_N", "F_Xf_N", "lateral_r_N",
            "lateral_f_N",
        ],
        [
            h.t, h.chi, h.psi, h.chi_dot, h.psi_dot, h.chi_ddot, h.psi_ddot, m_chi, m_psi,
            h.forces["F_Xr"], h.forces["F_Xf"], h.forces["lateral_r"], h.forces["lateral_f"],
        ],
    )  # fmt: skip


@dataclass(frozen=True, eq=False)
class ResponseReport:
    """Response from rest to a constant steer or lean moment: ``whipple design response``.

    Attributes
    ----------
    bike : str
        The bicycle's label.
    duration : float
        Time integrated (s).
    response : whipple.design.steady.MomentResponse
        The run (speed m/s, moment N m, history, steady prediction rad, ...).
    """

    bike: str
    duration: float
    response: Any

    def to_json(self) -> dict:
        """The ``--json`` object (see docs/design_studies.md); SI units."""
        r = self.response
        h = r.history
        return clean(
            {
                "bike": self.bike,
                "conventions": CONVENTIONS,
                "speed": r.speed,
                "moment": r.moment,
                "magnitude": r.magnitude,
                "duration": self.duration,
                "history": r.input_history,
                "lean_feedback": r.lean_feedback,
                "lean_rate_feedback": r.lean_rate_feedback,
                "self_stable": r.stable,
                "eigenvalues": [complex(x) for x in r.eigenvalues],
                "initial_chi_ddot": r.initial_chi_ddot,
                "initial_psi_ddot": r.initial_psi_ddot,
                "psi_sign_changes": r.psi_sign_changes,
                "chi_sign_changes": r.chi_sign_changes,
                "final_chi": float(h.chi[-1]),
                "final_psi": float(h.psi[-1]),
                "steady_chi": r.steady_chi,
                "steady_psi": r.steady_psi,
                "detK_zero": r.detK_zero,
                "beyond_small_angles": beyond_small_angles(r.steady_chi, r.steady_psi),
                "final_beyond_small_angles": beyond_small_angles(h.chi[-1], h.psi[-1]),
                "peak_lateral_front": float(np.max(np.abs(h.forces["lateral_f"]))),
                "peak_lateral_rear": float(np.max(np.abs(h.forces["lateral_r"]))),
            }
        )

    def lines(self) -> list[str]:
        """The readable table of ``whipple design response`` (one string per line)."""
        r = self.response
        rep = self.to_json()
        what = (
            "M_psi (steer, + turns left)" if r.moment == "steer" else "M_chi (lean, + tips right)"
        )
        label = f"{'steady K^-1 f (rad)':<34}"
        if r.detK_zero:
            steady = [f"{label} {NO_STEADY}", f"{'final direction':<34} none (no steady state)"]
        else:
            steady = [
                f"{label} {_cell(r.steady_chi, 15, '.6g')} {_cell(r.steady_psi, 15, '.6g')}"
                + (f"  {BEYOND}" if rep["beyond_small_angles"] else ""),
                f"{'final direction':<34} {_direction(r.steady_chi, 'right', 'left'):>15} "
                f"{_direction(r.steady_psi, 'left', 'right'):>15}",
            ]
        if r.input_history == "step":
            given = f"constant {what} = {r.magnitude:g} N m"
        elif r.input_history.lower().endswith(".csv"):
            given = f"{what} from the table {r.input_history} (N m)"
        else:
            given = f"{what} = {r.magnitude:g} N m x {r.input_history}"
        if r.lean_feedback or r.lean_rate_feedback:
            given += f", plus M_psi = {r.lean_feedback:g} N m/rad x chi"
            if r.lean_rate_feedback:
                given += f" + {r.lean_rate_feedback:g} N m s/rad x chi'"
            given += " (lean feedback)"
        if r.input_history != "step" and not r.detK_zero and not np.isfinite(r.steady_chi):
            steady = [f"{label} none (the moment does not settle)"]
        return [
            f"bicycle: {self.bike}",
            f"{given} from rest at {r.speed:g} m/s for "
            f"{self.duration:g} s (Papadopoulos 1987, section V); self-stable: "
            f"{_stable_text(r.stable, r.detK_zero)}",
            f"{'quantity':<34} {'chi (lean) rad':>15} {'psi (steer) rad':>15}",
            f"{'acceleration at t=0+ (rad/s^2)':<34} {_cell(r.initial_chi_ddot, 15, '.6g')} "
            f"{_cell(r.initial_psi_ddot, 15, '.6g')}",
            f"{'initial direction':<34} {_direction(r.initial_chi_ddot, 'right', 'left'):>15} "
            f"{_direction(r.initial_psi_ddot, 'left', 'right'):>15}",
            f"{'value at end of run (rad)':<34} {_cell(rep['final_chi'], 15, '.6g')} "
            f"{_cell(rep['final_psi'], 15, '.6g')}"
            + (f"  {BEYOND}" if rep["final_beyond_small_angles"] else ""),
            *steady,
            f"sign changes: {_sign_changes('psi', r.psi_sign_changes)}; "
            f"{_sign_changes('chi', r.chi_sign_changes)}",
            "peak side force perpendicular to the wheel: front "
            f"{_fmt(rep['peak_lateral_front'], '.4g')} N, rear "
            f"{_fmt(rep['peak_lateral_rear'], '.4g')} N",
        ]

    def warnings(self) -> list[str]:
        """One-line warning where the bicycle is not self-stable at the run's speed."""
        return _not_stable_warning(self.bike, self.response)

    def csv_text(self) -> str:
        """The history as CSV: time (s), angles (rad), rates, moments (N m), forces (N)."""
        return _history_csv(self.response)


def response_report(
    bike,
    speed: float = 5.0,
    moment: str = "steer",
    magnitude: float = 0.1,
    duration: float = 30.0,
    history: str = "step",
    lean_feedback: float = 0.0,
    lean_rate_feedback: float = 0.0,
) -> ResponseReport:
    """Response from rest to a moment (section V): ``whipple design response``.

    Parameters
    ----------
    bike : ParameterSet or Papadopoulos17
        The bicycle.
    speed : float
        Forward speed (m/s).
    moment : {'steer', 'lean'}
        Constant steer moment ``M_psi`` or lean moment ``M_chi``.
    magnitude : float
        The moment (N m; ``M_psi > 0`` turns the handlebar left, ``M_chi > 0`` tips right).
    duration : float
        Time integrated (s).
    history : str, optional
        The moment's time history (:func:`whipple.design.steady.moment_history`:
        ``step``, ``ramp:T``, ``pulse:T0,T1``, ``sine:F`` or a CSV table of t, N m).
    lean_feedback : float, optional
        ``k`` (N m/rad): a steer moment ``k chi`` added (the motion-dependent moment of
        section V); the stability and steady state are the closed loop's.
    lean_rate_feedback : float, optional
        ``kd`` (N m s/rad): a steer moment ``kd chi'`` added as well.

    Returns
    -------
    ResponseReport
    """
    from whipple.design.steady import constant_moment_response

    r = constant_moment_response(
        bike,
        speed,
        moment,
        magnitude,
        duration,
        history=history,
        lean_feedback=lean_feedback,
        lean_rate_feedback=lean_rate_feedback,
    )
    return ResponseReport(_name(bike), duration, r)


# ----------------------------------------------------------------------- sidewind


@dataclass(frozen=True, eq=False)
class SidewindReport:
    """Side forces and the 'fixed lines' (section V, Fig. 4): ``whipple design sidewind``.

    Attributes
    ----------
    bike : str
        The bicycle's label.
    speeds : ndarray
        Forward speeds (m/s).
    front_force, rear_force : float
        Side forces (N, + to the right).
    front_point, rear_point : tuple of float
        Their points ``(y, z)`` (m) from ``P_r``.
    fixed_lines : mapping
        :func:`whipple.design.disturbances.fixed_lines` (m).
    front_ahead : float
        How far the front point lies ahead of the front fixed line (m).
    moments_front, moments_rear : list of float
        ``[M_chi, M_psi]`` of each force (N m).
    result : mapping of str to ndarray
        :func:`whipple.design.disturbances.sidewind` at ``speeds``.
    self_stable : ndarray of bool
        Per speed.
    det_k_everywhere : bool
        ``det K = 0`` at every speed.
    det_k_zero_speeds : tuple of float
        Speeds (m/s) where ``det K = 0``: rows within :data:`NEAR_DET_K_ZERO` of one are
        flagged (the steady state grows without bound there).
    """

    bike: str
    speeds: np.ndarray
    front_force: float
    front_point: tuple[float, float]
    rear_force: float
    rear_point: tuple[float, float]
    fixed_lines: Mapping[str, Any]
    front_ahead: float
    moments_front: list[float]
    moments_rear: list[float]
    result: Mapping[str, np.ndarray]
    self_stable: np.ndarray
    det_k_everywhere: bool
    det_k_zero_speeds: tuple[float, ...] = ()

    @property
    def det_k_zero(self) -> np.ndarray:
        """``det K = 0`` per speed (bool array)."""
        return np.asarray(self.result["detK_zero"], dtype=bool)

    @property
    def steady_psi_zero(self) -> bool:
        """Whether the steady steer is zero: ``K_psichi/K_chichi = (M_psi)_w/(M_chi)_w``."""
        bike, wind = float(self.result["bike_ratio"][0]), float(self.result["wind_ratio"][0])
        return bool(math.isfinite(wind) and abs(bike - wind) <= 1e-9 * max(abs(bike), 1e-12))

    def to_json(self) -> dict:
        """The ``--json`` object (see docs/design_studies.md); SI units."""
        w, det_zero = self.result, self.det_k_zero
        return clean(
            {
                "bike": self.bike,
                "conventions": CONVENTIONS,
                "fixed_lines": self.fixed_lines,
                "front_force": self.front_force,
                "front_point": list(self.front_point),
                "front_point_ahead_of_fixed_line": float(self.front_ahead),
                "rear_force": self.rear_force,
                "rear_point": list(self.rear_point),
                "rear_point_ahead_of_fixed_line": float(self.rear_point[0]),
                "moments_front": self.moments_front,
                "moments_rear": self.moments_rear,
                "M_chi": float(w["M_chi"][0]),
                "M_psi": float(w["M_psi"][0]),
                "bike_ratio": float(w["bike_ratio"][0]),
                "wind_ratio": float(w["wind_ratio"][0]),
                "steady_psi_zero": self.steady_psi_zero,
                "initial_ratio": float(w["initial_ratio"][0]),
                "initial_chi_ddot": float(w["chi_ddot0"][0]),
                "initial_psi_ddot": float(w["psi_ddot0"][0]),
                "rows": [
                    {
                        "speed": float(vi),
                        "chi": float(w["chi"][i]),
                        "psi": float(w["psi"][i]),
                        "detK_zero": bool(det_zero[i]),
                        "self_stable": bool(self.self_stable[i]),
                        "beyond_small_angles": beyond_small_angles(w["chi"][i], w["psi"][i]),
                    }
                    for i, vi in enumerate(self.speeds)
                ],
            }
        )

    def lines(self) -> list[str]:
        """The readable table of ``whipple design sidewind`` (one string per line)."""
        w, det_zero, geo = self.result, self.det_k_zero, self.fixed_lines
        fp, rp = self.front_point, self.rear_point
        front, rear = self.moments_front, self.moments_rear
        mx, mp = float(w["M_chi"][0]), float(w["M_psi"][0])
        bike, wind = float(w["bike_ratio"][0]), float(w["wind_ratio"][0])
        pp = geo["P_double_prime"]
        lines = [
            f"bicycle: {self.bike}",
            f"side forces and 'fixed lines' (Papadopoulos 1987, section V, Fig. 4); {CONVENTIONS}",
            "rear fixed line: vertical through P_r (y = 0); front fixed line: P_f = "
            f"({_fmt(geo['P_f'][0], '.4f')}, 0) to P'' = "
            + ("none (vertical steer axis)" if pp is None else f"(0, {_fmt(pp[1], '.4f')}) m"),
            f"front force {_fmt(self.front_force, 'g')} N at (y, z) = ({_fmt(fp[0], '.4f')}, "
            f"{_fmt(fp[1], '.4f')}) m, {_fmt(self.front_ahead, '+.4f')} m ahead of its fixed "
            f"line: M_chi = {_fmt(front[0])}, M_psi = {_fmt(front[1])} N m",
            f"rear force {_fmt(self.rear_force, 'g')} N at (y, z) = ({_fmt(rp[0], '.4f')}, "
            f"{_fmt(rp[1], '.4f')}) m, {_fmt(rp[0], '+.4f')} m ahead of its fixed line: "
            f"M_chi = {_fmt(rear[0])}, M_psi = {_fmt(rear[1])} N m",
            f"(M_chi)_w = {_fmt(mx, '.6g')} N m, (M_psi)_w = {_fmt(mp, '.6g')} N m",
            f"steady psi = 0 needs K_psichi/K_chichi = (M_psi)_w/(M_chi)_w: {_fmt(bike, '.6g')} "
            f"vs {_fmt(wind, '.6g')} -> {'yes' if self.steady_psi_zero else 'no'}"
            + (
                f" (but det K = 0 at {_where_det_zero(det_zero, self.det_k_everywhere)}: no "
                "steady state)"
                if np.all(det_zero)
                else ""
            ),
            f"initial psi''/chi'' = {_fmt(float(w['initial_ratio'][0]), '.6g')} (chi'' = "
            f"{_fmt(float(w['chi_ddot0'][0]))}, psi'' = {_fmt(float(w['psi_ddot0'][0]))} "
            "rad/s^2)",
            f"{'V m/s':>7} {'chi rad':>12} {'psi rad':>12} {'stable':>10}",
        ]
        for r in self.to_json()["rows"]:
            lines.append(
                f"{r['speed']:7.3f} {_cell(r['chi'], 12)} {_cell(r['psi'], 12)} "
                f"{_stable_text(r['self_stable'], r['detK_zero']):>10}"
                + (f"  {BEYOND}" if r["beyond_small_angles"] else "")
                + _near_det_k_zero(r["speed"], self.det_k_zero_speeds)
            )
        lines += _det_zero_note(det_zero, self.det_k_everywhere)
        return lines


def sidewind_report(
    bike,
    speeds: Sequence[float] | np.ndarray,
    front_force: float = 1.0,
    front_point: tuple[float, float] | None = None,
    rear_force: float = 4.0,
    rear_point: tuple[float, float] | None = None,
) -> SidewindReport:
    """Side forces and the 'fixed lines' (section V, Fig. 4): ``whipple design sidewind``.

    Parameters
    ----------
    bike : ParameterSet or Papadopoulos17
        The bicycle.
    speeds : array_like
        Forward speeds (m/s).
    front_force, rear_force : float
        Side forces on the front and rear assemblies (N, + to the right).
    front_point, rear_point : tuple of float, optional
        Their points ``(y, z)`` (m) from ``P_r``; default each assembly's mass centre.

    Returns
    -------
    SidewindReport
    """
    from whipple.design.disturbances import (
        default_points,
        fixed_lines,
        point_force_moments,
        sidewind,
    )

    v = _speeds(speeds)
    pts = default_points(bike)
    fp = tuple(front_point) if front_point is not None else pts["front"]
    rp = tuple(rear_point) if rear_point is not None else pts["rear"]
    geo = fixed_lines(bike)
    ay, az, a0 = geo["front_line"]
    front_ahead = fp[0] - (a0 - az * fp[1]) / ay
    w = sidewind(bike, v, front_force, fp, rear_force, rp)
    det_zero = np.asarray(w["detK_zero"], dtype=bool)
    return SidewindReport(
        bike=_name(bike),
        speeds=v,
        front_force=front_force,
        front_point=fp,
        rear_force=rear_force,
        rear_point=rp,
        fixed_lines=geo,
        front_ahead=float(front_ahead),
        moments_front=[float(x) for x in point_force_moments(bike, front_force, fp, "front")],
        moments_rear=[float(x) for x in point_force_moments(bike, rear_force, rp, "rear")],
        result=w,
        self_stable=_stable_flags(bike, v) & ~det_zero,
        det_k_everywhere=_det_k_everywhere(bike),
        det_k_zero_speeds=_det_k_zeros(bike),
    )


# ------------------------------------------------------------------ misalignment


@dataclass(frozen=True, eq=False)
class MisalignmentReport:
    """An offset or toed front wheel (section V): ``whipple design misalignment``.

    Attributes
    ----------
    bike : str
        The bicycle's label.
    speeds : ndarray
        Forward speeds (m/s).
    offset : float
        Front contact offset to the right (m).
    toe : float
        Front wheel toe to the left (rad).
    result : mapping of str to ndarray
        :func:`whipple.design.disturbances.misalignment` at ``speeds``.
    self_stable : ndarray of bool
        Per speed.
    det_k_everywhere : bool
        ``det K = 0`` at every speed.
    det_k_zero_speeds : tuple of float
        Speeds (m/s) where ``det K = 0``: rows within :data:`NEAR_DET_K_ZERO` of one are
        flagged (the steady state grows without bound there).
    """

    bike: str
    speeds: np.ndarray
    offset: float
    toe: float
    result: Mapping[str, np.ndarray]
    self_stable: np.ndarray
    det_k_everywhere: bool
    det_k_zero_speeds: tuple[float, ...] = ()

    def to_json(self) -> dict:
        """The ``--json`` object (see docs/design_studies.md); SI units."""
        m = self.result
        det_zero = np.asarray(m["detK_zero"], dtype=bool)
        return clean(
            {
                "bike": self.bike,
                "conventions": CONVENTIONS,
                "offset": self.offset,
                "toe": self.toe,
                "straight_psi": float(m["straight_psi"][0]),
                "straight_chi": float(m["straight_chi"][0]),
                "straight_M_psi": float(m["straight_M_psi"][0]),
                "straight_M_psi_lean": float(m["straight_M_psi_lean"][0]),
                "straight_M_psi_steer": float(m["straight_M_psi_steer"][0]),
                "straight_M_psi_load": float(m["straight_M_psi_load"][0]),
                "straight_beyond_small_angles": beyond_small_angles(
                    m["straight_psi"][0], m["straight_chi"][0]
                ),
                "rows": [
                    {
                        "speed": float(vi),
                        "free_chi": float(m["free_chi"][i]),
                        "free_psi": float(m["free_psi"][i]),
                        "free_curvature": float(m["free_curvature"][i]),
                        "detK_zero": bool(det_zero[i]),
                        "self_stable": bool(self.self_stable[i]),
                        "beyond_small_angles": beyond_small_angles(
                            m["free_chi"][i], m["free_psi"][i]
                        ),
                    }
                    for i, vi in enumerate(self.speeds)
                ],
            }
        )

    def lines(self) -> list[str]:
        """The readable table of ``whipple design misalignment`` (one string per line)."""
        report = self.to_json()
        det_zero = np.asarray(self.result["detK_zero"], dtype=bool)
        lines = [
            f"bicycle: {self.bike}",
            f"misalignment (Papadopoulos 1987, section V): front contact {self.offset:g} m to "
            f"the right, front wheel toe {self.toe:g} rad to the left; {CONVENTIONS}",
            f"ridden straight: (a) psi = {_fmt(report['straight_psi'], '.6g')} rad, (b) chi = "
            f"{_fmt(report['straight_chi'], '.6g')} rad, (c) rider's M_psi = "
            f"{_fmt(report['straight_M_psi'], '.6g')} N m = lean's share K_psichi chi "
            f"{_fmt(report['straight_M_psi_lean'], '.5g')} + steer angle's share K_psipsi(0) "
            f"psi {_fmt(report['straight_M_psi_steer'], '.5g')} + offset load's share "
            f"{_fmt(report['straight_M_psi_load'], '.5g')} N m"
            + (f" {BEYOND}" if report["straight_beyond_small_angles"] else ""),
            "hands off, steady (reached only where self-stable):",
            f"{'V m/s':>7} {'chi rad':>12} {'psi rad':>12} {'curv 1/m':>12} {'stable':>10}",
        ]
        for r in report["rows"]:
            lines.append(
                f"{r['speed']:7.3f} {_cell(r['free_chi'], 12)} {_cell(r['free_psi'], 12)} "
                f"{_cell(r['free_curvature'], 12)} "
                f"{_stable_text(r['self_stable'], r['detK_zero']):>10}"
                + (f"  {BEYOND}" if r["beyond_small_angles"] else "")
                + _near_det_k_zero(r["speed"], self.det_k_zero_speeds)
            )
        lines += _det_zero_note(det_zero, self.det_k_everywhere)
        return lines


def misalignment_report(
    bike, speeds: Sequence[float] | np.ndarray, offset: float = 0.001, toe: float = 0.0
) -> MisalignmentReport:
    """An offset or toed front wheel (section V): ``whipple design misalignment``.

    Parameters
    ----------
    bike : ParameterSet or Papadopoulos17
        The bicycle.
    speeds : array_like
        Forward speeds (m/s).
    offset : float
        Front contact offset to the right (m).
    toe : float
        Front wheel toe to the left (rad).

    Returns
    -------
    MisalignmentReport
    """
    from whipple.design.disturbances import misalignment

    v = _speeds(speeds)
    m = misalignment(bike, v, offset=offset, toe=toe)
    det_zero = np.asarray(m["detK_zero"], dtype=bool)
    stable = _stable_flags(bike, v) & ~det_zero
    return MisalignmentReport(
        _name(bike),
        v,
        offset,
        toe,
        m,
        stable,
        det_k_everywhere=_det_k_everywhere(bike),
        det_k_zero_speeds=_det_k_zeros(bike),
    )


def _det_k_zeros(bike) -> tuple[float, ...]:
    from whipple.design.steady import det_k_zero_speeds

    return tuple(float(x) for x in det_k_zero_speeds(bike)["speeds"])


# ----------------------------------------------------------------------- tricycle


def _isnum(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def steer_history(
    spec: str, duration: float = 3.0, samples: int = 601
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A steer history from its text: ``ramp:A,T``, ``sine:A,F`` or a CSV file ``t,psi``.

    Parameters
    ----------
    spec : str
        ``ramp:A,T`` (a minimum-jerk ramp to ``A`` rad in ``T`` s), ``sine:A,F`` (``A`` rad
        at ``F`` Hz) or a CSV file of ``t`` (s), ``psi`` (rad), with an optional header.
    duration : float
        Length of the built-in histories (s).
    samples : int
        Number of samples of the built-in histories.

    Returns
    -------
    t, psi, psi_dot, psi_ddot : ndarray
        Time (s), steer (rad), its rate (rad/s) and acceleration (rad/s^2).

    Raises
    ------
    InputError
        ``steer-history: ...`` naming the problem.
    """
    from whipple.design.steady import sampled_history, sine_history, smooth_ramp

    kind, _, rest = spec.partition(":")
    if kind in ("ramp", "sine"):
        try:
            a, b = (float(x) for x in rest.split(","))
        except ValueError:
            raise InputError(
                f"steer-history: expected {kind}:AMPLITUDE_RAD,"
                f"{'RISE_S' if kind == 'ramp' else 'FREQ_HZ'}, got {spec!r}"
            ) from None
        if not math.isfinite(a):
            raise InputError(f"steer-history: amplitude must be finite, got {spec!r}")
        t = np.linspace(0.0, duration, samples)
        f = smooth_ramp if kind == "ramp" else sine_history
        return (t, *f(t, a, b))
    try:
        with open(spec, encoding="utf-8") as fh:
            rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    except OSError as exc:
        raise InputError(
            f"steer-history: not ramp:A,T, sine:A,F or a readable CSV file: {spec!r} "
            f"({exc.strerror or exc})"
        ) from None
    try:
        if rows and not _isnum(rows[0][0]):
            rows = rows[1:]
        data = np.array([[float(r[0]), float(r[1])] for r in rows])
    except (ValueError, IndexError):
        raise InputError(f"steer-history: {spec} must have two numeric columns t,psi") from None
    if data.ndim != 2 or data.shape[0] < 4:
        raise InputError(f"steer-history: {spec} needs at least 4 rows of t,psi")
    return (data[:, 0], *sampled_history(data[:, 0], data[:, 1]))


def _root(z: complex) -> str:
    """A complex root in 22 characters: real part, signed imaginary part, ``j``."""
    im = _fmt(abs(z.imag), ".4g")
    sign = "-" if z.imag < 0 and im != "0" else "+"
    return f"{_cell(z.real, 10, '.4g')}{(sign + im).rjust(10)}j".rjust(22)


def _every_speed(ranges) -> bool:
    """One open interval ``(0, ∞)``: stable at every (forward or backward) speed."""
    return len(ranges) == 1 and ranges[0][0] == 0.0 and not math.isfinite(ranges[0][1])


def _tricycle_ranges_text(ranges, word: str, unit: str) -> str:
    if not ranges:
        return f"stable at no {word} speed"
    if _every_speed(ranges):
        return f"stable at every {word} speed (0 < |V| < ∞; not at V = 0 itself)"
    text = ", ".join(
        f"{'above 0' if lo == 0.0 else _fmt(lo, '.6f')} to {_fmt(hi, '.6f')}" for lo, hi in ranges
    )
    return f"{text} {unit}"


def _tricycle_rest_text(rng) -> str:
    r = complex(rng["rest_roots"][0])
    what = {
        "undamped oscillation": f"the steer oscillates undamped (roots +-{abs(r):.4g}j 1/s): "
        "stable but not asymptotically",
        "neutral": "K_psipsi = 0 as well (a double zero root): the steer is neutral and drifts, "
        "not stable",
        "unstable": f"K_psipsi < 0 (roots +-{abs(r):.4g} 1/s): the steer falls over, unstable",
    }[rng["rest"]]
    return f"at rest (V = 0): C_psipsi = 0, no steer damping; {what}"


@dataclass(frozen=True, eq=False)
class TricycleReport:
    """The steer equation with ``chi = 0`` (Appendix B): ``whipple design tricycle``.

    Attributes
    ----------
    bike : str
        The bicycle's label.
    speeds : ndarray
        Speeds (m/s; negative: backward).
    tricycle : whipple.design.steady.Tricycle
        :func:`whipple.design.steady.tricycle` at ``speeds`` (``C`` N m s/rad, ``K``
        N m/rad, roots 1/s).
    ranges : mapping
        :func:`whipple.design.steady.tricycle_ranges` (speeds m/s, ``M_psipsi`` kg m^2).
    history_spec : str
        The steer history's text (:func:`steer_history`).
    history_speed : float
        Speed of the history (m/s, < 0 backward).
    t, psi, psi_dot, psi_ddot : ndarray
        The history: time (s), steer (rad), rate (rad/s), acceleration (rad/s^2).
    moments : mapping of str to ndarray
        ``M_psi`` and ``M_chi`` along it (N m).
    """

    bike: str
    speeds: np.ndarray
    tricycle: Any
    ranges: Mapping[str, Any]
    history_spec: str
    history_speed: float
    t: np.ndarray
    psi: np.ndarray
    psi_dot: np.ndarray
    psi_ddot: np.ndarray
    moments: Mapping[str, np.ndarray]

    def to_json(self) -> dict:
        """The ``--json`` object (see docs/design_studies.md); SI units."""
        rng, tri, mom = self.ranges, self.tricycle, self.moments
        return clean(
            {
                "bike": self.bike,
                "conventions": CONVENTIONS,
                "M_psipsi": rng["M_psipsi"],
                "C_psipsi_poly": rng["C_poly"],
                "K_psipsi_poly": rng["K_poly"],
                "forward_ranges": rng["forward"],
                "backward_ranges": rng["backward"],
                "stable_every_forward_speed": _every_speed(rng["forward"]),
                "stable_every_backward_speed": _every_speed(rng["backward"]),
                "rest": rng["rest"],
                "rest_roots": [complex(x) for x in rng["rest_roots"]],
                "rest_asymptotically_stable": False,
                "rows": [
                    {
                        "speed": float(vi),
                        "C_psipsi": float(tri.C[i]),
                        "K_psipsi": float(tri.K[i]),
                        "roots": [complex(x) for x in tri.eigenvalues[i]],
                        "stable": bool(tri.stable[i]),
                    }
                    for i, vi in enumerate(self.speeds)
                ],
                "history": {
                    "spec": self.history_spec,
                    "speed": self.history_speed,
                    "peak_M_psi": float(np.max(np.abs(mom["M_psi"]))),
                    "peak_M_chi": float(np.max(np.abs(mom["M_chi"]))),
                    "final_psi": float(self.psi[-1]),
                    "final_M_psi": float(mom["M_psi"][-1]),
                    "final_M_chi": float(mom["M_chi"][-1]),
                },
            }
        )

    def lines(self) -> list[str]:
        """The readable table of ``whipple design tricycle`` (one string per line)."""
        rng, tri = self.ranges, self.tricycle
        report = self.to_json()
        hist = report["history"]
        lines = [
            f"bicycle: {self.bike}",
            f"tricycle: steer equation with chi = 0 (Papadopoulos 1987, Appendix B); {CONVENTIONS}",
            f"M_psipsi = {_fmt(rng['M_psipsi'], '.6g')} kg m^2, C_psipsi = "
            f"{_poly_text(rng['C_poly'])} (N m s/rad), K_psipsi = {_poly_text(rng['K_poly'])} "
            "(N m/rad; V in m/s)",
            "hands-off stable forward: "
            + _tricycle_ranges_text(rng["forward"], "forward", "m/s")
            + "; backward (shopping cart): "
            + _tricycle_ranges_text(rng["backward"], "backward", "m/s of backward speed"),
            _tricycle_rest_text(rng),
            f"{'V m/s':>8} {'C Nms/rad':>11} {'K Nm/rad':>11} {'root 1 1/s':>22} "
            f"{'root 2 1/s':>22} {'stable':>6}",
        ]
        for i, r in enumerate(report["rows"]):
            r1, r2 = tri.eigenvalues[i]
            lines.append(
                f"{r['speed']:8.3f} {_cell(r['C_psipsi'], 11)} {_cell(r['K_psipsi'], 11)} "
                f"{_root(r1)} {_root(r2)} {'yes' if r['stable'] else 'no':>6}"
            )
        lines.append(
            f"lean-free turn {self.history_spec} at {self.history_speed:g} m/s: peak |M_psi| = "
            f"{_fmt(hist['peak_M_psi'])} N m, peak |M_chi| = {_fmt(hist['peak_M_chi'])} N m; "
            f"at the end psi = {_fmt(hist['final_psi'])} rad, M_psi = "
            f"{_fmt(hist['final_M_psi'])} N m, M_chi = {_fmt(hist['final_M_chi'])} N m"
        )
        return lines

    def csv_text(self) -> str:
        """The moments along the history as CSV: time (s), steer (rad), moments (N m)."""
        return _csv_text(
            ["t_s", "psi_rad", "psi_dot_rad_s", "psi_ddot_rad_s2", "M_psi_Nm", "M_chi_Nm"],
            [self.t, self.psi, self.psi_dot, self.psi_ddot, self.moments["M_psi"],
             self.moments["M_chi"]],
        )  # fmt: skip


def tricycle_report(
    bike,
    speeds: Sequence[float] | np.ndarray,
    history: str = "ramp:0.1,1",
    speed: float = 3.0,
    duration: float = 3.0,
    samples: int = 601,
) -> TricycleReport:
    """The steer equation with ``chi = 0``, forward and backward: ``design tricycle``.

    Parameters
    ----------
    bike : ParameterSet or Papadopoulos17
        The bicycle, supported upright.
    speeds : array_like
        Speeds of the table (m/s; negative: backward).
    history : str
        The lean-free turn (:func:`steer_history`).
    speed : float
        Speed of the history (m/s, < 0 backward).
    duration : float
        Length of a built-in history (s).
    samples : int
        Samples of a built-in history, 4 to 100000.

    Returns
    -------
    TricycleReport

    Raises
    ------
    InputError
        ``samples: ...`` or ``steer-history: ...``.
    """
    from whipple.design.steady import tricycle, tricycle_ranges, tricycle_torque

    v = _speeds(speeds)
    tri = tricycle(bike, v)
    rng = tricycle_ranges(bike)
    if not 4 <= samples <= 100_000:
        raise InputError(f"samples: must be between 4 and 100000, got {samples}")
    t, psi, dpsi, ddpsi = steer_history(history, duration, samples)
    mom = tricycle_torque(bike, speed, psi, dpsi, ddpsi)
    return TricycleReport(_name(bike), v, tri, rng, history, speed, t, psi, dpsi, ddpsi, mom)


# -------------------------------------------------------------------- side forces


_SIDE_KEYS = (
    "chi", "F_Xr", "F_Xf", "lateral_r", "lateral_f", "lateral_r_printed",
    "lateral_f_printed", "total", "m_a",
)  # fmt: skip
_FORCES = ("F_Xr", "F_Xf", "lateral_r", "lateral_f")


@dataclass(frozen=True, eq=False)
class SideForcesReport:
    """Wheel side forces, steady turn and transient (Appendix B): ``design side-forces``.

    Attributes
    ----------
    bike : str
        The bicycle's label.
    speeds : ndarray
        Forward speeds of the steady turns (m/s).
    steer : float
        Steady-turn steer ``psi`` (rad).
    forces : mapping of str to ndarray
        :func:`whipple.design.steady.steady_side_forces` (N; ``chi`` rad).
    transient : ResponseReport
        The constant-moment run whose wheel forces are reported.
    """

    bike: str
    speeds: np.ndarray
    steer: float
    forces: Mapping[str, np.ndarray]
    transient: ResponseReport

    def _peaks(self) -> tuple[dict, dict]:
        h = self.transient.response.history
        peaks = {}
        last = len(h.t) - 1
        for k in _FORCES:
            i = int(np.argmax(np.abs(h.forces[k])))
            peaks[k] = {"value": float(h.forces[k][i]), "t": float(h.t[i]), "at_end": i == last}
        angles = {}
        for k, x in (("chi", h.chi), ("psi", h.psi)):
            i = int(np.argmax(np.abs(x)))
            angles[k] = {"value": float(x[i]), "t": float(h.t[i]), "at_end": i == last}
        return peaks, angles

    def to_json(self) -> dict:
        """The ``--json`` object (see docs/design_studies.md); SI units."""
        f, r = self.forces, self.transient.response
        h = r.history
        peaks, angles = self._peaks()
        return clean(
            {
                "bike": self.bike,
                "conventions": CONVENTIONS,
                "steer": self.steer,
                "rows": [
                    {
                        "speed": float(vi),
                        **{k: float(f[k][i]) for k in _SIDE_KEYS},
                        "beyond_small_angles": beyond_small_angles(f["chi"][i], self.steer),
                    }
                    for i, vi in enumerate(self.speeds)
                ],
                "transient": {
                    "speed": r.speed,
                    "moment": r.moment,
                    "magnitude": r.magnitude,
                    "duration": self.transient.duration,
                    "self_stable": r.stable,
                    "detK_zero": r.detK_zero,
                    "peaks": peaks,
                    "peak_angles": angles,
                    "beyond_small_angles": beyond_small_angles(
                        angles["chi"]["value"], angles["psi"]["value"]
                    ),
                    "final": {k: float(h.forces[k][-1]) for k in _FORCES},
                },
            }
        )

    @property
    def moment_name(self) -> str:
        """``M_psi`` or ``M_chi``: the transient's moment."""
        return "M_psi" if self.transient.response.moment == "steer" else "M_chi"

    def lines(self) -> list[str]:
        """The readable table of ``whipple design side-forces`` (one string per line)."""
        report = self.to_json()
        r = self.transient.response
        tr = report["transient"]
        peaks, angles = tr["peaks"], tr["peak_angles"]
        lines = [
            f"bicycle: {self.bike}",
            "wheel side forces (Papadopoulos 1987, Appendix B; eqs. (1), (2b)); "
            f"{CONVENTIONS}; lateral = perpendicular to the wheel (Fig. A7 loads)",
            f"steady balanced turn with psi = {self.steer:g} rad:",
            f"{'V m/s':>7} {'chi rad':>10} {'F_Xr N':>10} {'F_Xf N':>10} {'lat_r N':>10} "
            f"{'lat_f N':>10} {'sum N':>10} {'m_t a N':>10}",
        ]
        for row in report["rows"]:
            lines.append(
                f"{row['speed']:7.3f} "
                + " ".join(_cell(row[k], 10, ".4g") for k in ("chi", "F_Xr", "F_Xf"))
                + " "
                + " ".join(_cell(row[k], 10, ".4g") for k in ("lateral_r", "lateral_f", "total"))
                + f" {_cell(row['m_a'], 10, '.4g')}"
                + (f"  {BEYOND}" if row["beyond_small_angles"] else "")
            )
        lines.append(
            f"transient: constant {self.moment_name} = {r.magnitude:g} N m at {r.speed:g} m/s "
            f"for {self.transient.duration:g} s; peaks: "
            + ", ".join(
                f"{k} {_fmt(d['value'], '.4g')} N at {d['t']:.3f} s" + _end_note(d)
                for k, d in peaks.items()
            )
        )
        lines.append(
            f"transient: self-stable: {_stable_text(r.stable, r.detK_zero)}; largest angles: "
            + ", ".join(
                f"{k} {_fmt(d['value'], '.4g')} rad at {d['t']:.3f} s" + _end_note(d)
                for k, d in angles.items()
            )
            + (f"  {BEYOND}" if tr["beyond_small_angles"] else "")
        )
        return lines

    def warnings(self) -> list[str]:
        """One-line warning where the bicycle is not self-stable at the transient's speed."""
        return self.transient.warnings()

    def csv_text(self) -> str:
        """The transient's history as CSV (:meth:`ResponseReport.csv_text`)."""
        return self.transient.csv_text()


def side_forces_report(
    bike,
    speeds: Sequence[float] | np.ndarray,
    steer: float = 0.01,
    speed: float = 5.0,
    moment: str = "steer",
    magnitude: float = 0.1,
    duration: float = 5.0,
) -> SideForcesReport:
    """Wheel side forces in steady turns and along a transient: ``design side-forces``.

    Parameters
    ----------
    bike : ParameterSet or Papadopoulos17
        The bicycle.
    speeds : array_like
        Forward speeds of the steady balanced turns (m/s).
    steer : float
        Their steer ``psi`` (rad).
    speed, moment, magnitude, duration
        The transient, as :func:`response_report` (m/s, ``steer``/``lean``, N m, s).

    Returns
    -------
    SideForcesReport
    """
    from whipple.design.steady import steady_side_forces

    v = _speeds(speeds)
    f = steady_side_forces(bike, v, steer)
    transient = response_report(bike, speed, moment, magnitude, duration)
    return SideForcesReport(_name(bike), v, steer, f, transient)


# --------------------------------------------------------------------- lean-steer


def skateboard_from_text(text: str) -> dict[str, float]:
    """A skateboard from ``MASS,HEIGHT,SPACING[,AHEAD[,ROLL_GYR[,YAW_GYR]]]``.

    Parameters
    ----------
    text : str
        Mass (kg), mass-centre height (m), truck spacing (m) and optionally how far the
        mass centre lies ahead of mid-way (m) and the roll and yaw radii of gyration (m).

    Returns
    -------
    dict of str to float
        :func:`whipple.design.disturbances.skateboard`: the report's 17 parameters.

    Raises
    ------
    InputError
        ``skateboard: ...`` for text that is not 3 to 6 numbers.
    """
    from whipple.design.disturbances import skateboard

    try:
        vals = [float(x) for x in text.split(",")]
    except ValueError:
        vals = []
    if not 3 <= len(vals) <= 6:
        raise InputError(
            "skateboard: expected MASS,HEIGHT,SPACING[,AHEAD[,ROLL_GYR[,YAW_GYR]]] "
            f"(kg, m, m, m, m, m), got {text!r}"
        )
    m, h, L, *rest = vals
    ahead, kx, kz = [*rest, 0.0, 0.0, 0.0][:3]
    return skateboard(m, h, L, roll_gyration=kx, yaw_gyration=kz, ahead=ahead)


@dataclass(frozen=True, eq=False)
class LeanSteerReport:
    """The steer law ``psi = -k0 chi`` (section IV, Appendix B): ``design lean-steer``.

    Attributes
    ----------
    bike : str
        The bicycle's label (or ``skateboard SPEC``).
    speeds : ndarray
        Forward speeds (m/s).
    gain : float
        ``k0`` (rad steer / rad lean).
    result : whipple.design.disturbances.LeanSteer
        The reduced lean equation ``a chi'' + b chi' + c chi = M_chi`` per speed
        (``a`` kg m^2, ``b`` N m s/rad, ``c`` N m/rad).
    stable_ranges : list of tuple of float
        Speeds (m/s) where the law with ``gain`` is stable.
    stable_gains : list
        Per speed, the ranges of ``k0`` that stabilise.
    """

    bike: str
    speeds: np.ndarray
    gain: float
    result: Any
    stable_ranges: list
    stable_gains: list

    def to_json(self) -> dict:
        """The ``--json`` object (see docs/design_studies.md); SI units."""
        ls = self.result
        return clean(
            {
                "bike": self.bike,
                "conventions": CONVENTIONS + "; steer law psi = -k0 chi",
                "gain": self.gain,
                "stable_ranges": self.stable_ranges,
                "rows": [
                    {
                        "speed": float(vi),
                        "a": float(ls.a[i]),
                        "b": float(ls.b[i]),
                        "c": float(ls.c[i]),
                        "roots": [complex(x) for x in ls.eigenvalues[i]],
                        "stable": bool(ls.stable[i]),
                        "stable_gains": self.stable_gains[i],
                        "steer_moment_coefficients": [
                            float(ls.a_s[i]), float(ls.b_s[i]), float(ls.c_s[i])
                        ],
                    }
                    for i, vi in enumerate(self.speeds)
                ],
            }
        )  # fmt: skip

    def lines(self) -> list[str]:
        """The readable table of ``whipple design lean-steer`` (one string per line)."""
        ranges = self.stable_ranges
        lines = [
            f"bicycle: {self.bike}",
            f"steer law psi = -k0 chi with k0 = {self.gain:g} (Papadopoulos 1987, section IV, "
            "Appendix B): reduced lean equation a chi'' + b chi' + c chi = M_chi",
            f"stable for V in {_ranges_text(ranges)} m/s" if ranges else "stable at no speed",
            f"{'V m/s':>7} {'a kg m2':>10} {'b Nms/rad':>10} {'c Nm/rad':>10} {'stable':>6} "
            f"{'stabilising k0 (rad/rad)':>30}",
        ]
        for i, r in enumerate(self.to_json()["rows"]):
            lines.append(
                f"{r['speed']:7.3f} {_cell(r['a'], 10)} {_cell(r['b'], 10)} {_cell(r['c'], 10)} "
                f"{'yes' if r['stable'] else 'no':>6} "
                f"{_ranges_text(self.stable_gains[i], 4) or 'no k0 stabilises':>30}"
            )
        return lines


def lean_steer_report(
    bike, speeds: Sequence[float] | np.ndarray, gain: float, *, name: str | None = None
) -> LeanSteerReport:
    """The steer law ``psi = -k0 chi``: stable speeds and gains (``design lean-steer``).

    Parameters
    ----------
    bike : ParameterSet, Papadopoulos17 or mapping
        The bicycle, or a skateboard (:func:`skateboard_from_text`).
    speeds : array_like
        Forward speeds (m/s).
    gain : float
        ``k0`` (rad steer / rad lean).
    name : str, optional
        The name in the report (default: the bicycle's label).

    Returns
    -------
    LeanSteerReport
    """
    from whipple.design.disturbances import lean_steer, lean_steer_gains, lean_steer_ranges

    v = _speeds(speeds)
    return LeanSteerReport(
        name if name is not None else _name(bike),
        v,
        gain,
        lean_steer(bike, v, gain),
        lean_steer_ranges(bike, gain),
        lean_steer_gains(bike, v),
    )
