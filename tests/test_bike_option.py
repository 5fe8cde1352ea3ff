"""One ``--bike`` option and one loader, with one set of checks, for every command.

Issue 21: three loaders had different checks (``stability`` ran ``check_computable``, the
design commands and ``compare`` did not: ``compare`` on ``mB = 1e50`` printed numpy's
``Singular matrix``, issue 22 item 12). Every command now loads through
:func:`whipple.cli.common.load_bike` and refuses the same file with the same line.
"""

from __future__ import annotations

import pytest

from tests.cli_helpers import run
from whipple.cli.common import BIKE_HELP

#: Every command that takes ``--bike`` and a ParameterSet, with its other arguments.
COMMANDS = [
    ["stability"],
    ["eig", "--speeds", "5"],
    ["matrices"],
    ["params", "--out", "-"],
    ["plot", "eig", "--out", "{tmp}/e.png"],
    ["plot", "geometry", "--out", "{tmp}/g.png"],
    ["simulate", "--speed", "5", "--duration", "1", "--out", "{tmp}/x.mcap"],
    ["compare", "--speeds", "5", "--profile", "fast", "--duration", "2", "--out", "{tmp}/c"],
    ["render", "--speeds", "5", "--out", "{tmp}/r"],
    ["design", "steady"],
    ["design", "response"],
    ["design", "coefficients", "--out", "{tmp}/f.json"],
]


@pytest.fixture(scope="module")
def extreme(tmp_path_factory):
    """The benchmark with a rear frame of 1e50 kg: valid to read, too extreme to compute."""
    from whipple.linear.parameters import load, to_toml

    values = dict(load("benchmark").values, mB=1e50)
    from whipple.linear.parameters import from_mapping

    path = tmp_path_factory.mktemp("bike") / "extreme.toml"
    path.write_text(to_toml(from_mapping(values, name="extreme")), encoding="utf-8")
    return path


@pytest.mark.parametrize("argv", COMMANDS, ids=lambda a: " ".join(a[:2]))
def test_every_command_refuses_the_same_bicycle_with_the_same_line(capsys, tmp_path, extreme, argv):
    args = [a.format(tmp=tmp_path) for a in argv]
    code, _, err = run(capsys, *args, "--bike", extreme)
    assert code == 2, err
    assert err.strip().splitlines() == [
        "whipple: parameter 'mB': 1e+50 kg: too extreme to compute accurately (the "
        "eigenvalues are not finite, limit 1e-06); scale the bicycle's values closer together"
    ]
    # Refused before anything was written.
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize(
    "argv",
    # params: "write this bicycle's file instead: ..."; coefficients adds the totals file.
    [c for c in COMMANDS if c[0] != "params" and "coefficients" not in c],
    ids=lambda a: " ".join(a[:2]),
)
def test_every_bike_option_has_the_one_help(capsys, argv):
    code, out, _ = run(capsys, *argv[: 2 if argv[0] in ("plot", "design") else 1], "--help")
    assert code == 0
    # argparse wraps lines at spaces and hyphens: compare without whitespace.
    assert "".join(BIKE_HELP.split()) in "".join(out.split())
