"""Papadopoulos's 17 defining parameters, per assembly, as an independent file format.

Source: J. M. Papadopoulos, *Bicycle steering dynamics and self-stability* (Cornell,
1987), Appendix A, footnote: "Seventeen parameters are used to define the bicycle
mechanically: The front and rear assemblies each need 7 quantities: their mass, three
center-of-mass inertia tensor components, two center-of-mass co-ordinates relative to the
wheel contact point, and the ratio of spin angular velocity to forward speed. In addition
to these 14, we need the head angle, and the distances from the steering axis to each
contact." Unlike the whole-bicycle totals of :mod:`design.papadopoulos` (where three front
inertias are tied by an identity), each of these 17 can be edited alone.

Axes (the report's, Fig. A4): ``y`` forward along the ground, ``z`` up, in the plane of
symmetry, origin at the assembly's own wheel contact. SI units (:data:`UNITS`).

The 17 (:data:`NAMES`; ``g`` is carried as an 18th entry)
    Rear assembly (rear frame, rigidly attached rider, rear wheel):
    ``m_r`` mass; ``l_r``, ``h_r`` its mass centre forward of and above the rear
    contact ``P_r`` (the report's bar-l_r, bar-h_r); ``R_yy``, ``R_yz``, ``R_zz`` its
    *centre-of-mass* inertia tensor in ``yz``. These are tensor components, so the
    product carries the minus sign, ``R_yz = -sum(m (y - l_r)(z - h_r))`` plus the parts'
    own products (as the report's ``T_yz``; with Meijaard's axes, ``x`` forward and
    ``z`` down, ``R_yy = I_xx``, ``R_zz = I_zz``, ``R_yz = -I_xz``); ``S_r = H_r / V``
    (kg m) the rear wheel's spin angular momentum per unit forward speed, ``I_Ryy / r_R``.

    Front assembly (fork, handlebar, front wheel): ``m_f``, ``l_f``, ``h_f`` (mass
    centre forward of and above the front contact ``P_f``, the report's bar-l_f),
    ``F_yy``, ``F_yz``, ``F_zz`` (centre-of-mass tensor, same convention), ``S_f``.

    Geometry: ``lambda`` the steer-axis tilt back from vertical (rad; 90 deg minus the
    head angle); ``c_f`` the mechanical trail, the perpendicular distance of ``P_f``
    *behind* the steer axis (m); ``c_r`` the perpendicular distance of ``P_r`` behind the
    steer axis (m). The steer axis meets the ground ``c = c_f / cos(lambda)`` ahead of
    ``P_f``, i.e. ``c_w + c`` ahead of ``P_r``, so ``c_r = (c_w + c) cos(lambda)`` and
    the wheelbase is ``c_w = (c_r - c_f) / cos(lambda)``. A file may give ``c_w``
    instead of ``c_r`` (exactly one of them).

What the 17 do not fix: the ``[wheels]`` table (:data:`WHEEL_NAMES`)
    The 25 benchmark parameters also need the wheel radii ``r_R``, ``r_F`` and how each
    assembly splits into wheel and frame: wheel masses ``m_R``, ``m_F``, diametral
    inertias ``I_Rxx``, ``I_Fxx`` (the spin inertias are ``S r``), and the frames' pitch
    inertias ``I_Byy``, ``I_Hyy`` (about the lateral axis, which the linear equations do
    not use). Entries missing from ``[wheels]`` take these defaults
    (:func:`benchmark_values`):

    * ``r_R = r_F =`` :data:`DEFAULT_RADIUS` (0.35 m);
    * each wheel a thin ring of its spin: ``m = S / r``, ``I_xx = S r / 2`` (so
      ``I_yy = S r = m r^2 = 2 I_xx``); a wheel of ``S = 0`` is massless;
    * each frame's pitch inertia the larger principal moment of its ``xz`` inertia, which
      keeps the triangle inequality.

    None of them changes the linear equations (``M``, ``C1``, ``K0``, ``K2`` depend only
    on the assemblies, the spins and the geometry; tests/test_assemblies.py checks it to
    1e-12 over different splits). The nonlinear models (MuJoCo, the exact model) do
    depend on the radii (and a little on the pitch inertias): :func:`to_parameter_set`
    with ``warn_defaults=True`` (what :func:`whipple.design.loading.load` uses) warns with a
    :class:`DefaultWheelsWarning` when ``r_R`` or ``r_F`` is not given.

Massless parts
    The report's skate bicycle (Fig. 3) has ``m_f = 0`` and no gyroscopic wheels
    (``S_f = S_r = 0``). Both are accepted here; the 25-parameter set they give has zero
    masses and inertias and is built with
    ``linear.parameters.validate(..., allow_massless=True)`` and marked
    :attr:`linear.parameters.ParameterSet.linear_only`.

File (TOML; ``linear/data/template17.toml``, :func:`to_toml`; read by
:func:`whipple.design.loading.load_assemblies` and :func:`whipple.design.loading.load`)::

    name = "..."        # optional
    source = "..."      # optional
    g = 9.81            # optional, m/s^2
    [rear]      m_r, l_r, h_r, R_yy, R_yz, R_zz, S_r
    [front]     m_f, l_f, h_f, F_yy, F_yz, F_zz, S_f
    [geometry]  lambda, c_f, c_r (or c_w)
    [wheels]    optional: r_R, r_F, m_R, m_F, I_Rxx, I_Fxx, I_Byy, I_Hyy

:func:`linear.parameters.file_kind` calls such a document ``assemblies17``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from whipple.linear.parameters import (
    PARAMETER_NAMES,
    ParameterError,
    ParameterSet,
    _as_float,
    _caller_level,
    _fail,
    from_mapping,
)

__all__ = [
    "NAMES",
    "UNITS",
    "WHEEL_NAMES",
    "WHEEL_UNITS",
    "TABLES",
    "DESCRIPTIONS",
    "DEFAULT_RADIUS",
    "DEFAULT_G",
    "DefaultWheelsWarning",
    "NotionalSplitWarning",
    "Assemblies17",
    "validate",
    "validate_wheels",
    "from_benchmark",
    "benchmark_values",
    "totals",
    "from_parameter_set",
    "to_parameter_set",
    "notional_wheels",
    "to_papadopoulos17",
    "from_document",
    "to_toml",
    "template_text",
]

#: The 17 defining parameters (rear, front, geometry), then gravity.
NAMES: tuple[str, ...] = (
    "m_r", "l_r", "h_r", "R_yy", "R_yz", "R_zz", "S_r",
    "m_f", "l_f", "h_f", "F_yy", "F_yz", "F_zz", "S_f",
    "lambda", "c_f", "c_r", "g",
)  # fmt: skip

#: SI unit of each parameter.
UNITS: dict[str, str] = {
    "m_r": "kg", "l_r": "m", "h_r": "m",
    "R_yy": "kg m^2", "R_yz": "kg m^2", "R_zz": "kg m^2", "S_r": "kg m",
    "m_f": "kg", "l_f": "m", "h_f": "m",
    "F_yy": "kg m^2", "F_yz": "kg m^2", "F_zz": "kg m^2", "S_f": "kg m",
    "lambda": "rad", "c_f": "m", "c_r": "m", "c_w": "m", "g": "m/s^2",
}  # fmt: skip

#: Entries of the optional ``[wheels]`` table (module docstring).
WHEEL_NAMES: tuple[str, ...] = ("r_R", "r_F", "m_R", "m_F", "I_Rxx", "I_Fxx", "I_Byy", "I_Hyy")

#: SI unit of each ``[wheels]`` entry.
WHEEL_UNITS: dict[str, str] = {
    "r_R": "m", "r_F": "m", "m_R": "kg", "m_F": "kg",
    "I_Rxx": "kg m^2", "I_Fxx": "kg m^2", "I_Byy": "kg m^2", "I_Hyy": "kg m^2",
}  # fmt: skip

#: The table of the file each parameter belongs in (``g`` is at the top level).
TABLES: dict[str, tuple[str, ...]] = {
    "rear": NAMES[0:7],
    "front": NAMES[7:14],
    "geometry": ("lambda", "c_f", "c_r", "c_w"),
    "wheels": WHEEL_NAMES,
}

#: What each entry is, for the comments of :func:`to_toml`.
DESCRIPTIONS: dict[str, str] = {
    "m_r": "rear assembly mass (rear frame + rider + rear wheel)",
    "l_r": "its mass centre, forward of the rear contact P_r",
    "h_r": "its mass centre, above the ground",
    "R_yy": "centre-of-mass inertia about the forward axis y (Meijaard I_xx)",
    "R_yz": "tensor product -sum m dy dz, y forward, z up (Meijaard -I_xz)",
    "R_zz": "centre-of-mass inertia about the vertical axis z",
    "S_r": "rear wheel spin momentum per speed H_r/V = I_Ryy/r_R",
    "m_f": "front assembly mass (fork + handlebar + front wheel)",
    "l_f": "its mass centre, forward of the front contact P_f",
    "h_f": "its mass centre, above the ground",
    "F_yy": "centre-of-mass inertia about the forward axis y",
    "F_yz": "tensor product -sum m dy dz (Meijaard -I_xz)",
    "F_zz": "centre-of-mass inertia about the vertical axis z",
    "S_f": "front wheel spin momentum per speed H_f/V = I_Fyy/r_F",
    "lambda": "steer-axis tilt back from vertical (pi/2 - head angle)",
    "c_f": "mechanical trail: P_f behind the steer axis, perpendicular to it",
    "c_r": "P_r behind the steer axis, perpendicular to it",
    "c_w": "wheelbase (given instead of c_r)",
    "g": "gravitational acceleration",
    "r_R": "rear wheel radius",
    "r_F": "front wheel radius",
    "m_R": "rear wheel mass (part of m_r)",
    "m_F": "front wheel mass (part of m_f)",
    "I_Rxx": "rear wheel diametral inertia (spin inertia is S_r r_R)",
    "I_Fxx": "front wheel diametral inertia (spin inertia is S_f r_F)",
    "I_Byy": "rear frame pitch inertia (not in the linear equations)",
    "I_Hyy": "front frame pitch inertia (not in the linear equations)",
}

#: Wheel radius (m) used where ``[wheels]`` gives none.
DEFAULT_RADIUS = 0.35

#: End of the ``source`` of a set made with :func:`notional_wheels` (:func:`to_parameter_set`).
NOTIONAL_NOTE = "linear only: notional wheel/frame split"

#: Gravitational acceleration (m/s^2) where a file gives none.
DEFAULT_G = 9.81

#: Relative tolerance of the positive semi-definiteness of the inertia tensors.
PSD_TOLERANCE = 1e-12

_TOP_LEVEL = ("name", "source", "g", "rear", "front", "geometry", "wheels")

# The 17-level (or [wheels]) entry behind each of the 25, for error messages.
_ORIGIN: dict[str, str] = {
    "w": "c_r", "c": "c_f", "lambda": "lambda", "g": "g",
    "rR": "r_R", "mR": "m_R", "IRxx": "I_Rxx", "IRyy": "S_r",
    "xB": "l_r", "zB": "h_r", "mB": "m_r",
    "IBxx": "R_yy", "IByy": "I_Byy", "IBzz": "R_zz", "IBxz": "R_yz",
    "xH": "l_f", "zH": "h_f", "mH": "m_f",
    "IHxx": "F_yy", "IHyy": "I_Hyy", "IHzz": "F_zz", "IHxz": "F_yz",
    "rF": "r_F", "mF": "m_F", "IFxx": "I_Fxx", "IFyy": "S_f",
}  # fmt: skip
# The [wheels] entries of each wheel's split (its frame's pitch inertia included).
_SPLIT_KEYS = {"R": ("r_R", "m_R", "I_Rxx", "I_Byy"), "F": ("r_F", "m_F", "I_Fxx", "I_Hyy")}
_FRAME_PARTS = {"IBxx", "IBzz", "IBxz", "IByy", "IHxx", "IHzz", "IHxz", "IHyy", "mH", "xH", "zH"}


class DefaultWheelsWarning(UserWarning):
    """A per-assembly file gives no wheel radii: defaults are used (module docstring)."""


class NotionalSplitWarning(UserWarning):
    """The wheel/frame split does not fit the 17: the linear set uses a notional one.

    :func:`to_parameter_set` (not ``strict``) then returns the 25 parameters of
    :func:`notional_wheels` (massless wheels), marked
    :attr:`~linear.parameters.ParameterSet.linear_only`: the linear equations, which depend
    on the 17 only, are exact; MuJoCo and the exact model refuse the set.
    """


@dataclass(frozen=True)
class Assemblies17:
    """A validated per-assembly 17-parameter bicycle (plus ``g``).

    Attributes
    ----------
    values : dict of str to float
        The 17 parameters and ``g``, keyed by :data:`NAMES`, SI units of :data:`UNITS`.
    wheels : dict of str to float
        The ``[wheels]`` entries given (a subset of :data:`WHEEL_NAMES`, SI); the others
        take the defaults of the module docstring when the 25 parameters are made.
    name, source : str
        Descriptive metadata.
    file : str
        The file it was read from, ``""`` otherwise.
    """

    values: dict[str, float]
    wheels: dict[str, float] = field(default_factory=dict)
    name: str = "unnamed"
    source: str = ""
    file: str = ""

    def __getitem__(self, key: str) -> float:
        return self.values[key]

    def as_dict(self) -> dict[str, float]:
        """A copy of the 18 values keyed by :data:`NAMES`."""
        return dict(self.values)

    @property
    def wheelbase(self) -> float:
        """``c_w = (c_r - c_f) / cos(lambda)`` (m)."""
        q = self.values
        return (q["c_r"] - q["c_f"]) / math.cos(q["lambda"])

    def replace(self, **changes: float) -> Assemblies17:
        """A validated copy with some entries changed.

        Parameters
        ----------
        **changes : float
            New values keyed by :data:`NAMES` (``lam`` accepted for ``lambda``) or
            :data:`WHEEL_NAMES`; ``c_w`` sets the wheelbase, keeping ``lambda`` and
            ``c_f`` (the new ones if they change too): ``c_r = c_w cos(lambda) + c_f``.

        Raises
        ------
        ParameterError
            For an unknown key or an invalid result, naming the parameter.
        """
        values, wheels = self.as_dict(), dict(self.wheels)
        wheelbase = None
        for key, value in changes.items():
            key = "lambda" if key == "lam" else key
            if key == "c_w":
                wheelbase = value
            elif key in NAMES:
                values[key] = value
            elif key in WHEEL_NAMES:
                wheels[key] = value
            else:
                raise _fail(key, f"unknown (expected one of {', '.join(NAMES)}, c_w or [wheels])")
        if wheelbase is not None:
            del values["c_r"]
            values["c_w"] = wheelbase
        out = validate(values)
        return Assemblies17(out, validate_wheels(wheels, out, fit=False), self.name, self.source)


def validate(values: Mapping[str, object]) -> dict[str, float]:
    """Check a per-assembly 17-parameter bicycle and return it as floats.

    Parameters
    ----------
    values : mapping of str to number
        Keyed by :data:`NAMES`; ``c_w`` (wheelbase, m) may replace ``c_r`` (exactly one
        of them); ``lam`` is accepted for ``lambda``; ``g`` optional (9.81 m/s^2).

    Returns
    -------
    dict of str to float
        In the order of :data:`NAMES` (``c_w`` converted: ``c_r = c_w cos(lambda) + c_f``).

    Raises
    ------
    ParameterError
        ``parameter 'NAME': ...`` for a missing, unknown, non-number or non-finite
        entry; ``m_r <= 0``; ``m_f < 0``; a mass centre at or below the ground (``h_r <=
        0``, or ``h_f <= 0`` with ``m_f > 0``); a negative spin ratio ``S_r``, ``S_f``;
        an inertia tensor that is not positive semi-definite (``R_yy``, ``R_zz``,
        ``F_yy``, ``F_zz`` negative, or ``R_yy R_zz - R_yz^2`` below zero by more than
        :data:`PSD_TOLERANCE` relative, named as ``R_yz`` / ``F_yz``); ``lambda`` outside
        (-pi/2, pi/2); ``c_r <= c_f`` (a wheelbase that is not positive); ``g <= 0``.
    """
    raw = {("lambda" if k == "lam" else k): v for k, v in values.items()}
    raw.setdefault("g", DEFAULT_G)
    allowed = (*NAMES, "c_w")
    for key in raw:
        if key not in allowed:
            raise _fail(
                key, "unknown parameter (expected the 17 of Papadopoulos 1987 per assembly and g)"
            )
    if "c_r" in raw and "c_w" in raw:
        raise _fail("c_w", "give c_r or c_w, not both (c_w = (c_r - c_f) / cos(lambda))")
    for key in NAMES:
        if key not in raw and not (key == "c_r" and "c_w" in raw):
            raise _fail(key, "missing" + (" (or give c_w, the wheelbase)" if key == "c_r" else ""))
    q = {k: _as_float(k, v) for k, v in raw.items()}
    if not -math.pi / 2 < q["lambda"] < math.pi / 2:
        raise _fail("lambda", f"steer-axis tilt must lie in (-pi/2, pi/2) rad, got {q['lambda']!r}")
    if "c_w" in q:
        if q["c_w"] <= 0.0:
            raise _fail("c_w", f"wheelbase must be positive, got {q['c_w']!r} m")
        q["c_r"] = q.pop("c_w") * math.cos(q["lambda"]) + q["c_f"]
    q = {k: q[k] for k in NAMES}
    for key in ("m_r", "g"):
        if q[key] <= 0.0:
            raise _fail(key, f"must be positive, got {q[key]!r} {UNITS[key]}")
    for key in ("m_f", "S_r", "S_f"):
        if q[key] < 0.0:
            raise _fail(key, f"must not be negative, got {q[key]!r} {UNITS[key]}")
    if q["h_r"] <= 0.0:
        raise _fail("h_r", f"rear mass centre must be above the ground (> 0 m), got {q['h_r']!r}")
    if q["m_f"] > 0.0 and q["h_f"] <= 0.0:
        raise _fail("h_f", f"front mass centre must be above the ground (> 0 m), got {q['h_f']!r}")
    for body, name in (("R", "rear"), ("F", "front")):
        yy, yz, zz = q[f"{body}_yy"], q[f"{body}_yz"], q[f"{body}_zz"]
        for key, x in ((f"{body}_yy", yy), (f"{body}_zz", zz)):
            if x < 0.0:
                raise _fail(key, f"must not be negative, got {x!r} kg m^2")
        det = yy * zz - yz * yz
        if det < -PSD_TOLERANCE * max(yy, zz) ** 2 or (yy * zz == 0.0 and yz != 0.0):
            raise _fail(
                f"{body}_yz",
                f"{name} assembly inertia is not positive semi-definite "
                f"({body}_yy {body}_zz - {body}_yz^2 = {det:.6g} kg^2 m^4)",
            )
    if q["c_r"] <= q["c_f"]:
        raise _fail(
            "c_r",
            f"must exceed c_f = {q['c_f']!r} m (the wheelbase (c_r - c_f)/cos(lambda) must be "
            f"positive), got {q['c_r']!r} m",
        )
    return q


def validate_wheels(
    wheels: Mapping[str, object], values: Mapping[str, float], *, fit: bool = True
) -> dict[str, float]:
    """Check the ``[wheels]`` entries given, against the validated 17 ``values``.

    Parameters
    ----------
    wheels : mapping of str to number
        A subset of :data:`WHEEL_NAMES` (SI).
    values : mapping of str to float
        The validated 17 parameters.
    fit : bool, optional
        Also check that each wheel fits in its assembly (the mass and spin checks below).
        :func:`from_document` and :meth:`Assemblies17.replace` pass False: a split that
        does not fit is refused only where it is needed (:func:`to_parameter_set`).

    Returns
    -------
    dict of str to float
        The entries given, in the order of :data:`WHEEL_NAMES`.

    Raises
    ------
    ParameterError
        ``parameter 'NAME': ...`` for an unknown, non-number or non-finite entry, a
        radius that is not positive, a negative mass or inertia, a wheel at least as
        heavy as its assembly (``m_R >= m_r``; ``m_F >= m_f`` unless both are 0: the
        frame must keep some mass to place the assembly's mass centre) or a wheel whose
        spin inertia ``S r`` exceeds twice its diametral inertia.
    """
    for key in wheels:
        if key not in WHEEL_NAMES:
            raise _fail(key, f"unknown [wheels] entry (expected {', '.join(WHEEL_NAMES)})")
    w = {k: _as_float(k, wheels[k]) for k in WHEEL_NAMES if k in wheels}
    for key, x in w.items():
        if key.startswith("r_") and x <= 0.0:
            raise _fail(key, f"wheel radius must be positive, got {x!r} m")
        if x < 0.0:
            raise _fail(key, f"must not be negative, got {x!r} {WHEEL_UNITS[key]}")
    if not fit:
        return w
    if "m_R" in w and w["m_R"] >= values["m_r"]:
        raise _fail("m_R", f"rear wheel mass must be below m_r = {values['m_r']!r} kg")
    if "m_F" in w and (w["m_F"] >= values["m_f"] and not w["m_F"] == values["m_f"] == 0.0):
        raise _fail("m_F", f"front wheel mass must be below m_f = {values['m_f']!r} kg")
    for wheel, s in (("R", "S_r"), ("F", "S_f")):
        if f"I_{wheel}xx" in w:
            r = w.get(f"r_{wheel}", DEFAULT_RADIUS)
            spin, dia = values[s] * r, w[f"I_{wheel}xx"]
            if spin > 2.0 * dia * (1.0 + 1e-12):
                raise _fail(
                    f"I_{wheel}xx",
                    f"wheel diametral inertia {dia!r} kg m^2 is below half the spin inertia "
                    f"{s} r_{wheel} = {spin:.6g} kg m^2",
                )
    return w


def _get(q: Mapping, key: str, default):
    return q[key] if key in q else default


def _safe(x):
    """``x`` with zeros replaced by 1 (a denominator whose numerator is then zero)."""
    return np.where(x == 0, 1.0, x)


def benchmark_values(
    values: Mapping[str, float | np.ndarray], wheels: Mapping[str, float | np.ndarray] = {}
) -> dict[str, float | np.ndarray]:
    """The 25 benchmark parameters (and ``g``) of a per-assembly bicycle (17 -> 25).

    Vectorised (arrays broadcast) and free of float casts, so complex-step
    differentiation passes through it; not validated (:func:`to_parameter_set` is).

    Parameters
    ----------
    values : mapping of str to float or ndarray
        Keyed by :data:`NAMES` (SI).
    wheels : mapping of str to float or ndarray, optional
        ``[wheels]`` entries; missing ones take the defaults of the module docstring.

    Returns
    -------
    dict of str to float or ndarray
        Keyed by :data:`linear.parameters.PARAMETER_NAMES` (SI, Meijaard axes).
    """
    q = values
    lam = q["lambda"]
    cl = np.cos(lam)
    w = (q["c_r"] - q["c_f"]) / cl
    c = q["c_f"] / cl
    S_r, S_f = q["S_r"], q["S_f"]
    rR = _get(wheels, "r_R", DEFAULT_RADIUS)
    rF = _get(wheels, "r_F", DEFAULT_RADIUS)
    mR = _get(wheels, "m_R", S_r / rR)
    mF = _get(wheels, "m_F", S_f / rF)
    IRxx = _get(wheels, "I_Rxx", S_r * rR / 2)
    IFxx = _get(wheels, "I_Fxx", S_f * rF / 2)
    # Rear: frame B = assembly less wheel R (centre at x = 0, z = -rR).
    m_r, l_r, h_r = q["m_r"], q["l_r"], q["h_r"]
    mB = m_r - mR
    xB = m_r * l_r / mB
    zB = -(m_r * h_r - mR * rR) / mB
    dxR, dzR = -l_r, h_r - rR
    dxB, dzB = xB - l_r, zB + h_r
    IBxx = q["R_yy"] - IRxx - mR * dzR**2 - mB * dzB**2
    IBzz = q["R_zz"] - IRxx - mR * dxR**2 - mB * dxB**2
    IBxz = -q["R_yz"] + mR * dxR * dzR + mB * dxB * dzB
    # Front: frame H = assembly less wheel F (centre at x = w, z = -rF).
    m_f, l_f, h_f = q["m_f"], q["l_f"], q["h_f"]
    mH = m_f - mF
    some = mH != 0
    xH = w + np.where(some, m_f * l_f / _safe(mH), l_f)
    zH = np.where(some, (mF * rF - m_f * h_f) / _safe(mH), -h_f)
    dxF, dzF = -l_f, h_f - rF
    dxH, dzH = xH - (w + l_f), zH + h_f
    IHxx = q["F_yy"] - IFxx - mF * dzF**2 - mH * dzH**2
    IHzz = q["F_zz"] - IFxx - mF * dxF**2 - mH * dxH**2
    IHxz = -q["F_yz"] + mF * dxF * dzF + mH * dxH * dzH
    IByy = _get(wheels, "I_Byy", _larger_principal(IBxx, IBzz, IBxz))
    IHyy = _get(wheels, "I_Hyy", _larger_principal(IHxx, IHzz, IHxz))
    out = {
        "w": w, "c": c, "lambda": lam, "g": q["g"],
        "rR": rR, "mR": mR, "IRxx": IRxx, "IRyy": S_r * rR,
        "xB": xB, "zB": zB, "mB": mB, "IBxx": IBxx, "IByy": IByy, "IBzz": IBzz, "IBxz": IBxz,
        "xH": xH, "zH": zH, "mH": mH, "IHxx": IHxx, "IHyy": IHyy, "IHzz": IHzz, "IHxz": IHxz,
        "rF": rF, "mF": mF, "IFxx": IFxx, "IFyy": S_f * rF,
    }  # fmt: skip
    return {k: out[k] for k in PARAMETER_NAMES}


def _larger_principal(ixx, izz, ixz):
    """Larger principal moment (kg m^2) of the symmetric ``[[ixx, ixz], [ixz, izz]]``."""
    return 0.5 * (ixx + izz) + np.sqrt((0.5 * (ixx - izz)) ** 2 + ixz * ixz)


def from_benchmark(
    p: ParameterSet | Mapping[str, float | np.ndarray],
) -> tuple[dict[str, float | np.ndarray], dict[str, float | np.ndarray]]:
    """The per-assembly 17 parameters (and ``g``) and the ``[wheels]`` of 25 parameters.

    Vectorised and free of float casts (complex-step differentiation passes through).

    Parameters
    ----------
    p : ParameterSet or mapping of str to float or ndarray
        Benchmark parameters (SI, Meijaard axes: ``x`` forward, ``z`` down).

    Returns
    -------
    values : dict
        Keyed by :data:`NAMES` (not validated).
    wheels : dict
        Keyed by :data:`WHEEL_NAMES`: every entry, so that :func:`benchmark_values`
        gives the 25 back.
    """
    q = p.values if isinstance(p, ParameterSet) else p
    w, c, lam = q["w"], q["c"], q["lambda"]
    cl = np.cos(lam)
    rR, mR, mB, xB, zB = q["rR"], q["mR"], q["mB"], q["xB"], q["zB"]
    rF, mF, mH, xH, zH = q["rF"], q["mF"], q["mH"], q["xH"], q["zH"]
    m_r = mR + mB
    l_r = mB * xB / m_r
    h_r = (mR * rR - mB * zB) / m_r
    dxR, dzR = -l_r, h_r - rR
    dxB, dzB = xB - l_r, zB + h_r
    m_f = mH + mF
    l_f = mH * (xH - w) / _safe(m_f)
    h_f = (mF * rF - mH * zH) / _safe(m_f)
    dxF, dzF = -l_f, h_f - rF
    dxH, dzH = xH - w - l_f, zH + h_f
    values = {
        "m_r": m_r,
        "l_r": l_r,
        "h_r": h_r,
        "R_yy": q["IRxx"] + q["IBxx"] + mR * dzR**2 + mB * dzB**2,
        "R_yz": -(q["IBxz"] - mR * dxR * dzR - mB * dxB * dzB),
        "R_zz": q["IRxx"] + q["IBzz"] + mR * dxR**2 + mB * dxB**2,
        "S_r": q["IRyy"] / rR,
        "m_f": m_f,
        "l_f": l_f,
        "h_f": h_f,
        "F_yy": q["IFxx"] + q["IHxx"] + mF * dzF**2 + mH * dzH**2,
        "F_yz": -(q["IHxz"] - mF * dxF * dzF - mH * dxH * dzH),
        "F_zz": q["IFxx"] + q["IHzz"] + mF * dxF**2 + mH * dxH**2,
        "S_f": q["IFyy"] / rF,
        "lambda": lam,
        "c_f": c * cl,
        "c_r": (w + c) * cl,
        "g": q["g"],
    }
    wheels = {
        "r_R": rR, "r_F": rF, "m_R": mR, "m_F": mF,
        "I_Rxx": q["IRxx"], "I_Fxx": q["IFxx"], "I_Byy": q["IByy"], "I_Hyy": q["IHyy"],
    }  # fmt: skip
    return values, wheels


def totals(values: Mapping[str, float | np.ndarray]) -> dict[str, float | np.ndarray]:
    """The whole-bicycle form of :mod:`design.papadopoulos` (``m_t ... c_w, g``).

    Vectorised and free of float casts. With ``y`` forward and ``z`` up from ``P_r`` the
    front mass centre is at ``(c_w + l_f, h_f)``; the steer-axis terms are those of
    the report's Appendix A, ``d = l_f cos(lambda) + h_f sin(lambda) - c_f``::

        F_ll = m_f d^2 + F_yy sin^2(lambda) - F_yz sin(2 lambda) + F_zz cos^2(lambda)
        F_ly = -m_f h_f d - F_yy sin(lambda) + F_yz cos(lambda)
        F_lz = m_f (c_w + l_f) d - F_yz sin(lambda) + F_zz cos(lambda)

    Parameters
    ----------
    values : mapping of str to float or ndarray
        Keyed by :data:`NAMES` (SI).

    Returns
    -------
    dict
        Keyed by :data:`design.papadopoulos.NAMES` (not validated).
    """
    q = values
    lam = q["lambda"]
    sl, cl = np.sin(lam), np.cos(lam)
    cw = (q["c_r"] - q["c_f"]) / cl
    m_r, l_r, h_r = q["m_r"], q["l_r"], q["h_r"]
    m_f, h_f = q["m_f"], q["h_f"]
    y_f = cw + q["l_f"]
    m_t = m_r + m_f
    d = q["l_f"] * cl + h_f * sl - q["c_f"]
    return {
        "m_t": m_t,
        "h_t": (m_r * h_r + m_f * h_f) / m_t,
        "l_t": (m_r * l_r + m_f * y_f) / m_t,
        "m_f": m_f,
        "h_f": h_f,
        "l_f": q["l_f"],
        "T_yy": q["R_yy"] + m_r * h_r**2 + q["F_yy"] + m_f * h_f**2,
        "T_yz": q["R_yz"] - m_r * l_r * h_r + q["F_yz"] - m_f * y_f * h_f,
        "T_zz": q["R_zz"] + m_r * l_r**2 + q["F_zz"] + m_f * y_f**2,
        "F_ll": m_f * d**2 + q["F_yy"] * sl**2 - q["F_yz"] * 2 * sl * cl + q["F_zz"] * cl**2,
        "F_ly": -m_f * h_f * d - q["F_yy"] * sl + q["F_yz"] * cl,
        "F_lz": m_f * y_f * d - q["F_yz"] * sl + q["F_zz"] * cl,
        "S_f": q["S_f"],
        "S_r": q["S_r"],
        "lambda": lam,
        "c_f": q["c_f"],
        "c_w": cw,
        "g": q["g"],
    }


def from_parameter_set(p: ParameterSet) -> Assemblies17:
    """The per-assembly form of a benchmark :class:`ParameterSet`, with all its wheels.

    Exact: :func:`to_parameter_set` gives the 25 back to a few ulp (module tests).

    Parameters
    ----------
    p : ParameterSet
        The bicycle (25 benchmark parameters).
    """
    raw, wheels = from_benchmark(p)
    values = validate({k: float(v) for k, v in raw.items()})
    w = validate_wheels({k: float(v) for k, v in wheels.items()}, values)
    return Assemblies17(values, w, name=p.name, source=p.source, file=p.file)


def _defaults_missing(a: Assemblies17) -> list[str]:
    return [k for k in ("r_R", "r_F") if k not in a.wheels]


def notional_wheels(values: Mapping[str, float]) -> dict[str, float]:
    """A wheel/frame split that fits any physical 17: massless wheels, ring inertias.

    Each wheel is given zero mass, so its frame keeps the whole assembly's mass and mass
    centre, and the inertia of a thin ring, ``I_yy = S r``, ``I_xx = S r / 2``. The
    radius is :data:`DEFAULT_RADIUS`, or less where that ring's diametral inertia would
    exceed the assembly's smaller principal moment in its ``yz`` plane (``r = lambda_min /
    S``, half that moment left to the frame). The frames' pitch inertias are the larger
    principal moments (the triangle inequality holds). The linear equations do not
    depend on any of this (Papadopoulos 1987, Appendix A footnote: the 17 define the
    bicycle mechanically; tests/test_assemblies.py checks it to 1e-12).

    Parameters
    ----------
    values : mapping of str to float
        The validated 17 (:func:`validate`).

    Returns
    -------
    dict of str to float
        ``[wheels]`` entries keyed by :data:`WHEEL_NAMES` but the pitch inertias.

    Raises
    ------
    ParameterError
        Naming ``S_r`` / ``S_f`` for a spinning wheel in an assembly whose ``yz``
        inertia is singular (no wheel of positive radius fits: not a physical bicycle).
    """
    out: dict[str, float] = {}
    for wheel, body, assembly in (("R", "R", "r"), ("F", "F", "f")):
        spin = values[f"S_{assembly}"]
        yy, yz, zz = values[f"{body}_yy"], values[f"{body}_yz"], values[f"{body}_zz"]
        low = 0.5 * (yy + zz) - math.hypot(0.5 * (yy - zz), yz)
        radius = DEFAULT_RADIUS
        if spin > 0.0:
            if low <= 0.0:
                raise _fail(
                    f"S_{assembly}",
                    f"a spinning wheel (S_{assembly} = {spin!r} kg m) needs a diametral inertia "
                    f"in every direction of the plane, but the {assembly} assembly's yz "
                    f"inertia is singular ({body}_yy {body}_zz - {body}_yz^2 = 0): not a "
                    "physical bicycle",
                )
            radius = min(radius, low / spin)
        out[f"r_{wheel}"] = radius
        out[f"m_{wheel}"] = 0.0
        out[f"I_{wheel}xx"] = spin * radius / 2.0
    return out


def _split_error(values: Mapping[str, float], wheels: Mapping[str, float]) -> None:
    """Raise the :class:`ParameterError` of a split that does not fit, else return."""
    validate_wheels(wheels, values)
    for wheel, assembly in (("R", "r"), ("F", "f")):
        key, m = f"m_{wheel}", values[f"m_{assembly}"]
        if key not in wheels:
            s, r = values[f"S_{assembly}"], wheels.get(f"r_{wheel}", DEFAULT_RADIUS)
            ring = s / r
            if ring >= m and not ring == m == 0.0:
                raise _fail(
                    f"S_{assembly}",
                    f"the default ring wheel (mass S_{assembly}/r_{wheel} = {ring:.6g} kg) is "
                    f"not lighter than m_{assembly} = {m!r} kg; give [wheels] m_{wheel} and "
                    f"I_{wheel}xx",
                )


def _split_set(a: Assemblies17, values: Mapping[str, float], wheels: Mapping[str, float]):
    _split_error(values, wheels)
    q = {k: float(v) for k, v in benchmark_values(values, wheels).items()}
    try:
        return from_mapping(q, name=a.name, source=a.source, allow_massless=True)
    except ParameterError as exc:
        raise _as_17_error(exc, wheels) from None


def to_parameter_set(
    a: Assemblies17, *, warn_defaults: bool = False, strict: bool = False
) -> ParameterSet:
    """The 25 benchmark parameters (and ``g``) of a per-assembly bicycle, validated.

    Every physical 17 gives a set: where the wheel/frame split (the ``[wheels]`` given,
    or the default ring wheels) does not fit in its assembly -- e.g. a front mass centre
    raised to ``h_f = 0.7`` m leaves the default 3 kg wheel's frame a negative inertia --
    the set is made with :func:`notional_wheels` instead (unless ``strict``), warned
    with a :class:`NotionalSplitWarning`, and is
    :attr:`~linear.parameters.ParameterSet.linear_only` (massless wheels): the linear
    equations are those of the 17 exactly (Papadopoulos 1987, Appendix A footnote), the
    nonlinear models refuse it, naming the massless wheel.

    Parameters
    ----------
    a : Assemblies17
    warn_defaults : bool, optional
        Warn (:class:`DefaultWheelsWarning`) when ``a.wheels`` lacks ``r_R`` or ``r_F``.
    strict : bool, optional
        Refuse a split that does not fit (the :class:`ParameterError` naming the entry)
        instead of using the notional one.

    Returns
    -------
    ParameterSet
        Name and source of ``a``; built with ``allow_massless=True`` (a zero mass or
        spin gives a :attr:`~linear.parameters.ParameterSet.linear_only` set). A notional
        set's ``source`` ends with ``; linear only: notional wheel/frame split``.

    Raises
    ------
    ParameterError
        Naming the 17-level or ``[wheels]`` entry when the wheels (given or default) do
        not fit in their assembly and ``strict`` is set, or when no split fits (a
        spinning wheel in a singular assembly inertia, :func:`notional_wheels`).
    """
    values = validate(a.values)
    wheels = validate_wheels(a.wheels, values, fit=False)
    missing = _defaults_missing(a)
    try:
        p = _split_set(a, values, wheels)
    except ParameterError as exc:
        if strict:
            raise
        notional = notional_wheels(values)
        p = None
        for which in ("F", "R", "RF"):  # the front alone, the rear alone, then both
            mine = {k for w in which for k in _SPLIT_KEYS[w]}
            trial = {k: v for k, v in wheels.items() if k not in mine}
            trial.update({k: v for k, v in notional.items() if k in mine})
            try:
                p = _split_set(a, values, trial)
                break
            except ParameterError:
                continue
        if p is None:
            raise exc from None
        where = a.file or a.name
        warnings.warn(
            f"bike: {where}: its wheel/frame split does not fit ({exc}); the linear "
            "equations, which need only the 17, use a massless notional wheel; simulate "
            "and compare (MuJoCo, the exact model) need [wheels] r_F, m_F, I_Fxx (r_R, "
            "m_R, I_Rxx) that fit in the assemblies",
            NotionalSplitWarning,
            stacklevel=_caller_level(),
        )
        note = NOTIONAL_NOTE
        return ParameterSet(
            values=p.values,
            name=p.name,
            source=f"{p.source}; {note}" if p.source else note,
            linear_only=True,
        )
    if warn_defaults and missing:
        where = a.file or a.name
        warnings.warn(
            f"bike: {where} gives no {' or '.join(missing)} in [wheels]: using "
            f"{DEFAULT_RADIUS} m and ring wheels of mass S/r; the linear equations do not "
            "depend on them, the nonlinear models (simulate, compare) do",
            DefaultWheelsWarning,
            stacklevel=_caller_level(),
        )
    return p


def _as_17_error(exc: ParameterError, wheels: Mapping[str, float]) -> ParameterError:
    text = str(exc)
    prefix = "parameter '"
    if not text.startswith(prefix):
        return exc
    key, _, rest = text[len(prefix) :].partition("': ")
    origin = _ORIGIN.get(key)
    if origin is None:
        return exc
    where = f"as {key} of the 25-parameter form"
    if key in _FRAME_PARTS:
        which = "F" if key.startswith(("IH", "mH", "xH", "zH")) else "R"
        own = {"R": ("r_R", "m_R", "I_Rxx"), "F": ("r_F", "m_F", "I_Fxx")}[which]
        if all(k in wheels for k in own):
            where += ": the assembly less its wheel of [wheels]"
        else:
            where += (
                ": the assembly less its wheel, partly the default ring wheel of radius "
                f"{DEFAULT_RADIUS} m; give [wheels] entries"
            )
    return ParameterError(f"parameter '{origin}': {rest} ({where})")


def to_papadopoulos17(a: Assemblies17):
    """The whole-bicycle form (:class:`design.papadopoulos.Papadopoulos17`), validated.

    Use it with :func:`design.papadopoulos.coefficients`; it equals
    :func:`design.papadopoulos.from_parameter_set` of :func:`to_parameter_set`.

    Parameters
    ----------
    a : Assemblies17
        The bicycle.
    """
    from . import papadopoulos as pap

    raw = {k: float(v) for k, v in totals(validate(a.values)).items()}
    return pap.Papadopoulos17(
        pap.validate(raw), name=a.name, source=f"whole-bicycle form of {a.source}"
    )


def from_document(doc: Mapping[str, object], origin: str, default_name: str) -> Assemblies17:
    """An :class:`Assemblies17` from a parsed TOML document (module docstring).

    Parameters
    ----------
    doc : mapping
        The parsed TOML document.
    origin : str
        Where it came from (a path), for messages.
    default_name : str
        The bicycle's name when the document gives none.

    Raises
    ------
    ParameterError
        ``bike: ORIGIN ...`` for a missing table or an unknown top-level key;
        ``parameter 'NAME': ...`` for an entry in the wrong table or a bad value.
    """
    for key in doc:
        if key not in _TOP_LEVEL:
            raise ParameterError(
                f"bike: {origin} has unknown top-level key '{key}' (a per-assembly file "
                "has name, source, g, [rear], [front], [geometry] and optional [wheels])"
            )
    home = {k: t for t, keys in TABLES.items() for k in keys}
    home["lam"] = "geometry"
    flat: dict[str, object] = {}
    wheels: dict[str, object] = {}
    for table in ("rear", "front", "geometry", "wheels"):
        entries = doc.get(table)
        if entries is None and table == "wheels":
            continue
        if not isinstance(entries, dict):
            raise ParameterError(f"bike: {origin} has no [{table}] table")
        for key, value in entries.items():
            if key == "g":
                raise _fail("g", f"belongs at the top level, not in [{table}]")
            if key not in home:
                raise _fail(
                    f"{table}.{key}",
                    f"unknown (expected {', '.join(TABLES[table])} in [{table}])",
                )
            if home[key] != table:
                raise _fail(key, f"belongs in [{home[key]}], not in [{table}]")
            (wheels if table == "wheels" else flat)[key] = value
    if "g" in doc:
        flat["g"] = doc["g"]
    meta = {}
    for key in ("name", "source"):
        value = doc.get(key, "")
        if not isinstance(value, str):
            raise ParameterError(f"bike: {origin} key '{key}' must be a string")
        meta[key] = value
    values = validate(flat)
    return Assemblies17(
        values,
        validate_wheels(wheels, values, fit=False),
        name=meta["name"] or default_name,
        source=meta["source"] or origin,
        file=origin,
    )


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_toml(a: Assemblies17, header: tuple[str, ...] = ()) -> str:
    """TOML text of a per-assembly bicycle, readable by ``--bike`` (``loading.load_assemblies``).

    Parameters
    ----------
    a : Assemblies17
    header : tuple of str
        Comment lines written first (without ``#``).

    Returns
    -------
    str
        ``name``, ``source``, ``g``, ``[rear]``, ``[front]``, ``[geometry]`` (``c_r``,
        with the wheelbase in its comment) and, when ``a.wheels`` has entries,
        ``[wheels]``; each value ``repr``-exact with its unit and meaning.
    """
    lines = [f"# {h}".rstrip() for h in header]
    lines += [
        "# Papadopoulos (1987) per-assembly 17 defining parameters (Appendix A footnote):",
        "# report axes y forward, z up, each assembly's mass centre from its own wheel contact;",
        "# inertias about the assembly's mass centre, products as tensor components",
        "# (-sum m dy dz). SI units. See docs/design_parameters17.md and design/assemblies.py.",
        f"name = {_toml_str(a.name)}",
        f"source = {_toml_str(a.source)}",
        f"g = {float(a.values['g'])!r}  # m/s^2; {DESCRIPTIONS['g']}",
    ]
    notes = dict(DESCRIPTIONS)
    notes["c_r"] += f"; wheelbase c_w = (c_r - c_f)/cos(lambda) = {a.wheelbase:.6g} m"
    notes["lambda"] += f"; head angle {90 - math.degrees(a.values['lambda']):.6g} deg"
    tables = {
        "rear": NAMES[0:7],
        "front": NAMES[7:14],
        "geometry": ("lambda", "c_f", "c_r"),
    }
    for table, keys in tables.items():
        lines += ["", f"[{table}]"]
        for key in keys:
            lines.append(f"{key} = {float(a.values[key])!r}  # {UNITS[key]}; {notes[key]}")
    if a.wheels:
        lines += [
            "",
            "# Not among the 17: wheel radii and how each assembly splits into wheel + frame",
            "# (the linear equations do not depend on the split; the nonlinear models need the",
            "# radii). Entries left out take defaults (docs/design_parameters17.md).",
            "[wheels]",
        ]
        for key in WHEEL_NAMES:
            if key in a.wheels:
                value = float(a.wheels[key])
                lines.append(f"{key} = {value!r}  # {WHEEL_UNITS[key]}; {DESCRIPTIONS[key]}")
    return "\n".join(lines) + "\n"


def template_text() -> str:
    """The per-assembly template (``linear/data/template17.toml``): the benchmark bicycle.

    It loads back (``--bike``) to the benchmark's 25 values to a few ulp, under the name
    ``my bicycle``.
    """
    from whipple.linear.parameters import load as load_parameters

    bench = from_parameter_set(load_parameters("benchmark"))
    mine = Assemblies17(bench.values, bench.wheels, name="my bicycle", source="")
    return to_toml(
        mine,
        header=(
            "Per-assembly 17-parameter file of the whipple-rig: the benchmark bicycle of",
            "Meijaard et al. 2007, Table 1. Edit any entry alone (head angle, trail, a mass);",
            "use it as: whipple stability --bike THIS_FILE.toml",
        ),
    )
