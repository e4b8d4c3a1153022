"""How a run stops on SIGINT and SIGTERM: at once, at the end of a critical section, or not at all once it is done.

A run ends one of two ways. Either it stopped before its outputs were committed: every output it
was writing is discarded, every existing output is as it was, and the command exits with 130
(SIGINT) or 143 (SIGTERM). Or its outputs were committed: the command exits 0, and a signal that
came too late to stop it is said in one line.

* :func:`install` (the command does it first thing, before anything heavy is loaded) makes the
  two signals raise ``KeyboardInterrupt`` (:class:`Terminated` for SIGTERM) in the main thread, so
  that every output in progress is discarded on the way out; from the first one on both are
  ignored, so that another Ctrl-C can neither cut the cleanup short nor kill the process. A signal
  the process was started with ignored stays ignored. A signal that comes while a module is being
  imported takes effect once the import is over (a C extension's initialisation may turn the
  ``KeyboardInterrupt`` into another error).
* :func:`deferred` is a critical section: a stop signal that comes inside it takes effect only at
  its end (or, with ``keep=True``, is only recorded). Signals are process-wide but Python handles
  them in the main thread whatever thread the kernel delivered them to, so blocking them in one
  thread does not keep them out; a critical section does.
* :func:`committing` is the commit of a run's outputs (:class:`pipeline.atomic.Transaction`): a
  critical section, and for a command that :func:`hold` says is done once its outputs are
  committed, the end of stopping: from then on a stop signal is only recorded (:func:`late`).
* :func:`done` says the run's outcome is known (an exit status decided): later signals are only
  recorded. :func:`ignore` is the command's last act: nothing may kill it on its way out.

Nothing here imports more than the standard library's C half of :mod:`signal`, so that the command's
handlers are in place a few milliseconds after the interpreter has started.

Examples
--------
>>> with deferred() as late:
...     pass
>>> late.signal is None
True
"""

try:  # signal's C half: the same functions and numbers, without the enum wrappers, whose import (enum,
    # functools, collections: 8 ms) would come before the command's handlers are in place
    import _signal as signal
except ImportError:  # pragma: no cover - an interpreter without it
    import signal

__all__ = ["Terminated", "status", "install", "restore", "deferred", "committing", "hold", "done", "late", "ignore", "STOP"]

#: The signals that stop a run.
STOP = (signal.SIGINT, signal.SIGTERM)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that every output in progress is cleaned up."""


class _Late:
    """What came during a critical section: ``signal`` is the stop signal's number, or None."""

    def __init__(self):
        self.signal = None


class _State:
    """The module's state (the main thread's: signal handlers run there)."""

    sections = []  # the open critical sections, innermost last
    recording = None  # once the run is done: the _Late that records what comes after
    holding = False  # whether committing the outputs ends the run


def status(stop):
    """The exit status of a run ``stop`` (a ``KeyboardInterrupt``) stopped: 143 for SIGTERM, 130 for SIGINT
    (128 and the signal's number, as a shell reports a process the signal ended)."""
    return 143 if isinstance(stop, Terminated) else 130


def _interruption(signum):
    return Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


#: While a module is being imported, a stop signal is sent again this many seconds later, until the
#: import is over (see :func:`_handler`).
AGAIN = 0.005


def _importing(frame):
    """Whether ``frame`` or a caller of it is the import machinery's: a module is being imported."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


def _again(signum):
    """Send ``signum`` to this process again in :data:`AGAIN` seconds (from a thread of its own)."""
    import _thread
    import os
    import time

    def later():
        time.sleep(AGAIN)
        os.kill(os.getpid(), signum)

    _thread.start_new_thread(later, ())


def _handler(signum, frame):
    record = _State.sections[-1] if _State.sections else _State.recording
    if record is None and _importing(frame):
        # Not now: an exception raised inside an import can reach the initialisation of a C extension,
        # which reports it as another error (numpy's: an ImportError, "PyCapsule_Import could not import
        # module datetime", and its advice on a broken install). The signal comes back once it is over.
        _again(signum)
        return
    for s in STOP:  # the run stops now (or is done): later signals are ignored
        signal.signal(s, signal.SIG_IGN)
    if record is None:
        raise _interruption(signum)
    if record.signal is None:
        record.signal = signum


def _set(handlers):
    """Set ``handlers`` ({signal: handler}); False outside the main thread, where Python allows none."""
    try:
        for s, h in handlers.items():
            signal.signal(s, h)
    except ValueError:
        return False
    return True


def install():
    """Stop cleanly on SIGINT and SIGTERM: the previous handlers, for :func:`restore` ({} if they were these).

    A signal already ignored stays ignored: a shell starts the background commands of a script with
    SIGINT ignored (and ``nohup``-like wrappers ignore what they are told to), so that a Ctrl-C meant
    for the foreground does not stop them; Python itself leaves such a SIGINT alone.
    """
    previous = {s: signal.getsignal(s) for s in STOP}
    ours = {s: _handler for s, h in previous.items() if h != signal.SIG_IGN}
    if all(previous[s] is _handler for s in ours):
        return {}
    return previous if _set(ours) else {}


def restore(previous):
    """Put back the handlers :func:`install` returned, and forget that the run was done or held."""
    if previous:
        _set(previous)
        _State.recording, _State.holding = None, False


def hold(value=True):
    """Whether committing the run's outputs ends the run (a command whose outputs are its result)."""
    _State.holding = bool(value)


def done():
    """The run's outcome is known: from now on a stop signal is only recorded (:func:`late`)."""
    if _State.recording is None:
        _State.recording = _Late()


def late():
    """The stop signal that came once the run was done (or during a held commit), or None."""
    return None if _State.recording is None else _State.recording.signal


def ignore():
    """Ignore the stop signals from now on (the command's last act: Python's shutdown would otherwise
    reset its handlers to the default, which ends the process by the signal)."""
    _set(dict.fromkeys(STOP, signal.SIG_IGN))


class deferred:  # noqa: N801 - used as a function, like contextlib.suppress
    """A critical section: a stop signal inside it takes effect at its end.

    At the end, the signal is raised as :func:`install`'s handlers would have (``KeyboardInterrupt``
    or :class:`Terminated`), unless ``keep``: then it is only recorded in the object this yields
    (``.signal``). Outside the command (no handlers installed), the section installs them for its
    own duration and hands a signal to the handler that was there before. Outside the main thread,
    where no handler runs, nothing is deferred. An exception from inside the section goes on as it
    came (the run is stopping anyway).
    """

    def __init__(self, *, keep=False):
        self.keep = keep
        self.record = _Late()

    def __enter__(self):
        self._previous = {s: signal.getsignal(s) for s in STOP}
        self._ours = all(h is _handler or h == signal.SIG_IGN for h in self._previous.values())
        self._active = self._ours or _set(dict.fromkeys(STOP, _handler))  # False: not the main thread
        if self._active:
            _State.sections.append(self.record)
        return self.record

    def __exit__(self, kind, value, traceback):
        if not self._active:
            return False
        _State.sections.pop()
        if not self._ours and self.record.signal is None:
            _set(self._previous)
        if kind is None and self.record.signal is not None and not self.keep:
            if self._ours:
                raise _interruption(self.record.signal)
            _pass_on(self.record.signal, self._previous)  # a library's caller: the signal goes to the handler it had
        return False


class committing(deferred):  # noqa: N801
    """The commit of a run's outputs: a critical section; where :func:`hold` is set (or for a ``final``
    commit), the run is done from its start: a stop signal then is recorded (:func:`late`), not raised."""

    def __init__(self, *, final=False):
        self._ends = final or _State.holding
        super().__init__(keep=self._ends)

    def __exit__(self, kind, value, traceback):
        super().__exit__(kind, value, traceback)
        if kind is None and self._ends:
            done()
            if self.record.signal is not None and _State.recording.signal is None:
                _State.recording.signal = self.record.signal
        return False


def _pass_on(signum, previous):
    """Restore ``previous`` and give it ``signum``, as if it had come now."""
    import os

    _set(previous)
    handler = previous[signum]
    if handler is signal.default_int_handler:
        raise KeyboardInterrupt()
    if handler == signal.SIG_DFL:
        os.kill(os.getpid(), signum)  # SIGTERM's default: the process ends by it
    elif callable(handler):
        handler(signum, None)
