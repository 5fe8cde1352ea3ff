"""Papadopoulos's design toolkit: from a bicycle's parts to its self-stable speeds and back.

J. M. Papadopoulos, *Bicycle steering dynamics and self-stability* (Cornell, 1987),
on top of the linear theory of :mod:`whipple.linear` (which imports nothing of this
room). Every module takes the parameter sets of :mod:`whipple.linear.parameters`.

=========================  =================================================================
module                     what it holds
=========================  =================================================================
:mod:`.loading`            :func:`~.loading.load`: any bicycle file (25 benchmark
                           parameters, BicycleParameters ``.txt``, built-in names, the
                           per-assembly 17, F1 designs) as a ``ParameterSet``;
                           :func:`~.loading.load_assemblies` as the per-assembly 17
                           (``whipple.load`` and every ``--bike``)
:mod:`.physical`           F1 physical designs (wheels, frame, fork, rider, extra masses)
                           and their conversion to the 25 benchmark parameters
:mod:`.assemblies`         the per-assembly 17 defining parameters (Appendix A footnote) as
                           a file format, to and from the 25
:mod:`.papadopoulos`       the whole-bicycle 17 (totals) and the report's closed-form
                           coefficients (Appendices A and C)
:mod:`.parameterisation`   the three input levels (25, per-assembly 17, F1) as
                           differentiable ``Level`` objects
:mod:`.sensitivity`        exact derivatives of the stable range's ends by each parameter
:mod:`.optimise`           design search: widen, cover or place the self-stable range
:mod:`.steady`             steady turning, constant-moment responses, tricycle, wheel side
                           forces
:mod:`.disturbances`       fixed lines, side forces, misalignment, skateboard, lean-steer
                           control
:mod:`.steer_devices`      steer springs and dampers in the equations and coefficients
:mod:`.special`            the report's special designs (``linear/data/designs/*.toml``)
:mod:`.uncertainty`        uncertainty of the stable range and eigenvalues of a measured
                           bicycle (first order through the exact sensitivities, and
                           Monte Carlo)
:mod:`.studies`            the section V / Appendix B study reports behind ``whipple design
                           steady|response|sidewind|misalignment|tricycle|side-forces|
                           lean-steer`` (objects with ``to_json()`` and ``lines()``)
:mod:`.coefficients`       the report behind ``whipple design coefficients``
:mod:`.iteration_reports`  the reports behind ``whipple design sensitivity|optimise``
:mod:`.design_chain`       the report behind ``whipple design params`` (F1 -> 25 and 17)
:mod:`.objectives`         the optimiser's objectives by name (no numerics imported)
=========================  =================================================================

The data files (built-in bicycles, templates) stay in ``linear/data`` (package
``whipple.linear.data``): one folder of built-in names for both rooms.
"""
