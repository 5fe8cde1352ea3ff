"""MJCF models of the Whipple bicycle built from parameter sets.

See ``docs/sim.md``. :func:`whipple.models.mjcf.build` compiles a model for a
:class:`whipple.linear.parameters.ParameterSet` and a profile (:mod:`whipple.models.profiles`);
``python -m whipple.models.generate`` rewrites the kept ``models/benchmark.xml`` and
``models/assignment.xml``.

* :mod:`.mjcf` - the MJCF model of a parameter set (:func:`~.mjcf.build`).
* :mod:`.profiles` - simulation profiles: time step, contact softness, solver settings.
* :mod:`.inertia` - minimal inertia adjustments that make measured bicycles acceptable
  to MuJoCo.
* :mod:`.generate` - regenerates the MJCF files of the built-in bicycles kept in
  ``models/``.
"""
