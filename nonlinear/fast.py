"""The compiled fast path: the exact model's equations as generated, numba-compiled code.

The equations are not written twice. :func:`generate` runs the model's own code
(:meth:`~.model.Whipple.derivative`, ``conditioning``, ``rates``, ``front_axle_tilt``) once
on *traced* values, which record every ``+ - * /``, ``sin``, ``cos``, ``sqrt`` and ``abs``
in order, and writes the record out as straight-line Python: the same operations in the
same order, with the 26 parameters as an input array (one compiled function serves every
bicycle). numba compiles it on first use and caches the machine code on disk, next to the
generated source in :func:`cache_dir`; later processes load it in a fraction of a second.

On that code runs a DOP853 integrator compiled with it (:func:`integrate`), a transcription
of SciPy's ``solve_ivp(method="DOP853")`` (the same coefficients, initial step, error norm,
step control, dense output and event location), so the fast and the pure-NumPy paths of
:func:`~.rollout.simulate` give the same motion to rounding, and
:func:`~.rollout.simulate_many` runs many rollouts in one compiled loop.

numba is the ``fast`` extra (``pip install 'whipple-rig[fast]'``): an ordinary installable
dependency that brings its own compiler (LLVM), so nothing else is needed at install or run
time. Without it :func:`available` is false and everything runs on the pure path.
"""

from __future__ import annotations

import hashlib
import importlib.util
import math
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from . import model as _model
from .model import CHARTS, Whipple

__all__ = ["PARAMETER_NAMES", "available", "cache_dir", "compiled", "generate", "pack"]

#: The model attributes the generated code takes as its parameter array, in order.
PARAMETER_NAMES: tuple[str, ...] = (
    "sl", "cl", "rR", "rF", "g", "mR", "mB", "mH", "mF",
    "b_cm0", "b_cm1", "b_axis0", "b_axis1", "h_cm0", "h_cm1", "h_fc0", "h_fc1",
    "IB0", "IB1", "IB2", "IB3", "IH0", "IH1", "IH2", "IH3", "IR0", "IR1", "IF0", "IF1",
)  # fmt: skip
_TUPLES = {"b_cm": 2, "b_axis": 2, "h_cm": 2, "h_fc": 2, "IB": 4, "IH": 4, "IR": 2, "IF": 2}
_SCALARS = ("sl", "cl", "rR", "rF", "g", "mR", "mB", "mH", "mF")


def available() -> bool:
    """Whether numba is installed (the ``fast`` extra)."""
    return importlib.util.find_spec("numba") is not None


def pack(model: Whipple) -> np.ndarray:
    """The parameter array of one model (:data:`PARAMETER_NAMES`).

    Parameters
    ----------
    model : Whipple
        The exact model of one bicycle (SI units, kept).
    """
    vals = [float(getattr(model, k)) for k in _SCALARS]
    for k, n in _TUPLES.items():
        vals.extend(float(v) for v in getattr(model, k)[:n])
    return np.array(vals)


# ---------------------------------------------------------------------- tracing
class _Tape:
    def __init__(self) -> None:
        self.lines: list[str] = []
        self.n = 0

    def emit(self, expr: str) -> _Sym:
        self.n += 1
        name = f"t{self.n}"
        self.lines.append(f"    {name} = {expr}")
        return _Sym(name, self)


def _arg(v: Any) -> str:
    if isinstance(v, _Sym):
        return v.name
    return repr(float(v))


class _Sym:
    """A traced float: arithmetic on it writes a line of code."""

    __slots__ = ("name", "tape")

    def __init__(self, name: str, tape: _Tape) -> None:
        self.name, self.tape = name, tape

    def _bin(self, op: str, a: Any, b: Any) -> Any:
        return self.tape.emit(f"{_arg(a)} {op} {_arg(b)}")

    def __add__(self, o: Any) -> Any:
        if not isinstance(o, _Sym) and o == 0.0:
            return self
        return self._bin("+", self, o)

    def __radd__(self, o: Any) -> Any:
        if o == 0.0:
            return self
        return self._bin("+", o, self)

    def __sub__(self, o: Any) -> Any:
        if not isinstance(o, _Sym) and o == 0.0:
            return self
        return self._bin("-", self, o)

    def __rsub__(self, o: Any) -> Any:
        if o == 0.0:
            return -self
        return self._bin("-", o, self)

    def __mul__(self, o: Any) -> Any:
        if not isinstance(o, _Sym):
            if o == 0.0:
                return 0.0
            if o == 1.0:
                return self
        return self._bin("*", self, o)

    def __rmul__(self, o: Any) -> Any:
        if o == 0.0:
            return 0.0
        if o == 1.0:
            return self
        return self._bin("*", o, self)

    def __truediv__(self, o: Any) -> Any:
        return self._bin("/", self, o)

    def __rtruediv__(self, o: Any) -> Any:
        if o == 0.0:
            return 0.0
        return self._bin("/", o, self)

    def __neg__(self) -> Any:
        return self.tape.emit(f"-{self.name}")

    def __abs__(self) -> Any:
        return self.tape.emit(f"abs({self.name})")


class _TracedMath:
    """The namespace :func:`whipple.nonlinear.model._ns` hands traced values."""

    @staticmethod
    def _call(fn: str, v: Any) -> Any:
        if isinstance(v, _Sym):
            return v.tape.emit(f"math.{fn}({v.name})")
        return getattr(math, fn)(v)

    def sin(self, v: Any) -> Any:
        return self._call("sin", v)

    def cos(self, v: Any) -> Any:
        return self._call("cos", v)

    def sqrt(self, v: Any) -> Any:
        return self._call("sqrt", v)


_Sym.namespace = _TracedMath()  # type: ignore[attr-defined]


def _shell(tape: _Tape) -> Whipple:
    """A Whipple whose parameters are the traced entries ``p[i]``."""
    w = object.__new__(Whipple)
    names = iter(PARAMETER_NAMES)
    for k in _SCALARS:
        setattr(w, k, tape.emit(f"p[{PARAMETER_NAMES.index(next(names))}]"))
    for k, n in _TUPLES.items():
        setattr(w, k, tuple(tape.emit(f"p[{PARAMETER_NAMES.index(next(names))}]")
                            for _ in range(n)))  # fmt: skip
    return w


def _function(name: str, args: str, body: Any) -> str:
    """Source of one generated function: ``body(tape, y, shell)`` returns the outputs."""
    tape = _Tape()
    w = _shell(tape)
    y = [tape.emit(f"y[{i}]") for i in range(11)]
    outs = body(tape, y, w)
    lines = ['@numba.njit(cache=True, error_model="numpy")', f"def {name}({args}):", *tape.lines]
    if isinstance(outs, tuple | list):
        lines.append(f"    out = np.empty({len(outs) + 1})")
        for i, v in enumerate(outs):
            lines.append(f"    out[{i}] = {_arg(v)}")
        total = " + ".join(f"out[{i}]" for i in range(len(outs)))
        lines.append(f"    out[{len(outs)}] = {total}")
        lines.append("    return out")
    else:
        lines.append(f"    return {_arg(outs)}")
    return "\n".join(lines) + "\n"


def generate() -> str:
    """Source of the generated module (derivative, rates, conditioning per chart; tilt)."""
    parts = ['"""Generated by whipple.nonlinear.fast from whipple.nonlinear.model."""',
             "import math", "import numba", "import numpy as np", ""]  # fmt: skip
    for c in CHARTS:

        def deriv(tape, y, w, c=c):
            lt, st = tape.emit("lt"), tape.emit("st")
            return w.derivative(y, lt, st, c)

        parts.append(_function(f"derivative_{c}", "y, lt, st, p", deriv))
        parts.append(_function(f"rates_{c}", "y, p", lambda tape, y, w, c=c: w.rates(y, c)))
        parts.append(
            _function(f"conditioning_{c}", "y, p", lambda tape, y, w, c=c: w.conditioning(y, c))
        )
    parts.append(_function("tilt", "y, p", lambda tape, y, w: w.front_axle_tilt(y)))
    return "\n".join(parts)


# ---------------------------------------------------------------------- compiling
def cache_dir() -> Path:
    """Where the generated source and numba's cache live (``WHIPPLE_CACHE_DIR`` or
    ``~/.cache/whipple-rig``)."""
    base = os.environ.get("WHIPPLE_CACHE_DIR") or os.path.join(
        os.path.expanduser("~"), ".cache", "whipple-rig"
    )
    return Path(base)


def _key() -> str:
    import numba

    h = hashlib.sha256()
    for mod in (_model, sys.modules[__name__]):
        h.update(Path(mod.__file__).read_bytes())
    h.update(numba.__version__.encode())
    return h.hexdigest()[:16]


_COMPILED: Any = None


def compiled() -> Any:
    """The compiled module (generated and compiled on the first call of a process; the
    machine code is cached on disk for later ones).

    Raises
    ------
    ImportError
        numba is not installed.
    """
    global _COMPILED
    if _COMPILED is not None:
        return _COMPILED
    key = _key()
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:  # no writable home: a per-user folder in the temporary directory
        import tempfile

        folder = Path(tempfile.gettempdir()) / f"whipple-rig-{os.getuid()}"
        folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"whipple_exact_{key}.py"
    if not path.exists():
        src = generate() + "\n" + _INTEGRATOR
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(src)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(f"_whipple_exact_{key}", path)
    mod = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    sys.modules[spec.name] = mod  # numba's cache finds the module's globals by name
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    _COMPILED = mod
    return mod


# ---------------------------------------------------------------------- the integrator
# Appended to the generated module (so that numba caches it with the equations). A
# transcription of scipy.integrate.solve_ivp(method="DOP853") with t_eval and terminal
# events: fall (|roll| = fall angle), chart conditioning (SWITCH), flat front wheel.
_INTEGRATOR = '''
from scipy.integrate._ivp import dop853_coefficients as _dc

_NS = 12
_A = np.ascontiguousarray(_dc.A[:_NS, :_NS])
_B = np.ascontiguousarray(_dc.B)
_C = np.ascontiguousarray(_dc.C[:_NS])
_E3 = np.ascontiguousarray(_dc.E3)
_E5 = np.ascontiguousarray(_dc.E5)
_D = np.ascontiguousarray(_dc.D)
_AX = np.ascontiguousarray(_dc.A[_NS + 1:])
_CX = np.ascontiguousarray(_dc.C[_NS + 1:])
_EPS = np.finfo(float).eps
THR, THF, YAW = 6, 7, 2


@numba.njit(cache=True, error_model="numpy")
def deriv(chart, y, lt, st, p):
    if chart == THR:
        return derivative_6(y, lt, st, p)
    if chart == THF:
        return derivative_7(y, lt, st, p)
    return derivative_2(y, lt, st, p)


@numba.njit(cache=True, error_model="numpy")
def rates(chart, y, p):
    if chart == THR:
        return rates_6(y, p)
    if chart == THF:
        return rates_7(y, p)
    return rates_2(y, p)


@numba.njit(cache=True, error_model="numpy")
def conditioning(chart, y, p):
    if chart == THR:
        return conditioning_6(y, p)
    if chart == THF:
        return conditioning_7(y, p)
    return conditioning_2(y, p)


@numba.njit(cache=True, error_model="numpy")
def _event(k, chart, y, p, fall_angle, switch, flat):
    if k == 0:
        return fall_angle - abs(y[3])
    if k == 1:
        return conditioning(chart, y, p) - switch
    return tilt(y, p) - flat


@numba.njit(cache=True, error_model="numpy")
def _dense(F, y_old, x):
    n = y_old.size
    y = np.zeros(n)
    for i in range(7):
        f = F[6 - i]
        for j in range(n):
            y[j] += f[j]
            if i % 2 == 0:
                y[j] *= x
            else:
                y[j] *= 1.0 - x
    for j in range(n):
        y[j] += y_old[j]
    return y


@numba.njit(cache=True, error_model="numpy")
def _rms(v):
    s = 0.0
    for j in range(v.size):
        s += v[j] * v[j]
    return math.sqrt(s) / math.sqrt(v.size)


@numba.njit(cache=True, error_model="numpy")
def integrate(p, y0, chart0, duration, t_eval, fall_angle, lt, st, rtol, atol, max_step,
              switch, singular, flat, out_t, out_y, out_c, changes):
    """Returns status, number of records, nfev, number of chart changes.

    status: 0 completed, 1 fallen, 2 front wheel flat, 3 no regular chart,
    -1 step size too small, -2 non-finite derivative.
    """
    n = 11
    chart = chart0
    y = y0.copy()
    t0 = 0.0
    nrec = 0
    nfev = 0
    nch = 0
    ie = 0  # next t_eval index
    K = np.empty((16, n))
    F = np.empty((7, n))
    ye = np.empty(n)
    while True:
        # --- a fresh solve_ivp from (t0, y)
        d = deriv(chart, y, lt, st, p)
        nfev += 1
        if not math.isfinite(d[n]):
            return -2, nrec, nfev, nch
        f = d[:n].copy()
        # select_initial_step (order 7)
        length = duration - t0
        sc = np.empty(n)
        for j in range(n):
            sc[j] = atol + abs(y[j]) * rtol
        d0 = _rms(y / sc)
        d1 = _rms(f / sc)
        if d0 < 1e-5 or d1 < 1e-5:
            h0 = 1e-6
        else:
            h0 = 0.01 * d0 / d1
        h0 = min(h0, length)
        d = deriv(chart, y + h0 * f, lt, st, p)
        nfev += 1
        if not math.isfinite(d[n]):
            return -2, nrec, nfev, nch
        d2 = _rms((d[:n] - f) / sc) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
        h_abs = min(100 * h0, h1, length, max_step)
        if nrec == 0 and ie < t_eval.size and t_eval[ie] <= t0:
            out_t[0] = t0
            out_y[0] = y
            out_c[0] = chart
            nrec = 1
            ie = 1
        g = np.empty(3)
        for k in range(3):
            g[k] = _event(k, chart, y, p, fall_angle, switch, flat)
        t = t0
        hit = -1
        while True:
            if t >= duration:
                return 0, nrec, nfev, nch
            # --- one step (_step_impl)
            min_step = 10 * abs(np.nextafter(t, np.inf) - t)
            if h_abs > max_step:
                h_abs = max_step
            elif h_abs < min_step:
                h_abs = min_step
            accepted = False
            rejected = False
            while not accepted:
                if h_abs < min_step:
                    return -1, nrec, nfev, nch
                h = h_abs
                t_new = t + h
                if t_new - duration > 0:
                    t_new = duration
                h = t_new - t
                h_abs = abs(h)
                K[0] = f
                for s in range(1, _NS):
                    dy = np.zeros(n)
                    for r in range(s):
                        dy += K[r] * _A[s, r]
                    d = deriv(chart, y + dy * h, lt, st, p)
                    nfev += 1
                    if not math.isfinite(d[n]):
                        return -2, nrec, nfev, nch
                    K[s] = d[:n]
                acc = np.zeros(n)
                for r in range(_NS):
                    acc += K[r] * _B[r]
                y_new = y + h * acc
                d = deriv(chart, y_new, lt, st, p)
                nfev += 1
                if not math.isfinite(d[n]):
                    return -2, nrec, nfev, nch
                f_new = d[:n].copy()
                K[_NS] = f_new
                e5 = 0.0
                e3 = 0.0
                for j in range(n):
                    scale = atol + max(abs(y[j]), abs(y_new[j])) * rtol
                    a5 = 0.0
                    a3 = 0.0
                    for r in range(_NS + 1):
                        a5 += K[r, j] * _E5[r]
                        a3 += K[r, j] * _E3[r]
                    a5 /= scale
                    a3 /= scale
                    e5 += a5 * a5
                    e3 += a3 * a3
                if e5 == 0 and e3 == 0:
                    err = 0.0
                else:
                    err = abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * n)
                if err < 1:
                    if err == 0:
                        factor = 10.0
                    else:
                        factor = min(10.0, 0.9 * err ** (-1.0 / 8.0))
                    if rejected:
                        factor = min(1.0, factor)
                    h_abs *= factor
                    accepted = True
                else:
                    h_abs *= max(0.2, 0.9 * err ** (-1.0 / 8.0))
                    rejected = True
            t_old = t
            y_old = y
            t = t_new
            y = y_new
            # --- dense output (three more stages)
            for s in range(_NS + 1, 16):
                dy = np.zeros(n)
                for r in range(s):
                    dy += K[r] * _AX[s - _NS - 1, r]
                d = deriv(chart, y_old + dy * h, lt, st, p)
                nfev += 1
                if not math.isfinite(d[n]):
                    return -2, nrec, nfev, nch
                K[s] = d[:n]
            for j in range(n):
                dlt = y[j] - y_old[j]
                F[0, j] = dlt
                F[1, j] = h * f[j] - dlt
                F[2, j] = 2 * dlt - h * (f_new[j] + f[j])
            for r in range(4):
                for j in range(n):
                    a = 0.0
                    for q in range(16):
                        a += _D[r, q] * K[q, j]
                    F[3 + r, j] = h * a
            f = f_new
            # --- events: the earliest sign change, located on the dense output
            hit = -1
            t_hit = t
            for k in range(3):
                gn = _event(k, chart, y, p, fall_angle, switch, flat)
                if (g[k] <= 0 and gn >= 0) or (g[k] >= 0 and gn <= 0):
                    a, b = t_old, t
                    ga = g[k]
                    for _ in range(200):  # bisection to 4 eps
                        m = 0.5 * (a + b)
                        if b - a <= 4 * _EPS * (1.0 + abs(m)):
                            break
                        gm = _event(k, chart, _dense(F, y_old, (m - t_old) / h), p,
                                    fall_angle, switch, flat)
                        if (gm > 0) == (ga > 0) and gm != 0:
                            a, ga = m, gm
                        else:
                            b = m
                    root = b
                    if hit < 0 or root < t_hit:
                        hit, t_hit = k, root
                g[k] = gn
            t_rec = t_hit if hit >= 0 else t
            while ie < t_eval.size and t_eval[ie] <= t_rec:
                out_t[nrec] = t_eval[ie]
                out_y[nrec] = _dense(F, y_old, (t_eval[ie] - t_old) / h)
                out_c[nrec] = chart
                nrec += 1
                ie += 1
            if hit >= 0:
                ye[:] = _dense(F, y_old, (t_hit - t_old) / h)
                break
        # --- a terminal event at t_hit
        if hit == 1:
            best = chart
            cbest = -1.0
            for c in (THR, THF, YAW):
                cc = conditioning(c, ye, p)
                if cc > cbest:
                    best, cbest = c, cc
            if cbest >= 2.0 * switch:
                r8 = rates(chart, ye, p)
                if nch < changes.shape[0]:
                    changes[nch, 0] = t_hit
                    changes[nch, 1] = chart
                    changes[nch, 2] = best
                nch += 1
                y = ye.copy()
                y[10] = r8[best]
                chart = best
                t0 = t_hit
                continue
        out_t[nrec] = t_hit
        out_y[nrec] = ye
        out_c[nrec] = chart
        nrec += 1
        if hit == 0:
            return 1, nrec, nfev, nch
        if hit == 2:
            return 2, nrec, nfev, nch
        return 3, nrec, nfev, nch
'''


#: ``integrate``'s status codes.
STATUS = {0: "completed", 1: "fallen", 2: "flat", 3: "no_chart", -1: "step", -2: "nonfinite"}


def run(
    params: np.ndarray,
    y0: np.ndarray,
    chart: int,
    duration: float,
    t_eval: np.ndarray,
    fall_angle: float,
    lean_torque: float,
    steer_torque: float,
    rtol: float,
    atol: float,
    max_step: float,
    switch: float,
    singular: float,
    flat: float,
) -> tuple:
    """One compiled rollout: ``(status, t, internal states, charts, nfev, changes)``.

    ``internal`` holds each record's state in its chart ``charts`` (the third speed that
    chart's); ``changes`` rows are ``(t, from chart, to chart)``.

    Parameters
    ----------
    params : ndarray
        The bicycle's parameter array (:func:`pack`, SI units).
    y0 : ndarray, shape (11,)
        Start state in chart ``chart`` (m, rad, m/s, rad/s).
    chart : int
        The start state's chart (:data:`whipple.nonlinear.model.CHARTS`).
    duration : float
        Simulated time (s).
    t_eval : ndarray
        Record times (s).
    fall_angle : float
        Lean (rad) at which the run stops as fallen.
    lean_torque, steer_torque : float
        Constant torques ``T_phi``, ``T_delta`` (N m).
    rtol, atol : float
        Integrator tolerances (relative; absolute in the states' units).
    max_step : float
        Largest step (s).
    switch : float
        Conditioning (dimensionless, in [0, 1]) below which the chart changes.
    singular : float
        Conditioning (dimensionless) of every chart below which the run stops singular.
    flat : float
        Front axle tilt (dimensionless) below which the run stops singular.
    """
    mod = compiled()
    size = t_eval.size + 64
    out_t = np.empty(size)
    out_y = np.empty((size, 11))
    out_c = np.empty(size, dtype=np.int64)
    changes = np.empty((32, 3))
    status, nrec, nfev, nch = mod.integrate(
        params, np.asarray(y0, dtype=float), int(chart), float(duration), t_eval,
        float(fall_angle), float(lean_torque), float(steer_torque), float(rtol),
        float(atol), float(max_step), float(switch), float(singular), float(flat),
        out_t, out_y, out_c, changes,
    )  # fmt: skip
    return (int(status), out_t[:nrec], out_y[:nrec], out_c[:nrec], int(nfev),
            changes[: min(nch, 32)])  # fmt: skip
