import numpy as np
import pytest
import shapely
from shapes import SQUARE, archive_contour, data_contour

from pipeline import MATCHES, InputError, MRMorph, correspond, procrustes_distance, resample, signed_area
from pipeline.correspondence import SHIFT_TIE, best_shift, elastic_map
from pipeline.geometry import start_at_min_x
from pipeline.sampling import arc_fractions, points_at

T = np.linspace(0, 1, 21)


def similarity(points, angle, scale, move):
    c, s = np.cos(angle), np.sin(angle)
    return scale * points @ np.array([[c, s], [-s, c]]) + move


def warped(points, rng, *, speed=0.6):
    """The same curve sampled by a smooth monotone warp of its arc length (local speed 1 -+ speed)."""
    n, waves, phase = len(points), int(rng.integers(1, 4)), rng.uniform(0, 2 * np.pi)
    u = np.arange(n) / n
    warp = u + speed * (np.sin(2 * np.pi * waves * u + phase) - np.sin(phase)) / (2 * np.pi * waves)
    return points_at(points, warp + rng.uniform())


def worst_frame(source, target):
    """The largest Procrustes distance of an MR morph frame from the source."""
    return float(procrustes_distance(MRMorph(source, target).frames(T), source).max())


# held-out shapes (not among data/'s PNGs) without a symmetry, and shapes of data/
HELD_OUT = ["horse-7", "camel-5", "elephant-4", "lizzard-9", "octopus-6", "bird-11"]


@pytest.mark.parametrize("stem", HELD_OUT)
def test_shift_recovers_a_similarity_copy_exactly(stem):
    src = archive_contour(stem)
    rng = np.random.default_rng(len(stem))
    for angle in (np.pi, -0.75 * np.pi, np.pi / 2, rng.uniform(-np.pi, np.pi)):
        tgt = start_at_min_x(similarity(src, angle, rng.uniform(0.5, 2), rng.uniform(-300, 300, 2)))
        assert worst_frame(src, correspond(src, tgt, match="shift")) < 1e-6
        assert worst_frame(src, correspond(src, tgt, match="minx")) > 0.05  # from the minimal-x vertices it squeezes


@pytest.mark.parametrize("name", ["mpeg7/horse-1", "mpeg7/camel-1", "maps/italy", "mpeg7/octopus-1", "mpeg7/lizzard-1"])
def test_elastic_undoes_a_warp_of_the_arc_length(name):
    src = data_contour(name)
    rng = np.random.default_rng(len(name))
    tgt = start_at_min_x(similarity(warped(src, rng), rng.uniform(-np.pi, np.pi), rng.uniform(0.5, 2), [40.0, -7.0]))
    shift = worst_frame(src, correspond(src, tgt, match="shift"))
    elastic = worst_frame(src, correspond(src, tgt, match="elastic"))
    assert shift > 0.1  # no cyclic shift can undo the warp
    assert elastic < 0.03 and elastic < 0.5 * shift


PAIRS = [("mpeg7/horse-1", "mpeg7/horse-2"), ("mpeg7/bat-1", "mpeg7/bird-1"), ("maps/norway", "maps/italy")]


@pytest.mark.parametrize("match", MATCHES)
@pytest.mark.parametrize("pair", PAIRS)
def test_the_result_is_the_target_curve_counterclockwise_with_the_sources_n(pair, match):
    src, tgt = data_contour(pair[0], 384), data_contour(pair[1], 1000)
    out = correspond(src, tgt, match=match)
    assert out.shape == src.shape and signed_area(out) > 0
    ring = shapely.LinearRing(tgt)
    size = float(np.ptp(tgt, axis=0).max())
    assert shapely.distance(ring, shapely.points(out)).max() < 1e-9 * size  # every point on the target's polyline
    # in the target's own order: arc positions increase, going round once
    position = shapely.line_locate_point(ring, shapely.points(out), normalized=True)
    steps = np.mod(np.diff(np.r_[position, position[0]]), 1.0)
    assert steps.min() > 0 and steps.sum() == pytest.approx(1.0)


def test_elastic_map_is_monotone_and_shrinks_no_arc():
    src, tgt = data_contour("mpeg7/horse-1", 768), data_contour("mpeg7/deer-2", 768)
    f = elastic_map(src, tgt)
    steps = np.mod(np.diff(np.r_[f, f[0]]), 1.0)
    assert steps.sum() == pytest.approx(1.0)  # once round, never backwards
    assert steps.min() > 0.2 / len(src)  # the source is evenly spaced: no target arc below a fifth of its share


def test_shift_ties_go_to_the_least_rotation():
    """A square and a circle tie at every shift: the square bulges into the circle instead of spinning."""
    n = 384
    square = resample(SQUARE, n)
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    circle = start_at_min_x(np.c_[0.5 + 0.7 * np.cos(t), 0.5 + 0.7 * np.sin(t)])
    match = best_shift(square, circle)
    assert abs(np.degrees(match.rotation)) < 360 / n
    out = correspond(square, circle, match="shift")
    corner = np.degrees(np.arctan2(*(out[0] - 0.5)[::-1]))  # the corner (0, 0) meets the circle at 225 degrees
    assert corner == pytest.approx(-135, abs=1.0)
    minx = correspond(square, circle, match="minx")
    assert np.degrees(np.arctan2(*(minx[0] - 0.5)[::-1])) == pytest.approx(180, abs=1.0)  # 45 degrees of spin


@pytest.mark.parametrize("pair", [("mpeg7/frog-1", "mpeg7/frog-2"), ("mpeg7/guitar-1", "mpeg7/guitar-2")])
def test_best_shift_agrees_with_a_direct_search(pair):
    """The FFT gives every shift's distance; the rule: the least rotation among the shifts within
    SHIFT_TIE of the best, here written out shift by shift."""
    src, tgt = data_contour(pair[0], 192), data_contour(pair[1], 192)
    z = (src[:, 0] + 1j * src[:, 1]) - (src[:, 0] + 1j * src[:, 1]).mean()
    dist, turn = [], []
    for s in range(192):
        w = np.roll(tgt[:, 0] + 1j * tgt[:, 1], -s)
        w = w - w.mean()
        dist.append(float(procrustes_distance(np.roll(tgt, -s, axis=0), src)))
        turn.append(abs(np.angle(np.sum(np.conj(w) * z))))
    tied = [s for s in range(192) if dist[s] <= min(dist) * (1 + SHIFT_TIE) + 1e-9]
    expected = min(tied, key=lambda s: turn[s])
    match = best_shift(src, tgt)
    assert match.shift == expected
    assert match.distance == pytest.approx(dist[expected], abs=1e-9)
    assert abs(match.rotation) == pytest.approx(turn[expected], abs=1e-9)


def test_minx_starts_the_target_at_its_minimal_x_vertex_and_keeps_it_otherwise():
    src, tgt = data_contour("mpeg7/bat-1", 192), data_contour("mpeg7/bird-1", 192)
    np.testing.assert_array_equal(correspond(src, tgt, match="minx"), tgt)  # already started there
    np.testing.assert_array_equal(correspond(src, np.roll(tgt, 50, axis=0), match="minx"), tgt)


def test_inputs_are_not_modified():
    src, tgt = np.array(data_contour("mpeg7/bat-1", 192)), np.array(data_contour("mpeg7/bird-1", 192))
    before = src.copy(), tgt.copy()
    for match in MATCHES:
        correspond(src, tgt, match=match)
    np.testing.assert_array_equal(src, before[0])
    np.testing.assert_array_equal(tgt, before[1])


def test_bad_arguments_are_clear_errors():
    src = data_contour("mpeg7/bat-1", 192)
    with pytest.raises(InputError, match="'nearest' is not a valid match, must be one of 'minx', 'shift', 'elastic'"):
        correspond(src, src, match="nearest")
    with pytest.raises(InputError, match="target passed to pipeline.correspond must be counterclockwise"):
        correspond(src, src[::-1], match="shift")
    with pytest.raises(InputError, match="shape"):
        correspond(src, np.zeros((5, 3)))


def test_arc_fractions_and_points_at():
    sq = 2 * SQUARE
    np.testing.assert_allclose(arc_fractions(sq), [0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(points_at(sq, np.array([0.0, 0.125, 0.375, 0.9, 1.125])),
                               [[0, 0], [1, 0], [2, 1], [0, 0.8], [1, 0]])


@pytest.mark.parametrize("passes", [1, 2, 4])
def test_elastic_map_holds_whichever_point_the_last_pass_fixes(passes):
    """Even passes end fixed at the source's opposite point, odd ones at point 0: the map must wrap right."""
    src = data_contour("mpeg7/camel-1")
    tgt = warped(src, np.random.default_rng(3))
    matched = points_at(tgt, elastic_map(src, tgt, passes=passes))
    assert worst_frame(src, matched) < 0.03
