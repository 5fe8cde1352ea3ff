"""An independent reference for the exact model: sympy's KanesMethod in Moore's (2012)
conventions, built here from scratch (issue 24).

The bicycle is the one of sympy's own ``physics/mechanics/tests/test_kane3.py`` (Moore's
parametrisation: frames ``Y`` yaw, ``R`` roll, ``Frame`` pitch, ``Fork`` steer, z up; the
Meijaard et al. 2007 benchmark converted as that test does), but with numeric parameters and
the front-wheel rate (not the rear-wheel rate) as the third independent speed, a chart that
stays regular past 90 degrees of steer. Nothing of ``whipple.nonlinear`` is used to build it:
the coordinates, the constraint solve, the Kane equations and the integration are sympy's and
SciPy's. Slow (about 10 CPU s: the derivation and ``lambdify``).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from whipple.linear.parameters import load
from whipple.nonlinear import simulate

sm = pytest.importorskip("sympy")


@functools.cache
def _moore_bicycle():
    """``rhs(t, x)`` of the benchmark bicycle, x = (q1 yaw, q2 roll, q4 pitch, q5 steer,
    u2 roll rate, u5 steer rate, u6 front-wheel rate), and ``full_u(q, u_ind)``."""
    from sympy.physics.mechanics import (
        KanesMethod,
        Point,
        ReferenceFrame,
        RigidBody,
        dot,
        dynamicsymbols,
        inertia,
    )

    q1, q2, q4, q5 = dynamicsymbols("q1 q2 q4 q5")
    q1d, q2d, q4d, q5d = dynamicsymbols("q1 q2 q4 q5", 1)
    u1, u2, u3, u4, u5, u6 = dynamicsymbols("u1 u2 u3 u4 u5 u6")
    # numeric benchmark parameters (Moore's parametrisation, converted as in sympy's test_kane3)
    rR, rF, HTA, trail, wb = 0.3, 0.35, math.pi / 2 - math.pi / 10, 0.08, 1.02
    fcx, fcz, hcx, hcz = 0.3, 0.9, 0.9, 0.7
    rake = -(trail * math.sin(HTA) - rF * math.cos(HTA))
    framelength = wb * math.sin(HTA) - (rake - (rF - rR) * math.cos(HTA))
    framecg1 = (fcz - rR - (fcx / math.sin(HTA)) * math.cos(HTA)) * math.sin(HTA)
    framecg3 = fcx / math.sin(HTA) + (fcz - rR - fcx / math.sin(HTA) * math.cos(HTA)) * math.cos(
        HTA
    )
    ta, tb = hcz - rF, wb - hcx
    tc = math.sqrt(ta**2 + tb**2)
    forklength = wb * math.cos(HTA) - (rF - rR) * math.sin(HTA)
    forkcg3 = rake + tc * math.sin(math.pi / 2 - HTA - math.acos(ta / tc))
    forkcg1 = tc * math.cos((math.pi / 2 - HTA) - math.acos(ta / tc)) - forklength
    g = 9.81
    N = ReferenceFrame("N")
    Y = N.orientnew("Y", "Axis", [q1, N.z])
    R = Y.orientnew("R", "Axis", [q2, Y.x])
    Frame = R.orientnew("Frame", "Axis", [q4 + HTA, R.y])
    WR = ReferenceFrame("WR")
    TempFrame = Frame.orientnew("TempFrame", "Axis", [-HTA, Frame.y])
    Fork = Frame.orientnew("Fork", "Axis", [q5, Frame.x])
    TempFork = Fork.orientnew("TempFork", "Axis", [-HTA, Fork.y])
    WF = ReferenceFrame("WF")
    WR_cont = Point("WR_cont")
    WR_mc = WR_cont.locatenew("WR_mc", rR * R.z)
    Steer = WR_mc.locatenew("Steer", framelength * Frame.z)
    Frame_mc = WR_mc.locatenew("Frame_mc", -framecg1 * Frame.x + framecg3 * Frame.z)
    Fork_mc = Steer.locatenew("Fork_mc", -forkcg1 * Fork.x + forkcg3 * Fork.z)
    WF_mc = Steer.locatenew("WF_mc", forklength * Fork.x + rake * Fork.z)
    WF_cont = WF_mc.locatenew("WF_cont", rF * (dot(Fork.y, Y.z) * Fork.y - Y.z).normalize())
    Y.set_ang_vel(N, u1 * Y.z)
    R.set_ang_vel(Y, u2 * R.x)
    WR.set_ang_vel(Frame, u3 * Frame.y)
    Frame.set_ang_vel(R, u4 * Frame.y)
    Fork.set_ang_vel(Frame, u5 * Fork.x)
    WF.set_ang_vel(Fork, u6 * Fork.y)
    WR_cont.set_vel(N, 0)
    WR_mc.v2pt_theory(WR_cont, N, WR)
    Steer.v2pt_theory(WR_mc, N, Frame)
    Frame_mc.v2pt_theory(WR_mc, N, Frame)
    Fork_mc.v2pt_theory(Steer, N, Fork)
    WF_mc.v2pt_theory(Steer, N, Fork)
    WF_cont.v2pt_theory(WF_mc, N, WF)
    Frame_I = (inertia(TempFrame, 9.2, 11, 2.8, 0, 0, -2.4), Frame_mc)
    Fork_I = (inertia(TempFork, 0.05892, 0.06, 0.00708, 0, 0, 0.00756), Fork_mc)
    WR_I = (inertia(Frame, 0.0603, 0.12, 0.0603), WR_mc)
    WF_I = (inertia(Fork, 0.1405, 0.28, 0.1405), WF_mc)
    BL = [
        RigidBody("BodyFrame", Frame_mc, Frame, 85, Frame_I),
        RigidBody("BodyFork", Fork_mc, Fork, 4, Fork_I),
        RigidBody("BodyWR", WR_mc, WR, 2, WR_I),
        RigidBody("BodyWF", WF_mc, WF, 3, WF_I),
    ]
    FL = [
        (Frame_mc, -85 * g * Y.z),
        (Fork_mc, -4 * g * Y.z),
        (WF_mc, -3 * g * Y.z),
        (WR_mc, -2 * g * Y.z),
    ]
    kd = [q1d - u1, q2d - u2, q4d - u4, q5d - u5]
    con = [WF_cont.vel(N) & Y.x, WF_cont.vel(N) & Y.y, WF_cont.vel(N) & Y.z]
    # independent speeds roll, steer and the FRONT wheel (regular past 90 deg of steer)
    KM = KanesMethod(
        N,
        q_ind=[q1, q2, q5],
        q_dependent=[q4],
        configuration_constraints=[WF_cont.pos_from(WR_cont) & Y.z],
        u_ind=[u2, u5, u6],
        u_dependent=[u1, u3, u4],
        velocity_constraints=con,
        kd_eqs=kd,
        constraint_solver="CRAMER",
    )
    KM.kanes_equations(BL, FL)
    qs, us = [q1, q2, q4, q5], [u1, u2, u3, u4, u5, u6]
    M = sm.lambdify([qs, us], KM.mass_matrix, cse=True)
    F = sm.lambdify([qs, us], KM.forcing, cse=True)
    Ac = sm.Matrix(con).jacobian([u1, u3, u4])
    Bc = sm.Matrix(con).jacobian([u2, u5, u6])
    Acf = sm.lambdify([qs], Ac, cse=True)
    Bcf = sm.lambdify([qs], Bc, cse=True)

    def full_u(q, ui):
        ud = np.linalg.solve(Acf(q), -Bcf(q) @ ui)
        return [ud[0], ui[0], ud[1], ud[2], ui[1], ui[2]]

    def rhs(t, x):
        q, ui = x[:4], x[4:]
        u = full_u(q, ui)
        qd = [u[0], u[1], u[3], u[4]]
        ud = np.linalg.solve(M(q, u), F(q, u)).ravel()  # ordered as KM.u = [u2, u5, u6, u1, u3, u4]
        return [*qd, *ud[:3]]

    return rhs, full_u, rR


@pytest.mark.slow
@pytest.mark.parametrize("kick", [0.05, 0.5])
def test_slow_falls_agree_with_sympy_kanes_method_in_moores_conventions(kick):
    # measured: 2.106435893721372 s and 0.9210984414909278 s from sympy at 1e-12, against
    # 2.1064358937795 s and 0.9210984414911 s from whipple.nonlinear at the default 1e-10
    rhs, full_u, rR = _moore_bicycle()
    v = 1.0
    u_a = full_u(np.zeros(4), np.array([kick, 0.0, 0.0]))
    u_b = full_u(np.zeros(4), np.array([kick, 0.0, 1.0]))
    s_a, s_b = rR * (u_a[2] + u_a[3]), rR * (u_b[2] + u_b[3])  # rear contact speed (m/s)
    x0 = [0.0, 0.0, 0.0, 0.0, kick, 0.0, (v - s_a) / (s_b - s_a)]

    def fall(_t, x):
        return math.pi / 3 - abs(x[1])

    fall.terminal = True
    sol = solve_ivp(rhs, (0, 10), x0, method="DOP853", rtol=1e-12, atol=1e-12, events=fall)
    ref = float(sol.t_events[0][0])
    assert np.max(np.abs(sol.y[3])) > math.pi / 2  # the reference passes 90 degrees too
    r = simulate(load("benchmark"), v, 10.0, roll_rate=kick)
    assert r.status == "fallen"
    assert abs(r.fall_time - ref) < 1e-6
    assert np.max(np.abs(r["steer"])) == pytest.approx(np.max(np.abs(sol.y[3])), abs=1e-6)
