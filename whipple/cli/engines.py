"""``whipple engines``: the registered engines, and their leaderboard.

``whipple engines [--json]`` lists every engine, whether it is installed, its version,
the extra that installs it and its default settings. ``whipple engines compare --bike B
--out DIR [--engines a,b] [--fast]`` runs the installed engines on the same cases
(:mod:`whipple.compare.leaderboard`) and writes ``DIR/leaderboard.md``, ``.json`` and two
plots, with one progress line per run on stderr; ``--fast`` is the CI subset, written as
``DIR/leaderboard_fast.*``. ``whipple engines compare --bike benchmark --out docs/engines``
(and ``--fast``; both: ``make engines-report``) regenerate the committed reports.

Exit status: 0 listed, or every engine passed the gate; 1 an engine failed it; 2 bad
input (an unknown engine, or one not installed: the line names the extra).
"""

from __future__ import annotations

import argparse
import json

from whipple.errors import InputError

__all__ = ["add_engines_parser", "run_engines", "run_engines_compare"]


def add_engines_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``engines`` subcommand (and ``engines compare``)."""
    pe = subparsers.add_parser(
        "engines",
        help="list the physics engines (installed or not, version, settings); 'compare' "
        "runs their leaderboard",
    )
    pe.add_argument("--json", action="store_true", help="one JSON document")
    pe.set_defaults(func=run_engines)
    sub = pe.add_subparsers(dest="engines_command")
    pc = sub.add_parser(
        "compare", help="every installed engine against linear theory and the exact model"
    )
    pc.add_argument("--bike", required=True, help="built-in name or parameter file")
    pc.add_argument("--out", required=True, help="output directory")
    pc.add_argument(
        "--engines",
        default=None,
        help="comma list of engines (default: every installed one, exact included as the "
        "fit's floor; without CUDA mjwarp is skipped with the reason unless named)",
    )
    pc.add_argument(
        "--fast",
        action="store_true",
        help="the CI subset: 5 m/s, the two coarsest steps, 5 s runs, a 1 s kick and the fall",
    )
    pc.set_defaults(func=run_engines_compare)
    return pe


def run_engines(args: argparse.Namespace) -> int:
    """List the engines."""
    from whipple.sim.engines import describe_engines

    rows = describe_engines()
    if args.json:
        print(json.dumps({"engines": rows}))
        return 0
    for r in rows:
        state = f"installed {r['version']}" if r["installed"] else f"not installed ({r['install']})"
        settings = ", ".join(f"{k}={v}" for k, v in r["defaults"].items()) or "none"
        print(f"{r['name']:8s} {state}; {r['precision']}; defaults: {settings}")
        print(f"         {r['description']}")
    return 0


def run_engines_compare(args: argparse.Namespace) -> int:
    """Run the leaderboard; exit 0 when every engine passed the gate, else 1."""
    from whipple.cli.common import check_out
    from whipple.compare.leaderboard import FAST, FULL, run_leaderboard
    from whipple.design.loading import load

    out = check_out(args.out, kind="dir")
    p = load(args.bike)
    engines = None
    if args.engines is not None:
        engines = [e.strip() for e in args.engines.split(",") if e.strip()]
        if not engines:
            raise InputError("--engines: give at least one engine name")
    import sys

    def progress(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    board = run_leaderboard(
        p,
        out,
        engines=engines,
        cases=FAST if args.fast else FULL,
        progress=progress,
        stem="leaderboard_fast" if args.fast else "leaderboard",
    )
    for name, e in board.engines.items():
        print(f"engines compare: {name} {e['version']}: {e['verdict']}")
    print(f"engines compare: report -> {out / (board.stem + '.md')} ({board.wall_time:.0f} s)")
    return 0 if board.passed else 1
