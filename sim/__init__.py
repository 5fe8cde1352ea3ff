"""Rollouts of the MuJoCo Whipple bicycle, its linearisation, and MCAP logs.

See ``docs/sim.md``. Main entry points: :class:`whipple.sim.rollout.Simulator`,
:class:`whipple.sim.state.Perturbation`, :func:`whipple.sim.linearize.linearise`,
:func:`whipple.sim.linearize.critical_speeds`,
:func:`whipple.sim.richardson.extrapolated_rollout`, :func:`whipple.sim.sweep.sweep`,
:func:`whipple.sim.mcaplog.record`, :func:`whipple.sim.mcaplog.read_log`.
"""
