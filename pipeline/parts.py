"""The morph of shapes of several rings (``--parts all``): rings matched, morphed pair by pair, born and vanishing.

    rings of source and target -> parts matched to parts, holes within matched parts (ringmatch)
    -> each matched pair resampled and morphed (pipeline.methods.morpher) in the frame of its carrier
    -> rings left over vanish into, or are born from, their pole of inaccessibility
    -> every frame to be written checked (pipeline.validity), the morph loosened where one is not (partsfix)

Rings follow :mod:`pipeline.rings` (parts counterclockwise, holes clockwise, each starting at its
vertex of minimal x). A frame is ``(M, 2)``: every ring one after the other, parts first, as
:meth:`PartsMorph.layout` gives their offsets and :attr:`PartsMorph.parent` their parents; the
frames of a time array are ``(T, M, 2)``.

How each ring moves. The largest matched part, the *anchor*, morphs as a single outline does
(the robust MR morph by default). Every other ring moves in the frame of a *carrier*: a hole in
that of its part, any other part in that of the anchor. The carrier's motion at time t is the
similarity that best maps its source ring onto it (least squares, at level :data:`FIT_LEVEL`);
the ring's own morph runs in the carrier's source frame, between its source and its target
brought back by the carrier's similarity at t = 1, and that motion carries it. So a hole turns,
grows and travels with its part, and islands keep their place around the mainland. A ring left
over shrinks to a point inside it (its pole of inaccessibility, ``shapely.ops.polylabel``) over
the first part of the transition (:data:`WINDOW`) while the others wait, or grows from one over the
last part once the others have arrived (:meth:`PartsMorph.phases`); the holes of such a part shrink
and grow with it, about the same point; nothing else moves meanwhile, so they meet nothing on their
way. A hole left over in a matched part shrinks or grows as its part moves, carried by it, unless
that meets something: then it waits too (:mod:`pipeline.partsfix`). Before it is born a part sits
at its birth point, with zero area, and once vanished at its pole (a hole of a part that stays moves
on with its part).
"""

import numpy as np

from .geometry import contour_length
from .tracks import FIT_LEVEL, Rules, apply, as_complex, build_tracks, ccw, host_of, levels, prepare_tracks, similarity

__all__ = ["PartsMorph", "stage_spans", "WINDOW", "LONGEST", "SHORTEST_MORPH", "EASE"]

#: The part of the transition over which rings vanish (from t = 0) or are born (up to t = 1).
WINDOW = 0.1
#: The longest window of a ring that vanishes or is born (:meth:`PartsMorph.window`).
LONGEST = 0.6
#: The least part of the transition left to the matched rings' morph when others wait (:meth:`PartsMorph.phases`).
SHORTEST_MORPH = 0.4


#: The part of a window spent speeding up (and as much slowing down) as a ring vanishes or grows.
EASE = 0.2


def _ramp(u):
    """0 before 0, 1 after 1, and between a smooth start and stop with an even speed in the middle.

    The speed rises evenly over the first :data:`EASE` of the window, stays at its top, 1 / (1 - EASE),
    and falls over the last: no jump in speed, and a top speed a sixth below smoothstep's 1.5.

    >>> _ramp(np.array([-1.0, 0.0, 0.1, 0.5, 0.9, 1.0, 2.0])).round(4).tolist()
    [0.0, 0.0, 0.0312, 0.5, 0.9688, 1.0, 1.0]
    """
    u = np.clip(u, 0.0, 1.0)
    top = 1.0 / (1.0 - EASE)
    return np.where(u < EASE, top * u * u / (2 * EASE),
                    np.where(u > 1 - EASE, 1.0 - top * (1 - u) ** 2 / (2 * EASE), top * (u - EASE / 2)))


def stage_spans(tracks, window):
    """The (start, length) of every stage of the rings that wait: ``spans[kind][stage]``.

    Rings that wait vanish over [0, w0] while the others stand still, the matched rings morph over
    [w0, 1 - w1], and the waiting rings grow over [1 - w1, 1] once the others have arrived (0 where
    there are none). Each stage is as long as the ``window`` of its farthest-reaching ring, stage 0
    vanishing first and born last; all stages together take at most 1 - :data:`SHORTEST_MORPH`.
    """
    lengths = {"gone": {}, "born": {}}
    for tr in tracks:
        if tr.kind == "matched" or not tr.wait:
            continue
        host = host_of(tracks, tr)
        stages = lengths[tr.kind]
        stages[host.stage] = max(stages.get(host.stage, 0.0), window(tr))
    total = sum(sum(v.values()) for v in lengths.values())
    squeeze = min(1.0, (1.0 - SHORTEST_MORPH) / total) if total else 1.0
    spans = {}
    for kind, stages in lengths.items():
        at, spans[kind] = 0.0, {}
        for k in sorted(stages):
            length = stages[k] * squeeze
            spans[kind][k] = (at, length) if kind == "gone" else (1.0 - at - length, length)
            at += length
    return spans


def _check_level(level, tracks, coarse):
    """An InputError for a level finer than the largest ring's finest."""
    from .errors import InputError

    finest = max(levels(tr, coarse) for tr in tracks)
    if level is not None and level > finest:
        n = max(tr.count for tr in tracks)
        raise InputError(f"level {level} is out of range: the largest ring's {n} points give levels 0 to {finest}")


def _checked(source, target, *, coarse, points, match, method):
    """The checked ``coarse`` and ``points`` of a :class:`PartsMorph`; an InputError for what cannot be."""
    from .choices import METHODS, check_choice
    from .errors import InputError
    from .options import MAX_POINTS, whole

    if not METHODS[check_choice("method", method)].closed:
        raise InputError(f"method {method!r} gives open chains, which cannot hold holes: choose a closed one")
    check_choice("match", match)
    coarse = whole("coarse", coarse, 3, 64)
    points = None if points is None else whole("points", points, coarse, MAX_POINTS)
    if not len(source) or not len(target):
        raise InputError("a shape has no ring: nothing to morph")
    return coarse, points


class PartsMorph:
    """The morph between two shapes of several rings, every frame at the given times checked valid.

    Parameters
    ----------
    source, target : pipeline.rings.Rings
        The traced rings of each shape (dense: as :func:`pipeline.rings.trace_rings` gives them).
    coarse : int, keyword-only
        Coarse vertices D of every ring.
    points : int, optional, keyword-only
        About how many points all rings have together; by default each ring has about a point a pixel.
    match : {'minx', 'shift', 'elastic'}, keyword-only
        How the two rings of each matched pair correspond (:func:`pipeline.correspond`).
    method : str, keyword-only
        The morph of each matched pair (:data:`pipeline.METHODS`, closed ones).
    times : array_like, optional, keyword-only
        The times whose frames must be valid (default 101 evenly spaced).
    level : int, optional, keyword-only
        The level those frames are drawn at (the finest when None).

    Attributes
    ----------
    tracks : list of pipeline.tracks.Track
        Every ring's way, in frame order (parts first, then the holes part by part).
    notes : list of str
        What the user should know: rings unmatched on the way, the last resort.

    Examples
    --------
    A square with a hole and a dot beside it, into a rectangle: the squares are matched, the hole
    and the dot vanish.

    >>> from pipeline.rings import trace_rings
    >>> a = np.zeros((40, 60), bool); a[5:35, 5:35] = True; a[15:25, 15:25] = False; a[10:20, 42:52] = True
    >>> b = np.zeros((40, 60), bool); b[8:32, 10:40] = True
    >>> m = PartsMorph(trace_rings(a), trace_rings(b), times=np.linspace(0, 1, 11))
    >>> [t.kind for t in m.tracks], m.parent.tolist(), bool(m.frames(np.linspace(0, 1, 3)).shape[1] == m.layout()[-1])
    (['matched', 'gone', 'gone'], [-1, -1, 0], True)
    """

    def __init__(self, source, target, *, coarse=3, points=None, match="minx", method="mr", times=None, level=None):
        from .geometry import check_times
        from .partsfix import Settling, repair

        coarse, points = _checked(source, target, coarse=coarse, points=points, match=match, method=method)
        self.coarse = coarse
        total = sum(contour_length(r) for r in list(source.rings) + list(target.rings)) / 2
        self.rules = Rules(coarse, 1.0 if points is None else points / max(total, 1.0), match, method)
        self._span = max(float(np.hypot(*np.ptp(r.points, axis=0))) for r in (source, target))
        self.drift = None  # the last resort's centres (source, target), or None
        self.kept = None  # (level, times, frames) of the last check, when they were all valid (see partsfix.check)
        self.windows, self.spans = (0.0, 0.0), {}  # see phases()
        self.notes = []
        built = build_tracks(source, target, self.rules)
        _check_level(level, built, coarse)
        times = check_times(np.unique(np.linspace(0, 1, 101) if times is None else np.asarray(times, dtype=np.float64)))
        with Settling() as settling:  # each matched ring's morph settles from when it is made
            self.tracks = self.prepared(built, made=settling.begin)
            self.phases()
            self.level = self.finest if level is None else level
            repair(self, times, settling=settling)

    # -- building -----------------------------------------------------------------------------

    def prepared(self, tracks, *, made=None):
        """The tracks in frame order, ready (:func:`pipeline.tracks.prepare_tracks`)."""
        return prepare_tracks(tracks, self.rules, made=made)

    def window(self, tracks, tr):
        """The window of a ring left over: as long, in parts of the transition, as the ring reaches from the
        point it vanishes into or is born from, in parts of the shape's size (from :data:`WINDOW` to
        :data:`LONGEST`), so that over 101 frames no vertex moves more than about 1.5% of the size a frame."""
        ring = tr.source if tr.kind == "gone" else tr.target
        reach = float(np.hypot(*(ring - host_of(tracks, tr).pole).T).max()) / self._span
        return float(np.clip(reach, WINDOW, LONGEST))

    def phases(self):
        """Set the windows (vanishing, birth) of the rings that wait and ``spans``, the (start, length) of
        each of their stages (see :func:`stage_spans`)."""
        self.spans = stage_spans(self.tracks, lambda tr: self.window(self.tracks, tr))
        self.windows = tuple(sum(v for _, v in self.spans[k].values()) for k in ("gone", "born"))

    # -- what it is -----------------------------------------------------------------------------

    def _levels(self, track):
        return levels(track, self.coarse)

    @property
    def finest(self):
        """The finest level of the largest ring: levels run from 0 to it, each ring drawn at ``min(level, its own)``."""
        return max(self._levels(tr) for tr in self.tracks)

    @property
    def parent(self):
        """(R,) int: -1 for a part, else the index of the part a hole belongs to."""
        return np.array([tr.parent for tr in self.tracks], dtype=np.int64)

    def layout(self, level=None):
        """(R + 1,) offsets of the rings in a frame at ``level`` (the finest when None)."""
        level = self.finest if level is None else level
        counts = [self.coarse * 2 ** min(level, self._levels(tr)) for tr in self.tracks]
        return np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)

    # -- frames -----------------------------------------------------------------------------------

    def frames(self, t, *, level=None):
        """The frames at times ``t`` (T,) at ``level`` (finest when None): (T, M, 2), M = ``layout(level)[-1]``.

        At t = 0 every ring of the source is its resampled self, to the bit, and at t = 1 every ring
        of the target; a ring not there is a point (zero area).
        """
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        level = self.finest if level is None else level
        if self.kept is not None and self.kept[0] == level and np.isin(t, self.kept[1]).all():
            return self.kept[2][np.searchsorted(self.kept[1], t)]  # checked already: the very frames
        memo, fits = {}, {}

        def ring(k, lv):
            if (k, lv) not in memo:
                memo[k, lv] = self._ring(k, t, lv, fit)
            return memo[k, lv]

        def fit(c):
            if c not in fits:
                tr = self.tracks[c]
                q = min(FIT_LEVEL, self._levels(tr))
                fits[c] = similarity(as_complex(tr.source[:: 2 ** (self._levels(tr) - q)]), as_complex(ring(c, q)))
            return fits[c]

        out = np.concatenate([ring(k, level) for k in range(len(self.tracks))], axis=1)
        return self._pinned(out, t, level)

    def _ring(self, k, t, level, fit):
        """Ring k at times t and ``level`` (at most its own): (T, n, 2)."""
        tr = self.tracks[k]
        step = 2 ** (self._levels(tr) - min(level, self._levels(tr)))
        w0, w1 = self.windows
        host = host_of(self.tracks, tr)
        if tr.kind == "matched":
            u = np.clip((t - w0) / (1.0 - w0 - w1), 0.0, 1.0)
            f = tr.morph.frames(u, level=min(level, self._levels(tr)))
            f = ccw(f) if tr.parent >= 0 else f
        else:
            own, p = (tr.source, host.pole) if tr.kind == "gone" else (tr.local, host.local_pole)
            start, length = self._window_of(tr, host)
            s = 1.0 - _ramp((t - start) / length) if tr.kind == "gone" else _ramp((t - start) / length)
            f = p + s[:, None, None] * (own[::step] - p)
            if self.drift is not None:
                cs, ct = self.drift
                f = f + (cs + t[:, None] * (ct - cs) - (cs if tr.kind == "gone" else ct))[:, None, :]
        if tr.carrier >= 0:
            a, b = fit(tr.carrier)
            f = apply(a[:, None], b[:, None], f)
        if tr.kind != "matched" and host.parent < 0:  # a part not there (and its holes) waits at its pole
            f[t >= start + length if tr.kind == "gone" else t <= start] = host.pole
        return f

    def _window_of(self, tr, host):
        """(start, length) of the window a ring left over vanishes or grows in."""
        if host.wait:
            return self.spans[tr.kind][host.stage]
        length = self.window(self.tracks, tr)
        return (0.0, length) if tr.kind == "gone" else (1.0 - length, length)

    def _pinned(self, out, t, level):
        """Every ring of the source exactly itself at t = 0, every ring of the target at t = 1."""
        offsets = self.layout(level)
        for k, tr in enumerate(self.tracks):
            step = 2 ** (self._levels(tr) - min(level, self._levels(tr)))
            if tr.source is not None:
                out[t == 0, offsets[k] : offsets[k + 1]] = tr.source[::step]
            if tr.target is not None:
                out[t == 1, offsets[k] : offsets[k + 1]] = tr.target[::step]
        return out

    # -- the interface of a morph (pipeline.methods.morpher) ------------------------------------

    settled = True
    shift = 0
    paced = False

    @property
    def path(self):
        """'flow' when the morph of a matched ring took the flow path (pipeline.MRMorph), else 'mr'."""
        return "flow" if any(getattr(tr.morph, "path", None) == "flow" for tr in self.tracks) else "mr"

    @property
    def flow_defect(self):
        """The flow path's convexity defects of the first matched ring that took it, or None."""
        return next((tr.morph.flow_defect for tr in self.tracks if getattr(tr.morph, "path", None) == "flow"), None)

    def settle(self):
        """This morph: it is checked whole when made."""
        return self

    def same_frames(self, other):
        return other is self
