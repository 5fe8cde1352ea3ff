"""Docstrings of the library: every public parameter documented, physical ones with a unit.

What is checked, over every module of the installed ``whipple`` package except
``whipple.cli`` (found by :func:`pkgutil.walk_packages`, so modules may move between
folders), for every public (no leading ``_``) function and class defined in the module
and every public method defined in such a class (properties have no parameters):

1. **Every parameter in the signature is documented** (numpydoc's validator,
   :data:`PARAMETER_CHECKS`): ``GL08`` no docstring although there are parameters,
   ``PR01`` a parameter not documented, ``PR02`` a documented parameter not in the
   signature, ``PR10`` ``name: type`` without the space numpydoc needs to read it as a
   parameter. An entry with a name and a type and no description (``p : ParameterSet``)
   documents the parameter (numpydoc's ``PR07`` is not asked for). ``self``/``cls`` are not
   parameters; ``*args``/``**kwargs`` are. A class documents its constructor's
   parameters in its own docstring (or in ``__init__``'s); a dataclass or NamedTuple,
   whose constructor's parameters are its fields, may document them in ``Attributes``.
   A method overriding a documented one without a docstring of its own inherits that
   docstring (as :func:`inspect.getdoc` and Sphinx do).
2. **Physical quantities state a unit** (``UNIT``): a documented parameter whose name is
   in :data:`PHYSICAL` and whose type is a number (a type mentioning one of
   :data:`NUMERIC_TYPES`, or no type; not ``g : Geometry``, not ``speeds : list of
   SpeedResult``) must say its unit in its type or description, as matched by
   :func:`states_unit`: one of :data:`UNIT_WORDS` anywhere (``m/s``, ``rad``, ``N m``,
   ``kg``, ``1/s``, ``Hz``, ``seconds``, ``SI``, ``pixels``, ...; ``dimensionless`` or
   ``relative`` for a ratio), or a one-letter unit (``s``, ``m``, ``N``, ``J``, ``W``) inside
   parentheses or brackets, ``(s)``, ``[m]``, or right after a number, ``4 s``.

Known failures not fixed yet are listed, one ``name CODE`` per line, in
``tests/docstring_allowlist.txt`` (empty now: every docstring passes); the list may only
shrink: a new failure fails the test, and so does an entry that no longer fails (remove
it). ``python tests/test_docstrings.py`` prints the current failures in that format.
"""

from __future__ import annotations

import dataclasses
import enum
import importlib
import inspect
import pkgutil
import re
import tomllib
from functools import cache
from pathlib import Path

import pytest

pytest.importorskip("numpydoc")
from numpydoc.docscrape import get_doc_object
from numpydoc.validate import Validator

import whipple

ROOT = Path(__file__).resolve().parent.parent
ALLOWLIST = Path(__file__).with_name("docstring_allowlist.txt")

#: numpydoc codes that together say "every public parameter is documented".
PARAMETER_CHECKS = frozenset({"GL08", "PR01", "PR02", "PR10"})

#: Words in a documented type that make it a number (and so a quantity with a unit).
NUMERIC_TYPES = ("float", "int", "ndarray", "array", "number", "complex", "callable")

#: Parameter names that are physical quantities (their documentation states a unit).
PHYSICAL = frozenset(
    {
        # speeds (m/s)
        "speed", "speeds", "v", "v0", "v_min", "vmin", "vmax", "vcap", "fd_speed",
        "min_width", "speed_change",
        # times and rates (s, Hz, 1/s)
        "duration", "dt", "t", "t0", "t_start", "t_end", "timestep", "timesteps",
        "fall_time", "wall_time", "block_duration", "record_rate", "control_rate",
        "taus", "eigenvalue", "eigenvalues", "lam",
        # angles and their rates (rad, rad/s)
        "roll", "steer", "roll_rate", "steer_rate", "pitch", "yaw", "phi", "delta",
        "psi", "psi_dot", "psi_ddot", "chi", "chi_dot", "chi_ddot", "fall_angle",
        "max_roll", "angle",
        # torques, forces, springs and dampers
        "torque", "steer_torque", "lean_torque", "steer_moment", "lean_moment",
        "moment", "force", "steer_spring", "steer_damper",
        # masses, lengths, inertias, gravity
        "mass", "g", "radius", "width", "height", "trail", "front_offset", "spacing",
        "roll_gyration", "yaw_gyration", "ixx", "iyy", "izz", "ixz", "IRyy", "IFyy",
        # tolerances in the unit of what they bound
        "tolerance", "trajectory_tolerance",
    }
)  # fmt: skip

#: Units (and the words for a ratio) matched anywhere in a description, as whole tokens.
UNIT_WORDS = (
    r"m/s\^?2|m/s²|m/s|rad/s\^?2|rad/s|rad|deg|kg m\^?2|kg m²|kg|N m|Nm|Hz|1/s|SI"
    r"|(?i:seconds?|metres?|meters?|radians?|degrees?|dimensionless|unitless|relative"
    r"|fraction|pixels?|characters?)"
)
_WORD_RE = re.compile(rf"(?<![A-Za-z])(?:{UNIT_WORDS})(?![A-Za-z])")
_SHORT = r"(?<![A-Za-z'])[smNJW](?![A-Za-z'])"
_BRACKET_RE = re.compile(rf"[(\[][^)\]]*{_SHORT}[^)\]]*[)\]]")
_NUMBER_RE = re.compile(rf"\d\s*{_SHORT}")


def states_unit(text: str) -> bool:
    """Whether ``text`` states a unit, by the rule in the module docstring.

    Parameters
    ----------
    text : str
        A parameter's type and description.

    Returns
    -------
    bool
    """
    return bool(_WORD_RE.search(text) or _BRACKET_RE.search(text) or _NUMBER_RE.search(text))


def _package_names() -> list[str]:
    """Every module of ``whipple`` but ``whipple.cli`` and ``__main__``.

    An editable install maps the top-level folders onto ``whipple.*`` with a finder that
    :func:`pkgutil.walk_packages` cannot list, so the packages named in pyproject.toml
    (when the tests run from the repository) are walked too.
    """
    roots = {"whipple": whipple.__path__}
    pyproject = ROOT / "pyproject.toml"
    if pyproject.exists():
        with pyproject.open("rb") as f:
            for name in tomllib.load(f)["tool"]["setuptools"]["packages"]:
                roots[name] = importlib.import_module(name).__path__
    names = set(roots)
    for prefix, path in roots.items():
        names |= {m.name for m in pkgutil.walk_packages(path, prefix + ".")}
    return sorted(
        n
        for n in names
        if not (n == "whipple.cli" or n.startswith("whipple.cli.") or n.endswith("__main__"))
    )


def _fields_are_parameters(cls: type) -> bool:
    return dataclasses.is_dataclass(cls) or (issubclass(cls, tuple) and hasattr(cls, "_fields"))


def _own_constructor(cls: type) -> bool:
    """Whether the class's constructor is the project's (not ``Exception``'s, ...)."""
    if _fields_are_parameters(cls):
        return True
    if getattr(cls, "_is_protocol", False):  # typing.Protocol: no constructor
        return False
    for base in cls.__mro__:
        if "__init__" in vars(base) or "__new__" in vars(base):
            return base.__module__.startswith("whipple")
    return False


class _Validator(Validator):
    """numpydoc's validator; a dataclass's ``Attributes`` document its fields."""

    @property
    def doc_all_parameters(self):
        params = super().doc_all_parameters
        obj = self.obj
        if inspect.isclass(obj):
            if _fields_are_parameters(obj):
                for names, type_, desc in self.doc["Attributes"]:
                    for name in names.split(", "):
                        params.setdefault(name, (type_, desc))
            init = vars(obj).get("__init__")
            if inspect.isfunction(init) and init.__doc__:
                for names, type_, desc in get_doc_object(init)["Parameters"]:
                    for name in names.split(", "):
                        params.setdefault(name, (type_, desc))
        return params


def _objects() -> list[tuple[str, object]]:
    out = []
    for modname in _package_names():
        module = importlib.import_module(modname)
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != modname:
                continue
            if inspect.isfunction(obj):
                out.append((f"{modname}.{name}", obj))
            elif inspect.isclass(obj):
                if _own_constructor(obj) and not issubclass(obj, enum.Enum):
                    out.append((f"{modname}.{name}", obj))
                for mname, member in vars(obj).items():
                    if mname.startswith("_"):
                        continue
                    func = member
                    if isinstance(member, (staticmethod, classmethod)):
                        func = member.__func__
                    if inspect.isfunction(func):
                        out.append((f"{modname}.{name}.{mname}", getattr(obj, mname)))
    return out


def _has_parameters(obj: object) -> bool:
    try:
        params = list(inspect.signature(obj).parameters)
    except (TypeError, ValueError):
        return False
    if not inspect.isclass(obj) and params and params[0] in ("self", "cls"):
        params = params[1:]
    return bool(params)


@cache
def failures() -> frozenset[tuple[str, str]]:
    """Every ``(name, code)`` that breaks the rules of the module docstring.

    Returns
    -------
    frozenset of (str, str)
    """
    out = set()
    for qualname, obj in _objects():
        if not inspect.getdoc(obj):  # an override inherits its base's docstring
            if _has_parameters(obj):
                out.add((qualname, "GL08"))
            continue
        v = _Validator(get_doc_object(obj))
        for code, _ in _errors(v):
            if code in PARAMETER_CHECKS:
                out.add((qualname, code))
        for name, (type_, desc) in v.doc_all_parameters.items():
            if (
                name in PHYSICAL
                and _is_number(type_)
                and not states_unit(f"{type_} {' '.join(desc)}")
            ):
                out.add((qualname, "UNIT"))
    return frozenset(out)


def _errors(v: _Validator) -> list[tuple[str, str]]:
    errs = list(v.parameter_mismatches)
    for param, (type_, _) in v.doc_all_parameters.items():
        if not param.startswith("*") and not type_ and ":" in param:
            errs.append(("PR10", param))
    return errs


def _is_number(type_: str) -> bool:
    return not type_ or any(w in type_.lower() for w in NUMERIC_TYPES)


def _allowed() -> set[tuple[str, str]]:
    entries = set()
    for line in ALLOWLIST.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, code = line.split()
            entries.add((name, code))
    return entries


def test_states_unit_rule():
    for text in ("Forward speed (m/s).", "float Duration (s), default 4.", "rad",
                 "Roll torque, N m.", "Time step [s].", "Mass in kg.", "after 0.5 s",
                 "Eigenvalues (1/s).", "relative tolerance", "SI units"):  # fmt: skip
        assert states_unit(text), text
    for text in ("Forward speed.", "The bicycle's roll.", "Duration of the run.",
                 "Names of the modes (e.g. 'm')", "Steer angle"):  # fmt: skip
        assert not states_unit(text), text


def test_the_walk_finds_the_library_but_not_the_cli():
    names = _package_names()
    assert "whipple.errors" in names and "whipple.linear.eigen" in names
    assert "whipple.sim.rollout" in names and "whipple.compare" in names
    assert not any(n.startswith("whipple.cli") for n in names)
    qualnames = {q for q, _ in _objects()}
    assert "whipple.linear.eigen.eigenvalues" in qualnames
    assert "whipple.linear.parameters.ParameterSet" in qualnames


def test_every_public_parameter_is_documented_with_its_unit():
    found = failures()
    allowed = _allowed()
    new = sorted(found - allowed)
    fixed = sorted(allowed - found)
    assert not new, "undocumented parameters or units (see the module docstring):\n" + "\n".join(
        f"{name} {code}" for name, code in new
    )
    assert not fixed, f"fixed: remove from {ALLOWLIST.name}:\n" + "\n".join(
        f"{name} {code}" for name, code in fixed
    )


if __name__ == "__main__":  # print the current failures, in the allow-list's format
    for name, code in sorted(failures()):
        print(name, code)
