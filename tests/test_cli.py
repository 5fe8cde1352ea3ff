"""The ``whipple`` command's contract: JSON output, exit codes, one-line errors."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from whipple.cli import main, parse_speeds


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_stability_json_benchmark(capsys, meijaard2007):
    code, out, err = run(capsys, "stability", "--bike", "benchmark", "--json")
    assert code == 0 and err == ""
    d = json.loads(out)
    assert abs(d["weave_speed"] - meijaard2007["speeds"]["weave"]) < 1e-10
    assert abs(d["capsize_speed"] - meijaard2007["speeds"]["capsize"]) < 1e-10
    assert d["stable_range"] == [d["weave_speed"], d["capsize_speed"]]


def test_stability_json_nowhere_stable(capsys, tmp_path):
    from whipple.linear.parameters import load

    f = tmp_path / "neg.toml"
    lines = ["[parameters]"] + [f"{k} = {v!r}" for k, v in load("benchmark").values.items()]
    f.write_text("\n".join(lines).replace("c = 0.08", "c = -0.08"))
    code, out, _ = run(capsys, "stability", "--bike", str(f), "--json")
    d = json.loads(out)
    assert code == 0 and d["stable_range"] is None


def test_stability_text(capsys):
    code, out, _ = run(capsys, "stability", "--bike", "assignment")
    assert code == 0
    assert "self-stable range: 4.301611 m/s (limited by RH = 0) to 6.057011 m/s" in out


def test_eig_json(capsys, meijaard2007):
    code, out, _ = run(capsys, "eig", "--bike", "benchmark", "--speeds", "0:10:11", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["modes"] == ["weave", "weave", "capsize", "castor"]
    assert d["speeds"] == list(np.linspace(0, 10, 11))
    lam = np.array(d["eigenvalues"])  # (speed, mode, [re, im])
    assert lam.shape == (11, 4, 2)
    row5 = meijaard2007["eigenvalues_table2"]["rows"][4]
    np.testing.assert_allclose(lam[5, 0], [row5[2], row5[3]], atol=1e-12)
    np.testing.assert_allclose(lam[5, 2], [row5[1], 0.0], atol=1e-12)


def test_eig_text(capsys):
    code, out, _ = run(capsys, "eig", "--bike", "benchmark", "--speeds", "5")
    assert code == 0 and "-0.775342 +- 4.464868j" in out


def test_plot_eig_writes_png(capsys, tmp_path):
    out = tmp_path / "eig.png"
    code, _, _ = run(capsys, "plot", "eig", "--bike", "benchmark", "--out", str(out))
    assert code == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000


_SIM = ["simulate", "--bike", "benchmark", "--speed", "5", "--out", "x.mcap"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["stability", "--bike", "nosuch"], "whipple: bike: no built-in bicycle or file named"),
        (["eig", "--bike", "benchmark", "--speeds", "1:2"], "whipple: speeds: expected"),
        (["eig", "--bike", "benchmark", "--speeds", "1,nan"], "whipple: speeds: all speeds"),
        (["eig", "--bike", "benchmark", "--speeds", "0:1:0"], "whipple: speeds: count must"),
        (["eig", "--bike", "benchmark"], "whipple: the following arguments are required: --speeds"),
        (["stability"], "whipple: the following arguments are required: --bike"),
        (["plot", "eig", "--bike", "benchmark", "--out", "x.jpg"], "whipple: --out: must end in"),
        (
            ["plot", "eig", "--bike", "benchmark", "--out", "/no/such/dir/x.png"],
            "whipple: --out: directory '/no/such/dir' does not exist",
        ),
        (["frobnicate"], "whipple: argument command: invalid choice"),
        (["eig", "--bike", "benchmark", "--speeds", "1e300"], "whipple: speeds: |v| must be at"),
        (
            ["plot", "eig", "--bike", "benchmark", "--speeds", "5", "--out", "x.png"],
            "whipple: speeds: a plot needs at least two",
        ),
        (
            [*_SIM, "--record-rate", "1e6"],
            "whipple: record_rate: at most one record per time step",
        ),
        (
            [*_SIM, "--duration", "1e9", "--record-rate", "1e4"],
            "whipple: duration: 1e+09 s at 10000 Hz would hold",
        ),
    ],
)
def test_bad_input_one_line_exit_2(capsys, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    assert err.startswith(message), err
    assert err.count("\n") == 1
    assert not any(tmp_path.iterdir())  # bad input writes nothing


def test_parse_speeds():
    np.testing.assert_array_equal(parse_speeds("1, 2.5,4"), [1.0, 2.5, 4.0])
    np.testing.assert_array_equal(parse_speeds("0:10:3"), [0.0, 5.0, 10.0])


def test_console_script_installed():
    # The entry point of pyproject.toml, installed beside this interpreter.
    script = Path(sys.executable).with_name("whipple")
    exe = str(script) if script.exists() else shutil.which("whipple")
    assert exe is not None, "the whipple console script is not installed"
    proc = subprocess.run(
        [exe, "stability", "--bike", "benchmark", "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert json.loads(proc.stdout)["stable_range"][0] == pytest.approx(4.2923825363, abs=1e-9)


def test_failure_while_running_exits_3_with_one_line_and_keeps_the_log(capfd, tmp_path):
    # A roll-rate kick of 1e6 rad/s blows the simulation up at once: MuJoCo's warnings
    # become one SimulationError line (not MuJoCo's own printout), status 3, and the
    # log written so far stays readable.
    from whipple.sim.mcaplog import read_log

    out = tmp_path / "k.mcap"
    code, _, err = run(  # capfd: also what MuJoCo's C code would print
        capfd, "simulate", "--bike", "benchmark", "--speed", "5", "--duration", "1",
        "--kick", "1e6", "--out", str(out),
    )  # fmt: skip
    assert code == 3
    assert err.startswith("whipple: SimulationError: MuJoCo warning") and err.count("\n") == 1
    assert "WHIPPLE_DEBUG=1" in err
    log = read_log(out)
    assert log.metadata["result"]["status"] == "error" and log.eigenvalues is not None
