"""``--engine-setting KEY=VALUE``: an engine's own settings from the command line."""

from __future__ import annotations

import pytest

from whipple.cli import main
from whipple.cli.common import engine_settings
from whipple.linear.parameters import load
from whipple.sim.engines import make_engine


def test_values_are_read_as_numbers_booleans_none_or_text():
    got = engine_settings(["timestep=1e-4", "iterations=50", "recentre=false", "device=none",
                           "solver=sap", "tyre-half-width=2e-4"])  # fmt: skip
    assert got == {"timestep": 1e-4, "iterations": 50, "recentre": False, "device": None,
                   "solver": "sap", "tyre_half_width": 2e-4}  # fmt: skip
    assert isinstance(got["iterations"], int) and isinstance(got["timestep"], float)


@pytest.mark.parametrize(
    ("items", "message"),
    [
        (["timestep"], "--engine-setting: must be KEY=VALUE, got 'timestep'"),
        (["=1"], "--engine-setting: must be KEY=VALUE, got '=1'"),
        (["a=1", "a=2"], "--engine-setting: a given twice"),
        (["timestep=nan"], "--engine-setting: timestep must be finite, got 'nan'"),
        (["profile=fast"], "--engine-setting: the profile is --profile's"),
    ],
)
def test_bad_items_are_one_line_errors(items, message):
    with pytest.raises(ValueError) as err:
        engine_settings(items)
    assert str(err.value) == message


def test_make_engine_checks_the_type_of_each_setting():
    p = load("benchmark")
    with pytest.raises(ValueError, match=r"^chunk: must be a number for engine 'mjx', got 'x'$"):
        make_engine("mjx", p, chunk="x")
    with pytest.raises(ValueError, match=r"^recentre: must be true or false for engine 'mjwarp'"):
        make_engine("mjwarp", p, recentre=1.0)
    with pytest.raises(ValueError, match=r"^timestep: not a setting of engine 'mujoco'"):
        make_engine("mujoco", p, timestep=1e-3)


def test_simulate_passes_the_settings_to_the_engine(tmp_path, capsys):
    """The exact engine at rtol 1e-8 (its summary line names it), and a refused key
    (exit 2, one line naming it) before anything is written."""
    out = tmp_path / "e.mcap"
    argv = ["simulate", "--speed", "5", "--duration", "0.2", "--out", str(out)]
    assert main([*argv, "--engine", "exact", "--engine-setting", "rtol=1e-8"]) == 0
    assert "engine exact (DOP853 1e-08)" in capsys.readouterr().out and out.exists()
    bad = tmp_path / "bad.mcap"
    code = main([*argv[:-1], str(bad), "--engine", "exact", "--engine-setting", "step=1"])
    assert code == 2 and not bad.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["whipple: step: not a setting of engine 'exact' (settings: rtol, atol)"]


def test_simulate_sets_a_step_engines_time_step(tmp_path, capsys):
    pytest.importorskip("pydrake")
    from whipple.sim.mcaplog import read_log

    out = tmp_path / "d.mcap"
    argv = ["simulate", "--speed", "5", "--duration", "0.1", "--out", str(out),
            "--engine", "drake", "--engine-setting", "timestep=2e-4"]  # fmt: skip
    assert main(argv) == 0
    assert "engine drake (timestep 0.0002," in capsys.readouterr().out
    assert read_log(out).metadata["run"]["profile"]["timestep"] == 2e-4
