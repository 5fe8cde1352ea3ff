"""``whipple design ...``: Papadopoulos's chain of programs F1 -> F2 -> F_CO and studies.

Subcommands (wire them in with :func:`add_design_parser`)::

    whipple design params --design F1.toml|typical --out F2.toml [--out17 F2_p17.toml]
    whipple design coefficients --bike NAME|FILE --out FCO.json|-
                                [--steer-spring K] [--steer-damper C] [--speeds SPEC]
    whipple design sensitivity|optimise ...     (whipple/cli/design_iterate.py)
    whipple design steady|response|sidewind|misalignment|tricycle|side-forces|lean-steer ...
                                                (whipple/cli/design_studies.py)
    whipple design mujoco-check ...             (whipple/cli/design_check.py)

``--bike`` takes what :func:`linear.parameters.load` takes (built-in names, benchmark
files, Papadopoulos's per-assembly 17, F1 designs); ``coefficients`` also reads the
whole-bicycle ``[papadopoulos]`` totals file.
Bad input raises ``whipple.errors.InputError`` (a ``ValueError``) naming the option or parameter;
every output path is checked before any work (:func:`whipple.cli.common.check_out`);
``-`` writes a one-stream output (JSON, CSV, TOML) to standard output, and the lines
that would go there otherwise go to standard error.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from whipple.cli.common import (
    add_bike_argument,
    check_out,
    float_type,
    load_bike,
    warn_line,
    write_text,
)
from whipple.errors import InputError

__all__ = [
    "DEFAULT_TABLE_SPEEDS",
    "NEGATIVE_DAMPER_WARNING",
    "add_design_parser",
    "add_device_arguments",
    "device_arguments",
]


def _info_stream(out: Path | None):
    """Where the readable lines go: standard error when the output itself is on stdout."""
    return sys.stderr if out is None else sys.stdout


#: Default speeds (m/s) of the coefficient output's tables: 0.5 to 12 m/s in 0.5 m/s steps
#: (:data:`whipple.design.coefficients.TABLE_SPEEDS`, as the option writes it).
DEFAULT_TABLE_SPEEDS = "0.5:12:24"


def _cmd_params(args: argparse.Namespace) -> int:
    from whipple.design.design_chain import params_report

    out = check_out(args.out, suffixes=(".toml",))
    out17 = check_out(
        args.out17 or str(out.with_name(out.stem + "_p17.toml")),
        suffixes=(".toml",),
        option="--out17",
    )
    report = params_report(args.design)
    write_text(out, report.benchmark_toml())
    write_text(out17, report.assemblies_toml(), "--out17")
    for message in report.warnings:
        warn_line(message)
    print(out)
    print(out17)
    return 0


def _cmd_coefficients(args: argparse.Namespace) -> int:
    from whipple.cli.common import parse_speeds
    from whipple.design.coefficients import coefficient_report

    out = check_out(args.out, suffixes=(".json",), stream_ok=True)
    speeds = parse_speeds(args.speeds)
    dev = device_arguments(args)
    report = coefficient_report(args.bike, dev.spring, dev.damper, speeds, load=load_bike)
    write_text(out, json.dumps(report.to_json(), indent=2, allow_nan=False) + "\n")
    info = _info_stream(out)
    for line in report.lines():
        print(line, file=info)
    message = report.warning()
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

    try:
        dev = SteerDevices(args.steer_spring, args.steer_damper)
    except InputError as exc:  # "steer_spring: ..." names the option here
        raise InputError(str(exc).replace("steer_", "--steer-", 1)) from None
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
    add_bike_argument(
        p,
        help="built-in name or a file: benchmark parameters (.toml, BicycleParameters .txt), "
        "Papadopoulos's 17 per-assembly parameters or whole-bicycle totals ([papadopoulos], "
        ".toml), or an F1 physical design (.toml)",
    )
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
