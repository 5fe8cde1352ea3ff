"""``whipple design sensitivity`` and ``whipple design optimise``: iterating a design.

Papadopoulos (1987), section IV, program (c): sensitivity of the stable speed range to
each input value, and iteration to a more stable design.
"""

from __future__ import annotations

import argparse
import math
import sys

from whipple.cli.common import check_figure_out, check_out, write_text
from whipple.cli.figures import save_figure

__all__ = ["add_iterate_parsers"]


def _info_stream(out):
    """Where the readable lines go: standard error when the output itself is on stdout."""
    return sys.stderr if out is None else sys.stdout


def _load_bike(spec: str):
    from whipple.linear.parameters import load

    return load(spec)


def _cmd_sensitivity(args: argparse.Namespace) -> int:
    from whipple.linear.sensitivity import sensitivity, to_csv

    out = check_out(args.out, suffixes=(".csv",), stream_ok=True) if args.out else False
    plot = check_figure_out(args.plot, "--plot") if args.plot else None
    p = _load_bike(args.bike)
    ends, rows = sensitivity(p)
    if not math.isfinite(ends.low):
        raise ValueError(f"bike: {p.name} is nowhere self-stable; no range to differentiate")
    info = sys.stderr if out is None else sys.stdout
    print(
        f"bicycle: {p.label()}; stable {ends.low:.6f} ({ends.low_test}) to "
        f"{ends.high:.6f} m/s ({ends.high_test})",
        file=info,
    )
    print(
        f"{'param':>7} {'unit':>7} {'value':>10} {'dlow/dp':>12} {'dhigh/dp':>12} {'fd ok':>6}",
        file=info,
    )
    for r in rows:
        ok = all(
            (not math.isfinite(a)) or abs(a - b) <= 1e-4 * max(abs(a), 1e-3)
            for a, b in ((r.d_low, r.fd_low), (r.d_high, r.fd_high))
        )
        print(
            f"{r.name:>7} {r.unit:>7} {r.value:10.4g} {r.d_low:12.5g} {r.d_high:12.5g} "
            f"{'yes' if ok else 'NO':>6}",
            file=info,
        )
    if out is not False:
        where = write_text(out, to_csv(rows))
        if out is not None:
            print(where, file=info)
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from whipple.linear.design_plotting import plot_sensitivity

        fig, ax = plt.subplots(figsize=(7, 7), dpi=110)
        plot_sensitivity(ax, rows, title=f"Sensitivity of the stable range: {p.name}")
        fig.tight_layout()
        save_figure(fig, plot, "--plot")
        print(plot, file=info)
    return 0


def _cmd_optimise(args: argparse.Namespace) -> int:
    from whipple.linear.design import parameters_to_toml
    from whipple.linear.optimise import optimise

    out = check_out(args.out, suffixes=(".toml",), stream_ok=True)
    p = _load_bike(args.bike)
    res = optimise(p, objective=args.objective, steps=args.steps)
    log = [
        f"optimised by whipple design optimise --objective {args.objective} --steps {args.steps}",
        f"from {p.name}; scipy: {res.message}",
        "step  low(m/s) test  high(m/s) test  objective  " + "  ".join(res.steps[0].values),
    ]
    for s in res.steps:
        vals = "  ".join(f"{v:.6g}" for v in s.values.values())
        log.append(
            f"{s.iteration:4d}  {s.low:.6f} {s.low_test}  {s.high:.6f} {s.high_test}  "
            f"{s.objective:.6f}  {vals}"
        )
    write_text(out, parameters_to_toml(res.best, log))
    info = _info_stream(out)
    for line in log[2:]:
        print(line, file=info)
    if out is not None:
        print(out)
    return 0


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return n


def add_iterate_parsers(sub) -> None:
    """Register ``sensitivity`` and ``optimise`` on the ``design`` subparsers object."""
    p = sub.add_parser("sensitivity", help="d(stable-range ends)/d(parameter) table")
    p.add_argument("--bike", required=True, help="built-in name or benchmark-parameter file")
    p.add_argument("--out", help="CSV table (.csv), or - for standard output")
    p.add_argument("--plot", help="bar chart: .png, .svg or .pdf")
    p.set_defaults(func=_cmd_sensitivity)

    p = sub.add_parser("optimise", help="iterate to a more stable design")
    p.add_argument("--bike", required=True, help="built-in name or benchmark-parameter file")
    p.add_argument(
        "--out", required=True, help="best design .toml (steps as comments), or - for stdout"
    )
    p.add_argument(
        "--objective",
        default="widen",
        choices=("widen", "lower-weave"),
        help="widen the stable range, or lower the weave speed",
    )
    p.add_argument("--steps", type=_positive_int, default=30, help="most iterations")
    p.set_defaults(func=_cmd_optimise)
