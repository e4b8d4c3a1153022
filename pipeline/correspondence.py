"""Correspondence: which point of the target each source vertex meets (between resampling and morph).

Contour convention: ``points : ndarray of shape (N, 2), float64``, (x, y), closed, last vertex
not repeated, counterclockwise (positive shoelace area in the coordinates given; see
:mod:`pipeline.geometry`).

The morph takes vertex k of the source to vertex k of the target. :func:`correspond` decides
which point of the target that is, by re-parametrising the target: the result has the source's
N points, every one on the target's own polyline, in the target's order, starting wherever the
matching says source vertex 0 lands. The source is never changed.

``match="minx"``
    The target starts at its vertex of minimal x (ties: minimal y), as the source does, and is
    resampled uniformly by arc length: the paper's "correspond geographically" start, and what
    the pipeline did before this stage existed. A shape and its rotated copy do not correspond
    so: the morph squeezes the shape through a blob instead of turning it.

``match="shift"``
    The cyclic shift of the target that brings it closest to the source under a similarity
    (rotation, uniform scale, translation; never a reflection). With centred complex
    coordinates ``z`` (source) and ``w`` (target), the best similarity for shift ``s`` leaves
    ``1 - |c(s)|**2 / (|z|**2 |w|**2)`` of the squared norm, ``c(s) = sum_k z[k] conj(w[k + s])``;
    all N values of ``c`` come from one FFT cross-correlation, O(N log N). Shifts whose distance
    is within :data:`SHIFT_TIE` (relative) of the best nearly tie (a square and a circle tie
    everywhere, a symmetric shape with itself several times); of those the one that needs the
    least rotation ``|arg c(s)|`` wins, so that a square bulges into a circle instead of spinning.

``match="elastic"``
    A non-uniform correspondence, so that features meet features at different arc lengths. Both
    curves are sampled at :data:`ELASTIC_GRID` points evenly by arc length; a monotone path
    through the grid of (source point, target point) pairs is found by dynamic programming from
    the best shift, each step advancing 1 to 3 points on either curve (slopes from 1/3 to 3: no
    point runs backwards, no arc shrinks to nothing). A step is scored by the square-root-velocity
    (elastic) inner product of its two chords, ``Re(q_a conj(R q_b))`` with ``q = c / sqrt(|c|)``
    for a chord ``c``: for curves of equal length this is ``sqrt(l_a l_b) cos(angle)``, largest
    when the chords are parallel and of equal length, and indifferent to where the curves are.
    The rotation ``R`` starts at the best shift's and is refit to the matched chords after each of
    :data:`ELASTIC_PASSES` passes; passes alternate their fixed pair between source point 0 and
    the source's opposite point, so neither end is stuck where the shift put it. Finally each grid
    node's target position is polished below the grid's resolution by coordinate ascent of the
    same score, and the target is sampled at the map's value of every source vertex.
"""

from typing import NamedTuple

import numpy as np

from .choices import check_choice
from .geometry import check_points, require_ccw, start_at_min_x
from .sampling import arc_fractions, points_at, resample

__all__ = ["travel_ratio", "correspond", "best_shift", "elastic_map", "ShiftMatch"]

#: Shifts whose Procrustes distance is within this fraction of the best one (plus rounding) tie;
#: the tie goes to the least rotation. A traced square and circle tie within 1.8% at every shift
#: (raster noise); two frogs of MPEG-7 have a second-best shift 8% worse, which should not win.
SHIFT_TIE = 0.05

#: Points per curve on the dynamic-programming grid of the elastic matching, and its passes.
#: 256 points put the worst frame of a warped copy within 0.01 of the source (0.007 median;
#: 0.015 with 128) for about 30 ms at any N; 512 points gain little after the polish. A second
#: pass frees the point that the first one fixed; a third changes the map a little more.
ELASTIC_GRID = 256
ELASTIC_PASSES = 3

#: Steps of the elastic path (source points, target points): coprime, so no step is two others.
MOVES = ((1, 1), (1, 2), (2, 1), (1, 3), (3, 1), (2, 3), (3, 2))


class ShiftMatch(NamedTuple):
    """The best cyclic shift of the target: ``target[shift]`` meets ``source[0]``.

    ``rotation`` (radians) turns the shifted target onto the source; ``distance`` is the
    Procrustes distance left (0 for a similar copy, see :func:`pipeline.geometry.procrustes_distance`).
    """

    shift: int
    rotation: float
    distance: float


def _complex(points):
    return points[..., 0] + 1j * points[..., 1]


def best_shift(source, target):
    """The cyclic shift of ``target`` closest to ``source`` under a similarity, all N shifts at once.

    Parameters
    ----------
    source, target : ndarray of shape (N, 2), float64
        The same number of vertices.

    Returns
    -------
    ShiftMatch

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    >>> egg = np.c_[np.cos(t) + 0.3 * np.cos(2 * t), np.sin(t)]
    >>> best_shift(egg, np.roll(2 * egg[:, ::-1] * [-1, 1], -5, axis=0))   # turned by 90 degrees
    ShiftMatch(shift=7, rotation=-1.5707963267948966, distance=0.0)
    """
    z = _complex(np.asarray(source, dtype=np.float64))
    w = _complex(np.asarray(target, dtype=np.float64))
    z, w = z - z.mean(), w - w.mean()
    # c[s] = sum_k z[k] conj(w[k + s]), for every s at once
    c = np.conj(np.fft.ifft(np.fft.fft(w) * np.conj(np.fft.fft(z))))
    norms = np.vdot(z, z).real * np.vdot(w, w).real
    if norms == 0:
        return ShiftMatch(0, 0.0, 0.0)
    dist = np.sqrt(np.clip(1.0 - np.abs(c) ** 2 / norms, 0.0, 1.0))
    rotation = np.angle(c)
    tied = np.flatnonzero(dist <= dist.min() * (1 + SHIFT_TIE) + 1e-9)
    s = int(tied[np.argmin(np.abs(rotation[tied]))])
    return ShiftMatch(s, float(rotation[s]), float(dist[s]))


def travel_ratio(source, target):
    """How much further the vertices travel as they correspond (vertex i to vertex i) than with the best
    cyclic shift of the target (:func:`best_shift`): mean distance over mean distance, 1 or more.

    Two upright shapes whose first vertices lie a quarter of the way round from each other (as an A's
    and a B's vertices of minimal x do): matched vertex to vertex, the morph turns the shape by a
    quarter turn on the way, and its vertices travel far more than with the best shift:

    >>> t = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    >>> egg = np.c_[np.cos(t) + 0.4 * np.cos(2 * t), np.sin(t)] * 50
    >>> bool(travel_ratio(egg, np.roll(egg, 16, axis=0) + [10.0, 0.0]) > 5), travel_ratio(egg, egg + [10.0, 0.0])
    (True, 1.0)
    """
    source, target = np.asarray(source, dtype=np.float64), np.asarray(target, dtype=np.float64)
    shifted = np.roll(target, -best_shift(source, target).shift, axis=0)
    direct = np.hypot(*(target - source).T).mean()
    best = np.hypot(*(shifted - source).T).mean()
    return float(max(direct / best, 1.0)) if best > 0 else (1.0 if direct == 0 else float("inf"))


def _srv(chords):
    """Square-root velocities ``c / sqrt(|c|)`` of complex chords (0 for a chord of length 0)."""
    size = np.abs(chords)
    return np.where(size > 0, chords / np.sqrt(np.where(size > 0, size, 1.0)), 0.0)


def _best_path(zs, zt):
    """The best monotone path from (0, 0) to (m, m) through the grid of two closed point rings (m,).

    Returns the path's nodes (K, 2) and the rotation that best fits its matched chords.
    """
    m = len(zs)
    steps = sorted({d for move in MOVES for d in move})
    qa = {d: _srv(np.roll(zs, -d) - zs) for d in steps}
    qb = {d: _srv(np.roll(zt, -d) - zt) for d in steps}
    di, dj = np.array(MOVES).T
    pad, width = max(steps), m + 1 + max(steps)
    # score[k, i, j]: the score of step k that ENDS at (i, j); -inf where it would start off the grid
    score = np.full((len(MOVES), m + 1, m + 1), -np.inf)
    for k, (a, b) in enumerate(MOVES):
        score[k, a:, b:] = np.real(np.multiply.outer(qa[a][: m + 1 - a], np.conj(qb[b][: m + 1 - b])))
    # best totals on a table padded by `pad` rows and columns of -inf, so that every step's
    # predecessor is one flat gather: row i's candidates are total[i - di, j - dj] + score[:, i, j]
    total = np.full((m + 1 + pad, width), -np.inf)
    total[pad, pad] = 0.0
    flat = total.reshape(-1)
    back = ((pad - di) * width + (pad - dj))[:, None] + np.arange(m + 1)
    for i in range(1, m + 1):
        cand = flat.take(back + i * width)
        cand += score[:, i]
        np.max(cand, axis=0, out=total[pad + i, pad:])
    # walk back: at each node, the step whose predecessor's total plus its score gave the best
    nodes, fit = [(m, m)], 0j
    i = j = m
    while i > 0:
        k = int(np.argmax(total[pad + i - di, pad + j - dj] + score[:, i, j]))
        a, b = MOVES[k]
        i, j = i - a, j - b
        fit += qa[a][i] * np.conj(qb[b][j])
        nodes.append((i, j))
    return np.array(nodes[::-1]), float(np.angle(fit)) if fit != 0 else 0.0


def _map_at(u_nodes, g_nodes, u):
    """The path's target fraction at source fractions ``u`` in [0, 1): nodes span one turn from u_nodes[0]."""
    wrap = u < u_nodes[0]
    return np.interp(np.where(wrap, u + 1.0, u), u_nodes, g_nodes) - wrap


def _polish(zs, target, g, turn, *, sweeps=4, candidates=9):
    """Refine the target fractions ``g`` (m + 1,) of evenly spaced source points ``zs`` (m,) below the grid.

    Coordinate ascent of the elastic score: every other node in turn tries ``candidates`` positions
    between its neighbours (kept a quarter of a grid step away from them), the search range
    halving each sweep. ``g[m] = g[0] + 1`` closes the ring.
    """
    m = len(zs)
    qa = _srv(np.roll(zs, -1) - zs)  # source chord i -> i + 1
    g = g.copy()
    reach, gap = 0.5 / m, 0.25 / m
    offsets = np.linspace(-1.0, 1.0, candidates)[:, None]
    for _ in range(sweeps):
        for parity in (0, 1):
            idx = np.arange(parity, m, 2)
            lo = np.where(idx > 0, g[idx - 1], g[m - 1] - 1.0)
            hi = g[idx + 1]
            cand = np.clip(g[idx] + reach * offsets, lo + gap, hi - gap)
            here = _complex(points_at(target, cand)) * turn
            before = _complex(points_at(target, lo)) * turn
            after = _complex(points_at(target, hi)) * turn
            fit = np.real(qa[idx - 1] * np.conj(_srv(here - before))) + np.real(qa[idx] * np.conj(_srv(after - here)))
            g[idx] = cand[np.argmax(fit, axis=0), np.arange(len(idx))]
            g[m] = g[0] + 1.0
        reach /= 2
    return g


def elastic_map(source, target, *, grid=ELASTIC_GRID, passes=ELASTIC_PASSES):
    """Where each source vertex meets the target: target arc fractions by elastic matching.

    Parameters
    ----------
    source : ndarray of shape (N, 2), float64
    target : ndarray of shape (M, 2), float64
        Any number of vertices.
    grid : int, keyword-only
        Points per curve on the dynamic-programming grid.
    passes : int, keyword-only
        Alternations of matching and rotation fitting.

    Returns
    -------
    fractions : ndarray of shape (N,), float64
        Arc-length positions on the target (as fractions of its perimeter from its vertex 0,
        modulo 1), strictly increasing once unwrapped and spanning less than one turn.

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    >>> egg = np.c_[np.cos(t) + 0.3 * np.cos(2 * t), np.sin(t)]
    >>> later = np.roll(egg, -12, axis=0)   # the same egg, from another vertex
    >>> f = elastic_map(egg, later)          # source vertex k is vertex k - 12 of ``later``:
    >>> exact = arc_fractions(later)[(np.arange(48) - 12) % 48]
    >>> bool(np.abs(np.mod(f - exact + 0.5, 1) - 0.5).max() < 0.005)
    True
    """
    u = np.arange(grid) / grid
    start = best_shift(points_at(source, u), points_at(target, u))
    turn = start.rotation
    u_nodes = g_nodes = None
    anchor_u, anchor_g = 0.0, start.shift / grid
    for k in range(passes):
        if k:  # alternate the fixed pair between source point 0 and the opposite point
            anchor_u = 0.5 * (k % 2)
            anchor_g = float(_map_at(u_nodes, g_nodes, np.array(anchor_u)))
        zs = _complex(points_at(source, anchor_u + u))
        zt = _complex(points_at(target, anchor_g + u)) * np.exp(1j * turn)
        nodes, correction = _best_path(zs, zt)
        turn += correction
        u_nodes, g_nodes = anchor_u + nodes[:, 0] / grid, anchor_g + nodes[:, 1] / grid
    g = _map_at(u_nodes, g_nodes, u)
    g = _polish(_complex(points_at(source, u)), target, np.r_[g, g[0] + 1.0], np.exp(1j * turn))
    return np.interp(arc_fractions(source)[:-1], np.r_[u, 1.0], g)


def correspond(source, target, *, match="minx"):
    """The target re-parametrised so that its vertex k meets source vertex k.

    Parameters
    ----------
    source : ndarray of shape (N, 2), float64
        Closed, counterclockwise; never changed.
    target : ndarray of shape (M, 2), float64
        Closed, counterclockwise, any number of vertices (a dense contour gives the most exact
        points; ``'minx'`` and ``'shift'`` first resample it evenly to N points when ``M != N``).
    match : {'minx', 'shift', 'elastic'}, keyword-only
        How to match (see the module's description): ``'minx'`` (the default, as everywhere in
        the package) starts at the vertex of minimal x;
        ``'shift'`` takes the best cyclic shift under a similarity; ``'elastic'`` a monotone
        non-uniform map that lets features meet features.

    Returns
    -------
    points : ndarray of shape (N, 2), float64
        A new array: every point on the target's polyline, in its order (counterclockwise),
        vertex k meeting ``source[k]``.

    Raises
    ------
    InputError
        An unknown ``match``, a malformed or clockwise contour.

    Examples
    --------
    A square and a copy turned by 90 degrees: the shift finds the vertex that the turn moved
    vertex 0 to.

    >>> sq = resample(np.array([[0., 0.], [4., 0.], [4., 2.], [0., 2.]]), 12)
    >>> turned = start_at_min_x(sq @ np.array([[0., 1.], [-1., 0.]]))
    >>> matched = correspond(sq, turned, match="shift")
    >>> bool(np.allclose(matched, sq @ np.array([[0., 1.], [-1., 0.]])))
    True
    """
    check_choice("match", match)
    src = check_points(source, name="source", allow_frames=False)
    tgt = check_points(target, name="target", allow_frames=False)
    require_ccw(src, name="source", func="pipeline.correspond")
    require_ccw(tgt, name="target", func="pipeline.correspond")
    n = len(src)
    if match == "elastic":
        return points_at(tgt, elastic_map(src, tgt))
    if match == "minx":
        tgt = start_at_min_x(tgt)
    if len(tgt) != n:
        tgt = resample(tgt, n)
    if match == "minx":
        return tgt
    return np.roll(tgt, -best_shift(src, tgt).shift, axis=0)
