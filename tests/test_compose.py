import json

import numpy as np
import pytest
from PIL import Image
from shapes import DATA

from pipeline import InputError, load_contour, morph_images

BAT, BIRD, RAY = (DATA / "mpeg7" / f"{n}.png" for n in ("bat-1", "bird-1", "ray-1"))


@pytest.mark.parametrize(
    "anchors, message",
    [
        ([[[0, 0], [1, 1]]] * 2, "3 to 8 points"),
        ([[[float(i), 0.0] for i in range(9)]] * 2, "3 to 8 points"),
        ([[[0, 0], [1, 1], [2, 2]], [[0, 0], [1, 1], [2, 2], [3, 3]]], "same number of anchors"),
        ([[[0, 0], [1, 1], [2, 2]]], "once per image"),
    ],
)
def test_bad_anchor_sets(tmp_path, anchors, message):
    with pytest.raises(InputError, match=message):
        morph_images([BAT, BIRD], tmp_path / "x.gif", anchors=anchors)


def test_end_to_end_gif_with_curves_and_sheet(tmp_path):
    out, curves, sheet = tmp_path / "m.gif", tmp_path / "c.npz", tmp_path / "s.png"
    summary = morph_images([BAT, BIRD], out, frames=6, points=384, fps=20, curves=curves, sheet=sheet, sheet_frames=4)
    with Image.open(out) as im:
        assert im.n_frames == 7 and im.info["loop"] == 0 and im.info["duration"] == 50
        w, h = im.size
    assert (w, h) == summary["size"]
    with np.load(curves) as z:
        assert z["points"].shape == (7, 384, 2) and z["t"].tolist() == [i / 6 for i in range(7)]
        np.testing.assert_allclose(z["points"][0], z["source"], atol=1e-9)
        np.testing.assert_allclose(z["points"][-1], z["target"], atol=1e-9)
        np.testing.assert_allclose(z["source"], load_contour(BAT, points=384))
        assert json.loads(str(z["options"]))["method"] == "mr"
    with Image.open(sheet) as s:
        assert s.size[0] > 3 * s.size[1]  # four frames in a row


def test_sequence_levels_and_colours_to_png_frames(tmp_path):
    out = tmp_path / "frames"
    summary = morph_images([BAT, BIRD, RAY], out, frames=3, points=192, levels=[6, 3], hold=1, color="red", background="white")
    files = sorted(out.glob("*.png"))
    assert len(files) == summary["frames"] == 2 * (3 + 1) + 1 + 1
    with Image.open(files[0]) as im:
        img = np.asarray(im)
    w, h = summary["size"]
    assert img.shape == (h, w, 3) and w >= 1.5 * h  # two panels side by side
    assert (img == [255, 255, 255]).all(axis=-1).any() and (img == [220, 30, 30]).all(axis=-1).any()


def test_images_of_different_sizes_get_a_common_canvas(tmp_path):
    summary = morph_images([BAT, DATA / "mpeg7" / "tree-1.png"], tmp_path / "m.gif", frames=2, points=192)
    w, h = summary["size"]
    assert w >= 500 and h >= 400  # covers the larger bat, not the 256 x 256 tree


def test_mp4_end_to_end(tmp_path):
    import imageio_ffmpeg

    out = tmp_path / "m.mp4"
    morph_images([BAT, BIRD], out, frames=5, points=192, size="320x240", method="linear")
    assert imageio_ffmpeg.count_frames_and_secs(str(out))[0] == 6


def test_output_must_not_overwrite_an_input(tmp_path):
    src = tmp_path / "a.gif"
    with Image.open(BAT) as im:
        im.save(src)
    before = src.read_bytes()
    with pytest.raises(InputError, match="overwrite an input"):
        morph_images([src, BIRD], src, frames=2)
    with pytest.raises(InputError, match="overwrite an input"):
        morph_images([src, BIRD], tmp_path / "m.gif", sheet=tmp_path / "a.gif", frames=2)
    assert src.read_bytes() == before


def test_no_frame_is_clipped_and_the_picture_size_depends_on_the_inputs_only(tmp_path):
    """Whatever the method and the number of frames, the same inputs give the same picture size, and
    every vertex of every frame lies inside the picture (the view zooms out where needed)."""
    turned = tmp_path / "turned.png"
    with Image.open(DATA / "maps" / "norway.png") as im:
        im.convert("L").rotate(30, expand=True).save(turned)
    cases = [((DATA / "maps" / "norway.png", DATA / "maps" / "italy.png"), {}),
             ((DATA / "maps" / "norway.png", turned), {"match": "shift"})]
    for pair, extra in cases:
        sizes = set()
        for method in ("mr", "linear", "intrinsic", "intrinsic-affine", "intrinsic-tweak"):
            for frames in (3, 8):
                curves = tmp_path / "c.npz"
                summary = morph_images(pair, tmp_path / "m.gif", method=method, frames=frames, points=768, curves=curves,
                                       **extra)
                sizes.add(summary["size"])
                with np.load(curves) as z:
                    pixels = summary["canvas"].to_pixels(z["points"])
                w, h = summary["size"]
                assert pixels.min() >= -0.5 and pixels[..., 0].max() <= w - 0.5 and pixels[..., 1].max() <= h - 0.5, method
        assert len(sizes) == 1, sizes


def test_the_result_says_which_path_each_transition_took(tmp_path):
    """The drawn spiral to the circle and back to the spiral: the MR morph would cross itself both
    ways, so both transitions take the flow path, and the result says so; mr-plain does not."""
    drawn = [DATA / "drawn" / f"{n}.png" for n in ("spiral", "circle", "spiral")]
    summary = morph_images(drawn, tmp_path / "m.gif", frames=8, points=768)
    assert summary["paths"] == ["flow", "flow"]
    assert sum("flow towards convex" in n for n in summary["notes"]) == 2
    plain = morph_images(drawn[:2], tmp_path / "p.gif", frames=8, points=768, method="mr-plain")
    assert plain["paths"] == ["mr"] and not any("flow" in n for n in plain["notes"])


