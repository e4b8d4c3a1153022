"""Whether frames cross themselves: the package's one self-crossing predicate, by GEOS (shapely).

Contour convention: frames are ``ndarray of shape (T, M, 2), float64``, (x, y), closed polygons
(last vertex not repeated), or open chains with ``closed=False`` (the ``'intrinsic'`` baseline's
N + 1 points; a chain that ends where it starts, to rounding, is judged as the polygon it closes).

The MR morph's search for coarse vertices, its check at full resolution and the quality figures
of :mod:`pipeline.metrics` all ask :func:`self_intersecting`, so that the figure the reports print
is the figure the morph optimised. shapely is imported here and only here; the morph loads this
module when it first checks a frame, so that the geometry core imports without it.
"""

import numpy as np
import shapely

from .geometry import extent

__all__ = ["self_intersecting", "crossings", "THREADED_VERTICES"]

#: Frames of at least this many vertices in all are tested in two threads (GEOS releases the GIL):
#: 39 frames of 8192 vertices take 18 ms instead of 32 on two cores.
THREADED_VERTICES = 100_000


def _closes(chain):
    """Whether an open chain ends where it starts (to rounding): it is then a closed polygon."""
    return bool(np.hypot(*(chain[-1] - chain[0])) <= 1e-9 * max(float(extent(chain)), 1e-300))


def _is_simple(f, *, closed=True):
    """``shapely.is_simple`` of every frame (T, M, 2): rings, or chains with ``closed=False``."""

    def simple(part):
        if closed:
            return shapely.is_simple(shapely.linearrings(np.concatenate([part, part[:, :1]], axis=1)))
        return shapely.is_simple(shapely.linestrings(part))

    if len(f) < 2 or f.shape[0] * f.shape[1] < THREADED_VERTICES:
        return simple(f)
    from concurrent.futures import ThreadPoolExecutor

    half = len(f) // 2
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="pipeline-geos") as pool:
        second = pool.submit(simple, f[half:])
        return np.concatenate([simple(f[:half]), second.result()])


def self_intersecting(frames, *, closed=True):
    """Which frames are not simple curves.

    Parameters
    ----------
    frames : ndarray of shape (T, M, 2), float64
        Closed polygons, or open chains with ``closed=False``.

    Returns
    -------
    ndarray of shape (T,), bool

    Examples
    --------
    >>> bowtie = np.array([[0., 0.], [1., 1.], [1., 0.], [0., 1.]])
    >>> self_intersecting(np.stack([bowtie, bowtie[[0, 2, 1, 3]]])).tolist()
    [True, False]
    """
    f = np.asarray(frames, dtype=np.float64)
    if closed:
        return ~_is_simple(f)
    out = ~_is_simple(f, closed=False)
    for k in np.flatnonzero(out):
        if _closes(f[k]):
            out[k] = not shapely.is_simple(shapely.LinearRing(f[k, :-1]))
    return out


def _segments(points, closed):
    ends = np.roll(points, -1, axis=0) if closed else points[1:]
    starts = points if closed else points[:-1]
    return shapely.linestrings(np.stack([starts, ends], axis=1))


def crossings(points, *, closed=True):
    """Number of pairs of non-adjacent edges that intersect.

    Parameters
    ----------
    points : ndarray of shape (M, 2), float64
        A closed polygon (``closed=True``) or an open chain.
    closed : bool, keyword-only
        False: an open chain (one that ends where it starts, to rounding, counts as closed).

    Returns
    -------
    int

    Examples
    --------
    >>> bowtie = np.array([[0., 0.], [1., 1.], [1., 0.], [0., 1.]])
    >>> crossings(bowtie), crossings(np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]]))
    (1, 0)
    """
    p = np.asarray(points, dtype=np.float64)
    if not closed and _closes(p):
        p, closed = p[:-1], True
    segs = _segments(p, closed)
    i, j = shapely.STRtree(segs).query(segs, predicate="intersects")
    k = len(segs)
    gap = j - i
    adjacent = (gap == 1) | (closed & (gap == k - 1))
    return int(np.count_nonzero((gap > 0) & ~adjacent))
