"""Whether a frame of several rings is a valid set of polygons, and which rings are at fault (shapely, GEOS).

A frame is ``points (M, 2)`` with ``offsets (R + 1,)`` (ring i is ``points[offsets[i]:offsets[i + 1]]``)
and ``parent (R,)`` (-1 for a part, else the part a hole belongs to), as in :mod:`pipeline.rings`.
It is valid when its MultiPolygon is valid for GEOS: each ring simple, no two rings touching, each
hole strictly inside its part, the parts disjoint. Rings of zero area (a ring not yet born, or
vanished) are left out.
"""

import numpy as np

__all__ = ["frame_multipolygon", "is_valid_frame", "faults"]


def _rings(points, offsets):
    return [points[a:b] for a, b in zip(offsets[:-1], offsets[1:])]


def _area(r):
    x, y = r[:, 0], r[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _live(rings):
    return [abs(_area(r)) > 0.0 for r in rings]


def frame_multipolygon(points, offsets, parent):
    """The frame as a shapely MultiPolygon (rings of zero area left out)."""
    import shapely

    rings = _rings(points, offsets)
    live = _live(rings)
    polygons = []
    for p in np.flatnonzero(np.asarray(parent) < 0):
        if live[p]:
            holes = [rings[h] for h in np.flatnonzero(np.asarray(parent) == p) if live[h]]
            polygons.append(shapely.Polygon(rings[p], holes))
    return shapely.MultiPolygon(polygons)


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

    rings = _rings(points, offsets)
    live = _live(rings)
    if any(live[h] and not live[p] for h, p in enumerate(parent) if p >= 0):
        return False
    return bool(shapely.is_valid(frame_multipolygon(points, offsets, parent)))


def faults(points, offsets, parent):
    """The rings at fault in an invalid frame: pairs (i, j) of rings that meet or nest wrongly, (i, -1) for
    a ring that crosses itself; empty for a valid frame."""
    import shapely

    if is_valid_frame(points, offsets, parent):
        return []
    parent = np.asarray(parent)
    rings = _rings(points, offsets)
    live = np.flatnonzero(_live(rings))
    lines = np.array([shapely.LinearRing(rings[i]) for i in live], dtype=object)
    found = [(int(live[k]), -1) for k in np.flatnonzero(~shapely.is_simple(lines))]
    fills = shapely.polygons(lines)
    tree = shapely.STRtree(lines)
    a, b = tree.query(lines, predicate="intersects")
    found += [(int(live[i]), int(live[j])) for i, j in zip(a, b) if i < j]
    a, b = shapely.STRtree(fills).query(fills, predicate="contains")  # a contains b, boundaries apart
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
