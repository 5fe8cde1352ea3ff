"""``whipple render``: pictures of the mode shapes and movies of the complete eigenmotions.

Usage::

    whipple render --bike NAME|FILE --speeds SPEC --out DIR
                   [--mode weave|capsize|castor] [--movie] [--movie-format gif|mp4]
                   [--format png|svg|pdf] [--size WxH] [--stills N] [--quiet]

Writes into ``DIR``:

* ``modeshape_vSS.SS.png`` per speed (task d): for each mode the eigenvector as phasors,
  the displaced bicycle in rear view (lean) and top view (steer) at eight phases of one
  period (or instants over one time constant for a real mode), and lean and steer over
  that period; and ``modeshapes_vs_speed.png``, amplitude ratio and phase against speed;
* ``eigenmotion_vSS.SS.png`` per speed (``eigenmotion_vSS.SS_MODE.png`` with ``--mode``),
  task e: stills of the MuJoCo model placed on the linear eigenmotion, camera moving
  forward at ``v``, the linear prediction in green over it, and the contact paths in top
  view;
* ``contact_sheet.png``: one still per speed and mode, each mode at its largest
  deflection (exaggerated amplitudes: lean and steer up to 20° for the weave, 29° for
  the capsize and castor) from its own camera (weave from behind and above, capsize from
  behind, castor from above: :data:`pictures.render.SHEET_VIEWS`);
* with ``--movie``, ``eigenmotion_vSS.SS_MODE.gif`` (Pillow) or ``.mp4`` (needs an
  ``ffmpeg`` executable) per speed and mode, in real time at 25 frames per second.

The figures are PNG, or SVG or PDF with ``--format``. ``DIR`` is checked before any
work (its parent must exist; it is created). Progress goes to standard error, one line
per finished mode when standard error is not a terminal (``--quiet``: none).

Rendering is offscreen (``MUJOCO_GL=egl`` unless set; Mesa's software renderer without a
GPU). Without usable OpenGL the command prints one line saying what to install and exits
with status 2, like every other bad input of ``whipple``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from whipple.errors import InputError

os.environ.setdefault("MUJOCO_GL", "egl")

from typing import TYPE_CHECKING, Any

from whipple.cli.common import add_bike_argument, check_out, load_bike, parse_speeds
from whipple.pictures.save import FIGURE_SUFFIXES, save_figure

if TYPE_CHECKING:
    import numpy as np

    from whipple.pictures.figures import (
        figure_contact_sheet,
        figure_modeshapes,
        figure_shape_curves,
        figure_stills,
    )

__all__ = [
    "add_render_parser",
    "parse_size",
    "render_outputs",
    "figure_modeshapes",
    "figure_shape_curves",
    "figure_stills",
    "figure_contact_sheet",
    "main",
]

MODES = ("weave", "capsize", "castor")


def parse_size(spec: str) -> tuple[int, int]:
    """Parse ``WIDTHxHEIGHT`` (pixels).

    Raises
    ------
    ValueError
        ``size: ...`` naming the problem.
    """
    try:
        w, h = (int(x) for x in spec.lower().split("x"))
    except ValueError:
        raise InputError(f"size: expected WIDTHxHEIGHT like 640x480, got {spec!r}") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise InputError(f"size: width and height must be 16..4096 pixels, got {spec!r}")
    return w, h


def _tag(v: float) -> str:
    return f"v{v:05.2f}"


#: The figure builders live in the library (whipple.pictures.figures); re-exported here,
#: imported when first used.
_FIGURES = ("figure_contact_sheet", "figure_modeshapes", "figure_shape_curves", "figure_stills")


def __getattr__(name: str) -> Any:
    if name in _FIGURES:
        from whipple.pictures import figures

        return getattr(figures, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def render_outputs(
    p,
    speeds: Sequence[float],
    out: str | Path,
    modes: Sequence[str] = MODES,
    movie: bool = False,
    movie_format: str = "gif",
    size: tuple[int, int] = (640, 480),
    stills: int = 4,
    log=None,
    fmt: str = "png",
    progress: bool = False,
) -> dict:
    """Write every picture of ``whipple render`` (see the module docstring).

    Parameters
    ----------
    p : ParameterSet
    speeds : sequence of float
        m/s.
    out : str or Path
        Output folder (created).
    modes : sequence of str
    movie : bool
    movie_format : {'gif', 'mp4'}
    size : (int, int)
        Frame width and height (pixels).
    stills : int
        Stills per mode in each eigenmotion PNG.
    log : callable, optional
        Called with one line per file written.
    fmt : {'png', 'svg', 'pdf'}
        Format of the figures.
    progress : bool
        Show progress on standard error (:class:`whipple.cli.common.Progress`), one
        step per speed and mode.

    Returns
    -------
    dict
        ``files`` (list of Path), ``frames`` rendered, ``render_s`` seconds spent in
        rendering, ``encoder`` of the movies (or None).
    """
    import numpy as np

    from whipple.cli.common import Progress
    from whipple.pictures import render as R
    from whipple.pictures.figures import (
        figure_contact_sheet,
        figure_modeshapes,
        figure_shape_curves,
        figure_stills,
    )
    from whipple.pictures.modeshapes import complete_eigenmotion, mode_shape

    if f".{fmt}" not in FIGURE_SUFFIXES:
        raise InputError(f"--format: must be png, svg or pdf, got {fmt!r}")
    outdir = check_out(out, kind="dir")
    if movie:  # checked before the folder is created (a refused run touches nothing)
        enc = R.movie_encoders()
        if movie_format not in enc:
            raise InputError(
                f"movie: no {movie_format} encoder here (available: {', '.join(enc) or 'none'})"
            )
    R.check_gl()  # no offscreen OpenGL: refused before the folder is created
    model = R.build_render_model(p)
    try:
        outdir.mkdir(exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out: cannot create {str(out)!r} ({exc.strerror or exc})") from None
    log = log or (lambda line: None)
    written: list[Path] = []
    speeds = [float(v) for v in speeds]
    nframes, render_s, encoder = 0, 0.0, None
    thumbs: dict[tuple[float, str], tuple[np.ndarray, dict]] = {}
    from whipple.sim.kinematics import Geometry, contact_points

    geom = Geometry.from_model(model)
    with (
        R.OffscreenRenderer(model, *size) as renderer,
        Progress(len(speeds) * len(modes), "render", enabled=progress) as bar,
    ):
        for v in speeds:
            fig = figure_modeshapes(p, v, modes)
            written.append(save_figure(fig, outdir / f"modeshape_{_tag(v)}.{fmt}", close=False))
            log(str(written[-1]))
            rows = []
            for mode in modes:
                motion = complete_eigenmotion(p, mode_shape(p, v, mode))
                qpos = R.eigenmotion_qpos(model, motion)
                idx = R.sample_frames(len(motion), stills)
                t0 = time.perf_counter()
                frames = R.render_eigenmotion(p, motion, idx, text=False, renderer=renderer)
                clip = R.render_eigenmotion(p, motion, renderer=renderer) if movie else None
                # The contact sheet's still: its own amplitude, instant and camera.
                thumbs[(v, mode)] = R.render_sheet_still(p, R.sheet_motion(p, v, mode), renderer)
                render_s += time.perf_counter() - t0
                nframes += len(idx) + 1 + (len(clip) if movie else 0)
                rear, front = contact_points(geom, qpos)
                rows.append(
                    {
                        "motion": motion,
                        "frames": frames,
                        "index": idx,
                        "rear": rear,
                        "front": front,
                    }
                )
                if movie:
                    path = outdir / f"eigenmotion_{_tag(v)}_{mode}.{movie_format}"
                    encoder = R.write_movie(path, clip, fps=25.0)
                    written.append(path)
                    log(str(path))
                bar.update()
            name = f"eigenmotion_{_tag(v)}" + (f"_{modes[0]}" if len(modes) == 1 else "")
            fig = figure_stills(p, v, rows)
            written.append(save_figure(fig, outdir / f"{name}.{fmt}", close=False))
            log(str(written[-1]))
    grid = np.linspace(min(0.0, *speeds), max(10.0, *speeds), 401)
    fig = figure_shape_curves(p, grid, speeds)
    written.append(save_figure(fig, outdir / f"modeshapes_vs_speed.{fmt}", close=False))
    log(str(written[-1]))
    sheet = figure_contact_sheet(p, thumbs, speeds, modes)
    written.append(save_figure(sheet, outdir / f"contact_sheet.{fmt}", close=False))
    log(str(written[-1]))
    return {"files": written, "frames": nframes, "render_s": render_s, "encoder": encoder}


def _cmd_render(args: argparse.Namespace) -> int:
    from whipple.pictures.render import RenderUnavailableError

    check_out(args.out, kind="dir")
    p = load_bike(args.bike)
    speeds = parse_speeds(args.speeds)
    if speeds.size > 50:
        raise InputError(f"speeds: at most 50 speeds can be rendered, got {speeds.size}")
    size = parse_size(args.size)
    if not 1 <= args.stills <= 12:
        raise InputError(f"stills: must be 1..12, got {args.stills}")
    modes = (args.mode,) if args.mode else MODES
    try:
        res = render_outputs(
            p,
            speeds,
            args.out,
            modes=modes,
            movie=args.movie,
            movie_format=args.movie_format,
            size=size,
            stills=args.stills,
            log=print,
            fmt=args.format,
            progress=not args.quiet,
        )
    except RenderUnavailableError as exc:
        raise InputError(str(exc)) from None
    ms = 1000.0 * res["render_s"] / max(res["frames"], 1)
    enc = f"; movies encoded with {res['encoder']}" if res["encoder"] else ""
    print(
        f"rendered {res['frames']} frames of {size[0]}x{size[1]} in {res['render_s']:.1f} s "
        f"({ms:.0f} ms/frame){enc}",
        file=sys.stderr,
    )
    return 0


def add_render_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``whipple render`` on the sub-parsers of :func:`whipple.cli.build_parser`.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers(...)``.

    Returns
    -------
    argparse.ArgumentParser
        The ``render`` parser (its ``func`` default runs the command).
    """
    p = subparsers.add_parser(
        "render",
        help="mode-shape pictures and eigenmotion stills/movies (assignment tasks d, e)",
        description=(__doc__ or "").split("\n\n")[0],
    )
    add_bike_argument(p)
    p.add_argument(
        "--speeds",
        required=True,
        help="comma list or start:stop:count (m/s), e.g. 0,1,2,4,5,6,7,10",
    )
    p.add_argument("--out", required=True, help="output folder (created; its parent must exist)")
    p.add_argument("--mode", choices=MODES, help="only this mode (default: all three)")
    p.add_argument("--movie", action="store_true", help="also write one movie per speed and mode")
    p.add_argument(
        "--movie-format",
        choices=("gif", "mp4"),
        default="gif",
        help="gif (Pillow, default) or mp4 (needs ffmpeg on PATH)",
    )
    p.add_argument(
        "--format", choices=("png", "svg", "pdf"), default="png", help="format of the figures"
    )
    p.add_argument("--size", default="640x480", help="frame size WxH in pixels")
    p.add_argument("--stills", type=int, default=4, help="stills per mode, 1..12")
    p.add_argument("--quiet", action="store_true", help="no progress on standard error")
    p.set_defaults(func=_cmd_render)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``render`` on its own (``python -m whipple.cli.render --bike ...``)."""
    from whipple import cli

    parser = cli.Parser(prog="whipple")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=cli.Parser)
    add_render_parser(sub)
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] != "render":
        argv = ["render", *argv]
    try:
        args = parser.parse_args(argv)
        return int(args.func(args) or 0)
    except (cli.UsageError, ValueError) as exc:
        print(f"whipple: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
