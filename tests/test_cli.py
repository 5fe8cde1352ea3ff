"""The ``whipple`` command's contract: JSON output, exit codes, one-line errors."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.cli_helpers import run
from tests.waiting import HANG_GUARD_S
from whipple.cli import main, parse_speeds


def test_stability_json_benchmark(capsys, meijaard2007):
    code, out, err = run(capsys, "stability", "--bike", "benchmark", "--json")
    assert code == 0 and err == ""
    d = json.loads(out)
    assert abs(d["weave_speed"] - meijaard2007["speeds"]["weave"]) < 1e-10
    assert abs(d["capsize_speed"] - meijaard2007["speeds"]["capsize"]) < 1e-10
    assert d["stable_range"] == [d["weave_speed"], d["capsize_speed"]]


def test_stability_json_nowhere_stable(capsys, tmp_path):
    from whipple.design.loading import load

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


# --- issue 9: command-line conventions -------------------------------------------------------

WHIPPLE = str(Path(sys.executable).with_name("whipple"))
BENCH = Path(__file__).parents[1] / "linear" / "data" / "benchmark.toml"


def _sub(*argv, cwd=None, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [WHIPPLE, *argv], capture_output=True, text=True, cwd=cwd, timeout=HANG_GUARD_S, **kw
    )


def _bike_file(tmp_path, name="b.toml", **changes) -> Path:
    text = BENCH.read_text()
    for key, value in changes.items():
        text = "\n".join(
            f"{key} = {value!r}" if line.split("=")[0].strip() == key else line
            for line in text.splitlines()
        )
    f = tmp_path / name
    f.write_text(text + "\n")
    return f


def test_version(capsys):
    import whipple

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"whipple {whipple.__version__}"


def _parsers(parser):
    """Every parser under ``parser`` (sub-commands included), with its path."""
    import argparse

    todo = [("whipple", parser)]
    while todo:
        name, p = todo.pop()
        yield name, p
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                todo += [(f"{name} {k}", v) for k, v in action.choices.items()]


def test_every_help_shows_defaults():
    from whipple.cli import build_parser

    for name, p in _parsers(build_parser()):
        text = " ".join(p.format_help().split())
        for action in p._actions:
            default = action.default
            if not action.option_strings or default is None or isinstance(default, bool):
                continue
            if action.help == "==SUPPRESS==" or default == "==SUPPRESS==":
                continue
            assert (
                "default" in (action.help or "").lower()
                or (
                    f"(default: {default:g}"
                    if isinstance(default, float)
                    else f"(default: {default}"
                )
                in text
            ), (name, action.option_strings)


# Commands of this layer whose numeric options must name their unit in --help.
_UNITS = ("m/s", "(s)", "rad", "Hz", "N m", "pixels", "1/s", "dimensionless")


def test_numeric_options_name_their_units():
    from whipple.cli import build_parser

    for name, p in _parsers(build_parser()):
        if name.split()[1:2] in (["simulate"], ["compare"]):
            continue  # the simulation layer's own options (checked there)
        for action in p._actions:
            if action.type in (float,) or "speed" in action.dest:
                assert any(u in (action.help or "") for u in _UNITS), (name, action.dest)


def test_pipe_to_head_exits_0_quietly():
    proc = subprocess.run(
        f"'{WHIPPLE}' eig --bike benchmark --speeds 0:10:200001 | head -1; "
        'echo "status=${PIPESTATUS[0]}"',
        shell=True,
        executable="/bin/bash",
        capture_output=True,
        text=True,
        timeout=HANG_GUARD_S,
    )
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("bicycle: benchmark") and lines[-1] == "status=0", proc.stdout
    assert proc.stderr == ""


def _out_cases(tmp_path: Path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    adir = tmp_path / "adir"
    adir.mkdir()
    sim = ["simulate", "--speed", "5", "--duration", "0.1", "--out"]
    cases = {
        "plot eig": (["plot", "eig", "--bike", "benchmark", "--out"], "file", ".png"),
        "plot locus": (["plot", "locus", "--bike", "benchmark", "--out"], "file", ".png"),
        "plot geometry": (["plot", "geometry", "--bike", "benchmark", "--out"], "file", ".png"),
        "params": (["params", "--template", "--out"], "file", ".toml"),
        "design params": (["design", "params", "--design", "typical", "--out"], "file", ".toml"),
        "design coefficients": (
            ["design", "coefficients", "--bike", "benchmark", "--out"],
            "file",
            ".json",
        ),
        "design sensitivity": (
            ["design", "sensitivity", "--bike", "benchmark", "--out"],
            "file",
            ".csv",
        ),
        "design optimise": (
            ["design", "optimise", "--bike", "benchmark", "--out"],
            "file",
            ".toml",
        ),
        "render": (["render", "--bike", "benchmark", "--speeds", "5", "--out"], "dir", ""),
        "simulate": (sim, "file", ".mcap"),
        "compare": (["compare", "--bike", "benchmark", "--speeds", "5", "--out"], "dir", ""),
    }
    return afile, adir, cases


@pytest.mark.parametrize(
    "command",
    [
        "plot eig",
        "plot locus",
        "plot geometry",
        "params",
        "design params",
        "design coefficients",
        "design sensitivity",
        "design optimise",
        "render",
        "simulate",
        "compare",
    ],
)
def test_unwritable_out_is_bad_input_naming_out(capsys, tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    afile, adir, cases = _out_cases(tmp_path)
    argv, kind, suffix = cases[command]
    bad = [
        f"/proc/x{suffix}",  # a virtual file system
        str(tmp_path / "missing" / f"x{suffix}"),  # a missing parent
        str(afile / f"x{suffix}"),  # a file where a directory is wanted
        str(afile) if kind == "dir" else str(adir / "x") if suffix else str(adir),
    ]
    if kind == "file":
        bad.append(str(adir))  # a directory where a file is wanted
    before = sorted(tmp_path.rglob("*"))
    for out in bad:
        code, stdout, err = run(capsys, *argv, out)
        assert code == 2, (out, err)
        assert err.startswith("whipple: --out: ") and err.count("\n") == 1, err
        assert stdout == ""
    assert sorted(tmp_path.rglob("*")) == before  # refused before any work


def test_out_dash_is_stdout_for_one_stream_and_refused_otherwise(capsys, tmp_path):
    code, out, err = run(capsys, "design", "coefficients", "--bike", "benchmark", "--out", "-")
    assert code == 0 and json.loads(out)["level"] == "benchmark"
    assert "stable range" in err  # the readable lines move to stderr
    code, out, _ = run(capsys, "design", "sensitivity", "--bike", "benchmark", "--out", "-")
    assert code == 0 and out.startswith("parameter,unit") and len(out.splitlines()) == 27
    code, out, _ = run(capsys, "params", "--template", "--out", "-")
    assert code == 0 and out.startswith("# Parameter file")
    for argv in (
        ["plot", "eig", "--bike", "benchmark"],
        ["design", "params", "--design", "typical"],
        ["render", "--bike", "benchmark", "--speeds", "5"],
    ):
        code, out, err = run(capsys, *argv, "--out", "-")
        assert code == 2 and out == "" and err.startswith("whipple: --out: '-' (standard output)")


def test_warnings_are_one_line_each_without_source_paths(tmp_path):
    from whipple.linear.parameters import InertiaWarning, load

    f = _bike_file(tmp_path, IByy=12.2)  # breaks the triangle inequality by 1.6 %
    proc = _sub("stability", "--bike", str(f), "--json")
    assert proc.returncode == 0 and json.loads(proc.stdout)
    err = proc.stderr.splitlines()
    assert err == [
        "whipple: warning: parameter 'IByy': inertia of body B breaks the triangle inequality "
        "by 1.64 % of its largest principal moment (accepted, within 5 %)"
    ]
    with pytest.warns(InertiaWarning):  # the library keeps Python warnings
        load(f)
    # MuJoCo's model needs the pitch inertia moved: InertiaAdjustedWarning, one line too.
    proc = _sub("simulate", "--bike", str(f), "--speed", "5", "--duration", "0.2",
                "--out", str(tmp_path / "w.mcap"))  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    err = proc.stderr.splitlines()
    assert len(err) == 2 and all(
        line.startswith("whipple: warning: parameter 'IByy'") for line in err
    )
    assert "for MuJoCo" in err[1] and ".py" not in proc.stderr


def test_warnings_in_process_do_not_leak(capsys, tmp_path):
    import warnings

    f = _bike_file(tmp_path, IByy=12.2)
    shown = warnings.showwarning
    code, _, err = run(capsys, "eig", "--bike", str(f), "--speeds", "5")
    assert code == 0 and err.startswith("whipple: warning: parameter 'IByy'")
    assert warnings.showwarning is shown


def test_all_missing_and_unknown_keys_in_one_line(capsys, tmp_path):
    f = tmp_path / "m.toml"
    f.write_text("[parameters]\nw = 1.02\nfoo = 2\nbar = 3\n")
    code, _, err = run(capsys, "stability", "--bike", str(f))
    assert code == 2 and err.count("\n") == 1
    assert err.startswith("whipple: parameters: missing 'c', 'lambda', 'g', 'rR'")
    assert "'IFyy'; unknown 'foo', 'bar'" in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["stability", "--bike", "{tmp}"], "whipple: bike: {tmp} is a directory"),
        # An F1 design is a bicycle --bike takes (issue 13): tests/test_assemblies.py.
        (
            ["eig", "--bike", "{p17}", "--speeds", "5"],
            "whipple: bike: {p17} is a 17-parameter (Papadopoulos) file, not a benchmark "
            "parameter file; only 'whipple design coefficients --bike FILE' takes it",
        ),
        (
            ["design", "params", "--design", "{bench}", "--out", "o.toml"],
            "whipple: design: {bench} is a benchmark parameter file, not an F1 physical "
            "design; --bike takes it",
        ),
        (
            ["design", "params", "--design", "{p17}", "--out", "o.toml"],
            "whipple: design: {p17} is a 17-parameter (Papadopoulos) file, not an F1",
        ),
    ],
)
def test_wrong_kind_of_file_says_what_it_is(capsys, tmp_path, monkeypatch, argv, message):
    from whipple.design import papadopoulos as pap
    from whipple.design.loading import load

    p17 = tmp_path / "q.toml"
    p17.write_text(pap.to_toml(pap.from_parameter_set(load("benchmark"))))
    names = {
        "tmp": str(tmp_path),
        "typical": str(Path(__file__).parents[1] / "linear/data/typical_design.toml"),
        "p17": str(p17),
        "bench": str(BENCH),
    }
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *(a.format(**names) for a in argv))
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith(message.format(**names)), err


def test_template_is_complete_commented_and_loads_back(capsys, tmp_path):
    from whipple.linear.parameters import PARAMETER_NAMES, load, template_text

    data = Path(__file__).parents[1] / "linear" / "data" / "template.toml"
    assert data.read_text() == template_text()  # the shipped copy is current
    out = tmp_path / "mine.toml"
    code, stdout, _ = run(capsys, "params", "--template", "--out", str(out))
    assert code == 0 and stdout.strip() == str(out)
    text = out.read_text()
    assert all(f"\n{k} = " in text for k in PARAMETER_NAMES)
    table = text.split("[parameters]\n")[1].splitlines()
    assert len(table) == len(PARAMETER_NAMES) and all("  # " in line for line in table)
    p = load(out)
    assert p.values == load("benchmark").values and p.name == "my bicycle"
    code, stdout, _ = run(capsys, "params", "--bike", "assignment")
    assert code == 0
    f = tmp_path / "a.toml"
    f.write_text(stdout)
    assert load(f).values == load("assignment").values
    code, _, err = run(capsys, "params")
    assert code == 2 and err == "whipple: params: give either --template or --bike\n"


def test_modified_builtin_gets_provenance_from_its_file(capsys, tmp_path):
    from whipple.design.loading import load

    f = _bike_file(tmp_path, "mine.toml", mB=90.0)  # keeps name = "benchmark"
    p = load(f)
    assert p.name == "benchmark (modified)" and p.doi == ""
    assert p.source == f"{f} (values differ from the built-in 'benchmark')"
    assert p.digest != load("benchmark").digest and len(p.digest) == 12
    assert load(_bike_file(tmp_path, "same.toml")).digest == load("benchmark").digest
    _, out, _ = run(capsys, "stability", "--bike", str(f), "--json")
    d = json.loads(out)
    assert d["bike"] == {"name": "benchmark (modified)", "file": str(f), "digest": p.digest}
    assert "Meijaard" not in d["source"]
    _, out, _ = run(capsys, "stability", "--bike", str(f))
    assert (
        out.splitlines()[0] == f"bicycle: benchmark (modified) (file {f}, values sha256 {p.digest})"
    )
    _, out, _ = run(capsys, "stability", "--bike", "benchmark", "--json")
    bench = {"name": "benchmark", "file": None, "digest": load("benchmark").digest}
    assert json.loads(out)["bike"] == bench


@pytest.mark.parametrize(
    "argv",
    [
        ["eig", "--bike", "benchmark", "--speeds", "-5,5"],
        ["eig", "--bike", "benchmark", "--speeds", "-10:10:21", "--json"],
        ["plot", "eig", "--bike", "benchmark", "--speeds", "-10:0:11", "--out", "x.png"],
        ["matrices", "--bike", "benchmark", "--speed", "-5"],
    ],
)
def test_negative_speeds_refused(capsys, tmp_path, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "must be >= 0" in err or "must be a speed in [0," in err, err
    assert not any(tmp_path.iterdir())


def test_matrices_json_and_text(capsys, meijaard2007):
    from whipple.design.loading import load
    from whipple.linear.canonical import canonical
    from whipple.linear.statespace import state_matrices

    code, out, _ = run(capsys, "matrices", "--bike", "benchmark", "--speed", "5", "--json")
    assert code == 0
    d = json.loads(out)
    m = canonical(load("benchmark"))
    for key in ("M", "C1", "K0", "K2"):
        np.testing.assert_array_equal(d[key], getattr(m, key))
    a, b = state_matrices(m, 5.0)
    np.testing.assert_array_equal(d["A"], a)
    np.testing.assert_array_equal(d["B"], b)
    assert d["speed"] == 5.0 and d["state"] == ["phi", "delta", "phi_dot", "delta_dot"]
    code, out, _ = run(capsys, "matrices", "--bike", "benchmark")
    assert code == 0 and "M (kg m^2):" in out and "K2 (kg" in out and "\nA (" not in out


def test_eig_json_eigenvectors(capsys):
    from whipple.design.loading import load
    from whipple.linear.statespace import state_matrices

    _, out, _ = run(capsys, "eig", "--bike", "benchmark", "--speeds", "0:10:6", "--json")
    d = json.loads(out)
    vec = np.array(d["eigenvectors"])  # (speed, mode, state, [re, im])
    assert vec.shape == (6, 4, 4, 2) and d["state"] == ["phi", "delta", "phi_dot", "delta_dot"]
    lam = np.array(d["eigenvalues"])
    a, _ = state_matrices(load("benchmark"), np.array(d["speeds"]))
    for i in range(6):
        for k in range(4):
            x = vec[i, k, :, 0] + 1j * vec[i, k, :, 1]
            s = lam[i, k, 0] + 1j * lam[i, k, 1]
            np.testing.assert_allclose(a[i] @ x, s * x, atol=1e-9)


def test_eig_csv(capsys):
    code, out, _ = run(capsys, "eig", "--bike", "benchmark", "--speeds", "0:10:11", "--csv")
    lines = out.splitlines()
    assert code == 0 and len(lines) == 12
    assert lines[0] == (
        "speed,weave_1_re,weave_1_im,weave_2_re,weave_2_im,capsize_re,capsize_im,castor_re,castor_im"
    )
    row = [float(x) for x in lines[6].split(",")]
    assert row[0] == 5.0 and row[1:3] == pytest.approx([-0.775341882, 4.464867714], abs=1e-9)
    code, _, err = run(capsys, "eig", "--bike", "benchmark", "--speeds", "5", "--csv", "--json")
    assert code == 2 and err.startswith("whipple: --csv: cannot be combined with --json")


@pytest.mark.parametrize(
    ("suffix", "magic"), [(".svg", b"<?xml"), (".pdf", b"%PDF"), (".PNG", b"\x89PNG")]
)
def test_plot_formats(capsys, tmp_path, suffix, magic):
    out = tmp_path / f"eig{suffix}"
    code, _, _ = run(
        capsys, "plot", "eig", "--bike", "benchmark", "--speeds", "0:10:51", "--out", str(out)
    )
    assert code == 0 and out.read_bytes().startswith(magic)


@pytest.mark.parametrize("figure", ["locus", "geometry"])
def test_plot_locus_and_geometry(capsys, tmp_path, figure):
    out = tmp_path / f"{figure}.svg"
    code, printed, _ = run(capsys, "plot", figure, "--bike", "assignment", "--out", str(out))
    assert code == 0 and printed.strip() == str(out) and out.read_bytes().startswith(b"<?xml")


@pytest.mark.parametrize("limits", ["3,1", "a,b", "1", "1,inf"])
def test_plot_limits_refused_naming_option(capsys, tmp_path, limits):
    out = tmp_path / "l.png"
    args = ("plot", "locus", "--bike", "benchmark", "--xlim", limits, "--out", str(out))
    code, _, err = run(capsys, *args)
    assert code == 2 and err.startswith("whipple: --xlim: expected LO,HI") and not out.exists()


def test_sensitivity_plot_svg(capsys, tmp_path):
    out = tmp_path / "s.svg"
    code, _, _ = run(capsys, "design", "sensitivity", "--bike", "benchmark", "--plot", str(out))
    assert code == 0 and out.read_bytes().startswith(b"<?xml")


def test_log_info_and_recover(capsys, tmp_path):
    log = tmp_path / "r.mcap"
    code, _, _ = run(capsys, "simulate", "--speed", "5", "--duration", "1.6", "--out", str(log))
    assert code == 0
    code, out, _ = run(capsys, "log", "info", str(log))
    assert code == 0 and out.startswith(f"{log}: complete") and "bike benchmark" in out
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(log.read_bytes()[: 3 * log.stat().st_size // 4])  # a killed writer's file
    code, out, _ = run(capsys, "log", "info", str(cut))
    assert code == 5 and "INCOMPLETE" in out  # 5: the file ends early
    fixed = tmp_path / "fixed.mcap"
    code, out, _ = run(capsys, "log", "recover", str(cut), str(fixed))
    assert code == 0 and out.startswith("recovered ") and not out.startswith("recovered 0 ")
    code, out, _ = run(capsys, "log", "info", str(fixed))
    assert code == 4 and "INCOMPLETE" not in out and "INTERRUPTED" in out  # whole, cut short
    code, _, err = run(capsys, "log", "recover", str(cut), str(tmp_path / "no" / "x.mcap"))
    assert code == 2 and err.startswith("whipple: OUT: directory")
    code, _, err = run(capsys, "log", "info", str(tmp_path / "none.mcap"))
    assert code == 2 and err.startswith("whipple: FILE: no such file")


class _Stream:
    def __init__(self, tty: bool):
        self.tty, self.text = tty, ""

    def isatty(self) -> bool:
        return self.tty

    def write(self, s: str) -> None:
        self.text += s

    def flush(self) -> None:
        pass


def test_progress_redraws_only_on_a_terminal():
    from whipple.cli.common import Progress

    tty, plain = _Stream(True), _Stream(False)
    for stream in (tty, plain):
        with Progress(50, "work", stream=stream, line_interval=3600.0) as bar:
            for _ in range(50):
                bar.update()
    assert tty.text.startswith("\rwork [") and tty.text.endswith(
        "50/50" + tty.text.split("50/50")[-1]
    )
    assert tty.text.count("\n") == 1
    assert "\r" not in plain.text
    lines = plain.text.splitlines()
    assert lines[0].startswith("work: 0/50 done") and lines[-1].startswith("work: 50/50 done")
    assert len(lines) == 2  # rate-limited: the start and the end


def test_design_coefficients_reports_the_input_level_and_both_17_forms(capsys, tmp_path):
    """``level`` is the input's; ``totals17`` = ``papadopoulos17``; ``assemblies17``.

    Papadopoulos 1987, Appendix A footnote (the 17 defining parameters, per assembly).
    Benchmark (Meijaard 2007 Table 1) by hand: rear assembly m_r = mR + mB = 87 kg,
    l_r = 85 * 0.3 / 87 = 0.293103 m, h_r = (2 * 0.3 + 85 * 0.9) / 87 = 0.886207 m; front
    m_f = 7 kg, l_f = (4 * 0.9 + 3 * 1.02) / 7 - 1.02 = -0.068571 m (from the front
    contact), h_f = (4 * 0.7 + 3 * 0.35) / 7 = 0.55 m; S_r = 0.12/0.3 = 0.4,
    S_f = 0.28/0.35 = 0.8 kg m; totals m_t = 94 kg, h_t = (77.1 + 3.85) / 94 = 0.861170 m.
    """
    import tomllib

    from whipple.design import papadopoulos as pap
    from whipple.design.loading import load

    def report(bike):
        code, out, err = run(capsys, "design", "coefficients", "--bike", bike, "--out", "-")
        assert code == 0
        return json.loads(out), err.splitlines()[0]

    d, first = report("benchmark")
    assert d["level"] == "benchmark" and first.startswith("bicycle: benchmark (input level benchm")
    assert d["totals17"] == d["papadopoulos17"]
    want = {"m_r": 87.0, "l_r": 25.5 / 87, "h_r": 77.1 / 87, "m_f": 7.0,
            "l_f": 6.66 / 7 - 1.02, "h_f": 3.85 / 7, "S_r": 0.4, "S_f": 0.8}  # fmt: skip
    for k, v in want.items():
        assert d["assemblies17"][k] == pytest.approx(v, rel=1e-12, abs=1e-15), k
    assert d["totals17"]["m_t"] == pytest.approx(94.0, rel=1e-15)
    assert d["totals17"]["h_t"] == pytest.approx(80.95 / 94, rel=1e-12)
    # A per-assembly 17 file: its own values come back as assemblies17 (round trip).
    f17 = tmp_path / "skate17.toml"
    assert run(capsys, "params", "--bike", "skate", "--format", "17", "--out", str(f17))[0] == 0
    doc = tomllib.loads(f17.read_text())
    d, first = report(str(f17))
    assert d["level"] == "assemblies17" and "input level assemblies17" in first
    for table in ("rear", "front", "geometry"):
        for k, v in doc[table].items():
            assert d["assemblies17"][k] == pytest.approx(v, rel=1e-12, abs=1e-12), k
    # An F1 design file, and the old whole-bicycle totals file (no per-assembly form).
    d, first = report(str(Path(__file__).parents[1] / "linear" / "data" / "typical_design.toml"))
    assert d["level"] == "design" and "input level design: F1 physical design" in first
    assert d["totals17"] == d["papadopoulos17"] and len(d["assemblies17"]) >= 17
    tot = tmp_path / "totals.toml"
    tot.write_text(pap.to_toml(pap.from_parameter_set(load("benchmark"))))
    d, first = report(str(tot))
    assert d["level"] == "papadopoulos17" and "assemblies17" not in d
    assert d["totals17"] == d["papadopoulos17"]
    assert d["totals17"]["m_t"] == pytest.approx(94.0, rel=1e-15)


def test_plot_geometry_of_a_massless_front_draws_no_front_mass_centre(capsys, tmp_path):
    # Papadopoulos 1987 section IV, Fig. 3a: the skate bicycle's front assembly has no
    # mass (m_f = 0), so it has no mass centre: no symbol, no ellipse, no warning.
    import matplotlib

    matplotlib.use("Agg")
    from whipple.design.loading import load
    from whipple.pictures.geometry import body_ellipses, plot_geometry

    out = tmp_path / "skate.png"
    code, _, err = run(capsys, "plot", "geometry", "--bike", "skate", "--out", str(out))
    assert code == 0 and err == "" and out.stat().st_size > 0
    p = load("skate")
    assert [e.body for e in body_ellipses(p)] == ["B"]  # mH = mF = mR = 0 in this design
    ax = plot_geometry(p)
    gids = {a.get_gid() for a in ax.patches}
    assert {"com_B", "ellipse_B"} <= gids and not gids & {"com_H", "com_F", "ellipse_H"}
    assert p.values["mH"] == 0.0 and p.values["mF"] == 0.0


# Issue 26 item 17: help texts a newcomer reads.


@pytest.mark.parametrize("argv", [["render", "--help"], ["log", "--help"], ["sweep", "--help"],
                                  ["simulate", "--help"], ["uncertainty", "--help"]])  # fmt: skip
def test_help_has_no_rst_markup(capsys, argv):
    code, out, _ = run(capsys, *argv)
    assert code == 0
    assert "``" not in out and ":mod:`" not in out and ":func:`" not in out


@pytest.mark.parametrize("argv", [["compare"], ["sweep"], ["simulate"], ["design", "mujoco-check"]])
def test_every_profile_option_lists_the_profiles(capsys, argv):
    from whipple.models.profiles import PROFILES

    code, out, _ = run(capsys, *argv, "--help")
    assert code == 0
    text = " ".join(out.split())
    names = ",".join(sorted(PROFILES))
    assert "--profile {" + names + "}" in text or "profile: " + ", ".join(sorted(PROFILES)) in text


def test_sensitivity_level_counts_the_parameters(capsys):
    from whipple.linear.parameters import PARAMETER_NAMES

    code, out, _ = run(capsys, "design", "sensitivity", "--help")
    assert code == 0 and len(PARAMETER_NAMES) == 26 and "g" in PARAMETER_NAMES
    assert "the 25 benchmark parameters and g" in " ".join(out.split())


def test_mujoco_check_writes_outside_the_checkout_by_default():
    from whipple.cli.common import Parser
    from whipple.cli.design_check import add_arguments

    p = Parser(prog="whipple design mujoco-check")
    add_arguments(p)
    assert str(p.parse_args([]).out) == "mujoco-check"  # relative to the current folder
