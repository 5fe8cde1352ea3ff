"""Pictures of the bicycle: mode shapes, eigenmotion stills and movies, drawings.

:mod:`whipple.pictures.modeshapes` computes the shapes and motions (no plotting),
:mod:`whipple.pictures.draw` draws them on matplotlib axes (``ax=``), and
:mod:`whipple.pictures.render` renders the MuJoCo model offscreen (EGL or OSMesa) with the
linear prediction drawn as a ghost.
"""
