"""Small numpy-only helpers shared by the geometry core.

Contour convention, used by every module of the package:
``points : ndarray of shape (N, 2), float64`` holds (x, y) vertices of a closed polygon,
the last vertex NOT repeated. *Counterclockwise* means a positive shoelace area
``sum(x_i * y_{i+1} - x_{i+1} * y_i) / 2 > 0`` in the coordinates given. In image
coordinates (x right, y down) such a contour therefore runs clockwise on the screen;
the package never flips y, so the sign test is the same everywhere.

Functions accept a leading frame axis ``(..., N, 2)`` and broadcast over it.
"""

import numpy as np

from .errors import InputError

__all__ = ["signed_area", "orient_ccw", "start_at_min_x", "contour_length", "extent", "bounds", "largest_moves", "interpolate",
           "check_points", "check_pair", "check_times", "pin_ends", "require_ccw", "cyclic_next", "cyclic_prev",
           "procrustes_distance", "align_to", "MAX_COORDINATE"]


#: Coordinates must be below this in magnitude: the core squares lengths and multiplies
#: coordinates, and 1e100 leaves 200 orders of magnitude before float64 overflows.
MAX_COORDINATE = 1e100
#: A contour must span at least this (relative to its largest coordinate) and this much absolutely:
#: a smaller one has no measurable area (a squared span of 1e-170 is zero in float64).
MIN_SPAN = 1e-100


def check_points(points, *, name="points", min_points=3, allow_frames=True):
    """Validate and convert a contour array.

    Parameters
    ----------
    points : array_like of shape (N, 2) or (..., N, 2)
        Vertices (x, y) of a closed polygon, last vertex not repeated; real numbers.
    name : str
        The parameter's name, used in error messages.
    min_points : int
        Smallest acceptable N.
    allow_frames : bool
        Whether leading frame axes are accepted.

    Returns
    -------
    points : ndarray of shape (N, 2) or (..., N, 2), float64
        A new array (the input is never modified).

    Raises
    ------
    InputError
        When the array is not of real numbers, has the wrong shape or too few vertices, holds
        non-finite values, coordinates beyond :data:`MAX_COORDINATE`, or spans too little to compute with.

    Examples
    --------
    >>> check_points([[0, 0], [1, 0], [0, 1]]).dtype
    dtype('float64')
    """
    try:
        kind = np.asarray(points).dtype.kind
    except (TypeError, ValueError):  # ragged nested lists
        kind = "O"
    if kind in "cbUSOV" and not (kind == "O" and _numeric_objects(points)):
        what = {"c": "complex numbers", "b": "booleans", "U": "strings", "S": "bytes"}.get(
            kind, "a ragged list or objects that are not numbers")
        raise InputError(f"{name} must hold real (x, y) coordinates, got {what}")
    try:
        arr = np.array(points, dtype=np.float64)  # a copy: stages never alias their input
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be an array of (x, y) coordinates of shape (N, 2), not {type(points).__name__} "
                         f"({str(exc).splitlines()[0] if str(exc) else 'ragged or not numbers'})") from None
    if arr.ndim < 2 or arr.shape[-1] != 2 or (arr.ndim > 2 and not allow_frames):
        want = "(N, 2)" if not allow_frames else "(N, 2) or (..., N, 2)"
        raise InputError(f"{name} must have shape {want} with (x, y) columns, got shape {arr.shape}")
    if arr.shape[-2] < min_points:
        raise InputError(f"{name} needs at least {min_points} vertices, got {arr.shape[-2]}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} contains NaN or infinite coordinates")
    biggest = float(np.abs(arr).max())
    if biggest > MAX_COORDINATE:
        raise InputError(f"{name} has coordinates up to {biggest:.3g}, beyond the {MAX_COORDINATE:.0e} the core can "
                         "compute with; scale the contour down")
    span = float(max(np.ptp(arr[..., 0], axis=-1).max(), np.ptp(arr[..., 1], axis=-1).max())) if arr.size else 0.0
    if span < MIN_SPAN or span < 1e-12 * biggest:
        raise InputError(f"{name} spans only {span:.3g} (around coordinates of {biggest:.3g}): too small to compute with; "
                         "scale it up or move it nearer the origin")
    return arr


def cyclic_next(p, *, axis=-2):
    """``p[i + 1]`` for every i along ``axis``, the last followed by the first: ``np.roll(p, -1, axis)``.

    One concatenation: ``np.roll`` costs several times more on the small arrays of the coarse
    levels, and the core calls this thousands of times per morph.

    >>> cyclic_next(np.arange(4.0), axis=0).tolist()
    [1.0, 2.0, 3.0, 0.0]
    """
    lead = (slice(None),) * (axis % p.ndim)
    return np.concatenate((p[lead + (slice(1, None),)], p[lead + (slice(0, 1),)]), axis=axis)


def cyclic_prev(p, *, axis=-2):
    """``p[i - 1]`` for every i along ``axis``, the first preceded by the last: ``np.roll(p, 1, axis)``.

    >>> cyclic_prev(np.arange(4.0), axis=0).tolist()
    [3.0, 0.0, 1.0, 2.0]
    """
    lead = (slice(None),) * (axis % p.ndim)
    return np.concatenate((p[lead + (slice(-1, None),)], p[lead + (slice(None, -1),)]), axis=axis)


def _numeric_objects(points):
    try:
        np.array(points, dtype=np.float64)
    except (TypeError, ValueError):
        return False
    return True


def signed_area(points):
    """Signed shoelace area of closed polygons.

    Parameters
    ----------
    points : ndarray of shape (..., N, 2), float64
        Closed polygons, last vertex not repeated.

    Returns
    -------
    area : ndarray of shape (...)
        Positive for counterclockwise polygons (in the coordinates given).

    Examples
    --------
    >>> float(signed_area(np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]])))
    1.0
    >>> float(signed_area(np.array([[0., 0.], [0., 1.], [1., 1.], [1., 0.]])))
    -1.0
    """
    p = np.asarray(points, dtype=np.float64)
    x, y = p[..., 0], p[..., 1]
    # centre first: the shoelace sum of large coordinates loses digits otherwise
    x = x - x.mean(axis=-1, keepdims=True)
    y = y - y.mean(axis=-1, keepdims=True)
    return 0.5 * np.sum(x * cyclic_next(y, axis=-1) - cyclic_next(x, axis=-1) * y, axis=-1)


def orient_ccw(points):
    """Return the polygon counterclockwise (positive signed area), keeping its first vertex.

    A clockwise polygon ``P0, P1, ..., PN-1`` becomes ``P0, PN-1, ..., P1``.

    Parameters
    ----------
    points : ndarray of shape (N, 2), float64
        A closed polygon, last vertex not repeated.

    Returns
    -------
    points : ndarray of shape (N, 2), float64
        A new array with positive signed area.

    Examples
    --------
    >>> orient_ccw(np.array([[0., 0.], [0., 1.], [1., 0.]])).tolist()
    [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    """
    p = check_points(points, allow_frames=False)
    if signed_area(p) < 0:
        p = np.concatenate([p[:1], p[:0:-1]])
    return p


def start_at_min_x(points):
    """Roll a closed contour so that it starts at its vertex of minimal x (ties: minimal y).

    Parameters
    ----------
    points : ndarray of shape (N, 2), float64

    Returns
    -------
    points : ndarray of shape (N, 2), float64
        A new array, the same cyclic sequence.

    Examples
    --------
    >>> start_at_min_x(np.array([[2., 0.], [1., 1.], [0., 5.], [0., 2.]])).tolist()[0]
    [0.0, 2.0]
    """
    p = np.asarray(points, dtype=np.float64)
    k = np.lexsort((p[:, 1], p[:, 0]))[0]
    return np.roll(p, -k, axis=0)


def contour_length(points):
    """Perimeter of a closed contour.

    Examples
    --------
    >>> float(contour_length(np.array([[0., 0.], [3., 0.], [3., 4.]])))
    12.0
    """
    p = np.asarray(points, dtype=np.float64)
    return float(np.hypot(*(np.roll(p, -1, axis=0) - p).T).sum())


def extent(points):
    """Diagonal of the axis-aligned bounding box: the size used to make errors relative.

    Parameters
    ----------
    points : ndarray of shape (..., N, 2), float64

    Returns
    -------
    size : ndarray of shape (...)

    Examples
    --------
    >>> float(extent(np.array([[0., 0.], [3., 0.], [3., 4.]])))
    5.0
    """
    p = np.asarray(points, dtype=np.float64)
    x, y = p[..., 0], p[..., 1]  # numpy reduces a last axis 30 times faster than the N axis of (..., N, 2)
    return np.hypot(x.max(axis=-1) - x.min(axis=-1), y.max(axis=-1) - y.min(axis=-1))


def bounds(points):
    """The lower and upper corners of the box around all the points of ``points`` (..., 2), frames included.

    Returns
    -------
    lower, upper : ndarray of shape (2,)
        (x, y) minima and maxima (infinite for no points: -inf/inf the wrong way round, so that
        any box merged with them is that box).

    Examples
    --------
    >>> [c.tolist() for c in bounds(np.array([[[0., 5.], [3., -1.]], [[-2., 0.], [1., 1.]]]))]
    [[-2.0, -1.0], [3.0, 5.0]]
    """
    p = np.asarray(points, dtype=np.float64)
    if p.size == 0:
        return np.full(2, np.inf), np.full(2, -np.inf)
    x, y = p[..., 0], p[..., 1]  # reduced one coordinate at a time: 30 times faster than axis=(0, 1)
    return np.array([x.min(), y.min()]), np.array([x.max(), y.max()])


def largest_moves(frames):
    """The largest move of a vertex between each two consecutive frames.

    Parameters
    ----------
    frames : ndarray of shape (T, N, 2), float64

    Returns
    -------
    moves : ndarray of shape (T - 1,), float64
        The root of the largest squared move (moves far from overflow; a quarter of the time of
        ``np.hypot`` on every move, as only the largest is rooted).

    Examples
    --------
    >>> sq = np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]])
    >>> largest_moves(np.stack([sq, sq + [3., 4.], sq + [3., 4.]])).tolist()
    [5.0, 0.0]
    """
    d = np.diff(frames, axis=0)
    d *= d
    return np.sqrt((d[..., 0] + d[..., 1]).max(axis=1))


def interpolate(source, target, t):
    """Vertex positions interpolated along straight lines: ``(1 - t) source + t target``.

    Parameters
    ----------
    source, target : ndarray of shape (N, 2), float64
    t : ndarray of shape (...)

    Returns
    -------
    frames : ndarray of shape ``t.shape + (N, 2)``, float64

    Examples
    --------
    >>> interpolate(np.zeros((3, 2)), np.ones((3, 2)), np.array([0.25, 1.0]))[:, 0].tolist()
    [[0.25, 0.25], [1.0, 1.0]]
    """
    tt = np.asarray(t, dtype=np.float64)[..., None, None]
    return (1 - tt) * source + tt * target


def _normalised(points):
    """Complex coordinates, centred, scaled to unit norm (a zero shape stays zero)."""
    p = np.asarray(points, dtype=np.float64)
    z = p[..., 0] + 1j * p[..., 1]
    z = z - z.mean(axis=-1, keepdims=True)
    norm = np.linalg.norm(z, axis=-1, keepdims=True)
    return z / np.where(norm > 0, norm, 1.0)


def procrustes_distance(points, reference):
    """How far shapes are from ``reference`` once the best similarity is removed (vertex k to vertex k).

    Both are centred and scaled to unit norm; the distance is the norm of what is left after
    the rotation and uniform scale that bring ``points`` closest to ``reference`` (never a
    reflection): 0 for the same shape moved, turned or scaled, at most 1.

    Parameters
    ----------
    points : ndarray of shape (..., N, 2), float64
        One contour or a stack of frames.
    reference : ndarray of shape (N, 2), float64

    Returns
    -------
    distance : ndarray of shape (...), float64

    Examples
    --------
    >>> sq = np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]])
    >>> turned = 3 * sq[:, ::-1] * [-1, 1] + 7   # turned by 90 degrees, scaled, moved
    >>> float(procrustes_distance(turned, sq)) < 1e-12
    True
    >>> round(float(procrustes_distance(sq[[0, 2, 1, 3]], sq)), 6)   # the same points, other order
    0.866025
    """
    z, w = _normalised(reference), _normalised(points)
    c = np.sum(np.conj(w) * z, axis=-1, keepdims=True)  # the best similarity maps w to c * w
    return np.linalg.norm(z - c * w, axis=-1)


def align_to(points, reference):
    """Shapes moved by the similarity that brings each closest to ``reference``, in its normalised frame.

    ``reference`` is centred and scaled to a root-mean-square radius of 1; each shape of
    ``points`` is mapped onto it by its own best rotation, uniform scale and translation.

    Parameters
    ----------
    points : ndarray of shape (..., N, 2), float64
    reference : ndarray of shape (N, 2), float64

    Returns
    -------
    aligned : ndarray of shape (..., N, 2), float64
        Comparable with each other whatever the frames' position, turn and size.

    Examples
    --------
    >>> sq = np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]])
    >>> a = align_to(np.stack([sq, 5 * sq[[1, 2, 3, 0]]]), sq)
    >>> bool(np.allclose(a[0], a[1]))
    True
    """
    z, w = _normalised(reference), _normalised(points)
    c = np.sum(np.conj(w) * z, axis=-1, keepdims=True)
    a = c * w * np.sqrt(z.shape[-1])  # unit norm over N vertices: RMS radius 1 / sqrt(N)
    return np.stack([a.real, a.imag], axis=-1)


def check_pair(source, target, *, func="pipeline.morph"):
    """Source and target checked as contours of one shape each, of the same N, both counterclockwise."""
    src = check_points(source, name="source", allow_frames=False)
    tgt = check_points(target, name="target", allow_frames=False)
    if src.shape != tgt.shape:
        raise InputError(
            f"source and target must have the same number of vertices, got {len(src)} and {len(tgt)}; "
            "resample both to the same N (pipeline.resample)"
        )
    require_ccw(src, name="source", func=func)
    require_ccw(tgt, name="target", func=func)
    return src, tgt


def check_times(t):
    """Times as a float64 array, all finite and in [0, 1].

    Examples
    --------
    >>> check_times([0, 0.5]).tolist()
    [0.0, 0.5]
    >>> check_times("abc")
    Traceback (most recent call last):
    ...
    pipeline.errors.InputError: t must be a time or an array of times between 0 and 1, got 'abc'
    """
    kind = np.asarray(t).dtype.kind if not isinstance(t, (str, bytes)) else "U"
    if kind not in "iuf":
        raise InputError(f"t must be a time or an array of times between 0 and 1, got {t!r}"[:200])
    t = np.asarray(t, dtype=np.float64)
    if not np.all(np.isfinite(t)) or np.any(t < 0) or np.any(t > 1):
        raise InputError("t must hold times between 0 and 1")
    return t


def pin_ends(frames, t, source, target):
    """``frames`` (``t.shape + (M, 2)``) with the frames at t = 0 and t = 1 set to ``source`` and ``target`` (M, 2):
    the morph's ends are its inputs to the bit, whatever the rounding of the way it computes them."""
    for when, shape in ((0.0, source), (1.0, target)):
        at = t == when
        if np.any(at):
            frames[at] = shape
    return frames


def require_ccw(points, *, name="points", func="this function"):
    """Raise InputError unless every polygon in ``points`` (..., N, 2) is counterclockwise."""
    area = np.atleast_1d(signed_area(points))
    if np.any(area <= 0):
        bad = float(area[area <= 0].flat[0])
        raise InputError(
            f"{name} passed to {func} must be counterclockwise (positive signed area in the "
            f"coordinates given), got signed area {bad:.6g}; reverse it with pipeline.orient_ccw(points)"
        )
