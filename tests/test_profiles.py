"""One default profile, stated once: the defaults of every ``profile`` parameter.

Issue 21 found three different defaults ("accurate" in models/mjcf.py, "fast" in
sim/rollout.py, "coarse" in sim/richardson.py). Now a function that takes a profile
object defaults to ``None``, which means :data:`whipple.models.profiles.DEFAULT_PROFILE`,
resolved in one place (:func:`whipple.models.profiles.get_profile`); a function that
records the profile's *name* in a report defaults to that name, and the three that make
a verdict default to :data:`whipple.models.profiles.VERDICT_PROFILE`.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

from whipple.models.profiles import (
    DEFAULT_PROFILE,
    PROFILES,
    VERDICT_PROFILE,
    Profile,
    get_profile,
)

ROOMS = ("linear", "design", "nonlinear", "models", "sim", "pictures", "compare")


def _library_modules():
    """Every module of the library rooms (each room is its own folder, so walk each)."""
    for room in ROOMS:
        try:
            package = importlib.import_module(f"whipple.{room}")
        except ImportError:  # a room that does not exist (yet)
            continue
        yield package
        for info in pkgutil.walk_packages(package.__path__, f"whipple.{room}."):
            try:
                yield importlib.import_module(info.name)
            except ImportError:  # an optional extra that is not installed
                continue


def _library_callables():
    for module in _library_modules():
        for name, obj in vars(module).items():
            if getattr(obj, "__module__", None) != module.__name__ or name.startswith("_"):
                continue
            if inspect.isfunction(obj):
                yield f"{module.__name__}.{name}", obj
            elif inspect.isclass(obj):
                for meth_name, meth in vars(obj).items():
                    if inspect.isfunction(meth) and (
                        meth_name == "__init__" or not meth_name.startswith("_")
                    ):
                        yield f"{module.__name__}.{name}.{meth_name}", meth


#: The functions that make a verdict (their profile is the reference by default).
VERDICTS = {
    "whipple.compare.pipeline.run_comparison",
    "whipple.compare.pipeline.check_comparison",  # run_comparison's input check
    "whipple.compare.nonlinear.run_nonlinear_study",
    "whipple.compare.design_check.run_all",
}


def test_every_profile_parameter_defaults_to_the_one_default():
    found, wrong = [], []
    for qualname, fn in _library_callables():
        param = inspect.signature(fn).parameters.get("profile")
        if param is None or param.default is inspect.Parameter.empty:
            continue
        found.append(qualname)
        expected = (VERDICT_PROFILE,) if qualname in VERDICTS else (None, DEFAULT_PROFILE)
        if param.default not in expected:
            wrong.append(f"{qualname}: default {param.default!r}, expected one of {expected}")
    # build_mjcf, build, build_from_xml, build_model, Simulator, simulate,
    # extrapolated_rollout, record, MujocoEngine, make_engine, critical_speeds, sweep
    assert len(found) >= 15, found
    assert VERDICTS <= set(found)
    assert not wrong, wrong


def test_none_is_the_default_profile_and_objects_pass_through():
    assert get_profile(None) is PROFILES[DEFAULT_PROFILE]
    custom = PROFILES["fast"].with_(timestep=5e-5, timeconst_friction=1e-4)
    assert get_profile(custom) is custom
    assert isinstance(get_profile("accurate"), Profile)


def test_an_unknown_name_is_refused_naming_the_choices():
    with pytest.raises(ValueError, match=r"profile: unknown profile 'nosuch' \(choose from"):
        get_profile("nosuch")


def test_the_simulator_resolves_a_name_once_and_keeps_the_object():
    from whipple.linear.parameters import load
    from whipple.sim.rollout import Simulator

    sim = Simulator(load("benchmark"), None)
    assert sim.built.profile is PROFILES[DEFAULT_PROFILE]
