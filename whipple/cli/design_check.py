"""``whipple design mujoco-check``: the MuJoCo checks of ``docs/design.md``.

Writes ``mujoco_check.json`` and the figures ``mujoco_widened.png``, ``mujoco_special.png``
and ``mujoco_steer_torque.png`` (default folder ``mujoco-check``; ``--out docs/design``
regenerates the documentation's).
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``whipple design mujoco-check`` (importing nothing heavy: every
    ``whipple`` command builds this parser)."""
    from whipple.models.profiles import PROFILES  # light: no numerics

    p.add_argument("--profile", default="accurate",
                   help=f"MuJoCo simulation profile: {', '.join(sorted(PROFILES))}")  # fmt: skip
    p.add_argument(
        "--out",
        type=Path,
        default=Path("mujoco-check"),
        help="output folder (docs/design regenerates the pages' figures)",
    )
    p.set_defaults(func=run)


def main(argv: Sequence[str] | None = None) -> int:
    """Parse the options and run (``python -m whipple.cli.design_check``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(ap)
    return run(ap.parse_args(argv))


def run(args: argparse.Namespace) -> int:
    """Write ``mujoco_check.json`` and the figures into ``args.out``."""
    from whipple.cli.common import check_out
    from whipple.compare.design_check import CHECK_SETTINGS, DESIGN_DIR, markdown_table, run_all
    from whipple.pictures.design_plots import mujoco_check_figures
    from whipple.pictures.save import save_figure

    if args.out is None:
        args.out = DESIGN_DIR
    check_out(args.out, kind="dir")
    t0 = time.perf_counter()
    res = run_all(args.profile)
    checks, st = res["checks"], res["steer_torque"]
    args.out.mkdir(parents=True, exist_ok=True)
    for name, fig in mujoco_check_figures(checks, st).items():
        save_figure(fig, args.out / name, dpi=120)
    record = {
        "generated_by": "whipple design mujoco-check",
        "profile": args.profile,
        "settings": asdict(CHECK_SETTINGS),
        "wall_time": time.perf_counter() - t0,
        "designs": {k: c.as_dict() for k, c in checks.items()},
        "steer_torque": st.as_dict(),
    }
    (args.out / "mujoco_check.json").write_text(json.dumps(record, indent=1, allow_nan=False))
    for name, c in checks.items():
        print(f"\n{name} {c.stable_ranges}\n{markdown_table(c)}")
    for ch in ("roll", "steer"):
        print(
            f"{ch}: peak {st.peak(ch):.4g} rad, max diff {st.relative_difference(ch):.3%}, "
            f"zoh {st.relative_difference(ch, 'zoh'):.2e}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
