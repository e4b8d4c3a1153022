"""The interior map of a textured morph: where each pixel of a frame comes from in the two pictures (numpy, OpenCV).

The morph's correspondence is dense (vertex k of every frame is vertex k of source and target), so
the inside follows from the outline by mean value coordinates (:mod:`pipeline.mvc`), which
reproduce affine maps exactly but fold between shapes far apart. So the map is composed through the
morph itself (Schneider, Hormann and Floater 2013, "Bijective composite mean value mappings"):
:class:`TransitionMaps` keeps, for :data:`KEYS` + 1 key frames, grids of the maps from each key
frame to the source picture (through the key frames before it) and to the target picture (through
those after it); a frame takes one more mean value step to its neighbouring key frames
(:func:`frame_maps`, on a grid every :data:`GRID` output pixels). At t = 0 the source's map is the
identity, at t = 1 the target's. A transition of one ring whose composed maps fold much
(:data:`FOLDS`) is mapped through the disk instead (:mod:`pipeline.harmonic`: one to one, slower;
:func:`choose_maps`). Where one map still folds at a pixel drawn, the other picture takes the place
(:func:`pipeline.folds.fold_weights`). :func:`textured` warps both pictures (``cv2.remap``, their colours spread
beyond their masks first by :func:`pipeline.warp.bleed`, so no dark fringe; through the disk, a pixel that spans
more than :data:`pipeline.warp.FOOTPRINT` pixels of a picture shows the mean of what it spans, read from the
picture's :func:`pipeline.warp.pyramid` by :func:`pipeline.warp.sample`) and cross-dissolves them, the frame's own (untextured)
silhouette its alpha; :class:`Texture` draws a plan's frames so.

Polygons follow the package's convention (``(n, 2)`` float64, closed, last vertex not repeated, in
the pictures' pixel coordinates, pixel (r, c) centred at (c, r)); a shape of several rings has its
parts counterclockwise and its holes clockwise (:mod:`pipeline`), ``rings`` the ring offsets.
"""

import numpy as np

from .folds import cross_dissolve, differences, fold_weights, folded_cells, jacobian_folds, pixel_fold_weights
from .harmonic import DiskMaps, halves, outline_fit, sharpened, smoothed
from .mvc import mean_value_coordinates
from .triangulation import inside_points as _inside
from .triangulation import nearest_edges
from .validity import ring_areas
from .warp import NARROW, bleed, pyramid, sample, wide_pixels

__all__ = ["TransitionMaps", "Texture", "choose_maps", "frame_maps", "fold_weights", "pixel_fold_weights", "textured",
           "MAP_VERTICES", "GRID", "KEYS", "TIMES", "FOLDS"]

#: Vertices of the subsampled rings the map is computed for (all rings together).
MAP_VERTICES = 128
#: Output pixels between the grid points where the map is computed (a power of two, so that the
#: interpolation's weights are exact).
GRID = 8
#: Frames this many output pixels across and more take a grid twice as coarse (half the time a frame
#: of France to Germany at 1024x1024, 31 ms against 57; in scripts/texture_trial.py the share seen
#: folded stayed 0.02%).
LARGE = 768
#: Pixels of the pictures between the grid points of the key frames' maps, at most (a 32nd of the
#: shapes' extent, at least 8: in scripts/texture_trial.py finer grids folded more, through more
#: resamplings, and 16 took a quarter of the set-up of 8).
KEY_GRID = 16
#: Steps of the composition through the morph (key frames at t = 0, 1/KEYS, ..., 1).
KEYS = 16
#: The key frames' times.
TIMES = np.linspace(0.0, 1.0, KEYS + 1)


def _subsampled(rings):
    """Indices of about MAP_VERTICES vertices spread evenly over the rings (at least 3 a ring), and their offsets."""
    rings = np.asarray(rings, np.int64)
    counts = np.diff(rings)
    share = np.maximum(3, np.round(MAP_VERTICES * counts / counts.sum())).astype(np.int64)
    share = np.minimum(share, counts)
    keep = [a + np.unique(np.linspace(0, n, k, endpoint=False).astype(np.int64)) for a, n, k in zip(rings, counts, share)]
    return np.concatenate(keep), np.concatenate([[0], np.cumsum([len(k) for k in keep])])


def _live(polygon, rings):
    """The rings of ``polygon`` that have an area (a part not there is a point): (vertex indices, offsets)."""
    counts = np.diff(rings)
    live = (counts >= 3) & (np.abs(ring_areas(polygon[None], rings)[0]) > 1e-6)
    keep = [np.arange(a, b) for a, b, alive in zip(rings[:-1], rings[1:], live) if alive]
    return (np.concatenate(keep) if keep else np.arange(0)), np.concatenate([[0], np.cumsum(counts[live])])


def _extension(points, frame, picture, rings, nearest):
    """Where ``points`` (P, 2) near or outside ``frame`` come from in ``picture`` (both (n, 2), vertex k to vertex k):
    the point of the picture's polygon that corresponds to the nearest point of the frame's boundary, plus the
    offset from there turned and scaled as that edge is (so exact on the boundary, a similarity beside it).
    ``nearest``: the index of each point's nearest vertex of ``frame``."""
    a, b, u, foot = nearest_edges(points, frame, nearest, rings)
    e = frame[b] - frame[a]
    e = e[:, 0] + 1j * e[:, 1]
    g = picture[:, 0] + 1j * picture[:, 1]
    ge = g[b] - g[a]
    turn = np.where(np.abs(e) > 1e-12, ge / np.where(np.abs(e) > 1e-12, e, 1.0), 1.0)
    value = g[a] + u * ge + turn * ((points[:, 0] - foot[:, 0]) + 1j * (points[:, 1] - foot[:, 1]))
    return np.c_[value.real, value.imag]


class _Grid:
    """A map sampled every ``step`` units from ``origin``: values (ny, nx, 2), read bilinearly anywhere (clamped)."""

    def __init__(self, origin, step, values):
        self.origin, self.step, self.values = np.asarray(origin, float), float(step), values

    @staticmethod
    def points_over(lower, upper, step, margin=4):
        """The grid points covering the box lower-upper with ``margin`` cells around it: (origin, (ny, nx), points)."""
        origin = np.floor(np.asarray(lower) / step - margin) * step
        nx, ny = (np.ceil((np.asarray(upper) - origin) / step).astype(int) + margin + 1)
        gx, gy = np.meshgrid(origin[0] + step * np.arange(nx), origin[1] + step * np.arange(ny))
        return origin, (ny, nx), np.c_[gx.ravel(), gy.ravel()]

    def __call__(self, points):
        u = (np.asarray(points) - self.origin) / self.step
        ny, nx = self.values.shape[:2]
        u[:, 0] = np.clip(u[:, 0], 0, nx - 1)
        u[:, 1] = np.clip(u[:, 1], 0, ny - 1)
        i0 = np.minimum(u.astype(np.int64), [nx - 2, ny - 2])
        f = u - i0
        v = self.values
        a, b = v[i0[:, 1], i0[:, 0]], v[i0[:, 1], i0[:, 0] + 1]
        c, d = v[i0[:, 1] + 1, i0[:, 0]], v[i0[:, 1] + 1, i0[:, 0] + 1]
        fx, fy = f[:, :1], f[:, 1:]
        return (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy


class TransitionMaps:
    """The maps of one transition's frames (at one level) to its source and target pictures, composed through key frames.

    A point of a frame (inside it, or beside its outline) takes one mean value step to the nearest
    key frame on the picture's side and is carried from there by that key frame's map (a grid).
    Each key frame's grid is made alike from the key frame before it, for its points inside; its
    points beside the outline (which the points near the outline are interpolated from) come from
    beside the picture's own outline (:func:`_extension`), so that the error of one grid is not
    carried into the next where the shape is thin.

    Parameters
    ----------
    keys : ndarray of shape (K, n, 2)
        The transition's frames at ``times``, in the pictures' coordinates: the first is the source's
        curve, the last the target's.
    times : ndarray of shape (K,)
        From 0 to 1, increasing.
    rings : ndarray, optional
        The ring offsets of the frames (one ring when None).
    step : float, optional, keyword-only
        The spacing of the key frames' grids, in the pictures' pixels (by default a 32nd of the frames'
        extent, from 8 to :data:`KEY_GRID`).

    Examples
    --------
    A square that moves right by 10 pixels: a point of the frame at t = 0.5 comes from 5 pixels to
    the left in the source picture and 5 to the right in the target's.

    >>> sq = np.array([[0., 0.], [20., 0.], [20., 20.], [0., 20.]])
    >>> times = np.linspace(0, 1, 5)
    >>> maps = TransitionMaps(sq + 10 * times[:, None, None] * [1, 0], times)
    >>> src, tgt = maps.at(sq + [5., 0.], 0.5, np.array([[12., 7.], [30., 7.]]))
    >>> src.round(6).tolist(), tgt.round(6).tolist()
    ([[7.0, 7.0], [25.0, 7.0]], [[17.0, 7.0], [35.0, 7.0]])
    """

    def __init__(self, keys, times, rings=None, *, step=None):
        self.full = np.asarray(keys, np.float64)
        if step is None:  # KEY_GRID for shapes 512 pixels across and more, down to 8 for small ones
            extent = float(np.max(self.full.max(axis=(0, 1)) - self.full.min(axis=(0, 1))))
            step = float(np.clip(extent / 32, 8, KEY_GRID))
        self.rings = np.array([0, self.full.shape[1]]) if rings is None else np.asarray(rings, np.int64)
        self.keep, self.sub_rings = _subsampled(self.rings)
        self.keys, self.times, self.step = self.full[:, self.keep], np.asarray(times, np.float64), float(step)
        last = len(self.times) - 1
        self.folds = 0.0  # the largest share of a key frame's grid points inside it that touch a folded cell
        from concurrent.futures import ThreadPoolExecutor

        import scipy.spatial  # noqa: F401 - loaded here, not by both chains at once (see pipeline.harmonic.DiskMaps)

        with ThreadPoolExecutor(1, thread_name_prefix="pipeline-texture") as pool:  # the two chains side by side
            target = pool.submit(self._compose, range(last - 1, -1, -1), +1)  # key j's plane to the target picture
            self.to_source = self._compose(range(1, last + 1), -1)  # and to the source's
            self.to_target = target.result()

    def _coordinates(self, points, frame):
        """The mean value coordinates of ``points`` in ``frame`` (full; its live subsampled rings), and those rings."""
        sub = frame[self.keep]
        live, offsets = _live(sub, self.sub_rings)
        if len(points) == 0 or len(live) == 0:
            return None, live
        return mean_value_coordinates(points, sub[live], rings=offsets, dtype=np.float32), live

    def _carry(self, points, inside, band, frame, sides):
        """Where ``points`` of a plane whose curve is ``frame`` (full) come from in the pictures of ``sides``,
        each (key k, the grids toward that picture, the picture's end key): the inside ones through key k's grid,
        those of the ``band`` beside the outline by :func:`_extension`, the rest (unused) where they are."""
        from scipy.spatial import cKDTree

        lam, live = self._coordinates(points[inside], frame)
        near = points[band]
        nearest = cKDTree(frame).query(near)[1] if len(near) else np.zeros(0, np.int64)
        out = []
        for k, grids, end in sides:
            values = points.copy()
            values[band] = _extension(near, frame, self.full[end], self.rings, nearest)
            if lam is not None:
                there = (lam @ self.keys[k][live].astype(np.float32)).astype(np.float64)
                values[inside] = there if grids[k] is None else grids[k](there)
            out.append(values)
        return out

    def _compose(self, order, toward):
        """Grids of the maps from each key frame's plane to the picture at the end ``toward`` points away from."""
        end = order[0] + toward
        grids = {end: None}  # the end's own plane: the identity
        for j in order:
            frame = self.full[j]
            origin, shape, points = _Grid.points_over(frame.min(axis=0), frame.max(axis=0), self.step)
            inside, band = _inside(shape, origin, self.step, frame, self.rings)
            (values,) = self._carry(points, inside, band, frame, [(j + toward, grids, end)])
            grids[j] = _Grid(origin, self.step, values.reshape(shape + (2,)))
            if inside.any():
                folded = folded_cells(grids[j].values, inside.reshape(shape))
                self.folds = max(self.folds, float(folded.sum() / inside.sum()))
        return [grids[j] for j in sorted(grids)]

    def at(self, frame, t, points, used=None):
        """Where ``points`` (P, 2) of ``frame`` (n, 2), the frame at time ``t``, come from: (source, target), (P, 2) each.

        ``used``: the points computed (inside the frame or beside its outline, as :func:`_inside` finds
        them for grid points; by default all); the others stay where they are. Those beside the outline
        take the mean value step as well, which is smooth across it (the outline's extension, as the
        key frames have it, did a little worse there: more folds in scripts/texture_trial.py)."""
        frame = np.asarray(frame, np.float64)
        used = np.ones(len(points), bool) if used is None else used
        j = int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2))
        last = len(self.times) - 1
        return self._carry(points, used, np.zeros_like(used), frame,
                           [(j, self.to_source, 0), (j + 1, self.to_target, last)])


def preload():
    """Start loading scipy.spatial (for the key frames' nearest vertices, 0.12 s of a textured run's start) in a
    thread, beside the reading of the pictures. Not a daemon: the interpreter's exit waits for it, so that no exit
    cuts an import off midway (:func:`pipeline.__main__.leave` too)."""
    import importlib
    import sys
    import threading

    if "scipy.spatial" not in sys.modules:
        threading.Thread(target=importlib.import_module, args=("scipy.spatial",), name="pipeline-preload").start()


def frame_maps(maps, frame, t, box, to_pixels, *, grid=GRID, weights=False, drawn=None, coverage=None, wide=False):
    """For every output pixel of ``box``, where it comes from in the source and the target pictures.

    The map is computed on grid points every ``grid`` pixels and interpolated bilinearly between them by OpenCV's
    resize (grid point i at pixel ``(grid - 1) / 2 + grid * i`` of its row, where resize puts the centre of input
    pixel i; a power of two keeps its weights exact), or read through the disk at every pixel (:class:`DiskMaps`).

    Parameters
    ----------
    maps : TransitionMaps or pipeline.harmonic.DiskMaps
    frame : ndarray of shape (n, 2)
        The frame at time ``t``, in the pictures' coordinates.
    box : (x0, y0, x1, y1)
        The output pixels wanted (x1, y1 excluded).
    to_pixels : ndarray of shape (2, 3)
        The map from the pictures' coordinates to output pixels, a scale and a shift
        (:attr:`pipeline.render.Canvas.affine`).

    weights : bool, keyword-only
        Also return the source's weight at every pixel (:func:`fold_weights`), or None where neither map folds (at a
        pixel drawn, with ``drawn``; the weight is then ``1 - t`` everywhere).
    drawn : ndarray of shape (y1 - y0, x1 - x0), bool, optional, keyword-only
        The pixels drawn (the frame's coverage above 0): only folds there change the weights (a grid cell counts where
        its bilinear map folds at a pixel drawn, :func:`pipeline.folds.folded_cells`). By default every pixel counts.
    coverage : ndarray of shape (y1 - y0, x1 - x0), uint8, optional, keyword-only
        The frame's silhouette over the box: the maps through the disk are smoothed within it near the outline
        (:func:`pipeline.harmonic.smoothed`), and ``drawn`` is ``coverage > 0`` unless given.
    wide : bool, keyword-only
        Also return, for each map, its pixels (drawn, with ``drawn``) that span more than
        :data:`pipeline.warp.FOOTPRINT` of its picture's (:func:`pipeline.warp.wide_pixels`), none (``NARROW``) for
        the composed maps, which are read at one point a pixel all the same.

    Returns
    -------
    list
        The source's and the target's picture coordinates, (y1 - y0, x1 - x0, 2) float32 each; then, with ``weights``,
        the source's weight, and with ``wide``, the two maps' wide pixels (a list).
    """
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    drawn = _drawn((h, w), drawn, coverage)
    nx, ny = -(-w // grid) + 2, -(-h // grid) + 2  # one grid point before the box and enough after it
    first = np.array([x0, y0]) - grid + (grid - 1) / 2
    gx, gy = np.meshgrid(first[0] + grid * np.arange(nx, dtype=np.float64), first[1] + grid * np.arange(ny, dtype=np.float64))
    scale, shift = to_pixels[0, 0], to_pixels[:, 2]
    points = (np.c_[gx.ravel(), gy.ravel()] - shift) / scale
    frame = np.asarray(frame, np.float64)
    inside, band = _inside((ny, nx), first, grid, frame * scale + shift, maps.rings)
    used = inside | band

    if isinstance(maps, DiskMaps):
        out = _disk_maps(maps, frame, t, points.reshape(ny, nx, 2), (inside, band), grid, box, to_pixels, coverage)
        return _pixel_checks(out, t, drawn, weights, wide)
    coarse = [there.reshape(ny, nx, 2).astype(np.float32) for there in maps.at(frame, t, points, used)]
    out = [_upsampled(c, grid, w, h) for c in coarse]
    if weights:
        folded = [folded_cells(c, used.reshape(ny, nx), drawn=drawn, grid=grid) for c in coarse]
        a = fold_weights(None, None, None, t, folded=folded)
        out.append(None if a is None else _upsampled(a, grid, w, h))
    return out + [[NARROW, NARROW]] if wide else out  # the composed maps are read at one point a pixel


def _drawn(shape, drawn, coverage):
    """:func:`frame_maps`'s pixels drawn: ``drawn``, or ``coverage > 0``, or None, each checked to be the box's."""
    for name, given in (("drawn", drawn), ("coverage", coverage)):
        if given is not None and np.shape(given) != shape:
            raise ValueError(f"frame_maps: {name} must be the box's {shape[0]} x {shape[1]} pixels, got {np.shape(given)}")
    return np.asarray(coverage) > 0 if drawn is None and coverage is not None else drawn


def _pixel_checks(out, t, drawn, weights, wide):
    """:func:`frame_maps`'s maps through the disk ``out`` (two), with the fold weights from their pixels (the coarse grid
    samples them too sparsely) and their wide pixels, as asked, both from the same central differences."""
    diffs = [differences(m) for m in out] if weights or wide else None
    if weights:
        folded = [jacobian_folds(m, diffs=d) for m, d in zip(out, diffs)]
        out.append(fold_weights(None, None, None, t, folded=folded if drawn is None else [f & drawn for f in folded]))
    if wide:
        out.append([wide_pixels(m, drawn=drawn, diffs=d) for m, d in zip(out[:2], diffs)])
    return out


def _upsampled(coarse, grid, w, h):
    """A map on grid points every ``grid`` pixels, one before the box (:func:`frame_maps`), at the box's w x h pixels."""
    import cv2

    ny, nx = coarse.shape[:2]
    return cv2.resize(coarse, (nx * grid, ny * grid), interpolation=cv2.INTER_LINEAR)[grid : grid + h, grid : grid + w]


def _disk_maps(maps, frame, t, points, near, grid, box, to_pixels, coverage=None):
    """:func:`frame_maps` through the disk, from its grid ``points`` (ny, nx, 2) and which of them lie inside and
    beside the frame (``near``): the disk points upsampled (exact along the ring, :func:`pipeline.harmonic.sharpened`),
    each picture's table read at every pixel and smoothed (:func:`pipeline.harmonic.smoothed`, within ``coverage``
    near the outline)."""
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    ny, nx = points.shape[:2]
    inside, band = near
    uv, smooth, shape = maps.frame_disk(frame, points.reshape(-1, 2), inside, band, grid / to_pixels[0, 0])
    fine_uv = _upsampled(uv.reshape(ny, nx, 2).astype(np.float32), grid, w, h)
    if shape is not None:
        sharpened(fine_uv, shape, smooth.reshape(ny, nx), (inside | band).reshape(ny, nx), grid, (x0, y0), to_pixels)
    both = halves(smoothed(maps.lookup(fine_uv), fit=None if coverage is None else outline_fit(coverage)))
    if 0 < t < 1:
        return list(both)
    identity = _upsampled(points.astype(np.float32), grid, w, h)  # a picture's own map at its end
    return [identity, both[1]] if t <= 0 else [both[0], identity]


def _mix(maps, frame, t, pictures, box, to_pixels, grid, alpha):
    """The colours of ``box``: both pictures (or their pyramids) sampled (:func:`pipeline.warp.sample`) and cross-dissolved, by
    :func:`fold_weights` where a map folds at a pixel drawn (``alpha``, the box's coverage, above 0)."""
    if t <= 0 or t >= 1:  # one picture, its own map the identity
        src, tgt = frame_maps(maps, frame, t, box, to_pixels, grid=grid)
        return sample(pictures[0], src, wide=NARROW) if t <= 0 else sample(pictures[1], tgt, wide=NARROW)
    src, tgt, a, wide = frame_maps(maps, frame, t, box, to_pixels, grid=grid, weights=True, coverage=alpha, wide=True)
    first, second = (sample(p, m, wide=pixels) for p, m, pixels in zip(pictures, (src, tgt), wide))
    return cross_dissolve(first, second, t, a)


def textured(maps, frame, t, pictures, coverage, to_pixels, *, grid=None, background=None):
    """One textured frame: the source picture warped into ``frame``, cross-dissolved with the target's (where a
    map folds, the other picture takes its place: :func:`fold_weights`).

    Parameters
    ----------
    maps : TransitionMaps or pipeline.harmonic.DiskMaps
    frame : ndarray of shape (n, 2)
        The frame at time ``t`` (the source's weight ``1 - t``, the target's ``t``), in the pictures' coordinates.
    t : float
    pictures : (ndarray, ndarray), or their pyramids (:func:`pipeline.warp.pyramid`: squeezed pixels show means)
        The source and target pictures, (H', W', 4) uint8 RGBA (or RGB; contiguous), best :func:`pipeline.warp.bleed`
        first: their colours are drawn, not their alpha.
    coverage : ndarray of shape (H, W), uint8
        The frame's silhouette (:func:`pipeline.render.rasterize`): the result's alpha, the untextured one's.
    to_pixels : ndarray of shape (2, 3)
        The map from the pictures' coordinates to the output's pixels (:attr:`pipeline.render.Canvas.affine`).
    grid : int, optional, keyword-only
        The pixels between the points where the map is computed (:func:`frame_maps`): by default
        :data:`GRID`, and twice that for frames :data:`LARGE` pixels across and more.
    background : tuple, optional, keyword-only
        An RGB colour to draw the frame over (GIF, MP4: only the shape's box is blended).

    Returns
    -------
    ndarray of shape (H, W, 4), uint8
        Straight RGBA, the colour 0 where the alpha is; with ``background``, (H, W, 3) RGB.

    Examples
    --------
    At t = 0, a frame that is the source itself shows the source picture:

    >>> pic = np.zeros((32, 32, 4), np.uint8); pic[4:28, 4:28] = [200, 50, 10, 255]
    >>> sq = np.array([[3.5, 3.5], [27.5, 3.5], [27.5, 27.5], [3.5, 27.5]])
    >>> cov = np.zeros((32, 32), np.uint8); cov[4:28, 4:28] = 255
    >>> maps = TransitionMaps(np.stack([sq, sq]), np.array([0.0, 1.0]))
    >>> out = textured(maps, sq, 0.0, (pic, pic), cov, np.array([[1., 0., 0.], [0., 1., 0.]]))
    >>> out[10, 10].tolist(), out[1, 1].tolist()
    ([200, 50, 10, 255], [0, 0, 0, 0])
    """
    import cv2

    from .writers import colour_over, solid

    coverage = np.asarray(coverage, np.uint8)
    out = np.zeros(coverage.shape + (4,), np.uint8) if background is None else solid(coverage.shape, background)
    x, y, bw, bh = cv2.boundingRect(coverage)
    if bw == 0:
        return out
    if grid is None:
        grid = 2 * GRID if max(bw, bh) >= LARGE else GRID
    alpha = np.ascontiguousarray(coverage[y : y + bh, x : x + bw])
    rgb = _mix(maps, frame, t, pictures, (x, y, x + bw, y + bh), to_pixels, grid, alpha)
    rgb = cv2.cvtColor(rgb, cv2.COLOR_RGBA2RGB) if rgb.shape[2] == 4 else rgb
    if background is None:
        rgb = cv2.bitwise_and(rgb, rgb, mask=alpha)  # no colour where nothing is drawn
        out[y : y + bh, x : x + bw] = cv2.merge([rgb, alpha])
    else:
        out[y : y + bh, x : x + bw] = colour_over(rgb, alpha, background)
    return out


#: A transition of one ring whose composed maps fold in more than this share of a key frame's grid goes through the
#: disk. In scripts/texture_trial.py: spiral to circle 85% and spring to frog 27%, where the composed maps fold over
#: 1.3 to 1.6% seen; camel to horse 15% (0.22% seen, 0.01 through the disk, but README's camel-to-horse command
#: takes 3.5 s and 540 to 680 MB through it against 0.76 s and 170 MB), France to Germany 3%, star to circle 2%.
FOLDS = 0.2


def choose_maps(keys, rings=None):
    """The maps of a transition whose frames at :data:`TIMES` are ``keys`` (K, n, 2): its composed mean value maps
    (:class:`TransitionMaps`), or, for one ring where those fold much (:data:`FOLDS`), its maps through the disk
    (:class:`pipeline.harmonic.DiskMaps`, one to one but slower)."""
    maps = TransitionMaps(keys, TIMES, rings)
    if maps.folds > FOLDS and len(maps.rings) == 2:
        return DiskMaps(keys[[0, -1]], TIMES[[0, -1]], maps.rings)
    return maps


class Texture:
    """The textured drawing of a plan's frames: each key's picture, and the maps of each transition at each drawn level.

    The maps are made on first use from the plan's frames at the key times (:data:`KEYS` + 1 a
    transition), so a plan whose morphs settled into others needs a Texture of its own.

    Parameters
    ----------
    plan : pipeline.plan.Plan
    pictures : list of ndarray
        Each key shape's picture, (H, W, 4) uint8 RGBA (:func:`pipeline.images.read_picture`).
    """

    def __init__(self, plan, pictures):
        self.plan = plan
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(2, thread_name_prefix="pipeline-bleed") as pool:  # OpenCV lets go of the GIL
            self.pictures = list(pool.map(lambda p: pyramid(bleed(p)), pictures))
            # the colours spread beyond the masks, RGBA (:func:`pipeline.warp.warp`), and halved (:func:`pipeline.warp.sample`)
        self._maps = {}

    def maps(self, transition, k):
        """The maps of ``transition`` at the plan's k-th drawn level (:func:`choose_maps`; those of the last two
        transitions drawn are kept: frames come transition by transition, so memory does not grow with the keys)."""
        maps = self._maps.get((transition, k))
        if maps is None:
            if len({i for i, _ in self._maps} - {transition}) >= 2:
                oldest = next(iter(self._maps))[0]
                self._maps = {key: m for key, m in self._maps.items() if key[0] != oldest}
            maps = choose_maps(self.plan.level_views(self.plan.frames(transition, TIMES))[k], self.plan.level_rings()[k])
            self._maps[(transition, k)] = maps
        return maps

    def prepare(self, index, levels):
        """Make the maps output frame ``index`` needs at each of its ``levels`` drawn levels now (so that threads
        drawing frames side by side only read them)."""
        for k in range(levels):
            self.maps(int(self.plan.transition[index]), k)

    def draw(self, index, k, frame, coverage, canvas, *, background=None):
        """Output frame ``index`` at the k-th drawn level, ``frame`` its points there and ``coverage`` its silhouette
        on ``canvas``: (H, W, 4) uint8 straight RGBA, or (H, W, 3) RGB over ``background`` (:func:`textured`)."""
        i = int(self.plan.transition[index])
        return textured(self.maps(i, k), frame, float(self.plan.t[index]), self.pictures[i : i + 2], coverage,
                        canvas.affine, background=background)
