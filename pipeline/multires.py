"""Angle-length multiresolution analysis and synthesis (section 2 of the paper).

Contour convention: ``points : ndarray of shape (N, 2), float64``, (x, y), closed, last vertex
not repeated, counterclockwise (positive shoelace area in the coordinates given; see
:mod:`pipeline.geometry`). Every function broadcasts over leading frame axes ``(..., N, 2)``.

A polygon of level ``j`` has ``D * 2**j`` vertices. One analysis step keeps the even vertices
``P[0::2]`` and describes each removed odd vertex ``P[2i+1]`` by the triangle
``(P[2i], P[2i+1], P[2i+2])`` it forms with its coarse segment:

* ``alpha[i]``: the signed angle at ``P[2i]`` from the segment ``P[2i] -> P[2i+2]`` to
  ``P[2i] -> P[2i+1]``;
* ``beta[i]``: the signed angle at ``P[2i+2]`` from ``P[2i+2] -> P[2i+1]`` to
  ``P[2i+2] -> P[2i]``.

Both come from ``atan2(cross, dot)``, never from ``arccos``: they are positive when the removed
vertex lies to the left of its coarse segment and negative when it lies to the right, which is
what formulas (1)-(4) of the paper need to hold on both sides. For a proper triangle
``0 < |alpha + beta| < pi`` and the removed vertex is rebuilt by formula (3):
``|P[2i] P[2i+1]| = l * sin(beta) / sin(alpha + beta)`` along the direction turned by ``alpha``.

Degenerate triangles (section 2.3) are those whose vertices are collinear: ``(0, 0)`` (the removed
vertex between its neighbours), ``(0, +-pi)`` and ``(+-pi, 0)`` (folds: it lies beyond one end, the
polygon goes out and straight back). There ``sin(alpha + beta) = 0`` although ``alpha + beta``
may be ``+-pi``, so the test is on the sine. The paper stores a length ratio in ``alpha`` for them;
here the angles are kept as they are and the removed vertex is stored exactly as local
coordinates ``(u, v)`` in the frame of its coarse segment ``e = P[2i+2] - P[2i]``:
``P[2i+1] = P[2i] + u * e + v * perp(e)`` (``perp`` turns by +90 degrees). ``u`` is the paper's
ratio ``r`` of the three cases; ``v`` is 0 on exactly collinear vertices and keeps nearly
collinear ones exact. A coarse segment of length 0 (a repeated vertex) has no direction, so its
frame is the x axis and ``(u, v)`` is the plain offset.

Synthesis always works in (x, y) from the coarse polygon, segment by segment: the even vertices
are copied, so closure is exact at every level and nothing drifts through many levels.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError
from .geometry import check_points, cyclic_next, cyclic_prev, require_ccw

__all__ = [
    "Details",
    "MRCurve",
    "decompose",
    "analyze_step",
    "synthesize_step",
    "to_angle_length",
    "from_angle_length",
    "check_resolution",
    "FLAT_SINE",
]

#: ``|sin(alpha + beta)|`` below this marks a triangle as degenerate (collinear or fold). Above
#: it the sine formula (3) loses at most about ``1e-16 / FLAT_SINE`` of the segment length.
FLAT_SINE = 1e-6


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def _perp(a):
    return np.stack([-a[..., 1], a[..., 0]], axis=-1)


@dataclass(frozen=True)
class Details:
    """Detail coefficients of one analysis step: one removed vertex per coarse segment.

    Attributes
    ----------
    alpha, beta : ndarray of shape (..., m), float64
        Signed angles of the detail triangle at the start and at the end of its coarse segment.
    flat : ndarray of shape (..., m), bool
        Degenerate triangles (``|sin(alpha + beta)| < FLAT_SINE`` or a coarse segment of length 0),
        rebuilt from ``(u, v)`` instead of the angles.
    u, v : ndarray of shape (..., m), float64
        The removed vertex in the frame of its coarse segment where ``flat``; 0 elsewhere.
    """

    alpha: np.ndarray
    beta: np.ndarray
    flat: np.ndarray
    u: np.ndarray
    v: np.ndarray

    _fields = ("alpha", "beta", "flat", "u", "v")

    def __len__(self):
        return self.alpha.shape[-1]


def check_resolution(n_points, coarse, *, name="points"):
    """Return ``n`` such that ``n_points == coarse * 2**n``, or raise an InputError saying which N would do.

    Examples
    --------
    >>> check_resolution(768, 3)
    8
    """
    if not isinstance(coarse, (int, np.integer)) or isinstance(coarse, bool) or coarse < 3:
        raise InputError(f"coarse must be an integer of at least 3, got {coarse!r}")
    n_points = int(n_points)
    if n_points >= coarse and n_points % coarse == 0:
        q = n_points // coarse
        if q & (q - 1) == 0:
            return q.bit_length() - 1
    below = coarse * 2 ** max(0, int(np.floor(np.log2(max(n_points / coarse, 1)))))
    above = below * 2 if below < n_points else below
    raise InputError(
        f"{name} has {n_points} vertices, which is not coarse * 2**n for coarse={coarse}; "
        f"resample it to {below} or {above} vertices (pipeline.resample)"
    )


def analyze_step(points):
    """One analysis step: keep the even vertices, describe each odd one by its detail triangle.

    Parameters
    ----------
    points : ndarray of shape (..., 2m, 2), float64
        Closed polygons with an even number of vertices, last vertex not repeated.

    Returns
    -------
    coarse : ndarray of shape (..., m, 2), float64
        ``points[..., 0::2, :]`` (a new array).
    details : Details
        Arrays of shape (..., m).

    Examples
    --------
    Every odd vertex of this octagon bulges outwards, to the right of its coarse segment:

    >>> octagon = np.array([[0., 0.], [1., -1.], [2., 0.], [3., 1.], [2., 2.], [1., 3.], [0., 2.], [-1, 1.]])
    >>> coarse, d = analyze_step(octagon)
    >>> coarse.shape, np.degrees(d.alpha).round(6).tolist()
    ((4, 2), [-45.0, -45.0, -45.0, -45.0])
    """
    p = np.asarray(points, dtype=np.float64)
    a = p[..., 0::2, :].copy()
    c = p[..., 1::2, :]
    b = cyclic_next(a)
    e = b - a
    w = c - a  # from the start of the coarse segment to the removed vertex
    w2 = c - b  # from its end
    alpha = np.arctan2(_cross(e, w), _dot(e, w))
    beta = np.arctan2(_cross(w2, -e), _dot(w2, -e))
    zero = (e[..., 0] == 0) & (e[..., 1] == 0)
    frame = np.where(zero[..., None], np.array([1.0, 0.0]), e)
    norm2 = _dot(frame, frame)
    flat = zero | (np.abs(np.sin(alpha + beta)) < FLAT_SINE)
    u = np.where(flat, _dot(frame, w) / norm2, 0.0)
    v = np.where(flat, _cross(frame, w) / norm2, 0.0)
    return a, Details(alpha, beta, flat, u, v)


def apex_from_angles(a, b, alpha, beta):
    """The vertex seen from segment ``a -> b`` under the signed angles ``alpha`` (at a) and ``beta`` (at b).

    Formula (3) of the paper in (x, y): ``a + sin(beta) / sin(alpha + beta) * R(alpha) (b - a)``.
    The caller guarantees ``sin(alpha + beta) != 0``.
    """
    e = b - a
    ca, sa = np.cos(alpha), np.sin(alpha)
    r = np.sin(beta) / (sa * np.cos(beta) + ca * np.sin(beta))
    rc, rs = r * ca, r * sa
    x = a[..., 0] + rc * e[..., 0] - rs * e[..., 1]
    y = a[..., 1] + rs * e[..., 0] + rc * e[..., 1]
    return np.stack([x, y], axis=-1)


def apex_from_frame(a, b, u, v):
    """The vertex ``a + u * e + v * perp(e)``, ``e = b - a`` (the x axis where ``a == b``)."""
    e = b - a
    zero = (e[..., 0] == 0) & (e[..., 1] == 0)
    e = np.where(zero[..., None], np.array([1.0, 0.0]), e)
    return a + u[..., None] * e + v[..., None] * _perp(e)


def synthesize_step(coarse, details):
    """One synthesis step: insert the vertex described by each detail after each coarse vertex.

    Parameters
    ----------
    coarse : ndarray of shape (..., m, 2), float64
    details : Details
        Arrays of shape (..., m), broadcastable against ``coarse[..., 0]``.

    Returns
    -------
    points : ndarray of shape (..., 2m, 2), float64
        ``points[..., 0::2, :] == coarse`` exactly.

    Examples
    --------
    >>> p = np.array([[0., 0.], [1., -1.], [2., 0.], [3., 1.], [2., 2.], [1., 3.], [0., 2.], [-1, 1.]])
    >>> bool(np.allclose(synthesize_step(*analyze_step(p)), p, atol=1e-12))
    True
    """
    a = np.asarray(coarse, dtype=np.float64)
    b = cyclic_next(a)
    flat = details.flat
    safe_alpha = np.where(flat, 0.0, details.alpha)
    safe_beta = np.where(flat, 1.0, details.beta)  # any value with sin(alpha + beta) != 0
    apex = np.where(
        flat[..., None],
        apex_from_frame(a, b, details.u, details.v),
        apex_from_angles(a, b, safe_alpha, safe_beta),
    )
    return interleave(a, apex)


def interleave(even, odd):
    """Polygon ``even[0], odd[0], even[1], odd[1], ...`` from two arrays of shape (..., m, 2)."""
    shape = np.broadcast_shapes(even.shape, odd.shape)
    out = np.empty(shape[:-2] + (2 * shape[-2], 2))
    out[..., 0::2, :] = even
    out[..., 1::2, :] = odd
    return out


class MRCurve:
    """The multiresolution form of a closed polygon: a coarse polygon and details per level.

    Build it with :func:`decompose`. Level ``j`` (``0 <= j <= levels``) is the polygon of
    ``D * 2**j`` vertices; level 0 is :attr:`coarse`, level :attr:`levels` the input.

    Attributes
    ----------
    coarse : ndarray of shape (..., D, 2), float64
        The coarse polygon (vertices ``0, 2**n, 2 * 2**n, ...`` of the input).
    details : tuple of Details
        ``details[j]`` turns level ``j`` into level ``j + 1``: coarsest first.
    """

    def __init__(self, coarse, details):
        self.coarse = np.asarray(coarse, dtype=np.float64)
        self.details = tuple(details)
        for j, d in enumerate(self.details):
            if len(d) != self.coarse.shape[-2] * 2**j:
                raise InputError(f"details[{j}] has {len(d)} entries, expected {self.coarse.shape[-2] * 2**j}")

    @property
    def levels(self):
        """Number of analysis steps ``n``: the finest level."""
        return len(self.details)

    @property
    def coarse_count(self):
        """Number of coarse vertices ``D``."""
        return self.coarse.shape[-2]

    @property
    def n_points(self):
        """Vertices at the finest level, ``D * 2**levels``."""
        return self.coarse_count * 2**self.levels

    def _level(self, level):
        if level is None:
            return self.levels
        if not isinstance(level, (int, np.integer)) or not 0 <= level <= self.levels:
            raise InputError(f"level must be an integer from 0 to {self.levels}, got {level!r}")
        return int(level)

    def reconstruct(self, level=None):
        """Synthesise the polygon at ``level`` (finest when None).

        Returns
        -------
        points : ndarray of shape (..., D * 2**level, 2), float64

        Examples
        --------
        >>> t = np.linspace(0, 2 * np.pi, 12, endpoint=False)
        >>> mr = decompose(np.c_[np.cos(t), np.sin(t)])
        >>> mr.reconstruct(level=1).shape
        (6, 2)
        """
        p = self.coarse
        for d in self.details[: self._level(level)]:
            p = synthesize_step(p, d)
        return p

    def polygons(self):
        """Every level's polygon, coarsest first: a list of ``levels + 1`` arrays."""
        out = [self.coarse]
        for d in self.details:
            out.append(synthesize_step(out[-1], d))
        return out

    def edit(self, level, points):
        """Replace the polygon at ``level`` by ``points`` and keep the finer details.

        The details are intrinsic, so they turn and scale with the edited polygon
        (Figure 3 of the paper).

        Parameters
        ----------
        level : int
            The level edited, ``0 <= level <= levels``.
        points : ndarray of shape (..., D * 2**level, 2), float64
            The edited polygon (any orientation).

        Returns
        -------
        MRCurve
            A new curve; this one is unchanged.

        Examples
        --------
        >>> t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
        >>> mr = decompose(np.c_[np.cos(t) * (1 + 0.1 * np.cos(5 * t)), np.sin(t)])
        >>> moved = mr.edit(1, 2 * mr.reconstruct(level=1))
        >>> bool(np.allclose(moved.reconstruct(), 2 * mr.reconstruct()))
        True
        """
        level = self._level(level)
        want = self.coarse_count * 2**level
        p = check_points(points, name="points")
        if p.shape[-2] != want:
            raise InputError(f"the polygon at level {level} has {want} vertices, got {p.shape[-2]}")
        lower = []
        for _ in range(level):
            p, d = analyze_step(p)
            lower.append(d)
        return MRCurve(p, lower[::-1] + list(self.details[level:]))

    def truncate(self, level):
        """The curve without the details finer than ``level`` (level-of-detail compression)."""
        return MRCurve(self.coarse, self.details[: self._level(level)])

    def save(self, path, *, level=None):
        """Write the coefficients to a compressed ``.npz`` file, up to ``level`` (finest when None).

        Dropping the finest levels is level-of-detail compression: the file then holds
        ``D * 2**level`` detail triangles and reconstructs that level exactly. The file is
        written beside its target and renamed over it when complete (:mod:`pipeline.atomic`).
        """
        from .writers.npz import save_npz  # the file layer, loaded when a curve is saved

        curve = self.truncate(self._level(level))
        arrays = {"coarse": curve.coarse, "levels": np.array(curve.levels)}
        for j, d in enumerate(curve.details):
            for f in Details._fields:
                arrays[f"{f}_{j}"] = getattr(d, f)
        save_npz(path, arrays)

    @classmethod
    def load(cls, path):
        """Read a curve written by :meth:`save`."""
        path = Path(path)
        try:
            with np.load(path) as z:
                n = int(z["levels"])
                details = [Details(*(z[f"{f}_{j}"] for f in Details._fields)) for j in range(n)]
                coarse = z["coarse"]
        except (OSError, KeyError, ValueError) as exc:
            raise InputError(f"{path}: not an MRCurve file written by MRCurve.save ({exc})") from None
        return cls(coarse, details)

    def __repr__(self):
        lead = self.coarse.shape[:-2]
        frames = f", frames={lead}" if lead else ""
        return f"MRCurve(coarse={self.coarse_count}, levels={self.levels}, points={self.n_points}{frames})"


def decompose(points, *, coarse=3):
    """Angle-length multiresolution analysis of a closed counterclockwise polygon.

    Parameters
    ----------
    points : ndarray of shape (N, 2) or (..., N, 2), float64
        Closed, last vertex not repeated, counterclockwise, ``N = coarse * 2**n``.
    coarse : int, keyword-only
        Number ``D >= 3`` of coarse vertices.

    Returns
    -------
    MRCurve
        ``n`` levels of details; ``decompose(P).reconstruct()`` equals ``P`` to rounding.

    Raises
    ------
    InputError
        When N is not ``coarse * 2**n`` (the message says which N would do) or the polygon is
        clockwise (reverse it with :func:`pipeline.orient_ccw`).

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 3 * 2**4, endpoint=False)
    >>> p = np.c_[np.cos(t), np.sin(t) + 0.2 * np.sin(7 * t)]
    >>> mr = decompose(p)
    >>> mr.levels, mr.coarse.shape
    (4, (3, 2))
    >>> float(np.abs(mr.reconstruct() - p).max()) < 1e-12
    True
    """
    p = check_points(points)
    n = check_resolution(p.shape[-2], coarse)
    require_ccw(p, func="pipeline.decompose")
    return _analyze(p, n)[0]


def _analyze(p, n):
    """``n`` analysis steps of ``p``: the MRCurve and every level's polygon, coarsest first.

    The polygons are the analysis's own (the input subsampled), not resynthesised.
    """
    details, polys = [], [p]
    for _ in range(n):
        p, d = analyze_step(p)
        details.append(d)
        polys.append(p)
    return MRCurve(p, details[::-1]), polys[::-1]


def to_angle_length(points):
    """(theta, l) coordinates of closed polygons (section 2 of the paper).

    ``theta[i]`` is the counterclockwise angle at ``P[i]`` from segment ``P[i] -> P[i+1]`` to
    ``P[i] -> P[i-1]`` (``pi`` on a straight run, the interior angle of a counterclockwise
    polygon), in ``[0, 2 pi)``; ``l[i] = |P[i+1] - P[i]|``.

    Parameters
    ----------
    points : ndarray of shape (..., N, 2), float64

    Returns
    -------
    theta, lengths : ndarray of shape (..., N), float64

    Examples
    --------
    >>> theta, l = to_angle_length(np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]]))
    >>> np.degrees(theta).round(6).tolist(), l.tolist()
    ([90.0, 90.0, 90.0, 90.0], [1.0, 1.0, 1.0, 1.0])
    """
    p = np.asarray(points, dtype=np.float64)
    d = cyclic_next(p) - p
    d_prev = cyclic_prev(d)
    turn = np.arctan2(_cross(d_prev, d), _dot(d_prev, d))
    theta = np.mod(np.pi - turn, 2 * np.pi)
    return theta, np.hypot(d[..., 0], d[..., 1])


def from_angle_length(theta, lengths, *, anchor=(0.0, 0.0), direction=0.0, closed=True):
    """Polygon from (theta, l) coordinates, given the anchor point and anchor direction.

    Parameters
    ----------
    theta, lengths : ndarray of shape (..., N), float64
        As returned by :func:`to_angle_length`; ``theta[0]`` is not needed.
    anchor : array_like of shape (..., 2), keyword-only
        The position of ``P[0]``.
    direction : float or ndarray of shape (...), keyword-only
        The angle (radians, counterclockwise from the x axis) of the segment ``P[0] -> P[1]``.
    closed : bool, keyword-only
        True: return the N vertices (the closing segment is implied). False: return the open
        chain of N + 1 points, the last being the end of the last segment (it equals ``P[0]``
        only when the coordinates describe a closed polygon).

    Returns
    -------
    points : ndarray of shape (..., N, 2) or (..., N + 1, 2), float64

    Examples
    --------
    >>> sq = np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]])
    >>> bool(np.allclose(from_angle_length(*to_angle_length(sq)), sq))
    True
    """
    theta = np.asarray(theta, dtype=np.float64)
    lengths = np.asarray(lengths, dtype=np.float64)
    turn = np.pi - theta[..., 1:]
    phi = np.concatenate(
        [np.zeros(turn.shape[:-1] + (1,)), np.cumsum(turn, axis=-1)], axis=-1
    ) + np.asarray(direction, dtype=np.float64)[..., None]
    steps = lengths[..., None] * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    anchor = np.asarray(anchor, dtype=np.float64)[..., None, :]
    chain = np.concatenate([np.broadcast_to(anchor, steps.shape[:-2] + (1, 2)), anchor + np.cumsum(steps, axis=-2)], axis=-2)
    return chain[..., :-1, :] if closed else chain
