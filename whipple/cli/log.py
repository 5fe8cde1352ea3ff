"""``whipple log info FILE`` and ``whipple log recover IN OUT``: rollout logs (MCAP).

``info`` prints what a log written by ``whipple simulate`` or ``whipple compare`` holds
(bicycle, profile, speed, versions, records, result) and whether it is whole. Its exit
status says the same: 0 complete; 4 INTERRUPTED (verified, but the run stopped early:
Ctrl-C, SIGTERM, a breakdown); 5 INCOMPLETE (the file ends early: its writer was killed
or the disk filled); 6 CORRUPT (a checksum or the structure does not verify); 2 bad
input (no such file). ``recover`` rewrites such a log as a complete, indexed MCAP file for
viewers that need the index (Foxglove). Wraps :func:`whipple.sim.mcaplog.describe_log` and
:func:`whipple.sim.mcaplog.recover`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from whipple.cli.common import check_out
from whipple.errors import InputError

__all__ = ["INFO_EXIT", "add_log_parser", "run_info", "run_recover"]

#: Exit status of ``whipple log info`` for each state of a log
#: (:data:`whipple.sim.mcaplog.LOG_STATES`).
INFO_EXIT: dict[str, int] = {"complete": 0, "interrupted": 4, "incomplete": 5, "corrupt": 6}


def _existing(path: str, option: str) -> Path:
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{option}: {path!r} is a directory; give an .mcap file")
    if not p.is_file():
        raise InputError(f"{option}: no such file {path!r}")
    return p


def run_info(args: argparse.Namespace) -> int:
    """Print what a log holds (:func:`whipple.sim.mcaplog.inspect_log`).

    Returns
    -------
    int
        :data:`INFO_EXIT` of its state: 0 complete, 4 interrupted, 5 incomplete,
        6 corrupt.
    """
    from whipple.sim.mcaplog import inspect_log

    path = _existing(args.file, "FILE")
    try:
        state, lines = inspect_log(path)
    except OSError as exc:
        raise InputError(f"FILE: cannot read {args.file!r} ({exc.strerror or exc})") from None
    print("\n".join(lines))
    return INFO_EXIT[state]


def run_recover(args: argparse.Namespace) -> int:
    """Rewrite a (killed) log as a complete, indexed file."""
    from whipple.sim.mcaplog import recover

    src = _existing(args.src, "IN")
    dst = check_out(args.dst, suffixes=(".mcap",), option="OUT")
    if dst is not None and dst.resolve() == src.resolve():
        raise InputError("OUT: must differ from IN")
    log = recover(src, dst)
    t_end = f"{log.t[-1]:g}" if log.t.size else "0"
    print(f"recovered {log.t.size} records (t = 0 to {t_end} s) -> {dst}")
    return 0


def add_log_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``whipple log info|recover``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers(...)``; its ``parser_class`` is reused.

    Returns
    -------
    argparse.ArgumentParser
        The ``log`` parser.
    """
    p = subparsers.add_parser(
        "log", help="inspect or recover a rollout log (.mcap)", description=__doc__.split("\n")[0]
    )
    sub = p.add_subparsers(dest="log_command", required=True, parser_class=type(p))
    q = sub.add_parser(
        "info",
        help="print what a log holds; exit 0 complete, 4 interrupted, 5 incomplete, 6 corrupt",
        description="Print what a log holds and whether it is whole. Exit status: 0 "
        "complete; 4 INTERRUPTED (verified, the run stopped early); 5 INCOMPLETE (the file "
        "ends early: writer killed, disk full); 6 CORRUPT (does not verify); 2 bad input.",
    )
    q.add_argument("file", metavar="FILE", help="log written by simulate or compare (.mcap)")
    q.set_defaults(func=run_info)
    q = sub.add_parser("recover", help="rewrite a killed log as a complete, indexed file")
    q.add_argument("src", metavar="IN", help="log, complete or cut short (.mcap)")
    q.add_argument("dst", metavar="OUT", help="new file (.mcap)")
    q.set_defaults(func=run_recover)
    return p
