"""Provenance of a run: git revision of the working tree and library versions."""

from __future__ import annotations

import functools
import subprocess
from pathlib import Path

__all__ = ["git_revision"]


@functools.cache
def git_revision() -> str:
    """Git revision of the repository holding this package (``"unknown"`` outside git).

    Returns
    -------
    str
        The commit hash, with ``-dirty`` appended when tracked files are modified, or
        ``"uncommitted"`` in a repository without commits.
    """
    root = Path(__file__).resolve().parent.parent
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=5
        )
        if rev.returncode != 0:
            inside = subprocess.run(
                ["git", "rev-parse", "--is-inside-work-tree"],
                cwd=root,
                capture_output=True,
                text=True,
                timeout=5,
            )
            return "uncommitted" if inside.returncode == 0 else "unknown"
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=5,
        )
        return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"
