"""``whipple design steady|response|sidewind|misalignment|tricycle|side-forces|lean-steer``.

Papadopoulos (1987), section V (steady-state effects of disturbances and misalignment)
and Appendix B (applying the equations of motion) as commands. The report's senses
throughout: ``chi`` lean right, ``psi`` steer *left* (rad), ``M_chi`` tipping right,
``M_psi`` turning the handlebar left (N m), lateral forces positive to the right (N).

Every command prints a readable table (one line per speed or per key number, units in
the header); ``--json`` prints one JSON object instead, ``--out FILE.json`` writes that
object to a file, ``--plot FILE.png|.svg|.pdf`` draws the figure. JSON has no NaN or
infinity: a missing limit is ``null`` (``∞`` in the table). The keys are listed in
docs/design_studies.md.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys

import numpy as np

from whipple.cli.common import (
    check_figure_out,
    check_out,
    float_type,
    parse_speeds,
    speed_value,
    warn_line,
    write_text,
)

__all__ = ["SMALL_ANGLE", "add_study_parsers", "beyond_small_angles", "clean"]

_COORDS = "report senses: chi lean right, psi steer left, M_psi turns left, +X right"


# ------------------------------------------------------------------------ helpers


def clean(x):
    """JSON-ready copy: numpy to Python, non-finite numbers to ``None``, tuples to lists."""
    if isinstance(x, dict):
        return {str(k): clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return clean(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (complex, np.complexfloating)):
        return {"re": clean(float(x.real)), "im": clean(float(x.imag))}
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


#: Steady angles above this (rad) are flagged: outside the linear equations' range.
SMALL_ANGLE = 0.5
BEYOND = "(beyond the small-angle range of the linear equations)"
NO_STEADY = "none (det K = 0: no steady state)"


def _fmt(x: float | None, fmt: str = ".5g", none: str = "none") -> str:
    """Text of one number: ``none`` for a missing value, ``∞``/``-∞``, never ``-0``."""
    if x is None:
        return none
    x = float(x)
    if math.isnan(x):
        return none
    if math.isinf(x):
        return "∞" if x > 0 else "-∞"
    text = format(x + 0.0, fmt)
    if text.startswith("-") and float(text) == 0.0:
        text = text[1:]
    return text


def _cell(x: float | None, width: int, fmt: str = ".5g", none: str = "none") -> str:
    """:func:`_fmt` right-aligned in ``width`` characters, whatever the value."""
    return _fmt(x, fmt, none).rjust(width)


def _num(x: float | None, fmt: str = ".5g") -> str:
    return _fmt(x, fmt)


def _ranges_text(ranges, digits: int = 6) -> str:
    """``lo to hi, ...`` (``∞`` for no end); empty string for no interval."""
    return ", ".join(f"{_fmt(lo, f'.{digits}f')} to {_fmt(hi, f'.{digits}f')}" for lo, hi in ranges)


def _poly_text(coeffs, var: str = "V") -> str:
    """``c0 + c1 V - c2 V^2`` with zero terms left out (``0`` when all are zero)."""
    terms = []
    for i, c in enumerate(coeffs):
        c = float(c)
        if c == 0.0:
            continue
        mag = _fmt(abs(c), ".6g")
        body = mag if i == 0 else f"{mag} {var}" if i == 1 else f"{mag} {var}^{i}"
        if not terms:
            terms.append(("-" if c < 0 else "") + body)
        else:
            terms.append(("- " if c < 0 else "+ ") + body)
    return " ".join(terms) or "0"


def beyond_small_angles(*angles: float | None) -> bool:
    """True where any finite angle (rad) exceeds :data:`SMALL_ANGLE` in size."""
    return any(
        a is not None and math.isfinite(float(a)) and abs(float(a)) > SMALL_ANGLE for a in angles
    )


def _where_det_zero(det_zero: np.ndarray, everywhere: bool) -> str:
    """``every speed`` only where det K is identically zero, else ``that``/``these speeds``."""
    if everywhere:
        return "every speed"
    return "these speeds" if int(np.count_nonzero(det_zero)) > 1 else "that speed"


def _det_zero_note(det_zero: np.ndarray, everywhere: bool) -> list[str]:
    if np.any(det_zero):
        where = _where_det_zero(det_zero, everywhere)
        return [f"none: det K = 0 at {where} - no steady state (JSON null)"]
    return []


def _det_k_everywhere(p) -> bool:
    from whipple.design.steady import det_k_zero_speeds

    return bool(det_k_zero_speeds(p)["everywhere"])


def _stable_text(stable: bool, det_zero: bool) -> str:
    return "no (E = 0)" if det_zero else "yes" if stable else "no"


def _load(spec: str):
    from whipple.design.loading import load

    return load(spec)


def _name(p) -> str:
    label = getattr(p, "label", None)
    return label() if callable(label) else str(getattr(p, "name", "bicycle"))


def _outputs(args) -> tuple:
    """Check ``--out``, ``--plot`` and ``--csv`` before any work."""
    out = check_out(args.out, suffixes=(".json",)) if getattr(args, "out", None) else None
    plot = check_figure_out(args.plot, "--plot") if getattr(args, "plot", None) else None
    csv_out = None
    if getattr(args, "csv", None):
        csv_out = check_out(args.csv, suffixes=(".csv",), stream_ok=True, option="--csv")
        if csv_out is None and args.json:
            raise ValueError("--csv: '-' (standard output) cannot be combined with --json")
        csv_out = csv_out or "-"
    return out, plot, csv_out


def _emit(args, report: dict, lines: list[str], out) -> None:
    data = clean(report)
    if args.json:
        sys.stdout.write(json.dumps(data, indent=2, ensure_ascii=False) + "\n")
    else:
        stream = sys.stderr if getattr(args, "csv", None) == "-" else sys.stdout
        for line in lines:
            print(line, file=stream)
    if out is not None:
        write_text(out, json.dumps(data, indent=2, ensure_ascii=False) + "\n")


def _figure(nrows: int = 1, height: float = 4.0):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, 1, figsize=(7.5, height * nrows), squeeze=False)
    return fig, axes[:, 0]


def _save(fig, plot) -> None:
    from whipple.pictures.save import save_figure

    fig.tight_layout()
    save_figure(fig, plot, "--plot")


def _write_csv(target, header: list[str], columns: list[np.ndarray]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in zip(*columns, strict=True):
        w.writerow([repr(float(x)) for x in row])
    write_text(None if target == "-" else target, buf.getvalue(), "--csv")


def _point(text: str) -> tuple[float, float]:
    try:
        y, z = (float(s) for s in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected y,z in metres, got {text!r}") from None
    if not (math.isfinite(y) and math.isfinite(z)):
        raise argparse.ArgumentTypeError(f"expected finite y,z in metres, got {text!r}")
    return y, z


_finite_float = float_type("expected a number", "expected a finite number")


def _positive_float(text: str) -> float:
    x = _finite_float(text)
    if x <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text!r}")
    return x


def _stable_flags(p, v: np.ndarray) -> np.ndarray:
    from whipple.design.steady import eigenvalues

    return np.all(eigenvalues(p, v).real < 0, axis=-1)


# ------------------------------------------------------------------------- steady


def _cmd_steady(args) -> int:
    from whipple.design.steady import det_k_zero_speeds, steady_turning

    out, plot, _ = _outputs(args)
    p = _load(args.bike)
    v = parse_speeds(args.speeds)
    st = steady_turning(p, v)
    zeros = det_k_zero_speeds(p)
    det_zero = np.asarray(st["detK_zero"], dtype=bool)
    stable = _stable_flags(p, v) & ~det_zero
    keys = [
        "detK",
        "torque_per_steer",
        "lean_per_steer",
        "torque_per_curvature",
        "lean_per_curvature",
        "lean_per_lean_moment",
        "steer_per_lean_moment",
    ]
    rows = []
    for i, vi in enumerate(v):
        row = {
            "speed": float(vi),
            "E": float(st["detK"][i]),
            "detK_zero": bool(det_zero[i]),
            "self_stable": bool(stable[i]),
        }
        row.update({k: float(st[k][i]) for k in keys})
        rows.append(row)
    report = {
        "bike": _name(p),
        "conventions": _COORDS,
        "curvature_per_steer": float(st["curvature_per_steer"][0]),
        "K_chichi": float(st["K_chichi"][0]),
        "K_psichi": float(st["K_psichi"][0]),
        "straight_steer_moment_per_lean_moment": float(
            st["straight_steer_moment_per_lean_moment"][0]
        ),
        "detK_poly": [float(x) for x in zeros["poly"]],
        "detK_zero_speeds": zeros["speeds"],
        "detK_zero_everywhere": zeros["everywhere"],
        "detK_zero_beyond_physical_limit": zeros["beyond_physical_limit"],
        "rows": rows,
    }
    kap = report["curvature_per_steer"]
    if zeros["everywhere"]:
        det_line = (
            "det K = E = 0 at every speed (N^2 m^2/rad^2): K^-1 does not exist, so no "
            "steady state under a lean moment, and the bicycle is never self-stable"
        )
    else:
        det_line = (
            f"det K = E = {_poly_text(zeros['poly'])} (N^2 m^2/rad^2, V in m/s); "
            "det K = 0 (capsize, E = 0) at "
            + (", ".join(f"{s:.6f} m/s" for s in zeros["speeds"]) or "no positive speed")
            + (" [beyond the physical speed limit]" if zeros["beyond_physical_limit"] else "")
        )
    lines = [
        f"bicycle: {_name(p)}",
        f"steady turning (Papadopoulos 1987, section V); {_COORDS}",
        f"curvature per unit steer cos(lambda)/c_w = {_fmt(kap, '.6g')} 1/(m rad); "
        f"K_chichi = {_fmt(report['K_chichi'], '.6g')} N m/rad; straight-running "
        "M_psi/M_chi = K_psichi/K_chichi = "
        f"{_fmt(report['straight_steer_moment_per_lean_moment'], '.6g')}",
        det_line,
        f"{'V m/s':>7} {'detK N2m2':>11} {'Mpsi/psi Nm/rad':>15} {'chi/psi':>9} "
        f"{'Mpsi/curv Nm2':>13} {'chi/curv rad m':>14} {'chi/Mchi rad/Nm':>15} "
        f"{'psi/Mchi rad/Nm':>15} {'stable':>10}",
    ]
    last_sign = 0.0
    for r in rows:
        flip = ""
        sign = float(np.sign(r["detK"]))
        if sign and last_sign and sign != last_sign:
            flip = "  <- det K changed sign"
        last_sign = sign or last_sign
        lines.append(
            f"{r['speed']:7.3f} {_cell(r['detK'], 11)} {_cell(r['torque_per_steer'], 15)} "
            f"{_cell(r['lean_per_steer'], 9, '.4g')} {_cell(r['torque_per_curvature'], 13)} "
            f"{_cell(r['lean_per_curvature'], 14)} {_cell(r['lean_per_lean_moment'], 15)} "
            f"{_cell(r['steer_per_lean_moment'], 15)} "
            f"{_stable_text(r['self_stable'], r['detK_zero']):>10}" + flip
        )
    if det_zero.any():
        lines.append(
            f"none: det K = 0 at {_where_det_zero(det_zero, zeros['everywhere'])} - K^-1 does "
            "not exist (no steady state under a lean moment; JSON null); E = 0 also means a "
            "zero root, so not self-stable"
        )
    _emit(args, report, lines, out)
    if zeros["beyond_physical_limit"]:
        from whipple.linear.stability import PHYSICAL_SPEED_LIMIT

        warn_line(
            f"det K = 0 (capsize) at {', '.join(f'{x:.4g}' for x in zeros['speeds'])} m/s, "
            f"above the physical speed limit of {PHYSICAL_SPEED_LIMIT:g} m/s (no air drag, "
            "tyre slip or frame flexibility in the model): true of the equations only"
        )
    if plot is not None:
        from whipple.pictures.steady_plots import plot_steady_turning

        fig, (ax,) = _figure()
        plot_steady_turning(v, st, zeros["speeds"], ax=ax)
        _save(fig, plot)
    return 0


# ----------------------------------------------------------------------- response


def _response_report(p, args):
    from whipple.design.steady import constant_moment_response

    r = constant_moment_response(p, args.speed, args.moment, args.magnitude, args.duration)
    h = r.history
    report = {
        "bike": _name(p),
        "conventions": _COORDS,
        "speed": r.speed,
        "moment": r.moment,
        "magnitude": r.magnitude,
        "duration": args.duration,
        "self_stable": r.stable,
        "eigenvalues": [complex(x) for x in r.eigenvalues],
        "initial_chi_ddot": r.initial_chi_ddot,
        "initial_psi_ddot": r.initial_psi_ddot,
        "psi_sign_changes": r.psi_sign_changes,
        "chi_sign_changes": r.chi_sign_changes,
        "final_chi": float(h.chi[-1]),
        "final_psi": float(h.psi[-1]),
        "steady_chi": r.steady_chi,
        "steady_psi": r.steady_psi,
        "detK_zero": r.detK_zero,
        "beyond_small_angles": beyond_small_angles(r.steady_chi, r.steady_psi),
        "final_beyond_small_angles": beyond_small_angles(h.chi[-1], h.psi[-1]),
        "peak_lateral_front": float(np.max(np.abs(h.forces["lateral_f"]))),
        "peak_lateral_rear": float(np.max(np.abs(h.forces["lateral_r"]))),
    }
    return r, report


def _history_csv(target, r) -> None:
    h = r.history
    m_chi = np.full_like(h.t, r.magnitude if r.moment == "lean" else 0.0)
    m_psi = np.full_like(h.t, r.magnitude if r.moment == "steer" else 0.0)
    _write_csv(
        target,
        [
            "t_s", "chi_rad", "psi_rad", "chi_dot_rad_s", "psi_dot_rad_s", "chi_ddot_rad_s2",
            "psi_ddot_rad_s2", "M_chi_Nm", "M_psi_Nm", "F_Xr_N", "F_Xf_N", "lateral_r_N",
            "lateral_f_N",
        ],
        [
            h.t, h.chi, h.psi, h.chi_dot, h.psi_dot, h.chi_ddot, h.psi_ddot, m_chi, m_psi,
            h.forces["F_Xr"], h.forces["F_Xf"], h.forces["lateral_r"], h.forces["lateral_f"],
        ],
    )  # fmt: skip


def _direction(x: float, positive: str, negative: str) -> str:
    if not math.isfinite(x):
        return "none"
    return positive if x > 0 else negative if x < 0 else "neither"


def _sign_changes(name: str, times: list[float]) -> str:
    if not times:
        return f"{name} does not change sign"
    return f"{name} changes sign at t = " + ", ".join(f"{t:.4f}" for t in times) + " s"


def _warn_not_stable(p, r) -> None:
    """The ``whipple: warning:`` line of a constant-moment run on a bicycle not self-stable."""
    if not r.stable:
        warn_line(
            f"{_name(p)} is not self-stable at {r.speed:g} m/s: "
            + (
                "det K = 0, so there is no steady state"
                if r.detK_zero
                else "the motion does not settle at K^-1 f"
            )
        )


def _cmd_response(args) -> int:
    out, plot, csv_out = _outputs(args)
    p = _load(args.bike)
    r, rep = _response_report(p, args)
    _warn_not_stable(p, r)
    what = "M_psi (steer, + turns left)" if r.moment == "steer" else "M_chi (lean, + tips right)"
    label = f"{'steady K^-1 f (rad)':<34}"
    if r.detK_zero:
        steady = [f"{label} {NO_STEADY}", f"{'final direction':<34} none (no steady state)"]
    else:
        steady = [
            f"{label} {_cell(r.steady_chi, 15, '.6g')} {_cell(r.steady_psi, 15, '.6g')}"
            + (f"  {BEYOND}" if rep["beyond_small_angles"] else ""),
            f"{'final direction':<34} {_direction(r.steady_chi, 'right', 'left'):>15} "
            f"{_direction(r.steady_psi, 'left', 'right'):>15}",
        ]
    lines = [
        f"bicycle: {_name(p)}",
        f"constant {what} = {r.magnitude:g} N m from rest at {r.speed:g} m/s for "
        f"{args.duration:g} s (Papadopoulos 1987, section V); self-stable: "
        f"{_stable_text(r.stable, r.detK_zero)}",
        f"{'quantity':<34} {'chi (lean) rad':>15} {'psi (steer) rad':>15}",
        f"{'acceleration at t=0+ (rad/s^2)':<34} {_cell(r.initial_chi_ddot, 15, '.6g')} "
        f"{_cell(r.initial_psi_ddot, 15, '.6g')}",
        f"{'initial direction':<34} {_direction(r.initial_chi_ddot, 'right', 'left'):>15} "
        f"{_direction(r.initial_psi_ddot, 'left', 'right'):>15}",
        f"{'value at end of run (rad)':<34} {_cell(rep['final_chi'], 15, '.6g')} "
        f"{_cell(rep['final_psi'], 15, '.6g')}"
        + (f"  {BEYOND}" if rep["final_beyond_small_angles"] else ""),
        *steady,
        f"sign changes: {_sign_changes('psi', r.psi_sign_changes)}; "
        f"{_sign_changes('chi', r.chi_sign_changes)}",
        "peak side force perpendicular to the wheel: front "
        f"{_fmt(rep['peak_lateral_front'], '.4g')} N, rear "
        f"{_fmt(rep['peak_lateral_rear'], '.4g')} N",
    ]
    _emit(args, rep, lines, out)
    if csv_out is not None:
        _history_csv(csv_out, r)
    if plot is not None:
        from whipple.pictures.steady_plots import plot_moment_response

        fig, (ax,) = _figure()
        plot_moment_response(r, ax=ax)
        _save(fig, plot)
    return 0


# ----------------------------------------------------------------------- sidewind


def _cmd_sidewind(args) -> int:
    from whipple.design.disturbances import (
        default_points,
        fixed_lines,
        point_force_moments,
        sidewind,
    )

    out, plot, _ = _outputs(args)
    p = _load(args.bike)
    v = parse_speeds(args.speeds)
    pts = default_points(p)
    fp = args.front_point or pts["front"]
    rp = args.rear_point or pts["rear"]
    lines_geo = fixed_lines(p)
    ay, az, a0 = lines_geo["front_line"]
    front_ahead = fp[0] - (a0 - az * fp[1]) / ay
    w = sidewind(p, v, args.front_force, fp, args.rear_force, rp)
    det_zero = np.asarray(w["detK_zero"], dtype=bool)
    everywhere = _det_k_everywhere(p)
    stable = _stable_flags(p, v) & ~det_zero
    parts = {
        "front": [float(x) for x in point_force_moments(p, args.front_force, fp, "front")],
        "rear": [float(x) for x in point_force_moments(p, args.rear_force, rp, "rear")],
    }
    mx, mp = float(w["M_chi"][0]), float(w["M_psi"][0])
    bike, wind = float(w["bike_ratio"][0]), float(w["wind_ratio"][0])
    psi_zero = bool(math.isfinite(wind) and abs(bike - wind) <= 1e-9 * max(abs(bike), 1e-12))
    report = {
        "bike": _name(p),
        "conventions": _COORDS,
        "fixed_lines": lines_geo,
        "front_force": args.front_force,
        "front_point": list(fp),
        "front_point_ahead_of_fixed_line": float(front_ahead),
        "rear_force": args.rear_force,
        "rear_point": list(rp),
        "rear_point_ahead_of_fixed_line": float(rp[0]),
        "moments_front": parts["front"],
        "moments_rear": parts["rear"],
        "M_chi": mx,
        "M_psi": mp,
        "bike_ratio": bike,
        "wind_ratio": wind,
        "steady_psi_zero": psi_zero,
        "initial_ratio": float(w["initial_ratio"][0]),
        "initial_chi_ddot": float(w["chi_ddot0"][0]),
        "initial_psi_ddot": float(w["psi_ddot0"][0]),
        "rows": [
            {
                "speed": float(vi),
                "chi": float(w["chi"][i]),
                "psi": float(w["psi"][i]),
                "detK_zero": bool(det_zero[i]),
                "self_stable": bool(stable[i]),
                "beyond_small_angles": beyond_small_angles(w["chi"][i], w["psi"][i]),
            }
            for i, vi in enumerate(v)
        ],
    }
    pp = lines_geo["P_double_prime"]
    lines = [
        f"bicycle: {_name(p)}",
        f"side forces and 'fixed lines' (Papadopoulos 1987, section V, Fig. 4); {_COORDS}",
        "rear fixed line: vertical through P_r (y = 0); front fixed line: P_f = "
        f"({_fmt(lines_geo['P_f'][0], '.4f')}, 0) to P'' = "
        + ("none (vertical steer axis)" if pp is None else f"(0, {_fmt(pp[1], '.4f')}) m"),
        f"front force {_fmt(args.front_force, 'g')} N at (y, z) = ({_fmt(fp[0], '.4f')}, "
        f"{_fmt(fp[1], '.4f')}) m, {_fmt(front_ahead, '+.4f')} m ahead of its fixed line: "
        f"M_chi = {_fmt(parts['front'][0])}, M_psi = {_fmt(parts['front'][1])} N m",
        f"rear force {_fmt(args.rear_force, 'g')} N at (y, z) = ({_fmt(rp[0], '.4f')}, "
        f"{_fmt(rp[1], '.4f')}) m, {_fmt(rp[0], '+.4f')} m ahead of its fixed line: "
        f"M_chi = {_fmt(parts['rear'][0])}, M_psi = {_fmt(parts['rear'][1])} N m",
        f"(M_chi)_w = {_fmt(mx, '.6g')} N m, (M_psi)_w = {_fmt(mp, '.6g')} N m",
        f"steady psi = 0 needs K_psichi/K_chichi = (M_psi)_w/(M_chi)_w: {_fmt(bike, '.6g')} vs "
        f"{_fmt(wind, '.6g')} -> {'yes' if psi_zero else 'no'}"
        + (
            f" (but det K = 0 at {_where_det_zero(det_zero, everywhere)}: no steady state)"
            if np.all(det_zero)
            else ""
        ),
        f"initial psi''/chi'' = {_fmt(report['initial_ratio'], '.6g')} (chi'' = "
        f"{_fmt(report['initial_chi_ddot'])}, psi'' = {_fmt(report['initial_psi_ddot'])} "
        "rad/s^2)",
        f"{'V m/s':>7} {'chi rad':>12} {'psi rad':>12} {'stable':>10}",
    ]
    for r in report["rows"]:
        lines.append(
            f"{r['speed']:7.3f} {_cell(r['chi'], 12)} {_cell(r['psi'], 12)} "
            f"{_stable_text(r['self_stable'], r['detK_zero']):>10}"
            + (f"  {BEYOND}" if r["beyond_small_angles"] else "")
        )
    lines += _det_zero_note(det_zero, everywhere)
    _emit(args, report, lines, out)
    if plot is not None:
        from whipple.pictures.steady_plots import plot_fixed_lines

        fig, (ax,) = _figure(height=5.0)
        plot_fixed_lines(lines_geo, {"front": fp, "rear": rp}, ax=ax)
        _save(fig, plot)
    return 0


# ------------------------------------------------------------------ misalignment


def _cmd_misalignment(args) -> int:
    from whipple.design.disturbances import misalignment

    out, _, _ = _outputs(args)
    p = _load(args.bike)
    v = parse_speeds(args.speeds)
    m = misalignment(p, v, offset=args.offset, toe=args.toe)
    det_zero = np.asarray(m["detK_zero"], dtype=bool)
    stable = _stable_flags(p, v) & ~det_zero
    report = {
        "bike": _name(p),
        "conventions": _COORDS,
        "offset": args.offset,
        "toe": args.toe,
        "straight_psi": float(m["straight_psi"][0]),
        "straight_chi": float(m["straight_chi"][0]),
        "straight_M_psi": float(m["straight_M_psi"][0]),
        "straight_M_psi_lean": float(m["straight_M_psi_lean"][0]),
        "straight_M_psi_load": float(m["straight_M_psi_load"][0]),
        "straight_beyond_small_angles": beyond_small_angles(
            m["straight_psi"][0], m["straight_chi"][0]
        ),
        "rows": [
            {
                "speed": float(vi),
                "free_chi": float(m["free_chi"][i]),
                "free_psi": float(m["free_psi"][i]),
                "free_curvature": float(m["free_curvature"][i]),
                "detK_zero": bool(det_zero[i]),
                "self_stable": bool(stable[i]),
                "beyond_small_angles": beyond_small_angles(m["free_chi"][i], m["free_psi"][i]),
            }
            for i, vi in enumerate(v)
        ],
    }
    lines = [
        f"bicycle: {_name(p)}",
        f"misalignment (Papadopoulos 1987, section V): front contact {args.offset:g} m to the "
        f"right, front wheel toe {args.toe:g} rad to the left; {_COORDS}",
        f"ridden straight: (a) psi = {_fmt(report['straight_psi'], '.6g')} rad, (b) chi = "
        f"{_fmt(report['straight_chi'], '.6g')} rad, (c) rider's M_psi = "
        f"{_fmt(report['straight_M_psi'], '.6g')} N m (from the lean "
        f"{_fmt(report['straight_M_psi_lean'], '.5g')}, from the offset load "
        f"{_fmt(report['straight_M_psi_load'], '.5g')})"
        + (f" {BEYOND}" if report["straight_beyond_small_angles"] else ""),
        "hands off, steady (reached only where self-stable):",
        f"{'V m/s':>7} {'chi rad':>12} {'psi rad':>12} {'curv 1/m':>12} {'stable':>10}",
    ]
    for r in report["rows"]:
        lines.append(
            f"{r['speed']:7.3f} {_cell(r['free_chi'], 12)} {_cell(r['free_psi'], 12)} "
            f"{_cell(r['free_curvature'], 12)} "
            f"{_stable_text(r['self_stable'], r['detK_zero']):>10}"
            + (f"  {BEYOND}" if r["beyond_small_angles"] else "")
        )
    lines += _det_zero_note(det_zero, _det_k_everywhere(p))
    _emit(args, report, lines, out)
    return 0


# ----------------------------------------------------------------------- tricycle


def _history(spec: str, t_end: float, n: int):
    from whipple.design.steady import sampled_history, sine_history, smooth_ramp

    kind, _, rest = spec.partition(":")
    if kind in ("ramp", "sine"):
        try:
            a, b = (float(x) for x in rest.split(","))
        except ValueError:
            raise ValueError(
                f"steer-history: expected {kind}:AMPLITUDE_RAD,"
                f"{'RISE_S' if kind == 'ramp' else 'FREQ_HZ'}, got {spec!r}"
            ) from None
        if not math.isfinite(a):
            raise ValueError(f"steer-history: amplitude must be finite, got {spec!r}")
        t = np.linspace(0.0, t_end, n)
        f = smooth_ramp if kind == "ramp" else sine_history
        return (t, *f(t, a, b))
    try:
        with open(spec, encoding="utf-8") as fh:
            rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    except OSError as exc:
        raise ValueError(
            f"steer-history: not ramp:A,T, sine:A,F or a readable CSV file: {spec!r} "
            f"({exc.strerror or exc})"
        ) from None
    try:
        if rows and not _isnum(rows[0][0]):
            rows = rows[1:]
        data = np.array([[float(r[0]), float(r[1])] for r in rows])
    except (ValueError, IndexError):
        raise ValueError(f"steer-history: {spec} must have two numeric columns t,psi") from None
    if data.ndim != 2 or data.shape[0] < 4:
        raise ValueError(f"steer-history: {spec} needs at least 4 rows of t,psi")
    return (data[:, 0], *sampled_history(data[:, 0], data[:, 1]))


def _root(z: complex) -> str:
    """A complex root in 22 characters: real part, signed imaginary part, ``j``."""
    im = _fmt(abs(z.imag), ".4g")
    sign = "-" if z.imag < 0 and im != "0" else "+"
    return f"{_cell(z.real, 10, '.4g')}{(sign + im).rjust(10)}j".rjust(22)


def _isnum(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def _every_speed(ranges) -> bool:
    """One open interval ``(0, ∞)``: stable at every (forward or backward) speed."""
    return len(ranges) == 1 and ranges[0][0] == 0.0 and not math.isfinite(ranges[0][1])


def _tricycle_ranges_text(ranges, word: str, unit: str) -> str:
    if not ranges:
        return f"stable at no {word} speed"
    if _every_speed(ranges):
        return f"stable at every {word} speed (0 < |V| < ∞; not at V = 0 itself)"
    text = ", ".join(
        f"{'above 0' if lo == 0.0 else _fmt(lo, '.6f')} to {_fmt(hi, '.6f')}" for lo, hi in ranges
    )
    return f"{text} {unit}"


def _tricycle_rest_text(rng) -> str:
    r = complex(rng["rest_roots"][0])
    what = {
        "undamped oscillation": f"the steer oscillates undamped (roots +-{abs(r):.4g}j 1/s): "
        "stable but not asymptotically",
        "neutral": "K_psipsi = 0 as well (a double zero root): the steer is neutral and drifts, "
        "not stable",
        "unstable": f"K_psipsi < 0 (roots +-{abs(r):.4g} 1/s): the steer falls over, unstable",
    }[rng["rest"]]
    return f"at rest (V = 0): C_psipsi = 0, no steer damping; {what}"


def _cmd_tricycle(args) -> int:
    from whipple.design.steady import tricycle, tricycle_ranges, tricycle_torque

    out, plot, csv_out = _outputs(args)
    p = _load(args.bike)
    v = parse_speeds(args.speeds, allow_negative=True)
    tri = tricycle(p, v)
    rng = tricycle_ranges(p)
    if not 4 <= args.samples <= 100_000:
        raise ValueError(f"samples: must be between 4 and 100000, got {args.samples}")
    t, psi, dpsi, ddpsi = _history(args.steer_history, args.duration, args.samples)
    mom = tricycle_torque(p, args.speed, psi, dpsi, ddpsi)
    report = {
        "bike": _name(p),
        "conventions": _COORDS,
        "M_psipsi": rng["M_psipsi"],
        "C_psipsi_poly": rng["C_poly"],
        "K_psipsi_poly": rng["K_poly"],
        "forward_ranges": rng["forward"],
        "backward_ranges": rng["backward"],
        "stable_every_forward_speed": _every_speed(rng["forward"]),
        "stable_every_backward_speed": _every_speed(rng["backward"]),
        "rest": rng["rest"],
        "rest_roots": [complex(x) for x in rng["rest_roots"]],
        "rest_asymptotically_stable": False,
        "rows": [
            {
                "speed": float(vi),
                "C_psipsi": float(tri.C[i]),
                "K_psipsi": float(tri.K[i]),
                "roots": [complex(x) for x in tri.eigenvalues[i]],
                "stable": bool(tri.stable[i]),
            }
            for i, vi in enumerate(v)
        ],
        "history": {
            "spec": args.steer_history,
            "speed": args.speed,
            "peak_M_psi": float(np.max(np.abs(mom["M_psi"]))),
            "peak_M_chi": float(np.max(np.abs(mom["M_chi"]))),
            "final_psi": float(psi[-1]),
            "final_M_psi": float(mom["M_psi"][-1]),
            "final_M_chi": float(mom["M_chi"][-1]),
        },
    }
    hist = report["history"]
    lines = [
        f"bicycle: {_name(p)}",
        f"tricycle: steer equation with chi = 0 (Papadopoulos 1987, Appendix B); {_COORDS}",
        f"M_psipsi = {_fmt(rng['M_psipsi'], '.6g')} kg m^2, C_psipsi = "
        f"{_poly_text(rng['C_poly'])} (N m s/rad), K_psipsi = {_poly_text(rng['K_poly'])} "
        "(N m/rad; V in m/s)",
        "hands-off stable forward: "
        + _tricycle_ranges_text(rng["forward"], "forward", "m/s")
        + "; backward (shopping cart): "
        + _tricycle_ranges_text(rng["backward"], "backward", "m/s of backward speed"),
        _tricycle_rest_text(rng),
        f"{'V m/s':>8} {'C Nms/rad':>11} {'K Nm/rad':>11} {'root 1 1/s':>22} "
        f"{'root 2 1/s':>22} {'stable':>6}",
    ]
    for i, r in enumerate(report["rows"]):
        r1, r2 = tri.eigenvalues[i]
        lines.append(
            f"{r['speed']:8.3f} {_cell(r['C_psipsi'], 11)} {_cell(r['K_psipsi'], 11)} "
            f"{_root(r1)} {_root(r2)} {'yes' if r['stable'] else 'no':>6}"
        )
    lines.append(
        f"lean-free turn {args.steer_history} at {args.speed:g} m/s: peak |M_psi| = "
        f"{_fmt(hist['peak_M_psi'])} N m, peak |M_chi| = {_fmt(hist['peak_M_chi'])} N m; at "
        f"the end psi = {_fmt(hist['final_psi'])} rad, M_psi = {_fmt(hist['final_M_psi'])} "
        f"N m, M_chi = {_fmt(hist['final_M_chi'])} N m"
    )
    _emit(args, report, lines, out)
    if csv_out is not None:
        _write_csv(
            csv_out,
            ["t_s", "psi_rad", "psi_dot_rad_s", "psi_ddot_rad_s2", "M_psi_Nm", "M_chi_Nm"],
            [t, psi, dpsi, ddpsi, mom["M_psi"], mom["M_chi"]],
        )
    if plot is not None:
        from whipple.pictures.steady_plots import plot_tricycle_roots, plot_tricycle_torque

        fig, (a1, a2) = _figure(2)
        plot_tricycle_roots(v, tri.eigenvalues, ax=a1)
        plot_tricycle_torque(t, psi, mom, ax=a2)
        _save(fig, plot)
    return 0


# -------------------------------------------------------------------- side forces


def _cmd_side_forces(args) -> int:
    from whipple.design.steady import steady_side_forces

    out, plot, csv_out = _outputs(args)
    p = _load(args.bike)
    v = parse_speeds(args.speeds)
    f = steady_side_forces(p, v, args.steer)
    r, _ = _response_report(p, args)
    h = r.history
    keys = ["chi", "F_Xr", "F_Xf", "lateral_r", "lateral_f", "lateral_r_printed"]
    keys += ["lateral_f_printed", "total", "m_a"]
    rows = [
        {
            "speed": float(vi),
            **{k: float(f[k][i]) for k in keys},
            "beyond_small_angles": beyond_small_angles(f["chi"][i], args.steer),
        }
        for i, vi in enumerate(v)
    ]
    peaks = {}
    for k in ("F_Xr", "F_Xf", "lateral_r", "lateral_f"):
        i = int(np.argmax(np.abs(h.forces[k])))
        peaks[k] = {"value": float(h.forces[k][i]), "t": float(h.t[i])}
    angles = {}
    for k, x in (("chi", h.chi), ("psi", h.psi)):
        i = int(np.argmax(np.abs(x)))
        angles[k] = {"value": float(x[i]), "t": float(h.t[i])}
    transient_beyond = beyond_small_angles(angles["chi"]["value"], angles["psi"]["value"])
    report = {
        "bike": _name(p),
        "conventions": _COORDS,
        "steer": args.steer,
        "rows": rows,
        "transient": {
            "speed": r.speed,
            "moment": r.moment,
            "magnitude": r.magnitude,
            "duration": args.duration,
            "self_stable": r.stable,
            "detK_zero": r.detK_zero,
            "peaks": peaks,
            "peak_angles": angles,
            "beyond_small_angles": transient_beyond,
            "final": {
                k: float(h.forces[k][-1]) for k in ("F_Xr", "F_Xf", "lateral_r", "lateral_f")
            },
        },
    }
    lines = [
        f"bicycle: {_name(p)}",
        "wheel side forces (Papadopoulos 1987, Appendix B; eqs. (1), (2b)); "
        f"{_COORDS}; lateral = perpendicular to the wheel (Fig. A7 loads)",
        f"steady balanced turn with psi = {args.steer:g} rad:",
        f"{'V m/s':>7} {'chi rad':>10} {'F_Xr N':>10} {'F_Xf N':>10} {'lat_r N':>10} "
        f"{'lat_f N':>10} {'sum N':>10} {'m_t a N':>10}",
    ]
    for row in rows:
        lines.append(
            f"{row['speed']:7.3f} "
            + " ".join(_cell(row[k], 10, ".4g") for k in ("chi", "F_Xr", "F_Xf"))
            + " "
            + " ".join(_cell(row[k], 10, ".4g") for k in ("lateral_r", "lateral_f", "total"))
            + f" {_cell(row['m_a'], 10, '.4g')}"
            + (f"  {BEYOND}" if row["beyond_small_angles"] else "")
        )
    what = "M_psi" if r.moment == "steer" else "M_chi"
    lines.append(
        f"transient: constant {what} = {r.magnitude:g} N m at {r.speed:g} m/s for "
        f"{args.duration:g} s; peaks: "
        + ", ".join(f"{k} {_fmt(d['value'], '.4g')} N at {d['t']:.3f} s" for k, d in peaks.items())
    )
    lines.append(
        f"transient: self-stable: {_stable_text(r.stable, r.detK_zero)}; largest angles: "
        + ", ".join(
            f"{k} {_fmt(d['value'], '.4g')} rad at {d['t']:.3f} s" for k, d in angles.items()
        )
        + (f"  {BEYOND}" if transient_beyond else "")
    )
    _warn_not_stable(p, r)
    _emit(args, report, lines, out)
    if csv_out is not None:
        _history_csv(csv_out, r)
    if plot is not None:
        from whipple.pictures.steady_plots import plot_side_force_history, plot_side_forces

        fig, (a1, a2) = _figure(2)
        plot_side_forces(v, f, args.steer, ax=a1)
        plot_side_force_history(h.t, h.forces, ax=a2)
        a2.set_title(f"Transient: constant {what} = {r.magnitude:g} N m at {r.speed:g} m/s")
        _save(fig, plot)
    return 0


# --------------------------------------------------------------------- lean-steer


def _skate(text: str):
    from whipple.design.disturbances import skateboard

    try:
        vals = [float(x) for x in text.split(",")]
    except ValueError:
        vals = []
    if not 3 <= len(vals) <= 6:
        raise ValueError(
            "skateboard: expected MASS,HEIGHT,SPACING[,AHEAD[,ROLL_GYR[,YAW_GYR]]] "
            f"(kg, m, m, m, m, m), got {text!r}"
        )
    m, h, L, *rest = vals
    ahead, kx, kz = [*rest, 0.0, 0.0, 0.0][:3]
    return skateboard(m, h, L, roll_gyration=kx, yaw_gyration=kz, ahead=ahead)


def _cmd_lean_steer(args) -> int:
    from whipple.design.disturbances import lean_steer, lean_steer_gains, lean_steer_ranges

    out, plot, _ = _outputs(args)
    if args.skateboard:
        p, name = _skate(args.skateboard), f"skateboard {args.skateboard}"
    else:
        p = _load(args.bike)
        name = _name(p)
    v = parse_speeds(args.speeds)
    ls = lean_steer(p, v, args.gain)
    ranges = lean_steer_ranges(p, args.gain)
    gains = lean_steer_gains(p, v)
    report = {
        "bike": name,
        "conventions": _COORDS + "; steer law psi = -k0 chi",
        "gain": args.gain,
        "stable_ranges": ranges,
        "rows": [
            {
                "speed": float(vi),
                "a": float(ls.a[i]),
                "b": float(ls.b[i]),
                "c": float(ls.c[i]),
                "roots": [complex(x) for x in ls.eigenvalues[i]],
                "stable": bool(ls.stable[i]),
                "stable_gains": gains[i],
                "steer_moment_coefficients": [float(ls.a_s[i]), float(ls.b_s[i]), float(ls.c_s[i])],
            }
            for i, vi in enumerate(v)
        ],
    }
    lines = [
        f"bicycle: {name}",
        f"steer law psi = -k0 chi with k0 = {args.gain:g} (Papadopoulos 1987, section IV, "
        "Appendix B): reduced lean equation a chi'' + b chi' + c chi = M_chi",
        f"stable for V in {_ranges_text(ranges)} m/s" if ranges else "stable at no speed",
        f"{'V m/s':>7} {'a kg m2':>10} {'b Nms/rad':>10} {'c Nm/rad':>10} {'stable':>6} "
        f"{'stabilising k0 (rad/rad)':>30}",
    ]
    for r in report["rows"]:
        lines.append(
            f"{r['speed']:7.3f} {_cell(r['a'], 10)} {_cell(r['b'], 10)} {_cell(r['c'], 10)} "
            f"{'yes' if r['stable'] else 'no':>6} "
            f"{_ranges_text(r['stable_gains'], 4) or 'no k0 stabilises':>30}"
        )
    _emit(args, report, lines, out)
    if plot is not None:
        from whipple.pictures.steady_plots import plot_lean_steer_gains

        fig, (ax,) = _figure()
        plot_lean_steer_gains(v, gains, args.gain, ax=ax)
        _save(fig, plot)
    return 0


# ------------------------------------------------------------------------ parsers


def _common(p, *, speeds: str | None = None, plot: bool = True, bike: bool = True) -> None:
    if bike:
        p.add_argument(
            "--bike",
            required=True,
            help="built-in name or parameter file (anything `whipple stability --bike` takes)",
        )
    if speeds is not None:
        p.add_argument("--speeds", default=speeds, help="speeds in m/s: 1,2,3 or start:stop:count")
    p.add_argument("--json", action="store_true", help="print one JSON object, not the table")
    p.add_argument("--out", help="also write the JSON object to this .json file")
    if plot:
        p.add_argument("--plot", help="figure: .png, .svg or .pdf")


def _response_options(p, csv_help: str, duration: float = 30.0) -> None:
    p.add_argument("--speed", type=speed_value, default=5.0, help="forward speed (m/s)")
    p.add_argument(
        "--moment",
        choices=("steer", "lean"),
        default="steer",
        help="constant steer moment M_psi or lean moment M_chi",
    )
    p.add_argument(
        "--magnitude",
        type=_finite_float,
        default=1.0,
        help="moment in N m (M_psi > 0 turns the handlebar left, M_chi > 0 tips right)",
    )
    p.add_argument("--duration", type=_positive_float, default=duration, help="time integrated (s)")
    p.add_argument("--csv", help=csv_help)


def add_study_parsers(sub) -> None:
    """Register the Section V / Appendix B study subcommands on ``design``'s subparsers."""
    p = sub.add_parser("steady", help="steady turning against speed (section V)")
    _common(p, speeds="0:10:21")
    p.set_defaults(func=_cmd_steady)

    p = sub.add_parser("response", help="response from rest to a constant steer/lean moment")
    _common(p)
    _response_options(p, "history as CSV (.csv, or - for standard output)")
    p.set_defaults(func=_cmd_response)

    p = sub.add_parser("sidewind", help="side forces and the 'fixed lines' (section V, Fig. 4)")
    _common(p, speeds="3:8:6")
    p.add_argument("--front-force", type=_finite_float, default=10.0, help="N, + to the right")
    p.add_argument("--front-point", type=_point, help="y,z (m) from P_r; default front mass centre")
    p.add_argument("--rear-force", type=_finite_float, default=40.0, help="N, + to the right")
    p.add_argument("--rear-point", type=_point, help="y,z (m) from P_r; default rear mass centre")
    p.set_defaults(func=_cmd_sidewind)

    p = sub.add_parser("misalignment", help="offset or toed front wheel (section V)")
    _common(p, speeds="3:8:6", plot=False)
    p.add_argument(
        "--offset", type=_finite_float, default=0.01, help="front contact to the right (m)"
    )
    p.add_argument(
        "--toe", type=_finite_float, default=0.0, help="front wheel toe to the left (rad)"
    )
    p.set_defaults(func=_cmd_misalignment)

    p = sub.add_parser("tricycle", help="steer equation with chi = 0, forward and backward")
    _common(p, speeds="-8:8:17")
    p.add_argument(
        "--steer-history",
        default="ramp:0.1,1",
        help="ramp:A,T (minimum-jerk ramp to A rad in T s), sine:A,F (A rad at F Hz) or a CSV "
        "file of t (s), psi (rad)",
    )
    p.add_argument(
        "--speed", type=_finite_float, default=3.0, help="speed of the history (m/s, < 0 back)"
    )
    p.add_argument(
        "--duration", type=_positive_float, default=3.0, help="built-in history length (s)"
    )
    p.add_argument("--samples", type=int, default=601, help="built-in history samples")
    p.add_argument("--csv", help="moments along the history (.csv, or -)")
    p.set_defaults(func=_cmd_tricycle)

    p = sub.add_parser("side-forces", help="wheel side forces: steady turn and transient")
    _common(p, speeds="1:10:10")
    p.add_argument("--steer", type=_finite_float, default=0.01, help="steady-turn psi (rad)")
    _response_options(p, "transient history as CSV (.csv, or -)", duration=5.0)
    p.set_defaults(func=_cmd_side_forces)

    p = sub.add_parser("lean-steer", help="steer law psi = -k0 chi: stable speeds and gains")
    who = p.add_mutually_exclusive_group(required=True)
    who.add_argument("--bike", help="built-in name or parameter file")
    who.add_argument(
        "--skateboard",
        help="MASS,HEIGHT,SPACING[,AHEAD[,ROLL_GYR[,YAW_GYR]]] (kg, m): a skateboard about "
        "P_r^im (Appendix B)",
    )
    _common(p, speeds="0.5:10:20", bike=False)
    p.add_argument("--gain", type=_finite_float, required=True, help="k0 (rad steer / rad lean)")
    p.set_defaults(func=_cmd_lean_steer)
