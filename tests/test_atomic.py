import os
import stat

import numpy as np
import pytest

import pipeline.atomic as atomic
from pipeline import InputError, MRCurve, decompose
from pipeline.atomic import UMASK, Staged, Transaction


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".mrmorph-"))


def test_outputs_get_the_usual_permissions_from_the_umask_read_once(tmp_path, monkeypatch):
    current = os.umask(0o022)
    os.umask(current)
    assert UMASK == current  # read without changing it, at import

    def no_umask(*args):
        raise AssertionError("the umask is read once, not at every commit (a race between threads)")

    monkeypatch.setattr(atomic.os, "umask", no_umask)
    with Transaction() as outputs:
        f = outputs.stage(tmp_path / "a.txt")
        d = outputs.stage(tmp_path / "frames", folder=True)
        f.path.write_text("x")
        (d.path / "frame_00000.png").write_bytes(b"x")
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o666 & ~UMASK  # not mkstemp's 0600
    assert stat.S_IMODE((tmp_path / "frames").stat().st_mode) == 0o777 & ~UMASK


def test_files_and_folders_are_synced_before_the_rename(tmp_path, monkeypatch):
    events = []
    real_fsync, real_replace = os.fsync, os.replace
    def fsync(fd):
        events.append(("fsync", os.readlink(f"/proc/self/fd/{fd}")))
        real_fsync(fd)

    monkeypatch.setattr(atomic.os, "fsync", fsync)
    monkeypatch.setattr(atomic.os, "replace", lambda a, b: (events.append(("replace", str(b))), real_replace(a, b)))
    with Transaction() as outputs:
        outputs.stage(tmp_path / "a.txt").path.write_text("x")
    kinds = [e[0] for e in events]
    assert kinds == ["fsync", "replace", "fsync"]  # the file's data, the rename, then the folder that holds it
    assert events[0][1].endswith(".part.txt") and events[2][1] == str(tmp_path)


def test_a_folder_replaces_a_folder_with_no_moment_without_it(tmp_path, monkeypatch):
    target = tmp_path / "frames"
    target.mkdir()
    (target / "frame_00000.png").write_bytes(b"old")

    def no_rename(*args):
        raise AssertionError("two renames leave a moment with no target")

    monkeypatch.setattr(atomic.os, "rename", no_rename)
    with Transaction() as outputs:
        staged = outputs.stage(target, folder=True)
        (staged.path / "frame_00000.png").write_bytes(b"new")
    assert (target / "frame_00000.png").read_bytes() == b"new" and _leftovers(tmp_path) == []


def test_outputs_are_committed_together_or_not_at_all(tmp_path, monkeypatch):
    (tmp_path / "a.txt").write_text("old a")
    (tmp_path / "b.txt").write_text("old b")
    real = atomic.Staged.finish

    def full_disk(self):
        if self.target.name == "b.txt":
            raise InputError(f"{self.target}: cannot write it (no space left on the device)")
        real(self)

    monkeypatch.setattr(atomic.Staged, "finish", full_disk)
    with pytest.raises(InputError, match="no space left"):
        with Transaction() as outputs:
            outputs.stage(tmp_path / "a.txt").path.write_text("new a")
            outputs.stage(tmp_path / "b.txt").path.write_text("new b")
    assert (tmp_path / "a.txt").read_text() == "old a" and (tmp_path / "b.txt").read_text() == "old b"
    assert _leftovers(tmp_path) == []


def test_an_exception_discards_every_temporary_path(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with Transaction() as outputs:
            outputs.stage(tmp_path / "a.gif").path.write_bytes(b"half")
            outputs.stage(tmp_path / "frames", folder=True)
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("folder", [False, True], ids=["file", "folder"])
def test_a_signal_just_after_the_temporary_path_is_made_leaves_nothing(tmp_path, monkeypatch, folder):
    """The stop signal comes the moment the temporary file or folder exists, before it is recorded."""
    import signal
    import tempfile

    from pipeline import signals

    def signalled(real):
        def make(*args, **kwargs):
            made = real(*args, **kwargs)
            os.kill(os.getpid(), signal.SIGTERM)  # the handler raises at the next bytecode, here
            return made
        return make

    monkeypatch.setattr(tempfile, "mkstemp", signalled(tempfile.mkstemp))
    monkeypatch.setattr(tempfile, "mkdtemp", signalled(tempfile.mkdtemp))
    previous = signals.install()
    try:
        with pytest.raises(signals.Terminated), Transaction() as outputs:
            outputs.stage(tmp_path / ("frames" if folder else "a.gif"), folder=folder)
    finally:
        signals.restore(previous)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "make, folder, message",
    [
        (lambda p: p.mkdir(), False, "is a folder"),
        (lambda p: p.write_text("x"), True, "is a file, not a folder"),
        (lambda p: None, False, None),
    ],
)
def test_targets_are_checked_before_any_work(tmp_path, make, folder, message):
    target = tmp_path / "out"
    make(target)
    if message is None:
        assert Staged(target, folder=folder).path.parent == tmp_path
        with pytest.raises(InputError, match="does not exist"):
            Staged(tmp_path / "missing" / "out")
        with pytest.raises(InputError, match="longer than"):
            Staged(tmp_path / ("x" * 300))
    else:
        with pytest.raises(InputError, match=message):
            Staged(target, folder=folder)


def test_temporary_names_are_short_whatever_the_target(tmp_path):
    staged = Staged(tmp_path / ("x" * 250 + ".gif"))
    assert len(staged.path.name) < 40 and staged.path.name.endswith(".part.gif")
    staged.discard()


def test_a_writer_that_fails_to_open_leaves_nothing(tmp_path, monkeypatch):
    from pipeline.writers import gif, open_writer

    def broken(self, *args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(gif.GifWriter, "__init__", broken)
    with pytest.raises(OSError):
        open_writer(tmp_path / "m.gif")
    assert list(tmp_path.iterdir()) == []


def test_mrcurve_save_is_whole_or_nothing(tmp_path, monkeypatch):
    t = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    mr = decompose(np.c_[np.cos(t), np.sin(t) * (1 + 0.2 * np.cos(3 * t))])
    path = tmp_path / "curve.npz"
    mr.save(path)
    before = path.read_bytes()
    assert MRCurve.load(path).reconstruct().shape == (48, 2)

    def full_disk(fp, array, **options):
        fp.write(b"half an array")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np.lib.format, "write_array", full_disk)
    with pytest.raises(InputError, match="curve.npz: cannot write it \\(no space left on the device\\)"):
        mr.save(path, level=2)
    assert path.read_bytes() == before and _leftovers(tmp_path) == []
