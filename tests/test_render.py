import imageio.v3 as iio
import numpy as np
import pytest
from shapes import DATA, grey, label_rows

from pipeline import load_contour
from pipeline.cli import main
from pipeline.render import LABEL_HEIGHT, Canvas, contact_sheet, fit_canvas, panels, rasterize

ALL_SHAPES = sorted(p.relative_to(DATA).with_suffix("").as_posix()
                    for folder in ("maps", "mpeg7") for p in (DATA / folder).glob("*.png"))


@pytest.mark.parametrize("name", ALL_SHAPES)
def test_rasterising_the_contour_gives_the_mask_back(name):
    """The t = 0 frame, drawn at the input's size, covers the input's largest component (IoU >= 0.98)."""
    from pipeline.contour import largest_component

    mask = largest_component(iio.imread(DATA / f"{name}.png") > 127)
    points = load_contour(DATA / f"{name}.png")
    drawn = rasterize(points, Canvas(mask.shape[1], mask.shape[0])) >= 128
    iou = (drawn & mask).sum() / (drawn | mask).sum()
    assert iou >= 0.98, iou




def test_outlines_are_drawn_open_or_closed():
    u = np.array([[5.0, 5.0], [25.0, 5.0], [25.0, 25.0], [5.0, 25.0]])
    closed = rasterize(u, Canvas(30, 30), outline=True, thickness=1)
    chain = rasterize(u, Canvas(30, 30), outline=True, thickness=1, closed=False)
    assert closed[15, 5] > 200 and chain[15, 5] == 0  # the closing segment only when closed
    assert closed[5, 15] > 200 and chain[5, 15] > 200 and closed[15, 15] == 0
    # a 1-pixel line covers one pixel's worth of area per pixel of length
    assert chain[:, 10:20].sum() / 255 == pytest.approx(2 * 10, rel=0.05)


def test_canvas_resize_fits_and_centres():
    c = Canvas(200, 100).resized((100, 100))
    assert c.scale == pytest.approx(0.5)
    corners = c.to_pixels(np.array([[-0.5, -0.5], [199.5, 99.5]]))  # the view's outer pixel edges
    np.testing.assert_allclose(corners, [[-0.5, 24.5], [99.5, 74.5]])
    f = fit_canvas([10.0, 20.0], [110.0, 70.0])
    assert f.width > 100 and f.height > 50 and f.origin[0] < 10


def test_panels_and_sheet_layout():
    a = np.full((4, 5), 255, np.uint8)
    assert panels([a, a, a]).shape == (4, 15)
    sheet = contact_sheet([[a, a], [a, a]], gap=2)
    assert sheet.shape == (4 + 2 + 4, 5 + 2 + 5)


def test_morph_sheets_and_level_panels_are_labelled(tmp_path):
    out = tmp_path / "frames"
    sheet = tmp_path / "sheet.png"
    bat, bird = (str(DATA / "mpeg7" / f"{n}.png") for n in ("bat-1", "bird-1"))
    assert main(["morph", bat, bird, "-o", str(out) + "/", "--points", "192", "--frames", "5", "--levels", "5,3",
                 "--sheet", str(sheet), "-q"]) == 0
    picture = grey(sheet)
    cells = (picture.shape[0] - 4) // 2 - LABEL_HEIGHT  # two rows (levels), each a cell over its label
    strips = label_rows(picture, cells)
    assert len(strips) == 2 and all(s.any() for s in strips)
    assert not np.array_equal(strips[0], strips[1])  # "level 5 ..." and "level 3 ..."
    frame = grey(sorted(out.iterdir())[0])
    half = frame.shape[1] // 2
    corners = [frame[-12:, :60], frame[-12:, half : half + 60]]  # each panel names its level
    assert all(c.any() for c in corners) and not np.array_equal(*corners)


def test_labels_are_readable_text_not_noise():
    """Distinct strings give distinct strips, the text sits left, a long text still fits the strip."""
    from pipeline.render import label

    a, b = label("mr t=0.00", 160), label("linear t=0.00", 160)
    assert a.shape == (LABEL_HEIGHT, 160) and not np.array_equal(a, b)
    assert a[:, :80].sum() > 0 and a[:, 120:].sum() == 0
    long = label("x" * 200, 100)
    assert long.shape == (LABEL_HEIGHT, 100) and long.any()
