"""The one self-crossing predicate (GEOS), against an independent brute-force test and shapely's validity."""

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapes import SQUARE, ZIGZAG, data_contour

from pipeline import morph
from pipeline.crossings import crossings, self_intersecting

BOWTIE = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])


def _proper_crossing(p):
    """Whether two non-adjacent edges of a closed polygon cross properly: every pair tested, numpy only."""
    q = np.roll(p, -1, axis=0)
    n = len(p)
    i, j = np.triu_indices(n, 2)
    keep = (j - i) < n - 1  # the last and the first edge are neighbours
    i, j = i[keep], j[keep]

    def orient(a, b, c):
        return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])

    a, b, c, d = p[i], q[i], p[j], q[j]
    return bool(np.any((orient(c, d, a) * orient(c, d, b) < 0) & (orient(a, b, c) * orient(a, b, d) < 0)))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(5, 40))
def test_self_intersecting_agrees_with_every_pair_of_edges_on_random_polygons(seed, n):
    """Random points are in general position (no three on a line): a polygon crosses itself exactly
    where two of its edges cross properly."""
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 2))  # random polygons: mostly self-intersecting
    if rng.random() < 0.5:  # and simple ones: star-shaped
        t = np.sort(rng.uniform(0, 2 * np.pi, n))
        p = np.c_[np.cos(t), np.sin(t)] * rng.uniform(0.5, 1.5, (n, 1))
    assert bool(self_intersecting(p[None])[0]) == _proper_crossing(p)


def test_frames_are_judged_one_by_one():
    np.testing.assert_array_equal(self_intersecting(np.stack([SQUARE, BOWTIE, 2 * SQUARE])), [False, True, False])
    assert not self_intersecting(ZIGZAG[None])[0]


def test_crossings_counts_pairs_of_non_adjacent_edges():
    assert crossings(SQUARE) == 0
    assert crossings(BOWTIE) == 1
    # a pentagram: every edge crosses the two edges that are not its neighbours: 5 pairs
    k = np.arange(5) * 2 % 5
    star5 = np.c_[np.cos(2 * np.pi * k / 5), np.sin(2 * np.pi * k / 5)]
    assert crossings(star5) == 5
    # open chain: the closing edge is not there, so the chain's own first and last edge are not neighbours
    assert crossings(BOWTIE, closed=False) == 1
    assert crossings(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [-0.5, 1.0], [0.5, -0.5]]), closed=False) == 1
    assert crossings(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]), closed=False) == 0


def test_self_intersecting_matches_geos_validity():
    frames = np.stack([SQUARE, BOWTIE, 2 * SQUARE])
    np.testing.assert_array_equal(self_intersecting(frames), [False, True, False])
    assert self_intersecting(frames, closed=False).tolist() == [False, True, False]


def test_crossing_count_agrees_with_shapely_on_a_morph():
    src, tgt = data_contour("mpeg7/beetle-1", 192), data_contour("mpeg7/beetle-2", 192)
    frames = morph(src, tgt, np.linspace(0, 1, 9), method="linear")
    for f in frames:
        ring = shapely.LinearRing(f)
        assert (crossings(f) > 0) == (not ring.is_simple)


def test_an_open_chain_that_closes_is_judged_as_the_polygon_it_is():
    src = data_contour("mpeg7/bird-1", 192)
    chain = np.concatenate([src, src[:1] + 1e-12])  # what the intrinsic baseline returns at t = 0
    assert not self_intersecting(chain[None], closed=False)[0]
    assert crossings(chain, closed=False) == 0
    frames = morph(src, data_contour("mpeg7/bird-2", 192), np.array([0.0, 1.0]), method="intrinsic")
    assert not self_intersecting(frames, closed=False).any()


@pytest.mark.parametrize("closed", [True, False])
@pytest.mark.parametrize("count", [2, 7])
def test_many_frames_are_tested_in_two_threads_with_the_answers_in_order(monkeypatch, closed, count):
    import pipeline.crossings

    monkeypatch.setattr(pipeline.crossings, "THREADED_VERTICES", 1)  # every batch goes to two threads
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    ring = np.c_[np.cos(t), np.sin(t)]
    frames = np.stack([ring * (1 + 0.1 * k) for k in range(count)])
    bent = [0, count - 1] if count == 2 else [1, 4, 6]  # in both halves
    for k in bent:
        frames[k, 10] = frames[k, 30]  # a vertex on the far side: the curve crosses itself
    expected = [not shapely.is_simple((shapely.LinearRing if closed else shapely.LineString)(f)) for f in frames]
    assert self_intersecting(frames, closed=closed).tolist() == expected
    assert sum(expected) == len(bent)
