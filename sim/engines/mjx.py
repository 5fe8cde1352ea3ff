"""MJX: MuJoCo XLA (``mujoco.mjx`` on JAX) stepping the same MJCF as MuJoCo C.

The model is the generated MJCF of :mod:`whipple.models.mjcf` in a profile, compiled by
MuJoCo and put on the JAX device (:func:`mujoco.mjx.put_model`). JAX runs in float64
(``jax_enable_x64``, set before anything is put on the device), so MJX reproduces MuJoCo
C step by step to round-off (about 1e-13 in ``qvel`` over 1000 steps of the benchmark
bicycle, tests/test_engines_adapters.py). Everything except the stepping is
:class:`whipple.sim.rollout.Simulator`'s: the start, the records, the fall check, the
physical checks and the log.

The stepping is one ``jax.lax.scan`` of ``chunk`` steps, compiled once per model shape
(its compilation takes a minute on two cores; JAX's persistent cache under
``~/.cache/whipple-rig/jax`` keeps it for the next process). A shorter last chunk runs
the same compiled scan with the steps past its end masked out. A state feedback
(:mod:`whipple.sim.inputs`) is stepped one control interval per call: a scan of the
interval's length, compiled once more (then cached like the chunk's).
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np

from whipple.errors import InputError
from whipple.linear.parameters import ParameterSet
from whipple.models.profiles import Profile

from ..rollout import SimulationError, Simulator
from .core import SimulatorEngine

__all__ = ["MjxEngine", "MjxSimulator", "configure_jax"]

_CONFIGURED = False


def configure_jax() -> None:
    """float64 and the persistent compilation cache (once per process, before any put)."""
    global _CONFIGURED
    if _CONFIGURED:
        return
    import jax

    jax.config.update("jax_enable_x64", True)
    cache = os.environ.get("WHIPPLE_JAX_CACHE") or str(Path.home() / ".cache/whipple-rig/jax")
    try:
        Path(cache).mkdir(parents=True, exist_ok=True)
        jax.config.update("jax_compilation_cache_dir", cache)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)
    except OSError:  # no writable home: compile every time
        pass
    _CONFIGURED = True


class MjxSimulator(Simulator):
    """:class:`~whipple.sim.rollout.Simulator` whose steps are taken by MJX.

    Parameters
    ----------
    p : ParameterSet
    profile : Profile, str or None
        The MJCF profile (time step, contact, solver).
    chunk : int
        Steps per compiled scan.
    mjcf : str, optional
        MJCF text to simulate instead of the generated model.
    warn : bool
        Warn if inertias had to be adjusted for MuJoCo.
    """

    engine = "mjx"

    def __init__(
        self,
        p: ParameterSet,
        profile: Profile | str | None = None,
        *,
        chunk: int = 1000,
        warn: bool = True,
        mjcf: str | None = None,
    ):
        configure_jax()
        super().__init__(p, profile, warn=warn, mjcf=mjcf)
        import jax
        import jax.numpy as jnp
        from mujoco import mjx

        if not (isinstance(chunk, int) and chunk >= 1):
            raise InputError(f"chunk: must be a positive whole number of steps, got {chunk!r}")
        self.chunk = chunk
        self._mjx = mjx
        self._jnp = jnp
        self.mx = mjx.put_model(self.model)
        self._dx = None

        def body(carry, xs):
            dx, n = carry
            i, u = xs
            new = mjx.step(self.mx, dx.replace(ctrl=u))
            # keep the carry's dtypes (the first step turns int32 contact ids into int64)
            new = jax.tree_util.tree_map(lambda a, b: a.astype(b.dtype), new, dx)
            dx = jax.tree_util.tree_map(lambda a, b: jnp.where(i < n, a, b), new, dx)
            return (dx, n), (dx.qpos, dx.qvel)

        def scan(dx, n, ctrl):
            (dx, _), out = jax.lax.scan(body, (dx, n), (jnp.arange(ctrl.shape[0]), ctrl))
            return dx, out

        self._scan = jax.jit(scan)

    def engine_metadata(self) -> dict:
        import jax

        return {
            "engine": self.engine,
            "engine_version": mujoco.__version__,
            "engine_settings": {
                "profile": self.profile.name,
                "chunk": self.chunk,
                "jax": jax.__version__,
                "jax_backend": jax.default_backend(),
                "x64": bool(jax.config.jax_enable_x64),
            },
        }

    def reset(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        super().reset(qpos, qvel)
        self._dx = None

    def _advance(self, control, out, state0, warm) -> None:
        m, d = self.model, self.data
        n = out.shape[1]
        if self._dx is None:
            self._dx = self._mjx.put_data(m, d)
        length = max(self.chunk, n) if n > self.chunk else self.chunk
        interval = self._step_interval
        if 0 < n <= interval:  # a state feedback: one control interval per call
            length = interval
        ctrl = np.zeros((length, m.nu))
        if control is not None:
            ctrl[:n] = control[0]
        self._dx, (qpos, qvel) = self._scan(self._dx, n, self._jnp.asarray(ctrl))
        qpos = np.asarray(qpos)[:n]
        qvel = np.asarray(qvel)[:n]
        if not (np.isfinite(qpos).all() and np.isfinite(qvel).all()):
            bad = int(np.flatnonzero(~np.isfinite(qvel).all(axis=1))[0]) if n else 0
            raise SimulationError(
                f"mjx: non-finite state at t = {d.time + (bad + 1) * m.opt.timestep:.6f} s"
            )
        dt = m.opt.timestep
        out[0, :, 0] = d.time + dt * np.arange(1, n + 1)
        out[0, :, 1 : 1 + m.nq] = qpos
        out[0, :, 1 + m.nq : 1 + m.nq + m.nv] = qvel
        d.time = float(out[0, -1, 0])
        d.qpos[:] = qpos[-1]
        d.qvel[:] = qvel[-1]


class MjxEngine(SimulatorEngine):
    """The MJCF bicycle stepped by MJX (float64 on JAX).

    Parameters
    ----------
    p : ParameterSet
    profile : Profile, str or None
        MJCF profile (default :data:`whipple.models.profiles.DEFAULT_PROFILE`).
    chunk : int
        Steps per compiled scan.
    mjcf : str, optional
        MJCF text instead of the generated model.
    """

    name = "mjx"

    def __init__(
        self,
        p: ParameterSet,
        profile: Profile | str | None = None,
        chunk: int = 1000,
        mjcf: str | None = None,
    ):
        self.params = p
        self.simulator = MjxSimulator(p, profile, chunk=chunk, mjcf=mjcf)
