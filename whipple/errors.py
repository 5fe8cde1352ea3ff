"""The rig's exceptions: one base, two families, and what the command line does with each.

This module is a foundation: it imports nothing of the project, and every room
(``linear``, ``design``, ``nonlinear``, ``models``, ``sim``, ``pictures``, ``compare``,
the command line) may import it.

==================  =========================================================  ==========
class               what it means                                              exit code
==================  =========================================================  ==========
``WhippleError``    base of every error the rig raises on purpose              (family's)
``InputError``      bad input: a parameter, option, file or output place is    2
                    refused before or while it is read; also a ``ValueError``
``RunError``        a failure while running on valid input (an unstable        3
                    simulation, a solver that gives up); also a
                    ``RuntimeError``
anything else       a bug in the rig: the command line says "internal error"   70
                    and how to see the traceback (``WHIPPLE_DEBUG=1``)
==================  =========================================================  ==========

The library raises the same classes as the command line reports, with the same one-line
messages that name the parameter or option and the problem. The project's own classes:

* ``InputError``: ``cli.common.UsageError`` (argparse's refusals),
  ``linear.parameters.ParameterError``, ``nonlinear.model.ConstraintError`` (a start
  where the front wheel cannot touch the ground), ``sim.mcaplog.LogIntegrityError`` (a
  damaged log), ``compare.foreign.LogError`` (a log that cannot be compared),
  ``sim.outlock.OutputLocked`` (an ``--out`` another run is writing);
* ``RunError``: ``sim.rollout.SimulationError``, ``nonlinear.rollout.SolverError`` and
  its ``SingularConfiguration``, ``nonlinear.steady.NoSteadyTurn``,
  ``compare.fit.FitRefused`` and its ``compare.modal.ResidualTooLarge`` (the data cannot
  support the fit), ``pictures.render.RenderUnavailableError`` (no usable OpenGL).

``tests/test_errors.py`` checks that every exception class of the project is one of the
two families.
"""

from __future__ import annotations

__all__ = ["InputError", "RunError", "WhippleError", "forget_unhandled_interrupt"]


class WhippleError(Exception):
    """Base of every error that whipple-rig raises on purpose."""


class InputError(WhippleError, ValueError):
    """Bad input: the message names the parameter, option or file and the problem.

    A ``ValueError`` too, so that code written against the library's earlier
    ``ValueError`` keeps working.
    """


class RunError(WhippleError, RuntimeError):
    """A failure while running on valid input; the message says what failed and where."""


def forget_unhandled_interrupt() -> None:
    """Let ``python -m whipple`` end with the status it returns after a Ctrl-C (130).

    CPython marks a ``KeyboardInterrupt`` that leaves code run by ``exec`` of a string
    as unhandled, even where a caller handles it, and then ends ``python -m`` by SIGINT
    (status -2) instead of the status returned. SciPy's imports run such code
    (``scipy._lib.array_api_compat``): a Ctrl-C during them ended ``whipple simulate``
    with -2 after it printed ``whipple: interrupted``. Each ``exec`` of a string clears
    the mark as it starts; this is one, run once the interruption is handled.
    """
    exec("pass")  # a constant string: clears the mark, runs nothing
