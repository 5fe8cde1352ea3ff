"""``whipple compare``: MuJoCo rollouts against linear theory, as a report CI can gate on.

With ``--reference exact`` also MuJoCo against the exact nonlinear model; with ``--log``
rollouts from elsewhere (:mod:`whipple.cli.compare_nonlinear`).

Exit status: 0 when every compared eigenvalue (and trajectory) is within the tolerance, 1
when any is not (or a fit that must exist was refused), 2 for bad input (also a bad
``--log``, naming the column), 3 for a failure while running.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from whipple.errors import InputError

__all__ = ["add_compare_parser", "run_compare"]


def _complex_text(z: complex) -> str:
    """``-8.28e-03`` for a real number, ``-8.28e-03 +1.20e-03i`` for a complex one."""
    return f"{z.real:+.2e}" + (f" {z.imag:+.2e}i" if z.imag else "")


def add_compare_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``compare`` subcommand."""
    from whipple.cli.common import add_bike_argument
    from whipple.compare.defaults import DEFAULT_AMPLITUDE_LIMIT, DEFAULT_RTOL, DEFAULT_TOLERANCE

    p = subparsers.add_parser(
        "compare", help="fit eigenvalues from MuJoCo rollouts and compare with linear theory"
    )
    add_bike_argument(p)
    p.add_argument(
        "--speeds", default=None, help="comma list or start:stop:count (m/s); not with --log"
    )
    p.add_argument("--out", required=True, help="output directory (resumable)")
    p.add_argument(
        "--tolerance",
        type=float,
        default=DEFAULT_TOLERANCE,
        help=f"pass/fail tolerance on Re and Im (1/s), default {DEFAULT_TOLERANCE:g}",
    )
    p.add_argument(
        "--rtol",
        type=float,
        default=DEFAULT_RTOL,
        help=f"relative tolerance, times |lambda|, default {DEFAULT_RTOL:g}",
    )
    from whipple.models.profiles import PROFILES  # light: no numerics

    p.add_argument("--profile", default="accurate", metavar="PROFILE",
                   help=f"MuJoCo simulation profile: {', '.join(sorted(PROFILES))}")  # fmt: skip
    p.add_argument("--duration", type=float, default=8.0, help="simulated seconds per speed")
    p.add_argument(
        "--amplitude-limit",
        type=float,
        default=DEFAULT_AMPLITUDE_LIMIT,
        help="largest |roll| or |steer| in the fit window (rad)",
    )
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: CPUs)")
    p.add_argument(
        "--mjcf",
        default=None,
        help="simulate this MJCF file instead of the generated model (gate check)",
    )
    p.add_argument(
        "--convergence",
        type=float,
        default=None,
        metavar="SPEED",
        help="also run the amplitude and contact-time-constant study at SPEED",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    from whipple.cli.compare_nonlinear import add_nonlinear_arguments

    add_nonlinear_arguments(p)
    p.set_defaults(func=run_compare)
    return p


def run_compare(args: argparse.Namespace) -> int:
    """Run the comparison and write the report; return the exit status."""
    from whipple.cli import parse_speeds
    from whipple.cli.common import check_out, load_bike

    out = check_out(args.out, kind="dir")
    from whipple.compare.modal import FitSettings
    from whipple.compare.pipeline import run_comparison
    from whipple.compare.report import write_report
    from whipple.models.profiles import get_profile

    p = load_bike(args.bike)
    if args.log is not None and args.speeds is not None:
        raise InputError("--log: cannot be combined with --speeds (a log brings its own speed)")
    if args.log is None and args.speeds is None:
        raise InputError("--speeds: required (or --log FILE to compare logs from elsewhere)")
    speeds = parse_speeds(args.speeds) if args.log is None else None
    get_profile(args.profile)  # validates the name
    if args.engine == "exact" and args.mjcf is not None:
        raise InputError("--mjcf: only with --engine mujoco")
    from whipple.sim.engines import engine_class

    engine_class(args.engine)  # unknown or not installed: one line, exit 2
    if not args.amplitude_limit > 0:
        raise InputError(f"amplitude-limit: must be positive, got {args.amplitude_limit!r}")
    if args.jobs is not None and args.jobs < 1:
        raise InputError(f"jobs: must be at least 1, got {args.jobs!r}")
    mjcf = None
    if args.mjcf is not None:
        try:
            mjcf = Path(args.mjcf).read_text()
        except OSError as exc:
            raise InputError(f"mjcf: cannot read {args.mjcf!r} ({exc.strerror})") from None
    if args.convergence is not None and not args.convergence > 0:
        raise InputError(f"convergence: speed must be positive, got {args.convergence!r}")
    settings = FitSettings(amplitude_limit=args.amplitude_limit)
    # Every input is checked before --out is created or touched: a refused run leaves no
    # folder, no lock file and the previous report as it was.
    logs = None
    if args.log is not None:
        from whipple.cli.compare_nonlinear import check_logs

        logs = check_logs(args)
    else:
        from whipple.compare.pipeline import check_comparison

        check_comparison(
            p, speeds, profile=args.profile, tolerance=args.tolerance, rtol=args.rtol,
            duration=args.duration, mjcf=mjcf, engine=args.engine,
        )  # fmt: skip
        if args.reference == "exact":
            from whipple.cli.compare_nonlinear import check_reference

            check_reference(args)
    created = not out.exists()
    try:
        out.mkdir(exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out: cannot create {args.out!r} ({exc.strerror})") from None
    from whipple.sim.outlock import lock_output
    from whipple.sim.signals import terminate_as_interrupt

    # One writer per output directory; SIGTERM closes logs and stops workers like Ctrl-C.
    if args.log is not None:
        from whipple.cli.compare_nonlinear import run_logs

        try:
            with lock_output(out), terminate_as_interrupt():
                return run_logs(args, p, out, logs)
        except InputError:  # found only by the fit (a steer sign flipped): nothing written
            if created and not any(out.iterdir()):
                out.rmdir()
            raise
    nonlinear = None
    with lock_output(out), terminate_as_interrupt():
        comp = run_comparison(
            p,
            speeds,
            out,
            profile=args.profile,
            tolerance=args.tolerance,
            rtol=args.rtol,
            duration=args.duration,
            settings=settings,
            jobs=args.jobs,
            progress=not args.quiet,
            mjcf=mjcf,
            engine=args.engine,
        )
        study = None
        if args.convergence is not None:
            from whipple.compare.convergence import convergence_study

            study = convergence_study(p, args.convergence, jobs=args.jobs, progress=not args.quiet)
        write_report(comp, out, study)
        if args.reference == "exact":
            from whipple.cli.compare_nonlinear import run_reference
            from whipple.compare.nonlinear_report import add_to_report

            nonlinear = run_reference(args, p, speeds, out)
            add_to_report(out, nonlinear)
    from whipple.models.profiles import VERDICT_PROFILE

    n_ok = sum(s.passed for s in comp.speeds)
    verdict = "PASS" if comp.passed else "FAIL"
    print(
        f"{verdict}: {n_ok}/{len(comp.speeds)} speeds within {args.tolerance:g} + "
        f"{args.rtol:g} |lambda| 1/s; "
        f"report in {Path(args.out) / 'report.md'} ({comp.wall_time:.1f} s)"
    )
    if not comp.passed and args.profile != VERDICT_PROFILE:
        print(
            f"  (profile {args.profile}: the default tolerances are set for the "
            f"{VERDICT_PROFILE} profile's errors; give --profile {VERDICT_PROFILE} for a verdict)",
            file=sys.stderr,
        )
    if not comp.passed:
        for s in comp.speeds:
            if not s.passed:
                print(
                    f"  v = {s.speed:g} m/s: "
                    + (
                        s.refused
                        or "; ".join(
                            f"{m.name} error {_complex_text(m.error)} 1/s"
                            if m.error is not None
                            else f"{m.name}: {m.reason}"
                            for m in s.modes
                            if (m.error is None and m.name == "weave")
                            or (
                                m.error is not None
                                and max(abs(m.error.real), abs(m.error.imag)) > args.tolerance
                            )
                        )
                    ),
                    file=sys.stderr,
                )
    if nonlinear is not None:
        n_tr = sum(c.passed for c in nonlinear.cases)
        print(
            f"{'PASS' if nonlinear.passed else 'FAIL'}: {n_tr}/{len(nonlinear.cases)} "
            f"trajectories within {nonlinear.trajectory_tolerance:g} of the exact model "
            f"(roll, steer relative to peak; {nonlinear.wall_time:.1f} s)"
        )
        for c in nonlinear.cases:
            if not c.passed:
                print(
                    f"  {c.label}: roll error {c.trajectory.errors['roll']:.2e}, steer error "
                    f"{c.trajectory.errors['steer']:.2e} of peak",
                    file=sys.stderr,
                )
        if not nonlinear.passed:
            return 1
    return 0 if comp.passed else 1
