"""Helpers shared by the command-line tests: run ``whipple`` in-process, read strict JSON."""

from __future__ import annotations

import json

from whipple.cli import main


def run(capsys, *argv) -> tuple[int, str, str]:
    """Run ``whipple ARGV...`` in this process; return (exit code, stdout, stderr)."""
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def strict_json(text: str):
    """Parse JSON, failing on ``NaN``, ``Infinity`` and ``-Infinity`` (never in our output)."""

    def refuse(name: str):
        raise AssertionError(f"non-finite JSON constant {name}")

    return json.loads(text, parse_constant=refuse)
