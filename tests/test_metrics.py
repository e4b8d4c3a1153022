import numpy as np
import pytest
import shapely
from shapes import SQUARE, data_contour

from pipeline import morph
from pipeline.metrics import crossings, report, self_intersecting

BOWTIE = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])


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


def test_report_on_a_linear_growth_has_the_expected_figures():
    """Square of side 1 to side 2 by linear interpolation: area (1 + t)^2 against the straight
    path 1 + 3t, largest gap 0.25 at t = 0.5, relative to the larger area 4."""
    t = np.linspace(0, 1, 11)
    frames = morph(SQUARE, 2 * SQUARE, t, method="linear")
    r = report(frames, SQUARE, 2 * SQUARE, t=t)
    assert r["frames"] == 11 and r["self_intersecting_frames"] == 0 and r["crossings"] == 0
    assert r["area_deviation"] == pytest.approx(0.25 / 4)
    assert r["end_error"] == pytest.approx(0.0)
    assert r["extent_ratio"] == pytest.approx(1.0)
    assert r["max_jump"] == pytest.approx(0.1 * np.sqrt(2) / (2 * np.sqrt(2)))
    assert r["closure_gap"] == 0.0


def test_report_measures_the_gap_of_open_chains():
    src, tgt = data_contour("mpeg7/bat-1", 192), data_contour("mpeg7/octopus-1", 192)
    t = np.linspace(0, 1, 5)
    chains = morph(src, tgt, t, method="intrinsic")
    r = report(chains, src, tgt, t=t, closed=False)
    size = np.hypot(*(np.concatenate([src, tgt]).max(0) - np.concatenate([src, tgt]).min(0)))
    expected = np.linalg.norm(chains[:, -1] - chains[:, 0], axis=1).max() / size
    assert r["closure_gap"] == pytest.approx(expected) and r["closure_gap"] > 0.01
    assert report(morph(src, tgt, t, method="intrinsic-affine"), src, tgt)["closure_gap"] == 0.0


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


def test_report_takes_frames_at_a_coarse_level():
    """A frame at level j is the finest frame subsampled: report compares it with the source and
    target subsampled the same way (it used to guess "open chain" from the vertex count)."""
    from pipeline import MRMorph

    src, tgt = data_contour("mpeg7/bat-1", 192), data_contour("mpeg7/bird-1", 192)
    t = np.linspace(0, 1, 9)
    m = MRMorph(src, tgt)
    r = report(m.frames(t, level=3), src, tgt, t=t)
    assert r["end_error"] < 1e-9 and r["closure_gap"] == 0.0 and r["frames"] == 9
    chains = morph(src, tgt, t, method="intrinsic", level=3)  # 24 + 1 points
    assert report(chains, src, tgt, t=t, closed=False)["end_error"] < 1e-9
    with pytest.raises(ValueError, match="no level"):
        report(m.frames(t)[:, :100], src, tgt)


@pytest.mark.parametrize("closed", [True, False])
@pytest.mark.parametrize("count", [2, 7])
def test_many_frames_are_tested_in_two_threads_with_the_answers_in_order(monkeypatch, closed, count):
    import pipeline.metrics

    monkeypatch.setattr(pipeline.metrics, "THREADED_VERTICES", 1)  # every batch goes to two threads
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    ring = np.c_[np.cos(t), np.sin(t)]
    frames = np.stack([ring * (1 + 0.1 * k) for k in range(count)])
    bent = [0, count - 1] if count == 2 else [1, 4, 6]  # in both halves
    for k in bent:
        frames[k, 10] = frames[k, 30]  # a vertex on the far side: the curve crosses itself
    expected = [not shapely.is_simple((shapely.LinearRing if closed else shapely.LineString)(f)) for f in frames]
    assert self_intersecting(frames, closed=closed).tolist() == expected
    assert sum(expected) == len(bent)
