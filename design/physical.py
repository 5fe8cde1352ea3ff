"""Physical bicycle designs (Papadopoulos's level F1) and the chain F1 -> F2 -> F_CO.

Papadopoulos (1987), section IV, "Computer evaluation": a first program reads a file
``F1`` of wheel sizes and masses, rider size, mass and posture, seat position,
handlebar-bag mass, head angle and fork rake; it writes ``F2``, the defining parameters;
the next program writes ``F_CO``, the coefficients of the powers of speed in the
Routh-Hurwitz tests. Here ``F2`` is both the 25 benchmark parameters of Meijaard 2007
(:mod:`linear.parameters`) and the report's 17-parameter form
(:mod:`design.papadopoulos`); ``F_CO`` is :func:`coefficient_report`.

F1 file (TOML; lengths m, masses kg, inertias kg m^2, angles in degrees)
    Positions are ``[x, h]``: forward of the rear contact and *height above the ground*.

    ``[frame]``: ``wheelbase``, ``head_angle`` (from the horizontal), ``fork_offset``
    (perpendicular distance of the front axle ahead of the steer axis), ``mass``,
    ``cm``, and ``inertia = {xx, yy, zz, xz}`` (about the mass centre, Meijaard axes;
    ``xz`` optional, default 0) or ``gyration = [kx, ky, kz]`` (radii of gyration, m),
    not both. Trail follows from the geometry:
    ``c = (r_F sin(lambda) - offset) / cos(lambda)``.

    ``[fork]``: fork, stem and handlebar without the front wheel; ``mass``, ``cm`` and
    ``inertia`` or ``gyration``.

    ``[wheels.rear]``, ``[wheels.front]``: ``radius`` and either ``mass`` with
    ``inertia = [diametral, spin]``, or a tyre/rim description ``tyre_mass``,
    ``rim_mass``, ``spokes_mass``, ``hub_mass`` (each optional, default 0 kg, their sum
    positive; optional ``tyre_section``, default 0.03 m; ``hub_radius`` 0.02 m;
    ``hub_width`` 0.10 m): tyre and rim a thin ring at ``radius - tyre_section / 2``,
    spokes uniform radial rods, hub a solid cylinder. The two descriptions do not mix.

    ``[rider]``: ``mass`` and either a lumped body (``cm`` and ``inertia`` or
    ``gyration``, as for the frame) or a posture:
    ``height`` (m), ``hip = [x, h]`` (saddle contact), ``bottom_bracket = [x, h]``,
    ``torso_lean`` (deg forward of vertical). The posture model puts 68 % of the mass in
    head, trunk and arms (a uniform cylinder of radius 0.15 m and length ``0.40 height``
    from the hip along the torso) and 32 % in the legs (a uniform cylinder of radius
    0.07 m from the hip to the bottom bracket) -- orders of magnitude, not anthropometry.
    A rider of ``mass = 0`` is no rider. The lumped and posture descriptions do not mix.

    ``[[extra]]``: added masses (handlebar bag, luggage): ``mass``, ``cm``, ``assembly``
    (``"front"`` or ``"rear"``, default ``"rear"``), optional ``name`` (a label),
    optional ``inertia`` or ``gyration``; a point mass otherwise.

    Top level: ``name``, ``source``, ``g`` (default 9.81 m/s^2).

Every problem raises :class:`linear.parameters.ParameterError` whose message starts
``parameter 'SECTION.KEY':``. Every table's keys are checked (:func:`check_design_keys`):
a key a table does not take (a misspelling such as ``rim_mas``) is refused as
``parameter 'wheels.rear.rim_mas': unknown key (expected one of ...)``, and keys of two
alternative descriptions given together (a wheel's ``mass`` with its ``tyre_mass``, a
rider's ``cm`` with its ``height``, ``inertia`` with ``gyration``) are refused naming both,
rather than one of them being silently ignored.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from whipple.linear.parameters import (
    InertiaWarning,
    ParameterError,
    ParameterSet,
    _fail,
    from_mapping,
    parse_toml,
)

__all__ = [
    "Body",
    "combine",
    "wheel_inertia",
    "rider_body",
    "load_design",
    "check_design_keys",
    "design_to_parameters",
    "design_from_file",
    "typical_design",
    "parameters_to_toml",
]

_UPPER_FRACTION = 0.68
_UPPER_LENGTH = 0.40
_UPPER_RADIUS = 0.15
_LEG_RADIUS = 0.07


#: The keys each F1 table takes (the alternatives of a table are in :data:`_WAYS`).
_TOP_KEYS = ("name", "source", "g", "frame", "fork", "wheels", "rider", "extra")
_BODY_INERTIA = ("inertia", "gyration")
_FRAME_KEYS = ("wheelbase", "head_angle", "fork_offset", "mass", "cm", *_BODY_INERTIA)
_FORK_KEYS = ("mass", "cm", *_BODY_INERTIA)
_WHEELS_KEYS = ("rear", "front")
_WHEEL_PARTS = ("tyre_mass", "rim_mass", "spokes_mass", "hub_mass")
_WHEEL_RIM = (*_WHEEL_PARTS, "tyre_section", "hub_radius", "hub_width")
_WHEEL_KEYS = ("radius", "mass", "inertia", *_WHEEL_RIM)
_POSTURE = ("height", "hip", "bottom_bracket", "torso_lean")
_RIDER_KEYS = ("mass", "cm", *_BODY_INERTIA, *_POSTURE)
_EXTRA_KEYS = ("name", "mass", "cm", "assembly", *_BODY_INERTIA)
_INERTIA_KEYS = ("xx", "yy", "zz", "xz")

#: Alternative descriptions within a table: (keys of one, keys of the other, what they are).
_WAYS: dict[str, tuple[tuple[str, ...], tuple[str, ...], str]] = {
    "body": (("inertia",), ("gyration",), "give inertia or gyration, not both"),
    "wheel": (
        ("mass", "inertia"),
        _WHEEL_RIM,
        "a wheel is mass and inertia, or a tyre/rim/spoke/hub description, not both",
    ),
    "rider": (
        ("cm", *_BODY_INERTIA),
        _POSTURE,
        "a rider is lumped (cm and inertia) or a posture (height, hip, ...), not both",
    ),
}


def _check_keys(name: str, table: Mapping, allowed: tuple[str, ...]) -> None:
    """Refuse a key of ``table`` that is not in ``allowed`` (``name``: the table's path)."""
    for key in table:
        if key not in allowed:
            full = f"{name}.{key}" if name else str(key)
            raise _fail(full, f"unknown key (expected one of {', '.join(allowed)})")


def _check_one_way(name: str, table: Mapping, way: str) -> None:
    """Refuse keys of two alternative descriptions (:data:`_WAYS`) in one table."""
    first, second, what = _WAYS[way]
    a = [k for k in first if k in table]
    b = [k for k in second if k in table]
    if a and b:
        raise _fail(f"{name}.{b[0]}", f"cannot be combined with {name}.{a[0]} ({what})")


def _check_body_keys(name: str, table: Mapping, allowed: tuple[str, ...]) -> None:
    _check_keys(name, table, allowed)
    _check_one_way(name, table, "body")
    inertia = table.get("inertia")
    if isinstance(inertia, dict):
        _check_keys(f"{name}.inertia", inertia, _INERTIA_KEYS)


def _check_wheel_keys(name: str, table: Mapping) -> None:
    _check_keys(name, table, _WHEEL_KEYS)
    _check_one_way(name, table, "wheel")


def _check_rider_keys(name: str, table: Mapping) -> None:
    _check_body_keys(name, table, _RIDER_KEYS)
    _check_one_way(name, table, "rider")


def check_design_keys(doc: Mapping) -> None:
    """Check that every table of an F1 document has only keys that table takes.

    Parameters
    ----------
    doc : mapping
        A parsed F1 file (module docstring). Tables that are missing or of the wrong
        type are left to :func:`design_to_parameters`, which names them.

    Raises
    ------
    ParameterError
        ``parameter 'TABLE.KEY': unknown key (expected one of ...)`` for a key the
        table does not take (``wheels.rear.rim_mas``, ``frame.inertia.xy``,
        ``extra[0].colour``), or ``parameter 'TABLE.KEY': cannot be combined with
        TABLE.OTHER (...)`` for keys of two alternative descriptions in one table.
    """
    _check_keys("", doc, _TOP_KEYS)
    for key, allowed in (("frame", _FRAME_KEYS), ("fork", _FORK_KEYS)):
        t = doc.get(key)
        if isinstance(t, dict):
            _check_body_keys(key, t, allowed)
    wheels = doc.get("wheels")
    if isinstance(wheels, dict):
        _check_keys("wheels", wheels, _WHEELS_KEYS)
        for key in _WHEELS_KEYS:
            t = wheels.get(key)
            if isinstance(t, dict):
                _check_wheel_keys(f"wheels.{key}", t)
    rider = doc.get("rider")
    if isinstance(rider, dict):
        _check_rider_keys("rider", rider)
    extras = doc.get("extra")
    if isinstance(extras, list):
        for i, ex in enumerate(extras):
            if isinstance(ex, dict):
                _check_body_keys(f"extra[{i}]", ex, _EXTRA_KEYS)


@dataclass(frozen=True)
class Body:
    """A rigid body in the symmetry plane, Meijaard axes (``x`` forward, ``z`` down).

    Attributes
    ----------
    mass : float
        Mass (kg).
    x, z : float
        Mass centre relative to the rear contact (m); ``z`` is negative above ground.
    ixx, iyy, izz, ixz : float
        Inertia tensor about the mass centre (kg m^2); ``ixz`` a tensor component.
    """

    mass: float
    x: float
    z: float
    ixx: float
    iyy: float
    izz: float
    ixz: float


def combine(bodies: list[Body]) -> Body:
    """One rigid body from several (parallel-axis theorem in the symmetry plane).

    Parameters
    ----------
    bodies : list of Body
        At least one body with positive total mass.

    Returns
    -------
    Body
        Total mass (kg), mass centre (m) and central inertia (kg m^2).
    """
    m = sum(b.mass for b in bodies)
    x = sum(b.mass * b.x for b in bodies) / m
    z = sum(b.mass * b.z for b in bodies) / m
    ixx = iyy = izz = ixz = 0.0
    for b in bodies:
        dx, dz = b.x - x, b.z - z
        ixx += b.ixx + b.mass * dz * dz
        iyy += b.iyy + b.mass * (dx * dx + dz * dz)
        izz += b.izz + b.mass * dx * dx
        ixz += b.ixz - b.mass * dx * dz
    return Body(m, x, z, ixx, iyy, izz, ixz)


def _number(name: str, table: Mapping, key: str, default: float | None = None) -> float:
    if key not in table:
        if default is None:
            raise _fail(name, "missing")
        return default
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _fail(name, f"must be a number, got {v!r}")
    x = float(v)
    if not math.isfinite(x):
        raise _fail(name, f"must be finite, got {x!r}")
    return x


def _positive(name: str, table: Mapping, key: str, default: float | None = None) -> float:
    x = _number(name, table, key, default)
    if x <= 0.0:
        raise _fail(name, f"must be positive, got {x!r}")
    return x


def _point(name: str, table: Mapping, key: str = "cm") -> tuple[float, float]:
    v = table.get(key)
    if not isinstance(v, list) or len(v) != 2:
        raise _fail(name, "must be [x, height] in m (forward of the rear contact, above ground)")
    x = _number(name, {"x": v[0]}, "x")
    h = _number(name, {"h": v[1]}, "h")
    if h <= 0.0:
        raise _fail(name, f"height must be above the ground (> 0 m), got {h!r}")
    return x, h


def _cylinder(mass: float, radius: float, length: float, lean: float) -> tuple[float, ...]:
    """Central inertia (ixx, iyy, izz, ixz) of a uniform cylinder leaning ``lean`` rad."""
    ia = 0.5 * mass * radius * radius
    it = mass * (3.0 * radius * radius + length * length) / 12.0
    ax, az = math.sin(lean), -math.cos(lean)  # axis (Meijaard x, z), pointing up
    return (
        it + (ia - it) * ax * ax,
        it,
        it + (ia - it) * az * az,
        (ia - it) * ax * az,
    )


def _inertia(name: str, table: Mapping, mass: float) -> tuple[float, float, float, float]:
    if "inertia" in table:
        t = table["inertia"]
        if not isinstance(t, dict):
            raise _fail(f"{name}.inertia", "must be a table {xx, yy, zz, xz} in kg m^2")
        _check_keys(f"{name}.inertia", t, _INERTIA_KEYS)
        vals = tuple(
            _number(f"{name}.inertia.{k}", t, k, 0.0 if k == "xz" else None)
            for k in ("xx", "yy", "zz", "xz")
        )
        for k, v in zip(("xx", "yy", "zz"), vals, strict=False):
            if v <= 0.0:
                raise _fail(f"{name}.inertia.{k}", f"must be positive, got {v!r} kg m^2")
        return vals  # type: ignore[return-value]
    if "gyration" in table:
        k = table["gyration"]
        if not isinstance(k, list) or len(k) != 3:
            raise _fail(f"{name}.gyration", "must be [kx, ky, kz] in m")
        ks = [_positive(f"{name}.gyration", {"k": v}, "k") for v in k]
        return (mass * ks[0] ** 2, mass * ks[1] ** 2, mass * ks[2] ** 2, 0.0)
    raise _fail(f"{name}.inertia", "missing (give inertia = {xx, yy, zz, xz} or gyration)")


def wheel_inertia(table: Mapping, name: str = "wheel") -> tuple[float, float, float, float]:
    """Radius (m), mass (kg), diametral and spin inertia (kg m^2) of a wheel description.

    Parameters
    ----------
    table : mapping
        ``radius`` and ``mass`` with ``inertia = [diametral, spin]``, or a tyre/rim
        description (module docstring).
    name : str
        Prefix of parameter names in error messages.

    Returns
    -------
    (radius, mass, I_diametral, I_spin) : tuple of float

    Raises
    ------
    ParameterError
        Naming ``NAME.KEY`` for a missing, unknown or non-physical entry, or for keys of
        both descriptions (``mass`` with ``tyre_mass``) in one table.
    """
    _check_wheel_keys(name, table)
    r = _positive(f"{name}.radius", table, "radius")
    if "mass" in table or "inertia" in table:
        m = _positive(f"{name}.mass", table, "mass")
        v = table.get("inertia")
        if v is None:
            raise _fail(f"{name}.inertia", "missing (give inertia = [diametral, spin] in kg m^2)")
        if not isinstance(v, list) or len(v) != 2:
            raise _fail(f"{name}.inertia", "must be [diametral, spin] in kg m^2")
        dia = _positive(f"{name}.inertia", {"d": v[0]}, "d")
        spin = _positive(f"{name}.inertia", {"s": v[1]}, "s")
        if spin > 2.0 * dia:
            raise _fail(
                f"{name}.inertia",
                f"spin inertia {spin!r} kg m^2 exceeds twice the diametral {dia!r} kg m^2",
            )
        if spin > m * r * r * (1 + 1e-12):
            raise _fail(
                f"{name}.inertia",
                f"spin inertia {spin!r} kg m^2 exceeds mass * radius^2 = {m * r * r:.6g} kg m^2 "
                "(no mass can lie outside the tyre)",
            )
        return r, m, dia, spin
    parts = {k: _number(f"{name}.{k}", table, k, 0.0) for k in _WHEEL_PARTS}
    for k, v in parts.items():
        if v < 0.0:
            raise _fail(f"{name}.{k}", f"must not be negative, got {v!r} kg")
    m = sum(parts.values())
    if m <= 0.0:
        raise _fail(f"{name}.mass", "missing (give mass and inertia, or tyre/rim/spoke/hub masses)")
    section = _positive(f"{name}.tyre_section", table, "tyre_section", 0.03)
    hub_r = _positive(f"{name}.hub_radius", table, "hub_radius", 0.02)
    hub_w = _positive(f"{name}.hub_width", table, "hub_width", 0.10)
    if section >= r or hub_r >= r - section:
        raise _fail(f"{name}.tyre_section", "tyre section and hub must fit inside the radius")
    ring_r = r - 0.5 * section
    spin = (
        (parts["tyre_mass"] + parts["rim_mass"]) * ring_r**2
        + parts["spokes_mass"] * (ring_r**3 - hub_r**3) / (3.0 * (ring_r - hub_r))
        + 0.5 * parts["hub_mass"] * hub_r**2
    )
    hub_dia = parts["hub_mass"] * (3.0 * hub_r**2 + hub_w**2) / 12.0
    dia = 0.5 * (spin - 0.5 * parts["hub_mass"] * hub_r**2) + hub_dia
    return r, m, dia, spin


def rider_body(table: Mapping, name: str = "rider") -> Body | None:
    """The rider as a rigid body, from a lumped description or a posture.

    Parameters
    ----------
    table : mapping
        ``mass`` and either ``cm`` + ``inertia`` or ``height``, ``hip``,
        ``bottom_bracket``, ``torso_lean`` (module docstring).
    name : str
        Prefix of parameter names in error messages.

    Returns
    -------
    Body or None
        ``None`` for ``mass = 0`` (no rider).

    Raises
    ------
    ParameterError
        Naming ``NAME.KEY`` for a missing, unknown or non-physical entry, or for keys of
        both descriptions (``cm`` with ``height``) in one table.
    """
    _check_rider_keys(name, table)
    m = _number(f"{name}.mass", table, "mass")
    if m < 0.0:
        raise _fail(f"{name}.mass", f"must not be negative, got {m!r} kg")
    if m == 0.0:
        return None
    if any(k in table for k in _WAYS["rider"][0]):
        x, h = _point(f"{name}.cm", table)
        return Body(m, x, -h, *_inertia(name, table, m))
    height = _positive(f"{name}.height", table, "height")
    if not 0.5 < height < 2.6:
        raise _fail(f"{name}.height", f"must lie in (0.5, 2.6) m for a human rider, got {height!r}")
    hx, hh = _point(f"{name}.hip", table, "hip")
    bx, bh = _point(f"{name}.bottom_bracket", table, "bottom_bracket")
    lean_deg = _number(f"{name}.torso_lean", table, "torso_lean")
    if not -30.0 <= lean_deg <= 90.0:
        raise _fail(f"{name}.torso_lean", f"must lie in [-30, 90] deg, got {lean_deg!r}")
    if bh >= hh:
        raise _fail(f"{name}.bottom_bracket", "must be below the hip")
    lean = math.radians(lean_deg)
    lu = _UPPER_LENGTH * height
    mu = _UPPER_FRACTION * m
    upper = Body(
        mu,
        hx + 0.5 * lu * math.sin(lean),
        -(hh + 0.5 * lu * math.cos(lean)),
        *_cylinder(mu, _UPPER_RADIUS, lu, lean),
    )
    dx, dh = hx - bx, hh - bh
    ll = math.hypot(dx, dh)
    if ll > 0.6 * height:
        raise _fail(
            f"{name}.hip",
            f"hip to bottom bracket is {ll:.3f} m, longer than the legs (about 0.6 * height)",
        )
    ml = m - mu
    legs = Body(
        ml, 0.5 * (hx + bx), -0.5 * (hh + bh), *_cylinder(ml, _LEG_RADIUS, ll, math.atan2(dx, dh))
    )
    return combine([upper, legs])


def load_design(spec: str | Path) -> dict:
    """Read an F1 design file (TOML) into a dictionary.

    Parameters
    ----------
    spec : str or Path
        The F1 design file (TOML), or ``typical`` for the built-in design.

    Raises
    ------
    ParameterError
        ``design: ...`` when the file cannot be read or parsed, or is a file of another
        kind (a benchmark parameter file, a 17-parameter file), named in the message;
        ``parameter 'TABLE.KEY': ...`` for a key a table does not take
        (:func:`check_design_keys`).
    """
    key = str(spec)
    if key == "typical":
        text = (
            resources.files("whipple.linear")
            .joinpath("data", "typical_design.toml")
            .read_text("utf-8")
        )
    else:
        try:
            text = Path(key).read_text("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ParameterError(f"design: cannot read {key} ({exc})") from None
    doc = parse_toml(text, key, "design")
    from whipple.linear.parameters import check_file_kind

    check_file_kind(doc, key, "design", "design")
    check_design_keys(doc)
    return doc


def _table(doc: Mapping, key: str) -> Mapping:
    t = doc.get(key)
    if not isinstance(t, dict):
        raise _fail(key, "missing table")
    return t


def design_to_parameters(doc: Mapping) -> ParameterSet:
    """The 25 benchmark parameters (and ``g``) of a physical design (F1 -> F2).

    Parameters
    ----------
    doc : mapping
        A parsed F1 file (module docstring).

    Returns
    -------
    ParameterSet
        Rear frame ``B`` = frame + rider + rear extras; front frame ``H`` = fork, stem,
        handlebar + front extras; wheels ``R`` and ``F``. Validated by
        :func:`linear.parameters.from_mapping`; an inertia within the triangle-inequality
        tolerance is accepted and its :class:`InertiaWarning` re-raised to the caller.

    Raises
    ------
    ParameterError
        Naming the F1 entry (``frame.head_angle``, ``wheels.front.radius`` ...) for
        non-physical or unbuildable values: non-positive masses, radii or wheelbase,
        wheels that overlap (``wheelbase <= r_R + r_F``), a head angle outside
        (0, 180) deg, a fork offset not smaller than the front radius, a mass centre at
        or below the ground, a rider whose legs do not reach the bottom bracket; and
        for a key a table does not take (:func:`check_design_keys`).
    """
    check_design_keys(doc)
    g = _positive("g", doc, "g", 9.81)
    frame = _table(doc, "frame")
    fork = _table(doc, "fork")
    wheels = _table(doc, "wheels")
    rear = wheels.get("rear")
    front = wheels.get("front")
    if not isinstance(rear, dict):
        raise _fail("wheels.rear", "missing table")
    if not isinstance(front, dict):
        raise _fail("wheels.front", "missing table")
    rR, mR, IRxx, IRyy = wheel_inertia(rear, "wheels.rear")
    rF, mF, IFxx, IFyy = wheel_inertia(front, "wheels.front")
    w = _positive("frame.wheelbase", frame, "wheelbase")
    if w <= rR + rF:
        raise _fail(
            "frame.wheelbase",
            f"{w!r} m is not more than r_R + r_F = {rR + rF:.4g} m: the wheels would overlap",
        )
    head = _number("frame.head_angle", frame, "head_angle")
    if not 0.0 < head < 180.0:
        raise _fail("frame.head_angle", f"must lie in (0, 180) deg from horizontal, got {head!r}")
    lam = math.radians(90.0 - head)
    offset = _number("frame.fork_offset", frame, "fork_offset")
    if abs(offset) >= rF:
        raise _fail("frame.fork_offset", f"|offset| must be below r_F = {rF!r} m, got {offset!r}")
    c = (rF * math.sin(lam) - offset) / math.cos(lam)
    mframe = _positive("frame.mass", frame, "mass")
    fx, fh = _point("frame.cm", frame)
    rear_parts = [Body(mframe, fx, -fh, *_inertia("frame", frame, mframe))]
    mfork = _positive("fork.mass", fork, "mass")
    kx, kh = _point("fork.cm", fork)
    front_parts = [Body(mfork, kx, -kh, *_inertia("fork", fork, mfork))]
    rider = doc.get("rider")
    if rider is not None:
        if not isinstance(rider, dict):
            raise _fail("rider", "must be a table")
        body = rider_body(rider)
        if body is not None:
            rear_parts.append(body)
    extras = doc.get("extra", [])
    if not isinstance(extras, list):
        raise _fail("extra", "must be an array of tables [[extra]]")
    for i, ex in enumerate(extras):
        label = f"extra[{i}]"
        if not isinstance(ex, dict):
            raise _fail(label, "must be a table")
        m = _positive(f"{label}.mass", ex, "mass")
        x, h = _point(f"{label}.cm", ex)
        given = any(k in ex for k in _BODY_INERTIA)
        inertia = _inertia(label, ex, m) if given else (1e-9 * m,) * 3 + (0.0,)
        where = ex.get("assembly", "rear")
        if where not in ("front", "rear"):
            raise _fail(f"{label}.assembly", f"must be 'front' or 'rear', got {where!r}")
        (front_parts if where == "front" else rear_parts).append(Body(m, x, -h, *inertia))
    B = combine(rear_parts)
    H = combine(front_parts)
    values = {
        "w": w, "c": c, "lambda": lam, "g": g,
        "rR": rR, "mR": mR, "IRxx": IRxx, "IRyy": IRyy,
        "xB": B.x, "zB": B.z, "mB": B.mass,
        "IBxx": B.ixx, "IByy": B.iyy, "IBzz": B.izz, "IBxz": B.ixz,
        "xH": H.x, "zH": H.z, "mH": H.mass,
        "IHxx": H.ixx, "IHyy": H.iyy, "IHzz": H.izz, "IHxz": H.ixz,
        "rF": rF, "mF": mF, "IFxx": IFxx, "IFyy": IFyy,
    }  # fmt: skip
    name = str(doc.get("name", "design"))
    source = str(doc.get("source", "physical design (F1)"))
    return from_mapping(values, name=name, source=f"built from F1 design: {source}")


def design_from_file(spec: str | Path) -> ParameterSet:
    """Read an F1 file (or ``typical``) and return its benchmark parameters.

    Parameters
    ----------
    spec : str or Path
        An F1 design file (TOML) or ``typical``.
    """
    return design_to_parameters(load_design(spec))


def typical_design() -> ParameterSet:
    """Benchmark parameters of the default typical design (``linear/data/typical_design.toml``).

    Warnings of type :class:`InertiaWarning` are not expected for it and would propagate.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("error", InertiaWarning)
        return design_from_file("typical")


def parameters_to_toml(p: ParameterSet, comments: list[str] | None = None) -> str:
    """TOML text of a benchmark parameter set, readable by :func:`linear.parameters.load`.

    Parameters
    ----------
    p : ParameterSet
    comments : list of str, optional
        Lines written as ``#`` comments at the top (e.g. the 17-parameter form or an
        optimisation log).
    """
    from whipple.linear.parameters import PARAMETER_NAMES, UNITS

    lines = [f"# {c}" if c else "#" for c in (comments or [])]
    lines += [
        f"name = {_q(p.name)}",
        f"source = {_q(p.source)}",
        f"doi = {_q(p.doi)}",
        "",
        "[parameters]",
    ]
    lines += [f"{k} = {float(p.values[k])!r}  # {UNITS[k]}" for k in PARAMETER_NAMES]
    return "\n".join(lines) + "\n"


def _q(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def geometry(p: ParameterSet) -> dict[str, float]:
    """Readable geometry of a parameter set: head angle (deg), trail (m), fork offset (m).

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    """
    lam, c, rF = p["lambda"], p["c"], p["rF"]
    return {
        "head_angle_deg": 90.0 - math.degrees(lam),
        "trail_m": c,
        "mechanical_trail_m": c * math.cos(lam),
        "fork_offset_m": rF * math.sin(lam) - c * math.cos(lam),
        "wheelbase_m": p["w"],
    }


def as_array_mapping(ps: list[ParameterSet]) -> dict[str, np.ndarray]:
    """Stack parameter sets into one mapping of arrays (for vectorised functions).

    Parameters
    ----------
    ps : list of ParameterSet
        The sets, one per element of the arrays.
    """
    return {k: np.array([p.values[k] for p in ps]) for k in ps[0].values}
