"""The special designs of Papadopoulos (1987), section IV (Figs. 1-3), and their claims.

Each built-in design in ``linear/data/designs/`` is checked against its builder in
:mod:`design.special`, and the report's sentence about it is tested. Eigenvalues are
computed independently of the Routh-Hurwitz polynomials: LAPACK on the first-order
system built from the canonical matrices.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from whipple.cli import main
from whipple.design import assemblies
from whipple.design import papadopoulos as pap
from whipple.design import special as sp
from whipple.design.loading import load, load_assemblies
from whipple.linear.canonical import assembly, canonical
from whipple.linear.polynomial import coefficients
from whipple.linear.stability import stable_ranges

ROOT = Path(__file__).resolve().parents[1]
SPEEDS = np.array([0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 20.0, 50.0])


def spectrum(q: dict, v: float) -> np.ndarray:
    """The four eigenvalues (1/s) at speed ``v`` (m/s), LAPACK on the state matrix.

    ``q`` is a benchmark mapping, or a 17-parameter one (recognised by ``m_t``).
    """
    m = pap.to_canonical(q) if "m_t" in q else canonical(q)
    k = m.g * m.K0 + v * v * m.K2
    minv = np.linalg.inv(m.M)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ k, -v * minv @ m.C1]])
    return np.linalg.eigvals(a)


def max_re(q: dict, v: float) -> float:
    return float(np.max(spectrum(q, v).real))


def max_re_nonzero(q: dict, v: float, tol: float = 1e-9) -> float:
    """Largest real part among the eigenvalues other than the one at zero."""
    s = spectrum(q, v)
    s = np.delete(s, np.argmin(np.abs(s)))
    assert np.min(np.abs(s)) > tol
    return float(np.max(s.real))


def rh(q: dict, v: np.ndarray) -> dict[str, np.ndarray]:
    return pap.routh_hurwitz(coefficients(q), v)


# ---------------------------------------------------------------------------------------
# The files are the builders' output
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(sp.DESIGNS))
def test_file_equals_builder(name):
    d = sp.DESIGNS[name]
    path = sp.design_path(name)
    assert path.is_file(), path
    text = path.read_text("utf-8")
    if d.copied:
        # A searched design kept as found: its values are the builder's.
        assert "inf" not in text and "None" not in text
        assert load(str(path)).values == d.build()
        return
    assert text == sp.design_text(name)
    if d.kind == "assemblies17":
        a = load_assemblies(path)
        assert a.values == assemblies.validate(d.build())
    else:
        p = load(str(path))
        assert p.values == d.build()
    assert ("section IV" in d.source or "section V" in d.source) and f'name = "{name}"' in text
    assert text.startswith(f"# Built-in design {name}: ")


def test_design_text_refuses_unknown_and_copied():
    with pytest.raises(ValueError, match=r"^design: unknown special design 'nope'"):
        sp.design_text("nope")
    with pytest.raises(ValueError, match=r"^design: 'gyro_free_stable' is a searched design"):
        sp.design_text("gyro_free_stable")


# ---------------------------------------------------------------------------------------
# Fig. 1: the primitive bicycle
# ---------------------------------------------------------------------------------------


def test_primitive_front_is_symmetric_about_the_vertical_steer_axis():
    # Fig. 1 caption: vertical steering axis, mass symmetry about it (front c.m. on the
    # axis, vertical principal axis of the front c.m. inertia tensor); in Fig. 1c the c.m.
    # moves ahead of the axis while the principal axis stays vertical.
    for q, d in ((sp.primitive_1a(), 0.0), (sp.primitive_1b(), 0.0), (sp.primitive_1c(), 0.05)):
        a = assembly(q)
        assert q["lambda"] == 0.0
        assert abs(a["IAxz"]) < 1e-15
        assert a["uA"] == pytest.approx(d, abs=1e-15)


def test_primitive_1a_is_slightly_unstable_E_zero_RH_negative():
    # Section IV, Fig. 1a: "is slightly unstable: E = 0, and RH < 0". E = det K(V) is 0
    # to rounding (|E| < 1e-12 of the lean stiffness scale); RH = V^2 S_f margin / w with
    # margin = ITxz - w (mT hT + S_r) = -53.70 kg m^2, e.g. RH = -1052.9 at 5 m/s; one
    # eigenvalue is 0 and a positive one at every speed: max Re 2.93, 0.95, 1.35, 2.52,
    # 4.97 1/s at 1, 3, 5, 10, 20 m/s (the weave grows like V: 'slightly' only at low speed).
    q = sp.primitive_1a()
    m = canonical(q)
    c = coefficients(q)
    assert c.e0 == 0.0 and c.e2 == 0.0
    scale = (m.g * abs(m.K0[0, 0])) ** 2
    for v in SPEEDS:
        assert abs(np.linalg.det(m.g * m.K0 + v * v * m.K2)) < 1e-12 * scale
    margin = sp.primitive_rh_margin(q)
    assert margin == pytest.approx(-53.70, abs=0.005)
    r = rh(q, SPEEDS)
    sf = q["IFyy"] / q["rF"]
    assert np.allclose(r["RH"], SPEEDS**2 * sf * margin / q["w"], rtol=1e-10)
    assert np.all(r["RH"] < 0)
    assert r["RH"][4] == pytest.approx(-1052.94, abs=0.01)
    for v in (1.0, 3.0, 5.0, 10.0, 20.0):
        s = spectrum(q, v)
        assert np.min(np.abs(s)) < 1e-9
        assert 0.5 < np.max(s.real) < 6.0
    assert not np.isfinite(stable_ranges(c).low).any()


def _random_primitives(rng: np.random.Generator, n: int, xmax: float, IFyy=None) -> dict:
    """Primitive bicycles (lambda = c = d = 0) with random rear lumps, wheels and front."""
    w = rng.uniform(0.9, 1.2, n)
    lumps = [
        sp.Lump(
            rng.uniform(5, 50, n), rng.uniform(-0.2, 1.0, n) * w * xmax, rng.uniform(0.1, 1.8, n)
        )
        for _ in range(3)
    ]
    q = sp.primitive(lumps, IRyy=rng.uniform(0.0, 0.3, n))
    q.update(
        w=w,
        rR=rng.uniform(0.25, 0.4, n),
        rF=rng.uniform(0.25, 0.4, n),
        mF=rng.uniform(1, 5, n),
        IFxx=rng.uniform(0.05, 0.2, n),
        mR=rng.uniform(1, 5, n),
    )
    q["IFyy"] = rng.uniform(0.1, 2.0, n) * q["IFxx"] if IFyy is None else IFyy + 0 * w
    q["mH"] = rng.uniform(1, 8, n)
    q["zH"] = -rng.uniform(0.4, 1.0, n)
    q["xH"] = q["w"]  # front c.m. on the vertical axis: d = 0, IHxz = 0 keeps it symmetric
    q["IHxz"] = 0.0 * w
    return q


def test_primitive_rh_negative_unless_high_mass_ahead_of_the_axis():
    # Section IV: RH < 0 "unless the rear assembly has enough high-up mass in front of
    # the steering axis". 500 random primitive bicycles with three rear lumps each, all
    # behind the steer axis: RH < 0 at every speed. 500 with lumps up to 1.6 w ahead:
    # the sign of RH is that of ITxz - w (mT hT + S_r) at all speeds (both signs occur).
    rng = np.random.default_rng(13)
    v = np.array([0.5, 2.0, 6.0, 20.0])[:, None]
    behind = _random_primitives(rng, 500, xmax=1.0)
    assert np.all(rh(behind, v)["RH"] < 0)
    anywhere = _random_primitives(rng, 500, xmax=1.6)
    a = assembly(anywhere)
    margin = a["ITxz"] - anywhere["w"] * (-a["mT"] * a["zT"] + a["SR"])
    r = rh(anywhere, v)["RH"]
    assert np.all(np.sign(r) == np.sign(margin))
    assert 0.05 < np.mean(margin > 0) < 0.95


def test_primitive_front_gyro_essential_C_and_D_always_negative():
    # Section IV: "The gyroscopic effect of the front wheel is essential to the stability
    # of this vehicle, because in its absence C and D will always be negative." 500
    # random primitive bicycles (lambda = c = d = 0) with IFyy = 0 and any rear spin:
    # C < 0 and D < 0 at 30 speeds from 0.1 to 100 m/s (c2 = d3 = 0 exactly).
    rng = np.random.default_rng(5)
    q = _random_primitives(rng, 500, xmax=1.6, IFyy=0.0)
    c = coefficients(q)
    v = np.logspace(-1, 2, 30)[:, None]
    quart = c.quartic(v)
    assert np.all(quart[..., 2] < 0) and np.all(quart[..., 3] < 0)
    assert np.max(np.abs(c.d3)) < 1e-12 * np.max(np.abs(c.d1))


def test_primitive_1c_without_gyro():
    # Section IV, the same sentence, for Fig. 1c (trail c = 0.02 m, d = 0.05 m): without
    # the front wheel's spin the stable range starts at 31.106 m/s instead of 3.0057 m/s
    # (the rear spin still enters d3 = kappa (mT hT + S_t) mu S_t = 0.626 through the
    # trail), and without both spins d3 = 0, D = d1 V with d1 = -591.08: never stable.
    q = sp.primitive_1c()
    no_front = stable_ranges(coefficients(dict(q, IFyy=0.0)))
    assert float(no_front.low[0]) == pytest.approx(31.106, abs=5e-4)
    assert np.isinf(no_front.high[0])
    c = coefficients(dict(q, IFyy=0.0, IRyy=0.0))
    assert c.d3 == 0.0 and c.d1 == pytest.approx(-591.08, abs=0.005)
    assert not np.isfinite(stable_ranges(c).low).any()


def test_primitive_1b_cures_weave_but_does_not_straighten_up():
    # Fig. 1b: rear mass high and ahead of the steer axis (margin +7.20 kg m^2; height-
    # weighted mean x of the rear frame 1.110 m > w = 1.02 m, total c.m. 0.869 m < w):
    # RH > 0 at every speed, E = 0. Above V_b = max(sqrt(-c0/c2), sqrt(-d1/d3)) = 2.0307 m/s
    # the three non-zero roots have Re < 0 and one root stays at 0: no weave, but "won't
    # straighten up from a turn".
    q = sp.primitive_1b()
    a = assembly(q)
    lumps = sp.LEANED_RIDER
    xh = sum(p.mass * p.x * p.height for p in lumps) / sum(p.mass * p.height for p in lumps)
    assert xh == pytest.approx(1.110, abs=5e-4) and xh > q["w"]
    assert a["xT"] == pytest.approx(0.869, abs=5e-4) and a["xT"] < q["w"]
    assert sp.primitive_rh_margin(q) == pytest.approx(7.20, abs=0.005)
    c = coefficients(q)
    assert c.e0 == 0.0 and c.e2 == 0.0
    assert np.all(rh(q, SPEEDS)["RH"] > 0)
    vb = max(math.sqrt(-c.c0 / c.c2), math.sqrt(-c.d1 / c.d3))
    assert vb == pytest.approx(2.0307, abs=5e-5)
    for v in (1.05 * vb, 3.0, 10.0, 50.0):
        assert max_re_nonzero(q, v) < 0
    assert max_re_nonzero(q, 0.9 * vb) > 0
    assert not np.isfinite(stable_ranges(c).low).any()  # E = 0: never strictly stable


def test_primitive_rear_gyro_too_large_keeps_rh_negative():
    # Section IV: "too large a gyroscopic influence from the rear wheel will keep RH
    # negative". Fig. 1b's RH > 0 turns negative at every speed once S_r > ITxz / w -
    # mT hT, i.e. IRyy > 2.238 kg m^2 (rear wheel as a disc, IRxx = IRyy / 2).
    q = sp.primitive_1b()
    a = assembly(q)
    limit = q["rR"] * (a["ITxz"] / q["w"] + a["mT"] * a["zT"])
    assert limit == pytest.approx(2.238, abs=5e-4)
    for factor, sign in ((0.95, 1), (1.05, -1)):
        iryy = factor * limit
        big = dict(q, IRyy=iryy, IRxx=max(q["IRxx"], iryy / 2))
        assert np.all(np.sign(rh(big, SPEEDS)["RH"]) == sign)


def _onset(q: dict, low: float) -> float:
    return brentq(lambda v: max_re(q, v), 0.9 * low, 1.1 * low, xtol=1e-13)


def test_primitive_1c_stabilised_by_trail_and_forward_front_mass():
    # Fig. 1c: "can be stabilised by a positive trail and/or a front-assembly c.m. which
    # is forward of the steering axis". Fig. 1a with c = 0.02 m and d = 0.05 m: stable
    # from 3.0057 m/s to infinity (LAPACK onset equal to 1e-8; Re < 0 at 1.1x, 10, 100
    # m/s). From Fig. 1b each alone suffices: c = 0.01 m -> 2.5845 m/s, d = 0.02 m ->
    # 2.0266 m/s, both to infinity; Fig. 1a with only c = 0.02 m stays unstable.
    q = sp.primitive_1c()
    r = stable_ranges(coefficients(q))
    low = float(r.low[0])
    assert low == pytest.approx(3.0057, abs=5e-5) and np.isinf(r.high[0])
    assert _onset(q, low) == pytest.approx(low, rel=1e-8)
    for v in (1.1 * low, 10.0, 100.0):
        assert max_re(q, v) < 0
    for kw, expect in ((dict(trail=0.01), 2.5845), (dict(front_offset=0.02), 2.0266)):
        r = stable_ranges(coefficients(sp.primitive(sp.LEANED_RIDER, **kw)))
        assert float(r.low[0]) == pytest.approx(expect, abs=5e-5) and np.isinf(r.high[0])
    assert not np.isfinite(stable_ranges(coefficients(sp.primitive(trail=0.02))).low).any()


def test_primitive_1c_forward_mass_compensates_negative_trail():
    # Fig. 1c: "a sufficiently forward c.m. can compensate for a slightly negative
    # trail". c = -0.02 m: d = 0.10 m is stable from 3.0627 m/s to infinity (LAPACK
    # onset equal to 1e-8); d = 0 and 0.05 m have no stable speed.
    q = sp.primitive_1c_negative_trail()
    assert q["c"] == -0.02
    r = stable_ranges(coefficients(q))
    low = float(r.low[0])
    assert low == pytest.approx(3.0627, abs=5e-5) and np.isinf(r.high[0])
    assert _onset(q, low) == pytest.approx(low, rel=1e-8)
    for d in (0.0, 0.05):
        c = coefficients(sp.primitive(trail=-0.02, front_offset=d))
        assert not np.isfinite(stable_ranges(c).low).any()


# ---------------------------------------------------------------------------------------
# Fig. 2: a wheel treated as a bicycle
# ---------------------------------------------------------------------------------------


def test_isolated_wheel_never_stops_wobbling_never_straightens_up():
    # Fig. 2a: "not quite stable - it never stops wobbling, and never straightens up from
    # a turn". Exact design (rear assembly massless): E = 0 and RH = 0 identically, so the
    # roots are 0, -V/w (the massless rear frame trailing) and a pair on the imaginary
    # axis, |Re| < 1e-9 |Im| at 2, 4, 8, 16 m/s, once D > 0: V > V_D = 0.9889 m/s (below,
    # a real root is positive). The file (1e-6 kg stand-ins): |Re| < 1e-7 |Im| (1.4e-6
    # 1/s at 16 m/s).
    q = sp.isolated_wheel(eps=0.0)
    c = coefficients(q)
    assert c.e0 == 0.0 and c.e2 == 0.0
    r = rh(q, SPEEDS)
    assert np.all(np.abs(r["RH"]) < 1e-12 * np.abs(r["C"]))
    vd = math.sqrt(-c.d1 / c.d3)
    # D = 0 where V^2 = g mF rF IFxx / ((mF rF + SF) SF) (closed form, lambda = c = 0).
    sf = q["IFyy"] / q["rF"]
    assert vd == pytest.approx(
        math.sqrt(q["g"] * q["mF"] * q["rF"] * q["IFxx"] / ((q["mF"] * q["rF"] + sf) * sf)),
        rel=1e-12,
    )
    assert vd == pytest.approx(0.9889, abs=5e-5)
    filed = load(str(sp.design_path("isolated_wheel"))).values
    for v in (2.0, 4.0, 8.0, 16.0):
        s = spectrum(q, v)
        s = s[np.argsort(np.abs(s))]
        assert abs(s[0]) < 1e-9
        pair = s[np.abs(s.imag) > 1e-6]
        assert len(pair) == 2 and np.all(np.abs(pair.real) < 1e-9 * np.abs(pair.imag))
        real = s[(np.abs(s.imag) <= 1e-6) & (np.abs(s) > 1e-9)]
        assert real[0].real == pytest.approx(-v / q["w"], rel=1e-9)
        sf_ = spectrum(filed, v)
        osc = sf_[np.abs(sf_.imag) > 1e-6]
        assert np.all(np.abs(osc.real) < 1e-7 * np.abs(osc.imag))
    assert max_re_nonzero(q, 0.9 * vd) > 0


def test_tilted_bar_stops_oscillating_above_a_speed():
    # Fig. 2b: a downwards-tilted bar "does stop oscillating above a certain speed". A
    # 1 kg, 0.6 m bar tilted 30 degrees at the axle: E = 0 still (never straightens up).
    # RH > 0 from 1.0922 m/s and D > 0 from V* = sqrt(-d1/d3) = 1.1282 m/s: above V* the
    # three non-zero roots have Re < 0 (LAPACK crossing equal to V* to 1e-8), the weave
    # decays (Re = -0.105, -0.263, -0.875 1/s at 1.2, 3, 10 m/s, where the bare wheel's
    # is 0); below V* a real root is positive. A lean acceleration steers the front toward
    # the lean: (M^-1)_{delta phi} = 0.125 > 0 (M_phi_delta = -0.01299 kg m^2).
    q = sp.tilted_bar_wheel(eps=0.0)
    c = coefficients(q)
    assert c.e0 == 0.0 and c.e2 == 0.0
    vrh = brentq(lambda v: float(rh(q, np.array([v]))["RH"][0]), 0.5, 5.0, xtol=1e-14)
    assert vrh == pytest.approx(1.0922, abs=5e-5)
    vstar = math.sqrt(-c.d1 / c.d3)
    assert vstar == pytest.approx(1.1282, abs=5e-5) and vstar > vrh
    crossing = brentq(lambda v: max_re_nonzero(q, v), 1.0, 2.0, xtol=1e-14)
    assert crossing == pytest.approx(vstar, rel=1e-8)
    for v, re in ((1.2, -0.105), (3.0, -0.2625), (10.0, -0.8751)):
        s = spectrum(q, v)
        pair = s[np.abs(s.imag) > 1e-6]
        assert len(pair) == 2 and pair[0].real == pytest.approx(re, abs=5e-4)
        assert max_re_nonzero(q, v) < 0
    assert max_re_nonzero(q, 50.0) < 0
    assert max_re_nonzero(q, 0.95 * vstar) > 0
    m = canonical(q)
    assert m.M[0, 1] == pytest.approx(-0.01299, abs=5e-6)
    assert np.linalg.inv(m.M)[1, 0] == pytest.approx(0.125, abs=5e-4)
    filed = load(str(sp.design_path("tilted_bar_wheel"))).values
    assert max_re_nonzero(filed, 3.0, tol=1e-12) < 0


def test_tilted_bar_gyro_crucial_D_negative_without_it():
    # Fig. 2b: "For this design gyroscopic effects are crucial to stability, because in
    # their absence D will be negative": IFyy = 0 gives d3 = 0 and d1 = -2.196 < 0.
    q = dict(sp.tilted_bar_wheel(eps=0.0), IFyy=0.0)
    c = coefficients(q)
    assert abs(c.d3) < 1e-15
    assert c.d1 == pytest.approx(-2.196, abs=5e-4)
    assert np.all(c.quartic(SPEEDS)[:, 3] < 0)


def test_tilted_bar_rear_mass_changes_the_speed():
    # Fig. 2b, bracketed remark: "The addition of arbitrary mass to the rear frame appears
    # simply to change this speed somewhat". Adding the leaned rider of Fig. 1b keeps RH > 0
    # from 0.870 m/s up; the benchmark's upright rider (mass behind the axis) makes RH < 0
    # at every speed (1-30 m/s): the remark holds for rear mass high and forward only.
    base = sp.tilted_bar_wheel(eps=0.0)
    leaned = dict(base, **sp.lumped_body(sp.LEANED_RIDER))
    v0 = brentq(lambda v: float(rh(leaned, np.array([v]))["RH"][0]), 0.1, 5.0, xtol=1e-12)
    assert v0 == pytest.approx(0.870, abs=5e-4)
    assert np.all(rh(leaned, np.array([1.0, 3.0, 10.0, 30.0]))["RH"] > 0)
    upright = dict(base, **sp.UPRIGHT_RIDER)
    upright.update({k: sp.BENCHMARK[k] for k in ("mR", "IRxx", "IRyy")})
    assert np.all(rh(upright, np.array([1.0, 3.0, 10.0, 30.0]))["RH"] < 0)


# ---------------------------------------------------------------------------------------
# Fig. 3a: the skate bicycle
# ---------------------------------------------------------------------------------------


def test_skate_stable_from_a_slow_speed_to_infinity():
    # Fig. 3a: "stable from a very slow velocity up to infinity". Stable from 0.5154 m/s
    # to infinity (LAPACK onset equal to 1e-8; Re < 0 at 1, 10, 100, 1000 m/s); d3 = e2 =
    # 0 (no gyroscopic effect). U (line P_r-m_t on the steer axis) is 0.63 mm behind P_f;
    # the rider line leans 10.9 deg forward, less than the 21.5 deg of the line P_r-m_t.
    # The file (per-assembly 17) gives the whole-bicycle values of the builder.
    q = assemblies.to_papadopoulos17(load_assemblies(sp.design_path("skate"))).values
    ref = sp.skate()
    assert all(q[k] == pytest.approx(ref[k], rel=1e-12, abs=1e-12) for k in ref)
    c = pap.coefficients(q)
    assert c.d3 == 0.0 and c.e2 == 0.0
    r = stable_ranges(c)
    low = float(r.low[0])
    assert low == pytest.approx(0.5154, abs=5e-5) and np.isinf(r.high[0])
    assert _onset(q, low) == pytest.approx(low, rel=1e-8)
    for v in (1.0, 10.0, 100.0, 1000.0):
        assert max_re(q, v) < 0
    lu, hu = sp.skate_u_point(q)
    assert q["c_w"] - lu == pytest.approx(0.00063, abs=5e-6)
    assert hu > 0
    (_, l1, h1), (_, l2, h2) = sp.SKATE_LUMPS
    rider = math.degrees(math.atan2(l2 - l1, h2 - h1))
    line = math.degrees(math.atan2(q["l_t"], q["h_t"]))
    assert rider == pytest.approx(10.9, abs=0.05) and line == pytest.approx(21.5, abs=0.05)


def test_skate_u_behind_front_contact_is_the_e0_condition():
    # Fig. 3a / Appendix C: U slightly behind P_f is the same as sin(lambda) > c_f l_t /
    # (c_w h_t), the massless-front condition for e0 > 0; "the trail must be positive":
    # with c_f = 0 or -0.05 m (lambda as built) there is no stable speed.
    base = sp.skate()
    for lam in (0.005, 0.01, 0.0197, 0.0198, 0.02, 0.05):
        q = dict(base, **{"lambda": lam})
        behind = sp.skate_u_point(q)[0] < q["c_w"]
        assert behind == (pap.coefficients(q).e0 > 0)
    for cf in (0.0, -0.05):
        assert not np.isfinite(stable_ranges(pap.coefficients(dict(base, c_f=cf))).low).any()


# ---------------------------------------------------------------------------------------
# Gyroscopic effects cancelled; Hand's designs
# ---------------------------------------------------------------------------------------


def test_benchmark_without_gyro_never_self_stable():
    # Section IV, first special case: "A bicycle with standard dimensions can never be
    # self-stable if the gyroscopic effects are cancelled (d3 vanishes, D has the sign of
    # d1)". Spin inertias exactly 0: d3 = 0, d1 = -496.46 < 0, no stable speed. The file
    # (1e-12 kg m^2) has d3 = 2.4e-10 and a stable range only at 1.438e6-3.327e6 m/s
    # (3.3288e6 before issue 27, when e2 cancelled in the matrices).
    c = coefficients(sp.benchmark_gyro_free(spin=0.0))
    assert c.d3 == 0.0 and abs(c.e2) < 1e-12 * c.e0  # e2 = 2.8e-13: rounding
    assert c.d1 == pytest.approx(-496.461, abs=5e-4)
    assert np.all(c.quartic(SPEEDS)[:, 3] < 0)
    assert not np.isfinite(stable_ranges(c).low).any()
    filed = load(str(sp.design_path("benchmark_gyro_free")))
    r = stable_ranges(coefficients(filed))
    assert float(r.low[0]) == pytest.approx(1.4384e6, rel=1e-4)
    assert float(r.high[0]) == pytest.approx(3.32720e6, rel=1e-4)
    assert max_re(filed.values, 1e3) > 0 and max_re(filed.values, 2e6) < 0


@pytest.mark.parametrize(
    ("name", "low", "unstable", "check"),
    [("gyro_free_stable", 6.2573, 6.0, "gyro"), ("negative_trail_stable", 4.6020, 4.4, "trail")],
)
def test_hand_gyro_free_and_negative_trail_designs(name, low, unstable, check):
    # Section IV: "Scott Hand deserves the credit for demonstrating that stability is
    # possible for both a gyro-free bicycle and a negative-trail bicycle". Gyro-free
    # (IRyy = IFyy = 1e-9 kg m^2): stable 6.2573 m/s to infinity, and still from 6.2573 m/s
    # with the spin inertias exactly 0 (d1 = 455.7 > 0, so D > 0 without d3). Negative
    # trail (c = -0.04 m): stable 4.6020 m/s to infinity. LAPACK: Re < 0 at 1.05x, 20, 100
    # m/s, > 0 just below.
    p = load(str(sp.design_path(name)))
    q = p.values
    r = stable_ranges(coefficients(p))
    assert float(r.low[0]) == pytest.approx(low, abs=5e-5) and np.isinf(r.high[0])
    assert _onset(q, float(r.low[0])) == pytest.approx(float(r.low[0]), rel=1e-8)
    for v in (1.05 * low, 20.0, 100.0):
        assert max_re(q, v) < 0
    assert max_re(q, unstable) > 0
    if check == "gyro":
        exact = coefficients(dict(q, IRyy=0.0, IFyy=0.0))
        assert exact.d3 == 0.0 and exact.d1 == pytest.approx(455.73, abs=0.005)
        r0 = stable_ranges(exact)
        assert float(r0.low[0]) == pytest.approx(low, abs=5e-5) and np.isinf(r0.high[0])
    else:
        assert q["c"] == -0.04


# ---------------------------------------------------------------------------------------
# The command line
# ---------------------------------------------------------------------------------------

#: ``whipple stability --bike NAME --json``: the stable range (m/s; None = no upper end)
#: the tests above find, each to 1e-4 m/s.
CLI_RANGES = {
    "primitive_1a": None,
    "primitive_1b": None,
    "primitive_1c": (3.0057, None),
    "primitive_1c_negative_trail": (3.0627, None),
    "isolated_wheel": None,
    "tilted_bar_wheel": None,
    "benchmark_gyro_free": (1.4384e6, 3.3272e6),
    "gyro_free_stable": (6.2573, None),
    "negative_trail_stable": (4.6020, None),
}


@pytest.mark.parametrize("name", list(CLI_RANGES))
def test_stability_command_takes_the_built_in_names(capsys, name):
    # Every file's stem is a built-in name of --bike (linear.parameters.load).
    code = main(["stability", "--bike", name, "--json"])
    out = capsys.readouterr()
    assert code == 0
    d = json.loads(out.out)
    if name == "benchmark_gyro_free":  # range ends above 100 m/s: warned, flagged
        assert "physical speed limit" in out.err and d["beyond_physical_limit"] is True
    else:
        assert out.err == ""
    if sp.DESIGNS[name].copied:  # the searched files keep their own names
        assert d["bike"]["name"] == load(name).name
    else:
        assert d["bike"]["name"] == name and "section IV" in d["source"]
    want = CLI_RANGES[name]
    if want is None:
        assert d["stable_range"] is None
    else:
        low, high = d["stable_range"]
        assert low == pytest.approx(want[0], rel=1e-4, abs=1e-4)
        assert high is None if want[1] is None else high == pytest.approx(want[1], rel=1e-4)


def test_stability_command_takes_the_skate(capsys):
    # Fig. 3a through --bike: the per-assembly file converted to the 25 parameters.
    code = main(["stability", "--bike", "skate", "--json"])
    out = capsys.readouterr()
    assert code == 0 and out.err == ""
    low, high = json.loads(out.out)["stable_range"]
    assert low == pytest.approx(0.5154, abs=5e-5) and high is None


@pytest.mark.parametrize(
    ("name", "key", "other"),
    [("benchmark_k_psichi_zero", "e0", "e2"), ("benchmark_det_k_constant", "e2", "e0")],
)
def test_section_v_built_in_designs(name, key, other):
    """Section V: K_psichi = 0 (det K = e2 V^2) and det K constant (e2 = 0) as built-ins."""
    from whipple.design.steady import det_k_zero_speeds

    p = load(name)
    bench = pap.coefficients(pap.from_parameter_set(load("benchmark")))
    c = pap.coefficients(pap.from_parameter_set(p))
    assert abs(float(getattr(c, key))) < 1e-12 * abs(float(getattr(bench, key)))
    assert abs(float(getattr(c, other))) > 1.0
    zeros = det_k_zero_speeds(p)
    assert zeros["speeds"] == [] and not zeros["everywhere"]  # no capsize speed either way
    if name == "benchmark_k_psichi_zero":
        assert p["c"] == pytest.approx(-0.029891 / math.cos(p["lambda"]), abs=1e-6)
        assert stable_ranges(p).count == 0  # never self-stable
    else:
        assert p["IFyy"] == pytest.approx(0.046388 * p["rF"], abs=1e-6)
        assert float(stable_ranges(p).low[0]) == pytest.approx(10.7099, abs=1e-4)
