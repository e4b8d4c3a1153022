"""Where the maps of a textured morph fold, and the cross-dissolve's weights there (numpy, OpenCV).

A frame of a textured morph shows the source picture through one map and the target picture
through another (:mod:`pipeline.texture`), weighted ``1 - t`` and ``t``. Where one map folds (a cell of
its grid turned over, or a pixel whose Jacobian is not positive) and the other does not, the other
picture takes the place (:func:`fold_weights`, :func:`pixel_fold_weights`), so that a folded picture
is not seen where a whole one can be.

Maps are arrays (..., 2) of picture coordinates (x, y) sampled on a grid or at every pixel, in scan
order; a cell's corners are a b / c d.
"""

import numpy as np

__all__ = ["folded_cells", "fold_weights", "pixel_fold_weights"]


def folded_cells(coarse, used):
    """Which grid points of a map sampled on a grid (ny, nx, 2) touch a folded cell: one of whose four corner
    triangles turns the other way (cells with a corner not ``used`` do not count)."""
    a, b, c, d = coarse[:-1, :-1], coarse[:-1, 1:], coarse[1:, :-1], coarse[1:, 1:]  # corners: a b / c d

    def turn(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    bad = (turn(a, b, c) <= 0) | (turn(b, d, a) <= 0) | (turn(d, c, b) <= 0) | (turn(c, a, d) <= 0)
    bad &= used[:-1, :-1] & used[:-1, 1:] & used[1:, :-1] & used[1:, 1:]
    out = np.zeros(used.shape, bool)
    out[:-1, :-1] |= bad
    out[:-1, 1:] |= bad
    out[1:, :-1] |= bad
    out[1:, 1:] |= bad
    return out


def fold_weights(source, target, used, t, *, folded=None):
    """The source picture's weight at each grid point of a frame whose maps fold somewhere, or None where neither does.

    The cross-dissolve weighs the source ``1 - t`` and the target ``t``; where one map folds (a grid
    cell turned over) and the other does not, the one that does not takes that place's whole weight,
    so that what is seen there is never a folded picture while the other is whole. Where both fold,
    the weights stay ``1 - t`` and ``t``. The change is spread over a cell on each side (a 3 x 3
    mean), so that no seam shows.

    Parameters
    ----------
    source, target : ndarray of shape (ny, nx, 2)
        The maps on the grid.
    used : ndarray of shape (ny, nx), bool
        The grid points inside the frame or beside its outline (the others are not drawn).
    t : float
    folded : (ndarray, ndarray), optional, keyword-only
        Where each map folds, (ny, nx) bool each, if known (:func:`pixel_fold_weights`; ``used`` unused then).

    Returns
    -------
    ndarray of shape (ny, nx), float32, or None
    """
    import cv2

    folded = [folded_cells(m, used) for m in (source, target)] if folded is None else folded
    if not (folded[0].any() or folded[1].any()):
        return None
    a = np.full(folded[0].shape, 1.0 - t, np.float32)
    a[folded[1] & ~folded[0]] = 1.0  # only the target's map folds there: the source alone
    a[folded[0] & ~folded[1]] = 0.0
    if 0.0 < t < 1.0:
        a = cv2.blur(a, (3, 3), borderType=cv2.BORDER_REPLICATE)
    return a


def pixel_fold_weights(source, target, t):
    """:func:`fold_weights` from the maps at every pixel (h, w, 2) each, a map folded where its Jacobian (central
    differences) is not positive: the maps through the disk are one to one, but squeeze a picture into stripes
    thinner than a pixel in places, and there the other picture is shown. (h, w) float32, or None."""
    import cv2

    def folded(m):  # and the pixels beside, so that the 3 x 3 mean leaves a folded pixel's weight whole
        dx, dy = (cv2.Sobel(m, cv2.CV_32F, i, 1 - i, ksize=1, borderType=cv2.BORDER_REPLICATE) for i in (1, 0))
        bad = (dx[..., 0] * dy[..., 1] - dy[..., 0] * dx[..., 1] <= 0).astype(np.uint8)
        return cv2.dilate(bad, np.ones((3, 3), np.uint8)).astype(bool)

    return fold_weights(source, target, None, t, folded=(folded(source), folded(target)))
