"""Exact area coverage of a filled polygon on a pixel grid, by the nonzero rule (numpy and OpenCV).

Contour convention: ``xy : ndarray of shape (N, 2), float64``, a closed polygon (last vertex not
repeated) in the pixel coordinates of the picture: the centre of pixel (r, c) at (c, r), so that
pixel (r, c) spans ``c - 0.5 .. c + 0.5`` in x and ``r - 0.5 .. r + 0.5`` in y.

The signed-area accumulation of font rasterisers (and of Agg's cells): every edge is cut where it
crosses a row or a column of pixels, so that each piece lies in one pixel (r, c); a piece that goes
down by ``d`` adds ``d`` times the part of its pixel to its right to that pixel, and ``d`` to every
pixel further right in its row. The pixel's value, the sum along its row, is then the integral of
the winding number over it: its area inside the shape where the winding is 0 or 1, the nonzero
rule (clamped to 1) where a frame overlaps itself. The sum along each row is one pass of
``cv2.integral`` over a buffer that holds each row's contributions minus the row's above, so that
the integral's running sums stay small (float32 is then exact to about 1e-6 of a pixel). Unlike
Agg, nothing is rounded to 1/256 of a pixel: the only rounding is the final one to 8 bits.

Examples
--------
A square from x = 2 to 7.5 (pixel edges at half-integers): the pixels it covers whole are 255, the
column it covers half is 128.

>>> img = fill_coverage(np.array([[1.5, 1.5], [7., 1.5], [7., 6.5], [1.5, 6.5]]), 10, 10)
>>> img[4, 1:9].tolist()
[0, 255, 255, 255, 255, 255, 128, 0]
"""

import cv2
import numpy as np

__all__ = ["fill_coverage"]


def _next(a):
    return np.concatenate([a[1:], a[:1]])


def _refine(a, b):
    """The closed chain (a, b) with a point inserted, in order, wherever a segment crosses a line a = integer.

    A segment that starts or ends on such a line gets a point there too, where it already has one:
    a piece of length 0, which adds nothing.
    """
    a1, b1 = _next(a), _next(b)
    fa = np.floor(a)
    count = np.abs(np.floor(a1) - fa).astype(np.int64)  # the lines between floor(a) and floor(a1)
    total = int(count.sum())
    if total == 0:
        return a, b
    pos = np.cumsum(count + 1) - (count + 1)  # where each vertex goes
    out_a, out_b = np.empty(len(a) + total), np.empty(len(a) + total)
    out_a[pos], out_b[pos] = a, b
    k = np.flatnonzero(count)
    ck = count[k]
    seg = np.repeat(k, ck)
    j = np.arange(total) - np.repeat(np.cumsum(ck) - ck, ck)  # the crossing's rank within its segment
    a0, da = a[seg], a1[seg] - a[seg]
    m = np.where(da > 0, fa[seg] + 1 + j, fa[seg] - j)
    where = pos[seg] + 1 + j
    out_a[where] = m
    out_b[where] = b[seg] + (m - a0) / da * (b1[seg] - b[seg])
    return out_a, out_b


def _clip(a, b, lo, hi):
    """The closed chain (a, b) with a clamped to [lo, hi] exactly: points inserted where it crosses lo or hi."""
    a1, b1 = _next(a), _next(b)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_lo = np.where((a - lo) * (a1 - lo) < 0, (lo - a) / (a1 - a), np.inf)
        t_hi = np.where((a - hi) * (a1 - hi) < 0, (hi - a) / (a1 - a), np.inf)
    count = np.isfinite(t_lo).astype(np.int64) + np.isfinite(t_hi)
    pos = np.cumsum(count + 1) - (count + 1)
    out_a, out_b = np.empty(len(a) + count.sum()), np.empty(len(a) + count.sum())
    out_a[pos], out_b[pos] = a, b
    for rank, t in ((1, np.minimum(t_lo, t_hi)), (2, np.maximum(t_lo, t_hi))):
        k = np.flatnonzero(count >= rank)
        out_a[pos[k] + rank] = np.where(t[k] == t_lo[k], lo, hi)
        out_b[pos[k] + rank] = b[k] + t[k] * (b1[k] - b[k])
    return np.clip(out_a, lo, hi), out_b


def fill_coverage(xy, width, height, *, rings=None):
    """The coverage image (height, width) uint8 of the filled polygon ``xy``: 255 times each pixel's area inside it.

    Parameters
    ----------
    xy : ndarray of shape (N, 2), float64
        A closed polygon in the picture's pixel coordinates (see the module's description); any
        part of it outside the picture is clipped.
    width, height : int
    rings : ndarray of shape (R + 1,), int, optional, keyword-only
        Several closed rings in ``xy``: ring i is ``xy[rings[i]:rings[i + 1]]``. Their windings add
        up, so holes that run the other way stay empty (the nonzero rule, on the winding's magnitude).

    Returns
    -------
    ndarray of shape (height, width), uint8

    Examples
    --------
    A 6 x 6 square with a 2 x 2 hole that runs the other way:

    >>> sq = np.array([[0., 0.], [6., 0.], [6., 6.], [0., 6.]]) - 0.5
    >>> hole = (np.array([[2., 2.], [2., 4.], [4., 4.], [4., 2.]]) - 0.5)
    >>> img = fill_coverage(np.concatenate([sq, hole]), 8, 8, rings=np.array([0, 4, 8]))
    >>> img[3, :7].tolist()
    [255, 255, 0, 0, 255, 255, 0]
    """
    out = np.zeros((height, width), np.uint8)
    bounds = [(0, len(xy))] if rings is None else list(zip(rings[:-1], rings[1:]))
    pieces = [_pieces(xy[a:b], width, height) for a, b in bounds if b > a]
    d, um, vm = (np.concatenate([p[k] for p in pieces]) for k in range(3))
    if not len(d):
        return out
    r, c = vm.astype(np.int64), um.astype(np.int64)  # both are at least 0
    right = d * (um - c)  # what the piece adds to the pixels right of its own; its own gets the rest
    r0, c0 = int(r.min()), int(c.min())
    rows, cols = int(r.max()) - r0 + 1, int(c.max()) - c0 + 2
    w = cols + 1
    i = (r - r0) * w + (c - c0)
    # each row's contributions, minus those of the row above: (left, right) at (r, c), (r, c + 1), and
    # their negatives at (r + 1, c), (r + 1, c + 1), in the buffer's type for add.at's fast path
    values = np.empty((4, len(d)), np.float32)
    values[0], values[1] = d - right, right
    np.negative(values[:2], out=values[2:])
    buffer = np.zeros((rows + 1) * w, np.float32)
    np.add.at(buffer, (i + np.array([[0], [1], [w], [w + 1]])).ravel(), values.ravel())
    sums = cv2.integral(buffer.reshape(rows + 1, w), sdepth=cv2.CV_32F)  # [y, x]: row y - 1 summed up to column x - 1
    shown = min(cols, width - c0)
    cv2.convertScaleAbs(sums[1 : rows + 1, 1 : shown + 1], dst=out[r0 : r0 + rows, c0 : c0 + shown], alpha=255.0)
    return out


def _pieces(xy, width, height):
    """The pieces of a closed ring cut at every pixel edge: their drop d, and their midpoints (u, v)."""
    u, v = xy[:, 0] + 0.5, xy[:, 1] + 0.5  # pixel (r, c) spans [c, c + 1) x [r, r + 1) here
    if u.min() < 0 or u.max() > width:
        u, v = _clip(u, v, 0, width)
    if v.min() < 0 or v.max() > height:
        v, u = _clip(v, u, 0, height)
    v, u = _refine(v, u)  # cut at every row,
    u, v = _refine(u, v)  # then at every column: each piece lies in one pixel
    un, vn = _next(u), _next(v)
    d = vn - v
    keep = d != 0
    return d[keep], 0.5 * (u + un)[keep], 0.5 * (v + vn)[keep]
