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

from whipple.cli.common import add_bike_argument, check_out, load_bike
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
        choices=("mujoco", "exact"),
        help="what is rolled out: the MuJoCo model (default) or the exact nonlinear Whipple "
        "model (whipple.nonlinear; same log topics and fields; --profile is ignored)",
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
    torque = None
    if args.torque_pulse is not None:
        amp, start, dur = args.torque_pulse
        if not all(math.isfinite(x) for x in (amp, start, dur)) or dur <= 0.0:
            raise InputError("--torque-pulse: need finite TORQUE, START and positive DURATION")
        torque = TorquePulse(amp, start, dur)
    from whipple.sim.outlock import lock_output
    from whipple.sim.rollout import Simulator
    from whipple.sim.signals import terminate_as_interrupt

    kwargs = {
        "record_rate": args.record_rate,
        "steer_torque": torque,
        "fall_angle": args.fall_angle,
    }
    if args.engine == "exact":
        return _run_exact(args, p, pert, kwargs, out)
    sim = Simulator(p, args.profile)
    plan = sim.plan(args.speed, args.duration, perturbation=pert, **kwargs)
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
        finally:
            if partial.exists():
                os.replace(partial, out)
    t_end = float(result.t[-1])
    if result.fallen:
        state = f"fell at t = {result.fall_time:.4f} s"
    else:
        state = f"{result.status} {t_end:.4f} s"
    print(
        f"simulate: {p.name} at {args.speed:g} m/s, {pert.label}, profile {args.profile}: "
        f"{state}; final roll {result['roll'][-1]:+.4f} rad, speed {result['speed'][-1]:.4f} "
        f"m/s; {len(result.t)} records in {result.wall_time:.2f} s -> {out}"
    )
    for warning in result.warnings:
        print(f"simulate: warning: {warning}", file=sys.stderr)
    return 1 if result.status == "suspect" else 0


def _run_exact(args: argparse.Namespace, p, pert, kwargs: dict, out: Path) -> int:
    """``--engine exact``: the exact model's run, logged like a MuJoCo run.

    A failure of the integration (``SolverError``; ``SingularConfiguration`` where the
    front wheel turns across the frame) keeps the log of the records computed so far,
    closed with ``result.status = "error"``, and propagates: exit 3, one line.
    """
    from whipple.sim.engines import ExactEngine, record_run
    from whipple.sim.outlock import lock_output
    from whipple.sim.signals import terminate_as_interrupt

    engine = ExactEngine(p)
    partial = out.with_name(out.name + ".partial")
    with lock_output(out), terminate_as_interrupt():
        out.unlink(missing_ok=True)
        try:
            result = record_run(
                partial, engine, args.speed, args.duration, pert, block_duration=_BLOCK, **kwargs
            )
        finally:
            if partial.exists():
                os.replace(partial, out)
    t_end = float(result.t[-1])
    state = f"fell at t = {result.fall_time:.4f} s" if result.fallen else f"completed {t_end:.4f} s"
    print(
        f"simulate: {p.name} at {args.speed:g} m/s, {pert.label}, engine exact "
        f"(DOP853 {engine.rtol:g}): {state}; final roll {result['roll'][-1]:+.4f} rad, speed "
        f"{result['speed'][-1]:.4f} m/s; {len(result.t)} records in {result.wall_time:.2f} s "
        f"-> {out}"
    )
    return 0


#: Simulated seconds per log block (flush) of ``simulate``.
_BLOCK = 0.5
#: Runs of at least this many steps (about 5 s of CPU) show progress on stderr.
_PROGRESS_STEPS = 1_000_000
