import numpy as np
import pytest
from shapes import SQUARE, data_contour

from pipeline import InputError, resample


def _spacing(p):
    return np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)


def test_square_resampled_exactly():
    out = resample(SQUARE * 2, 8)
    np.testing.assert_allclose(out, [[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [1, 2], [0, 2], [0, 1]])


def test_uniform_spacing_on_a_real_contour():
    p = data_contour("mpeg7/bird-1", 4000)  # dense, then coarser
    out = resample(p, 768)
    assert out.shape == (768, 2)
    np.testing.assert_array_equal(out[0], p[0])
    sp = _spacing(out)
    assert sp.std() / sp.mean() < 0.05  # chords of equal arcs: nearly equal


def test_anchors_land_on_equal_arcs():
    p = resample(data_contour("mpeg7/horse-1", 2000), 2000)
    anchors = [100, 700, 1300, 1800]
    out = resample(p, 4 * 64, anchors=anchors)
    for k, a in enumerate(anchors):
        np.testing.assert_allclose(out[64 * k], p[a])


@pytest.mark.parametrize("kwargs, message", [({"n": 2}, "at least 3"), ({"n": 10, "anchors": [0, 5, 9]}, "multiple"),
                                             ({"n": 12, "anchors": [5, 2, 9]}, "increasing")])
def test_bad_options(kwargs, message):
    with pytest.raises(InputError, match=message):
        resample(data_contour("mpeg7/bat-1", 100), **kwargs)


def test_a_huge_n_is_refused_not_a_memory_error():
    with pytest.raises(InputError, match="more than the 16777216"):
        resample(data_contour("mpeg7/bat-1", 100), 2**40)
