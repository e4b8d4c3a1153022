"""The interior map of a textured morph: where each pixel of a frame's shape comes from in a picture (numpy, OpenCV).

The boundary correspondence of the morph is dense (vertex k of every frame is vertex k of source and
target), so the inside follows from it: a pixel x inside a frame's polygon F has mean value
coordinates lambda_i(x) with respect to F (Floater 2003; Hormann and Floater 2006 for any simple
polygon), and comes from the point ``sum_i lambda_i(x) S_i`` of the source picture, S the source
polygon (the same for the target). The coordinates reproduce affine maps exactly (an F that is an
affine image of S maps every pixel by that affine map), interpolate the polygon's vertices, and are
smooth inside.

Cost: the coordinates are computed for a subsampled polygon (about :data:`MAP_VERTICES` vertices at
fixed indices, the same in every frame) on a grid every :data:`GRID` pixels, and the map is
interpolated between grid points (OpenCV's resize), then the pictures are resampled by it
(``cv2.remap``). Colours are premultiplied by their alpha before the resampling, so that edges get
no dark fringe.

Polygons follow the package's convention (``(n, 2)`` float64, closed, last vertex not repeated, in
the picture's pixel coordinates with pixel (r, c) centred at (c, r)); the orientation does not
matter.
"""

import numpy as np

__all__ = ["mean_value_coordinates", "interior_map", "warp_picture", "bleed", "textured_frame", "MAP_VERTICES", "GRID"]

#: Vertices of the subsampled polygons the map is computed for.
MAP_VERTICES = 128
#: Pixels between the grid points where the map is computed exactly.
GRID = 8
#: Grid points whose coordinates are computed at once.
CHUNK = 1024


def mean_value_coordinates(points, polygon):
    """The mean value coordinates of ``points`` (P, 2) with respect to ``polygon`` (n, 2): (P, n), rows summing to 1.

    The weight of vertex i at x is ``(tan(a_{i-1} / 2) + tan(a_i / 2)) / |v_i - x|``, a_i the signed angle at
    x from v_i to v_{i+1} (Hormann and Floater 2006: positive inside a convex polygon, and well defined
    inside any simple one). ``tan(a / 2)`` is ``(|d_i| |d_{i+1}| - d_i . d_{i+1}) / (d_i x d_{i+1})``, with
    no trigonometry. A point on a vertex gets that vertex's weight 1; a point on an edge, the edge's
    linear weights.

    Examples
    --------
    The centre of a square weighs its four corners alike, and a point an affine map moves is moved by
    the same map of the coordinates:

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
    d = polygon[None, :, :] - points[:, None, :]  # (P, n, 2)
    r = np.hypot(d[..., 0], d[..., 1])
    d_next, r_next = np.roll(d, -1, axis=1), np.roll(r, -1, axis=1)
    cross = d[..., 0] * d_next[..., 1] - d[..., 1] * d_next[..., 0]
    dot = (d * d_next).sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        half = (r * r_next - dot) / cross  # tan(a_i / 2)
        w = (np.roll(half, 1, axis=1) + half) / r
        lam = w / w.sum(axis=1, keepdims=True)
    bad = ~np.isfinite(lam).all(axis=1)
    if bad.any():  # on the boundary (or numerically so): the boundary's own linear weights
        lam[bad] = _on_boundary(points[bad], polygon)
    return lam


def _on_boundary(points, polygon):
    """Linear weights along the nearest edge (points on, or within rounding of, the polygon)."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    ab = b - a
    t = np.clip((((points[:, None, :] - a) * ab).sum(-1)) / np.maximum((ab * ab).sum(-1), 1e-300), 0.0, 1.0)
    near = points[:, None, :] - (a + t[..., None] * ab)
    k = np.argmin((near * near).sum(-1), axis=1)
    lam = np.zeros((len(points), len(polygon)))
    rows = np.arange(len(points))
    tk = t[rows, k]
    lam[rows, k] += 1.0 - tk
    lam[rows, (k + 1) % len(polygon)] += tk
    return lam


def _subsampled(n):
    """Indices of about MAP_VERTICES vertices of an n-gon, spread evenly, the same for every frame."""
    return np.unique(np.linspace(0, n, min(n, MAP_VERTICES), endpoint=False).astype(np.int64))


def interior_map(frame, source, shape, *, grid=GRID):
    """For every pixel of a picture of ``shape`` (H, W), where it comes from: (H, W, 2) float32 (x, y).

    ``frame`` and ``source`` are corresponding polygons (n, 2) (vertex k of one is vertex k of the
    other): the frame's in the picture, the source's in its own picture. The map is the mean value
    map of the subsampled frame polygon onto the subsampled source polygon, computed on a grid every
    ``grid`` pixels and interpolated bilinearly between (OpenCV's remap of the grid itself). ``grid``
    is a power of two up to 32: OpenCV interpolates in steps of 1/32, which then land on the pixels.

    Examples
    --------
    A frame that is the source moved by (5, 3): every pixel comes from 5 to the left and 3 up.

    >>> src = np.array([[10., 10.], [40., 12.], [35., 40.], [12., 30.]])
    >>> m = interior_map(src + [5., 3.], src, (48, 64))
    >>> bool(np.allclose(m[20, 25], [20., 17.], atol=1e-4))
    True
    """
    import cv2

    if grid not in (1, 2, 4, 8, 16, 32):
        raise ValueError(f"grid must be a power of two up to 32, got {grid!r}")
    keep = _subsampled(len(frame))
    f, s = np.asarray(frame, np.float64)[keep], np.asarray(source, np.float64)[keep]
    h, w = int(shape[0]), int(shape[1])
    ny, nx = (h - 1) // grid + 2, (w - 1) // grid + 2  # grid points every `grid` pixels, one beyond the last
    gx, gy = np.meshgrid(np.arange(nx) * float(grid), np.arange(ny) * float(grid))
    points = np.c_[gx.ravel(), gy.ravel()]
    lo, hi = f.min(axis=0) - grid, f.max(axis=0) + grid  # the cells the frame's pixels interpolate from
    near = np.flatnonzero(np.all((points >= lo) & (points <= hi), axis=1))
    coarse = np.zeros((ny * nx, 2), np.float32)  # far from the frame: never inside it
    for i in range(0, len(near), CHUNK):  # chunks of coordinates that stay in the cache
        at = near[i : i + CHUNK]
        coarse[at] = mean_value_coordinates(points[at], f) @ s
    coarse = coarse.reshape(ny, nx, 2)
    if grid == 1:
        return np.ascontiguousarray(coarse[:h, :w])
    px = np.arange(w, dtype=np.float32) / grid
    py = np.arange(h, dtype=np.float32) / grid
    mx, my = np.meshgrid(px, py)
    return cv2.remap(coarse, mx, my, interpolation=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def warp_picture(picture, mapping, *, premultiplied=True):
    """``picture`` (H', W', C) uint8 with alpha last (RGBA), resampled at ``mapping`` (H, W, 2): (H, W, C) float32,
    bilinear, zero outside the picture; ``premultiplied``: its colours times alpha / 255 first (no dark
    fringe where alpha falls off), else as they are (a :func:`bleed` picture)."""
    import cv2

    pic = np.asarray(picture, dtype=np.float32)
    pre = pic.copy()
    if premultiplied:
        pre[..., :-1] *= pic[..., -1:] / 255.0
    return cv2.remap(pre, mapping[..., 0], mapping[..., 1], interpolation=cv2.INTER_LINEAR,
                     borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def bleed(picture):
    """The picture with every pixel outside its mask (alpha 0) given the colour of the nearest pixel
    inside, its alpha kept: a warp that samples just outside a shape's edge then finds the shape's
    colour, not the background's (no fringe)."""
    import cv2

    pic = np.asarray(picture, np.uint8)
    outside = (pic[..., 3] == 0).astype(np.uint8)
    if not outside.any() or outside.all():
        return pic.copy()
    _, labels = cv2.distanceTransformWithLabels(outside, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_PIXEL)
    inside = np.flatnonzero(outside.ravel() == 0)  # labels number the zero pixels (inside) in scan order
    nearest = inside[labels.ravel() - 1]
    out = pic.reshape(-1, 4).copy()
    out[:, :3] = out[nearest, :3]
    return out.reshape(pic.shape)


def textured_frame(frame, source, target, pictures, t, shape, *, coverage=None, grid=GRID):
    """One textured frame: the source picture warped into ``frame``, cross-dissolved with the target's.

    Parameters
    ----------
    frame, source, target : ndarray of shape (n, 2)
        Corresponding polygons: the frame's in this picture, the source's and the target's in their
        pictures.
    pictures : (ndarray, ndarray)
        The source and target pictures, (H', W', 4) uint8 RGBA (:func:`pipeline.images.read_picture`),
        best :func:`bleed` once beforehand.
    t : float
        The time: the source's weight is ``1 - t``, the target's ``t``.
    shape : tuple
        The frame's (H, W).
    coverage : ndarray of shape (H, W), optional
        The frame's silhouette (0..255, as :func:`pipeline.render.rasterize` draws it): the result's
        alpha, so that a textured frame has the very silhouette of the untextured one. When None, the
        warped pictures' own alpha.

    Returns
    -------
    ndarray of shape (H, W, 4), uint8
        Straight (not premultiplied) RGBA.

    Examples
    --------
    At t = 0, a frame that is the source itself shows the source picture:

    >>> pic = np.zeros((32, 32, 4), np.uint8); pic[4:28, 4:28] = [200, 50, 10, 255]
    >>> sq = np.array([[3.5, 3.5], [27.5, 3.5], [27.5, 27.5], [3.5, 27.5]])
    >>> out = textured_frame(sq, sq, sq, (pic, pic), 0.0, (32, 32))
    >>> out[10, 10].tolist(), out[1, 1].tolist()
    ([200, 50, 10, 255], [0, 0, 0, 0])
    """
    mix = np.zeros(tuple(shape) + (4,), np.float32)
    straight = coverage is not None  # the silhouette given: the (bled) colours as they are, its alpha the coverage
    for weight, poly, picture in ((1.0 - t, source, pictures[0]), (t, target, pictures[1])):
        if weight > 0:
            warped = warp_picture(picture, interior_map(frame, poly, shape, grid=grid), premultiplied=not straight)
            mix += np.float32(weight) * warped
    if straight:
        rgb, a = mix[..., :3], np.asarray(coverage, np.float32)
    else:
        alpha = mix[..., 3:]
        with np.errstate(divide="ignore", invalid="ignore"):
            rgb = np.where(alpha > 0, mix[..., :3] * (255.0 / alpha), 0.0)  # un-premultiplied
        a = alpha[..., 0]
    return np.clip(np.round(np.concatenate([rgb, a[..., None]], axis=-1)), 0, 255).astype(np.uint8)
