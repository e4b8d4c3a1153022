"""The writers of the frames: GIF, MP4 and folders of PNG frames, one class a format, one frame at a time;
and the vector writers (animated SVG, SVG frames, Lottie), which take the frames' curves instead.

Frames are *coverage* images (uint8, 0 = background, 255 = foreground, anti-aliased values between)
that a writer colours with a :func:`palette` from background to foreground colour (GIF keeps them
as palette indices, so the colours are exact); or, for textured morphs (``--texture``), straight
RGBA pictures (H, W, 4), which PNG frames keep (transparent outside the shape) and GIF and MP4 draw
over the background (GIF in the colours of :func:`picture_palette`). Every writer takes one frame at a time, so memory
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

__all__ = ["FrameWriter", "palette", "picture_palette", "over_background", "colour_over", "solid", "frame_writer", "stage_video",
           "open_writer", "widen_pipe", "VECTOR_KINDS"]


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


def picture_palette(pictures, background=(0, 0, 0)):
    """256 colours for GIF frames of textured morphs: the background first, then 255 chosen by Pillow's
    median cut from the pictures' pixels inside their masks (alpha > 0).

    Returns
    -------
    ndarray of shape (256, 3), uint8

    Examples
    --------
    >>> pic = np.zeros((4, 4, 4), np.uint8); pic[:2] = [200, 10, 10, 255]; pic[2:] = [10, 10, 200, 255]
    >>> p = picture_palette([pic], (0, 0, 0))
    >>> p[0].tolist(), sorted({tuple(c) for c in p[1:].tolist()} & {(200, 10, 10), (10, 10, 200)})
    ([0, 0, 0], [(10, 10, 200), (200, 10, 10)])
    """
    from PIL import Image

    pixels = sum(p.shape[0] * p.shape[1] for p in pictures)
    every = [p.reshape(-1, p.shape[-1])[:: max(1, pixels // 65_536)] for p in pictures]  # every k-th pixel, then those
    seen = np.concatenate([e[e[:, 3] > 0, :3] for e in every] + [np.zeros((0, 3), np.uint8)])  # inside: plenty to
    # choose from (France and Germany's pictures, half inside: their colours' RMS error through the GIF's table of
    # nearest colours is 5.8 levels, against 5.6 from a quarter million of their pixels, in 0.02 s against 0.11)
    out = np.zeros((256, 3), np.uint8)
    out[:] = background
    if len(seen):
        strip = Image.fromarray(np.ascontiguousarray(seen.reshape(1, -1, 3)), "RGB")
        chosen = np.asarray(strip.quantize(colors=255, method=Image.Quantize.MEDIANCUT).getpalette()[: 3 * 255], np.uint8)
        chosen = chosen.reshape(-1, 3)
        out[1 : 1 + len(chosen)] = chosen
    return out


def over_background(rgba, background):
    """A straight RGBA frame (H, W, 4) drawn over the colour ``background``: (H, W, 3) uint8, each channel
    ``(c a + b (255 - a)) / 255`` rounded (by OpenCV's saturating uint8 arithmetic: 2 ms at 1024x1024
    where float32 took 50).

    >>> px = np.array([[[255, 0, 0, 255], [255, 0, 0, 0], [255, 0, 0, 128]]], np.uint8)
    >>> over_background(px, (0, 0, 255)).tolist()
    [[[255, 0, 0], [0, 0, 255], [128, 0, 127]]]
    """
    rgba = np.asarray(rgba, np.uint8)
    return colour_over(np.ascontiguousarray(rgba[..., :3]), np.ascontiguousarray(rgba[..., 3]), background)


def solid(shape, colour):
    """An image (H, W, 3) uint8 of one RGB ``colour``: one row filled, then copied down (``np.full`` with a colour
    takes 4.6 ms at 1024x1024, this 0.14).

    >>> solid((2, 3, 3), (1, 2, 3))[1, 2].tolist()
    [1, 2, 3]
    """
    h, w = shape[:2]
    row = np.tile(np.asarray(colour, np.uint8), (w, 1))
    return np.broadcast_to(row, (h, w, 3)).copy()


def colour_over(rgb, alpha, background):
    """:func:`over_background` of colours (H, W, 3) and their alpha (H, W), both uint8, apart."""
    import cv2

    front = cv2.multiply(rgb, cv2.merge([alpha, alpha, alpha]), scale=1 / 255)
    if not any(background):
        return front
    inverse = cv2.bitwise_not(alpha)
    back = cv2.multiply(solid(rgb.shape, background), cv2.merge([inverse] * 3), scale=1 / 255)
    return cv2.add(front, back)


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

    def __init__(self, path, colours, *, name=None, textured=False):
        self.path = Path(path)
        self.name = Path(name) if name is not None else self.path
        self.colours = np.asarray(colours, dtype=np.uint8)
        self.textured = bool(textured)  # frames are RGBA pictures, not coverage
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
        """Write one frame: a coverage image (H, W) uint8, or (textured) a straight RGBA picture (H, W, 4) or
        an RGB one drawn over the background already (H, W, 3); every frame the same size."""
        coverage = np.asarray(coverage, dtype=np.uint8)
        shape = coverage.shape[:2]
        if self.size is None:
            self.begin(shape)
        elif shape != self.size:
            raise ValueError(f"frame {self.count} has shape {shape}, the first had {self.size}")
        if coverage.ndim == 3:
            coverage = self._colour(coverage)
        try:
            self._append(coverage)
        except OSError as exc:
            raise InputError(f"{self.name}: cannot write it ({describe(exc)})") from None
        self.count += 1

    def _append(self, coverage):
        raise NotImplementedError

    def _colour(self, rgba):
        """What a picture (RGBA or RGB) is written as: here, RGB over the background (the first colour)."""
        return rgba if rgba.shape[2] == 3 else over_background(rgba, self.colours[0])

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


def frame_writer(kind, staged, colours, *, fps, textured=False, **mp4):
    """The writer of ``kind`` for a staged output (``mp4``: ``crf`` and ``preset`` for x264); ``textured``:
    the frames are RGBA pictures (vector writers draw silhouettes all the same)."""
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
        return GifWriter(staged.path, colours, fps=fps, name=staged.target, textured=textured)
    if kind == "mp4":
        from .mp4 import Mp4Writer

        return Mp4Writer(staged.path, colours, fps=fps, name=staged.target, textured=textured, **mp4)
    from .png import PngFolderWriter

    return PngFolderWriter(staged.path, colours, name=staged.target, textured=textured)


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
