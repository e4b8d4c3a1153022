"""The baselines of the paper's comparisons (Figures 6 and 9): linear and intrinsic morphs.

Contour convention: ``points : ndarray of shape (N, 2), float64``, (x, y), closed, last vertex not
repeated, counterclockwise; source and target correspond vertex by vertex, and frames come as
``t.shape + (M, 2)``.

``"linear"``: vertex positions along straight lines. ``"intrinsic"``: Sederberg et al. 1993, the
angles and lengths of the fine polygon interpolated with no closing; it returns the OPEN chain of
N + 1 points, whose last point misses the first by the closure gap. ``"intrinsic-affine"``: the gap
spread linearly along the chain. ``"intrinsic-tweak"``: Sederberg's edge tweaking, the smallest
weighted change of the edge lengths that closes the polygon (closed form, two Lagrange multipliers).
"""

import numpy as np

from .errors import InputError
from .geometry import check_pair, check_times, interpolate, pin_ends
from .multires import check_resolution, from_angle_length, to_angle_length

__all__ = ["Baseline", "BASELINES"]


def _wrap(a):
    """Angles to [-pi, pi)."""
    return (a + np.pi) % (2 * np.pi) - np.pi


def _intrinsic_chain(src, tgt, t):
    """Sederberg's intrinsic interpolation: the open chain (..., N + 1, 2) and the edge data."""
    th_s, l_s = to_angle_length(src)
    th_t, l_t = to_angle_length(tgt)
    tt = t[..., None]
    theta = (1 - tt) * th_s + tt * th_t
    lengths = (1 - tt) * l_s + tt * l_t
    d_s, d_t = src[1] - src[0], tgt[1] - tgt[0]
    phi_s = np.arctan2(d_s[1], d_s[0])
    direction = phi_s + t * _wrap(np.arctan2(d_t[1], d_t[0]) - phi_s)
    anchor = (1 - t)[..., None] * src[0] + t[..., None] * tgt[0]
    chain = from_angle_length(theta, lengths, anchor=anchor, direction=direction, closed=False)
    return chain, lengths, l_s, l_t


def _intrinsic(src, tgt, t):
    return _intrinsic_chain(src, tgt, t)[0]


def _intrinsic_affine(src, tgt, t):
    chain, *_ = _intrinsic_chain(src, tgt, t)
    n = len(src)
    gap = chain[..., -1:, :] - chain[..., :1, :]
    return chain[..., :-1, :] - (np.arange(n) / n)[:, None] * gap


def _intrinsic_tweak(src, tgt, t):
    """Edge tweaking (Sederberg et al. 1993): minimise sum S_k**2 / w_k subject to closure."""
    chain, lengths, l_s, l_t = _intrinsic_chain(src, tgt, t)
    edges = np.diff(chain, axis=-2)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(lengths[..., None] > 0, edges / lengths[..., None], 0.0)
    diff = np.abs(l_s - l_t)
    tol = max(1e-4 * diff.max(), 1e-9 * l_s.mean())
    w = np.maximum(diff, tol) ** 2  # weights: edges that change more may change more
    c, s = unit[..., 0], unit[..., 1]
    gap = np.stack([edges[..., 0].sum(axis=-1), edges[..., 1].sum(axis=-1)], axis=-1)  # what the chain misses the start by
    m00, m01, m11 = (w * c * c).sum(-1), (w * c * s).sum(-1), (w * s * s).sum(-1)
    det = m00 * m11 - m01**2
    det = np.where(det > 0, det, 1.0)
    mu0 = (m11 * gap[..., 0] - m01 * gap[..., 1]) / det
    mu1 = (m00 * gap[..., 1] - m01 * gap[..., 0]) / det
    tweak = -w * (mu0[..., None] * c + mu1[..., None] * s)
    closed_edges = (lengths + tweak)[..., None] * unit
    start = chain[..., :1, :]
    return np.concatenate([start, start + np.cumsum(closed_edges[..., :-1, :], axis=-2)], axis=-2)


#: The frames of each baseline, ``f(source, target, t)``.
BASELINES = {
    "linear": interpolate,
    "intrinsic": _intrinsic,
    "intrinsic-affine": _intrinsic_affine,
    "intrinsic-tweak": _intrinsic_tweak,
}


class Baseline:
    """A baseline method prepared for two contours: frames at any times, subsampled to any level.

    It answers as an :class:`pipeline.MRMorph` does where the two meet (``frames``, ``settle``,
    ``same_frames``), and has no coarse-vertex ``shift`` and no ``path`` (both None).

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    >>> a = np.c_[np.cos(t), np.sin(t)]
    >>> Baseline("linear", a, 2 * a).frames(np.array([0.5]), level=0).round(3).tolist()  # 3 of the 12 vertices
    [[[1.5, 0.0], [-0.75, 1.299], [-0.75, -1.299]]]
    """

    shift = None
    path = None
    settled = True

    def __init__(self, method, source, target, *, coarse=3):
        self.method = method
        self.source, self.target = check_pair(source, target)
        self.coarse = coarse
        self._frames = BASELINES[method]

    def settle(self):
        return self

    def same_frames(self, other):
        return other is self

    def frames(self, t, *, level=None):
        """The frames at times ``t``; with ``level``, every ``2**(n - level)``-th vertex (``N = coarse * 2**n``);
        at t = 0 and t = 1 the source and the target themselves, to the bit."""
        t = check_times(t)
        frames = self._frames(self.source, self.target, t)
        step = 1
        if level is not None:
            n = check_resolution(len(self.source), self.coarse, name="source")
            if not isinstance(level, (int, np.integer)) or isinstance(level, bool) or not 0 <= level <= n:
                raise InputError(f"level must be an integer from 0 to {n}, got {level!r}")
            step = 2 ** (n - level)
            frames = frames[..., ::step, :]
        src, tgt = self.source, self.target
        if frames.shape[-2] != len(src[::step]):  # the open chains of 'intrinsic': the closing point too
            src, tgt = np.concatenate([src, src[:1]]), np.concatenate([tgt, tgt[:1]])
        return pin_ends(frames, t, src[::step], tgt[::step])
