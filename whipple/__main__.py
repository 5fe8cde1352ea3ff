"""``python -m whipple`` and the ``whipple`` console script (:func:`run`)."""

import sys


def run() -> int:
    """Load the command line and run it; Ctrl-C while it loads exits 130 with one line.

    Returns
    -------
    int
        The exit status (:mod:`whipple.cli`).
    """
    try:
        from whipple.cli import main
    except KeyboardInterrupt:  # before whipple.cli.main can catch it
        print("whipple: interrupted", file=sys.stderr)
        return 130
    return main()


if __name__ == "__main__":
    sys.exit(run())
