"""The multiresolution morph (section 3.1 of the paper), made robust: :class:`MRMorph`.

Contour convention: ``points : ndarray of shape (N, 2), float64``, (x, y), closed, last vertex
not repeated, counterclockwise (positive shoelace area in the coordinates given). Source and
target correspond vertex by vertex; frames come as ``t.shape + (M, 2)`` and keep that
correspondence: vertex k of every frame is vertex k of source and target.

Both shapes are decomposed (:func:`pipeline.decompose`) on the same coarse vertices; the coarse
polygons move as rigidly as possible (:class:`pipeline.arap.RigidPath`), and each detail triangle
is interpolated by formula (5) where that is proper, or by the two-ended ratio rule
(:mod:`pipeline.mr.details`). The rooms of the package:

* :mod:`~pipeline.mr.details`: how the details of one level move;
* :mod:`~pipeline.mr.hierarchy`: the morph of one fixed hierarchy, frames at any t and level;
* :mod:`~pipeline.mr.search`: which vertices are coarse, previewed for crossings;
* :mod:`~pipeline.mr.robust`: the check at full resolution, re-timing, the flow path, settling.
"""

import numpy as np

from ..errors import InputError
from ..geometry import check_pair, check_times, pin_ends
from ..multires import check_resolution
from .robust import FlowMorph, Paced, build, settle
from .search import SEARCH

__all__ = ["MRMorph"]


class MRMorph:
    """A multiresolution morph between two contours, prepared once for any times and levels.

    Parameters
    ----------
    source, target : ndarray of shape (N, 2), float64
        Counterclockwise contours, ``N = coarse * 2**n``, corresponding vertex by vertex.
    coarse : int, keyword-only
        Number D of coarse vertices (default 3: a triangle).
    shift : int, optional, keyword-only
        Use the coarse vertices ``shift, shift + N/D, ...``; by default they are chosen
        (:mod:`pipeline.mr.search`).
    search : int, keyword-only
        How many choices of coarse vertices to preview at most when ``shift`` is None (1: take
        the first whose coarse polygons are positively oriented).
    robust : bool, keyword-only
        True (default, ``method="mr"``): where no choice of coarse vertices gives a morph whose
        preview is simple, take the flow path, and re-time a morph that moves unevenly
        (:mod:`pipeline.mr.robust`). False (``method="mr-plain"``): the MR morph alone.
    settle : bool, keyword-only
        True (default): the robust morph is checked whole before it is returned. False: it is
        returned as soon as a choice of coarse vertices previews clean on the few quick frames
        (the expensive check at full resolution is left for :meth:`settle`, which a caller can
        run beside drawing the first frames). Only with ``robust``, without ``shift``.

    Attributes
    ----------
    path : {'mr', 'flow'}
        ``'mr'``: the frames are those of the MR morph of source and target; ``'flow'``: the flow
        path was taken (``flow_morph``).
    flow_defect : tuple of two floats, or None
        On the flow path, the convexity defects the source and the target flowed to.
    paced : bool
        Whether the MR morph was re-timed to an even pace (its frames shown at other times,
        ``pacing``).
    tried : int
        How many choices of coarse vertices were previewed.
    shift : int
        The cyclic shift applied to both shapes before decomposing (0: the coarse vertices are
        ``0, N/D, 2N/D, ...``).
    rigid_level : int
        The level whose polygon moves as rigidly as possible: 0 (the coarse polygon) unless no
        shift makes the coarse polygons positively oriented in both shapes; then the first finer
        level whose polygons have a triangulation valid in both.
    linear_coarse : bool
        True in the last resort where not even those exist and the coarse polygon moves linearly.
    preview_crossings : int
        Self-intersecting frames among the preview frames of the chosen hierarchy (-1 when not
        previewed).
    settled : bool
        Whether the morph is final (False only for ``settle=False`` before :meth:`settle`).
    source_mr, target_mr : MRCurve
        The decompositions of the shifted shapes.
    coarse_path : RigidPath
        The as-rigid-as-possible path of the coarse polygon.

    Raises
    ------
    InputError
        When N is not ``coarse * 2**n`` or a contour is clockwise.

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    >>> circle = np.c_[np.cos(t), np.sin(t)]
    >>> star = circle * (1 + 0.3 * np.cos(5 * t))[:, None]
    >>> m = MRMorph(circle, star)
    >>> frames = m.frames(np.linspace(0, 1, 5))
    >>> frames.shape, m.shift
    ((5, 48, 2), 0)
    >>> bool(np.allclose(frames[-1], star))
    True
    """

    def __init__(self, source, target, *, coarse=3, shift=None, search=SEARCH, robust=True, settle=True):
        src, tgt = check_pair(source, target)
        check_resolution(len(src), coarse, name="source")
        if shift is not None and not isinstance(shift, (int, np.integer)):
            raise InputError(f"shift must be an integer, got {shift!r}")
        if shift is None and (not isinstance(search, (int, np.integer)) or search < 1):
            raise InputError(f"search must be a positive integer, got {search!r}")
        self._built = build(src, tgt, coarse=coarse, shift=shift, limit=search, robust=robust, settle=settle)

    @classmethod
    def _of(cls, built):
        """The morph made of ``built`` (what :meth:`settle` returns)."""
        morph = cls.__new__(cls)
        morph._built = built
        return morph

    def settle(self):
        """The final morph: this one when it is settled, else a new one, checked at full resolution.

        Made with ``settle=False``, its choice of coarse vertices is checked as the constructor would
        have: clean and even, the new morph gives the very frames of this one (:meth:`same_frames`);
        uneven, it is re-timed; not clean, the search goes on (and may take the flow path). Either
        way it equals ``MRMorph(source, target, coarse=coarse)``; this morph is never changed."""
        return self if self.settled else MRMorph._of(settle(self._built))

    def same_frames(self, other):
        """Whether ``other`` gives the frames of this morph (it moves by the very same parts)."""
        return other._built.motion is self._built.motion

    @property
    def settled(self):
        return self._built.pending is None

    @property
    def path(self):
        return "mr" if self._built.flow_defect is None else "flow"

    @property
    def flow_defect(self):
        return self._built.flow_defect

    @property
    def paced(self):
        return self.pacing is not None

    @property
    def pacing(self):
        """The re-timing of a paced morph (:class:`pipeline.mr.robust.Pacing`), else None."""
        motion = self._built.motion
        return motion.pace if isinstance(motion, Paced) else None

    @property
    def flow_morph(self):
        """The flow path where it was taken (:class:`pipeline.mr.robust.FlowMorph`), else None."""
        motion = self._built.motion
        return motion if isinstance(motion, FlowMorph) else None

    @property
    def tried(self):
        return self._built.tried

    @property
    def preview_crossings(self):
        return self._built.preview_crossings

    @property
    def shift(self):
        return self._built.hierarchy.choice.shift

    @property
    def rigid_level(self):
        return self._built.hierarchy.choice.rigid

    @property
    def linear_coarse(self):
        return self._built.hierarchy.choice.linear

    @property
    def coarse(self):
        """Number D of coarse vertices."""
        return self._built.hierarchy.coarse

    @property
    def levels(self):
        """The finest level ``n`` (``N = D * 2**n``)."""
        return self._built.hierarchy.levels

    @property
    def source_mr(self):
        return self._built.hierarchy.source_mr

    @property
    def target_mr(self):
        return self._built.hierarchy.target_mr

    @property
    def coarse_path(self):
        return self._built.hierarchy.coarse_path

    @property
    def rules(self):
        """How many details per level use formula (5), the ratio rule and the offset rule."""
        return self._built.hierarchy.rules

    def frames(self, t, *, level=None):
        """The morph at times ``t``, synthesised up to ``level``.

        Parameters
        ----------
        t : float or ndarray of shape (T,)
            Times in [0, 1]: 0 gives the source, 1 the target.
        level : int, optional, keyword-only
            Level of detail, ``0 <= level <= levels``; the finest when None.

        Returns
        -------
        frames : ndarray of shape ``t.shape + (D * 2**level, 2)``, float64
            Every ``2**(levels - level)``-th vertex of the finest frame, from vertex 0; at t = 0 and
            t = 1 the source and the target themselves (so subsampled), to the bit.
        """
        t = check_times(t)
        level = self.source_mr._level(level)
        step = 2 ** (self.levels - level)
        b = self._built
        return pin_ends(b.motion.frames(t, level), t, b.source[::step], b.target[::step])
