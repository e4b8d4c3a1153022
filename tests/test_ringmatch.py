"""Rings matched to rings by an optimal assignment, unmatched allowed."""

import numpy as np

from pipeline.ringmatch import assign, match_holes, match_parts

SQ = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def test_the_assignment_is_optimal_and_leaves_rings_unmatched_when_cheaper():
    cost = np.array([[1.0, 0.2], [0.3, 5.0]])
    assert assign(cost, np.full(2, 9.0), np.full(2, 9.0)) == ([(0, 1), (1, 0)], [], [])  # 0.5, not 6.0
    assert assign(cost, np.full(2, 0.05), np.full(2, 0.05)) == ([], [0, 1], [0, 1])
    pairs, gone, born = assign(np.array([[0.0, 3.0, 3.0]]), np.ones(1), np.ones(3))
    assert pairs == [(0, 0)] and gone == [] and born == [1, 2]


def test_parts_are_matched_after_aligning_the_shapes_as_wholes():
    source = [SQ * 4, SQ + [6.0, 0.0], SQ + [0.0, 6.0]]
    moved = [r * 0.5 + [100.0, 50.0] for r in source]  # the whole shape moved and shrunk
    assert match_parts(source, moved[::-1]) == ([(0, 2), (1, 1), (2, 0)], [], [])


def test_a_large_part_is_matched_to_anything_and_a_far_small_one_is_not():
    source = [SQ * 10, SQ * 0.5 + [20.0, 0.0]]
    target = [SQ * 10 + [3.0, 0.0], SQ * 0.5 + [-15.0, 10.0]]
    assert match_parts(source, target) == ([(0, 0)], [1], [1])
    # two large parts, one moved by half its own size against the other: still matched, each to its own
    assert match_parts([SQ * 10, SQ * 10 + [40.0, 0.0]], [SQ * 10 + [10.0, 0.0], SQ * 10 + [40.0, 0.0]]) == (
        [(0, 0), (1, 1)], [], [])


def test_holes_are_matched_by_their_place_in_the_part():
    part = SQ * 10
    holes = [SQ + [2.0, 2.0], SQ + [7.0, 7.0]]
    pairs, gone, born = match_holes([h[::-1] for h in holes], [h[::-1] for h in holes[::-1]], part)
    assert sorted(pairs) == [(0, 1), (1, 0)] and not gone and not born
    assert match_holes([], [holes[0]], part) == ([], [], [0])
