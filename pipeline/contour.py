"""From a binary mask to the contour the morph works on.

Contour convention: ``points : ndarray of shape (N, 2), float64``, (x, y) in pixel coordinates
of the image (x = column to the right, y = row downwards, the centre of pixel (r, c) at
(c, r)), closed, last vertex not repeated, counterclockwise: positive shoelace area in these
coordinates. Because y points down, such a contour runs *clockwise on the screen*. This is the
one place where scikit-image's (row, col) arrays are converted to (x, y).
"""

from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .geometry import contour_length, extent, orient_ccw, signed_area, start_at_min_x  # contour_length: here too, as before

__all__ = ["largest_component", "largest_contour", "trace", "Outline", "contour_length", "snap_anchors"]


def largest_component(mask):
    """The largest 8-connected foreground component of a mask (holes not filled).

    Parameters
    ----------
    mask : ndarray of shape (H, W), bool

    Returns
    -------
    component : ndarray of shape (H, W), bool
    """
    return _component(mask)[0]


def components(mask):
    """The 8-connected foreground components of a 2-D mask: OpenCV's labels (0 the background) and stats
    (one row a label: x, y, width, height, area); an InputError for no foreground."""
    import cv2

    mask = np.asarray(mask, dtype=bool)
    if mask.ndim != 2:
        raise InputError(f"mask must be 2-D, got shape {mask.shape}")
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.view(np.uint8), connectivity=8)
    if count < 2:
        raise InputError("the mask has no foreground pixels")
    return labels, stats


def _component(mask):
    """The largest 8-connected component and how many other components the mask has."""
    labels, stats = components(mask)
    biggest = 1 + int(np.argmax(stats[1:, 4]))  # cv2.CC_STAT_AREA
    return labels == biggest, len(stats) - 2


def _fill_holes(component):
    """The component with its holes filled, and the number of holes (background not reachable from outside).

    The component is 8-connected, so the background around it is 4-connected: a hole is a
    4-connected region of background that the outside does not reach.
    """
    import cv2

    field = np.pad(component, 1).astype(np.uint8)
    outside = field.copy()
    cv2.floodFill(outside, None, (0, 0), 2, flags=4)
    holes = outside == 0
    count = cv2.connectedComponents(holes.view(np.uint8), connectivity=4)[0] - 1 if holes.any() else 0
    return (outside != 2)[1:-1, 1:-1], count


def largest_contour(mask, *, smooth=0.0):
    """Outer boundary of the largest component, sub-pixel, counterclockwise, starting at minimal x.

    Marching squares at level 0.5 (8-connected like the component) on the largest component with
    its holes filled, padded so that shapes touching the image border still give a closed
    contour: every vertex is the midpoint of a pixel edge between the shape and the background.
    A binary mask is traced by :func:`_binary_outline` (the very vertices of scikit-image's
    ``find_contours(..., 0.5, fully_connected="high")``, in three times less time); a blurred one
    (``smooth``) by scikit-image. Holes and other components are ignored (:func:`trace` says how
    many).

    Parameters
    ----------
    mask : ndarray of shape (H, W), bool
        Foreground True.
    smooth : float, keyword-only
        Standard deviation (pixels) of a Gaussian blur applied to the component first; 0 for none.

    Returns
    -------
    points : ndarray of shape (N, 2), float64

    Examples
    --------
    >>> m = np.zeros((6, 6), bool); m[2:4, 1:5] = True
    >>> p = largest_contour(m)
    >>> p[0].tolist(), len(p)
    ([0.5, 2.0], 12)
    """
    return trace(mask, smooth=smooth).points


@dataclass(frozen=True)
class Outline:
    """What :func:`trace` found: the contour and what it leaves out."""

    points: np.ndarray  #: (N, 2) float64, as :func:`largest_contour` returns it
    other_components: int  #: foreground components other than the largest
    holes: int  #: holes in the largest component

    def ignored(self, name):
        """A one-line note naming what was left out, or None."""
        parts = []
        if self.other_components:
            parts.append(f"{self.other_components} other component{'s' * (self.other_components > 1)}")
        if self.holes:
            parts.append(f"{self.holes} hole{'s' * (self.holes > 1)}")
        if not parts:
            return None
        return f"{name}: {' and '.join(parts)} ignored: the morph follows the outer boundary of the largest shape"


def trace(mask, *, smooth=0.0):
    """The contour of :func:`largest_contour`, with the number of other components and holes it ignores.

    Returns
    -------
    Outline
    """
    comp, others = _component(mask)
    rows, cols = np.flatnonzero(comp.any(axis=1)), np.flatnonzero(comp.any(axis=0))
    r0, c0 = rows[0], cols[0]  # work on the component's bounding box only
    comp, holes = _fill_holes(comp[r0 : rows[-1] + 1, c0 : cols[-1] + 1])
    pad = 2 + int(np.ceil(3 * smooth))
    rc = _binary_outline(np.pad(comp, pad)) if smooth == 0 else None
    if rc is None:
        from skimage import measure

        field = np.pad(comp.astype(np.float64), pad)
        if smooth > 0:  # skimage.filters takes a fifth of a second to import: only when asked for
            from skimage.filters import gaussian

            field = gaussian(field, sigma=smooth, preserve_range=True)
        contours = measure.find_contours(field, 0.5, fully_connected="high")
        if not contours:
            raise InputError("the mask gives no contour")
        # the outer boundary encloses the largest area (a blur may leave other, smaller ones)
        areas = [abs(signed_area(c)) for c in contours]  # (row, col) only flips the sign
        rc = contours[int(np.argmax(areas))][:-1]  # closed: the first point is repeated at the end
    xy = np.stack([rc[:, 1] - pad + c0, rc[:, 0] - pad + r0], axis=-1)
    return Outline(start_at_min_x(orient_ccw(xy)), others, holes)


# Marching squares on a binary field. A cell is the square between four pixel centres; its case
# has bit 1 for the upper left pixel, 2 upper right, 4 lower right, 8 lower left (rows down). The
# iso-line crosses a cell's edges T(op), R(ight), B(ottom), L(eft) where the two pixels differ, at
# the edge's midpoint, and runs from edge to edge with the shape on the same side throughout. In
# the two saddle cases (5 and 10) the shape's diagonal stays connected (8-connected shapes, as
# scikit-image's fully_connected="high"): each background corner is cut off by its own segment.
_CELL_EDGES = "TRBL"
_CELL_SEGMENTS = {1: ["TL"], 2: ["RT"], 3: ["RL"], 4: ["BR"], 5: ["TR", "BL"], 6: ["BT"], 7: ["BL"], 8: ["LB"],
                  9: ["TB"], 10: ["LT", "RB"], 11: ["RB"], 12: ["LR"], 13: ["TR"], 14: ["LT"]}
_SEGMENT_TABLE = np.full((16, 2, 2), -1, dtype=np.int64)  # case -> up to two (from edge, to edge)
for _case, _segments in _CELL_SEGMENTS.items():
    for _k, _seg in enumerate(_segments):
        _SEGMENT_TABLE[_case, _k] = [_CELL_EDGES.index(e) for e in _seg]


def _binary_outline(field):
    """The iso-line of a binary ``field`` (H, W) bool as (row, col) vertices in order, not closed, or None.

    The field must be background on its border. None when the iso-line is not one closed curve
    (the component's holes must be filled first).
    """
    cycles = _binary_cycles(field, first_only=True)
    return cycles[0] if len(cycles) == 1 else None


def _binary_cycles(field, *, first_only=False):
    """Every closed iso-line of a binary ``field`` (H, W) bool: a list of (row, col) vertex arrays, not closed.

    The field must be background on its border. Vertex ids: the horizontal pixel edge between
    (r, c) and (r, c + 1) is ``r (W - 1) + c``, the vertical one between (r, c) and (r + 1, c) is
    ``H (W - 1) + r W + c``; each crossed edge is left by exactly one segment, so following the
    segments from edge to edge visits each curve in order. With ``first_only``, a field of more
    than one curve gives two lists' worth of nothing: ``[None, None]`` (the caller wanted one curve).
    """
    f = np.ascontiguousarray(field, dtype=bool).view(np.uint8)
    h, w = f.shape
    case = f[:-1, :-1] | (f[:-1, 1:] << 1) | (f[1:, 1:] << 2) | (f[1:, :-1] << 3)
    cells = np.flatnonzero((case != 0) & (case != 15))
    if len(cells) == 0:
        return []
    i, j = np.divmod(cells, w - 1)
    across = h * (w - 1)  # the first vertical edge's id
    edges = np.stack([i * (w - 1) + j, across + i * w + j + 1, (i + 1) * (w - 1) + j, across + i * w + j], axis=1)
    segments = _SEGMENT_TABLE[case.ravel()[cells]]  # (cells, 2, 2)
    start, end = [], []
    for k in (0, 1):
        used = np.flatnonzero(segments[:, k, 0] >= 0)
        start.append(edges[used, segments[used, k, 0]])
        end.append(edges[used, segments[used, k, 1]])
    start, end = np.concatenate(start), np.concatenate(end)
    by_start = np.argsort(start)
    found = np.minimum(np.searchsorted(start[by_start], end), len(start) - 1)
    if not np.array_equal(start[by_start][found], end):
        return [None, None]
    following = by_start[found].tolist()  # the segment that starts where each one ends
    # following a linked cycle is sequential: this list walk takes 0.3 ms for 7000 vertices, half
    # the time of ranking the cycle by pointer doubling in numpy
    seen, cycles = bytearray(len(start)), []
    for first in range(len(start)):
        if seen[first]:
            continue
        walk, s = [], first
        while not seen[s]:
            seen[s] = 1
            walk.append(s)
            s = following[s]
        if first_only and len(walk) < len(start):  # back at the first segment too early: more than one curve
            return [None, None]
        cycles.append(_edge_points(start[walk], h, w))
    return cycles


def _edge_points(e, h, w):
    """(row, col) of the midpoints of the pixel edges with ids ``e`` (see :func:`_binary_cycles`)."""
    across = h * (w - 1)
    out = np.empty((len(e), 2))
    flat = e < across
    out[flat, 0], out[flat, 1] = np.divmod(e[flat], w - 1)
    out[flat, 1] += 0.5
    out[~flat, 0], out[~flat, 1] = np.divmod(e[~flat] - across, w)
    out[~flat, 0] += 0.5
    return out


def snap_anchors(points, anchors, *, name="the shape"):
    """Indices of the contour vertices nearest to each anchor, checked to lie on the outline in order.

    Parameters
    ----------
    points : ndarray of shape (N, 2), float64
        The contour (dense: vertices about a pixel apart).
    anchors : array_like of shape (K, 2)
        Points (x, y) in the same coordinates, in the order of the contour: clockwise on the
        screen for image coordinates (counterclockwise in (x, y) with y down).
    name : str
        What to call the shape in error messages (the file name).

    Returns
    -------
    indices : ndarray of shape (K,), int
        The first anchor's vertex first; the others follow in contour order.

    Raises
    ------
    InputError
        An anchor farther from the outline than 2% of the shape's size (and 3 pixels), two anchors
        on the same vertex, or anchors out of contour order.

    Examples
    --------
    >>> sq = np.array([[0., 0.], [1., 0.], [2., 0.], [2., 1.], [2., 2.], [1., 2.], [0., 2.], [0., 1.]])
    >>> snap_anchors(sq, [[2.1, 0.1], [0.0, 2.2], [0.1, 0.9]]).tolist()
    [2, 6, 7]
    """
    p = np.asarray(points, dtype=np.float64)
    a = np.asarray(anchors, dtype=np.float64)
    d = np.hypot(p[None, :, 0] - a[:, None, 0], p[None, :, 1] - a[:, None, 1])
    idx = np.argmin(d, axis=1)
    far = d[np.arange(len(a)), idx]
    limit = max(3.0, 0.02 * float(extent(p)))
    for (x, y), dist in zip(a, far):
        if dist > limit:
            raise InputError(
                f"{name}: anchor {x:g},{y:g} is {dist:.1f} px from the outline (at most {limit:.1f}); "
                "anchors must lie on the shape's boundary"
            )
    order = (idx - idx[0]) % len(p)
    if len(set(order.tolist())) < len(order):
        raise InputError(f"{name}: two anchors fall on the same point of the outline")
    if np.any(np.diff(order) <= 0):
        raise InputError(
            f"{name}: anchors are not in contour order; list them going round the outline "
            "clockwise as seen on the screen (the contour's direction in image coordinates)"
        )
    return idx
