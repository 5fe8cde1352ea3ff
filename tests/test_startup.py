"""Start-up (issue 21): ``whipple --help`` and ``whipple CMD --help`` import no numerics.

Each case runs :func:`whipple.cli.main` in a fresh interpreter and lists the heavy
packages it imported. (No wall-clock assertions: ``benchmarks/bench_startup.py`` measures
the times.)
"""

from __future__ import annotations

import functools
import json
import os
import signal
import subprocess
import sys

import pytest

from tests.waiting import HANG_GUARD_S

HEAVY = ("numpy", "scipy", "matplotlib", "mujoco")
COMMANDS = (
    "stability",
    "eig",
    "matrices",
    "params",
    "plot",
    "uncertainty",
    "simulate",
    "compare",
    "render",
    "design",
    "log",
    "sweep",
)

_PROBE = """
import contextlib, io, json, sys
from whipple.cli import main
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    code = main(json.loads(sys.argv[1]))
print(json.dumps({"code": code, "heavy": [m for m in %r if m in sys.modules]}))
""" % (HEAVY,)  # noqa: UP031


def _imported(argv: list[str], code: str = _PROBE) -> dict:
    proc = subprocess.run(
        [sys.executable, "-c", code, json.dumps(argv)],
        capture_output=True,
        text=True,
        check=True,
        timeout=HANG_GUARD_S,
    )
    return json.loads(proc.stdout.strip().splitlines()[-1])


@functools.cache
def _design_cli_is_heavy() -> bool:
    """Whether ``whipple.cli.design`` (another change of issue 21) still imports numpy.

    ``stability`` and ``eig`` take their ``--steer-spring`` options from it.
    """
    code = "import sys, whipple.cli.design; print(int('numpy' in sys.modules))"
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=HANG_GUARD_S
    )
    return proc.stdout.strip() == "1"


@pytest.mark.parametrize(
    "argv",
    [["--version"], ["--help"], *([c, "--help"] for c in COMMANDS)],
    ids=lambda a: " ".join(a),
)
def test_help_imports_no_numerics(argv):
    if argv[0] in ("stability", "eig", "design") and _design_cli_is_heavy():
        pytest.xfail("whipple/cli/design*.py still import numpy at the top (made light apart)")
    got = _imported(argv)
    assert got == {"code": 0, "heavy": []}


def test_stability_imports_neither_matplotlib_nor_mujoco():
    got = _imported(["stability", "--bike", "benchmark"])
    assert got["code"] == 0
    assert "matplotlib" not in got["heavy"] and "mujoco" not in got["heavy"]


def test_the_listed_help_lines_are_the_commands_own():
    # whipple --help lists every command without building it; the lines must be the
    # ones each command's module registers.
    import argparse

    from whipple import cli

    parser = cli.build_parser()  # every command built
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    own = {a.dest: a.help for a in sub._choices_actions}
    assert own == cli._COMMAND_HELP
    assert list(sub.choices) == [name for name, _, _ in cli._COMMANDS]


def test_fall_angle_default_is_the_engines():
    from whipple.cli.simulate import _DEFAULT_FALL_ANGLE
    from whipple.linear.conventions import DEFAULT_FALL_ANGLE

    assert _DEFAULT_FALL_ANGLE == DEFAULT_FALL_ANGLE


def test_lazy_names_still_resolve():
    from whipple.cli import common, render, simulate
    from whipple.pictures import figures
    from whipple.sim.inputs import TorquePulse
    from whipple.sim.progress import Progress

    assert common.Progress is Progress and simulate.TorquePulse is TorquePulse
    assert render.figure_stills is figures.figure_stills
    with pytest.raises(AttributeError):
        _ = common.nothing_here


# Issue 26 item 3: Ctrl-C at any moment of start-up exits 130 with one line.

_INTERRUPT_IMPORT = """
import sys
class Interrupt:
    def find_spec(self, name, path=None, target=None):
        if name == sys.argv[1]:
            raise KeyboardInterrupt
        return None
sys.meta_path.insert(0, Interrupt())
from whipple.__main__ import run
sys.exit(run())
"""


@pytest.mark.parametrize("module", ["whipple.cli.common", "whipple.pictures.save"])
def test_ctrl_c_while_the_command_module_loads_is_one_line(module):
    # The console script's target catches an interrupt in ``import whipple.cli`` itself
    # (before whipple.cli.main can): no traceback.
    proc = subprocess.run(
        [sys.executable, "-c", _INTERRUPT_IMPORT, module, "stability", "--bike", "benchmark"],
        capture_output=True,
        text=True,
        timeout=HANG_GUARD_S,
    )
    assert (proc.returncode, proc.stderr) == (130, "whipple: interrupted\n")


_INTERRUPT_IN_EXEC = """
import builtins, os, signal
real = builtins.__import__
def hook(name, *args, **kwargs):
    if name == "whipple.sim.mcaplog":
        builtins.__import__ = real
        # as SciPy's imports do (scipy._lib.array_api_compat): code run by exec of a
        # string, and Ctrl-C arrives within it
        exec("os.kill(os.getpid(), signal.SIGINT)\\nfor _ in range(10**8): pass",
             {"os": os, "signal": signal})
    return real(name, *args, **kwargs)
builtins.__import__ = hook
"""


def _simulate_interrupted(tmp_path, sitecustomize: str, duration: str) -> None:
    """``python -m whipple simulate`` with ``sitecustomize`` sending Ctrl-C: 130, one line."""
    (tmp_path / "sitecustomize.py").write_text(sitecustomize)
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "OPENBLAS_NUM_THREADS": "1"}
    out = tmp_path / "never.mcap"
    argv = [sys.executable, "-m", "whipple", "simulate", "--speed", "5", "--duration",
            duration, "--out", str(out)]  # fmt: skip
    proc = subprocess.run(
        argv,
        capture_output=True,
        text=True,
        timeout=HANG_GUARD_S,
        env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert (proc.returncode, proc.stderr) == (130, "whipple: interrupted\n")
    assert not out.exists()


def test_ctrl_c_within_exec_of_a_string_still_exits_130(tmp_path):
    # CPython marks a KeyboardInterrupt that leaves exec(str) as unhandled and ended
    # ``python -m whipple`` by SIGINT (-2) after main() printed its line and returned 130.
    _simulate_interrupted(tmp_path, _INTERRUPT_IN_EXEC, "1")


_INTERRUPT_IN_MUJOCO = """
import os, signal, sys, time
class Swallow:
    def find_spec(self, name, path=None, target=None):
        if name.startswith("mujoco."):
            sys.meta_path.remove(self)
            try:  # a bare except in a dependency's import, as pyGLFW's
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.2)
            except:  # noqa: E722
                pass
        return None
sys.meta_path.insert(0, Swallow())
"""


def test_ctrl_c_during_mujocos_import_is_not_swallowed(tmp_path):
    # MuJoCo's import runs pyGLFW's ``try: import glfw_preview`` / ``except: pass``; a
    # Ctrl-C there was lost and the run went on to its end (exit 0). It now waits for
    # the import's end.
    _simulate_interrupted(tmp_path, _INTERRUPT_IN_MUJOCO, "2")


def test_the_console_script_is_the_interruptible_entry():
    import tomllib
    from pathlib import Path

    pyproject = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert pyproject["project"]["scripts"]["whipple"] == "whipple.__main__:run"


def test_ctrl_c_inside_mujocos_import_is_an_interrupt(monkeypatch, capsys):
    # Ctrl-C during MuJoCo's C initialisation surfaces as "ImportError: initialization
    # failed" chained to the KeyboardInterrupt: an interruption (130), not "unavailable".
    import builtins

    from whipple.cli import main

    real_import = builtins.__import__

    def interrupted(name, *args, **kwargs):
        if name == "mujoco":
            try:
                raise KeyboardInterrupt
            except KeyboardInterrupt as exc:
                raise ImportError("initialization failed") from exc
        return real_import(name, *args, **kwargs)

    monkeypatch.delitem(sys.modules, "mujoco", raising=False)
    monkeypatch.setattr(builtins, "__import__", interrupted)
    code = main(["simulate", "--speed", "5", "--duration", "1", "--out", "never.mcap"])
    assert (code, capsys.readouterr().err) == (130, "whipple: interrupted\n")


_BLAS_PROBE = """
import os, sys
sys.argv = ["whipple", "--version"]
from whipple.__main__ import run
run()
print(os.environ.get("OPENBLAS_NUM_THREADS"))
"""


@pytest.mark.parametrize(("given", "expected"), [(None, "1"), ("2", "2")])
def test_the_command_runs_one_blas_thread_unless_told(given, expected):
    # Issue 26 item 19: a compare rerun spent 34 s (wall, busy machine) in 45 SVDs with
    # OpenBLAS's default threads, 3.4 s with one.
    import os

    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    if given is not None:
        env["OPENBLAS_NUM_THREADS"] = given
    proc = subprocess.run([sys.executable, "-c", _BLAS_PROBE], capture_output=True, text=True,
                          env=env, timeout=HANG_GUARD_S)  # fmt: skip
    assert proc.stdout.strip().splitlines()[-1] == expected
