"""The writers of the frames: GIF, MP4 and folders of PNG frames, one class a format, one frame at a time;
and the vector writers (animated SVG, SVG frames, Lottie), which take the frames' curves instead.

Frames are *coverage* images (uint8, 0 = background, 255 = foreground, anti-aliased values between)
that a writer colours with a :func:`palette` from background to foreground colour (GIF keeps them
as palette indices, so the colours are exact). Every writer takes one frame at a time, so memory
does not grow with the number of frames, and writes to the temporary path of a
:class:`pipeline.atomic.Staged` output, which is renamed over its target only when everything is
written and synced: a failed run leaves an existing output as it was.

* :class:`FrameWriter`: the interface (``begin``, ``append``, ``close``, ``abort``);
* :mod:`~pipeline.writers.gif`, :mod:`~pipeline.writers.mp4`, :mod:`~pipeline.writers.png`: the formats;
* :mod:`~pipeline.writers.svg`, :mod:`~pipeline.writers.lottie`: the vector formats
  (:mod:`~pipeline.writers.vector`: what they share);
* :mod:`~pipeline.writers.npz`: the one NPZ writer (``--curves``, :meth:`pipeline.MRCurve.save`);
* :func:`frame_writer` and :func:`open_writer`: a writer by the output's kind or ending.
"""

import warnings
from pathlib import Path

import numpy as np

from ..atomic import Transaction, describe
from ..errors import InputError
from ..options import check_fps, check_frames_folder, output_kind

__all__ = ["FrameWriter", "palette", "frame_writer", "stage_video", "open_writer", "widen_pipe", "VECTOR_KINDS"]


def palette(foreground=(255, 255, 255), background=(0, 0, 0)):
    """The 256 colours from background (coverage 0) to foreground (coverage 255).

    Returns
    -------
    ndarray of shape (256, 3), uint8

    Examples
    --------
    >>> palette((255, 0, 0), (0, 0, 0))[[0, 255]].tolist()
    [[0, 0, 0], [255, 0, 0]]
    """
    fg = np.asarray(foreground, dtype=np.float64)
    bg = np.asarray(background, dtype=np.float64)
    levels = np.arange(256)[:, None] / 255.0
    return np.round(bg + (fg - bg) * levels).astype(np.uint8)


def widen_pipe(stream, size=1 << 20):
    """Let a pipe hold a whole frame (Linux F_SETPIPE_SZ), so that the writer hands a frame over and
    goes back to rendering instead of waiting for the encoder to read it piece by piece."""
    try:
        import fcntl

        fcntl.fcntl(stream.fileno(), getattr(fcntl, "F_SETPIPE_SZ", 1031), size)
    except (OSError, ImportError, ValueError):
        pass


class FrameWriter:
    """Base of the frame writers: coverage frames in, one output file (or folder) written.

    A writer writes to ``path`` (the temporary path of a :class:`pipeline.atomic.Staged` output)
    and never renames anything: committing is the caller's (:func:`open_writer` does it for one
    output, :func:`pipeline.morph_images` for all outputs of a run together). ``name`` is the
    target the user asked for, used in error messages. Failures of the file system (a full disk,
    a broken encoder) are one-line InputErrors.
    """

    #: How much nicer than the rest of the process the drawing thread runs while this writer encodes
    #: (Linux only; only that thread is lowered, and it ends with the run). x264 is MP4's longest
    #: stage, and any moment it waits for a core is lost for good, while the drawing is a few frames
    #: ahead and can fill the moments the encoder leaves; so where both want the two cores, the
    #: encoder goes first.
    drawing_nice = 10

    def __init__(self, path, colours, *, name=None):
        self.path = Path(path)
        self.name = Path(name) if name is not None else self.path
        self.colours = np.asarray(colours, dtype=np.uint8)
        self.count = 0
        self.size = None

    def begin(self, shape):
        """Say the frames' shape (H, W) before the first one comes, so that the encoder can start now
        (optional: the first frame says it otherwise)."""
        shape = tuple(int(v) for v in shape)
        if self.size is not None and shape != self.size:
            raise ValueError(f"frames of shape {shape} were announced after frames of shape {self.size}")
        if self.size is None:
            self.size = shape
            try:
                self._begin(shape)
            except OSError as exc:
                raise InputError(f"{self.name}: cannot write it ({describe(exc)})") from None

    def _begin(self, shape):
        pass

    def append(self, coverage):
        """Write one frame: a coverage image (H, W) uint8, every frame the same size."""
        coverage = np.asarray(coverage, dtype=np.uint8)
        if self.size is None:
            self.begin(coverage.shape)
        elif coverage.shape != self.size:
            raise ValueError(f"frame {self.count} has shape {coverage.shape}, the first had {self.size}")
        try:
            self._append(coverage)
        except OSError as exc:
            raise InputError(f"{self.name}: cannot write it ({describe(exc)})") from None
        self.count += 1

    def _append(self, coverage):
        raise NotImplementedError

    def close(self):
        """Finish the file (raises InputError when that fails)."""
        try:
            self._finish()
        except OSError as exc:
            raise InputError(f"{self.name}: cannot write it ({describe(exc)})") from None

    def _finish(self):
        pass

    def abort(self):
        """Stop writing; the output will be discarded."""
        try:
            self._finish()
        except Exception:  # noqa: BLE001 - the output is discarded anyway
            pass


def stage_video(outputs, path, frame_format="png"):
    """Stage ``path`` (a .gif, .mp4, .svg, .json or frames folder) in a :class:`pipeline.atomic.Transaction`:
    (kind, staged); a folder of SVG frames (``frame_format`` 'svg') is the kind 'svg-folder'."""
    kind = output_kind(path)
    if kind == "folder":
        check_frames_folder(path)
    staged = outputs.stage(path, folder=kind == "folder")
    return ("svg-folder" if kind == "folder" and frame_format == "svg" else kind), staged


#: The kinds of output whose writers take curves, not pixels (:class:`pipeline.writers.vector.VectorWriter`).
VECTOR_KINDS = ("svg", "lottie", "svg-folder")


def frame_writer(kind, staged, colours, *, fps, **mp4):
    """The writer of ``kind`` for a staged output (``mp4``: ``crf`` and ``preset`` for x264)."""
    if kind in VECTOR_KINDS:
        from .lottie import LottieWriter
        from .svg import SvgAnimationWriter, SvgFramesWriter

        cls = {"svg": SvgAnimationWriter, "lottie": LottieWriter, "svg-folder": SvgFramesWriter}[kind]
        return cls(staged.path, colours, fps=fps, name=staged.target)
    if kind == "gif":
        from .gif import GIF_SHORTEST_DELAY, GifWriter

        if fps > 1000 / GIF_SHORTEST_DELAY:
            warnings.warn(f"{staged.target}: {fps:g} fps asks for GIF frames shorter than {GIF_SHORTEST_DELAY} ms, which "
                          "browsers slow down (often to 10 fps); use --fps 50 or less, or an MP4", stacklevel=2)
        return GifWriter(staged.path, colours, fps=fps, name=staged.target)
    if kind == "mp4":
        from .mp4 import Mp4Writer

        return Mp4Writer(staged.path, colours, fps=fps, name=staged.target, **mp4)
    from .png import PngFolderWriter

    return PngFolderWriter(staged.path, colours, name=staged.target)


class _OneOutput:
    """:func:`open_writer`'s context: a writer whose output is committed when the block ends without error."""

    def __init__(self, path, colours, fps):
        self._outputs = Transaction()
        try:
            kind, staged = stage_video(self._outputs, path)
            self.writer = frame_writer(kind, staged, colours, fps=fps)
        except BaseException:
            self._outputs.discard()
            raise

    def __enter__(self):
        return self.writer

    def __exit__(self, kind, exc, tb):
        if kind is None:
            try:
                self.writer.close()
            except BaseException:
                self._outputs.discard()
                raise
            self._outputs.__exit__(None, None, None)
        else:
            self.writer.abort()
            self._outputs.discard()
        return False


def open_writer(path, *, fps=30, foreground=(255, 255, 255), background=(0, 0, 0)):
    """A frame writer for ``path`` by its ending: ``.gif``, ``.mp4``, or a folder of PNG frames.

    Use it as a context manager; the output appears only when the block ends without error,
    complete and synced to disk (see :mod:`pipeline.atomic`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "two.gif"
    >>> with open_writer(out, fps=10) as w:
    ...     w.append(np.zeros((8, 8), np.uint8)); w.append(np.full((8, 8), 255, np.uint8))
    >>> out.exists(), w.count
    (True, 2)
    """
    return _OneOutput(path, palette(foreground, background), check_fps(fps))
