"""Outputs that appear whole or not at all.

Every output of the package (videos, frame folders, PNG images, NPZ files, MRCurve files) is
written to a temporary path beside its target and renamed over it only when complete:

1. :func:`check_target` refuses, before any work, what could only fail later: a missing or
   non-writable folder, a file where a folder is wanted or the reverse, a name too long, an
   existing output that a sticky folder forbids replacing.
2. :class:`Staged` creates the temporary path (``.mrmorph-XXXXXXXX.part`` plus the target's
   ending, short whatever the target's name), the writer fills it, :meth:`Staged.finish` makes
   it durable (``fsync`` of the file, or of every file and the folder) and gives it the usual
   permissions (``0o666`` or ``0o777`` minus the umask, read once), :meth:`Staged.commit` renames
   it over the target and syncs the parent folder, so that the rename itself survives a crash.
   A folder replaces an existing folder by one atomic exchange (Linux ``renameat2``), so there is
   no moment without the target; elsewhere by two renames.
3. :class:`Transaction` stages several outputs and commits them together: all are finished
   first (a full disk shows up here, while every existing output is still untouched), then all
   are renamed. An exception anywhere (``KeyboardInterrupt`` and the command's ``SIGTERM``
   included) discards every temporary path.

Errors of the file system become one-line :class:`~pipeline.errors.InputError` messages naming
the file and the reason (no space left, permission denied, read-only file system, ...).
"""

import ctypes
import errno
import os
import shutil
import stat
import tempfile
from pathlib import Path

from . import signals
from .errors import InputError

__all__ = ["Staged", "Transaction", "check_target", "describe", "UMASK"]

_REASONS = {
    errno.ENOSPC: "no space left on the device",
    errno.EDQUOT: "the disk quota is exceeded",
    errno.EACCES: "permission denied",
    errno.EPERM: "operation not permitted",
    errno.EROFS: "the file system is read-only",
    errno.ENAMETOOLONG: "the name is too long",
    errno.ELOOP: "too many levels of symbolic links",
    errno.EIO: "input/output error",
}


def describe(exc):
    """A short reason for an OSError: ``'no space left on the device'`` and the like."""
    return _REASONS.get(getattr(exc, "errno", None)) or getattr(exc, "strerror", None) or str(exc) or type(exc).__name__


def _read_umask():
    """The process's umask, read without changing it where the system allows (Linux: /proc)."""
    try:
        with open("/proc/self/status") as fp:
            for line in fp:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # set and restore once, at import, before any thread runs
    os.umask(mask)
    return mask


#: The umask, read once when the package is imported.
UMASK = _read_umask()


def check_target(target, *, folder=False):
    """Refuse an output path that could only fail after the work is done; return it as a Path.

    Raises
    ------
    InputError
        The folder is missing or not writable; a folder is where a file goes, or the reverse;
        the name is too long; a sticky folder keeps another user's file there.
    """
    target = Path(target)
    parent = target.parent
    if not parent.is_dir():
        raise InputError(f"{target}: the output folder {parent} does not exist")
    try:
        name_max = os.pathconf(parent, "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    if len(os.fsencode(target.name)) > name_max:
        raise InputError(f"{target}: the name is longer than the {name_max} bytes a file name may have here")
    if target.is_dir() and not folder:
        raise InputError(f"{target}: is a folder; give a file name for this output")
    if target.exists() and not target.is_dir() and folder:
        raise InputError(f"{target}: is a file, not a folder; give a folder name for the PNG frames")
    if not os.access(parent, os.W_OK | os.X_OK):
        try:
            read_only = bool(os.statvfs(parent).f_flag & os.ST_RDONLY)
        except (OSError, AttributeError):
            read_only = False
        reason = "the file system is read-only" if read_only else "permission denied"
        raise InputError(f"{target}: cannot write in the folder {parent} ({reason})")
    try:
        info, here = parent.stat(), os.geteuid()
    except (OSError, AttributeError):
        return target
    if info.st_mode & stat.S_ISVTX and here != 0 and info.st_uid != here and target.exists():
        if target.lstat().st_uid != here:
            raise InputError(f"{target}: belongs to another user in a sticky folder, so it cannot be replaced")
    return target


def _fsync_path(path, *, directory=False):
    fd = os.open(path, os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if directory else 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _exchange(a, b):
    """Swap two paths atomically (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(code, os.strerror(code), str(b))


class Staged:
    """One output written to a temporary path beside ``target``, renamed over it by :meth:`commit`.

    Parameters
    ----------
    target : str or Path
    folder : bool, keyword-only
        The output is a folder (of PNG frames) rather than a file.

    Attributes
    ----------
    path : Path
        Where the writer writes: the temporary file or folder.
    """

    def __init__(self, target, *, folder=False):
        self.target = check_target(target, folder=folder)
        self.folder = folder
        parent = self.target.parent
        try:
            if folder:
                self.path = Path(tempfile.mkdtemp(prefix=".mrmorph-", suffix=".part", dir=parent))
            else:
                fd, name = tempfile.mkstemp(prefix=".mrmorph-", suffix=".part" + self.target.suffix, dir=parent)
                os.close(fd)
                self.path = Path(name)
        except OSError as exc:
            raise InputError(f"{self.target}: cannot write in the folder {parent} ({describe(exc)})") from None
        self.done = False

    def finish(self):
        """Make the written output durable and give it the usual permissions."""
        try:
            if self.folder:
                for item in self.path.iterdir():
                    _fsync_path(item)
                _fsync_path(self.path, directory=True)
                os.chmod(self.path, 0o777 & ~UMASK)
            else:
                _fsync_path(self.path)
                os.chmod(self.path, 0o666 & ~UMASK)
        except OSError as exc:
            raise InputError(f"{self.target}: cannot write it ({describe(exc)})") from None

    def commit(self):
        """Rename the output over the target (an existing folder is exchanged with it, then removed)."""
        try:
            if self.folder and self.target.is_dir():
                if _exchange(self.path, self.target):
                    shutil.rmtree(self.path, ignore_errors=True)  # the old frames, now at the temporary name
                else:  # two renames: the target is missing between them
                    old = self.path.with_name(self.path.name + ".old")
                    os.rename(self.target, old)
                    os.rename(self.path, self.target)
                    shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(self.path, self.target)
            self.done = True
            _fsync_path(self.target.parent, directory=True)
        except OSError as exc:
            if not self.done:
                self.discard()
            raise InputError(f"{self.target}: cannot replace it ({describe(exc)})") from None

    def discard(self):
        """Remove the temporary output (nothing happens to the target)."""
        if self.done:
            return
        if self.folder:
            shutil.rmtree(self.path, ignore_errors=True)
        else:
            try:
                self.path.unlink()
            except OSError:
                pass


class Transaction:
    """Several outputs committed together, after every one of them is written, or none.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with Transaction() as outputs:
    ...     a, b = outputs.stage(folder / "a.txt"), outputs.stage(folder / "b.txt")
    ...     _ = a.path.write_text("one"), b.path.write_text("two")
    >>> sorted(p.name for p in folder.iterdir())
    ['a.txt', 'b.txt']
    """

    def __init__(self, *, final=False):
        self.staged = []
        self.final = final  # committing it ends the run, whatever the command (see pipeline.signals)

    def stage(self, target, *, folder=False):
        """A :class:`Staged` output of this transaction.

        Its temporary path is made and recorded in one critical section: a stop signal between the
        two would leave a temporary file that :meth:`discard` does not know of.
        """
        with signals.deferred():
            staged = Staged(target, folder=folder)
            self.staged.append(staged)
        return staged

    def commit(self):
        """Make every output durable (a stop signal may still stop this), then rename them all over
        their targets, one critical section (:func:`pipeline.signals.committing`)."""
        for s in self.staged:
            s.finish()
        with signals.committing(final=self.final):
            for s in self.staged:
                s.commit()

    def discard(self):
        for s in self.staged:
            s.discard()

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        if kind is None:
            try:
                self.commit()
            except BaseException:
                self.discard()
                raise
        else:
            self.discard()
        return False
