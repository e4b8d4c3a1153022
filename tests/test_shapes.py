"""From image files to the contours the morph works on: points, anchors, matching each key to the one before."""

import numpy as np
import pytest
from PIL import Image
from shapes import DATA

from pipeline import InputError, load_contour, morph_images, signed_area
from pipeline.shapes import choose_points

BAT, BIRD, RAY = (DATA / "mpeg7" / f"{n}.png" for n in ("bat-1", "bird-1", "ray-1"))


def test_default_points_follow_the_outline_length():
    from pipeline.contour import contour_length, largest_contour
    from pipeline.images import read_mask

    length = contour_length(largest_contour(read_mask(BIRD)))
    p = load_contour(BIRD)
    n = len(p)
    assert n >= length and n // 2 < length and n % 3 == 0 and (n // 3) & (n // 3 - 1) == 0
    assert signed_area(p) > 0
    assert choose_points(1e9, 3) == (3 * 2**13, None)  # capped at the largest 3 * 2**n not above 2**15



def test_points_are_rounded_up_and_said_so():
    assert choose_points(100.0, 3, 768) == (768, None)
    n, note = choose_points(100.0, 4, 1000)
    assert n == 1024 and "rounded up to 1024" in note
    for bad in (2, 10**7):
        with pytest.raises(InputError, match="--points"):
            choose_points(100.0, 3, bad)



def test_anchors_become_coarse_vertices_on_equal_arcs():
    from pipeline.contour import largest_contour
    from pipeline.images import read_mask

    dense = largest_contour(read_mask(BAT))
    anchors = dense[[30, 700, 1200, 1500]]
    p = load_contour(BAT, anchors=anchors, points=1024)
    assert len(p) == 1024
    np.testing.assert_allclose(p[[0, 256, 512, 768]], anchors)  # the first anchor is vertex 0
    arcs = [np.hypot(*np.diff(p[i * 256 : (i + 1) * 256 + 1], axis=0).T).std() for i in range(3)]
    assert max(arcs) < 0.5  # each arc evenly resampled



def test_each_key_of_a_sequence_is_matched_to_the_one_before(tmp_path):
    from pipeline import procrustes_distance

    keys = [tmp_path / f"k{a}.png" for a in (0, 120, 240)]
    with Image.open(DATA / "mpeg7" / "horse-1.png") as im:
        for path, angle in zip(keys, (0, 120, 240)):
            im.convert("L").rotate(angle, expand=True).save(path)
    curves = tmp_path / "c.npz"
    morph_images(keys, tmp_path / "m.gif", match="shift", frames=6, points=768, size="64x64", curves=curves)
    with np.load(curves) as z:
        assert z["points"].shape == (13, 768, 2)
        assert procrustes_distance(z["points"], z["source"]).max() < 0.03  # turns all the way, never squeezes
