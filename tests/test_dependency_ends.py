"""The tested ends of the dependency ranges (issue 26 item 21).

``constraints-oldest.txt`` pins the floor of every range in ``pyproject.toml`` (what
``make test-oldest`` installs and tests); the README states the tested range.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).parents[1]


def _floors() -> dict[str, str]:
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    return dict(re.fullmatch(r"([a-z0-9_-]+)>=([0-9.]+)", d).groups() for d in deps)


def _oldest() -> dict[str, str]:
    lines = (ROOT / "constraints-oldest.txt").read_text().splitlines()
    pins = [line.split("==") for line in lines if line and not line.startswith("#")]
    return {name: version for name, version in pins}


def _release(version: str) -> tuple[int, ...]:
    return tuple(int(x) for x in version.split("."))


def test_oldest_constraints_are_the_floors():
    floors, oldest = _floors(), _oldest()
    for name, floor in floors.items():
        assert name in oldest, name
        pinned = _release(oldest[name])
        assert pinned[: len(_release(floor))] == _release(floor), (name, floor, oldest[name])


def test_makefile_tests_both_ends():
    text = (ROOT / "Makefile").read_text()
    assert "test-oldest:" in text and "-c constraints-oldest.txt" in text
    assert "test-newest:" in text and "--upgrade" in text


def test_readme_states_the_tested_range():
    readme = " ".join((ROOT / "README.md").read_text().split())
    for name, version in _oldest().items():
        label = {"mujoco": "MuJoCo"}.get(name, name)
        assert f"{label} {version}" in readme, name
    assert "mujoco>=3.3" in readme
