"""Rollouts of the MuJoCo Whipple bicycle, its linearisation, and MCAP logs.

See ``docs/sim.md``. Main entry points: :class:`sim.rollout.Simulator`,
:class:`sim.state.Perturbation`, :func:`sim.linearize.linearise`,
:func:`sim.linearize.critical_speeds`, :func:`sim.richardson.extrapolated_rollout`,
:func:`sim.sweep.sweep`, :func:`sim.mcaplog.record`, :func:`sim.mcaplog.read_log`.
"""
