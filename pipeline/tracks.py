"""Each ring's way through a morph of several rings: matched to a ring of the other shape, vanishing, or born.

    rings of source and target -> parts matched to parts, holes within matched parts (ringmatch)
    -> each ring resampled (a matched pair to one count, corresponded with ``match``)
    -> tracks in frame order, each target brought into its carrier's source frame, each matched
       pair's morph made (pipeline.methods.morpher)

Rings follow :mod:`pipeline.rings` (parts counterclockwise, holes clockwise, each starting at its
vertex of minimal x); a :class:`Track` holds them resampled, in the images' coordinates. The
largest matched part is the *anchor*, track 0; every other ring has a *carrier*, whose motion
carries it (:class:`pipeline.parts.PartsMorph`): a hole its part, any other part the anchor.
"""

from dataclasses import dataclass, replace

import numpy as np

from .geometry import contour_length, signed_area
from .ringmatch import match_holes, match_parts
from .sampling import resample

__all__ = ["Track", "Rules", "build_tracks", "prepare_tracks", "end_similarity", "host_of", "levels", "ring_points", "pole",
           "FIT_LEVEL", "FLOOR_LEVEL"]

#: The level of the carrier's polygon that its similarity is fitted to.
FIT_LEVEL = 3
#: The fewest points of a ring: ``coarse * 2**FLOOR_LEVEL``.
FLOOR_LEVEL = 3


def ring_points(length, coarse, *, scale=1.0):
    """The points of a ring of ``length`` pixels: the smallest ``coarse * 2**n`` not below ``scale * length``,
    and not below ``coarse * 2**FLOOR_LEVEL``, nor above the one-ring stage's cap
    (:data:`pipeline.options.DEFAULT_POINTS_CAP`, unless ``scale`` asks for more).

    >>> ring_points(1000.0, 3), ring_points(5.0, 3), ring_points(1000.0, 3, scale=0.5)
    (1536, 24, 768)
    """
    from .options import DEFAULT_POINTS_CAP, MAX_POINTS

    count, cap = coarse * 2**FLOOR_LEVEL, DEFAULT_POINTS_CAP if scale == 1.0 else MAX_POINTS
    while count < scale * length and count * 2 <= cap:
        count *= 2
    return count


def ccw(ring):
    """A clockwise ring run the other way from the same vertex 0 (and back); frames (..., n, 2) too."""
    return np.roll(ring[..., ::-1, :], 1, axis=-2)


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


def as_complex(points):
    return points[..., 0] + 1j * points[..., 1]


def similarity(z0, z):
    """Complex a (T,) and b (T,): ``a z0 + b`` is the least-squares fit of z (T, m) (both complex)."""
    m0 = z0.mean()
    mz = z.mean(axis=-1)
    c0 = z0 - m0
    a = (np.conj(c0) * (z - mz[..., None])).sum(axis=-1) / (c0.real**2 + c0.imag**2).sum()
    return a, mz - a * m0


def apply(a, b, points):
    """Points (..., 2) through the similarity ``a z + b``."""
    z = a * as_complex(points) + b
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




@dataclass(frozen=True)
class Rules:
    """How tracks are made: coarse vertices, the scale of the points per pixel, the matching, the method."""

    coarse: int = 3
    scale: float = 1.0
    match: str = "minx"
    method: str = "mr"

    def count(self, *rings):
        """The points of a ring pair: :func:`ring_points` of the longer."""
        return ring_points(max(contour_length(r) for r in rings), self.coarse, scale=self.scale)


def host_of(tracks, tr):
    """The track whose pole and window a ring left over follows: its part when the part is left over
    too (a hole goes with its part), else itself."""
    return tr if tr.parent < 0 or tracks[tr.parent].kind == "matched" else tracks[tr.parent]


def levels(track, coarse):
    """The finest level of a track's ring."""
    return (track.count // coarse).bit_length() - 1


def end_similarity(track, coarse):
    """The similarity (a, b) that best maps a track's source onto its target (at level FIT_LEVEL)."""
    step = 2 ** (levels(track, coarse) - min(FIT_LEVEL, levels(track, coarse)))
    a, b = similarity(as_complex(track.source[::step]), as_complex(track.target[::step])[None])
    return a[0], b[0]


def _pair(rules, a, b, *, hole=False):
    """Rings a and b (dense) resampled to the same count, b corresponded to a with ``rules.match``."""
    from .correspondence import correspond

    n = rules.count(a, b)
    a, b = (ccw(a), ccw(b)) if hole else (a, b)
    src = resample(a, n)
    tgt = resample(b, n) if rules.match == "minx" else correspond(src, b, match=rules.match)
    return (ccw(src), ccw(tgt)) if hole else (src, tgt)


def _lone(rules, ring, *, hole=False):
    return ccw(resample(ccw(ring), rules.count(ring))) if hole else resample(ring, rules.count(ring))


def build_tracks(s, t, rules):
    """Tracks for the rings of shapes ``s`` and ``t`` (:class:`pipeline.rings.Rings`): parts matched first
    (the largest pair the anchor), then the holes of each matched pair; the rest vanish or are born."""
    pairs, gone, born = match_parts([s.rings[i] for i in s.parts], [t.rings[j] for j in t.parts])
    pairs.sort(key=lambda p: -abs(signed_area(s.rings[s.parts[p[0]]])))
    tracks = []
    for i, j in pairs:
        i, j = int(s.parts[i]), int(t.parts[j])
        k = len(tracks)
        src, tgt = _pair(rules, s.rings[i], t.rings[j])
        tracks.append(Track("matched", src, tgt, carrier=0 if k else -1))
        tracks += _holes(rules, s, t, k, tracks[k], s.holes_of(i), t.holes_of(j))
    carrier = 0 if pairs else -1
    for kind, shape, parts in (("gone", s, gone), ("born", t, born)):
        side = "source" if kind == "gone" else "target"
        for i in parts:
            part, holes = int(shape.parts[i]), shape.holes_of(int(shape.parts[i]))
            here, rings = len(tracks), [shape.rings[part]] + [shape.rings[h] for h in holes]
            p = pole(rings)
            tracks.append(Track(kind, carrier=carrier, pole=p, **{side: _lone(rules, rings[0])}))
            tracks += [Track(kind, parent=here, carrier=carrier, pole=p, **{side: _lone(rules, h, hole=True)})
                       for h in rings[1:]]
    return tracks


def _holes(rules, s, t, k, part, source_holes, target_holes):
    """Tracks for the holes of matched part ``k``, matched in the part's source frame or left over."""
    a, b = end_similarity(part, rules.coarse)
    back = [apply(1 / a, -b / a, t.rings[h]) for h in target_holes]  # into the part's source frame
    pairs, gone, born = match_holes([s.rings[h] for h in source_holes], back, part.source)
    out = []
    for i, j in pairs:
        src, tgt = _pair(rules, s.rings[source_holes[i]], t.rings[target_holes[j]], hole=True)
        out.append(Track("matched", src, tgt, parent=k, carrier=k))
    for i in gone:
        ring = s.rings[source_holes[i]]
        out.append(Track("gone", source=_lone(rules, ring, hole=True), parent=k, carrier=k, pole=pole([ccw(ring)]),
                         wait=False))
    for j in born:
        ring = t.rings[target_holes[j]]
        out.append(Track("born", target=_lone(rules, ring, hole=True), parent=k, carrier=k, pole=pole([ccw(ring)]),
                         wait=False))
    return out


def prepare_tracks(tracks, rules, *, made=None):
    """The tracks in frame order (parts first, then the holes part by part), each with its target
    brought into its carrier's source frame and, when matched, its morph (unsettled: see
    :func:`pipeline.partsfix.repair`). ``made(k, morph)``, if given, is called with each morph made
    here, k its track in that order, as soon as it is made."""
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
                a, b = end_similarity(out[tr.carrier], rules.coarse)
                back = (1 / a, -b / a)
                tr = replace(tr, local=apply(*back, tr.target), local_pole=None if tr.pole is None else apply(*back, tr.pole))
            else:
                tr = replace(tr, local=tr.target, local_pole=tr.pole)
        if tr.kind == "matched" and tr.morph is None:
            hole = tr.parent >= 0
            src, tgt = (ccw(tr.source), ccw(tr.local)) if hole else (tr.source, tr.local)
            tr = replace(tr, morph=morpher(rules.method, src, tgt, coarse=rules.coarse, settle=False))
            if made is not None:
                made(len(out), tr.morph)
        out.append(tr)
    return out
