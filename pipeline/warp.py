"""Reading a picture through a map: where each pixel of a frame takes its colour (numpy, OpenCV).

A map is an array (h, w, 2) float32 of picture coordinates (x, y), one a pixel of the frame, in
the pictures' pixel coordinates (pixel (r, c) centred at (c, r)). :func:`bleed` spreads a picture's
colours beyond its mask, so that a read beside the edge finds the shape's colour; :func:`warp` reads
one point a pixel (OpenCV's bilinear remap); :func:`sample` reads a pixel that spans more than
:data:`FOOTPRINT` pixels of the picture (:func:`footprint`, :func:`wide_pixels`) from the picture's
:func:`pyramid`, as the mean of what it spans (trilinear, as a GPU reads a mipmapped texture).
"""

import numpy as np

from .folds import as_complex, differences

__all__ = ["bleed", "warp", "pyramid", "footprint", "wide_pixels", "sample", "read_at", "pixels_of", "FOOTPRINT", "NARROW"]

#: A pixel whose map through the disk spans more pixels of a picture than this (:func:`footprint`) reads the
#: picture's :func:`pyramid`, where one bilinear read spans as many: a picture squeezed into a frame is shown by the
#: mean of what each pixel covers, not by one of its pixels (which broke a sliver of the spiral's or the spring's
#: picture into pieces; scripts/texture_trial.py). The composed maps are read at one point a pixel: they squeeze less
#: (France to Germany: 2 to 5 px over 1 to 7% of a frame), and reading those pixels so took a frame from 21 to 28-45
#: ms on one thread, where the textured GIF command is at its limit of 4 times the untextured one already.
FOOTPRINT = 2.0
#: The wide pixels of a map read at one point a pixel (:func:`wide_pixels`'s answer where there are none).
NARROW = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.float32))


def bleed(picture):
    """The picture with every pixel outside its mask (alpha 0) given the colour of the nearest pixel
    inside, its alpha kept: a warp that samples just outside a shape's edge then finds the shape's
    colour, not the background's (no fringe)."""
    import cv2

    pic = np.asarray(picture, np.uint8)
    outside = (pic[..., 3] == 0).astype(np.uint8)
    if not outside.any() or outside.all():
        return pic.copy()
    _, labels = cv2.distanceTransformWithLabels(outside, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_PIXEL)
    inside = np.flatnonzero(outside.ravel() == 0)  # labels number the zero pixels (inside) in scan order
    nearest = inside[labels.ravel() - 1]
    out = pic.reshape(-1, 4).copy()
    out[:, :3] = out[nearest, :3]
    return out.reshape(pic.shape)


def warp(picture, mapping):
    """The colours of ``picture`` (H', W', C) uint8 at ``mapping`` (h, w, 2) float32: (h, w, C) uint8, bilinear
    (OpenCV's remap, in steps of 1/32 of a pixel), the edge colours beyond the picture. OpenCV warps four
    channels faster than three (1.5 ms against 2.8 at 1000 x 900 on one core), so pictures are kept RGBA."""
    import cv2

    return cv2.remap(picture, mapping, None, interpolation=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def pyramid(picture):
    """A picture (H, W, C) uint8 and its halvings by OpenCV's pyrDown (a Gaussian of 5 taps, then every other
    pixel: pixel i of level l lies at the picture's ``2**l * i``), down to 8 to 15 pixels on the shorter side.

    Examples
    --------
    >>> [level.shape for level in pyramid(np.zeros((40, 64, 4), np.uint8))]
    [(40, 64, 4), (20, 32, 4), (10, 16, 4)]
    """
    import cv2

    levels = [np.ascontiguousarray(picture)]
    while min(levels[-1].shape[:2]) >= 16:
        levels.append(cv2.pyrDown(levels[-1]))
    return levels


def footprint(mapping, *, diffs=None):
    """How many pixels of a picture each pixel of a map (h, w, 2) float32 spans: the longer column of the map's
    Jacobian (central differences, the edge replicated; ``diffs``, keyword-only:
    :func:`pipeline.folds.differences` if known), (h, w) float32.

    Examples
    --------
    >>> ys, xs = np.mgrid[0:4, 0:5].astype(np.float32)
    >>> float(footprint(np.stack([3 * xs, ys], -1))[1, 2])
    3.0
    """
    import cv2

    dx, dy = (as_complex(d) for d in (differences(mapping) if diffs is None else diffs))
    return cv2.max(np.abs(dx), np.abs(dy)) * np.float32(0.5)


def wide_pixels(mapping, *, drawn=None, diffs=None):
    """The pixels of a map (h, w, 2) float32 that span more than :data:`FOOTPRINT` pixels of its picture
    (:func:`footprint`), and how many they span.

    Parameters
    ----------
    drawn : ndarray of shape (h, w), bool, optional, keyword-only
        Only these pixels count (by default all).
    diffs : (ndarray, ndarray), optional, keyword-only
        The map's :func:`pipeline.folds.differences`, if known.

    Returns
    -------
    (ndarray, ndarray, ndarray)
        Their rows, columns and spans (P,) each (:data:`NARROW` where there are none).

    Examples
    --------
    A map that reads three times as wide: every pixel spans 3, but at the left and right edges, where the
    differences are one-sided (half of that):

    >>> ys, xs = np.mgrid[0:4, 0:6].astype(np.float32)
    >>> rows, cols, spans = wide_pixels(np.stack([3 * xs, ys], -1))
    >>> sorted(set(cols.tolist())), float(spans[0])
    ([1, 2, 3, 4], 3.0)
    """
    span = footprint(mapping, diffs=diffs)
    wide = span > FOOTPRINT if drawn is None else (span > FOOTPRINT) & drawn
    if not wide.any():
        return NARROW
    rows, cols = pixels_of(wide)
    return rows, cols, span[rows, cols]


def pixels_of(mask):
    """The rows and columns of a mask's (h, w) true pixels, in scan order, as ``np.nonzero`` gives them (by
    ``np.flatnonzero``: 0.8 ms at 1000 x 900 against 2.8).

    Examples
    --------
    >>> [k.tolist() for k in pixels_of(np.eye(3, dtype=bool)[::-1])]
    [[0, 1, 2], [2, 1, 0]]
    """
    return np.divmod(np.flatnonzero(mask), np.shape(mask)[1])


def sample(picture, mapping, *, drawn=None, wide=None):
    """The colours of ``picture`` at ``mapping`` (h, w, 2) float32, as :func:`warp`, and where a pixel drawn spans
    more than :data:`FOOTPRINT` pixels of the picture (:func:`footprint`), the mean over its span: level
    ``log2(span / FOOTPRINT)`` of the picture's :func:`pyramid`, linear between the two levels beside it.

    Parameters
    ----------
    picture : ndarray of shape (H', W', C), uint8, or its pyramid (a list of them, :func:`pyramid`)
        A picture alone is only warped.
    mapping : ndarray of shape (h, w, 2), float32
    drawn : ndarray of shape (h, w), bool, optional, keyword-only
        The pixels whose colours matter (by default all).
    wide : tuple, optional, keyword-only
        The map's :func:`wide_pixels`, if known (:func:`pipeline.texture.frame_maps` with ``wide``; :data:`NARROW`:
        read it at one point a pixel).

    Returns
    -------
    ndarray of shape (h, w, C), uint8

    Examples
    --------
    A checkerboard of 1 px squeezed four times shows its mean, not its squares:

    >>> board = np.repeat((np.indices((32, 32)).sum(0) % 2 * 200).astype(np.uint8)[..., None], 4, axis=2)
    >>> ys, xs = np.mgrid[0:8, 0:8].astype(np.float32)
    >>> squeezed = np.stack([4 * xs, 4 * ys], -1)
    >>> int(warp(board, squeezed)[4, 4, 0]), int(sample(pyramid(board), squeezed)[4, 4, 0])
    (0, 100)
    """
    levels = picture if isinstance(picture, list) else [picture]
    out = warp(levels[0], mapping)
    if len(levels) == 1:
        return out
    rows, cols, span = wide_pixels(mapping, drawn=drawn) if wide is None else wide
    if not len(rows):
        return out
    level = np.minimum(np.log2(span * np.float32(1 / FOOTPRINT)), np.float32(len(levels) - 1))  # above 0
    low = np.minimum(level.astype(np.int32), len(levels) - 2)
    high = (level - low)[:, None]  # the weight of level low + 1
    at = mapping[rows, cols]
    mean = np.empty((len(rows), out.shape[2]), np.float32)
    for k in np.unique(low).tolist():  # the pixels between levels k and k + 1, together
        take = np.flatnonzero(low == k)
        near, far = (read_at(levels[j], at[take] * np.float32(0.5**j)).astype(np.float32) for j in (k, k + 1))
        mean[take] = near + (far - near) * high[take]
    out[rows, cols] = np.clip(mean + 0.5, 0, 255).astype(np.uint8)
    return out


def read_at(table, at):
    """``table`` (H, W, C) read bilinearly at pixel coordinates ``at`` (..., 2) float32 by OpenCV's remap, the edge's
    values beyond it: (..., C), the table's type. A map (h, w, 2) of at most 32767 a side is read as it is
    (:func:`warp`); other shapes as points, in rows of 1024 (remap's maps are at most 32767 a side)."""
    at = np.asarray(at, np.float32)
    if at.ndim == 3 and max(at.shape[:2]) <= 32767:
        return warp(table, at).reshape(at.shape[:-1] + (-1,))
    points = at.reshape(-1, 2)
    width = 1024
    m = np.zeros((-(-len(points) // width) * width, 2), np.float32)
    m[: len(points)] = points
    out = warp(table, m.reshape(-1, width, 2)).reshape(len(m), -1)[: len(points)]
    return out.reshape(at.shape[:-1] + (-1,))
