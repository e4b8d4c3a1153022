"""Reading pictures through maps (pipeline.warp): one point a pixel, or the mean of what a squeezed pixel spans."""

import cv2
import numpy as np
import pytest

from pipeline.warp import FOOTPRINT, pyramid, sample, warp


def _squeezing(factor, shape=(24, 24), grid=None, start=(0.3, 0.7)):
    """A map (h, w, 2) float32 that reads a picture ``factor`` times as wide and high, from ``start`` on (upsampled
    from a grid every ``grid`` pixels, as frame_maps upsamples, with ``grid``)."""
    ys, xs = np.mgrid[0 : shape[0], 0 : shape[1]].astype(np.float32)
    m = np.stack([start[0] + factor * xs, start[1] + factor * ys], axis=-1)
    if grid is None:
        return m
    coarse = m[::grid, ::grid]
    return cv2.resize(coarse, (coarse.shape[1] * grid, coarse.shape[0] * grid), interpolation=cv2.INTER_LINEAR)[
        : shape[0], : shape[1]]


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
