"""The README's shell examples are runnable as written.

Every ```` ```sh ```` block of ``README.md`` is run line by line, verbatim, in one
temporary folder (so later blocks see the files of earlier ones), with the console
scripts of this interpreter's environment first on ``PATH``, under ``bash -o pipefail``
(a pipe fails when any command in it does), and must exit 0. A block is marked by an
HTML comment on the line before its fence: ``<!-- not run ... -->`` skips it (``make``
targets, which build the environment itself), ``<!-- slow -->`` runs it only in the
slow set. Runnable blocks may not use option notation (``[--opt]``, ``a|b``).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.waiting import HANG_GUARD_S

README = Path(__file__).parents[1] / "README.md"
_FENCE = re.compile(r"^```sh\s*$")


@dataclass
class Block:
    """One ``sh`` block: its first line number, marker and commands."""

    line: int
    marker: str  # "", "slow" or "not run"
    commands: list[str]


def readme_blocks(text: str) -> list[Block]:
    """The ``sh`` blocks of a Markdown text, with the marker before each."""
    lines = text.splitlines()
    blocks, i = [], 0
    while i < len(lines):
        if not _FENCE.match(lines[i]):
            i += 1
            continue
        before = next((x.strip() for x in reversed(lines[:i]) if x.strip()), "")
        marker = ""
        if before.startswith("<!--"):
            marker = "not run" if "not run" in before else "slow" if "slow" in before else ""
        j = i + 1
        while not lines[j].startswith("```"):
            j += 1
        cmds = [x for x in lines[i + 1 : j] if x.strip() and not x.lstrip().startswith("#")]
        blocks.append(Block(i + 1, marker, cmds))
        i = j + 1
    return blocks


BLOCKS = readme_blocks(README.read_text("utf-8"))


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env.setdefault("MUJOCO_GL", "egl")
    env.pop("WHIPPLE_DEBUG", None)
    return env


def _run_blocks(folder: Path, blocks: list[Block], timeout: float) -> None:
    env = _env()
    for block in blocks:
        for cmd in block.commands:
            proc = subprocess.run(
                ["bash", "-o", "pipefail", "-c", cmd],
                cwd=folder,
                env=env,
                capture_output=True,
                text=True,
                timeout=timeout,
            )
            assert proc.returncode == 0, (
                f"README.md:{block.line}: {cmd!r} exited {proc.returncode}\n{proc.stderr[-2000:]}"
            )


def test_readme_has_runnable_blocks_and_marks_the_others():
    assert [b.marker for b in BLOCKS].count("") >= 2
    assert all(b.marker in ("", "slow", "not run") for b in BLOCKS)
    for b in BLOCKS:
        if b.marker == "not run":
            continue
        for cmd in b.commands:
            assert cmd.startswith("whipple "), f"README.md:{b.line}: {cmd!r}"
            assert "[" not in cmd and "..." not in cmd, f"README.md:{b.line}: notation {cmd!r}"
            assert not re.search(r"\S\|\S", cmd), f"README.md:{b.line}: a|b notation {cmd!r}"


def test_readme_quick_start_runs(tmp_path):
    """The first runnable block (the quick start), the default set's share of the next.

    Each README command is a fresh interpreter (about 1 CPU-s each, 93 CPU-s for the
    ~50 commands of the runnable blocks), so the default set runs the first block only;
    the others run in the slow set (:func:`test_readme_slow_commands_run`).
    """
    _run_blocks(tmp_path, [next(b for b in BLOCKS if b.marker == "")], timeout=HANG_GUARD_S)
    assert (tmp_path / "eig.svg").read_bytes().startswith(b"<?xml")


@pytest.mark.slow
def test_readme_slow_commands_run(tmp_path):
    """Every block that is run, fast and slow, in the README's order."""
    _run_blocks(tmp_path, [b for b in BLOCKS if b.marker != "not run"], timeout=HANG_GUARD_S)
    assert (tmp_path / "eig.svg").read_bytes().startswith(b"<?xml")
    assert (tmp_path / "run.mcap").stat().st_size > 1000
    assert (tmp_path / "report" / "report.md").is_file()
    assert (tmp_path / "pictures" / "contact_sheet.png").is_file()


def test_readme_states_costs_as_cpu_time():
    # Issue 26 item 2: "about 4 minutes" took 30 under load; the README gives CPU times
    # and what dominates.
    text = " ".join(README.read_text().split())
    assert "350 s of CPU" in text and "the nonlinear report 173 s" in text
    assert "No test asserts a wall-clock bound" in text
