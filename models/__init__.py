"""MJCF models of the Whipple bicycle built from parameter sets.

See ``docs/sim.md``. :func:`models.mjcf.build` compiles a model for a
:class:`linear.parameters.ParameterSet` and a profile (:mod:`models.profiles`);
``python -m models.generate`` rewrites the kept ``models/benchmark.xml`` and
``models/assignment.xml``.
"""
