"""The plan of a run: one morph per transition, the timeline of the output frames, the levels drawn.

A :class:`Plan` is what to compute and draw; :func:`plan_morph` makes it from the prepared shapes
and the checked options, and :func:`timeline` says which transition and which time each output
frame shows. Contours are ``points : ndarray of shape (N, 2), float64`` (see
:mod:`pipeline.shapes`); frames are ``(T, M, 2)``.
"""

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from .choices import METHODS, check_choice
from .errors import InputError
from .methods import morpher
from .options import whole

__all__ = ["Plan", "plan_morph", "morph_notes", "timeline", "TURN_HINT", "CHUNK", "FIRST_CHUNK"]

#: Frames computed together by the core; drawing and writing go one frame at a time.
CHUNK = 32
#: The first chunk is shorter, so that the encoder gets its first frame sooner.
FIRST_CHUNK = 4


@dataclass(frozen=True)
class Plan:
    """What to compute and draw: one morph per transition, the frames' times, the levels drawn."""

    shapes: list
    options: object  # MorphOptions
    transition: np.ndarray  # (F,) which transition each output frame shows
    t: np.ndarray  # (F,) at which time
    drawn: tuple  # the levels drawn side by side
    morphers: tuple  # the morph of each transition (pipeline.methods.morpher)

    @property
    def closed(self):
        """Whether the frames are closed polygons ('intrinsic' gives open chains)."""
        return METHODS[self.options.method].closed

    def frames(self, transition, t):
        """Frames of one transition at times ``t``, at the finest level drawn: (len(t), M, 2)."""
        return self.morphers[transition].frames(t, level=max(self.drawn))

    @property
    def layout(self):
        """The morph of several rings (``--parts all``) or None: :class:`pipeline.parts.PartsMorph`."""
        m = self.morphers[0]
        return m if hasattr(m, "layout") else None

    def level_views(self, frames):
        """The frames at every drawn level: every level (every ring's, for several rings) is the finest
        drawn one subsampled from vertex 0."""
        top = max(self.drawn)
        if self.layout is None:
            return [frames[:, :: 2 ** (top - lv)] for lv in self.drawn]
        return [frames[:, keep] for keep in self._level_indices]

    @cached_property
    def _level_indices(self):
        """For each drawn level, the vertices of a frame at the finest drawn level that make it (several rings)."""
        top = self.layout.layout(max(self.drawn))
        start, counts = top[:-1], np.diff(top)
        out = []
        for lv in self.drawn:
            steps = counts // np.diff(self.layout.layout(lv))
            out.append(np.concatenate([a + np.arange(0, n, s) for a, n, s in zip(start, counts, steps)]))
        return out

    def known_bounds(self):
        """The (lower, upper) corners of every frame when they are all known already (a morph of several
        rings keeps the frames it checked), else None."""
        from .geometry import bounds

        kept = None if self.layout is None else self.layout.kept
        return None if kept is None or not np.isin(self.t, kept[1]).all() else bounds(kept[2])

    def level_rings(self):
        """The ring offsets of the frames at every drawn level (None for one ring each)."""
        return [None if self.layout is None else self.layout.layout(lv) for lv in self.drawn]

    def chunks(self):
        """Runs of at most CHUNK consecutive output frames of one transition (FIRST_CHUNK for the very
        first run): (start, stop, transition)."""
        seg, start = self.transition, 0
        while start < len(seg):
            stop, most = start + 1, FIRST_CHUNK if start == 0 else CHUNK
            while stop < len(seg) and stop - start < most and seg[stop] == seg[start]:
                stop += 1
            yield start, stop, int(seg[start])
            start = stop

    def with_morphers(self, morphers):
        """The same plan with other (settled) morphs."""
        return replace(self, morphers=tuple(morphers))


def plan_morph(shapes, options, *, watch, settle=True):
    """The :class:`Plan` of a run: levels checked against N, timeline, one morph per transition.

    ``settle=False``: the robust morphs are left to be checked whole by
    :class:`pipeline.stream.Settler` while the first frames are drawn (see
    :meth:`pipeline.MRMorph.settle`). What the user should know of the final morphs is
    :func:`morph_notes`.
    """
    seg, ts = timeline(len(shapes), options.frames, hold=options.hold, pingpong=options.pingpong, ease=options.ease)
    asked = options.levels if options.levels is not None else (None if options.level is None else (options.level,))
    if shapes[0].rings is not None:
        from .parts import PartsMorph

        with watch("morph"):
            m = PartsMorph(shapes[0].rings, shapes[1].rings, coarse=options.coarse, points=options.points,
                           match=options.match, method=options.method, times=ts,
                           level=None if asked is None else max(asked))
        n_points, finest, morphers = int(m.layout()[-1]), m.finest, (m,)
    else:
        n_points = len(shapes[0].points)
        finest = (n_points // options.coarse).bit_length() - 1
    drawn = tuple(asked) if asked is not None else (finest,)
    for lv in drawn:
        if lv > finest:
            raise InputError(f"level {lv} is out of range: {n_points} points give levels 0 to {finest}")
    if shapes[0].rings is None:
        with watch("morph"):
            morphers = tuple(morpher(options.method, a.points, b.points, coarse=options.coarse, settle=settle)
                             for a, b in zip(shapes[:-1], shapes[1:]))
    return Plan(shapes, options, seg, ts, drawn, morphers)


#: With the default matching, a note suggests ``--match elastic`` when the vertices travel this many
#: times as far as they would with the best shift (:func:`pipeline.correspondence.travel_ratio`).
TURN_HINT = 2.0


def _match_hint(plan):
    """A note for each transition whose default matching turns the shape on its way."""
    if plan.options.match != "minx" or plan.options.anchors is not None:
        return []
    from .correspondence import travel_ratio

    if plan.layout is not None:
        anchor = plan.layout.tracks[0]
        pairs = [(anchor.source, anchor.target)] if anchor.kind == "matched" else []
    else:
        pairs = [(a.points, b.points) for a, b in zip(plan.shapes[:-1], plan.shapes[1:])]
    notes = []
    for i, (a, b) in enumerate(pairs):
        ratio = travel_ratio(a, b)
        if ratio >= TURN_HINT:
            notes.append(f"transition {i + 1}: with the default --match minx the vertices travel {ratio:.1f} times as "
                         "far as they need to (the shape turns on its way): try --match elastic")
    return notes


def morph_notes(plan):
    """What the user should know of the plan's (final) morphs: a matching that turns the shape, flow paths,
    shifted coarse vertices, re-timing."""
    notes = _match_hint(plan)
    if not METHODS[plan.options.method].multires:
        return notes
    for i, m in enumerate(plan.morphers):
        notes += [f"transition {i + 1}: {note}" for note in getattr(m, "notes", ())]
        if m.path == "flow":
            notes.append(f"transition {i + 1}: the MR morph would cross itself, so both shapes flow towards convex "
                         f"first (to convexity defects {m.flow_defect[0]:g} and {m.flow_defect[1]:g}; see pipeline.flow)")
        elif m.shift:
            notes.append(f"transition {i + 1}: coarse vertices shifted by {m.shift} (see pipeline.MRMorph)")
        if m.paced:
            notes.append(f"transition {i + 1}: re-timed to an even pace (see pipeline.MRMorph)")
    return notes


def _ease(t, ease):
    return t if ease == "linear" else t * t * (3 - 2 * t)


def timeline(keys, frames, *, hold=0, pingpong=False, ease="linear"):
    """Which transition and which time each output frame shows.

    Parameters
    ----------
    keys : int
        Number of key shapes (2 or more).
    frames : int
        Frames per transition, the first key included, the next excluded.
    hold : int, keyword-only
        Extra copies of every key frame.
    pingpong : bool, keyword-only
        Go back to the first shape after the last (without repeating the ends).
    ease : {'linear', 'smooth'}, keyword-only
        ``'smooth'``: ``3t**2 - 2t**3`` within each transition.

    Returns
    -------
    transition : ndarray of shape (F,), int
    t : ndarray of shape (F,), float64

    Examples
    --------
    >>> seg, t = timeline(2, 4, hold=1)
    >>> seg.tolist(), t.tolist()
    ([0, 0, 0, 0, 0, 0, 0], [0.0, 0.0, 0.25, 0.5, 0.75, 1.0, 1.0])
    """
    frames = whole("frames", frames, 1, 100_000)
    hold = whole("hold", hold, 0, 100_000)
    check_choice("ease", ease)
    seg, ts = [], []
    for i in range(keys - 1):
        local = _ease(np.arange(frames) / frames, ease)
        seg += [i] * (hold + frames)
        ts += [0.0] * hold + local.tolist()
    seg += [keys - 2] * (1 + hold)
    ts += [1.0] * (1 + hold)
    seg, ts = np.array(seg), np.array(ts)
    if pingpong and len(seg) > 2:
        seg = np.concatenate([seg, seg[-2:0:-1]])
        ts = np.concatenate([ts, ts[-2:0:-1]])
    return seg, ts
