"""Fault injection (issue 10): the rig never reports a wrong verdict.

One test (or a few) per item of the issue: corrupted logs, falls and inputs between
records, durations, physically broken runs, atomic outputs on a full disk, SIGTERM and
Ctrl-C, a killed ``compare``, two writers, memory, extreme parameters, log recovery, the
first step's contacts, the CI workflow. Fast unless marked slow.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest

from tests.waiting import HANG_GUARD_S
from whipple.cli.simulate import add_simulate_parser
from whipple.linear.parameters import ParameterSet, load
from whipple.models.mjcf import build_mjcf
from whipple.models.profiles import PROFILES
from whipple.sim import rollout
from whipple.sim.inputs import TorquePulse
from whipple.sim.mcaplog import (
    LogIntegrityError,
    describe_log,
    read_log,
    record,
    recover,
    verify_log,
)
from whipple.sim.mcapstream import MAGIC
from whipple.sim.outlock import OutputLocked, lock_output
from whipple.sim.progress import Progress
from whipple.sim.rollout import SimulationError, Simulator
from whipple.sim.state import Perturbation

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "whipple"]


@pytest.fixture(scope="module")
def bench() -> ParameterSet:
    return load("benchmark")


@pytest.fixture(scope="module")
def fast(bench) -> Simulator:
    return Simulator(bench, "fast")


def _simulate(argv: list[str]) -> int:
    ap = argparse.ArgumentParser()
    add_simulate_parser(ap.add_subparsers())
    args = ap.parse_args(["simulate", *argv])
    return args.func(args)


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    env.pop("WHIPPLE_DEBUG", None)
    return env


# ---------------------------------------------------------------------------------------
# 1. Corrupted logs are never read as complete, never reused, never re-sealed


@pytest.fixture(scope="module")
def small_log(tmp_path_factory, bench) -> bytes:
    """A small finished log (0.02 s at 500 Hz: 11 records, 4 chunks)."""
    path = tmp_path_factory.mktemp("small") / "small.mcap"
    record(path, bench, 5.0, 0.02, Perturbation.kick(0.3), profile="fast",
           record_rate=500.0, block_duration=0.005)  # fmt: skip
    return path.read_bytes()


def _undetected_flips(small_log: bytes, bits) -> list[int]:
    from whipple.sim.mcaplog import _integrity

    data = bytearray(small_log)
    assert _integrity(bytes(data)) is None
    missed = []
    for bit in bits:
        data[bit >> 3] ^= 1 << (bit & 7)
        if _integrity(bytes(data)) is None:
            missed.append(int(bit))
        data[bit >> 3] ^= 1 << (bit & 7)
    return missed


@pytest.mark.slow
def test_every_bit_flip_of_a_finished_log_is_detected(small_log) -> None:
    n_bits = 8 * len(small_log)
    missed = _undetected_flips(small_log, range(n_bits))  # every single-bit flip
    assert not missed, f"{len(missed)} of {n_bits} flips undetected, first at bit {missed[0]}"


def test_sampled_bit_flips_of_a_finished_log_are_detected(small_log, tmp_path) -> None:
    # The default set's share of the exhaustive test above (slow): every bit of the
    # first and last 64 bytes (magic, header, summary offsets, footer) and 2000 more.
    data = bytearray(small_log)
    n_bits = 8 * len(data)
    rng = np.random.default_rng(7)
    bits = np.r_[np.arange(512), np.arange(n_bits - 512, n_bits), rng.choice(n_bits, 2000)]
    missed = _undetected_flips(small_log, bits)
    assert not missed, f"{len(missed)} of {bits.size} flips undetected, first at bit {missed[0]}"
    # ... and through the reader every consumer uses: a sample of flips over the file.
    path = tmp_path / "flipped.mcap"
    for bit in rng.choice(n_bits, size=150, replace=False):
        data[bit >> 3] ^= 1 << (bit & 7)
        path.write_bytes(bytes(data))
        data[bit >> 3] ^= 1 << (bit & 7)
        log = read_log(path)
        assert not log.complete and not log.verified, bit
        with pytest.raises(LogIntegrityError, match=r"flipped\.mcap"):
            verify_log(path)


def test_truncated_and_zeroed_logs_are_not_complete(small_log, tmp_path) -> None:
    path = tmp_path / "cut.mcap"
    for cut in (len(small_log) - 1, len(small_log) // 2, 9, 0):
        path.write_bytes(small_log[:cut])
        assert not read_log(path).complete, cut
    zeroed = bytearray(small_log)
    zeroed[200:260] = bytes(60)
    path.write_bytes(bytes(zeroed))
    assert not read_log(path).complete


def _flip_in_chunk(path: Path) -> None:
    """Flip one bit inside the compressed data of the first /sim/state chunk."""
    data = bytearray(path.read_bytes())
    at = data.index(b"zstd") + 40
    data[at] ^= 0x10
    path.write_bytes(bytes(data))


def test_compare_redoes_a_corrupted_log_and_never_reseals_it(bench, tmp_path) -> None:
    from whipple.compare.mcapfit import add_fit, read_fit
    from whipple.compare.pipeline import log_path, run_comparison

    kw = {"profile": "fast", "duration": 2.0, "jobs": 1, "progress": False}
    first = run_comparison(bench, np.array([5.0]), tmp_path, **kw)
    path = log_path(tmp_path, 5.0)
    assert read_log(path).complete and read_fit(path) is not None
    good = read_log(path).traces["roll"]
    _flip_in_chunk(path)
    assert not read_log(path).complete
    with pytest.raises(LogIntegrityError):  # the fit step refuses to re-seal it
        add_fit(path, {"speed": 5.0, "modes": []})
    again = run_comparison(bench, np.array([5.0]), tmp_path, **kw)
    assert not again.speeds[0].reused  # redone, not "1 of 1 reused"
    assert np.array_equal(read_log(path).traces["roll"], good)
    assert [m.as_dict() for m in again.speeds[0].modes] == [
        m.as_dict() for m in first.speeds[0].modes
    ]
    third = run_comparison(bench, np.array([5.0]), tmp_path, **kw)
    assert third.speeds[0].reused  # an intact log is still reused


# ---------------------------------------------------------------------------------------
# 2. Falls are found at the physics rate; 3. inputs act at the physics rate;
# 4. runs end at the requested time


def test_fall_found_whatever_the_record_rate(fast) -> None:
    dense = fast.run(1.0, 60.0, Perturbation.kick(0.5), record_rate=200.0)
    sparse = fast.run(1.0, 60.0, Perturbation.kick(0.5), record_rate=0.2)
    half = fast.run(1.0, 60.0, Perturbation.kick(0.5), record_rate=0.5)
    assert dense.fallen and sparse.fallen and half.fallen
    # the same step, whatever the record rate: the first step beyond the angle
    assert sparse.fall_time == half.fall_time == dense.fall_time
    assert sparse.t[-1] == sparse.fall_time and sparse.n_steps == dense.n_steps
    assert abs(sparse["roll"][-1]) > rollout.DEFAULT_FALL_ANGLE
    assert abs(sparse["roll"][-1]) < rollout.DEFAULT_FALL_ANGLE + 0.01
    assert sparse["speed"][-1] > 0


def test_fall_within_the_first_steps_is_a_breakdown(fast, tmp_path, capsys) -> None:
    with pytest.raises(SimulationError, match="integration broke down"):
        fast.run(5.0, 1.0, Perturbation(roll=1.0, roll_rate=2000.0), fall_angle=1.01)
    argv = ["--speed", "5", "--duration", "1", "--out", str(tmp_path / "b.mcap")]
    with pytest.raises(SimulationError):  # the whipple command: exit 3, one line
        _simulate([*argv, "--roll", "1.0", "--roll-rate", "2000", "--fall-angle", "1.01"])


def test_pulse_between_records_is_applied_and_recorded(fast, tmp_path) -> None:
    pulse = TorquePulse(2.0, 0.503, 0.004)  # 4 ms, between two 10 Hz records
    start = Perturbation.kick(0.1)
    none = fast.run(5.0, 2.0, start, record_rate=10.0)
    slow = fast.run(5.0, 2.0, start, record_rate=10.0, steer_torque=pulse)
    dense = fast.run(5.0, 2.0, start, record_rate=1000.0, steer_torque=pulse)
    assert slow.metadata["steer_impulse_applied"] == pytest.approx(2.0 * 0.004, rel=1e-9)
    assert slow.metadata["steer_torque"] == pulse.as_dict()
    # inputs do not depend on the record rate: the states agree bitwise at shared times
    assert np.array_equal(slow.qpos, dense.qpos[::100])
    assert np.abs(slow["steer"] - none["steer"]).max() > 1e-3
    assert np.count_nonzero(dense["steer_torque"]) == 4  # 1 kHz records see the pulse
    path = tmp_path / "pulse.mcap"
    argv = ["--speed", "5", "--duration", "2", "--out", str(path), "--record-rate", "10"]
    assert _simulate([*argv, "--torque-pulse", "2", "0.503", "0.004"]) == 0
    meta = read_log(path).metadata
    assert meta["run"]["steer_torque"] == pulse.as_dict()
    assert meta["result"]["steer_impulse_applied"] == pytest.approx(0.008, rel=1e-9)


def test_pulse_shorter_than_a_step_is_refused(fast) -> None:
    with pytest.raises(ValueError, match="steer_torque: a pulse of 5e-05 s"):
        fast.run(5.0, 1.0, steer_torque=TorquePulse(1.0, 0.5, 5e-5))


def test_duration_is_run_to_the_end(fast) -> None:
    r = fast.run(5.0, 10.0, Perturbation.kick(0.1), record_rate=0.15)
    assert r.status == "completed" and r.t[-1] == 10.0 and r.n_steps == 100_000
    np.testing.assert_allclose(r.t, [0.0, 6.6667, 10.0])
    with pytest.raises(ValueError, match=r"duration: .* whole number of time steps"):
        fast.run(5.0, 1.00005, Perturbation.kick(0.1))


# ---------------------------------------------------------------------------------------
# 5. Physically broken runs are flagged


def test_sliding_tyres_make_a_suspect_run(bench, tmp_path) -> None:
    xml = build_mjcf(bench, "fast").replace('friction="2.0 2.0 ', 'friction="0.001 0.001 ')
    assert xml.count('friction="0.001 ') == 2
    sim = Simulator(bench, "fast", mjcf=xml)
    path = tmp_path / "slide.mcap"
    r = record(path, sim, 5.0, 0.5, Perturbation.kick(0.5))
    assert r.status == "suspect"
    assert any(w.startswith("slip speed") for w in r.warnings)
    result = read_log(path).metadata["result"]
    assert result["status"] == "suspect" and result["warnings"] == r.warnings
    ok = Simulator(bench, "fast").run(5.0, 2.0, Perturbation.kick(0.5))
    assert ok.status == "completed" and not ok.warnings
    checks = ok.metadata["checks"]
    assert checks["max_slip"] < rollout.SLIP_LIMIT * 5.0 / 20  # a margin of 60
    assert checks["max_energy_change"] < 1e-2 * checks["limits"]["energy"]


def test_simulate_reports_a_suspect_run(monkeypatch, tmp_path, capsys) -> None:
    monkeypatch.setattr(rollout, "SLIP_LIMIT", 1e-12)
    path = tmp_path / "s.mcap"
    code = _simulate(["--speed", "5", "--duration", "0.5", "--out", str(path)])
    err = capsys.readouterr().err
    assert code == 1
    assert "simulate: warning: slip speed" in err
    assert read_log(path).metadata["result"]["status"] == "suspect"


# ---------------------------------------------------------------------------------------
# 6. Atomic outputs and no stale verdict; 12. full disk errors name the file


@pytest.fixture
def tiny_disk(tmp_path):
    """A 64 KiB tmpfs (root only; skipped elsewhere)."""
    if os.geteuid() != 0 or not shutil.which("mount"):
        pytest.skip("mounting a tmpfs needs root")
    mnt = tmp_path / "tiny"
    mnt.mkdir()
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)],
                         capture_output=True)  # fmt: skip
    if res.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs: {res.stderr.decode().strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def _fill(mnt: Path, leave: int = 0) -> None:
    fd = os.open(mnt / "filler", os.O_WRONLY | os.O_CREAT)
    try:
        while True:
            os.write(fd, bytes(4096))
    except OSError:
        pass
    finally:
        os.close(fd)
    if leave:
        size = (mnt / "filler").stat().st_size
        os.truncate(mnt / "filler", max(0, size - leave))


def test_full_disk_log_error_names_the_file(tiny_disk) -> None:
    path = tiny_disk / "run.mcap"
    with pytest.raises(OSError) as info:
        _simulate(["--speed", "5", "--duration", "20", "--out", str(path)])
    assert info.value.errno == 28 and "run.mcap" in str(info.value)
    assert not path.exists()  # no INCOMPLETE log under the final name (issue 22 item 13)


def test_full_disk_report_leaves_no_old_verdict(bench, tmp_path, tiny_disk) -> None:
    from whipple.compare.pipeline import clear_report, run_comparison
    from whipple.compare.report import write_report

    comp = run_comparison(bench, np.array([5.0]), tmp_path / "c", profile="fast",
                          duration=2.0, jobs=1, progress=False)  # fmt: skip
    out = tiny_disk / "report"
    out.mkdir()
    (out / "report.md").write_text("**PASS**: old verdict\n")
    (out / "report.json").write_text('{"passed": true}')
    clear_report(out)  # what run_comparison does first
    _fill(tiny_disk, leave=8192)
    with pytest.raises(OSError) as info:
        write_report(comp, out)
    assert info.value.errno == 28 and str(out) in str(info.value)
    left = sorted(p.name for p in out.iterdir())
    assert "report.md" not in left and "report.json" not in left, left
    assert not [n for n in left if n.endswith(".tmp")], left
    for name in left:  # whatever was written is complete
        assert (out / name).stat().st_size > 0


def test_report_files_are_replaced_atomically(bench, tmp_path, monkeypatch) -> None:
    from whipple.compare import report
    from whipple.compare.pipeline import run_comparison

    out = tmp_path / "r"
    comp = run_comparison(bench, np.array([5.0]), out, profile="fast", duration=2.0,
                          jobs=1, progress=False)  # fmt: skip
    report.write_report(comp, out)
    before = (out / "report.json").read_text()

    def broken(path, text):
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(report, "atomic_write_text", broken)
    with pytest.raises(OSError):
        report.write_report(comp, out)
    assert (out / "report.json").read_text() == before  # old file whole, never empty


# ---------------------------------------------------------------------------------------
# 7. SIGTERM and Ctrl-C close the log with a status, without waiting for MuJoCo


def _default_sigint() -> None:
    """In the child: Ctrl-C's default action, as in a terminal.

    A test runner started as a background job (``cmd &``) inherits SIGINT ignored, and a
    Python started with SIGINT ignored keeps ignoring it; restore the default so that the
    child installs its KeyboardInterrupt handler whatever started the tests.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _communicate(proc: subprocess.Popen, timeout: float) -> tuple[bytes, bytes]:
    """``proc.communicate`` that kills and reaps the child if it does not end in time."""
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise


def _start_simulate(
    tmp_path: Path, *extra: str, size: int = 20_000
) -> tuple[subprocess.Popen, Path]:
    path = tmp_path / "sig.mcap"
    argv = [*CLI, "simulate", "--speed", "5", "--duration", "600", "--out", str(path),
            "--kick", "0.1", *extra]  # fmt: skip
    proc = subprocess.Popen(
        argv,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=_default_sigint,
    )
    partial = path.with_name(path.name + ".partial")
    deadline = time.monotonic() + HANG_GUARD_S
    while time.monotonic() < deadline:
        if partial.exists() and partial.stat().st_size > size:
            return proc, path
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    proc.kill()
    raise AssertionError(f"simulate did not get going: {proc.communicate()}")


@pytest.mark.parametrize(
    ("sig", "status"), [(signal.SIGTERM, "terminated"), (signal.SIGINT, "interrupted")]
)
@pytest.mark.parametrize("size", [20_000, 300_000], ids=["as-the-log-opens", "mid-run"])
def test_signal_closes_the_log_with_a_status(tmp_path, sig, status, size) -> None:
    # 20 kB: the log's header, schemas and bodies are being written (25 kB); the signal
    # then arrives in LogWriter's constructor or the first MuJoCo chunk, where 9 of 80
    # tries under load once left NAME.partial or exit 70 (tests/test_signals.py).
    proc, path = _start_simulate(tmp_path, size=size)
    proc.send_signal(sig)
    _, err = _communicate(proc, HANG_GUARD_S)
    expected = 143 if sig == signal.SIGTERM else 130  # 128 + signal number, as the shell
    assert proc.returncode == expected, (proc.returncode, err)
    assert path.exists(), (sorted(q.name for q in tmp_path.iterdir()), err.decode())
    log = read_log(path)
    assert log.verified and not log.complete
    assert log.metadata["result"]["status"] == status
    assert "INTERRUPTED" in describe_log(path)[0]  # info does not call it complete
    if size > 100_000:
        assert log.t.size > 100  # the records written before the signal are kept


def test_interrupt_does_not_wait_for_a_long_step(bench) -> None:
    # What the loop guarantees, whatever the machine's load: MuJoCo steps in chunks of at
    # most _CHUNK_STEPS, and Python runs its signal handlers between two chunks, so a
    # Ctrl-C that arrives during a chunk stops the run before the next one, long before
    # the next record (0.2 Hz on the accurate profile: 1,000,000 steps between records).
    sim = Simulator(bench, "accurate")
    calls: list[int] = []

    class Interrupting:
        """mujoco.rollout.Rollout that delivers SIGINT during its third chunk."""

        def __init__(self, inner) -> None:
            self.inner = inner

        def rollout(self, *args, nstep: int, **kwargs) -> None:
            calls.append(nstep)
            self.inner.rollout(*args, nstep=nstep, **kwargs)
            if len(calls) == 3:
                signal.raise_signal(signal.SIGINT)

    from mujoco.rollout import Rollout

    sim._rollout = Interrupting(Rollout(nthread=0))
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            sim.run(5.0, 600.0, Perturbation.kick(0.1), record_rate=0.2)
    finally:
        signal.signal(signal.SIGINT, previous)
    steps_per_record = round(1.0 / (0.2 * sim.built.model.opt.timestep))
    assert len(calls) == 3  # no chunk after the signal
    assert max(calls) <= rollout._CHUNK_STEPS < steps_per_record


def test_interrupted_subprocess_closes_its_log_between_records(tmp_path) -> None:
    # The same, end to end: Ctrl-C between two records (0.2 Hz) closes the log at once.
    proc, path = _start_simulate(tmp_path, "--profile", "accurate", "--record-rate", "0.2", size=0)
    proc.send_signal(signal.SIGINT)
    _, err = _communicate(proc, HANG_GUARD_S)
    assert proc.returncode == 130, err
    log = read_log(path)
    assert log.metadata["result"]["status"] == "interrupted"


# ---------------------------------------------------------------------------------------
# 8. A killed compare takes its workers with it


def _children(pid: int) -> list[int]:
    kids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[1]) == pid:
            kids.append(int(entry.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_killed_compare_leaves_no_worker(tmp_path, sig) -> None:
    argv = [*CLI, "compare", "--bike", "benchmark", "--speeds", "4,5,6", "--profile",
            "accurate", "--duration", "30", "--jobs", "2", "--quiet", "--out",
            str(tmp_path / "c")]  # fmt: skip
    proc = subprocess.Popen(argv, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + HANG_GUARD_S
    workers: list[int] = []
    rollouts = tmp_path / "c" / "rollouts"
    while time.monotonic() < deadline:
        workers = [w for w in _children(proc.pid) if _alive(w)]
        partials = list(rollouts.glob("*.partial")) if rollouts.exists() else []
        if len(partials) >= 2 and all(p.stat().st_size > 1000 for p in partials):
            break
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.1)
    workers = [w for w in _children(proc.pid) if _alive(w)]
    assert len(workers) >= 2, workers
    proc.send_signal(sig)
    proc.communicate(timeout=HANG_GUARD_S)
    deadline = time.monotonic() + HANG_GUARD_S
    while time.monotonic() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.1)
    survivors = [w for w in workers if _alive(w)]
    for w in survivors:  # clean up before failing
        os.kill(w, signal.SIGKILL)
    assert not survivors
    sizes = {p: p.stat().st_size for p in rollouts.iterdir()}
    time.sleep(0.5)
    assert sizes == {p: p.stat().st_size for p in rollouts.iterdir()}  # nobody writes
    if sig == signal.SIGTERM:
        assert proc.returncode == 143


# ---------------------------------------------------------------------------------------
# 9. Two writers of one output


def test_second_simulate_to_the_same_file_is_refused(tmp_path) -> None:
    path = tmp_path / "one.mcap"
    with lock_output(path):  # another run holds the output
        with pytest.raises(OutputLocked, match=r"--out: .*one\.mcap.* another run \(pid"):
            _simulate(["--speed", "5", "--duration", "0.1", "--out", str(path)])
        assert not path.exists()
    assert _simulate(["--speed", "5", "--duration", "0.1", "--out", str(path)]) == 0


def test_second_compare_into_the_same_directory_is_refused(tmp_path) -> None:
    out = tmp_path / "c"
    out.mkdir()
    with lock_output(out):
        res = subprocess.run(
            [*CLI, "compare", "--bike", "benchmark", "--speeds", "5", "--profile", "fast",
             "--duration", "1", "--out", str(out)],
            env=_env(), capture_output=True, text=True, timeout=HANG_GUARD_S,
        )  # fmt: skip
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "being written by another run" in lines[0]
    assert not (out / "rollouts").exists()


def test_lock_is_released_when_the_holder_dies(tmp_path) -> None:
    path = tmp_path / "x.mcap"
    code = f"from whipple.sim.outlock import lock_output\nwith lock_output({str(path)!r}):\n"
    code += "    import os; os.kill(os.getpid(), 9)\n"
    subprocess.run([sys.executable, "-c", code], env=_env(), check=False)
    with lock_output(path):  # a SIGKILLed holder leaves no lock behind
        pass


# ---------------------------------------------------------------------------------------
# 10. The memory guard is true


_MEMORY_PROBE = """
import json, resource, sys, tracemalloc
from whipple.linear.parameters import load
from whipple.sim.rollout import Simulator
from whipple.sim.state import Perturbation
sim = Simulator(load("benchmark"), "fast")
sim.run(5.0, 0.1, Perturbation.kick(0.1))  # warm up: imports, caches
plan = sim.plan(5.0, {duration}, record_rate={rate})
rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
tracemalloc.start()
r = sim.run(5.0, {duration}, Perturbation.kick(0.1), record_rate={rate})
cur, peak = tracemalloc.get_traced_memory()
rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps({{"estimate": plan.bytes, "records": plan.n_records, "peak": peak,
                   "rss": rss1 - rss0, "fixed": {fixed}}}))
"""


def test_memory_guard_matches_measured_peak() -> None:
    code = _MEMORY_PROBE.format(duration=20.0, rate=10_000.0, fixed=rollout._FIXED_BYTES)
    res = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True,
                         text=True, timeout=HANG_GUARD_S, check=True)  # fmt: skip
    m = json.loads(res.stdout)
    assert m["records"] == 200_001
    # The estimate is what the run holds: measured peak within it plus the fixed part,
    # and not a gross overestimate either.
    assert 0.9 * m["estimate"] <= m["peak"] <= m["estimate"] + m["fixed"], m
    assert m["rss"] <= m["estimate"] + m["fixed"], m


def test_memory_guard_refuses_before_allocating(fast) -> None:
    dt = fast.model.opt.timestep
    per = rollout.record_bytes(fast.model.nq, fast.model.nv)
    n = int(rollout._MAX_TRACE_BYTES / per) + 10
    with pytest.raises(ValueError, match="GiB of records"):
        fast.plan(5.0, round(n * dt, 4), record_rate=1.0 / dt)


# ---------------------------------------------------------------------------------------
# 11. Extreme parameters


@pytest.mark.parametrize("value", [1e50, 1e100, 1e200, 1e308])
def test_extreme_frame_mass_is_refused_naming_it(bench, value) -> None:
    from whipple.linear.limits import check_computable

    vals = dict(bench.values)
    vals["mB"] = value
    try:
        p = ParameterSet(vals, name="heavy")
    except ValueError as exc:  # refused by validation: fine, if it names the parameter
        assert "mB" in str(exc)
        return
    with pytest.raises(ValueError, match="parameter 'mB'"):
        check_computable(p)
    with pytest.raises(ValueError, match="parameter 'mB'"):
        Simulator(p, "fast")


@pytest.mark.parametrize("command", [["stability"], ["eig", "--speeds", "5"]])
def test_extreme_frame_mass_is_refused_by_the_linear_commands(tmp_path, command) -> None:
    from whipple.cli import main

    text = (tmp_path / "t.toml").resolve()
    assert main(["params", "--template", "--out", str(text)]) == 0
    heavy = tmp_path / "heavy.toml"
    heavy.write_text(re.sub(r"(?m)^mB = .*$", "mB = 1e50", text.read_text()))
    proc = subprocess.run(
        [sys.executable, "-m", "whipple", *command, "--bike", str(heavy)],
        capture_output=True,
        text=True,
        timeout=HANG_GUARD_S,
    )
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith("whipple: parameter 'mB': 1e+50 kg: too extreme")
    assert len(proc.stderr.splitlines()) == 1 and proc.stdout == ""


def test_ordinary_bicycles_pass_the_computability_check(bench) -> None:
    from whipple.linear.limits import check_computable

    check_computable(bench)
    check_computable(load("assignment"))
    vals = dict(bench.values)
    vals["mB"] *= 1e3  # heavy but computable: accepted
    check_computable(ParameterSet(vals, name="heavy"))


# ---------------------------------------------------------------------------------------
# 12. Log recovery and info


@pytest.mark.parametrize("content", [b"", b"hello, not an mcap file\n" * 10, MAGIC])
def test_recover_refuses_what_is_not_a_log(tmp_path, content) -> None:
    src, dst = tmp_path / "bad.mcap", tmp_path / "out.mcap"
    src.write_bytes(content)
    with pytest.raises(ValueError, match=r"bad\.mcap"):
        recover(src, dst)
    assert not dst.exists()
    res = subprocess.run([*CLI, "log", "recover", str(src), str(dst)], env=_env(),
                         capture_output=True, text=True)  # fmt: skip
    assert res.returncode == 2 and "bad.mcap" in res.stderr


def test_info_of_a_corrupted_log(small_log, tmp_path) -> None:
    path = tmp_path / "c.mcap"
    data = bytearray(small_log)
    data[len(data) // 2] ^= 4
    path.write_bytes(bytes(data))
    assert "CORRUPT" in describe_log(path)[0]
    path.write_bytes(small_log)
    assert describe_log(path)[0].endswith("complete (completed)")


# ---------------------------------------------------------------------------------------
# 14. Both contacts act from the first step


@pytest.mark.parametrize("profile", sorted(PROFILES))
def test_first_step_has_both_contacts(bench, profile) -> None:
    sim = Simulator(bench, profile)
    for pert in (Perturbation(), Perturbation(roll=0.1, steer=0.05, roll_rate=0.3)):
        sim.reset(*sim.initial_state(5.0, pert))
        d = sim.data
        assert d.ncon == 2
        assert all(d.contact[i].efc_address >= 0 for i in range(d.ncon))  # not "in gap"
        assert d.nefc == 6  # two condim-3 contacts
    sim.reset(*sim.initial_state(5.0))
    z0 = sim.data.qpos[2]
    mujoco.mj_step(sim.model, sim.data)
    # No free fall through the first step (it was g dt^2 = 9.8e-8 m in fast).
    assert abs(sim.data.qpos[2] - z0) < 1e-11
    assert 0 < sim.contact_depth < 1e-8


def test_run_metadata_names_the_measured_mujoco_versions(fast) -> None:
    meta = fast.run(5.0, 0.01).metadata
    assert meta["mujoco_version"] == mujoco.__version__
    assert "4.1.0" in meta["mujoco_measured_versions"]


def test_constraints_pin_what_pyproject_allows() -> None:
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if line:
            name, _, version = line.partition("==")
            pins[name.strip().lower()] = version.strip()
    assert pins["mujoco"] == "4.1.0" and "mcap" in pins and "numpy" in pins
    assert "constraints.txt" in (ROOT / "Makefile").read_text()


# ---------------------------------------------------------------------------------------
# 13. The CI workflow passes a security audit and the workflow schema


WORKFLOWS = sorted((ROOT / ".github" / "workflows").glob("*.yml"))


def _tool(name: str) -> str:
    path = shutil.which(name) or str(Path(sys.executable).with_name(name))
    if not Path(path).exists():
        pytest.skip(f"{name} is not installed (pip install -e '.[test]')")
    return path


def test_workflows_pass_zizmor_offline() -> None:
    res = subprocess.run([_tool("zizmor"), "--offline", *map(str, WORKFLOWS)],
                         capture_output=True, text=True, timeout=HANG_GUARD_S)  # fmt: skip
    assert res.returncode == 0, res.stdout + res.stderr


def test_workflows_match_the_github_schema() -> None:
    res = subprocess.run(
        [_tool("check-jsonschema"), "--builtin-schema", "vendor.github-workflows",
         *map(str, WORKFLOWS)],
        capture_output=True, text=True, timeout=HANG_GUARD_S,
    )  # fmt: skip
    assert res.returncode == 0, res.stdout + res.stderr


def test_workflow_actions_pinned_to_commits() -> None:
    import re

    for wf in WORKFLOWS:
        text = wf.read_text()
        uses = re.findall(r"uses:\s*(\S+)", text)
        assert uses
        for ref in uses:
            assert re.fullmatch(r"[\w.-]+/[\w.-]+@[0-9a-f]{40}", ref), ref
        assert re.search(r"^permissions:\s*\n\s+contents:\s*read", text, re.M)
        assert text.count("persist-credentials: false") == text.count("actions/checkout@")


# ---------------------------------------------------------------------------------------
# Issue 9 items in simulate: units, bad speeds, progress


def test_fall_angle_is_in_radians(tmp_path) -> None:
    out = str(tmp_path / "f.mcap")
    with pytest.raises(ValueError, match=r"--fall-angle: .*\(0, pi/2\) rad.*radians"):
        _simulate(["--speed", "5", "--out", out, "--fall-angle", "60"])
    assert _simulate(["--speed", "1", "--duration", "5", "--out", out,
                      "--fall-angle", "0.5"]) == 0  # fmt: skip
    log = read_log(out)
    assert log.metadata["result"]["status"] == "fallen"
    assert abs(log.traces["roll"][-1]) == pytest.approx(0.5, abs=2e-3)


def test_negative_speed_is_refused(tmp_path) -> None:
    with pytest.raises(ValueError, match=r"--speed: must be positive, got -5\.0"):
        _simulate(["--speed", "-5", "--out", str(tmp_path / "n.mcap")])


def test_progress_is_plain_lines_off_a_terminal() -> None:
    buf = io.StringIO()
    bar = Progress(3, "rollouts", stream=buf, line_interval=0.0)
    for _ in range(3):
        bar.update()
    text = buf.getvalue()
    assert "\r" not in text and text.count("\n") == 4 and "3/3" in text

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    tty = Tty()
    bar = Progress(2, "x", stream=tty, min_interval=0.0)  # every redraw, no rate limit
    bar.update()
    bar.update()
    assert tty.getvalue().count("\r") == 3


@pytest.mark.slow
def test_long_simulate_shows_progress(tmp_path) -> None:
    res = subprocess.run([*CLI, "simulate", "--speed", "5", "--duration", "100", "--out",
                          str(tmp_path / "long.mcap")], env=_env(), capture_output=True,
                         text=True, timeout=HANG_GUARD_S)  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert "simulate:" in res.stderr and "\r" not in res.stderr


@pytest.mark.slow
def test_accurate_start_has_no_transient(bench) -> None:
    sim = Simulator(bench, "accurate")
    r = sim.run(5.0, 0.05, Perturbation(), record_rate=1e5)
    assert math.isclose(r["speed"][0], 5.0, rel_tol=1e-12)
    assert np.abs(r["roll"]).max() < 1e-12
    assert r.metadata["checks"]["max_contact_violation"] < 1e-8


def test_massless_bicycle_is_refused_by_the_nonlinear_models_in_one_line():
    """The skate bicycle (Papadopoulos 1987 Fig. 3a: m_f = 0, no spin) is linear only."""
    from whipple.design.loading import load
    from whipple.models.mjcf import build
    from whipple.nonlinear.model import Whipple

    p = load("skate")
    assert p.linear_only
    for make in (build, Whipple):
        with pytest.raises(ValueError, match=r"^parameter 'm\w+': 0 kg: 'skate' has a massless"):
            make(p)


# ---------------------------------------------------------------------------------------
# Issue 22 item 11, issue 26 item 9: a refused run touches nothing; no lock file is left


def _snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    """Every file below ``folder`` (hidden ones too): its bytes and modification time."""
    return {
        str(f.relative_to(folder)): (f.read_bytes(), f.stat().st_mtime_ns)
        for f in sorted(folder.rglob("*"))
        if f.is_file()
    }


_REFUSED_COMPARE = [
    ["--speeds", "0.1"],
    ["--speeds", "0.5"],
    ["--speeds", "5", "--tolerance", "-1"],
    ["--speeds", "5", "--rtol", "-1"],
    ["--speeds", "5", "--duration", "-1"],
    ["--speeds", "5", "--bike", "nosuch"],
    ["--speeds", "5", "--reference", "exact", "--kicks", "-1"],
    ["--speeds", "5", "--reference", "exact", "--trajectory-tolerance", "0"],
    ["--log", "no-such-log.csv"],
]


@pytest.mark.parametrize("argv", _REFUSED_COMPARE, ids=lambda a: " ".join(a))
def test_refused_compare_creates_and_touches_nothing(tmp_path, capsys, argv) -> None:
    from whipple.cli import main

    base = ["compare", "--bike", "benchmark", "--profile", "fast", "--quiet"]
    new = tmp_path / "c1"
    assert main([*base, *argv, "--out", str(new)]) == 2
    assert not new.exists()  # no folder, so no lock file in it
    old = tmp_path / "old"
    (old / "rollouts").mkdir(parents=True)
    (old / "report.md").write_text("**PASS**: an earlier verdict\n")
    (old / "report.json").write_text('{"passed": true}')
    (old / "rollouts" / "v5.mcap").write_bytes(b"a log")
    before = _snapshot(old)
    assert main([*base, *argv, "--out", str(old)]) == 2
    assert _snapshot(old) == before
    assert sorted(p.name for p in old.iterdir()) == ["report.json", "report.md", "rollouts"]
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(e.startswith("whipple: ") for e in err), err


def test_log_refused_by_the_fit_leaves_no_folder(tmp_path, capsys) -> None:
    """A --log whose steer sign is flipped is found only by the fit: still no folder."""
    from whipple.cli import main
    from whipple.compare.foreign import read_foreign, write_csv

    run = tmp_path / "run.mcap"
    argv = ["--speed", "5", "--duration", "5", "--roll-rate", "0.005", "--record-rate", "100"]
    assert _simulate([*argv, "--profile", "fast", "--out", str(run)]) == 0
    tr = dict(read_foreign(run).traces)
    tr["steer"], tr["steer_rate"] = -tr["steer"], -tr["steer_rate"]
    bad = tmp_path / "flipped.csv"
    write_csv(bad, tr)
    new = tmp_path / "new"
    capsys.readouterr()
    assert main(["compare", "--bike", "benchmark", "--log", str(bad), "--out", str(new)]) == 2
    assert "sign convention looks flipped" in capsys.readouterr().err
    assert not new.exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["--engine", "exact", "--record-rate", "1e9"],
        ["--engine", "exact", "--duration", "1e9"],
        ["--torque-pulse", "1", "0.5", "0.00001"],
        ["--duration", "1e9"],
        ["--bike", "nosuch"],
    ],
    ids=lambda a: " ".join(a),
)
def test_refused_simulate_keeps_the_old_log(tmp_path, small_log, argv) -> None:
    from whipple.cli import main

    path = tmp_path / "x.mcap"
    path.write_bytes(small_log)
    before = _snapshot(tmp_path)
    assert main(["simulate", "--speed", "5", "--duration", "0.2", *argv, "--out", str(path)]) == 2
    assert _snapshot(tmp_path) == before  # the old log, nothing beside it


def test_runs_leave_no_lock_file(tmp_path, capsys) -> None:
    from whipple.cli import main
    from whipple.sim.outlock import lock_path

    path = tmp_path / "x.mcap"
    assert main(["simulate", "--speed", "5", "--duration", "0.2", "--out", str(path)]) == 0
    assert main(["simulate", "--speed", "5", "--duration", "0.2", "--engine", "exact",
                 "--out", str(tmp_path / "e.mcap")]) == 0  # fmt: skip
    out = tmp_path / "c"
    argv = ["compare", "--bike", "benchmark", "--profile", "fast", "--speeds", "5",
            "--duration", "1", "--quiet", "--jobs", "1"]  # fmt: skip
    assert main([*argv, "--out", str(out)]) in (0, 1)
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["c", "e.mcap", "x.mcap"], names
    assert not lock_path(out).exists() and not list(out.glob(".*lock"))
    # a stale lock file of a killed run (another pid in it) is taken over and removed
    lock_path(out).write_text("999999\n")
    assert main([*argv, "--out", str(out)]) in (0, 1)
    assert not lock_path(out).exists()


def test_lock_file_exists_only_while_held(tmp_path) -> None:
    path = tmp_path / "x.mcap"
    with lock_output(path) as lock:
        assert lock.read_text() == f"{os.getpid()}\n"
        with pytest.raises(OutputLocked, match=f"pid {os.getpid()}"):
            with lock_output(path):
                pass
        assert lock.exists()  # a refused second writer leaves the holder's lock
    assert not lock.exists()
    with lock_output(tmp_path) as lock:
        assert lock == tmp_path / ".whipple.lock" and lock.exists()
    assert list(tmp_path.iterdir()) == []


def test_lock_file_removed_between_open_and_flock_is_opened_again(tmp_path, monkeypatch) -> None:
    """The holder removes its lock file as another run opens it: no two holders."""
    from whipple.sim import outlock

    path = tmp_path / "x.mcap"
    lock = outlock.lock_path(path)
    lock.write_text("1\n")
    real_flock = outlock.fcntl.flock
    calls = []

    def flock(fd, op):
        if not calls:  # the first file this run opened is removed under it
            os.unlink(lock)
        calls.append(fd)
        return real_flock(fd, op)

    monkeypatch.setattr(outlock.fcntl, "flock", flock)
    with lock_output(path) as held:
        assert len(calls) == 2  # it noticed and took the new file
        assert held.exists() and held.read_text() == f"{os.getpid()}\n"
    assert not lock.exists()


# ---------------------------------------------------------------------------------------
# Issue 22 item 13, issue 26 item 11: no stale log after a full disk; log info exit codes


def test_full_disk_leaves_no_log_under_the_final_name(tiny_disk, small_log) -> None:
    path = tiny_disk / "run.mcap"
    path.write_bytes(small_log)  # an earlier run's complete log
    with pytest.raises(OSError) as info:
        _simulate(["--speed", "5", "--duration", "20", "--out", str(path)])
    assert info.value.errno == 28 and "run.mcap.partial" in str(info.value)
    assert not path.exists()  # neither the old verdict nor an INCOMPLETE file
    assert path.with_name("run.mcap.partial").exists()  # where the message says
    assert not path.with_name(".run.mcap.lock").exists()


def test_failing_writer_leaves_no_log_under_the_final_name(tmp_path, small_log, monkeypatch):
    """The same without a tmpfs: the writer's block write fails as on a full disk."""
    from whipple.sim import mcaplog

    path = tmp_path / "run.mcap"
    path.write_bytes(small_log)
    partial = path.with_name("run.mcap.partial")
    calls = []

    def full(self, traces):
        calls.append(1)
        if len(calls) > 1:
            raise OSError(28, "No space left on device", str(partial))

    monkeypatch.setattr(mcaplog.LogWriter, "write_block", full)
    with pytest.raises(OSError, match=r"run\.mcap\.partial"):
        _simulate(["--speed", "5", "--duration", "2", "--out", str(path)])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap.partial"]


def test_interrupted_run_keeps_its_closed_log_under_its_name(tmp_path, monkeypatch) -> None:
    from whipple.sim import mcaplog

    path = tmp_path / "run.mcap"
    real = mcaplog.LogWriter.write_block
    calls = []

    def stop(self, traces):
        real(self, traces)
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(mcaplog.LogWriter, "write_block", stop)
    with pytest.raises(KeyboardInterrupt):
        _simulate(["--speed", "5", "--duration", "2", "--out", str(path)])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]
    assert read_log(path).metadata["result"]["status"] == "interrupted"


def test_log_info_exit_status_names_the_state(tmp_path, small_log, capsys) -> None:
    from whipple.cli import main
    from whipple.cli.log import INFO_EXIT

    assert INFO_EXIT == {"complete": 0, "interrupted": 4, "incomplete": 5, "corrupt": 6}
    good = tmp_path / "good.mcap"
    good.write_bytes(small_log)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(small_log[: len(small_log) // 2])
    bad = tmp_path / "bad.mcap"
    data = bytearray(small_log)
    data[len(data) // 2] ^= 4
    bad.write_bytes(bytes(data))
    stopped = tmp_path / "stopped.mcap"
    r = record(stopped, load("benchmark"), 5.0, 0.02, Perturbation.kick(0.3), profile="fast",
               record_rate=500.0, block_duration=0.005)  # fmt: skip
    assert r.status == "completed"
    from whipple.sim import mcaplog

    w = mcaplog.LogWriter(tmp_path / "int.mcap", read_log(stopped).metadata["run"])
    w.close({"status": "interrupted", "error": "KeyboardInterrupt: "})
    for path, code, word in [(good, 0, "complete"), (tmp_path / "int.mcap", 4, "INTERRUPTED"),
                             (cut, 5, "INCOMPLETE"), (bad, 6, "CORRUPT")]:  # fmt: skip
        assert main(["log", "info", str(path)]) == code, path
        out = capsys.readouterr().out
        assert word in out.splitlines()[0]
        assert "{'" not in out and ": None" not in out and "None" not in out, out
    assert main(["log", "info", str(good)]) == 0
    out = capsys.readouterr().out
    assert "steer impulse applied none" in out and "status completed" in out


# ---------------------------------------------------------------------------------------
# Issue 22 item 14: inertia without mass is refused; a pulse not in whole steps warns


@pytest.mark.parametrize("masses", [("mR", "mB", "mH", "mF"), ("mB",), ("mF",)])
def test_inertia_without_mass_is_refused_naming_the_mass(tmp_path, capsys, masses) -> None:
    from whipple.cli import main

    text = tmp_path / "t.toml"
    assert main(["params", "--template", "--out", str(text)]) == 0
    body = text.read_text()
    for m in masses:
        body = re.sub(rf"(?m)^{m} = [^#\n]*", f"{m} = 1e-30 ", body)
    light = tmp_path / "light.toml"
    light.write_text(body)
    capsys.readouterr()
    assert main(["stability", "--bike", str(light)]) == 2
    out = capsys.readouterr()
    assert out.out == "" and "0.000000 m/s" not in out.err
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("whipple: parameter 'm"), lines
    assert "1e-30 kg: too small for its inertia" in lines[0]
    assert any(f"'{m}'" in lines[0] for m in masses)


def test_builtin_bicycles_pass_the_gyration_check() -> None:
    from whipple.design.loading import load as load_any
    from whipple.linear.limits import _check_gyration
    from whipple.linear.parameters import builtin_names

    for name in builtin_names():
        _check_gyration(load_any(name))


@pytest.mark.parametrize(
    ("pulse", "warned"),
    [(("10", "0.5", "0.00015"), "acts on 2 steps: an impulse of 0.002 N m s for the 0.0015"),
     (("10", "0.5", "0.0002"), None), (("2", "0.503", "0.004"), None)],
)  # fmt: skip
def test_pulse_not_in_whole_steps_warns_once(tmp_path, capsys, pulse, warned) -> None:
    path = tmp_path / "p.mcap"
    argv = ["--speed", "5", "--duration", "1", "--profile", "fast", "--out", str(path)]
    assert _simulate([*argv, "--torque-pulse", *pulse]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    applied = read_log(path).metadata["result"]["steer_impulse_applied"]
    if warned is None:
        assert err == [] and applied == pytest.approx(float(pulse[0]) * float(pulse[2]))
    else:
        assert len(err) == 1 and warned in err[0], err
        assert applied == pytest.approx(0.002, rel=1e-9)  # what the warning says


def test_readme_says_where_a_killed_runs_data_is(tmp_path) -> None:
    # Issue 26 item 10: the README's recover text named KILLED.mcap, but a killed run
    # leaves NAME.mcap.partial (and no NAME.mcap).
    readme = " ".join((Path(__file__).parents[1] / "README.md").read_text().split())
    assert "KILLED.mcap" not in readme
    assert "whipple log recover NAME.mcap.partial FIXED.mcap" in readme
    proc, path = _start_simulate(tmp_path)
    proc.kill()
    _communicate(proc, HANG_GUARD_S)
    assert not path.exists() and path.with_name(path.name + ".partial").exists()
