"""Pictures of the bicycle: mode shapes, eigenmotion stills and movies, drawings.

:mod:`whipple.pictures.modeshapes` computes the shapes and motions (no plotting),
:mod:`whipple.pictures.draw` draws them on matplotlib axes (``ax=``),
:mod:`whipple.pictures.figures` builds the figures of ``whipple render``,
:mod:`whipple.pictures.geometry` draws a bicycle's geometry and inertia from its
parameters, and :mod:`whipple.pictures.render` renders the MuJoCo model offscreen (EGL or
OSMesa) with a drawn frame, fork and wheels, a strobe of earlier poses and the linear
prediction as a ghost.
"""
