"""MJCF models of the Whipple bicycle built from parameter sets.

See ``docs/sim.md``. :func:`whipple.models.mjcf.build` compiles a model for a
:class:`whipple.linear.parameters.ParameterSet` and a profile (:mod:`whipple.models.profiles`);
``python -m whipple.models.generate`` rewrites the kept ``models/benchmark.xml`` and
``models/assignment.xml``.
"""
