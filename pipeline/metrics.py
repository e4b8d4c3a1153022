"""Quality figures of a morph: self-intersections, closure, area, extent, jumps, end error.

Contour convention: frames are ``ndarray of shape (T, M, 2), float64``, (x, y); a frame is a
closed polygon (last vertex not repeated) except for the open chains of the ``'intrinsic'``
baseline, which have one point more than the contours (``M = N + 1``). Every figure "relative
to the shapes' size" is divided by the diagonal of the bounding box of source and target
together.

Self-intersections are counted with GEOS (:mod:`pipeline.crossings`, the predicate the morph
itself uses): a frame is first tested as a whole with ``is_simple``; only frames that fail get
their crossing pairs counted, with an STRtree over the segments.
"""

import numpy as np

from .crossings import crossings, self_intersecting
from .geometry import align_to, check_times, extent, signed_area

__all__ = ["frame_figures", "report", "report_rings"]


def frame_figures(frames, *, closed=True):
    """Figures of every frame: crossing pairs, closure gap, signed area and extent.

    Parameters
    ----------
    frames : ndarray of shape (T, M, 2), float64
        Closed polygons, or open chains with ``closed=False``.

    Returns
    -------
    dict of ndarray of shape (T,)
        ``self_intersecting`` (not a simple curve, by GEOS), ``crossings`` (pairs of non-adjacent
        edges that intersect), ``closure_gap``
        (distance between the ends of an open chain; 0 for closed frames), ``area`` (signed,
        of the polygon the frame closes to) and ``extent`` (bounding-box diagonal).

    Examples
    --------
    >>> sq = np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]])
    >>> figures = frame_figures(np.stack([sq, 2 * sq]))
    >>> sorted(figures)
    ['area', 'closure_gap', 'crossings', 'extent', 'self_intersecting']
    >>> figures["self_intersecting"].tolist(), figures["area"].tolist(), figures["extent"].round(4).tolist()
    ([False, False], [1.0, 4.0], [1.4142, 2.8284])
    """
    f = np.asarray(frames, dtype=np.float64)
    bad = self_intersecting(f, closed=closed)
    count = np.zeros(len(f), dtype=np.int64)
    for k in np.flatnonzero(bad):
        count[k] = crossings(f[k], closed=closed)
    gap = np.zeros(len(f)) if closed else np.hypot(*(f[:, -1] - f[:, 0]).T)
    body = f if closed else f[:, :-1]
    return {"self_intersecting": bad, "crossings": count, "closure_gap": gap, "area": signed_area(body), "extent": extent(f)}


def report(frames, source, target, *, t=None, closed=True):
    """Quality figures of a morph, each relative to the shapes' size where it is a length.

    Parameters
    ----------
    frames : ndarray of shape (T, M, 2), float64
        The morph, at any level: closed polygons of ``M = N / 2**k`` vertices (every ``2**k``-th
        vertex of the finest frame), or open chains of ``M = N / 2**k + 1`` points.
    source, target : ndarray of shape (N, 2), float64
    t : ndarray of shape (T,), optional, keyword-only
        The frames' times; evenly spaced from 0 to 1 when None.
    closed : bool, keyword-only
        False for the open chains of the ``'intrinsic'`` baseline.

    Returns
    -------
    dict
        ``frames``: T; ``self_intersecting_frames``: how many frames are not simple;
        ``crossings``: crossing pairs of non-adjacent edges, summed over the frames;
        ``closure_gap``: largest distance between the two ends of an open frame (0 when closed);
        ``area_deviation``: largest ``|A(t) - ((1 - t) A_S + t A_T)|`` over ``max(|A_S|, |A_T|)``;
        ``max_jump``: largest move of one vertex between two consecutive frames;
        ``extent_ratio``: largest frame extent over the extent of source and target together;
        ``end_error``: largest distance of the first frame to the source and the last to the target;
        ``travel``: how far a vertex moves on average once each frame's best similarity is
        removed (its path length through frames aligned to the source, in root-mean-square radii
        of the source): 0 for a morph that only moves, turns or scales the shape.

    Examples
    --------
    >>> sq = np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]])
    >>> r = report(np.stack([sq, 2 * sq]), sq, 2 * sq)
    >>> r["self_intersecting_frames"], r["end_error"], round(r["max_jump"], 6)
    (0, 0.0, 0.5)
    """
    f = np.asarray(frames, dtype=np.float64)
    src = np.asarray(source, dtype=np.float64)
    tgt = np.asarray(target, dtype=np.float64)
    m = f.shape[1] - (0 if closed else 1)
    if m < 3 or len(src) % m:
        raise ValueError(f"frames of {f.shape[1]} points are no level of contours of {len(src)} vertices "
                         f"({'closed' if closed else 'open'} frames)")
    step = len(src) // m
    src, tgt = src[::step], tgt[::step]  # the source and target at the frames' level
    t = np.linspace(0, 1, len(f)) if t is None else check_times(t)
    size = float(extent(np.concatenate([src, tgt])))
    per = frame_figures(f, closed=closed)
    body = f if closed else f[:, :m]
    return {
        "frames": int(len(f)),
        "self_intersecting_frames": int(per["self_intersecting"].sum()),
        "crossings": int(per["crossings"].sum()),
        "closure_gap": float(per["closure_gap"].max()) / size,
        "area_deviation": _area_deviation(per["area"], src, tgt, t),
        "max_jump": _jump(f) / size,
        "extent_ratio": float(per["extent"].max() / size),
        "end_error": float(max(np.hypot(*(body[0] - src).T).max(), np.hypot(*(body[-1] - tgt).T).max()) / size),
        "travel": _travel(body, src),
    }


def report_rings(frames, source, target, offsets, parent, *, t=None):
    """Quality figures of a morph of several rings (``--parts all``), as :func:`report` gives them for one.

    Parameters
    ----------
    frames : ndarray of shape (T, M, 2), float64
        Every ring of each frame one after the other: ring i is ``frames[:, offsets[i]:offsets[i + 1]]``.
    source, target : ndarray of shape (M, 2)
        The first and last frames of the morph (a ring not there is a point).
    offsets : ndarray of shape (R + 1,), int
    parent : ndarray of shape (R,), int
        -1 for a part, else the index of the part a hole belongs to.
    t : ndarray of shape (T,), optional, keyword-only

    Returns
    -------
    dict
        The keys of :func:`report`, where ``self_intersecting_frames`` counts frames with a ring that
        crosses itself, ``crossings`` such rings over all frames, ``area_deviation`` is that of the
        area of the whole shape (parts less holes), ``travel`` is None (a ring born or vanishing has no
        path to align), and ``ring_crossing_frames`` counts the frames that are not a valid set of
        polygons although every ring is simple (two rings meet, or a hole leaves its part).

    Examples
    --------
    >>> sq = np.array([[0., 0.], [4., 0.], [4., 4.], [0., 4.]])
    >>> hole = (sq * 0.25 + 1.5)[::-1]
    >>> frames = np.stack([np.concatenate([sq, hole]), np.concatenate([sq, hole + 2.0])])
    >>> r = report_rings(frames, frames[0], frames[-1], np.array([0, 4, 8]), np.array([-1, 0]))
    >>> r["self_intersecting_frames"], r["ring_crossing_frames"], r["end_error"]
    (0, 1, 0.0)
    """
    import shapely

    from .validity import ring_areas, valid_frames

    f = np.asarray(frames, dtype=np.float64)
    t = np.linspace(0, 1, len(f)) if t is None else check_times(t)
    size = float(extent(np.concatenate([source, target])))
    areas = ring_areas(f, offsets)
    total, ends = areas.sum(axis=1), ring_areas(np.stack([source, target]), offsets).sum(axis=1)
    valid = valid_frames(f, offsets, parent)
    crossing = np.zeros(len(f), dtype=np.int64)
    for k in np.flatnonzero(~valid):
        rings = [f[k, a:b] for a, b in zip(offsets[:-1], offsets[1:])]
        crossing[k] = sum(not shapely.LinearRing(r).is_simple for r, a in zip(rings, areas[k]) if a != 0)
    return {
        "frames": int(len(f)),
        "self_intersecting_frames": int((crossing > 0).sum()),
        "crossings": int(crossing.sum()),
        "closure_gap": 0.0,
        "area_deviation": float(np.abs(total - ((1 - t) * ends[0] + t * ends[1])).max() / max(abs(ends).max(), 1e-300)),
        "max_jump": _jump(f) / size,
        "extent_ratio": float(extent(f).max() / size),
        "end_error": float(max(np.hypot(*(f[0] - source).T).max(), np.hypot(*(f[-1] - target).T).max()) / size),
        "travel": None,
        "ring_crossing_frames": int((~valid & (crossing == 0)).sum()),
    }


def _area_deviation(area, src, tgt, t):
    """The largest ``|A(t) - ((1 - t) A_S + t A_T)|`` over ``max(|A_S|, |A_T|)``."""
    a_s, a_t = signed_area(src), signed_area(tgt)
    return float(np.abs(area - ((1 - t) * a_s + t * a_t)).max() / max(abs(a_s), abs(a_t)))


def _jump(f):
    """The largest move of one vertex between two consecutive frames.

    The largest hypot, as the figure has been since the first sweep: :func:`pipeline.geometry.largest_moves`,
    which the morph's pacing uses, roots the largest square (four times faster), and differs from it in
    the last bit (48 of the 270 rows of the data sweep in their 17th digit)."""
    return float(np.hypot(*np.diff(f, axis=0).transpose(2, 0, 1)).max()) if len(f) > 1 else 0.0


def _travel(body, src):
    """The mean path length of a vertex through the frames aligned to the source, in RMS radii of the source."""
    if len(body) < 2:
        return 0.0
    aligned = align_to(body, src)
    return float(np.hypot(*np.diff(aligned, axis=0).transpose(2, 0, 1)).sum(axis=0).mean())
