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

from dataclasses import dataclass, replace

import numpy as np

from .geometry import signed_area
from .ringmatch import match_holes, match_parts
from .sampling import resample

__all__ = ["PartsMorph", "Track", "ring_points", "WINDOW", "LONGEST", "SHORTEST_MORPH", "FIT_LEVEL", "FLOOR_LEVEL"]

#: The part of the transition over which rings vanish (from t = 0) or are born (up to t = 1).
WINDOW = 0.1
#: The longest window of a ring that vanishes or is born (:meth:`PartsMorph.window`).
LONGEST = 0.6
#: The least part of the transition left to the matched rings' morph when others wait (:meth:`PartsMorph.phases`).
SHORTEST_MORPH = 0.4
#: The level of the carrier's polygon that its similarity is fitted to.
FIT_LEVEL = 3
#: The fewest points of a ring: ``coarse * 2**FLOOR_LEVEL``.
FLOOR_LEVEL = 3


def _length(ring):
    return float(np.hypot(*(np.roll(ring, -1, axis=0) - ring).T).sum())


def ring_points(length, coarse, *, scale=1.0):
    """The points of a ring of ``length`` pixels: the smallest ``coarse * 2**n`` not below ``scale * length``,
    and not below ``coarse * 2**FLOOR_LEVEL``.

    >>> ring_points(1000.0, 3), ring_points(5.0, 3), ring_points(1000.0, 3, scale=0.5)
    (1536, 24, 768)
    """
    count = coarse * 2**FLOOR_LEVEL
    while count < scale * length:
        count *= 2
    return count


def _ccw(ring):
    """A clockwise ring run the other way from the same vertex 0 (and back); frames (..., n, 2) too."""
    return np.roll(ring[..., ::-1, :], 1, axis=-2)


def _ramp(u):
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3 - 2 * u)


def pole(rings):
    """The pole of inaccessibility of a ring (with the holes given after it): the point inside farthest from its edges."""
    import shapely
    from shapely.ops import polylabel

    polygon = shapely.Polygon(rings[0], list(rings[1:]))
    if not polygon.is_valid:
        polygon = polygon.buffer(0)
    extent = float(np.ptp(rings[0], axis=0).max())
    p = polylabel(polygon, tolerance=max(extent / 200, 1e-6))
    return np.array([p.x, p.y])


def _complex(points):
    return points[..., 0] + 1j * points[..., 1]


def _similarity(z0, z):
    """Complex a (T,) and b (T,): ``a z0 + b`` is the least-squares fit of z (T, m) (both complex)."""
    m0 = z0.mean()
    mz = z.mean(axis=-1)
    c0 = z0 - m0
    a = (np.conj(c0) * (z - mz[..., None])).sum(axis=-1) / (c0.real**2 + c0.imag**2).sum()
    return a, mz - a * m0


def _apply(a, b, points):
    """Points (..., 2) through the similarity ``a z + b``."""
    z = a * _complex(points) + b
    return np.stack([z.real, z.imag], axis=-1)


@dataclass(frozen=True)
class Track:
    """One ring's way through the transition (points in the images' coordinates unless said)."""

    kind: str  #: 'matched', 'gone' (vanishes) or 'born'
    source: np.ndarray = None  #: (N, 2) the resampled source ring (matched, gone)
    target: np.ndarray = None  #: (N, 2) the resampled target ring (matched, born)
    parent: int = -1  #: the track of its part, -1 for a part
    carrier: int = -1  #: the track whose motion carries it, -1 for none
    pole: np.ndarray = None  #: where it vanishes (source side) or is born (target side)
    #: A ring left over that waits for the others (vanishes before they move, is born once they have
    #: arrived); a hole of a matched part does not, at first: it shrinks or grows as its part moves.
    wait: bool = True
    #: Rings that wait go in stages: stage 0 vanishes first (is born last), then stage 1, and so on.
    stage: int = 0
    local: np.ndarray = None  #: the target in the carrier's source frame (derived)
    local_pole: np.ndarray = None  #: the pole of a born ring in the carrier's source frame (derived)
    morph: object = None  #: a matched ring's morph, between source and ``local`` (derived)

    @property
    def count(self):
        return len(self.source if self.source is not None else self.target)

    @property
    def area(self):
        return abs(signed_area(self.source if self.source is not None else self.target))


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
    tracks : list of Track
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
    >>> [t.kind for t in m.tracks], m.parent.tolist(), m.frames(np.linspace(0, 1, 3)).shape[1] == m.layout()[-1]
    (['matched', 'gone', 'gone'], [-1, -1, 0], True)
    """

    def __init__(self, source, target, *, coarse=3, points=None, match="minx", method="mr", times=None, level=None):
        from .partsfix import repair

        self.coarse, self.match, self.method = coarse, match, method
        self._source, self._target = source, target
        total = sum(_length(r) for r in list(source.rings) + list(target.rings)) / 2
        self._scale = 1.0 if points is None else points / max(total, 1.0)
        self._span = max(float(np.hypot(*np.ptp(r.points, axis=0))) for r in (source, target))
        self.drift = None  # the last resort's centres (source, target), or None
        self.kept = None  # (level, times, frames) of the last check, when they were all valid (see partsfix.check)
        self.windows, self.spans = (0.0, 0.0), {}  # see phases()
        self.notes = []
        self.tracks = self.prepared(self._match())
        self.phases()
        times = np.linspace(0, 1, 101) if times is None else np.asarray(times, dtype=np.float64)
        self.level = self.finest if level is None else min(level, self.finest)
        repair(self, np.unique(times))

    # -- building -----------------------------------------------------------------------------

    def _count(self, *rings):
        return ring_points(max(_length(r) for r in rings), self.coarse, scale=self._scale)

    def _pair(self, a, b, *, hole=False):
        """Rings a and b (dense) resampled to the same count, b corresponded to a with ``match``."""
        from .correspondence import correspond

        n = self._count(a, b)
        a, b = (_ccw(a), _ccw(b)) if hole else (a, b)
        src = resample(a, n)
        tgt = resample(b, n) if self.match == "minx" else correspond(src, b, match=self.match)
        return (_ccw(src), _ccw(tgt)) if hole else (src, tgt)

    def _lone(self, ring, *, hole=False):
        return _ccw(resample(_ccw(ring), self._count(ring))) if hole else resample(ring, self._count(ring))

    def _match(self):
        """Tracks for the rings of both shapes: parts matched first (the largest pair the anchor), then holes."""
        s, t = self._source, self._target
        pairs, gone, born = match_parts([s.rings[i] for i in s.parts], [t.rings[j] for j in t.parts])
        pairs.sort(key=lambda p: -abs(signed_area(s.rings[s.parts[p[0]]])))
        tracks = []
        for i, j in pairs:
            i, j = int(s.parts[i]), int(t.parts[j])
            k = len(tracks)
            src, tgt = self._pair(s.rings[i], t.rings[j])
            tracks.append(Track("matched", src, tgt, carrier=0 if k else -1))
            tracks += self._holes(k, tracks[k], s.holes_of(i), t.holes_of(j))
        carrier = 0 if pairs else -1
        for kind, shape, parts in (("gone", s, gone), ("born", t, born)):
            side = "source" if kind == "gone" else "target"
            for i in parts:
                part, holes = int(shape.parts[i]), shape.holes_of(int(shape.parts[i]))
                here, rings = len(tracks), [shape.rings[part]] + [shape.rings[h] for h in holes]
                p = pole(rings)
                tracks.append(Track(kind, carrier=carrier, pole=p, **{side: self._lone(rings[0])}))
                tracks += [Track(kind, parent=here, carrier=carrier, pole=p, **{side: self._lone(h, hole=True)})
                           for h in rings[1:]]
        return tracks

    def _holes(self, k, part, source_holes, target_holes):
        """Tracks for the holes of matched part ``k``, matched in the part's source frame or left over."""
        s, t = self._source, self._target
        a, b = self.similarity_at_end(part)
        back = [_apply(1 / a, -b / a, t.rings[h]) for h in target_holes]  # into the part's source frame
        pairs, gone, born = match_holes([s.rings[h] for h in source_holes], back, part.source)
        out = []
        for i, j in pairs:
            src, tgt = self._pair(s.rings[source_holes[i]], t.rings[target_holes[j]], hole=True)
            out.append(Track("matched", src, tgt, parent=k, carrier=k))
        for i in gone:
            ring = s.rings[source_holes[i]]
            out.append(Track("gone", source=self._lone(ring, hole=True), parent=k, carrier=k, pole=pole([_ccw(ring)]),
                             wait=False))
        for j in born:
            ring = t.rings[target_holes[j]]
            out.append(Track("born", target=self._lone(ring, hole=True), parent=k, carrier=k, pole=pole([_ccw(ring)]),
                             wait=False))
        return out

    def similarity_at_end(self, track):
        """The similarity (a, b) that best maps a track's source onto its target (at level FIT_LEVEL)."""
        step = 2 ** (self._levels(track) - min(FIT_LEVEL, self._levels(track)))
        a, b = _similarity(_complex(track.source[::step]), _complex(track.target[::step])[None])
        return a[0], b[0]

    def prepared(self, tracks):
        """The tracks in frame order (parts first, then the holes part by part), each with its target
        brought into its carrier's source frame and, when matched, its morph."""
        from .methods import morpher

        parts = [k for k, tr in enumerate(tracks) if tr.parent < 0]
        order = parts + [h for p in parts for h, tr in enumerate(tracks) if tr.parent == p]
        new = {old: k for k, old in enumerate(order)}
        out = []
        for k in order:
            tr = tracks[k]
            tr = replace(tr, parent=new.get(tr.parent, -1), carrier=new.get(tr.carrier, -1))
            if tr.target is not None and tr.local is None:
                if tr.carrier >= 0:
                    a, b = self.similarity_at_end(out[tr.carrier])
                    back = (1 / a, -b / a)
                    tr = replace(tr, local=_apply(*back, tr.target),
                                 local_pole=None if tr.pole is None else _apply(*back, tr.pole))
                else:
                    tr = replace(tr, local=tr.target, local_pole=tr.pole)
            if tr.kind == "matched" and tr.morph is None:
                hole = tr.parent >= 0
                src, tgt = (_ccw(tr.source), _ccw(tr.local)) if hole else (tr.source, tr.local)
                tr = replace(tr, morph=morpher(self.method, src, tgt, coarse=self.coarse, settle=False))
            out.append(tr)
        return out

    def _reach(self, tracks, tr):
        """How far a ring left over reaches from the point it vanishes into or is born from, in parts of the size."""
        host = tr if tr.parent < 0 or tracks[tr.parent].kind == "matched" else tracks[tr.parent]
        ring = tr.source if tr.kind == "gone" else tr.target
        return float(np.hypot(*(ring - host.pole).T).max()) / self._span

    def window(self, tracks, tr):
        """The window of a ring left over that does not wait: as long, in parts of the transition, as the
        ring reaches in parts of the shape's size (from :data:`WINDOW` to :data:`LONGEST`), so that over
        101 frames no vertex moves more than about 1.5% of the size a frame."""
        return float(np.clip(self._reach(tracks, tr), WINDOW, LONGEST))

    def phases(self):
        """Set the windows (vanishing, birth) of the rings that wait, and the span of each of their stages.

        Rings that wait vanish over [0, w0] while the others stand still, the matched rings morph over
        [w0, 1 - w1], and the waiting rings grow over [1 - w1, 1] once the others have arrived (0 where
        there are none). Each stage is as long as the window of its farthest-reaching ring
        (:meth:`window`), stage 0 vanishing first and born last; all stages together take at most
        1 - :data:`SHORTEST_MORPH` of the transition. ``spans[kind][stage]`` is (start, length)."""
        tracks, lengths = self.tracks, {"gone": {}, "born": {}}
        for tr in tracks:
            if tr.kind != "matched" and tr.wait and (tr.parent < 0 or tracks[tr.parent].kind != "matched"):
                host = tr if tr.parent < 0 else tracks[tr.parent]
                stages = lengths[tr.kind]
                stages[host.stage] = max(stages.get(host.stage, 0.0), self.window(tracks, tr))
            elif tr.kind != "matched" and tr.wait:  # a hole of a matched part made to wait: its own stage 0
                lengths[tr.kind][tr.stage] = max(lengths[tr.kind].get(tr.stage, 0.0), self.window(tracks, tr))
        total = sum(sum(v.values()) for v in lengths.values())
        squeeze = min(1.0, (1.0 - SHORTEST_MORPH) / total) if total else 1.0
        self.spans = {}
        for kind, stages in lengths.items():
            at, spans = 0.0, {}
            for k in sorted(stages):
                length = stages[k] * squeeze
                spans[k] = (at, length) if kind == "gone" else (1.0 - at - length, length)
                at += length
            self.spans[kind] = spans
        self.windows = tuple(sum(v for _, v in self.spans[k].values()) for k in ("gone", "born"))

    # -- what it is -----------------------------------------------------------------------------

    def _levels(self, track):
        return (track.count // self.coarse).bit_length() - 1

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
                fits[c] = _similarity(_complex(tr.source[:: 2 ** (self._levels(tr) - q)]), _complex(ring(c, q)))
            return fits[c]

        out = np.concatenate([ring(k, level) for k in range(len(self.tracks))], axis=1)
        return self._pinned(out, t, level)

    def _ring(self, k, t, level, fit):
        """Ring k at times t and ``level`` (at most its own): (T, n, 2)."""
        tr = self.tracks[k]
        step = 2 ** (self._levels(tr) - min(level, self._levels(tr)))
        w0, w1 = self.windows
        host = tr if tr.parent < 0 or self.tracks[tr.parent].kind == "matched" else self.tracks[tr.parent]
        if tr.kind == "matched":
            u = np.clip((t - w0) / (1.0 - w0 - w1), 0.0, 1.0)
            f = tr.morph.frames(u, level=self._levels(tr) - step.bit_length() + 1)
            f = _ccw(f) if tr.parent >= 0 else f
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
            f = _apply(a[:, None], b[:, None], f)
        if tr.kind != "matched" and host.parent < 0:  # a part not there (and its holes) waits at its pole
            start, length = self._window_of(tr, host)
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
    path = "mr"
    shift = 0
    paced = False
    flow_defect = None

    def settle(self):
        """This morph: it is checked whole when made."""
        return self

    def same_frames(self, other):
        return other is self
