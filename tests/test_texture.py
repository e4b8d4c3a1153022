"""The interior map of a textured morph (pipeline.texture): mean value coordinates and the pictures warped by them."""

import numpy as np
import pytest
from shapes import star

from pipeline.texture import interior_map, mean_value_coordinates, warp_picture


def _inside(polygon, count, rng):
    """``count`` random points strictly inside ``polygon`` (rejection sampling, OpenCV's test)."""
    import cv2

    lo, hi = polygon.min(axis=0), polygon.max(axis=0)
    contour = polygon.astype(np.float32).reshape(-1, 1, 2)
    out = []
    while len(out) < count:
        p = rng.uniform(lo, hi)
        if cv2.pointPolygonTest(contour, (float(p[0]), float(p[1])), True) > 1e-3:
            out.append(p)
    return np.array(out)


@pytest.mark.parametrize("seed", range(5))
def test_coordinates_sum_to_one_and_reproduce_affine_maps_inside_a_concave_polygon(seed):
    rng = np.random.default_rng(seed)
    poly = star(40, arms=5, depth=0.45, phase=rng.uniform(0, 1), scale=50.0) + 60.0  # concave
    pts = _inside(poly, 200, rng)
    lam = mean_value_coordinates(pts, poly)
    assert np.allclose(lam.sum(axis=1), 1.0)
    a, b = rng.normal(size=(2, 2)) + 2 * np.eye(2), rng.normal(size=2) * 10
    assert np.allclose(lam @ (poly @ a.T + b), pts @ a.T + b, atol=1e-8)  # linear precision


def test_a_vertex_and_a_point_on_an_edge_get_the_boundary_s_weights():
    sq = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    lam = mean_value_coordinates(np.array([[4.0, 4.0], [1.0, 0.0]]), sq)
    assert lam[0].tolist() == [0.0, 0.0, 1.0, 0.0]
    assert np.allclose(lam[1], [0.75, 0.25, 0.0, 0.0])


def test_weights_are_positive_inside_a_convex_polygon():
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0, 2 * np.pi, 30))
    poly = np.c_[30 * np.cos(t), 20 * np.sin(t)] + 40
    assert (mean_value_coordinates(_inside(poly, 300, rng), poly) > 0).all()


def test_the_map_of_an_affine_copy_is_that_affine_map_at_every_pixel():
    """Bilinear interpolation between grid points is exact for an affine map, so the whole map is."""
    src = star(256, arms=6, depth=0.3, scale=30.0) + [40.0, 36.0]
    a, b = np.array([[0.9, -0.35], [0.3, 1.1]]), np.array([14.0, 5.0])
    frame = src @ a.T + b
    m = interior_map(frame, src, (96, 112))
    ys, xs = np.mgrid[0:96, 0:112]
    pix = np.stack([xs, ys], axis=-1).astype(np.float64)
    want = (pix - b) @ np.linalg.inv(a).T  # where each pixel of the frame comes from
    import cv2

    inside = np.array([[cv2.pointPolygonTest(frame.astype(np.float32).reshape(-1, 1, 2), (float(x), float(y)), True) > 1
                        for x in range(112)] for y in range(96)])
    assert inside.sum() > 1000
    assert np.abs(m[inside] - want[inside]).max() < 2e-3


def test_the_jacobian_is_positive_for_a_turned_and_stretched_star():
    src = star(256, arms=5, depth=0.35, scale=40.0) + 64.0
    turn = np.array([[np.cos(0.8), -np.sin(0.8)], [np.sin(0.8), np.cos(0.8)]])
    frame = ((src - 64.0) @ turn.T) * [1.2, 0.8] + 64.0
    m = interior_map(frame, src, (128, 128), grid=4).astype(np.float64)
    jx, jy = np.gradient(m[..., 0], axis=1), np.gradient(m[..., 1], axis=0)
    kx, ky = np.gradient(m[..., 0], axis=0), np.gradient(m[..., 1], axis=1)
    det = jx * jy - kx * ky
    import cv2

    mask = np.zeros((128, 128), np.uint8)
    cv2.fillPoly(mask, [np.round(frame).astype(np.int32)], 1)
    mask = cv2.erode(mask, np.ones((5, 5), np.uint8)).astype(bool)
    assert mask.sum() > 2000 and (det[mask] > 0).all()


def test_warped_pictures_are_premultiplied_so_edges_get_no_dark_fringe():
    """A red square on transparent white, sampled half a pixel off its edge: half alpha, and the colour
    over alpha stays red (a straight average would bring in the transparent pixels' white)."""
    pic = np.full((8, 8, 4), [255, 255, 255, 0], np.uint8)
    pic[:, :4] = [255, 0, 0, 255]
    at = np.zeros((1, 1, 2), np.float32)
    at[0, 0] = [3.5, 4.0]
    out = warp_picture(pic, at)[0, 0]
    assert out[3] == pytest.approx(127.5, abs=1) and out[0] == pytest.approx(out[3], abs=1) and out[1] == 0


def _checkered(mask, cell=14):
    """A picture of ``mask``: a checkerboard of ``cell``-pixel cells, one colour per cell, alpha the mask."""
    h, w = mask.shape
    ys, xs = np.mgrid[0:h, 0:w]
    cy, cx = ys // cell, xs // cell
    rng = np.random.default_rng(1)
    colours = rng.integers(30, 226, size=(cy.max() + 1, cx.max() + 1, 3))
    pic = np.zeros((h, w, 4), np.uint8)
    pic[..., :3] = colours[cy, cx]
    pic[..., 3] = mask * 255
    return pic


def _eroded(mask, px=2):
    import cv2

    return cv2.erode(mask.astype(np.uint8), np.ones((2 * px + 1, 2 * px + 1), np.uint8)).astype(bool)


def test_the_first_and_last_frames_are_the_pictures_themselves():
    from shapes import DATA

    import pipeline
    from pipeline.images import read_mask
    from pipeline.render import Canvas, rasterize
    from pipeline.texture import bleed, textured_frame

    masks = [read_mask(DATA / "mpeg7" / f) for f in ("camel-1.png", "horse-1.png")]
    pics = [bleed(_checkered(m)) for m in masks]
    src = pipeline.load_contour(DATA / "mpeg7" / "camel-1.png", points=768)
    tgt = pipeline.load_contour(DATA / "mpeg7" / "horse-1.png", points=768)
    frames = pipeline.morph(src, tgt, np.array([0.0, 1.0]))
    for k, (frame, mask, pic) in enumerate(zip(frames, masks, pics)):
        shape = mask.shape
        cov = rasterize(frame, Canvas(shape[1], shape[0]))
        out = textured_frame(frame, src, tgt, pics, float(k), shape, coverage=cov)
        inside = _eroded(mask)
        assert np.abs(out[inside][:, :3].astype(float) - pic[inside][:, :3]).mean() <= 2.0
        assert np.array_equal(out[..., 3], cov)  # the untextured silhouette


def test_a_picture_and_its_turned_copy_morph_rigidly():
    """Frame t = 0.5 of a shape and its copy turned by 60 degrees (--match shift) is the source picture
    moved by the similarity that takes the source curve onto that frame's curve."""
    import cv2
    from shapes import DATA

    import pipeline
    from pipeline.contour import largest_contour
    from pipeline.images import read_mask
    from pipeline.render import Canvas, rasterize
    from pipeline.texture import bleed, textured_frame
    from pipeline.tracks import apply, as_complex, similarity

    mask = np.pad(read_mask(DATA / "mpeg7" / "horse-1.png"), 120)
    h, w = mask.shape
    turn = cv2.getRotationMatrix2D((w / 2, h / 2), 60, 1.0)
    pic = _checkered(mask)
    turned = cv2.warpAffine(pic, turn, (w, h), flags=cv2.INTER_NEAREST)
    src = pipeline.resample(largest_contour(mask), 1536)
    tgt = pipeline.correspond(src, pipeline.resample(largest_contour(turned[..., 3] > 127), 1536), match="shift")
    frame = pipeline.morph(src, tgt, np.array([0.5]))[0]
    a, b = similarity(as_complex(src), as_complex(frame))
    assert np.hypot(*(apply(a, b, src) - frame).T).mean() < 2.0  # nearly a similar copy (the turned raster differs)
    cov = rasterize(frame, Canvas(w, h))
    out = textured_frame(frame, src, tgt, (bleed(pic), bleed(turned)), 0.5, (h, w), coverage=cov)
    m = np.array([[a.real, -a.imag, b.real], [a.imag, a.real, b.imag]])  # z -> a z + b as a 2x3 matrix
    want = cv2.warpAffine(pic, m, (w, h), flags=cv2.INTER_LINEAR)
    inside = _eroded(cov > 127) & _eroded(want[..., 3] > 127)
    assert inside.sum() > 5000
    assert np.abs(out[inside][:, :3].astype(float) - want[inside][:, :3]).mean() <= 6.0
