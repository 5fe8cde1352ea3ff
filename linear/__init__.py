"""Linear theory of the Whipple-Carvallo bicycle (Meijaard et al. 2007; Papadopoulos 1987).

Computing only: no plots (:mod:`whipple.pictures`) and no design toolkit
(:mod:`whipple.design`, Papadopoulos's report).

* :mod:`.parameters` - :class:`~.parameters.ParameterSet` (the 25 benchmark parameters
  and ``g``), the built-in names, ``.toml`` and BicycleParameters files, validation.
* :mod:`.bicycleparameters` - BicycleParameters data with ``+/-`` values and their
  covariance (:class:`~.bicycleparameters.MeasuredBicycle`).
* :mod:`.canonical` - the canonical matrices ``M``, ``C1``, ``K0``, ``K2`` (Meijaard et
  al. 2007, Appendix A).
* :mod:`.statespace` - first-order state-space forms ``A(v)``, ``Bu`` and the
  eigenmotion system (with yaw and lateral position).
* :mod:`.eigen` - eigenvalues and eigenvectors for many speeds at once, named by mode.
* :mod:`.stability` - the exact self-stable speed range (Routh-Hurwitz), weave and
  capsize speeds.
* :mod:`.polynomial` - the characteristic polynomial as polynomials in speed.
* :mod:`.limits` - parameter sets whose results cannot be computed accurately, refused.
* :mod:`.conventions` - axes, signs and the MuJoCo frame of the rig, stated once.

The uncertainty of a measured bicycle's results is in :mod:`whipple.design.uncertainty`
(it uses the design room's exact sensitivities).
"""
