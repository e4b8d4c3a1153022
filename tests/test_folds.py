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


def test_where_one_map_alone_folds_beside_folds_of_both_the_other_picture_has_the_whole_weight():
    """Both maps fold in the outline's rim (two rows here) and the target's a row deeper, as on the spring to the frog
    at t = 0.05: in that row only the source is shown, though the places widened and spread overlap."""
    rim = np.zeros((12, 12), bool)
    rim[:2] = True
    deeper = rim.copy()
    deeper[2, 3:9] = True
    a = fold_weights(None, None, None, 0.05, folded=[rim, deeper])
    assert (a[2, 3:9] == 1.0).all()  # (0.96 before: the source's widened place reached the row)
    assert (a[:2] == pytest.approx(0.95)) and (a[8:] == pytest.approx(0.95))  # both, and neither: as they were
    b = fold_weights(None, None, None, 0.95, folded=[deeper, rim])  # the other way round
    assert (b[2, 3:9] == 0.0).all()


@pytest.mark.parametrize("g", [5, 8, 16])
def test_a_cell_counts_where_its_upsampled_map_folds_at_a_pixel_drawn(g):
    """folded_cells with the pixels drawn: a cell turned over counts just where the map as OpenCV's resize upsamples
    it folds at a pixel drawn. Checked one pixel at a time against that map's own Jacobian (central differences,
    exact for a bilinear map away from a cell's first and last rows and columns)."""
    import cv2

    from pipeline.folds import folded_cells

    ny, nx = 9, 10
    ys, xs = np.mgrid[0:ny, 0:nx].astype(np.float64)
    coarse = np.stack([xs + 0.9 * np.sin(2.1 * ys + xs), ys + 0.9 * np.cos(1.7 * xs - ys)], -1) * g
    coarse = coarse.astype(np.float32)
    used = np.ones((ny, nx), bool)
    h, w = g * (ny - 2), g * (nx - 2)
    up = cv2.resize(coarse, (nx * g, ny * g), interpolation=cv2.INTER_LINEAR)[g : g + h, g : g + w]
    dx, dy = (cv2.Sobel(up, cv2.CV_64F, i, 1 - i, ksize=1) for i in (1, 0))
    det = dx[..., 0] * dy[..., 1] - dy[..., 0] * dx[..., 1]
    off = g - g // 2  # cell i starts at pixel g i + g // 2 of the upsampled map, at box pixel g i + g // 2 - g
    local = (np.arange(h)[:, None] + off) % g, (np.arange(w)[None, :] + off) % g  # a pixel's place in its cell
    interior = (local[0] > 0) & (local[0] < g - 1) & (local[1] > 0) & (local[1] < g - 1) & (np.abs(det) > 1e-2)
    folds, whole = np.argwhere(interior & (det < 0)), np.argwhere(interior & (det > 0))
    assert len(folds) > 20 and len(whole) > 20  # the map folds in places, and not everywhere
    rng = np.random.default_rng(0)
    for expect, pixels in ((True, folds), (False, whole)):
        for y, x in pixels[rng.choice(len(pixels), 40, replace=False)]:
            drawn = np.zeros((h, w), bool)
            drawn[y, x] = True
            cy, cx = (y + off) // g, (x + off) // g  # the cell's top left grid point
            found = folded_cells(coarse, used, drawn=drawn, grid=g)
            assert found[cy : cy + 2, cx : cx + 2].all() == expect and found.sum() == 4 * expect, (y, x)
    assert not folded_cells(coarse, used, drawn=np.zeros((h, w), bool), grid=g).any()
    assert folded_cells(coarse, used).any()
    with pytest.raises(ValueError, match="grid"):
        folded_cells(coarse, used, drawn=np.zeros((h, w), bool))
