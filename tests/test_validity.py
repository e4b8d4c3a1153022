"""Whether a frame of several rings is a valid set of polygons, and which rings are at fault."""

import numpy as np

from pipeline.validity import faults, frame_multipolygon, is_valid_frame, valid_frames
from pipeline.validity import ring_areas as validity_ring_areas

SQ = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
HOLE = (SQ * 0.25 + 1.5)[::-1]  # clockwise, in the middle


def _frame(*rings):
    return np.concatenate(rings), np.concatenate([[0], np.cumsum([len(r) for r in rings])])


def test_a_square_with_a_hole_is_valid_and_a_hole_across_its_edge_is_not():
    pts, off = _frame(SQ, HOLE)
    assert is_valid_frame(pts, off, np.array([-1, 0])) and faults(pts, off, np.array([-1, 0])) == []
    pts, off = _frame(SQ, HOLE + 2.0)
    assert not is_valid_frame(pts, off, np.array([-1, 0]))
    assert (0, 1) in faults(pts, off, np.array([-1, 0]))


def test_a_hole_outside_its_part_is_at_fault():
    pts, off = _frame(SQ, HOLE + 10.0)
    assert not is_valid_frame(pts, off, np.array([-1, 0]))
    assert (1, 0) in faults(pts, off, np.array([-1, 0]))


def test_overlapping_parts_are_at_fault_and_an_island_in_a_lake_is_not():
    pts, off = _frame(SQ, SQ + 2.0)
    assert faults(pts, off, np.array([-1, -1])) == [(0, 1)]
    lake = (SQ * 0.75 + 0.5)[::-1]
    island = SQ * 0.25 + 1.5
    pts, off = _frame(SQ, island, lake)
    assert is_valid_frame(pts, off, np.array([-1, -1, 0]))
    pts, off = _frame(SQ, island)  # the same island with no lake around it: inside the land
    assert faults(pts, off, np.array([-1, -1])) == [(0, 1)]


def test_a_ring_that_crosses_itself_is_at_fault_alone():
    bow = np.array([[0.0, 0.0], [4.0, 4.0], [4.0, 0.0], [0.0, 1.0]])  # crosses itself, its area not zero
    pts, off = _frame(SQ + 10.0, bow)
    assert faults(pts, off, np.array([-1, -1])) == [(1, -1)]


def test_rings_of_zero_area_are_left_out():
    point = np.repeat([[2.0, 2.0]], 4, axis=0)  # a ring not yet born, inside the part
    pts, off = _frame(SQ, point)
    assert is_valid_frame(pts, off, np.array([-1, -1]))
    assert len(frame_multipolygon(pts, off, np.array([-1, -1])).geoms) == 1


def test_all_frames_at_once_agree_with_each_frame_alone():
    rng = np.random.default_rng(7)
    part2 = SQ + [6.0, 0.0]
    frames, parent = [], np.array([-1, -1, 0])
    for _ in range(60):  # the hole and the second part wander: some frames valid, some not
        hole = HOLE + rng.uniform(-2.5, 2.5, 2)
        other = part2 + [rng.uniform(-5, 1), 0.0]
        if rng.random() < 0.2:
            hole = np.repeat(hole[:1], 4, axis=0)  # a ring of zero area
        frames.append(np.concatenate([SQ, other, hole]))
    frames = np.stack(frames)
    offsets = np.array([0, 4, 8, 12])
    at_once = valid_frames(frames, offsets, parent)
    alone = [is_valid_frame(f, offsets, parent) for f in frames]
    assert at_once.tolist() == alone and 5 < sum(alone) < 55


def test_groups_of_frames_with_the_same_rings_alive_agree_with_each_frame_alone():
    """Frames in runs and scattered, where a part vanishes with or without its hole, a hole vanishes
    and the holes come after both parts (not beside their part): each frame judged as GEOS judges it."""
    rng = np.random.default_rng(11)
    part2, hole2 = SQ + [6.0, 0.0], HOLE + [6.0, 0.0]
    parent, frames = np.array([-1, -1, 0, 1]), []
    for k in range(80):
        hole = HOLE + rng.uniform(-2.5, 2.5, 2)
        other, other_hole = part2 + [rng.uniform(-5, 1), 0.0], hole2 + rng.uniform(-1, 1, 2)
        if 20 <= k < 30 or rng.random() < 0.1:  # a run of frames, then scattered ones, with part 1 gone
            other = np.repeat(other[:1], 4, axis=0)
            other_hole = np.repeat(other_hole[:1], 4, axis=0) if k % 2 else other_hole  # its hole alive, or not
        if 40 <= k < 50 or rng.random() < 0.1:
            hole = np.repeat(hole[:1], 4, axis=0)
        frames.append(np.concatenate([SQ, other, hole, other_hole]))
    frames, offsets = np.stack(frames), np.array([0, 4, 8, 12, 16])
    at_once = valid_frames(frames, offsets, parent)
    alone = [is_valid_frame(f, offsets, parent) for f in frames]
    assert at_once.tolist() == alone and 10 < sum(alone) < 70
    assert not at_once[20:30:2].any()  # a hole without its part


def test_ring_areas_are_the_signed_areas_geos_finds():
    import shapely

    rng = np.random.default_rng(3)
    rings = [rng.uniform(0, 10, (n, 2)) for n in (3, 7, 12)] + [SQ, HOLE]
    frames = np.concatenate(rings)[None] * [[[1.0, 1.0]], [[2.0, -1.0]]]  # and a mirrored, stretched copy
    offsets = np.concatenate([[0], np.cumsum([len(r) for r in rings])])
    got = validity_ring_areas(frames, offsets)
    for k, frame in enumerate(frames):
        for r, (a, b) in enumerate(zip(offsets[:-1], offsets[1:])):
            ring = shapely.LinearRing(frame[a:b])
            area = shapely.Polygon(ring).area
            assert np.isclose(got[k, r], area if ring.is_ccw else -area, rtol=1e-12, atol=1e-12)


def test_which_ring_holds_which_is_what_geos_says_of_every_pair():
    """Nested, disjoint, overlapping, touching from inside and self-crossing rings: the rings found to
    hold others (one vertex inside, for simple rings apart) are those GEOS's polygon-in-polygon test
    finds, pair by pair."""
    import shapely

    from pipeline.validity import _containing

    rng = np.random.default_rng(7)
    angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    for trial in range(40):
        rings = []
        for _ in range(8):
            c, r = rng.uniform(0, 10, 2), rng.uniform(0.3, 4)
            ring = c + r * np.c_[np.cos(angles), np.sin(angles)] * rng.uniform(0.7, 1.0, (24, 1))
            rings.append(ring)
        rings.append(rings[0] * 0.5 + 0.5 * rings[0].mean(axis=0))  # inside ring 0
        rings.append(np.r_[rings[0][:12], rings[0][:12].mean(axis=0, keepdims=True)])  # touches ring 0 inside
        rings.append(rings[1][[0, 6, 12, 18, 3, 9, 15, 21]])  # a star that crosses itself
        lines = shapely.linearrings(np.concatenate(rings), indices=np.repeat(np.arange(len(rings)), [len(r) for r in rings]))
        fills = shapely.polygons(lines)
        a, b = np.triu_indices(len(rings), 1)
        meet = shapely.intersects(lines[a], lines[b])
        simple = shapely.is_simple(lines)
        got = set(zip(*(k.tolist() for k in _containing(lines, fills, a, b, exact=meet | ~simple[a] | ~simple[b]))))
        want = {(i, j) for i in range(len(rings)) for j in range(len(rings)) if i != j and shapely.contains(fills[i], fills[j])}
        assert got == want, trial
