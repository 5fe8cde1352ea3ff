"""The Dask sweep engine: resumable table, failures as rows, a real cluster losing a worker."""

from __future__ import annotations

import argparse
import io
import itertools
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from tests.waiting import HANG_GUARD_S
from whipple.compare.sweep import (
    COLUMNS,
    cases_for,
    random_bicycles,
    read_results,
    results_path,
    row_check,
    run_case,
    run_sweep,
    write_report,
)
from whipple.linear.parameters import PARAMETER_NAMES, load
from whipple.sim.progress import Progress

pytest.importorskip("distributed")
DASK = Path(sys.executable).with_name("dask")


def _cases(n_bikes=2, speeds=(3.0, 5.0), tasks=("linearise",)):
    bikes = [("benchmark", load("benchmark"))]
    if n_bikes > 1:
        bikes += random_bicycles(n_bikes - 1, seed=5)
    return cases_for(bikes, speeds, tasks)


def test_case_row_numbers_and_determinism():
    c = _cases(1, (5.0,))[0]
    a, b = run_case(c), run_case(c)
    assert a == b  # bitwise: every cell is the shortest round-trip repr
    assert tuple(a) == COLUMNS and a["status"] == "ok", a["reason"]
    # The benchmark's weave at 5 m/s (Meijaard 2007: -0.775341882 +- 4.46486771i 1/s)
    # and MuJoCo's fast profile within its documented ~2e-3 1/s of it.
    assert float(a["lin_weave_re"]) == pytest.approx(-0.775341882, abs=1e-9)
    assert float(a["lin_weave_im"]) == pytest.approx(4.46486771, abs=1e-8)
    assert 1e-5 < float(a["weave_abs_err"]) < 3e-3
    assert float(a["theory_weave_speed"]) == pytest.approx(4.29238253634111, abs=1e-12)
    assert float(a["p_mB"]) == 85.0


def test_invalid_bicycle_is_a_failed_row_naming_the_parameter():
    values = dict(load("benchmark").values, mR=-2.0)
    (c,) = cases_for([("broken", [values[k] for k in PARAMETER_NAMES])], [5.0])
    row = run_case(c)
    assert row["status"] == "failed"
    assert row["reason"].startswith("ParameterError: parameter 'mR': must be positive")


def test_bad_options_raise_naming_them():
    with pytest.raises(ValueError, match=r"^tasks: unknown task 'fly'"):
        _cases(1, (5.0,), ("fly",))
    with pytest.raises(ValueError, match=r"^speeds: must be > 0"):
        _cases(1, (0.0,))
    with pytest.raises(ValueError, match=r"^random: must be"):
        random_bicycles(0)


def test_resume_computes_only_what_is_missing_and_repairs_a_torn_line(tmp_path):
    cases = _cases(2, (3.0, 5.0))
    first = run_sweep(cases[:3], tmp_path, scheduler="serial", progress=False)
    assert (first.computed, first.skipped) == (3, 0)
    with open(results_path(tmp_path), "a") as fh:  # a writer killed mid-row
        fh.write("deadbeef,benchmark,3e9866")
    second = run_sweep(cases, tmp_path, scheduler="serial", progress=False)
    assert (second.computed, second.skipped, second.failed) == (1, 3, 0)
    rows = read_results(tmp_path)
    assert set(rows) == {c.id for c in cases}
    reference = run_sweep(cases, tmp_path / "ref", scheduler="serial", progress=False)
    assert reference.computed == 4
    assert read_results(tmp_path / "ref") == rows
    report = write_report(tmp_path)
    assert "Linearisation error" in report.read_text()
    assert (tmp_path / "errors_vs_parameters.png").stat().st_size > 5000


def test_progress_plain_lines_without_a_terminal():
    buf = io.StringIO()
    bar = Progress(3, "sweep", buf, line_interval=0.0, rate="cases")
    bar.update()
    bar.update(failed=True)
    bar.update()
    text = buf.getvalue()
    assert "\r" not in text
    assert text.splitlines()[-1].startswith("sweep: 3/3 done, 1 failed")
    assert "ETA 0 s" in text.splitlines()[-1]


@pytest.mark.parametrize("backend", ["processes", pytest.param(None, marks=pytest.mark.slow)])
def test_backends_give_bitwise_the_rows_of_a_serial_run(tmp_path, backend):
    # One sweep (linearisations, critical speeds and short rollouts) on the three backends
    # of whipple.sim.executor: serial, a process pool, a Dask LocalCluster (None).
    bikes = [("benchmark", load("benchmark")), *random_bicycles(2, seed=5)]
    cases = cases_for(bikes, (3.0, 4.0, 6.0), ("linearise", "critical"))
    cases += cases_for(bikes[:1], (5.0,), ("rollout",), duration=3.0)
    run_sweep(cases, tmp_path / "serial", scheduler="serial", progress=False)
    s = run_sweep(cases, tmp_path / "other", scheduler=backend, workers=2, progress=False)
    assert s.computed == len(cases) and s.lost == 0
    serial = read_results(tmp_path / "serial")
    assert read_results(tmp_path / "other") == serial
    # Failed rows are results too: random-5-0 has no critical speed in the theory.
    bad = {(r["bike"], r["task"]) for r in serial.values() if r["status"] != "ok"}
    assert bad == {("random-5-0", "critical")}


def test_guided_chunks_keep_order_and_shrink():
    from whipple.compare.sweep.schedule import _chunks

    bikes = random_bicycles(40, seed=0)
    cases = cases_for(bikes, list(np.linspace(1.0, 9.0, 10)), ["linearise"])
    groups = _chunks(cases, None, 2)
    assert [c for g in groups for c in g] == cases  # consecutive, nothing lost
    sizes = [len(g) for g in groups]
    # 400 linearisations (~6 ms) of 40 bicycles on 2 workers: a quarter of the work in
    # whole bicycles first (90 cases), each task no larger than the one before, down to
    # one bicycle (10 cases, ~0.06 s) a task; no bicycle split between tasks.
    assert sizes[0] == 90 and sizes[-1] == 10 and len(groups) <= 16
    assert all(a >= b for a, b in itertools.pairwise(sizes))
    assert all(len({c.values for c in g}) == len(g) // 10 for g in groups)
    # One bicycle at 1000 speeds on 4 workers: split, no task above ~2 s (333 cases).
    (one,) = random_bicycles(1, seed=1)
    many = cases_for([one], list(np.linspace(1.0, 9.0, 1000)), ["linearise"])
    pieces = _chunks(many, None, 4)
    assert [c for g in pieces for c in g] == many
    assert 1 < len(pieces) < 40 and max(map(len, pieces)) <= 334
    assert [len(g) for g in _chunks(cases[:7], 3, 2)] == [3, 3, 1]


def test_unknown_backend_is_refused_before_any_work(tmp_path):
    with pytest.raises(ValueError, match=r"^--scheduler: 'cluster' is not serial, processes"):
        run_sweep(_cases(1, (5.0,)), tmp_path / "out", scheduler="cluster", progress=False)
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------ a real cluster


_LOGS: list = []


def _spawn(args: list[str], log: Path) -> subprocess.Popen:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MUJOCO_GL="egl")
    fh = log.open("w")
    _LOGS.append(fh)
    return subprocess.Popen(
        args, stdout=fh, stderr=subprocess.STDOUT, env=env, start_new_session=True
    )


def _wait_for(pred, timeout: float, what: str) -> None:
    t0 = time.monotonic()
    while not pred():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.1)


def _sweep_args(argv: list[str]) -> argparse.Namespace:
    from whipple.cli.common import Parser
    from whipple.cli.sweep import add_sweep_parser

    parser = Parser(prog="whipple")
    add_sweep_parser(parser.add_subparsers(dest="command", parser_class=Parser))
    return parser.parse_args(["sweep", *argv])


@pytest.mark.slow
def test_real_scheduler_two_workers_one_killed_mid_sweep(tmp_path, capsys):
    from distributed import Client

    sched_file = tmp_path / "scheduler.json"
    procs: list[subprocess.Popen] = []
    try:
        procs.append(
            _spawn(
                [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0",
                 "--scheduler-file", str(sched_file), "--no-dashboard"],
                tmp_path / "scheduler.log",
            )
        )  # fmt: skip
        _wait_for(sched_file.exists, HANG_GUARD_S, "the scheduler file")
        for name in ("w1", "w2"):
            procs.append(
                _spawn(
                    [str(DASK), "worker", "--scheduler-file", str(sched_file), "--nthreads",
                     "1", "--no-nanny", "--no-dashboard", "--name", name],
                    tmp_path / f"{name}.log",
                )
            )  # fmt: skip
        with Client(scheduler_file=str(sched_file), timeout="30s") as client:
            client.wait_for_workers(2, timeout=HANG_GUARD_S)
        out = tmp_path / "sweep"
        argv = ["--random", "8", "--seed", "3", "--speeds", "3,5", "--tasks",
                "linearise,critical", "--out", str(out), "--quiet", "--chunk", "1"]  # fmt: skip
        killed = {}

        def kill_when_rows_arrive() -> None:
            path = results_path(out)
            _wait_for(lambda: path.exists() and len(path.read_text().splitlines()) >= 3,
                      HANG_GUARD_S, "the first rows")  # fmt: skip
            killed["rows"] = len(path.read_text().splitlines()) - 1
            os.kill(procs[1].pid, signal.SIGKILL)  # worker w1, mid-sweep
            killed["time"] = time.monotonic()

        watcher = threading.Thread(target=kill_when_rows_arrive, daemon=True)
        watcher.start()
        args = _sweep_args([*argv, "--scheduler", str(sched_file)])
        assert args.func(args) == 0
        watcher.join(timeout=HANG_GUARD_S)
        assert procs[1].wait(timeout=HANG_GUARD_S) == -signal.SIGKILL
        n_cases = 8 * 3
        assert 1 <= killed["rows"] < n_cases  # the kill came mid-sweep
        rows = read_results(out)
        assert len(rows) == n_cases
        assert all(r["status"] != "lost" for r in rows.values())
        # The same command, serially: every row bitwise equal.
        ref = _sweep_args([*argv[:-5], "--out", str(tmp_path / "serial"), "--quiet",
                           "--scheduler", "serial"])  # fmt: skip
        assert ref.func(ref) == 0
        assert read_results(tmp_path / "serial") == rows
        # A rerun through the cluster computes nothing.
        again = _sweep_args([*argv, "--scheduler", str(sched_file)])
        assert again.func(again) == 0
        assert "(24 already done, 0 computed" in capsys.readouterr().out
        lin = [r for r in rows.values() if r["task"] == "linearise" and r["status"] == "ok"]
        assert len(lin) == 16
        assert np.median([float(r["weave_abs_err"]) for r in lin]) < 1e-2
    finally:
        for p in reversed(procs):  # our own processes: workers first, then the scheduler
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=5)  # cleanup: killed below if it does not end
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        while _LOGS:
            _LOGS.pop().close()


def test_rows_do_not_depend_on_the_order_of_cases():
    # Workers keep compiled models between cases (linearisations, critical-speed searches
    # and rollouts share one per bicycle); a row must not depend on what ran before.
    from whipple.compare.sweep import run as sweep_run

    cases = _cases(2, (2.0, 5.0, 8.0), ("linearise", "critical"))
    cases += cases_for([("benchmark", load("benchmark"))], (5.0,), ("rollout",), duration=3.0)
    sweep_run._MODELS.clear()
    forward = {c.id: run_case(c) for c in cases}
    sweep_run._MODELS.clear()
    backward = {c.id: run_case(c) for c in reversed(cases)}
    assert forward == backward
    bad = {(r["bike"], r["task"]) for r in forward.values() if r["status"] != "ok"}
    assert bad == {("random-5-0", "critical")}  # no critical speed in the theory


def test_rollout_fit_agrees_with_the_linearisation():
    # Two independent MuJoCo measurements of the benchmark's weave at 5 m/s (fast profile):
    # the eigenvalue fitted from a 3 s rollout and the finite-difference linearisation
    # (measured: errors 1.455e-3 + 1.297e-3i and 1.47e-3 + 1.28e-3i 1/s).
    bikes = [("benchmark", load("benchmark"))]
    (roll,) = cases_for(bikes, [5.0], ["rollout"], duration=3.0)
    (lin,) = cases_for(bikes, [5.0], ["linearise"])
    r, q = run_case(roll), run_case(lin)
    assert r["status"] == "ok", r["reason"]
    fit = complex(float(r["fit_err_weave_re"]), float(r["fit_err_weave_im"]))
    mj = complex(float(q["err_weave_re"]), float(q["err_weave_im"]))
    assert 1e-3 < abs(fit) < 3e-3
    assert abs(fit - mj) < 1e-4


def test_progress_redraws_in_place_on_a_terminal():
    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    buf = Tty()
    bar = Progress(2, "sweep", buf, rate="cases")
    bar.update()
    bar.update(failed=True)
    text = buf.getvalue()
    assert text.startswith("\rsweep: 0/2 done")
    assert "\rsweep: 2/2 done, 1 failed" in text
    assert text.count("\n") == 1 and text.endswith("ETA 0 s\n")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--random", "2", "--bikes", "."], r"^--bikes: give exactly one of"),
        (["--bike", "benchmark", "--samples", "3"], r"^--samples: 'benchmark' gives no unc"),
        (["--random", "2", "--speeds", "0,5"], r"^--speeds: must be > 0 m/s"),
        (["--random", "2", "--tasks", "linearise,fly"], r"^--tasks: unknown task 'fly'"),
        (["--random", "2", "--chunk", "0"], r"^--chunk: must be >= 1"),
        (["--random", "2", "--profile", "nope"], r"^--profile: unknown profile 'nope'"),
        (["--random", "2", "--scheduler", "cluster"], r"^--scheduler: 'cluster' is not serial"),
    ],
)
def test_sweep_command_refuses_bad_input_naming_the_option(tmp_path, argv, message):
    args = _sweep_args([*argv, "--out", str(tmp_path / "out"), "--quiet"])
    with pytest.raises(ValueError, match=message):
        args.func(args)
    assert not (tmp_path / "out").exists()  # refused before any work


def test_sweep_command_draws_of_a_measured_bicycle(tmp_path, capsys):
    bike = Path(__file__).parent / "data" / "bicycleparameters" / "RigidMeasuredBenchmark.txt"
    args = _sweep_args(["--bike", str(bike), "--samples", "3", "--speeds", "5", "--out",
                        str(tmp_path), "--scheduler", "serial", "--quiet"])  # fmt: skip
    assert args.func(args) == 0
    rows = read_results(tmp_path)
    assert sorted(r["bike"] for r in rows.values()) == [f"RigidMeasured-draw-{i}" for i in range(3)]
    from whipple.cli.uncertainty import load_uncertain
    from whipple.design.uncertainty import draw

    x = draw(load_uncertain(str(bike)), 3, seed=0)  # the draws of whipple uncertainty
    got = {r["bike"]: float(r["p_mH"]) for r in rows.values()}
    assert [got[f"RigidMeasured-draw-{i}"] for i in range(3)] == list(x["mH"])
    assert "3 cases (0 already done, 3 computed" in capsys.readouterr().out


def test_a_chunk_the_backend_loses_is_lost_rows():
    # A dead worker (Dask's KilledWorker, a broken process pool) arrives as Done.error:
    # its chunk's cases are rows with status lost (recomputed by the next run).
    from whipple.compare.sweep.schedule import _run_on
    from whipple.sim.executor import Done, Executor

    class Losing(Executor):
        name, workers = "fake", 2

        def run(self, fn, items, *, keys=None):
            return iter([Done(i, error=RuntimeError("worker died")) for i in range(len(items))])

    cases = _cases(2, (3.0, 5.0))
    rows: list[dict[str, str]] = []
    _run_on(Losing(), cases, rows.append, chunk=3)
    assert [r["case"] for r in rows] == [c.id for c in cases]
    assert {r["status"] for r in rows} == {"lost"}
    assert rows[0]["reason"] == "RuntimeError: worker died" and rows[0]["p_mB"] == "85.0"


@pytest.mark.parametrize(
    "damage", ["digit", "blank", "nul", "status", "conflict", "bad_utf8", "unchanged"]
)
def test_resumed_sweep_redoes_rows_that_do_not_verify(tmp_path, damage):
    # issue 22 item 8: a resumed sweep kept a corrupted results.csv line silently (a
    # changed digit, a blanked cell, NUL bytes, ok -> failed; a conflicting duplicate: the
    # last won). Every line carries a CRC-32; what does not verify is computed again.
    cases = _cases(1, (3.0, 5.0))
    run_sweep(cases, tmp_path, scheduler="serial", progress=False)
    good = read_results(tmp_path)
    path = results_path(tmp_path)
    head, first, second = path.read_bytes().splitlines(keepends=True)
    cells = first.decode().split(",")
    i = COLUMNS.index("lin_weave_re")
    if damage == "digit":
        cells[i] = cells[i][:-1] + ("1" if cells[i][-1] != "1" else "2")
    elif damage == "blank":
        cells[i] = ""
    elif damage == "nul":
        cells[i] = "\0\0\0"
    elif damage == "status":
        cells[COLUMNS.index("status")] = "failed"
    bad = ",".join(cells).encode()
    if damage == "bad_utf8":
        bad = first.replace(b"benchmark", b"bench\xffark")
    if damage == "conflict":  # an intact ok row, then a second row of it that differs
        other = second.decode().rstrip("\n").split(",")[:-1]
        other[0] = cells[0]
        bad = first + (",".join([*other, row_check(other)]) + "\n").encode()
    if damage == "unchanged":
        bad = first
    path.write_bytes(head + bad + second)
    again = run_sweep(cases, tmp_path, scheduler="serial", progress=False)
    assert again.computed == (0 if damage == "unchanged" else 1)
    assert read_results(tmp_path) == good


def test_results_with_a_damaged_header_name_the_file(tmp_path):
    cases = _cases(1, (5.0,))
    run_sweep(cases, tmp_path, scheduler="serial", progress=False)
    path = results_path(tmp_path)
    path.write_bytes(b"\xff" + path.read_bytes())
    with pytest.raises(ValueError, match=r"^--out: .*results\.csv has other columns"):
        read_results(tmp_path)


_SWEEP_ARGV = ["sweep", "--bike", "benchmark", "--speeds", "3:6:6", "--tasks", "rollout",
               "--duration", "2", "--scheduler", "serial", "--no-report", "--quiet"]  # fmt: skip


def test_second_sweep_on_one_out_is_refused(tmp_path, capsys):
    # issue 22 item 7: two sweeps on one --out both exited 0 (198-200 lines for 100 cases)
    from whipple.cli import main
    from whipple.sim.outlock import lock_output

    out = tmp_path / "s"
    out.mkdir()
    with lock_output(out):  # another run holds the folder
        assert main([*_SWEEP_ARGV, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is being written by another run" in err
    assert not results_path(out).exists()


@pytest.mark.slow
def test_sweep_sigterm_gives_143_and_a_resumable_table(tmp_path):
    # issue 22 item 9: SIGTERM ended sweep with exit -15 and no message
    out = tmp_path / "s"
    cmd = [sys.executable, "-m", "whipple", *_SWEEP_ARGV, "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    path = results_path(out)
    _wait_for(
        lambda: path.exists() and len(path.read_bytes().splitlines()) >= 2, HANG_GUARD_S, "a row"
    )
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=HANG_GUARD_S)
    assert proc.returncode == 143 and err.strip() == "whipple: terminated"
    done = read_results(out)  # readable: every line verifies
    assert 1 <= len(done) < 6
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=HANG_GUARD_S)
    assert res.returncode == 0, res.stderr
    assert f"({len(done)} already done" in res.stdout and len(read_results(out)) == 6


# Issue 22 item 10: the serial backend runs its cases under the workers' single-threaded
# BLAS, so its rows are bitwise those of the pools whatever BLAS threading this process has.

_BLAS_PROBE = """
import json, sys
from threadpoolctl import threadpool_info
from whipple.sim.executor import open_executor
from tests.test_sweep_dask import blas_threads

out = {"main": blas_threads(0)}
for backend in ("serial", "processes"):
    with open_executor(backend, 2) as ex:
        out[backend] = ex.map(blas_threads, [0])[0]
out["after"] = blas_threads(0)
print(json.dumps(out))
"""

_ROWS_PROBE = """
import json, sys
from pathlib import Path
from whipple.compare.sweep import cases_for, read_results, run_sweep
from whipple.linear.parameters import load

cases = cases_for([("benchmark", load("benchmark"))], (4.6, 5.2), ("rollout",), duration=4.0)
out = Path(sys.argv[1])
for backend in ("serial", "processes"):
    run_sweep(cases, out / backend, scheduler=backend, workers=2, progress=False)
print(json.dumps([read_results(out / b) for b in ("serial", "processes")]))
"""


def blas_threads(_item) -> list[int]:
    """Thread counts of the BLAS/OpenMP libraries loaded in this process (a task)."""
    import numpy  # noqa: F401  (its OpenBLAS)
    import scipy.linalg  # noqa: F401  (scipy's)
    from threadpoolctl import threadpool_info

    return sorted({int(i["num_threads"]) for i in threadpool_info()})


def _blas_env(threads: str | None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    env.pop("OPENBLAS_NUM_THREADS", None)
    if threads is not None:
        env["OPENBLAS_NUM_THREADS"] = threads
    return env


def test_serial_tasks_run_single_threaded_blas() -> None:
    root = Path(__file__).resolve().parents[1]
    res = subprocess.run([sys.executable, "-c", _BLAS_PROBE], cwd=root, env=_blas_env("2"),
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert res.returncode == 0, res.stderr
    import json

    got = json.loads(res.stdout)
    assert 2 in got["main"] and got["after"] == got["main"]  # this process: restored
    assert got["serial"] == [1] and got["processes"] == [1]  # every task: one thread


@pytest.mark.parametrize("threads", [None, "2"], ids=["unset", "2"])
def test_serial_rows_equal_the_pool_rows_under_threaded_blas(tmp_path, threads) -> None:
    root = Path(__file__).resolve().parents[1]
    res = subprocess.run([sys.executable, "-c", _ROWS_PROBE, str(tmp_path)], cwd=root,
                         env=_blas_env(threads), capture_output=True, text=True,
                         timeout=600)  # fmt: skip
    assert res.returncode == 0, res.stderr
    import json

    serial, pool = json.loads(res.stdout)
    assert len(serial) == 2 and all(r["status"] == "ok" for r in serial.values())
    assert serial == pool  # every cell, fit_weave_* included, bitwise


def test_unreachable_scheduler_is_refused_leaving_no_folder(tmp_path, capsys) -> None:
    """Issue 26 item 9: a refused sweep (exit 2) leaves no new folder, no lock file."""
    from whipple.cli import main

    bad = tmp_path / "scheduler.json"
    bad.write_text("{}")
    out = tmp_path / "new"
    argv = ["sweep", "--bike", "benchmark", "--speeds", "5", "--scheduler", str(bad), "--quiet"]
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("whipple: --scheduler: cannot reach"), err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scheduler.json"]


# ---------------------------------------------------------------------------------------
# Issue 24: the exact model's batched rollouts in sweeps


def test_exact_cases_of_a_chunk_run_in_one_batch_and_match_single_rollouts(monkeypatch):
    """``exact`` cases: one :func:`simulate_many` call per chunk, each run its own events.

    The fall times and final rolls equal those of single :func:`whipple.nonlinear.simulate`
    calls from the same start (the command line's 0.5 rad/s kick) to 1e-9.
    """
    import whipple.nonlinear as nl
    from whipple.compare.sweep import cases_for, random_bicycles, run_cases
    from whipple.linear.parameters import from_mapping
    from whipple.sim.state import DEFAULT_KICK

    calls = []
    real = nl.simulate_many

    def counting(*args, **kwargs):
        calls.append(len(args[0]))
        return real(*args, **kwargs)

    monkeypatch.setattr(nl, "simulate_many", counting)
    bikes = [("benchmark", load("benchmark")), *random_bicycles(2, seed=3)]
    cases = cases_for(bikes, [1.0, 5.0], ["exact"], duration=6.0)
    rows = run_cases(cases)
    assert calls == [6]  # the whole chunk in one call
    assert {r["status"] for r in rows} == {"ok"}
    assert {r["exact_status"] for r in rows} <= {"completed", "fallen", "singular"}
    for case, row in zip(cases, rows, strict=True):
        p = from_mapping(case.mapping(), name=case.bike)
        one = nl.simulate(p, case.speed, 6.0, roll_rate=DEFAULT_KICK, on_singular="stop")
        assert row["exact_status"] == one.status, case
        assert float(row["exact_end_time"]) == pytest.approx(one.t[-1], abs=1e-9)
        if one.status == "fallen":
            assert float(row["exact_fall_time"]) == pytest.approx(one.t[-1], abs=1e-9)
        else:
            assert row["exact_fall_time"] == ""
    bench_slow = next(r for c, r in zip(cases, rows, strict=True) if c.bike == "benchmark")
    assert bench_slow["exact_status"] == "fallen"  # 1 m/s: far below the weave speed


def test_sweep_command_takes_the_exact_task(tmp_path, capsys):
    from whipple.cli import main

    out = tmp_path / "sx"
    argv = ["sweep", "--bike", "benchmark", "--speeds", "1,5", "--tasks", "exact"]
    assert main([*argv, "--duration", "4", "--out", str(out), "--scheduler", "serial"]) == 0
    rows = read_results(out)
    assert sorted(float(r["speed"]) for r in rows.values()) == [1.0, 5.0]
    assert "## Exact-model rollouts" in (out / "report.md").read_text()
