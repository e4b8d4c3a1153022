"""``python -m pipeline`` and the ``mrmorph`` console script: the stop signals handled first, then the command.

The handlers are in place before anything but the standard library is loaded (``import pipeline``
and the standard library's C half of :mod:`signal`, nothing more), so that a signal at any moment after the
interpreter has started ends the run one of the two ways :mod:`pipeline.signals` describes. Once the
command is over, the process ends at once (:func:`leave`).
"""

import sys

from .signals import Terminated, ignore, install, status


def run():
    """The command: its exit status (once the command is over, the process ends here, see :func:`leave`)."""
    install()
    try:
        from .cli import main

        try:
            code = main()
        finally:
            ignore()  # its last act: Python's shutdown would reset the handlers to the default
    except KeyboardInterrupt as stop:  # while the command was loading, before it could say so itself
        ignore()
        what = "terminated" if isinstance(stop, Terminated) else "interrupted"
        print(f"mrmorph: {what}; no output was written", file=sys.stderr)
        return status(stop)
    return leave(code)


def leave(code):
    """End the process with ``code`` now, without the interpreter's teardown, when nothing needs it.

    The command's outputs are committed and its files closed by then; what the teardown would still
    do is free every object and module one by one (40 ms with numpy, OpenCV, shapely and Pillow
    loaded, a tenth of the default run's start). The exit functions (``atexit``, which
    libraries use to stop their helpers) run first, and the standard streams are flushed. If a
    thread that is not a daemon still runs, the interpreter's own exit, which waits for it, is
    taken instead (``code`` is returned).
    """
    import atexit
    import os
    import threading

    code = 0 if code is None else code
    others = [t for t in threading.enumerate() if t is not threading.main_thread() and not t.daemon]
    run_exit_functions = getattr(atexit, "_run_exitfuncs", None)  # CPython's own, called at its exit
    if others or run_exit_functions is None or not isinstance(code, int):
        return code
    run_exit_functions()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe (mrmorph ... | head) or stream: nothing more to say
            pass
    os._exit(code)


if __name__ == "__main__":
    sys.exit(run())
