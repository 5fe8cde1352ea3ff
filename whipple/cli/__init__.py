"""The ``whipple`` command.

Subcommands::

    whipple stability --bike NAME|FILE [--json]
    whipple eig --bike NAME|FILE --speeds SPEC [--json]
    whipple plot eig --bike NAME|FILE --out FILE.png [--speeds SPEC]
    whipple simulate ...   (see ``whipple simulate --help``)

Exit status: 0 success; 1 a check failed (``compare``: an eigenvalue outside the
tolerance); 2 bad input, with one line on standard error that names the parameter or
option and the problem; 3 a failure while running (e.g. an unstable simulation), one
line; 130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
from collections.abc import Sequence

import numpy as np

from whipple.cli.figures import save_figure

__all__ = ["main", "parse_speeds", "build_parser"]

#: Exit status for a failure while running, distinct from a failed check (1) and bad
#: input (2).
EXIT_FAILURE = 3
_MAX_SPEEDS = 1_000_000
#: Largest |speed| (m/s) the commands accept; beyond it the quartic's coefficients (v^4)
#: leave the range where the eigenvalues are accurate.
_MAX_SPEED = 1e6
# Subcommand modules that could not be imported, and why (shown on invalid choice).
_MISSING: dict[str, str] = {}


class _Parser(argparse.ArgumentParser):
    """Argument parser whose errors are one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(message)


class _UsageError(Exception):
    pass


def parse_speeds(spec: str) -> np.ndarray:
    """Parse a speed list: ``"1,2.5,4"`` or ``"start:stop:count"`` (m/s).

    Raises
    ------
    ValueError
        ``speeds: ...`` naming the problem.
    """
    text = spec.strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            start, stop = float(parts[0]), float(parts[1])
            count = int(parts[2])
            if count < 1 or count > _MAX_SPEEDS:
                raise ValueError(f"speeds: count must be between 1 and {_MAX_SPEEDS}, got {count}")
            values = np.linspace(start, stop, count)
        else:
            values = np.array([float(x) for x in text.split(",")])
    except ValueError as exc:
        if str(exc).startswith("speeds:"):
            raise
        raise ValueError(
            f"speeds: expected a comma list like 1,2,3 or start:stop:count, got {spec!r}"
        ) from None
    if values.size == 0 or not np.all(np.isfinite(values)):
        raise ValueError(f"speeds: all speeds must be finite numbers, got {spec!r}")
    if np.max(np.abs(values)) > _MAX_SPEED:
        raise ValueError(
            f"speeds: |v| must be at most {_MAX_SPEED:g} m/s, got {np.max(np.abs(values)):g}"
        )
    return values


def _load(spec: str):
    from whipple.linear.parameters import load

    return load(spec)


def _fmt(x: float | None) -> str:
    return "none" if x is None else f"{x:.6f} m/s"


def _cmd_stability(args: argparse.Namespace) -> int:
    from whipple.linear.stability import summary

    p = _load(args.bike)
    s = summary(p)
    if args.json:
        out = {"bike": p.name, "source": p.source, **s.as_dict()}
        print(json.dumps(out, allow_nan=False))
        return 0
    print(f"bicycle: {p.name}  ({p.source})")
    if not s.stable_ranges:
        print("self-stable range: none (not self-stable at any forward speed)")
    for (lo, hi), (lt, ht) in zip(s.stable_ranges, s.limiting_tests, strict=True):
        upper = "no upper end" if hi is None else f"{hi:.6f} m/s (limited by {ht} = 0)"
        print(f"self-stable range: {lo:.6f} m/s (limited by {lt} = 0) to {upper}")
    print(f"weave speed (RH = 0):   {_fmt(s.weave_speed)}")
    print(f"capsize speed (E = 0):  {_fmt(s.capsize_speed)}")
    print(f"bifurcation speed:      {_fmt(s.bifurcation_speed)}")
    coeffs = ", ".join(f"{k} = {v:.6g}" for k, v in s.coefficients.items())
    print(f"coefficients: {coeffs}")
    return 0


def _cmd_eig(args: argparse.Namespace) -> int:
    from whipple.linear.eigen import MODE_NAMES, eigenvalues

    p = _load(args.bike)
    speeds = parse_speeds(args.speeds)
    lam = eigenvalues(p, speeds)
    if args.json:
        out = {
            "bike": p.name,
            "modes": list(MODE_NAMES),
            "speeds": speeds.tolist(),
            "eigenvalues": np.stack([lam.real, lam.imag], axis=-1).tolist(),
        }
        print(json.dumps(out, allow_nan=False))
        return 0
    print(f"bicycle: {p.name}; eigenvalues in 1/s")
    print(f"{'v (m/s)':>9}  {'weave':>26}  {'capsize':>12}  {'castor':>12}")
    for v, row in zip(speeds, lam, strict=True):
        weave = f"{row[0].real:.6f} {'+-' if row[0].imag else '  '} {abs(row[0].imag):.6f}j"
        if row[0].imag == 0:
            weave = f"{row[0].real:.6f}, {row[1].real:.6f}"
        cap = f"{row[2].real:12.6f}" if row[2].imag == 0 else f"{row[2]:.4f}"
        cas = f"{row[3].real:12.6f}" if row[3].imag == 0 else f"{row[3]:.4f}"
        print(f"{v:9.4f}  {weave:>26}  {cap:>12}  {cas:>12}")
    return 0


def _cmd_plot_eig(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from whipple.linear.eigen import eigenvalues
    from whipple.linear.plotting import plot_eigenvalues
    from whipple.linear.stability import summary

    p = _load(args.bike)
    speeds = parse_speeds(args.speeds)
    if np.unique(speeds).size < 2:
        raise ValueError(f"speeds: a plot needs at least two different speeds, got {args.speeds!r}")
    if not args.out.lower().endswith(".png"):
        raise ValueError(f"out: must be a .png file, got {args.out!r}")
    fig, ax = plt.subplots(figsize=(8, 5), dpi=120)
    plot_eigenvalues(
        ax, speeds, eigenvalues(p, speeds), summary(p), title=f"Eigenvalues of the {p.name} bicycle"
    )
    fig.tight_layout()
    save_figure(fig, args.out, "out")
    print(args.out)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``whipple`` command."""
    parser = _Parser(prog="whipple", description="Whipple bicycle validation rig")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def bike(p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--bike",
            required=True,
            help="built-in name (benchmark, assignment) or a .toml / .txt file",
        )

    p = sub.add_parser("stability", help="self-stable speed range and critical speeds")
    bike(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_stability)

    p = sub.add_parser("eig", help="eigenvalues at given speeds")
    bike(p)
    p.add_argument("--speeds", required=True, help="comma list or start:stop:count (m/s)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_eig)

    p = sub.add_parser("plot", help="figures")
    psub = p.add_subparsers(dest="figure", required=True, parser_class=_Parser)
    q = psub.add_parser("eig", help="eigenvalues against speed (assignment figure b)")
    bike(q)
    q.add_argument("--out", required=True, help="output PNG file")
    q.add_argument("--speeds", default="0:10:1001", help="speeds (default 0:10:1001)")
    q.set_defaults(func=_cmd_plot_eig)

    from whipple.cli.design import add_design_parser

    add_design_parser(sub)
    # The MuJoCo layers: importing mujoco can fail (not installed, or a MUJOCO_GL it
    # cannot load); the linear commands must keep working, and the MuJoCo commands say
    # why they are missing.
    for module, adder in (
        ("whipple.cli.simulate", "add_simulate_parser"),
        ("whipple.cli.render", "add_render_parser"),
        ("whipple.cli.compare", "add_compare_parser"),
    ):
        try:
            getattr(importlib.import_module(module), adder)(sub)
        except Exception as exc:
            _MISSING[module] = f"{type(exc).__name__}: {exc}".splitlines()[0]
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return int(args.func(args) or 0)
    except _UsageError as exc:
        why = "; ".join(f"{m} unavailable ({e})" for m, e in _MISSING.items())
        print(
            f"whipple: {exc}" + (f" [{why}]" if why and "invalid choice" in str(exc) else ""),
            file=sys.stderr,
        )
        return 2
    except ValueError as exc:  # ParameterError and option errors
        print(f"whipple: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("whipple: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a failure while running (e.g. an unstable simulation)
        if os.environ.get("WHIPPLE_DEBUG"):
            raise
        first = (str(exc).strip().splitlines() or [""])[0]
        print(
            f"whipple: {type(exc).__name__}: {first} (WHIPPLE_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        return EXIT_FAILURE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
