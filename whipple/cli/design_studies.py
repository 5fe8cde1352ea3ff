"""``whipple design steady|response|sidewind|tricycle|side-forces``: Section V and Appendix B.

Papadopoulos (1987), section V (steady-state effects of disturbances) and Appendix B
(applying the equations of motion) as commands.
"""

from __future__ import annotations

__all__ = ["add_study_parsers"]


def add_study_parsers(sub) -> None:
    """Register the Section V / Appendix B study subcommands on ``design``'s subparsers."""
