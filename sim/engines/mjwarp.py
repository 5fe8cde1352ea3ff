"""MuJoCo Warp (``mujoco_warp`` on NVIDIA Warp) stepping the same MJCF as MuJoCo C.

The model is the generated MJCF of :mod:`whipple.models.mjcf`, compiled by MuJoCo and put
on a Warp device (:func:`mujoco_warp.put_model`): CUDA where a GPU is present, else the
CPU. MuJoCo Warp computes in float32. Two consequences, both handled here:

* the generated model disables MuJoCo's auto-reset (a C-side warning policy that MuJoCo
  Warp refuses); it is switched on for the copy put on the device only;
* float32 positions lose resolution as the bicycle rolls away from the origin (1e-6 m
  at 16 m). With ``recentre`` (default) every chunk of steps starts with the rear frame
  moved back over the origin (the ground plane is the same everywhere) and the offset
  is added back in float64 on the host.

Everything except the stepping is :class:`whipple.sim.rollout.Simulator`'s. On a CPU
each step launches Warp's kernels one by one: about 60 ms a step on this two-core
machine (the kernels' first compilation takes about two minutes, then they are cached by
Warp under ``~/.cache/warp``), so runs longer than a fraction of a second belong on a GPU.
A state feedback (:mod:`whipple.sim.inputs`) is stepped one control interval per call
with the device data kept between calls (put again, recentred, every 1000 steps), so it
costs what a time-only input costs.
"""

from __future__ import annotations

import mujoco
import numpy as np

from whipple.linear.parameters import ParameterSet
from whipple.models.profiles import Profile

from ..rollout import SimulationError, Simulator
from .core import SimulatorEngine

__all__ = ["MjwarpEngine", "MjwarpSimulator"]


def default_device() -> str:
    """``"cuda"`` where Warp sees a GPU, else ``"cpu"``."""
    import warp as wp

    return "cuda" if wp.is_cuda_available() else "cpu"


#: Steps a feedback run keeps MuJoCo Warp's device data before putting it again
#: (recentred): the chunk length of a time-only run.
_REPUT_STEPS = 1000


class MjwarpSimulator(Simulator):
    """:class:`~whipple.sim.rollout.Simulator` whose steps are taken by MuJoCo Warp.

    Parameters
    ----------
    p : ParameterSet
    profile : Profile, str or None
        The MJCF profile (time step, contact, solver).
    device : str or None
        Warp device (``"cpu"``, ``"cuda"``, ``"cuda:0"``); ``None``: CUDA where present.
    recentre : bool
        Move the rear frame back over the origin at the start of every chunk (float32).
    mjcf : str, optional
        MJCF text to simulate instead of the generated model.
    warn : bool
        Warn if inertias had to be adjusted for MuJoCo.
    """

    engine = "mjwarp"

    def __init__(
        self,
        p: ParameterSet,
        profile: Profile | str | None = None,
        *,
        device: str | None = None,
        recentre: bool = True,
        warn: bool = True,
        mjcf: str | None = None,
    ):
        super().__init__(p, profile, warn=warn, mjcf=mjcf)
        import mujoco_warp as mjw
        import warp as wp

        wp.config.quiet = True
        self._wp, self._mjw = wp, mjw
        self.device = device or default_device()
        self.recentre = bool(recentre)
        m = self.model
        flags = m.opt.disableflags
        m.opt.disableflags = flags & ~int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        try:
            with wp.ScopedDevice(self.device):
                self.mw = mjw.put_model(m)
        finally:
            m.opt.disableflags = flags
        self._xy = self.geometry.qadr["rear_frame"]
        self._dw, self._dw_offset, self._dw_steps = None, None, 0

    def engine_metadata(self) -> dict:
        import importlib.metadata

        return {
            "engine": self.engine,
            "engine_version": importlib.metadata.version("mujoco-warp"),
            "engine_settings": {
                "profile": self.profile.name,
                "device": self.device,
                "recentre": self.recentre,
                "warp": self._wp.__version__,
                "precision": "float32",
            },
        }

    def reset(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Reset to a state at ``t = 0`` (and drop a feedback run's device data).

        Parameters
        ----------
        qpos, qvel : ndarray
            Raw MuJoCo state.
        """
        super().reset(qpos, qvel)
        self._dw = None

    def _advance(self, control, out, state0, warm) -> None:
        wp, mjw = self._wp, self._mjw
        m, d = self.model, self.data
        n = out.shape[1]
        dt = m.opt.timestep
        x = self._xy
        # A state feedback calls once per control interval: the device data then stays
        # on the device between calls and is put again (recentred) every _REPUT_STEPS
        # steps, as a time-only run's chunks are, instead of once per interval.
        feedback = 0 < n <= self._step_interval
        dw = getattr(self, "_dw", None) if feedback else None
        if dw is not None and self._dw_steps + n > _REPUT_STEPS:
            dw = None
        offset = self._dw_offset if dw is not None else np.zeros(2)
        moved = dw is None and self.recentre
        if moved:
            offset[:] = d.qpos[x : x + 2]
            d.qpos[x : x + 2] -= offset
        try:
            with wp.ScopedDevice(self.device):
                if dw is None:
                    dw = mjw.put_data(m, d)
                    self._dw_steps = 0
                for i in range(n):
                    if control is not None:
                        dw.ctrl.assign(control[0, i][None, :].astype(np.float32))
                    mjw.step(self.mw, dw)
                    out[0, i, 1 : 1 + m.nq] = dw.qpos.numpy()[0]
                    out[0, i, 1 + m.nq : 1 + m.nq + m.nv] = dw.qvel.numpy()[0]
                warmstart = dw.qacc_warmstart.numpy()[0]
        finally:
            if moved:
                d.qpos[x : x + 2] += offset  # put_data took the recentred qpos from d
        self._dw, self._dw_offset = (dw, offset) if feedback else (None, None)
        self._dw_steps += n
        out[0, :, 1 + x : 3 + x] += offset
        out[0, :, 0] = d.time + dt * np.arange(1, n + 1)
        states = out[0, :, 1 : 1 + m.nq + m.nv]
        if not np.isfinite(states).all():
            bad = int(np.flatnonzero(~np.isfinite(states).all(axis=1))[0])
            raise SimulationError(f"mjwarp: non-finite state at t = {out[0, bad, 0]:.6f} s")
        d.time = float(out[0, -1, 0])
        d.qpos[:] = out[0, -1, 1 : 1 + m.nq]
        d.qvel[:] = out[0, -1, 1 + m.nq : 1 + m.nq + m.nv]
        d.qacc_warmstart[:] = warmstart


class MjwarpEngine(SimulatorEngine):
    """The MJCF bicycle stepped by MuJoCo Warp (float32).

    Parameters
    ----------
    p : ParameterSet
    profile : Profile, str or None
        MJCF profile (default :data:`whipple.models.profiles.DEFAULT_PROFILE`).
    device : str or None
        Warp device; ``None``: CUDA where present, else CPU.
    recentre : bool
        Keep the float32 positions near the origin (see the module docstring).
    mjcf : str, optional
        MJCF text instead of the generated model.
    """

    name = "mjwarp"

    def __init__(
        self,
        p: ParameterSet,
        profile: Profile | str | None = None,
        device: str | None = None,
        recentre: bool = True,
        mjcf: str | None = None,
    ):
        self.params = p
        self.simulator = MjwarpSimulator(p, profile, device=device, recentre=recentre, mjcf=mjcf)
