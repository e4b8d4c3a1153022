import pathlib
import tempfile

import imageio.v3 as iio
import numpy as np
import pytest
from shapes import DATA, SQUARE

from pipeline import InputError, largest_contour, signed_area, start_at_min_x
from pipeline.contour import contour_length, largest_component, snap_anchors


def _mask(name):
    return iio.imread(DATA / f"{name}.png") > 127


def test_square_mask_gives_a_counterclockwise_subpixel_contour():
    m = np.zeros((10, 12), bool)
    m[2:6, 3:9] = True  # 4 rows x 6 columns
    p = largest_contour(m)
    assert signed_area(p) > 0  # positive in (x, y) with y down
    # marching squares at 0.5: the outline runs half a pixel outside the pixel centres, corners cut
    assert p[:, 0].min() == pytest.approx(2.5) and p[:, 0].max() == pytest.approx(8.5)
    assert p[:, 1].min() == pytest.approx(1.5) and p[:, 1].max() == pytest.approx(5.5)
    assert signed_area(p) == pytest.approx(6 * 4 - 0.5)  # minus four corner triangles of 1/8
    assert p[0].tolist() == [2.5, 2.0]  # minimal x, then minimal y


def test_start_vertex_is_invariant_to_cyclic_shifts_and_square_orders():
    p = largest_contour(_mask("mpeg7/camel-1"))
    for k in (1, 17, len(p) // 2):
        np.testing.assert_array_equal(start_at_min_x(np.roll(p, k, axis=0)), p)
    assert start_at_min_x(SQUARE[[2, 3, 0, 1]]).tolist() == SQUARE.tolist()


def test_both_polarities_give_the_same_contour():
    m = _mask("mpeg7/horse-1")
    from pipeline.io import read_mask

    d = pathlib.Path(tempfile.mkdtemp())
    iio.imwrite(d / "w.png", m.astype(np.uint8) * 255)
    iio.imwrite(d / "b.png", (~m).astype(np.uint8) * 255)
    np.testing.assert_array_equal(largest_contour(read_mask(d / "w.png")), largest_contour(read_mask(d / "b.png")))


def test_shape_touching_the_border_still_gives_a_closed_contour():
    m = _mask("mpeg7/bat-2")  # touches the image border
    assert m[0].any() or m[-1].any() or m[:, 0].any() or m[:, -1].any()
    p = largest_contour(m)
    gaps = np.hypot(*(np.roll(p, -1, axis=0) - p).T)
    assert gaps.max() < 1.5  # closed: no long jump back to the start
    assert p[:, 0].min() >= -0.5 and p[:, 1].min() >= -0.5


def test_largest_component_and_holes_ignored():
    m = _mask("mpeg7/chicken-1")  # the bird and a 14-pixel speck
    comp = largest_component(m)
    assert comp.sum() > 0.99 * m.sum() and comp.sum() < m.sum()
    ring = np.zeros((40, 40), bool)
    ring[5:35, 5:35] = True
    ring[15:25, 15:25] = False  # a hole
    p = largest_contour(ring)
    assert signed_area(p) == pytest.approx(30 * 30 - 0.5, abs=1e-9)


def test_contour_length_and_errors():
    assert contour_length(SQUARE) == pytest.approx(4.0)
    with pytest.raises(InputError, match="no foreground"):
        largest_contour(np.zeros((5, 5), bool))


def test_snap_anchors_checks_distance_and_order():
    p = largest_contour(_mask("mpeg7/turtle-1"))
    pick = p[[10, 200, 400]]
    np.testing.assert_array_equal(snap_anchors(p, pick + 0.05), [10, 200, 400])
    np.testing.assert_array_equal(snap_anchors(p, p[[400, 10, 200]]), [400, 10, 200])  # cyclic order is fine
    with pytest.raises(InputError, match="not in contour order"):
        snap_anchors(p, p[[10, 400, 200]])
    with pytest.raises(InputError, match="px from the outline"):
        snap_anchors(p, np.r_[pick[:2], [[p[:, 0].mean(), p[:, 1].mean()]]], name="turtle.png")
    with pytest.raises(InputError, match="same point"):
        snap_anchors(p, p[[10, 10, 200]])
