"""whipple-rig: does a nonlinear bicycle simulation behave the way linear theory says?

Everything is installed under this one namespace:

========================  ==============================================================
``whipple.linear``        parameter sets, canonical matrices, eigenvalues, stability
``whipple.design``        Papadopoulos's design toolkit; the loader of every bicycle file
``whipple.nonlinear``     the exact nonlinear Whipple bicycle (rolling without slip)
``whipple.models``        the MJCF model generated from a parameter set
``whipple.sim``           rollouts (MuJoCo), linearisation, MCAP logs
``whipple.compare``       modal fits, comparisons, reports
``whipple.pictures``      every plot, mode shapes and movies; one figure-save helper
``whipple.cli``           the ``whipple`` command (nothing else imports it)
========================  ==============================================================

The short public API below is imported lazily, so ``import whipple`` costs nothing and
``whipple.eigenvalues`` does not load MuJoCo::

    import whipple
    bike = whipple.load("benchmark")               # or a .toml (25, 17, F1) / .txt file
    whipple.stability(bike).stable_range           # (4.2924, 6.0243) m/s
    whipple.eigenvalues(bike, [3.0, 5.0])          # (2, 4) complex, 1/s
    whipple.canonical(bike).M                      # kg m^2
    run = whipple.simulate(bike, speed=5.0, duration=4.0)   # MuJoCo, kicked 0.5 rad/s
    run["roll"], run.t                             # rad, s
"""

from __future__ import annotations

import importlib
from typing import Any

#: The installed distribution's version (``__version__``), read when first asked for:
#: ``importlib.metadata`` costs more than the rest of ``whipple --help``.
__version__: str


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("whipple-rig")
    except PackageNotFoundError:  # pragma: no cover - running from an uninstalled tree
        return "0+unknown"


#: Public name -> (module, attribute).
_API: dict[str, tuple[str, str]] = {
    "load": ("whipple.design.loading", "load"),
    "from_mapping": ("whipple.linear.parameters", "from_mapping"),
    "ParameterSet": ("whipple.linear.parameters", "ParameterSet"),
    "ParameterError": ("whipple.linear.parameters", "ParameterError"),
    "canonical": ("whipple.linear.canonical", "canonical"),
    "state_matrices": ("whipple.linear.statespace", "state_matrices"),
    "eigenvalues": ("whipple.api", "eigenvalues"),
    "eigen": ("whipple.linear.eigen", "eigen"),
    "stability": ("whipple.linear.stability", "summary"),
    "stable_ranges": ("whipple.linear.stability", "stable_ranges"),
    "Perturbation": ("whipple.sim.state", "Perturbation"),
    "Simulator": ("whipple.sim.rollout", "Simulator"),
    "simulate": ("whipple.api", "simulate"),
    "compare": ("whipple.compare.pipeline", "run_comparison"),
    "WhippleError": ("whipple.errors", "WhippleError"),
    "InputError": ("whipple.errors", "InputError"),
    "RunError": ("whipple.errors", "RunError"),
}

__all__ = ["__version__", *_API]


def __getattr__(name: str) -> Any:
    if name == "__version__":
        value = globals()["__version__"] = _version()
        return value
    try:
        module, attr = _API[name]
    except KeyError:
        raise AttributeError(f"module 'whipple' has no attribute '{name}'") from None
    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
