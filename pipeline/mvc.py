"""Mean value coordinates of points with respect to a polygon, or a polygon with holes (numpy).

Floater 2003 for star-shaped polygons; Hormann and Floater 2006, "Mean value coordinates for
arbitrary planar polygons": well defined everywhere off the polygon, for any simple polygon and for
polygons with holes (the holes turning the other way), they sum to one, reproduce affine maps
exactly (``lambda(x) @ A(P) = A(x)``) and interpolate the vertices. :mod:`pipeline.texture` maps
the pictures of textured morphs by them.

Polygons follow the package's convention (``(n, 2)`` float64, closed, last vertex not repeated);
``rings`` are the ring offsets of a polygon of several rings (``[0, n]`` for one ring).
"""

import numpy as np

__all__ = ["mean_value_coordinates", "ring_steps", "CHUNK"]

#: Points whose coordinates are computed at once (their arrays stay in the cache).
CHUNK = 2048


def ring_steps(n, rings):
    """The next and previous vertex of each vertex within its ring."""
    rings = np.array([0, n]) if rings is None else np.asarray(rings, np.int64)
    idx = np.arange(n)
    start = np.repeat(rings[:-1], np.diff(rings))
    size = np.repeat(np.diff(rings), np.diff(rings))
    return start + (idx - start + 1) % size, start + (idx - start - 1) % size


def mean_value_coordinates(points, polygon, *, rings=None, dtype=np.float64):
    """The mean value coordinates of ``points`` (P, 2) with respect to ``polygon`` (n, 2): (P, n), rows summing to 1.

    The weight of vertex i at x is ``(tan(a_{i-1} / 2) + tan(a_i / 2)) / |v_i - x|``, a_i the signed
    angle at x from v_i to the next vertex of its ring (Hormann and Floater 2006: well defined
    everywhere off the polygon, for any simple polygon and for polygons with holes, the holes turning
    the other way). ``tan(a / 2)`` is ``(d_i x d_{i+1}) / (|d_i| |d_{i+1}| + d_i . d_{i+1})``, with no
    trigonometry and no cancellation far from the polygon. A point on a vertex gets that vertex's
    weight 1; a point on an edge, the edge's linear weights. ``rings``: the ring offsets (one ring
    when None). ``dtype``: float32 computes twice as fast, about 1e-6 of the polygon's size off
    (the maps of :class:`TransitionMaps` use it).

    Examples
    --------
    The centre of a square weighs its four corners alike, and a point an affine map moves is moved by
    the same map of the coordinates (linear precision):

    >>> sq = np.array([[0., 0.], [2., 0.], [2., 2.], [0., 2.]])
    >>> mean_value_coordinates(np.array([[1., 1.]]), sq).round(3).tolist()
    [[0.25, 0.25, 0.25, 0.25]]
    >>> lam = mean_value_coordinates(np.array([[0.3, 1.7]]), sq)
    >>> a = np.array([[1., 0.5], [-0.2, 2.]])
    >>> bool(np.allclose(lam @ (sq @ a.T), np.array([[0.3, 1.7]]) @ a.T))
    True
    """
    points = np.asarray(points, dtype=np.float64)
    polygon = np.asarray(polygon, dtype=np.float64)
    rings = np.array([0, len(polygon)]) if rings is None else np.asarray(rings, np.int64)
    centre = polygon.mean(axis=0) if len(polygon) else np.zeros(2)
    poly = (polygon - centre).astype(dtype)  # centred, so that single precision keeps its digits
    out = np.empty((len(points), len(polygon)), dtype)
    for i in range(0, len(points), CHUNK):
        p = (points[i : i + CHUNK] - centre).astype(dtype)
        for a, b in zip(rings[:-1], rings[1:]):  # slices, not gathers: each ring with its first vertex again
            ext = np.r_[a:b, a]
            dx, dy = poly[ext, 0] - p[:, :1], poly[ext, 1] - p[:, 1:]
            r = np.sqrt(dx * dx + dy * dy)
            cross = dx[:, :-1] * dy[:, 1:]
            cross -= dy[:, :-1] * dx[:, 1:]
            den = dx[:, :-1] * dx[:, 1:]
            den += dy[:, :-1] * dy[:, 1:]
            den += r[:, :-1] * r[:, 1:]
            with np.errstate(divide="ignore", invalid="ignore"):
                cross /= den  # tan(a_i / 2)
                w = out[i : i + CHUNK, a:b]
                np.add(cross[:, 1:], cross[:, :-1], out=w[:, 1:])
                np.add(cross[:, 0], cross[:, -1], out=w[:, 0])
                w /= r[:, :-1]
        with np.errstate(divide="ignore", invalid="ignore"):
            out[i : i + CHUNK] /= out[i : i + CHUNK].sum(axis=1, keepdims=True)
    bad = ~np.isfinite(out).all(axis=1)
    if bad.any():  # on the boundary (or numerically so): the boundary's own linear weights
        out[bad] = _on_boundary(points[bad], polygon, ring_steps(len(polygon), rings)[0])
    return out


def _on_boundary(points, polygon, nxt):
    """Linear weights along the nearest edge (points on, or within rounding of, the polygon)."""
    a, b = polygon, polygon[nxt]
    ab = b - a
    t = np.clip((((points[:, None, :] - a) * ab).sum(-1)) / np.maximum((ab * ab).sum(-1), 1e-300), 0.0, 1.0)
    near = points[:, None, :] - (a + t[..., None] * ab)
    k = np.argmin((near * near).sum(-1), axis=1)
    lam = np.zeros((len(points), len(polygon)))
    rows = np.arange(len(points))
    tk = t[rows, k]
    lam[rows, k] += 1.0 - tk
    lam[rows, nxt[k]] += tk
    return lam


