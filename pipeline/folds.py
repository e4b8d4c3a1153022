"""Where the maps of a textured morph fold, and the cross-dissolve's weights there (numpy, OpenCV).

A frame of a textured morph shows the source picture through one map and the target picture
through another (:mod:`pipeline.texture`), weighted ``1 - t`` and ``t``. Where one map folds (a cell of
its grid turned over at a pixel drawn, or a pixel whose Jacobian is not positive) and the other does
not, the other picture takes the place (:func:`fold_weights`, :func:`pixel_fold_weights`), so that a
folded picture is not seen where a whole one can be. Folds beyond the frame's silhouette are not
drawn and change nothing: on France to Germany at 8192 points, 13% of the grid's points touched a
cell of the source's map turned over at t = 0.5, but 45 of the 39,000 pixels where those cells
fold lay inside the silhouette.

Maps are arrays (..., 2) of picture coordinates (x, y) sampled on a grid or at every pixel, in scan
order; a cell's corners are a b / c d.
"""

import numpy as np

__all__ = ["folded_cells", "differences", "as_complex", "jacobian_folds", "fold_weights", "pixel_fold_weights",
           "cross_dissolve", "STRIP"]

#: Rows of the strips in which :func:`cross_dissolve` blends by the fold weights, each strip over the columns where
#: they are not 1 - t (a blend by weights at every pixel took 2.2 ms at 760 x 1000, against 0.35 at 1 - t).
STRIP = 32


def folded_cells(coarse, used, *, drawn=None, grid=None):
    """Which grid points of a map sampled on a grid (ny, nx, 2) touch a folded cell: one of whose four corner
    triangles turns the other way (cells with a corner not ``used`` do not count).

    With ``drawn`` and ``grid`` (keyword-only; (h, w) bool, the pixels of the map upsampled by ``grid``
    as :func:`pipeline.texture.frame_maps` upsamples it, grid point (i, j) at pixel
    ``(grid * (i - 1) + (grid - 1) / 2, grid * (j - 1) + (grid - 1) / 2)``), a cell counts only where its bilinear
    map folds at a pixel drawn. Within a cell, that map ``f = a + B u + C v + E u v`` (corners a b / c d,
    ``B = b - a``, ``C = c - a``, ``E = a - b - c + d``) has the Jacobian ``B x C + u (B x E) + v (E x C)``,
    affine in (u, v) since ``E x E = 0``: a cell folds somewhere just where a corner triangle turns over,
    and its Jacobian at each pixel is exact.

    Examples
    --------
    Two grid points moved left of their left neighbours fold the cells between those columns; drawn
    only away from them, nothing counts:

    >>> ys, xs = np.mgrid[0:5, 0:5].astype(np.float32)
    >>> m = np.stack([xs, ys], -1) * 4
    >>> m[2:4, 3, 0] = 6.0  # x = 12 moved to 6, left of the column at 8
    >>> used = np.ones((5, 5), bool)
    >>> drawn = np.zeros((12, 12), bool)
    >>> int(folded_cells(m, used).sum()), int(folded_cells(m, used, drawn=drawn, grid=4).sum())
    (8, 0)
    >>> drawn[6:8, 6:8] = True  # pixels of the cell between rows 2, 3 and columns 2, 3
    >>> found = folded_cells(m, used, drawn=drawn, grid=4)
    >>> bool(found[2:4, 2:4].all()), int(found.sum())
    (True, 4)
    """
    bad = _turned(coarse, used)
    if drawn is not None:
        if grid is None:
            raise ValueError("folded_cells: the pixels drawn need the grid's spacing in pixels (grid=...)")
        bad = _folded_where_drawn(np.asarray(coarse, np.float64), bad, drawn, grid)
    out = np.zeros(used.shape, bool)
    out[:-1, :-1] |= bad
    out[:-1, 1:] |= bad
    out[1:, :-1] |= bad
    out[1:, 1:] |= bad
    return out


def _turned(coarse, used):
    """Which cells of a map on a grid (ny, nx, 2) turn over somewhere (a corner triangle turned), of those whose
    four corners are ``used``: (ny - 1, nx - 1) bool."""
    a, b, c, d = coarse[:-1, :-1], coarse[:-1, 1:], coarse[1:, :-1], coarse[1:, 1:]  # corners: a b / c d

    def turn(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    bad = (turn(a, b, c) <= 0) | (turn(b, d, a) <= 0) | (turn(d, c, b) <= 0) | (turn(c, a, d) <= 0)
    return bad & used[:-1, :-1] & used[:-1, 1:] & used[1:, :-1] & used[1:, 1:]


def _folded_where_drawn(coarse, bad, drawn, grid):
    """Of the cells ``bad`` (:func:`_turned`), those whose bilinear map's Jacobian is not positive at a pixel
    ``drawn`` (:func:`folded_cells`)."""
    ny, nx = coarse.shape[:2]
    h, w = drawn.shape
    iy, ix = np.nonzero(bad)
    out = np.zeros(bad.shape, bool)
    if len(iy) == 0:
        return out
    a, b, c, d = coarse[iy, ix], coarse[iy, ix + 1], coarse[iy + 1, ix], coarse[iy + 1, ix + 1]
    bb, cc, ee = b - a, c - a, a - b - c + d

    def cross(p, q):
        return (p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0])[:, None, None]

    half = grid // 2  # cell (i, j) starts at pixel grid * i + grid // 2 of the padded map
    f = (np.arange(grid) + half + 0.5 - grid / 2) / grid  # the pixels' places within a cell: (k + 1/2) / grid, or k /
    # grid for an odd grid (OpenCV's resize puts output pixel p at input (p + 1/2) / grid - 1/2)
    det = cross(bb, cc) + cross(bb, ee) * f[None, None, :] + cross(ee, cc) * f[:, None]  # (cells, v, u)
    padded = np.zeros((grid * ny, grid * nx), bool)  # the upsampled map's pixels, the box from (grid, grid)
    padded[grid : grid + h, grid : grid + w] = drawn
    cells = padded[half : half + grid * (ny - 1), half : half + grid * (nx - 1)].reshape(ny - 1, grid, nx - 1, grid)
    out[iy, ix] = ((det <= 0) & cells[iy, :, ix, :]).any(axis=(1, 2))
    return out


def fold_weights(source, target, used, t, *, folded=None):
    """The source picture's weight at each grid point of a frame whose maps fold somewhere, or None where neither does.

    The cross-dissolve weighs the source ``1 - t`` and the target ``t``; where one map folds (a grid
    cell turned over) and the other does not, the one that does not takes that place's whole weight,
    so that what is seen there is never a folded picture while the other is whole. Where both fold,
    the weights stay ``1 - t`` and ``t``. The places are widened by a grid point and the change is
    spread over one more on each side (a 3 x 3 mean), so that no seam shows and a folded place keeps
    its whole weight; at a point where one map alone folds, the other has the whole weight whatever folds
    beside it (the spring's and the frog's maps both fold in the outline's rim, and the frog's a pixel deeper).

    Parameters
    ----------
    source, target : ndarray of shape (ny, nx, 2)
        The maps on the grid.
    used : ndarray of shape (ny, nx), bool
        The grid points inside the frame or beside its outline (the others are not drawn).
    t : float
    folded : (ndarray, ndarray), optional, keyword-only
        Where each map folds, (ny, nx) bool each, if known (:func:`folded_cells` with the pixels drawn,
        :func:`jacobian_folds` at every pixel; the maps and ``used`` unused then).

    Returns
    -------
    ndarray of shape (ny, nx), float32, or None
    """
    import cv2

    folded = [folded_cells(m, used) for m in (source, target)] if folded is None else folded
    if not (folded[0].any() or folded[1].any()):
        return None
    kernel = np.ones((3, 3), np.uint8)
    wide = [cv2.dilate(f.view(np.uint8), kernel).view(bool) for f in folded]
    a = np.full(folded[0].shape, 1.0 - t, np.float32)
    a[wide[1] & ~wide[0]] = 1.0  # only the target's map folds there: the source alone
    a[wide[0] & ~wide[1]] = 0.0
    if 0.0 < t < 1.0:
        a = cv2.blur(a, (3, 3), borderType=cv2.BORDER_REPLICATE)
    a[folded[1] & ~folded[0]] = 1.0  # and so, whatever folds beside it, at each point where one map alone folds
    a[folded[0] & ~folded[1]] = 0.0
    return a


def differences(mapping):
    """A map at every pixel (h, w, 2) float32's central differences along x and along y (twice its slopes; OpenCV's
    Sobel of 3 taps, the edge replicated): (h, w, 2) float32 each."""
    import cv2

    return tuple(cv2.Sobel(mapping, cv2.CV_32F, i, 1 - i, ksize=1, borderType=cv2.BORDER_REPLICATE) for i in (1, 0))


def jacobian_folds(mapping, *, diffs=None):
    """Where a map at every pixel (h, w, 2) float32 folds: its Jacobian (central differences, the edge
    replicated; ``diffs``, keyword-only: :func:`differences` if known) not positive, (h, w) bool."""
    dx, dy = (as_complex(d) for d in (differences(mapping) if diffs is None else diffs))
    return (np.conj(dx) * dy).imag <= 0  # dx_x dy_y - dx_y dy_x


def as_complex(vectors):
    """Vectors (..., 2) float32 as complex64 (...), x the real part (a view where they are contiguous): numpy's complex
    products and moduli run on them in one pass, twice as fast as on the strided coordinates."""
    return np.ascontiguousarray(vectors, np.float32).view(np.complex64)[..., 0]


def pixel_fold_weights(source, target, t):
    """:func:`fold_weights` from the maps at every pixel (h, w, 2) each, a map folded where its Jacobian
    (:func:`jacobian_folds`) is not positive: the maps through the disk are one to one, but squeeze a picture into
    stripes thinner than a pixel in places, and there the other picture is shown. (h, w) float32, or None."""
    return fold_weights(None, None, None, t, folded=[jacobian_folds(m) for m in (source, target)])


def cross_dissolve(first, second, t, weights=None):
    """The cross-dissolve of two warped pictures (h, w, C) uint8: ``first`` weighted ``1 - t``, ``second`` ``t``, or
    by the source's ``weights`` (h, w) float32 (:func:`fold_weights`) where they are not ``1 - t``, strip by strip
    (:data:`STRIP` rows). (h, w, C) uint8.

    Examples
    --------
    >>> a, b = np.full((4, 4, 3), 200, np.uint8), np.full((4, 4, 3), 100, np.uint8)
    >>> weights = np.full((4, 4), 0.5, np.float32); weights[0, 0] = 1.0
    >>> out = cross_dissolve(a, b, 0.5, weights)
    >>> int(out[0, 0, 0]), int(out[3, 3, 0])
    (200, 150)
    """
    import cv2

    out = cv2.addWeighted(first, 1.0 - t, second, t, 0.0)
    if weights is None:
        return out
    changed = (cv2.absdiff(weights, 1.0 - t) > 1e-4).view(np.uint8)
    for y in range(0, changed.shape[0], STRIP):
        x0, y0, w, h = cv2.boundingRect(changed[y : y + STRIP])
        if w:
            rows, cols = slice(y + y0, y + y0 + h), slice(x0, x0 + w)
            a = weights[rows, cols]
            out[rows, cols] = cv2.blendLinear(first[rows, cols], second[rows, cols], a, 1.0 - a)
    return out
