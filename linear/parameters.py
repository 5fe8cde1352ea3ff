"""Parameter sets of the Whipple-Carvallo bicycle: built-ins, files and validation.

A parameter set holds the 25 parameters of Meijaard et al. (2007), Table 1, plus the
gravitational acceleration ``g``, keyed by the paper's symbols (``lambda`` for the
steer-axis tilt). Axes and signs are those of :mod:`linear.conventions`.

Sources a parameter set can come from:

* a built-in name: ``benchmark`` (Meijaard 2007, Table 1) or ``assignment`` (the
  standard bicycle of the wb1443 course assignment, i.e. Schwab et al. 2005);
* a built-in design: the stem of any ``linear/data/designs/*.toml`` (:func:`builtin_names`);
* a TOML file with a ``[parameters]`` table and optional ``name``, ``source``, ``doi``;
* a per-assembly 17-parameter TOML file (``[rear]``, ``[front]``, ``[geometry]``,
  :mod:`whipple.design.assemblies`) or an F1 physical design
  (:mod:`whipple.design.physical`), converted to the 25 (``source`` says
  ``converted from ...``; :data:`FILE_KINDS`) by the design room's loader,
  :func:`whipple.design.loading.load` (``whipple.load``), which passes its converter to
  :func:`load`; :func:`load` alone refuses them with an
  :class:`~whipple.errors.InputError` naming that loader (the linear theory imports
  nothing of the design room);
* a BicycleParameters ``*Benchmark.txt`` file (lines ``IBxx = 0.5296+/-0.0025``, ``lam``
  for lambda); the uncertainties are kept in :attr:`ParameterSet.uncertainties`.

Every problem raises :class:`ParameterError` (a ``ValueError``) whose message starts
with ``parameter 'NAME':`` (``parameters:`` when several keys are missing or unknown,
all named in one line; ``bike:`` for problems with the source itself: no such file, a
directory, or a file of another kind, which the message names with the command that
takes it). :func:`to_toml` writes a complete, commented parameter file
(``whipple params --template``: ``linear/data/template.toml``).

Provenance: a set loaded from a file remembers the file (:attr:`ParameterSet.file`);
:attr:`ParameterSet.digest` is a short SHA-256 of the 26 values. A file that keeps a
built-in's ``name`` but changes its values is named ``"NAME (modified)"`` and gets its
source from the file, not the built-in's citation.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import sys
import tomllib
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from whipple.errors import InputError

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
    "is_massless",
    "file_kind",
    "Converter",
    "builtin_names",
    "to_toml",
    "template_text",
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
    "typical": "typical_design.toml",  # an F1 physical design (design/physical.py)
}

#: Largest accepted violation of the rigid-body triangle inequality of the rear and
#: front frames, as a fraction of the largest principal moment. Measured bicycles
#: (BicycleParameters 1.5.2's Browser 2.28 %, Yellow 1.56 %, Yellowrev 2.34 %) break it through
#: measurement error; they are accepted with an :class:`InertiaWarning`. Larger
#: violations are rejected: no rigid body has such an inertia.
TRIANGLE_TOLERANCE = 0.05

_MASSES = ("mR", "mB", "mH", "mF")
# Parts that ``allow_massless`` lets be massless (all but the rear frame with rider).
_MAY_BE_MASSLESS = ("mR", "mH", "mF")
_POSITIVE = {False: "positive", True: "non-negative"}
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


class ParameterError(InputError):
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
    file : str
        The file the set was loaded from, ``""`` for a built-in or a mapping.
    linear_only : bool
        True for a set admitted by ``validate(..., allow_massless=True)`` that has a
        massless wheel or front frame or a spinless wheel (the report's skate bicycle):
        the linear equations take it, the nonlinear models need positive masses and
        inertias.
    """

    values: dict[str, float]
    name: str = "unnamed"
    source: str = ""
    doi: str = ""
    uncertainties: dict[str, float] = field(default_factory=dict)
    file: str = ""
    linear_only: bool = False

    def __getitem__(self, key: str) -> float:
        return self.values[key]

    @property
    def digest(self) -> str:
        """Short SHA-256 of the 26 values: 12 hex digits, the same for equal values.

        The hash is over the JSON list of the values (shortest round-trip ``repr``) in
        the order of :data:`PARAMETER_NAMES`; names, sources and files do not enter.
        """
        text = json.dumps([float(self.values[k]) for k in PARAMETER_NAMES])
        return hashlib.sha256(text.encode()).hexdigest()[:12]

    def provenance(self) -> dict[str, str | None]:
        """``{"name", "file", "digest"}`` for outputs; ``file`` is ``None`` for a built-in."""
        return {"name": self.name, "file": self.file or None, "digest": self.digest}

    def label(self) -> str:
        """One line naming the bicycle, its file and digest, e.g. for text outputs."""
        where = f"file {self.file}" if self.file else "built-in"
        return f"{self.name} ({where}, values sha256 {self.digest})"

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
        return from_mapping(
            values,
            name=self.name,
            source=self.source,
            doi=self.doi,
            allow_massless=self.linear_only,
        )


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


def _check_body(values: Mapping[str, float], body: str, massless: bool = False) -> None:
    ixx, iyy, izz, ixz = (values[f"I{body}{a}"] for a in ("xx", "yy", "zz", "xz"))
    for key, x in ((f"I{body}xx", ixx), (f"I{body}yy", iyy), (f"I{body}zz", izz)):
        if x < 0.0 or (x == 0.0 and not massless):
            raise _fail(key, f"must be {_POSITIVE[massless]}, got {x!r} kg m^2")
    det = ixx * izz - ixz * ixz
    if det < 0.0 or (det == 0.0 and not massless):
        raise _fail(
            f"I{body}xz",
            f"inertia of body {body} is not positive {'semi-' if massless else ''}definite "
            f"(I{body}xx*I{body}zz - I{body}xz^2 = {det:.6g} kg^2 m^4)",
        )
    p1, p3 = _principal_xz(ixx, izz, ixz)
    moments = sorted((p1, iyy, p3))
    if moments[2] <= 0.0:  # a body without inertia (allow_massless only)
        return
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


#: Module prefixes :func:`_caller_level` skips (the loaders of both rooms).
_LIBRARY = ("whipple.linear.", "whipple.design.")


def _caller_level() -> int:
    """``stacklevel`` of a warning: the first caller outside whipple.linear and whipple.design."""
    level, frame = 2, sys._getframe(2)
    while frame is not None and frame.f_globals.get("__name__", "").startswith(_LIBRARY):
        level += 1
        frame = frame.f_back
    return level


_EXPECTED = "expected the symbols of Meijaard 2007 Table 1"


def _check_keys(raw: Mapping[str, object]) -> None:
    """Every missing and unknown key at once, in one line."""
    unknown = [k for k in raw if k not in PARAMETER_NAMES]
    missing = [k for k in PARAMETER_NAMES if k not in raw]
    if not unknown and not missing:
        return
    if len(unknown) + len(missing) == 1:
        if unknown:
            raise _fail(unknown[0], f"unknown parameter ({_EXPECTED})")
        raise _fail(missing[0], "missing")
    parts = []
    if missing:
        parts.append(f"missing {', '.join(repr(k) for k in missing)}")
    if unknown:
        parts.append(f"unknown {', '.join(repr(k) for k in unknown)}")
    raise ParameterError(
        f"parameters: {'; '.join(parts)} ({_EXPECTED}; "
        "'whipple params --template' writes a complete file)"
    )


def validate(values: Mapping[str, object], *, allow_massless: bool = False) -> dict[str, float]:
    """Check a raw mapping of parameters and return it as floats.

    Parameters
    ----------
    values : mapping of str to number
        The 26 parameters keyed by symbol (``lam`` accepted for ``lambda``), SI units.
    allow_massless : bool, optional
        Admit zero (not negative) masses ``mR``, ``mH``, ``mF``, zero wheel inertias and
        positive semi-definite (rather than definite) frame inertias: the report's skate
        bicycle (massless front assembly, no gyroscopic wheels), which the linear
        equations take. ``mB`` must stay positive. Default False (every mass and inertia
        positive).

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
    _check_keys(raw)
    out = {key: _as_float(key, raw[key]) for key in PARAMETER_NAMES}
    for key in (*_MASSES, *_POSITIVE_LENGTHS):
        zero_ok = allow_massless and key in _MAY_BE_MASSLESS
        if out[key] < 0.0 or (out[key] == 0.0 and not zero_ok):
            raise _fail(key, f"must be {_POSITIVE[zero_ok]}, got {out[key]!r} {UNITS[key]}")
    if out["g"] <= 0.0:
        raise _fail("g", f"must be positive, got {out['g']!r} m/s^2")
    if not -math.pi / 2 < out["lambda"] < math.pi / 2:
        raise _fail(
            "lambda",
            f"steer-axis tilt must lie in (-pi/2, pi/2) rad, got {out['lambda']!r}",
        )
    for wheel in ("R", "F"):
        dia, spin = out[f"I{wheel}xx"], out[f"I{wheel}yy"]
        for key, x in ((f"I{wheel}xx", dia), (f"I{wheel}yy", spin)):
            if x < 0.0 or (x == 0.0 and not allow_massless):
                raise _fail(key, f"must be {_POSITIVE[allow_massless]}, got {x!r} kg m^2")
        if spin > 2.0 * dia * (1.0 + 1e-12):
            raise _fail(
                f"I{wheel}yy",
                f"wheel spin inertia {spin!r} kg m^2 is larger than twice the diametral "
                f"inertia I{wheel}xx = {dia!r} kg m^2",
            )
    for body in ("B", "H"):
        _check_body(out, body, allow_massless)
    return out


def is_massless(values: Mapping[str, float]) -> bool:
    """Whether a validated set has a zero mass or a zero wheel or frame inertia.

    Parameters
    ----------
    values : mapping of str to float
        A validated set of the 25 parameters (SI).
    """
    keys = (*_MASSES, "IRxx", "IRyy", "IFxx", "IFyy", "IBxx", "IByy", "IBzz")
    keys += ("IHxx", "IHyy", "IHzz")
    bodies = (values["IBxx"] * values["IBzz"] - values["IBxz"] ** 2,)
    bodies += (values["IHxx"] * values["IHzz"] - values["IHxz"] ** 2,)
    return any(values[k] == 0.0 for k in keys) or any(d == 0.0 for d in bodies)


def from_mapping(
    values: Mapping[str, object],
    *,
    name: str = "unnamed",
    source: str = "",
    doi: str = "",
    uncertainties: Mapping[str, float] | None = None,
    allow_massless: bool = False,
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
    allow_massless : bool, optional
        Passed to :func:`validate`; a set that uses it (a zero mass or inertia) is marked
        :attr:`ParameterSet.linear_only`.
    """
    out = validate(values, allow_massless=allow_massless)
    return ParameterSet(
        values=out,
        name=name,
        source=source,
        doi=doi,
        uncertainties=dict(uncertainties or {}),
        linear_only=allow_massless and is_massless(out),
    )


#: Kinds of input file, what each holds, and the command that takes it.
FILE_KINDS: dict[str, tuple[str, str]] = {
    "parameters": (
        "a benchmark parameter file",
        "--bike takes it (whipple stability --bike FILE)",
    ),
    "papadopoulos17": (
        "a 17-parameter (Papadopoulos) file",
        "only 'whipple design coefficients --bike FILE' takes it",
    ),
    "assemblies17": (
        "a per-assembly 17-parameter (Papadopoulos) file",
        "--bike takes it (whipple stability --bike FILE)",
    ),
    "design": (
        "an F1 physical design",
        "--bike takes it, and 'whipple design params --design FILE --out F2.toml' makes a "
        "parameter file of it",
    ),
}
_DESIGN_TABLES = {"frame", "fork", "wheels", "rider", "extra"}
_ASSEMBLY_TABLES = {"rear", "front", "geometry"}
#: Kinds of TOML file :func:`load` converts to a parameter set, and the level named in
#: the converted set's ``source``.
CONVERTED_KINDS: dict[str, str] = {
    "assemblies17": "per-assembly 17-parameter file",
    "design": "F1 design file",
}

#: How :func:`load` reads a file of a :data:`CONVERTED_KINDS` kind:
#: ``convert(doc, kind, origin, default_name) -> ParameterSet`` with ``doc`` the parsed
#: TOML, ``origin`` the file (or ``built-in 'NAME'``) and ``default_name`` the name of a
#: set whose file names none. :func:`whipple.design.loading.load` passes its converter.
Converter = Callable[[dict, str, str, str], ParameterSet]


def _refuse_converted(doc: dict, kind: str, origin: str, default_name: str) -> ParameterSet:
    """The default :data:`Converter`: the linear theory alone reads no 17-parameter or F1 file.

    Raises
    ------
    InputError
        ``"bike: ORIGIN is <kind>; whipple.linear.parameters.load reads ..."``, naming
        :func:`whipple.design.loading.load` (``whipple.load``).
    """
    raise InputError(
        f"bike: {origin} is {FILE_KINDS[kind][0]}; whipple.linear.parameters.load reads "
        "benchmark parameter files only: use whipple.design.loading.load (or whipple.load)"
    )


def file_kind(doc: Mapping[str, object]) -> str:
    """What a parsed TOML document is (see :data:`FILE_KINDS`).

    ``parameters`` (a ``[parameters]`` table), ``papadopoulos17`` (a ``[papadopoulos]``
    table: the whole-bicycle totals form of :mod:`design.papadopoulos`),
    ``assemblies17`` (a ``[rear]``, ``[front]`` or ``[geometry]`` table and none of the
    F1 tables ``frame``, ``fork``, ``rider``, ``extra``: :mod:`design.assemblies`; it may
    carry a ``[wheels]`` table), ``design`` (an F1 table: :mod:`design.physical`) or
    ``unknown``.

    Parameters
    ----------
    doc : mapping
        The parsed TOML document.
    """
    if isinstance(doc.get("parameters"), dict):
        return "parameters"
    if isinstance(doc.get("papadopoulos"), dict):
        return "papadopoulos17"
    if _ASSEMBLY_TABLES & set(doc) and not (_DESIGN_TABLES - {"wheels"}) & set(doc):
        return "assemblies17"
    if _DESIGN_TABLES & set(doc):
        return "design"
    return "unknown"


def check_file_kind(doc: Mapping[str, object], origin: str, want: str, option: str) -> None:
    """Refuse a TOML document of another kind than ``want``, saying what it is.

    Parameters
    ----------
    doc : mapping
        The parsed TOML document.
    origin : str
        Where it came from (a path), for the message.
    want : str
        The kind wanted (one of :data:`FILE_KINDS`).
    option : str
        The option, for the message (``bike``, ``--config``).

    Raises
    ------
    ParameterError
        ``"<option>: ORIGIN is <kind>, not <wanted kind>; <the command that takes it>"``.
    """
    kind = file_kind(doc)
    if kind == want or kind == "unknown":
        return
    what, command = FILE_KINDS[kind]
    raise ParameterError(f"{option}: {origin} is {what}, not {FILE_KINDS[want][0]}; {command}")


def _builtin_values(name: str, convert: Converter | None) -> dict[str, float] | None:
    convert = convert or _refuse_converted
    if name not in BUILTIN and name not in _design_files():
        return None
    with warnings.catch_warnings():  # the built-in's own warnings are not this file's
        warnings.simplefilter("ignore")
        try:
            return _load_builtin(name, convert).values
        except (ParameterError, InputError):  # InputError: a built-in convert refuses
            return None


#: Relative difference (dimensionless) below which a file's value is still the built-in's:
#: a converted file (17 per-assembly parameters, an F1 design) gives the built-in's values
#: back to a few ulp (``typical``: 9e-16), which is no modification.
SAME_VALUE_RTOL = 1e-12


def _same_values(a: dict[str, float], b: dict[str, float]) -> bool:
    """Whether two value sets agree to :data:`SAME_VALUE_RTOL` (rounding, not editing)."""
    return a.keys() == b.keys() and all(
        math.isclose(a[k], b[k], rel_tol=SAME_VALUE_RTOL, abs_tol=1e-15) for k in a
    )


def _with_provenance(
    p: ParameterSet, origin: str, convert: Converter | None = None
) -> ParameterSet:
    """Mark a file's set with its file; a built-in's name on other values is marked."""
    source, name, doi = p.source, p.name, p.doi
    builtin = _builtin_values(p.name, convert)
    if builtin is not None and not _same_values(builtin, p.values):
        name = f"{p.name} (modified)"
        differ = f"values differ from the built-in '{p.name}'"
        if p.source.startswith("converted from "):  # keep the level it came from
            source = f"{p.source} ({differ})"
        else:
            source = f"{origin} ({differ})"
        doi = ""
    return ParameterSet(
        values=p.values,
        name=name,
        source=source,
        doi=doi,
        uncertainties=p.uncertainties,
        file=origin,
        linear_only=p.linear_only,
    )


def parse_toml(text: str, origin: str, option: str = "bike") -> dict:
    """Parse TOML text; invalid TOML is one :class:`ParameterError` line.

    Parameters
    ----------
    text : str
        The TOML text.
    origin : str
        Where it came from (a path), for the message.
    option : str
        The option, for the message.

    Raises
    ------
    ParameterError
        ``"<option>: <origin> is not valid TOML (...)"``.
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{option}: {origin} is not valid TOML ({exc})") from None


def read_toml(path: str | Path, option: str = "bike") -> dict:
    """Read and parse a TOML file; unreadable or invalid is one :class:`ParameterError` line.

    Parameters
    ----------
    path : str or Path
        The file.
    option : str
        The option, for the message.

    Raises
    ------
    ParameterError
        ``"<option>: cannot read PATH (...)"`` or ``"<option>: PATH is not valid TOML (...)"``.
    """
    key = str(path)
    try:
        text = Path(key).read_text("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{option}: cannot read {key} ({exc})") from None
    return parse_toml(text, key, option)


def _from_toml_text(text: str, origin: str, default_name: str, convert: Converter) -> ParameterSet:
    doc = parse_toml(text, origin)
    kind = file_kind(doc)
    if kind in CONVERTED_KINDS:
        return convert(doc, kind, origin, default_name)
    check_file_kind(doc, origin, "parameters", "bike")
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


#: Folder (package data) of further built-in designs: the stem of each ``*.toml`` in it
#: is a built-in name (a 25-parameter, per-assembly 17-parameter or F1 file).
DESIGNS_FOLDER = ("data", "designs")


def _design_files() -> dict[str, object]:
    """Built-in names of ``linear/data/designs/*.toml`` and their resources, sorted."""
    folder = resources.files("whipple.linear").joinpath(*DESIGNS_FOLDER)
    try:
        entries = list(folder.iterdir())
    except (FileNotFoundError, NotADirectoryError, OSError):
        return {}
    found = {}
    for entry in entries:
        name = entry.name
        if name.endswith(".toml") and entry.is_file():
            stem = name[: -len(".toml")]
            if stem not in BUILTIN:
                found[stem] = entry
    return dict(sorted(found.items()))


def builtin_names() -> list[str]:
    """Every built-in name :func:`load` takes: :data:`BUILTIN`, then the designs folder."""
    return [*BUILTIN, *_design_files()]


def _load_builtin(key: str, convert: Converter = _refuse_converted) -> ParameterSet:
    if key in BUILTIN:
        text = resources.files("whipple.linear").joinpath("data", BUILTIN[key]).read_text("utf-8")
    else:
        text = _design_files()[key].read_text("utf-8")
    return _from_toml_text(text, f"built-in '{key}'", key, convert)


def load(spec: str | Path, *, convert: Converter | None = None) -> ParameterSet:
    """Load a parameter set by built-in name or from a file.

    Parameters
    ----------
    spec : str or Path
        A built-in name (:func:`builtin_names`: ``benchmark``, ``assignment`` and the
        stem of each file in ``linear/data/designs/``), a ``.toml`` file or a
        BicycleParameters ``.txt`` file. A ``.toml`` file may be a benchmark parameter
        file or, with ``convert``, a per-assembly 17-parameter file
        (:mod:`whipple.design.assemblies`) or an F1 physical design
        (:mod:`whipple.design.physical`).
    convert : Converter, optional
        How to read a file (or built-in) of a :data:`CONVERTED_KINDS` kind. Left out,
        such a file is refused; :func:`whipple.design.loading.load` (``whipple.load``)
        passes the design room's converter, which converts it to the 25 parameters with
        a ``source`` that says from which level.

    Returns
    -------
    ParameterSet

    Raises
    ------
    ParameterError
        If nothing of that name exists (the message lists the built-ins), it is a
        directory or a file of another kind (the whole-bicycle ``[papadopoulos]`` file,
        which only ``whipple design coefficients`` takes), the file cannot be read or
        parsed, or the parameters are invalid.
    InputError
        Without ``convert``, for a per-assembly 17-parameter file or an F1 design (the
        message names :func:`whipple.design.loading.load`).

    Warns
    -----
    InertiaWarning
        For a frame inertia within the triangle-inequality tolerance.
    """
    convert = _refuse_converted if convert is None else convert
    key = str(spec)
    if key in BUILTIN:
        return _load_builtin(key, convert)
    path = Path(key)
    if key in _design_files() and not path.exists():
        return _load_builtin(key, convert)
    names = ", ".join(builtin_names())
    if path.is_dir():
        raise ParameterError(
            f"bike: {key} is a directory; give a parameter file (.toml or BicycleParameters "
            f".txt) or a built-in name ({names})"
        )
    if not path.is_file():
        raise ParameterError(
            f"bike: no built-in bicycle or file named '{key}' (built-ins: {names})"
        )
    try:
        text = path.read_text("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"bike: cannot read {key} ({exc})") from None
    if path.suffix.lower() == ".toml":
        return _with_provenance(_from_toml_text(text, key, path.stem, convert), key, convert)
    if path.suffix.lower() == ".txt":
        return _with_provenance(_from_bp_text(text, key, path.stem), key, convert)
    raise ParameterError(f"bike: {key} must be a .toml file or a BicycleParameters .txt file")


def _toml_str(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)


#: What each parameter is (Meijaard 2007, Table 1), for :func:`to_toml`.
DESCRIPTIONS: dict[str, str] = {
    "w": "wheelbase",
    "c": "trail (negative: the front contact ahead of the steer axis)",
    "lambda": "steer-axis tilt from vertical (pi/2 - head angle)",
    "g": "gravitational acceleration",
    "rR": "rear wheel radius",
    "mR": "rear wheel mass",
    "IRxx": "rear wheel diametral moment of inertia (= IRzz)",
    "IRyy": "rear wheel spin moment of inertia (<= 2 IRxx)",
    "xB": "rear frame (with rider) mass centre, ahead of the rear contact",
    "zB": "rear frame mass centre, z down: negative above the ground",
    "mB": "rear frame (with rider) mass",
    "IBxx": "rear frame inertia about its mass centre",
    "IByy": "",
    "IBzz": "",
    "IBxz": "",
    "xH": "front frame (fork, handlebar) mass centre, ahead of rear contact",
    "zH": "front frame mass centre, z down",
    "mH": "front frame mass",
    "IHxx": "front frame inertia about its mass centre",
    "IHyy": "",
    "IHzz": "",
    "IHxz": "",
    "rF": "front wheel radius",
    "mF": "front wheel mass",
    "IFxx": "front wheel diametral moment of inertia (= IFzz)",
    "IFyy": "front wheel spin moment of inertia (<= 2 IFxx)",
}


def to_toml(p: ParameterSet, header: Sequence[str] = ()) -> str:
    """A complete, commented parameter file of ``p``, readable by :func:`load`.

    Parameters
    ----------
    p : ParameterSet
    header : sequence of str
        Comment lines written first (without ``#``).

    Returns
    -------
    str
        TOML text: ``name``, ``source``, ``doi`` and the 26 parameters of ``[parameters]``,
        each with its unit and meaning as a comment.
    """
    lines = [f"# {h}".rstrip() for h in header]
    lines += [
        "# Axes of Meijaard et al. 2007: origin at the rear contact point, x forward, y right,",
        "# z down; SI units; angles in radians. Validation: positive masses, radii, wheelbase",
        "# and g; lambda in (-pi/2, pi/2); positive-definite inertias (Ixx Izz > Ixz^2).",
        f"name = {_toml_str(p.name)}",
        f"source = {_toml_str(p.source)}",
        f"doi = {_toml_str(p.doi)}",
        "",
        "[parameters]",
    ]
    width = max(len(f"{k} = {p.values[k]!r}") for k in PARAMETER_NAMES)
    for key in PARAMETER_NAMES:
        assign = f"{key} = {float(p.values[key])!r}"
        note = DESCRIPTIONS.get(key, "")
        lines.append(f"{assign:<{width}}  # {UNITS[key]}" + (f"; {note}" if note else ""))
    return "\n".join(lines) + "\n"


def template_text() -> str:
    """The parameter-file template (``whipple params --template``): the benchmark's values.

    The same text as ``linear/data/template.toml``; it loads back to the benchmark
    bicycle's values under the name ``my bicycle``.
    """
    bench = _load_builtin("benchmark")
    mine = ParameterSet(values=bench.values, name="my bicycle", source="", doi="")
    return to_toml(
        mine,
        header=(
            "Parameter file of the whipple-rig (whipple params --template): the benchmark",
            "bicycle of Meijaard et al. 2007, Table 1. Change the values, name and source;",
            "use it as: whipple stability --bike THIS_FILE.toml",
        ),
    )
