"""Every plot and picture of the project, and the one way to save a figure.

=============================  =========================================================
module                         what it holds
=============================  =========================================================
:mod:`~.linear_plots`          the linear theory: eigenvalues against speed (critical
                               speeds, mode-name switches), root locus, mode colours
:mod:`~.uncertainty_plots`     a measured bicycle's uncertainty: eigenvalue bands,
                               P(self-stable), weave and capsize speed histograms, and
                               the figure of ``whipple uncertainty --plot``
:mod:`~.steady_plots`          section V / Appendix B studies: steady turning, moment
                               response, fixed lines, tricycle, side forces, lean-steer
:mod:`~.design_plots`          the design toolkit (sensitivity, optimisation history,
                               high-speed roots) and its MuJoCo checks (max Re, steer
                               torque pulse)
:mod:`~.report_plots`          a comparison report: fits over theory, traces, errors,
                               convergence, the nonlinear split and the IFToMM cases
:mod:`~.geometry`              a bicycle's side view with its inertia ellipses
:mod:`~.modeshapes`            mode shapes and complete eigenmotions (computing only)
:mod:`~.draw`                  mode shapes and eigenmotions drawn on axes
:mod:`~.figures`               the figures of ``whipple render`` (mode shapes, stills,
                               contact sheet)
:mod:`~.render`                the MuJoCo model rendered offscreen (EGL or OSMesa), with
                               a strobe of earlier poses and the linear prediction
:mod:`~.save`                  :func:`~.save.save_figure`, the one way a figure is
                               written to a file (PNG, SVG or PDF, by suffix)
=============================  =========================================================

The plotting pattern
    Every plotting function draws on a Matplotlib ``ax`` given by the caller (or on a new
    figure's when ``ax`` is ``None``, where the function offers that) and returns it; it
    never saves or shows. The ``figure_*`` builders lay several axes out and return the
    figure. Whoever made the figure writes it with :func:`whipple.pictures.save.save_figure`
    and nothing else (one set of suffixes, one-line errors naming the command-line
    option, or ``option=None`` and ``atomic=True`` for a library report).

What it imports
    The rooms above it: the linear theory (:mod:`whipple.linear`), the design toolkit,
    and for rendering the MuJoCo model (:mod:`whipple.models`) and its kinematics
    (:mod:`whipple.sim.kinematics`); never :mod:`whipple.compare` (its results are passed
    in and read by attribute) nor :mod:`whipple.cli`. Matplotlib is imported inside the
    functions that draw, so importing a module of this package does not load it.
"""
