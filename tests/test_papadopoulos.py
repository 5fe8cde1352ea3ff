"""Papadopoulos (1987) 17-parameter form, Appendix A equations and Appendix C claims."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.optimize import brentq

from whipple.design import papadopoulos as pap
from whipple.linear.canonical import CanonicalMatrices, canonical
from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import ParameterError, load
from whipple.linear.polynomial import coefficients
from whipple.linear.stability import stable_ranges, summary

COEFS = ("a0", "b1", "c0", "c2", "d1", "d3", "e0", "e2")
LENGTHS = ("w", "c", "rR", "rF", "xB", "zB", "xH", "zH")
MASSES = ("mR", "mB", "mH", "mF")


def random_bicycles(n: int, seed: int = 1, spread: float = 0.2) -> dict[str, np.ndarray]:
    """Benchmark parameters each scaled by an independent factor in [1 - s, 1 + s]."""
    rng = np.random.default_rng(seed)
    base = load("benchmark").as_dict()
    return {k: v * rng.uniform(1 - spread, 1 + spread, n) for k, v in base.items()}


def _rel(a: np.ndarray, b: np.ndarray, scale: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / scale))


@pytest.mark.parametrize("name", ["benchmark", "assignment"])
def test_appendix_a_equals_meijaard_canonical(name):
    # Appendix A lean and steer coefficients, mapped by chi = phi, psi = -delta, equal
    # Meijaard 2007 eqs. (A20-A28) to rounding.
    p = load(name)
    a = canonical(p)
    b = pap.to_canonical(pap.from_parameter_set(p))
    for key in ("M", "C1", "K0", "K2"):
        x, y = getattr(a, key), getattr(b, key)
        assert np.max(np.abs(x - y)) <= 1e-12 * np.max(np.abs(x)), key


def test_appendix_a_equals_canonical_on_random_bicycles():
    q = random_bicycles(500)
    a = canonical(q)
    b = pap.to_canonical(pap.from_benchmark(q))
    for key in ("M", "C1", "K0", "K2"):
        x, y = getattr(a, key), getattr(b, key)
        scale = np.max(np.abs(x), axis=(-1, -2), keepdims=True)
        assert _rel(x, y, scale) < 1e-12, key


def test_closed_form_coefficients_match_numeric_ones():
    # Supplement sheets 23.1-23.2 (A ... E written out) against det of linear.canonical.
    for q in (load("benchmark").as_dict(), load("assignment").as_dict(), random_bicycles(500)):
        num = coefficients(q).as_dict()
        closed = pap.coefficients(pap.from_benchmark(q)).as_dict()
        # Scale of each coefficient: its value at the benchmark order of magnitude.
        for k in COEFS:
            scale = np.abs(num[k]) + 1e-9 * np.max(np.abs(list(map(np.max, num.values()))))
            assert _rel(num[k], closed[k], scale) < 1e-11, k


def test_benchmark_a0_e0_from_the_published_matrices(meijaard2007):
    # a0 = det M and e0 = det(g K0), from the canonical matrices printed in Meijaard et
    # al. 2007, section 3 (to 14 digits there).
    ref = meijaard2007["canonical"]
    g = meijaard2007["parameters"]["g"]
    c = pap.coefficients(pap.from_parameter_set(load("benchmark")))
    assert c.a0 == pytest.approx(np.linalg.det(np.array(ref["M"])), rel=1e-12)
    assert c.e0 == pytest.approx(np.linalg.det(g * np.array(ref["K0"])), rel=1e-12)


def test_appendix_a_rows_follow_from_equations_2a_2b_3():
    # Reduced equations: (2a) with X'' = -V theta', theta' = mu psi' + V kappa psi is the
    # lean equation; (3) + (c_f / c_w) (2b) eliminates F_Xf and is the steer equation.
    q = pap.from_parameter_set(load("benchmark")).values
    V = 4.7
    rng = np.random.default_rng(3)
    chi, psi, chid, psid, chidd, psidd = rng.standard_normal(6)
    sl, cl = np.sin(q["lambda"]), np.cos(q["lambda"])
    mu, kap = q["c_f"] / q["c_w"], cl / q["c_w"]
    mt, ht, lt, g = q["m_t"], q["h_t"], q["l_t"], q["g"]
    Hf, Ht = q["S_f"] * V, (q["S_f"] + q["S_r"]) * V
    d, nu = pap.front_distance(q), pap.nu(q)
    thd = mu * psid + V * kap * psi
    thdd = mu * psidd + V * kap * psid
    xdd = -V * thd
    lhs2a = mt * ht * xdd + q["T_yy"] * chidd + q["T_yz"] * thdd + q["F_ly"] * psidd
    lhs2a += -Ht * thd - Hf * cl * psid
    lean = lhs2a - (g * mt * ht * chi - g * nu * psi)
    lhs2b = -mt * lt * xdd + q["T_yz"] * chidd + q["T_zz"] * thdd + q["F_lz"] * psidd
    lhs2b += Ht * chid - Hf * sl * psid  # = -c_w F_Xf
    lhs3 = -q["m_f"] * d * xdd + q["F_ly"] * chidd + q["F_lz"] * thdd + q["F_ll"] * psidd
    lhs3 += Hf * (chid * cl + thd * sl)
    # (3): lhs3 = M_psi + c_f F_Xf - g nu chi + g sin(lambda) nu psi
    steer = lhs3 + mu * lhs2b + g * nu * chi - g * sl * nu * psi  # = M_psi
    m, c, k = pap.appendix_a(q, V)
    qv, qd, qdd = np.array([chi, psi]), np.array([chid, psid]), np.array([chidd, psidd])
    row = m @ qdd + c @ qd + k @ qv
    assert row[0] == pytest.approx(lean, rel=1e-12, abs=1e-12)
    assert row[1] == pytest.approx(steer, rel=1e-12, abs=1e-12)


def test_front_assembly_identity_and_validation_messages():
    q = pap.from_parameter_set(load("benchmark")).as_dict()
    sl, cl = np.sin(q["lambda"]), np.cos(q["lambda"])
    d = pap.front_distance(q)
    ident = -sl * q["F_ly"] + cl * q["F_lz"] - q["m_f"] * d * (q["c_w"] * cl + q["c_f"])
    assert ident == pytest.approx(q["F_ll"], rel=1e-13)
    # d is Meijaard's u_A = (x_A - w - c) cos(lambda) - z_A sin(lambda), eq. (A13).
    xa, za = (0.9 * 4 + 1.02 * 3) / 7, (-0.7 * 4 - 0.35 * 3) / 7
    assert d == pytest.approx((xa - 1.1) * cl - za * sl, rel=1e-13)
    assert d == pytest.approx(0.0286595216, rel=1e-9)
    cases = {
        "F_ll": dict(F_ll=q["F_ll"] * 1.1),
        "m_f": dict(m_f=-1.0),
        "m_t": dict(m_t=0.0),
        "T_yz": dict(T_yz=100.0),
        "lambda": dict(**{"lambda": 2.0}),
        "c_w": dict(c_w=-1.0),
        "h_t": dict(h_t=-0.1),
    }
    for name, change in cases.items():
        bad = dict(q, **change)
        with pytest.raises(ParameterError, match=rf"^parameter '{name}':"):
            pap.validate(bad)
    with pytest.raises(ParameterError, match=r"^parameter 'S_x': unknown"):
        pap.validate(dict(q, S_x=1.0))


def test_gyro_cancelled_standard_bicycle_is_never_self_stable():
    # Section IV, first special case: with H_f = H_r = 0, d3 = 0 and D = d1 V with
    # d1 < 0, so the D > 0 test fails at every speed.
    for name in ("benchmark", "assignment"):
        q = pap.from_parameter_set(load(name)).replace(S_f=0.0, S_r=0.0)
        c = pap.coefficients(q)
        assert c.d3 == 0.0
        assert c.d1 < 0.0
        assert not np.isfinite(stable_ranges(c).low).any()
        assert c.e2 == 0.0  # e2 carries the spin momentum as a factor (Appendix C)


def test_massless_front_e0_sign_condition():
    # Appendix C: with m_f = 0, e0 = g^2 mu m_t l_t (m_t h_t sin(lambda) - mu m_t l_t),
    # positive (for c_f > 0) exactly when sin(lambda) > c_f l_t / (c_w h_t).
    rng = np.random.default_rng(7)
    n = 2000
    base = pap.from_parameter_set(load("benchmark")).as_dict()
    q = {k: np.full(n, v) for k, v in base.items()}
    q.update(m_f=np.zeros(n), F_ll=np.zeros(n), F_ly=np.zeros(n), F_lz=np.zeros(n))
    q["lambda"] = rng.uniform(-0.3, 0.6, n)
    q["c_f"] = rng.uniform(0.0, 0.4, n)
    q["l_t"] = rng.uniform(0.1, 0.9, n)
    e0 = pap.coefficients(q).e0
    mu = q["c_f"] / q["c_w"]
    mh, ml = q["m_t"] * q["h_t"], q["m_t"] * q["l_t"]
    assert np.allclose(e0, q["g"] ** 2 * mu * ml * (mh * np.sin(q["lambda"]) - mu * ml), rtol=1e-12)
    cond = np.sin(q["lambda"]) > q["c_f"] * q["l_t"] / (q["c_w"] * q["h_t"])
    assert np.array_equal(e0 > 0, cond)
    assert 0.1 < cond.mean() < 0.9  # both signs sampled


def test_steer_spring_raises_c_by_k_tyy_and_lowers_e_by_k_g_mt_ht():
    # Appendix C footnote: a steer-centering spring k adds k to K_psipsi, raising C by
    # k T_yy and lowering E by k g m_t h_t; checked against det with K_deltadelta + k.
    p = load("benchmark")
    q = pap.from_parameter_set(p)
    k = 1.0  # N m/rad
    c0, c1 = pap.coefficients(q), pap.coefficients(q, steer_spring=k)
    assert c1.c0 - c0.c0 == pytest.approx(k * q["T_yy"], rel=1e-12)
    assert c0.e0 - c1.e0 == pytest.approx(k * q["g"] * q["m_t"] * q["h_t"], rel=1e-12)
    for key in ("a0", "b1", "c2", "d1", "d3", "e2"):
        assert getattr(c1, key) == getattr(c0, key)
    m = canonical(p)
    k0 = m.K0.copy()
    k0[1, 1] += k / m.g
    num = coefficients(CanonicalMatrices(M=m.M, C1=m.C1, K0=k0, K2=m.K2, g=m.g)).as_dict()
    for key in COEFS:
        assert num[key] == pytest.approx(getattr(c1, key), rel=1e-12, abs=1e-10)
    # A centering spring lowers the capsize speed (E = 0 earlier).
    r0, r1 = stable_ranges(c0), stable_ranges(c1)
    assert r1.high[0] < r0.high[0]


def _scaled(k: float) -> dict[str, float]:
    p = load("benchmark").as_dict()
    out = {}
    for key, v in p.items():
        if key in LENGTHS:
            out[key] = v * k
        elif key in MASSES:
            out[key] = v * k**3
        elif key.startswith("I"):
            out[key] = v * k**5
        else:
            out[key] = v
    return out


def test_length_scaling_rule():
    # Appendix C scaling: lengths x k (same densities: masses x k^3, inertias x k^5) and
    # speeds x sqrt(k) give the same stability, with times x sqrt(k).
    k = 1.7
    base = stable_ranges(coefficients(load("benchmark")))
    big = stable_ranges(coefficients(_scaled(k)))
    assert float(big.low[0]) == pytest.approx(np.sqrt(k) * float(base.low[0]), rel=1e-12)
    assert float(big.high[0]) == pytest.approx(np.sqrt(k) * float(base.high[0]), rel=1e-12)
    v = np.array([1.0, 3.0, 5.0, 8.0])
    lam0 = eigenvalues(load("benchmark"), v)
    lam1 = eigenvalues(_scaled(k), np.sqrt(k) * v)
    assert np.max(np.abs(lam1 * np.sqrt(k) - lam0)) < 1e-11 * np.max(np.abs(lam0))


def test_doubling_all_densities_changes_nothing():
    # Appendix C, mass scaling: all masses and inertias x 2 leave the equations' roots
    # unchanged (M, C, K all double).
    p = load("benchmark").as_dict()
    q = {k: (2 * v if k in MASSES or k.startswith("I") else v) for k, v in p.items()}
    a, b = summary(p), summary(q)
    assert b.stable_range[0] == pytest.approx(a.stable_range[0], rel=1e-13)
    assert b.stable_range[1] == pytest.approx(a.stable_range[1], rel=1e-13)
    v = np.linspace(0.5, 10, 7)
    assert np.allclose(eigenvalues(q, v), eigenvalues(p, v), rtol=1e-12, atol=1e-12)


def test_high_speed_approximations_converge_to_exact_eigenvalues():
    # Appendix C items (2)-(3): three roots ~ V x with a0 x^3 + b1 x^2 + c2 x + d3 = 0,
    # the small real root ~ -E/D; relative errors shrink like 1/V^2.
    c = coefficients(load("benchmark"))
    errs = []
    for V in (50.0, 100.0, 200.0):
        exact = eigenvalues(c, V)[0]
        approx = pap.high_speed_roots(c, V)[0]
        # Match by nearest root.
        e = [np.min(np.abs(exact - z)) / abs(z) for z in approx]
        errs.append(e)
    errs = np.array(errs)
    assert np.all(errs[-1] < 2e-3)
    assert np.all(errs[2] < errs[1] / 3) and np.all(errs[1] < errs[0] / 3)
    sp = pap.characteristic_speeds(c)
    # Benchmark: V_E = sqrt(e0 / |e2|) = 6.0243 m/s, the capsize speed.
    assert float(sp["V_E"]) == pytest.approx(6.02426201538837, rel=1e-12)
    assert 0 < float(sp["V_sr"]) < 50.0


def test_rh_quantity_vanishes_at_the_weave_speed():
    # Section III: RH = C - A D/B - E B/D; R = RH B D / V^2 (linear.stability's form).
    c = coefficients(load("benchmark"))
    v = np.array([3.0, 4.29238253634111, 5.0])  # Meijaard 2007 weave speed in the middle
    rh = pap.routh_hurwitz(c, v)
    assert np.allclose(rh["R"], rh["RH"] * rh["B"] * rh["D"] / v**2, rtol=1e-12)
    assert abs(rh["RH"][1]) < 1e-9 * abs(rh["C"][1])
    assert rh["RH"][0] < 0 < rh["RH"][2]


def test_skate_bicycle_is_stable_up_to_infinite_speed():
    # Section IV, Fig. 3a: massless front, no gyroscopic effect, small trail, small
    # backward tilt, rider mass along a forward-leaning line: self-stable from a low
    # speed to infinity. Point masses of 40 kg at (l, h) = (0.25, 0.30) and (0.50, 1.60) m,
    # lambda = 0.02 rad, c_f = 0.05 m: stable from 0.515 m/s on.
    q = pap.Papadopoulos17(pap.validate(skate_values()))
    c = pap.coefficients(q)
    assert c.d3 == 0.0 and c.e2 == 0.0
    r = stable_ranges(c)
    assert np.isfinite(r.low[0]) and np.isinf(r.high[0])
    # The onset found independently of the Routh-Hurwitz polynomials: LAPACK eigenvalues
    # of the first-order system built from Appendix A's matrices, bisected on max Re.
    mats = pap.to_canonical(q)

    def max_re(v: float) -> float:
        k = mats.g * mats.K0 + v**2 * mats.K2
        minv = np.linalg.inv(mats.M)
        a = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ k, -v * minv @ mats.C1]])
        return float(np.max(np.linalg.eigvals(a).real))

    grid = np.linspace(0.05, 5.0, 100)
    signs = np.array([max_re(v) for v in grid]) < 0
    first = int(np.argmax(signs))
    assert signs[first] and np.all(signs[first:]) and not signs[0]
    onset = brentq(max_re, grid[first - 1], grid[first], xtol=1e-14)
    assert float(r.low[0]) == pytest.approx(onset, rel=1e-9)
    lam = eigenvalues(c, np.array([float(r.low[0]) * 1.5, 20.0, 200.0]))
    assert np.all(lam.real < 0)


def skate_values() -> dict[str, float]:
    """The skate bicycle of the docs (17-parameter totals): :func:`design.special.skate`."""
    from whipple.design.special import skate

    return skate()


def test_p17_toml_round_trip(tmp_path):
    q = pap.from_parameter_set(load("assignment"))
    path = tmp_path / "a_p17.toml"
    path.write_text(pap.to_toml(q))
    back = pap.load(path)
    assert back.values == q.values
    assert back.name == "assignment"


def test_high_speed_condition_is_the_hurwitz_test_of_the_gravity_free_cubic():
    # Appendix C item (3): at large V three roots are V x with a0 x^3 + b1 x^2 + c2 x +
    # d3 = 0, stable iff a0, b1, c2, d3 > 0 and c2 > a0 d3 / b1. Checked against
    # np.roots of the cubic on 400 random bicycles; benchmark: 65.652 > 20.416.
    c = pap.coefficients(pap.from_parameter_set(load("benchmark")))
    hs = pap.high_speed_condition(c)
    assert hs["c2"] == pytest.approx(65.652, abs=1e-3)
    assert hs["a0_d3_over_b1"] == pytest.approx(20.416, abs=1e-3)
    assert hs["holds"] and hs["coefficients_positive"] and hs["stable_at_high_speed"]
    q = pap.from_benchmark(random_bicycles(400, seed=5, spread=0.6))
    cc = pap.coefficients(q)
    agree = []
    for i in range(400):
        one = type(cc)(**{k: float(np.asarray(v)[i]) for k, v in cc.as_dict().items()})
        x = np.roots([one.a0, one.b1, one.c2, one.d3])
        agree.append(
            pap.high_speed_condition(one)["stable_at_high_speed"] == bool(np.all(x.real < 0))
        )
    assert all(agree)


def test_index_of_merit_benchmark():
    # Appendix C, scaling rules: V_min^2 / (g L), L the wheelbase or the c.m. height.
    # Benchmark: V_min = 4.29238 m/s, w = 1.02 m: 1.8413; h_t = 0.8612 m (Table 1: the
    # total mass centre): 2.1809.
    b = load("benchmark").values
    v = summary(load("benchmark")).stable_range[0]
    m = b["mR"] + b["mB"] + b["mH"] + b["mF"]
    ht = (b["mR"] * b["rR"] - b["mB"] * b["zB"] - b["mH"] * b["zH"] + b["mF"] * b["rF"]) / m
    im = pap.index_of_merit(v, pap.from_parameter_set(load("benchmark")))
    assert im["index_wheelbase"] == pytest.approx(v * v / (9.81 * 1.02), rel=1e-14)
    assert im["index_wheelbase"] == pytest.approx(1.8413, abs=1e-4)
    assert im["cm_height"] == pytest.approx(ht, rel=1e-13)
    assert im["index_cm_height"] == pytest.approx(2.1809, abs=1e-4)
    assert (
        pap.index_of_merit(None, pap.from_parameter_set(load("benchmark")))["index_wheelbase"]
        is None
    )


def test_large_root_minus_b_over_a_when_a_is_small():
    # Appendix C, study of coefficients: with small A (massless front, A ~ trail^2 det T)
    # a large real root s ~ -B/A, valid when A/B << B/C, (B/D)^(1/2), (B/E)^(1/3). On the
    # skate bicycle at 1 m/s: trail 0.05 m: -22.78 vs exact -20.64 1/s (ratios <= 0.089);
    # the error shrinks with the trail and stays below 1.5 x the largest ratio.
    errs = []
    for cf in (0.05, 0.02, 0.01):
        q = pap.Papadopoulos17(pap.validate(dict(skate_values(), c_f=cf)))
        c = pap.coefficients(q)
        r = pap.large_root(c, 1.0)
        exact = eigenvalues(c, 1.0)[0]
        near = exact[np.argmin(np.abs(exact - r["approx"][0]))]
        assert near == r["nearest"][0] and near.imag == 0
        err = abs(r["approx"][0] - near.real) / abs(near.real)
        worst = max(r["ratio_C"][0], r["ratio_D"][0], r["ratio_E"][0])
        assert r["valid"][0] and err < 1.5 * worst
        errs.append(err)
    assert errs[0] == pytest.approx(0.1035, abs=1e-3)
    assert errs[2] < errs[1] < errs[0]
    # The benchmark's A is not small: at 5 m/s the largest ratio is 0.27, not valid.
    c = pap.coefficients(pap.from_parameter_set(load("benchmark")))
    assert not pap.large_root(c, 5.0)["valid"][0]


# ----------------------------------- issue 27 item 3: Appendix C and section V as a command


def test_appendix_c_command_high_speed_roots_approach_the_exact_ones(capsys):
    """Appendix C, approximate solutions for large velocities: roots ~ V x and -E/D."""
    from tests.cli_helpers import run, strict_json
    from whipple.design.appendix_c import appendix_c_report
    from whipple.design.loading import load as load_any

    code, out, _ = run(capsys, "design", "appendix-c", "--bike", "benchmark", "--json",
                       "--speeds", "10,50,200")  # fmt: skip
    assert code == 0
    d = strict_json(out)
    lib = appendix_c_report(load_any("benchmark"), [10.0, 50.0, 200.0]).to_json()
    assert d == json.loads(json.dumps(lib))
    assert d["high_speed_condition"]["stable_at_high_speed"] is True
    assert d["characteristic_speeds"]["V_E"] == pytest.approx(6.024262, abs=1e-6)
    errors = []
    for row in d["rows"]:
        approx = [complex(r["re"], r["im"]) for r in row["approx"]]
        exact = [complex(r["re"], r["im"]) for r in row["exact"]]
        errors.append(max(min(abs(a - e) for e in exact) / abs(a) for a in approx))
    assert errors[2] < errors[1] < errors[0] and errors[2] < 0.01  # measured 4.0e-4 at 200
    code, text, _ = run(capsys, "design", "appendix-c", "--bike", "benchmark")
    assert "high-speed condition c2 > a0 d3/b1: 65.652 > 20.416: yes" in text


def test_appendix_c_e0_sign_condition_with_a_massless_front():
    """Appendix C: e0 = g^2 nu (m_t h_t sin(lambda) - nu).

    With m_f = 0: e0 > 0 where sin(lambda) > c_f l_t / (c_w h_t) (Fig. 3a's point U).
    """
    from whipple.design.appendix_c import appendix_c_report

    q = skate_values()
    for lam, positive in ((q["lambda"], True), (0.01, False)):
        bike = pap.Papadopoulos17(pap.validate({**q, "lambda": lam}))
        e = appendix_c_report(bike, [5.0]).to_json()["e0_sign"]
        assert e["massless_front"] is True and e["massless_condition"] is positive
        assert e["e0"] == pytest.approx(e["e0_from_factors"], rel=1e-12)
        assert (e["e0"] > 0) is positive


def test_section_v_designs_k_psichi_zero_and_det_k_constant():
    """Section V: K_psichi = g nu = 0 makes det K = e2 V^2; e2 = 0 makes det K constant."""
    from whipple.design.appendix_c import appendix_c_report
    from whipple.design.loading import load as load_any

    sv = appendix_c_report(load_any("benchmark"), [5.0]).to_json()["section_v"]
    assert sv["K_psichi"] == pytest.approx(25.5013, abs=1e-4)
    k0 = sv["k_psichi_zero"]
    assert k0["parameter"] == "c_f" and k0["value"] == pytest.approx(-0.029891, abs=1e-6)
    assert abs(k0["e0"]) < 1e-12 * 5607.6 * 1e3 and k0["e2"] < 0
    dc = sv["det_k_constant"]
    assert dc["parameter"] == "S_f" and dc["value"] == pytest.approx(0.046388, abs=1e-6)
    assert abs(dc["e2"]) < 1e-12 * 154.515 * 1e3 and dc["e0"] == pytest.approx(5607.6, abs=0.1)
    assert dc["ranges"][0][0] == pytest.approx(10.7099, abs=1e-4) and dc["ranges"][0][1] is None
