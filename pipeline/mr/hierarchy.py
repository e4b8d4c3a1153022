"""The MR morph of one fixed hierarchy: both shapes decomposed on the same coarse vertices, frames at any t and level.

Contour convention: ``points : ndarray of shape (N, 2), float64``, (x, y), closed, last vertex not
repeated, counterclockwise, ``N = D * 2**n``; source and target correspond vertex by vertex.

Which vertices are coarse is a :class:`Choice`: shifting both shapes cyclically by the same
``shift`` before decomposing, and the frames back afterwards, keeps the correspondence but builds
another hierarchy. The level whose polygon moves as rigidly as possible is ``rigid`` (0, the coarse
polygon, unless no shift makes it positively oriented in both shapes), and ``linear`` is the last
resort where the coarse polygon moves in straight lines.
"""

from typing import NamedTuple

import numpy as np

from ..arap import RigidPath
from ..geometry import interpolate
from ..multires import _analyze, check_resolution
from .details import DetailPath, even_step

__all__ = ["Choice", "Hierarchy", "LinearPath", "FRAME_BLOCK"]

#: Vertex-frames synthesised together; longer runs of times are done block by block, so that the
#: working arrays stay small enough for the caches.
FRAME_BLOCK = 400_000


class Choice(NamedTuple):
    """A choice of coarse vertices: the cyclic ``shift``, the ``rigid`` level, a ``linear`` coarse path."""

    shift: int
    rigid: int = 0
    linear: bool = False


class LinearPath:
    """Coarse vertices moved in straight lines: the last resort when no rigid path exists."""

    def __init__(self, source, target):
        self.source, self.target = np.asarray(source, float), np.asarray(target, float)

    def __call__(self, t):
        return interpolate(self.source, self.target, t)


def trailing_zeros(s):
    """The power of two that divides the shift ``s`` (64 for 0)."""
    return (s & -s).bit_length() - 1 if s else 64


class Hierarchy:
    """The MR morph of source and target on the hierarchy of ``choice``.

    Parameters
    ----------
    source, target : ndarray of shape (N, 2), float64
        Checked contours, ``N = coarse * 2**n``.
    choice : Choice
    coarse : int, keyword-only
        Number D of coarse vertices.

    Attributes
    ----------
    choice : Choice
    levels : int
        The finest level n.
    source_mr, target_mr : MRCurve
        The decompositions of the shifted shapes.
    coarse_path : RigidPath or LinearPath
        The path of the polygons of level ``choice.rigid``.
    """

    def __init__(self, source, target, choice, *, coarse):
        shift, rigid, linear = choice
        self.choice, self.coarse = choice, coarse
        self.levels = n = check_resolution(len(source), coarse, name="source")
        self.source_mr, polys_s = _analyze(np.roll(source, -shift, axis=0), n)
        self.target_mr, polys_t = _analyze(np.roll(target, -shift, axis=0), n)
        self.coarse_path = LinearPath(polys_s[0], polys_t[0]) if linear else RigidPath(polys_s[rigid], polys_t[rigid])
        self._polygons = polys_s, polys_t
        self._details = [None] * n  # built when a frame first needs the level (a preview needs few)

    def detail(self, j):
        """How the details of level j move (level j to j + 1), built on first use."""
        if self._details[j] is None:
            s, t = self._polygons
            self._details[j] = DetailPath(self.source_mr.details[j], self.target_mr.details[j], s[j + 1], t[j + 1])
        return self._details[j]

    @property
    def rules(self):
        """How many details per level use formula (5), the ratio rule and the offset rule."""
        return [self.detail(j).counts for j in range(self.choice.rigid, self.levels)]

    def frames(self, t, level):
        """The frames at checked times ``t`` (ndarray), up to ``level``: ``t.shape + (D * 2**level, 2)``.

        Every ``2**(levels - level)``-th vertex of the finest frame, from vertex 0. With
        ``shift = 0`` this is the level's polygon of the hierarchy, synthesised no further. With a
        shift whose lowest set bit is ``2**z``, the hierarchy's polygons only contain vertex 0 from
        level ``levels - z`` up, so coarser frames are synthesised to that level and subsampled.
        """
        block = max(4, FRAME_BLOCK // (self.coarse * 2**level))
        if t.ndim == 1 and len(t) > block:  # blocks of frames stay in cache: 25% faster at 12288 points
            out = np.empty(t.shape + (self.coarse * 2**level, 2))
            for i in range(0, len(t), block):
                out[i : i + block] = self.frames(t[i : i + block], level)
            return out
        shift, rigid = self.choice.shift, self.choice.rigid
        upto = max(level, self.levels - trailing_zeros(shift)) if shift else level
        upto = max(upto, rigid)
        coarse = self.coarse_path(t)
        p = coarse[..., 0] + 1j * coarse[..., 1]  # complex x + iy from here to the end
        step = even_step(t)
        for d in map(self.detail, range(rigid, upto)):
            fine = np.empty(p.shape[:-1] + (2 * p.shape[-1],), dtype=np.complex128)
            fine[..., 0::2] = p
            d.apex(p, t, out=fine[..., 1::2], step=step)
            p = fine
        roll = shift // 2 ** (self.levels - upto)
        if roll:
            p = np.roll(p, roll, axis=-1)
        p = np.ascontiguousarray(p[..., :: 2 ** (upto - level)])
        return p.view(np.float64).reshape(p.shape + (2,))
