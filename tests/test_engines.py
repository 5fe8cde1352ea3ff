"""The engine interface: registry, not-installed errors, ``whipple engines``, --engine.

The adapters themselves (MJX, MuJoCo Warp) are in tests/test_engines_adapters.py.
"""

from __future__ import annotations

import json

import pytest

from whipple.cli import main
from whipple.errors import InputError
from whipple.linear.parameters import load
from whipple.sim import engines
from whipple.sim.engines import (
    REGISTRY,
    EngineNotInstalled,
    describe_engines,
    make_engine,
    record_run,
)
from whipple.sim.mcaplog import read_log
from whipple.sim.state import Perturbation


@pytest.fixture(scope="module")
def bike():
    return load("benchmark")


def test_every_engine_is_listed_with_extra_version_and_defaults():
    rows = {r["name"]: r for r in describe_engines()}
    assert set(rows) == set(REGISTRY) >= {"mujoco", "exact", "mjx", "mjwarp"}
    assert rows["mujoco"]["installed"] and rows["mujoco"]["version"]
    assert rows["mjx"]["extra"] == "mjx" and "whipple-rig[mjx]" in rows["mjx"]["install"]
    assert rows["mjwarp"]["precision"] == "float32"
    for r in rows.values():
        assert isinstance(r["defaults"], dict)
        assert (r["version"] is not None) == r["installed"]


def test_an_engine_not_installed_is_one_input_error_naming_the_extra(bike, monkeypatch):
    monkeypatch.setattr(engines, "installed", lambda name: name in ("mujoco", "exact"))
    with pytest.raises(EngineNotInstalled, match=r"pip install 'whipple-rig\[mjx\]'") as exc:
        make_engine("mjx", bike)
    assert isinstance(exc.value, InputError) and "\n" not in str(exc.value)


def test_unknown_engines_and_settings_are_refused(bike):
    with pytest.raises(InputError, match="engine: must be one of"):
        make_engine("bullet-time", bike)
    with pytest.raises(InputError, match="timestep: not a setting of engine 'mujoco'"):
        make_engine("mujoco", bike, timestep=1e-3)
    assert make_engine("exact", bike, profile="fast").name == "exact"  # ignored, as before


def test_mujoco_engine_log_carries_the_engine(bike, tmp_path):
    eng = make_engine("mujoco", bike, profile="coarse")
    r = record_run(tmp_path / "m.mcap", eng, 5.0, 0.2, Perturbation.kick(0.3))
    assert r.metadata["engine"] == "mujoco"
    log = read_log(tmp_path / "m.mcap")
    assert log.complete and log.metadata["run"]["engine"] == "mujoco"
    assert log.metadata["run"]["engine_version"]


def test_cli_lists_the_engines(capsys):
    assert main(["engines"]) == 0
    text = capsys.readouterr().out
    for name in REGISTRY:
        assert name in text
    assert main(["engines", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {e["name"] for e in doc["engines"]} == set(REGISTRY)


@pytest.mark.parametrize("command", ["simulate", "compare"])
def test_cli_engine_not_installed_exits_2_with_one_line(command, monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(engines, "installed", lambda name: name in ("mujoco", "exact"))
    argv = {
        "simulate": ["simulate", "--engine", "mjwarp", "--speed", "5", "--out",
                     str(tmp_path / "a.mcap")],
        "compare": ["compare", "--bike", "benchmark", "--speeds", "5", "--engine", "mjwarp",
                    "--out", str(tmp_path / "c")],
    }[command]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "whipple-rig[mjwarp]" in err[0] and "Traceback" not in err[0]


def test_cli_unknown_engine_exits_2(capsys, tmp_path):
    assert main(["simulate", "--engine", "nope", "--speed", "5", "--out",
                 str(tmp_path / "a.mcap")]) == 2  # fmt: skip
    assert "engine: must be one of" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["pybullet", "drake", "dart"])
def test_registry_defaults_are_the_adapters_own(name):
    """The registry lists each StepEngine adapter's settings without importing it; they
    must be its constructor's defaults, every one (no setting listed that it lacks)."""
    import inspect

    from whipple.sim.engines import REGISTRY, engine_class, installed

    if not installed(name):
        pytest.skip(f"{name} is not installed")
    params = inspect.signature(engine_class(name)).parameters
    defaults = {k: v.default for k, v in params.items() if k not in ("p", "mjcf")}
    assert REGISTRY[name].defaults == defaults
