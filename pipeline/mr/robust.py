"""The robust MR morph: the chosen hierarchy checked at full resolution, re-timed, or replaced by the flow path.

Contour convention: ``points : ndarray of shape (N, 2), float64``, (x, y), closed, last vertex not
repeated, counterclockwise, ``N = D * 2**n``.

:func:`build` makes what an :class:`~pipeline.MRMorph` is (a :class:`Built`), from the search of
:mod:`pipeline.mr.search`:

* the robust morph previews its choices on the CHECK grid (41 frames at full resolution instead of
  19 subsampled ones), so that a crossing between two of the 19, or one finer than the subsampling,
  is found too;
* a clean MR morph whose vertices would move unevenly (one jumping more than PACE_ABOVE of the size
  between two of 101 frames) is re-timed (:class:`Paced`): the same frames, at times that even out
  its largest vertex motion;
* where no choice is clean, the **flow path** (:class:`FlowMorph`): both shapes flow by
  curve-shortening flow (:mod:`pipeline.flow`), which unwinds coils and retracts thin parts
  without ever crossing, to the first convexity defect of FLOW_RUNGS at which the MR morph of the
  two flowed shapes is clean; the morph runs source -> flowed source -> (MR) -> flowed target ->
  target, time shared by each part's largest vertex motion, and the whole is checked on ROBUST_TIMES
  frames. A path longer than LONG_PATH sizes is shortened by letting the shapes flow to different
  rungs (at most SHORTEN_TRIES pairs).

If even the flow path cannot be made clean (an input that crosses itself), the one of the two with
fewer crossing frames is kept. :func:`settle` finishes a build made with ``settle=False``, whose
check at full resolution was left for later.
"""

import logging
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from ..geometry import extent, largest_moves
from ..multires import check_resolution
from .hierarchy import Choice, Hierarchy
from .search import (
    CHECK,
    INNER_SEARCH,
    PREVIEW,
    PREVIEW_POINTS,
    WILD_GROW,
    Found,
    Preview,
    Previewer,
    best_of,
    crossing_count,
    score,
    search,
)

__all__ = ["Built", "Paced", "FlowMorph", "build", "settle", "FLOW_RUNGS", "PACE_ABOVE"]

log = logging.getLogger("pipeline")

#: The convexity defects (:func:`pipeline.flow.convexity_defect`) tried, least flow first, where
#: the MR morph crosses itself, and the frames the whole path is checked on.
FLOW_RUNGS = (6.0, 3.0, 1.5, 0.8, 0.4, 0.2, 0.1, 0.05, 0.02)
ROBUST_TIMES = np.linspace(0, 1, 101)
#: A flow path whose largest vertex motion exceeds this many sizes of the inputs is shortened by
#: letting the two shapes flow to different rungs (at most SHORTEN_TRIES pairs of rungs, among the
#: rungs up to two past the one found, one shape flowing at least as far as to it): 1.95 leaves
#: each of 100 evenly paced steps under 2%.
LONG_PATH, SHORTEN_TRIES = 1.95, 12
#: Choices of coarse vertices previewed for each pair of rungs tried when shortening (a pair whose
#: flowed shapes need more is not worth its time: most tried pairs cross in all of them).
SHORTEN_SEARCH = 2
#: The inner MR morph of the flow path is paced by its largest vertex motion over this many frames.
PACE_FRAMES = 41
#: An MR morph in which a vertex would move more than this fraction of the shapes' size between
#: two of 101 frames (measured on the CHECK frames) is re-timed so that its largest vertex motion
#: is even: the same frames, shown at other times.
PACE_ABOVE = 0.015


class Pacing(NamedTuple):
    """A re-timing: time ``t`` shows the frame at ``np.interp(t, *pacing)``."""

    fractions: np.ndarray
    times: np.ndarray


def pacing(moved, times, *, above=0.0):
    """The :class:`Pacing` that evens out a largest vertex motion, or None where no vertex moves more than ``above``.

    ``moved``: :func:`pipeline.geometry.largest_moves` of frames at increasing ``times`` from 0 to 1.
    """
    if len(moved) == 0 or moved.max() <= above or moved.sum() == 0:
        return None
    cum = np.concatenate([[0.0], np.cumsum(moved + 1e-9 * moved.mean())])  # strictly increasing
    return Pacing(cum / cum[-1], np.asarray(times, dtype=np.float64))


def checked_pace(frames, size):
    """The pacing of a clean MR morph from its frames on the CHECK grid: None unless a vertex would
    move more than PACE_ABOVE of ``size`` between two of 101 frames."""
    steps = len(CHECK.times) - 1
    return pacing(largest_moves(frames), CHECK.times, above=PACE_ABOVE * size * 100 / steps)


class Paced:
    """The frames of a hierarchy, shown at the times of a :class:`Pacing`."""

    def __init__(self, hierarchy, pace):
        self.hierarchy, self.pace = hierarchy, pace

    def frames(self, t, level):
        return self.hierarchy.frames(np.interp(t, *self.pace), level)


class FlowMorph:
    """The flow path: the source's flow ``fs``, the MR morph ``inner`` of the flowed shapes, the target's flow ``ft``.

    Time is shared among the three parts in proportion to their largest vertex motion, and each
    part is paced by it, so that no vertex jumps more between two frames than the path requires.
    """

    def __init__(self, fs, inner, ft):
        self.fs, self.inner, self.ft = fs, inner, ft
        tk = np.linspace(0, 1, PACE_FRAMES)
        moved = largest_moves(inner.frames(tk, inner.levels))
        self._pace = pacing(moved, tk)
        lengths = np.array([fs.length, float(moved.sum()), ft.length])
        self.length = float(lengths.sum())  # the largest vertex motion along the whole path
        total = self.length if self.length > 0 else 1.0
        self.t1, self.t2 = lengths[0] / total, 1 - lengths[2] / total

    def at(self, t):
        """The finest frames at times ``t`` in [0, 1]: ``t.shape + (N, 2)``."""
        t = np.asarray(t, dtype=np.float64)
        flat = t.ravel()
        out = np.empty(flat.shape + self.fs.checkpoints.shape[1:])
        t1, t2 = self.t1, self.t2
        lead, tail = flat < t1, flat > t2
        mid = ~(lead | tail)
        if lead.any():
            out[lead] = self.fs.at(flat[lead] / t1)
        if mid.any():
            u = (flat[mid] - t1) / (t2 - t1) if t2 > t1 else np.zeros(mid.sum())
            out[mid] = self.inner.frames(u if self._pace is None else np.interp(u, *self._pace), self.inner.levels)
        if tail.any():
            out[tail] = self.ft.at((1 - flat[tail]) / (1 - t2))
        return out.reshape(t.shape + out.shape[1:])

    def frames(self, t, level):
        """Every ``2**(levels - level)``-th vertex of the finest frames, from vertex 0."""
        return self.at(t)[..., :: 2 ** (self.inner.levels - level), :]


class Faults(NamedTuple):
    """What is wrong with a flow path on ROBUST_TIMES: crossing frames (ends excluded), growth beyond WILD_GROW."""

    crossing: int
    wild: bool


def _faults(path, size):
    f = path.at(ROBUST_TIMES[1:-1])
    return Faults(crossing_count(f), bool(float(extent(f).max()) > WILD_GROW * size))


@dataclass(frozen=True)
class Route:
    """A flow path tried: its faults, the path, and the convexity defects (source, target) the shapes flowed to."""

    faults: Faults
    path: FlowMorph
    rungs: tuple


@dataclass(frozen=True)
class Pending:
    """What :func:`settle` needs to check a build made with ``settle=False``: the inputs, and where its
    search stopped (the choices it rejected, and how many it looked at), so that the search goes on
    from there."""

    source: np.ndarray
    target: np.ndarray
    limit: int
    size: float
    rejected: tuple = ()
    tried: int = 0


@dataclass(frozen=True)
class Built:
    """What an MR morph is made of (the parts of :class:`pipeline.MRMorph`).

    ``hierarchy``: the chosen hierarchy (its choice, decompositions and coarse path);
    ``motion``: what gives the frames (``frames(t, level)``): the hierarchy itself, a
    :class:`Paced` one, or a :class:`FlowMorph`; ``source``, ``target``: the inputs (the ends of
    every frame sequence, to the bit); ``tried``: choices looked at;
    ``preview_crossings``: crossing preview frames of the chosen hierarchy (-1: not previewed);
    ``flow_defect``: on the flow path, the defects the shapes flowed to, else None;
    ``pending``: for a build not yet checked at full resolution, what :func:`settle` needs.
    """

    hierarchy: Hierarchy
    motion: object
    source: np.ndarray
    target: np.ndarray
    tried: int = 1
    preview_crossings: int = -1
    flow_defect: tuple = None
    pending: Pending = None


def build(source, target, *, coarse, shift=None, limit, robust, settle=True, resume=None):
    """The :class:`Built` of the MR morph of checked ``source`` and ``target``; see :class:`pipeline.MRMorph`.

    ``resume``: a :class:`pipeline.mr.search.Found` of the same search stopped early (by
    :func:`settle`), which it goes on from."""
    finest = check_resolution(len(source), coarse, name="source")
    if shift is not None:
        h = Hierarchy(source, target, Choice(int(shift) % len(source)), coarse=coarse)
        return Built(h, h, source, target)
    level = min(finest, int(np.floor(np.log2(max(PREVIEW_POINTS // coarse, 1)))))
    size = float(extent(np.concatenate([source, target])))
    grid = CHECK if robust else PREVIEW
    later = robust and not settle and limit > 1
    previewer = Previewer(source, target, levels=finest, coarse=coarse)
    found = search(previewer, limit=limit, level=level, size=size, grid=grid, whole=finest if robust else level, later=later,
                   resume=resume)
    if later and found.unchecked is not None:  # a choice previews clean quickly: settle() checks it
        h = previewer.hierarchy(found.unchecked)
        return Built(h, h, source, target, found.tried, preview_crossings=0,
                     pending=Pending(source, target, limit, size, found.rejected, found.tried))
    clean = found.best is not None and found.best.score.faults == 0
    route = _flow_route(source, target, coarse=coarse, size=size) if robust and limit > 1 and not clean else None
    best = found.best
    if not clean and (route is None or route.faults.crossing != 0):  # nothing clean: the best of all previews
        best = best_of(previewer, found, level=level, size=size, grid=grid)
    elif best is None:  # the flow path is clean; the hierarchy behind the attributes: the first choice
        best = best_of(previewer, replace(found, rejected=found.rejected[:1]), level=level, size=size, grid=grid)
    choice = found.unchecked if best is None else best.choice
    h = previewer.hierarchy(choice)
    if route is not None and route.faults.crossing > 0:  # neither is clean: the one that crosses less
        if crossing_count(h.frames(ROBUST_TIMES[1:-1], finest)) <= route.faults.crossing:
            route = None
    pace = checked_pace(best.frames, size) if robust and clean else None
    motion = route.path if route is not None else Paced(h, pace) if pace is not None else h
    done = Built(h, motion, source, target, found.tried, -1 if best is None else best.score.faults,
                 None if route is None else route.rungs)
    _say(done, None if route is None else route.faults.crossing)
    return done


def settle(built):
    """The final :class:`Built` of a build made with ``settle=False`` (a settled one is returned as it is).

    Its choice of coarse vertices is checked on the CHECK frames at full resolution, as the build
    would have. Clean and evenly paced, the result moves as it does (the same ``motion``); clean but
    uneven, it is re-timed; not clean, the whole build is run again (the search goes on, and the flow
    path may be taken). Either way the result equals what ``settle=True`` would have built.
    """
    p = built.pending
    if p is None:
        return built
    h = built.hierarchy
    frames = h.frames(CHECK.times, h.levels)
    checked = score(frames, p.size, CHECK)
    if checked.faults != 0:  # the search goes on after this choice, as it would have gone on at once
        stopped = Found(Preview(h.choice, checked, frames), p.rejected, p.tried)
        return build(p.source, p.target, coarse=h.coarse, limit=p.limit, robust=True, resume=stopped)
    pace = checked_pace(frames, p.size)
    done = replace(built, pending=None, motion=built.motion if pace is None else Paced(h, pace))
    _say(done)
    return done


def _flow_route(source, target, *, coarse, size):
    """Source -> (flow) -> flowed source -> (MR) -> flowed target -> (flow, backwards) -> target, or None.

    Both shapes flow towards convex, and the least flow is taken, from the ladder FLOW_RUNGS, for
    which the MR morph of the flowed shapes previews clean and the whole path checks clean on
    ROBUST_TIMES frames at full resolution and does not grow beyond WILD_GROW.
    """
    from ..flow import Flow  # loaded only where the MR morph crosses itself

    flows = Flow(source), Flow(target)
    best, last = None, None
    for i, rung in enumerate(FLOW_RUNGS):
        fs, ft = flows[0].until(rung), flows[1].until(rung)
        if last is not None and (len(fs.motion), len(ft.motion)) == last:
            continue  # both flows stopped short of this rung: the same path again
        last = (len(fs.motion), len(ft.motion))
        path = _flow_path(fs, ft, coarse=coarse, limit=INNER_SEARCH)
        if path is None:
            continue
        faults = _faults(path, size)
        if best is None or faults < best.faults:
            best = Route(faults, path, (rung, rung))
        if faults == (0, False):
            if path.length > LONG_PATH * size:
                best = _shorten(flows, FLOW_RUNGS[: i + 3], found=rung, best=best, coarse=coarse, size=size)
            break
    return best


def _flow_path(fs, ft, *, coarse, limit):
    """The flow path through flows ``fs`` and ``ft``, or None if the MR morph between their ends previews crossing."""
    inner = build(fs.end, ft.end, coarse=coarse, limit=limit, robust=False)
    return None if inner.preview_crossings else FlowMorph(fs, inner.hierarchy, ft)


def _shorten(flows, rungs, *, found, best, coarse, size):
    """A shorter clean flow path than ``best``'s, the two shapes flowing to different ``rungs``.

    One shape flows at least as far as to ``found`` (the rung of ``best``: with less flow on both
    sides the MR morph between them crossed). Pairs of rungs are tried in the order of their flows'
    length, at most SHORTEN_TRIES of them, none whose flows alone are as long as the best path; the
    first clean path shorter than LONG_PATH times ``size`` ends the search.
    """
    pairs = sorted((flows[0].until(a).length + flows[1].until(b).length, a, b)
                   for a in rungs for b in rungs if a != b and min(a, b) <= found)
    for _, a, b in [p for p in pairs if p[0] < best.path.length][:SHORTEN_TRIES]:
        if best.path.length <= LONG_PATH * size:
            break
        path = _flow_path(flows[0].until(a), flows[1].until(b), coarse=coarse, limit=SHORTEN_SEARCH)
        if path is None or path.length >= best.path.length:
            continue
        faults = _faults(path, size)
        if faults == (0, False):
            best = Route(faults, path, (a, b))
    return best


def _say(built, flow_crossing=0):
    """Log what the morph chose, once it is final."""
    h = built.hierarchy
    if built.flow_defect is not None:
        log.info("the MR morph crosses itself: the shapes flow to convexity defects %g and %g first%s", *built.flow_defect,
                 "" if not flow_crossing else f" ({flow_crossing} crossing frames of {len(ROBUST_TIMES) - 2} remain)")
    elif isinstance(built.motion, Paced):
        log.info("the MR morph is re-timed: a vertex would jump more than %g of the size between frames", PACE_ABOVE)
    shift, rigid, linear = h.choice
    if shift or rigid or linear:
        log.info("coarse vertices shifted by %d, rigid level %d%s (preview crossings: %d)", shift, rigid,
                 ", linear coarse path" if linear else "", built.preview_crossings)
