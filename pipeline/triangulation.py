"""The inside of a ring as triangles: grid points inside it, a Delaunay triangulation that keeps the ring's edges,
and point location in it (numpy, scipy, OpenCV), for the maps through the disk (:mod:`pipeline.harmonic`).

A ring's Delaunay triangulation together with points inside it keeps every ring edge when no other
vertex lies in an edge's diametral circle (a Gabriel edge, :func:`gabriel`) and the inside points lie
farther from the ring's vertices than its longest edge; the triangles inside are then those with an
inside node or, of three ring vertices, those that turn as the ring does (:func:`delaunay_inside`).

Polygons follow the package's convention (``(n, 2)`` float64, closed, last vertex not repeated, in
the pictures' pixel coordinates, pixel (r, c) centred at (c, r)); ``rings`` are ring offsets.
"""

import numpy as np

from .mvc import ring_steps

__all__ = ["inside_points", "nearest_edges", "turns", "delaunay_inside", "longest_edge", "densified", "lost_edges",
           "gabriel", "halved", "walk", "beyond_hull", "BAND", "SPLITS"]

#: Grid cells beside the outline where a map is extended beyond it.
BAND = 2
#: Times at most that a ring's edges are halved (:func:`gabriel`, and again where the Delaunay still lost one).
SPLITS = 8


def inside_points(shape, origin, step, polygon, rings, *, exact=False):
    """Which grid points (every ``step`` from ``origin``, ``shape`` (ny, nx), in scan order) lie inside the rings
    (even-odd: holes are outside), by OpenCV filling the rings at the grid's resolution, and which lie outside
    within :data:`BAND` cells of the outline: (inside, band), boolean (ny * nx,) each.

    The filling also takes the grid points its edges touch, some just outside the outline; ``exact``
    tests those again exactly (a triangulation of the inside needs it). The key grids of
    :class:`pipeline.texture.TransitionMaps` do not: their extension beside the outline folded more
    from the exact points in scripts/texture_trial.py."""
    import cv2

    mask = np.zeros(shape, np.uint8)
    fixed = np.round((polygon - origin) / step * 16).astype(np.int32)  # 4 fractional bits
    cv2.fillPoly(mask, [fixed[a:b] for a, b in zip(rings[:-1], rings[1:]) if b - a >= 3], 1, shift=4)
    edge = np.zeros(shape, np.uint8)
    cv2.polylines(edge, [fixed[a:b] for a, b in zip(rings[:-1], rings[1:])], True, 1, thickness=1, shift=4)
    near = cv2.dilate(edge | mask, np.ones((2 * BAND + 1, 2 * BAND + 1), np.uint8))
    inside = mask.ravel().astype(bool)
    band = near.ravel().astype(bool) & ~inside
    if not exact:
        return inside, band
    from matplotlib.path import Path

    ny, nx = shape
    points = np.c_[np.tile(np.arange(nx), ny), np.repeat(np.arange(ny), nx)] * step + origin
    edge = cv2.dilate(edge, np.ones((3, 3), np.uint8)).ravel().astype(bool) & inside
    close = np.flatnonzero(edge)
    if len(close):
        odd = np.zeros(len(close), bool)  # even-odd over the rings
        for a, b in zip(rings[:-1], rings[1:]):
            if b - a >= 3:
                odd ^= Path(polygon[a:b]).contains_points(points[close])
        inside[close[~odd]] = False
        band[close[~odd]] = True
    return inside, band


def nearest_edges(points, polygon, nearest, rings=None):
    """For each point, the nearest point of the two edges at its ``nearest`` vertex of ``polygon`` (within that
    vertex's ring; ``rings`` the ring offsets, one ring when None): (edge start a, edge end b, parameter u in
    [0, 1] from a to b, the foot (P, 2))."""
    nxt, prv = ring_steps(len(polygon), rings)
    best = np.full(len(points), np.inf)
    start, end, along, foot = (np.zeros(len(points), np.int64), np.zeros(len(points), np.int64), np.zeros(len(points)),
                               np.zeros_like(points))
    for a, b in ((prv[nearest], nearest), (nearest, nxt[nearest])):
        p, e = polygon[a], polygon[b] - polygon[a]
        u = np.clip(((points - p) * e).sum(1) / np.maximum((e * e).sum(1), 1e-300), 0.0, 1.0)
        f = p + u[:, None] * e
        d = ((points - f) ** 2).sum(1)
        closer = d < best
        best[closer], start[closer], end[closer], along[closer], foot[closer] = d[closer], a[closer], b[closer], u[
            closer], f[closer]
    return start, end, along, foot


def turns(points, tri):
    """Twice the signed area of each triangle ``tri`` (T, 3) of ``points``."""
    p = points[tri]
    return (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])


def delaunay_inside(nodes, n, sign):
    """The Delaunay triangulation of ``nodes`` (the ring's n vertices first, then inside points) and which of its
    triangles lie inside the ring: (scipy Delaunay, kept (S,) bool, the kept triangles (T, 3) turning as the ring
    does (``sign`` of its area))."""
    from scipy.spatial import Delaunay

    scale = np.max(nodes.max(axis=0) - nodes.min(axis=0))
    delaunay = Delaunay(nodes)  # (a shear or a jitter of the grid's cocircular squares is faster, but chose diagonals
    # that put a turned copy's map 0.4 to 3 px off instead of 0.35)
    tri = delaunay.simplices.copy()
    # a triangle with an inside node lies inside; one of three ring vertices lies inside when, its vertices in the
    # ring's order, it turns as the ring does (the triangulation keeps the ring's short edges: nodes stay away)
    turn = turns(nodes, np.sort(tri, axis=1))
    keep = ((tri >= n).any(axis=1) | (turn * sign > 0)) & (np.abs(turn) > 1e-12 * scale * scale)  # none flat
    turn = turns(nodes, tri)
    tri[turn * sign < 0] = tri[turn * sign < 0][:, [0, 2, 1]]
    return delaunay, keep, tri[keep]


def longest_edge(polygon):
    """The longest edge of a ring."""
    return float(np.max(np.hypot(*(np.roll(polygon, -1, axis=0) - polygon).T)))


def densified(polygon, disk, spacing):
    """The ring with points put along its edges longer than ``spacing``, and their disk points along the chords
    (a coarse level's long edges would keep the inside points far away)."""
    nxt = np.roll(polygon, -1, axis=0)
    parts = np.maximum(1, np.ceil(np.hypot(*(nxt - polygon).T) / spacing)).astype(np.int64)
    if (parts == 1).all():
        return polygon, disk
    start = np.repeat(np.arange(len(polygon)), parts)
    u = ((np.arange(parts.sum()) - np.repeat(np.cumsum(parts) - parts, parts)) / np.repeat(parts, parts))[:, None]
    end = (start + 1) % len(polygon)
    return polygon[start] + u * (polygon[end] - polygon[start]), disk[start] + u * (disk[end] - disk[start])


def lost_edges(simplices, polygon):
    """The edges (k, k + 1) of a ring (its vertices the first nodes) that no triangle of ``simplices`` has, but
    those shorter than a millionth of the ring's extent (a repeated vertex, or ends Qhull merges: the spiral's
    frames bunch vertices 1e-5 px apart at its tip, and halving those edges only lost more of them)."""
    n, size = len(polygon), int(simplices.max()) + 1
    a = np.sort(np.r_[simplices[:, [0, 1]], simplices[:, [1, 2]], simplices[:, [2, 0]]], axis=1)
    k = np.arange(n)
    ring = np.sort(np.c_[k, (k + 1) % n], axis=1)
    lost = ~np.isin(ring[:, 0] * size + ring[:, 1], a[:, 0] * size + a[:, 1])
    long = np.hypot(*(np.roll(polygon, -1, axis=0) - polygon).T) > 1e-6 * np.ptp(polygon, axis=0).max()
    return k[lost & long]


def gabriel(polygon, disk):
    """The ring (and its disk points) with its edges halved, up to :data:`SPLITS` times, until no other vertex lies in
    any edge's diametral circle: such an edge is in every Delaunay triangulation of the ring's vertices and of points
    farther from them than the longest edge (a point in the circle is within the edge's length of its ends), so one
    Delaunay keeps the ring where its parts nearly touch (a U whose arms are 0.25 px apart needs no second one)."""
    from scipy.spatial import cKDTree

    for _ in range(SPLITS):
        n = len(polygon)
        if n < 4:
            break
        nxt = np.roll(polygon, -1, axis=0)
        half = np.hypot(*(nxt - polygon).T) / 2
        d, i = cKDTree(polygon).query((polygon + nxt) / 2, k=3)  # another vertex inside comes before both ends
        k = np.arange(n)[:, None]
        inside = (d < half[:, None] * (1 - 1e-9)) & (i != k) & (i != (k + 1) % n)
        bad = np.flatnonzero(inside.any(axis=1))
        if not len(bad):
            break
        polygon, disk = halved(polygon, bad), halved(disk, bad)
    return polygon, disk


def halved(values, edges):
    """A ring's values (n, 2) with the midpoint of each edge (k, k + 1) of ``edges`` put after vertex k."""
    n = len(values)
    mid = (values[edges] + values[(edges + 1) % n]) / 2
    return np.insert(values, edges + 1, mid, axis=0)


def barycentric(delaunay):
    """scipy's ``delaunay.transform`` (S, 3, 2) by numpy: a point p's barycentric coordinates in simplex s are
    ``T[s, :2] @ (p - T[s, 2])`` and one less their sum; NaN for a simplex nearly flat, as scipy has it (the
    reciprocal condition number of its edge matrix below 1000 eps; the ring's collinear vertices on the hull make
    such slivers). scipy computes it for every simplex at the first ``transform`` or ``find_simplex``: 12 ms for
    12,000 simplices, this 2 ms."""
    p = delaunay.points[delaunay.simplices]
    r = p[:, 2]
    (a, b), (c, d) = (p[:, 0] - r).T, (p[:, 1] - r).T  # the columns p_0 - r, p_1 - r: [[a, c], [b, d]]
    det = a * d - b * c
    norms = np.maximum(np.abs(a) + np.abs(b), np.abs(c) + np.abs(d)) * np.maximum(np.abs(a) + np.abs(c), np.abs(b) + np.abs(d))
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.stack([np.stack([d, -c], -1), np.stack([-b, a], -1)], 1) / det[:, None, None]
    inv[~(np.abs(det) >= 1000 * np.finfo(np.float64).eps * norms)] = np.nan
    return np.concatenate([inv, r[:, None]], axis=1)


def walk(delaunay, points, start, steps=32, *, transform=None):
    """The simplex of a scipy Delaunay holding each of ``points`` (P, 2), -1 beyond its hull: walked from ``start``
    (P,; -1 leaves a point out, as known to lie outside), each step across the edge opposite the most negative
    barycentric coordinate (from a flat simplex, to its neighbour nearest the point); a few steps from a simplex
    beside the point, and those still walking after ``steps`` are found by :func:`search` (by scipy's search when
    there are many), but those :func:`beyond_hull`. ``transform``: :func:`barycentric`'s, if known."""
    transform = barycentric(delaunay) if transform is None else transform
    simplex = np.asarray(start, np.int64).copy()
    todo = np.flatnonzero(simplex >= 0)
    for _ in range(steps):
        if not len(todo):
            return simplex
        t = transform[simplex[todo]]
        d = points[todo] - t[:, 2]
        lam = np.empty((len(todo), 3))
        lam[:, 0] = t[:, 0, 0] * d[:, 0] + t[:, 0, 1] * d[:, 1]  # (by hand: einsum took twice as long)
        lam[:, 1] = t[:, 1, 0] * d[:, 0] + t[:, 1, 1] * d[:, 1]
        lam[:, 2] = 1 - lam[:, 0] - lam[:, 1]
        flat = np.isnan(lam[:, 0])
        worst = lam.argmin(axis=1)  # (a flat simplex's, NaN, is set below)
        out = flat | (lam[np.arange(len(todo)), worst] < -1e-9)
        if flat.any():  # no coordinates: toward the neighbour whose centre is nearest
            around = delaunay.neighbors[simplex[todo[flat]]]
            centre = delaunay.points[delaunay.simplices[np.maximum(around, 0)]].mean(axis=2)
            gap = np.where(around >= 0, np.hypot(*(centre - points[todo[flat]][:, None]).transpose(2, 0, 1)), np.inf)
            worst[flat] = gap.argmin(axis=1)
        todo = todo[out]
        simplex[todo] = delaunay.neighbors[simplex[todo], worst[out]]
        todo = todo[simplex[todo] >= 0]
    if len(todo):  # most of those left lie beyond the hull, past flat slivers of collinear ring vertices
        simplex[todo[beyond_hull(delaunay, points[todo])]] = -1
        todo = todo[simplex[todo] >= 0]
    simplex[todo] = search(transform, points[todo]) if len(todo) <= SEARCHED else delaunay.find_simplex(points[todo])
    return simplex


def beyond_hull(delaunay, points):
    """Which of ``points`` (P, 2) lie beyond the hull of a scipy Delaunay: on the far side of a hull edge from the
    points' centroid (inside the hull, which is convex), by more than 1e-9 of their extent. (P,) bool.

    Examples
    --------
    >>> from scipy.spatial import Delaunay
    >>> beyond_hull(Delaunay(np.array([[0., 0.], [1., 0.], [0., 1.]])), np.array([[0.2, 0.2], [1., 1.]])).tolist()
    [False, True]
    """
    s, i = np.nonzero(delaunay.neighbors < 0)  # the hull's edges: opposite vertex i of simplex s
    tri = delaunay.simplices[s]
    a, b = (delaunay.points[tri[np.arange(len(s)), (i + k) % 3]] for k in (1, 2))
    e = b - a
    margin = 1e-9 * np.ptp(delaunay.points, axis=0).max() * np.hypot(e[:, 0], e[:, 1])
    centre = delaunay.points.mean(axis=0)
    inner = np.sign(e[:, 0] * (centre[1] - a[:, 1]) - e[:, 1] * (centre[0] - a[:, 0]))  # the hull's side of each edge
    out = np.zeros(len(points), bool)
    for k in range(0, len(points), 256):  # (256, edges) at a time
        p = points[k : k + 256]
        side = e[:, 0] * (p[:, 1:] - a[:, 1]) - e[:, 1] * (p[:, :1] - a[:, 0])
        out[k : k + 256] = (side * inner < -margin).any(axis=1)
    return out


#: The points a walk leaves that :func:`search` finds; more go to scipy's ``find_simplex``, whose first call on a
#: triangulation computes every simplex's transform (about 11 ms for 5,000 simplices, where ``search`` takes about
#: 0.15 ms a point): the spiral's frames leave up to 200, which took 106 ms a frame by a search of 256.
SEARCHED = 64


def search(transform, points, chunk=64):
    """The first simplex holding each of ``points`` (P, 2) by their barycentric coordinates in every simplex
    (:func:`barycentric`'s ``transform``; flat ones hold none), -1 where none does: for the few a walk leaves."""
    found = np.full(len(points), -1, np.int64)
    (a, b), (c, d) = transform[:, 0].T, transform[:, 1].T  # lam_0 = a dx + b dy, lam_1 = c dx + d dy, (S,) each
    rx, ry = transform[:, 2, 0], transform[:, 2, 1]
    for k in range(0, len(points), chunk):  # (chunk, S) arrays by plain broadcasting: einsum took 6 times as long
        p = points[k : k + chunk]
        dx, dy = p[:, :1] - rx, p[:, 1:] - ry
        first, second = a * dx + b * dy, c * dx + d * dy
        with np.errstate(invalid="ignore"):  # a flat simplex's NaN holds nothing
            holds = (first >= -1e-9) & (second >= -1e-9) & (first + second <= 1 + 1e-9)
        found[k : k + chunk] = np.where(holds.any(axis=1), holds.argmax(axis=1), -1)
    return found
