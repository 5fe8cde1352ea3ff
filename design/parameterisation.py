"""The three levels a designer gives a bicycle in, and their conversion to the 25.

Papadopoulos (1987), section IV, "Computer evaluation", program (c): "starting with an
initial file at the F1 level or the F2 level ... make a small change to each of the
input values in turn". A :class:`Level` is one such input: its own named parameters,
their values and units, and the conversion to the 25 benchmark parameters (plus ``g``)
of Meijaard 2007 (:mod:`linear.parameters`), in which the stability tests are computed.

Levels (:data:`LEVELS`)
    ``benchmark``: the 26 values of :data:`linear.parameters.PARAMETER_NAMES`; the
    conversion is the identity.

    ``assemblies17``: Papadopoulos's 17 per-assembly defining parameters
    (:mod:`design.assemblies`: ``[rear]``, ``[front]``, ``[geometry]`` tables); the
    conversion is :func:`design.assemblies.to_parameter_set`.

    ``design``: a physical design, F1 (:mod:`design.physical`); its parameters are the
    numeric entries of the TOML file, named by their dotted path (``frame.head_angle``,
    ``wheels.rear.rim_mass``, ``extra[0].mass``, ``g``). The two-element positions are
    named ``.x`` and ``.h`` (``frame.cm.x``, ``rider.hip.h``), radii of gyration ``.kx,
    .ky, .kz``, a wheel's ``inertia = [diametral, spin]`` ``.diametral`` and ``.spin``;
    other lists by index (``key[0]``). ``extra.0.mass`` is accepted for
    ``extra[0].mass``. The conversion is :func:`design.physical.design_to_parameters`.

Jacobian of the conversion (:meth:`Level.jacobian`)
    The identity for ``benchmark``; otherwise central differences with relative step
    :data:`JACOBIAN_STEP` (absolute for a zero entry), because the conversions validate
    with real arithmetic (``math``, ``float``) and are not complex-step safe. The error
    of a central difference is ``O(h^2)`` truncation plus ``O(eps / h)`` rounding:
    about 1e-10 relative here.
"""

from __future__ import annotations

import copy
import json
import re
import tomllib
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from whipple.errors import InputError
from whipple.linear.parameters import (
    PARAMETER_NAMES,
    UNITS,
    ParameterError,
    ParameterSet,
    file_kind,
    from_mapping,
    read_toml,
    to_toml,
)
from whipple.linear.parameters import (
    load as load_parameters,
)

__all__ = [
    "LEVELS",
    "JACOBIAN_STEP",
    "Level",
    "benchmark_level",
    "design_level",
    "assemblies_level",
    "resolve",
    "flatten_design",
    "design_with_values",
    "design_to_toml",
    "design_units",
]

#: The levels, in the order of the report's files: F2 (25 benchmark parameters),
#: the 17 per-assembly defining parameters, F1 (physical design).
LEVELS: tuple[str, ...] = ("benchmark", "assemblies17", "design")

#: Relative step of the central differences of a conversion (absolute for a zero entry).
JACOBIAN_STEP = 1e-6

_LIST_LABELS: dict[str, tuple[str, ...]] = {
    "cm": ("x", "h"),
    "hip": ("x", "h"),
    "bottom_bracket": ("x", "h"),
    "gyration": ("kx", "ky", "kz"),
    "inertia": ("diametral", "spin"),
}

_ASSEMBLY_TABLES = {"rear", "front", "geometry"}
_COMPLEX_STEP = 1e-30


@dataclass(frozen=True)
class Level:
    """A bicycle in the parameters of one level, and its conversion to the 25.

    Attributes
    ----------
    kind : str
        One of :data:`LEVELS`.
    values : dict of str to float
        The level's parameters (units in :attr:`units`), in the order of the file.
    units : dict of str to str
        SI unit of each parameter (``deg`` for F1 angles, ``-`` for a pure number).
    name : str
        Name of the bicycle.
    origin : str
        Where it came from: a file name or a built-in name.
    to_set : callable
        ``to_set(values) -> ParameterSet``: the validated benchmark parameters (raises
        :class:`linear.parameters.ParameterError` for an invalid design).
    write : callable
        ``write(values, comments, name) -> str``: TOML text of a bicycle of this level.
    raw : callable or None
        ``raw(values) -> dict`` of the 26 benchmark values without validation and free
        of float casts (complex-step safe), where the level has one.
    """

    kind: str
    values: dict[str, float]
    units: dict[str, str]
    name: str
    origin: str
    to_set: Callable[[Mapping[str, float]], ParameterSet] = field(repr=False)
    write: Callable[[Mapping[str, float], Sequence[str], str], str] = field(repr=False)
    raw: Callable[[Mapping[str, object]], Mapping[str, object]] | None = field(
        default=None, repr=False
    )

    @property
    def names(self) -> tuple[str, ...]:
        """The level's parameter names."""
        return tuple(self.values)

    def benchmark_values(self, values: Mapping[str, float] | None = None) -> dict[str, float]:
        """The 26 benchmark values of ``values`` (default: this bicycle's).

        Parameters
        ----------
        values : mapping of str to float, optional
            Values in the level's names and units, replacing this bicycle's.
        """
        return dict(self.parameter_set(values).values)

    def unchecked_values(self, values: Mapping[str, float] | None = None) -> dict[str, float]:
        """The 26 benchmark values without validation where the level has a raw
        conversion (``benchmark``, ``assemblies17``), else :meth:`benchmark_values`.

        For finite differences next to a validity limit (a wheel with ``I_yy = 2 I_xx``
        exactly, where a step down in ``I_xx`` is invalid but the equations are smooth).

        Parameters
        ----------
        values : mapping of str to float, optional
            Values in the level's names and units, replacing this bicycle's.
        """
        if self.raw is None:
            return self.benchmark_values(values)
        merged = dict(self.values)
        if values is not None:
            merged.update(values)
        return {k: float(np.real(v)) for k, v in self.raw(merged).items()}

    def parameter_set(self, values: Mapping[str, float] | None = None) -> ParameterSet:
        """The validated benchmark parameter set of ``values`` (default: this bicycle's).

        Warnings of the conversion (inertias within the triangle tolerance, default
        wheels of a 17-parameter file) are not repeated here.

        Parameters
        ----------
        values : mapping of str to float, optional
            Values in the level's names and units, replacing this bicycle's.
        """
        merged = dict(self.values)
        if values is not None:
            merged.update(values)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            return self.to_set(merged)

    def step(self, name: str, rel_step: float = JACOBIAN_STEP) -> float:
        """Central-difference step of one parameter (its unit): ``rel_step |p|``, or
        ``rel_step`` for ``p = 0``.

        Parameters
        ----------
        name : str
            The parameter.
        rel_step : float
            Relative step (dimensionless), the absolute step at zero (its unit).
        """
        v = self.values[name]
        return rel_step * abs(v) if v != 0.0 else rel_step

    def jacobian(
        self,
        names: Sequence[str] | None = None,
        values: Mapping[str, float] | None = None,
        rel_step: float = JACOBIAN_STEP,
    ) -> tuple[np.ndarray, str]:
        """``d(26 benchmark values)/d(level parameters)``.

        Parameters
        ----------
        names : sequence of str, optional
            Columns (default all the level's parameters).
        values : mapping, optional
            Where (default this bicycle).
        rel_step : float
            Relative step of the central differences.

        Returns
        -------
        jac : ndarray, shape (26, len(names))
            Rows in the order of :data:`linear.parameters.PARAMETER_NAMES`; units of the
            benchmark parameter per unit of the level's.
        method : str
            ``identity`` or ``central differences, relative step 1e-06``.
        """
        names = tuple(names or self.names)
        at = dict(self.values)
        if values is not None:
            at.update(values)
        if self.kind == "benchmark":
            jac = np.zeros((len(PARAMETER_NAMES), len(names)))
            for j, k in enumerate(names):
                jac[PARAMETER_NAMES.index(k), j] = 1.0
            return jac, "identity"
        jac = np.empty((len(PARAMETER_NAMES), len(names)))
        if self.raw is not None:
            self.parameter_set(at)  # valid where differentiated
            for j, k in enumerate(names):
                h = _COMPLEX_STEP * max(abs(at[k]), 1.0)
                pert: dict[str, object] = dict(at)
                pert[k] = at[k] + 1j * h
                out = self.raw(pert)
                jac[:, j] = [np.imag(out[p]) / h for p in PARAMETER_NAMES]
            return jac, "complex step (exact to rounding)"
        for j, k in enumerate(names):
            h = rel_step * abs(at[k]) if at[k] != 0.0 else rel_step
            up, dn = dict(at), dict(at)
            up[k] += h
            dn[k] -= h
            try:
                vu, vd = self.benchmark_values(up), self.benchmark_values(dn)
            except ParameterError as exc:
                raise InputError(
                    f"{k}: the conversion to the benchmark parameters fails within "
                    f"+-{h:.3g} {self.units[k]} of {at[k]!r} ({exc})"
                ) from None
            except ValueError as exc:  # e.g. the complex-safe path of another level
                raise InputError(f"{k}: {exc}") from None
            jac[:, j] = [(vu[p] - vd[p]) / (2.0 * h) for p in PARAMETER_NAMES]
        return jac, f"central differences, relative step {rel_step:g}"

    def with_values(self, values: Mapping[str, float], name: str | None = None) -> Level:
        """A copy with some values changed (checked by the conversion).

        Parameters
        ----------
        values : mapping of str to float
            New values in the level's names and units.
        name : str, optional
            Name of the copy (default this bicycle's).
        """
        merged = dict(self.values)
        for k, v in values.items():
            if k not in merged:
                raise InputError(f"{k}: not a parameter of level {self.kind}")
            merged[k] = float(v)
        self.parameter_set(merged)
        return Level(
            self.kind,
            merged,
            self.units,
            name or self.name,
            self.origin,
            self.to_set,
            self.write,
            self.raw,
        )

    def to_toml(self, comments: Sequence[str] = ()) -> str:
        """TOML text of this bicycle at its own level.

        Parameters
        ----------
        comments : sequence of str
            Comment lines written first.
        """
        return self.write(self.values, comments, self.name)

    def canonical_name(self, name: str) -> str:
        """The level's spelling of a parameter name (``extra.0.mass`` -> ``extra[0].mass``,
        ``lam`` -> ``lambda``); unchanged when not known.

        Parameters
        ----------
        name : str
            A parameter name, as a user may spell it.
        """
        if name in self.values:
            return name
        alt = re.sub(r"\.(\d+)(?=\.|$)", r"[\1]", name)
        if alt in self.values:
            return alt
        if name == "lam" and "lambda" in self.values:
            return "lambda"
        return name


# ------------------------------------------------------------------ benchmark level


def benchmark_level(p: ParameterSet, origin: str = "") -> Level:
    """The 26 benchmark parameters of ``p`` as a level (conversion: the identity).

    ``origin``: where it came from (default: its file, or ``built-in 'NAME'``).

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    origin : str
        Where it came from (default: its file, or ``built-in 'NAME'``).
    """

    def to_set(values: Mapping[str, float]) -> ParameterSet:
        return from_mapping(values, name=p.name, source=p.source, doi=p.doi)

    def write(values: Mapping[str, float], comments: Sequence[str], name: str) -> str:
        q = from_mapping(values, name=name, source=p.source, doi=p.doi)
        return to_toml(q, header=list(comments))

    return Level(
        "benchmark",
        dict(p.values),
        dict(UNITS),
        p.name,
        origin or p.file or f"built-in '{p.name}'",
        to_set,
        write,
        dict,
    )


# ------------------------------------------------------------------ F1 design level


def _flat_paths(doc: Mapping, prefix: str = "") -> dict[str, tuple]:
    """Dotted name -> path (tuple of keys and indices) of every numeric leaf."""
    out: dict[str, tuple] = {}

    def walk(node, name: str, path: tuple, key: str) -> None:
        if isinstance(node, bool):
            return
        if isinstance(node, (int, float)):
            out[name] = path
            return
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, f"{name}.{k}" if name else str(k), (*path, k), str(k))
            return
        if isinstance(node, list):
            labels = _LIST_LABELS.get(key, ())
            for i, v in enumerate(node):
                if isinstance(v, dict):
                    walk(v, f"{name}[{i}]", (*path, i), key)
                elif len(labels) == len(node):
                    walk(v, f"{name}.{labels[i]}", (*path, i), key)
                else:
                    walk(v, f"{name}[{i}]", (*path, i), key)

    walk(doc, prefix, (), "")
    return out


def flatten_design(doc: Mapping) -> dict[str, float]:
    """The numeric entries of an F1 document, keyed by dotted name (module docstring).

    Parameters
    ----------
    doc : mapping
        The F1 document.
    """
    out = {}
    for name, path in _flat_paths(doc).items():
        node = doc
        for k in path:
            node = node[k]
        out[name] = float(node)
    return out


def design_with_values(doc: Mapping, values: Mapping[str, float]) -> dict:
    """A deep copy of an F1 document with some numeric entries replaced.

    Parameters
    ----------
    doc : mapping
        The F1 document.
    values : mapping of str to float
        New values by dotted name (units of :func:`design_units`).

    Raises
    ------
    ValueError
        ``NAME: not a numeric entry of the design``.
    """
    paths = _flat_paths(doc)
    new = copy.deepcopy(dict(doc))
    for name, v in values.items():
        if name not in paths:
            raise InputError(f"{name}: not a numeric entry of the design")
        node = new
        path = paths[name]
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = float(v)
    return new


def design_units(names: Sequence[str]) -> dict[str, str]:
    """SI unit of each F1 entry, from the name (angles ``deg``; see :mod:`design.physical`).

    Parameters
    ----------
    names : sequence of str
        Dotted F1 entry names.
    """
    units = {}
    for n in names:
        leaf = n.rsplit(".", 1)[-1]
        parent = n.rsplit(".", 2)[-2] if n.count(".") >= 1 else ""
        if n == "g":
            u = "m/s^2"
        elif leaf in ("head_angle", "torso_lean"):
            u = "deg"
        elif leaf.endswith("mass"):
            u = "kg"
        elif parent == "inertia" or leaf in ("diametral", "spin"):
            u = "kg m^2"
        else:
            u = "m"
        units[n] = u
    return units


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(k: str) -> str:
    return k if _BARE_KEY.match(k) else json.dumps(k)


def _toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise InputError(f"design: cannot write {v!r} as TOML")


def _is_table_array(v: object) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def design_to_toml(doc: Mapping, comments: Sequence[str] = ()) -> str:
    """TOML text of an F1 document (readable by :func:`design.physical.load_design`).

    The original file's comments are not kept; ``comments`` are written first.

    Parameters
    ----------
    doc : mapping
        The F1 document.
    comments : sequence of str
        Comment lines written first.
    """
    lines = [f"# {c}".rstrip() for c in comments]

    def emit(node: Mapping, prefix: str) -> None:
        for k, v in node.items():
            if not isinstance(v, dict) and not _is_table_array(v):
                lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
        for k, v in node.items():
            full = f"{prefix}{_toml_key(k)}"
            if isinstance(v, dict):
                lines.extend(["", f"[{full}]"])
                emit(v, full + ".")
            elif _is_table_array(v):
                for item in v:
                    lines.extend(["", f"[[{full}]]"])
                    emit(item, full + ".")

    emit(doc, "")
    return "\n".join(lines) + "\n"


def design_level(doc: Mapping, origin: str = "design") -> Level:
    """An F1 document as a level: its numeric entries, converted by
    :func:`design.physical.design_to_parameters`.

    Parameters
    ----------
    doc : mapping
        The F1 document (parsed TOML).
    origin : str
        Where it came from, for messages.
    """
    from .physical import design_to_parameters

    values = flatten_design(doc)

    def to_set(vals: Mapping[str, float]) -> ParameterSet:
        return design_to_parameters(design_with_values(doc, vals))

    def write(vals: Mapping[str, float], comments: Sequence[str], name: str) -> str:
        new = design_with_values(doc, vals)
        new["name"] = name
        return design_to_toml(new, comments)

    level = Level(
        "design",
        values,
        design_units(tuple(values)),
        str(doc.get("name", "design")),
        origin,
        to_set,
        write,
    )
    level.parameter_set()  # validate now
    return level


# ------------------------------------------------------------------ 17 per-assembly level


def assemblies_level(a, origin: str = "") -> Level:
    """Papadopoulos's 17 per-assembly parameters (:mod:`design.assemblies`) as a level.

    Parameters
    ----------
    a : design.assemblies.Assemblies17
        The bicycle; its ``[wheels]`` entries are kept fixed (they do not change the
        linear equations).
    origin : str
        Where it came from.

    Returns
    -------
    Level

    Notes
    -----
    The conversion is :func:`design.assemblies.to_parameter_set`; its Jacobian comes by
    complex step through :func:`design.assemblies.benchmark_values`.
    """
    from . import assemblies as asm

    def make(vals: Mapping[str, float], name: str | None = None):
        return asm.Assemblies17(
            asm.validate(dict(vals)), dict(a.wheels), name=name or a.name, source=a.source
        )

    def to_set(vals: Mapping[str, float]) -> ParameterSet:
        return asm.to_parameter_set(make(vals))

    def write(vals: Mapping[str, float], comments: Sequence[str], name: str) -> str:
        return asm.to_toml(make(vals, name), header=tuple(comments))

    def raw(vals: Mapping[str, object]) -> Mapping[str, object]:
        return asm.benchmark_values(vals, a.wheels)

    names = tuple(k for k in asm.NAMES if k in a.values)
    return Level(
        "assemblies17",
        {k: float(a.values[k]) for k in names},
        {k: asm.UNITS[k] for k in names},
        str(a.name),
        origin or str(getattr(a, "file", "") or a.name),
        to_set,
        write,
        raw,
    )


# ------------------------------------------------------------------ resolving --bike


def _is_assemblies(doc: Mapping) -> bool:
    return file_kind(doc) in ("assemblies17", "assemblies") or (
        "parameters" not in doc
        and "papadopoulos" not in doc
        and _ASSEMBLY_TABLES <= {k for k, v in doc.items() if isinstance(v, dict)}
    )


def _builtin_design_doc(key: str) -> dict | None:
    """The parsed file of a built-in of ``linear/data/designs/`` (``None`` if no such)."""
    from importlib import resources

    if not re.fullmatch(r"[A-Za-z0-9_-]+", key):
        return None
    entry = resources.files("whipple.linear").joinpath("data", "designs", f"{key}.toml")
    try:
        return tomllib.loads(entry.read_text("utf-8"))
    except (FileNotFoundError, NotADirectoryError, OSError, tomllib.TOMLDecodeError):
        return None


def resolve(spec: str | Path, level: str | None = None, option: str = "--bike") -> Level:
    """The level of a ``--bike`` argument, detected from the file kind.

    Parameters
    ----------
    spec : str or Path
        A built-in name (``benchmark``, ``assignment``: benchmark level; ``typical``: the
        default F1 design; the designs of ``linear/data/designs/`` at their file's
        level), a benchmark parameter file (``.toml`` with ``[parameters]``,
        BicycleParameters ``.txt``), a 17 per-assembly file (``[rear]``, ``[front]``,
        ``[geometry]``) or an F1 design file.
    level : {None, 'benchmark'}
        ``benchmark`` converts any input to the 26 benchmark parameters.
    option : str
        For messages.

    Returns
    -------
    Level

    Raises
    ------
    ValueError
        ``--level: ...`` for an unknown level; ``--bike: ...`` for the whole-bicycle
        17-parameter file (its parameters are tied by an identity, so they cannot be
        varied one at a time); the loaders' errors otherwise.
    """
    if level not in (None, "benchmark"):
        raise InputError(f"--level: must be 'benchmark' (or left out), got {level!r}")
    key = str(spec)
    path = Path(key)
    out: Level
    builtin_doc = None if path.exists() else _builtin_design_doc(key)
    if builtin_doc is not None and file_kind(builtin_doc) != "parameters":
        origin = f"built-in '{key}'"
        if file_kind(builtin_doc) == "design":
            out = design_level(builtin_doc, origin)
        elif _is_assemblies(builtin_doc):
            from . import assemblies as asm

            out = assemblies_level(asm.from_document(builtin_doc, origin, key), origin)
        else:
            out = benchmark_level(load_parameters(key), origin)
    elif path.is_file() and path.suffix.lower() == ".toml":
        doc = read_toml(key)  # the loaders' own messages for unreadable and invalid files
        kind = file_kind(doc)
        if kind == "design":
            from .physical import load_design

            out = design_level(load_design(key), key)
        elif _is_assemblies(doc):
            from . import assemblies as asm

            out = assemblies_level(asm.from_document(doc, key, path.stem), key)
        elif kind == "papadopoulos17":
            raise InputError(
                f"{option}: {key} is a whole-bicycle 17-parameter file ([papadopoulos]), whose "
                "front inertias are tied by an identity and cannot be varied one at a time; "
                "give the per-assembly 17-parameter file ([rear], [front], [geometry]), an F1 "
                "design or a benchmark parameter file"
            )
        else:
            out = benchmark_level(load_parameters(key))
    elif key == "typical" and not path.exists():
        from .physical import load_design

        out = design_level(load_design("typical"), "built-in F1 design 'typical'")
    else:
        p = load_parameters(key)
        out = benchmark_level(p, p.file or f"built-in '{key}'")
    if level == "benchmark" and out.kind != "benchmark":
        p = out.parameter_set()
        p = ParameterSet(
            p.values,
            name=out.name,
            source=f"{out.kind} {out.origin}",
            file=key,
            linear_only=p.linear_only,
        )
        out = benchmark_level(p)
    return out
