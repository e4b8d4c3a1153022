"""Reading binary images and writing GIF, MP4, PNG frames, PNG images and NPZ curves.

Reading: PNG, GIF (first frame), JPEG, TIFF and BMP, 8 or 16 bit, gray, RGB or RGBA, through
imageio. The mask is the alpha channel when the image has a non-trivial one; otherwise the gray
values are thresholded: an image with exactly two values is split between them, any other by
Otsu's threshold, with a :class:`NotBinaryWarning`. The foreground is the side that does not
dominate the image border, unless ``foreground="white"`` or ``"black"`` says otherwise.

Writing: every writer takes one frame at a time, so memory does not grow with the number of
frames, and writes to a temporary file beside its target, renamed over it only when the
writer is closed without error; a failed run leaves an existing output as it was. Frames are
*coverage* images (uint8, 0 = background, 255 = foreground, anti-aliased values between) that
the writer colours with a palette from background to foreground colour (GIF keeps them as
palette indices, so the colours are exact).

OpenCV, imageio and Pillow are imported where they are used, so that the geometry core of the
package imports without them.
"""

import json
import os
import re
import shutil
import tempfile
import warnings
from pathlib import Path

import numpy as np

from .errors import InputError

__all__ = [
    "NotBinaryWarning",
    "read_mask",
    "mask_from_pixels",
    "read_frames",
    "palette",
    "open_writer",
    "write_png",
    "write_curves",
    "VIDEO_SUFFIXES",
]

#: Output kinds by file-name ending; any other path names a folder of PNG frames.
VIDEO_SUFFIXES = (".gif", ".mp4")
IMAGE_SUFFIXES = (".png", ".gif", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp")


class NotBinaryWarning(UserWarning):
    """The image had more than two gray values and was thresholded (Otsu)."""


def _read_pixels(path):
    import imageio.v3 as iio

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.is_dir():
        raise InputError(f"{path}: is a folder, not an image")
    try:
        data = path.read_bytes()  # imageio, given a path, leaves files open when no plugin can read it
        img = iio.imread(data, index=0)
    except Exception as exc:  # imageio raises many types for unreadable files
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{path}: cannot read it as an image ({reason})") from None
    img = np.asarray(img)
    if img.ndim == 3 and img.shape[-1] not in (1, 2, 3, 4):
        raise InputError(f"{path}: unsupported image layout {img.shape}")
    if img.ndim not in (2, 3) or min(img.shape[:2]) < 2:
        raise InputError(f"{path}: unsupported image shape {img.shape}")
    return img


def _gray_and_alpha(img):
    """Split an image (H, W) or (H, W, C) into gray values (float) and an alpha channel (or None)."""
    alpha = None
    if img.ndim == 3:
        channels = img.shape[-1]
        if channels in (2, 4):
            alpha = img[..., -1]
            img = img[..., :-1]
        img = img.mean(axis=-1) if img.shape[-1] == 3 else img[..., 0]
    return img.astype(np.float64), alpha


def _otsu(values):
    from skimage.filters import threshold_otsu

    return float(threshold_otsu(values))


def read_mask(path, *, foreground="auto"):
    """Read an image file as a boolean foreground mask.

    Parameters
    ----------
    path : str or Path
        A PNG, GIF (first frame), JPEG, TIFF or BMP file.
    foreground : {'auto', 'white', 'black'}, keyword-only
        Which side is the shape: ``'auto'`` takes the side that does not dominate the image
        border (silhouettes come both white on black and black on white).

    Returns
    -------
    mask : ndarray of shape (H, W), bool

    Raises
    ------
    InputError
        A missing or unreadable file, or an image of one colour.

    Warns
    -----
    NotBinaryWarning
        When the image had more than two values and Otsu's threshold was used.
    """
    if foreground not in ("auto", "white", "black"):
        raise InputError(f"{foreground!r} is not a valid foreground, must be one of 'auto', 'white', 'black'")
    path = Path(path)
    return mask_from_pixels(_read_pixels(path), foreground=foreground, name=path)


def mask_from_pixels(img, *, foreground="auto", name="the image", warn=True):
    """The foreground mask of an image array (H, W) or (H, W, C), as :func:`read_mask` takes it."""
    gray, alpha = _gray_and_alpha(np.asarray(img))
    if alpha is not None and alpha.min() != alpha.max():
        values = alpha.astype(np.float64)
        mask = values > _split(values, name, warn)
        if foreground == "black":
            mask = ~mask
        return mask
    mask = gray > _split(gray, name, warn)
    if foreground == "black" or (foreground == "auto" and _border_share(mask) > 0.5):
        mask = ~mask
    return mask


def _split(values, path, warn=True):
    """The threshold between background and foreground values."""
    lo, hi = values.min(), values.max()
    if lo == hi:
        raise InputError(f"{path}: the image has one colour only; a silhouette needs a shape and a background")
    distinct = np.unique(values) if values.size <= 4_000_000 else np.unique(values[::7])
    if len(distinct) == 2 or not warn:
        return (lo + hi) / 2 if len(distinct) == 2 else _otsu(values)
    warnings.warn(
        f"{path}: the image is not binary ({len(distinct)} values); thresholded by Otsu's method",
        NotBinaryWarning,
        stacklevel=4,
    )
    return _otsu(values)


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


class _AtomicPath:
    """A temporary path beside ``target``, renamed over it by :meth:`commit`."""

    def __init__(self, target, *, folder=False):
        self.target = Path(target)
        parent = self.target.parent
        if not parent.is_dir():
            raise InputError(f"{self.target}: the folder {parent} does not exist")
        prefix = f".{self.target.name}.part-"
        if folder:
            self.tmp = Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
        else:
            fd, name = tempfile.mkstemp(prefix=prefix, suffix=self.target.suffix, dir=parent)
            os.close(fd)
            self.tmp = Path(name)
        self.folder = folder

    def commit(self):
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self.tmp, (0o777 if self.folder else 0o666) & ~umask)  # mkstemp made it private
        if self.folder and self.target.is_dir():
            old = self.target.with_name(f".{self.target.name}.old-{os.getpid()}")
            self.target.rename(old)
            self.tmp.rename(self.target)
            shutil.rmtree(old)
        else:
            os.replace(self.tmp, self.target)

    def discard(self):
        if self.folder:
            shutil.rmtree(self.tmp, ignore_errors=True)
        else:
            self.tmp.unlink(missing_ok=True)


class _Writer:
    """Base of the frame writers: a context manager that commits on success only."""

    def __init__(self, target, colours, *, folder=False):
        self._place = _AtomicPath(target, folder=folder)
        self.path = self._place.tmp
        self.colours = colours
        self.count = 0

    def append(self, coverage):
        """Write one frame: a coverage image (H, W) uint8."""
        self._append(np.asarray(coverage, dtype=np.uint8))
        self.count += 1

    def close(self):
        self._finish()
        self._place.commit()

    def abort(self):
        try:
            self._finish()
        except Exception:  # noqa: BLE001 - the output is discarded anyway
            pass
        self._place.discard()

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        if kind is None:
            self.close()
        else:
            self.abort()
        return False


class GifWriter(_Writer):
    """Animated GIF, written frame by frame with Pillow's GIF encoder; loops forever.

    The frame duration is ``1000 / fps`` milliseconds rounded to GIF's 10 ms steps.
    """

    def __init__(self, target, colours, *, fps):
        super().__init__(target, colours)
        self._fp = open(self.path, "wb")  # noqa: SIM115 - closed in _finish
        self._palette = colours.tobytes()
        self.duration = max(10, int(round(100.0 / fps)) * 10)

    def _append(self, coverage):
        from PIL import GifImagePlugin, Image

        im = Image.frombytes("P", coverage.shape[::-1], np.ascontiguousarray(coverage).tobytes())
        im.putpalette(self._palette)
        if self.count == 0:
            self.size = coverage.shape
            header, _ = GifImagePlugin.getheader(im, self._palette, {"loop": 0, "duration": self.duration})
            for chunk in header:
                self._fp.write(chunk)
        elif coverage.shape != self.size:
            raise ValueError(f"frame {self.count} has shape {coverage.shape}, the first had {self.size}")
        for chunk in GifImagePlugin.getdata(im, duration=self.duration, disposal=1):
            self._fp.write(chunk)

    def _finish(self):
        if not self._fp.closed:
            self._fp.write(b";")
            self._fp.close()


class Mp4Writer(_Writer):
    """H.264 MP4 (yuv420p) through imageio-ffmpeg; odd sizes are padded by one background pixel."""

    def __init__(self, target, colours, *, fps):
        super().__init__(target, colours)
        self.fps = fps
        self._gen = None

    def _append(self, coverage):
        import imageio_ffmpeg

        h, w = coverage.shape
        ph, pw = h + h % 2, w + w % 2
        rgb = np.empty((ph, pw, 3), dtype=np.uint8)
        rgb[:] = self.colours[0]
        rgb[:h, :w] = self.colours[coverage]
        if self._gen is None:
            self.size = (h, w)
            self._gen = imageio_ffmpeg.write_frames(
                str(self.path), (pw, ph), fps=self.fps, codec="libx264", pix_fmt_in="rgb24",
                pix_fmt_out="yuv420p", macro_block_size=1, quality=8, ffmpeg_log_level="error",
            )
            self._gen.send(None)
        elif (h, w) != self.size:
            raise ValueError(f"frame {self.count} has shape {(h, w)}, the first had {self.size}")
        self._gen.send(rgb)

    def _finish(self):
        if self._gen is not None:
            self._gen.close()
            self._gen = None


class PngFolderWriter(_Writer):
    """A folder of ``frame_00000.png``, ``frame_00001.png``, ... (RGB).

    An existing folder is replaced on success only if it holds nothing but such frames: a folder
    with other files in it (the current folder, say) is refused rather than emptied.
    """

    def __init__(self, target, colours):
        target = Path(target)
        if target.is_dir():
            others = [p.name for p in target.iterdir() if not re.fullmatch(r"frame_\d{5}\.png", p.name)]
            if others:
                raise InputError(
                    f"{target}: the folder exists and holds other files ({others[0]}, ...); "
                    "give a new folder, or one that holds only frame_*.png"
                )
        super().__init__(target, colours, folder=True)

    def _append(self, coverage):
        import imageio.v3 as iio

        iio.imwrite(self.path / f"frame_{self.count:05d}.png", self.colours[coverage])

    def _finish(self):
        pass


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


def open_writer(path, *, fps=30, foreground=(255, 255, 255), background=(0, 0, 0)):
    """A frame writer for ``path`` by its ending: ``.gif``, ``.mp4``, or a folder of PNG frames.

    Use it as a context manager; the output appears only when the block ends without error.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "two.gif"
    >>> with open_writer(out, fps=10) as w:
    ...     w.append(np.zeros((8, 8), np.uint8)); w.append(np.full((8, 8), 255, np.uint8))
    >>> out.exists(), w.count
    (True, 2)
    """
    if not (isinstance(fps, (int, float)) and 0 < fps <= 240):
        raise InputError(f"fps must be a number between 0 and 240, got {fps!r}")
    colours = palette(foreground, background)
    kind = output_kind(path)
    if kind == "gif":
        return GifWriter(path, colours, fps=fps)
    if kind == "mp4":
        return Mp4Writer(path, colours, fps=fps)
    return PngFolderWriter(path, colours)


def write_png(path, image):
    """Write an RGB or gray uint8 image to ``path`` (PNG) atomically."""
    import imageio.v3 as iio

    place = _AtomicPath(path)
    try:
        iio.imwrite(place.tmp, np.asarray(image, dtype=np.uint8), extension=".png")
        place.commit()
    except BaseException:
        place.discard()
        raise


def write_curves(path, *, t, points, source, target, options):
    """Write the morph's curves to an ``.npz`` file atomically.

    Arrays: ``t`` (T,), ``points`` (T, M, 2), ``source`` and ``target`` (N, 2) in the pixel
    coordinates of the source image (x right, y down), and ``options``, a JSON string.
    """
    place = _AtomicPath(path)
    try:
        with open(place.tmp, "wb") as fp:
            np.savez_compressed(
                fp, t=np.asarray(t), points=np.asarray(points), source=np.asarray(source),
                target=np.asarray(target), options=np.array(json.dumps(options, sort_keys=True)),
            )
        place.commit()
    except BaseException:
        place.discard()
        raise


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
