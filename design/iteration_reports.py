"""Reports of ``whipple design sensitivity`` and ``whipple design optimise`` as objects.

Papadopoulos (1987), section IV, program (c): the sensitivity of the stable speed range
to each input value (:func:`sensitivity_report`) and iteration to a more stable design
(:func:`optimise_report`). Each returns a frozen dataclass whose ``to_json()`` is the
object ``--json`` prints, whose ``lines()`` are the readable lines the command prints,
and whose ``warnings()`` are its one-line warnings (range ends above the physical speed
limit, failed finite-difference checks).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from whipple.errors import InputError

__all__ = [
    "LEVEL_WORDS",
    "OptimiseReport",
    "SensitivityReport",
    "optimise_report",
    "optimise_settings",
    "sensitivity_report",
]

#: What each level's parameters are, in the text output.
LEVEL_WORDS = {
    "benchmark": "25 benchmark parameters (Meijaard 2007 Table 1) and g",
    "assemblies17": "17 per-assembly parameters (Papadopoulos 1987) and g",
    "design": "F1 physical design entries",
}


def _fmt(x: float, spec: str = ".5g") -> str:
    """``x`` in ``spec``; ``∞`` for +inf, ``-`` for NaN, and ``0`` never ``-0``."""
    if math.isinf(x) and x > 0:
        return "∞"
    if not math.isfinite(x):
        return "-"
    text = format(x + 0.0, spec)  # + 0.0 turns -0.0 into 0.0
    if text.startswith("-") and float(text) == 0.0:
        text = text[1:]  # a tiny negative number rounded to zero ("-0.000")
    return text


def _test(name: str | None) -> str:
    """A limiting test's name, ``-`` where there is none (no such end)."""
    return name or "-"


def _range_text(low: float, high: float, lt, ht) -> str:
    if not math.isfinite(low):
        return "nowhere stable"
    top = "∞ (no upper limit)" if math.isinf(high) else f"{high:.6f} m/s ({_test(ht)})"
    return f"{low:.6f} m/s ({_test(lt)}) to {top}"


def _range_index(level, number: int | None) -> tuple[int, list]:
    """0-based index of ``--range N`` (1-based; default 1, the lowest) and every range."""
    from whipple.design.sensitivity import all_ranges

    ranges = all_ranges(level.benchmark_values())
    if not ranges:
        raise InputError(f"--bike: {level.name} is nowhere self-stable; no stable range")
    n = 1 if number is None else number
    if n > len(ranges):
        raise InputError(
            f"--range: {level.name} has {len(ranges)} stable range(s), got --range {n}"
        )
    return n - 1, ranges


def _ranges_lines(index: int, ranges: list, chosen: bool) -> list[str]:
    """Which stable range is used and the others (text output)."""
    if len(ranges) == 1:
        return []
    how = "chosen by --range" if chosen else "the lowest; --range N chooses another"
    others = "; ".join(
        f"{i + 1}: {_range_text(r.low, r.high, r.low_test, r.high_test)}"
        for i, r in enumerate(ranges)
        if i != index
    )
    return [
        f"range used: {index + 1} of {len(ranges)} stable ranges ({how}); other ranges: {others}"
    ]


def _beyond_warning(ends: list) -> list[str]:
    """The warning for range ends above ``PHYSICAL_SPEED_LIMIT`` (stability's wording)."""
    from whipple.linear.stability import PHYSICAL_SPEED_LIMIT

    big = sorted(
        {x for e in ends for x in (e.low, e.high) if math.isfinite(x) and x > PHYSICAL_SPEED_LIMIT}
    )
    if not big:
        return []
    return [
        f"stable range end(s) {', '.join(f'{x:.4g}' for x in big)} m/s lie above the "
        f"physical speed limit of {PHYSICAL_SPEED_LIMIT:g} m/s (no air drag, tyre slip "
        "or frame flexibility in the model): true of the equations only"
    ]


# -------------------------------------------------------------------- sensitivity


@dataclass(frozen=True, eq=False)
class SensitivityReport:
    """The sensitivity of one stable range to each parameter (``design sensitivity``).

    Attributes
    ----------
    level : whipple.design.parameterisation.Level
        The input at its level (its parameters, units and origin).
    range_index : int
        Which stable range, 0 = the lowest.
    range_chosen : bool
        Whether the range was chosen (``--range``) rather than the default.
    table : whipple.design.sensitivity.SensitivityTable
        The derivatives of the ends (m/s per unit of each parameter) and elasticities.
    """

    level: Any
    range_index: int
    range_chosen: bool
    table: Any

    def to_json(self) -> dict:
        """The ``--json`` object (:meth:`SensitivityTable.as_dict`; SI units)."""
        return self.table.as_dict()

    def csv_text(self) -> str:
        """The table as CSV (:func:`whipple.design.sensitivity.to_csv`)."""
        from whipple.design.sensitivity import to_csv

        return to_csv(self.table.rows)

    @property
    def title(self) -> str:
        """The figure's title."""
        return f"Sensitivity of the stable range: {self.level.name} ({self.level.kind})"

    def warnings(self) -> list[str]:
        """One-line warnings: range ends beyond the physical limit, failed fd checks."""
        table = self.table
        out = _beyond_warning([table.ends])
        failed = table.fd_failures()
        if failed:
            name, end, err = table.worst_fd()
            text = (
                f"finite-difference check failed for {len(failed)} of {len(table.rows)} rows "
                f"(largest relative difference {err:.1e}, d {end}/d {name})"
            )
            if table.beyond_physical_limit:
                text += (
                    "; the ends lie beyond the physical speed limit, where they are roots of "
                    "nearly cancelling coefficients and the central differences are rounding "
                    "noise"
                )
            for end_name, tests in table.kinks.items():
                text += (
                    f"; at the {end_name} end the roots of {', '.join(tests)} coincide to 1e-6 "
                    "(at or next to a kink, where the limiting test switches: one-sided "
                    "derivatives)"
                )
            out.append(text)
        return out

    def lines(self) -> list[str]:
        """The readable table of ``whipple design sensitivity`` (one string per line)."""
        from whipple.design.sensitivity import NOISE_RTOL, negligible

        level, table = self.level, self.table
        e, rows = table.ends, table.rows
        failed = table.fd_failures()
        width = max([len(r.name) for r in rows] + [9])
        lines = [
            f"bicycle: {level.name} ({level.origin}); level {level.kind}: "
            f"{LEVEL_WORDS[level.kind]}",
            f"stable range: {_range_text(e.low, e.high, e.low_test, e.high_test)}, width "
            f"{_fmt(e.width, '.6f')} m/s"
            + (" [beyond the physical speed limit]" if table.beyond_physical_limit else ""),
            *_ranges_lines(self.range_index, table.ranges, self.range_chosen),
            "per unit: dv/dq in (m/s) per unit of q; elasticity: (q/v) dv/dq, dimensionless "
            "(v the end, or the width); '-': q = 0 or no such end",
            (
                "derivatives: exact (implicit differentiation, complex step through the "
                "whole-bicycle totals)"
                if level.kind == "assemblies17"
                else "derivatives: exact (implicit differentiation, complex step) x "
                f"conversion Jacobian ({table.jacobian})"
            )
            + "; 'fd ok': whether central differences agree; largest relative difference "
            f"{table.max_fd_error():.1e}"
            + (f" ({len(failed)} of {len(rows)} rows disagree)" if failed else ""),
            f"0: an entry whose effect |dv/dq| |q| (1 unit of q when q = 0) is below "
            f"{NOISE_RTOL:g} of the largest in its column is rounding noise, shown as 0 "
            "(CSV and JSON keep the full values)",
            f"{'':>{width}} {'':>7} {'':>10} | {'per unit ((m/s)/unit)':^38} | "
            f"{'elasticity (-)':^26} |",
            f"{'parameter':>{width}} {'unit':>7} {'value':>10} | {'d low/dq':>12} "
            f"{'d high/dq':>12} {'d width/dq':>12} | {'low':>8} {'high':>8} {'width':>8} | "
            f"{'fd ok':>5}",
        ]
        for r, noise in zip(rows, negligible(rows), strict=True):

            def cell(
                d: float, el: float, col: str, noise: frozenset[str] = noise
            ) -> tuple[str, str]:
                if col in noise:
                    return "0", "0.000" if math.isfinite(el) else "-"
                return _fmt(d), _fmt(el, ".3f")

            (dl, el), (dh, eh), (dw, ew) = (
                cell(r.d_low, r.el_low, "d_low"),
                cell(r.d_high, r.el_high, "d_high"),
                cell(r.d_width, r.el_width, "d_width"),
            )
            lines.append(
                f"{r.name:>{width}} {r.unit:>7} {_fmt(r.value, '10.4g')} | {dl:>12} "
                f"{dh:>12} {dw:>12} | {el:>8} {eh:>8} {ew:>8} | "
                f"{'yes' if r.fd_ok() else 'NO':>5}"
            )
        return lines


def sensitivity_report(
    spec: str, level: str | None = None, range_number: int | None = None
) -> SensitivityReport:
    """Sensitivity of a stable range to each input value: ``whipple design sensitivity``.

    Parameters
    ----------
    spec : str
        A built-in name, benchmark parameter file, 17 per-assembly file or F1 design
        (:func:`whipple.design.parameterisation.resolve`).
    level : {None, 'benchmark'}
        ``benchmark``: differentiate by the 26 benchmark parameters whatever the input.
    range_number : int, optional
        Which stable range, 1 = the lowest (the default).

    Returns
    -------
    SensitivityReport

    Raises
    ------
    InputError
        ``--bike: ...`` where nowhere self-stable, ``--range: ...`` beyond the number of
        ranges; the loaders' errors otherwise.
    """
    from whipple.design.parameterisation import resolve
    from whipple.design.sensitivity import sensitivity_table

    lv = resolve(spec, level)
    index, _ = _range_index(lv, range_number)
    return SensitivityReport(
        lv, index, range_number is not None, sensitivity_table(lv, range_index=index)
    )


# ----------------------------------------------------------------------- optimise


def optimise_settings(
    config: str | None = None,
    vary: Sequence[str] | None = None,
    objective: str | None = None,
    steps: int | None = None,
    target: str | None = None,
    min_width: float | None = None,
    vcap: float | None = None,
) -> dict:
    """Options over the ``config`` file's ``[optimise]`` table over the defaults.

    Parameters
    ----------
    config : str, optional
        A TOML file with an ``[optimise]`` table.
    vary : sequence of str, optional
        ``NAME[=LO:HI]`` design variables (bounds in the variable's unit).
    objective : str, optional
        One of :data:`whipple.design.optimise.OBJECTIVES` (default ``widen``).
    steps : int, optional
        Most L-BFGS-B iterations (default 30).
    target : str, optional
        ``LO:HI`` target speeds (m/s) of the ``cover`` objective.
    min_width : float, optional
        Smallest stable width kept (m/s; default 0.5).
    vcap : float, optional
        Cap on the high end (m/s; default 10).

    Returns
    -------
    dict
        ``vary``, ``option`` (what named the variables, for messages), ``objective``,
        ``steps``, ``target`` ((lo, hi) m/s or None), ``min_width``, ``vcap``.
    """
    from whipple.design.optimise import load_config, parse_range, parse_vary

    cfg = load_config(config) if config else {}
    option = f"--config: {config} [optimise] vary" if config else "--vary"
    bounds = cfg.get("vary")
    if vary:
        bounds, option = parse_vary(vary, "--vary"), "--vary"
    tgt = cfg.get("target")
    if target is not None:
        tgt = parse_range(target, "--target", "LO:HI (m/s)")
    return {
        "vary": bounds,
        "option": option,
        "objective": objective or cfg.get("objective", "widen"),
        "steps": steps or cfg.get("steps", 30),
        "target": tgt,
        "min_width": min_width if min_width is not None else cfg.get("min_width", 0.5),
        "vcap": vcap if vcap is not None else cfg.get("vcap", 10.0),
    }


@dataclass(frozen=True, eq=False)
class OptimiseReport:
    """An optimised design and its log (``whipple design optimise``).

    Attributes
    ----------
    level : whipple.design.parameterisation.Level
        The starting input at its level.
    settings : dict
        :func:`optimise_settings` (speeds in m/s).
    range_index : int
        Which stable range, 0 = the lowest.
    range_chosen : bool
        Whether the range was chosen rather than the default.
    ranges : list of Ends
        Every stable range of the start (m/s).
    result : whipple.design.optimise.OptimisationResult
        The optimiser's result: steps, final design, bounds, message.
    """

    level: Any
    settings: dict
    range_index: int
    range_chosen: bool
    ranges: list
    result: Any

    def log(self) -> list[str]:
        """The log: written as comments in the TOML; all but its first line are printed."""
        res, s, level = self.result, self.settings, self.level
        names = list(res.bounds)
        first, final = res.steps[0], res.final
        units = level.units
        bound_txt = ", ".join(
            f"{k} ({res.on_bound[k]} "
            f"{res.bounds[k][0 if res.on_bound[k] == 'lower' else 1]:.6g} {units[k]})"
            for k in names
            if k in res.on_bound
        )
        log = [
            f"optimised by whipple design optimise --objective {s['objective']} --steps "
            f"{s['steps']} from {level.name} ({level.origin}), level {level.kind}",
            f"objective: {res.objective}: {res.as_dict()['objective_description']}"
            + (f"; target {s['target'][0]:g}-{s['target'][1]:g} m/s" if s["target"] else "")
            + f"; min_width {s['min_width']:g} m/s; vcap {s['vcap']:g} m/s",
            "variables: "
            + ", ".join(
                f"{k} in [{_fmt(lo, '.6g')}, {_fmt(hi, '.6g')}] {units[k]}"
                for k, (lo, hi) in res.bounds.items()
            ),
            f"scipy: {res.message}",
            *_ranges_lines(self.range_index, self.ranges, self.range_chosen),
            f"start: {_range_text(first.low, first.high, first.low_test, first.high_test)}",
            f"final: {_range_text(final.low, final.high, final.low_test, final.high_test)}"
            + "".join(
                f"; at the {end} end the roots of {', '.join(t)} coincide to 1e-6 (a kink of "
                "the objective)"
                for end, t in res.kinks.items()
            ),
            f"ended on a bound: {bound_txt or 'none'}",
            "step  low(m/s) test  high(m/s) test  objective  "
            + "  ".join(names)
            + ("  (NM: a Nelder-Mead step)" if res.fallback.get("used") else ""),
        ]
        for st in res.steps:
            vals = "  ".join(_fmt(st.values[k], ".6g") for k in names)
            log.append(
                f"{st.iteration:4d}  {_fmt(st.low, '.6f')} {_test(st.low_test)}  "
                f"{_fmt(st.high, '.6f')} "
                f"{_test(st.high_test if math.isfinite(st.high) else None)}"
                f"  {_fmt(st.objective, '.6f')}  {vals}"
                + ("  NM" if st.method == "Nelder-Mead" else "")
            )
        return log

    def lines(self) -> list[str]:
        """The readable lines the command prints (the log without its first line)."""
        return self.log()[1:]

    def to_toml(self) -> str:
        """The best design at the input's level, the log as comments."""
        assert self.result.level is not None
        return self.result.level.to_toml(self.log())

    def to_json(self, out: str = "-") -> dict:
        """The ``--json`` object (SI units; speeds in m/s).

        Parameters
        ----------
        out : str
            Where the design was written (its ``out`` key; ``-`` for standard output).
        """
        s = self.settings
        doc = self.result.as_dict(min_width=s["min_width"], vcap=s["vcap"])
        doc["settings"]["target"] = list(s["target"]) if s["target"] else None
        doc["settings"]["steps"] = s["steps"]
        doc["out"] = out
        return doc

    def warnings(self) -> list[str]:
        """One-line warnings: start or final range ends beyond the physical speed limit."""
        res = self.result
        cls = type(self.ranges[0])
        return _beyond_warning(
            [cls(x.low, x.high, x.low_test, x.high_test) for x in (res.steps[0], res.final)]
        )


def optimise_report(
    spec: str,
    *,
    level: str | None = None,
    range_number: int | None = None,
    **settings: Any,
) -> OptimiseReport:
    """Iterate to a more stable design: ``whipple design optimise``.

    Parameters
    ----------
    spec : str
        The starting design (:func:`whipple.design.parameterisation.resolve`).
    level : {None, 'benchmark'}
        ``benchmark``: optimise the 26 benchmark parameters whatever the input level.
    range_number : int, optional
        Which stable range, 1 = the lowest (the default).
    **settings
        :func:`optimise_settings`' arguments (``config``, ``vary``, ``objective``,
        ``steps``, ``target``, ``min_width`` m/s, ``vcap`` m/s).

    Returns
    -------
    OptimiseReport

    Raises
    ------
    InputError
        ``--target: ...`` for the cover objective without a target; the
        :func:`sensitivity_report` refusals; the loaders' and optimiser's otherwise.
    """
    from whipple.design.optimise import optimise
    from whipple.design.parameterisation import resolve

    s = optimise_settings(**settings)
    if s["objective"] == "cover" and s["target"] is None:
        raise InputError("--target: the cover objective needs --target LO:HI (m/s)")
    lv = resolve(spec, level)
    index, ranges = _range_index(lv, range_number)
    res = optimise(
        lv,
        objective=s["objective"],
        steps=s["steps"],
        bounds=s["vary"],
        vcap=s["vcap"],
        min_width=s["min_width"],
        target=s["target"],
        option=s["option"],
        range_index=index,
    )
    return OptimiseReport(lv, s, index, range_number is not None, ranges, res)
