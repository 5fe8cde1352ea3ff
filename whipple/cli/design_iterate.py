"""``whipple design sensitivity`` and ``whipple design optimise``: iterating a design.

Papadopoulos (1987), section IV, program (c): sensitivity of the stable speed range to
each input value, and iteration to a more stable design, "starting with an initial file
at the F1 level or the F2 level". ``--bike`` takes a built-in name, a benchmark
parameter file, a 17 per-assembly file or an F1 design (``typical`` is the default F1
design); the tables and the design variables are in that input's own parameters
(:mod:`design.parameterisation`), or the 26 benchmark ones with ``--level benchmark``.

::

    whipple design sensitivity --bike B [--level benchmark] [--out table.csv|-] [--json]
                               [--plot bars.png|.svg|.pdf] [--range N]
    whipple design optimise --bike B --out best.toml|- [--vary NAME[=LO:HI]]...
                            [--objective widen|lower-weave|raise-capsize|cover]
                            [--target LO:HI] [--steps N] [--min-width W] [--vcap V]
                            [--config FILE] [--level benchmark] [--json] [--range N]

``--range N`` picks the stable range (1 = the lowest, the default); the text and JSON
say which range was used and list the others. Range ends above the physical speed limit
(100 m/s) and failed finite-difference checks are each one warning line on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from whipple.cli.common import check_figure_out, check_out, float_type, warn_line, write_text
from whipple.errors import InputError

__all__ = ["add_iterate_parsers"]


def _check_json_out(args: argparse.Namespace) -> None:
    if args.json and args.out == "-":
        raise InputError("--json: prints to standard output; give --out a file, not '-'")


def _cmd_sensitivity(args: argparse.Namespace) -> int:
    from whipple.design.iteration_reports import sensitivity_report

    _check_json_out(args)
    out = check_out(args.out, suffixes=(".csv",), stream_ok=True) if args.out else False
    plot = check_figure_out(args.plot, "--plot") if args.plot else None
    report = sensitivity_report(args.bike, args.level, args.range)
    info = sys.stderr if (out is None or args.json) else sys.stdout
    for message in report.warnings():
        warn_line(message)
    if args.json:
        sys.stdout.write(json.dumps(report.to_json(), indent=2, allow_nan=False) + "\n")
    else:
        print("\n".join(report.lines()), file=info)
    if out is not False:
        where = write_text(out, report.csv_text())
        if out is not None:
            print(where, file=info)
    if plot is not None:
        from whipple.pictures.design_plots import sensitivity_figure
        from whipple.pictures.save import save_figure

        save_figure(sensitivity_figure(report.table.rows, report.title), plot, "--plot")
        print(plot, file=info)
    return 0


def _cmd_optimise(args: argparse.Namespace) -> int:
    from whipple.design.iteration_reports import optimise_report

    _check_json_out(args)
    out = check_out(args.out, suffixes=(".toml",), stream_ok=True)
    report = optimise_report(
        args.bike,
        level=args.level,
        range_number=args.range,
        config=args.config,
        vary=args.vary,
        objective=args.objective,
        steps=args.steps,
        target=args.target,
        min_width=args.min_width,
        vcap=args.vcap,
    )
    for message in report.warnings():
        warn_line(message)
    write_text(out, report.to_toml())
    info = sys.stderr if (out is None or args.json) else sys.stdout
    if args.json:
        doc = report.to_json(str(out) if out is not None else "-")
        sys.stdout.write(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    else:
        for line in report.lines():
            print(line, file=info)
    if out is not None:
        print(out, file=info)
    return 0


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return n


_non_negative = float_type(
    "must be a number", "must be a finite number >= 0", lambda x: math.isfinite(x) and x >= 0
)


_BIKE = (
    "built-in name (benchmark, assignment; typical: the default F1 design), benchmark "
    "parameter file, 17 per-assembly file or F1 design file; the level is detected"
)


_RANGE = (
    "which stable range, 1 = the lowest (default); the text and JSON say which was used "
    "and list the others"
)


def add_iterate_parsers(sub) -> None:
    """Register ``sensitivity`` and ``optimise`` on the ``design`` subparsers object."""
    from whipple.design.objectives import OBJECTIVES

    p = sub.add_parser(
        "sensitivity",
        help="d(low end, high end, width)/d(parameter), per unit and as elasticities",
    )
    p.add_argument("--bike", required=True, help=_BIKE)
    p.add_argument(
        "--level",
        choices=("benchmark",),
        help="differentiate by the 25 benchmark parameters and g (Meijaard 2007, Table 1) "
        "whatever the input level",
    )
    p.add_argument("--out", help="CSV table (.csv), or - for standard output")
    p.add_argument("--range", type=_positive_int, metavar="N", help=_RANGE)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", help="bar chart of the elasticities: .png, .svg or .pdf")
    p.set_defaults(func=_cmd_sensitivity)

    p = sub.add_parser("optimise", help="iterate to a more stable design")
    p.add_argument("--bike", required=True, help=_BIKE)
    p.add_argument(
        "--out",
        required=True,
        help="best design .toml at the input's level (steps as comments), or - for stdout",
    )
    p.add_argument(
        "--vary",
        action="append",
        metavar="NAME[=LO:HI]",
        help="a design variable in the input's level, with bounds in its unit (repeat; "
        "default: the level's default variables, docs/design_iteration.md; NAME alone: "
        "its default bounds, or +-10 %% of its value)",
    )
    p.add_argument(
        "--objective",
        choices=tuple(OBJECTIVES),
        help="; ".join(f"{k}: {v}" for k, v in OBJECTIVES.items()).replace("%", "%%")
        + " (default: widen)",
    )
    p.add_argument("--target", metavar="LO:HI", help="target speeds (m/s) of --objective cover")
    p.add_argument("--steps", type=_positive_int, help="most L-BFGS-B iterations (default: 30)")
    p.add_argument(
        "--min-width",
        type=_non_negative,
        help="smallest stable width kept by lower-weave and raise-capsize (m/s; default: 0.5)",
    )
    p.add_argument(
        "--vcap",
        type=_non_negative,
        help="cap on the high end for widen and raise-capsize (m/s; default: 10)",
    )
    p.add_argument(
        "--config",
        metavar="FILE",
        help="TOML file with an [optimise] table: vary = {NAME = [LO, HI]}, objective, "
        "steps, target, min_width, vcap (options given override it)",
    )
    p.add_argument(
        "--level",
        choices=("benchmark",),
        help="optimise the 25 benchmark parameters and g (Meijaard 2007, Table 1) whatever the "
        "input level",
    )
    p.add_argument("--range", type=_positive_int, metavar="N", help=_RANGE)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_optimise)
