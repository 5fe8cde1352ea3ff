"""The public API agrees with the command line (issue 26 item 14)."""

from __future__ import annotations

import numpy as np
import pytest

import whipple
from whipple.cli.common import Parser
from whipple.cli.simulate import _perturbation, add_simulate_parser


@pytest.fixture(scope="module")
def bike():
    return whipple.load("benchmark")


def _cli_start(bike, *argv: str):
    parser = Parser(prog="whipple")
    add_simulate_parser(parser.add_subparsers(dest="command", parser_class=Parser))
    args = parser.parse_args(
        ["simulate", "--speed", "5", "--duration", "1", "--out", "x.mcap", *argv]
    )
    return _perturbation(args, bike, 5.0)


def test_simulate_starts_as_the_command_line(bike):
    # whipple.simulate(bike, 5.0, T) started upright while the CLI kicks 0.5 rad/s.
    cli = _cli_start(bike)
    run = whipple.simulate(bike, 5.0, 0.05)
    assert run["roll_rate"][0] == pytest.approx(cli.roll_rate)
    assert cli.roll_rate == 0.5
    upright = whipple.simulate(bike, 5.0, 0.05, whipple.Perturbation())
    assert np.max(np.abs(upright["roll"])) < 1e-12  # rad: no kick, rounding only


def test_simulate_takes_the_exact_engine(bike):
    # engine="exact" raised TypeError (MuJoCo's run got an unknown keyword).
    run = whipple.simulate(bike, 5.0, 0.2, engine="exact")
    ref = whipple.simulate(bike, 5.0, 0.2)
    assert run.t[-1] == pytest.approx(0.2)
    assert run["roll_rate"][0] == pytest.approx(ref["roll_rate"][0])
    with pytest.raises(whipple.InputError, match=r"^engine: must be one of mujoco, exact"):
        whipple.simulate(bike, 5.0, 0.2, engine="bullet")


@pytest.mark.parametrize("speeds", [[-1.0], [float("nan")], -0.5])
def test_eigenvalues_refuse_what_the_command_line_refuses(bike, speeds):
    with pytest.raises(whipple.InputError, match=r"^speeds:"):
        whipple.eigenvalues(bike, speeds)


def test_eigenvalues_are_the_linear_ones(bike):
    from whipple.linear.eigen import eigenvalues

    np.testing.assert_array_equal(
        whipple.eigenvalues(bike, [3.0, 5.0]), eigenvalues(bike, [3.0, 5.0])
    )
