"""Steer spring and damper (Papadopoulos 1987, Appendix C footnote; supplement sheets).

Independent checks: the characteristic polynomial against a numeric determinant of
``M s^2 + (v C1 + Cd) s + g K0 + v^2 K2 + Kd``; eigenvalues against LAPACK on the
first-order state matrix; range ends against bisection of the largest real part of
those LAPACK eigenvalues.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.optimize import brentq

from whipple.cli import main
from whipple.design import papadopoulos as pap
from whipple.design import steer_devices as sd
from whipple.linear.canonical import canonical
from whipple.linear.parameters import load
from whipple.linear.polynomial import DeviceCoefficients, coefficients
from whipple.linear.stability import general_ranges, stable_ranges, summary

DEVICES = [sd.SteerDevices(3.0, 2.0), sd.SteerDevices(-5.0, 0.5), sd.SteerDevices(0.0, 1.0)]


def _det_coefficients(p, v: float, dev: sd.SteerDevices) -> np.ndarray:
    """[A, B, C, D, E] at speed v from det(P(s)) at five s (Vandermonde solve)."""
    m = canonical(p)
    kd, cd = sd.device_matrices(dev)
    s = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
    det = [
        np.linalg.det(m.M * x * x + (v * m.C1 + cd) * x + m.g * m.K0 + v * v * m.K2 + kd) for x in s
    ]
    return np.linalg.solve(np.vander(s, 5), det)


def _max_re(p, v: float, dev: sd.SteerDevices) -> float:
    return float(np.max(np.linalg.eigvals(sd.state_matrix(p, v, dev)).real))


@pytest.mark.parametrize("dev", DEVICES)
def test_device_polynomial_is_the_determinant(dev):
    p = load("benchmark")
    c = sd.device_coefficients(p, dev)
    for v in (0.0, 0.7, 3.0, 6.5, 12.0):
        ref = _det_coefficients(p, v, dev)
        got = c.quartic(v)
        assert np.allclose(got, ref, rtol=1e-11, atol=1e-9 * np.max(np.abs(ref))), v


def test_spring_is_added_to_k_psipsi_c_up_by_k_tyy_e_down_by_k_g_mt_ht():
    # Appendix C footnote: the spring "is simply added to K_psipsi ... increases C by
    # k T_yy, and decreases E by k g m_t h_t"; benchmark T_yy = 80.817 kg m^2 ... exact.
    q = pap.from_parameter_set(load("benchmark"))
    for k in (1.0, sd.REPORT_SPRING, -7.5):
        c0, c1 = pap.coefficients(q), pap.coefficients(q, steer_spring=k)
        assert c1.c0 - c0.c0 == pytest.approx(k * q["T_yy"], rel=1e-12)
        assert c0.e0 - c1.e0 == pytest.approx(k * q["g"] * q["m_t"] * q["h_t"], rel=1e-12)
        for key in ("a0", "b1", "c2", "d1", "d3", "e2"):
            assert getattr(c1, key) == getattr(c0, key)
        # Appendix A with K_psipsi + k gives the same polynomial (independent route).
        m, cc, kk = pap.appendix_a(q, 4.0, steer_spring=k)
        s = 0.9
        det = np.linalg.det(m * s * s + cc * s + kk)
        assert np.polyval(c1.quartic(4.0), s) == pytest.approx(det, rel=1e-11)


def test_damper_raises_b_by_c_tyy_and_lowers_d_by_c_g_mt_ht():
    # The damper added to C_psipsi, as the spring to K_psipsi: a constant b0 = c T_yy in
    # B and d0 = -c g m_t h_t in D (the pure forms b1 V, d1 V + d3 V^3 are left).
    p = load("benchmark")
    q = pap.from_parameter_set(p)
    cdamp = 1.7
    c = pap.coefficients(q, steer_damper=cdamp)
    assert isinstance(c, DeviceCoefficients)
    assert c.b0 == pytest.approx(cdamp * q["T_yy"], rel=1e-14)
    assert c.d0 == pytest.approx(-cdamp * q["g"] * q["m_t"] * q["h_t"], rel=1e-14)
    assert c.c1 == 0.0 and c.d2 == 0.0
    meij = coefficients(p, 0.0, cdamp).as_dict()
    for key, val in c.as_dict().items():
        assert meij[key] == pytest.approx(val, rel=1e-11, abs=1e-9), key
    # E does not see a damper: the capsize speed is unchanged (6.0243 m/s).
    assert summary(p, steer_damper=cdamp).capsize_speed == pytest.approx(
        summary(p).capsize_speed, rel=1e-12
    )


@pytest.mark.parametrize("dev", DEVICES)
def test_eigenvalues_agree_with_state_matrix_and_polynomial_roots(dev):
    p = load("benchmark")
    v = np.linspace(0.0, 10.0, 21)
    lam = sd.eigenvalues(p, v, dev)
    lapack = np.linalg.eigvals(sd.state_matrix(p, v, dev))
    quart = sd.device_coefficients(p, dev).quartic(v)
    for i in range(v.size):
        scale = max(1.0, float(np.max(np.abs(lam[i]))))
        a, b = np.sort_complex(lam[i]), np.sort_complex(lapack[i])
        assert np.max(np.abs(a - b)) < 1e-10 * scale
        r = np.sort_complex(np.roots(quart[i]))
        assert np.max(np.abs(a - r)) < 1e-8 * scale
    e = sd.eigen(p, v, dev)
    amat = sd.state_matrix(p, v, dev)
    resid = amat @ e.vectors - e.vectors * e.values[:, None, :]
    assert np.max(np.abs(resid)) < 1e-9


@pytest.mark.parametrize("dev", DEVICES)
def test_device_ranges_agree_with_lapack_bisection(dev):
    p = load("benchmark")
    c = sd.device_coefficients(p, dev)
    r = stable_ranges(c)
    if isinstance(c, DeviceCoefficients):  # stable_ranges went through general_ranges
        assert int(r.count) == len(general_ranges(c)) >= 1
    grid = np.linspace(0.05, 20.0, 400)
    stable = np.array([_max_re(p, x, dev) < 0 for x in grid])
    for k in np.flatnonzero(stable[1:] != stable[:-1]):
        end = brentq(lambda x: _max_re(p, x, dev), grid[k], grid[k + 1], xtol=1e-13)
        ends = np.concatenate([r.low[np.isfinite(r.low)], r.high[np.isfinite(r.high)]])
        assert np.min(np.abs(ends - end)) < 1e-8 * end


def test_report_spring_30_ft_lbf_rad_leaves_no_self_stable_speed():
    # Appendix C footnote: "A torsional spring of about 30 ft-lbf/rad makes no-hands
    # riding nearly impossible". 30 ft-lbf/rad = 40.67 N m/rad; on the benchmark
    # e0 = 5607.60 - 40.6745 g m_t h_t = -26692.84 < 0 and e2 = -154.5 < 0, so E < 0 at every
    # speed: no self-stable speed (the range 4.292-6.024 m/s disappears). Any spring
    # above e0 / (g m_t h_t) = 7.0614 N m/rad does the same, for E alone.
    p = load("benchmark")
    assert sd.REPORT_SPRING == pytest.approx(40.6745, abs=1e-4)
    s = summary(p, steer_spring=sd.REPORT_SPRING)
    assert s.stable_ranges == [] and s.stable_range is None
    c = coefficients(p, sd.REPORT_SPRING)
    b = p.values
    mh = b["mR"] * b["rR"] - b["mB"] * b["zB"] - b["mH"] * b["zH"] + b["mF"] * b["rF"]
    assert mh == pytest.approx(80.95, abs=0.01)  # m_t h_t (kg m) from Table 1
    assert c.e0 == pytest.approx(coefficients(p).e0 - sd.REPORT_SPRING * b["g"] * mh, rel=1e-12)
    assert c.e0 == pytest.approx(-26692.84, abs=0.01) and c.e2 < 0
    grid = np.linspace(0.05, 40.0, 300)
    assert all(_max_re(p, x, sd.SteerDevices(sd.REPORT_SPRING)) > 0 for x in grid)
    k0 = float(sd.spring_for_zero_e0(p))
    assert k0 == pytest.approx(7.0614, abs=1e-4)
    assert coefficients(p, k0).e0 == pytest.approx(0.0, abs=1e-9)
    assert summary(p, steer_spring=1.01 * k0).stable_ranges == []
    # The range closes earlier, at K = 5.5784 N m/rad, where it has shrunk onto the
    # speed 2.7608 m/s at which D = d1 V + d3 V^3 (no spring in it) vanishes.
    lo, hi = summary(p, steer_spring=5.57).stable_range
    v_d = np.sqrt(-coefficients(p).d1 / coefficients(p).d3)
    assert v_d == pytest.approx(2.7608019, abs=1e-7) and lo < hi and hi - lo < 0.05
    assert summary(p, steer_spring=5.59).stable_ranges == []
    # The range shrinks monotonically on the way (1 N m/rad: 4.0701-5.5814 m/s).
    lo, hi = summary(p, steer_spring=1.0).stable_range
    assert (lo, hi) == pytest.approx((4.07011217, 5.58142343), abs=1e-7)


def test_negative_spring_makes_e_more_positive():
    # Appendix C footnote: "possible to make E more positive by making k negative (a
    # de-centering spring)". Benchmark with K = -10 N m/rad: e0 = 13548.8, stable
    # 6.0518-9.3641 m/s (higher and wider than 4.2924-6.0243), by LAPACK bisection too.
    p = load("benchmark")
    dev = sd.SteerDevices(-10.0)
    assert coefficients(p, -10.0).e0 > coefficients(p).e0
    lo, hi = summary(p, steer_spring=-10.0).stable_range
    assert lo == pytest.approx(brentq(lambda x: _max_re(p, x, dev), 5.0, 7.0, xtol=1e-13), rel=1e-9)
    assert hi == pytest.approx(
        brentq(lambda x: _max_re(p, x, dev), 8.0, 10.0, xtol=1e-13), rel=1e-9
    )
    assert (lo, hi) == pytest.approx((6.05176357, 9.36409023), abs=1e-7)


def test_bad_device_values():
    with pytest.raises(ValueError, match="steer_spring: must be finite"):
        sd.SteerDevices(float("inf"))
    with pytest.raises(ValueError, match="steer_damper: expected a number"):
        sd.SteerDevices(0.0, "x")


def test_cli_devices(capsys):
    def run(*argv):
        code = main(list(argv))
        out = capsys.readouterr()
        return code, out.out, out.err

    code, out, _ = run("stability", "--bike", "benchmark", "--json",
                       "--steer-spring", "40.6745")  # fmt: skip
    d = json.loads(out)
    assert code == 0 and d["stable_range"] is None and d["steer_spring"] == 40.6745
    code, out, _ = run("stability", "--bike", "benchmark", "--json", "--steer-damper", "2")
    d = json.loads(out)
    assert d["limiting_tests"] == [["RH", "E"]] and d["steer_damper"] == 2.0
    assert d["coefficients"]["b0"] > 0 and d["coefficients"]["d0"] < 0
    lo = brentq(lambda x: _max_re(load("benchmark"), x, sd.SteerDevices(0, 2)), 4.3, 5.0)
    assert d["stable_range"][0] == pytest.approx(lo, rel=1e-9)
    code, out, _ = run("eig", "--bike", "benchmark", "--speeds", "1,5", "--json",
                       "--steer-spring", "3", "--steer-damper", "2")  # fmt: skip
    lam = np.array(json.loads(out)["eigenvalues"])
    z = lam[..., 0] + 1j * lam[..., 1]
    ref = np.linalg.eigvals(sd.state_matrix(load("benchmark"), [1.0, 5.0], sd.SteerDevices(3, 2)))
    for a, b in zip(z, ref, strict=True):
        assert np.allclose(np.sort_complex(a), np.sort_complex(b), atol=1e-10)
    code, out, _ = run("eig", "--bike", "benchmark", "--speeds", "5", "--steer-damper", "1")
    assert code == 0 and "steer devices: spring 0 N m/rad, damper 1 N m s/rad" in out
    code, _, err = run("stability", "--bike", "benchmark", "--steer-spring", "nan")
    assert code == 2 and err == (
        "whipple: argument --steer-spring: must be finite (N m/rad), got 'nan'\n"
    )
    code, out, _ = run("design", "coefficients", "--bike", "benchmark", "--out", "-",
                       "--steer-spring", "-10")  # fmt: skip
    d = json.loads(out)
    assert d["stable_ranges"][0] == pytest.approx([6.05176357, 9.36409023], abs=1e-7)


def test_negative_damper_is_accepted_with_one_warning_line(capsys):
    """A negative ``--steer-damper`` is an active device: accepted, warned about once.

    Papadopoulos 1987, Appendix C footnote: a damper adds ``c T_yy`` to ``B``; with
    ``c < 0`` it feeds energy into the steering. The range the CLI prints is checked
    against bisection of LAPACK's largest real part (got 4.4535546 to 6.0242620 m/s for
    ``C = -1`` N m s/rad on the benchmark; the capsize end is unchanged because a damper
    leaves ``E`` alone). A negative spring (a de-centring spring, "making k negative")
    gets no warning.
    """
    warning = (
        "whipple: warning: --steer-damper: negative "
        "(an active device feeding energy into the steering)\n"
    )
    for argv in (
        ["stability", "--bike", "benchmark", "--json", "--steer-damper", "-1"],
        ["eig", "--bike", "benchmark", "--speeds", "5", "--steer-damper", "-1"],
        ["design", "coefficients", "--bike", "benchmark", "--out", "-", "--steer-damper", "-1"],
    ):
        code = main(argv)
        out = capsys.readouterr()
        assert code == 0 and out.err.startswith(warning) and out.err.count("warning") == 1
        if argv[0] == "stability":
            d = json.loads(out.out)
    p, dev = load("benchmark"), sd.SteerDevices(0.0, -1.0)
    lo = brentq(lambda x: _max_re(p, x, dev), 4.3, 5.0, xtol=1e-12)
    hi = brentq(lambda x: _max_re(p, x, dev), 5.5, 6.5, xtol=1e-12)
    assert d["steer_damper"] == -1.0 and d["limiting_tests"] == [["RH", "E"]]
    assert d["stable_range"] == pytest.approx([lo, hi], rel=1e-8)
    assert 4.45 < lo < 4.46 and 6.02 < hi < 6.03
    code = main(["stability", "--bike", "benchmark", "--steer-spring", "-5"])
    assert code == 0 and capsys.readouterr().err == ""


@pytest.mark.parametrize(
    ("option", "value"),
    [("--steer-spring", "1e300"), ("--steer-damper", "1e80"), ("--steer-damper", "-1e300")],
)
def test_huge_device_refused_in_one_line(capsys, option, value):
    # Issue 26 item 12: 1e300 printed six numpy overflow warnings and exited 0.
    from tests.cli_helpers import run

    code, _, err = run(capsys, "stability", "--bike", "benchmark", option, value)
    assert code == 2
    assert err.startswith(f"whipple: {option}: at most 1e+09 in magnitude")
    assert err.count("\n") == 1 and "RuntimeWarning" not in err


def test_largest_device_computes_without_warnings(capsys):
    from tests.cli_helpers import run

    code, _, err = run(capsys, "stability", "--bike", "benchmark", "--steer-spring", "1e9",
                       "--steer-damper", "-1e9")  # fmt: skip
    assert code == 0 and "RuntimeWarning" not in err
