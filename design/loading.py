"""Load any kind of bicycle file: the one loader of ``--bike`` and :func:`whipple.load`.

Kinds (:func:`whipple.linear.parameters.file_kind`, :data:`~whipple.linear.parameters.FILE_KINDS`):

=================  ==========================================  ==========================
kind               what the file holds                         read by
=================  ==========================================  ==========================
``parameters``     the 25 benchmark parameters (``.toml``),    :mod:`whipple.linear.parameters`
                   a BicycleParameters ``.txt`` file or a
                   built-in name
``assemblies17``   Papadopoulos's 17 per-assembly parameters   :mod:`.assemblies`, converted
                   (``[rear]``, ``[front]``, ``[geometry]``)   to the 25
``design``         an F1 physical design (``[frame]``,         :mod:`.physical`, converted
                   ``[fork]``, ``[wheels]``, ``[rider]``...)   to the 25
``papadopoulos17`` the whole-bicycle 17 (``[papadopoulos]``)   refused here; only
                                                               :func:`.papadopoulos.load`
                                                               (``whipple design
                                                               coefficients``)
=================  ==========================================  ==========================

:func:`load` gives a :class:`~whipple.linear.parameters.ParameterSet` of any of the first
three (the linear theory's own :func:`whipple.linear.parameters.load` reads only the
first and refuses the others, naming this loader); :func:`load_assemblies` gives the
per-assembly 17 (:class:`.assemblies.Assemblies17`) of any of them. A converted set's
``source`` says from which level it came (``converted from F1 design file PATH: ...``).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from whipple.linear.parameters import (
    BUILTIN,
    CONVERTED_KINDS,
    ParameterSet,
    file_kind,
    read_toml,
)
from whipple.linear.parameters import load as _load_parameters

if TYPE_CHECKING:
    from .assemblies import Assemblies17

__all__ = ["convert", "load", "load_assemblies"]


def convert(doc: dict, kind: str, origin: str, default_name: str) -> ParameterSet:
    """The 25 parameters of a per-assembly 17-parameter file or an F1 design.

    The :data:`whipple.linear.parameters.Converter` that :func:`load` passes to
    :func:`whipple.linear.parameters.load`.

    Parameters
    ----------
    doc : dict
        The parsed TOML document.
    kind : {'assemblies17', 'design'}
        Its :func:`~whipple.linear.parameters.file_kind`.
    origin : str
        The file, or ``built-in 'NAME'``, for messages and the ``source``.
    default_name : str
        The set's name where the document names none (the file's stem).

    Returns
    -------
    ParameterSet
        ``source`` is ``converted from <level> ORIGIN[: the document's source]``.

    Raises
    ------
    ParameterError
        Naming the entry, for invalid values.

    Warns
    -----
    DefaultWheelsWarning
        For a per-assembly 17-parameter file without wheel radii (defaults used).
    """
    # The converters are imported here: a 25-parameter file (most commands) needs neither.
    from . import assemblies, physical

    level = CONVERTED_KINDS[kind]
    if kind == "assemblies17":
        a = assemblies.from_document(doc, origin, default_name)
        p = assemblies.to_parameter_set(a, warn_defaults=True)
        given = f": {a.source}" if a.source and a.source != origin else ""
    else:
        p = physical.design_to_parameters(doc)
        raw = doc.get("source")
        given = f": {raw}" if isinstance(raw, str) and raw else ""
        if not isinstance(doc.get("name"), str):
            p = ParameterSet(
                values=p.values, name=default_name, source=p.source, linear_only=p.linear_only
            )
    if p.source.endswith(assemblies.NOTIONAL_NOTE) and assemblies.NOTIONAL_NOTE not in given:
        given += f"; {assemblies.NOTIONAL_NOTE}"
    return ParameterSet(
        values=p.values,
        name=p.name,
        source=f"converted from {level} {origin}{given}",
        doi="",
        linear_only=p.linear_only,
    )


def load(spec: str | Path) -> ParameterSet:
    """Load a parameter set of any kind: built-in name, 25-parameter, 17-parameter or F1 file.

    Parameters
    ----------
    spec : str or Path
        A built-in name (:func:`whipple.linear.parameters.builtin_names`: ``benchmark``,
        ``assignment``, ``typical`` and the stem of each file in ``linear/data/designs/``),
        a ``.toml`` file or a BicycleParameters ``.txt`` file. A ``.toml`` file may be a
        benchmark parameter file, a per-assembly 17-parameter file (:mod:`.assemblies`)
        or an F1 physical design (:mod:`.physical`); the last two are converted to the 25
        parameters (:func:`convert`), and the set's ``source`` says from which level.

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

    Warns
    -----
    InertiaWarning
        For a frame inertia within the triangle-inequality tolerance.
    DefaultWheelsWarning
        For a per-assembly 17-parameter file without wheel radii (defaults used).
    """
    if str(spec).lower().endswith(".txt") and Path(spec).is_file():  # split fronts too
        from whipple.linear.bicycleparameters import read

        return read(spec)
    return _load_parameters(spec, convert=convert)


def load_assemblies(spec: str | Path) -> Assemblies17:
    """Read a bicycle as Papadopoulos's 17 per-assembly parameters.

    Parameters
    ----------
    spec : str or Path
        A per-assembly ``.toml`` file (read as it is: its values and the ``[wheels]``
        entries it gives), or anything else :func:`load` takes (a built-in name, a
        benchmark parameter file, an F1 design...), converted with
        :func:`.assemblies.from_parameter_set` (all wheels given).

    Returns
    -------
    Assemblies17

    Raises
    ------
    ParameterError
        As :func:`load`, naming the parameter.
    """
    from . import assemblies

    key = str(spec)
    path = Path(key)
    if key not in BUILTIN and path.suffix.lower() == ".toml" and path.is_file():
        doc = read_toml(key)
        if file_kind(doc) == "assemblies17":
            return assemblies.from_document(doc, key, path.stem)
    return assemblies.from_parameter_set(load(spec))
