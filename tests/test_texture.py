"""Textured morphs (pipeline.texture, --texture): the composed maps, and the frames written."""

import cv2
import numpy as np
import pytest
from PIL import Image
from shapes import DATA, jacobian, star

import pipeline
from pipeline.images import read_mask
from pipeline.render import Canvas, rasterize
from pipeline.testing import checkerboard, drawn_cells, picture_pieces, torn_cells
from pipeline.texture import KEYS, TransitionMaps, frame_maps
from pipeline.warp import pyramid, warp


def _similar_keys(src, times, turn=1.0, grow=0.5, shift=(30.0, -12.0), centre=(100.0, 100.0)):
    """Frames that turn, grow and move ``src`` (about ``centre``) steadily: a similarity at every time."""
    c = centre
    out = []
    for t in times:
        a = (1 + grow * t) * np.exp(1j * turn * t)
        z = (src[:, 0] - c[0]) + 1j * (src[:, 1] - c[1])
        w = a * z + (c[0] + t * shift[0]) + 1j * (c[1] + t * shift[1])
        out.append(np.c_[w.real, w.imag])
    return np.array(out)


def _pixels(h, w):
    ys, xs = np.mgrid[0:h, 0:w]
    return np.stack([xs, ys], axis=-1).astype(np.float64)


def test_the_maps_of_similar_copies_are_those_similarities_at_every_pixel():
    """Mean value maps reproduce affine maps and the outline's extension is each edge's similarity, so the
    composed maps of a turning, growing star are exact, at the outline too."""
    src = star(384, arms=6, depth=0.3, scale=40.0) + [100.0, 100.0]
    times = np.linspace(0, 1, KEYS + 1)
    maps = TransitionMaps(_similar_keys(src, times), times)
    t = 0.6
    frame = _similar_keys(src, [t])[0]
    s, tg = frame_maps(maps, frame, t, (0, 0, 200, 200), np.array([[1.0, 0, 0], [0, 1.0, 0]]))
    pix = _pixels(200, 200)
    c = (100.0, 100.0)

    def back(p, time):  # the inverse of the similarity at ``time``
        a = (1 + 0.5 * time) * np.exp(1j * time)
        w = (p[..., 0] - c[0] - 30 * time) + 1j * (p[..., 1] - c[1] + 12 * time)
        z = w / a
        return np.stack([z.real + c[0], z.imag + c[1]], axis=-1)

    cov = rasterize(frame, Canvas(200, 200))
    near = cv2.dilate((cov > 0).astype(np.uint8), np.ones((9, 9), np.uint8)).astype(bool)  # the outline and beside it
    to_source = back(pix, t)
    to_target = _similar_keys(to_source.reshape(-1, 2), [1.0])[0].reshape(to_source.shape)
    assert np.abs(s[near] - to_source[near]).max() < 0.05
    assert np.abs(tg[near] - to_target[near]).max() < 0.05


def _eroded(mask, px=2):
    return cv2.erode(mask.astype(np.uint8), np.ones((2 * px + 1, 2 * px + 1), np.uint8)).astype(bool)


def _star_mask(side=320):
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    r = side * 0.28 * (1 + 0.45 * np.cos(5 * t))
    mask = np.zeros((side, side), np.uint8)
    cv2.fillPoly(mask, [np.round(np.c_[side / 2 + r * np.cos(t), side / 2 + r * np.sin(t)] * 16).astype(np.int32)], 1,
                 shift=4)
    return mask.astype(bool)


def _c_mask(side=320):
    mask = np.zeros((side, side), np.uint8)
    cv2.ellipse(mask, (side // 2, side // 2), (side // 3, side // 3), 0, 40, 320, 1, thickness=side // 8)
    return mask.astype(bool)


def _circle_mask(side=320):
    mask = np.zeros((side, side), np.uint8)
    cv2.circle(mask, (side // 2, side // 2), int(side * 0.3), 1, -1)
    return mask.astype(bool)


def _limb_mask(angle, side=320):
    """A disc with a limb 7 px wide and 145 px long at ``angle`` degrees (scripts/texture_trial.py's, at 320 px)."""
    mask = np.zeros((side, side), np.uint8)
    cv2.circle(mask, (125, 190), 56, 1, -1)
    a = np.radians(angle)
    cv2.line(mask, (125, 190), (int(125 + 145 * np.cos(a)), int(190 - 145 * np.sin(a))), 1, thickness=7)
    return mask.astype(bool)


@pytest.mark.parametrize("pair", ["star", "C", "limb"])
def test_the_map_does_not_fold_from_a_star_or_a_c_to_a_circle_or_on_a_turning_limb(pair):
    """The Jacobian of both maps is positive inside every frame eroded by 2 px (where the source, or the target, is
    seen at all): a star and a C to a circle, and a thin limb turning about its disc (``--match shift``), its thin
    part too; and a checkerboard on each picture keeps every cell seen one piece as drawn (pipeline.testing, joined
    beyond the edge). scripts/texture_trial.py measures where it does fold."""
    from pipeline.contour import largest_contour

    masks, match = {"star": ((_star_mask(), _circle_mask()), "minx"), "C": ((_c_mask(), _circle_mask()), "minx"),
                    "limb": ((_limb_mask(0), _limb_mask(90)), "shift")}[pair]
    src = pipeline.resample(largest_contour(masks[0]), 768)
    tgt = pipeline.correspond(src, pipeline.resample(largest_contour(masks[1]), 768), match=match)
    times = np.linspace(0, 1, KEYS + 1)
    maps = TransitionMaps(pipeline.morph(src, tgt, times), times)
    canvas = Canvas(320, 320)
    boards = [(pyramid(picture), colours) for picture, colours in (checkerboard((320, 320), seed=k) for k in (1, 2))]
    baseline = picture_pieces(*masks)
    ts = np.linspace(0, 1, 9)
    for t, f in zip(ts, pipeline.morph(src, tgt, ts)):
        cov = rasterize(f, canvas)
        inside = _eroded(cov > 127)
        assert inside.sum() > 5000
        s, g, a, wide = frame_maps(maps, f, t, (0, 0, 320, 320), canvas.affine, weights=True, coverage=cov, wide=True)
        for m, weight in zip((s, g), (1 - t, t)):
            if weight > 0:
                assert (jacobian(m)[inside] > 0).all(), t
        d = drawn_cells(s, g, np.full(cov.shape, 1 - t, np.float32) if a is None else a, cov, boards, wide=wide)
        assert torn_cells(d.pieces(), baseline) == [], t


@pytest.fixture(scope="module")
def camel_horse_maps(camel_horse):
    """The composed maps of camel to horse (768 points, which fold in places), the curves, and the pictures' canvas."""
    from pipeline.contour import largest_contour

    _, pics = camel_horse
    masks = [p[..., 3] > 0 for p in pics]
    src = pipeline.resample(largest_contour(masks[0]), 768)
    tgt = pipeline.correspond(src, pipeline.resample(largest_contour(masks[1]), 768))
    times = np.linspace(0, 1, KEYS + 1)
    return TransitionMaps(pipeline.morph(src, tgt, times), times), src, tgt, Canvas(*masks[0].shape[::-1])


def test_only_folds_where_the_frame_is_drawn_change_the_weights_and_there_the_other_picture_is_whole(camel_horse_maps):
    """Camel to horse, whose composed maps fold: with the pixels drawn given (the frame's coverage), the weights move
    off 1 - t only within 5 grid cells of a pixel drawn where a map (nearly) folds (central differences), and at a
    pixel where one map folds and the other does not, the folded picture has no weight; with nothing drawn, nothing
    changes."""
    maps, src, tgt, canvas = camel_horse_maps
    h, w, grid = canvas.height, canvas.width, 8
    changed_somewhere = False
    for t, f in zip((0.3, 0.5, 0.7), pipeline.morph(src, tgt, [0.3, 0.5, 0.7])):
        drawn = rasterize(f, canvas) > 0
        s, g, a = frame_maps(maps, f, t, (0, 0, w, h), canvas.affine, grid=grid, weights=True, drawn=drawn)
        assert frame_maps(maps, f, t, (0, 0, w, h), canvas.affine, grid=grid, weights=True,
                          drawn=np.zeros((h, w), bool))[2] is None
        with pytest.raises(ValueError, match="drawn must be the box's"):
            frame_maps(maps, f, t, (0, 0, w, h), canvas.affine, grid=grid, weights=True, drawn=drawn[:-1])
        folds = [(jacobian(m) <= 0) & drawn for m in (s, g)]
        if a is None:
            assert not (folds[0] | folds[1]).any()
            continue
        changed_somewhere = True
        nearly = [(jacobian(m) <= 0.1) & drawn for m in (s, g)]  # a pixel at a cell's edge takes both cells' slopes
        near = cv2.dilate((nearly[0] | nearly[1]).astype(np.uint8), np.ones((10 * grid + 1,) * 2, np.uint8)) > 0
        assert not (np.abs(a - (1 - t)) > 1e-4)[~near].any(), t
        inner = [cv2.erode(fold.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0 for fold in folds]  # folded around too
        only_source, only_target = inner[0] & ~(folds[1]), inner[1] & ~(folds[0])
        assert only_source.any() or only_target.any()
        assert (a[only_source] < 0.02).all() and (a[only_target] > 0.98).all(), t
    assert changed_somewhere


def test_the_cross_dissolve_by_the_fold_weights_is_the_blend_at_every_pixel(camel_horse, camel_horse_maps):
    """textured blends by the fold weights only in strips where they are not 1 - t: the result is the blend of both
    warped pictures by the weights at every pixel (within a level where the weights are 1 - t, OpenCV's two blends
    rounding apart)."""
    from pipeline.texture import textured

    _, pics = camel_horse
    maps, src, tgt, canvas = camel_horse_maps
    t = 0.6
    f = pipeline.morph(src, tgt, [t])[0]
    cov = rasterize(f, canvas)
    x, y, bw, bh = cv2.boundingRect(cov)
    box = (x, y, x + bw, y + bh)
    s, g, a = frame_maps(maps, f, t, box, canvas.affine, grid=8, weights=True, drawn=cov[y : y + bh, x : x + bw] > 0)
    assert a is not None and (np.abs(a - (1 - t)) > 0.1).any()  # the weights move somewhere
    blend = cv2.blendLinear(warp(pics[0], s), warp(pics[1], g), a, 1 - a)[..., :3]
    got = textured(maps, f, t, pics, cov, canvas.affine, grid=8)[y : y + bh, x : x + bw]
    inside = cov[y : y + bh, x : x + bw] > 0
    diff = np.abs(got[..., :3].astype(int) - blend)[inside]
    moved = (np.abs(a - (1 - t)) > 1e-4)[inside]
    assert diff[moved].max() == 0 and diff.max() <= 1


# ---- the command: --texture --------------------------------------------------------------------------------------
def _checkered(mask, cell=14, seed=1):
    """A picture of ``mask``: a checkerboard of ``cell``-pixel cells, one colour per cell (30 to 225), alpha the mask."""
    h, w = mask.shape
    ys, xs = np.mgrid[0:h, 0:w]
    rng = np.random.default_rng(seed)
    colours = rng.integers(30, 226, size=(h // cell + 1, w // cell + 1, 3))
    pic = np.zeros((h, w, 4), np.uint8)
    pic[..., :3] = colours[ys // cell, xs // cell]
    pic[..., 3] = mask * 255
    return pic


def _save(path, rgba):
    Image.fromarray(rgba, "RGBA").save(path)
    return path


@pytest.fixture(scope="module")
def camel_horse(tmp_path_factory):
    """Checkered camel and horse pictures (RGBA), padded so that every frame of their morph stays in view."""
    folder = tmp_path_factory.mktemp("textured")
    masks = [read_mask(DATA / "mpeg7" / name) for name in ("camel-1.png", "horse-1.png")]
    h, w = max(m.shape[0] for m in masks) + 160, max(m.shape[1] for m in masks) + 160
    pics = []
    for k, mask in enumerate(masks):
        big = np.zeros((h, w), bool)
        big[80 : 80 + mask.shape[0], 80 : 80 + mask.shape[1]] = mask
        pics.append(_checkered(big, seed=k))
    return [_save(folder / f"{k}.png", p) for k, p in enumerate(pics)], pics


def _frames(folder):
    return [np.asarray(Image.open(p)) for p in sorted(folder.glob("frame_*.png"))]


@pytest.fixture(scope="module")
def camel_horse_run(camel_horse, tmp_path_factory):
    paths, pics = camel_horse
    out = tmp_path_factory.mktemp("run")
    textured = pipeline.morph_images(paths, out / "textured", texture=True, frames=8, points=768)
    plain = pipeline.morph_images(paths, out / "plain", frames=8, points=768)
    return textured, plain, _frames(out / "textured"), _frames(out / "plain")


def test_the_first_and_last_frames_are_the_pictures_themselves(camel_horse, camel_horse_run):
    _, pics = camel_horse
    summary, _, frames, _ = camel_horse_run
    assert summary["size"] == (pics[0].shape[1], pics[0].shape[0])  # the inputs' own view
    for frame, pic in ((frames[0], pics[0]), (frames[-1], pics[1])):
        inside = _eroded(pic[..., 3] > 0)
        assert np.abs(frame[inside][:, :3].astype(float) - pic[inside][:, :3]).mean() <= 2.0


def test_every_frame_has_the_untextured_silhouette_and_no_hole(camel_horse_run):
    _, _, textured, plain = camel_horse_run
    assert len(textured) == len(plain) == 9
    for tex, flat in zip(textured, plain):
        assert tex.shape[2] == 4 and flat.ndim == 3  # RGBA frames, transparent outside the shape
        assert np.array_equal(tex[..., 3], flat[..., 0])  # white on black: the coverage itself
        full = tex[..., 3] == 255
        assert not (tex[full][:, :3] == 0).all(axis=1).any()  # the pictures have no black: nothing left unpainted
        assert (tex[tex[..., 3] == 0][:, :3] == 0).all()


def test_a_picture_and_its_turned_copy_morph_rigidly(tmp_path):
    """Frame t = 0.5 of a picture and its copy turned by 60 degrees (--match shift) is the source picture moved
    by the similarity that takes the source curve onto that frame's curve."""
    from pipeline.tracks import apply, as_complex, similarity

    mask = np.pad(read_mask(DATA / "mpeg7" / "horse-1.png"), 120)
    h, w = mask.shape
    pic = _checkered(mask)
    turned = cv2.warpAffine(pic, cv2.getRotationMatrix2D((w / 2, h / 2), 60, 1.0), (w, h), flags=cv2.INTER_NEAREST)
    paths = [_save(tmp_path / "a.png", pic), _save(tmp_path / "b.png", turned)]
    pipeline.morph_images(paths, tmp_path / "out", texture=True, frames=2, match="shift", points=1536,
                          curves=tmp_path / "c.npz")
    with np.load(tmp_path / "c.npz") as c:
        src, frame, to_pixels = c["points"][0], c["points"][1], c["to_pixels"]
    assert np.allclose(to_pixels, [[1, 0, 0], [0, 1, 0]])
    a, b = similarity(as_complex(src), as_complex(frame))
    assert np.hypot(*(apply(a, b, src) - frame).T).mean() < 2.0  # nearly a similar copy (the turned raster differs)
    out = _frames(tmp_path / "out")[1]
    m = np.array([[a.real, -a.imag, b.real], [a.imag, a.real, b.imag]])  # z -> a z + b as a 2x3 matrix
    want = cv2.warpAffine(pic, m, (w, h), flags=cv2.INTER_LINEAR)
    inside = _eroded(out[..., 3] > 127) & _eroded(want[..., 3] > 127)
    assert inside.sum() > 5000
    assert np.abs(out[inside][:, :3].astype(float) - want[inside][:, :3]).mean() <= 6.0


def test_gif_and_mp4_draw_the_pictures_over_the_background(camel_horse, tmp_path):
    import imageio.v3 as iio

    paths, pics = camel_horse
    for name in ("m.gif", "m.mp4"):
        pipeline.morph_images(paths, tmp_path / name, texture=True, frames=4, points=384, background="0,0,128")
        first = np.asarray(iio.imread(tmp_path / name, index=0))[..., :3].astype(float)[: pics[0].shape[0], : pics[0].shape[1]]
        inside, outside = _eroded(pics[0][..., 3] > 0, 3), _eroded(pics[0][..., 3] == 0, 3)
        assert np.abs(first[inside] - pics[0][inside][:, :3]).mean() < 8.0, name  # the GIF's 255 colours, MP4's x264
        assert np.abs(first[outside] - [0, 0, 128]).mean() < 4.0, name


def test_levels_pingpong_and_hold_are_textured_too(camel_horse, tmp_path):
    paths, pics = camel_horse
    pipeline.morph_images(paths, tmp_path / "out", texture=True, frames=3, points=768, levels=(3, 8), pingpong=True,
                          hold=1)
    frames = _frames(tmp_path / "out")
    h, w = pics[0].shape[:2]
    assert len(frames) == 2 * (1 + 3 + 2) - 2 and frames[0].shape == (h, 2 * w, 4)
    fine = frames[0][:, w:]
    inside = _eroded(pics[0][..., 3] > 0) & _eroded(fine[..., 3] > 127)
    inside[-20:] = False  # the level's label
    assert np.abs(fine[inside][:, :3].astype(float) - pics[0][inside][:, :3]).mean() <= 2.0
    coarse = frames[0][:, :w]
    assert 0 < (coarse[..., 3] > 127).sum() and np.array_equal(frames[1], frames[0])  # held
    assert np.array_equal(frames[-1], frames[1 + 0])  # back where it began (the first frame is not repeated)


def test_parts_carry_their_own_pixels(tmp_path):
    """Two discs with a hole each to two squares: the ends are the pictures, with their holes."""
    a, b = np.zeros((240, 320), np.uint8), np.zeros((240, 320), np.uint8)
    for cx in (80, 230):
        cv2.circle(a, (cx, 120), 60, 1, -1)
        cv2.circle(a, (cx, 120), 20, 0, -1)
        cv2.rectangle(b, (cx - 55, 65), (cx + 55, 175), 1, -1)
        cv2.rectangle(b, (cx - 15, 105), (cx + 15, 135), 0, -1)
    pics = [_checkered(a.astype(bool), seed=3), _checkered(b.astype(bool), seed=4)]
    paths = [_save(tmp_path / "a.png", pics[0]), _save(tmp_path / "b.png", pics[1])]
    pipeline.morph_images(paths, tmp_path / "out", texture=True, frames=4, parts="all")
    frames = _frames(tmp_path / "out")
    for frame, pic in ((frames[0], pics[0]), (frames[-1], pics[1])):
        inside = _eroded(pic[..., 3] > 0)
        assert np.abs(frame[inside][:, :3].astype(float) - pic[inside][:, :3]).mean() <= 2.0
        assert (frame[_eroded(pic[..., 3] == 0)][:, 3] == 0).all()  # the holes stay empty


def test_parts_that_move_apart_keep_their_own_pixels(tmp_path):
    """The left part goes down and the right one up. Each picture's green rises with the height within its own
    part, so half way a pixel y rows below a part's centre is green 128 + 2 y, in both parts: each part is
    warped by its own motion, as a map of one part carried over the other would not do."""
    pics = []
    for left_y, right_y in ((60, 180), (180, 60)):
        mask = np.zeros((240, 320), np.uint8)
        pic = np.zeros((240, 320, 4), np.uint8)
        rows = np.arange(240)[:, None]
        for cx, cy in ((80, left_y), (240, right_y)):
            cv2.circle(mask, (cx, cy), 45, 1, -1)
            half = slice(0, 160) if cx < 160 else slice(160, 320)
            pic[:, half, 1] = np.clip(128 + 2 * (rows - cy), 0, 255)
        pic[..., 0], pic[..., 3] = 60, mask * 255
        pics.append(pic)
    paths = [_save(tmp_path / "a.png", pics[0]), _save(tmp_path / "b.png", pics[1])]
    pipeline.morph_images(paths, tmp_path / "out", texture=True, frames=2, parts="all", points=768)
    middle = _frames(tmp_path / "out")[1]
    full = _eroded(middle[..., 3] == 255)
    ys = np.broadcast_to(np.arange(240)[:, None], full.shape)
    for half in (slice(0, 160), slice(160, 320)):
        part = np.zeros_like(full)
        part[:, half] = full[:, half]
        assert part.sum() > 1000
        centre = ys[part].mean()  # half way, both parts are at the same height
        want = np.clip(128 + 2 * (ys[part] - centre), 0, 255)
        assert np.abs(middle[part][:, 1].astype(float) - want).mean() < 6.0


def test_a_contact_sheet_is_textured(camel_horse, tmp_path):
    paths, pics = camel_horse
    pipeline.morph_images(paths, tmp_path / "m.gif", texture=True, frames=4, points=384, sheet=tmp_path / "s.png",
                          sheet_frames=2)
    sheet = np.asarray(Image.open(tmp_path / "s.png"))[..., :3]
    cell = cv2.resize(pics[0][..., :3], (sheet.shape[1] // 2, 240), interpolation=cv2.INTER_AREA)[:200]
    left = sheet[:200, : cell.shape[1]]
    colourful = np.abs(left.astype(int) - left.mean(axis=-1, keepdims=True)).max(axis=-1) > 30
    assert colourful.mean() > 0.05  # the pictures' colours, not a white silhouette


def test_texture_refuses_svgs_and_outlines_and_says_vector_outputs_stay_silhouettes(camel_horse, tmp_path):
    paths, _ = camel_horse
    svg = DATA / "svg" / "star.svg"
    with pytest.raises(pipeline.InputError, match=r"star\.svg: --texture warps the pictures' own pixels"):
        pipeline.morph_images([paths[0], svg], tmp_path / "m.gif", texture=True)
    with pytest.raises(pipeline.InputError, match="--outline"):
        pipeline.morph_images(paths, tmp_path / "m.gif", texture=True, outline=True)
    with pytest.raises(pipeline.InputError, match="texture must be True or False"):
        pipeline.morph_images(paths, tmp_path / "m.gif", texture="yes")
    summary = pipeline.morph_images(paths, tmp_path / "m.svg", texture=True, frames=3, points=384)
    assert any("stay silhouettes" in n for n in summary["notes"]) and (tmp_path / "m.svg").exists()
    assert not (tmp_path / "m.gif").exists()


def test_a_scaled_picture_is_the_input_moved_by_the_curves_to_pixels(camel_horse, tmp_path):
    """--size scales the view: the first frame is the source picture moved by the map the curves file records."""
    paths, pics = camel_horse
    pipeline.morph_images(paths, tmp_path / "out", texture=True, frames=2, points=384, size="300x240",
                          curves=tmp_path / "c.npz")
    first = _frames(tmp_path / "out")[0]
    with np.load(tmp_path / "c.npz") as c:
        to_pixels = c["to_pixels"]
    assert to_pixels[0, 0] < 0.6  # scaled down
    want = cv2.warpAffine(pics[0], to_pixels, (300, 240), flags=cv2.INTER_LINEAR)
    inside = _eroded((first[..., 3] > 250) & (want[..., 3] > 250))
    assert inside.sum() > 2000
    assert np.abs(first[inside][:, :3].astype(float) - want[inside][:, :3]).mean() <= 2.0


def test_a_thresholded_picture_is_said_once(tmp_path):
    import warnings

    from pipeline.images import NotBinaryWarning

    grey = np.zeros((120, 160), np.uint8)
    cv2.circle(grey, (80, 60), 40, 200, -1)
    grey[::7] //= 2  # more than two values: Otsu's threshold, with a warning
    Image.fromarray(grey).save(tmp_path / "grey.png")
    square = np.zeros((120, 160), np.uint8)
    square[30:90, 50:110] = 255
    Image.fromarray(square).save(tmp_path / "square.png")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        pipeline.morph_images([tmp_path / "grey.png", tmp_path / "square.png"], tmp_path / "m.gif", texture=True,
                              frames=2)
    assert sum(issubclass(w.category, NotBinaryWarning) for w in seen) == 1


def test_a_long_sequence_keeps_the_maps_of_two_transitions_at_most():
    from types import SimpleNamespace

    from pipeline.texture import Texture

    sq = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 20.0], [0.0, 20.0]])
    plan = SimpleNamespace(frames=lambda i, t: sq[None] + 5 * (i + np.asarray(t))[:, None, None],
                           level_views=lambda f: [f], level_rings=lambda: [None])
    tex = Texture(plan, [np.zeros((4, 4, 4), np.uint8)] * 6)
    for i in range(5):
        tex.maps(i, 0)
        assert len(tex._maps) <= 2 and (i, 0) in tex._maps
    assert tex.maps(4, 0) is tex.maps(4, 0)  # kept while in use
