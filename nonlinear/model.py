"""Exact nonlinear equations of motion of the Whipple bicycle (Kane's method, numerically).

The model is that of Meijaard et al. (2007, section 2): four rigid bodies (rear wheel R,
rear frame B, front frame H, front wheel F), ideal hinges, knife-edge wheels rolling
without slip on a flat level ground; no approximation. Axes and signs are those of
:mod:`whipple.linear.conventions` (x forward, y right, z down; roll and steer positive to
the right).

Coordinates (the state's first eight entries, :data:`STATE_NAMES`)
    ``x``, ``y`` (m): rear contact point; ``yaw`` psi, ``roll`` phi, ``pitch`` theta_B
    (rad): the rear frame's orientation ``Rz(psi) Rx(phi) Ry(theta_B)`` relative to the
    reference configuration of Meijaard's Table 1 (so ``pitch`` is 0 upright with zero
    steer); ``steer`` delta (rad) about the steer axis; ``rear_wheel`` theta_R and
    ``front_wheel`` theta_F (rad), each wheel's rotation relative to its frame about its
    axle.

Speeds (the last three entries)
    ``roll_rate``, ``steer_rate`` (rad/s) and ``rear_wheel_rate`` theta_R' (rad/s,
    relative to the rear frame; negative when rolling forward). The five other rates
    (x', y', yaw', pitch', theta_F') follow from the contact constraints: the material
    points of both wheels at their contacts have zero velocity. The pitch is dependent
    through the front wheel's holonomic contact condition (:meth:`Whipple.pitch`).

Method
    The rear-contact ("lean") frame ``L = Rz(psi) Rx(phi)`` carries the rear wheel centre
    at ``-rR`` along its z axis; the bodies hang off it as a chain of hinges. Velocities
    and accelerations are propagated down the chain in closed form (angular velocity
    ``w_child = w_parent + axis q'``, ``alpha_child = alpha_parent + axis q'' + w_parent x
    axis q'``; points ``a = a_O + alpha x r + w x (w x r)``), the constraint equations and
    their time derivatives are solved by Cramer's rule, and Kane's equations
    ``sum_b m V_r.(g e_z - a) - W_r.(I alpha + w x I w) + T_r = 0`` are projected on the
    three independent speeds and solved by Cramer's rule. Every step is exact in real
    arithmetic (no finite differences, no iteration), uses only ``+ - * /``, ``sin``,
    ``cos`` and ``sqrt``, and therefore works unchanged on

    * Python floats (the fast path, :mod:`math`),
    * complex numbers (:mod:`cmath`; for complex-step linearisation),
    * NumPy arrays of any shape (many states at once, vectorised).
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from whipple.errors import InputError
from whipple.linear.parameters import ParameterSet, validate

__all__ = [
    "STATE_NAMES",
    "STATE_UNITS",
    "COORDINATE_NAMES",
    "SPEED_NAMES",
    "CHARTS",
    "CHART_NAMES",
    "ConstraintError",
    "Whipple",
]

#: Coordinates of the configuration, in state order.
COORDINATE_NAMES: tuple[str, ...] = (
    "x", "y", "yaw", "roll", "pitch", "steer", "rear_wheel", "front_wheel",
)  # fmt: skip
#: Independent speeds, in state order.
SPEED_NAMES: tuple[str, ...] = ("roll_rate", "steer_rate", "rear_wheel_rate")
#: The eleven entries of a state vector.
STATE_NAMES: tuple[str, ...] = (*COORDINATE_NAMES, *SPEED_NAMES)
#: Units of the state entries.
STATE_UNITS: tuple[str, ...] = ("m", "m", *("rad",) * 6, *("rad/s",) * 3)

# Indices of the coordinates in a state vector
X, Y, YAW, ROLL, PITCH, STEER, THR, THF = range(8)

#: Charts of the speeds: roll' and steer' are always independent speeds; the third is the
#: rate of the coordinate named here (by index). ``THR`` (theta_R', the state's
#: ``rear_wheel_rate``) is the standard chart of :data:`STATE_NAMES`; the others cover the
#: configurations where it cannot be an independent speed (see :meth:`Whipple.conditioning`).
#: (The pitch rate is never free: the pitch is held by the front wheel's height.)
CHARTS: tuple[int, ...] = (THR, THF, YAW)
CHART_NAMES: dict[int, str] = {THR: "rear_wheel_rate", THF: "front_wheel_rate", YAW: "yaw_rate"}
# dependent and independent rate indices of each chart
_CHART_RATES: dict[int, tuple[tuple[int, ...], tuple[int, ...]]] = {
    c: (tuple(i for i in (YAW, PITCH, THR, THF) if i != c), (ROLL, STEER, c)) for c in CHARTS
}


class ConstraintError(InputError):
    """The front wheel cannot touch the ground in the requested configuration."""


Vec = tuple[Any, Any, Any]


def _ns(*values: Any):
    """The math namespace that handles the inputs: numpy for arrays, cmath for complex."""
    if all(type(v) is float for v in values):  # the common case, decided quickly
        return math
    for v in values:
        if isinstance(v, np.ndarray):
            return np
    for v in values:
        if isinstance(v, complex | np.complexfloating):
            return cmath
    for v in values:  # a traced value (code generation, :mod:`.fast`) brings its own
        ns = getattr(type(v), "namespace", None)
        if ns is not None:
            return ns
    return math


def _cross(a: Vec, b: Vec) -> Vec:
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def _dot(a: Vec, b: Vec) -> Any:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _add(a: Vec, b: Vec) -> Vec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _sub(a: Vec, b: Vec) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _mul(k: Any, a: Vec) -> Vec:
    return (k * a[0], k * a[1], k * a[2])


def _axpy(k: Any, a: Vec, b: Vec) -> Vec:
    """``k a + b``."""
    return (k * a[0] + b[0], k * a[1] + b[1], k * a[2] + b[2])


def _comb(k1: Any, a: Vec, k2: Any, b: Vec) -> Vec:
    """``k1 a + k2 b``."""
    return (k1 * a[0] + k2 * b[0], k1 * a[1] + k2 * b[1], k1 * a[2] + k2 * b[2])


def _apply(t: tuple, w: Vec) -> Vec:
    """Symmetric tensor ``(xx, xy, xz, yy, yz, zz)`` times a vector."""
    return (
        t[0] * w[0] + t[1] * w[1] + t[2] * w[2],
        t[1] * w[0] + t[3] * w[1] + t[4] * w[2],
        t[2] * w[0] + t[4] * w[1] + t[5] * w[2],
    )


def _point_acc(a_o: Vec, alpha: Vec, w: Vec, r: Vec) -> Vec:
    """``a_o + alpha x r + w x (w x r)``."""
    return _add(_add(a_o, _cross(alpha, r)), _cross(w, _cross(w, r)))


@dataclass(frozen=True)
class _Geometry:
    """Configuration-dependent vectors (world axes, relative to the rear contact)."""

    lx: Vec
    ly: Vec
    lz: Vec
    bx: Vec
    by: Vec
    bz: Vec
    s: Vec
    hx: Vec
    hy: Vec
    hz: Vec
    rc: Vec  # rear wheel centre
    pb: Vec  # rear-frame mass centre
    pa: Vec  # point of the steer axis (on the ground in the reference configuration)
    ph: Vec  # front-frame mass centre
    pf: Vec  # front wheel centre
    d: Vec  # unit vector from the front wheel centre to its contact point
    sn: Any  # horizontal length of the front axle direction
    pc: Vec  # front contact point
    cpsi: Any
    spsi: Any


@dataclass(frozen=True)
class _Kin:
    """Velocities of the mass centres and angular velocities of R, B, H, F."""

    vr: Vec
    vb: Vec
    vh: Vec
    vf: Vec
    wr: Vec
    wb: Vec
    wh: Vec
    wf: Vec


class Whipple:
    """The exact nonlinear Whipple bicycle of one parameter set.

    Parameters
    ----------
    p : ParameterSet or mapping of str to float
        The 26 parameters of Meijaard et al. (2007), Table 1 (SI units, Meijaard axes); a
        mapping is validated by :func:`whipple.linear.parameters.validate`.

    Raises
    ------
    ParameterError
        An invalid mapping (the message names the parameter).

    Notes
    -----
    A state ``y`` is a sequence of 11 numbers (or arrays of one shape), ordered as
    :data:`STATE_NAMES`. All methods accept floats, complex numbers or NumPy arrays.
    """

    def __init__(self, p: ParameterSet | Mapping[str, float]) -> None:
        if isinstance(p, ParameterSet):
            from whipple.linear.limits import check_simulable

            check_simulable(p)  # a massless body (linear only): one line naming it
        v = p.values if isinstance(p, ParameterSet) else validate(p)
        self.parameters: dict[str, float] = {k: float(x) for k, x in v.items()}
        q = self.parameters
        lam = q["lambda"]
        self.sl, self.cl = math.sin(lam), math.cos(lam)
        self.rR, self.rF, self.g = q["rR"], q["rF"], q["g"]
        self.w, self.c = q["w"], q["c"]
        self.mR, self.mB, self.mH, self.mF = q["mR"], q["mB"], q["mH"], q["mF"]
        # Body-fixed offsets (body axes = reference axes)
        self.b_cm = (q["xB"], q["zB"] + self.rR)  # from the rear wheel centre, x and z
        self.b_axis = (self.w + self.c, self.rR)  # steer-axis point from the wheel centre
        self.h_cm = (q["xH"] - self.w - self.c, q["zH"])  # from the steer-axis point
        self.h_fc = (-self.c, -self.rF)  # front wheel centre from the steer-axis point
        self.IB = (q["IBxx"], q["IByy"], q["IBzz"], q["IBxz"])
        self.IH = (q["IHxx"], q["IHyy"], q["IHzz"], q["IHxz"])
        self.IR = (q["IRxx"], q["IRyy"])
        self.IF = (q["IFxx"], q["IFyy"])

    # ------------------------------------------------------------------ geometry
    def _geometry(self, yaw: Any, roll: Any, pitch: Any, steer: Any, ns: Any) -> _Geometry:
        cps, sps = ns.cos(yaw), ns.sin(yaw)
        cph, sph = ns.cos(roll), ns.sin(roll)
        cth, sth = ns.cos(pitch), ns.sin(pitch)
        cde, sde = ns.cos(steer), ns.sin(steer)
        zero = 0.0 * cps
        lx = (cps, sps, zero)
        ly = (-sps * cph, cps * cph, sph)
        lz = (sps * sph, -cps * sph, cph)
        bx = _comb(cth, lx, -sth, lz)
        by = ly
        bz = _comb(sth, lx, cth, lz)
        sl, cl = self.sl, self.cl
        s = _comb(sl, bx, cl, bz)
        one_c = 1.0 - cde
        hx = _axpy(one_c * sl, s, _comb(cde, bx, sde * cl, by))
        hy = _comb(cde, by, sde, _comb(sl, bz, -cl, bx))
        hz = _axpy(one_c * cl, s, _comb(cde, bz, -sde * sl, by))
        rc = _mul(-self.rR, lz)
        pb = _axpy(self.b_cm[0], bx, _axpy(self.b_cm[1], bz, rc))
        pa = _axpy(self.b_axis[0], bx, _axpy(self.b_axis[1], bz, rc))
        ph = _axpy(self.h_cm[0], hx, _axpy(self.h_cm[1], hz, pa))
        pf = _axpy(self.h_fc[0], hx, _axpy(self.h_fc[1], hz, pa))
        ax, ay, az = hy
        sn = ns.sqrt(ax * ax + ay * ay)
        d = (-az * ax / sn, -az * ay / sn, sn)
        pc = _axpy(self.rF, d, pf)
        return _Geometry(lx, ly, lz, bx, by, bz, s, hx, hy, hz, rc, pb, pa, ph, pf, d, sn, pc,
                         cps, sps)  # fmt: skip

    def _velocities(self, g: _Geometry, qd: tuple) -> _Kin:
        """Velocities for coordinate rates ``qd`` (8 entries); linear in ``qd``."""
        xd, yd, psd, phd, thd, ded, trd, tfd = qd
        wl = (phd * g.lx[0], phd * g.lx[1], psd + 0.0 * phd)
        v0 = (xd, yd, 0.0 * xd)
        vr = _add(v0, _cross(wl, g.rc))
        wb = _axpy(thd, g.ly, wl)
        vb = _add(vr, _cross(wb, _sub(g.pb, g.rc)))
        va = _add(vr, _cross(wb, _sub(g.pa, g.rc)))
        wh = _axpy(ded, g.s, wb)
        vh = _add(va, _cross(wh, _sub(g.ph, g.pa)))
        vf = _add(va, _cross(wh, _sub(g.pf, g.pa)))
        wr = _axpy(trd, g.ly, wb)
        wf = _axpy(tfd, g.hy, wh)
        return _Kin(vr, vb, vh, vf, wr, wb, wh, wf)

    def _bias(self, g: _Geometry, qd: tuple, k: _Kin) -> tuple[_Kin, Vec]:
        """Accelerations at zero coordinate accelerations, and the front-contact bias."""
        _, _, psd, phd, thd, ded, trd, tfd = qd
        wl = (phd * g.lx[0], phd * g.lx[1], psd + 0.0 * phd)
        pp = psd * phd
        al = (-pp * g.spsi, pp * g.cpsi, 0.0 * pp)
        ar = _point_acc((0.0, 0.0, 0.0), al, wl, g.rc)
        ab = _axpy(thd, _cross(wl, g.ly), al)
        wb = k.wb
        a_b = _point_acc(ar, ab, wb, _sub(g.pb, g.rc))
        a_a = _point_acc(ar, ab, wb, _sub(g.pa, g.rc))
        ah = _axpy(ded, _cross(wb, g.s), ab)
        wh = k.wh
        a_h = _point_acc(a_a, ah, wh, _sub(g.ph, g.pa))
        a_f = _point_acc(a_a, ah, wh, _sub(g.pf, g.pa))
        arw = _axpy(trd, _cross(wb, g.ly), ab)
        adot = _cross(wh, g.hy)
        af = _axpy(tfd, adot, ah)
        # time derivative of d = (-az ax / sn, -az ay / sn, sn)
        ax, ay, az = g.hy
        sn = g.sn
        snd = (ax * adot[0] + ay * adot[1]) / sn
        q = snd / sn
        dd = (
            -(adot[2] * ax + az * adot[0]) / sn - g.d[0] * q,
            -(adot[2] * ay + az * adot[1]) / sn - g.d[1] * q,
            snd,
        )
        rd = _mul(self.rF, g.d)
        bias_c = _add(_add(a_f, _cross(af, rd)), _cross(k.wf, _mul(self.rF, dd)))
        return _Kin(ar, a_b, a_h, a_f, arw, ab, ah, af), bias_c

    def _columns(self, g: _Geometry, chart: int = THR):
        """Front-contact material velocity per coordinate rate, with x', y' eliminated.

        Returns the columns of the chart's dependent rates (those of ``(yaw', pitch',
        theta_R', theta_F')`` other than the chart's third independent speed, in that
        order) and of its independent ones (roll', steer', the chart's speed), each a
        3-vector. The default chart ``THR`` gives yaw', pitch', theta_F' and roll',
        steer', theta_R'.
        """
        rlx = _mul(self.rR, g.lx)
        cols = {
            YAW: (-g.pc[1], g.pc[0], 0.0 * g.pc[0]),  # e_z x pc
            ROLL: _cross(g.lx, g.pc),
            PITCH: _sub(_cross(g.ly, _sub(g.pc, g.rc)), rlx),
            STEER: _cross(g.s, _sub(g.pc, g.pa)),
            THR: _mul(-1.0, rlx),
            THF: _cross(g.hy, _mul(self.rF, g.d)),
        }
        dep, ind = _CHART_RATES[chart]
        return tuple(cols[i] for i in dep), tuple(cols[i] for i in ind)

    @staticmethod
    def _cramer(cols):
        """Rows of the inverse of the 3x3 matrix with the given columns."""
        a, b, c = cols
        bc, ca, ab = _cross(b, c), _cross(c, a), _cross(a, b)
        det = _dot(a, bc)
        inv = 1.0 / det
        return _mul(inv, bc), _mul(inv, ca), _mul(inv, ab), det

    def _rates(self, g: _Geometry, inv, indep: tuple, cols_i, chart: int = THR) -> tuple:
        """Full coordinate rates (8) from the chart's independent speeds."""
        phd, ded, trd = indep
        rhs = _mul(-1.0, _add(_add(_mul(phd, cols_i[0]), _mul(ded, cols_i[1])),
                              _mul(trd, cols_i[2])))  # fmt: skip
        r: list[Any] = [None] * 8
        dep, ind = _CHART_RATES[chart]
        for i, row in zip(dep, inv[:3], strict=True):
            r[i] = _dot(row, rhs)
        for i, v in zip(ind, indep, strict=True):
            r[i] = v
        k = -self.rR * (r[PITCH] + r[THR])
        r[X], r[Y] = k * g.cpsi, k * g.spsi
        return tuple(r)

    # ------------------------------------------------------------------ inertia
    @staticmethod
    def _frame_inertia(ii, ax: Vec, ay: Vec, az: Vec, w: Vec) -> Vec:
        ixx, iyy, izz, ixz = ii
        w1, w2, w3 = _dot(ax, w), _dot(ay, w), _dot(az, w)
        c1, c2, c3 = ixx * w1 + ixz * w3, iyy * w2, ixz * w1 + izz * w3
        return _add(_add(_mul(c1, ax), _mul(c2, ay)), _mul(c3, az))

    @staticmethod
    def _wheel_inertia(ii, axle: Vec, w: Vec) -> Vec:
        ixx, iyy = ii
        return _axpy((iyy - ixx) * _dot(axle, w), axle, _mul(ixx, w))

    def _tensors(self, g: _Geometry) -> tuple:
        """World inertia tensors of R, B, H, F: ``(xx, xy, xz, yy, yz, zz)`` (kg m^2)."""

        def frame(ii, ax: Vec, ay: Vec, az: Vec) -> tuple:
            ixx, iyy, izz, ixz = ii

            def e(p: int, q: int) -> Any:
                return (ixx * ax[p] * ax[q] + iyy * ay[p] * ay[q] + izz * az[p] * az[q]
                        + ixz * (ax[p] * az[q] + az[p] * ax[q]))  # fmt: skip

            return (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2))

        def wheel(ii, a: Vec) -> tuple:
            ixx, iyy = ii
            k = iyy - ixx
            return (ixx + k * a[0] * a[0], k * a[0] * a[1], k * a[0] * a[2],
                    ixx + k * a[1] * a[1], k * a[1] * a[2], ixx + k * a[2] * a[2])  # fmt: skip

        return (
            wheel(self.IR, g.ly),
            frame(self.IB, g.bx, g.by, g.bz),
            frame(self.IH, g.hx, g.hy, g.hz),
            wheel(self.IF, g.hy),
        )

    def _inertia(self, g: _Geometry, k: _Kin) -> tuple[Vec, Vec, Vec, Vec]:
        """``I w`` of R, B, H, F for the angular velocities of ``k``."""
        return (
            self._wheel_inertia(self.IR, g.ly, k.wr),
            self._frame_inertia(self.IB, g.bx, g.by, g.bz, k.wb),
            self._frame_inertia(self.IH, g.hx, g.hy, g.hz, k.wh),
            self._wheel_inertia(self.IF, g.hy, k.wf),
        )

    # ------------------------------------------------------------------ public API
    def holonomic(self, roll: Any, pitch: Any, steer: Any) -> Any:
        """Holonomic contact condition of the front wheel (m).

        Parameters
        ----------
        roll, pitch, steer : float, complex or ndarray
            Rear-frame roll, pitch and steer (rad).

        Returns
        -------
        float, complex or ndarray
            ``z`` of the front wheel's lowest point (m, z down): zero when the front
            wheel touches the ground, positive when it would penetrate it.
        """
        ns = _ns(roll, pitch, steer)
        g = self._geometry(0.0 * roll, roll, pitch, steer, ns)
        return g.pc[2]

    def pitch(self, roll: Any, steer: Any, guess: Any = None, tol: float = 1e-15) -> Any:
        """Rear-frame pitch that puts the front wheel on the ground (Newton's method).

        Parameters
        ----------
        roll, steer : float, complex or ndarray
            Roll and steer (rad).
        guess : float or ndarray, optional
            Starting pitch (rad); 0 (the reference configuration) by default.
        tol : float
            Convergence threshold on the holonomic residual (m) and the step (rad).

        Returns
        -------
        float, complex or ndarray
            Pitch theta_B (rad), solved to rounding.

        Raises
        ------
        ConstraintError
            No pitch puts the front wheel on the ground (for arrays: Newton's method from
            ``guess`` did not converge for every element).
        """
        ns = _ns(roll, steer, guess)
        th = 0.0 * roll + 0.0 * steer if guess is None else guess + 0.0 * roll
        for _ in range(60):
            g = self._geometry(0.0 * roll, roll, th, steer, ns)
            slope = _cross(g.ly, _sub(g.pc, g.rc))[2]
            step = g.pc[2] / slope
            th = th - step
            big = np.max(np.abs(step)) if ns is np else abs(step)
            if not big == big or big > 10.0:  # nan or runaway
                break
            if big < tol:
                return th
        if ns is math and guess is None:
            # Newton from the reference pitch failed: look for the root nearest to it
            root = self._pitch_scan(float(roll), float(steer))
            if root is not None:
                return self.pitch(roll, steer, guess=root, tol=tol)
        raise ConstraintError(
            f"state: the front wheel cannot touch the ground at roll {_fmt(roll)} rad, "
            f"steer {_fmt(steer)} rad (no rear-frame pitch satisfies the front contact)"
        )

    def _pitch_scan(self, roll: float, steer: float) -> float | None:
        """Pitch (rad) near the root of the contact condition closest to 0, or None."""
        th = np.linspace(-math.pi, math.pi, 1441)
        one = np.ones_like(th)
        h = np.asarray(self._geometry(0.0 * th, roll * one, th, steer * one, np).pc[2])
        change = np.nonzero(np.sign(h[:-1]) * np.sign(h[1:]) <= 0)[0]
        if change.size == 0:
            return None
        i = change[np.argmin(np.abs(th[change]))]
        a, b, ha = th[i], th[i + 1], h[i]
        for _ in range(60):  # bisection to a safe Newton start
            m = 0.5 * (a + b)
            hm = self._geometry(0.0, roll, m, steer, math).pc[2]
            if (hm > 0) == (ha > 0):
                a, ha = m, hm
            else:
                b = m
        return 0.5 * (a + b)

    def rates(self, y: Any, chart: int = THR) -> tuple:
        """All eight coordinate rates of a state (x', y' in m/s; the others rad/s).

        ``chart`` names the state's third speed ``y[10]`` (:data:`CHARTS`; by default
        theta_R', as :data:`STATE_NAMES`).

        Parameters
        ----------
        y : sequence of 11 floats, complex numbers or ndarrays
            State, ordered as :data:`STATE_NAMES` (m, rad, m/s, rad/s).
        chart : int
            The chart of ``y``: which coordinate's rate ``y[10]`` is (:data:`CHARTS`;
            default theta_R', as :data:`STATE_NAMES`), in rad/s.
        """
        ns = _ns(*y)
        g = self._geometry(y[YAW], y[ROLL], y[PITCH], y[STEER], ns)
        cols_d, cols_i = self._columns(g, chart)
        inv = self._cramer(cols_d)
        return self._rates(g, inv, (y[8], y[9], y[10]), cols_i, chart)

    def to_chart(self, y: Any, chart: int, from_chart: int = THR) -> list:
        """The same state with the third speed of another chart (:data:`CHARTS`).

        Parameters
        ----------
        y : sequence of 11 floats, complex numbers or ndarrays
            State in chart ``from_chart``, ordered as :data:`STATE_NAMES` (m, rad, m/s, rad/s).
        chart : int
            The chart wanted (:data:`CHARTS`).
        from_chart : int
            The chart of ``y`` (default theta_R').

        Returns
        -------
        list
            11 entries: ``y[:10]`` and the rate of coordinate ``chart`` (rad/s).
        """
        if chart == from_chart:
            return list(y)
        return [*y[:10], self.rates(y, from_chart)[chart]]

    def _solve(self, y: Any, lean_torque: Any = 0.0, steer_torque: Any = 0.0, chart: int = THR):
        """Coordinate rates, coordinate accelerations and the intermediate results."""
        ns = _ns(*y, lean_torque, steer_torque)
        g = self._geometry(y[YAW], y[ROLL], y[PITCH], y[STEER], ns)
        cols_d, cols_i = self._columns(g, chart)
        inv = self._cramer(cols_d)
        # Partial velocities: coordinate rates for each unit independent speed
        z = 0.0 * y[ROLL]
        one = z + 1.0
        basis = ((one, z, z), (z, one, z), (z, z, one))
        n = [self._rates(g, inv, b, cols_i, chart) for b in basis]
        parts = [self._velocities(g, nr) for nr in n]
        u = (y[8], y[9], y[10])
        qd = tuple(u[0] * n[0][i] + u[1] * n[1][i] + u[2] * n[2][i] for i in range(8))
        kin = self._velocities(g, qd)
        bias, bias_c = self._bias(g, qd, kin)
        # Dependent accelerations at zero independent accelerations: rear rolling
        # (x'' + rR (th'' + thR'') cos psi - rR (th' + thR') sin psi psi' = 0, same for y)
        # and the front contact.
        k = self.rR * (qd[PITCH] + qd[THR]) * qd[YAW]
        ex, ey = k * g.spsi, -k * g.cpsi
        rhs = (-(bias_c[0] + ex), -(bias_c[1] + ey), -bias_c[2])
        acc: list[Any] = [z] * 8
        dep = _CHART_RATES[chart][0]
        for i, row in zip(dep, inv[:3], strict=True):
            acc[i] = _dot(row, rhs)
        kk = -self.rR * (acc[PITCH] + acc[THR] if THR in dep else acc[PITCH])
        c_acc = (kk * g.cpsi + ex, kk * g.spsi + ey, *acc[2:])
        jc = self._velocities(g, c_acc)
        masses = (self.mR, self.mB, self.mH, self.mF)
        tens = self._tensors(g)
        # per body: mass-centre acceleration and angular acceleration at zero u'
        a_rem = (_add(jc.vr, bias.vr), _add(jc.vb, bias.vb), _add(jc.vh, bias.vh),
                 _add(jc.vf, bias.vf))  # fmt: skip
        al_rem = (_add(jc.wr, bias.wr), _add(jc.wb, bias.wb), _add(jc.wh, bias.wh),
                  _add(jc.wf, bias.wf))  # fmt: skip
        om = (kin.wr, kin.wb, kin.wh, kin.wf)
        pv = [(p.vr, p.vb, p.vh, p.vf) for p in parts]  # pv[r][body]
        pw = [(p.wr, p.wb, p.wh, p.wf) for p in parts]
        gz = self.g
        f = [0.0, 0.0, 0.0]
        m = [[0.0] * 3 for _ in range(3)]
        for i in range(4):
            t = tens[i]
            mi = masses[i]
            w = om[i]
            iw = _apply(t, w)
            ial = _apply(t, al_rem[i])
            mom = _add(ial, _cross(w, iw))  # I alpha + w x I w
            lin = (-mi * a_rem[i][0], -mi * a_rem[i][1], mi * (gz - a_rem[i][2]))
            v0, v1, v2 = pv[0][i], pv[1][i], pv[2][i]
            w0, w1, w2 = pw[0][i], pw[1][i], pw[2][i]
            f[0] = f[0] + _dot(v0, lin) - _dot(w0, mom)
            f[1] = f[1] + _dot(v1, lin) - _dot(w1, mom)
            f[2] = f[2] + _dot(v2, lin) - _dot(w2, mom)
            i0, i1, i2 = _apply(t, w0), _apply(t, w1), _apply(t, w2)
            m[0][0] = m[0][0] + mi * _dot(v0, v0) + _dot(w0, i0)
            m[0][1] = m[0][1] + mi * _dot(v0, v1) + _dot(w0, i1)
            m[0][2] = m[0][2] + mi * _dot(v0, v2) + _dot(w0, i2)
            m[1][1] = m[1][1] + mi * _dot(v1, v1) + _dot(w1, i1)
            m[1][2] = m[1][2] + mi * _dot(v1, v2) + _dot(w1, i2)
            m[2][2] = m[2][2] + mi * _dot(v2, v2) + _dot(w2, i2)
        m[1][0], m[2][0], m[2][1] = m[0][1], m[0][2], m[1][2]
        f[0] = f[0] + lean_torque
        f[1] = f[1] + steer_torque
        cols = ((m[0][0], m[1][0], m[2][0]), (m[0][1], m[1][1], m[2][1]),
                (m[0][2], m[1][2], m[2][2]))  # fmt: skip
        minv = self._cramer(cols)
        fv = (f[0], f[1], f[2])
        ud = (_dot(minv[0], fv), _dot(minv[1], fv), _dot(minv[2], fv))
        qdd = tuple(
            ud[0] * n[0][i] + ud[1] * n[1][i] + ud[2] * n[2][i] + c_acc[i] for i in range(8)
        )
        return qd, ud, qdd, g, kin, bias

    def derivative(
        self, y: Any, lean_torque: Any = 0.0, steer_torque: Any = 0.0, chart: int = THR
    ) -> tuple:
        """Time derivative of a state.

        Parameters
        ----------
        y : sequence of 11 floats, complex numbers or ndarrays
            State, ordered as :data:`STATE_NAMES`.
        lean_torque : float, complex or ndarray
            Torque ``T_phi`` (N m) from the ground on the rear frame about the roll axis
            (the rear frame's heading), positive tipping right.
        steer_torque : float, complex or ndarray
            Torque ``T_delta`` (N m) from the rear frame on the front frame about the steer
            axis, positive steering right (the reaction acts on the rear frame).
        chart : int
            The chart of the state's third speed (:data:`CHARTS`); theta_R' by default.

        Returns
        -------
        tuple of 11
            ``(x', y', yaw', roll', pitch', steer', theta_R', theta_F', roll'', steer'',
            u3'')`` (m/s, rad/s, rad/s^2), ``u3`` the chart's third coordinate (theta_R).
        """
        qd, ud, _, _, _, _ = self._solve(y, lean_torque, steer_torque, chart)
        return (*qd, *ud)

    def accelerations(
        self, y: Any, lean_torque: Any = 0.0, steer_torque: Any = 0.0, chart: int = THR
    ):
        """Coordinate rates and accelerations of all eight coordinates.

        Parameters
        ----------
        y : sequence of 11 floats, complex numbers or ndarrays
            State, ordered as :data:`STATE_NAMES` (m, rad, m/s, rad/s).
        lean_torque, steer_torque : float, complex or ndarray
            Torques ``T_phi`` and ``T_delta`` (N m), as in :meth:`derivative`.
        chart : int
            The chart of ``y``: which coordinate's rate ``y[10]`` is (:data:`CHARTS`;
            default theta_R', as :data:`STATE_NAMES`), in rad/s.

        Returns
        -------
        qd, qdd : tuple of 8
            Rates and accelerations of :data:`COORDINATE_NAMES` (m/s, rad/s; m/s^2,
            rad/s^2), the dependent ones from the differentiated constraints.
        """
        qd, _, qdd, _, _, _ = self._solve(y, lean_torque, steer_torque, chart)
        return qd, qdd

    def body_accelerations(
        self, y: Any, lean_torque: Any = 0.0, steer_torque: Any = 0.0
    ) -> dict[str, Vec]:
        """Accelerations (m/s^2) of the four mass centres (world axes).

        Parameters
        ----------
        y : sequence of 11 floats, complex numbers or ndarrays
            State, ordered as :data:`STATE_NAMES` (m, rad, m/s, rad/s).
        lean_torque, steer_torque : float, complex or ndarray
            Torques ``T_phi`` and ``T_delta`` (N m), as in :meth:`derivative`.

        Returns
        -------
        dict of str to 3-tuple
            ``rear_centre`` (rear wheel), ``rear_frame``, ``front_frame``,
            ``front_centre`` (front wheel).
        """
        _, _, qdd, g, _, bias = self._solve(y, lean_torque, steer_torque)
        lin = self._velocities(g, qdd)
        return {
            "rear_centre": _add(lin.vr, bias.vr),
            "rear_frame": _add(lin.vb, bias.vb),
            "front_frame": _add(lin.vh, bias.vh),
            "front_centre": _add(lin.vf, bias.vf),
        }

    def points(self, y: Any) -> dict[str, Vec]:
        """World positions (m) of the mass centres, wheel centres and contact points.

        Parameters
        ----------
        y : sequence of 11 floats, complex numbers or ndarrays
            State, ordered as :data:`STATE_NAMES` (m, rad, m/s, rad/s).

        Returns
        -------
        dict of str to 3-tuple
            ``rear_contact``, ``rear_centre`` (= rear wheel mass centre), ``rear_frame``
            (mass centre of B), ``steer_axis`` (a point of the steer axis), ``front_frame``
            (mass centre of H), ``front_centre``, ``front_contact``.
        """
        ns = _ns(*y[:6])
        g = self._geometry(y[YAW], y[ROLL], y[PITCH], y[STEER], ns)
        o = (y[X], y[Y], 0.0 * y[X])
        return {
            "rear_contact": o,
            "rear_centre": _add(o, g.rc),
            "rear_frame": _add(o, g.pb),
            "steer_axis": _add(o, g.pa),
            "front_frame": _add(o, g.ph),
            "front_centre": _add(o, g.pf),
            "front_contact": _add(o, g.pc),
        }

    def energy(self, y: Any, chart: int = THR) -> Any:
        """Total mechanical energy (J): kinetic plus gravitational, zero at ground level.

        Parameters
        ----------
        y : sequence of 11 floats, complex numbers or ndarrays
            State, ordered as :data:`STATE_NAMES` (m, rad, m/s, rad/s).
        chart : int
            The chart of ``y``: which coordinate's rate ``y[10]`` is (:data:`CHARTS`;
            default theta_R', as :data:`STATE_NAMES`), in rad/s.
        """
        ns = _ns(*y)
        g = self._geometry(y[YAW], y[ROLL], y[PITCH], y[STEER], ns)
        kin = self._velocities(g, self.rates(y, chart))
        iw = self._inertia(g, kin)
        masses = (self.mR, self.mB, self.mH, self.mF)
        vel = (kin.vr, kin.vb, kin.vh, kin.vf)
        om = (kin.wr, kin.wb, kin.wh, kin.wf)
        heights = (g.rc[2], g.pb[2], g.ph[2], g.pf[2])
        e = 0.0
        for i in range(4):
            e = e + 0.5 * (masses[i] * _dot(vel[i], vel[i]) + _dot(om[i], iw[i]))
            e = e - masses[i] * self.g * heights[i]
        return e

    def front_contact_velocity(self, y: Any, chart: int = THR) -> Vec:
        """Velocity (m/s) of the front wheel's material point at the contact: zero.

        Parameters
        ----------
        y : sequence of 11 floats, complex numbers or ndarrays
            State, ordered as :data:`STATE_NAMES` (m, rad, m/s, rad/s).
        chart : int
            The chart of ``y``: which coordinate's rate ``y[10]`` is (:data:`CHARTS`;
            default theta_R', as :data:`STATE_NAMES`), in rad/s.
        """
        ns = _ns(*y)
        g = self._geometry(y[YAW], y[ROLL], y[PITCH], y[STEER], ns)
        kin = self._velocities(g, self.rates(y, chart))
        return _add(kin.vf, _cross(kin.wf, _mul(self.rF, g.d)))

    def initial_state(
        self,
        roll: float = 0.0,
        steer: float = 0.0,
        roll_rate: float = 0.0,
        steer_rate: float = 0.0,
        speed: float = 0.0,
        *,
        x: float = 0.0,
        y: float = 0.0,
        yaw: float = 0.0,
    ) -> np.ndarray:
        """Constraint-consistent state from roll, steer, their rates and the speed.

        Parameters
        ----------
        roll, steer : float
            Roll phi and steer delta (rad).
        roll_rate, steer_rate : float
            Their rates (rad/s).
        speed : float
            Forward speed of the rear contact point (m/s), ``-rR (theta_B' + theta_R')``.
        x, y, yaw : float
            Rear contact position (m) and heading (rad).

        Returns
        -------
        ndarray, shape (11,)
            The state, pitch solved to rounding and the rear-wheel rate chosen so that
            the rear contact moves forward at ``speed``.

        Raises
        ------
        ConstraintError
            The front wheel cannot touch the ground at this roll and steer.
        ValueError
            A non-finite input.
        """
        vals = {"roll": roll, "steer": steer, "roll_rate": roll_rate,
                "steer_rate": steer_rate, "speed": speed, "x": x, "y": y, "yaw": yaw}  # fmt: skip
        for name, v in vals.items():
            if not math.isfinite(float(v)):
                raise InputError(f"{name}: must be finite, got {v!r}")
        th = float(self.pitch(float(roll), float(steer)))
        base = [x, y, yaw, roll, th, steer, 0.0, 0.0, roll_rate, steer_rate, 0.0]
        base = [float(b) for b in base]
        # the speed is linear in theta_R' (pitch' is too): solve with two evaluations
        s0 = self._speed(base)
        base1 = base.copy()
        base1[10] = 1.0
        s1 = self._speed(base1) - s0
        base[10] = (speed - s0) / s1
        return np.array(base)

    def conditioning(self, y: Any, chart: int = THR) -> Any:
        """How far a chart's contact constraints are from singular, in [0, 1].

        The dependent rates (for the default chart yaw', pitch', theta_F') solve a 3x3
        system whose columns are the front contact point's velocity per unit rate; this
        returns ``|det| / (|a| |b| |c|)`` of its columns ``a, b, c``: 1 for orthogonal
        columns, 0 where the chart's rates are undetermined. The default chart is singular
        where the front wheel is turned across the rear frame (steer near +-90 degrees,
        the front contact on the rear wheel's line: theta_R' is then not free, and the
        yaw rate of a given theta_R' grows without bound); another chart
        (:data:`CHARTS`) is regular there (:func:`whipple.nonlinear.rollout.simulate`
        changes chart as it goes).

        Parameters
        ----------
        y : sequence of 11 floats, complex numbers or ndarrays
            State, ordered as :data:`STATE_NAMES` (m, rad, m/s, rad/s).
        chart : int
            The chart whose dependent rates are judged (:data:`CHARTS`).
        """
        ns = _ns(*y[:6])
        g = self._geometry(y[YAW], y[ROLL], y[PITCH], y[STEER], ns)
        a, b, c = self._columns(g, chart)[0]
        det = _dot(a, _cross(b, c))
        norm = ns.sqrt(_dot(a, a) * _dot(b, b) * _dot(c, c))
        return abs(det) / norm if ns is not np else np.abs(det) / norm

    def front_axle_tilt(self, y: Any) -> Any:
        """Horizontal length of the front axle's unit vector: 0 where the front wheel is flat.

        Where it vanishes (the front wheel lying on the ground, its plane horizontal) the
        knife-edge contact point is undefined: the one genuine singularity of the model
        inside ``|roll| < pi/2`` (:func:`whipple.nonlinear.rollout.simulate` stops there).

        Parameters
        ----------
        y : sequence of 11 floats, complex numbers or ndarrays
            State, ordered as :data:`STATE_NAMES` (m, rad, m/s, rad/s).
        """
        ns = _ns(*y[:6])
        return self._geometry(y[YAW], y[ROLL], y[PITCH], y[STEER], ns).sn

    def _speed(self, y: Any) -> Any:
        qd = self.rates(y)
        return -self.rR * (qd[PITCH] + qd[THR])

    def speed(self, y: Any) -> Any:
        """Forward speed (m/s) of the rear contact point, ``-rR (theta_B' + theta_R')``.

        Parameters
        ----------
        y : sequence of 11 floats, complex numbers or ndarrays
            State, ordered as :data:`STATE_NAMES` (m, rad, m/s, rad/s).
        """
        return self._speed(y)


def _fmt(v: Any) -> str:
    try:
        return f"{float(np.max(np.real(v))):.6g}"
    except (TypeError, ValueError):
        return repr(v)
