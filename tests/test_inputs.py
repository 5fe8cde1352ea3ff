"""Steer-moment histories and lean-to-steer feedback on every engine (issue 27 item 2).

Papadopoulos (1987), section V ("Steady-State Effects of Disturbances and Misalignment",
"Effect of Steer Torque") asks for the steer moment as a function of time and of the
motion. The same inputs (``--history``, ``--lean-feedback``) drive the linear response
(``whipple design response``, :func:`whipple.sim.theory.linear_response`) and every
engine of ``whipple simulate``; here the nonlinear engines at small amplitude follow the
linear response, and a lean feedback that stabilises the linear bicycle below its weave
speed stabilises the nonlinear ones too.

Tolerances are RMS roll (steer) differences divided by the linear peak |roll| (|steer|)
over 2 s at 3 m/s, the benchmark bicycle (Meijaard 2007), MuJoCo profile 'fast'; each is
about twice the value measured when it was written (stated beside it).
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from whipple.linear.parameters import load
from whipple.sim.inputs import (
    ConstantTorque,
    LeanFeedback,
    TorqueHistory,
    TorquePulse,
    describe_input,
    needs_state,
    steer_input,
)
from whipple.sim.state import Perturbation
from whipple.sim.theory import linear_response

SPEED = 3.0  # m/s, below the benchmark's weave speed 4.29 m/s: the weave is unstable
DURATION = 2.0  # s
#: A lean feedback (N m/rad, N m s/rad) whose closed loop is stable at 3 m/s: the
#: largest real part of its eigenvalues is -0.83 1/s (the open loop's +1.71 1/s).
GAINS = (-10.0, -20.0)


@pytest.fixture(scope="module")
def bike():
    return load("benchmark")


def _rms(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


# ------------------------------------------------------------------ the input objects


def test_histories_are_picklable_vectorised_and_described(tmp_path):
    """Each kind of --history as the steer-torque object of the protocol (sim/inputs.py)."""
    table = tmp_path / "t.csv"
    table.write_text("t,T\n0,0\n1,0.2\n")
    t = np.array([-0.5, 0.0, 0.25, 0.5, 1.0, 2.0])
    want = {
        "step": 0.1 * np.array([1, 1, 1, 1, 1, 1.0]),
        "ramp:0.5": 0.1 * np.array([0, 0, 0.5, 1, 1, 1.0]),
        "pulse:0.25,1": 0.1 * np.array([0, 0, 1, 1, 0, 0.0]),
        "sine:1": 0.1 * np.sin(2 * np.pi * t),
        str(table): np.array([0, 0, 0.05, 0.1, 0.2, 0.2]),  # N m itself, 0.1 unused
    }
    for spec, values in want.items():
        fn = pickle.loads(pickle.dumps(TorqueHistory(spec, 0.1)))
        assert not needs_state(fn)
        assert np.allclose(fn(t), values, rtol=0, atol=1e-15), spec
        assert fn(0.25) == pytest.approx(values[2], abs=1e-15)
        assert describe_input(fn)["history"] == spec
    assert describe_input(TorqueHistory(str(table)))["table"] == [[0.0, 0.0], [1.0, 0.2]]
    assert describe_input(steer_input(0.3)) == {"kind": "constant", "torque": 0.3}
    assert isinstance(steer_input(2), ConstantTorque) and steer_input(None) is None


def test_lean_feedback_follows_the_protocol():
    """T = -(k_phi phi + k_phidot phi') + history(t), scalars and arrays, picklable."""
    fb = pickle.loads(pickle.dumps(LeanFeedback(-10.0, -20.0, TorqueHistory("ramp:1", 0.5))))
    assert needs_state(fb)
    # t = 0.5 s: the ramp gives 0.25 N m; -(-10 * 0.01 + -20 * 0.2) = 4.1 N m
    assert fb(0.5, 0.01, 0.3, 0.2, -1.0) == pytest.approx(4.35, abs=1e-12)
    arr = fb(np.array([0.0, 0.5]), np.array([0.0, 0.01]), np.zeros(2), np.array([0.0, 0.2]),
             np.zeros(2))  # fmt: skip
    assert np.allclose(arr, [0.0, 4.35], rtol=0, atol=1e-12)
    d = describe_input(fb)
    assert (d["kind"], d["k_phi"], d["k_phidot"]) == ("lean_feedback", -10.0, -20.0)
    assert d["history"] == {"kind": "history", "history": "ramp:1", "torque": 0.5}


def test_linear_response_from_rest_is_design_response(bike):
    """sim.theory.linear_response (Meijaard's axes, T_delta) from rest equals the report's
    section V response (design.steady.constant_moment_response: chi = phi, psi = -delta,
    M_psi = -T_delta) for a history and for the lean feedback with the same gains."""
    from whipple.design.steady import constant_moment_response

    t = np.linspace(0.0, DURATION, 201)
    for spec in ("ramp:0.5", "sine:1", "pulse:0.2,0.6"):
        for gains in ((0.0, 0.0), GAINS):
            r = constant_moment_response(
                bike, SPEED, "steer", 0.05, DURATION, n=201, history=spec,
                lean_feedback=gains[0], lean_rate_feedback=gains[1],
            )  # fmt: skip
            fn = TorqueHistory(spec, -0.05)
            if gains != (0.0, 0.0):
                fn = LeanFeedback(*gains, history=fn)
            lin = linear_response(bike, SPEED, t, None, fn)
            scale = np.max(np.abs(r.history.chi))
            assert np.max(np.abs(lin["roll"] - r.history.chi)) < 1e-8 * scale, spec
            assert np.max(np.abs(lin["steer"] + r.history.psi)) < 1e-7 * scale, spec
            assert np.allclose(lin["steer_torque"], -r.history.steer_moment, atol=1e-8)


# -------------------------------------------------------- the MuJoCo stepping loop


def test_feedback_path_steps_bit_for_bit_like_the_chunked_path(bike):
    """A feedback with zero gains around a history, stepped one control interval at a time
    (mj_step), gives the chunked mujoco.rollout path's states and torques exactly."""
    from whipple.sim.rollout import Simulator

    sim = Simulator(bike, "fast")
    h = TorqueHistory("sine:2", 0.05)
    a = sim.run(SPEED, 0.2, Perturbation.kick(0.05), record_rate=1000, steer_torque=h)
    b = sim.run(SPEED, 0.2, Perturbation.kick(0.05), record_rate=1000,
                steer_torque=LeanFeedback(0.0, 0.0, h))  # fmt: skip
    assert np.array_equal(a.qpos, b.qpos) and np.array_equal(a.qvel, b.qvel)
    assert np.array_equal(a["steer_torque"], b["steer_torque"])
    assert a.metadata["steer_impulse_applied"] == b.metadata["steer_impulse_applied"]
    assert b.metadata["steer_torque"]["kind"] == "lean_feedback"


def test_feedback_torque_trace_is_the_law_at_the_recorded_state(bike):
    """With a control rate of 1 kHz (10 steps of 0.1 ms) the trace holds the torque
    applied from each record: the law at the state of the interval's first step."""
    from whipple.sim.rollout import Simulator

    fb = LeanFeedback(*GAINS)
    r = Simulator(bike, "fast").run(SPEED, 0.1, Perturbation.kick(0.05), record_rate=1000,
                                    steer_torque=fb, control_rate=1000.0)  # fmt: skip
    law = fb(r.t, r["roll"], r["steer"], r["roll_rate"], r["steer_rate"])
    assert np.max(np.abs(r["steer_torque"] - law)) < 1e-12
    assert r["steer_torque"][0] == pytest.approx(1.0, abs=1e-12)  # -(-20 * 0.05)
    assert r.metadata["control_rate"] == pytest.approx(1000.0)


def test_a_destabilising_feedback_falls_and_records_its_last_torque(bike):
    """K = +30 N m/rad steers out of the lean: the benchmark falls at 3 m/s (0.72 s after
    a 0.5 rad/s kick when written); the fall record's torque is the law at that state."""
    from whipple.sim.rollout import Simulator

    fb = LeanFeedback(30.0, 0.0)
    r = Simulator(bike, "fast").run(SPEED, 3.0, Perturbation.kick(0.5), record_rate=100,
                                    steer_torque=fb)  # fmt: skip
    assert r.status == "fallen" and 0.5 < r.fall_time < 1.0
    assert abs(r["roll"][-1]) > np.pi / 3
    law = fb(r.t[-1], r["roll"][-1], r["steer"][-1], r["roll_rate"][-1], r["steer_rate"][-1])
    assert r["steer_torque"][-1] == pytest.approx(law, abs=1e-9)
    law = fb(r.t, r["roll"], r["steer"], r["roll_rate"], r["steer_rate"])
    assert np.max(np.abs(r["steer_torque"] - law)) < 1e-9


# ----------------------------------------------------- nonlinear against linear

#: case -> (input, start, measured RMS/peak of MuJoCo and exact vs linear, roll and
#: steer; MuJoCo vs exact, roll) when written; the tolerances are about twice them.
CASES = {
    # 0.05 N m ramped over 0.5 s: 0.065 rad peak roll, 0.15 rad peak steer
    "ramp": (lambda: TorqueHistory("ramp:0.5", 0.05), Perturbation(), 7e-3, 2e-2, 5e-4),
    # 0.05 N m at 1 Hz: 0.065 rad peak roll
    "sine": (lambda: TorqueHistory("sine:1", 0.05), Perturbation(), 5e-3, 5e-3, 6e-4),
    # the stabilising feedback after a 0.05 rad/s kick: 0.005 rad peak roll
    "feedback": (lambda: LeanFeedback(*GAINS), Perturbation.kick(0.05), 5e-3, 5e-3, 4e-3),
}


@pytest.fixture(scope="module")
def runs(bike):
    from whipple.sim.engines import make_engine

    mj, ex = make_engine("mujoco", bike, profile="fast"), make_engine("exact", bike)
    out = {}
    for name, (make, start, *_tol) in CASES.items():
        fn = make()
        m = mj.run(SPEED, DURATION, start, record_rate=100, steer_torque=fn)
        e = ex.run(SPEED, DURATION, start, record_rate=100, steer_torque=fn)
        out[name] = (m, e, linear_response(bike, SPEED, m.t, start, fn))
    return out


@pytest.mark.parametrize("case", sorted(CASES))
def test_mujoco_and_exact_follow_the_linear_response(runs, case):
    """Section V, the steer moment as a function of time (ramp, sine) and of the motion
    (lean feedback): in the linear range both nonlinear engines follow the linear response.

    Measured (RMS / linear peak): ramp roll 3.3e-3 (MuJoCo and exact), steer 8.8e-3,
    9.0e-3, MuJoCo vs exact roll 1.5e-4; sine roll 1.7e-3, 2.0e-3, steer 1.7e-3, 2.0e-3,
    MuJoCo vs exact 2.7e-4; feedback roll 1.9e-3, 1.1e-3, steer 1.8e-3, 1.0e-3, MuJoCo
    vs exact 1.8e-3 (9.6e-6 rad: the soft contact's response to the 1 N m torque step at
    the start). The ramp's 0.3 % is the nonlinearity at 0.065 rad of lean.
    """
    m, e, lin = runs[case]
    _, _, roll_tol, steer_tol, engines_tol = CASES[case]
    peak_roll, peak_steer = np.max(np.abs(lin["roll"])), np.max(np.abs(lin["steer"]))
    for run in (m, e):
        assert run.status == "completed"
        assert _rms(run["roll"], lin["roll"]) < roll_tol * peak_roll
        assert _rms(run["steer"], lin["steer"]) < steer_tol * peak_steer
    assert _rms(m["roll"], e["roll"]) < engines_tol * peak_roll
    # the torque each engine applied is the input's (feedback: at its own state)
    assert _rms(m["steer_torque"], lin["steer_torque"]) < 5e-3 * np.max(np.abs(lin["steer_torque"]))


def _growth(roll: np.ndarray, t: np.ndarray) -> float:
    """log of the peak |roll| over the last 0.5 s over that of the first 0.5 s."""
    return float(np.log(np.max(np.abs(roll[t >= t[-1] - 0.5])) / np.max(np.abs(roll[t <= 0.5]))))


def test_lean_feedback_stabilises_linear_and_nonlinear_below_the_weave_speed(bike, runs):
    """Section V, steer torque as a function of the motion: at 3 m/s the uncontrolled
    benchmark's weave grows (+1.71 1/s); T = -(-10 phi - 20 phi') makes the linear
    closed loop stable (-0.83 1/s), and the roll of MuJoCo, the exact model and the linear
    response decays: measured log(late / early peak) -1.29 (MuJoCo), -1.30 (exact, linear)
    over 2 s, and +2.43 for the exact model without the feedback."""
    from whipple.linear.statespace import state_matrices
    from whipple.sim.engines import make_engine

    a, bu = state_matrices(bike, SPEED)
    k = np.zeros((2, 4))
    k[1, 0], k[1, 2] = GAINS
    assert np.max(np.linalg.eigvals(a).real) > 1.0
    assert np.max(np.linalg.eigvals(a - bu @ k).real) == pytest.approx(-0.83, abs=0.01)
    m, e, lin = runs["feedback"]
    for run in (m, e, lin):
        assert _growth(run["roll"], m.t) < -0.8
    free = make_engine("exact", bike).run(SPEED, DURATION, Perturbation.kick(0.05), record_rate=100)
    assert _growth(free["roll"], free.t) > 1.2


# --------------------------------------------------------------- the command line


def test_simulate_takes_history_and_feedback_and_compares_with_linear(capsys, tmp_path):
    """whipple simulate --history --steer-torque --lean-feedback --linear on MuJoCo: the
    log's metadata describes the input and its steer_torque trace is the law's."""
    from tests.cli_helpers import run
    from whipple.sim.mcaplog import read_log

    out = tmp_path / "a.mcap"
    code, text, err = run(capsys, "simulate", "--speed", "3", "--duration", "0.5", "--out",
                          out, "--kick", "0.05", "--history", "ramp:0.5", "--steer-torque",
                          "0.05", "--lean-feedback", "-10,-20", "--linear", "--plot",
                          tmp_path / "a.png")  # fmt: skip
    assert code == 0, err
    assert "steer torque T = -(K phi + KD phi'), K = -10 N m/rad" in text
    line = next(x for x in text.splitlines() if "linear response" in x)
    rel = float(line.split("roll ")[1].split(" % of")[0].split("= ")[1])
    assert rel < 0.5  # percent of the linear peak (measured 0.16 %)
    assert (tmp_path / "a.png").stat().st_size > 0
    log = read_log(out)
    meta = log.metadata["run"]["steer_torque"]
    assert (meta["kind"], meta["k_phi"], meta["k_phidot"]) == ("lean_feedback", -10.0, -20.0)
    assert meta["history"] == {"kind": "history", "history": "ramp:0.5", "torque": 0.05}
    tr = log.traces
    law = LeanFeedback(-10.0, -20.0, TorqueHistory("ramp:0.5", 0.05))
    want = law(tr["t"], tr["roll"], tr["steer"], tr["roll_rate"], tr["steer_rate"])
    assert np.max(np.abs(tr["steer_torque"] - want)) < 1e-9


def test_simulate_exact_takes_a_csv_history(capsys, tmp_path):
    """--history FILE.csv on the exact engine: the table's torque (N m, + steers right)."""
    from tests.cli_helpers import run
    from whipple.sim.mcaplog import read_log

    table = tmp_path / "t.csv"
    table.write_text("t,T\n0,0\n0.2,0.05\n")
    out = tmp_path / "e.mcap"
    code, text, err = run(capsys, "simulate", "--speed", "3", "--duration", "0.4", "--out",
                          out, "--roll", "0", "--engine", "exact", "--history", table,
                          "--linear")  # fmt: skip
    assert code == 0, err
    assert f"steer torque T from the table {table}" in text
    tr = read_log(out).traces
    assert np.allclose(tr["steer_torque"], np.interp(tr["t"], [0, 0.2], [0, 0.05]), atol=1e-15)
    assert read_log(out).metadata["run"]["steer_torque"]["table"] == [[0.0, 0.0], [0.2, 0.05]]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--history", "wobble"], "--history: 'wobble': expected step, ramp:T"),
        (["--history", "ramp:-1"], "--history: 'ramp:-1' needs 1 non-negative"),
        (["--lean-feedback", "nan"], "argument --lean-feedback: expected K or K,KD"),
        (["--lean-feedback", "1,inf"], "argument --lean-feedback: expected K or K,KD"),
        (["--lean-feedback", "1,2,3"], "argument --lean-feedback: expected K or K,KD"),
        (["--history", "BAD"], "--history: BAD: times must increase: t = 0.5 s follows t = 1 s"),
        (["--steer-torque", "inf"], "--steer-torque: must be a finite number"),
        (["--history", "step", "--torque-pulse", "1", "0", "0.1"], "--history: cannot be"),
        (["--engine", "exact", "--history", "step", "--control-rate", "100"],
         "--control-rate: the exact engine"),
        (["--plot", "x.png"], "--plot: draws the --linear comparison"),
    ],
)  # fmt: skip
def test_simulate_refuses_bad_inputs_in_one_line(capsys, tmp_path, argv, message):
    """Bad input: exit 2, one line naming the option, and no log written."""
    from tests.cli_helpers import run

    bad = tmp_path / "bad.csv"
    bad.write_text("t,T\n0,0\n1,0.1\n0.5,0\n")  # times not increasing
    argv = [str(bad) if a == "BAD" else a for a in argv]
    message = message.replace("BAD", str(bad))
    out = tmp_path / "x.mcap"
    code, _, err = run(capsys, "simulate", "--speed", "3", "--duration", "0.1", "--out", out,
                       *argv)  # fmt: skip
    assert code == 2
    assert err.strip().count("\n") == 0 and message in err, err
    assert not out.exists()


def test_design_response_shares_the_vocabulary(capsys, tmp_path):
    """design response takes --lean-feedback K,KD (the same parser as simulate) and refuses
    the same bad inputs with the same messages."""
    from tests.cli_helpers import run, strict_json

    code, out, _ = run(capsys, "design", "response", "--bike", "benchmark", "--speed", "3",
                       "--duration", "5", "--lean-feedback", "-10,-20", "--json")  # fmt: skip
    d = strict_json(out)
    assert (
        code == 0
        and d["self_stable"]
        and (d["lean_feedback"], d["lean_rate_feedback"])
        == (
            -10.0,
            -20.0,
        )
    )
    assert max(e["re"] for e in d["eigenvalues"]) == pytest.approx(-0.83, abs=0.01)
    for argv, message in (
        (["--history", "wobble"], "--history: 'wobble': expected step, ramp:T"),
        (["--lean-feedback", "nan"], "argument --lean-feedback: expected K or K,KD"),
    ):
        code, _, err = run(capsys, "design", "response", "--bike", "benchmark", *argv)
        assert code == 2 and message in err and err.strip().count("\n") == 0, err


def test_library_simulate_takes_every_input_on_mujoco_and_exact(bike):
    """whipple.simulate(..., engine=..., steer_torque=...) with a number, a history and
    the feedback: the same input object on both engines."""
    import whipple

    for fn in (0.02, TorqueHistory("pulse:0,0.05", 0.05), LeanFeedback(*GAINS)):
        a = whipple.simulate(bike, SPEED, 0.1, engine="mujoco", steer_torque=fn)
        b = whipple.simulate(bike, SPEED, 0.1, engine="exact", steer_torque=fn)
        assert abs(a["roll"][-1] - b["roll"][-1]) < 2e-3 * np.max(np.abs(b["roll"]))
        assert a.metadata["steer_torque"] == describe_input(steer_input(fn))
    with pytest.raises(whipple.InputError, match=r"^steer_torque: must be a number"):
        whipple.simulate(bike, SPEED, 0.1, steer_torque="ramp")
    assert TorquePulse(1.0, 0.0, 0.1).as_dict()["kind"] == "pulse"


# ------------------------------------------------------------------- other engines


@pytest.mark.slow
@pytest.mark.parametrize("name", ["mjx", "mjwarp"])
def test_other_mjcf_engines_run_the_feedback(bike, name):
    """MJX and MuJoCo Warp step a feedback one control interval per call and follow MuJoCo
    C (MJX in float64 to round-off; MuJoCo Warp in float32, as tests/
    test_engines_adapters.py bounds it). Slow: each engine compiles its step first."""
    from whipple.sim.engines import installed, make_engine

    if not installed(name):
        pytest.skip(f"engine {name} not installed (pip install 'whipple-rig[{name}]')")
    fb = LeanFeedback(*GAINS)
    kw = dict(record_rate=1000, steer_torque=fb, control_rate=1000.0)
    ref = make_engine("mujoco", bike, profile="fast").run(SPEED, 0.05, Perturbation.kick(0.05),
                                                          **kw)  # fmt: skip
    r = make_engine(name, bike, profile="fast").run(SPEED, 0.05, Perturbation.kick(0.05), **kw)
    angle_tol = 1e-9 if name == "mjx" else 1e-6
    assert np.max(np.abs(r["roll"] - ref["roll"])) < angle_tol
    assert np.max(np.abs(r["steer_torque"] - ref["steer_torque"])) < 1e3 * angle_tol
    assert r.metadata["steer_torque"]["kind"] == "lean_feedback"


def test_design_response_csv_holds_the_applied_moment(capsys):
    """design response --csv: M_psi_Nm is the moment applied at each time (the history and
    the feedback, section V), not the magnitude repeated (as it was before this item)."""
    import csv
    import io

    from tests.cli_helpers import run

    code, out, _ = run(capsys, "design", "response", "--bike", "benchmark", "--speed", "3",
                       "--duration", "2", "--history", "ramp:1", "--lean-feedback", "-10,-20",
                       "--csv", "-")  # fmt: skip
    assert code == 0
    rows = list(csv.DictReader(io.StringIO(out[out.index("t_s") :])))
    t = np.array([float(r["t_s"]) for r in rows])
    chi, chi_dot = (np.array([float(r[k]) for r in rows]) for k in ("chi_rad", "chi_dot_rad_s"))
    m_psi = np.array([float(r["M_psi_Nm"]) for r in rows])
    want = 0.1 * np.clip(t, 0.0, 1.0) - 10.0 * chi - 20.0 * chi_dot
    assert np.max(np.abs(m_psi - want)) < 1e-9
