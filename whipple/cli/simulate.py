"""The ``simulate`` subcommand: one rollout of the MuJoCo bicycle to an MCAP file.

Wired into the ``whipple`` command by :mod:`whipple.cli` through
:func:`add_simulate_parser` and :func:`run_simulate`. Bad input raises
:class:`whipple.errors.InputError` with a message naming the option.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from whipple.cli.common import add_bike_argument, add_input_options, check_out, load_bike
from whipple.errors import InputError

if TYPE_CHECKING:
    from whipple.sim.inputs import TorquePulse
    from whipple.sim.state import Perturbation

__all__ = ["add_simulate_parser", "run_simulate", "TorquePulse"]

#: Lean (rad) at which the bicycle counts as fallen: the default of ``--fall-angle``,
#: :data:`whipple.linear.conventions.DEFAULT_FALL_ANGLE` (a test checks they agree).
_DEFAULT_FALL_ANGLE = math.radians(60.0)


def __getattr__(name: str) -> Any:
    """``TorquePulse`` (:class:`whipple.sim.inputs.TorquePulse`), imported when first used."""
    if name == "TorquePulse":
        from whipple.sim.inputs import TorquePulse

        return TorquePulse
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def add_simulate_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``simulate`` subcommand on an ``argparse`` subparsers object.

    Returns
    -------
    argparse.ArgumentParser
        The new subparser (its ``func`` default is :func:`run_simulate`).
    """
    from whipple.models.profiles import PROFILES

    ps = subparsers.add_parser(
        "simulate",
        help="coast the MuJoCo bicycle from a perturbed upright start and log it to MCAP",
        description=(
            "No-hands coasting rollout of the MuJoCo Whipple bicycle (or, with --engine "
            "exact, of the exact nonlinear model). The start is upright "
            "at --speed with the wheels rolling, plus a perturbation: a roll-rate kick, "
            "explicit lean/steer angles and rates, or a linear eigenmode. Writes an MCAP "
            "file (topics /sim/state and /linear/eigenvalues, JSON) that Foxglove opens."
        ),
    )
    add_bike_argument(ps, default="benchmark")
    ps.add_argument(
        "--speed", type=float, required=True, help="initial forward speed (m/s), positive"
    )
    ps.add_argument("--duration", type=float, default=5.0, help="simulated time (s)")
    ps.add_argument("--out", required=True, help="output file (.mcap)")
    ps.add_argument(
        "--profile", default="fast", choices=sorted(PROFILES), help="MuJoCo model profile"
    )
    ps.add_argument(
        "--engine",
        default="mujoco",
        help="what is rolled out: the MuJoCo model (default), the exact nonlinear Whipple "
        "model ('exact'; --profile is ignored) or any engine of 'whipple engines' (mjx, "
        "mjwarp: the same MJCF in --profile); same log topics and fields",
    )
    ps.add_argument(
        "--engine-setting",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="one of the engine's own settings (repeatable; 'whipple engines' lists them "
        "with their defaults), e.g. --engine drake --engine-setting timestep=1e-4",
    )
    ps.add_argument("--record-rate", type=float, default=100.0, help="records per second (Hz)")
    ps.add_argument(
        "--fall-angle",
        type=float,
        default=_DEFAULT_FALL_ANGLE,
        help="lean (rad, like --roll; default pi/3) at which the bicycle counts as fallen "
        "and the run stops; checked at every time step",
    )
    g = ps.add_argument_group("perturbation (default: --kick 0.5)")
    g.add_argument("--kick", type=float, help="roll-rate kick from upright (rad/s)")
    g.add_argument("--roll", type=float, help="initial lean (rad)")
    g.add_argument("--steer", type=float, help="initial steer (rad)")
    g.add_argument("--roll-rate", type=float, help="initial lean rate (rad/s)")
    g.add_argument("--steer-rate", type=float, help="initial steer rate (rad/s)")
    g.add_argument(
        "--mode", choices=("weave", "capsize", "castor"), help="start in a linear eigenmode"
    )
    g.add_argument(
        "--amplitude", type=float, default=0.01, help="eigenmode amplitude (rad, with --mode)"
    )
    g.add_argument(
        "--torque-pulse",
        type=float,
        nargs=3,
        metavar=("TORQUE", "START", "DURATION"),
        help="steer-torque pulse: torque (N m) from START for DURATION (s)",
    )
    g = ps.add_argument_group(
        "steer input (issue 27; the vocabulary of 'whipple design response', Meijaard signs)"
    )
    g.add_argument(
        "--steer-torque",
        type=float,
        help="steer torque T_delta (N m, + steers right) that --history shapes (default "
        "0.1 N m with --history; alone: a constant torque)",
    )
    add_input_options(g, torque_name="--steer-torque", table_sign="T_delta (+ steers right)")
    g.add_argument(
        "--control-rate",
        type=float,
        help="control updates per second (Hz) of the MuJoCo engines: the torque (and the "
        "feedback's state) is held between updates; default every time step; the exact "
        "engine applies it continuously",
    )
    g.add_argument(
        "--linear",
        action="store_true",
        help="also run the linear bicycle (Meijaard 2007) from the same start on the same "
        "input and print the RMS differences of roll and steer",
    )
    g.add_argument("--plot", help="with --linear: figure of both responses (.png, .svg, .pdf)")
    ps.add_argument(
        "--live",
        type=int,
        nargs="?",
        const=8765,
        metavar="PORT",
        help="also serve the run to Foxglove over its WebSocket protocol on "
        "ws://127.0.0.1:PORT (default 8765) while it runs, paced to the simulated time; "
        "the same topics as the log (needs the extra: pip install 'whipple-rig[live]')",
    )
    ps.set_defaults(func=run_simulate)
    return ps


def _perturbation(args, p, speed: float) -> Perturbation:
    from whipple.sim.state import Perturbation

    explicit = {k: getattr(args, k) for k in ("roll", "steer", "roll_rate", "steer_rate")}
    given = [k for k, v in explicit.items() if v is not None]
    flag = {k: "--" + k.replace("_", "-") for k in explicit}
    if args.mode is not None:
        if given or args.kick is not None:
            other = flag[given[0]] if given else "--kick"
            raise InputError(f"--mode: cannot be combined with {other}")
        if not (math.isfinite(args.amplitude) and 0.0 < abs(args.amplitude) < 1.0):
            raise InputError(f"--amplitude: must be in (0, 1) rad, got {args.amplitude!r}")
        return Perturbation.eigenmode(p, speed, args.mode, args.amplitude)
    if args.kick is not None:
        if given:
            raise InputError(f"--kick: cannot be combined with {flag[given[0]]}")
        if not math.isfinite(args.kick):
            raise InputError("--kick: must be finite")
        return Perturbation.kick(args.kick)
    if given:
        vals = {k: (v or 0.0) for k, v in explicit.items()}
        try:
            return Perturbation(**vals, label="explicit")
        except ValueError as exc:
            key, _, problem = str(exc).partition(":")
            raise InputError(f"{flag.get(key, '--' + key)}: {problem.strip()}") from None
    from whipple.sim.state import DEFAULT_KICK

    return Perturbation.kick(DEFAULT_KICK)


def run_simulate(args: argparse.Namespace) -> int:
    """Run the ``simulate`` subcommand (with ``--live``, inside a live server).

    See :func:`_run_simulate` for the exit statuses.
    """
    if getattr(args, "live", None) is None:
        return _run_simulate(args)
    from whipple.sim.live import LiveServer, serving

    with LiveServer(args.live) as server, serving(server):
        print(f"simulate: live on {server.url} (Foxglove: Open connection)", file=sys.stderr)
        return _run_simulate(args)


def _run_simulate(args: argparse.Namespace) -> int:
    """Run the ``simulate`` subcommand.

    Returns
    -------
    int
        0 on success (also when the bicycle falls: that is a result, reported); 1 when
        the run is ``suspect`` (a physical check beyond its limit: slip, energy change,
        contact violation; each named on stderr and in the log).

    Raises
    ------
    ValueError
        For bad input; the message names the option or parameter (also when another
        run is writing the same ``--out``).
    whipple.sim.rollout.SimulationError
        When the integration breaks down (a MuJoCo warning, a non-finite state, a
        "fall" within the first steps): exit status 3.
    """
    from whipple.sim.inputs import TorquePulse
    from whipple.sim.mcaplog import record

    out = check_out(args.out, suffixes=(".mcap",))
    p = load_bike(args.bike)
    if math.isfinite(args.speed) and args.speed <= 0.0:
        raise InputError(
            f"--speed: must be positive, got {args.speed!r} (the rollouts coast forward; "
            "for backward running mirror the bicycle instead)"
        )
    for name in ("speed", "duration", "record_rate"):
        val = getattr(args, name)
        if not (math.isfinite(val) and val > 0.0):
            raise InputError(f"--{name.replace('_', '-')}: must be positive, got {val!r}")
    if not 0.0 < args.fall_angle < math.pi / 2:
        raise InputError(
            f"--fall-angle: must lie in (0, pi/2) rad, got {args.fall_angle!r} "
            "(radians, like --roll)"
        )
    pert = _perturbation(args, p, args.speed)
    torque = _steer_input(args)
    plot = _check_plot(args)
    from whipple.sim.outlock import lock_output
    from whipple.sim.rollout import Simulator
    from whipple.sim.signals import terminate_as_interrupt

    kwargs = {
        "record_rate": args.record_rate,
        "steer_torque": torque,
        "fall_angle": args.fall_angle,
    }
    from whipple.sim.engines import engine_class, make_engine

    engine_class(args.engine)  # unknown or not installed: one line naming the extra
    control_rate = getattr(args, "control_rate", None)
    if control_rate is not None:
        if args.engine == "exact":
            raise InputError("--control-rate: the exact engine applies the input continuously")
        if not (math.isfinite(control_rate) and control_rate > 0.0):
            raise InputError(f"--control-rate: must be positive, got {control_rate!r}")
        if torque is None:
            raise InputError(
                "--control-rate: needs a steer input (--history, --lean-feedback, ...)"
            )
        kwargs["control_rate"] = control_rate
    from whipple.cli.common import engine_settings

    settings = engine_settings(getattr(args, "engine_setting", []))
    if args.engine == "exact":
        engine = make_engine("exact", p, **settings) if settings else None
        code, result = _run_exact(args, p, pert, kwargs, out, engine)
        _compare_linear(args, p, pert, torque, result, plot)
        return code
    if args.engine == "mujoco" and not settings:
        sim = Simulator(p, args.profile)
    else:
        engine = make_engine(args.engine, p, profile=args.profile, **settings)
        sim = getattr(engine, "simulator", None)
        if sim is None:  # a StepEngine adapter (PyBullet, Drake, DART): the engines' writer
            code, result = _run_exact(args, p, pert, kwargs, out, engine)
            _compare_linear(args, p, pert, torque, result, plot)
            return code
    plan = sim.plan(args.speed, args.duration, perturbation=pert, **kwargs)
    from whipple.sim.inputs import LeanFeedback

    pulse = torque.history if isinstance(torque, LeanFeedback) else torque
    if isinstance(pulse, TorquePulse):
        _warn_held_pulse(pulse, float(sim.model.opt.timestep), plan)
    partial = out.with_name(out.name + ".partial")
    with lock_output(out), terminate_as_interrupt():
        # The new log is written as NAME.partial and renamed when closed; an older
        # NAME goes first, so no earlier verdict survives a run that dies.
        out.unlink(missing_ok=True)
        bar = None
        if plan.n_steps >= _PROGRESS_STEPS:
            from whipple.sim.progress import Progress

            bar = Progress(max(1, math.ceil(args.duration / _BLOCK)), "simulate")
        try:
            result = record(
                partial,
                sim,
                args.speed,
                args.duration,
                pert,
                block_duration=_BLOCK,
                on_block=(lambda _b: bar.update()) if bar is not None else None,
                **kwargs,
            )
        except BaseException as exc:
            _settle(partial, out, exc)
            raise
        _settle(partial, out, None)
    t_end = float(result.t[-1])
    engine_label = "" if args.engine == "mujoco" else f"engine {args.engine}, "
    if result.fallen:
        state = f"fell at t = {result.fall_time:.4f} s"
    else:
        state = f"{result.status} {t_end:.4f} s"
    print(
        f"simulate: {p.name} at {args.speed:g} m/s, {pert.label}{_input_text(torque)}, "
        f"{engine_label}profile {args.profile}: "
        f"{state}; final roll {result['roll'][-1]:+.4f} rad, speed {result['speed'][-1]:.4f} "
        f"m/s; {len(result.t)} records in {result.wall_time:.2f} s -> {out}"
    )
    for warning in result.warnings:
        print(f"simulate: warning: {warning}", file=sys.stderr)
    _compare_linear(args, p, pert, torque, result, plot)
    return 1 if result.status == "suspect" else 0


def _steer_input(args: argparse.Namespace):
    """The steer-torque input of the options (:mod:`whipple.sim.inputs`), or ``None``.

    ``--torque-pulse`` or ``--history`` (shaping ``--steer-torque``, default 0.1 N m; a
    constant with ``--steer-torque`` alone), plus ``--lean-feedback``'s law.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    from whipple.sim.inputs import LeanFeedback, TorqueHistory, TorquePulse

    torque = None
    if args.torque_pulse is not None:
        amp, start, dur = args.torque_pulse
        if not all(math.isfinite(x) for x in (amp, start, dur)) or dur <= 0.0:
            raise InputError("--torque-pulse: need finite TORQUE, START and positive DURATION")
        torque = TorquePulse(amp, start, dur)
    history = getattr(args, "history", None)
    size = getattr(args, "steer_torque", None)
    if size is not None and not math.isfinite(size):
        raise InputError(f"--steer-torque: must be a finite number of N m, got {size!r}")
    if history is not None or size is not None:
        if torque is not None:
            other = "--history" if history is not None else "--steer-torque"
            raise InputError(f"{other}: cannot be combined with --torque-pulse")
        torque = TorqueHistory(history or "step", 0.1 if size is None else size)
        if size is not None and torque.history.absolute:
            print(
                f"simulate: warning: --steer-torque: unused, the table {torque.spec} gives "
                "the torque in N m",
                file=sys.stderr,
            )
    k_phi, k_phidot = getattr(args, "lean_feedback", None) or (0.0, 0.0)
    if k_phi or k_phidot:
        torque = LeanFeedback(k_phi, k_phidot, history=torque)
    return torque


def _input_text(torque) -> str:
    """``, steer torque ...`` for the summary line ('' without an input)."""
    if torque is None:
        return ""
    from whipple.sim.inputs import input_label

    return f", steer torque {input_label(torque)}"


def _check_plot(args: argparse.Namespace):
    """``--plot``'s path, checked before anything runs (needs ``--linear``), or ``None``."""
    plot = getattr(args, "plot", None)
    if plot is None:
        return None
    if not getattr(args, "linear", False):
        raise InputError("--plot: draws the --linear comparison; give --linear as well")
    from whipple.cli.common import check_figure_out

    return check_figure_out(plot, "--plot")


def _compare_linear(args: argparse.Namespace, p, pert, torque, result, plot) -> None:
    """With ``--linear``: the linear response to the same start and input, the RMS
    differences printed (and drawn to ``--plot``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    p : ParameterSet
        The bicycle.
    pert : Perturbation
        The start.
    torque : callable or None
        The steer input (N m).
    result : Trace
        The engine's run.
    plot : Path or None
        The checked ``--plot`` file.
    """
    if not getattr(args, "linear", False):
        return
    from whipple.sim.theory import linear_comparison

    cmp = linear_comparison(p, args.speed, result, pert, torque)
    cells = []
    for name in ("roll", "steer"):
        c = cmp[name]
        cells.append(
            f"{name} {c['rms']:.3g} rad RMS = {100 * c['relative']:.3g} % of the linear peak "
            f"{c['peak']:.4g} rad"
        )
    tq = cmp["steer_torque"]
    print(
        f"simulate: linear response (Meijaard 2007) from the same start on the same input, "
        f"{len(result.t)} records to {float(result.t[-1]):.4f} s: {args.engine} - linear: "
        + "; ".join(cells)
        + f"; steer torque {tq['rms']:.3g} N m RMS"
    )
    if plot is not None:
        from whipple.pictures.save import save_figure
        from whipple.pictures.steady_plots import plot_linear_comparison

        title = f"{p.name} at {args.speed:g} m/s, {pert.label}{_input_text(torque)}"
        fig = plot_linear_comparison(result, cmp["linear"], args.engine, title)
        save_figure(fig, plot, "--plot")
        print(f"simulate: wrote {plot}")


def _run_exact(
    args: argparse.Namespace, p, pert, kwargs: dict, out: Path, engine=None
) -> tuple[int, Any]:
    """``--engine exact`` (or an engine without a MuJoCo simulator, ``engine``): the run
    written by :func:`whipple.sim.engines.record_run`, logged like a MuJoCo run; returns
    the exit status and the run.

    A failure of the integration (``SolverError``; ``SingularConfiguration`` where the
    front wheel lies flat) keeps the log of the records computed so far,
    closed with ``result.status = "error"``, and propagates: exit 3, one line.
    """
    from whipple.sim.engines import ExactEngine, record_run
    from whipple.sim.outlock import lock_output
    from whipple.sim.signals import terminate_as_interrupt

    engine = ExactEngine(p) if engine is None else engine
    _check_exact_records(args.duration, kwargs["record_rate"])
    partial = out.with_name(out.name + ".partial")
    with lock_output(out), terminate_as_interrupt():
        out.unlink(missing_ok=True)
        try:
            result = record_run(
                partial, engine, args.speed, args.duration, pert, block_duration=_BLOCK, **kwargs
            )
        except BaseException as exc:
            _settle(partial, out, exc)
            raise
        _settle(partial, out, None)
    t_end = float(result.t[-1])
    state = f"fell at t = {result.fall_time:.4f} s" if result.fallen else f"completed {t_end:.4f} s"
    if isinstance(engine, ExactEngine):
        how = f"engine exact (DOP853 {engine.rtol:g})"
    else:
        settings = getattr(engine, "settings", dict)()
        how = f"engine {engine.name} ({', '.join(f'{k} {v}' for k, v in settings.items())})"
    print(
        f"simulate: {p.name} at {args.speed:g} m/s, {pert.label}"
        f"{_input_text(kwargs.get('steer_torque'))}, {how}: {state}; "
        f"final roll {result['roll'][-1]:+.4f} rad, speed "
        f"{result['speed'][-1]:.4f} m/s; {len(result.t)} records in {result.wall_time:.2f} s "
        f"-> {out}"
    )
    return 0, result


def _warn_held_pulse(torque, dt: float, plan) -> None:
    """One warning line when the steps do not deliver the pulse's impulse.

    Parameters
    ----------
    torque : TorquePulse
        The ``--torque-pulse`` (N m, s).
    dt : float
        The profile's time step (s).
    plan : Plan
        Of the run (:meth:`whipple.sim.rollout.Simulator.plan`).
    """
    from whipple.sim.inputs import held_impulse

    end = plan.n_steps * dt  # the run's end (s): a pulse past it is cut there
    asked = torque.torque * min(torque.duration, max(0.0, end - torque.start))
    applied = held_impulse(torque, dt, max(plan.n_ctl, 1), plan.n_steps)
    if abs(applied - asked) > 1e-9 * abs(asked) + 1e-15:
        n = round(applied / (torque.torque * dt)) if torque.torque else 0
        print(
            f"simulate: warning: --torque-pulse: {torque.duration:g} s at a {dt:g} s step "
            f"acts on {n} step{'' if n == 1 else 's'}: an impulse of {applied:.6g} N m s for "
            f"the {asked:.6g} asked (give a start and duration in whole steps of {dt:g} s)",
            file=sys.stderr,
        )


def _check_exact_records(duration: float, record_rate: float) -> None:
    """Refuse an exact-engine run whose records would not fit the memory guard.

    The guard of the MuJoCo engine (:meth:`whipple.sim.rollout.Simulator.plan`), applied
    before ``--out`` is touched, with a record of 8 coordinates and 8 rates.

    Parameters
    ----------
    duration : float
        Simulated time (s).
    record_rate : float
        Records per second (Hz).
    """
    from whipple.sim.rollout import _MAX_TRACE_BYTES, record_bytes

    n_records = math.floor(duration * record_rate) + 2
    size = n_records * record_bytes(8, 8)
    if size > _MAX_TRACE_BYTES:
        raise InputError(
            f"--duration: {duration:g} s at {record_rate:g} Hz would hold "
            f"{size / 2**30:.1f} GiB of records (limit {_MAX_TRACE_BYTES / 2**30:g} GiB); "
            "lower --duration or --record-rate"
        )


def _settle(partial: Path, out: Path, exc: BaseException | None) -> None:
    """Give the log written as ``partial`` its name ``out``, if it was closed.

    A finished run, or one stopped with its log closed (Ctrl-C, SIGTERM, a breakdown:
    ``log info`` says INTERRUPTED), is renamed to ``out``. A log whose writer failed (a
    full disk, an ``OSError``) or that has no closing magic stays ``NAME.partial``, the
    name the error message gives; no ``out`` is left that ``log info`` calls INCOMPLETE.

    Parameters
    ----------
    partial : Path
        The log as written.
    out : Path
        Its final name (removed before the run).
    exc : BaseException or None
        What ended the run (``None``: it finished).
    """
    from whipple.sim.mcapstream import MAGIC

    if not partial.exists():
        return
    if exc is None or not isinstance(exc, (OSError, MemoryError)):
        try:
            with open(partial, "rb") as fh:
                fh.seek(max(0, partial.stat().st_size - len(MAGIC)))
                closed = fh.read() == MAGIC
        except OSError:
            closed = False
        if closed:
            os.replace(partial, out)


#: Simulated seconds per log block (flush) of ``simulate``.
_BLOCK = 0.5
#: Runs of at least this many steps (about 5 s of CPU) show progress on stderr.
_PROGRESS_STEPS = 1_000_000
