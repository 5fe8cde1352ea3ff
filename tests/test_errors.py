"""One error hierarchy (issue 21): what each family means and what ``whipple`` does with it.

Bad input (:class:`whipple.errors.InputError`) exits 2 with one line; a failure while
running (:class:`whipple.errors.RunError`, or the machine's: a full disk, no memory) exits
3 with one line and the ``WHIPPLE_DEBUG`` hint; anything else is a bug in whipple: exit 70,
one line that says so.
"""

from __future__ import annotations

import importlib
import pkgutil
import signal
import subprocess
import sys

import numpy as np
import pytest

import whipple
from tests.cli_helpers import run
from tests.waiting import HANG_GUARD_S
from whipple.cli import main
from whipple.errors import InputError, RunError, WhippleError

HINT = "(a bug in whipple; WHIPPLE_DEBUG=1 shows the traceback)"


def _broadcast_error(*args, **kwargs):
    return np.zeros(2) + np.zeros(3)  # ValueError: operands could not be broadcast ...


@pytest.fixture
def no_debug(monkeypatch):
    monkeypatch.delenv("WHIPPLE_DEBUG", raising=False)


def test_injected_numpy_error_is_an_internal_error_exit_70(monkeypatch, capsys, no_debug):
    monkeypatch.setattr("whipple.linear.stability.summary", _broadcast_error)
    code, out, err = run(capsys, "stability", "--bike", "benchmark")
    assert code == 70
    assert err == (
        "whipple: internal error: ValueError: operands could not be broadcast together "
        f"with shapes (2,) (3,) {HINT}\n"
    )
    assert out == ""


def test_whipple_debug_shows_the_internal_error(monkeypatch):
    monkeypatch.setattr("whipple.linear.stability.summary", _broadcast_error)
    monkeypatch.setenv("WHIPPLE_DEBUG", "1")
    with pytest.raises(ValueError, match="could not be broadcast"):
        main(["stability", "--bike", "benchmark"])


DEBUG = "(WHIPPLE_DEBUG=1 shows the traceback)"


@pytest.mark.parametrize(
    ("exc", "code", "line"),
    [
        (TypeError("unsupported"), 70, f"internal error: TypeError: unsupported {HINT}"),
        (AttributeError("no x\nmore"), 70, f"internal error: AttributeError: no x {HINT}"),
        (InputError("bike: bad"), 2, "bike: bad"),
        (RunError("solver: gave up"), 3, f"RunError: solver: gave up {DEBUG}"),
        (OSError(28, "No space left"), 3, f"OSError: [Errno 28] No space left {DEBUG}"),
        (MemoryError("out"), 3, f"MemoryError: out {DEBUG}"),
    ],
)
def test_exit_status_by_family(monkeypatch, capsys, no_debug, exc, code, line):
    def fail(*args, **kwargs):
        raise exc

    monkeypatch.setattr("whipple.linear.stability.summary", fail)
    got, _, err = run(capsys, "stability", "--bike", "benchmark")
    assert (got, err) == (code, f"whipple: {line}\n")


def test_library_errors_keep_their_exit_status(monkeypatch, capsys, no_debug):
    # a ParameterError is bad input (2); a SimulationError a failure while running (3)
    from whipple.sim.rollout import SimulationError

    code, _, err = run(capsys, "stability", "--bike", "no-such-bike")
    assert code == 2 and err.startswith("whipple: bike: ") and err.count("\n") == 1

    def blow_up(*args, **kwargs):
        raise SimulationError("MuJoCo warning: nan")

    monkeypatch.setattr("whipple.linear.stability.summary", blow_up)
    code, _, err = run(capsys, "stability", "--bike", "benchmark")
    assert code == 3
    assert err == f"whipple: SimulationError: MuJoCo warning: nan {DEBUG}\n"


def test_a_mujoco_command_says_why_it_cannot_run(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco fails
    code, _, err = run(capsys, "simulate", "--speed", "5", "--out", tmp_path / "s.mcap")
    assert code == 2
    assert err.startswith("whipple: simulate: unavailable: MuJoCo cannot be imported (")
    assert err.count("\n") == 1
    code, out, _ = run(capsys, "simulate", "--help")  # the help needs no MuJoCo
    assert code == 0 and "--speed" in out


# ------------------------------------------------------------------ the hierarchy itself


#: The rooms of the ``whipple`` namespace (top-level folders mapped by pyproject.toml).
ROOMS = ("linear", "design", "nonlinear", "models", "sim", "pictures", "compare", "cli")


def _project_modules():
    """Every module of the installed ``whipple`` namespace."""
    names = ["whipple", "whipple.errors", "whipple.jsonsafe"]
    for room in ROOMS:
        try:
            package = importlib.import_module(f"whipple.{room}")
        except ModuleNotFoundError:  # a room not there (yet)
            continue
        names.append(package.__name__)
        for info in pkgutil.walk_packages(package.__path__, f"{package.__name__}."):
            if info.name.rsplit(".", 1)[-1] != "__main__":  # __main__ runs the command
                names.append(info.name)
    return names


def _exception_classes():
    found, skipped = {}, []
    for name in _project_modules():
        try:
            module = importlib.import_module(name)
        except ImportError as exc:  # an optional dependency (dask, ...) is missing here
            skipped.append((name, exc))
            continue
        for obj in vars(module).values():
            if (
                isinstance(obj, type)
                and issubclass(obj, Exception)
                and not issubclass(obj, Warning)  # warnings are not errors
                and obj.__module__ == module.__name__
            ):
                found[f"{obj.__module__}.{obj.__qualname__}"] = obj
    return found, skipped


def test_every_exception_class_is_a_whipple_error():
    found, _ = _exception_classes()
    assert len(found) >= 15, sorted(found)
    outside = [n for n, c in found.items() if not issubclass(c, WhippleError)]
    assert outside == []
    no_family = [
        n
        for n, c in found.items()
        if c is not WhippleError and not issubclass(c, (InputError, RunError))
    ]
    assert no_family == []


@pytest.mark.parametrize(
    ("dotted", "family"),
    [
        ("whipple.cli.common.UsageError", InputError),
        ("whipple.linear.parameters.ParameterError", InputError),
        ("whipple.sim.mcaplog.LogIntegrityError", InputError),
        ("whipple.sim.outlock.OutputLocked", InputError),
        ("whipple.compare.foreign.LogError", InputError),
        ("whipple.nonlinear.model.ConstraintError", InputError),
        ("whipple.compare.fit.FitRefused", RunError),
        ("whipple.compare.modal.ResidualTooLarge", RunError),
        ("whipple.sim.rollout.SimulationError", RunError),
        ("whipple.nonlinear.rollout.SolverError", RunError),
        ("whipple.nonlinear.rollout.SingularConfiguration", RunError),
        ("whipple.nonlinear.steady.NoSteadyTurn", RunError),
        ("whipple.pictures.render.RenderUnavailableError", RunError),
    ],
)
def test_family_of_each_class(dotted, family):
    module, _, name = dotted.rpartition(".")
    cls = getattr(importlib.import_module(module), name)
    assert issubclass(cls, family)
    # the built-in base each family keeps, for code written against ValueError / RuntimeError
    assert issubclass(cls, ValueError if family is InputError else RuntimeError)


def test_public_api_names_the_errors():
    assert whipple.InputError is InputError and whipple.RunError is RunError
    assert whipple.WhippleError is WhippleError


# ------------------------------------------------- Ctrl-C at start-up, no command given


def test_interrupt_while_starting_exits_130_with_one_line(monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("whipple.cli.build_parser", interrupted)
    code, _, err = run(capsys, "stability", "--bike", "benchmark")
    assert (code, err) == (130, "whipple: interrupted\n")


def test_ctrl_c_during_the_imports_of_a_command(tmp_path):
    # SIGINT arrives while the command imports numpy: no traceback, status 130
    code = (
        "import builtins, os, signal, sys\n"
        "real = builtins.__import__\n"
        "def hook(name, *args, **kwargs):\n"
        "    if name == 'numpy':\n"
        "        builtins.__import__ = real\n"
        "        os.kill(os.getpid(), signal.SIGINT)\n"
        "    return real(name, *args, **kwargs)\n"
        "from whipple.cli import main\n"
        "builtins.__import__ = hook\n"
        "sys.exit(main(['stability', '--bike', 'benchmark']))\n"
    )
    res = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=HANG_GUARD_S,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert (res.returncode, res.stderr) == (130, "whipple: interrupted\n")


@pytest.mark.parametrize(
    ("argv", "line"),
    [
        ([], "whipple: no command given; choose one of stability, eig, matrices, params, plot, "),
        (["log"], "whipple: log: no command given; choose one of info, recover "),
        (["design"], "whipple: design: no command given; choose one of params, coefficients, "),
        (["plot"], "whipple: plot: no command given; choose one of eig, locus, geometry "),
    ],
)
def test_no_command_lists_the_commands(capsys, argv, line):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith(line)
    prog = " ".join(["whipple", *argv])
    assert err.endswith(f"('{prog} --help' describes each)\n")
    assert "_command" not in err and "arguments are required" not in err


#: Builtin exceptions the rig does not raise itself: bad input is an InputError, a failure
#: while running a RunError (both keep ValueError / RuntimeError as bases for callers).
PLAIN = {"ValueError", "RuntimeError", "Exception", "ArithmeticError"}


def _library_files():
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    dirs = tomllib.loads((root / "pyproject.toml").read_text("utf-8"))["tool"]["setuptools"][
        "package-dir"
    ]
    for folder in sorted(set(dirs.values())):
        yield from sorted((root / folder).rglob("*.py"))


def test_no_library_module_raises_a_plain_builtin_error():
    import ast

    found = []
    files = list(_library_files())
    assert len(files) > 80
    for path in files:
        for node in ast.walk(ast.parse(path.read_text("utf-8"))):
            # A bare ``raise ValueError`` inside a ``try`` is control flow caught there;
            # a call with a message is an error meant for the caller.
            if not isinstance(node, ast.Raise) or not isinstance(node.exc, ast.Call):
                continue
            exc = node.exc.func
            if isinstance(exc, ast.Name) and exc.id in PLAIN:
                found.append(f"{path.name}:{node.lineno}: raise {exc.id}")
    assert found == []
