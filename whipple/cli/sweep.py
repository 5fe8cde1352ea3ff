"""``whipple sweep``: many (bicycle, speed) cases through MuJoCo, on Dask or a process pool.

Wired into the ``whipple`` command by :mod:`whipple.cli` through :func:`add_sweep_parser`
and :func:`run_sweep_command`. The engine is :mod:`whipple.compare.sweep` on an executor of
:mod:`whipple.sim.executor` (``--scheduler``: Dask, ``processes`` or ``serial``); bad input
raises ``ValueError`` naming the option (exit 2, one line).

Exit status: 0 when every case has a row (rows with ``status = failed`` are results: an
invalid bicycle, a refused fit); 3 when cases were lost (their workers kept dying), which
a rerun of the same command computes; 2 when another run holds ``--out`` (one writer per
folder, as ``compare``); 143 for SIGTERM (``terminated``; the table stays readable and a
rerun resumes it), 130 for Ctrl-C.
"""

from __future__ import annotations

import argparse
import logging
import math
import sys
from pathlib import Path

from whipple.errors import InputError

__all__ = ["add_sweep_parser", "run_sweep_command", "bikes_of"]


def add_sweep_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``sweep`` subcommand on an ``argparse`` subparsers object.

    Returns
    -------
    argparse.ArgumentParser
        The new subparser (its ``func`` default is :func:`run_sweep_command`).
    """
    ps = subparsers.add_parser(
        "sweep",
        help="many (bicycle, speed) cases through MuJoCo (Dask, processes); resumable table",
        description=(
            "Run (bicycle, speed) cases through MuJoCo's finite-difference linearisation, "
            "its critical speeds and/or rollouts with fitted eigenvalues, on a Dask cluster "
            "(--scheduler ADDRESS), a LocalCluster of this machine's cores (the default), "
            "a process pool (--scheduler processes) or serially. Writes OUT/results.csv "
            "(one row per case, appended as results arrive; a rerun computes only what is "
            "missing) and OUT/report.md with plots of MuJoCo's error against the design "
            "parameters."
        ),
    )
    src = ps.add_argument_group("bicycles (one of)")
    src.add_argument(
        "--bikes",
        metavar="DIR",
        help="every .toml and BicycleParameters *Benchmark.txt parameter file in DIR",
    )
    src.add_argument("--bike", metavar="FILE", help="one bicycle (with --samples: its draws)")
    src.add_argument(
        "--samples",
        type=int,
        help="with --bike: this many Monte Carlo draws of its uncertain parameters",
    )
    src.add_argument("--random", type=int, metavar="N", help="N random valid bicycles")
    ps.add_argument("--seed", type=int, default=0, help="seed of --samples and --random")
    ps.add_argument(
        "--speeds", default="5", help="speeds (m/s, > 0): comma list or start:stop:count"
    )
    ps.add_argument(
        "--tasks",
        default="linearise",
        help="comma list of linearise, critical (MuJoCo weave/capsize speeds), rollout",
    )
    from whipple.models.profiles import PROFILES  # light: no numerics

    ps.add_argument(
        "--profile", default="fast", help=f"MuJoCo profile: {', '.join(sorted(PROFILES))}"
    )
    ps.add_argument(
        "--engine",
        default="mujoco",
        help="engine of the rollout task (default mujoco): any engine of 'whipple engines' "
        "in its default settings (linearise and critical take MuJoCo's derivatives)",
    )
    ps.add_argument("--duration", type=float, default=6.0, help="simulated time of a rollout (s)")
    ps.add_argument("--out", required=True, help="output directory (resumable)")
    ps.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="where the cases run: a Dask scheduler address (tcp://host:port) or scheduler "
        "file; 'local' (the default): a Dask LocalCluster on this machine; 'processes': a "
        "process pool on this machine (no Dask); 'serial': in this process",
    )
    ps.add_argument(
        "--workers",
        type=int,
        default=None,
        help="processes of the LocalCluster or of --scheduler processes (default: CPUs)",
    )
    ps.add_argument(
        "--chunk",
        type=int,
        default=None,
        help="cases per task (default: large tasks first, about 2 s of work at most, "
        "shrinking to about 0.1 s at the end)",
    )
    ps.add_argument("--retry-failed", action="store_true", help="also recompute rows that failed")
    ps.add_argument("--title", default=None, help="title of the report")
    ps.add_argument("--no-report", action="store_true", help="write only results.csv")
    ps.add_argument("--quiet", action="store_true", help="no progress on stderr")
    ps.set_defaults(func=run_sweep_command)
    return ps


def bikes_of(args: argparse.Namespace) -> list[tuple[str, object]]:
    """The bicycles of ``--bikes``, ``--bike [--samples]`` or ``--random`` (name, values).

    ``--bikes DIR`` takes every ``.toml`` and BicycleParameters ``*Benchmark.txt`` file in
    DIR (other files, such as a README or a licence, are left alone), sorted by name.

    Raises
    ------
    ValueError
        Naming the option: none or several sources, an empty or missing directory, a bad
        count.
    """
    from whipple.cli.uncertainty import load_uncertain
    from whipple.linear.parameters import PARAMETER_NAMES

    given = [o for o, v in (("--bikes", args.bikes), ("--bike", args.bike),
                            ("--random", args.random)) if v is not None]  # fmt: skip
    if len(given) != 1:
        raise InputError(
            "--bikes: give exactly one of --bikes DIR, --bike FILE [--samples N], --random N"
            + (f" (got {', '.join(given)})" if given else "")
        )
    if args.samples is not None and args.bike is None:
        raise InputError("--samples: only with --bike FILE")
    if args.seed < 0:
        raise InputError(f"--seed: must be >= 0, got {args.seed}")
    if args.bikes is not None:
        folder = Path(args.bikes)
        if not folder.is_dir():
            raise InputError(f"--bikes: {args.bikes!r} is not a directory")
        files = sorted(
            f
            for f in folder.iterdir()
            if f.is_file()
            and (f.suffix.lower() == ".toml" or f.name.lower().endswith("benchmark.txt"))
        )
        if not files:
            raise InputError(
                f"--bikes: no .toml or *Benchmark.txt parameter files in {args.bikes!r}"
            )
        out = []
        for f in files:
            p = load_uncertain(str(f))
            out.append((p.name, p))
        return out
    if args.random is not None:
        from whipple.compare.sweep import random_bicycles

        if args.random < 1:
            raise InputError(f"--random: must be >= 1, got {args.random}")
        return random_bicycles(args.random, seed=args.seed)
    p = load_uncertain(args.bike)
    if args.samples is None:
        return [(p.name, p)]
    if args.samples < 1:
        raise InputError(f"--samples: must be >= 1, got {args.samples}")
    if not any(p.uncertainties.values()):
        raise InputError(f"--samples: {args.bike!r} gives no uncertainties to draw from")
    from whipple.design.uncertainty import draw

    x = draw(p, args.samples, seed=args.seed)
    return [
        (f"{p.name}-draw-{i}", [float(x[k][i]) for k in PARAMETER_NAMES])
        for i in range(args.samples)
    ]


def run_sweep_command(args: argparse.Namespace) -> int:
    """Run the ``sweep`` subcommand.

    Returns
    -------
    int
        0 when every case has a row; 3 when some were lost (rerun to compute them).

    Raises
    ------
    ValueError
        For bad input, naming the option.
    """
    from whipple.cli.common import check_out, parse_speeds
    from whipple.compare.sweep import TASKS, cases_for, run_sweep, write_report
    from whipple.sim.executor import parse_backend

    parse_backend(args.scheduler, "dask")
    out = check_out(args.out, kind="dir")
    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    for t in tasks:
        if t not in TASKS:
            raise InputError(f"--tasks: unknown task {t!r} (choose from {', '.join(TASKS)})")
    if not tasks:
        raise InputError("--tasks: give at least one task")
    speeds = parse_speeds(args.speeds)
    if tasks != ["critical"] and float(speeds.min()) <= 0.0:
        raise InputError(f"--speeds: must be > 0 m/s, got {float(speeds.min()):g}")
    if not (math.isfinite(args.duration) and args.duration > 0):
        raise InputError(f"--duration: must be positive, got {args.duration!r}")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers: must be >= 1, got {args.workers}")
    if args.chunk is not None and args.chunk < 1:
        raise InputError(f"--chunk: must be >= 1, got {args.chunk}")
    from whipple.models.profiles import PROFILES

    if args.profile not in PROFILES:
        raise InputError(
            f"--profile: unknown profile {args.profile!r} "
            f"(choose from {', '.join(sorted(PROFILES))})"
        )
    bikes = bikes_of(args)
    try:
        cases = cases_for(
            bikes, speeds, tasks, profile=args.profile, duration=args.duration, engine=args.engine
        )
    except InputError as exc:
        if str(exc).startswith("engine:"):
            raise InputError(f"--{exc}") from None
        raise
    logging.getLogger("distributed").setLevel(logging.ERROR)
    created = not out.exists()
    try:
        out.mkdir(exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out: cannot create {args.out!r} ({exc.strerror})") from None
    from whipple.sim.outlock import lock_output
    from whipple.sim.signals import terminate_as_interrupt

    # One writer per output directory, as compare; SIGTERM ends like Ctrl-C (exit 143,
    # "terminated"): the table is closed, readable and resumable.
    try:
        with lock_output(out), terminate_as_interrupt():
            summary = run_sweep(
                cases,
                out,
                scheduler=args.scheduler,
                workers=args.workers,
                progress=not args.quiet,
                retry_failed=args.retry_failed,
                chunk=args.chunk,
            )
            report = None
            if not args.no_report:
                report = write_report(out, title=args.title or f"Sweep of {len(bikes)} bicycles")
    except InputError:
        if created:  # refused before any case ran (a --scheduler that cannot be reached)
            _remove_if_empty(out)
        raise
    print(
        f"sweep: {summary.total} cases ({summary.skipped} already done, {summary.computed} "
        f"computed: {summary.failed} failed, {summary.lost} lost) in {summary.wall:.1f} s "
        f"-> {summary.path}" + (f", {report}" if report else "")
    )
    if summary.lost:
        print(
            f"whipple: {summary.lost} cases lost (workers died); rerun the same command",
            file=sys.stderr,
        )
        return 3
    return 0


def _remove_if_empty(out: Path) -> None:
    """Remove a folder this run created if it holds no row (only a table's header).

    Parameters
    ----------
    out : Path
        The sweep's ``--out``.
    """
    from whipple.compare.sweep import results_path

    table = results_path(out)
    names = {p.name for p in out.iterdir()}
    if names <= {table.name} and (not table.exists() or len(table.read_bytes().splitlines()) <= 1):
        table.unlink(missing_ok=True)
        out.rmdir()
