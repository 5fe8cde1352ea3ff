"""``whipple design steady|response|sidewind|misalignment|tricycle|side-forces|lean-steer``.

Papadopoulos (1987), section V (steady-state effects of disturbances and misalignment)
and Appendix B (applying the equations of motion) as commands. The report's senses
throughout: ``chi`` lean right, ``psi`` steer *left* (rad), ``M_chi`` tipping right,
``M_psi`` turning the handlebar left (N m), lateral forces positive to the right (N).

Every command prints a readable table (one line per speed or per key number, units in
the header); ``--json`` prints one JSON object instead, ``--out FILE.json`` writes that
object to a file, ``--plot FILE.png|.svg|.pdf`` draws the figure. JSON has no NaN or
infinity: a missing limit is ``null`` (``∞`` in the table). The keys are listed in
docs/design_studies.md.

The reports are built by :mod:`whipple.design.studies` (one function per command, each
returning a result object with ``to_json()`` and ``lines()``); the figures by
:func:`whipple.pictures.design_plots.study_figure`. This module only parses, calls,
prints and saves; it imports nothing heavy at start-up.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from whipple.cli.common import (
    add_bike_argument,
    add_input_options,
    check_figure_out,
    check_out,
    float_type,
    load_bike,
    parse_speeds,
    speed_value,
    warn_line,
    write_text,
)
from whipple.errors import InputError

__all__ = ["add_study_parsers"]

#: Names of :mod:`whipple.design.studies` still reachable from here (read on first use).
_FORWARDED = ("SMALL_ANGLE", "BEYOND", "NO_STEADY", "beyond_small_angles", "clean")
_FORWARDED_PRIVATE = ("_cell", "_fmt", "_poly_text")


def __getattr__(name: str):
    if name in _FORWARDED or name in _FORWARDED_PRIVATE:
        from whipple.design import studies

        return getattr(studies, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ------------------------------------------------------------------------ helpers


def _outputs(args) -> tuple:
    """Check ``--out``, ``--plot`` and ``--csv`` before any work."""
    out = check_out(args.out, suffixes=(".json",)) if getattr(args, "out", None) else None
    plot = check_figure_out(args.plot, "--plot") if getattr(args, "plot", None) else None
    csv_out = None
    if getattr(args, "csv", None):
        csv_out = check_out(args.csv, suffixes=(".csv",), stream_ok=True, option="--csv")
        if csv_out is None and args.json:
            raise InputError("--csv: '-' (standard output) cannot be combined with --json")
        csv_out = csv_out or "-"
    return out, plot, csv_out


def _emit(args, report, outputs: tuple) -> int:
    """Print a report (JSON or text), its warnings, and write its JSON, CSV and figure."""
    out, plot, csv_out = outputs
    warn = getattr(report, "warnings", None)
    messages = warn() if warn is not None else []
    early = not hasattr(report, "det_k_zeros")  # steady warns after its table
    if early:
        for m in messages:
            warn_line(m)
    data = report.to_json()
    if args.json:
        sys.stdout.write(json.dumps(data, indent=2, ensure_ascii=False) + "\n")
    else:
        stream = sys.stderr if getattr(args, "csv", None) == "-" else sys.stdout
        for line in report.lines():
            print(line, file=stream)
    if out is not None:
        write_text(out, json.dumps(data, indent=2, ensure_ascii=False) + "\n")
    if not early:
        for m in messages:
            warn_line(m)
    if csv_out is not None:
        write_text(None if csv_out == "-" else csv_out, report.csv_text(), "--csv")
    if plot is not None:
        from whipple.pictures.design_plots import study_figure
        from whipple.pictures.save import save_figure

        save_figure(study_figure(report), plot, "--plot")
    return 0


def _point(text: str) -> tuple[float, float]:
    try:
        y, z = (float(s) for s in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected y,z in metres, got {text!r}") from None
    if not (math.isfinite(y) and math.isfinite(z)):
        raise argparse.ArgumentTypeError(f"expected finite y,z in metres, got {text!r}")
    return y, z


_finite_float = float_type("expected a number", "expected a finite number")


def _positive_float(text: str) -> float:
    x = _finite_float(text)
    if x <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text!r}")
    return x


# ----------------------------------------------------------------------- commands


def _cmd_steady(args) -> int:
    from whipple.design.studies import steady_report

    outputs = _outputs(args)
    report = steady_report(load_bike(args.bike), parse_speeds(args.speeds))
    return _emit(args, report, outputs)


def _cmd_response(args) -> int:
    from whipple.design.studies import response_report

    outputs = _outputs(args)
    report = response_report(
        load_bike(args.bike),
        args.speed,
        args.moment,
        args.magnitude,
        args.duration,
        history=args.history or "step",
        lean_feedback=(args.lean_feedback or (0.0, 0.0))[0],
        lean_rate_feedback=(args.lean_feedback or (0.0, 0.0))[1],
    )
    return _emit(args, report, outputs)


def _cmd_sidewind(args) -> int:
    from whipple.design.studies import sidewind_report

    outputs = _outputs(args)
    report = sidewind_report(
        load_bike(args.bike),
        parse_speeds(args.speeds),
        args.front_force,
        args.front_point,
        args.rear_force,
        args.rear_point,
    )
    return _emit(args, report, outputs)


def _cmd_misalignment(args) -> int:
    from whipple.design.studies import misalignment_report

    outputs = _outputs(args)
    report = misalignment_report(
        load_bike(args.bike), parse_speeds(args.speeds), offset=args.offset, toe=args.toe
    )
    return _emit(args, report, outputs)


def _cmd_tricycle(args) -> int:
    from whipple.design.studies import tricycle_report

    outputs = _outputs(args)
    report = tricycle_report(
        load_bike(args.bike),
        parse_speeds(args.speeds, allow_negative=True),
        args.steer_history,
        args.speed,
        args.duration,
        args.samples,
    )
    return _emit(args, report, outputs)


def _cmd_side_forces(args) -> int:
    from whipple.design.studies import side_forces_report

    outputs = _outputs(args)
    report = side_forces_report(
        load_bike(args.bike),
        parse_speeds(args.speeds),
        args.steer,
        args.speed,
        args.moment,
        args.magnitude,
        args.duration,
    )
    return _emit(args, report, outputs)


def _cmd_lean_steer(args) -> int:
    from whipple.design.studies import lean_steer_report, skateboard_from_text

    outputs = _outputs(args)
    if args.skateboard:
        bike, name = skateboard_from_text(args.skateboard), f"skateboard {args.skateboard}"
    else:
        bike, name = load_bike(args.bike), None
    report = lean_steer_report(bike, parse_speeds(args.speeds), args.gain, name=name)
    return _emit(args, report, outputs)


def _cmd_appendix_c(args: argparse.Namespace) -> int:
    from whipple.design.appendix_c import appendix_c_report

    outputs = _outputs(args)
    report = appendix_c_report(load_bike(args.bike), parse_speeds(args.speeds))
    return _emit(args, report, outputs)


# ------------------------------------------------------------------------ parsers


def _common(p, *, speeds: str | None = None, plot: bool = True, bike: bool = True) -> None:
    if bike:
        add_bike_argument(p)
    if speeds is not None:
        p.add_argument("--speeds", default=speeds, help="speeds in m/s: 1,2,3 or start:stop:count")
    p.add_argument("--json", action="store_true", help="print one JSON object, not the table")
    p.add_argument("--out", help="also write the JSON object to this .json file")
    if plot:
        p.add_argument("--plot", help="figure: .png, .svg or .pdf")


def _response_options(p, csv_help: str, duration: float = 30.0) -> None:
    p.add_argument("--speed", type=speed_value, default=5.0, help="forward speed (m/s)")
    p.add_argument(
        "--moment",
        choices=("steer", "lean"),
        default="steer",
        help="constant steer moment M_psi or lean moment M_chi",
    )
    p.add_argument(
        "--magnitude",
        type=_finite_float,
        default=0.1,
        help="moment in N m (M_psi > 0 turns the handlebar left, M_chi > 0 tips right); "
        "the default keeps the benchmark within small angles (0.11 rad of lean at 5 m/s)",
    )
    p.add_argument("--duration", type=_positive_float, default=duration, help="time integrated (s)")
    p.add_argument("--csv", help=csv_help)


def add_study_parsers(sub) -> None:
    """Register the Section V / Appendix B study subcommands on ``design``'s subparsers."""
    p = sub.add_parser("steady", help="steady turning against speed (section V)")
    _common(p, speeds="0:10:21")
    p.set_defaults(func=_cmd_steady)

    p = sub.add_parser("response", help="response from rest to a steer/lean moment history")
    _common(p)
    _response_options(p, "history as CSV (.csv, or - for standard output)")
    add_input_options(p, torque_name="the moment (--magnitude)", table_sign="M_psi or M_chi")
    p.set_defaults(func=_cmd_response)

    p = sub.add_parser("sidewind", help="side forces and the 'fixed lines' (section V, Fig. 4)")
    _common(p, speeds="3:8:6")
    p.add_argument("--front-force", type=_finite_float, default=1.0, help="N, + to the right")
    p.add_argument("--front-point", type=_point, help="y,z (m) from P_r; default front mass centre")
    p.add_argument("--rear-force", type=_finite_float, default=4.0, help="N, + to the right")
    p.add_argument("--rear-point", type=_point, help="y,z (m) from P_r; default rear mass centre")
    p.set_defaults(func=_cmd_sidewind)

    p = sub.add_parser("misalignment", help="offset or toed front wheel (section V)")
    _common(p, speeds="3:8:6", plot=False)
    p.add_argument(
        "--offset", type=_finite_float, default=0.001, help="front contact to the right (m)"
    )
    p.add_argument(
        "--toe", type=_finite_float, default=0.0, help="front wheel toe to the left (rad)"
    )
    p.set_defaults(func=_cmd_misalignment)

    p = sub.add_parser("tricycle", help="steer equation with chi = 0, forward and backward")
    _common(p, speeds="-8:8:17")
    p.add_argument(
        "--steer-history",
        default="ramp:0.1,1",
        help="ramp:A,T (minimum-jerk ramp to A rad in T s), sine:A,F (A rad at F Hz) or a CSV "
        "file of t (s), psi (rad)",
    )
    p.add_argument(
        "--speed", type=_finite_float, default=3.0, help="speed of the history (m/s, < 0 back)"
    )
    p.add_argument(
        "--duration", type=_positive_float, default=3.0, help="built-in history length (s)"
    )
    p.add_argument("--samples", type=int, default=601, help="built-in history samples")
    p.add_argument("--csv", help="moments along the history (.csv, or -)")
    p.set_defaults(func=_cmd_tricycle)

    p = sub.add_parser("side-forces", help="wheel side forces: steady turn and transient")
    _common(p, speeds="1:10:10")
    p.add_argument("--steer", type=_finite_float, default=0.01, help="steady-turn psi (rad)")
    _response_options(p, "transient history as CSV (.csv, or -)", duration=5.0)
    p.set_defaults(func=_cmd_side_forces)

    p = sub.add_parser(
        "appendix-c",
        help="high-speed approximate roots, e0 sign, K_psichi = 0 and det K designs "
        "(Appendix C, section V)",
    )
    _common(p, speeds="5,10,20,50", plot=False)
    p.set_defaults(func=_cmd_appendix_c)

    p = sub.add_parser("lean-steer", help="steer law psi = -k0 chi: stable speeds and gains")
    who = p.add_mutually_exclusive_group(required=True)
    add_bike_argument(who, required=False)
    who.add_argument(
        "--skateboard",
        help="MASS,HEIGHT,SPACING[,AHEAD[,ROLL_GYR[,YAW_GYR]]] (kg, m): a skateboard about "
        "P_r^im (Appendix B)",
    )
    _common(p, speeds="0.5:10:20", bike=False)
    p.add_argument("--gain", type=_finite_float, required=True, help="k0 (rad steer / rad lean)")
    p.set_defaults(func=_cmd_lean_steer)
