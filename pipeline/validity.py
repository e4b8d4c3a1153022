"""Whether a frame of several rings is a valid set of polygons, and which rings are at fault (shapely, GEOS).

A frame is ``points (M, 2)`` with ``offsets (R + 1,)`` (ring i is ``points[offsets[i]:offsets[i + 1]]``)
and ``parent (R,)`` (-1 for a part, else the part a hole belongs to), as in :mod:`pipeline.rings`.
It is valid when its MultiPolygon is valid for GEOS: each ring simple, no two rings touching, each
hole strictly inside its part, the parts disjoint. Rings of zero area (a ring not yet born, or
vanished) are left out.
"""

import numpy as np

__all__ = ["part_rings", "frame_multipolygon", "is_valid_frame", "valid_frames", "ring_areas", "faults"]


def _rings(points, offsets):
    return [points[a:b] for a, b in zip(offsets[:-1], offsets[1:])]


def _live(points, offsets):
    """Whether each ring of the frame has an area (a ring not born yet, or vanished, has none)."""
    return (ring_areas(np.asarray(points, dtype=np.float64)[None], offsets)[0] != 0).tolist()


def part_rings(parent, live=None):
    """For each part, its ring and then its holes' rings: list of lists of ring indices; with ``live``
    (R,) bool, only the live parts and their live holes.

    Examples
    --------
    >>> part_rings(np.array([-1, -1, 0, 1, 0]))
    [[0, 2, 4], [1, 3]]
    """
    parent = np.asarray(parent)
    live = np.ones(len(parent), bool) if live is None else np.asarray(live, bool)
    return [[int(p)] + [int(h) for h in np.flatnonzero((parent == p) & live)] for p in np.flatnonzero((parent < 0) & live)]


def frame_multipolygon(points, offsets, parent):
    """The frame as a shapely MultiPolygon (rings of zero area left out)."""
    import shapely

    rings = _rings(points, offsets)
    return shapely.MultiPolygon([shapely.Polygon(rings[p], [rings[h] for h in holes])
                                 for p, *holes in part_rings(parent, _live(points, offsets))])


def ring_areas(frames, offsets):
    """The signed area of every ring of every frame: (T, R) for frames (T, M, 2)."""
    x, y = frames[..., 0], frames[..., 1]
    cross = np.empty(frames.shape[:-1])
    np.multiply(x[..., :-1], y[..., 1:], out=cross[..., :-1])  # each vertex with the next (slices: no gather)
    cross[..., :-1] -= x[..., 1:] * y[..., :-1]
    last, first = offsets[1:] - 1, offsets[:-1]  # each ring's last vertex is followed by its first
    cross[..., last] = x[..., last] * y[..., first] - x[..., first] * y[..., last]
    return 0.5 * np.add.reduceat(cross, first, axis=-1)


def valid_frames(frames, offsets, parent):
    """Whether each frame (T, M, 2) is a valid set of polygons (see the module's description): (T,) bool.

    The same verdict as :func:`is_valid_frame` frame by frame. The frames are taken in groups with the
    same rings of area (all of them, mostly: a ring is born or vanishes in a few frames); each
    group's MultiPolygons are made at once from one array of coordinates (``shapely.from_ragged_array``)
    and checked by one call of ``shapely.is_valid`` (twenty times faster than frame by frame).

    Examples
    --------
    >>> sq = np.array([[0., 0.], [4., 0.], [4., 4.], [0., 4.]])
    >>> hole = (sq * 0.25 + 1.5)[::-1]
    >>> frames = np.stack([np.concatenate([sq, hole]), np.concatenate([sq, hole + 2.0])])
    >>> valid_frames(frames, np.array([0, 4, 8]), np.array([-1, 0])).tolist()
    [True, False]
    """
    import shapely

    frames = np.asarray(frames, dtype=np.float64)
    parent = np.asarray(parent)
    alive = ring_areas(frames, offsets) != 0  # (T, R)
    holes = parent >= 0
    ok = ~np.any(alive[:, holes] & ~alive[:, np.maximum(parent, 0)][:, holes], axis=1)  # no hole without its part
    patterns, group = np.unique(alive, axis=0, return_inverse=True)
    group = group.ravel()
    for k, live in enumerate(patterns):
        at = np.flatnonzero(group == k)
        shapes = _multipolygons(frames, at, offsets, parent, live)
        if shapes is not None:
            ok[at] &= shapely.is_valid(shapes)
    return ok


def _multipolygons(frames, at, offsets, parent, live):
    """The MultiPolygons of frames ``at``, whose rings of area are those ``live`` (R,) says (the others
    left out), or None when no part is live; each ring closed by its first vertex (GeoArrow's layout)."""
    import shapely

    polygons = part_rings(parent, live)
    if not polygons:
        return None
    order = [r for rings in polygons for r in rings]  # each part, then its holes
    vertex = np.concatenate([np.r_[offsets[r] : offsets[r + 1], offsets[r]] for r in order])
    run = at[-1] - at[0] + 1 == len(at)  # frames in a row (mostly all of them): a slice, not a copy
    coords = (frames[at[0] : at[-1] + 1] if run else frames[at]).take(vertex, axis=1).reshape(-1, 2)
    count = len(at)
    ring_end = np.cumsum(np.tile(np.diff(offsets)[order] + 1, count))
    polygon_end = np.cumsum(np.tile([len(rings) for rings in polygons], count))
    return shapely.from_ragged_array(shapely.GeometryType.MULTIPOLYGON, coords,
                                     (np.r_[0, ring_end], np.r_[0, polygon_end], np.arange(count + 1) * len(polygons)))


def is_valid_frame(points, offsets, parent):
    """Whether the frame is a valid set of polygons (see the module's description).

    Examples
    --------
    A square with a hole, then the same with the hole moved across its edge:

    >>> sq = np.array([[0., 0.], [4., 0.], [4., 4.], [0., 4.]])
    >>> hole = (sq * 0.25 + 1.5)[::-1]
    >>> is_valid_frame(np.concatenate([sq, hole]), np.array([0, 4, 8]), np.array([-1, 0]))
    True
    >>> is_valid_frame(np.concatenate([sq, hole + 2.0]), np.array([0, 4, 8]), np.array([-1, 0]))
    False
    """
    import shapely

    live = _live(points, offsets)
    if any(live[h] and not live[p] for h, p in enumerate(parent) if p >= 0):
        return False
    return bool(shapely.is_valid(frame_multipolygon(points, offsets, parent)))


def _containing(lines, fills, a, b, *, exact):
    """The pairs (i, j), in order, of rings whose fill i contains fill j, among the pairs (a, b) of rings
    whose boxes overlap (a < b; either may contain the other).

    Where two rings are simple and apart (``exact`` False), one contains the other exactly when a
    vertex of the other is inside it: one point-in-polygon test instead of GEOS's test of polygon
    in polygon (a hundred times faster on maps of 20,000 vertices); the others, few, are tested whole."""
    import shapely

    i, j, exact = np.concatenate([a, b]), np.concatenate([b, a]), np.concatenate([exact, exact])
    box = shapely.bounds(lines)
    lo, hi = box[:, :2], box[:, 2:]
    boxed = np.all((lo[i] <= lo[j]) & (hi[i] >= hi[j]), axis=1)  # only a box can hold a box
    i, j, exact = i[boxed], j[boxed], exact[boxed]
    inside = np.zeros(len(i), dtype=bool)
    if exact.any():
        inside[exact] = shapely.contains(fills[i[exact]], fills[j[exact]])
    if (~exact).any():
        first = shapely.get_coordinates(shapely.get_point(lines[j[~exact]], 0))
        inside[~exact] = shapely.contains_xy(fills[i[~exact]], first[:, 0], first[:, 1])
    order = np.lexsort((j[inside], i[inside]))
    return i[inside][order], j[inside][order]


def faults(points, offsets, parent, *, known_invalid=False):
    """The rings at fault in an invalid frame: pairs (i, j) of rings that meet or nest wrongly, (i, -1) for
    a ring that crosses itself; empty for a valid frame (``known_invalid``: the caller checked already)."""
    import shapely

    if not known_invalid and is_valid_frame(points, offsets, parent):
        return []
    parent = np.asarray(parent)
    live = np.flatnonzero(_live(points, offsets))
    lines = shapely.linearrings(points[np.concatenate([np.arange(offsets[i], offsets[i + 1]) for i in live])],
                                indices=np.repeat(np.arange(len(live)), np.diff(offsets)[live]))
    simple = shapely.is_simple(lines)
    found = [(int(live[k]), -1) for k in np.flatnonzero(~simple)]
    shapely.prepare(lines)
    a, b = shapely.STRtree(lines).query(lines)  # pairs whose boxes overlap, then the exact test on those
    near = a < b
    a, b = a[near], b[near]
    meet = shapely.intersects(lines[a], lines[b])
    found += [(int(live[i]), int(live[j])) for i, j in zip(a[meet], b[meet])]
    fills = shapely.polygons(lines)
    a, b = _containing(lines, fills, a, b, exact=meet | ~simple[a] | ~simple[b])  # a contains b
    index = {int(r): k for k, r in enumerate(live)}
    for i, j in zip(a, b):
        ri, rj = int(live[i]), int(live[j])
        if ri == rj or any((ri, rj) == f or (rj, ri) == f for f in found):
            continue
        if parent[rj] == ri:
            continue  # a hole inside its own part
        inside_hole = any(index.get(int(h)) is not None and shapely.contains(fills[index[int(h)]], fills[j])
                          for h in np.flatnonzero(parent == ri))
        if parent[ri] < 0 and parent[rj] < 0 and inside_hole:
            continue  # an island in a lake
        found.append((ri, rj))
    for h in np.flatnonzero(parent >= 0):
        p = int(parent[h])
        if h in index and (p not in index or not any(int(live[j]) == h for i, j in zip(a, b) if int(live[i]) == p)):
            found.append((int(h), p))  # a hole that is not inside its part
    return sorted(set(found)) or [(int(i), -1) for i in live]
