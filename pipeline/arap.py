"""As-rigid-as-possible interpolation of the coarse polygon (Alexa, Cohen-Or, Levin 2000).

Contour convention: ``points : ndarray of shape (D, 2), float64``, (x, y), closed, last vertex
not repeated, counterclockwise (positive shoelace area in the coordinates given).

For each triangle of a triangulation that is valid (positively oriented) in both polygons, the
affine map ``A`` from its source to its target triangle is split into a rotation and a
symmetric stretch, ``A = R(gamma) S``, and interpolated as ``A(t) = R(t gamma) ((1 - t) I + t S)``.
With one triangle (D = 3) this is the whole interpolation. With more, the vertex positions at
time t are the least-squares fit of all triangles' maps to their ``A(t)`` (Alexa's method); the
translation, which the fit leaves free, is fixed by moving the vertices' centroid linearly.
The fit's normal matrix depends only on the source, so it is inverted once for all frames.
"""

import numpy as np

from .errors import InputError
from .geometry import check_points

__all__ = ["RigidPath", "common_triangulation", "polar_rotation", "triangle_quality"]


def triangle_quality(p, tri):
    """Scale-free shape quality of triangles (K, 3) of polygon p (..., D, 2): 1 equilateral, < 0 clockwise."""
    a, b, c = p[..., tri[:, 0], :], p[..., tri[:, 1], :], p[..., tri[:, 2], :]
    e1, e2 = b - a, c - a
    area2 = e1[..., 0] * e2[..., 1] - e1[..., 1] * e2[..., 0]
    norms = (e1**2).sum(-1) + (e2**2).sum(-1) + ((c - b) ** 2).sum(-1)
    return 2 * np.sqrt(3) * area2 / np.where(norms > 0, norms, 1.0)


def common_triangulation(source, target):
    """A triangulation of the polygon, by diagonals, positively oriented in both shapes.

    Of all such triangulations the one whose worst triangle (in either shape) is best is
    chosen, by dynamic programming over the polygon's sub-chains (O(D**3)).

    Parameters
    ----------
    source, target : ndarray of shape (D, 2), float64

    Returns
    -------
    triangles : ndarray of shape (D - 2, 3), int
        Vertex indices ``i < k < j`` of each triangle, or None when no common valid
        triangulation exists.

    Examples
    --------
    >>> sq = np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]])
    >>> common_triangulation(sq, sq).tolist()
    [[0, 1, 2], [0, 2, 3]]
    """
    d = len(source)
    all_tri = np.array([(i, k, j) for i in range(d) for k in range(i + 1, d) for j in range(k + 1, d)])
    q = np.minimum(triangle_quality(source, all_tri), triangle_quality(target, all_tri))
    score = {tuple(t): s for t, s in zip(all_tri.tolist(), q.tolist())}
    best = {}
    choice = {}
    for span in range(1, d):
        for i in range(d - span):
            j = i + span
            if span == 1:
                best[i, j] = np.inf
                continue
            cands = [(min(score[i, k, j], best[i, k], best[k, j]), k) for k in range(i + 1, j)]
            best[i, j], choice[i, j] = max(cands)
    if not best[0, d - 1] > 0:
        return None
    out, stack = [], [(0, d - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        k = choice[i, j]
        out.append((i, k, j))
        stack += [(k, j), (i, k)]
    return np.array(sorted(out))


def polar_rotation(a):
    """Rotation angle ``gamma`` and symmetric part ``S`` of 2x2 maps with positive determinant.

    For a 2x2 matrix the rotation of the polar decomposition ``A = R(gamma) S`` has the closed
    form ``gamma = atan2(a10 - a01, a00 + a11)`` (in (-pi, pi]); ``S = R(gamma)^T A`` is then
    symmetric positive definite.

    Parameters
    ----------
    a : ndarray of shape (..., 2, 2), float64

    Returns
    -------
    gamma : ndarray of shape (...)
    s : ndarray of shape (..., 2, 2)

    Examples
    --------
    >>> g, s = polar_rotation(np.array([[0., -2.], [2., 0.]]))
    >>> round(float(np.degrees(g)), 6), s.round(6).tolist()
    (90.0, [[2.0, 0.0], [0.0, 2.0]])
    """
    a = np.asarray(a, dtype=np.float64)
    gamma = np.arctan2(a[..., 1, 0] - a[..., 0, 1], a[..., 0, 0] + a[..., 1, 1])
    c, s = np.cos(gamma), np.sin(gamma)
    rt = np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], -2)
    return gamma, rt @ a


class RigidPath:
    """As-rigid-as-possible path between two coarse polygons.

    Parameters
    ----------
    source, target : ndarray of shape (D, 2), float64
        Counterclockwise polygons with the same number of vertices.
    triangles : ndarray of shape (D - 2, 3), int, optional, keyword-only
        The triangulation to use; by default :func:`common_triangulation`.

    Raises
    ------
    InputError
        When no triangulation is positively oriented in both polygons.

    Examples
    --------
    >>> tri = np.array([[0., 0.], [2., 0.], [0., 1.]])
    >>> path = RigidPath(tri, tri @ np.array([[0., 1.], [-1., 0.]]))  # turned by 90 degrees
    >>> path(0.5).round(6).tolist()
    [[-0.069036, -0.207107], [1.345178, 1.207107], [-0.776142, 0.5]]
    """

    def __init__(self, source, target, *, triangles=None):
        src = check_points(source, name="source", allow_frames=False)
        tgt = check_points(target, name="target", allow_frames=False)
        if src.shape != tgt.shape:
            raise InputError(f"source and target coarse polygons differ in shape: {src.shape} and {tgt.shape}")
        if triangles is None:
            triangles = common_triangulation(src, tgt)
            if triangles is None:
                raise InputError(
                    f"the {len(src)}-vertex coarse polygons have no triangulation that is positively "
                    "oriented in both shapes; use fewer coarse vertices or other anchors"
                )
        self.source, self.target, self.triangles = src, tgt, np.asarray(triangles)
        tri = self.triangles
        d = len(src)
        # edge matrices [b - a, c - a] as columns, one per triangle: (K, 2, 2)
        e_src = np.stack([src[tri[:, 1]] - src[tri[:, 0]], src[tri[:, 2]] - src[tri[:, 0]]], axis=-1)
        e_tgt = np.stack([tgt[tri[:, 1]] - tgt[tri[:, 0]], tgt[tri[:, 2]] - tgt[tri[:, 0]]], axis=-1)
        inv_src = np.linalg.inv(e_src)
        gamma, self._stretch = polar_rotation(e_tgt @ inv_src)
        # neighbouring triangles must turn the same way round: keep every angle within pi of the first
        self._gamma = gamma[0] + np.angle(np.exp(1j * (gamma - gamma[0])))
        # the map of triangle k applied to unknown vertices V (D, 2) is V^T H_k with H_k = M_k inv_src_k
        sel = np.zeros((len(tri), d, 2))
        k = np.arange(len(tri))
        sel[k, tri[:, 1], 0] += 1
        sel[k, tri[:, 2], 1] += 1
        sel[k, tri[:, 0], :] -= 1
        self._h = sel @ inv_src  # (K, D, 2)
        self._kinv = np.linalg.pinv(np.einsum("kdi,kei->de", self._h, self._h))  # (D, D), null space: translation
        self._c_src, self._c_tgt = src.mean(axis=0), tgt.mean(axis=0)

    def maps(self, t):
        """The interpolated maps ``A_k(t)`` of every triangle, shape ``t.shape + (K, 2, 2)``."""
        t = np.asarray(t, dtype=np.float64)[..., None]
        g = t * self._gamma
        c, s = np.cos(g), np.sin(g)
        rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
        eye = np.eye(2)
        return rot @ ((1 - t)[..., None, None] * eye + t[..., None, None] * self._stretch)

    def __call__(self, t):
        """Coarse polygons at times ``t``: ndarray of shape ``t.shape + (D, 2)``."""
        t = np.asarray(t, dtype=np.float64)
        rhs = np.einsum("...kij,kdj->...id", self.maps(t), self._h)  # (..., 2, D)
        centred = np.einsum("...id,de->...ei", rhs, self._kinv)  # (..., D, 2), centroid 0
        centroid = (1 - t)[..., None] * self._c_src + t[..., None] * self._c_tgt
        return centred + centroid[..., None, :]
