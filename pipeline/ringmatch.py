"""Which ring of the source becomes which ring of the target: an optimal assignment, unmatched allowed.

Rings are contours as everywhere in the package (``(N, 2) float64``, pixel coordinates, closed);
see :mod:`pipeline.rings`. Parts are matched to parts first (:func:`match_parts`), then the holes
of each matched pair of parts to each other (:func:`match_holes`), with
``scipy.optimize.linear_sum_assignment`` on a cost that grows with the distance between two
rings once both shapes are aligned as wholes (their centroids on each other, their sizes equal),
their difference in size, and their difference in roundness. Leaving a ring unmatched (it
vanishes, or is born) costs :data:`UNMATCHED` plus its own size, so that a large ring is matched
whenever anything is near, and a small one only to a ring nearby and alike.
"""

import numpy as np

from .geometry import contour_length, signed_area

__all__ = ["match_parts", "match_holes", "assign", "UNMATCHED", "ROUNDNESS_WEIGHT"]

#: What leaving a ring unmatched costs, besides its size (in units of the shape's size).
UNMATCHED = 0.12
#: The weight of the difference in roundness (4 pi area / perimeter**2, from 0 to 1).
ROUNDNESS_WEIGHT = 0.2


def _centroid(ring):
    """The area centroid of a closed ring (x, y)."""
    x, y = ring[:, 0], ring[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a = cross.sum() / 2
    if abs(a) < 1e-12:
        return ring.mean(axis=0)
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6 * a)


def _features(rings, centre, scale):
    """Position (k, 2), size (k,) and roundness (k,) of rings, relative to ``centre`` and ``scale``."""
    area = np.array([abs(signed_area(r)) for r in rings])
    perimeter = np.array([contour_length(r) for r in rings])
    pos = np.array([(_centroid(r) - centre) / scale for r in rings]).reshape(-1, 2)
    return pos, np.sqrt(area) / scale, 4 * np.pi * area / np.maximum(perimeter, 1e-12) ** 2


def _frame_of(rings):
    """The centre (area centroid) and size (square root of the area) of a set of outer rings."""
    area = np.array([abs(signed_area(r)) for r in rings])
    centre = (np.array([_centroid(r) for r in rings]) * area[:, None]).sum(axis=0) / area.sum()
    return centre, float(np.sqrt(area.sum()))


def assign(cost, leave_source, leave_target):
    """The optimal pairs of an assignment where any row or column may stay unmatched.

    Parameters
    ----------
    cost : ndarray of shape (A, B)
        What matching source ring i to target ring j costs.
    leave_source, leave_target : ndarray of shape (A,) and (B,)
        What leaving each one unmatched costs.

    Returns
    -------
    pairs : list of (int, int)
    gone : list of int
        Source rings left unmatched (they vanish).
    born : list of int
        Target rings left unmatched (they are born).

    Examples
    --------
    >>> assign(np.array([[0.1, 5.0], [5.0, 0.2]]), np.ones(2), np.ones(2))
    ([(0, 0), (1, 1)], [], [])
    >>> assign(np.array([[3.0]]), np.ones(1), np.ones(1))
    ([], [0], [0])
    """
    from scipy.optimize import linear_sum_assignment

    a, b = cost.shape
    big = 1e9
    full = np.zeros((a + b, b + a))
    full[:a, :b] = cost
    full[:a, b:] = big
    full[np.arange(a), b + np.arange(a)] = leave_source
    full[a:, :b] = big
    full[a + np.arange(b), np.arange(b)] = leave_target
    rows, cols = linear_sum_assignment(full)
    pairs = [(int(i), int(j)) for i, j in zip(rows, cols) if i < a and j < b]
    gone = sorted(int(i) for i, j in zip(rows, cols) if i < a and j >= b)
    born = sorted(int(j) for i, j in zip(rows, cols) if i >= a and j < b)
    return pairs, gone, born


def _match(source, target, frame_source, frame_target):
    ps, ss, rs = _features(source, *frame_source)
    pt, st, rt = _features(target, *frame_target)
    cost = (np.hypot(*(ps[:, None] - pt[None]).transpose(2, 0, 1)) + np.abs(ss[:, None] - st[None])
            + ROUNDNESS_WEIGHT * np.abs(rs[:, None] - rt[None]))
    return assign(cost, UNMATCHED + ss, UNMATCHED + st)


def match_parts(source, target):
    """Match the outer rings of two shapes, aligned as wholes: (pairs, gone, born) as :func:`assign`.

    Parameters
    ----------
    source, target : sequence of ndarray (N_i, 2)
        The parts' outer rings (counterclockwise).

    Examples
    --------
    A square and a small one beside it, moved as a whole: each meets its own copy, wherever the
    copy is. When the two swap sizes, the large ones are matched across, and the small ones
    vanish and are born rather than travel.

    >>> sq = np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]])
    >>> match_parts([sq, sq * 0.5 + [3., 0.]], [sq + [10., 5.], sq * 0.5 + [13., 5.]])
    ([(0, 0), (1, 1)], [], [])
    >>> match_parts([sq, sq * 0.5 + [3., 0.]], [sq * 0.5, sq + [3., 0.]])
    ([(0, 1)], [1], [0])
    """
    return _match(source, target, _frame_of(source), _frame_of(target))


def match_holes(source, target, parent_source):
    """Match the holes of two matched parts: (pairs, gone, born) as :func:`assign`.

    ``target`` are the target holes already mapped into the source part's frame (by the similarity
    of the parts' motion), so both sides are measured against the source part's centre and size.
    """
    if not len(source) or not len(target):
        return [], list(range(len(source))), list(range(len(target)))
    frame = _frame_of([parent_source])
    return _match(source, target, frame, frame)
