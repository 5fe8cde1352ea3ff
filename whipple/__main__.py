"""``python -m whipple`` and the ``whipple`` console script (:func:`run`)."""

import os
import sys


def run() -> int:
    """Load the command line and run it; Ctrl-C while it loads exits 130 with one line.

    Returns
    -------
    int
        The exit status (:mod:`whipple.cli`).
    """
    # One BLAS thread unless the user chose: the rig's matrices are small and worker
    # processes fill the cores; OpenBLAS's threads only wait on each other (a compare
    # rerun's 45 matrix-pencil SVDs: 34 s of wall time with its default threads on a
    # busy 2-core machine, 3.4 s with one). Set before anything imports NumPy.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    try:
        from whipple.cli import main
    except KeyboardInterrupt:  # before whipple.cli.main can catch it
        from whipple.errors import forget_unhandled_interrupt

        forget_unhandled_interrupt()
        print("whipple: interrupted", file=sys.stderr)
        return 130
    return main()


if __name__ == "__main__":
    sys.exit(run())
