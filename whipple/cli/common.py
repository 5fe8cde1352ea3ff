"""Conventions shared by every ``whipple`` subcommand.

* :class:`Parser`: argument errors are one line and exit status 2; ``--help`` shows each
  option's default (:class:`HelpFormatter`).
* :func:`check_out`: an ``--out`` that cannot be written (a directory where a file is
  wanted, a file where a directory is wanted, a missing parent, a read-only or virtual
  file system such as ``/proc``, a wrong suffix) is refused before any work is done, with
  one line naming the option; ``-`` means standard output where the output is one text
  stream (JSON, CSV, TOML) and is refused otherwise.
* :func:`write_text`: write such an output to its file or to standard output.
* :func:`parse_speeds`: speed lists; negative speeds are refused (the commands name the
  modes of forward running only).
* :func:`show_warning`: Python warnings reach the command-line user as one line each,
  ``whipple: warning: ...``, without source paths (installed by :func:`whipple.cli.main`
  only; the library keeps Python warnings).
* :class:`Progress`: progress on standard error, ``\\r`` redraws only on a terminal,
  plain rate-limited lines otherwise (CI logs).

Every refusal is a :class:`whipple.errors.InputError` (a ``ValueError``) whose message
starts with the option (``--out: ...``, ``speeds: ...``); :func:`whipple.cli.main` prints
it as ``whipple: MESSAGE`` and exits 2.

This module imports only the standard library and :mod:`whipple.errors` (numpy where a
function needs it, :class:`Progress` when first used), so that ``whipple --help`` starts
at once.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from whipple.errors import InputError
from whipple.pictures.save import FIGURE_SUFFIXES

if TYPE_CHECKING:
    import numpy as np

    from whipple.sim.progress import Progress

__all__ = [
    "EXIT_CHECK_FAILED",
    "EXIT_BAD_INPUT",
    "EXIT_FAILURE",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "FIGURE_SUFFIXES",
    "HelpFormatter",
    "Parser",
    "UsageError",
    "Progress",
    "check_out",
    "check_figure_out",
    "write_text",
    "parse_speeds",
    "check_speeds",
    "show_warning",
    "reset_warnings",
    "warn_line",
    "BIKE_HELP",
    "add_bike_argument",
    "load_bike",
]

#: Exit status: a check failed (``compare``: an eigenvalue outside the tolerance).
EXIT_CHECK_FAILED = 1
#: Exit status: bad input (one line on standard error naming the option or parameter).
EXIT_BAD_INPUT = 2
#: Exit status: a failure while running (e.g. a simulation that blew up).
EXIT_FAILURE = 3
#: Exit status: an internal error, a bug in whipple (``EX_SOFTWARE`` of ``sysexits.h``).
EXIT_INTERNAL = 70
#: Exit status: interrupted (Ctrl-C).
EXIT_INTERRUPTED = 130
#: Largest number of speeds in one list.
MAX_SPEEDS = 1_000_000
#: Largest speed (m/s) the commands accept; beyond it the quartic's coefficients (v^4)
#: leave the range where the eigenvalues are accurate.
MAX_SPEED = 1e6
STDOUT = "-"
#: Help of every ``--bike`` option.
BIKE_HELP = (
    "built-in name (benchmark, assignment, a design of linear/data/designs) or a file: "
    "benchmark parameters (.toml, BicycleParameters .txt), Papadopoulos's 17 per-assembly "
    "parameters (.toml) or an F1 physical design (.toml)"
)


class UsageError(InputError):
    """A command-line usage error (argparse's message, exit status 2)."""


class HelpFormatter(argparse.HelpFormatter):
    """Help that appends ``(default: X)`` to every option with a default.

    Options whose help already names the default, flags (``store_true``) and options
    without a default (``None``) are left as they are.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            "default" in text.lower()
            or default is None
            or default is argparse.SUPPRESS
            or isinstance(default, bool)
            or not action.option_strings
        ):
            return text
        shown = f"{default:g}" if isinstance(default, float) else str(default)
        return f"{text} (default: {shown.replace('%', '%%')})"


_ROLE = re.compile(r":[a-z]+:`(~?)([^`<]+?)(?:\s*<[^>]*>)?`")


def plain_text(text: str) -> str:
    """Text of a docstring without its reStructuredText markup, for ``--help``.

    Double backquotes are dropped and a role such as ``:func:`~a.b``` becomes ``b``.

    Parameters
    ----------
    text : str
        The docstring text.

    Returns
    -------
    str
    """

    def role(m: re.Match) -> str:
        return m.group(2).rsplit(".", 1)[-1] if m.group(1) else m.group(2)

    return _ROLE.sub(role, text).replace("``", "")


class Parser(argparse.ArgumentParser):
    """Argument parser whose errors are one line and exit status 2.

    Its help shows defaults (:class:`HelpFormatter`); sub-parsers made with
    ``add_subparsers(parser_class=Parser)`` inherit both.
    """

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        if kwargs.get("description"):  # module docstrings: plain text in --help
            kwargs["description"] = plain_text(kwargs["description"])
        super().__init__(*args, **kwargs)
        # Values such as "-5,5" or "-1:1:3" are values, not options (argparse knows only
        # plain negative numbers); refused or accepted by the option itself.
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(self._no_command(message) or message)

    def _no_command(self, message: str) -> str | None:
        """For a missing command: the commands to choose from and where they are described.

        ``whipple``, ``whipple log`` or ``whipple design`` alone would otherwise say
        ``the following arguments are required: command`` (or ``log_command``).
        """
        head = "the following arguments are required: "
        if not message.startswith(head):
            return None
        missing = {m.strip() for m in message[len(head) :].split(",")}
        for action in self._actions:
            if not isinstance(action, argparse._SubParsersAction):
                continue
            # argparse names it by its metavar, its dest or "{a,b,...}" (by version)
            names = {action.metavar, action.dest, "{" + ",".join(action.choices) + "}"}
            if names & missing:
                where = self.prog.partition(" ")[2]
                return (
                    f"{where + ': ' if where else ''}no command given; choose one of "
                    f"{', '.join(action.choices)} ('{self.prog} --help' describes each)"
                )
        return None


# --------------------------------------------------------------------------- outputs


def add_bike_argument(
    parser: argparse.ArgumentParser,
    *,
    required: bool = True,
    help: str | None = None,
    default: str | None = None,
) -> None:
    """Add the one ``--bike NAME|FILE`` option every command shares (read by :func:`load_bike`).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    required : bool
        Whether the option must be given (not with a ``default``).
    help : str, optional
        Help text; :data:`BIKE_HELP` by default.
    default : str, optional
        The bicycle used when the option is not given (then it is not required).
    """
    parser.add_argument(
        "--bike",
        required=required and default is None,
        default=default,
        help=help or BIKE_HELP,
    )


def load_bike(spec: str):
    """The one loader of ``--bike`` for every command, with one set of checks.

    Parameters
    ----------
    spec : str
        A built-in name or a file (any kind :func:`whipple.design.loading.load` reads).

    Returns
    -------
    whipple.linear.parameters.ParameterSet
        Refused (``InputError`` naming the parameter) where it is invalid or where its
        eigenvalues cannot be computed accurately (:func:`whipple.linear.limits.check_computable`).
    """
    from whipple.design.loading import load
    from whipple.linear.limits import check_computable

    p = load(spec)
    check_computable(p)
    return p


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def _probe_dir(folder: Path, option: str, shown: str) -> None:
    """Create and remove a scratch file in ``folder``: the honest writability test.

    ``os.access`` says yes to root everywhere and knows nothing of ``/proc``.
    """
    try:
        fd, name = tempfile.mkstemp(prefix=".whipple-probe-", dir=folder)
    except OSError as exc:
        raise InputError(f"{option}: cannot write into {shown!r} ({_reason(exc)})") from None
    os.close(fd)
    os.unlink(name)


def _check_parent(path: Path, option: str, text: str) -> None:
    parent = path.parent
    if not parent.exists():
        raise InputError(f"{option}: directory {str(parent)!r} does not exist (for {text!r})")
    if not parent.is_dir():
        raise InputError(f"{option}: {str(parent)!r} is not a directory (for {text!r})")
    _probe_dir(parent, option, str(parent))


def check_out(
    path: str | os.PathLike,
    *,
    kind: str = "file",
    suffixes: Sequence[str] = (),
    stream_ok: bool = False,
    option: str = "--out",
) -> Path | None:
    """Check an output path before any work is done.

    Parameters
    ----------
    path : str or path-like
        What the user gave; ``-`` is standard output.
    kind : {'file', 'dir'}
        A file to write, or a directory to create or fill (its parent must exist).
    suffixes : sequence of str
        Accepted file suffixes (lower case, with the dot), e.g. ``(".png", ".svg")``;
        empty accepts any.
    stream_ok : bool
        Whether ``-`` (standard output) is accepted: outputs that are one text stream.
    option : str
        The option, for the message (``--out``, ``--plot``, ...).

    Returns
    -------
    Path or None
        The path, or ``None`` for standard output.

    Raises
    ------
    InputError
        One line starting ``"<option>: "``: standard output where it is not accepted, a
        wrong suffix, a directory where a file is wanted (or the reverse), a missing or
        unwritable parent, or a file that cannot be opened for writing.
    """
    text = os.fspath(path)
    if text == STDOUT:
        if stream_ok:
            return None
        what = "a directory" if kind == "dir" else "a file"
        raise InputError(f"{option}: '-' (standard output) is not possible here; give {what}")
    if not text:
        raise InputError(f"{option}: empty path")
    p = Path(text)
    if kind == "dir":
        _check_dir(p, option, text)
        return p
    if kind != "file":
        raise InputError(f"kind: must be 'file' or 'dir', got {kind!r}")
    if suffixes and p.suffix.lower() not in suffixes:
        raise InputError(f"{option}: must end in {_or(suffixes)}, got {text!r}")
    if p.is_dir():
        raise InputError(f"{option}: {text!r} is a directory; give a file name")
    if p.exists():
        try:
            with open(p, "ab"):
                pass
        except OSError as exc:
            raise InputError(f"{option}: cannot write {text!r} ({_reason(exc)})") from None
        return p
    _check_parent(p, option, text)
    return p


def _check_dir(p: Path, option: str, text: str) -> None:
    if p.exists():
        if not p.is_dir():
            raise InputError(f"{option}: {text!r} exists and is not a directory")
        _probe_dir(p, option, text)
        return
    _check_parent(p, option, text)


def _or(items: Sequence[str]) -> str:
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " or " + items[-1]


def check_figure_out(path: str | os.PathLike, option: str = "--out") -> Path:
    """:func:`check_out` for a figure: a ``.png``, ``.svg`` or ``.pdf`` file."""
    out = check_out(path, suffixes=FIGURE_SUFFIXES, option=option)
    assert out is not None
    return out


def write_text(path: Path | None, text: str, option: str = "--out") -> str:
    """Write a text output to its file, or to standard output for ``None``.

    Parameters
    ----------
    path : Path or None
        From :func:`check_out`; ``None`` is standard output.
    text : str
    option : str
        For the message.

    Returns
    -------
    str
        What was written to: the path, or ``"-"``.

    Raises
    ------
    InputError
        ``"<option>: cannot write ..."`` when the file cannot be written after all.
    """
    if path is None:
        sys.stdout.write(text)
        return STDOUT
    try:
        Path(path).write_text(text, "utf-8")
    except OSError as exc:
        raise InputError(f"{option}: cannot write {str(path)!r} ({_reason(exc)})") from None
    return str(path)


# ---------------------------------------------------------------------------- speeds


def check_speeds(values: np.ndarray, spec: str, *, allow_negative: bool = False) -> np.ndarray:
    """Check parsed speeds: finite, ``|v| <= MAX_SPEED`` and, unless allowed, ``v >= 0``.

    Raises
    ------
    InputError
        ``speeds: ...`` naming the problem.
    """
    import numpy as np

    if values.size == 0 or not np.all(np.isfinite(values)):
        raise InputError(f"speeds: all speeds must be finite numbers, got {spec!r}")
    if np.max(np.abs(values)) > MAX_SPEED:
        raise InputError(
            f"speeds: |v| must be at most {MAX_SPEED:g} m/s, got {np.max(np.abs(values)):g}"
        )
    if not allow_negative and np.min(values) < 0.0:
        raise InputError(
            f"speeds: must be >= 0 m/s (the modes are those of forward running; backward "
            f"running is not modelled), got {np.min(values):g}"
        )
    return values


def parse_speeds(spec: str, *, allow_negative: bool = False) -> np.ndarray:
    """Parse a speed list: ``"1,2.5,4"`` or ``"start:stop:count"`` (m/s).

    Parameters
    ----------
    spec : str
    allow_negative : bool
        Accept ``v < 0`` (refused by default: the mode names are those of forward
        running).

    Returns
    -------
    ndarray
        Speeds (m/s).

    Raises
    ------
    InputError
        ``speeds: ...`` naming the problem.
    """
    import numpy as np

    text = spec.strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            start, stop = float(parts[0]), float(parts[1])
            count = int(parts[2])
            if count < 1 or count > MAX_SPEEDS:
                raise InputError(f"speeds: count must be between 1 and {MAX_SPEEDS}, got {count}")
            values = np.linspace(start, stop, count)
        else:
            values = np.array([float(x) for x in text.split(",")])
    except ValueError as exc:
        if str(exc).startswith("speeds:"):
            raise
        raise InputError(
            f"speeds: expected a comma list like 1,2,3 or start:stop:count, got {spec!r}"
        ) from None
    return check_speeds(values, spec, allow_negative=allow_negative)


def float_type(
    not_a_number: str, invalid: str, valid: Callable[[float], bool] = math.isfinite
) -> Callable[[str], float]:
    """An ``argparse`` type: a float that ``valid`` accepts.

    Parameters
    ----------
    not_a_number, invalid : str
        The messages for text that is no float and for a float ``valid`` refuses; each
        is followed by ``, got 'TEXT'``.
    valid : callable
        The check of the value (default: finite).
    """

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{not_a_number}, got {text!r}") from None
        if not valid(x):
            raise argparse.ArgumentTypeError(f"{invalid}, got {text!r}")
        return x

    return parse


def lean_feedback_value(text: str) -> tuple[float, float]:
    """``argparse`` type of ``--lean-feedback K[,KD]`` (N m/rad, N m s/rad).

    :func:`whipple.design.steady.lean_feedback_gains`, the one parser of both commands.

    Parameters
    ----------
    text : str
        ``K`` or ``K,KD``.
    """
    from whipple.design.steady import lean_feedback_gains

    try:
        return lean_feedback_gains(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc).partition(": ")[2]) from None


def add_input_options(p: argparse.ArgumentParser, *, torque_name: str, table_sign: str) -> None:
    """``--history`` and ``--lean-feedback``: the steer-input options of ``design response``
    and ``simulate`` (issue 27), one vocabulary with the same parsers.

    ``--history`` stays text, parsed by :func:`whipple.design.steady.moment_history` when
    the command runs (its errors start ``--history:``); ``--lean-feedback`` is parsed by
    :func:`lean_feedback_value`.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    torque_name : str
        What the history's shape multiplies (for the help text).
    table_sign : str
        What a CSV table's second column is, with its sign (for the help text).
    """
    p.add_argument(
        "--history",
        default=None,
        help=f"time history of {torque_name}: step (constant), ramp:T (0 to it in T s), "
        f"pulse:T0,T1 (s), sine:F (Hz), or a CSV table of t (s), {table_sign} (N m; "
        "linear between rows, 0 before the first, held after the last)",
    )
    p.add_argument(
        "--lean-feedback",
        type=lean_feedback_value,
        default=None,
        metavar="K[,KD]",
        help="lean-to-steer-torque law added to the history: M_psi = K chi + KD chi' in "
        "the report's signs, i.e. T_delta = -(K phi + KD phi') in Meijaard's (K in N m/rad, "
        "KD in N m s/rad; K < 0 steers into the lean)",
    )


#: ``argparse`` type of one speed (m/s): finite, ``0 <= v <= MAX_SPEED``.
speed_value = float_type(
    "expected a speed in m/s",
    f"must be a speed in [0, {MAX_SPEED:g}] m/s",
    lambda v: math.isfinite(v) and 0.0 <= v <= MAX_SPEED,
)


# -------------------------------------------------------------------------- warnings


def warn_line(message: object, stream: TextIO | None = None) -> None:
    """Print ``whipple: warning: MESSAGE`` (first line only) on standard error."""
    first = (str(message).strip().splitlines() or [""])[0]
    print(f"whipple: warning: {first}", file=stream if stream is not None else sys.stderr)


#: Warnings shown by :func:`show_warning` so far (each is shown once per command).
_SHOWN: set[str] = set()


def show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """``warnings.showwarning`` of the command line: one line, no source path.

    Each distinct warning is shown once per command (:func:`reset_warnings` forgets
    them). The category is named only for warnings that are not whipple's own
    (``InertiaWarning`` and ``InertiaAdjustedWarning`` name their parameter already).
    """
    mod = getattr(category, "__module__", "")
    text = ("" if mod.startswith("whipple.") else f"{category.__name__}: ") + str(message)
    if getattr(category, "__name__", "") == "FrontAssemblyWarning":  # name the option
        for choice in ("parts", "file"):
            text = text.replace(f"front='{choice}'", f"'whipple uncertainty --front {choice}'")
    if text in _SHOWN:
        return
    _SHOWN.add(text)
    warn_line(text, file)


def reset_warnings() -> None:
    """Forget the warnings shown (a new command starts)."""
    _SHOWN.clear()


def __getattr__(name: str) -> Any:
    """``Progress`` (:class:`whipple.sim.progress.Progress`), imported when first used."""
    if name == "Progress":
        from whipple.sim.progress import Progress

        globals()["Progress"] = Progress
        return Progress
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def engine_settings(items: list[str]) -> dict[str, object]:
    """``--engine-setting KEY=VALUE`` options as keywords of ``make_engine``.

    A value is read as an integer, a number, ``true``/``false`` or ``none`` where it
    is one, else kept as text; which keys an engine takes is
    :func:`whipple.sim.engines.make_engine`'s to check (the message names the key).

    Parameters
    ----------
    items : list of str
        The options' ``KEY=VALUE`` texts.

    Raises
    ------
    InputError
        For an item without ``=`` or with an empty key, or a key given twice.
    """
    import math

    from whipple.errors import InputError

    out: dict[str, object] = {}
    for item in items:
        key, eq, text = item.partition("=")
        key = key.strip().replace("-", "_")
        if not eq or not key:
            raise InputError(f"--engine-setting: must be KEY=VALUE, got {item!r}")
        if key in out:
            raise InputError(f"--engine-setting: {key} given twice")
        if key == "profile":
            raise InputError("--engine-setting: the profile is --profile's")
        text = text.strip()
        value: object = text
        low = text.lower()
        if low in ("true", "false"):
            value = low == "true"
        elif low == "none":
            value = None
        else:
            try:
                value = int(text)
            except ValueError:
                try:
                    value = float(text)
                except ValueError:
                    value = text
                else:
                    if not math.isfinite(value):
                        raise InputError(
                            f"--engine-setting: {key} must be finite, got {text!r}"
                        ) from None
        out[key] = value
    return out
