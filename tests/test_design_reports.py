"""The design commands' reports from Python: the same JSON and text as the command line.

Each library function of :mod:`whipple.design.studies`, :mod:`whipple.design.coefficients`,
:mod:`whipple.design.iteration_reports` and :mod:`whipple.design.design_chain` is called
directly and its ``to_json()`` compared with what ``whipple design ... --json`` prints
(and its ``lines()`` with the text), plus a few numbers with their source.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.cli_helpers import run, strict_json
from whipple.linear.parameters import load


def _same(report, capsys, *argv):
    """``report.to_json()`` (through strict JSON) equals the command's ``--json`` output."""
    code, out, _ = run(capsys, "design", *argv, "--json")
    assert code == 0
    lib = json.loads(json.dumps(report.to_json(), allow_nan=False, ensure_ascii=False))
    assert lib == strict_json(out)
    code, text, _ = run(capsys, "design", *argv)
    assert code == 0 and text == "\n".join(report.lines()) + "\n"
    return lib


@pytest.fixture(scope="module")
def bench():
    return load("benchmark")


def test_steady_report(capsys, bench):
    from whipple.design.studies import steady_report

    rep = steady_report(bench, [5.0, 6.5])
    d = _same(rep, capsys, "steady", "--bike", "benchmark", "--speeds", "5,6.5")
    # capsize speed of the benchmark, Meijaard et al. 2007 Table 2: 6.024262 m/s
    assert d["detK_zero_speeds"] == [pytest.approx(6.024262, abs=1e-6)]
    assert d["rows"][0]["self_stable"] and not d["rows"][1]["self_stable"]
    assert rep.warnings() == []


def test_response_report_and_csv(capsys, bench, tmp_path):
    from whipple.design.studies import response_report

    rep = response_report(bench, 5.0, "steer", -1.0, 10.0)
    d = _same(rep, capsys, "response", "--bike", "benchmark", "--magnitude", "-1",
              "--duration", "10")  # fmt: skip
    assert d["self_stable"] and d["speed"] == 5.0 and len(d["eigenvalues"]) == 4
    csv_path = tmp_path / "r.csv"
    run(capsys, "design", "response", "--bike", "benchmark", "--magnitude", "-1",
        "--duration", "10", "--csv", str(csv_path))  # fmt: skip
    assert csv_path.read_text() == rep.csv_text()


def test_sidewind_report(capsys, bench):
    from whipple.design.studies import sidewind_report

    rep = sidewind_report(bench, np.linspace(3, 8, 6))
    d = _same(rep, capsys, "sidewind", "--bike", "benchmark")
    # the rear fixed line is the vertical through P_r (section V, Fig. 4)
    assert d["rear_point_ahead_of_fixed_line"] == d["rear_point"][0]
    assert d["M_chi"] == pytest.approx(d["moments_front"][0] + d["moments_rear"][0], rel=1e-12)


def test_misalignment_report(capsys, bench):
    from whipple.design.studies import misalignment_report

    rep = misalignment_report(bench, np.linspace(3, 8, 6), offset=0.01, toe=0.01)
    d = _same(
        rep, capsys, "misalignment", "--bike", "benchmark", "--toe", "0.01", "--offset", "0.01"
    )
    assert d["offset"] == 0.01 and len(d["rows"]) == 6


def test_tricycle_report(capsys, bench):
    from whipple.design.studies import tricycle_report

    rep = tricycle_report(bench, np.linspace(-8, 8, 17), "sine:0.1,1")
    d = _same(rep, capsys, "tricycle", "--bike", "benchmark", "--steer-history", "sine:0.1,1")
    # forward stable, backward never (Appendix B, the shopping cart)
    assert d["backward_ranges"] == [] and d["forward_ranges"]
    assert d["rows"][0]["roots"][0].keys() == {"re", "im"}


def test_side_forces_report(capsys, bench):
    from whipple.design.studies import side_forces_report

    rep = side_forces_report(bench, np.linspace(1, 10, 10), duration=2.0)
    d = _same(rep, capsys, "side-forces", "--bike", "benchmark", "--duration", "2")
    # steady turn: the side forces sum to the centripetal force m_t a (Appendix B)
    for row in d["rows"]:
        assert row["total"] == pytest.approx(row["m_a"], rel=1e-9)


def test_lean_steer_reports(capsys, bench):
    from whipple.design.studies import lean_steer_report, skateboard_from_text

    rep = lean_steer_report(bench, np.linspace(0.5, 10, 20), 1.0)
    d = _same(rep, capsys, "lean-steer", "--bike", "benchmark", "--gain", "1")
    assert d["gain"] == 1.0 and d["stable_ranges"]
    text = "75,1,0.6,0.05"
    sk = lean_steer_report(
        skateboard_from_text(text), np.linspace(0.5, 10, 20), 0.3, name=f"skateboard {text}"
    )
    _same(sk, capsys, "lean-steer", "--skateboard", text, "--gain", "0.3")


def test_study_input_errors_are_input_errors(bench):
    from whipple.design.studies import skateboard_from_text, steer_history, tricycle_report
    from whipple.errors import InputError

    with pytest.raises(InputError, match="steer-history"):
        steer_history("ramp:1")
    with pytest.raises(InputError, match="skateboard"):
        skateboard_from_text("1,2")
    with pytest.raises(InputError, match="samples"):
        tricycle_report(bench, [1.0], samples=2)


def test_coefficient_report(capsys):
    from whipple.design.coefficients import coefficient_report

    rep = coefficient_report("benchmark", 1.0, 2.0, np.linspace(0.5, 12, 24))
    code, out, err = run(capsys, "design", "coefficients", "--bike", "benchmark", "--out", "-",
                         "--steer-spring", "1", "--steer-damper", "2")  # fmt: skip
    assert code == 0 and rep.to_json() == strict_json(out)
    assert err == "\n".join(rep.lines()) + "\n"
    plain = coefficient_report("benchmark").to_json()
    # the benchmark's stable range, Meijaard et al. 2007: 4.292383 to 6.024262 m/s
    assert plain["stable_ranges"] == [
        [pytest.approx(4.292383, abs=1e-6), pytest.approx(6.024262, abs=1e-6)]
    ]
    assert plain["limiting_tests"] == [["RH", "E"]] and len(plain["table"]) == 24


def test_sensitivity_report(capsys):
    from whipple.design.iteration_reports import sensitivity_report

    rep = sensitivity_report("benchmark")
    code, out, _ = run(capsys, "design", "sensitivity", "--bike", "benchmark", "--json")
    assert code == 0 and rep.to_json() == strict_json(out)
    code, out, _ = run(capsys, "design", "sensitivity", "--bike", "benchmark")
    assert out == "\n".join(rep.lines()) + "\n"
    assert rep.table.ends.low == pytest.approx(4.292383, abs=1e-6)  # Meijaard 2007


def test_optimise_report(capsys):
    from whipple.design.iteration_reports import optimise_report

    rep = optimise_report("benchmark", steps=3)
    code, out, err = run(capsys, "design", "optimise", "--bike", "benchmark", "--out", "-",
                         "--steps", "3")  # fmt: skip
    assert code == 0 and out == rep.to_toml() and err == "\n".join(rep.lines()) + "\n"
    assert rep.result.steps[0].low == pytest.approx(4.292383, abs=1e-6)


def test_params_report(capsys, tmp_path):
    from whipple.design.design_chain import params_report

    rep = params_report("typical")
    f2 = tmp_path / "F2.toml"
    assert run(capsys, "design", "params", "--design", "typical", "--out", str(f2))[0] == 0
    assert f2.read_text() == rep.benchmark_toml()
    assert (tmp_path / "F2_p17.toml").read_text() == rep.assemblies_toml()
