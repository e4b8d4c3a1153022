"""Fixtures shared by the tests (the shapes themselves are in shapes.py)."""

import os
import signal
from pathlib import Path

import pytest
from hypothesis import settings
from shapes import DATA_PAIRS, data_contour

# The tests send SIGINT to the command and expect it stopped; a command started with SIGINT ignored
# keeps ignoring it (pipeline.signals.install), as the children of a suite run in a script's
# background (`pytest &`) would be. Their SIGINT is the default whatever the suite was started with.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

# CI runs the property tests on a fixed sequence of examples: a submission must not fail by the
# luck of the draw (locally they stay random, and find new cases).
settings.register_profile("ci", derandomize=True, deadline=None)
if os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.fixture(params=DATA_PAIRS, ids=lambda p: f"{Path(p[0]).name}-{Path(p[1]).name}")
def data_pair(request):
    a, b = request.param
    return data_contour(a), data_contour(b)


@pytest.fixture
def tmpfs(tmp_path):
    """A factory of small file systems: ``tmpfs(kib, read_only=False, fill=0)`` mounts a tmpfs of that
    size under tmp_path (optionally read-only, or filled with a file leaving about ``fill`` KiB)
    and returns its folder. Needs the right to mount (root, as in CI); skips otherwise."""
    import subprocess

    mounted = []

    def make(kib, *, read_only=False, files=None, leave=None):
        where = tmp_path / f"disk{len(mounted)}"
        where.mkdir()
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={kib}k", "tmpfs", str(where)], capture_output=True)
        if done.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here ({done.stderr.decode().strip()})")
        mounted.append(where)
        for name, data in (files or {}).items():
            (where / name).write_bytes(data)
        if leave is not None:  # fill the disk up to about `leave` KiB
            free = os.statvfs(where).f_bavail * os.statvfs(where).f_frsize
            (where / "filler").write_bytes(b"\0" * max(0, free - leave * 1024))
        if read_only:
            subprocess.run(["mount", "-o", "remount,ro", str(where)], check=True)
        return where

    yield make
    for where in reversed(mounted):
        subprocess.run(["umount", "-l", str(where)], capture_output=True)
