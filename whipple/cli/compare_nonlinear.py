"""The nonlinear options of ``whipple compare``: ``--reference exact``, ``--kicks``,
``--trajectory-tolerance``, ``--engine`` and ``--log FILE`` (logs from any simulator).

:func:`add_nonlinear_arguments` adds the options to the ``compare`` parser;
:func:`run_logs` runs a comparison of ``--log`` files (no rollouts of the rig's own), and
:func:`run_reference` the nonlinear study after the eigenvalue comparison. Bad input
(including a bad log: :class:`whipple.compare.foreign.LogError`) raises ``ValueError``
naming the option or column: exit 2.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from whipple.errors import InputError

__all__ = [
    "add_nonlinear_arguments",
    "check_logs",
    "check_reference",
    "parse_kicks",
    "run_logs",
    "run_reference",
]


def add_nonlinear_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``--engine``, ``--reference``, ``--kicks``, ``--trajectory-tolerance``, ``--log``
    and ``--speed`` to the ``compare`` parser."""
    from whipple.compare.defaults import DEFAULT_KICKS, DEFAULT_TRAJECTORY_TOLERANCE

    g = p.add_argument_group("nonlinear comparison and logs from elsewhere")
    g.add_argument(
        "--engine",
        default="mujoco",
        help="what is rolled out for the eigenvalue comparison (default mujoco): any engine "
        "of 'whipple engines' (mujoco, exact, mjx, mjwarp; an engine not installed names "
        "its extra)",
    )
    g.add_argument(
        "--reference",
        choices=("exact",),
        default=None,
        help="add MuJoCo against the exact nonlinear model: trajectories per speed and kick, "
        "error split, IFToMM M1-M3, a steady turn",
    )
    g.add_argument(
        "--kicks",
        default=",".join(f"{k:g}" for k in DEFAULT_KICKS),
        help="roll-rate kicks of the nonlinear comparison (rad/s, comma list), default "
        + ",".join(f"{k:g}" for k in DEFAULT_KICKS),
    )
    g.add_argument(
        "--trajectory-tolerance",
        type=float,
        default=DEFAULT_TRAJECTORY_TOLERANCE,
        help="largest roll or steer error relative to the motion's peak that passes, "
        f"default {DEFAULT_TRAJECTORY_TOLERANCE:g}",
    )
    g.add_argument(
        "--log",
        action="append",
        default=None,
        metavar="FILE",
        help="compare a rollout from elsewhere: MCAP with /sim/state or CSV with t, roll, "
        "steer[, speed, roll_rate, steer_rate, yaw, x, y] (SI, rad, Meijaard signs); "
        "repeatable; replaces --speeds",
    )
    g.add_argument(
        "--speed",
        type=float,
        default=None,
        help="initial speed (m/s) of --log files without a speed column",
    )


def parse_kicks(text: str) -> list[float]:
    """``--kicks``: a comma list of positive roll rates (rad/s)."""
    try:
        kicks = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise InputError(f"kicks: need a comma list of numbers (rad/s), got {text!r}") from None
    if not kicks or not all(math.isfinite(k) and k > 0 for k in kicks):
        raise InputError(f"kicks: must be positive roll rates (rad/s), got {text!r}")
    return kicks


def _tolerance(args) -> float:
    tt = args.trajectory_tolerance
    if not (math.isfinite(tt) and tt > 0):
        raise InputError(f"trajectory-tolerance: must be positive, got {tt!r}")
    return tt


def check_logs(args: argparse.Namespace) -> list:
    """Read and check every ``--log`` file (and ``--speed``, ``--trajectory-tolerance``).

    Called before ``--out`` is created or touched.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``compare`` options.

    Returns
    -------
    list of ForeignLog
        The logs, in the order given.

    Raises
    ------
    InputError
        A bad option or log (:class:`~whipple.compare.foreign.LogError`, naming the
        column).
    """
    from whipple.compare.foreign import read_foreign

    _tolerance(args)
    if args.speed is not None and not (math.isfinite(args.speed) and args.speed > 0):
        raise InputError(f"speed: must be positive (m/s), got {args.speed!r}")
    return [read_foreign(path, args.speed) for path in args.log]


def check_reference(args: argparse.Namespace) -> None:
    """Check the options of ``--reference exact`` (``--kicks``, ``--trajectory-tolerance``).

    Called before ``--out`` is created or touched.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``compare`` options.

    Raises
    ------
    InputError
        Naming the option.
    """
    _tolerance(args)
    parse_kicks(args.kicks)


def run_logs(args: argparse.Namespace, p, out: Path, logs: list | None = None) -> int:
    """Compare every ``--log`` file; write ``report.md``/``report.json``; exit status.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``compare`` options.
    p : ParameterSet
        The bicycle.
    out : Path
        The output folder (exists).
    logs : list of ForeignLog, optional
        What :func:`check_logs` returned (read here when not given).

    Raises
    ------
    ValueError
        A bad log (:class:`~whipple.compare.foreign.LogError`, naming the column).
    """
    from whipple.compare.foreign import compare_log
    from whipple.compare.modal import FitSettings
    from whipple.compare.nonlinear_report import add_to_report
    from whipple.compare.pipeline import clear_report

    if logs is None:
        logs = check_logs(args)  # all checked first
    ttol = _tolerance(args)
    settings = FitSettings(amplitude_limit=args.amplitude_limit)
    results = [
        compare_log(
            p,
            log,
            settings=settings,
            tolerance=args.tolerance,
            rtol=args.rtol,
            trajectory_tolerance=ttol,
        )
        for log in logs
    ]
    clear_report(out)
    (out / "report.md").write_text(
        f"# whipple-rig comparison of logs: {p.name}\n\n"
        f"Bicycle: {p.name} ({p.source}). Eigenvalue gate ±({args.tolerance:g} + "
        f"{args.rtol:g}·|λ|) 1/s, trajectory gate {ttol:g}.\n"
    )
    (out / "report.json").write_text('{"bike": ' + _json_str(p.name) + "}")
    add_to_report(out, None, results)
    n_ok = sum(c.passed for c in results)
    verdict = "PASS" if n_ok == len(results) else "FAIL"
    print(f"{verdict}: {n_ok}/{len(results)} logs; report in {out / 'report.md'}")
    from whipple.compare.pipeline import within

    for c in results:
        if not c.passed:
            why = [c.fit.refused] if c.fit.refused else []
            for m in c.fit.modes:
                if m.error is not None and not within(m, args.tolerance, args.rtol):
                    why.append(f"{m.name} error {m.error.real:+.2e}, {m.error.imag:+.2e}i 1/s")
                elif m.name == "weave" and m.error is None and not c.fit.refused:
                    why.append(f"weave: {m.reason}")
            if c.trajectory.worst > ttol:
                why.append(f"roll/steer error vs exact {c.trajectory.worst:.2e} of peak")
            print(f"  {c.log.path}: {'; '.join(why)}", file=sys.stderr)
    return 0 if n_ok == len(results) else 1


def _json_str(s: str) -> str:
    import json

    return json.dumps(s)


def run_reference(args: argparse.Namespace, p, speeds, out: Path):
    """The nonlinear study (``--reference exact``) at ``speeds``; returns it.

    The MuJoCo profile is ``--profile``; kicks ``--kicks``; gate ``--tolerance``,
    ``--rtol`` and ``--trajectory-tolerance``.
    """
    from whipple.compare.nonlinear import run_nonlinear_study

    ttol = _tolerance(args)
    kicks = parse_kicks(args.kicks)
    return run_nonlinear_study(
        p,
        speeds,
        out,
        profile=args.profile,
        kicks=kicks,
        tolerance=args.tolerance,
        rtol=args.rtol,
        trajectory_tolerance=ttol,
        jobs=args.jobs,
        progress=not args.quiet,
        engine=args.engine,
    )
