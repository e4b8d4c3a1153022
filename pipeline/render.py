"""Rasterising contours into anti-aliased coverage images, side by side and as contact sheets.

Contour convention: ``points : ndarray of shape (N, 2), float64`` in the pixel coordinates of
the source image: x = column, y = row (downwards), the centre of pixel (r, c) at (c, r), as
OpenCV draws them. A :class:`Canvas` maps these coordinates to the output image.

Images here are *coverage*: uint8, 0 = background, 255 = foreground, anti-aliased values in
between; :func:`pipeline.io.palette` turns them into colours.
"""

from dataclasses import dataclass

import numpy as np

from .coverage import fill_coverage
from .options import MAX_SIDE

__all__ = ["Canvas", "fit_canvas", "choose_canvas", "rasterize", "panels", "contact_sheet", "label", "level_labels",
           "LABEL_HEIGHT"]

#: Height in pixels of a label strip under a contact sheet's image (:func:`label`).
LABEL_HEIGHT = 18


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

    @property
    def affine(self):
        """(2, 3): the affine map of :meth:`to_pixels`, ``pixels = affine[:, :2] @ p + affine[:, 2]``.

        >>> Canvas(10, 10, 2.0, (1.0, 3.0)).affine.tolist()
        [[2.0, 0.0, -2.0], [0.0, 2.0, -6.0]]
        """
        s = float(self.scale)
        return np.array([[s, 0.0, -s * self.origin[0]], [0.0, s, -s * self.origin[1]]])

    def view(self):
        """The box (lower, upper) of contour coordinates that the canvas shows, edge to edge."""
        lo = np.asarray(self.origin) - 0.5 / self.scale
        return lo, lo + np.array([self.width, self.height]) / self.scale

    @classmethod
    def fitting(cls, lower, upper, width, height):
        """A ``width`` x ``height`` canvas showing the box ``lower``-``upper`` whole, centred, at one scale.

        The box spans whole pixels: the pixel (r, c) covers ``c - 0.5 .. c + 0.5`` in x, so the box
        ``(-0.5, -0.5)``-``(W - 0.5, H - 0.5)`` on a W x H canvas is the identity.
        """
        lower, upper = np.asarray(lower, float), np.asarray(upper, float)
        span = np.maximum(upper - lower, 1e-9)
        k = float(min(width / span[0], height / span[1]))
        centre = (lower + upper) / 2
        origin = centre - (np.array([width, height]) / 2 - 0.5) / k
        return cls(int(width), int(height), k, (float(origin[0]), float(origin[1])))

    def resized(self, size):
        """The same view fitted into ``size`` = (width, height), centred."""
        return Canvas.fitting(*self.view(), *size)


def fit_canvas(lower, upper, *, margin=0.05):
    """A canvas at scale 1 showing the box ``lower``-``upper`` (x, y) with a relative margin."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    pad = margin * max(upper - lower) + 2
    lo = np.floor(lower - pad)
    hi = np.ceil(upper + pad)
    w, h = (hi - lo).astype(int)
    return Canvas(int(w), int(h), 1.0, (float(lo[0]), float(lo[1])))


def choose_canvas(image_shapes, lower, upper, *, size=None, max_side=MAX_SIDE):
    """The picture: its size from the inputs only, its view zoomed out only where a frame would leave it.

    The size is that of the inputs (the largest width and height when they differ), or ``size``;
    without ``size`` a side beyond ``max_side`` pixels is scaled down to fit. The view shows the
    inputs' own pixels (fitted to the size, centred); when the frames' bounds ``lower``-``upper``
    leave that view, it covers both, with a margin, so that no frame is ever clipped. The same
    inputs thus give the same picture size whatever the method or the number of frames.

    Returns
    -------
    canvas : Canvas
    note : str or None
        Says so when the view was zoomed out or the picture scaled down.

    Examples
    --------
    >>> choose_canvas([(100, 200)], np.array([10.0, 5.0]), np.array([150.0, 90.0]))
    (Canvas(width=200, height=100, scale=1.0, origin=(0.0, 0.0)), None)
    """
    h = max(s[0] for s in image_shapes)
    w = max(s[1] for s in image_shapes)
    lo, hi = np.array([-0.5, -0.5]), np.array([w - 0.5, h - 0.5])
    notes = []
    if size is None and max(w, h) > max_side:
        k = max_side / max(w, h)
        notes.append(f"the {w}x{h} picture is scaled down to fit {max_side} pixels (choose another with --size)")
        w, h = max(8, round(w * k)), max(8, round(h * k))
    w, h = size or (w, h)
    canvas = Canvas.fitting(lo, hi, w, h)
    shown = canvas.view()
    if np.any(lower < shown[0]) or np.any(upper > shown[1]):
        span = np.maximum(upper, hi) - np.minimum(lower, lo)
        pad = 0.02 * span.max() + 1.0
        canvas = Canvas.fitting(np.minimum(lower, lo) - pad, np.maximum(upper, hi) + pad, w, h)
        notes.append("some frames leave the images' frame: the view is zoomed out to show them whole")
    return canvas, ("; ".join(notes) or None)


def rasterize(points, canvas, *, outline=False, thickness=1, closed=True, rings=None):
    """Anti-aliased coverage image of a polygon: each pixel's grey is the area of it inside the shape.

    Fills are exact (:func:`pipeline.coverage.fill_coverage`): each pixel's area inside the shape to
    1e-6 of a pixel, rounded to 8 bits, by the nonzero winding rule (a frame that folds over itself
    is filled where it overlaps, not left with a hole), clipped to the canvas. Outlines are stroked
    by matplotlib's Agg (no figure, no pyplot; loaded when the first outline is drawn), ``thickness``
    pixels wide with round joins and caps, snapping off, to 1/256 of a pixel.

    Parameters
    ----------
    points : ndarray of shape (N, 2), float64
        In the canvas's coordinates (see :class:`Canvas`).
    canvas : Canvas
    outline : bool, keyword-only
        Draw the outline only (``thickness`` pixels wide, round joins) instead of filling.
    thickness : float, keyword-only
    closed : bool, keyword-only
        False: an open chain (the frames of the ``'intrinsic'`` baseline); with ``outline`` it is
        drawn open, so its closing gap shows (a fill closes it).
    rings : ndarray of shape (R + 1,), int, optional, keyword-only
        Several closed rings in ``points`` (ring i is ``points[rings[i]:rings[i + 1]]``, holes running
        the other way, as :mod:`pipeline.rings` makes them): filled together, so holes stay
        empty, or each outlined.

    Returns
    -------
    ndarray of shape (canvas.height, canvas.width), uint8

    Examples
    --------
    A square from x = 2 to 7.5 and y = 2 to 7 (pixel edges at half-integers): the pixels it
    covers whole are 255, the column it covers half is 128.

    >>> img = rasterize(np.array([[1.5, 1.5], [7., 1.5], [7., 6.5], [1.5, 6.5]]), Canvas(10, 10))
    >>> img[4, 1:9].tolist()
    [0, 255, 255, 255, 255, 255, 128, 0]
    """
    xy = canvas.to_pixels(points)
    if not outline:
        return fill_coverage(xy, canvas.width, canvas.height, rings=rings)
    return _stroke(xy, canvas, thickness=thickness, closed=closed, rings=rings)


def _stroke(xy, canvas, *, thickness, closed, rings=None):
    """The outline of ``xy`` (canvas pixels), every ring of it, stroked by Agg: its coverage image."""
    import cv2
    from matplotlib.path import Path
    from matplotlib.transforms import IdentityTransform

    renderer, gc = _agg(canvas.width, canvas.height)
    vertices, kinds = [], []
    for a, b in [(0, len(xy))] if rings is None else zip(rings[:-1], rings[1:]):
        # Agg's device space: x right from the left edge, y up from the bottom edge
        v = np.empty((b - a + 1, 2))
        v[:-1, 0] = xy[a:b, 0] + 0.5
        v[:-1, 1] = canvas.height - 0.5 - xy[a:b, 1]
        v[-1] = v[0]
        codes = np.full(len(v), Path.LINETO, dtype=Path.code_type)
        codes[0] = Path.MOVETO
        if closed:
            codes[-1] = Path.CLOSEPOLY
        else:
            v, codes = v[:-1], codes[:-1]
        vertices.append(v)
        kinds.append(codes)
    gc.set_linewidth(float(thickness))  # points at 72 dpi: pixels
    renderer.draw_path(gc, Path(np.concatenate(vertices), np.concatenate(kinds)), IdentityTransform(), None)
    return cv2.extractChannel(np.asarray(renderer.buffer_rgba()), 3)  # the coverage is the alpha


_AGG = __import__("threading").local()


def _agg(width, height):
    """An Agg renderer of this size for this thread, cleared, and its graphics context."""
    cached = getattr(_AGG, "renderer", None)
    if cached is None or cached[0] != (width, height):
        from matplotlib.backends.backend_agg import RendererAgg

        renderer = RendererAgg(width, height, 72)
        gc = renderer.new_gc()
        gc.set_antialiased(True)
        gc.set_snap(False)
        gc.set_joinstyle("round")
        gc.set_capstyle("round")
        gc.set_foreground((1.0, 1.0, 1.0, 1.0))
        _AGG.renderer = cached = ((width, height), renderer, gc)
    renderer = cached[1]
    renderer.clear()
    return renderer, cached[2]


def panels(images, *, gap=0):
    """Coverage images (or colour images) of equal height side by side, ``gap`` background pixels apart."""
    if len(images) == 1:
        return images[0]
    if gap:
        spacer = np.zeros((images[0].shape[0], gap) + images[0].shape[2:], dtype=np.uint8)
        images = [x for im in images for x in (im, spacer)][:-1]
    return np.concatenate(images, axis=1)


def label(text, width, *, height=LABEL_HEIGHT):
    """A coverage strip ``height`` x ``width`` with ``text`` written in it (left, vertically centred).

    The font is OpenCV's Hershey simplex (it ships with OpenCV: nothing is fetched), as large as
    fits: at most 70% of the height, shrunk until the text fits the width; text that would be
    smaller than 7 pixels is cut at the end instead, with an ellipsis.

    >>> strip = label("mr level 8 t=0.50", 200)
    >>> strip.shape, strip.dtype.name, bool(strip.max() == 255), bool(strip[:, 150:].max() == 0)
    ((18, 200), 'uint8', True, True)
    """
    import cv2

    strip = np.zeros((height, width), dtype=np.uint8)
    font, pad = cv2.FONT_HERSHEY_SIMPLEX, 3
    unit_w, unit_h = cv2.getTextSize(text, font, 1.0, 1)[0]
    scale = min(0.7 * height / unit_h, (width - 2 * pad) / max(unit_w, 1))
    while scale * unit_h < 7 and len(text) > 1:  # too long to be legible whole: cut it
        text = text[: max(1, len(text) * 3 // 4)] + "..."
        unit_w, unit_h = cv2.getTextSize(text, font, 1.0, 1)[0]
        scale = min(0.7 * height / unit_h, (width - 2 * pad) / max(unit_w, 1))
    base = int(round((height + scale * unit_h) / 2))
    cv2.putText(strip, text, (pad, base), font, scale, 255, 1, cv2.LINE_AA)
    return strip


def level_labels(levels, canvas):
    """The labels 'level L' of the panels of ``--levels``, sized to the canvas's bottom margin (fit_canvas leaves 5%)."""
    height = max(10, min(40, int(0.04 * canvas.height)))
    return [label(f"level {lv}", min(canvas.width, 6 * height), height=height) for lv in levels]


def contact_sheet(rows, *, gap=4, labels=None, title=None, colours=None):
    """A grid of coverage images (a list of rows of equal-size images), ``gap`` pixels apart.

    ``labels``: the same rows of strings, each written under its image; ``title``: a line over
    the whole sheet (:func:`label`). ``colours``: the images are RGB (H, W, 3) already, and the
    labels, the gaps and the margins are drawn in this palette (:func:`pipeline.writers.palette`):
    the result is RGB.

    Two 20 x 30 cells: the title (18 rows), a gap (4), the cells (20) over their labels (18);
    two cells and a gap wide.

    >>> cell = np.zeros((20, 30), dtype=np.uint8)
    >>> contact_sheet([[cell, cell]], labels=[["a", "b"]], title="pair").shape
    (60, 64)
    """
    if colours is not None:
        return _coloured_sheet(rows, gap, labels, title, np.asarray(colours, np.uint8))
    if labels is not None:
        rows = [[np.concatenate([im, label(text, im.shape[1])]) for im, text in zip(r, names)]
                for r, names in zip(rows, labels)]
    lines = [panels(r, gap=gap) for r in rows]
    if title is not None:
        lines.insert(0, label(title, max(line.shape[1] for line in lines)))
    width = max(line.shape[1] for line in lines)
    spacer = np.zeros((gap, width), dtype=np.uint8)
    out = []
    for line in lines:
        if line.shape[1] < width:
            line = np.pad(line, ((0, 0), (0, width - line.shape[1])))
        out += [line, spacer]
    return np.concatenate(out[:-1], axis=0)


def _coloured_sheet(rows, gap, labels, title, colours):
    """:func:`contact_sheet` of RGB images: laid out as coverage, then the images pasted into their places."""
    cells = [[np.zeros(im.shape[:2], np.uint8) for im in r] for r in rows]
    sheet = colours[contact_sheet(cells, gap=gap, labels=labels, title=title)]
    top = LABEL_HEIGHT + gap if title is not None else 0
    for r in rows:
        left = 0
        for im in r:
            sheet[top : top + im.shape[0], left : left + im.shape[1]] = im[..., :3]
            left += im.shape[1] + gap
        top += r[0].shape[0] + (LABEL_HEIGHT if labels is not None else 0) + gap
    return sheet
