"""Assertions for tests of code that produces contours (``ndarray (N, 2)``, last vertex not repeated), and a
checkerboard to see whether textured frames keep each of its cells whole (:func:`torn_cells`).

Maps are arrays (h, w, 2) float32 of picture coordinates (x, y), one a pixel of a frame
(:func:`pipeline.texture.frame_maps`); pixel i of a picture is the square from i - 1/2 to i + 1/2.
"""

from typing import NamedTuple

import numpy as np

__all__ = ["assert_contours_equal", "checkerboard", "cell_ids", "shows", "cell_pieces", "torn_cells", "picture_pieces",
           "drawn_cells", "DrawnCells", "CELL", "SHOWN", "APART"]

#: The checkerboard's cells, in pixels of the picture.
CELL = 14
#: A pixel shows its cell's own colour when within this of it in every channel (:func:`shows`).
SHOWN = 6
#: A pair's target cells are numbered as if this far from its source's (a whole number of cells: the same squares).
APART = CELL * 8192


def assert_contours_equal(actual, expected, *, atol=0.0, rtol=0.0, cyclic=False):
    """Assert that two contours (or stacks of frames) are equal within ``atol + rtol * size``.

    Parameters
    ----------
    actual, expected : array_like of shape (..., N, 2)
    atol : float, keyword-only
        Absolute tolerance on each vertex's distance.
    rtol : float, keyword-only
        Tolerance relative to the bounding-box diagonal of ``expected``.
    cyclic : bool, keyword-only
        Accept any cyclic shift of the vertices (same order).

    Examples
    --------
    >>> sq = np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]])
    >>> assert_contours_equal(np.roll(sq, 1, axis=0), sq, cyclic=True)
    """
    __tracebackhide__ = True
    a = np.asarray(actual, dtype=np.float64)
    b = np.asarray(expected, dtype=np.float64)
    if a.shape != b.shape:
        raise AssertionError(f"contours differ in shape: {a.shape} and {b.shape}")
    span = b.reshape(-1, 2).max(axis=0) - b.reshape(-1, 2).min(axis=0)
    tol = atol + rtol * float(np.hypot(*span))
    shifts = range(a.shape[-2]) if cyclic else [0]
    best = None
    for s in shifts:
        err = float(np.hypot(*(np.roll(a, -s, axis=-2) - b).reshape(-1, 2).T).max(initial=0.0))
        if err <= tol:
            return
        best = err if best is None else min(best, err)
    raise AssertionError(f"contours differ by up to {best:.3g}, more than the tolerance {tol:.3g}")


def checkerboard(shape, *, seed=0):
    """A checkerboard picture over ``shape`` (h, w), cells of :data:`CELL` pixels, one random colour a cell.

    Returns
    -------
    (ndarray, ndarray)
        The picture (h, w, 4) uint8, opaque, and the cells' colours (rows, cols, 3) uint8.

    Examples
    --------
    >>> picture, colours = checkerboard((30, 20))
    >>> picture.shape, colours.shape, bool((picture[14, 13, :3] == colours[1, 0]).all())
    ((30, 20, 4), (3, 2, 3), True)
    """
    h, w = shape
    colours = np.random.default_rng(seed).integers(0, 256, (-(-h // CELL), -(-w // CELL), 3), dtype=np.uint8)
    picture = np.repeat(np.repeat(colours, CELL, axis=0), CELL, axis=1)[:h, :w]
    return np.concatenate([picture, np.full((h, w, 1), 255, np.uint8)], axis=2), colours


def _cells(mapping):
    """The column and row of the cell each point of ``mapping`` falls in (cell k from CELL k - 1/2 to CELL (k + 1) -
    1/2): (h, w) int64 each."""
    return tuple(np.floor((np.asarray(mapping)[..., i] + 0.5) / CELL).astype(np.int64) for i in (0, 1))


def cell_ids(mapping):
    """The cell each point of ``mapping`` (h, w, 2) falls in, one number a cell (those of a map shifted by a whole
    number of cells, such as 8192 of them, stay apart from the map's own): (h, w) int64."""
    col, row = _cells(mapping)
    return row * 100_003 + col


def shows(drawn, mapping, colours, *, pure=False):
    """Where the pixels ``drawn`` (h, w, >= 3) uint8 of a checkerboard warped by ``mapping`` show their cell.

    A pixel shows the cell its point falls in when its colour is nearer to that cell's than to any of
    the 8 cells round it (the cell has most of the pixel's weight), or with ``pure`` (keyword-only)
    when it is that cell's colour within :data:`SHOWN`. A point off the board shows none.

    Returns
    -------
    ndarray of shape (h, w), bool

    Examples
    --------
    >>> picture, colours = checkerboard((28, 28))
    >>> at = np.array([[[6.0, 6.0], [13.2, 6.0], [13.7, 6.0]]], np.float32)
    >>> mixed = ((picture[6, 13].astype(int) + picture[6, 14]) // 2).astype(np.uint8)  # half of each cell
    >>> drawn = np.stack([picture[6, 6], picture[6, 13], mixed])[None]
    >>> shows(drawn, at, colours).tolist(), shows(drawn, at, colours, pure=True).tolist()
    ([[True, True, False]], [[True, True, False]])
    """
    col, row = _cells(mapping)
    rows, cols = colours.shape[:2]
    on = (col >= 0) & (row >= 0) & (col < cols) & (row < rows)
    pixel = np.asarray(drawn)[..., :3].astype(np.int32)

    def colour(dr, dc):
        return colours[np.clip(row + dr, 0, rows - 1), np.clip(col + dc, 0, cols - 1)].astype(np.int32)

    if pure:
        return on & (np.abs(pixel - colour(0, 0)) <= SHOWN).all(axis=-1)
    own = ((pixel - colour(0, 0)) ** 2).sum(axis=-1)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr or dc:
                on &= own <= ((pixel - colour(dr, dc)) ** 2).sum(axis=-1)
    return on


def cell_pieces(mapping, inside, *, domain=None, joined=None, counted=None):
    """The pieces each cell of a checkerboard warped by ``mapping`` (h, w, 2) is seen in, with 4 px or more.

    Pixels of one cell join through their 8 neighbours within ``domain`` (by default ``inside``; a
    frame's pixels up to 2 px beyond its silhouette, say, where the maps go on), by scipy's connected
    components, and a piece counts if 4 of its pixels lie ``inside`` (h, w) bool.

    Parameters
    ----------
    joined, counted : ndarray of shape (h, w), bool, optional, keyword-only
        The checkerboard as drawn (:func:`shows`): only the pixels ``joined`` join (those mostly their
        cell's colour, say), and only those ``counted`` count towards the 4 px (those of its own colour).

    Returns
    -------
    dict
        The pieces of each cell seen, by its :func:`cell_ids` number.

    Examples
    --------
    A map that shows cell 0 twice, with another between:

    >>> at = np.zeros((5, 12, 2), np.float32); at[:, 4:8, 0] = 20
    >>> cell_pieces(at, np.ones((5, 12), bool))
    {0: 2, 1: 1}
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    ids = cell_ids(mapping)
    domain = inside if domain is None else domain | inside
    if joined is not None:
        domain = domain & joined
    if counted is not None:
        inside = inside & counted & domain
    h, w = inside.shape
    index = np.full((h, w), -1)
    index[domain] = np.arange(domain.sum())
    rows, cols = [], []
    for dy, dx in ((0, 1), (1, -1), (1, 0), (1, 1)):  # each pixel's neighbours to the right and below
        a = index[: h - dy, max(0, -dx) : w - max(0, dx)]
        b = index[dy:, max(0, dx) : w + min(0, dx)]
        same = ids[: h - dy, max(0, -dx) : w - max(0, dx)] == ids[dy:, max(0, dx) : w + min(0, dx)]
        join = (a >= 0) & (b >= 0) & same
        rows.append(a[join])
        cols.append(b[join])
    n = int(domain.sum())
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    _, piece = connected_components(coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)), directed=False)
    size = np.bincount(piece, weights=inside[domain], minlength=piece.max(initial=0) + 1)
    first = np.zeros(len(size), np.int64)
    first[piece] = ids[domain]  # the cell of each piece (all its pixels share it)
    cells, counts = np.unique(first[size >= 4], return_counts=True)
    return dict(zip(cells.tolist(), counts.tolist()))


def torn_cells(pieces, baseline):
    """The cells seen in more pieces (:func:`cell_pieces`) than in their own picture (``baseline``, the same of the
    picture's own map, where its outline may cut a cell already): a list of their numbers.

    Examples
    --------
    >>> torn_cells({0: 2, 1: 1, 5: 2}, {5: 2})
    [0]
    """
    return [cell for cell, count in pieces.items() if count > baseline.get(cell, 1)]


def _eroded(mask):
    """A mask (h, w) bool eroded by 2 px (a 5 x 5 square)."""
    import cv2

    return cv2.erode(np.asarray(mask, np.uint8), np.ones((5, 5), np.uint8)).astype(bool)


def picture_pieces(source, target):
    """The pieces the pictures' own outlines cut their cells into, within their masks (h, w) bool eroded by 2 px, the
    target's cells :data:`APART`: a dict, the baseline of :func:`torn_cells` for :func:`drawn_cells`."""
    ys, xs = np.mgrid[0 : source.shape[0], 0 : source.shape[1]].astype(np.float32)
    identity = np.stack([xs, ys], axis=-1)
    return {**cell_pieces(identity, _eroded(source)), **cell_pieces(identity + APART, _eroded(target))}


class DrawnCells(NamedTuple):
    """A textured frame's checkerboards as drawn (:func:`drawn_cells`); :meth:`pieces` reads its cells' pieces."""

    mapping: np.ndarray  #: (h, w, 2): where each pixel comes from in the picture seen most there, the target's APART
    inside: np.ndarray  #: (h, w) bool: the frame's silhouette (coverage above half) eroded by 2 px
    beyond: np.ndarray  #: (h, w) bool: the silhouette and 2 px beyond it
    mostly: np.ndarray  #: (h, w) bool: the pixels mostly their cell's colour (:func:`shows`)
    pure: np.ndarray  #: (h, w) bool: the pixels of their cell's own colour

    def pieces(self):
        """The pieces of each cell seen (:func:`cell_pieces`) as README reads "visible": 4 px of its own colour inside,
        joined through the pixels mostly its colour up to 2 px beyond the silhouette."""
        return cell_pieces(self.mapping, self.inside, domain=self.beyond, joined=self.mostly, counted=self.pure)


def drawn_cells(source, target, weight, coverage, boards, *, wide=None):
    """Two checkerboards warped into a textured frame as its pictures are (:func:`pipeline.warp.sample`).

    Parameters
    ----------
    source, target, weight : ndarray
        The frame's maps (h, w, 2) and the source's weight (h, w), or None for ``1 - t`` everywhere
        (:func:`pipeline.texture.frame_maps`): each pixel shows the picture whose weight is at least 1/2.
    coverage : ndarray of shape (h, w), uint8
        The frame's silhouette (:func:`pipeline.render.rasterize`).
    boards : ((list, ndarray), (list, ndarray))
        Each picture's checkerboard, as its :func:`pipeline.warp.pyramid` (or a list of the picture
        alone) and its colours (:func:`checkerboard`).
    wide : list, optional, keyword-only
        The maps' wide pixels as :func:`pipeline.texture.frame_maps` gives them (``wide=True``), each map drawn so (None:
        read at one point a pixel where there are none). By default they are found at every pixel.

    Returns
    -------
    DrawnCells
    """
    import cv2

    from .warp import sample

    if weight is None:
        raise ValueError("drawn_cells: give the source's weight (1 - t everywhere when frame_maps gave None)")
    drawn = coverage > 0
    first = np.asarray(weight) >= 0.5
    mapping = np.where(first[..., None], source, target + APART)
    wide = [None, None] if wide is None else wide
    colours = [sample(levels, m, drawn=drawn, wide=pixels) for (levels, _), m, pixels in zip(boards, (source, target), wide)]
    mostly, pure = (np.where(first, *(shows(c, m, b[1], pure=p) for c, b, m in zip(colours, boards, (source, target))))
                    for p in (False, True))
    beyond = cv2.dilate(drawn.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    return DrawnCells(mapping, _eroded(coverage > 127), beyond, mostly, pure)
