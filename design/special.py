"""The special designs of Papadopoulos (1987), section IV (Figs. 1-3), as built-in bicycles.

Source: J. M. Papadopoulos, *Bicycle steering dynamics and self-stability: a summary
report on work in progress* (Cornell, 1987), section IV "Special cases", Figs. 1-3, and
Appendix C. Each design is built here from documented choices (masses, lengths,
inertias); the files in ``linear/data/designs/`` are the output of :func:`design_text`
(tests check that they are equal, so the two cannot drift).

Designs (:data:`DESIGNS`)
    ``primitive_1a``, ``primitive_1b``, ``primitive_1c``, ``primitive_1c_negative_trail``
    (Fig. 1), ``isolated_wheel`` (Fig. 2a), ``tilted_bar_wheel`` (Fig. 2b), ``skate``
    (Fig. 3a), ``benchmark_gyro_free`` (section IV, first special case),
    ``gyro_free_stable`` and ``negative_trail_stable`` (S. Hand's remark; found by
    :func:`design.optimise.search_self_stable`, values in ``linear/data/designs/``, not rebuilt) and
    ``benchmark_widened`` (the optimiser's widened benchmark, kept in
    ``linear/data/designs/`` for :mod:`compare.design_check`).

File formats
    The benchmark's 25 parameters (``[parameters]`` table, :func:`linear.parameters.load`)
    wherever the design has positive masses and inertias. The skate bicycle (massless
    front assembly, no spin) is written in the per-assembly 17-parameter form of
    :mod:`design.assemblies` (``[rear]``, ``[front]``, ``[geometry]``, ``[wheels]``).
    The isolated wheel and the wheel with a bar have a massless rear assembly, which no
    format accepts (``m_r > 0``, ``mB > 0``): their files give every massless
    body :data:`EPS_MASS` kg and :data:`EPS_INERTIA` kg m^2 (the exact designs are
    :func:`isolated_wheel` and :func:`tilted_bar_wheel` with ``eps=0``, unvalidated).

Report coordinates
    ``lambda`` is the steer-axis tilt back from vertical (``lambda = 0``: vertical axis),
    ``c`` the ground trail (Meijaard 2007; the report's mechanical trail is ``c_f = c
    cos(lambda)``), ``d`` the perpendicular distance of the front-assembly mass centre
    ahead of the steer axis (:func:`design.papadopoulos.front_distance`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from whipple.errors import InputError
from whipple.linear.canonical import assembly
from whipple.linear.parameters import ParameterSet, from_mapping, to_toml

__all__ = [
    "EPS_MASS",
    "EPS_INERTIA",
    "BENCHMARK",
    "Lump",
    "SpecialDesign",
    "DESIGNS",
    "lumped_body",
    "primitive",
    "primitive_1a",
    "primitive_1b",
    "primitive_1c",
    "primitive_1c_negative_trail",
    "primitive_rh_margin",
    "isolated_wheel",
    "tilted_bar_wheel",
    "skate",
    "skate_assemblies",
    "skate_u_point",
    "benchmark_gyro_free",
    "gyro_free_stable",
    "negative_trail_stable",
    "benchmark_widened",
    "benchmark_k_psichi_zero",
    "benchmark_det_k_constant",
    "design_text",
    "design_path",
    "write_designs",
]

#: Mass (kg) and inertia (kg m^2) given to a massless body in a 25-parameter file.
EPS_MASS = 1e-6
EPS_INERTIA = 1e-8

#: The benchmark bicycle of Meijaard et al. 2007, Table 1 (SI units, Meijaard axes).
BENCHMARK: dict[str, float] = {
    "w": 1.02, "c": 0.08, "lambda": math.pi / 10, "g": 9.81,
    "rR": 0.3, "mR": 2.0, "IRxx": 0.0603, "IRyy": 0.12,
    "xB": 0.3, "zB": -0.9, "mB": 85.0, "IBxx": 9.2, "IByy": 11.0, "IBzz": 2.8, "IBxz": 2.4,
    "xH": 0.9, "zH": -0.7, "mH": 4.0,
    "IHxx": 0.05892, "IHyy": 0.06, "IHzz": 0.00708, "IHxz": -0.00756,
    "rF": 0.35, "mF": 3.0, "IFxx": 0.1405, "IFyy": 0.28,
}  # fmt: skip


@dataclass(frozen=True)
class Lump:
    """A point-like mass of a rear assembly.

    Attributes
    ----------
    mass : float
        Mass (kg).
    x : float
        Distance ahead of the rear contact (m).
    height : float
        Height above the ground (m).
    radius : float
        Radius of gyration of its own (isotropic) central inertia (m).
    """

    mass: float
    x: float
    height: float
    radius: float = 0.1


def lumped_body(lumps: Sequence[Lump]) -> dict[str, float]:
    """Benchmark rear-frame parameters of a body made of lumps.

    Parameters
    ----------
    lumps : sequence of Lump
        The lumps (positions in the plane of symmetry).

    Returns
    -------
    dict of str to float
        ``mB`` (kg), ``xB``, ``zB`` (m, Meijaard axes: ``z`` down) and the central inertia
        ``IBxx, IByy, IBzz, IBxz`` (kg m^2, tensor convention ``I_xz = -sum m x z``).
    """
    m = sum(p.mass for p in lumps)
    x = sum(p.mass * p.x for p in lumps) / m
    z = -sum(p.mass * p.height for p in lumps) / m
    ixx = iyy = izz = ixz = 0.0
    for p in lumps:
        dx, dz = p.x - x, -p.height - z
        own = p.mass * p.radius**2
        ixx += own + p.mass * dz * dz
        izz += own + p.mass * dx * dx
        iyy += own + p.mass * (dx * dx + dz * dz)
        ixz -= p.mass * dx * dz
    return {"mB": m, "xB": x, "zB": z, "IBxx": ixx, "IByy": iyy, "IBzz": izz, "IBxz": ixz}


# ---------------------------------------------------------------------------------------
# Fig. 1: the primitive bicycle
# ---------------------------------------------------------------------------------------

#: Front frame (fork, handlebar, a bag) of the primitive bicycles: 4 kg, mass centre
#: 0.7 m up, central moments (kg m^2; radii of gyration 0.27, 0.32, 0.22 m) large
#: enough to carry the product of inertia that keeps the front assembly's principal axis
#: vertical when its mass centre is moved off the axle's vertical.
PRIMITIVE_FRONT = {"mH": 4.0, "zH": -0.7, "IHxx": 0.3, "IHyy": 0.4, "IHzz": 0.2}

#: Rear frame with the rider upright, all of it behind the steer axis: the benchmark's.
UPRIGHT_RIDER = {k: BENCHMARK[k] for k in ("mB", "xB", "zB", "IBxx", "IByy", "IBzz", "IBxz")}

#: Rider leaned forward (Fig. 1b): 60 kg of torso and arms high up 0.18 m ahead of the
#: steer axis, 25 kg low down behind (frame, legs). The total mass centre stays behind
#: the front contact (both wheels carry weight), but the height-weighted mean position
#: sum(m x h) / sum(m h) = 1.111 m is ahead of the steer axis at 1.02 m.
LEANED_RIDER = (Lump(60.0, 1.20, 1.40, 0.15), Lump(25.0, 0.10, 0.30, 0.15))


def primitive(
    rear: dict[str, float] | Sequence[Lump] = UPRIGHT_RIDER,
    *,
    trail: float = 0.0,
    front_offset: float = 0.0,
    IRyy: float = BENCHMARK["IRyy"],
    IFyy: float = BENCHMARK["IFyy"],
) -> dict[str, float]:
    """A 'primitive' bicycle of Fig. 1: vertical steer axis, front symmetric about it.

    Benchmark wheels, wheelbase and ``g``; ``lambda = 0``; the front frame
    :data:`PRIMITIVE_FRONT` placed so that the front assembly's mass centre is
    ``front_offset`` ahead of the steer axis, with ``IHxz`` chosen so that the front
    assembly's central inertia has a vertical principal axis (``I_Axz = 0``).

    Parameters
    ----------
    rear : dict or sequence of Lump
        Rear frame (``mB, xB, zB, IBxx, IByy, IBzz, IBxz``) or lumps to build it from.
    trail : float
        Trail ``c`` (m); with ``lambda = 0`` the steer axis is the vertical at
        ``x = w + c``.
    front_offset : float
        Front-assembly mass centre ahead of the steer axis, ``d`` (m).
    IRyy, IFyy : float
        Wheel spin inertias (kg m^2); 0 gives an (unvalidated) gyro-free wheel.

    Returns
    -------
    dict of str to float
        The 26 benchmark parameters (SI, Meijaard axes).
    """
    q = dict(BENCHMARK)
    q.update(rear if isinstance(rear, dict) else lumped_body(rear))
    q.update(PRIMITIVE_FRONT, c=trail, IRyy=IRyy, IFyy=IFyy)
    q["lambda"] = 0.0
    mh, mf, w = q["mH"], q["mF"], q["w"]
    ma = mh + mf
    # Front-assembly mass centre at x_A = w + c + d, i.e. u_A = d (lambda = 0).
    q["xH"] = (ma * (w + trail + front_offset) - mf * w) / mh
    q["IHxz"] = mh * mf / ma * (q["xH"] - w) * (q["zH"] + q["rF"])
    return q


def primitive_rh_margin(p: dict[str, float]) -> float:
    """``ITxz - w (mT hT + S_r)`` (kg m^2): the sign of RH of a primitive bicycle.

    For ``lambda = c = d = 0`` with a vertical front principal axis, ``E = 0`` and
    ``RH = C - A D / B = V^2 (c2 - w d3) = V^2 S_f (ITxz / w - mT hT - S_r)`` (derived
    from the closed forms of :func:`design.papadopoulos.coefficients`: ``a0 = w b1``,
    ``c0 = w d1``, ``c2 = S_f^2 + S_f ITxz / w``, ``d3 = (mT hT + S_t) S_f / w``), so RH
    has the sign of this margin at every speed. ``ITxz = sum m x h`` (plus the central
    products) is the "high-up mass in front of the steering axis" of section IV.

    Parameters
    ----------
    p : dict of str to float
        The benchmark parameters (SI) of a primitive bicycle.
    """
    a = assembly(p)
    return float(a["ITxz"] - p["w"] * (-a["mT"] * a["zT"] + a["SR"]))


def primitive_1a() -> dict[str, float]:
    """Fig. 1a: the primitive bicycle, zero trail, the benchmark's upright rider."""
    return primitive()


def primitive_1b() -> dict[str, float]:
    """Fig. 1b: rear mass high and ahead of the steer axis (:data:`LEANED_RIDER`)."""
    return primitive(LEANED_RIDER)


def primitive_1c() -> dict[str, float]:
    """Fig. 1c: Fig. 1a with trail 0.02 m and the front mass centre 0.05 m ahead."""
    return primitive(trail=0.02, front_offset=0.05)


def primitive_1c_negative_trail() -> dict[str, float]:
    """Fig. 1c: Fig. 1a with trail -0.02 m and the front mass centre 0.10 m ahead."""
    return primitive(trail=-0.02, front_offset=0.10)


# ---------------------------------------------------------------------------------------
# Fig. 2: a wheel treated as a bicycle
# ---------------------------------------------------------------------------------------


def isolated_wheel(eps: float = EPS_MASS) -> dict[str, float]:
    """Fig. 2a: an isolated wheel treated as a bicycle (all mass in the wheel).

    The benchmark's front wheel (3 kg, radius 0.35 m, ``IFxx = 0.1405``, ``IFyy = 0.28``
    kg m^2) with a vertical steer axis through its centre (``lambda = c = 0``) on a
    wheelbase of 1.02 m; rear wheel, rear frame and front frame massless.

    Parameters
    ----------
    eps : float
        Mass (kg) of each massless body; its inertias are ``eps * EPS_INERTIA /
        EPS_MASS`` (kg m^2). The rear wheel sits at its axle, the two frames at the
        front axle. ``eps = 0`` is the exact design (unvalidated: zero masses).

    Returns
    -------
    dict of str to float
        The 26 benchmark parameters.
    """
    inertia = eps * EPS_INERTIA / EPS_MASS
    q = dict(BENCHMARK)
    q.update({"lambda": 0.0, "c": 0.0, "mR": eps, "IRxx": inertia, "IRyy": inertia})
    for body in ("B", "H"):
        q.update({f"x{body}": q["w"], f"z{body}": -q["rF"], f"m{body}": eps})
        q.update({f"I{body}{a}": inertia for a in ("xx", "yy", "zz")})
        q[f"I{body}xz"] = 0.0
    return q


#: The bar of Fig. 2b: 1 kg, 0.6 m long, centred on the front axle, its front end
#: tilted 30 degrees down; a radius of gyration of 0.01 m about its own axis.
BAR = {"mass": 1.0, "length": 0.6, "tilt": math.radians(30.0), "radius": 0.01}


def tilted_bar_wheel(eps: float = EPS_MASS, **bar: float) -> dict[str, float]:
    """Fig. 2b: the wheel of :func:`isolated_wheel` with a downwards-tilted bar.

    The bar (front frame, steering with the wheel but not spinning) is a uniform rod of
    ``mass`` (kg) and ``length`` (m), centred at the front axle (so the front mass
    centre stays on the vertical steer axis), its front end ``tilt`` (rad) below
    horizontal: central inertia ``m L^2 / 12 (1 - e e^T) + m k^2`` with ``e = (cos tilt,
    0, sin tilt)`` (z down) and ``k = radius``. Defaults :data:`BAR`.

    Parameters
    ----------
    eps : float
        Mass (kg) of each massless body, as in :func:`isolated_wheel`.
    **bar : float
        Bar properties replacing :data:`BAR`: ``mass`` (kg), ``length`` (m), ``tilt`` (rad),
        ``radius`` (m).

    Returns
    -------
    dict of str to float
        The 26 benchmark parameters.
    """
    b = dict(BAR, **bar)
    q = isolated_wheel(eps)
    k = b["mass"] * b["length"] ** 2 / 12.0
    own = b["mass"] * b["radius"] ** 2
    ct, st = math.cos(b["tilt"]), math.sin(b["tilt"])
    q.update(
        mH=b["mass"],
        IHxx=k * st * st + own,
        IHyy=k + own,
        IHzz=k * ct * ct + own,
        IHxz=-k * ct * st,
    )
    return q


# ---------------------------------------------------------------------------------------
# Fig. 3a: the skate bicycle (17-parameter level)
# ---------------------------------------------------------------------------------------

#: The two rider lumps of the skate bicycle, (mass kg, l_t m forward, h m up), each with
#: a central inertia of 0.4 kg m^2 about every axis: the rider stretched along a line
#: leaning 10.9 degrees forward, less than the 21.5 degrees of the line from P_r to m_t.
SKATE_LUMPS = ((40.0, 0.25, 0.30), (40.0, 0.50, 1.60))


def skate() -> dict[str, float]:
    """Fig. 3a: massless front assembly, no gyroscopic effect, small tilt and trail.

    Whole-bicycle 17-parameter values (:mod:`design.papadopoulos`) of
    :func:`skate_assemblies`: rider :data:`SKATE_LUMPS`, ``m_f = 0``, ``S_f = S_r = 0``,
    ``lambda = 0.02`` rad backwards, mechanical trail ``c_f = 0.05`` m, wheelbase 1 m
    (the design of docs/design.md and tests/test_papadopoulos.py).
    """
    k = 0.4
    (m1, l1, h1), (m2, l2, h2) = SKATE_LUMPS
    mt = m1 + m2
    return {
        "m_t": mt, "h_t": (m1 * h1 + m2 * h2) / mt, "l_t": (m1 * l1 + m2 * l2) / mt,
        "m_f": 0.0, "h_f": 0.0, "l_f": 0.0,
        "T_yy": m1 * h1**2 + m2 * h2**2 + 2 * k, "T_yz": -(m1 * h1 * l1 + m2 * h2 * l2),
        "T_zz": m1 * l1**2 + m2 * l2**2 + 2 * k,
        "F_ll": 0.0, "F_ly": 0.0, "F_lz": 0.0, "S_f": 0.0, "S_r": 0.0,
        "lambda": 0.02, "c_f": 0.05, "c_w": 1.0, "g": 9.81,
    }  # fmt: skip


#: Wheel radii (m) written into the skate's file: massless wheels (``S = 0``), so they
#: change nothing in the linear equations; given so that no default is used.
SKATE_WHEELS = {"r_R": 0.35, "r_F": 0.35}


def skate_assemblies() -> dict[str, float]:
    """The skate bicycle in the per-assembly 17 parameters of :mod:`design.assemblies`.

    Rear assembly = the two rider lumps of :data:`SKATE_LUMPS` (0.4 kg m^2 each about
    every axis of their own), centre-of-mass inertia as tensor components; front
    assembly massless; ``c_w`` given (``c_r = c_w cos(lambda) + c_f``).
    """
    k = 0.4
    (m1, l1, h1), (m2, l2, h2) = SKATE_LUMPS
    m = m1 + m2
    lr, hr = (m1 * l1 + m2 * l2) / m, (m1 * h1 + m2 * h2) / m
    pts = ((m1, l1 - lr, h1 - hr), (m2, l2 - lr, h2 - hr))
    return {
        "m_r": m, "l_r": lr, "h_r": hr,
        "R_yy": sum(mi * dz * dz for mi, _, dz in pts) + 2 * k,
        "R_yz": -sum(mi * dy * dz for mi, dy, dz in pts),
        "R_zz": sum(mi * dy * dy for mi, dy, _ in pts) + 2 * k,
        "S_r": 0.0,
        "m_f": 0.0, "l_f": 0.0, "h_f": 0.0, "F_yy": 0.0, "F_yz": 0.0, "F_zz": 0.0, "S_f": 0.0,
        "lambda": 0.02, "c_f": 0.05, "c_w": 1.0, "g": 9.81,
    }  # fmt: skip


def skate_u_point(q: dict[str, float]) -> tuple[float, float]:
    """Point U of Fig. 3a: where the line from ``P_r`` through ``m_t`` meets the steer axis.

    Parameters
    ----------
    q : dict
        17-parameter values.

    Returns
    -------
    tuple of float
        ``(l, h)`` (m) ahead of and above ``P_r``. The steer axis meets the ground
        ``c_f / cos(lambda)`` ahead of ``P_f`` and tilts back by ``lambda``; U behind
        ``P_f`` (``l < c_w``) is exactly ``sin(lambda) > c_f l_t / (c_w h_t)``, the
        Appendix C condition for ``e0 > 0`` with a massless front.
    """
    x0 = q["c_w"] + q["c_f"] / math.cos(q["lambda"])
    slope = q["h_t"] / q["l_t"]
    x = x0 / (1.0 + slope * math.tan(q["lambda"]))
    return x, x * slope


# ---------------------------------------------------------------------------------------
# Gyroscopic effects cancelled; the searched designs
# ---------------------------------------------------------------------------------------

#: Spin inertia (kg m^2) standing for "no gyroscopic effect" in a 25-parameter file.
GYRO_FREE_SPIN = 1e-12


def benchmark_gyro_free(spin: float = GYRO_FREE_SPIN) -> dict[str, float]:
    """The benchmark with both wheels' spin inertias ``spin`` (kg m^2); 0 is exact.

    Parameters
    ----------
    spin : float
        Spin inertia ``I_yy`` of each wheel (kg m^2).
    """
    return dict(BENCHMARK, IRyy=spin, IFyy=spin)


def _benchmark_17():
    from .papadopoulos import from_benchmark

    return {k: float(v) for k, v in from_benchmark(BENCHMARK).items()}


def benchmark_k_psichi_zero() -> dict[str, float]:
    """Section V: the benchmark with ``K_psichi = g nu = 0`` (so ``det K = e2 V^2``).

    Only the trail changes (:func:`design.appendix_c.k_psichi_zero_trail`: the front
    assembly's mass centre kept relative to its contact, the wheelbase kept), so in the
    benchmark's 25 parameters ``c = c_f / cos(lambda)`` and nothing else.
    """
    from .appendix_c import k_psichi_zero_trail

    c_f = k_psichi_zero_trail(_benchmark_17())
    return dict(BENCHMARK, c=c_f / math.cos(BENCHMARK["lambda"]))


def benchmark_det_k_constant() -> dict[str, float]:
    """Section V: the benchmark with ``e2 = 0`` (``det K`` constant: no capsize speed).

    Only the front spin changes (:func:`design.appendix_c.det_k_constant_spin`):
    ``IFyy = S_f r_F``.
    """
    from .appendix_c import det_k_constant_spin
    from .papadopoulos import nu

    q = _benchmark_17()
    s_f = det_k_constant_spin(q, float(nu(q)))
    return dict(BENCHMARK, IFyy=s_f * BENCHMARK["rF"])


#: Values found by :func:`design.optimise.search_self_stable` (docs/design.md), as
#: changes to the benchmark.
GYRO_FREE_STABLE = {
    "c": -0.008130847484616427, "lambda": -0.393724264062736,
    "IRyy": 1e-09, "IFyy": 1e-09,
    "xB": 0.5305586971153994, "zB": -0.5377809406196349,
    "xH": 0.730153709026111, "zH": -1.2814220305035096, "mH": 9.666343237573273,
}  # fmt: skip
NEGATIVE_TRAIL_STABLE = {
    "c": -0.04, "lambda": -0.099618466971168,
    "xB": 0.7514493995215316, "zB": -1.297749866377002,
    "xH": 1.3646951265376743, "zH": -0.692936138761591, "mH": 8.99503614077828,
}  # fmt: skip
BENCHMARK_WIDENED = {
    "w": 0.9, "c": 0.15, "lambda": 0.1, "xB": 0.5, "zB": -0.8,
    "xH": 0.8741258688644237, "zH": -0.9,
}  # fmt: skip


def gyro_free_stable() -> dict[str, float]:
    """Gyro-free self-stable design (S. Hand's remark, section IV), searched."""
    return dict(BENCHMARK, **GYRO_FREE_STABLE)


def negative_trail_stable() -> dict[str, float]:
    """Negative-trail self-stable design (S. Hand's remark, section IV), searched."""
    return dict(BENCHMARK, **NEGATIVE_TRAIL_STABLE)


def benchmark_widened() -> dict[str, float]:
    """The benchmark with a widened stable range (``whipple design optimise``)."""
    return dict(BENCHMARK, **BENCHMARK_WIDENED)


# ---------------------------------------------------------------------------------------
# The table of designs and their files
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SpecialDesign:
    """A built-in design: how it is built, where it comes from, what it shows.

    Attributes
    ----------
    name : str
        File stem in ``linear/data/designs/``.
    build : callable
        Returns the values (26 benchmark parameters, or the per-assembly 17 of
        :mod:`design.assemblies` for ``kind = "assemblies17"``).
    source : str
        The report's section and figure.
    claim : str
        The report's words.
    built : tuple of str
        How it was built (comment lines of the file).
    kind : str
        ``"parameters"`` (25-parameter file) or ``"assemblies17"`` (per-assembly
        17-parameter file, :mod:`design.assemblies`).
    copied : bool
        The file is a searched design kept as found in ``linear/data/designs/NAME.toml``:
        only its values are checked against :attr:`build`.
    """

    name: str
    build: Callable[[], dict[str, float]]
    source: str
    claim: str
    built: tuple[str, ...]
    kind: str = "parameters"
    copied: bool = False


_REPORT = "Papadopoulos 1987, Bicycle steering dynamics and self-stability"

DESIGNS: dict[str, SpecialDesign] = {
    d.name: d
    for d in (
        SpecialDesign(
            "primitive_1a",
            primitive_1a,
            f"{_REPORT}, section IV, Fig. 1a",
            "slightly unstable: E = 0, and RH < 0",
            (
                "design.special.primitive_1a: lambda = 0, c = 0, front-assembly mass centre",
                "on the steer axis with a vertical principal axis (front frame 4 kg at 0.7 m,",
                "IHxx, IHyy, IHzz = 0.3, 0.4, 0.2 kg m^2, IHxz = 0); benchmark wheels,",
                "wheelbase and rear frame (upright rider, all of it behind the steer axis).",
            ),
        ),
        SpecialDesign(
            "primitive_1b",
            primitive_1b,
            f"{_REPORT}, section IV, Fig. 1b",
            "rear mass high and forward of the steering axis cures weaving (RH > 0), "
            "but the bicycle won't straighten up from a turn (E = 0)",
            (
                "design.special.primitive_1b: primitive_1a with the rider leaned forward:",
                "rear frame of 60 kg at (x, h) = (1.20, 1.40) m and 25 kg at (0.10, 0.30) m",
                "(radius of gyration 0.15 m each).",
            ),
        ),
        SpecialDesign(
            "primitive_1c",
            primitive_1c,
            f"{_REPORT}, section IV, Fig. 1c",
            "stabilised by a positive trail and/or a front c.m. ahead of the steering axis",
            (
                "design.special.primitive_1c: primitive_1a with trail c = 0.02 m and the",
                "front-assembly mass centre 0.05 m ahead of the steer axis (IHxz keeps its",
                "principal axis vertical).",
            ),
        ),
        SpecialDesign(
            "primitive_1c_negative_trail",
            primitive_1c_negative_trail,
            f"{_REPORT}, section IV, Fig. 1c",
            "a sufficiently forward c.m. can compensate for a slightly negative trail",
            (
                "design.special.primitive_1c_negative_trail: primitive_1a with trail",
                "c = -0.02 m and the front-assembly mass centre 0.10 m ahead of the axis.",
            ),
        ),
        SpecialDesign(
            "isolated_wheel",
            isolated_wheel,
            f"{_REPORT}, section IV, Fig. 2a",
            "not quite stable: never stops wobbling and never straightens up",
            (
                "design.special.isolated_wheel: the benchmark front wheel with a vertical",
                "steer axis through its centre (lambda = c = 0), wheelbase 1.02 m; rear wheel,",
                "rear frame and front frame massless, written as 1e-6 kg and 1e-8 kg m^2.",
            ),
        ),
        SpecialDesign(
            "tilted_bar_wheel",
            tilted_bar_wheel,
            f"{_REPORT}, section IV, Fig. 2b",
            "does stop oscillating above a certain speed; without gyroscopic effects D is negative",
            (
                "design.special.tilted_bar_wheel: isolated_wheel with a 1 kg, 0.6 m bar",
                "centred at the front axle, its front end tilted 30 degrees down (front",
                "frame; radius of gyration 0.01 m about its own axis).",
            ),
        ),
        SpecialDesign(
            "skate",
            skate_assemblies,
            f"{_REPORT}, section IV, Fig. 3a",
            "stable from a very slow velocity up to infinity",
            (
                "design.special.skate_assemblies: massless front (m_f = 0), no gyroscopic",
                "effect (S_f = S_r = 0), lambda = 0.02 rad, c_f = 0.05 m, c_w = 1 m; rider of two",
                "40 kg lumps at (l, h) = (0.25, 0.30) and (0.50, 1.60) m, 0.4 kg m^2 each.",
            ),
            kind="assemblies17",
        ),
        SpecialDesign(
            "benchmark_gyro_free",
            benchmark_gyro_free,
            f"{_REPORT}, section IV, first special case",
            "a bicycle with standard dimensions can never be self-stable if the gyroscopic "
            "effects are cancelled (d3 vanishes, D has the sign of d1)",
            (
                "design.special.benchmark_gyro_free: the benchmark with IRyy = IFyy = 1e-12",
                "kg m^2 (a file needs positive spin inertias; exactly 0 with spin=0).",
            ),
        ),
        SpecialDesign(
            "gyro_free_stable",
            gyro_free_stable,
            f"{_REPORT}, section IV (S. Hand: stability without gyroscopic effects)",
            "stability is possible for a gyro-free bicycle",
            ("searched by design.optimise.search_self_stable (docs/design.md)",),
            copied=True,
        ),
        SpecialDesign(
            "negative_trail_stable",
            negative_trail_stable,
            f"{_REPORT}, section IV (S. Hand: stability with negative trail)",
            "stability is possible for a negative-trail bicycle",
            ("searched by design.optimise.search_self_stable (docs/design.md)",),
            copied=True,
        ),
        SpecialDesign(
            "benchmark_k_psichi_zero",
            benchmark_k_psichi_zero,
            f"{_REPORT}, section V (K_psichi = 0)",
            "with K_psichi = 0 a lean moment gives no steer moment and det K = e2 V^2",
            (
                "design.special.benchmark_k_psichi_zero: the benchmark with the trail that makes",
                "nu = m_f d + m_t l_t c_f / c_w = 0 (front assembly and wheelbase kept).",
            ),
        ),
        SpecialDesign(
            "benchmark_det_k_constant",
            benchmark_det_k_constant,
            f"{_REPORT}, section V (det K constant)",
            "with e2 = 0 det K does not change with speed: no capsize speed",
            (
                "design.special.benchmark_det_k_constant: the benchmark with the front spin",
                "S_f = S_r nu / (m_t h_t sin(lambda) - nu) that makes e2 = 0 (IFyy = S_f r_F).",
            ),
        ),
        SpecialDesign(
            "benchmark_widened",
            benchmark_widened,
            "whipple design optimise from the benchmark (docs/design.md)",
            "a wider self-stable range than the benchmark's",
            ("found by whipple design optimise --objective widen (docs/design.md)",),
            copied=True,
        ),
    )
}


def design_text(name: str) -> str:
    """The file text of a design of :data:`DESIGNS` (not for the copied ones).

    Parameters
    ----------
    name : str
        The design's name (:data:`DESIGNS`).

    Raises
    ------
    ValueError
        For an unknown name or a copied design.
    """
    if name not in DESIGNS:
        raise InputError(f"design: unknown special design '{name}' (known: {', '.join(DESIGNS)})")
    d = DESIGNS[name]
    if d.copied:
        raise InputError(
            f"design: '{name}' is a searched design (linear/data/designs/{name}.toml), not built"
        )
    header = (f"Built-in design {name}: {d.claim}.", *d.built)
    if d.kind == "assemblies17":
        from . import assemblies

        values = assemblies.validate(d.build())
        a = assemblies.Assemblies17(
            values, assemblies.validate_wheels(SKATE_WHEELS, values), name=name, source=d.source
        )
        return assemblies.to_toml(a, header=header)
    p: ParameterSet = from_mapping(d.build(), name=name, source=d.source)
    return to_toml(p, header=header)


def design_path(name: str) -> Path:
    """Path of the packaged file ``designs/NAME.toml`` (``whipple.linear.data``).

    Parameters
    ----------
    name : str
        The design's name (:data:`DESIGNS`).
    """
    return Path(str(resources.files("whipple.linear").joinpath("data", "designs", f"{name}.toml")))


def write_designs(folder: str | Path) -> list[Path]:
    """Write the file of every built (not copied) design into ``folder``.

    Parameters
    ----------
    folder : str or Path
        The output folder.
    """
    out = []
    for name, d in DESIGNS.items():
        if d.copied:
            continue
        path = Path(folder) / f"{name}.toml"
        path.write_text(design_text(name), "utf-8")
        out.append(path)
    return out
