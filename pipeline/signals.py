"""How a run stops on SIGINT and SIGTERM: at once, or at the end of a critical section.

:func:`install` (the command does it first thing) makes the two signals stop a run cleanly: the
first one raises ``KeyboardInterrupt`` (:class:`Terminated` for SIGTERM) in the main thread, so that
every output in progress is discarded on the way out, and from then on both are ignored, so that
another Ctrl-C can neither cut the cleanup short nor kill the process on its way out.

:func:`deferred` is a critical section: a stop signal that comes inside it takes effect only at its
end (the work inside is done whole, or, with ``keep=True``, the run goes on as if the signal came
too late). Signals are process-wide but Python handles them in the main thread, whatever thread the
kernel delivered them to, so blocking them in one thread does not keep them out; a critical section
does. Nothing here imports more than the standard library.

Examples
--------
>>> with deferred() as late:
...     pass
>>> late.signal is None
True
"""

import signal
import threading
from contextlib import contextmanager

__all__ = ["Terminated", "install", "restore", "deferred", "STOP"]

#: The signals that stop a run.
STOP = (signal.SIGINT, signal.SIGTERM)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that every output in progress is cleaned up."""


class _Late:
    """What came during a critical section: ``signal`` is the stop signal's number, or None."""

    def __init__(self):
        self.signal = None


_sections = []  # the open critical sections, innermost last (main thread only)


def _interruption(signum):
    return Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def _handler(signum, frame):
    for s in STOP:  # the run stops now: later signals are ignored while it does
        signal.signal(s, signal.SIG_IGN)
    if _sections:
        if _sections[-1].signal is None:
            _sections[-1].signal = signum
        return
    raise _interruption(signum)


def _main_thread():
    return threading.current_thread() is threading.main_thread()


def install():
    """Stop cleanly on SIGINT and SIGTERM (see the module's description): the previous handlers, for :func:`restore`."""
    if not _main_thread():
        return {}
    return {s: signal.signal(s, _handler) for s in STOP}


def restore(previous):
    """Put back the handlers :func:`install` returned."""
    for s, handler in previous.items():
        signal.signal(s, handler)


@contextmanager
def deferred(*, keep=False):
    """A critical section: a stop signal inside it takes effect at its end.

    At the end, the signal is raised as :func:`install`'s handlers would have (``KeyboardInterrupt``
    or :class:`Terminated`), unless ``keep``: then it is only recorded in the object this yields
    (``.signal``), for the caller to say that it came too late. Outside the command (no handlers
    installed), the section installs them for its own duration and hands a signal to the handler
    that was there before. Nothing is deferred outside the main thread, where no handler runs.
    """
    late = _Late()
    if not _main_thread():
        yield late
        return
    previous = {s: signal.getsignal(s) for s in STOP}
    ours = all(h in (_handler, signal.SIG_IGN) for h in previous.values())
    if not ours:
        install()
    _sections.append(late)
    try:
        yield late
    finally:
        _sections.pop()
        if not ours and late.signal is None:
            restore(previous)
    if late.signal is not None and not keep:
        if ours:
            raise _interruption(late.signal)
        _pass_on(late.signal, previous)  # a library's caller: the signal goes to the handler it had


def _pass_on(signum, previous):
    """Restore ``previous`` and give it ``signum``, as if it had come now."""
    import os

    restore(previous)
    handler = previous[signum]
    if handler is signal.default_int_handler:
        raise KeyboardInterrupt()
    if handler == signal.SIG_DFL:
        os.kill(os.getpid(), signum)  # SIGTERM's default: the process ends by it
    elif callable(handler):
        handler(signum, None)
