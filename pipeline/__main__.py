"""``python -m pipeline`` and the ``mrmorph`` console script: the stop signals handled first, then the command.

The handlers are in place before anything but the standard library is loaded (``import pipeline``
loads nothing), so that a signal at any moment after the interpreter has started ends the run one
of the two ways :mod:`pipeline.signals` describes.
"""

import sys

from . import signals


def run():
    """The command: its exit status."""
    signals.install()
    try:
        from .cli import main, stopped

        try:
            return main()
        finally:
            signals.ignore()  # its last act: Python's shutdown would reset the handlers to the default
    except KeyboardInterrupt as exc:  # before the command could say so itself (loading it)
        signals.ignore()
        return stopped(exc, command=None)


if __name__ == "__main__":
    sys.exit(run())
