"""Which vertices are coarse: the search over choices of coarse vertices, previewed for crossings.

Contour convention: ``points : ndarray of shape (N, 2), float64``, (x, y), closed, last vertex not
repeated, counterclockwise, ``N = D * 2**n``.

The coarse polygon must be positively oriented in both shapes, or the as-rigid-as-possible map
would contain a reflection. Beyond that the choice is free, and on real silhouettes it decides
whether thin parts cross on the way. :func:`choices` lists the choices best first: shifts whose
coarse polygons are well shaped in both shapes, multiples of large powers of two first (so that
the coarse levels keep vertex 0); where no shift gives a positive coarse polygon, a finer level
moves rigidly; as a last resort the coarse polygon moves linearly. :func:`search` previews each on
a few QUICK frames, then on a whole :class:`Grid` (on the contours subsampled to at most
PREVIEW_POINTS vertices, or at full resolution for the robust morph's check), with GEOS's
``is_simple`` (:mod:`pipeline.crossings`, the predicate of the reports), and stops at the first
whose :class:`Score` is clean: no crossing, no growth beyond WILD_GROW times the shapes' extent,
no vertex moving by more than WILD_JUMP of it between two PREVIEW_TIMES frames.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..arap import common_triangulation, triangle_quality
from ..geometry import extent, largest_moves, signed_area
from .hierarchy import Choice, Hierarchy, trailing_zeros

__all__ = ["Grid", "Score", "Preview", "Found", "Previewer", "choices", "search", "best_of", "score", "crossing_count",
           "PREVIEW", "CHECK", "SEARCH", "INNER_SEARCH"]

#: Coarse polygons whose worst triangle has a shape quality (1: equilateral, 0: flat) below this in
#: either shape are tried only after the others; below ``MIN_COARSE_QUALITY`` they are refused.
GOOD_COARSE_QUALITY = 0.2
MIN_COARSE_QUALITY = 1e-3
#: The most vertices a preview frame has: finer contours are previewed at the finest level with at
#: most that many vertices, which keeps the search cheap at 10,000 points and more (crossings mostly
#: start at the coarser levels).
PREVIEW_POINTS = 1024
#: How many choices of coarse vertices are previewed at most (before the robust morph takes the
#: flow path; Norway's pairs at 12,288 points find theirs after 40 to 50), and how many for the MR
#: morph between two flowed shapes (smooth, they rarely need more than two).
SEARCH, INNER_SEARCH = 64, 8
#: A morph whose frames grow beyond this times the extent of source and target together, or move a
#: vertex by more than WILD_JUMP of it between two PREVIEW_TIMES frames, runs wild: not clean.
WILD_GROW, WILD_JUMP = 1.3, 0.15


class Grid(NamedTuple):
    """Times at which a hierarchy is previewed, and which of its frames count for what."""

    times: np.ndarray
    #: The frames tested for crossings (the ends, where the grid has them, are the inputs themselves).
    inner: slice
    #: The frames whose moves measure the jump: those at PREVIEW_TIMES.
    shown: np.ndarray


def _grid(times, inner):
    shown = np.flatnonzero(np.isclose(times[:, None], PREVIEW_TIMES).any(axis=1))
    assert len(shown) == len(PREVIEW_TIMES), "every grid holds the PREVIEW_TIMES"
    return Grid(times, inner, shown)


#: 19 frames (9 found measurably fewer crossing-free hierarchies): the plain MR morph's preview.
PREVIEW_TIMES = np.linspace(0, 1, 21)[1:-1]
PREVIEW = _grid(PREVIEW_TIMES, slice(None))
#: The robust morph's check at full resolution: 41 frames, the 19 among them, the inputs at the ends.
CHECK = _grid(np.linspace(0, 1, 41), slice(1, -1))
#: The preview frames tested first: a choice that crosses in one of them is rejected at once.
QUICK_TIMES = PREVIEW_TIMES[2::4]


class Score(NamedTuple):
    """How bad a previewed hierarchy is; smaller is better, ``faults == 0`` is clean."""

    #: Crossing frames, plus every frame of the grid again when the morph runs wild.
    faults: int
    #: The largest extent of a frame over the extent of source and target together.
    grow: float


def crossing_count(frames):
    """How many of the frames (T, N, 2) cross themselves (GEOS, :mod:`pipeline.crossings`)."""
    from ..crossings import self_intersecting  # shapely, loaded when a morph first checks a frame

    return int(self_intersecting(frames).sum())


def score(frames, size, grid):
    """The :class:`Score` of a hierarchy's frames at ``grid.times``; ``size`` is the inputs' extent."""
    crossing = crossing_count(frames[grid.inner])
    grow = float(extent(frames).max()) / size
    jump = float(largest_moves(frames[grid.shown]).max()) / size
    wild = grow > WILD_GROW or jump > WILD_JUMP
    return Score(crossing + (len(frames) if wild else 0), grow)


@dataclass(frozen=True)
class Preview:
    """A choice previewed whole: its score, and its frames (at full resolution for the robust check)."""

    choice: Choice
    score: Score
    frames: np.ndarray = None


@dataclass(frozen=True)
class Found:
    """What :func:`search` found.

    ``best``: the best choice previewed whole, or None; ``rejected``: the choices that crossed in the
    quick frames; ``tried``: how many choices were looked at; ``unchecked``: the choice that ended the
    search before any whole preview (a search of one choice, or ``later``), else None.
    """

    best: Preview
    rejected: tuple
    tried: int
    unchecked: Choice = None


class Previewer:
    """Frames of any choice for source and target, each from the hierarchy of the contours
    subsampled to the one level the frames need.

    The polygon of level j of a shifted hierarchy is the shifted contour subsampled, and its details
    depend on nothing finer, so a preview costs the few hundred points it shows, not the whole
    contour. The last hierarchy built is kept: previewing it again at other times costs only those
    frames, and at full resolution it is the morph itself (:meth:`hierarchy`).
    """

    def __init__(self, source, target, *, levels, coarse):
        self.source, self.target, self.levels, self.coarse = source, target, levels, coarse
        self._last = None  # ((choice, stride), Hierarchy)

    def hierarchy(self, choice, stride=1):
        """The hierarchy of ``choice`` on every ``stride``-th vertex (a divisor of the shift)."""
        if self._last is not None and self._last[0] == (choice, stride):
            return self._last[1]
        small = Hierarchy(self.source[::stride], self.target[::stride], choice._replace(shift=choice.shift // stride),
                          coarse=self.coarse)
        self._last = ((choice, stride), small)
        return small

    def frames(self, choice, level, times):
        """The frames of ``choice`` at ``times`` and ``level`` (at least its rigid level)."""
        finest, level = self.levels, max(level, choice.rigid)
        upto = max(level, finest - trailing_zeros(choice.shift)) if choice.shift else level
        small = self.hierarchy(choice, 2 ** (finest - upto))  # its finest level is level `upto` of the whole
        return small.frames(times, upto)[..., :: 2 ** (upto - level), :]


class _NoCoarse(Exception):
    """No shift makes the polygons of a level positively oriented in both shapes."""


def choices(source, target, *, levels, coarse):
    """Choices of coarse vertices to try, best first (a generator).

    The coarse polygon itself first; only if no shift makes it positively oriented in both shapes,
    the polygons of levels 1, 2, 3 (6, 12, 24 vertices for D = 3), moved as rigidly as possible on a
    triangulation valid in both shapes. As a last resort (24 of the 980,000 pairs of MPEG-7 images,
    spirals all) the least inverted coarse polygons move linearly: they pass through a flat polygon
    on the way, but never through a reflection.
    """
    for rigid in range(0, min(levels, 3) + 1):
        try:
            for s in _candidates(source, target, levels=levels, coarse=coarse, rigid=rigid):
                yield Choice(s, rigid, False)
            return
        except _NoCoarse:
            continue
    step = 2**levels
    idx = (np.arange(step)[:, None] + step * np.arange(coarse)) % len(source)
    q = np.minimum(signed_area(source[idx]), signed_area(target[idx]))
    for s in np.argsort(-q, kind="stable"):
        yield Choice(int(s), 0, True)


def _candidates(source, target, *, levels, coarse, rigid):
    """Shifts whose level-``rigid`` polygons are positively oriented in both shapes (a valid common
    triangulation), best first, lazily: first the well-shaped ones, then the poorly shaped ones, each
    in order of the power of two that divides the shift (so that coarse levels keep vertex 0), then
    of the shift. Raises _NoCoarse when there is none.
    """
    d, step = coarse * 2**rigid, 2 ** (levels - rigid)
    shifts = np.arange(step)
    low_bit = np.bitwise_and(shifts, -shifts)  # 2**(trailing zeros); 0 for the shift 0
    zeros = np.where(shifts > 0, np.log2(np.maximum(low_bit, 1)), 64)
    order = np.lexsort((shifts, -zeros))  # the last key first
    idx = (shifts[:, None] + step * np.arange(d)) % len(source)
    if d == 3:  # one triangle: every shift's quality at once
        tri = np.array([[0, 1, 2]])
        q = np.minimum(triangle_quality(source[idx], tri), triangle_quality(target[idx], tri))[:, 0]
        quality = q.__getitem__
    else:

        def quality(s):
            a, b = source[idx[s]], target[idx[s]]
            tri = common_triangulation(a, b)
            return -1.0 if tri is None else float(np.minimum(triangle_quality(a, tri), triangle_quality(b, tri)).min())

    poor, found = [], False
    for s in order if d == 3 else order[:256]:  # a triangulation per shift costs more for D > 3
        q_s = quality(s)
        if q_s >= GOOD_COARSE_QUALITY:
            found = True
            yield int(s)
        elif q_s > MIN_COARSE_QUALITY:
            poor.append(int(s))
    if not poor and not found:
        raise _NoCoarse()
    yield from poor


def search(previewer, *, limit, level, size, grid, whole, later=False, resume=None):
    """Preview up to ``limit`` choices of coarse vertices; stop at the first clean one.

    Each choice is previewed on the QUICK_TIMES frames at ``level`` first, and only if those are all
    simple, on ``grid`` at level ``whole``. With ``later``, the first choice whose quick frames are
    simple ends the search unchecked; so does the first choice when ``limit`` is 1. ``resume``: the
    :class:`Found` of the same search stopped after its ``tried``-th choice, previewed whole as
    ``best`` (see :func:`pipeline.mr.robust.settle`): the search goes on from the next choice, and
    finds what it would have found without stopping.

    Returns
    -------
    Found
    """
    best, rejected, tried = None, [], 0
    if resume is not None:
        best, rejected, tried = resume.best, list(resume.rejected), resume.tried
        if best.score.faults == 0 or tried >= limit:
            return Found(best, tuple(rejected), tried)
    p = previewer
    for tried, choice in enumerate(choices(p.source, p.target, levels=p.levels, coarse=p.coarse), start=1):
        if tried <= (0 if resume is None else resume.tried):
            continue  # looked at before the search stopped
        if limit == 1:
            return Found(None, (), tried, unchecked=choice)
        # most choices cross in many frames: a few spread-out frames reject them cheaply, and only a
        # choice that passes is previewed whole (the choice is the same either way)
        if crossing_count(p.frames(choice, level, QUICK_TIMES)):
            rejected.append(choice)
        elif later:
            return Found(None, tuple(rejected), tried, unchecked=choice)
        else:
            frames = p.frames(choice, whole, grid.times)
            s = score(frames, size, grid)
            if best is None or s < best.score:
                best = Preview(choice, s, frames)
            if s.faults == 0:
                break
        if tried >= limit:
            break
    return Found(best, tuple(rejected), tried)


def best_of(previewer, found, *, level, size, grid):
    """The best choice when none is clean: the best previewed whole, or a rejected one previewed at
    ``level`` on ``grid`` that scores better (frames not kept)."""
    best = found.best
    for choice in found.rejected:
        s = score(previewer.frames(choice, level, grid.times), size, grid)
        if best is None or s < best.score:
            best = Preview(choice, s)
    return best
