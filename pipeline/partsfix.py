"""Every frame of a :class:`~pipeline.parts.PartsMorph` checked, and the morph loosened until each is valid.

A frame is valid when its rings make a valid MultiPolygon (:mod:`pipeline.validity`). Where one is
not, each pair of rings at fault is loosened: the smaller matched ring of the pair (never the
anchor, the largest matched part) is unmatched, so that it vanishes and its target is born instead
(a part with its holes), and a hole left over that shrinks or grows as its part moves waits for
the others instead. After :data:`ROUNDS` rounds, the last resort: every
ring unmatched, the source shrinking to a point about one centre while that centre moves to the
target's, and the target growing from it. Shrinking a valid set of polygons about one point keeps
it valid, so this always gives valid frames.
"""

from dataclasses import replace

import numpy as np

from .tracks import Track, host_of, pole
from .validity import faults, valid_frames

__all__ = ["repair", "check", "Settling", "ROUNDS"]

#: Rounds of loosening before the last resort.
ROUNDS = 8
#: The rounds of loosening check every SAMPLE-th frame, and the last one every frame (:func:`repair`).
SAMPLE = 4
#: The most stages rings that wait go in (:func:`_loosened`).
STAGES = 4


#: The frames of the last check are kept for the frames asked next when they take no more (bytes).
KEEP_BYTES = 256 * 2**20


#: The check computes frames in runs of about this many vertex-frames (the core's own block size):
#: fewer calls of every ring's morph, each over more frames.
CHECK_BLOCK = 400_000


def check(morph, times, *, chunk=None):
    """The pairs of rings at fault in the frames at ``times`` (at the morph's drawn level): a set of (i, j).

    Every frame is checked, ``chunk`` at a time (by default about :data:`CHECK_BLOCK` vertex-frames), each
    half chunk's check in a thread while the next chunk's frames are computed (GEOS leaves the other
    core free); of each chunk, the first and last invalid frames are searched for the rings at fault
    (the next round checks every frame again). Frames that the last check of the same tracks found
    valid (``morph.kept``) are not computed again."""
    from concurrent.futures import ThreadPoolExecutor

    offsets, parent, found = morph.layout(morph.level), morph.parent, set()
    prior = morph.kept if morph.kept is not None and morph.kept[0] == morph.level else None
    if prior is not None:
        times = times[~np.isin(times, prior[1])]
    morph.kept, pending, kept = None, [], []
    keep = (len(times) + (0 if prior is None else len(prior[1]))) * int(offsets[-1]) * 16 <= KEEP_BYTES
    chunk = chunk or max(32, CHECK_BLOCK // int(offsets[-1]))

    def judge(frames, verdicts):
        bad = np.flatnonzero(~np.concatenate([v.result() for v in verdicts]))
        for k in sorted({bad[0], bad[-1]}) if len(bad) else ():  # the pairs at fault change slowly
            found.update(faults(frames[k], offsets, parent, known_invalid=True))

    with ThreadPoolExecutor(max_workers=2, thread_name_prefix="pipeline-check") as pool:
        for start in range(0, len(times), chunk):
            frames = morph.frames(times[start : start + chunk], level=morph.level)
            kept += [frames] if keep else []
            half = (len(frames) + 1) // 2
            pending.append((frames, [pool.submit(valid_frames, part, offsets, parent)
                                     for part in (frames[:half], frames[half:]) if len(part)]))
            if len(pending) > 2:  # at most three chunks in memory
                judge(*pending.pop(0))
        for item in pending:
            judge(*item)
    if keep and not found:
        t = np.concatenate([times] + ([] if prior is None else [prior[1]]))
        frames = np.concatenate(kept + ([] if prior is None else [prior[2]]))
        order = np.argsort(t, kind="stable")
        morph.kept = (morph.level, t[order], frames[order])
    return found


class Settling:
    """The matched rings' morphs settled (:meth:`pipeline.MRMorph.settle`) in a thread of their own, each
    from when it is made (:meth:`begin`), beside the making of the others and the first check; a
    context: at its end, settlings not begun are dropped (only where the run stops early)."""

    def __enter__(self):
        from concurrent.futures import ThreadPoolExecutor

        self._pool, self.futures = ThreadPoolExecutor(max_workers=1, thread_name_prefix="pipeline-settle"), {}
        return self

    def begin(self, k, morph):
        """Settle ``morph``, the morph of track k."""
        self.futures[k] = self._pool.submit(morph.settle)

    def __exit__(self, *exc):
        self._pool.shutdown(cancel_futures=True)
        return False


def _settled(morph, settling):
    """The tracks with the matched rings' morphs settled (a :class:`Settling`), and whether any changed."""
    tracks, changed = list(morph.tracks), False
    for k, future in settling.futures.items():
        done = future.result()
        if not tracks[k].morph.same_frames(done):
            tracks[k], changed = replace(tracks[k], morph=done), True
    return tracks, changed


def repair(morph, times, *, settling):
    """Loosen ``morph`` (in place) until every frame at ``times`` is valid.

    The matched rings' morphs are made unsettled (:class:`pipeline.MRMorph` with ``settle=False``) and
    settled beside the first check (``settling``, a :class:`Settling` begun as each was made); a
    morph that settles into another (re-timed, or another choice of coarse vertices) is checked
    again. Where the frames are many vertex-frames (over twice :data:`CHECK_BLOCK`), the rounds of
    loosening check every :data:`SAMPLE`-th frame; once those are valid, every frame is checked, and
    loosened again if need be, so that no frame is left unchecked."""
    heavy = len(times) * int(morph.layout(morph.level)[-1]) > 2 * CHECK_BLOCK  # light ones are checked whole at once
    sample = times[::SAMPLE] if heavy and len(times) > 2 * SAMPLE else times
    found = check(morph, sample)
    tracks, changed = _settled(morph, settling)
    if changed:
        morph.tracks, morph.kept = tracks, None
        found = check(morph, sample)
    rounds = 0
    while True:
        if not found:
            if sample is times:
                return
            sample = times
            found = check(morph, times)  # the whole check
            continue
        loosened = _loosened(morph, found) if rounds < ROUNDS else None
        if loosened is None:
            break  # out of rounds, or only rings left over are at fault: nothing to loosen
        rounds += 1
        morph.tracks, morph.kept = morph.prepared(loosened), None
        morph.phases()
        found = check(morph, sample)
    _last_resort(morph)
    morph.notes.append("the rings' paths kept meeting: the source shrinks to a point and the target grows from it")
    if check(morph, times):  # a shrinking copy of a valid set of polygons is valid: this is never expected
        raise RuntimeError("the last resort of a morph of several rings gave an invalid frame; please report it")


def _loosened(morph, found):
    """The tracks loosened where pairs of rings are at fault, or None when there is nothing to loosen.

    Of a pair with a matched ring (never the anchor, track 0), the smaller matched ring is unmatched;
    a hole left over that did not wait is made to wait; of two parts left over that wait, the larger
    goes to a later stage (it vanishes after the smaller one, is born before it), up to :data:`STAGES`."""
    tracks, split, wait, later = list(morph.tracks), set(), set(), {}

    def host(k):  # the index of host_of's track
        return k if host_of(tracks, tracks[k]) is tracks[k] else tracks[k].parent

    for i, j in found:
        both = [k for k in (i, j) if k >= 0]
        matched = [k for k in both if k > 0 and tracks[k].kind == "matched"]
        hole = i if j >= 0 and tracks[i].parent == j else j if j >= 0 and tracks[j].parent == i else None
        if hole is not None and tracks[hole].kind == "matched":
            matched = [hole]  # a hole leaving its part: the hole goes
        if matched:
            split.add(min(matched, key=lambda k: tracks[k].area))
            continue
        wait.update(k for k in both if tracks[k].kind != "matched" and not tracks[k].wait)
        waiting = [host(k) for k in both if tracks[k].kind != "matched" and tracks[k].wait]
        if len(waiting) == 2 and waiting[0] != waiting[1] and tracks[waiting[0]].kind == tracks[waiting[1]].kind:
            small, large = sorted(waiting, key=lambda k: tracks[k].area)
            stage = max(tracks[large].stage, tracks[small].stage + 1, later.get(large, 0))
            if stage < STAGES:
                later[large] = stage
    if not split and not wait and not later:
        return None
    for k in wait:
        tracks[k] = replace(tracks[k], wait=True)
    for k, stage in later.items():
        tracks[k] = replace(tracks[k], stage=stage)
    for k in sorted(split):
        tracks = _split(morph, tracks, k)
    return tracks


def _split(morph, tracks, k, *, note=True):
    """Track k unmatched: its source vanishes and its target is born (a part with its holes)."""
    tr = tracks[k]
    if tr.kind != "matched":
        return tracks
    if tr.parent >= 0:
        # a hole of a matched part: it shrinks and grows as its part moves, unless that meets something too
        tracks[k] = Track("gone", source=tr.source, parent=tr.parent, carrier=tr.carrier, pole=pole([tr.source]),
                          wait=False)
        return tracks + [Track("born", target=tr.target, parent=tr.parent, carrier=tr.carrier, pole=pole([tr.target]),
                               wait=False)]
    holes = [h for h, x in enumerate(tracks) if x.parent == k]
    pole_s = pole([tr.source] + [tracks[h].source for h in holes if tracks[h].source is not None])
    pole_t = pole([tr.target] + [tracks[h].target for h in holes if tracks[h].target is not None])
    tracks[k] = Track("gone", source=tr.source, carrier=tr.carrier, pole=pole_s)
    new = len(tracks)
    tracks.append(Track("born", target=tr.target, carrier=tr.carrier, pole=pole_t))
    for h in holes:
        x = tracks[h]
        if x.source is not None:
            tracks[h] = Track("gone", source=x.source, parent=k, carrier=tr.carrier, pole=pole_s)
        if x.target is not None:
            born = Track("born", target=x.target, parent=new, carrier=tr.carrier, pole=pole_t)
            if x.source is None:
                tracks[h] = born
            else:
                tracks.append(born)
    if note:
        morph.notes.append(f"a part of {tr.area:.0f} square pixels would meet another ring on its way: it vanishes "
                           "and its target is born instead")
    return tracks


def _last_resort(morph):
    tracks = list(morph.tracks)
    for k in range(len(tracks)):
        if tracks[k].parent < 0:
            tracks = _split(morph, tracks, k, note=False)
    src = np.concatenate([x.source for x in tracks if x.kind == "gone" and x.parent < 0])
    tgt = np.concatenate([x.target for x in tracks if x.kind == "born" and x.parent < 0])
    cs, ct = src.mean(axis=0), tgt.mean(axis=0)
    morph.drift, morph.kept = (cs, ct), None
    morph.tracks = morph.prepared([replace(x, carrier=-1, pole=cs if x.kind == "gone" else ct, local=None, local_pole=None,
                                           stage=0, wait=True) for x in tracks])
    morph.windows, morph.spans = (0.5, 0.5), {"gone": {0: (0.0, 0.5)}, "born": {0: (0.5, 0.5)}}
