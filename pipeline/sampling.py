"""Uniform arc-length resampling of closed contours.

Contour convention: ``points : ndarray of shape (N, 2), float64``, (x, y), closed, last vertex
not repeated (see :mod:`pipeline.geometry`).
"""

import numpy as np

from .errors import InputError
from .geometry import check_points

__all__ = ["resample", "arc_fractions", "points_at", "MAX_RESAMPLE"]

#: The most points :func:`resample` makes: 2**24 vertices are 256 MiB of float64 already.
MAX_RESAMPLE = 2**24


def _resample_open(chain, count):
    """``count`` points evenly spaced by arc length on an open chain (M, 2), first point included, last excluded."""
    seg = np.hypot(*np.diff(chain, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] == 0:
        return np.repeat(chain[:1], count, axis=0)
    target = s[-1] * np.arange(count) / count
    return np.stack([np.interp(target, s, chain[:, 0]), np.interp(target, s, chain[:, 1])], axis=-1)


def arc_fractions(points):
    """Arc-length position of every vertex of a closed contour, as a fraction of its perimeter.

    Parameters
    ----------
    points : ndarray of shape (N, 2), float64
        Closed contour, last vertex not repeated.

    Returns
    -------
    fractions : ndarray of shape (N + 1,), float64
        ``0`` at vertex 0, increasing, ``1`` at the end of the closing segment (vertex 0 again).
        All zeros but the last for a contour of zero length.

    Examples
    --------
    >>> arc_fractions(np.array([[0., 0.], [2., 0.], [2., 2.], [0., 2.]])).tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    p = np.asarray(points, dtype=np.float64)
    seg = np.hypot(*(np.roll(p, -1, axis=0) - p).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] == 0:
        return np.r_[np.zeros(len(p)), 1.0]
    return s / s[-1]


def points_at(points, fractions):
    """Points of a closed contour's polyline at arc-length fractions of its perimeter.

    Parameters
    ----------
    points : ndarray of shape (N, 2), float64
        Closed contour, last vertex not repeated.
    fractions : ndarray of shape (...), float64
        Positions along the perimeter from vertex 0, taken modulo 1 (so 1.25 is 0.25).

    Returns
    -------
    ndarray of shape ``fractions.shape + (2,)``, float64
        Each point on the segment that holds its fraction: exactly on the polyline.

    Examples
    --------
    >>> sq = np.array([[0., 0.], [2., 0.], [2., 2.], [0., 2.]])
    >>> points_at(sq, np.array([0.125, 1.5])).tolist()
    [[1.0, 0.0], [2.0, 2.0]]
    """
    p = np.asarray(points, dtype=np.float64)
    s = arc_fractions(p)
    ring = np.concatenate([p, p[:1]])
    f = np.mod(np.asarray(fractions, dtype=np.float64), 1.0)
    return np.stack([np.interp(f, s, ring[:, 0]), np.interp(f, s, ring[:, 1])], axis=-1)


def resample(points, n, *, anchors=None):
    """Resample a closed contour to ``n`` points evenly spaced by arc length.

    Parameters
    ----------
    points : ndarray of shape (N, 2), float64
        Closed contour, last vertex not repeated.
    n : int
        Number of points wanted.
    anchors : sequence of int, optional, keyword-only
        Increasing vertex indices of ``points`` that must be kept. Each arc between two
        consecutive anchors (cyclically) gets ``n // len(anchors)`` points, so the anchors land
        on indices ``0, n/K, 2n/K, ...`` of the result; the first anchor becomes vertex 0.
        ``n`` must then be a multiple of ``len(anchors)``.

    Returns
    -------
    points : ndarray of shape (n, 2), float64
        Starting at ``points[0]`` (or at the first anchor).

    Examples
    --------
    >>> sq = np.array([[0., 0.], [2., 0.], [2., 2.], [0., 2.]])
    >>> resample(sq, 8).tolist()[:3]
    [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]
    """
    p = check_points(points, allow_frames=False)
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 3:
        raise InputError(f"n must be an integer of at least 3, got {n!r}")
    if n > MAX_RESAMPLE:
        raise InputError(f"n={n} points is more than the {MAX_RESAMPLE} that resample makes (that many take "
                         f"{16 * n / 2**30:.0f} GiB)")
    if anchors is None:
        return _resample_open(np.concatenate([p, p[:1]]), int(n))
    idx = np.asarray(anchors)
    k = len(idx) if idx.ndim == 1 else 0
    if idx.ndim != 1 or k < 1 or not np.issubdtype(idx.dtype, np.integer):
        raise InputError(f"anchors must be a sequence of vertex indices, got {anchors!r}")
    if n % k:
        raise InputError(f"n={n} is not a multiple of the number of anchors ({k})")
    if np.any(idx < 0) or np.any(idx >= len(p)) or np.any(np.diff(idx) <= 0):
        raise InputError(f"anchors must be increasing vertex indices in 0..{len(p) - 1}, got {idx.tolist()}")
    ring = np.concatenate([p[idx[0]:], p[: idx[0] + 1]])  # starts and ends at the first anchor
    local = np.concatenate([idx - idx[0], [len(p)]])
    arcs = [_resample_open(ring[local[i]: local[i + 1] + 1], n // k) for i in range(k)]
    return np.concatenate(arcs)
