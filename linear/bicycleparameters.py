"""BicycleParameters data as its users hold it: files with ``+/-`` values and mappings.

Three sources, each giving a validated :class:`linear.parameters.ParameterSet` whose
:attr:`~linear.parameters.ParameterSet.uncertainties` hold the one-standard-deviation
uncertainty of each parameter:

* a ``*Benchmark.txt`` file (``IBxx = 0.5296+/-0.0025``): read by
  :func:`linear.parameters.load` itself;
* a ``RigidBenchmark.txt``-style file that lists the handlebar (``G``: ``mG``, ``xG``,
  ``zG``, ``IGxx`` ...) and the fork (``S``) separately, with or without the combined
  front assembly ``H``: :func:`read` combines the parts into ``H`` the way
  BicycleParameters computes it from its measurements (``bicycleparameters.main``,
  ``calculate_benchmark_from_measured``): the masses add, the mass centre is their
  mass-weighted mean, and the inertia about it is the sum of the parts' inertias moved
  there by the parallel-axis theorem (``I + m (|d|^2 1 - d d^T)``, so ``IHxz`` gains
  ``-m dx dz``). Their uncertainties are propagated to first order, the parts' errors
  taken as independent;
* a mapping such as ``bicycleparameters.Bicycle('Browser').parameters['Benchmark']``
  whose values are ``uncertainties`` numbers (:func:`from_mapping`): the nominal values
  and standard deviations are taken from them and, because BicycleParameters derives
  every parameter from shared raw measurements, also their covariance matrix (the
  correlations the text files drop), for :func:`design.uncertainty.uncertainty`.

A file that lists both the parts and ``H`` uses the listed ``H`` by default
(``front="file"``: what BicycleParameters does with such a file, ``Bicycle('Rigid')``
giving weave and capsize speeds of 4.987137 and 6.444040 m/s) and warns
(:class:`FrontAssemblyWarning`) when the listed ``H`` differs from the combination of the
parts by more than three combined standard uncertainties; ``front="parts"`` combines the
parts instead (BicycleParameters' calculation from its raw measurements). A file that
lists the parts but no ``H`` is always combined.
BicycleParameters 1.5.2's ``app-data`` ``RigidBenchmark.txt`` is such a file: its rounded
``mG = 3.6`` kg is not the measured 3.35 kg of ``data/bicycles/Rigid`` (whose ``H``
the combination reproduces to 1e-11), so its parts give ``mH = 5.7`` kg against the
listed 5.4 kg.

Every problem raises :class:`linear.parameters.ParameterError` (a ``ValueError``) naming
the parameter or the file.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .parameters import (
    _BP_LINE,
    PARAMETER_NAMES,
    ParameterError,
    ParameterSet,
    _from_bp_text,
    _with_provenance,
    load,
)
from .parameters import from_mapping as _from_values

__all__ = [
    "PART_KEYS",
    "FRONT_KEYS",
    "FrontAssemblyWarning",
    "MeasuredBicycle",
    "combine_front",
    "read",
    "from_mapping",
]

#: Keys of one part of a split front assembly, ``{}`` standing for ``G`` or ``S``.
_PART = ("m{}", "x{}", "z{}", "I{}xx", "I{}yy", "I{}zz", "I{}xz")
#: Keys of the handlebar ``G`` and the fork ``S``.
PART_KEYS: tuple[str, ...] = tuple(k.format(b) for b in "GS" for k in _PART)
#: Keys of the front assembly ``H`` that :func:`combine_front` computes.
FRONT_KEYS: tuple[str, ...] = tuple(k.format("H") for k in _PART)
# Keys BicycleParameters files may carry beside the parts that the Whipple model has no
# place for (always zero in the plane of symmetry).
_PART_EXTRA = ("yG", "yS")


class FrontAssemblyWarning(UserWarning):
    """A file's listed front assembly ``H`` disagrees with the combination of its parts."""


@dataclass(frozen=True)
class MeasuredBicycle:
    """A measured bicycle with the covariance of its parameter errors.

    Attributes
    ----------
    params : ParameterSet
        Nominal values; ``params.uncertainties`` the standard deviations (unit of each
        parameter).
    covariance : ndarray, shape (26, 26) or None
        Covariance of the errors in the order of :data:`linear.parameters.PARAMETER_NAMES`
        (products of the parameters' units); ``None``: independent errors with the
        standard deviations of ``params.uncertainties``.
    """

    params: ParameterSet
    covariance: np.ndarray | None = None

    @property
    def correlated(self) -> bool:
        """Whether the errors carry correlations (a covariance with off-diagonal terms)."""
        if self.covariance is None:
            return False
        off = self.covariance - np.diag(np.diag(self.covariance))
        return bool(np.any(off != 0.0))


def combine_front(values: Mapping[str, object]) -> dict[str, object]:
    """Front assembly ``H`` of a handlebar ``G`` and a fork ``S``, as BicycleParameters.

    Parameters
    ----------
    values : mapping
        ``mG, xG, zG, IGxx, IGyy, IGzz, IGxz`` and the same for ``S`` (kg, m, kg m^2;
        inertias about each part's mass centre, Meijaard 2007 axes). Any numbers that
        support arithmetic: floats, complex (for complex-step derivatives), arrays or
        ``uncertainties`` numbers (correlations carried through).

    Returns
    -------
    dict
        ``mH`` (kg), ``xH``, ``zH`` (m), ``IHxx``, ``IHyy``, ``IHzz``, ``IHxz``
        (kg m^2, about the combined mass centre).
    """
    mg, ms = values["mG"], values["mS"]
    mh = mg + ms
    xh = (mg * values["xG"] + ms * values["xS"]) / mh
    zh = (mg * values["zG"] + ms * values["zS"]) / mh
    out = {"mH": mh, "xH": xh, "zH": zh, "IHxx": 0.0, "IHyy": 0.0, "IHzz": 0.0, "IHxz": 0.0}
    for b, m in (("G", mg), ("S", ms)):
        dx, dz = values[f"x{b}"] - xh, values[f"z{b}"] - zh
        out["IHxx"] = out["IHxx"] + values[f"I{b}xx"] + m * dz * dz
        out["IHyy"] = out["IHyy"] + values[f"I{b}yy"] + m * (dx * dx + dz * dz)
        out["IHzz"] = out["IHzz"] + values[f"I{b}zz"] + m * dx * dx
        out["IHxz"] = out["IHxz"] + values[f"I{b}xz"] - m * dx * dz
    return out


def _combine_with_sigmas(
    nominal: Mapping[str, float], sigmas: Mapping[str, float]
) -> tuple[dict[str, float], dict[str, float]]:
    """Combined ``H`` and its first-order standard deviations (independent part errors).

    The Jacobian is exact: complex-step differentiation of :func:`combine_front`.
    """
    n = len(PART_KEYS)
    step = 1e-30
    pert = {k: np.full(n, float(nominal[k]), dtype=complex) for k in PART_KEYS}
    for i, k in enumerate(PART_KEYS):
        pert[k][i] += 1j * step
    out = combine_front(pert)
    sig = np.array([float(sigmas.get(k, 0.0)) for k in PART_KEYS])
    values = {k: float(np.real(out[k][0])) for k in FRONT_KEYS}
    errors = {k: float(np.sqrt(np.sum((np.imag(out[k]) / step * sig) ** 2))) for k in FRONT_KEYS}
    return values, errors


def _split_lines(text: str, origin: str) -> tuple[list[str], dict[str, tuple[float, float]]]:
    """The file's lines without the parts' entries, and those entries (nominal, sigma)."""
    keep: list[str] = []
    parts: dict[str, tuple[float, float]] = {}
    for line in text.splitlines():
        match = _BP_LINE.match(line)
        key = match.group(1) if match else None
        if key in PART_KEYS or key in _PART_EXTRA:
            nominal, _, sigma = match.group(2).partition("+/-")
            try:
                parts[key] = (float(nominal), float(sigma) if sigma else 0.0)
            except ValueError:
                raise ParameterError(
                    f"parameter '{key}': must be a number, got {match.group(2)!r} ({origin})"
                ) from None
            continue
        keep.append(line)
    return keep, parts


def _front_from_parts(
    parts: Mapping[str, tuple[float, float]],
    listed: Mapping[str, tuple[float, float]],
    origin: str,
    front: str = "parts",
) -> dict[str, tuple[float, float]]:
    missing = [k for k in PART_KEYS if k not in parts]
    if missing:
        raise ParameterError(
            f"parameters: {origin} lists a split front assembly but misses "
            f"{', '.join(repr(k) for k in missing)}"
        )
    for key in _PART_EXTRA:
        if key in parts and parts[key][0] != 0.0:
            raise ParameterError(
                f"parameter '{key}': must be 0 in the Whipple model (mass centres in the plane "
                f"of symmetry), got {parts[key][0]!r} ({origin})"
            )
    nominal = {k: v for k, (v, _) in parts.items()}
    sigmas = {k: s for k, (_, s) in parts.items()}
    values, errors = _combine_with_sigmas(nominal, sigmas)
    for key in FRONT_KEYS:
        if key not in listed:
            continue
        v0, s0 = listed[key]
        tol = 3.0 * math.hypot(s0, errors[key])
        if abs(v0 - values[key]) > max(tol, 1e-9 * max(abs(v0), 1.0)):
            warnings.warn(
                f"parameter '{key}': {origin} lists {v0!r} but its handlebar and fork "
                f"combine to {values[key]:.6g} (more than 3 standard uncertainties apart); "
                + (
                    "using the combination (front='file' keeps the listed value)"
                    if front == "parts"
                    else "using the listed value, as BicycleParameters does (front='parts' "
                    "uses the combination)"
                ),
                FrontAssemblyWarning,
                stacklevel=3,
            )
    return {k: (values[k], errors[k]) for k in FRONT_KEYS}


def read(path: str | Path, *, front: str = "file") -> ParameterSet:
    """Read a BicycleParameters ``*Benchmark.txt`` file, split front assemblies included.

    Parameters
    ----------
    path : str or Path
        The file (``name = value+/-sigma`` lines, SI units, BicycleParameters' names:
        ``lam`` for the steer-axis tilt).
    front : {'file', 'parts'}
        For a file that lists the handlebar ``G`` and fork ``S`` as well as the front
        assembly ``H``: keep the listed ``H`` (the default, as BicycleParameters does), or
        combine the parts into ``H`` (:func:`combine_front`). Parts without a listed
        ``H`` are always combined.

    Returns
    -------
    ParameterSet
        Validated; ``uncertainties`` holds the ``+/-`` values (first-order combined ones
        for ``H`` from parts); named after the file (``BrowserBenchmark.txt`` ->
        ``Browser``).

    Raises
    ------
    ParameterError
        For a missing or unreadable file, a bad line or value, missing parts, or invalid
        parameters; ``front:`` for an unknown ``front``.

    Warns
    -----
    FrontAssemblyWarning
        When the listed ``H`` and the combined parts disagree (naming the value used).
    """
    if front not in ("parts", "file"):
        raise ParameterError(f"front: must be 'parts' or 'file', got {front!r}")
    origin = str(path)
    p = Path(path)
    if not p.is_file():
        return load(origin)  # the loader's own message (no such file, a directory ...)
    try:
        text = p.read_text("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"bike: cannot read {origin} ({exc})") from None
    lines, parts = _split_lines(text, origin)
    if parts:
        listed: dict[str, tuple[float, float]] = {}
        rest: list[str] = []
        for line in lines:
            match = _BP_LINE.match(line)
            if match and match.group(1) in FRONT_KEYS:
                nominal, _, sigma = match.group(2).partition("+/-")
                try:
                    listed[match.group(1)] = (float(nominal), float(sigma) if sigma else 0.0)
                except ValueError:
                    rest.append(line)  # the loader names the bad value
                    continue
            rest.append(line)
        use_parts = front == "parts" or not any(k in listed for k in FRONT_KEYS)
        combined = _front_from_parts(parts, listed, origin, "parts" if use_parts else "file")
        if use_parts:
            rest = [
                line
                for line in rest
                if not ((m := _BP_LINE.match(line)) and m.group(1) in FRONT_KEYS)
            ]
            rest += [f"{k} = {v!r}+/-{s!r}" for k, (v, s) in combined.items()]
        lines = rest
    parsed = _from_bp_text("\n".join(lines) + "\n", origin, p.stem)
    return _with_provenance(parsed, origin)


def _nominal_and_std(value: object) -> tuple[float, float]:
    nominal = getattr(value, "nominal_value", value)
    std = getattr(value, "std_dev", 0.0)
    return nominal, std


def from_mapping(
    values: Mapping[str, object],
    *,
    name: str = "unnamed",
    source: str = "BicycleParameters mapping",
    front: str = "parts",
    correlated: bool = True,
) -> MeasuredBicycle:
    """A measured bicycle from a mapping of ``uncertainties`` numbers (or floats).

    Parameters
    ----------
    values : mapping of str to number
        ``Bicycle.parameters['Benchmark']`` of BicycleParameters, or any mapping with the
        26 parameters (``lam`` for ``lambda``), optionally the handlebar ``G`` and fork
        ``S`` instead of (or beside) ``H``; values are ``uncertainties`` numbers
        (``ufloat``) or plain numbers (no uncertainty). SI units.
    name, source : str
        Descriptive metadata.
    front : {'parts', 'file'}
        With parts present: combine them into ``H`` (their correlations carried), or keep
        the mapping's ``H``.
    correlated : bool
        Keep the covariance between the parameters that ``uncertainties`` tracks (they
        share raw measurements); ``False`` keeps only the standard deviations.

    Returns
    -------
    MeasuredBicycle
        ``covariance`` is ``None`` when no value carries correlations.

    Raises
    ------
    ParameterError
        For invalid parameters (naming the parameter); ``front:`` for an unknown
        ``front``.
    """
    if front not in ("parts", "file"):
        raise ParameterError(f"front: must be 'parts' or 'file', got {front!r}")
    raw = {("lambda" if k == "lam" else k): v for k, v in values.items()}
    for key in ("IRzz", "IFzz", "yB", "yH", *_PART_EXTRA):
        raw.pop(key, None)  # redundant in the Whipple model (checked by the file reader)
    has_parts = any(k in raw for k in PART_KEYS)
    if has_parts:
        missing = [k for k in PART_KEYS if k not in raw]
        if missing:
            raise ParameterError(
                f"parameters: split front assembly misses {', '.join(repr(k) for k in missing)}"
            )
        if front == "parts":
            raw.update(combine_front({k: raw[k] for k in PART_KEYS}))
        for k in PART_KEYS:
            raw.pop(k)
    pairs = {k: _nominal_and_std(v) for k, v in raw.items()}
    nominal = {k: v for k, (v, _) in pairs.items()}
    sigmas = {k: float(s) for k, (_, s) in pairs.items() if float(s) > 0.0}
    p = _from_values(nominal, name=name, source=source, uncertainties=sigmas)
    cov = None
    uncertain = [k for k in PARAMETER_NAMES if hasattr(raw.get(k), "derivatives")]
    if correlated and uncertain:
        from uncertainties import covariance_matrix

        sub = np.array(covariance_matrix([raw[k] for k in uncertain]), dtype=float)
        index = [PARAMETER_NAMES.index(k) for k in uncertain]
        cov = np.zeros((len(PARAMETER_NAMES), len(PARAMETER_NAMES)))
        cov[np.ix_(index, index)] = sub
        if not np.any(sub - np.diag(np.diag(sub))):
            cov = None
    return MeasuredBicycle(params=p, covariance=cov)
