import pathlib
import tempfile

import imageio.v3 as iio
import numpy as np
import pytest
from shapes import DATA, SQUARE

from pipeline import InputError, largest_contour, signed_area, start_at_min_x
from pipeline.contour import contour_length, largest_component, snap_anchors
from pipeline.images import read_mask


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
    from pipeline.images import read_mask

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


def _skimage_outline(mask):
    """The contour as scikit-image traces it, independently of the package's own marching squares:
    the largest component with its holes filled (by scipy here), find_contours at 0.5 with the
    shape 8-connected, as (x, y), counterclockwise, from the vertex of minimal x."""
    from scipy import ndimage
    from skimage import measure

    labels, count = ndimage.label(mask, structure=np.ones((3, 3)))
    sizes = ndimage.sum_labels(np.ones_like(labels), labels, index=np.arange(1, count + 1))
    comp = ndimage.binary_fill_holes(labels == 1 + int(np.argmax(sizes)))  # holes: 4-connected background
    field = np.pad(comp.astype(float), 2)
    (rc,) = measure.find_contours(field, 0.5, fully_connected="high")
    xy = np.stack([rc[:-1, 1] - 2, rc[:-1, 0] - 2], axis=-1)
    if signed_area(xy) < 0:
        xy = xy[::-1]
    return start_at_min_x(xy)


def _masks():
    rng = np.random.default_rng(7)
    for k in range(40):  # noise: every cell case, saddles of both kinds, holes, many components
        yield f"noise-{k}", rng.random((30, 44)) < rng.uniform(0.35, 0.7)
    yield "pixel", np.pad(np.ones((1, 1), bool), 3)
    yield "diagonal", np.eye(9, dtype=bool) | np.eye(9, k=2, dtype=bool)  # saddles only
    yield "border", np.ones((12, 9), bool)  # touches every side
    for path in sorted(DATA.glob("mpeg7/*.png"))[:12] + sorted(DATA.glob("maps/*.png"))[:2]:
        yield path.name, read_mask(path)


@pytest.mark.parametrize("name, mask", list(_masks()), ids=[n for n, _ in _masks()])
def test_binary_masks_are_traced_with_the_vertices_of_scikit_image(monkeypatch, name, mask):
    import skimage.measure

    with monkeypatch.context() as m:  # the package's own tracer, not a fallback to scikit-image
        m.setattr(skimage.measure, "find_contours", lambda *a, **k: pytest.fail("traced by scikit-image"))
        ours = largest_contour(mask)
    assert ours.shape == _skimage_outline(mask).shape
    np.testing.assert_array_equal(ours, _skimage_outline(mask))


def test_the_binary_tracer_declines_a_field_of_more_than_one_curve():
    from pipeline.contour import _binary_outline

    two = np.zeros((8, 12), bool)
    two[2:5, 2:4] = two[2:5, 7:10] = True
    assert _binary_outline(two) is None
    ring = np.zeros((9, 9), bool)
    ring[2:7, 2:7], ring[4, 4] = True, False  # a hole: two curves
    assert _binary_outline(ring) is None
    assert len(_binary_outline(ring | (np.arange(9) == 4)[:, None] & (np.arange(9) == 4))) == 20
