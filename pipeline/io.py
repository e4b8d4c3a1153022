"""Reading binary images and writing GIF, MP4, PNG frames, PNG images and NPZ curves.

Reading: PNG, GIF (first frame), JPEG, TIFF and BMP, 8 or 16 bit or float, gray, RGB or RGBA,
through imageio; only regular files, of at most :data:`MAX_PIXELS` pixels (read from the header
before decoding; ``max_pixels`` raises it) and 8 bytes per allowed pixel. The mask is the alpha
channel when the image has a non-trivial one; otherwise an image of exactly two colours is split
between them, any other by Otsu's threshold on its luminance, with a :class:`NotBinaryWarning`.
The foreground is the side that does not dominate the image border, unless
``foreground="white"`` or ``"black"`` says otherwise.

Writing: every writer takes one frame at a time, so memory does not grow with the number of
frames, and writes to a temporary path that :mod:`pipeline.atomic` renames over its target only
when everything is written and synced; a failed run leaves an existing output as it was. Frames are
*coverage* images (uint8, 0 = background, 255 = foreground, anti-aliased values between) that
the writer colours with a palette from background to foreground colour (GIF keeps them as
palette indices, so the colours are exact).

OpenCV, imageio and Pillow are imported where they are used, so that the geometry core of the
package imports without them.
"""

import json
import re
import stat
import tempfile
import warnings
from pathlib import Path

import numpy as np

from .atomic import Transaction, describe
from .errors import InputError

__all__ = [
    "NotBinaryWarning",
    "read_mask",
    "mask_from_pixels",
    "read_frames",
    "palette",
    "open_writer",
    "frame_writer",
    "stage_video",
    "write_png",
    "write_curves",
    "VIDEO_SUFFIXES",
    "MAX_PIXELS",
]

#: Output kinds by file-name ending; any other path names a folder of PNG frames.
VIDEO_SUFFIXES = (".gif", ".mp4")
IMAGE_SUFFIXES = (".png", ".gif", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp")


class NotBinaryWarning(UserWarning):
    """The image had more than two gray values and was thresholded (Otsu)."""


#: The largest image read by default (pixels): a 40-megapixel image goes through the whole
#: pipeline in about 10 s and under 1 GB here. ``max_pixels`` (``--max-pixels``) raises it.
MAX_PIXELS = 40_000_000
#: Bytes per allowed pixel that a file may have (a 16-bit RGBA TIFF without compression needs 8).
BYTES_PER_PIXEL = 8


def _read_pixels(path, *, max_pixels=MAX_PIXELS):
    """The decoded pixels of an image file, refusing what is not a regular file or is too large."""
    import imageio.v3 as iio

    path = Path(path)
    try:
        info = path.stat()  # follows links: a link loop is an OSError here
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot open it ({describe(exc)})") from None
    if stat.S_ISDIR(info.st_mode):
        raise InputError(f"{path}: is a folder, not an image")
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"{path}: is not a regular file (a pipe, device or socket); give an image file")
    if info.st_size > BYTES_PER_PIXEL * max_pixels:
        raise InputError(
            f"{path}: the file has {info.st_size} bytes, more than an image of at most {max_pixels} pixels "
            "needs; raise the limit with --max-pixels (max_pixels=)"
        )
    try:
        data = path.read_bytes()  # imageio, given a path, leaves files open when no plugin can read it
    except OSError as exc:
        raise InputError(f"{path}: cannot read it ({describe(exc)})") from None
    try:
        shape = iio.improps(data, index=0).shape
    except Exception as exc:  # noqa: BLE001 - imageio raises many types for unreadable files
        raise InputError(f"{path}: cannot read it as an image ({_first_line(exc)})") from None
    pixels = int(np.prod(shape[:2])) if len(shape) >= 2 else 0
    if pixels > max_pixels:
        raise InputError(
            f"{path}: the image is {shape[1]}x{shape[0]} = {pixels} pixels, more than the {max_pixels} allowed; "
            "raise the limit with --max-pixels (max_pixels=) or give a smaller image"
        )
    try:
        img = _decode(data, pixels)
    except MemoryError:
        raise InputError(f"{path}: not enough memory to decode a {shape[1]}x{shape[0]} image") from None
    except Exception as exc:  # noqa: BLE001 - as above
        raise InputError(f"{path}: cannot read it as an image ({_first_line(exc)})") from None
    img = np.asarray(img)
    if img.ndim == 3 and img.shape[-1] not in (1, 2, 3, 4):
        raise InputError(f"{path}: unsupported image layout {img.shape}")
    if img.ndim not in (2, 3) or min(img.shape[:2]) < 2:
        raise InputError(f"{path}: unsupported image shape {img.shape}")
    if img.dtype.kind not in "biuf":
        raise InputError(f"{path}: unsupported pixel type {img.dtype}")
    if img.dtype.kind == "f" and not np.all(np.isfinite(img)):
        raise InputError(f"{path}: the image holds NaN or infinite values; a silhouette needs finite pixel values")
    return img


def _decode(data, pixels):
    """imageio's first frame, with Pillow's own bomb guard raised to what we already allowed."""
    import imageio.v3 as iio
    from PIL import Image

    guard = Image.MAX_IMAGE_PIXELS
    Image.MAX_IMAGE_PIXELS = max(guard or 0, pixels + 1)
    try:
        return iio.imread(data, index=0)
    finally:
        Image.MAX_IMAGE_PIXELS = guard


def _first_line(exc):
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def _colours_and_alpha(img):
    """Split an image (H, W) or (H, W, C) into its colour channels (H, W, c) and alpha (H, W) or None."""
    if img.ndim == 2:
        return img[..., None], None
    channels = img.shape[-1]
    if channels in (2, 4):
        return img[..., :-1], img[..., -1]
    return img, None


def _two_values(keys):
    """The two values of an array that has exactly two, else None (one pass, no sort)."""
    flat = keys.reshape(-1)
    first = flat[0]
    other = flat != first
    at = int(np.argmax(other))
    if not other[at]:
        return None
    second = flat[at]
    if np.all(other <= (flat == second)):  # every value that is not the first is the second
        return first, second
    return None


def _luminance(colour):
    """Gray values (H, W) of colour channels (H, W, c), float32 (Rec. 601 weights for RGB)."""
    if colour.shape[-1] == 1:
        return colour[..., 0].astype(np.float32)
    w = np.array([0.299, 0.587, 0.114], dtype=np.float32)
    return colour.astype(np.float32) @ w


def _pixel_keys(colour):
    """One integer per pixel that differs exactly when the colours differ."""
    if colour.shape[-1] == 1:
        return colour[..., 0]
    if colour.dtype.itemsize <= 2 and colour.dtype.kind in "ub":
        c = colour.astype(np.uint64)
        return (c[..., 0] << np.uint64(32)) | (c[..., 1] << np.uint64(16)) | c[..., 2]
    return _luminance(colour)


def read_mask(path, *, foreground="auto", max_pixels=MAX_PIXELS):
    """Read an image file as a boolean foreground mask.

    Parameters
    ----------
    path : str or Path
        A PNG, GIF (first frame), JPEG, TIFF or BMP file.
    foreground : {'auto', 'white', 'black'}, keyword-only
        Which side is the shape: ``'auto'`` takes the side that does not dominate the image
        border (silhouettes come both white on black and black on white).
    max_pixels : int, keyword-only
        The largest image accepted; the file may have at most ``8 * max_pixels`` bytes.

    Returns
    -------
    mask : ndarray of shape (H, W), bool

    Raises
    ------
    InputError
        A missing, unreadable, too large or non-regular file, NaN pixels, or an image of one colour.

    Warns
    -----
    NotBinaryWarning
        When the image had more than two values and Otsu's threshold was used.
    """
    if foreground not in ("auto", "white", "black"):
        raise InputError(f"{foreground!r} is not a valid foreground, must be one of 'auto', 'white', 'black'")
    path = Path(path)
    return mask_from_pixels(_read_pixels(path, max_pixels=max_pixels), foreground=foreground, name=path)


def mask_from_pixels(img, *, foreground="auto", name="the image", warn=True):
    """The foreground mask of an image array (H, W) or (H, W, C), as :func:`read_mask` takes it.

    A non-constant alpha channel decides. Otherwise an image of exactly two colours is split
    between them (whatever they are: red on blue is two colours even when their mean gray is
    the same); any other is thresholded by Otsu's method on its luminance, with a warning.
    """
    img = np.asarray(img)
    if img.dtype == bool:
        img = img.astype(np.uint8)
    colour, alpha = _colours_and_alpha(img)
    if alpha is not None and alpha.min() != alpha.max():
        values = alpha.astype(np.float32)
        mask = values > _split(values, name, warn)
        if foreground == "black":
            mask = ~mask
        return mask
    keys = _pixel_keys(colour)
    pair = _two_values(keys)
    if pair is not None:  # "white" is the brighter of the two colours
        flat_keys, flat_colour = keys.reshape(-1), colour.reshape(-1, colour.shape[-1])
        lum = [float(_luminance(flat_colour[np.argmax(flat_keys == v)][None, None])[0, 0]) for v in pair]
        mask = keys == (pair[1] if lum[1] >= lum[0] else pair[0])
    else:
        gray = _luminance(colour)
        mask = gray > _split(gray, name, warn)
    if foreground == "black" or (foreground == "auto" and _border_share(mask) > 0.5):
        mask = ~mask
    return mask


def _split(values, path, warn=True):
    """The threshold between background and foreground values (of a gray or alpha image)."""
    lo, hi = values.min(), values.max()
    if lo == hi:
        raise InputError(f"{path}: the image has one colour only; a silhouette needs a shape and a background")
    pair = _two_values(values)
    if pair is not None:
        return (float(lo) + float(hi)) / 2
    if warn:
        count = f"{len(np.unique(values))} values" if values.size <= 4_000_000 else "more than two values"
        warnings.warn(
            f"{path}: the image is not binary ({count}); thresholded by Otsu's method",
            NotBinaryWarning,
            stacklevel=4,
        )
    return _otsu(values)


def _otsu(values):
    from skimage.filters import threshold_otsu

    return float(threshold_otsu(values))


def _border_share(mask):
    border = np.concatenate([mask[0], mask[-1], mask[1:-1, 0], mask[1:-1, -1]])
    return float(border.mean())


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


class FrameWriter:
    """Base of the frame writers: coverage frames in, one output file (or folder) written.

    A writer writes to ``path`` (the temporary path of a :class:`pipeline.atomic.Staged` output)
    and never renames anything: committing is the caller's (:func:`open_writer` does it for one
    output, :func:`pipeline.morph_images` for all outputs of a run together). ``name`` is the
    target the user asked for, used in error messages. Failures of the file system (a full disk,
    a broken encoder) are one-line InputErrors.
    """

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

    def close(self):
        """Finish the file (raises InputError when that fails)."""
        try:
            self._finish()
        except OSError as exc:
            raise InputError(f"{self.name}: cannot write it ({describe(exc)})") from None

    def abort(self):
        """Stop writing; the output will be discarded."""
        try:
            self._finish()
        except Exception:  # noqa: BLE001 - the output is discarded anyway
            pass


def gif_delays(count, fps):
    """Frame delays in GIF's 10 ms steps whose sum keeps ``fps``: frame k ends at ``round(100 (k + 1) / fps)``.

    Examples
    --------
    >>> gif_delays(6, 30)
    [3, 4, 3, 3, 4, 3]
    >>> sum(gif_delays(61, 30))   # 61 frames at 30 fps: 2.03 s
    203
    """
    ends = [0]
    for k in range(count):
        ends.append(_gif_end(k, fps, ends[-1]))
    return np.diff(ends).tolist()


def _widen_pipe(stream, size=1 << 20):
    """Let a pipe hold a whole frame (Linux F_SETPIPE_SZ), so that the writer hands a frame over and
    goes back to rendering instead of waiting for the encoder to read it piece by piece."""
    try:
        import fcntl

        fcntl.fcntl(stream.fileno(), getattr(fcntl, "F_SETPIPE_SZ", 1031), size)
    except (OSError, ImportError, ValueError):
        pass


def _gif_end(k, fps, previous):
    """When frame k ends, in 10 ms steps: on the fps clock, and at least one step after the frame before."""
    return max(int(round(100.0 * (k + 1) / fps)), previous + 1)


#: GIF frames shorter than this (ms) are slowed down by browsers, often to 100 ms.
GIF_SHORTEST_DELAY = 20

# GIF frames are compressed in child processes: Pillow's LZW encoder holds the GIL, so in this
# process it would take turns with the rendering instead of running beside it, and frames after
# the first are independent once their changed rectangle is known (frames are not disposed, so
# the rest stays). A child reads the palette, then for each frame (height, width, left, top,
# delay in 10 ms) and the pixels of its rectangle, and answers with the frame's GIF bytes.
_GIF_CHILD = r"""
import struct, sys
from PIL import GifImagePlugin, Image
src, out = sys.stdin.buffer, sys.stdout.buffer
palette = src.read(768)
while True:
    head = src.read(20)
    if len(head) < 20:
        break
    h, w, x, y, delay = struct.unpack("<IIIII", head)
    im = Image.frombytes("P", (w, h), src.read(h * w))
    im.putpalette(palette)
    data = b"".join(GifImagePlugin.getdata(im, offset=(x, y), duration=10 * delay, disposal=1))
    out.write(struct.pack("<I", len(data)) + data)
    out.flush()
"""


class GifWriter(FrameWriter):
    """Animated GIF, coverage frames as palette indices; loops forever.

    Frames are compressed by Pillow in ``workers`` child processes, in turn, each after the first
    only within the rectangle that changed (as Pillow's own ``save_all`` does, but one frame at a
    time, so memory does not grow with the frames); this process writes the file. Frame delays
    keep ``fps`` over the whole animation (GIF counts in 10 ms steps, so at 30 fps they alternate
    between 30 and 40 ms, see :func:`gif_delays`).
    """

    def __init__(self, path, colours, *, fps, name=None, workers=None):
        import os

        super().__init__(path, colours, name=name)
        self.fps = fps
        self._ends = 0  # the running sum of delays, so that any number of frames keeps fps
        self._previous = None
        self._fp = open(self.path, "wb")  # noqa: SIM115 - closed in _finish
        self._workers = workers or max(1, min(2, os.cpu_count() or 1))
        self._children = []

    def _begin(self, shape):
        """Start the encoder processes (they take a few tens of milliseconds to import Pillow)."""
        import subprocess
        import sys

        for _ in range(self._workers):
            child = subprocess.Popen([sys.executable, "-c", _GIF_CHILD], stdin=subprocess.PIPE, stdout=subprocess.PIPE)
            self._children.append(child)
            _widen_pipe(child.stdin)
            self._send(child, self.colours.tobytes())

    def _send(self, child, data):
        try:
            child.stdin.write(data)
            child.stdin.flush()
        except BrokenPipeError:
            raise InputError(f"{self.name}: the GIF encoder stopped") from None

    def _receive(self, index):
        """Write the GIF bytes of frame ``index`` (sent to child ``index % workers``)."""
        child = self._children[index % len(self._children)]
        head = child.stdout.read(4)
        if len(head) < 4:
            raise InputError(f"{self.name}: the GIF encoder stopped")
        self._fp.write(child.stdout.read(int.from_bytes(head, "little")))

    def _append(self, coverage):
        import struct

        h, w = coverage.shape
        if self._previous is None:  # the header, with the screen size, the palette and the loop
            from PIL import GifImagePlugin, Image

            im = Image.frombytes("P", (w, h), bytes(w * h))
            im.putpalette(self.colours.tobytes())  # given to getheader instead, it takes 40 ms to remap
            header, _ = GifImagePlugin.getheader(im, None, {"loop": 0})
            self._fp.writelines(header)
            box = (0, 0, w, h)
        else:  # only the rectangle that changed is drawn again
            import cv2

            x, y, bw, bh = cv2.boundingRect(cv2.absdiff(coverage, self._previous))  # of the pixels that differ
            box = (x, y, x + bw, y + bh) if bw else (0, 0, 1, 1)
        end = _gif_end(self.count, self.fps, self._ends)
        delay, self._ends = end - self._ends, end
        part = np.ascontiguousarray(coverage[box[1]:box[3], box[0]:box[2]])
        child = self._children[self.count % len(self._children)]
        self._send(child, struct.pack("<IIIII", part.shape[0], part.shape[1], box[0], box[1], delay))
        self._send(child, memoryview(part).cast("B"))
        self._previous = coverage
        if self.count >= len(self._children) - 1:  # the frame sent before the others: its bytes are ready first
            self._receive(self.count - len(self._children) + 1)

    def _finish(self):
        if self._fp.closed:
            return
        try:
            for index in range(max(0, self.count - len(self._children) + 1), self.count):
                self._receive(index)
            self._fp.write(b";")
        finally:
            self._fp.close()
            self._stop()

    def _stop(self):
        for child in self._children:
            try:
                child.stdin.close()
            except OSError:
                pass
            if child.poll() is None:
                try:
                    child.wait(timeout=5)
                except Exception:  # noqa: BLE001 - a child that does not end is killed
                    child.kill()
                    child.wait()
            child.stdout.close()

    def abort(self):
        for child in self._children:
            child.kill()
        super().abort()


#: x264 settings of the MP4 writer, chosen by measurement on France to Germany at 1024x1024, 120
#: frames (README, Speed): near 50 dB PSNR, veryfast at crf 16 makes the smallest file but for
#: medium's (0.53 MB against 0.50, 49.8 dB) in two thirds of its time (1.1 s against 1.7 s);
#: superfast is faster still (0.74 s at crf 20, 51 dB) but its file is 25% larger. imageio-ffmpeg's
#: quality 8 (medium, crf 10) takes 1.9 s for 57 dB and 0.79 MB.
MP4_PRESET = "veryfast"
MP4_CRF = 16
#: The presets x264 knows, fastest first.
MP4_PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow")


class Mp4Writer(FrameWriter):
    """H.264 MP4 (yuv420p) by the ffmpeg of imageio-ffmpeg, fed raw frames on a pipe.

    Gray colours go to x264 in its own format, yuv420p: the luma plane by a lookup table from the
    coverage (the studio range ffmpeg's own gray conversion gives, ``round(16 + 219 g / 255)``,
    so the video is the same bit for bit) and constant chroma planes, so that ffmpeg converts
    nothing; other colours go as RGB by a lookup table (OpenCV). Odd sizes are padded by one
    background pixel. ffmpeg's messages are kept in a file and its exit status is checked on
    close, so a full disk is an error, not a broken video.
    """

    def __init__(self, path, colours, *, fps, name=None, crf=MP4_CRF, preset=MP4_PRESET):
        super().__init__(path, colours, name=name)
        self.fps, self.crf, self.preset = fps, crf, preset
        self.gray = bool(np.all(self.colours == self.colours[:, :1]))
        if self.gray:  # full-range gray to studio-range luma, as ffmpeg's swscale does it
            self._lut = np.round(16 + self.colours[:, 0] * (219 / 255)).astype(np.uint8)
        else:
            self._lut = self.colours[:, None, :]
        self._chroma = None
        self._proc = None
        self._log = None

    def _begin(self, shape):
        import subprocess

        import imageio_ffmpeg

        h, w = shape[0] + shape[0] % 2, shape[1] + shape[1] % 2  # yuv420p: even sides

        cmd = [
            imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-nostdin", "-loglevel", "error", "-y",
            "-f", "rawvideo", "-pix_fmt", "yuv420p" if self.gray else "rgb24", "-s", f"{w}x{h}", "-framerate", f"{self.fps}",
            "-i", "-", "-an", "-c:v", "libx264", "-preset", self.preset, "-crf", str(self.crf), "-pix_fmt", "yuv420p",
            "-f", "mp4", str(self.path),
        ]
        self._log = tempfile.TemporaryFile()  # noqa: SIM115 - closed in _finish
        self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self._log)
        _widen_pipe(self._proc.stdin)
        if self.gray:  # both chroma planes of every frame: neutral
            self._chroma = memoryview(np.full(2 * (h // 2) * (w // 2), 128, dtype=np.uint8)).cast("B")

    def _append(self, coverage):
        import cv2

        h, w = coverage.shape
        ph, pw = h + h % 2, w + w % 2
        if (ph, pw) != (h, w):
            coverage = cv2.copyMakeBorder(coverage, 0, ph - h, 0, pw - w, cv2.BORDER_CONSTANT, value=0)
        if self.gray:
            frame = cv2.LUT(coverage, self._lut)
        else:
            frame = cv2.LUT(cv2.merge([coverage] * 3), self._lut)
        try:
            self._proc.stdin.write(memoryview(np.ascontiguousarray(frame)).cast("B"))
            if self._chroma is not None:
                self._proc.stdin.write(self._chroma)
        except BrokenPipeError:
            self._proc.wait()
            raise InputError(f"{self.name}: ffmpeg stopped ({self._reason()})") from None

    def _reason(self):
        self._log.seek(0)
        lines = [ln.strip() for ln in self._log.read().decode(errors="replace").splitlines() if ln.strip()]
        return lines[-1] if lines else f"exit status {self._proc.returncode}"

    def _finish(self):
        if self._proc is None:
            return
        proc, self._proc = self._proc, None
        try:
            try:
                proc.stdin.close()
            except BrokenPipeError:
                pass
            proc.wait()
            if proc.returncode != 0:
                self._proc = proc
                reason = self._reason()
                self._proc = None
                raise InputError(f"{self.name}: ffmpeg could not write it ({reason})")
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            self._log.close()

    def abort(self):
        if self._proc is not None:
            self._proc.kill()
        super().abort()


class PngFolderWriter(FrameWriter):
    """A folder of ``frame_00000.png``, ``frame_00001.png``, ... (RGB).

    An existing folder is replaced only if it holds nothing but such frames (see
    :func:`check_frames_folder`).
    """

    def _append(self, coverage):
        import imageio.v3 as iio

        iio.imwrite(self.path / f"frame_{self.count:05d}.png", self.colours[coverage])

    def _finish(self):
        pass


def check_frames_folder(target):
    """Refuse to replace a folder that holds anything but ``frame_NNNNN.png`` files."""
    target = Path(target)
    if target.is_dir():
        others = [p.name for p in target.iterdir() if not re.fullmatch(r"frame_\d{5}\.png", p.name)]
        if others:
            raise InputError(
                f"{target}: the folder exists and holds other files ({others[0]}, ...); "
                "give a new folder, or one that holds only frame_*.png"
            )


def output_kind(path):
    """``'gif'``, ``'mp4'`` or ``'folder'`` for an output path; other image endings are refused."""
    suffix = Path(path).suffix.lower()
    if suffix in VIDEO_SUFFIXES:
        return suffix[1:]
    if suffix == "" or Path(path).is_dir():
        return "folder"
    raise InputError(
        f"{path}: {suffix!r} is not a valid output, must be '.gif', '.mp4' or a folder for PNG frames"
    )


def check_fps(fps):
    if not (isinstance(fps, (int, float)) and not isinstance(fps, bool) and 0 < fps <= 240):
        raise InputError(f"fps must be a number between 0 and 240, got {fps!r}")
    return float(fps)


def stage_video(outputs, path):
    """Stage ``path`` (a .gif, .mp4 or frames folder) in a :class:`pipeline.atomic.Transaction`: (kind, staged)."""
    kind = output_kind(path)
    if kind == "folder":
        check_frames_folder(path)
    return kind, outputs.stage(path, folder=kind == "folder")


def frame_writer(kind, staged, colours, *, fps, **mp4):
    """The writer of ``kind`` for a staged output (``mp4``: ``crf`` and ``preset`` for x264)."""
    if kind == "gif":
        if fps > 1000 / GIF_SHORTEST_DELAY:
            warnings.warn(f"{staged.target}: {fps:g} fps asks for GIF frames shorter than {GIF_SHORTEST_DELAY} ms, which "
                          "browsers slow down (often to 10 fps); use --fps 50 or less, or an MP4", stacklevel=2)
        return GifWriter(staged.path, colours, fps=fps, name=staged.target)
    if kind == "mp4":
        return Mp4Writer(staged.path, colours, fps=fps, name=staged.target, **mp4)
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


def write_png(path, image):
    """Write an RGB or gray uint8 image to ``path`` (PNG), whole or not at all."""
    with Transaction() as outputs:
        write_png_to(outputs.stage(path), image)


def write_png_to(staged, image):
    """Write a PNG into a staged output."""
    import imageio.v3 as iio

    try:
        iio.imwrite(staged.path, np.asarray(image, dtype=np.uint8), extension=".png")
    except OSError as exc:
        raise InputError(f"{staged.target}: cannot write it ({describe(exc)})") from None


def write_curves(path, **arrays):
    """Write the morph's curves to an ``.npz`` file, whole or not at all (see :func:`write_curves_to`)."""
    with Transaction() as outputs:
        write_curves_to(outputs.stage(path), **arrays)


def write_curves_to(staged, *, options, **arrays):
    """Write arrays and ``options`` (as a JSON string) into a staged ``.npz`` output.

    :func:`pipeline.morph_images` writes ``t`` (T,), ``transition`` (T,), ``points`` (T, M, 2) at
    the first rendered level, ``points_level_L`` for every rendered level L, ``keys`` (K, N, 2)
    (every key shape), ``source`` and ``target`` (N, 2), all in the pixel coordinates of the
    images (x right, y down).
    """
    try:
        with open(staged.path, "wb") as fp:
            np.savez_compressed(fp, **{k: np.asarray(v) for k, v in arrays.items()},
                                options=np.array(json.dumps(options, sort_keys=True)))
    except OSError as exc:
        raise InputError(f"{staged.target}: cannot write it ({describe(exc)})") from None


def read_frames(path):
    """Every frame of an image, a GIF, a video (MP4 and other ffmpeg formats) or a folder of images.

    Returns
    -------
    list of ndarray (H, W) or (H, W, C), uint8
        Folders: their images sorted by name. Videos: gray frames (decoded by ffmpeg).
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file or folder")
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not files:
            raise InputError(f"{path}: the folder holds no image frames")
        return [_read_pixels(p) for p in files]
    suffix = path.suffix.lower()
    if suffix == ".gif":
        from PIL import Image, ImageSequence

        try:
            with Image.open(path) as im:
                return [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)]
        except Exception as exc:  # noqa: BLE001 - Pillow's errors vary
            raise InputError(f"{path}: cannot read it as a GIF ({exc})") from None
    if suffix in IMAGE_SUFFIXES:
        return [_read_pixels(path)]
    return _read_video(path)


def _read_video(path):
    import subprocess

    import imageio_ffmpeg

    exe = imageio_ffmpeg.get_ffmpeg_exe()
    probe = subprocess.run([exe, "-hide_banner", "-i", str(path)], capture_output=True, text=True)
    found = re.search(r"Video:.*?(\d{2,5})x(\d{2,5})", probe.stderr)
    if found is None:
        raise InputError(f"{path}: cannot read it as a video or an image")
    w, h = int(found.group(1)), int(found.group(2))
    run = subprocess.run([exe, "-v", "error", "-i", str(path), "-f", "rawvideo", "-pix_fmt", "gray", "-"], capture_output=True)
    if run.returncode != 0 or len(run.stdout) % (w * h):
        raise InputError(f"{path}: cannot decode the video ({run.stderr.decode(errors='replace').strip()[:200]})")
    return list(np.frombuffer(run.stdout, dtype=np.uint8).reshape(-1, h, w))
