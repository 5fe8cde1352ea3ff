"""``whipple uncertainty``: how sure the self-stable range of a measured bicycle is.

Wired into the ``whipple`` command by :mod:`whipple.cli` through
:func:`add_uncertainty_parser` and :func:`run_uncertainty`. First-order propagation and
Monte Carlo of :func:`whipple.design.uncertainty.uncertainty`; bad input raises
``ValueError`` naming the option (exit 2, one line).
"""

from __future__ import annotations

import argparse
import json
import math

from whipple.errors import InputError

__all__ = ["add_uncertainty_parser", "run_uncertainty", "load_uncertain"]


def add_uncertainty_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``uncertainty`` subcommand on an ``argparse`` subparsers object.

    Returns
    -------
    argparse.ArgumentParser
        The new subparser (its ``func`` default is :func:`run_uncertainty`).
    """
    ps = subparsers.add_parser(
        "uncertainty",
        help="weave and capsize speeds with 95 %% intervals from parameter uncertainties",
        description=(
            "Propagate the parameters' uncertainties (the +/- values of a BicycleParameters "
            "*Benchmark.txt file; handlebar and fork listed separately are combined into the "
            "front assembly) to the weave and capsize speeds, the probability of "
            "self-stability at each speed and eigenvalue bands: first order (exact "
            "derivatives) and Monte Carlo (independent normal errors)."
        ),
    )
    ps.add_argument(
        "--bike",
        required=True,
        help="BicycleParameters .txt file with +/- values, a .toml file or a built-in name",
    )
    ps.add_argument("--samples", type=int, default=100_000, help="Monte Carlo draws")
    ps.add_argument("--seed", type=int, default=0, help="seed of the random draws")
    ps.add_argument(
        "--speeds", default="0:10:101", help="speeds (m/s, >= 0) of P(stable) and the bands"
    )
    ps.add_argument(
        "--band-samples", type=int, default=500, help="draws used for the eigenvalue bands"
    )
    ps.add_argument(
        "--relative-uncertainty",
        type=float,
        default=None,
        metavar="FRACTION",
        help="standard uncertainty (dimensionless, a fraction of |value|) of every parameter the "
        "file gives none (e.g. 0.01)",
    )
    ps.add_argument(
        "--front",
        choices=("file", "parts"),
        default="file",
        help="for files listing handlebar (G) and fork (S) beside the front assembly H: use "
        "the listed H (as BicycleParameters does), or combine G and S into H",
    )
    ps.add_argument("--json", action="store_true", help="print one JSON object")
    ps.add_argument(
        "--plot", default=None, help="figure (.png, .svg, .pdf): bands, P(stable), histograms"
    )
    ps.set_defaults(func=run_uncertainty)
    return ps


def load_uncertain(spec: str, *, front: str = "file", relative: float | None = None):
    """The bicycle of ``--bike``: BicycleParameters ``.txt`` files through the split reader.

    Parameters
    ----------
    spec : str
        File or built-in name.
    front : {'file', 'parts'}
        See :func:`whipple.linear.bicycleparameters.read`.
    relative : float, optional
        Relative standard uncertainty given to parameters without one.

    Returns
    -------
    ParameterSet
    """
    from whipple.design.loading import load
    from whipple.linear.bicycleparameters import read
    from whipple.linear.parameters import ParameterSet

    p = read(spec, front=front) if str(spec).lower().endswith(".txt") else load(spec)
    if relative is None:
        return p
    if not (math.isfinite(relative) and 0.0 <= relative < 1.0):
        raise InputError(f"--relative-uncertainty: must be in [0, 1), got {relative!r}")
    sig = dict(p.uncertainties)
    for k, v in p.values.items():
        if sig.get(k, 0.0) == 0.0 and relative > 0.0:
            sig[k] = relative * abs(v)
    return ParameterSet(
        values=p.values, name=p.name, source=p.source, doi=p.doi, uncertainties=sig, file=p.file
    )


def _fmt(x: float | None, digits: int = 4) -> str:
    return "none" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def _text(u) -> str:
    lines = [
        f"bicycle: {u.bike.label()}",
        f"errors: {'correlated' if u.correlated else 'independent'} normal, "
        f"{len(u.sigmas)} uncertain parameters; Monte Carlo {u.samples} draws (seed {u.seed})",
        f"{'speed (m/s)':<10} {'nominal':>8}  {'first order: std, 95 % interval':>34}  "
        f"{'Monte Carlo: mean, std, 95 % interval':>40}  {'defined':>7}",
    ]
    for key in ("weave", "capsize"):
        f, m = u.first_order[key], u.monte_carlo[key]
        lines.append(
            f"{key:<10} {_fmt(u.nominal[key]):>8}  {_fmt(f.std):>8} "
            f"[{_fmt(f.low)}, {_fmt(f.high)}]{'':>8}  {_fmt(m.mean):>8} {_fmt(m.std):>8} "
            f"[{_fmt(m.low)}, {_fmt(m.high)}]  {100 * m.defined:6.2f}%"
        )
    lines.append(f"nowhere stable: {100 * u.nowhere_stable:.2f} % of the draws")
    for key in ("weave", "capsize"):
        top = list(u.variance_shares[key].items())[:4]
        if top:
            shares = ", ".join(f"{k} {100 * s:.0f} %" for k, s in top)
            lines.append(f"largest shares of the {key} variance: {shares}")
    best = int(max(range(u.speeds.size), key=lambda i: u.p_stable[i]))
    lines.append(
        f"most likely stable at {u.speeds[best]:g} m/s: P = {u.p_stable[best]:.4f} "
        f"(first order {u.p_stable_first_order[best]:.4f})"
    )
    return "\n".join(lines)


def run_uncertainty(args: argparse.Namespace) -> int:
    """Run the ``uncertainty`` subcommand.

    Returns
    -------
    int
        0.

    Raises
    ------
    ValueError
        For bad input, naming the option or parameter.
    """
    from whipple.cli.common import check_figure_out, parse_speeds
    from whipple.design.uncertainty import uncertainty

    if args.samples < 2:
        raise InputError(f"--samples: must be at least 2, got {args.samples}")
    if args.samples > 10_000_000:
        raise InputError(f"--samples: at most 10000000 (memory), got {args.samples}")
    if args.band_samples < 2:
        raise InputError(f"--band-samples: must be at least 2, got {args.band_samples}")
    if args.seed < 0:
        raise InputError(f"--seed: must be >= 0, got {args.seed}")
    plot = check_figure_out(args.plot, "--plot") if args.plot else None
    speeds = parse_speeds(args.speeds)
    p = load_uncertain(args.bike, front=args.front, relative=args.relative_uncertainty)
    u = uncertainty(
        p, samples=args.samples, seed=args.seed, speeds=speeds, band_samples=args.band_samples
    )
    if args.json:
        print(json.dumps(u.as_dict(), allow_nan=False))
    else:
        print(_text(u))
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        from whipple.pictures.save import save_figure
        from whipple.pictures.uncertainty_plots import figure_uncertainty

        save_figure(figure_uncertainty(u), plot)
    return 0
