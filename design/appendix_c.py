"""Appendix C's high-speed roots, the ``e0`` sign condition and Section V's ``det K`` designs.

The report builder of ``whipple design appendix-c`` (Papadopoulos 1987):

* Appendix C, "approximate solutions for large velocities": the characteristic speeds
  ``V_C, V_D, V_E, V_sr`` (:func:`design.papadopoulos.characteristic_speeds`), the
  high-speed condition ``c2 > a0 d3 / b1`` and, per speed, the approximate roots (``V x``
  with ``x`` a root of ``a0 x^3 + b1 x^2 + c2 x + d3``, and ``-E/D``) beside the exact
  eigenvalues;
* Appendix C, the sign of ``e0 = g^2 nu (m_t h_t sin(lambda) - nu)`` with its two
  factors; with a massless front (``m_f = 0``, ``nu = m_t l_t c_f / c_w``) ``e0 > 0`` is
  ``sin(lambda) > c_f l_t / (c_w h_t)`` for a positive trail (the point U of Fig. 3a
  behind ``P_f``);
* Section V: ``K_psichi`` is ``g nu`` (report senses), so ``K_psichi = 0`` exactly where
  ``nu = 0``, and then ``det K = e2 V^2`` (proportional to ``V^2``); ``det K`` is constant
  where ``e2 = 0``, i.e. ``m_t h_t S_f sin(lambda) = S_t nu``. The two designs are built
  from the bicycle by changing one of its per-assembly 17 (:mod:`.assemblies`; the front
  mass centre stays where it is relative to ``P_f``, the wheelbase is kept): the trail
  ``c_f`` that makes ``nu = 0``
  (``nu`` is linear in ``c_f``) and the front spin ``S_f`` that makes ``e2 = 0``
  (``S_f = S_r nu / (m_t h_t sin(lambda) - nu)``), each checked by its recomputed
  coefficients.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from whipple.errors import InputError
from whipple.jsonsafe import finite_or_none

__all__ = ["AppendixCReport", "appendix_c_report", "k_psichi_zero_trail", "det_k_constant_spin"]


def _nu_parts(q) -> tuple[float, float]:
    """``nu = n0 + n1 c_f`` (kg m) with the other 16 held: ``(n0, n1)``."""
    sl, cl = math.sin(q["lambda"]), math.cos(q["lambda"])
    n0 = q["m_f"] * (q["l_f"] * cl + q["h_f"] * sl)
    n1 = q["m_t"] * q["l_t"] / q["c_w"] - q["m_f"]
    return n0, n1


def k_psichi_zero_trail(q) -> float | None:
    """The trail ``c_f`` (m) that makes ``nu = 0`` (``K_psichi = 0``), the rest held.

    ``nu = m_f d + m_t l_t c_f / c_w`` with ``d = l_f cos(lambda) + h_f sin(lambda) - c_f``
    (eq. 2a) is linear in ``c_f``; ``None`` where it does not depend on it.

    Parameters
    ----------
    q : mapping of str to float
        The whole-bicycle 17 parameters (:mod:`design.papadopoulos`, SI units).
    """
    n0, n1 = _nu_parts(q)
    return None if n1 == 0.0 else -n0 / n1


def det_k_constant_spin(q, nu: float) -> float | None:
    """The front spin ``S_f`` (kg m) that makes ``e2 = 0`` (``det K`` constant), the rest held.

    ``e2 = -g kappa (m_t h_t S_f sin(lambda) - (S_f + S_r) nu)`` (Appendix C) vanishes at
    ``S_f = S_r nu / (m_t h_t sin(lambda) - nu)``; ``None`` where that is not a
    non-negative finite spin.

    Parameters
    ----------
    q : mapping of str to float
        The whole-bicycle 17 parameters (:mod:`design.papadopoulos`, SI units).
    nu : float
        The coefficient ``nu`` of eq. 2a (kg m).
    """
    den = q["m_t"] * q["h_t"] * math.sin(q["lambda"]) - nu
    if den == 0.0:
        return None
    s = q["S_r"] * nu / den
    return s if math.isfinite(s) and s >= 0.0 else None


def _roots_json(z) -> list[dict[str, float | None]]:
    return [{"re": finite_or_none(float(x.real)), "im": finite_or_none(float(x.imag))} for x in z]


def _root_text(z: complex) -> str:
    if abs(z.imag) < 1e-12:
        return f"{z.real:.4g}"
    return f"{z.real:.4g}{'+' if z.imag >= 0 else '-'}{abs(z.imag):.4g}j"


@dataclass(frozen=True, eq=False)
class AppendixCReport:
    """``whipple design appendix-c``: see the module docstring. SI units.

    Attributes
    ----------
    bike : str
        The bicycle's label.
    data : dict
        The JSON object (:meth:`to_json`).
    """

    bike: str
    data: dict

    def to_json(self) -> dict:
        """The ``--json`` object (docs/design_studies.md)."""
        return self.data

    def lines(self) -> list[str]:
        """The readable report (one string per line)."""
        d = self.data
        cs, hs, e0 = d["characteristic_speeds"], d["high_speed_condition"], d["e0_sign"]

        def f(x, fmt=".6g"):
            return "none" if x is None else format(x, fmt)

        out = [
            f"bicycle: {self.bike}",
            "Appendix C, approximate solutions for large velocities (Papadopoulos 1987):",
            f"  characteristic speeds: V_C = {f(cs['V_C'], '.4f')}, V_D = {f(cs['V_D'], '.4f')}, "
            f"V_E = {f(cs['V_E'], '.4f')} m/s (above them the lower powers of V in C, D, E are "
            f"negligible); V_sr = {f(cs['V_sr'], '.4f')} m/s (above it the small real root is "
            "about -E/D)",
            f"  high-speed condition c2 > a0 d3/b1: {f(hs['c2'])} > {f(hs['a0_d3_over_b1'])}: "
            f"{'yes' if hs['holds'] else 'no'}; a0, b1, c2, d3 > 0: "
            f"{'yes' if hs['coefficients_positive'] else 'no'}",
            f"  {'V m/s':>7}  {'approximate roots V x (cubic), -E/D (1/s)':<52} "
            "exact eigenvalues (1/s)",
        ]
        for row in d["rows"]:
            approx = ", ".join(
                _root_text(complex(r["re"] or 0, r["im"] or 0)) for r in row["approx"]
            )
            exact = ", ".join(_root_text(complex(r["re"] or 0, r["im"] or 0)) for r in row["exact"])
            out.append(f"  {row['speed']:7.3f}  {approx:<52} {exact}")
        sign = {1: "positive", -1: "negative", 0: "zero"}
        out += [
            "Appendix C, sign of e0 = g^2 nu (m_t h_t sin(lambda) - nu): "
            f"nu = {e0['nu']:.6g} kg m, m_t h_t sin(lambda) - nu = {e0['second_factor']:.6g} "
            f"kg m: e0 = {e0['e0']:.6g} ({sign[e0['sign']]})",
        ]
        if e0["massless_front"]:
            out.append(
                "  massless front (m_f = 0): e0 > 0 exactly where sin(lambda) > c_f l_t/(c_w "
                f"h_t): {e0['sin_lambda']:.6g} > {e0['massless_bound']:.6g}: "
                f"{'yes' if e0['massless_condition'] else 'no'}"
            )
        sv = d["section_v"]
        out += [
            "Section V, det K = e0 + e2 V^2 (K_psichi = g nu in report senses):",
            f"  K_psichi = {sv['K_psichi']:.6g} N m/rad; det K = {sv['e0']:.6g} "
            f"{'-' if sv['e2'] < 0 else '+'} {abs(sv['e2']):.6g} V^2",
        ]
        for key, what in (
            ("k_psichi_zero", "K_psichi = 0 (det K proportional to V^2)"),
            ("det_k_constant", "det K constant (e2 = 0)"),
        ):
            des = sv[key]
            if des is None:
                out.append(f"  {what}: no such design by changing {sv['changes'][key]}")
                continue
            if "refused" in des:
                out.append(
                    f"  {what}: needs {des['parameter']} = {des['value']:.6g}, refused: "
                    f"{des['refused']}"
                )
                continue
            out.append(
                f"  {what}: {des['parameter']} = {des['value']:.6g} {des['unit']} (now "
                f"{des['current']:.6g}): e0 = {des['e0']:.6g}, e2 = {des['e2']:.6g}; stable "
                f"ranges {des['ranges_text']}"
            )
        return out


def _ranges(c) -> list[list[float | None]]:
    from whipple.linear.stability import stable_ranges

    r = stable_ranges(c)
    out = []
    for lo, hi in zip(np.ravel(r.low), np.ravel(r.high), strict=True):
        if math.isfinite(lo):
            out.append([float(lo), None if math.isinf(hi) else float(hi)])
    return out


def _ranges_text(ranges) -> str:
    if not ranges:
        return "none"
    return ", ".join(f"{lo:.4f}-{'inf' if hi is None else f'{hi:.4f}'} m/s" for lo, hi in ranges)


def appendix_c_report(bike, speeds: Sequence[float] | np.ndarray) -> AppendixCReport:
    """Build the ``whipple design appendix-c`` report (module docstring).

    Parameters
    ----------
    bike : ParameterSet or Papadopoulos17
        The bicycle.
    speeds : array_like
        Forward speeds (m/s, positive) of the root table.

    Returns
    -------
    AppendixCReport

    Raises
    ------
    InputError
        For a speed that is not positive and finite.
    """
    from whipple.design import assemblies as asm
    from whipple.design import papadopoulos as pap
    from whipple.design.steady import as_p17
    from whipple.linear.parameters import ParameterSet

    v = np.atleast_1d(np.asarray(speeds, dtype=float))
    if not np.all(np.isfinite(v)) or np.any(v <= 0):
        raise InputError("--speeds: the high-speed roots need positive finite speeds (m/s)")
    q = as_p17(bike)
    p17 = pap.Papadopoulos17(pap.validate(q))
    c = pap.coefficients(p17)
    per_assembly = asm.from_parameter_set(bike) if isinstance(bike, ParameterSet) else None
    cs = pap.characteristic_speeds(c)
    approx = pap.high_speed_roots(c, v)
    rows = []
    for i, vi in enumerate(v):
        exact = np.roots(np.asarray(c.quartic(float(vi)), dtype=float))
        exact = exact[np.lexsort((-np.abs(exact.imag), exact.real))]
        rows.append(
            {"speed": float(vi), "approx": _roots_json(approx[i]), "exact": _roots_json(exact)}
        )
    g, sl = q["g"], math.sin(q["lambda"])
    nu = float(pap.nu(p17))
    second = q["m_t"] * q["h_t"] * sl - nu
    e0 = float(c.e0)
    massless = q["m_f"] == 0.0
    bound = q["c_f"] * q["l_t"] / (q["c_w"] * q["h_t"])
    e0_sign = {
        "nu": nu,
        "second_factor": second,
        "e0": e0,
        "e0_from_factors": g * g * nu * second,
        "sign": int(np.sign(e0)),
        "massless_front": massless,
        "sin_lambda": sl,
        "massless_bound": bound,
        "massless_condition": bool(sl > bound) if massless else None,
    }

    def design(param: str, value: float | None, unit: str) -> dict[str, Any] | None:
        if value is None:
            return None
        try:
            if per_assembly is not None:  # the other 16 held, the wheelbase too
                keep = {"c_w": per_assembly.wheelbase} if param == "c_f" else {}
                d = asm.to_papadopoulos17(per_assembly.replace(**{param: value}, **keep))
            else:
                d = p17.replace(**{param: value})
        except ValueError as exc:
            return {"parameter": param, "value": float(value), "refused": str(exc)}
        cd = pap.coefficients(d)
        ranges = _ranges(cd)
        return {
            "parameter": param,
            "value": float(value),
            "current": float(q[param]),
            "unit": unit,
            "e0": float(cd.e0) + 0.0,
            "e2": float(cd.e2) + 0.0,
            "ranges": ranges,
            "ranges_text": _ranges_text(ranges),
        }

    section_v = {
        "K_psichi": g * nu,
        "e0": e0,
        "e2": float(c.e2),
        "k_psichi_zero": design("c_f", k_psichi_zero_trail(q), "m"),
        "det_k_constant": design("S_f", det_k_constant_spin(q, nu), "kg m"),
        "changes": {"k_psichi_zero": "c_f", "det_k_constant": "S_f"},
    }
    data = {
        "bike": getattr(bike, "name", "bicycle"),
        "characteristic_speeds": {k: finite_or_none(float(x)) for k, x in cs.items()},
        "high_speed_condition": pap.high_speed_condition(c),
        "rows": rows,
        "e0_sign": e0_sign,
        "section_v": section_v,
    }
    label = bike.label() if hasattr(bike, "label") else data["bike"]
    return AppendixCReport(label, data)
