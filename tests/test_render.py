import imageio.v3 as iio
import numpy as np
import pytest
from shapes import DATA

from pipeline import InputError, load_contour
from pipeline.render import Canvas, contact_sheet, fit_canvas, panels, parse_color, parse_size, rasterize

ALL_SHAPES = sorted(p.relative_to(DATA).with_suffix("").as_posix() for folder in ("maps", "mpeg7") for p in (DATA / folder).glob("*.png"))


@pytest.mark.parametrize("name", ALL_SHAPES)
def test_rasterising_the_contour_gives_the_mask_back(name):
    """The t = 0 frame, drawn at the input's size, covers the input's largest component (IoU >= 0.98)."""
    from pipeline.contour import largest_component

    mask = largest_component(iio.imread(DATA / f"{name}.png") > 127)
    points = load_contour(DATA / f"{name}.png")
    drawn = rasterize(points, Canvas(mask.shape[1], mask.shape[0])) >= 128
    iou = (drawn & mask).sum() / (drawn | mask).sum()
    assert iou >= 0.98, iou


def test_rasterize_is_antialiased_and_subpixel():
    square = np.array([[2.0, 2.0], [6.5, 2.0], [6.5, 6.0], [2.0, 6.0]])
    img = rasterize(square, Canvas(10, 10))
    assert img[4, 4] == 255 and img[0, 0] == 0
    assert 0 < img[4, 7] < 255 or 0 < img[4, 6] < 255  # the half-pixel edge is grey
    outline = rasterize(square, Canvas(10, 10), outline=True, thickness=1)
    assert outline[4, 4] == 0 and outline[2, 4] > 0


def test_canvas_resize_fits_and_centres():
    c = Canvas(200, 100).resized((100, 100))
    assert c.scale == pytest.approx(0.5)
    corners = c.to_pixels(np.array([[0.0, 0.0], [200.0, 100.0]]))
    np.testing.assert_allclose(corners, [[0, 25], [100, 75]])
    f = fit_canvas([10.0, 20.0], [110.0, 70.0])
    assert f.width > 100 and f.height > 50 and f.origin[0] < 10


def test_panels_and_sheet_layout():
    a = np.full((4, 5), 255, np.uint8)
    assert panels([a, a, a]).shape == (4, 15)
    sheet = contact_sheet([[a, a], [a, a]], gap=2)
    assert sheet.shape == (4 + 2 + 4, 5 + 2 + 5)


def test_colours_and_sizes():
    assert parse_color("#000000") == (0, 0, 0)
    with pytest.raises(InputError, match="not a colour"):
        parse_color("sky")
    with pytest.raises(InputError, match="not a size"):
        parse_size("big")
    with pytest.raises(InputError, match="out of range"):
        parse_size("0x10")
