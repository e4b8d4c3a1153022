"""Reading pictures through maps (pipeline.warp): one point a pixel, or the mean of what a squeezed pixel spans."""

import numpy as np
import pytest

from pipeline.warp import FOOTPRINT, pyramid, sample, warp


def _squeezing(factor, shape=(24, 24), start=(0.3, 0.7)):
    """A map (h, w, 2) float32 that reads a picture ``factor`` times as wide and high, from ``start`` on."""
    ys, xs = np.mgrid[0 : shape[0], 0 : shape[1]].astype(np.float32)
    return np.stack([start[0] + factor * xs, start[1] + factor * ys], axis=-1)


@pytest.mark.parametrize("factor", [4, 8, 16])
def test_a_picture_squeezed_into_a_frame_shows_the_mean_of_what_each_pixel_spans(factor):
    """A checkerboard of 1 px squares (0 and 200) read 4 to 16 times smaller: each pixel spans many squares, and shows
    their mean, 100, within 3 levels (read at one point, each pixel is one square's, 0 or 200)."""
    board = np.repeat((np.indices((400, 400)).sum(0) % 2 * 200).astype(np.uint8)[..., None], 4, axis=2)
    m = _squeezing(factor, start=(0.0, 0.0))
    filtered, plain = sample(pyramid(board), m)[..., 0].astype(int), warp(board, m)[..., 0].astype(int)
    inner = (slice(2, -2), slice(2, -2))  # (the edge's slopes are one-sided)
    assert np.abs(filtered[inner] - 100).max() <= 3
    assert (np.abs(plain[inner] - 100) == 100).all()


def test_a_map_that_squeezes_little_reads_the_picture_as_warp_does():
    """Where no pixel spans more than FOOTPRINT pixels of the picture (1.5 here), or none drawn does, the picture is
    read at one point a pixel, as warp reads it; a picture alone (no pyramid) is always."""
    rng = np.random.default_rng(3)
    picture = rng.integers(0, 256, (64, 64, 4), dtype=np.uint8)
    little = _squeezing(1.5)
    assert np.array_equal(sample(pyramid(picture), little), warp(picture, little))
    much = _squeezing(FOOTPRINT * 2)
    assert not np.array_equal(sample(pyramid(picture), much), warp(picture, much))
    assert np.array_equal(sample(pyramid(picture), much, drawn=np.zeros(much.shape[:2], bool)), warp(picture, much))
    assert np.array_equal(sample(picture, much), warp(picture, much))


def test_wide_pixels_are_those_whose_footprint_is_more_than_footprint():
    """wide_pixels: the pixels drawn whose footprint (the longer column of the map's Jacobian) is above FOOTPRINT,
    with their spans; none (NARROW) where there are none."""
    from pipeline.warp import footprint, wide_pixels

    ys, xs = np.mgrid[0:20, 0:30].astype(np.float32)
    m = np.stack([xs * np.where(xs > 15, 3, 1), ys], axis=-1).astype(np.float32)  # 3 times as wide beyond column 15
    rows, cols, spans = wide_pixels(m)
    assert np.array_equal(np.unique(cols), np.arange(15, 29))  # (the jump at 15; the last column's difference is
    # one-sided, 1.5)
    np.testing.assert_allclose(spans, footprint(m)[rows, cols])
    drawn = np.zeros((20, 30), bool)
    drawn[:, :16] = True
    assert set(wide_pixels(m, drawn=drawn)[1].tolist()) == {15}
    assert len(wide_pixels(_squeezing(1.0))[0]) == 0
