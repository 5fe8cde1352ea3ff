"""Logs from any simulator (``whipple compare --log``, issue 12): round trip of the rig's
own logs through MCAP and CSV, and bad logs named by problem and column."""

from __future__ import annotations

import numpy as np
import pytest

from whipple.compare.foreign import LogError, compare_log, read_foreign, write_csv
from whipple.compare.modal import FitSettings, fit_traces
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import load
from whipple.sim.engines import make_engine, record_run
from whipple.sim.state import Perturbation

P = load("benchmark")


@pytest.fixture(scope="module", params=["mujoco", "exact"])
def native(request, tmp_path_factory):
    """A 5 s, 5 m/s, 0.005 rad/s kick run of each engine, logged, and its own fit."""
    path = tmp_path_factory.mktemp("logs") / f"{request.param}.mcap"
    run = record_run(
        path,
        make_engine(request.param, P, profile="fast"),
        5.0,
        5.0,
        Perturbation.kick(0.005),
        record_rate=100.0,
    )
    fit = fit_traces(run["t"], run["roll"], run["steer"], eigenvalues(P, 5.0)[0], FitSettings())
    return request.param, path, run, fit


def test_round_trip_mcap_and_csv_give_the_native_fit(native, tmp_path):
    name, path, _, fit = native
    log = read_foreign(path)
    csv = tmp_path / f"{name}.csv"
    write_csv(csv, log.traces)
    want = {m.name: m.varpro for m in fit.modes if m.varpro is not None}
    for source in (path, csv):
        got = compare_log(P, read_foreign(source))
        for m in got.fit.modes:
            if m.name in want:
                assert abs(m.varpro - want[m.name]) <= 1e-12 * abs(want[m.name])
        assert abs(got.phase) < 0.1  # weave shape in phase with the theory's (rad)
    exact = got  # the CSV's comparison
    if name == "exact":  # the exact model from its own first sample: the same run
        assert exact.trajectory.worst < 1e-9
    else:  # the fast profile's soft contact against the exact model
        assert exact.trajectory.worst == pytest.approx(1.6e-3, rel=0.1)


def test_flipped_steer_sign_is_caught(native, tmp_path):
    _, path, _, _ = native
    tr = dict(read_foreign(path).traces)
    tr["steer"] = -tr["steer"]
    tr["steer_rate"] = -tr["steer_rate"]
    bad = tmp_path / "flipped.csv"
    write_csv(bad, tr)
    with pytest.raises(LogError, match=r"column 'steer': the sign convention looks flipped"):
        compare_log(P, read_foreign(bad))


def _csv(tmp_path, header: str, rows: list[str]):
    path = tmp_path / "log.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


ROWS = [f"{0.01 * i},{1e-3 * np.sin(i / 5)},{2e-3 * np.cos(i / 5)},5" for i in range(20)]


@pytest.mark.parametrize(
    ("header", "rows", "message"),
    [
        ("t,roll,speed", [r.rsplit(",", 2)[0] + ",5" for r in ROWS], r"column 'steer': missing"),
        ("time,roll,steer,speed", ROWS, r"column 't': missing"),
        ("t,roll,steer", [r.rsplit(",", 1)[0] for r in ROWS], r"column 'speed': missing"),
        ("t,roll,steer,speed", [*ROWS[:5], "0.05,nan,0,5", *ROWS[6:]], r"'roll': NaN at sample 5"),
        ("t,roll,steer,speed", [*ROWS[:8], ROWS[6], *ROWS[9:]], r"'t': time not strictly"),
        ("t,roll,steer,speed", [*ROWS[:3], "0.03,x,0,5", *ROWS[4:]], r"'roll': line 5 has 'x'"),
        ("t,roll,steer,speed", ROWS[:5], r"'t': 5 samples"),
    ],
)
def test_bad_csv_named(tmp_path, header, rows, message):
    with pytest.raises(LogError, match=message):
        read_foreign(_csv(tmp_path, header, rows))


def test_speed_option_and_extra_columns(tmp_path):
    path = _csv(tmp_path, "t,roll,steer,other", [r.rsplit(",", 1)[0] + ",7" for r in ROWS])
    log = read_foreign(path, speed=4.5)
    assert log.speed == 4.5 and set(log.traces) == {"t", "roll", "steer"}


def _whipple(*args, cwd):
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, "-m", "whipple", *args], cwd=cwd, capture_output=True, text=True
    )


def test_cli_csv_missing_column_exits_2_naming_it(tmp_path):
    path = _csv(tmp_path, "t,roll,speed", [r.rsplit(",", 2)[0] + ",5" for r in ROWS])
    res = _whipple("compare", "--bike", "benchmark", "--log", str(path), "--out", "o", cwd=tmp_path)
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "column 'steer': missing" in res.stderr


def test_cli_exact_engine_log_fields_and_singular_exit_3(tmp_path):
    from whipple.sim.mcaplog import STATE_FIELDS, read_log

    res = _whipple(
        "simulate",
        "--engine",
        "exact",
        "--bike",
        "benchmark",
        "--speed",
        "5",
        "--duration",
        "6",
        "--kick",
        "0.005",
        "--out",
        "ex.mcap",
        cwd=tmp_path,
    )
    assert res.returncode == 0, res.stderr
    log = read_log(tmp_path / "ex.mcap")
    assert log.complete and set(STATE_FIELDS) <= set(log.traces)
    assert {"pitch", "rear_wheel", "front_wheel", "energy"} <= set(STATE_FIELDS)
    # energy conserved to 1e-10 relative, wheel angles rolling forward (negative)
    e = log.traces["energy"]
    assert np.max(np.abs(e - e[0])) < 1e-10 * e[0]
    assert log.traces["rear_wheel"][-1] == pytest.approx(-6.0 * 5.0 / P.values["rR"], rel=1e-3)
    # the log compares through --log and passes the gate
    res = _whipple("compare", "--bike", "benchmark", "--log", "ex.mcap", "--out", "o", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    # at 1 m/s a 0.5 rad/s kick turns the front wheel across the frame and the bicycle
    # falls (issue 24: no longer a singular stop): exit 0, the log ends at the fall
    res = _whipple(
        "simulate",
        "--engine",
        "exact",
        "--bike",
        "benchmark",
        "--speed",
        "1",
        "--duration",
        "5",
        "--kick",
        "0.5",
        "--out",
        "s.mcap",
        cwd=tmp_path,
    )
    assert res.returncode == 0, res.stderr
    assert "fell at t = 0.9211 s" in res.stdout
    log = read_log(tmp_path / "s.mcap")
    assert log.verified and log.t[-1] == pytest.approx(0.9211, abs=1e-3)


def test_mcap_written_by_another_tool(native, tmp_path):
    """Only a /sim/state channel of JSON messages with t, roll, steer, speed: no rig
    metadata, schema, CRCs or index; the fit is the native one."""
    import json as _json

    from mcap.writer import CompressionType, Writer

    _, path, _, fit = native
    tr = read_foreign(path).traces
    other = tmp_path / "other.mcap"
    with open(other, "wb") as f:
        w = Writer(f, compression=CompressionType.NONE, enable_crcs=False)
        w.start(profile="", library="another tool")
        sid = w.register_schema("State", "jsonschema", b"{}")
        cid = w.register_channel("/sim/state", "json", sid)
        for i in range(tr["t"].size):
            row = {k: float(tr[k][i]) for k in ("t", "roll", "steer", "speed")}
            stamp = round(float(tr["t"][i]) * 1e9)
            w.add_message(cid, stamp, _json.dumps(row).encode(), stamp)
        w.finish()
    log = read_foreign(other)
    assert set(log.traces) == {"t", "roll", "steer", "speed"}
    got = compare_log(P, log)
    want = fit.mode("weave").varpro
    assert abs(got.fit.mode("weave").varpro - want) <= 1e-12 * abs(want)


def test_damaged_rig_log_is_refused(native, tmp_path):
    """issue 22 item 3: bit-flipped copies of a rig log (one had lost 209 of 601 samples)
    and a copy cut in half were compared and PASSed; each is now refused, naming why."""
    _, path, _, _ = native
    data = path.read_bytes()
    assert read_foreign(path).t.size == 501  # the intact log reads
    bad = tmp_path / "bad.mcap"
    for k in range(48):
        i = 8 + k * (len(data) - 16) // 48  # spread over the whole file past the magic
        flipped = bytearray(data)
        flipped[i] ^= 1 << (k % 8)
        bad.write_bytes(bytes(flipped))
        with pytest.raises(LogError, match=r"bad\.mcap: .*(damaged|incomplete)"):
            read_foreign(bad)
    for cut in (len(data) // 2, len(data) - 1, len(data) - 40):
        bad.write_bytes(data[:cut])
        with pytest.raises(LogError, match=r"incomplete|damaged"):
            read_foreign(bad)


def test_cli_log_cut_in_half_exits_2(native, tmp_path):
    _, path, _, _ = native
    half = tmp_path / "half.mcap"
    half.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    res = _whipple("compare", "--bike", "benchmark", "--log", str(half), "--out", "o", cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and "half.mcap: incomplete MCAP file" in res.stderr
    assert not (tmp_path / "o" / "report.md").exists()


def _rows(n: int, dt: float, t0: float = 0.0, speed: float = 5.0) -> list[str]:
    return [
        f"{t0 + dt * i!r},{1e-3 * np.sin(i / 5)},{2e-3 * np.cos(i / 5)},{speed}" for i in range(n)
    ]


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        # issue 22 item 4: 20 rows over 1e6 s allocated 15.7 GB in the exact model's run
        ([*ROWS[:19], "1000000.0,0,0,5"], r"column 't': spans 1e\+06 s, more than the 600 s"),
        (_rows(20, 1e6 / 19), r"column 't': spans 1e\+06 s"),
        (_rows(20, 0.01, speed=1e6), r"column 'speed': initial speed 1e\+06 m/s, more than 100"),
        (_rows(20, 1e-5 / 3), None),  # 6 samples of 300 kHz is bounded work
        (_rows(2000, 200.0 / 1999), None),  # 10 Hz over 200 s: 2000 records
    ],
)
def test_foreign_log_bounds_checked_up_front(tmp_path, rows, message):
    path = _csv(tmp_path, "t,roll,steer,speed", rows)
    if message is None:
        read_foreign(path)
    else:
        with pytest.raises(LogError, match=message):
            read_foreign(path)


def test_foreign_log_records_and_samples_bounded(tmp_path, monkeypatch):
    import whipple.compare.foreign as foreign

    # 100 kHz over 10 s would be 1e6 exact-model records: refused before any run
    with pytest.raises(LogError, match=r"would need .* records of the exact model \(limit"):
        foreign.check_bounds(
            foreign.ForeignLog("fast.csv", "csv", {"t": np.arange(1000001) * 1e-5}, 0.0, 5.0)
        )
    monkeypatch.setattr(foreign, "MAX_SAMPLES", 30)
    with pytest.raises(LogError, match=r"log\.csv: more than 30 samples"):
        read_foreign(_csv(tmp_path, "t,roll,steer,speed", _rows(40, 0.01)))


def test_absolute_timestamps_use_the_first_time_as_origin(native, tmp_path):
    # issue 22 item 5: t from 1.7e9 s gave FAIL ("the matrix pencil needs uniformly spaced
    # samples") where the same data from t = 0 passes.
    _, path, _, _ = native
    tr = dict(read_foreign(path).traces)
    rel = tmp_path / "rel.csv"
    write_csv(rel, tr)
    absolute = tmp_path / "abs.csv"
    write_csv(absolute, {**tr, "t": tr["t"] + 1.7e9})
    a, b = read_foreign(rel), read_foreign(absolute)
    assert b.t0 == 1.7e9 and np.max(np.abs(a.t - b.t)) < 1e-12
    got, want = compare_log(P, b), compare_log(P, a)
    assert got.fit.refused is None
    assert abs(got.fit.mode("weave").varpro - want.fit.mode("weave").varpro) < 1e-9


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        (
            "dup.csv",
            "t,roll,roll,steer,speed\n" + "\n".join(r + ",0" for r in ROWS),
            r"dup\.csv: line 1: column 'roll' appears more than once",
        ),
        ("empty.mcap", "", r"empty\.mcap: empty file$"),
        ("junk.mcap", "t,roll\n1,2\n", r"junk\.mcap: not an MCAP file"),
        (
            "junk.csv",
            "x" * 250 + "\n" + "y" * 250 + "\n",
            r"found 'xxxxxxxxxxxxxxxxxxxxx\.\.\.'\)$",
        ),
        (
            "nul.csv",
            "t,roll,steer,speed\n0,\0,0,5\n",
            r"nul\.csv: column 'roll': line 2 has '\\x00', not a number",
        ),
        (
            "back.csv",
            "t,roll,steer,speed\n" + "\n".join([*ROWS[:8], ROWS[6], *ROWS[9:]]),
            r"\(t = 0\.07 then 0\.06 s\)",
        ),
    ],
)
def test_foreign_log_messages_one_line_naming_the_file(tmp_path, name, content, message):
    # issue 22 item 6: a numpy shape error, np.float64(3.0), "empty CSV file" for an
    # .mcap, and 250 characters of junk quoted as column names
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(LogError, match=message) as err:
        read_foreign(path)
    text = str(err.value)
    assert "\n" not in text and "np.float64" not in text and len(text) < 200
