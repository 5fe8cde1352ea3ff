"""Engines: anything that turns a bicycle, a start state and a duration into a trace.

One interface for every engine (:class:`Engine`): built from a
:class:`~whipple.linear.parameters.ParameterSet` and the engine's own settings
(:func:`make_engine`), ``run(speed, duration, perturbation, *, steer_torque=...,
record_rate=..., fall_angle=...)`` returns a :class:`Trace` with the traces of
:data:`whipple.sim.rollout.TRACE_NAMES`, and :func:`record_run` writes any engine's run
to an MCAP log with the same topics and fields. Each engine's model is generated from the
parameter set.

The registry (:data:`REGISTRY`) names every engine, installed or not:

========  ===================================================  ==============  =============
name      what steps the model                                 extra           precision
========  ===================================================  ==============  =============
mujoco    MuJoCo C (the generated MJCF, in a profile)          (core)          float64
exact     the exact nonlinear Whipple model (DOP853)           (core)          float64
mjx       MuJoCo XLA on JAX, same MJCF (CPU or GPU)            ``[mjx]``       float64 (x64)
mjwarp    MuJoCo Warp, same MJCF (CUDA where present, CPU)     ``[mjwarp]``    float32
pybullet  PyBullet (Featherstone, LCP contact, torus tyres)    ``[pybullet]``  float64
drake     Drake MultibodyPlant, discrete TAMSI, point contact  ``[drake]``     float64
dart      DART (dartpy), rigid LCP contact, ellipsoid tyres    ``[dart]``      float64
========  ===================================================  ==============  =============

An engine whose extra is not installed is refused by :func:`make_engine` with
:class:`EngineNotInstalled` (an :class:`~whipple.errors.InputError`, exit 2 on the
command line), one line naming the extra to install. Whether an engine is installed is
found without importing it (:func:`installed`), so listing the engines stays cheap.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
from dataclasses import dataclass, field
from typing import Any

from whipple.errors import InputError

from .core import (
    EXACT_PROFILE,
    Engine,
    ExactEngine,
    MujocoEngine,
    Trace,
    exact_metadata,
    record_run,
    wheel_angles,
)

__all__ = [
    "ENGINES",
    "REGISTRY",
    "EngineSpec",
    "EngineNotInstalled",
    "Trace",
    "Engine",
    "MujocoEngine",
    "ExactEngine",
    "make_engine",
    "installed",
    "engine_version",
    "describe_engines",
    "wheel_angles",
    "record_run",
    "exact_metadata",
    "EXACT_PROFILE",
]


@dataclass(frozen=True)
class EngineSpec:
    """One registered engine.

    Attributes
    ----------
    name : str
        The name of ``--engine NAME``.
    description : str
        One line: what steps the model.
    factory : str
        ``module:Class`` of the adapter, relative to this package (imported on use).
    requires : tuple of str
        Top-level modules that must be importable for the engine to be installed.
    distribution : str
        The PyPI distribution whose version is the engine's version.
    extra : str or None
        The ``whipple-rig`` extra that installs it (``None``: always installed).
    defaults : dict
        Default settings (keywords of the adapter's constructor).
    precision : str
        Floating-point precision of its state.
    timesteps : tuple of float
        The leaderboard's time steps for this engine (s), coarsest first, each half the
        previous, passed as its ``timestep`` setting; empty: the cases' steps through the
        MJCF profile (MuJoCo family) or one adaptive run (the exact model).
    order : int
        Order in the step of its error, for the Richardson extrapolation of the
        leaderboard.
    """

    name: str
    description: str
    factory: str
    requires: tuple[str, ...]
    distribution: str
    extra: str | None = None
    defaults: dict[str, Any] = field(default_factory=dict)
    precision: str = "float64"
    timesteps: tuple[float, ...] = ()
    order: int = 1

    def as_dict(self) -> dict[str, Any]:
        """The spec with whether it is installed and its version (for listings)."""
        ok = installed(self.name)
        return {
            "name": self.name,
            "description": self.description,
            "installed": ok,
            "version": engine_version(self.name) if ok else None,
            "extra": self.extra,
            "install": None if self.extra is None else f"pip install 'whipple-rig[{self.extra}]'",
            "precision": self.precision,
            "defaults": dict(self.defaults),
        }


#: Every engine the rig knows, installed or not, by name.
REGISTRY: dict[str, EngineSpec] = {
    spec.name: spec
    for spec in (
        EngineSpec(
            "mujoco",
            "MuJoCo C stepping the generated MJCF (soft contact, ellipsoid tyres)",
            "core:MujocoEngine",
            ("mujoco",),
            "mujoco",
            defaults={"profile": "fast"},
        ),
        EngineSpec(
            "exact",
            "the exact nonlinear Whipple model (knife-edge wheels, DOP853)",
            "core:ExactEngine",
            ("scipy",),
            "scipy",
            defaults={"rtol": 1e-10, "atol": 1e-10},
        ),
        EngineSpec(
            "mjx",
            "MuJoCo XLA (JAX) stepping the same MJCF, float64 through jax x64",
            "mjx:MjxEngine",
            ("jax", "mujoco.mjx"),
            "mujoco-mjx",
            extra="mjx",
            defaults={"profile": "fast", "chunk": 1000},
        ),
        EngineSpec(
            "mjwarp",
            "MuJoCo Warp stepping the same MJCF (CUDA where present, else CPU), float32",
            "mjwarp:MjwarpEngine",
            ("warp", "mujoco_warp"),
            "mujoco-warp",
            extra="mjwarp",
            defaults={"profile": "fast", "device": None, "recentre": True},
            precision="float32",
        ),
        EngineSpec(
            "pybullet",
            "PyBullet (Featherstone multibody, rigid LCP contact, 1 um-crown torus tyres)",
            "pybullet_engine:PybulletEngine",
            ("pybullet",),
            "pybullet",
            extra="pybullet",
            defaults={
                "timestep": 2.5e-4,
                "length_scale": 1000.0,
                "tyre": "torus",
                "tyre_half_width": 1e-3,
                "friction": 2.0,
                "iterations": 50,
                "solver": "si",
                "residual": 1e-7,
            },
            timesteps=(1e-3, 5e-4, 2.5e-4),
            order=1,
        ),
        EngineSpec(
            "dart",
            "DART (dartpy): rigid LCP contact, thin-ellipsoid tyres on a plane (FCL)",
            "dart:DartEngine",
            ("dartpy",),
            "dartpy",
            extra="dart",
            defaults={
                "timestep": 5e-4,
                "tyre": "ellipsoid",
                "tyre_half_width": 1e-4,
                "detector": "fcl",
                "solver": "dantzig",
                "friction": 2.0,
                "erp": 0.01,
                "max_erv": 1e-3,
                "cfm": 1e-5,
                "error_allowance": 0.0,
            },
            timesteps=(1e-3, 5e-4, 2.5e-4),
            order=1,
        ),
        EngineSpec(
            "drake",
            "Drake MultibodyPlant (discrete TAMSI solver, point contact, thin ellipsoid tyres)",
            "drake:DrakeEngine",
            ("pydrake",),
            "drake",
            extra="drake",
            defaults={
                "timestep": 5e-5,
                "solver": "tamsi",
                "tyre": "ellipsoid",
                "tyre_half_width": 1e-4,
                "stiffness": 1e9,
                "ground_ratio": 1e6,
                "dissipation": 1.0,
                "relaxation_time": 1e-4,
                "friction": 2.0,
                "stiction_tolerance": 1e-4,
                "near_rigid_threshold": 1e-3,
                "contact": "point",
                "hydroelastic_modulus": 1e8,
                "resolution_hint": 5e-3,
            },
            timesteps=(4e-4, 2e-4, 1e-4),
            order=1,
        ),
    )
}

#: Names accepted by :func:`make_engine` (``--engine``), installed or not.
ENGINES = tuple(REGISTRY)


class EngineNotInstalled(InputError):
    """The engine's optional extra is not installed (the message names the extra)."""


def _spec(name: str) -> EngineSpec:
    try:
        return REGISTRY[name]
    except (KeyError, TypeError):
        raise InputError(f"engine: must be one of {', '.join(ENGINES)}, got {name!r}") from None


def installed(name: str) -> bool:
    """Whether engine ``name``'s packages can be imported (found without importing them).

    Parameters
    ----------
    name : str
        An engine's name (:data:`REGISTRY`).

    Raises
    ------
    InputError
        For a name that is not registered.
    """
    for module in _spec(name).requires:
        try:
            if importlib.util.find_spec(module) is None:
                return False
        except (ImportError, ValueError):  # a parent package is missing
            return False
    return True


def engine_version(name: str) -> str | None:
    """Installed version of engine ``name``'s distribution, or ``None``.

    Parameters
    ----------
    name : str
        An engine's name (:data:`REGISTRY`).
    """
    try:
        return importlib.metadata.version(_spec(name).distribution)
    except importlib.metadata.PackageNotFoundError:
        return None


def describe_engines() -> list[dict[str, Any]]:
    """Every registered engine: name, description, installed, version, extra, defaults."""
    return [spec.as_dict() for spec in REGISTRY.values()]


def engine_class(name: str):
    """The adapter class of engine ``name``, imported now.

    Parameters
    ----------
    name : str
        An engine's name (:data:`REGISTRY`).

    Raises
    ------
    EngineNotInstalled
        When its extra is not installed (one line naming the extra).
    """
    spec = _spec(name)
    if not installed(name):
        raise EngineNotInstalled(
            f"engine: {name!r} is not installed; install it with "
            f"pip install 'whipple-rig[{spec.extra}]'"
        )
    module, _, cls = spec.factory.partition(":")
    return getattr(importlib.import_module(f"{__name__}.{module}"), cls)


def make_engine(name: str, p, *, profile=None, **settings: Any) -> Engine:
    """The engine called ``name`` built for bicycle ``p`` with its settings.

    Parameters
    ----------
    name : str
        A name of :data:`REGISTRY`.
    p : ParameterSet
    profile : Profile, str or None
        The MJCF profile of the MuJoCo-family engines (``mujoco``, ``mjx``, ``mjwarp``);
        ignored by the others (as ``--profile`` with ``--engine exact``).
    **settings
        The engine's own settings (its ``defaults`` in :data:`REGISTRY`).

    Raises
    ------
    InputError
        For an unknown name or a setting the engine does not take (the message names it).
    EngineNotInstalled
        When the engine's extra is not installed.
    """
    cls = engine_class(name)
    spec = _spec(name)
    if profile is not None and "profile" in spec.defaults:
        settings["profile"] = profile
    unknown = [k for k in settings if k not in spec.defaults and k != "mjcf"]
    if unknown:
        raise InputError(
            f"{unknown[0]}: not a setting of engine {name!r} "
            f"(settings: {', '.join(spec.defaults) or 'none'})"
        )
    for key, value in settings.items():
        default = spec.defaults.get(key)
        number = isinstance(value, int | float) and not isinstance(value, bool)
        if isinstance(default, int | float) and not isinstance(default, bool) and not number:
            raise InputError(f"{key}: must be a number for engine {name!r}, got {value!r}")
        if isinstance(default, bool) and not isinstance(value, bool):
            raise InputError(f"{key}: must be true or false for engine {name!r}, got {value!r}")
    return cls(p, **settings)
