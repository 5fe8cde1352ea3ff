"""``whipple design ...``: Papadopoulos's chain of programs F1 -> F2 -> F_CO and studies.

Subcommands (wire them in with :func:`add_design_parser`)::

    whipple design params --design F1.toml|typical --out F2.toml [--out17 F2_p17.toml]
    whipple design coefficients --bike NAME|FILE --out FCO.json|-
                                [--steer-spring K] [--steer-damper C] [--speeds SPEC]
    whipple design sensitivity|optimise ...     (whipple/cli/design_iterate.py)
    whipple design steady|response|sidewind|misalignment|tricycle|side-forces|lean-steer ...
                                                (whipple/cli/design_studies.py)
    whipple design mujoco-check ...             (whipple/cli/design_check.py)

``--bike`` takes what :func:`whipple.design.loading.load` takes (built-in names, benchmark
files, Papadopoulos's per-assembly 17, F1 designs); ``coefficients`` also reads the
whole-bicycle ``[papadopoulos]`` totals file.
Bad input raises ``ValueError`` naming the option or parameter;
every output path is checked before any work (:func:`whipple.cli.common.check_out`);
``-`` writes a one-stream output (JSON, CSV, TOML) to standard output, and the lines
that would go there otherwise go to standard error.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tomllib
import warnings
from pathlib import Path

import numpy as np

from whipple.cli.common import check_out, float_type, warn_line, write_text

__all__ = [
    "DEFAULT_TABLE_SPEEDS",
    "HURWITZ_NAMES",
    "LEVEL_NAMES",
    "NEGATIVE_DAMPER_WARNING",
    "add_design_parser",
    "add_device_arguments",
    "beyond_limit_warning",
    "coefficient_report",
    "coefficient_text",
    "device_arguments",
    "range_lines",
]


def _info_stream(out: Path | None):
    """Where the readable lines go: standard error when the output itself is on stdout."""
    return sys.stderr if out is None else sys.stdout


def _is_p17(spec: str) -> bool:
    path = Path(spec)
    if path.suffix.lower() != ".toml" or not path.is_file():
        return False
    try:
        return "papadopoulos" in tomllib.loads(path.read_text("utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False


def _load_bike(spec: str):
    from whipple.design.loading import load

    return load(spec)


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


#: Default speeds (m/s) of the coefficient output's tables: 0.5 to 12 m/s in 0.5 m/s steps.
DEFAULT_TABLE_SPEEDS = "0.5:12:24"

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


def _num(x) -> float | None:
    """A float for JSON, ``None`` (``null``) where not finite."""
    x = float(x)
    return x if math.isfinite(x) else None


def _sign(x: float) -> str:
    return "?" if not math.isfinite(x) else ("+" if x > 0 else ("-" if x < 0 else "0"))


def coefficient_report(
    spec: str,
    steer_spring: float = 0.0,
    steer_damper: float = 0.0,
    speeds: np.ndarray | None = None,
) -> dict:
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
        Speeds (m/s) of the tables (default :data:`DEFAULT_TABLE_SPEEDS`).

    Returns
    -------
    dict
        JSON-ready (never NaN or inf: ``null`` instead, and ``null`` as the upper end of
        a range with no upper limit). The original keys: ``bike``, ``level`` (the
        input's level: ``benchmark`` for benchmark parameters, ``assemblies17`` for the
        per-assembly 17, ``design`` for an F1 design, all as
        :func:`design.parameterisation.resolve` names them, or ``papadopoulos17`` for
        the old whole-bicycle totals file), ``papadopoulos17`` (kept for compatibility:
        the same content as ``totals17``), ``coefficients``
        (``a0 ... e2``, SI; with a damper also ``b0, c1, d0, d2``), ``hurwitz_poly``
        (``r0, r1, r2`` of the scaled ``R(u)``, see :data:`HURWITZ_NAMES`),
        ``characteristic_speeds`` (m/s), ``stable_ranges`` ([low, high] m/s) and
        ``limiting_tests``. Added: ``steer_spring``, ``steer_damper``,
        ``hurwitz_names``, ``hurwitz_polynomial_V``, ``ranges`` (per range: ends, tests,
        ``beyond_physical_limit``), ``physical_speed_limit``, ``beyond_physical_limit``,
        ``index_of_merit``, ``high_speed_condition``, ``sign_changes`` (exact zeros of
        each test with the signs either side) and ``table`` (per speed: ``A ... E``,
        ``RH``, ``R``, signs, ``stable``, the large root ``-B/A`` with its validity
        ratios and the nearest exact eigenvalue), ``totals17`` (the report's
        whole-bicycle form used by its coefficient formulas, :mod:`design.papadopoulos`:
        totals ``m_t, h_t, ...`` and front-assembly terms, 16 of them independent) and,
        for every input but the totals file, ``assemblies17`` (the report's independent
        per-assembly 17 defining parameters, :mod:`design.assemblies`).
    """
    from whipple.cli.common import parse_speeds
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
    if _is_p17(spec):
        q = pap.load(spec)
        name, level = q.name, "papadopoulos17"
    else:
        from whipple.design import assemblies
        from whipple.design.parameterisation import resolve

        p = _load_bike(spec)
        q = pap.from_parameter_set(p)
        with warnings.catch_warnings():  # load has warned already; only the kind is wanted
            warnings.simplefilter("ignore")
            level = resolve(spec).kind
        name = p.name
        per_assembly = {k: float(x) for k, x in assemblies.from_parameter_set(p).values.items()}
    c = pap.coefficients(q, dev.spring, dev.damper)
    v = parse_speeds(DEFAULT_TABLE_SPEEDS) if speeds is None else np.asarray(speeds, float)
    rng = stable_ranges(c)
    ranges, tests, details = [], [], []
    for lo, hi, lt, ht in zip(rng.low, rng.high, rng.low_test, rng.high_test, strict=True):
        if np.isfinite(lo):
            pair = [float(lo), _num(hi)]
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
        row.update({k: _num(rh[k][i]) for k in ("A", "B", "C", "D", "E", "RH", "R")})
        row["signs"] = {k: _sign(float(rh[k][i])) for k in ("A", "B", "C", "D", "E", "RH")}
        row["stable"] = bool(signs["stable"][i])
        z = complex(big["nearest"][i])
        row["large_root"] = {
            "approx": _num(big["approx"][i]),
            "ratio_C": _num(big["ratio_C"][i]),
            "ratio_D": _num(big["ratio_D"][i]),
            "ratio_E": _num(big["ratio_E"][i]),
            "valid": bool(big["valid"][i]),
            "nearest_eigenvalue": [_num(z.real), _num(z.imag)],
        }
        table.append(row)
    v_min = ranges[0][0] if ranges else None
    totals = {k: float(x) for k, x in q.values.items()}
    extra = {"totals17": dict(totals)}
    if per_assembly is not None:
        extra["assemblies17"] = per_assembly
    return {
        "bike": name,
        "level": level,
        "papadopoulos17": totals,
        "coefficients": {k: float(v) for k, v in c.as_dict().items()},
        "hurwitz_poly": hpoly,
        "characteristic_speeds": {
            k: _num(float(v)) for k, v in pap.characteristic_speeds(c).items()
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


def _fmt_speed(x: float | None) -> str:
    return "∞" if x is None else f"{x:.6f} m/s"


def range_lines(report: dict, prefix: str = "stable range") -> list[str]:
    """``PREFIX: LO m/s (T = 0) to HI m/s (T = 0)`` per range, ``∞`` for no upper limit."""
    lines = []
    for d in report["ranges"]:
        top = "∞" if d["high"] is None else f"{d['high']:.6f} m/s ({d['high_test']} = 0)"
        low = f"{d['low']:.6f} m/s" + (f" ({d['low_test']} = 0)" if d["low_test"] else "")
        flag = " [beyond the physical speed limit]" if d["beyond_physical_limit"] else ""
        lines.append(f"{prefix}: {low} to {top}{flag}")
    if not report["ranges"]:
        lines.append(f"{prefix}: none")
    return lines


def coefficient_text(report: dict) -> list[str]:
    """The readable lines of ``whipple design coefficients`` for a :func:`coefficient_report`."""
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
        "* marks a sign change from the row above; large root -B/A valid where "
        "AC/B^2, (A/B)/(B/D)^(1/2), (A/B)/(B/E)^(1/3) < 0.1):"
    )
    lines.append(
        f"{'V (m/s)':>9}  A  B  C  D  E  RH  stable {'RH':>12} {'-B/A (1/s)':>11} "
        f"{'max ratio':>9} valid"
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
            f"{rhv:>12} {ap:>11} {mx:>9} {'yes' if lr['valid'] else 'no'}"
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
    """The one-line warning for range ends above the physical speed limit, or ``None``."""
    if not report["beyond_physical_limit"]:
        return None
    ends = [x for d in report["ranges"] for x in (d["low"], d["high"]) if x is not None]
    big = [x for x in ends if x > report["physical_speed_limit"]]
    return (
        f"stable range end(s) {', '.join(f'{x:.4g}' for x in big)} m/s lie above the "
        f"physical speed limit of {report['physical_speed_limit']:g} m/s (no air drag, "
        "tyre slip or frame flexibility in the model): true of the equations only"
    )


def _cmd_params(args: argparse.Namespace) -> int:
    from whipple.design import assemblies
    from whipple.design import papadopoulos as pap
    from whipple.design.physical import design_from_file, parameters_to_toml
    from whipple.linear.parameters import InertiaWarning

    out = check_out(args.out, suffixes=(".toml",))
    out17 = check_out(
        args.out17 or str(out.with_name(out.stem + "_p17.toml")),
        suffixes=(".toml",),
        option="--out17",
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InertiaWarning)
        p = design_from_file(args.design)
    q = pap.from_parameter_set(p)
    notes = [f"F2 (benchmark parameters, Meijaard 2007 Table 1) from F1 design {args.design}"]
    notes += [f"warning: {w.message}" for w in caught]
    notes += ["17-parameter form (Papadopoulos 1987; SI):"]
    notes += [f"  {k} = {q.values[k]!r}" for k in pap.NAMES]
    write_text(out, parameters_to_toml(p, notes))
    write_text(out17, assemblies.to_toml(assemblies.from_parameter_set(p)), "--out17")
    for w in caught:
        warn_line(w.message)
    print(out)
    print(out17)
    return 0


def _cmd_coefficients(args: argparse.Namespace) -> int:
    from whipple.cli.common import parse_speeds

    out = check_out(args.out, suffixes=(".json",), stream_ok=True)
    speeds = parse_speeds(args.speeds)
    dev = device_arguments(args)
    report = coefficient_report(args.bike, dev.spring, dev.damper, speeds)
    write_text(out, json.dumps(report, indent=2, allow_nan=False) + "\n")
    info = _info_stream(out)
    for line in coefficient_text(report):
        print(line, file=info)
    message = beyond_limit_warning(report)
    if message:
        warn_line(message)
    if out is not None:
        print(out)
    return 0


def device_value(unit: str):
    """An argparse ``type`` for a steer device: a finite float in ``unit``."""
    return float_type(f"expected a number ({unit})", f"must be finite ({unit})")


#: The warning line for a negative ``--steer-damper`` (accepted as mathematics).
NEGATIVE_DAMPER_WARNING = (
    "--steer-damper: negative (an active device feeding energy into the steering)"
)


def device_arguments(args: argparse.Namespace):
    """The :class:`design.steer_devices.SteerDevices` of ``--steer-spring``/``--steer-damper``.

    A negative damper (N m s/rad) is accepted but warned about in one line
    (:data:`NEGATIVE_DAMPER_WARNING`): it feeds energy into the steering, an active
    device. A negative spring (N m/rad) is not: the report describes de-centring springs
    (Appendix C, "making k negative").
    """
    from whipple.design.steer_devices import SteerDevices

    dev = SteerDevices(args.steer_spring, args.steer_damper)
    if dev.damper < 0.0:
        warn_line(NEGATIVE_DAMPER_WARNING)
    return dev


def add_device_arguments(p: argparse.ArgumentParser) -> None:
    """``--steer-spring K`` and ``--steer-damper C`` (used by coefficients, stability, eig)."""
    p.add_argument(
        "--steer-spring",
        type=device_value("N m/rad"),
        default=0.0,
        metavar="K",
        help="steer-centring spring (N m/rad): steer torque -K delta; negative de-centres",
    )
    p.add_argument(
        "--steer-damper",
        type=device_value("N m s/rad"),
        default=0.0,
        metavar="C",
        help="steer damper (N m s/rad): steer torque -C delta_dot; negative (an active "
        "device) is accepted with a warning",
    )


def add_design_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``design`` and its subcommands on a ``whipple`` subparsers object.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers(...)``; its ``parser_class`` is reused.

    Returns
    -------
    argparse.ArgumentParser
        The ``design`` parser.
    """
    design = subparsers.add_parser("design", help="design chain F1 -> F2 -> F_CO and studies")
    sub = design.add_subparsers(dest="design_command", required=True, parser_class=type(design))

    p = sub.add_parser("params", help="F1 physical design -> F2 benchmark + 17-parameter files")
    p.add_argument("--design", required=True, help="F1 TOML file, or 'typical'")
    p.add_argument("--out", required=True, help="F2 parameter file .toml (readable by --bike)")
    p.add_argument(
        "--out17",
        help="Papadopoulos's 17 per-assembly parameters, .toml (default: OUT stem + _p17.toml)",
    )
    p.set_defaults(func=_cmd_params)

    p = sub.add_parser("coefficients", help="F_CO: coefficients, RH polynomial, stable range")
    p.add_argument("--bike", required=True, help="built-in, benchmark TOML/txt or 17-param TOML")
    p.add_argument("--out", required=True, help="output .json file, or - for standard output")
    add_device_arguments(p)
    p.add_argument(
        "--speeds",
        default=DEFAULT_TABLE_SPEEDS,
        help="speeds of the sign table and RH values (m/s): comma list or start:stop:count",
    )
    p.set_defaults(func=_cmd_coefficients)

    from whipple.cli.design_iterate import add_iterate_parsers
    from whipple.cli.design_studies import add_study_parsers

    add_iterate_parsers(sub)
    add_study_parsers(sub)

    p = sub.add_parser("mujoco-check", help="MuJoCo checks of the designs of docs/design.md")
    from whipple.cli.design_check import add_arguments

    add_arguments(p)
    return design
