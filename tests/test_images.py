"""Reading images into masks: formats, bit depths, alpha, thresholds, bad files."""


import imageio.v3 as iio
import numpy as np
import pytest
from PIL import Image
from shapes import DATA

from pipeline import InputError, NotBinaryWarning, read_mask

MASK = iio.imread(DATA / "mpeg7" / "bird-1.png") > 127  # white shape on black


def _save(path, array, **kw):
    Image.fromarray(array).save(path, **kw)
    return path


@pytest.mark.parametrize("suffix", [".png", ".gif", ".tif", ".bmp"])
def test_lossless_formats_give_the_mask_back(tmp_path, suffix):
    path = _save(tmp_path / f"bird{suffix}", MASK.astype(np.uint8) * 255)
    np.testing.assert_array_equal(read_mask(path), MASK)


def test_sixteen_bit_rgb_and_inverted_images(tmp_path):
    sixteen = tmp_path / "bird16.png"
    iio.imwrite(sixteen, MASK.astype(np.uint16) * 65535)
    assert iio.imread(sixteen).dtype == np.uint16
    np.testing.assert_array_equal(read_mask(sixteen), MASK)
    rgb = _save(tmp_path / "rgb.png", np.stack([MASK * 200, MASK * 30, MASK * 90], axis=-1).astype(np.uint8))
    np.testing.assert_array_equal(read_mask(rgb), MASK)
    # black on white: the foreground is the side that does not dominate the border
    inverted = _save(tmp_path / "inv.png", (~MASK).astype(np.uint8) * 255)
    np.testing.assert_array_equal(read_mask(inverted), MASK)
    np.testing.assert_array_equal(read_mask(inverted, foreground="white"), ~MASK)
    np.testing.assert_array_equal(read_mask(inverted, foreground="black"), MASK)


def test_alpha_channel_is_the_mask_when_it_says_something(tmp_path):
    rgba = np.zeros(MASK.shape + (4,), np.uint8)
    rgba[..., :3] = 90  # one colour everywhere: only alpha tells the shape
    rgba[..., 3] = MASK * 255
    np.testing.assert_array_equal(read_mask(_save(tmp_path / "a.png", rgba)), MASK)
    opaque = np.dstack([MASK.astype(np.uint8) * 255] * 3 + [np.full(MASK.shape, 255, np.uint8)])
    np.testing.assert_array_equal(read_mask(_save(tmp_path / "b.png", opaque)), MASK)


def test_jpeg_is_thresholded_with_a_warning(tmp_path):
    path = _save(tmp_path / "bird.jpg", MASK.astype(np.uint8) * 255, quality=70)
    with pytest.warns(NotBinaryWarning, match="bird.jpg"):
        mask = read_mask(path)
    iou = (mask & MASK).sum() / (mask | MASK).sum()
    assert iou > 0.99


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda p: None, "no such file"),
        (lambda p: p.write_text("hello"), "cannot read it as an image"),
        (lambda p: p.write_bytes((DATA / "mpeg7" / "bird-1.png").read_bytes()[:300]), "cannot read it as an image"),
        (lambda p: _save(p, np.full((20, 30), 77, np.uint8)), "one colour"),
    ],
    ids=["missing", "text", "truncated", "one-colour"],
)
def test_bad_images_name_the_file(tmp_path, make, message):
    path = tmp_path / "input.png"
    make(path)
    with pytest.raises(InputError, match=message) as info:
        read_mask(path)
    assert "input.png" in str(info.value)
