"""How a run stops on SIGINT and SIGTERM (pipeline.signals): at once, or at the end of a critical section."""

import os
import signal
import sys
import time

import pytest

from pipeline import signals


def _send_soon(signum):
    os.kill(os.getpid(), signum)
    time.sleep(0.05)  # the handler runs in the main thread at the next bytecode


def test_installed_handlers_stop_at_once_and_ignore_what_comes_after():
    previous = signals.install()
    try:
        with pytest.raises(signals.Terminated):
            _send_soon(signal.SIGTERM)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN  # the run is stopping: a second Ctrl-C is ignored
        _send_soon(signal.SIGINT)
    finally:
        signals.restore(previous)
    assert signal.getsignal(signal.SIGINT) is previous[signal.SIGINT]


@pytest.mark.parametrize("signum, raised", [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, signals.Terminated)])
def test_a_signal_inside_a_critical_section_takes_effect_at_its_end(signum, raised):
    previous = signals.install()
    done = []
    try:
        with pytest.raises(raised):
            with signals.deferred():
                _send_soon(signum)
                done.append("the whole section")
    finally:
        signals.restore(previous)
    assert done == ["the whole section"]


def test_kept_a_late_signal_is_only_recorded():
    previous = signals.install()
    try:
        with signals.deferred(keep=True) as late:
            _send_soon(signal.SIGTERM)
        assert late.signal == signal.SIGTERM
    finally:
        signals.restore(previous)


def test_outside_the_command_a_section_hands_the_signal_to_the_handler_that_was_there():
    """No handlers installed (a library's caller): Ctrl-C inside a section is Python's KeyboardInterrupt at its
    end, and the caller's handlers are back afterwards."""
    before = signal.getsignal(signal.SIGINT)
    done = []
    with pytest.raises(KeyboardInterrupt):
        with signals.deferred():
            _send_soon(signal.SIGINT)
            done.append("the whole section")
    assert done == ["the whole section"] and signal.getsignal(signal.SIGINT) is before
    with signals.deferred() as late:  # nothing came: nothing happens
        pass
    assert late.signal is None and signal.getsignal(signal.SIGINT) is before


def test_a_signal_during_an_import_takes_effect_once_the_import_is_over(tmp_path, monkeypatch):
    """An exception raised inside an import may reach a C extension's initialisation, which turns it into
    another error (numpy: an ImportError); so the module is imported whole, and the run stops after."""
    (tmp_path / "slow_module.py").write_text(
        "import os, signal, time\n"
        "os.kill(os.getpid(), signal.SIGTERM)\n"
        "end = time.monotonic() + 0.1\n"
        "while time.monotonic() < end:  # bytecodes at which a raising handler would have raised\n"
        "    pass\n"
        "WHOLE = True\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    previous = signals.install()
    try:
        with pytest.raises(signals.Terminated):
            try:
                import slow_module  # noqa: F401
            finally:
                imported = getattr(sys.modules.get("slow_module"), "WHOLE", False)
            time.sleep(1)  # the signal comes back a few ms after the import
        assert imported
    finally:
        signals.restore(previous)
        sys.modules.pop("slow_module", None)
