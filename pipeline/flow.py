"""Curve-shortening flow: a path from a simple polygon towards a convex one that never crosses itself.

Contour convention: ``points : ndarray of shape (N, 2), float64``, (x, y), closed, last vertex
not repeated, counterclockwise (see :mod:`pipeline.geometry`).

Under curve-shortening flow every point of a curve moves along its normal at the speed of its
curvature. Gage, Hamilton and Grayson showed that a simple closed curve stays simple and becomes
convex before it shrinks to a point: coils unwind from their tips and thin parts retract, and
no part ever passes through another. Here the flow is Dziuk's semi-implicit scheme (1991): each
step solves ``(M + tau K) x' = M x`` with the lumped mass M and the stiffness K of the polygon's
own edge lengths (a cyclic tridiagonal system, :func:`solve_cyclic`), for a step ``tau`` of
(STEP times the shape's extent) squared. Arc-length weights matter: with the plain second
difference, vertices that crowd at a retracting tip hardly move while the sparse arms beside
them sweep over them (a spring's coils crossed within 30 steps). The vertices are not respaced
(that would slide every vertex along the curve as coils shorten, a motion three times larger
than the flow's own on a spring); they gather where parts retract. After each step the curve is
scaled about its centroid back to its extent and put back where it was, so that it turns round
without shrinking.

The flow is computed lazily, as far as asked (:meth:`Flow.until`), and kept as checkpoints, one
whenever a vertex has moved CHECKPOINT of the extent; a :class:`FlowPath` is read at any fraction
of its motion (:meth:`FlowPath.at`), paced by the largest vertex motion.

:class:`pipeline.MRMorph` uses it where the multiresolution morph of two shapes would cross
itself: both shapes flow until the morph of the flowed shapes is clean, and the morph runs
source -> (flow) -> flowed source -> (MR) -> flowed target -> (flow, backwards) -> target.

Examples
--------
>>> t = np.linspace(0, 2 * np.pi, 96, endpoint=False)
>>> star = np.c_[np.cos(t), np.sin(t)] * (1 + 0.4 * np.cos(5 * t))[:, None]
>>> path = Flow(star).until(0.05)
>>> len(path.checkpoints) > 1, bool(np.array_equal(path.at(0.0), star)), bool(convexity_defect(path.end) <= 0.05)
(True, True, True)
"""

import numpy as np

from .geometry import cyclic_next, cyclic_prev, extent
from .multires import to_angle_length

__all__ = ["Flow", "FlowPath", "convexity_defect", "solve_cyclic", "STEP", "CONVEX", "CHECKPOINT", "MAX_STEPS"]

#: The length of one flow step (the square root of its time), as a fraction of the shape's extent:
#: checkpoints stay simple and so do the straight moves between them (a step twice as long made
#: moves between checkpoints cross on springs).
STEP = 0.024
#: The flow stops once the curve is this close to convex (see :func:`convexity_defect`).
CONVEX = 0.02
#: A checkpoint is kept whenever a vertex has moved this fraction of the extent since the last.
CHECKPOINT = 0.004
#: The most flow steps a shape takes (MPEG-7's springs reach convexity defect 0.4 in about 50).
MAX_STEPS = 1000


def convexity_defect(points):
    """How far a closed polygon is from convex: its total absolute turning over 2 pi, minus 1.

    0 for a convex polygon, 0.5 for an L, about 3 for a star with five deep arms, 10 to 40 for the
    outline of a spring (its coils, and the pixel steps of a traced outline).

    Parameters
    ----------
    points : ndarray of shape (..., N, 2), float64

    Returns
    -------
    ndarray of shape (...)

    Examples
    --------
    >>> float(convexity_defect(np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]])))
    0.0
    """
    theta, _ = to_angle_length(points)  # the turn at a vertex is pi - theta
    return np.abs(np.pi - theta).sum(axis=-1) / (2 * np.pi) - 1.0


class FlowPath:
    """A piece of a flow: checkpoints (K, N, 2), their cumulative largest vertex motion (K,), their defects (K,).

    The first checkpoint is where the piece starts (the input shape, exactly, for a whole flow).
    """

    def __init__(self, checkpoints, motion, defects):
        self.checkpoints, self.motion, self.defects = checkpoints, motion, defects

    @property
    def end(self):
        """The last checkpoint, (N, 2)."""
        return self.checkpoints[-1]

    @property
    def length(self):
        """The largest distance a vertex travels, summed along the path (in the shape's units)."""
        return float(self.motion[-1])

    def at(self, u):
        """The polygon at motion fractions ``u`` (0: the start, 1: the end), linear between checkpoints.

        Returns
        -------
        ndarray of shape ``np.shape(u) + (N, 2)``
        """
        u = np.asarray(u, dtype=np.float64)
        if len(self.motion) == 1 or self.motion[-1] == 0:
            return np.broadcast_to(self.checkpoints[0], u.shape + self.checkpoints.shape[1:]).copy()
        s = self.motion / self.motion[-1]
        k = np.clip(np.searchsorted(s, u, side="right") - 1, 0, len(s) - 2)
        w = np.clip((u - s[k]) / np.maximum(s[k + 1] - s[k], 1e-300), 0.0, 1.0)[..., None, None]
        return (1 - w) * self.checkpoints[k] + w * self.checkpoints[k + 1]


def solve_cyclic(a, b, c, d):
    """Solve the cyclic tridiagonal system ``a[i] x[i-1] + b[i] x[i] + c[i] x[i+1] = d[i]`` (indices mod N).

    Cyclic reduction, numpy only: the odd unknowns are eliminated level by level, every level
    in a few array operations, down to an odd size or 48 unknowns at most, which are solved dense.
    Stable for diagonally dominant systems, such as the flow's.

    Parameters
    ----------
    a, b, c : ndarray of shape (N,), float64
        Sub-, main and super-diagonal; ``a[0]`` couples x[0] with x[N-1], ``c[N-1]`` x[N-1] with x[0].
    d : ndarray of shape (N, K), float64

    Returns
    -------
    ndarray of shape (N, K)

    Examples
    --------
    >>> n = 12
    >>> a, b, c = np.full(n, -1.0), np.full(n, 4.0), np.full(n, -1.0)
    >>> x = np.arange(2.0 * n).reshape(n, 2)
    >>> d = a[:, None] * np.roll(x, 1, axis=0) + b[:, None] * x + c[:, None] * np.roll(x, -1, axis=0)
    >>> bool(np.allclose(solve_cyclic(a, b, c, d), x))
    True
    """
    n = len(b)
    if n % 2 or n <= 48:
        m = np.diag(b).astype(np.float64)
        idx = np.arange(n)
        np.add.at(m, (idx, (idx - 1) % n), a)
        np.add.at(m, (idx, (idx + 1) % n), c)
        return np.linalg.solve(m, d)
    ev, od = slice(0, None, 2), slice(1, None, 2)
    bo, ao, co, do = b[od], a[od], c[od], d[od]
    bo_prev = np.roll(bo, 1)  # odd unknown i-1 for even i (i = 0 takes the last odd)
    alpha = -a[ev] / bo_prev
    gamma = -c[ev] / bo
    a2 = alpha * np.roll(ao, 1)
    b2 = b[ev] + alpha * np.roll(co, 1) + gamma * ao
    c2 = gamma * co
    d2 = d[ev] + alpha[:, None] * np.roll(do, 1, axis=0) + gamma[:, None] * do
    xe = solve_cyclic(a2, b2, c2, d2)
    x = np.empty_like(d, dtype=np.float64)
    x[ev] = xe
    x[od] = (do - ao[:, None] * xe - co[:, None] * np.roll(xe, -1, axis=0)) / bo[:, None]
    return x


def _dziuk(q, tau):
    """One semi-implicit step of x_t = x_ss, arc-length weights (Dziuk 1991): (M + tau K) x' = M x."""
    e = np.hypot(*(cyclic_next(q) - q).T)  # e[i]: the edge from vertex i to i + 1
    e = np.maximum(e, 1e-9 * e.max())
    w = tau / e
    w_prev = cyclic_prev(w, axis=0)
    mass = (e + cyclic_prev(e, axis=0)) / 2
    return solve_cyclic(-w_prev, mass + w + w_prev, -w, mass[:, None] * q)


def _centroid(p):
    """The mean of the vertices (N, 2), column by column (numpy reduces a last axis much faster)."""
    return np.array([p[:, 0].mean(), p[:, 1].mean()])


class Flow:
    """The curve-shortening flow of one simple counterclockwise polygon, computed as far as asked.

    Parameters
    ----------
    points : ndarray of shape (N, 2), float64
        The polygon, counterclockwise; the flow keeps its N vertices and its vertex 0 first.

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 96, endpoint=False)
    >>> star = np.c_[np.cos(t), np.sin(t)] * (1 + 0.4 * np.cos(5 * t))[:, None]
    >>> flow = Flow(star)
    >>> round(float(convexity_defect(star)), 2), bool(convexity_defect(flow.until(0.05).end) <= 0.05)
    (2.98, True)
    >>> bool(np.array_equal(flow.until(0.05).at(0.0), star))
    True
    """

    def __init__(self, points):
        p = np.array(points, dtype=np.float64)
        self.size, self.centre = float(extent(p)), _centroid(p)
        self.steps = 0
        self._q, self._moved = p, 0.0
        self._kept, self._motion, self._defects = [p], [0.0], [float(convexity_defect(p))]
        self._paths = {}  # k -> the FlowPath to checkpoint k (checkpoints never change once kept)

    def _step(self):
        """One step of the flow of STEP of the size; the extent and centroid kept."""
        q = self._q
        new = _dziuk(q, (STEP * self.size) ** 2)
        c = _centroid(new)
        new = self.centre + (new - c) * (self.size / float(extent(new)))
        self._moved += float(np.hypot(new[:, 0] - q[:, 0], new[:, 1] - q[:, 1]).max())
        self._q = new
        self.steps += 1
        defect = float(convexity_defect(new))
        if self._moved - self._motion[-1] >= CHECKPOINT * self.size:
            self._keep(defect)
        return defect

    def _keep(self, defect):
        self._kept.append(self._q)
        self._motion.append(self._moved)
        self._defects.append(defect)

    def until(self, defect, *, max_steps=MAX_STEPS):
        """The flow from the polygon to the first checkpoint of convexity defect at most ``defect``.

        The flow goes on from where an earlier call stopped; after ``max_steps`` steps in all it
        stops wherever it is.

        Returns
        -------
        FlowPath
        """
        d = np.asarray(self._defects)
        if not np.any(d <= defect):
            while self.steps < max_steps:
                now = self._step()
                if now <= defect:
                    if self._kept[-1] is not self._q:
                        self._keep(now)
                    break
            else:
                if self._kept[-1] is not self._q:
                    self._keep(float(convexity_defect(self._q)))
            d = np.asarray(self._defects)
        k = int(np.argmax(d <= defect)) if np.any(d <= defect) else len(d) - 1
        if k not in self._paths:
            self._paths[k] = FlowPath(np.stack(self._kept[: k + 1]), np.asarray(self._motion[: k + 1]), d[: k + 1])
        return self._paths[k]
