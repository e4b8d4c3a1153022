"""Reading images: binary masks for the morph, and rendered frames for comparisons.

Reading: PNG, GIF (first frame), JPEG, TIFF and BMP, 8 or 16 bit or float, gray, RGB or RGBA,
through Pillow; only regular files, of at most :data:`MAX_PIXELS` pixels (read from the header
before decoding; ``max_pixels`` raises it) and 8 bytes per allowed pixel. The mask is the alpha
channel when the image has a non-trivial one; otherwise an image of exactly two colours is split
between them, any other by Otsu's threshold on its luminance, with a :class:`NotBinaryWarning`.
The foreground is the side that does not dominate the image border, unless
``foreground="white"`` or ``"black"`` says otherwise.

:func:`read_frames` reads back what the writers wrote (an image, a GIF, an MP4 or a folder of
frames), for :mod:`pipeline.regress`.
"""

import io
import re
import stat
import sys
import threading
import warnings
from pathlib import Path

import numpy as np

from .atomic import describe
from .choices import check_choice
from .errors import InputError

__all__ = ["read_picture", "NotBinaryWarning", "read_mask", "mask_from_pixels", "read_frames", "IMAGE_SUFFIXES", "MAX_PIXELS"]

#: The endings of the image files read (a folder's frames, a sweep's images).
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
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read it ({describe(exc)})") from None
    if not data:
        raise InputError(f"{path}: the file is empty, not an image")
    img = _decode(data, path, max_pixels=max_pixels)
    if img.ndim == 3 and img.shape[-1] not in (1, 2, 3, 4):
        raise InputError(f"{path}: an image of {img.shape[-1]} channels; give gray, gray and alpha, RGB or RGBA")
    if img.ndim not in (2, 3) or min(img.shape[:2]) < 2:
        size = "x".join(map(str, img.shape[1::-1])) if img.ndim >= 2 else str(img.size)
        raise InputError(f"{path}: the image is {size} pixels: too small for a silhouette (at least 2x2)")
    if img.dtype.kind not in "biuf":
        raise InputError(f"{path}: pixels of type {img.dtype} (complex or other); give integer or floating-point pixels")
    if img.dtype.kind == "f":
        if not np.all(np.isfinite(img)):
            raise InputError(f"{path}: the image holds NaN or infinite values; a silhouette needs finite pixel values")
        img = _unit_range(img)
    return img


def _unit_range(img):
    """A floating-point image mapped onto [0, 1] (float32), so that nothing later overflows: the same
    order of values, so the same mask (two colours stay two, Otsu's threshold is affine-invariant)."""
    lo, hi = float(img.min()), float(img.max())
    if hi == lo:
        return np.zeros(img.shape, np.float32)
    return ((img.astype(np.float64) - lo) / (hi - lo)).astype(np.float32)


#: File signatures: what a file starts with, and the format it announces.
SIGNATURES = ((b"\x89PNG\r\n\x1a\n", "PNG"), (b"GIF87a", "GIF"), (b"GIF89a", "GIF"), (b"\xff\xd8", "JPEG"),
              (b"II*\x00", "TIFF"), (b"MM\x00*", "TIFF"), (b"II+\x00", "TIFF"), (b"MM\x00+", "TIFF"), (b"BM", "BMP"))


def _format(data):
    """The format the bytes announce, or None."""
    return next((name for sig, name in SIGNATURES if data.startswith(sig)), None)


def _decode(data, path, *, max_pixels):
    """The first frame of the image in ``data``, its size checked from the header first.

    TIFFs by tifffile (every pixel type: 8 to 64 bits, integers and floats, gray to RGBA), the
    others by Pillow, as imageio's Pillow plugin gave them (what this package read through
    before): palette images in their palette's colours, 16-bit PNGs as uint16, everything else in
    Pillow's own mode. A file that no decoder can read is refused with the reason in words.
    """
    kind = _format(data)
    if kind is None and b"<svg" in data[:1024].lower():
        raise InputError(f"{path}: an SVG drawing in a file not named .svg: name it .svg to read it as vectors "
                         "(a compressed .svgz is not read: unpack it first)")
    try:
        if kind == "TIFF":
            return _tiff(data, path, max_pixels=max_pixels)
        return _pillow(data, path, max_pixels=max_pixels)
    except InputError:
        raise
    except MemoryError:
        raise InputError(f"{path}: not enough memory to decode it") from None
    except Exception as exc:  # noqa: BLE001 - decoders raise many types for unreadable files
        raise InputError(f"{path}: {_reason(kind, exc)}") from None


def _reason(kind, exc):
    """Why a file could not be decoded, in words: 'truncated PNG (...)', 'not an image (...)'."""
    text = _first_line(exc)
    if kind is None:
        return "not an image: it starts like no PNG, GIF, JPEG, TIFF or BMP file"
    lowered = text.lower()
    if "truncated" in lowered or "premature" in lowered or "not enough data" in lowered:
        return f"truncated {kind}: the file ends before the image does"
    if "cannot identify" in lowered:
        return f"{kind} with a damaged header: its start says {kind}, its header cannot be read"
    return f"damaged {kind}: the image data cannot be decoded ({text})"


def _too_large(path, w, h, max_pixels):
    if w * h > max_pixels:
        raise InputError(
            f"{path}: the image is {w}x{h} = {w * h} pixels, more than the {max_pixels} allowed; "
            "raise the limit with --max-pixels (max_pixels=) or give a smaller image"
        )


_OPENING = threading.Lock()  # Pillow's decompression-bomb guard is a global: set and restored under it


def _pillow(data, path, *, max_pixels):
    from PIL import Image

    with _OPENING:
        guard, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None  # our own limit is checked below
        try:
            image = Image.open(io.BytesIO(data))  # the header only
        finally:
            Image.MAX_IMAGE_PIXELS = guard
    with image:
        w, h = image.size
        _too_large(path, w, h, max_pixels)
        try:
            image.seek(0)
            if image.mode == "P":
                image = image.convert(image.palette.mode)
            elif image.format == "PNG" and image.mode == "I":
                image = image.convert("I;16" if sys.byteorder == "little" else "I;16B")
            return np.asarray(image)
        except MemoryError:
            raise InputError(f"{path}: not enough memory to decode a {w}x{h} image") from None


class _Said:
    """What a library logs while it decodes (tifffile warns through :mod:`logging` about a damaged
    file, which Python prints on stderr when nothing else handles it): kept, not printed."""

    def __init__(self, name):
        import logging

        self.logger, self.messages = logging.getLogger(name), []
        self.handler = logging.Handler()
        self.handler.emit = lambda record: self.messages.append(record.getMessage())

    def __enter__(self):
        self.propagate, self.logger.propagate = self.logger.propagate, False
        self.logger.addHandler(self.handler)
        return self.messages

    def __exit__(self, *exc):
        self.logger.removeHandler(self.handler)
        self.logger.propagate = self.propagate
        return False


def _tiff(data, path, *, max_pixels):
    import tifffile

    with _Said("tifffile") as said, tifffile.TiffFile(io.BytesIO(data)) as tif:
        page = tif.pages[0]
        h, w = page.shape[:2] if page.ndim >= 2 else (1, page.size)
        _too_large(path, w, h, max_pixels)
        try:
            img = page.asarray()
        except MemoryError:
            raise InputError(f"{path}: not enough memory to decode a {w}x{h} image") from None
        if page.photometric == tifffile.PHOTOMETRIC.PALETTE and page.colormap is not None:
            img = np.moveaxis(page.colormap[:, img], 0, -1)  # the palette's colours, as for other formats
    if said and img.size == 0:  # tifffile skipped what it could not read, and nothing was left
        raise InputError(f"{path}: damaged TIFF: the image data cannot be decoded ({said[0].splitlines()[0]})")
    if img.ndim == 3 and img.shape[0] in (3, 4) and img.shape[-1] not in (1, 2, 3, 4):  # planar: channels first
        img = np.moveaxis(img, 0, -1)
    return img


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
    check_choice("foreground", foreground)
    path = Path(path)
    return mask_from_pixels(_read_pixels(path, max_pixels=max_pixels), foreground=foreground, name=path)


def read_picture(path, *, foreground="auto", max_pixels=MAX_PIXELS, warn=True):
    """Read an image file as a picture: (H, W, 4) uint8 RGBA, its alpha the foreground mask (255 inside).

    The colours are the image's own (gray repeated into RGB; 16-bit and floating-point values scaled
    to 0..255); the mask is :func:`read_mask`'s, so that the picture's alpha and the morph's outline
    agree (``warn``: :class:`NotBinaryWarning` as :func:`read_mask` gives it). For textured morphs
    (:mod:`pipeline.texture`).

    Examples
    --------
    >>> from pipeline.options import DEFAULT_PAIR
    >>> p = read_picture(DEFAULT_PAIR[0])
    >>> p.shape, p.dtype.name, sorted(set(p[..., 3].ravel().tolist()))
    ((1024, 1024, 4), 'uint8', [0, 255])
    """
    check_choice("foreground", foreground)
    path = Path(path)
    img = _read_pixels(path, max_pixels=max_pixels)
    mask = mask_from_pixels(img, foreground=foreground, name=path, warn=warn)
    colour, _ = _colours_and_alpha(img if img.dtype != bool else img.astype(np.uint8))
    c = colour
    if colour.dtype != np.uint8:  # (uint8 as it is: the scaling below took 80 ms a 1024 x 1024 picture)
        c = colour.astype(np.float64)
        if colour.dtype.kind == "f":
            c = c * 255.0  # _read_pixels mapped floats onto [0, 1]
        elif colour.dtype.itemsize > 1:
            c = c / np.iinfo(colour.dtype).max * 255.0
        c = np.clip(np.round(c), 0, 255).astype(np.uint8)
    rgb = np.repeat(c, 3, axis=-1) if c.shape[-1] == 1 else c[..., :3]
    return np.concatenate([rgb, (mask * np.uint8(255))[..., None]], axis=-1)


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
