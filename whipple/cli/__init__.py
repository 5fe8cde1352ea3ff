"""The ``whipple`` command.

Subcommands (each with ``--help``, which shows defaults and units)::

    whipple stability --bike NAME|FILE [--json] [--steer-spring K] [--steer-damper C]
    whipple eig       --bike NAME|FILE --speeds SPEC [--json | --csv]
                      [--steer-spring K] [--steer-damper C]
    whipple matrices  --bike NAME|FILE [--speed V] [--json]
    whipple params    --template | --bike NAME|FILE  [--format benchmark|17] [--out FILE.toml]
    whipple plot eig|locus|geometry --bike NAME|FILE --out FILE.png|.svg|.pdf
    whipple uncertainty --bike FILE [--samples N] [--json] [--plot PATH]
    whipple simulate | compare | render | design | log | sweep | engines ...

Modules (one per command or group; each parses, calls the library, prints):

* :mod:`whipple.cli` (this module) - :func:`main`, the parser, exit codes, and the
  linear-theory commands ``stability``, ``eig``, ``matrices``, ``params``, ``plot``.
* :mod:`.common` - conventions every subcommand shares: exit codes, ``--out`` checks,
  the one ``--bike`` option and loader, :class:`Progress`.
* :mod:`.simulate` - ``whipple simulate``: one MuJoCo rollout to an MCAP file.
* :mod:`.log` - ``whipple log info|recover``: rollout logs (MCAP).
* :mod:`.compare` - ``whipple compare``: rollouts against linear theory, a report CI
  can gate on.
* :mod:`.compare_nonlinear` - ``compare``'s nonlinear options (``--reference exact``,
  ``--kicks``, ``--engine``, ``--log FILE``).
* :mod:`.render` - ``whipple render``: mode-shape pictures and eigenmotion movies.
* :mod:`.sweep` - ``whipple sweep``: many (bicycle, speed) cases on Dask or a process
  pool (:mod:`whipple.compare.sweep`).
* :mod:`.uncertainty` - ``whipple uncertainty``: how sure a measured bicycle's stable
  range is.
* :mod:`.design` - ``whipple design ...``: Papadopoulos's chain F1 -> F2 -> F_CO
  (reports built by :mod:`whipple.design`).
* :mod:`.design_iterate` - ``whipple design sensitivity|optimise``.
* :mod:`.design_studies` - ``whipple design steady|response|sidewind|misalignment|
  tricycle|side-forces|lean-steer``.
* :mod:`.design_check` - ``whipple design mujoco-check``.

Exit status (:mod:`whipple.errors`):

===  ==========================================================================
0    success
1    a check failed (``compare``: an eigenvalue outside the tolerance)
2    bad input (:class:`~whipple.errors.InputError`): one line on standard error,
     ``whipple: MESSAGE``, naming the parameter, option or file and the problem (also
     an ``--out`` that cannot be written, checked before any work)
3    a failure while running on valid input (:class:`~whipple.errors.RunError`, e.g.
     an unstable simulation; or the machine's: a full disk, no memory left): one line,
     ``whipple: TYPE: MESSAGE (WHIPPLE_DEBUG=1 shows the traceback)``
70   an internal error, a bug in whipple (any other exception): one line,
     ``whipple: internal error: TYPE: MESSAGE (a bug in whipple; WHIPPLE_DEBUG=1 shows
     the traceback)``
130  interrupted (Ctrl-C), also while the command's modules are loading
143  terminated (SIGTERM)
===  ==========================================================================

``WHIPPLE_DEBUG=1`` lets the exceptions of exit status 3 and 70 through, with their
traceback. Output cut short by its reader (``whipple eig ... | head -1``) is not an
error. Python warnings are shown as one line each, ``whipple: warning: ...``.

Start-up: this package imports only the standard library, :mod:`whipple.cli.common` and
:mod:`whipple.errors`; :func:`build_parser` builds the sub-parser of the command being
run only, so ``whipple --help`` and ``whipple CMD --help`` load no numerics.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING

from whipple.cli.common import (
    BIKE_HELP,
    EXIT_BAD_INPUT,
    EXIT_FAILURE,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    Parser,
    UsageError,
    add_bike_argument,
    check_figure_out,
    check_out,
    load_bike,
    parse_speeds,
    reset_warnings,
    show_warning,
    speed_value,
    warn_line,
    write_text,
)
from whipple.errors import InputError, RunError, forget_unhandled_interrupt
from whipple.pictures.save import save_figure

if TYPE_CHECKING:
    import numpy as np

__all__ = ["main", "parse_speeds", "build_parser", "EXIT_FAILURE"]

# Old names, kept for the modules and tests that import them from here.
_Parser = Parser
_UsageError = UsageError
# MuJoCo commands found unable to run, and why (filled by _check_mujoco when one is run).
_MISSING: dict[str, str] = {}
_BIKE_HELP = BIKE_HELP
#: The one ``--bike`` loader (:func:`whipple.cli.common.load_bike`), under its old name.
_load = load_bike


def _fmt(x: float | None) -> str:
    return "none" if x is None else f"{x:.6f} m/s"


def _finite_or_none(x):
    if isinstance(x, list):
        return [_finite_or_none(y) for y in x]
    return x if math.isfinite(x) else None


def _pairs(z: np.ndarray) -> list:
    """Complex array -> nested lists ending in ``[re, im]`` (non-finite -> ``null``)."""
    import numpy as np

    return _finite_or_none(np.stack([z.real, z.imag], axis=-1).tolist())


def _json(obj: dict) -> None:
    print(json.dumps(obj, allow_nan=False))


def _devices(args: argparse.Namespace):
    from whipple.cli.design import device_arguments

    return device_arguments(args)


#: Labels of the single-speed lines of ``whipple stability``: what each speed is.
_SPEED_LABELS = {
    "weave": "weave speed (lowest speed where the weave pair becomes stable, RH turning positive)",
    "capsize": "capsize speed (lowest speed where E turns negative, a real root becoming unstable)",
    "bifurcation": "bifurcation speed (lowest speed where two real roots meet)",
}


def stability_lines(s) -> list[str]:
    """The range and critical-speed lines of ``whipple stability`` for a summary.

    Each range end where ``RH`` or ``E`` (or another test) vanishes but which is not the
    weave or capsize speed gets a line saying what happens there
    (:data:`linear.stability.CROSSINGS`), so the ranges and the single speeds agree.

    Parameters
    ----------
    s : linear.stability.StabilitySummary

    Returns
    -------
    list of str
    """
    from whipple.linear.stability import CROSSINGS, PHYSICAL_SPEED_LIMIT

    lines = []
    if s.stable_ranges and all(lo > PHYSICAL_SPEED_LIMIT for lo, _ in s.stable_ranges):
        lines.append(
            f"never self-stable below the physical speed limit of {PHYSICAL_SPEED_LIMIT:g} m/s "
            "(the equations' stable range below lies beyond it; Papadopoulos 1987, section IV)"
        )
    for d in s.range_details():
        upper = (
            "∞" if d["high"] is None else f"{d['high']:.6f} m/s (limited by {d['high_test']} = 0)"
        )
        lower = f"{d['low']:.6f} m/s" + (
            f" (limited by {d['low_test']} = 0)" if d["low_test"] else ""
        )
        flag = " [beyond the physical speed limit]" if d["beyond_physical_limit"] else ""
        lines.append(f"self-stable range: {lower} to {upper}{flag}")
        for end, code in ((d["low"], d["low_crossing"]), (d["high"], d["high_crossing"])):
            if code is None:
                continue
            if end == s.weave_speed and code == "weave_stabilising":
                continue
            if end == s.capsize_speed and code == "capsize":
                continue
            what = CROSSINGS[code]
            if code == "capsize":
                what += "; not the capsize speed, which is the lowest such"
            lines.append(f"  at {end:.6f} m/s: {what}")
    for key, value in (
        ("weave", s.weave_speed),
        ("capsize", s.capsize_speed),
        ("bifurcation", s.bifurcation_speed),
    ):
        lines.append(f"{_SPEED_LABELS[key]}: {_fmt(value)}")
    return lines


def _cmd_stability(args: argparse.Namespace) -> int:
    from whipple.linear.stability import PHYSICAL_SPEED_LIMIT, summary

    p = _load(args.bike)
    dev = _devices(args)
    s = summary(p, dev.spring, dev.damper)
    if args.json:
        _json({"bike": p.provenance(), "source": p.source, **s.as_dict()})
    else:
        print(f"bicycle: {p.label()}")
        print(f"source: {p.source}")
        if not dev.none:
            print(f"steer devices: spring {dev.spring:g} N m/rad, damper {dev.damper:g} N m s/rad")
        if not s.stable_ranges:
            print("self-stable range: none (not self-stable at any forward speed)")
        for line in stability_lines(s):
            print(line)
        coeffs = ", ".join(f"{k} = {v + 0.0:.6g}" for k, v in s.coefficients.items())
        print(f"coefficients: {coeffs}")
    if s.beyond_physical_limit:
        ends = [x for r in s.stable_ranges for x in r if x is not None and x > PHYSICAL_SPEED_LIMIT]
        warn_line(
            f"stable range end(s) {', '.join(f'{x:.4g}' for x in ends)} m/s lie above the "
            f"physical speed limit of {PHYSICAL_SPEED_LIMIT:g} m/s (no air drag, tyre slip "
            "or frame flexibility in the model): true of the equations only"
        )
    return 0


def _column_names() -> list[str]:
    """CSV columns of ``eig --csv``: ``speed`` and ``MODE_re``, ``MODE_im`` per column."""
    from whipple.linear.eigen import MODE_NAMES

    names, seen = ["speed"], {}
    for mode in MODE_NAMES:
        seen[mode] = seen.get(mode, 0) + 1
        tag = f"{mode}_{seen[mode]}" if MODE_NAMES.count(mode) > 1 else mode
        names += [f"{tag}_re", f"{tag}_im"]
    return names


def _eig_csv(speeds: np.ndarray, lam: np.ndarray) -> str:
    rows = [",".join(_column_names())]
    for v, row in zip(speeds, lam, strict=True):
        cells = [repr(float(v))]
        for z in row:
            cells += [repr(float(z.real)), repr(float(z.imag))]
        rows.append(",".join(cells))
    return "\n".join(rows) + "\n"


def _eig_json(p, speeds: np.ndarray, dev=None) -> dict:
    import numpy as np

    from whipple.linear.conventions import STATE_NAMES
    from whipple.linear.eigen import MODE_NAMES, eigen

    if dev is None or dev.none:
        e = eigen(p, speeds)
        extra = {}
    else:
        from whipple.design import steer_devices

        e = steer_devices.eigen(p, speeds, dev)
        extra = dev.as_dict()
    return {
        "bike": p.provenance(),
        **extra,
        "modes": list(MODE_NAMES),
        "state": list(STATE_NAMES),
        "speeds": speeds.tolist(),
        "eigenvalues": _pairs(e.values),
        # (speed, mode, state, [re, im]): vectors[i, :, k] is the eigenvector of mode k.
        "eigenvectors": _pairs(np.swapaxes(e.vectors, -1, -2)),
    }


def _eig_text(p, speeds: np.ndarray, lam: np.ndarray, dev=None) -> None:
    print(f"bicycle: {p.label()}; eigenvalues in 1/s")
    if dev is not None and not dev.none:
        print(f"steer devices: spring {dev.spring:g} N m/rad, damper {dev.damper:g} N m s/rad")
    print(f"{'v (m/s)':>9}  {'weave':>26}  {'capsize':>12}  {'castor':>12}")
    for v, row in zip(speeds, lam, strict=True):
        weave = f"{row[0].real:.6f} {'+-' if row[0].imag else '  '} {abs(row[0].imag):.6f}j"
        if row[0].imag == 0:
            weave = f"{row[0].real:.6f}, {row[1].real:.6f}"
        cap = f"{row[2].real:12.6f}" if row[2].imag == 0 else f"{row[2]:.4f}"
        cas = f"{row[3].real:12.6f}" if row[3].imag == 0 else f"{row[3]:.4f}"
        print(f"{v:9.4f}  {weave:>26}  {cap:>12}  {cas:>12}")


def _cmd_eig(args: argparse.Namespace) -> int:
    from whipple.linear.eigen import eigenvalues

    if args.json and args.csv:
        raise InputError("--csv: cannot be combined with --json")
    p = _load(args.bike)
    dev = _devices(args)
    speeds = parse_speeds(args.speeds)
    if args.json:
        _json(_eig_json(p, speeds, dev))
        return 0
    if dev.none:
        lam = eigenvalues(p, speeds)
    else:
        from whipple.design import steer_devices

        lam = steer_devices.eigenvalues(p, speeds, dev)
    if args.csv:
        sys.stdout.write(_eig_csv(speeds, lam))
        return 0
    _eig_text(p, speeds, lam, dev)
    return 0


def _matrix_text(name: str, unit: str, a: np.ndarray) -> list[str]:
    import numpy as np

    lines = [f"{name} ({unit}):"]
    lines += ["  " + " ".join(f"{x:>16.10g}" for x in row) for row in np.asarray(a)]
    return lines


def _cmd_matrices(args: argparse.Namespace) -> int:
    import numpy as np

    from whipple.linear.canonical import canonical
    from whipple.linear.conventions import STATE_NAMES
    from whipple.linear.statespace import state_matrices

    p = _load(args.bike)
    m = canonical(p)
    a, b = state_matrices(m, 0.0 if args.speed is None else args.speed)
    blocks = {
        "M": ("kg m^2", m.M),
        "C1": ("kg m^2, times v in m/s", m.C1),
        "K0": ("kg m, times g in m/s^2", m.K0),
        "K2": ("kg, times v^2", m.K2),
    }
    if args.speed is not None:
        blocks["A"] = (f"1/s and 1/s^2, at v = {args.speed:g} m/s", a)
    blocks["B"] = ("1/(kg m^2), inputs [T_phi, T_delta] in N m", b)
    if args.json:
        out = {"bike": p.provenance(), "g": float(m.g), "speed": args.speed}
        out["state"], out["inputs"] = list(STATE_NAMES), ["T_phi", "T_delta"]
        out["units"] = {k: unit for k, (unit, _) in blocks.items()}
        out.update({k: np.asarray(v).tolist() for k, (_, v) in blocks.items()})
        _json(out)
        return 0
    print(f"bicycle: {p.label()}")
    print(f"M q'' + v C1 q' + (g K0 + v^2 K2) q = f, q = [phi, delta] (rad), g = {m.g:g} m/s^2")
    print(f"x' = A x + B f, x = [{', '.join(STATE_NAMES)}]")
    for name, (unit, mat) in blocks.items():
        print("\n".join(_matrix_text(name, unit, mat)))
    return 0


def _cmd_params(args: argparse.Namespace) -> int:
    from whipple.linear.parameters import template_text, to_toml

    if args.template == (args.bike is not None):
        raise InputError("params: give either --template or --bike")
    out = check_out(args.out, suffixes=(".toml",), stream_ok=True)
    from whipple.design import assemblies

    header = "Parameters of {}; written by whipple params."
    if args.format == "17":
        if args.template:
            text = assemblies.template_text()
        else:
            p = _load(args.bike)
            a = assemblies.from_parameter_set(p)
            text = assemblies.to_toml(a, header=(header.format(p.label()),))
    elif args.template:
        text = template_text()
    else:
        p = _load(args.bike)
        text = to_toml(p, header=(header.format(p.label()),))
    where = write_text(out, text)
    if out is not None:
        print(where)
    return 0


def _limits(text: str | None, option: str) -> tuple[float, float] | None:
    """Parse ``LO,HI`` (axis limits) or ``None``; raise ``ValueError`` naming the option."""
    if text is None:
        return None
    try:
        lo, hi = (float(x) for x in text.split(","))
    except ValueError:
        raise InputError(f"{option}: expected LO,HI with LO < HI, got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InputError(f"{option}: expected LO,HI with LO < HI, got {text!r}")
    return lo, hi


def _plot_speeds(spec: str) -> np.ndarray:
    import numpy as np

    speeds = parse_speeds(spec)
    if np.unique(speeds).size < 2:
        raise InputError(f"speeds: a plot needs at least two different speeds, got {spec!r}")
    return speeds


def _agg() -> None:
    import matplotlib

    matplotlib.use("Agg")


def _cmd_plot_eig(args: argparse.Namespace) -> int:
    out = check_figure_out(args.out)
    p = _load(args.bike)
    speeds = _plot_speeds(args.speeds)
    ylim = _limits(args.ylim, "--ylim")
    _agg()
    from whipple.pictures.linear_plots import plot_eigenvalue_figure

    ax = plot_eigenvalue_figure(p, speeds, ylim=ylim)
    save_figure(ax.figure, out, "--out")
    print(out)
    return 0


def _cmd_plot_locus(args: argparse.Namespace) -> int:
    out = check_figure_out(args.out)
    p = _load(args.bike)
    speeds = _plot_speeds(args.speeds)
    xlim, ylim = _limits(args.xlim, "--xlim"), _limits(args.ylim, "--ylim")
    _agg()
    from whipple.pictures.linear_plots import plot_locus

    ax = plot_locus(p, speeds, xlim=xlim, ylim=ylim)
    save_figure(ax.figure, out, "--out")
    print(out)
    return 0


def _cmd_plot_geometry(args: argparse.Namespace) -> int:
    out = check_figure_out(args.out)
    p = _load(args.bike)
    _agg()
    from whipple.pictures.geometry import plot_geometry

    ax = plot_geometry(p, ellipses=not args.no_ellipses)
    save_figure(ax.figure, out, "--out")
    print(out)
    return 0


def _bike(p: argparse.ArgumentParser) -> None:
    add_bike_argument(p)


def _add_stability_parser(sub) -> None:
    from whipple.cli.design import add_device_arguments

    p = sub.add_parser("stability", help=_COMMAND_HELP["stability"])
    _bike(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_device_arguments(p)
    p.set_defaults(func=_cmd_stability)


def _add_eig_parser(sub) -> None:
    from whipple.cli.design import add_device_arguments

    p = sub.add_parser("eig", help=_COMMAND_HELP["eig"])
    _bike(p)
    p.add_argument(
        "--speeds", required=True, help="comma list or start:stop:count (m/s, >= 0), e.g. 0:10:101"
    )
    p.add_argument(
        "--json", action="store_true", help="one JSON object, with eigenvalues and eigenvectors"
    )
    p.add_argument(
        "--csv", action="store_true", help="CSV: speed, then re and im (1/s) of each mode"
    )
    add_device_arguments(p)
    p.set_defaults(func=_cmd_eig)


def _add_matrices_parser(sub) -> None:
    p = sub.add_parser("matrices", help=_COMMAND_HELP["matrices"])
    _bike(p)
    p.add_argument("--speed", type=speed_value, help="speed (m/s) of the state matrix A")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_matrices)


def _add_params_parser(sub) -> None:
    p = sub.add_parser("params", help=_COMMAND_HELP["params"])
    p.add_argument("--template", action="store_true", help="the template (the benchmark's values)")
    p.add_argument("--bike", help=f"write this bicycle's file instead: {_BIKE_HELP}")
    p.add_argument(
        "--format",
        choices=("benchmark", "17"),
        default="benchmark",
        help="the 25 benchmark parameters (Meijaard 2007), or Papadopoulos's 17 per assembly",
    )
    p.add_argument("--out", default="-", help="output .toml file, or - for standard output")
    p.set_defaults(func=_cmd_params)


def _add_plot_parser(sub) -> None:
    p = sub.add_parser("plot", help=_COMMAND_HELP["plot"])
    psub = p.add_subparsers(dest="figure", required=True, parser_class=Parser)
    q = psub.add_parser("eig", help="eigenvalues against speed (assignment figure b)")
    _bike(q)
    q.add_argument("--out", required=True, help="output figure: .png, .svg or .pdf")
    q.add_argument("--speeds", default="0:10:1001", help="speeds (m/s, >= 0)")
    q.add_argument("--ylim", help="eigenvalue axis LO,HI (1/s); default from the data")
    q.set_defaults(func=_cmd_plot_eig)

    q = psub.add_parser("locus", help="root locus: eigenvalues in the complex plane by speed")
    _bike(q)
    q.add_argument("--out", required=True, help="output figure: .png, .svg or .pdf")
    q.add_argument("--speeds", default="0:10:201", help="speeds (m/s, >= 0)")
    q.add_argument("--xlim", help="real axis LO,HI (1/s); default from the data")
    q.add_argument("--ylim", help="imaginary axis LO,HI (1/s); default from the data")
    q.set_defaults(func=_cmd_plot_locus)

    q = psub.add_parser(
        "geometry", help="side view: wheels, steer axis, trail, mass centres, inertia ellipses"
    )
    _bike(q)
    q.add_argument("--out", required=True, help="output figure: .png, .svg or .pdf")
    q.add_argument("--no-ellipses", action="store_true", help="leave out the inertia ellipses")
    q.set_defaults(func=_cmd_plot_geometry)


#: The commands, in the order ``whipple --help`` lists them: (name, module, function that
#: registers the command's sub-parser). Only the command being run is built (its module
#: imported); the others are listed by name and :data:`_COMMAND_HELP` alone, so that
#: ``whipple --help`` and ``whipple CMD --help`` import no numerics.
_COMMANDS: tuple[tuple[str, str, str], ...] = (
    ("stability", "whipple.cli", "_add_stability_parser"),
    ("eig", "whipple.cli", "_add_eig_parser"),
    ("matrices", "whipple.cli", "_add_matrices_parser"),
    ("params", "whipple.cli", "_add_params_parser"),
    ("plot", "whipple.cli", "_add_plot_parser"),
    ("design", "whipple.cli.design", "add_design_parser"),
    ("uncertainty", "whipple.cli.uncertainty", "add_uncertainty_parser"),
    ("simulate", "whipple.cli.simulate", "add_simulate_parser"),
    ("render", "whipple.cli.render", "add_render_parser"),
    ("compare", "whipple.cli.compare", "add_compare_parser"),
    ("sweep", "whipple.cli.sweep", "add_sweep_parser"),
    ("log", "whipple.cli.log", "add_log_parser"),
    ("engines", "whipple.cli.engines", "add_engines_parser"),
)
#: One line per command, as each module's parser gives it (a test checks they agree).
_COMMAND_HELP: dict[str, str] = {
    "stability": "self-stable speed range and critical speeds",
    "eig": "eigenvalues (1/s) at given speeds",
    "matrices": "canonical matrices M, C1, K0, K2 and state space A, B",
    "params": "write a complete, commented parameter file",
    "plot": "figures",
    "design": "design chain F1 -> F2 -> F_CO and studies",
    "uncertainty": "weave and capsize speeds with 95 %% intervals from parameter uncertainties",
    "simulate": "coast the MuJoCo bicycle from a perturbed upright start and log it to MCAP",
    "render": "mode-shape pictures and eigenmotion stills/movies (assignment tasks d, e)",
    "compare": "fit eigenvalues from MuJoCo rollouts and compare with linear theory",
    "sweep": "many (bicycle, speed) cases through MuJoCo (Dask, processes); resumable table",
    "log": "inspect or recover a rollout log (.mcap)",
    "engines": "list the physics engines (installed or not, version, settings); 'compare' "
    "runs their leaderboard",
}
#: Commands that need MuJoCo: importing it can fail (not installed, or a MUJOCO_GL it
#: cannot load); the linear commands keep working, and these say why they cannot run
#: when they are run (not when ``--help`` is asked for).
_MUJOCO_COMMANDS = frozenset({"simulate", "render", "compare", "sweep"})
_ALL = "*"


class _Version(argparse.Action):
    """``--version``, which reads the installed version only when it is asked for."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS):
        super().__init__(option_strings, dest, nargs=0, default=default,
                         help="show program's version number and exit")  # fmt: skip

    def __call__(self, parser, namespace, values, option_string=None):
        import whipple

        print(f"whipple {whipple.__version__}")
        parser.exit()


def _command_of(argv: Sequence[str]) -> str | None:
    """The command named in ``argv`` (the first word that is not an option), or None."""
    for word in argv:
        if word == "--":
            return None
        if not word.startswith("-"):
            return word
    return None


def build_parser(only: str | None = _ALL) -> argparse.ArgumentParser:
    """The argument parser of the ``whipple`` command.

    Parameters
    ----------
    only : str or None
        Build the sub-parser of this command only; the others are listed by name and
        help line (``None``: none is built, enough for ``--help`` and ``--version``).
        By default every command is built (importing every command's module).
    """
    import importlib

    parser = Parser(prog="whipple", description="Whipple bicycle validation rig")
    parser.add_argument("--version", action=_Version)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name, module, adder in _COMMANDS:
        if only in (_ALL, name):
            getattr(importlib.import_module(module), adder)(sub)
        else:
            sub.add_parser(name, help=_COMMAND_HELP[name], add_help=False)
    return parser


def _reraise_interrupt(exc: BaseException) -> None:
    """Raise the Ctrl-C that ``exc`` hides, if any.

    Ctrl-C during a C extension's initialisation (MuJoCo's) surfaces as ``ImportError:
    initialization failed`` whose cause or context is the ``KeyboardInterrupt``.

    Parameters
    ----------
    exc : BaseException
        The exception caught.
    """
    seen: set[int] = set()
    cause: BaseException | None = exc
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            raise cause
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__


def _check_mujoco(command: str) -> None:
    """Refuse a MuJoCo command where MuJoCo cannot be imported, saying why."""
    if command not in _MUJOCO_COMMANDS:
        return
    from whipple.sim.signals import deferred_signals

    try:
        # Ctrl-C waits for the end of MuJoCo's import (0.2 s): within it, pyGLFW's
        # ``try: import glfw_preview`` / bare ``except:`` swallowed the KeyboardInterrupt
        # and the run went on to its end (1 of 120 tries under load).
        with deferred_signals():
            import mujoco  # noqa: F401
    except Exception as exc:
        _reraise_interrupt(exc)
        why = " ".join(f"{type(exc).__name__}: {exc}".split())
        _MISSING[f"whipple.cli.{command}"] = why
        raise InputError(f"{command}: unavailable: MuJoCo cannot be imported ({why})") from None


def _quiet_stdout() -> None:
    """After a closed pipe: send what is left of standard output to /dev/null."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # not a real file (captured in tests)
        pass


def _run(args: argparse.Namespace) -> int:
    with warnings.catch_warnings():
        if not sys.warnoptions:  # -W / PYTHONWARNINGS given: the user's choice stands
            # whipple's own (InertiaWarning, InertiaAdjustedWarning, ...) are UserWarnings;
            # show_warning shows each once. Other categories keep the filters in force.
            warnings.filterwarnings("always", category=UserWarning)
        warnings.showwarning = show_warning
        reset_warnings()
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at exit
    return code


def _first_line(exc: BaseException) -> str:
    return (str(exc).strip().splitlines() or [""])[0]


def _is_run_failure(exc: BaseException) -> bool:
    """A failure while running on valid input that is not a :class:`RunError`: exit 3.

    The machine's or the environment's: a file system that is full or gone, no memory
    left, a pool of worker processes that died, a Python warning the user made an error
    (``-W error``).
    """
    if isinstance(exc, (OSError, MemoryError, Warning)):
        return True
    from concurrent.futures import BrokenExecutor

    return isinstance(exc, BrokenExecutor)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; return the exit status (see the module docstring)."""
    try:
        argv = list(sys.argv[1:] if argv is None else argv)
        try:
            parser = build_parser(_command_of(argv))
            try:
                args = parser.parse_args(argv)
            except SystemExit as exc:  # --help, --version
                return exc.code if isinstance(exc.code, int) else 0
            _check_mujoco(args.command)
            return _run(args)
        except BrokenPipeError:  # the reader went away (| head): not an error
            _quiet_stdout()
            return 0
        except InputError as exc:  # UsageError, ParameterError, option errors, bad logs, ...
            print(f"whipple: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except Exception as exc:
            _reraise_interrupt(exc)  # an import that Ctrl-C broke is an interruption
            if os.environ.get("WHIPPLE_DEBUG"):
                raise
            name = type(exc).__name__
            if isinstance(exc, RunError) or _is_run_failure(exc):  # e.g. an unstable simulation
                print(
                    f"whipple: {name}: {_first_line(exc)} (WHIPPLE_DEBUG=1 shows the traceback)",
                    file=sys.stderr,
                )
                return EXIT_FAILURE
            print(  # anything else is a bug: a plain ValueError from numpy, a TypeError, ...
                f"whipple: internal error: {name}: {_first_line(exc)} "
                "(a bug in whipple; WHIPPLE_DEBUG=1 shows the traceback)",
                file=sys.stderr,
            )
            return EXIT_INTERNAL
    except KeyboardInterrupt as exc:  # at any moment, imports included
        from whipple.sim.signals import EXIT_TERMINATED, Terminated

        forget_unhandled_interrupt()
        if isinstance(exc, Terminated):  # SIGTERM, turned into an interruption by sim.signals
            print("whipple: terminated", file=sys.stderr)
            return EXIT_TERMINATED
        print("whipple: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
