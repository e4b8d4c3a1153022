"""Seconds spent per stage of a run: ``with watch("render"): ...``; ``watch.seconds`` is a dict."""

import threading
import time

__all__ = ["Stopwatch"]


class Stopwatch:
    """Seconds spent per stage, summed over every time the stage runs (from any thread).

    Examples
    --------
    >>> watch = Stopwatch()
    >>> with watch("read"):
    ...     pass
    >>> sorted(watch.seconds)
    ['read']
    """

    def __init__(self):
        self.seconds = {}
        self._lock = threading.Lock()

    def __call__(self, stage):
        return _Lap(self, stage)

    def add(self, stage, seconds):
        with self._lock:  # stages run in threads too (the images are read two at a time)
            self.seconds[stage] = self.seconds.get(stage, 0.0) + seconds


class _Lap:
    def __init__(self, watch, stage):
        self.watch, self.stage = watch, stage

    def __enter__(self):
        self.start = time.perf_counter()

    def __exit__(self, *exc):
        self.watch.add(self.stage, time.perf_counter() - self.start)
        return False
