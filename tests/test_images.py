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
        (lambda p: p.write_text("hello"), "not an image: it starts like no PNG, GIF, JPEG, TIFF or BMP file"),
        (lambda p: p.write_text('<?xml version="1.0"?>\n<svg xmlns="http://www.w3.org/2000/svg"/>'),
         "an SVG drawing in a file not named .svg: name it .svg"),
        (lambda p: p.write_bytes((DATA / "mpeg7" / "bird-1.png").read_bytes()[:300]), "truncated PNG"),
        (lambda p: p.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(40)), "PNG with a damaged header"),
        (lambda p: p.write_bytes(b""), "the file is empty"),
        (lambda p: _save(p, np.zeros((1, 5), np.uint8)), "the image is 5x1 pixels: too small for a silhouette"),
        (lambda p: _save(p, np.full((20, 30), 77, np.uint8)), "one colour"),
    ],
    ids=["missing", "text", "svg", "truncated", "damaged-header", "empty", "a-line", "one-colour"],
)
def test_bad_images_name_the_file(tmp_path, make, message):
    path = tmp_path / "input.png"
    make(path)
    with pytest.raises(InputError, match=message) as info:
        read_mask(path)
    assert "input.png" in str(info.value)


@pytest.mark.parametrize("dtype", ["float16", "float32", "float64", "uint8", "uint16", "int16", "int32", "uint32"])
@pytest.mark.parametrize("channels", [1, 3, 4])
def test_every_tiff_pixel_type_gives_the_mask(tmp_path, dtype, channels):
    """TIFFs of every pixel type and layout README lists (written by tifffile, an independent writer)."""
    import tifffile

    top = {"uint8": 255, "uint16": 65535}.get(dtype, 1000 if "int" in dtype else 0.75)
    pixels = (MASK * top).astype(dtype)
    if channels > 1:
        pixels = np.stack([pixels] * channels, axis=-1)
    path = tmp_path / "bird.tif"
    tifffile.imwrite(path, pixels, photometric="minisblack" if channels == 1 else "rgb")
    np.testing.assert_array_equal(read_mask(path), MASK)


def test_a_float_image_of_huge_values_is_read_without_a_warning(tmp_path):
    """Values near float32's limit: the image is brought to [0, 1] before anything squares it."""
    import warnings

    import tifffile

    pixels = np.where(MASK, 3e38, -3e38).astype(np.float32)
    pixels[0, :3] = [1e38, -1e38, 0.0]  # more than two values: the threshold is Otsu's
    tifffile.imwrite(tmp_path / "huge.tif", pixels)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a numpy overflow warning would fail here
        warnings.simplefilter("ignore", NotBinaryWarning)
        mask = read_mask(tmp_path / "huge.tif")
    assert (mask & MASK).sum() / (mask | MASK).sum() > 0.99


def test_a_tiff_with_a_damaged_tag_is_one_reason_and_nothing_logged(tmp_path, caplog, capsys):
    """tifffile logs a tag it cannot read (which Python prints on stderr) and returns no pixels: one reason, nothing else."""
    import io

    buf = io.BytesIO()
    Image.fromarray(MASK.astype(np.uint8) * 255).save(buf, format="TIFF")
    data = bytearray(buf.getvalue())
    assert data[:4] == b"II*\x00"
    first = int.from_bytes(data[4:8], "little")  # the first directory: its count, then 12-byte entries
    entries = [first + 2 + 12 * k for k in range(int.from_bytes(data[first:first + 2], "little"))]
    height = next(e for e in entries if int.from_bytes(data[e:e + 2], "little") == 257)  # ImageLength
    data[height + 2:height + 4] = (0xFF04).to_bytes(2, "little")  # a data type that does not exist
    (tmp_path / "damaged.tif").write_bytes(bytes(data))
    with pytest.raises(InputError, match="damaged.tif: damaged TIFF: the image data cannot be decoded"):
        read_mask(tmp_path / "damaged.tif")
    assert not caplog.records and capsys.readouterr().err == ""


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
def test_a_picture_keeps_its_colours_and_its_mask_is_the_alpha(tmp_path, dtype):
    """read_picture: 8-bit colours exactly as stored, 16-bit ones scaled to 0..255, the alpha the mask."""
    from pipeline.images import read_picture

    rng = np.random.default_rng(5)
    top = np.iinfo(dtype).max
    rgba = rng.integers(0, top, (40, 50, 4), dtype=dtype, endpoint=True)
    rgba[..., 3] = 0
    rgba[10:30, 10:40, 3] = top
    path = tmp_path / ("pic.png" if dtype == np.uint8 else "pic.tif")  # Pillow writes no 16-bit RGBA
    iio.imwrite(path, rgba)
    pic = read_picture(path)
    assert pic.dtype == np.uint8 and pic.shape == (40, 50, 4)
    expected = rgba[..., :3] if dtype == np.uint8 else np.round(rgba[..., :3] / top * 255).astype(np.uint8)
    assert np.array_equal(pic[..., :3], expected)
    assert np.array_equal(pic[..., 3] > 0, rgba[..., 3] > 0)
