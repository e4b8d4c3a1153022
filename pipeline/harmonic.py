"""Bijective interior maps of one-ring shapes through the disk: Floater's convex combination maps (numpy, scipy, OpenCV).

A textured morph needs, for every frame, a map from the frame's inside to each picture's inside
that follows the morph's boundary correspondence and never folds. Mean value maps composed through
the morph (:mod:`pipeline.texture`) fold where the morph shears or unrolls a shape (a spiral, a
spring). Here each shape is mapped onto the unit disk instead, boundary vertex k to the angle
``2 pi k / n`` the same in every frame, by a convex combination map on a triangulation of its
inside (Floater 2003, "Mean value coordinates": every inside node the mean value weighted mean of
its neighbours). With the boundary on a convex polygon such a map is one to one (Tutte; Floater
2003, "One-to-one piecewise linear mappings over triangulations"), so a frame's map to a picture,
the frame's map to the disk followed by the inverse of the picture's, is one to one as well.

The pictures' inverse maps are drawn once a transition into a table over the disk
(:data:`TABLE` pixels square, each triangle's affine map where it lies; four channels, the source's
x and y, then the target's, so that one remap reads both). A frame's map to the disk
is solved at grid points (the inside nodes of a triangulation of the frame's ring, subsampled to
:data:`RING` vertices) and upsampled where a grid cell lies inside, away from the ring; in the cells
along the ring, where a cell may span parts of a thin shape far apart on the disk, each pixel takes
the triangulation's own map (:func:`sharpened`). The part that varies fast (the disk's thin slivers
where a shape is thin and long) is read from the table pixel by pixel, then smoothed by a Gaussian
of a pixel (:func:`smoothed`: read so, a map jumps between slivers finer than a pixel of the frame,
and its Jacobian's sign with it; within 2 px of the outline, from the pixels drawn only, by a
weighted affine fit). Beyond the outline, in the
frames and in the table, each map is reflected through the outline (``2 uv(foot) - uv(mirror
image)``), so that the pixels beside it interpolate a map that goes on as it does inside (with the
rim's own point beyond the outline instead, the spiral of scripts/texture_trial.py showed twice the
torn cells and folds).

Polygons follow the package's convention (``(n, 2)`` float64, closed, last vertex not repeated, in
the pictures' pixel coordinates, pixel (r, c) centred at (c, r)), one ring here.
"""

from functools import cached_property

import numpy as np

from .geometry import signed_area
from .triangulation import (
    SPLITS,
    barycentric,
    delaunay_inside,
    densified,
    gabriel,
    halved,
    inside_points,
    longest_edge,
    lost_edges,
    nearest_edges,
    walk,
)
from .warp import pixels_of, read_at

__all__ = ["DiskMaps", "disk_map", "halves", "sharpened", "smoothed", "outline_fit", "TABLE", "END_NODES", "RING", "SMOOTH"]

#: Pixels along each side of the tables of the pictures' inverse maps (over the disk and a little beyond): at 1024,
#: with pictures' grids of 8 px, the folds doubled in scripts/texture_trial.py.
TABLE = 2048
#: About how many inside nodes each picture's own triangulation has (their spacing at least 2 px): in
#: scripts/texture_trial.py the spiral seen folded went from 0.15% at a spacing of 4 px to 0.05% at 2.
END_NODES = 30_000
#: Vertices of a frame's ring its triangulation keeps, at most (at 8192 points, 179 ms a frame against 299 with all;
#: at 1536, the folds of scripts/texture_trial.py the same).
RING = 1024
#: Half the side of the square the tables cover (the disk is radius 1).
REACH = 1.05
#: The maps through the disk are smoothed by a Gaussian of this many output pixels (its sigma; 0: not smoothed). Where
#: a shape is thin and long, its picture's map to the disk crowds it into slivers finer than a pixel of the frame, and
#: the map read pixel by pixel jumps from one to the next. In scripts/texture_trial.py (through the disk, 768 / 1536 /
#: 3072 points), the worst frame's source map folded in 0.37 / 0.47 / 0.52% of the spring to frog, 0.11 / 0.11 / 0.13
#: smoothed, and in 0.04 / 0.22 / 0.59% of the spiral to circle, 0.10 / 0.09 / 0.09; the spiral's torn cells (joined
#: beyond the edge) went from 6 / 10 / 9 to 3 / 3 / 1. The cost: where the gaps between coils are narrower than the
#: Gaussian, the map mixes across them (the spring's target map at 3072 points, 0.01% folded, 0.10 smoothed). A
#: wider Gaussian folded more (sigma 1.5 with 9 taps: 0.14 and 0.18% at 1536); 5 taps hold a sigma up to about 1.
SMOOTH = 1.0


def disk_map(nodes, tri, boundary):
    """Floater's mean value convex combination map: the first ``len(boundary)`` nodes go to ``boundary`` (a convex
    polygon's vertices, (n, 2)), each other node to the mean of its neighbours weighted by mean value weights
    (``(tan(a / 2) + tan(b / 2)) / |edge|``, a and b the angles beside the edge at the node): (N, 2).

    Examples
    --------
    A square's centre goes to the centre of the disk:

    >>> nodes = np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.], [0.5, 0.5]])
    >>> tri = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    >>> ring = np.array([[1., 0.], [0., 1.], [-1., 0.], [0., -1.]])
    >>> disk_map(nodes, tri, ring)[4].round(12).tolist()
    [0.0, 0.0]
    """
    from scipy.sparse import coo_matrix, diags
    from scipy.sparse.linalg import spsolve

    n, total = len(boundary), len(nodes)
    if total == n:
        return np.asarray(boundary, np.float64)
    rows, cols, vals = [], [], []
    for a in range(3):
        i, j, k = tri[:, a], tri[:, (a + 1) % 3], tri[:, (a + 2) % 3]
        u, v = nodes[j] - nodes[i], nodes[k] - nodes[i]
        lu, lv = np.hypot(u[:, 0], u[:, 1]), np.hypot(v[:, 0], v[:, 1])
        half = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]) / (lu * lv + (u * v).sum(axis=1))  # tan(angle / 2)
        rows += [i, i]
        cols += [j, k]
        vals += [half / lu, half / lv]
    rows, cols, vals = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    inner = rows >= n
    weights = coo_matrix((vals[inner], (rows[inner] - n, cols[inner])), shape=(total - n, total)).tocsr()
    free = weights[:, n:]
    system = (diags(np.asarray(weights.sum(axis=1)).ravel()) - free).tocsc()
    inside = spsolve(system, weights[:, :n] @ boundary)
    return np.r_[boundary, np.asarray(inside).reshape(-1, 2)]


class _Shape:
    """One ring's triangulation (its vertices, with points along its edges longer than ``spacing``, and inside points
    away from it) and that triangulation's map to the disk."""

    def __init__(self, polygon, points, disk, sign, spacing):
        from scipy.spatial import cKDTree

        polygon, disk = densified(polygon, disk, spacing)
        far = cKDTree(polygon).query(points)[0] > max(longest_edge(polygon), 1e-9)  # so the Delaunay keeps the ring's edges
        polygon, disk = gabriel(polygon, disk)
        for attempt in range(SPLITS + 1):  # and where parts of the ring nearly touch, the edges it lost are halved
            self.nodes = np.r_[polygon, points[far]]
            self.delaunay, self.kept, self.tri = delaunay_inside(self.nodes, len(polygon), sign)
            lost = lost_edges(self.delaunay.simplices, polygon)
            if not len(lost) or attempt == SPLITS:
                break
            polygon, disk = halved(polygon, lost), halved(disk, lost)
        self.polygon, self.disk, self.far = polygon, disk, far
        self.tree = cKDTree(polygon)
        self.uv = disk_map(self.nodes, self.tri, disk)

    def linear(self, points, start=None):
        """The map to the disk at ``points``, linear in each triangle, and which points lie inside the ring.
        ``start``: a simplex of the Delaunay near each point, walked from (:func:`pipeline.triangulation.walk`; by
        default one at the point's nearest node)."""
        if start is None:  # from a simplex at the nearest node
            start = self.delaunay.vertex_to_simplex[self._nodes_tree.query(points)[1]]
        simplex = walk(self.delaunay, points, start, transform=self._transform)
        ok = simplex >= 0
        ok[ok] = self.kept[simplex[ok]]
        out = np.zeros_like(points)
        if ok.any():
            a = self._affine[simplex[ok]]
            p = points[ok]
            out[ok] = p[:, :1] * a[:, 0] + p[:, 1:] * a[:, 1] + a[:, 2]
        return out, ok

    @cached_property
    def _transform(self):
        """The Delaunay's barycentric transforms (:func:`pipeline.triangulation.barycentric`)."""
        return barycentric(self.delaunay)

    @cached_property
    def _nodes_tree(self):
        """A k-d tree of the nodes."""
        from scipy.spatial import cKDTree

        return cKDTree(self.nodes)

    @cached_property
    def _affine(self):
        """Each simplex's map to the disk as (S, 3, 2): a point p goes to p_x a[0] + p_y a[1] + a[2] (the barycentric
        coordinates folded in once: three numbers a point to gather instead of fifteen)."""
        m, r = self._transform[:, :2], self._transform[:, 2]  # lam_i = m_i . (p - r), i = 0, 1; lam_2 = 1 - lam_0 - lam_1
        u = self.uv[self.delaunay.simplices]
        c = np.einsum("sik,sij->sjk", u[:, :2] - u[:, 2:], m)  # the linear part: uv = u_2 + c (p - r)
        return np.concatenate([c, (u[:, 2] - np.einsum("sjk,sj->sk", c, r))[:, None]], axis=1)

    def pixels(self, box, to_pixels, cells=None):
        """The simplex of the Delaunay inside the ring at each output pixel of ``box`` (x0, y0, x1, y1), -1 where there
        is none, as OpenCV fills them (its fill also takes pixels just beside a simplex: a start for
        :func:`pipeline.triangulation.walk`). ``cells`` = (wanted, first, grid): only the pixels of the cells
        ``wanted`` (cy, cx) bool are needed, cell (i, j) from ``first + grid * (j, i)`` (in the box's pixels) on."""
        x0, y0, x1, y1 = box
        kept = np.flatnonzero(self.kept)
        corners = self.delaunay.points * to_pixels[0, 0] + to_pixels[:, 2] - [x0, y0]
        if cells is not None:  # only the simplices whose box (and a pixel around it) meets a cell wanted
            wanted, first, grid = cells
            at = corners[self.delaunay.simplices[kept]]
            ny, nx = wanted.shape
            lo = np.floor((at.min(axis=1) - 1 - first) / grid).astype(np.int64)
            hi = np.floor((at.max(axis=1) + 1 - first) / grid).astype(np.int64)
            (c0, r0), (c1, r1) = (np.clip(v, 0, [nx - 1, ny - 1]).T for v in (lo, hi))
            total = np.pad(wanted.astype(np.int32).cumsum(0).cumsum(1), ((1, 0), (1, 0)))
            meets = total[r1 + 1, c1 + 1] - total[r0, c1 + 1] - total[r1 + 1, c0] + total[r0, c0] > 0
            kept = kept[meets & (hi >= 0).all(axis=1) & (lo[:, 0] < nx) & (lo[:, 1] < ny)]
        return _filled((y1 - y0, x1 - x0), corners, self.delaunay.simplices[kept], kept)

    def beyond(self, points):
        """The map to the disk at ``points`` beside the ring outside it, reflected through the ring: twice the disk
        point of the nearest point of the ring (the foot) less the map at the point's mirror image, ``2 foot - p``
        (the foot's disk point where the mirror image is not inside)."""
        start, end, u, foot = nearest_edges(points, self.polygon, self.tree.query(points)[1])
        ring = (1 - u[:, None]) * self.disk[start] + u[:, None] * self.disk[end]
        mirror, ok = self.linear(2 * foot - points)
        return np.where(ok[:, None], 2 * ring - mirror, ring)


class DiskMaps:
    """The maps of one transition's frames (one ring) to its source and target pictures, through the disk.

    Parameters
    ----------
    keys : ndarray of shape (K, n, 2)
        The transition's frames (only the first, the source's curve, and the last, the target's, are used).
    times : ndarray of shape (K,)
        Their times (unused: the map of a frame does not depend on the others).
    rings : ndarray, optional
        Must be one ring (``[0, n]`` or None).
    step : float, optional, keyword-only
        The pictures' pixels between the inside nodes of the ends' triangulations (by default about
        :data:`END_NODES` nodes, at least 2 px apart).

    Examples
    --------
    A square that moves right by 10 pixels: a point of the frame at t = 0.5 comes from 5 pixels to
    the left in the source picture and 5 to the right in the target's.

    >>> sq = np.array([[0., 0.], [20., 0.], [20., 20.], [0., 20.]])
    >>> sq = np.concatenate([sq[i] + (sq[(i + 1) % 4] - sq[i]) * np.linspace(0, 1, 8, endpoint=False)[:, None]
    ...                      for i in range(4)])
    >>> maps = DiskMaps(np.stack([sq, sq + [10., 0.]]), np.array([0.0, 1.0]))
    >>> src, tgt = maps.at(sq + [5., 0.], np.array([[15., 10.]]))
    >>> src.round(1).tolist(), tgt.round(1).tolist()
    ([[10.0, 10.0]], [[20.0, 10.0]])
    """

    def __init__(self, keys, times, rings=None, *, step=None):
        keys = np.asarray(keys, np.float64)
        n = keys.shape[1]
        self.rings = np.array([0, n]) if rings is None else np.asarray(rings, np.int64)
        if len(self.rings) != 2:
            raise ValueError("DiskMaps maps one ring; shapes of several take pipeline.texture.TransitionMaps")
        area = signed_area(keys[0])
        self.sign = 1.0 if area > 0 else -1.0
        angle = self.sign * 2 * np.pi * np.arange(n) / n
        self.disk = np.c_[np.cos(angle), np.sin(angle)]
        self.step = step
        from concurrent.futures import ThreadPoolExecutor

        import matplotlib.path  # noqa: F401 - loaded here, not by both threads at once (matplotlib then raised
        import scipy.sparse.linalg  # noqa: F401 - "partially initialized module", as packages importing each
        import scipy.spatial  # noqa: F401 - other's parts can when two threads import them first)

        with ThreadPoolExecutor(1, thread_name_prefix="pipeline-disk") as pool:  # the two tables side by side
            target = pool.submit(self._table, keys[-1])
            # one table of four channels (the source's x, y, the target's x, y): a frame's pixels read both in one
            # remap, 5 ms at 1024 x 1024 against 12 for two tables of two
            self.table = np.concatenate([self._table(keys[0]), target.result()], axis=2)

    def _table(self, polygon):
        """Where each pixel of a :data:`TABLE`-square image of the disk comes from in the picture of ``polygon``:
        (TABLE, TABLE, 2) float32; beyond the disk, reflected through its ring."""
        area = abs(signed_area(polygon))
        shape = self._shape(polygon, max(2.0, np.sqrt(area / END_NODES)) if self.step is None else float(self.step))
        table = _rasterised(shape.nodes, shape.tri, (shape.uv + REACH) * (TABLE / (2 * REACH)) - 0.5)
        self._reflect(table, polygon)
        return table

    def _shape(self, polygon, step):
        """The triangulation of ``polygon`` (all its vertices) and of grid points every ``step`` inside it, mapped to
        the disk."""
        lower, upper = polygon.min(axis=0) - step, polygon.max(axis=0) + step
        gx, gy = np.meshgrid(np.arange(lower[0], upper[0], step), np.arange(lower[1], upper[1], step))
        inside, _ = inside_points(gx.shape, lower, step, polygon, np.array([0, len(polygon)]), exact=True)
        return _Shape(polygon, np.c_[gx.ravel(), gy.ravel()][inside], self.disk, self.sign, step / 2)

    def _reflect(self, table, polygon):
        """Set the pixels of ``table`` beyond the disk to the map reflected through the ring: twice the ring's point
        at that angle less the table at the mirror image (by rows, so that the pixels' arrays stay small)."""
        scale, centre, n = TABLE / (2 * REACH), (TABLE - 1) / 2, len(polygon)
        xs = (np.arange(TABLE) - centre) / scale
        done = []  # set after all are read: a mirror image's neighbours may lie just beyond the disk
        for row in range(0, TABLE, 256):
            ys = xs[row : row + 256]
            beyond = np.argwhere(xs[None, :] ** 2 + ys[:, None] ** 2 > 1.0)  # (row, column) pairs
            uv = np.c_[xs[beyond[:, 1]], ys[beyond[:, 0]]]
            k = (self.sign * np.arctan2(uv[:, 1], uv[:, 0]) / (2 * np.pi) % 1.0) * n
            k0 = np.floor(k).astype(np.int64) % n
            f = (k - np.floor(k))[:, None]
            k1 = (k0 + 1) % n
            foot = (1 - f) * self.disk[k0] + f * self.disk[k1]
            ring = (1 - f) * polygon[k0] + f * polygon[k1]
            mirror = (2 * foot - uv) * scale + centre
            done.append(((row + beyond[:, 0]).astype(np.int32), beyond[:, 1].astype(np.int32),
                         (2 * ring - read_at(table, mirror)).astype(np.float32)))
        for rows, columns, values in done:
            table[rows, columns] = values

    def frame_disk(self, frame, points, inside, band, step):
        """The disk points of grid ``points`` (P, 2, every ``step``) of ``frame``: those inside by the frame's convex
        combination map (a triangulation of its ring, subsampled to :data:`RING` vertices, and of the inside points
        away from it), those beside the outline by reflecting it through the outline (:meth:`_Shape.beyond`), the
        others the disk's centre; which points are nodes of that triangulation away from the ring ((P,) bool); and
        the triangulation (None for a frame shrunk to a line), whose map is exact at any point inside. ``inside``
        and ``band`` (:func:`pipeline.triangulation.inside_points`, not exact) are tested again exactly against the
        subsampled ring within a cell of it."""
        from matplotlib.path import Path
        from scipy.spatial import cKDTree

        frame = np.asarray(frame, np.float64)
        keep = np.unique(np.linspace(0, len(frame), min(len(frame), RING), endpoint=False).astype(np.int64))
        ring, disk = frame[keep], self.disk[keep]
        uv = np.zeros(points.shape)
        smooth = np.zeros(len(points), bool)
        if abs(signed_area(ring)) <= 1e-9 * max(np.ptp(ring, axis=0).max(), 1e-9) ** 2:  # a frame shrunk to a line
            return uv, smooth, None
        used = np.flatnonzero(inside | band)
        close = used[cKDTree(ring).query(points[used], distance_upper_bound=1.5 * step + longest_edge(ring))[0] < np.inf]
        inside, band = inside.copy(), band.copy()
        inside[close] = Path(ring).contains_points(points[close])
        band[close] = ~inside[close]
        shape = _Shape(ring, points[inside], disk, self.sign, step / 2)
        at = np.flatnonzero(inside)
        uv[at[shape.far]] = shape.uv[len(shape.polygon):]
        near = at[~shape.far]
        if len(near):
            uv[near] = shape.linear(points[near])[0]
        out = np.flatnonzero(band)
        if len(out):
            uv[out] = shape.beyond(points[out])
        smooth[at[shape.far]] = True
        return uv, smooth, shape

    def lookup(self, uv):
        """Where the disk points ``uv`` (..., 2) float32 come from in the source and the target pictures, read from the
        table bilinearly (:func:`pipeline.warp.read_at`): (..., 4) float32, the source's x and y, then the target's
        (:func:`halves`)."""
        scale = np.float32(TABLE / (2 * REACH))
        return read_at(self.table, (uv + np.float32(REACH)) * scale - np.float32(0.5))

    def at(self, frame, points):
        """Where ``points`` (P, 2) inside ``frame`` come from: (source, target), (P, 2) each (for tests and the docs;
        the frames are drawn through :func:`pipeline.texture.frame_maps`)."""
        shape = self._shape(np.asarray(frame, np.float64), 2.0 if self.step is None else float(self.step))
        uv = shape.linear(np.asarray(points, np.float64))[0].astype(np.float32)
        return tuple(half.astype(np.float64) for half in halves(self.lookup(uv)))


def halves(both):
    """The two maps of a table read (..., 4) float32 (:meth:`DiskMaps.lookup`): (..., 2) float32 each, contiguous
    (copied as float64 pairs, 0.6 ms for both at 1024 x 1024, against 6 for numpy's copy of each slice)."""
    pairs = np.ascontiguousarray(both, np.float32).view(np.float64)
    return tuple(np.ascontiguousarray(pairs[..., k]).view(np.float32).reshape(both.shape[:-1] + (2,)) for k in (0, 1))


def sharpened(fine, shape, smooth, used, grid, origin, to_pixels):
    """Pixels' disk points ``fine`` (h, w, 2) float32, upsampled from grid points every ``grid`` pixels, with those
    inside the frame in a cell with a corner not ``smooth`` (ny, nx) (not a node away from the ring, or beside a
    ring's vertex) set to the triangulation ``shape``'s exact map, in place: where the shape is thin, a cell spans
    parts of it far apart on the disk, and their mean folds the map. Cells without a corner ``used`` (inside the
    frame or beside it) are left. ``origin``: the output pixel of fine[0, 0], grid point (0, 0) at
    ``origin - grid + (grid - 1) / 2``."""
    h, w = fine.shape[:2]
    ny, nx = smooth.shape
    clean = smooth[:-1, :-1] & smooth[:-1, 1:] & smooth[1:, :-1] & smooth[1:, 1:]
    clean |= ~(used[:-1, :-1] | used[:-1, 1:] | used[1:, :-1] | used[1:, 1:])
    scale, shift = to_pixels[0, 0], to_pixels[:, 2]
    first = np.asarray(origin, np.float64) - grid + (grid - 1) / 2
    cell = np.floor((shape.polygon * scale + shift - first) / grid).astype(np.int64)
    ok = (cell >= 0).all(axis=1) & (cell[:, 0] < nx - 1) & (cell[:, 1] < ny - 1)
    clean[cell[ok, 1], cell[ok, 0]] = False
    cx = np.clip(np.floor((origin[0] + np.arange(w) - first[0]) / grid).astype(np.int64), 0, nx - 2)
    cy = np.clip(np.floor((origin[1] + np.arange(h) - first[1]) / grid).astype(np.int64), 0, ny - 2)
    ids = shape.pixels((origin[0], origin[1], origin[0] + w, origin[1] + h), to_pixels, (~clean, first - origin, grid))
    rows, cols = pixels_of(~clean[cy][:, cx] & (ids >= 0))  # (those no triangle inside took lie outside)
    if not len(rows):
        return fine
    points = (np.c_[origin[0] + cols, origin[1] + rows] - shift) / scale
    uv, inside = shape.linear(points, ids[rows, cols])
    fine[rows[inside], cols[inside]] = uv[inside]
    return fine


def smoothed(mapping, *, fit=None):
    """A map (h, w, 2) float32, or two side by side (h, w, 4), smoothed by OpenCV's Gaussian of :data:`SMOOTH`
    pixels, 5 taps (0.8 ms at 1024 x 1024), as if the map went on beyond its box by odd reflection (``2 edge -
    mirror``, numpy's, on the strips along the edges), so that an affine map stays as it is up to the box's edge; as
    it is if SMOOTH is 0.

    With ``fit`` (keyword-only: the frame's silhouette's :func:`outline_fit`), each pixel drawn whose 5 x 5 window
    holds a pixel not wholly drawn takes instead the affine map that fits the pixels drawn in that window best,
    weighted by the Gaussian and their coverage, at its centre (least squares: an affine map stays as it is). Beyond
    the outline the maps are reflected through it (:meth:`DiskMaps._reflect`), which is not smooth where the outline
    turns fast, and a mean over both sides folded both maps in the outline's rim (the spring to the frog at t = 0.05:
    8 pixels of the frame eroded by 2 px, where neither picture could stand in for the other; none so)."""
    if SMOOTH <= 0:
        return mapping
    out = _smoothed(mapping)
    if fit is not None:
        rows, cols, index, taps = fit
        padded = np.pad(mapping, ((2, 2), (2, 2), (0, 0)), mode="edge").reshape(-1, mapping.shape[2])
        # channel by channel: one gather of (P, 25, C) summed over the windows took 2 to 4 times as long
        out[rows, cols] = np.stack([(taps * padded[:, k][index]).sum(axis=1) for k in range(mapping.shape[2])], axis=-1)
    return out


def outline_fit(coverage):
    """The pixels of a frame's silhouette (h, w) uint8 drawn whose 5 x 5 window holds a pixel not wholly drawn, and for
    each the weights of its window's pixels in the value at its centre of the affine map that fits them best (least
    squares, weighted by :data:`SMOOTH`'s Gaussian times their coverage, nothing beyond the box; where the pixels
    drawn lie nearly on a line, the slopes held near 0, the weighted mean): a map is then fitted by one weighted sum
    a pixel (:func:`smoothed`). Returns (rows, cols, index, taps): (P,) each, then (P, 25) int64 into the map padded
    by 2 on each side and flattened, and (P, 25) float32; or None where no pixel is drawn beside the outline."""
    import cv2

    weight = np.asarray(coverage, np.float32) * np.float32(1 / 255)
    whole = cv2.erode((weight >= 1).astype(np.uint8), np.ones((5, 5), np.uint8), borderType=cv2.BORDER_CONSTANT,
                      borderValue=1)
    rows, cols = pixels_of((weight > 0) & (whole == 0))
    if not len(rows):
        return None
    g = cv2.getGaussianKernel(5, SMOOTH).astype(np.float64).ravel()
    dy, dx = (d.ravel() for d in np.mgrid[-2:3, -2:3])
    basis = np.c_[np.ones(25), dx, dy]  # (25, 3): an affine map's terms at each place of the window
    width = weight.shape[1] + 4
    index = (rows[:, None] + 2 + dy) * width + cols[:, None] + 2 + dx  # (P, 25)
    w = np.outer(g, g).ravel() * np.pad(weight, 2).ravel()[index]
    normal = (w @ (basis[:, :, None] * basis[:, None, :]).reshape(25, 9)).reshape(-1, 3, 3)
    normal[:, 1, 1] += 1e-3 * normal[:, 0, 0]
    normal[:, 2, 2] += 1e-3 * normal[:, 0, 0]
    # the fit's value at the centre: the first row of the inverse of the (symmetric) normal matrix, by its cofactors
    a, b, c = normal[:, 0, 0], normal[:, 0, 1], normal[:, 0, 2]
    e, f, i = normal[:, 1, 1], normal[:, 1, 2], normal[:, 2, 2]
    first = np.stack([e * i - f * f, c * f - b * i, b * f - c * e], axis=-1)
    det = a * first[:, 0] + b * first[:, 1] + c * first[:, 2]
    taps = (first @ basis.T) * w / det[:, None]
    return rows, cols, index, taps.astype(np.float32)


def _smoothed(mapping):
    """:func:`smoothed` without the coverage."""
    import cv2

    def blurred(part, pads):
        return cv2.GaussianBlur(np.pad(part, pads + ((0, 0),), mode="reflect", reflect_type="odd"), (5, 5), SMOOTH)

    h, w = mapping.shape[:2]
    if min(h, w) < 8:
        return np.ascontiguousarray(blurred(mapping, ((2, 2), (2, 2)))[2:-2, 2:-2])
    out = cv2.GaussianBlur(mapping, (5, 5), SMOOTH, borderType=cv2.BORDER_REPLICATE)  # right 2 px inside the edge
    out[:2] = blurred(mapping[:4], ((2, 0), (2, 2)))[2:4, 2:-2]
    out[-2:] = blurred(mapping[-4:], ((0, 2), (2, 2)))[2:4, 2:-2]
    out[:, :2] = blurred(mapping[:, :4], ((2, 2), (2, 0)))[2:-2, 2:4]
    out[:, -2:] = blurred(mapping[:, -4:], ((2, 2), (0, 2)))[2:-2, 2:4]
    return out


def _filled(shape, corners, tri, labels):
    """An int32 image of ``shape`` with each triangle ``tri`` (T, 3) of ``corners`` (N, 2, pixel coordinates) filled by
    OpenCV with its label (T,), later triangles over earlier ones, -1 where none is."""
    import cv2

    ids = np.full(shape, -1, np.int32)
    for label, triangle in zip(labels.tolist(), np.round(corners * 16).astype(np.int32)[tri]):  # 4 fractional bits
        cv2.fillConvexPoly(ids, triangle, label, shift=4)
    return ids


def _rasterised(nodes, tri, corners):
    """A (TABLE, TABLE, 2) float32 image whose pixels take the values ``nodes`` (N, 2) at ``corners`` (N, 2, table
    pixel coordinates), linear in each triangle of ``tri``: OpenCV fills each triangle with its index, then each
    pixel takes its triangle's affine map (a pixel no triangle took, that of the nearest one that did)."""
    import cv2

    ids = _filled((TABLE, TABLE), corners, tri, np.arange(len(tri)))
    hole = (ids < 0).astype(np.uint8)
    if hole.any():
        _, labels = cv2.distanceTransformWithLabels(hole, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_PIXEL)
        taken = np.flatnonzero(hole.ravel() == 0).astype(np.int32)  # labels number the taken pixels in scan order
        labels -= 1
        ids = ids.ravel()[taken[labels.ravel()]].reshape(TABLE, TABLE)
    a, b, c = (corners[tri[:, m]] for m in range(3))
    p, q, r = (nodes[tri[:, m]] for m in range(3))
    e1, e2 = b - a, c - a
    den = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    inverse = np.stack([np.c_[e2[:, 1], -e2[:, 0]], np.c_[-e1[:, 1], e1[:, 0]]], axis=1) / den[:, None, None]
    linear = np.stack([q - p, r - p], axis=2) @ inverse  # (T, 2, 2): the picture's change per table pixel
    shift = p - (linear @ a[:, :, None])[:, :, 0]
    affine = np.concatenate([linear, shift[:, :, None]], axis=2).astype(np.float32)  # (T, 2, 3)
    out = np.empty((TABLE, TABLE, 2), np.float32)
    xs = np.arange(TABLE, dtype=np.float32)
    for row in range(0, TABLE, 256):  # by rows, so that the pixels' affine maps stay small
        m = affine[ids[row : row + 256]]
        out[row : row + 256] = m[..., 2] + m[..., 0] * xs[None, :, None] + m[..., 1] * xs[row : row + 256, None, None]
    return out
