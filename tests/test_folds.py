"""Where a textured morph's maps fold (pipeline.folds): the other picture takes the place."""

import numpy as np
import pytest

from pipeline.folds import fold_weights, pixel_fold_weights


def test_where_one_map_folds_the_other_picture_takes_the_place():
    ys, xs = np.mgrid[0:12, 0:12].astype(np.float32)
    identity = np.stack([xs, ys], axis=-1) * 8
    folded = identity.copy()
    folded[5:7, 5:7] = folded[5:7, 5:7][:, ::-1]  # two grid columns swapped: the cells there turn over
    used = np.ones((12, 12), bool)
    assert fold_weights(identity, identity, used, 0.3) is None
    a = fold_weights(identity, folded, used, 0.3)  # the target's map folds: the source alone there
    assert a[5, 5] > 0.85 and a[0, 0] == pytest.approx(0.7) and a[11, 11] == pytest.approx(0.7)  # spread by a 3x3 mean
    b = fold_weights(folded, identity, used, 0.3)  # the source's folds: the target alone
    assert b[5, 5] < 0.3 and b[0, 0] == pytest.approx(0.7)
    both = fold_weights(folded, folded, used, 0.3)
    assert both[5, 5] == pytest.approx(0.7)  # both fold: the weights as they were
    assert fold_weights(identity, folded, np.zeros((12, 12), bool), 0.3) is None  # not drawn: no matter


def test_at_pixels_a_folded_pixel_shows_the_other_picture_alone():
    """A map whose Jacobian turns negative at one pixel: there the other picture has the whole weight, the 3 x 3
    mean notwithstanding (the fold is widened by a pixel first); far from it the weights stay 1 - t."""
    ys, xs = np.mgrid[0:20, 0:20].astype(np.float32)
    identity = np.stack([xs, ys], axis=-1)
    folded = identity.copy()
    folded[10, 9:12, 0] = folded[10, 9:12, 0][::-1]  # one row's three pixels reversed in x
    assert pixel_fold_weights(identity, identity, 0.4) is None
    a = pixel_fold_weights(folded, identity, 0.4)  # the source folds: the target alone there
    assert a[10, 10] == 0.0 and a[0, 0] == pytest.approx(0.6)
    b = pixel_fold_weights(identity, folded, 0.4)
    assert b[10, 10] == 1.0 and b[19, 19] == pytest.approx(0.6)
