"""F_CO, Papadopoulos's coefficient output, as a result object (``design coefficients``).

:func:`coefficient_report` gives, for one bicycle, the quartic's coefficients, the
Routh-Hurwitz tests against speed, the stable speed ranges, the index of merit and the
high-speed condition (Papadopoulos 1987, sections III and IV, Appendix C) as a
:class:`CoefficientReport`: ``to_json()`` is the JSON file the command writes,
``lines()`` the readable lines it prints, ``warning()`` its one warning line.
"""

from __future__ import annotations

import math
import tomllib
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from whipple.jsonsafe import finite_or_none

__all__ = [
    "HURWITZ_NAMES",
    "LEVEL_NAMES",
    "TABLE_SPEEDS",
    "CoefficientReport",
    "beyond_limit_warning",
    "coefficient_report",
    "coefficient_text",
    "is_totals_file",
    "range_lines",
]

#: Default speeds (m/s) of the tables: 0.5 to 12 m/s in 0.5 m/s steps (start, stop, count).
TABLE_SPEEDS = (0.5, 12.0, 24)

#: How the Hurwitz quantities are named in the coefficient output.
HURWITZ_NAMES = {
    "RH": "RH = C - A D/B - E B/D (the report's quantity, section III; units of C)",
    "R": (
        "R(u) = (B C D - A D^2 - B^2 E) / V^2 = RH B D / V^2, u = V^2: a scaled variant "
        "of RH with its sign where B, D > 0; hurwitz_poly holds r0, r1, r2 of "
        "R = r0 + r1 u + r2 u^2 (null with a steer damper: R is then no polynomial in u)"
    ),
    "H": (
        "H = B C D - A D^2 - B^2 E = RH B D as a polynomial in V: hurwitz_polynomial_V "
        "holds its ascending coefficients (V^k at index k)"
    ),
}

#: What each input level of ``design coefficients`` is (its ``level``).
LEVEL_NAMES = {
    "benchmark": "benchmark parameters (Meijaard 2007)",
    "assemblies17": "Papadopoulos's per-assembly 17 defining parameters",
    "design": "F1 physical design",
    "papadopoulos17": "whole-bicycle 17-parameter totals file ([papadopoulos])",
}


def is_totals_file(spec: str) -> bool:
    """Whether ``spec`` is a whole-bicycle 17-parameter totals file (``[papadopoulos]``).

    Parameters
    ----------
    spec : str
        A ``--bike`` argument.

    Returns
    -------
    bool
        True for a readable ``.toml`` file of kind ``papadopoulos17``
        (:func:`whipple.linear.parameters.file_kind`).
    """
    from whipple.linear.parameters import file_kind

    path = Path(spec)
    if path.suffix.lower() != ".toml" or not path.is_file():
        return False
    try:
        return file_kind(tomllib.loads(path.read_text("utf-8"))) == "papadopoulos17"
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False


def _sign(x: float) -> str:
    return "?" if not math.isfinite(x) else ("+" if x > 0 else ("-" if x < 0 else "0"))


@dataclass(frozen=True, eq=False)
class CoefficientReport:
    """The F_CO content for one bicycle (``whipple design coefficients``).

    Attributes
    ----------
    data : dict
        The JSON object, already strict-JSON safe (``null`` for what is not finite and as
        the upper end of a range with no upper limit); keys in :meth:`to_json`.
    """

    data: dict[str, Any]

    def to_json(self) -> dict:
        """The JSON object the command writes (SI units; speeds in m/s).

        Returns
        -------
        dict
            ``bike``, ``level`` (``benchmark``, ``assemblies17``, ``design`` as
            :func:`design.parameterisation.resolve` names them, or ``papadopoulos17`` for
            the whole-bicycle totals file), ``papadopoulos17`` (kept for compatibility:
            the same content as ``totals17``), ``coefficients`` (``a0 ... e2``; with a
            damper also ``b0, c1, d0, d2``), ``hurwitz_poly`` (``r0, r1, r2`` of the
            scaled ``R(u)``, see :data:`HURWITZ_NAMES`), ``characteristic_speeds``,
            ``stable_ranges`` ([low, high]) and ``limiting_tests``, ``steer_spring``
            (N m/rad), ``steer_damper`` (N m s/rad), ``hurwitz_names``,
            ``hurwitz_polynomial_V``, ``ranges`` (per range: ends, tests,
            ``beyond_physical_limit``), ``physical_speed_limit``,
            ``beyond_physical_limit``, ``index_of_merit``, ``high_speed_condition``,
            ``sign_changes`` (exact zeros of each test with the signs either side),
            ``table`` (per speed: ``A ... E``, ``RH``, ``R``, signs, ``stable``, the large
            root ``-B/A`` with its validity ratios and the nearest exact eigenvalue),
            ``totals17`` and, for every input but the totals file, ``assemblies17``.
        """
        return self.data

    def lines(self) -> list[str]:
        """The readable lines the command prints (:func:`coefficient_text`)."""
        return coefficient_text(self.data)

    def warning(self) -> str | None:
        """The one-line warning for range ends above the physical speed limit, or ``None``."""
        return beyond_limit_warning(self.data)


def coefficient_report(
    spec: str,
    steer_spring: float = 0.0,
    steer_damper: float = 0.0,
    speeds: np.ndarray | None = None,
    *,
    load: Callable[[str], Any] | None = None,
) -> CoefficientReport:
    """The F_CO content for one bicycle: coefficients, Hurwitz tests, stable ranges.

    Parameters
    ----------
    spec : str
        Built-in name, benchmark-parameter file, per-assembly 17-parameter file, F1
        design file or whole-bicycle totals ``[papadopoulos]`` file.
    steer_spring : float, optional
        Steer-centring spring ``K`` (N m/rad), steer torque ``-K delta``.
    steer_damper : float, optional
        Steer damper ``C`` (N m s/rad), steer torque ``-C delta_dot``.
    speeds : ndarray, optional
        Speeds (m/s) of the tables (default :data:`TABLE_SPEEDS`).
    load : callable, optional
        Loader of every input but the totals file, ``spec -> ParameterSet`` (default
        :func:`whipple.linear.parameters.load`; the command line passes its
        ``load_bike``, which also refuses sets too extreme to compute).

    Returns
    -------
    CoefficientReport
    """
    from whipple.design import papadopoulos as pap
    from whipple.design.steer_devices import SteerDevices
    from whipple.linear.polynomial import DeviceCoefficients
    from whipple.linear.stability import (
        GENERAL_TESTS,
        PHYSICAL_SPEED_LIMIT,
        TESTS,
        hurwitz_polynomials,
        positive_roots,
        stable_ranges,
    )

    dev = SteerDevices(steer_spring, steer_damper)
    per_assembly = None
    if is_totals_file(spec):
        q = pap.load(spec)
        name, level = q.name, "papadopoulos17"
    else:
        from whipple.design import assemblies
        from whipple.design.parameterisation import resolve

        if load is None:
            from whipple.linear.parameters import load
        p = load(spec)
        q = pap.from_parameter_set(p)
        with warnings.catch_warnings():  # load has warned already; only the kind is wanted
            warnings.simplefilter("ignore")
            level = resolve(spec).kind
        name = p.name
        per_assembly = {k: float(x) for k, x in assemblies.from_parameter_set(p).values.items()}
    c = pap.coefficients(q, dev.spring, dev.damper)
    v = np.linspace(*TABLE_SPEEDS) if speeds is None else np.asarray(speeds, float)
    rng = stable_ranges(c)
    ranges, tests, details = [], [], []
    for lo, hi, lt, ht in zip(rng.low, rng.high, rng.low_test, rng.high_test, strict=True):
        if np.isfinite(lo):
            pair = [float(lo), finite_or_none(hi)]
            names = [TESTS[lt] if lt >= 0 else None, TESTS[ht] if ht >= 0 else None]
            ranges.append(pair)
            tests.append(names)
            beyond = any(x is not None and x > PHYSICAL_SPEED_LIMIT for x in pair)
            details.append(
                {
                    "low": pair[0],
                    "high": pair[1],
                    "low_test": names[0],
                    "high_test": names[1],
                    "beyond_physical_limit": beyond,
                }
            )
    if isinstance(c, DeviceCoefficients):
        hpoly = None
    else:
        r0, r1, r2 = c.hurwitz_poly()
        hpoly = {"r0": float(r0), "r1": float(r1), "r2": float(r2)}
    polys = hurwitz_polynomials(c)
    changes = []
    for t in GENERAL_TESTS:
        # RH's zeros are H's (H = RH B D); its signs either side are RH's own.
        for x in positive_roots(polys[t]):
            side = pap.routh_hurwitz(c, np.array([x * (1 - 1e-7), x * (1 + 1e-7)]))[t]
            changes.append(
                {
                    "test": t,
                    "speed": float(x),
                    "from": _sign(float(side[0])),
                    "to": _sign(float(side[1])),
                }
            )
    changes.sort(key=lambda d: d["speed"])
    rh = pap.routh_hurwitz(c, v)
    signs = pap.sign_table(c, v)
    big = pap.large_root(c, v)
    table = []
    for i, vi in enumerate(v):
        row = {"V": float(vi)}
        row.update({k: finite_or_none(rh[k][i]) for k in ("A", "B", "C", "D", "E", "RH", "R")})
        row["signs"] = {k: _sign(float(rh[k][i])) for k in ("A", "B", "C", "D", "E", "RH")}
        row["stable"] = bool(signs["stable"][i])
        z = complex(big["nearest"][i])
        row["large_root"] = {
            "approx": finite_or_none(big["approx"][i]),
            "ratio_C": finite_or_none(big["ratio_C"][i]),
            "ratio_D": finite_or_none(big["ratio_D"][i]),
            "ratio_E": finite_or_none(big["ratio_E"][i]),
            "valid": bool(big["valid"][i]),
            "nearest_eigenvalue": [finite_or_none(z.real), finite_or_none(z.imag)],
        }
        table.append(row)
    v_min = ranges[0][0] if ranges else None
    totals = {k: float(x) for k, x in q.values.items()}
    extra: dict[str, Any] = {"totals17": dict(totals)}
    if per_assembly is not None:
        extra["assemblies17"] = per_assembly
    return CoefficientReport(
        {
            "bike": name,
            "level": level,
            "papadopoulos17": totals,
            "coefficients": {k: float(v) for k, v in c.as_dict().items()},
            "hurwitz_poly": hpoly,
            "characteristic_speeds": {
                k: finite_or_none(v) for k, v in pap.characteristic_speeds(c).items()
            },
            "stable_ranges": ranges,
            "limiting_tests": tests,
            **dev.as_dict(),
            "hurwitz_names": dict(HURWITZ_NAMES),
            "hurwitz_polynomial_V": [float(x) for x in polys["RH"]],
            "ranges": details,
            "physical_speed_limit": PHYSICAL_SPEED_LIMIT,
            "beyond_physical_limit": any(d["beyond_physical_limit"] for d in details),
            "index_of_merit": pap.index_of_merit(v_min, q),
            "high_speed_condition": pap.high_speed_condition(c),
            "sign_changes": changes,
            "table": table,
            **extra,
        }
    )


def range_lines(report: dict, prefix: str = "stable range") -> list[str]:
    """``PREFIX: LO m/s (T = 0) to HI m/s (T = 0)`` per range, ``∞`` for no upper limit.

    Parameters
    ----------
    report : dict
        :meth:`CoefficientReport.to_json` (its ``ranges``, m/s).
    prefix : str
        The lines' start.

    Returns
    -------
    list of str
    """
    lines = []
    for d in report["ranges"]:
        top = "∞" if d["high"] is None else f"{d['high']:.6f} m/s ({d['high_test']} = 0)"
        low = f"{d['low']:.6f} m/s" + (f" ({d['low_test']} = 0)" if d["low_test"] else "")
        flag = " [beyond the physical speed limit]" if d["beyond_physical_limit"] else ""
        lines.append(f"{prefix}: {low} to {top}{flag}")
    if not report["ranges"]:
        lines.append(f"{prefix}: none")
    from whipple.linear.stability import PHYSICAL_SPEED_LIMIT

    if report["ranges"] and all(d["low"] > PHYSICAL_SPEED_LIMIT for d in report["ranges"]):
        lines.append(
            f"never self-stable below the physical speed limit of {PHYSICAL_SPEED_LIMIT:g} m/s "
            "(Papadopoulos 1987, section IV)"
        )
    return lines


def coefficient_text(report: dict) -> list[str]:
    """The readable lines of ``whipple design coefficients``.

    Parameters
    ----------
    report : dict
        :meth:`CoefficientReport.to_json`.

    Returns
    -------
    list of str
    """
    level = report["level"]
    lines = [f"bicycle: {report['bike']} (input level {level}: {LEVEL_NAMES.get(level, level)})"]
    if report["steer_spring"] or report["steer_damper"]:
        lines.append(
            f"steer devices: spring {report['steer_spring']:g} N m/rad, "
            f"damper {report['steer_damper']:g} N m s/rad"
        )
    lines.append(
        "coefficients (SI): "
        + ", ".join(f"{k} = {v + 0.0:.6g}" for k, v in report["coefficients"].items())
    )
    hp = report["hurwitz_poly"]
    if hp is None:
        lines.append("R(u): not a polynomial in u = V^2 with a steer damper; H(V) in the JSON")
    else:
        lines.append(
            "R(u) = (B C D - A D^2 - B^2 E)/V^2 = RH B D/V^2 (a scaled RH), u = V^2: "
            f"r0 = {hp['r0'] + 0.0:.6g}, r1 = {hp['r1'] + 0.0:.6g}, r2 = {hp['r2'] + 0.0:.6g}"
        )
    lines += range_lines(report)
    im = report["index_of_merit"]
    if im["V_min"] is None:
        lines.append("index of merit V_min^2/(g L): none (no stable speed)")
    else:
        lines.append(
            f"index of merit V_min^2/(g L), V_min = {im['V_min']:.6f} m/s: "
            f"{im['index_wheelbase']:.4f} with L = wheelbase c_w = {im['wheelbase']:.4g} m, "
            f"{im['index_cm_height']:.4f} with L = mass-centre height h_t = "
            f"{im['cm_height']:.4g} m"
        )
    hs = report["high_speed_condition"]
    rhs = "undefined (b1 = 0)" if hs["a0_d3_over_b1"] is None else f"{hs['a0_d3_over_b1']:.6g}"
    lines.append(
        f"high-speed condition c2 > a0 d3/b1: {hs['c2']:.6g} > {rhs}: "
        f"{'yes' if hs['holds'] else 'no'}; a0, b1, c2, d3 > 0: "
        f"{'yes' if hs['coefficients_positive'] else 'no'}"
    )
    lines.append(
        "Routh-Hurwitz tests against speed (RH = C - A D/B - E B/D, section III; "
        "* marks a sign change from the row above):"
    )
    lines.append(
        "  'fast root -B/A': the approximate fast (castering) root of Appendix C, 1/s; "
        "'size check': the largest of AC/B^2, (A/B)/(B/D)^(1/2), (A/B)/(B/E)^(1/3), small "
        "when that root is well separated from the others; 'approx ok': size check < 0.1"
    )
    lines.append(
        f"{'V (m/s)':>9}  A  B  C  D  E  RH  stable {'RH':>12} {'fast root -B/A':>14} "
        f"{'size check':>10} approx ok"
    )
    prev = None
    for row in report["table"]:
        cells = []
        for k in ("A", "B", "C", "D", "E", "RH"):
            sg = row["signs"][k]
            mark = "*" if prev is not None and prev["signs"][k] != sg else " "
            cells.append(f"{sg}{mark}" + (" " if k == "RH" else ""))
        lr = row["large_root"]
        ratios = [lr[k] for k in ("ratio_C", "ratio_D", "ratio_E")]
        mx = "-" if any(r is None for r in ratios) else f"{max(ratios):.3g}"
        rhv = "-" if row["RH"] is None else f"{row['RH']:.6g}"
        ap = "-" if lr["approx"] is None else f"{lr['approx']:.4g}"
        lines.append(
            f"{row['V']:9.4f}  {' '.join(cells)} {'yes' if row['stable'] else 'no ':<6} "
            f"{rhv:>12} {ap:>14} {mx:>10} {'yes' if lr['valid'] else 'no'}"
        )
        prev = row
    ch = report["sign_changes"]
    if ch:
        lines.append(
            "sign changes (exact zeros; RH also flips where B or D does): "
            + "; ".join(f"{d['test']} {d['from']} to {d['to']} at {d['speed']:.6f} m/s" for d in ch)
        )
    else:
        lines.append("sign changes (exact): none at positive speeds")
    return lines


def beyond_limit_warning(report: dict) -> str | None:
    """The one-line warning for range ends above the physical speed limit, or ``None``.

    Parameters
    ----------
    report : dict
        :meth:`CoefficientReport.to_json` (its ``ranges`` and ``physical_speed_limit``,
        m/s).

    Returns
    -------
    str or None
    """
    if not report["beyond_physical_limit"]:
        return None
    ends = [x for d in report["ranges"] for x in (d["low"], d["high"]) if x is not None]
    big = [x for x in ends if x > report["physical_speed_limit"]]
    return (
        f"stable range end(s) {', '.join(f'{x:.4g}' for x in big)} m/s lie above the "
        f"physical speed limit of {report['physical_speed_limit']:g} m/s (no air drag, "
        "tyre slip or frame flexibility in the model): true of the equations only"
    )
