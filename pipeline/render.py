"""Rasterising contours into anti-aliased coverage images, side by side and as contact sheets.

Contour convention: ``points : ndarray of shape (N, 2), float64`` in the pixel coordinates of
the source image: x = column, y = row (downwards), the centre of pixel (r, c) at (c, r), as
OpenCV draws them. A :class:`Canvas` maps these coordinates to the output image.

Images here are *coverage*: uint8, 0 = background, 255 = foreground, anti-aliased values in
between; :func:`pipeline.io.palette` turns them into colours.
"""

from dataclasses import dataclass

import numpy as np

from .errors import InputError

__all__ = ["Canvas", "fit_canvas", "rasterize", "panels", "contact_sheet", "parse_color", "parse_size"]

#: Fractional bits of the vertex coordinates given to OpenCV (1/16 pixel).
SHIFT = 4
#: Anti-aliasing: shapes are filled at this many times the resolution and area-averaged down.
#: (OpenCV's own LINE_AA fill grows shapes by about half a pixel, which costs 2 to 4% IoU on
#: thin MPEG-7 shapes; 4x4 supersampling is exact to a quarter pixel and gives 17 grey levels.)
#: A power of two.
SUPERSAMPLE = 4

_NAMED = {
    "white": (255, 255, 255), "black": (0, 0, 0), "red": (220, 30, 30), "green": (30, 160, 60),
    "blue": (30, 80, 220), "yellow": (240, 200, 20), "orange": (245, 130, 20), "gray": (128, 128, 128),
    "grey": (128, 128, 128),
}


def parse_color(text):
    """A colour from a name (white, black, red, ...), ``#rrggbb`` or ``r,g,b``.

    Examples
    --------
    >>> parse_color("#ff8000"), parse_color("10,20,30"), parse_color("white")
    ((255, 128, 0), (10, 20, 30), (255, 255, 255))
    """
    s = str(text).strip().lower()
    if s in _NAMED:
        return _NAMED[s]
    try:
        if s.startswith("#") and len(s) == 7:
            return tuple(int(s[i : i + 2], 16) for i in (1, 3, 5))
        parts = tuple(int(v) for v in s.split(","))
        if len(parts) == 3 and all(0 <= v <= 255 for v in parts):
            return parts
    except ValueError:
        pass
    names = ", ".join(sorted(_NAMED))
    raise InputError(f"{text!r} is not a colour: use a name ({names}), #rrggbb or r,g,b")


def parse_size(text):
    """``'WxH'`` as a pair of positive integers (width, height).

    Examples
    --------
    >>> parse_size("640x480")
    (640, 480)
    """
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise InputError(f"{text!r} is not a size, use WIDTHxHEIGHT such as 640x480") from None
    if not (8 <= w <= 16384 and 8 <= h <= 16384):
        raise InputError(f"size {text!r} is out of range: width and height must be 8 to 16384 pixels")
    return w, h


@dataclass(frozen=True)
class Canvas:
    """An output image of ``width`` x ``height`` pixels showing ``scale * (p - origin)``."""

    width: int
    height: int
    scale: float = 1.0
    origin: tuple = (0.0, 0.0)

    def to_pixels(self, points):
        """Points (..., 2) in contour coordinates to output pixel coordinates."""
        return (np.asarray(points, dtype=np.float64) - np.asarray(self.origin)) * self.scale

    def resized(self, size):
        """The same view scaled to fit ``size`` = (width, height), centred."""
        w, h = size
        k = min(w / self.width, h / self.height)
        ox = self.origin[0] - (w / k - self.width) / 2 / self.scale
        oy = self.origin[1] - (h / k - self.height) / 2 / self.scale
        return Canvas(int(w), int(h), self.scale * k, (ox, oy))


def fit_canvas(lower, upper, *, margin=0.05):
    """A canvas at scale 1 showing the box ``lower``-``upper`` (x, y) with a relative margin."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    pad = margin * max(upper - lower) + 2
    lo = np.floor(lower - pad)
    hi = np.ceil(upper + pad)
    w, h = (hi - lo).astype(int)
    return Canvas(int(w), int(h), 1.0, (float(lo[0]), float(lo[1])))


def rasterize(points, canvas, *, outline=False, thickness=1, closed=True):
    """Anti-aliased coverage image of a closed polygon.

    Parameters
    ----------
    points : ndarray of shape (N, 2), float64
    canvas : Canvas
    outline : bool, keyword-only
        Draw the outline only (``thickness`` pixels wide) instead of filling.
    closed : bool, keyword-only
        With ``outline``: False draws an open chain (the frames of the ``'intrinsic'`` baseline).

    Returns
    -------
    ndarray of shape (canvas.height, canvas.width), uint8

    Examples
    --------
    >>> img = rasterize(np.array([[2., 2.], [7., 2.], [7., 7.], [2., 7.]]), Canvas(10, 10))
    >>> int(img[4, 4]), int(img[0, 0])
    (255, 0)
    """
    import cv2

    k = SUPERSAMPLE
    big = np.zeros((canvas.height * k, canvas.width * k), dtype=np.uint8)
    # pixel centres of the fine grid: fine (i + 0.5) / k - 0.5 = coarse i
    pts = np.round(((canvas.to_pixels(points) + 0.5) * k - 0.5) * (1 << SHIFT)).astype(np.int32)
    if outline:
        cv2.polylines(big, [pts], bool(closed), 255, max(1, int(round(thickness * k))), cv2.LINE_8, SHIFT)
    else:
        cv2.fillPoly(big, [pts], 255, cv2.LINE_8, SHIFT)
    for _ in range(k.bit_length() - 1):  # halving twice is 6 times faster than one 4x area resize
        big = cv2.resize(big, (big.shape[1] // 2, big.shape[0] // 2), interpolation=cv2.INTER_AREA)
    return big


def panels(images, *, gap=0):
    """Coverage images of equal height side by side, ``gap`` background pixels apart."""
    if gap and len(images) > 1:
        spacer = np.zeros((images[0].shape[0], gap), dtype=np.uint8)
        images = [x for im in images for x in (im, spacer)][:-1]
    return np.concatenate(images, axis=1)


def contact_sheet(rows, *, gap=4):
    """A grid of coverage images (a list of rows of equal-size images), ``gap`` pixels apart."""
    lines = [panels(r, gap=gap) for r in rows]
    width = max(line.shape[1] for line in lines)
    spacer = np.zeros((gap, width), dtype=np.uint8)
    out = []
    for line in lines:
        if line.shape[1] < width:
            line = np.pad(line, ((0, 0), (0, width - line.shape[1])))
        out += [line, spacer]
    return np.concatenate(out[:-1], axis=0)
