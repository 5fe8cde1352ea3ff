"""Parameter sets of the Whipple-Carvallo bicycle: built-ins, files and validation.

A parameter set holds the 25 parameters of Meijaard et al. (2007), Table 1, plus the
gravitational acceleration ``g``, keyed by the paper's symbols (``lambda`` for the
steer-axis tilt). Axes and signs are those of :mod:`linear.conventions`.

Sources a parameter set can come from:

* a built-in name: ``benchmark`` (Meijaard 2007, Table 1) or ``assignment`` (the
  standard bicycle of the wb1443 course assignment, i.e. Schwab et al. 2005);
* a TOML file with a ``[parameters]`` table and optional ``name``, ``source``, ``doi``;
* a BicycleParameters ``*Benchmark.txt`` file (lines ``IBxx = 0.5296+/-0.0025``, ``lam``
  for lambda); the uncertainties are kept in :attr:`ParameterSet.uncertainties`.

Every problem raises :class:`ParameterError` (a ``ValueError``) whose message starts
with ``parameter 'NAME':`` (or ``bike:`` for problems with the source itself).
"""

from __future__ import annotations

import math
import re
import sys
import tomllib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

__all__ = [
    "PARAMETER_NAMES",
    "UNITS",
    "BUILTIN",
    "TRIANGLE_TOLERANCE",
    "ParameterError",
    "InertiaWarning",
    "ParameterSet",
    "load",
    "from_mapping",
    "validate",
]

#: The 26 keys of a parameter set, in the order of Meijaard 2007, Table 1.
PARAMETER_NAMES: tuple[str, ...] = (
    "w", "c", "lambda", "g",
    "rR", "mR", "IRxx", "IRyy",
    "xB", "zB", "mB", "IBxx", "IByy", "IBzz", "IBxz",
    "xH", "zH", "mH", "IHxx", "IHyy", "IHzz", "IHxz",
    "rF", "mF", "IFxx", "IFyy",
)  # fmt: skip

#: SI unit of each parameter.
UNITS: dict[str, str] = {
    "w": "m", "c": "m", "lambda": "rad", "g": "m/s^2",
    "rR": "m", "rF": "m", "xB": "m", "zB": "m", "xH": "m", "zH": "m",
    "mR": "kg", "mB": "kg", "mH": "kg", "mF": "kg",
    **{k: "kg m^2" for k in PARAMETER_NAMES if k.startswith("I")},
}  # fmt: skip

#: Built-in parameter sets and the package data file of each.
BUILTIN: dict[str, str] = {
    "benchmark": "benchmark.toml",
    "assignment": "assignment.toml",
}

#: Largest accepted violation of the rigid-body triangle inequality of the rear and
#: front frames, as a fraction of the largest principal moment. Measured bicycles
#: (BicycleParameters 1.5.2's Browser 2.28 %, Yellow 1.56 %, Yellowrev 2.34 %) break it through
#: measurement error; they are accepted with an :class:`InertiaWarning`. Larger
#: violations are rejected: no rigid body has such an inertia.
TRIANGLE_TOLERANCE = 0.05

_MASSES = ("mR", "mB", "mH", "mF")
_POSITIVE_LENGTHS = ("w", "rR", "rF")
# Lengths that may take any sign: trail (negative trail designs) and mass centres.
_BP_ALIASES = {"lam": "lambda"}
# Redundant keys some BicycleParameters files carry, and the key each must equal
# (wheel symmetry) or the value it must have (mass centres in the symmetry plane).
_BP_REDUNDANT: dict[str, str | float] = {
    "IRzz": "IRxx",
    "IFzz": "IFxx",
    "yB": 0.0,
    "yH": 0.0,
}


class ParameterError(ValueError):
    """A parameter set is invalid; the message names the parameter and the problem."""


class InertiaWarning(UserWarning):
    """An inertia breaks the rigid-body triangle inequality within the tolerance."""


@dataclass(frozen=True)
class ParameterSet:
    """A validated parameter set of the Whipple-Carvallo bicycle.

    Attributes
    ----------
    values : dict of str to float
        The 26 parameters keyed by :data:`PARAMETER_NAMES`, SI units (m, kg, kg m^2,
        m/s^2, rad), Meijaard 2007 axes.
    name : str
        Short name of the bicycle.
    source : str
        Where the numbers come from.
    doi : str
        DOI of the source, or ``""``.
    uncertainties : dict of str to float
        One-standard-deviation uncertainty of each parameter where the source gives
        one (BicycleParameters files), in the parameter's unit; else empty.
    """

    values: dict[str, float]
    name: str = "unnamed"
    source: str = ""
    doi: str = ""
    uncertainties: dict[str, float] = field(default_factory=dict)

    def __getitem__(self, key: str) -> float:
        return self.values[key]

    def as_dict(self) -> dict[str, float]:
        """Return a copy of the 26 parameter values, keyed by symbol."""
        return dict(self.values)

    def replace(self, **changes: float) -> ParameterSet:
        """Return a validated copy with some parameters changed.

        Parameters
        ----------
        **changes : float
            New values keyed by symbol; ``lambda`` may be passed as ``lam``.
        """
        values = self.as_dict()
        for key, value in changes.items():
            values[_BP_ALIASES.get(key, key)] = value
        return from_mapping(values, name=self.name, source=self.source, doi=self.doi)


def _fail(name: str, problem: str) -> ParameterError:
    return ParameterError(f"parameter '{name}': {problem}")


def _as_float(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise _fail(name, f"must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise _fail(name, f"must be finite, got {x!r}")
    return x


def _principal_xz(ixx: float, izz: float, ixz: float) -> tuple[float, float]:
    """Principal moments of the symmetric 2x2 inertia [[ixx, ixz], [ixz, izz]]."""
    mean = 0.5 * (ixx + izz)
    radius = math.hypot(0.5 * (ixx - izz), ixz)
    return mean + radius, mean - radius


def _check_body(values: Mapping[str, float], body: str) -> None:
    ixx, iyy, izz, ixz = (values[f"I{body}{a}"] for a in ("xx", "yy", "zz", "xz"))
    for key, x in ((f"I{body}xx", ixx), (f"I{body}yy", iyy), (f"I{body}zz", izz)):
        if x <= 0.0:
            raise _fail(key, f"must be positive, got {x!r} kg m^2")
    det = ixx * izz - ixz * ixz
    if det <= 0.0:
        raise _fail(
            f"I{body}xz",
            f"inertia of body {body} is not positive definite "
            f"(I{body}xx*I{body}zz - I{body}xz^2 = {det:.6g} kg^2 m^4)",
        )
    p1, p3 = _principal_xz(ixx, izz, ixz)
    moments = sorted((p1, iyy, p3))
    excess = (moments[2] - moments[0] - moments[1]) / moments[2]
    culprit = f"I{body}yy" if iyy == moments[2] else f"I{body}xx"  # the largest moment's
    if excess > TRIANGLE_TOLERANCE:
        raise _fail(
            culprit,
            f"inertia of body {body} breaks the triangle inequality by {100 * excess:.1f} % "
            f"of its largest principal moment (tolerance {100 * TRIANGLE_TOLERANCE:.0f} %): "
            f"principal moments {moments[0]:.6g}, {moments[1]:.6g}, {moments[2]:.6g} kg m^2",
        )
    if excess > 0.0:
        warnings.warn(
            f"parameter '{culprit}': inertia of body {body} breaks the triangle inequality "
            f"by {100 * excess:.2f} % of its largest principal moment (accepted, within "
            f"{100 * TRIANGLE_TOLERANCE:.0f} %)",
            InertiaWarning,
            stacklevel=_caller_level(),
        )


def _caller_level() -> int:
    """``stacklevel`` that points a warning at the first caller outside :mod:`whipple.linear`."""
    level, frame = 2, sys._getframe(2)
    while frame is not None and frame.f_globals.get("__name__", "").startswith("whipple.linear."):
        level += 1
        frame = frame.f_back
    return level


def validate(values: Mapping[str, object]) -> dict[str, float]:
    """Check a raw mapping of parameters and return it as floats.

    Parameters
    ----------
    values : mapping of str to number
        The 26 parameters keyed by symbol (``lam`` accepted for ``lambda``), SI units.

    Returns
    -------
    dict of str to float
        The parameters in the order of :data:`PARAMETER_NAMES`.

    Raises
    ------
    ParameterError
        For a missing or unknown key, a non-number or non-finite value, a non-positive
        mass, radius, wheelbase or gravity, a steer-axis tilt outside (-pi/2, pi/2), a
        non-positive-definite inertia, a wheel whose spin inertia exceeds twice its
        diametral inertia, or a frame inertia that breaks the triangle inequality by more
        than :data:`TRIANGLE_TOLERANCE`.

    Warns
    -----
    InertiaWarning
        For a frame inertia that breaks the triangle inequality within the tolerance.
    """
    raw = {_BP_ALIASES.get(k, k): v for k, v in values.items()}
    for key in raw:
        if key not in PARAMETER_NAMES:
            raise _fail(key, "unknown parameter (expected the symbols of Meijaard 2007 Table 1)")
    for key in PARAMETER_NAMES:
        if key not in raw:
            raise _fail(key, "missing")
    out = {key: _as_float(key, raw[key]) for key in PARAMETER_NAMES}
    for key in (*_MASSES, *_POSITIVE_LENGTHS):
        if out[key] <= 0.0:
            raise _fail(key, f"must be positive, got {out[key]!r} {UNITS[key]}")
    if out["g"] <= 0.0:
        raise _fail("g", f"must be positive, got {out['g']!r} m/s^2")
    if not -math.pi / 2 < out["lambda"] < math.pi / 2:
        raise _fail(
            "lambda",
            f"steer-axis tilt must lie in (-pi/2, pi/2) rad, got {out['lambda']!r}",
        )
    for wheel in ("R", "F"):
        dia, spin = out[f"I{wheel}xx"], out[f"I{wheel}yy"]
        if dia <= 0.0:
            raise _fail(f"I{wheel}xx", f"must be positive, got {dia!r} kg m^2")
        if spin <= 0.0:
            raise _fail(f"I{wheel}yy", f"must be positive, got {spin!r} kg m^2")
        if spin > 2.0 * dia * (1.0 + 1e-12):
            raise _fail(
                f"I{wheel}yy",
                f"wheel spin inertia {spin!r} kg m^2 is larger than twice the diametral "
                f"inertia I{wheel}xx = {dia!r} kg m^2",
            )
    for body in ("B", "H"):
        _check_body(out, body)
    return out


def from_mapping(
    values: Mapping[str, object],
    *,
    name: str = "unnamed",
    source: str = "",
    doi: str = "",
    uncertainties: Mapping[str, float] | None = None,
) -> ParameterSet:
    """Build a validated :class:`ParameterSet` from a mapping of symbols to values.

    Parameters
    ----------
    values : mapping of str to number
        The 26 parameters, SI units, Meijaard 2007 axes.
    name, source, doi : str
        Descriptive metadata.
    uncertainties : mapping of str to float, optional
        Standard uncertainties, in each parameter's unit.
    """
    return ParameterSet(
        values=validate(values),
        name=name,
        source=source,
        doi=doi,
        uncertainties=dict(uncertainties or {}),
    )


def _from_toml_text(text: str, origin: str, default_name: str) -> ParameterSet:
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"bike: {origin} is not valid TOML ({exc})") from None
    table = doc.get("parameters")
    if not isinstance(table, dict):
        raise ParameterError(f"bike: {origin} has no [parameters] table")
    extra = set(doc) - {"parameters", "name", "source", "doi"}
    if extra:
        raise ParameterError(f"bike: {origin} has unknown top-level key '{sorted(extra)[0]}'")
    meta = {k: doc.get(k, "") for k in ("name", "source", "doi")}
    for key, value in meta.items():
        if not isinstance(value, str):
            raise ParameterError(f"bike: {origin} key '{key}' must be a string")
    return from_mapping(
        table,
        name=meta["name"] or default_name,
        source=meta["source"] or origin,
        doi=meta["doi"],
    )


_BP_LINE = re.compile(r"^\s*([A-Za-z]\w*)\s*=\s*([^#]+?)\s*(?:#.*)?$")


def _from_bp_text(text: str, origin: str, default_name: str) -> ParameterSet:
    values: dict[str, float] = {}
    sigmas: dict[str, float] = {}
    for lineno, line in enumerate(text.splitlines(), 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        match = _BP_LINE.match(line)
        if match is None:
            raise ParameterError(f"bike: {origin} line {lineno} is not 'name = value[+/-sigma]'")
        key = _BP_ALIASES.get(match.group(1), match.group(1))
        nominal, _, sigma = match.group(2).partition("+/-")
        try:
            values[key] = float(nominal)
            if sigma:
                sigmas[key] = float(sigma)
        except ValueError:
            raise _fail(key, f"must be a number, got {match.group(2)!r}") from None
    for key, must in _BP_REDUNDANT.items():
        if key in values:
            expected = values.get(must, math.nan) if isinstance(must, str) else must
            if values.pop(key) != expected:
                raise _fail(
                    key,
                    f"must equal {must} in the Whipple model (symmetric wheels, "
                    "mass centres in the plane of symmetry)",
                )
            sigmas.pop(key, None)
    if default_name.endswith("Benchmark"):
        default_name = default_name[: -len("Benchmark")] or default_name
    return from_mapping(
        values,
        name=default_name,
        source=f"BicycleParameters file {origin}",
        uncertainties=sigmas,
    )


def load(spec: str | Path) -> ParameterSet:
    """Load a parameter set by built-in name or from a file.

    Parameters
    ----------
    spec : str or Path
        ``benchmark``, ``assignment``, a ``.toml`` file, or a BicycleParameters
        ``.txt`` file.

    Returns
    -------
    ParameterSet

    Raises
    ------
    ParameterError
        If nothing of that name exists, the file cannot be read or parsed, or the
        parameters are invalid.
    """
    key = str(spec)
    if key in BUILTIN:
        text = resources.files("whipple.linear").joinpath("data", BUILTIN[key]).read_text("utf-8")
        return _from_toml_text(text, f"built-in '{key}'", key)
    path = Path(key)
    if not path.is_file():
        raise ParameterError(
            f"bike: no built-in bicycle or file named '{key}' (built-ins: {', '.join(BUILTIN)})"
        )
    try:
        text = path.read_text("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"bike: cannot read {key} ({exc})") from None
    if path.suffix.lower() == ".toml":
        return _from_toml_text(text, key, path.stem)
    if path.suffix.lower() == ".txt":
        return _from_bp_text(text, key, path.stem)
    raise ParameterError(f"bike: {key} must be a .toml file or a BicycleParameters .txt file")
