"""Regenerate the MJCF files of the built-in bicycles kept in ``models/``.

Usage::

    python -m whipple.models.generate          # rewrite models/benchmark.xml, models/assignment.xml
    python -m whipple.models.generate --check  # exit 1 if a file is out of date

The files use the ``accurate`` profile and are meant for MuJoCo's viewer
(``python -m mujoco.viewer --mjcf models/benchmark.xml``); the ``rolling`` keyframe starts
the bicycle at 5 m/s with a small roll-rate kick. Simulations build their models in
memory with :func:`models.mjcf.build` and do not read these files.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from whipple.linear.parameters import load

from .mjcf import build_mjcf

__all__ = ["GENERATED", "PROFILE", "expected", "main"]

#: Built-in bicycles whose MJCF is kept in the repository.
GENERATED: tuple[str, ...] = ("benchmark", "assignment")
#: Profile of the kept files.
PROFILE = "accurate"
_DIR = Path(__file__).resolve().parent


def expected() -> dict[Path, str]:
    """The file paths and the text each must have."""
    return {_DIR / f"{name}.xml": build_mjcf(load(name), PROFILE) for name in GENERATED}


def main(argv: list[str] | None = None) -> int:
    """Write (or with ``--check`` compare) the generated files; return the exit status.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default sys.argv[1:]).
    """
    ap = argparse.ArgumentParser(prog="python -m whipple.models.generate", description=__doc__)
    ap.add_argument("--check", action="store_true", help="only check that files are current")
    args = ap.parse_args(argv)
    stale = []
    for path, text in expected().items():
        current = path.read_text("utf-8") if path.exists() else None
        if current == text:
            continue
        if args.check:
            stale.append(path.name)
        else:
            path.write_text(text, "utf-8")
            print(f"wrote {path}")
    if stale:
        print(
            f"out of date: {', '.join(stale)} (run python -m whipple.models.generate)",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
