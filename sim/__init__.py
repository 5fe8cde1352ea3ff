"""Rollouts of the MuJoCo Whipple bicycle, its linearisation, and MCAP logs.

See ``docs/sim.md``. Main entry points: :class:`whipple.sim.rollout.Simulator`,
:class:`whipple.sim.state.Perturbation`, :func:`whipple.sim.linearize.linearise`,
:func:`whipple.sim.linearize.critical_speeds`,
:func:`whipple.sim.richardson.extrapolated_rollout`, :func:`whipple.sim.sweep.sweep`,
:func:`whipple.sim.mcaplog.record`, :func:`whipple.sim.mcaplog.read_log`.

* :mod:`.rollout` - :class:`~.rollout.Simulator`: no-hands coasting rollouts, checks.
* :mod:`.state` - initial states: upright rolling plus a perturbation, consistent with
  contact.
* :mod:`.inputs` - steer-torque inputs acting at the physics rate.
* :mod:`.kinematics` - vectorised observables from ``qpos`` and ``qvel``.
* :mod:`.engines` - engines: a start state and a duration in, a trace out.
* :mod:`.linearize` - MuJoCo's own linearisation and its weave and capsize speeds.
* :mod:`.richardson` - Richardson extrapolation in the contact time constant.
* :mod:`.theory` - the linear reference the simulator uses (from :mod:`whipple.linear`).
* :mod:`.sweep` - parallel speed sweeps: one rollout per speed, on any backend.
* :mod:`.executor` - one interface for independent tasks: serial, process pool, Dask.
* :mod:`.progress` - :class:`~.progress.Progress`, the one progress line of long runs.
* :mod:`.mcaplog` - MCAP logs of rollouts: a writer that survives SIGKILL, a reader,
  recovery.
* :mod:`.mcapstream` - the streaming MCAP writer (a block of messages at once).
* :mod:`.foxglove` - Foxglove messages: frames, bodies, paths and ghost.
* :mod:`.live` - live view: a run served to Foxglove over its WebSocket protocol.
* :mod:`.outlock` - exclusive locks on output paths (one writer per ``--out``).
* :mod:`.provenance` - git revision and library versions of a run.
* :mod:`.signals` - SIGTERM as an interruption, so outputs are closed as on Ctrl-C.
* ``schemas/`` - the vendored Foxglove JSON schemas.
"""
