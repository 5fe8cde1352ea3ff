"""MCAP logs: round trip, Foxglove-readable layout, a SIGKILLed writer, the CLI."""

from __future__ import annotations

import argparse
import inspect
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from tests.waiting import HANG_GUARD_S
from whipple.cli.simulate import add_simulate_parser, run_simulate
from whipple.linear.parameters import load
from whipple.sim.mcaplog import (
    EIGEN_TOPIC,
    SCENE_TOPICS,
    STATE_FIELDS,
    STATE_TOPIC,
    TF_TOPIC,
    read_log,
    record,
    recover,
)
from whipple.sim.state import Perturbation
from whipple.sim.theory import linear_eigenvalues

ROOT = Path(__file__).resolve().parents[1]


def test_round_trip(tmp_path: Path) -> None:
    p = load("benchmark")
    path = tmp_path / "run.mcap"
    r = record(path, p, 5.0, 1.0, Perturbation.kick(0.3), profile="fast")
    log = read_log(path)
    assert log.complete
    for key in STATE_FIELDS:
        assert np.array_equal(log.traces[key], r.traces[key]), key
    np.testing.assert_array_equal(log.eigenvalues, linear_eigenvalues(p, 5.0)[0])
    assert log.eigen_speed == 5.0
    run = log.metadata["run"]
    assert run["parameters"] == p.as_dict()
    assert run["profile"]["name"] == "fast"
    assert run["mujoco_version"] and run["git_revision"]
    assert run["inertia_adjustments"] == []
    assert log.metadata["result"]["status"] == "completed"
    # The standard (indexed) reader sees JSON messages with JSON schemas.
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(topics) == {STATE_TOPIC, EIGEN_TOPIC, TF_TOPIC, *SCENE_TOPICS}
        for ch in topics.values():
            assert ch.message_encoding == "json"
            schema = summary.schemas[ch.schema_id]
            assert schema.encoding == "jsonschema"
            assert json.loads(schema.data)["type"] == "object"
        n = sum(1 for _ in reader.iter_messages(topics=[STATE_TOPIC]))
        assert n == len(r.t)


def test_file_structure_checked_by_the_mcap_readers(tmp_path: Path) -> None:
    """The block writer's files pass the ``mcap`` package's indexed and streaming readers.

    CRCs of every chunk are validated; statistics, chunk indexes, message indexes and
    summary offsets must agree with the messages actually in the file.
    """
    from mcap.reader import SeekingReader, StreamReader
    from mcap.records import Chunk, Footer, MessageIndex

    path = tmp_path / "run.mcap"
    r = record(path, load("benchmark"), 5.0, 1.0, Perturbation.kick(0.3), profile="fast")
    n = len(r.t)
    with open(path, "rb") as f:
        reader = SeekingReader(f, validate_crcs=True)
        summary = reader.get_summary()
        stats = summary.statistics
        blocks = math.ceil((n - 1) / 100)  # 0.5 s blocks (100 records, the first 101)
        # + the eigenvalues; /tf and the path's tail: one per record; bodies and ghost
        # once; the path so far with every block but the first
        assert stats.message_count == 3 * n + 1 + 2 + blocks - 1
        ids = {c.topic: c.id for c in summary.channels.values()}
        assert stats.channel_message_counts == {
            ids[STATE_TOPIC]: n,
            ids[EIGEN_TOPIC]: 1,
            ids[TF_TOPIC]: n,
            ids[SCENE_TOPICS[0]]: 1,
            ids[SCENE_TOPICS[1]]: 1,
            ids[SCENE_TOPICS[2]]: blocks - 1,
            ids[SCENE_TOPICS[3]]: n,
        }
        # chunks: bodies, eigenvalues, ghost; per block: state, /tf, the path so far (but
        # the first block), its tail
        assert stats.chunk_count == len(summary.chunk_indexes) == 3 + 4 * blocks - 1
        start = read_log(path).metadata["run"]["start_time_ns"]
        assert stats.metadata_count == 2
        assert stats.message_end_time == start + round(r.t[-1] * 1e9)
        msgs = list(reader.iter_messages(topics=[STATE_TOPIC], log_time_order=True))
        assert [m.sequence for _, _, m in msgs] == list(range(n))
        assert [m.log_time for _, _, m in msgs] == [start + round(t * 1e9) for t in r.t]
        assert json.loads(msgs[-1][2].data)["roll"] == r["roll"][-1]
        # A time window is served through the chunk and message indexes.
        lo, hi = start + 200_000_000, start + 300_000_000
        # mcap 1.6 names the window starting_at / ending_before (start_time / end_time,
        # deprecated there, before): the range pyproject admits has both.
        new_names = "starting_at" in inspect.signature(reader.iter_messages).parameters
        window_kw = (
            {"starting_at": lo, "ending_before": hi}
            if new_names
            else {"start_time": lo, "end_time": hi}
        )
        window = list(reader.iter_messages(topics=[STATE_TOPIC], **window_kw))
        stamps = [start + round(t * 1e9) for t in r.t]
        assert [m.log_time for _, _, m in window] == [t for t in stamps if lo <= t < hi]
        assert len(window) == 20
        assert {m.name for m in reader.iter_metadata()} == {"run", "result"}
        f.seek(0)
        records = list(StreamReader(f, skip_magic=False, emit_chunks=True).records)
    assert isinstance(records[-1], Footer)
    chunks = [x for x in records if isinstance(x, Chunk)]
    indexes = [x for x in records if isinstance(x, MessageIndex)]
    assert len(chunks) == len(indexes) == stats.chunk_count
    assert sum(len(i.records) for i in indexes) == 3 * n + 1 + 2 + blocks - 1


_CHILD = """
import sys
from whipple.linear.parameters import load
from whipple.sim.mcaplog import record
from whipple.sim.state import Perturbation
def tell(block):
    print(f"{block['t'][-1]:.6f}", flush=True)
record(sys.argv[1], load("benchmark"), 5.0, 1000.0, Perturbation.kick(0.3),
       profile="fast", block_duration=0.05, on_block=tell)
"""


def test_killed_writer_leaves_readable_file(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen(
        [sys.executable, "-c", _CHILD, str(path)],
        stdout=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    last = 0.0
    deadline = time.monotonic() + HANG_GUARD_S
    try:
        while last < 1.0 and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            last = float(line)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=HANG_GUARD_S)
        proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL
    assert last >= 1.0, "child did not get going"
    log = read_log(path)
    assert not log.complete
    assert "run" in log.metadata and "result" not in log.metadata
    t = log.t
    # Every block reported before the kill is in the file, records contiguous from 0.
    assert t[0] == 0.0 and t[-1] >= last
    np.testing.assert_allclose(np.diff(t), 1.0 / 200.0, rtol=1e-9)
    assert np.all(np.isfinite(log.traces["roll"]))
    # Recovery gives a complete, indexed copy with the same records.
    fixed = tmp_path / "fixed.mcap"
    recover(path, fixed)
    again = read_log(fixed)
    # intact and indexed, but the run did not finish: not "complete"
    assert again.verified and not again.complete
    assert again.metadata["result"]["status"] == "recovered"
    assert np.array_equal(again.t, t) and np.array_equal(again.traces["roll"], log.traces["roll"])
    with open(fixed, "rb") as f:
        summary = make_reader(f).get_summary()
        counts = summary.statistics.channel_message_counts
        ids = {c.topic: c.id for c in summary.channels.values()}
        assert counts[ids[STATE_TOPIC]] == counts[ids[TF_TOPIC]] == len(t)
        assert counts[ids[EIGEN_TOPIC]] == 1


def test_adjusted_inertia_recorded(tmp_path: Path) -> None:
    from whipple.linear.parameters import InertiaWarning
    from whipple.models.inertia import InertiaAdjustedWarning

    with pytest.warns(InertiaWarning):
        p = load("benchmark").replace(IByy=12.2)
    with pytest.warns(InertiaAdjustedWarning):
        record(tmp_path / "adj.mcap", p, 5.0, 0.2, profile="fast")
    (adj,) = read_log(tmp_path / "adj.mcap").metadata["run"]["inertia_adjustments"]
    assert adj["parameter"] == "IByy" and adj["original"] == 12.2


def _parse(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="whipple")
    add_simulate_parser(ap.add_subparsers(dest="command"))
    return ap.parse_args(argv)


def test_cli_simulate(tmp_path: Path, capsys) -> None:
    out = tmp_path / "cli.mcap"
    args = _parse(
        ["simulate", "--speed", "5", "--duration", "0.5", "--out", str(out), "--mode", "weave"]
    )
    assert args.func is run_simulate
    assert run_simulate(args) == 0
    assert "completed" in capsys.readouterr().out
    log = read_log(out)
    assert log.complete and log.t[-1] == pytest.approx(0.5)
    assert log.metadata["run"]["perturbation"]["label"].startswith("eigenmode weave")


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["--speed", "-1"], "--speed"),
        (["--speed", "5", "--duration", "0"], "--duration"),
        (["--speed", "5", "--mode", "weave", "--kick", "1"], "--mode"),
        (["--speed", "5", "--kick", "1", "--roll", "0.1"], "--kick"),
        (["--speed", "5", "--roll", "2"], "--roll"),
        (["--speed", "5", "--bike", "nosuchbike"], "bike"),
    ],
)
def test_cli_bad_input(tmp_path: Path, argv: list[str], option: str) -> None:
    args = _parse(["simulate", *argv, "--out", str(tmp_path / "x.mcap")])
    with pytest.raises(ValueError, match=option):
        run_simulate(args)


def test_cli_bad_out(tmp_path: Path) -> None:
    args = _parse(["simulate", "--speed", "5", "--out", str(tmp_path / "x.txt")])
    with pytest.raises(ValueError, match="--out"):
        run_simulate(args)
