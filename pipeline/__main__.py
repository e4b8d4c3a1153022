"""``python -m pipeline`` and the ``mrmorph`` console script: the stop signals handled first, then the command.

The handlers are in place before anything but the standard library is loaded (``import pipeline``
and the standard library's C half of :mod:`signal`, nothing more), so that a signal at any moment after the
interpreter has started ends the run one of the two ways :mod:`pipeline.signals` describes.
"""

import sys

from .signals import Terminated, ignore, install, status


def run():
    """The command: its exit status."""
    install()
    try:
        from .cli import main

        try:
            return main()
        finally:
            ignore()  # its last act: Python's shutdown would reset the handlers to the default
    except KeyboardInterrupt as stop:  # while the command was loading, before it could say so itself
        ignore()
        what = "terminated" if isinstance(stop, Terminated) else "interrupted"
        print(f"mrmorph: {what}; no output was written", file=sys.stderr)
        return status(stop)


if __name__ == "__main__":
    sys.exit(run())
