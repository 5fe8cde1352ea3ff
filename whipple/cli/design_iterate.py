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
from whipple.pictures.save import save_figure

__all__ = ["add_iterate_parsers"]

_LEVEL_WORDS = {
    "benchmark": "25 benchmark parameters (Meijaard 2007 Table 1) and g",
    "assemblies17": "17 per-assembly parameters (Papadopoulos 1987) and g",
    "design": "F1 physical design entries",
}


def _fmt(x: float, spec: str = ".5g") -> str:
    """``x`` in ``spec``; ``∞`` for +inf, ``-`` for NaN, and ``0`` never ``-0``."""
    if math.isinf(x) and x > 0:
        return "∞"
    if not math.isfinite(x):
        return "-"
    text = format(x + 0.0, spec)  # + 0.0 turns -0.0 into 0.0
    if text.startswith("-") and float(text) == 0.0:
        text = text[1:]  # a tiny negative number rounded to zero ("-0.000")
    return text


def _test(name: str | None) -> str:
    """A limiting test's name, ``-`` where there is none (no such end)."""
    return name or "-"


def _range_text(low: float, high: float, lt, ht) -> str:
    if not math.isfinite(low):
        return "nowhere stable"
    top = "∞ (no upper limit)" if math.isinf(high) else f"{high:.6f} m/s ({_test(ht)})"
    return f"{low:.6f} m/s ({_test(lt)}) to {top}"


def _range_index(level, number: int | None) -> tuple[int, list]:
    """0-based index of ``--range N`` (1-based; default 1, the lowest) and every range."""
    from whipple.design.sensitivity import all_ranges

    ranges = all_ranges(level.benchmark_values())
    if not ranges:
        raise ValueError(f"--bike: {level.name} is nowhere self-stable; no stable range")
    n = 1 if number is None else number
    if n > len(ranges):
        raise ValueError(
            f"--range: {level.name} has {len(ranges)} stable range(s), got --range {n}"
        )
    return n - 1, ranges


def _ranges_lines(index: int, ranges: list, chosen: bool) -> list[str]:
    """Which stable range is used and the others (text output)."""
    if len(ranges) == 1:
        return []
    how = "chosen by --range" if chosen else "the lowest; --range N chooses another"
    others = "; ".join(
        f"{i + 1}: {_range_text(r.low, r.high, r.low_test, r.high_test)}"
        for i, r in enumerate(ranges)
        if i != index
    )
    return [
        f"range used: {index + 1} of {len(ranges)} stable ranges ({how}); other ranges: {others}"
    ]


def _beyond_warning(ends: list) -> None:
    """``warn_line`` for range ends above ``PHYSICAL_SPEED_LIMIT`` (stability's wording)."""
    from whipple.linear.stability import PHYSICAL_SPEED_LIMIT

    big = sorted(
        {x for e in ends for x in (e.low, e.high) if math.isfinite(x) and x > PHYSICAL_SPEED_LIMIT}
    )
    if big:
        warn_line(
            f"stable range end(s) {', '.join(f'{x:.4g}' for x in big)} m/s lie above the "
            f"physical speed limit of {PHYSICAL_SPEED_LIMIT:g} m/s (no air drag, tyre slip "
            "or frame flexibility in the model): true of the equations only"
        )


def _check_json_out(args: argparse.Namespace) -> None:
    if args.json and args.out == "-":
        raise ValueError("--json: prints to standard output; give --out a file, not '-'")


def _cmd_sensitivity(args: argparse.Namespace) -> int:
    from whipple.design.parameterisation import resolve
    from whipple.design.sensitivity import NOISE_RTOL, negligible, sensitivity_table, to_csv

    _check_json_out(args)
    out = check_out(args.out, suffixes=(".csv",), stream_ok=True) if args.out else False
    plot = check_figure_out(args.plot, "--plot") if args.plot else None
    level = resolve(args.bike, args.level)
    index, _ = _range_index(level, args.range)
    table = sensitivity_table(level, range_index=index)
    e, rows = table.ends, table.rows
    info = sys.stderr if (out is None or args.json) else sys.stdout
    _beyond_warning([e])
    failed = table.fd_failures()
    fd_summary = None
    if failed:
        name, end, err = table.worst_fd()
        fd_summary = (
            f"finite-difference check failed for {len(failed)} of {len(rows)} rows "
            f"(largest relative difference {err:.1e}, d {end}/d {name})"
        )
        if table.beyond_physical_limit:
            fd_summary += (
                "; the ends lie beyond the physical speed limit, where they are roots of "
                "nearly cancelling coefficients and the central differences are rounding noise"
            )
        for end, tests in table.kinks.items():
            fd_summary += (
                f"; at the {end} end the roots of {', '.join(tests)} coincide to 1e-6 (at or "
                "next to a kink, where the limiting test switches: one-sided derivatives)"
            )
        warn_line(fd_summary)
    if args.json:
        sys.stdout.write(json.dumps(table.as_dict(), indent=2, allow_nan=False) + "\n")
    else:
        width = max([len(r.name) for r in rows] + [9])
        lines = [
            f"bicycle: {level.name} ({level.origin}); level {level.kind}: "
            f"{_LEVEL_WORDS[level.kind]}",
            f"stable range: {_range_text(e.low, e.high, e.low_test, e.high_test)}, width "
            f"{_fmt(e.width, '.6f')} m/s"
            + (" [beyond the physical speed limit]" if table.beyond_physical_limit else ""),
            *_ranges_lines(index, table.ranges, args.range is not None),
            "per unit: dv/dq in (m/s) per unit of q; elasticity: (q/v) dv/dq, dimensionless "
            "(v the end, or the width); '-': q = 0 or no such end",
            (
                "derivatives: exact (implicit differentiation, complex step through the "
                "whole-bicycle totals)"
                if level.kind == "assemblies17"
                else "derivatives: exact (implicit differentiation, complex step) x "
                f"conversion Jacobian ({table.jacobian})"
            )
            + "; 'fd ok': whether central differences agree; largest relative difference "
            f"{table.max_fd_error():.1e}"
            + (f" ({len(failed)} of {len(rows)} rows disagree)" if failed else ""),
            f"0: an entry whose effect |dv/dq| |q| (1 unit of q when q = 0) is below "
            f"{NOISE_RTOL:g} of the largest in its column is rounding noise, shown as 0 "
            "(CSV and JSON keep the full values)",
            f"{'':>{width}} {'':>7} {'':>10} | {'per unit ((m/s)/unit)':^38} | "
            f"{'elasticity (-)':^26} |",
            f"{'parameter':>{width}} {'unit':>7} {'value':>10} | {'d low/dq':>12} "
            f"{'d high/dq':>12} {'d width/dq':>12} | {'low':>8} {'high':>8} {'width':>8} | "
            f"{'fd ok':>5}",
        ]
        for r, noise in zip(rows, negligible(rows), strict=True):

            def cell(
                d: float, el: float, col: str, noise: frozenset[str] = noise
            ) -> tuple[str, str]:
                if col in noise:
                    return "0", "0.000" if math.isfinite(el) else "-"
                return _fmt(d), _fmt(el, ".3f")

            (dl, el), (dh, eh), (dw, ew) = (
                cell(r.d_low, r.el_low, "d_low"),
                cell(r.d_high, r.el_high, "d_high"),
                cell(r.d_width, r.el_width, "d_width"),
            )
            lines.append(
                f"{r.name:>{width}} {r.unit:>7} {_fmt(r.value, '10.4g')} | {dl:>12} "
                f"{dh:>12} {dw:>12} | {el:>8} {eh:>8} {ew:>8} | "
                f"{'yes' if r.fd_ok() else 'NO':>5}"
            )
        print("\n".join(lines), file=info)
    if out is not False:
        where = write_text(out, to_csv(rows))
        if out is not None:
            print(where, file=info)
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from whipple.pictures.design_plots import plot_sensitivity

        fig, ax = plt.subplots(figsize=(7, max(4.0, 0.27 * len(rows) + 1.5)), dpi=110)
        plot_sensitivity(
            ax, rows, title=f"Sensitivity of the stable range: {level.name} ({level.kind})"
        )
        fig.tight_layout()
        save_figure(fig, plot, "--plot")
        print(plot, file=info)
    return 0


def _settings(args: argparse.Namespace) -> dict:
    """Options over the ``--config`` file's ``[optimise]`` table over the defaults."""
    from whipple.design.optimise import load_config, parse_range, parse_vary

    cfg = load_config(args.config) if args.config else {}
    option = f"--config: {args.config} [optimise] vary" if args.config else "--vary"
    vary = cfg.get("vary")
    if args.vary:
        vary, option = parse_vary(args.vary, "--vary"), "--vary"
    target = cfg.get("target")
    if args.target is not None:
        target = parse_range(args.target, "--target", "LO:HI (m/s)")
    return {
        "vary": vary,
        "option": option,
        "objective": args.objective or cfg.get("objective", "widen"),
        "steps": args.steps or cfg.get("steps", 30),
        "target": target,
        "min_width": args.min_width if args.min_width is not None else cfg.get("min_width", 0.5),
        "vcap": args.vcap if args.vcap is not None else cfg.get("vcap", 10.0),
    }


def _cmd_optimise(args: argparse.Namespace) -> int:
    from whipple.design.optimise import optimise
    from whipple.design.parameterisation import resolve

    _check_json_out(args)
    out = check_out(args.out, suffixes=(".toml",), stream_ok=True)
    s = _settings(args)
    if s["objective"] == "cover" and s["target"] is None:
        raise ValueError("--target: the cover objective needs --target LO:HI (m/s)")
    level = resolve(args.bike, args.level)
    index, ranges = _range_index(level, args.range)
    res = optimise(
        level,
        objective=s["objective"],
        steps=s["steps"],
        bounds=s["vary"],
        vcap=s["vcap"],
        min_width=s["min_width"],
        target=s["target"],
        option=s["option"],
        range_index=index,
    )
    names = list(res.bounds)
    first, final = res.steps[0], res.final
    units = level.units
    bound_txt = ", ".join(
        f"{k} ({res.on_bound[k]} {res.bounds[k][0 if res.on_bound[k] == 'lower' else 1]:.6g} "
        f"{units[k]})"
        for k in names
        if k in res.on_bound
    )
    log = [
        f"optimised by whipple design optimise --objective {s['objective']} --steps "
        f"{s['steps']} from {level.name} ({level.origin}), level {level.kind}",
        f"objective: {res.objective}: {res.as_dict()['objective_description']}"
        + (f"; target {s['target'][0]:g}-{s['target'][1]:g} m/s" if s["target"] else "")
        + f"; min_width {s['min_width']:g} m/s; vcap {s['vcap']:g} m/s",
        "variables: "
        + ", ".join(
            f"{k} in [{_fmt(lo, '.6g')}, {_fmt(hi, '.6g')}] {units[k]}"
            for k, (lo, hi) in res.bounds.items()
        ),
        f"scipy: {res.message}",
        *_ranges_lines(index, ranges, args.range is not None),
        f"start: {_range_text(first.low, first.high, first.low_test, first.high_test)}",
        f"final: {_range_text(final.low, final.high, final.low_test, final.high_test)}"
        + "".join(
            f"; at the {end} end the roots of {', '.join(t)} coincide to 1e-6 (a kink of "
            "the objective)"
            for end, t in res.kinks.items()
        ),
        f"ended on a bound: {bound_txt or 'none'}",
        "step  low(m/s) test  high(m/s) test  objective  "
        + "  ".join(names)
        + ("  (NM: a Nelder-Mead step)" if res.fallback.get("used") else ""),
    ]
    for st in res.steps:
        vals = "  ".join(_fmt(st.values[k], ".6g") for k in names)
        log.append(
            f"{st.iteration:4d}  {_fmt(st.low, '.6f')} {_test(st.low_test)}  "
            f"{_fmt(st.high, '.6f')} {_test(st.high_test if math.isfinite(st.high) else None)}"
            f"  {_fmt(st.objective, '.6f')}  {vals}"
            + ("  NM" if st.method == "Nelder-Mead" else "")
        )
    _beyond_warning(
        [type(ranges[0])(x.low, x.high, x.low_test, x.high_test) for x in (first, final)]
    )
    assert res.level is not None
    write_text(out, res.level.to_toml(log))
    info = sys.stderr if (out is None or args.json) else sys.stdout
    if args.json:
        doc = res.as_dict(min_width=s["min_width"], vcap=s["vcap"])
        doc["settings"]["target"] = list(s["target"]) if s["target"] else None
        doc["settings"]["steps"] = s["steps"]
        doc["out"] = str(out) if out is not None else "-"
        sys.stdout.write(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    else:
        for line in log[1:]:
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
    from whipple.design.optimise import OBJECTIVES

    p = sub.add_parser(
        "sensitivity",
        help="d(low end, high end, width)/d(parameter), per unit and as elasticities",
    )
    p.add_argument("--bike", required=True, help=_BIKE)
    p.add_argument(
        "--level",
        choices=("benchmark",),
        help="differentiate by the 26 benchmark parameters whatever the input level",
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
        help="optimise the 26 benchmark parameters whatever the input level",
    )
    p.add_argument("--range", type=_positive_int, metavar="N", help=_RANGE)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_optimise)
