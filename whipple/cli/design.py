"""``whipple design ...``: Papadopoulos's chain of programs F1 -> F2 -> F_CO and studies.

Subcommands (wire them in with :func:`add_design_parser`)::

    whipple design params --design F1.toml|typical --out F2.toml [--out17 F2_p17.toml]
    whipple design coefficients --bike NAME|FILE --out FCO.json|-
    whipple design sensitivity --bike NAME|FILE [--out table.csv|-] [--plot bars.png|.svg|.pdf]
    whipple design optimise --bike NAME|FILE --out best.toml|-
                            [--objective widen|lower-weave] [--steps N]

``--bike`` takes what :func:`linear.parameters.load` takes, or a 17-parameter TOML file
with a ``[papadopoulos]`` table (``coefficients`` only: the others need the 25
benchmark parameters). Bad input raises ``ValueError`` naming the option or parameter;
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

from whipple.cli.common import check_out, warn_line, write_text

__all__ = ["add_design_parser", "coefficient_report"]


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
    from whipple.linear.parameters import load

    return load(spec)


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def coefficient_report(spec: str) -> dict:
    """The F_CO content for one bicycle: coefficients, RH polynomial, stable range.

    Parameters
    ----------
    spec : str
        Built-in name, benchmark-parameter file or 17-parameter file.

    Returns
    -------
    dict
        JSON-ready: ``bike``, ``level`` (``benchmark`` or ``papadopoulos17``),
        ``coefficients`` (``a0 ... e2``, SI), ``hurwitz_poly`` (``r0, r1, r2`` of ``R(u) =
        (BCD - AD^2 - B^2 E) / V^2``, ``u = V^2``), ``characteristic_speeds`` (m/s),
        ``stable_ranges`` ([low, high] m/s, ``null`` for no upper end) and
        ``limiting_tests``.
    """
    from whipple.linear import papadopoulos as pap
    from whipple.linear.stability import TESTS, stable_ranges

    if _is_p17(spec):
        q = pap.load(spec)
        name, level = q.name, "papadopoulos17"
    else:
        p = _load_bike(spec)
        q = pap.from_parameter_set(p)
        name, level = p.name, "benchmark"
    c = pap.coefficients(q)
    r0, r1, r2 = c.hurwitz_poly()
    rng = stable_ranges(c)
    ranges, tests = [], []
    for lo, hi, lt, ht in zip(rng.low, rng.high, rng.low_test, rng.high_test, strict=True):
        if np.isfinite(lo):
            ranges.append([float(lo), _finite(float(hi))])
            tests.append([TESTS[lt] if lt >= 0 else None, TESTS[ht] if ht >= 0 else None])
    return {
        "bike": name,
        "level": level,
        "papadopoulos17": {k: float(v) for k, v in q.values.items()},
        "coefficients": {k: float(v) for k, v in c.as_dict().items()},
        "hurwitz_poly": {"r0": float(r0), "r1": float(r1), "r2": float(r2)},
        "characteristic_speeds": {
            k: _finite(float(v)) for k, v in pap.characteristic_speeds(c).items()
        },
        "stable_ranges": ranges,
        "limiting_tests": tests,
    }


def _cmd_params(args: argparse.Namespace) -> int:
    from whipple.linear import papadopoulos as pap
    from whipple.linear.design import design_from_file, parameters_to_toml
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
    write_text(out17, pap.to_toml(q), "--out17")
    for w in caught:
        warn_line(w.message)
    print(out)
    print(out17)
    return 0


def _cmd_coefficients(args: argparse.Namespace) -> int:
    out = check_out(args.out, suffixes=(".json",), stream_ok=True)
    report = coefficient_report(args.bike)
    write_text(out, json.dumps(report, indent=2) + "\n")
    info = _info_stream(out)
    rngs = report["stable_ranges"]
    print(f"bicycle: {report['bike']} ({report['level']})", file=info)
    for (lo, hi), (lt, ht) in zip(rngs, report["limiting_tests"], strict=True):
        top = "no upper end" if hi is None else f"{hi:.6f} m/s ({ht} = 0)"
        print(f"stable range: {lo:.6f} m/s ({lt} = 0) to {top}", file=info)
    if not rngs:
        print("stable range: none", file=info)
    if out is not None:
        print(out)
    return 0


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
    p.add_argument("--out17", help="17-parameter .toml file (default: OUT stem + _p17.toml)")
    p.set_defaults(func=_cmd_params)

    p = sub.add_parser("coefficients", help="F_CO: coefficients, RH polynomial, stable range")
    p.add_argument("--bike", required=True, help="built-in, benchmark TOML/txt or 17-param TOML")
    p.add_argument("--out", required=True, help="output .json file, or - for standard output")
    p.set_defaults(func=_cmd_coefficients)

    from whipple.cli.design_iterate import add_iterate_parsers
    from whipple.cli.design_studies import add_study_parsers

    add_iterate_parsers(sub)
    add_study_parsers(sub)

    p = sub.add_parser("mujoco-check", help="MuJoCo checks of the designs of docs/design.md")
    from whipple.cli.design_check import add_arguments

    add_arguments(p)
    return design
