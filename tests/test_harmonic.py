"""Maps through the disk (pipeline.harmonic): one to one, where the composed mean value maps fold."""

import cv2
import numpy as np
import pytest
from PIL import Image
from shapes import DATA, archive_contour, jacobian, star, u_shape

import pipeline
from pipeline.contour import largest_contour
from pipeline.harmonic import DiskMaps, _Shape
from pipeline.images import read_mask
from pipeline.render import Canvas, rasterize
from pipeline.testing import checkerboard, drawn_cells, picture_pieces, torn_cells
from pipeline.texture import TIMES, TransitionMaps, choose_maps, frame_maps
from pipeline.triangulation import inside_points
from pipeline.warp import pyramid


def _turns(points, tri):
    p = points[tri]
    return (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])


@pytest.fixture(scope="module")
def spiral_circle():
    """The hand-drawn spiral and circle (512 x 512), 768 points, and their morph's frames at the key times."""
    masks = [read_mask(DATA / "drawn" / f"{name}.png") for name in ("spiral", "circle")]
    src = pipeline.resample(largest_contour(masks[0]), 768)
    tgt = pipeline.correspond(src, pipeline.resample(largest_contour(masks[1]), 768))
    return masks, src, tgt, pipeline.morph(src, tgt, TIMES)


def _grid_shape(polygon, step=8.0):
    lower = polygon.min(axis=0) - step
    gx, gy = np.meshgrid(np.arange(lower[0], polygon[:, 0].max() + step, step),
                         np.arange(lower[1], polygon[:, 1].max() + step, step))
    inside, _ = inside_points(gx.shape, lower, step, polygon, np.array([0, len(polygon)]), exact=True)
    n = len(polygon)
    area = np.sum(polygon[:, 0] * np.roll(polygon[:, 1], -1) - np.roll(polygon[:, 0], -1) * polygon[:, 1]) / 2
    angle = np.sign(area) * 2 * np.pi * np.arange(n) / n  # the ring's way round
    disk = np.c_[np.cos(angle), np.sin(angle)]
    return _Shape(polygon, np.c_[gx.ravel(), gy.ravel()][inside], disk, np.sign(area), step / 2), area


def test_the_triangulation_covers_the_inside_and_its_disk_image_turns_one_way(spiral_circle):
    """Every frame's triangulation tiles the ring's inside exactly (its area, none turned over), and its convex
    combination map onto the disk turns every triangle the same way: one to one (Floater 2003)."""
    _, _, _, keys = spiral_circle
    for frame in keys[[0, 8, 16]]:
        shape, area = _grid_shape(frame)
        plane, disk = _turns(shape.nodes, shape.tri), _turns(shape.uv, shape.tri)
        assert (plane * np.sign(area) > 0).all()
        assert plane.sum() / 2 == pytest.approx(area, rel=1e-9)
        assert (disk * np.sign(area) > 0).all()


@pytest.mark.parametrize("flip", [False, True])
def test_where_parts_nearly_touch_the_triangulation_keeps_the_ring(flip):
    """Arms 0.25 px apart with 4 px edges: the Delaunay loses ring edges across the gap unless they are halved; the
    kept triangles still tile the ring's inside exactly and turn one way in the disk, either way round."""
    ring = u_shape()[::-1] if flip else u_shape()
    area = np.sum(ring[:, 0] * np.roll(ring[:, 1], -1) - np.roll(ring[:, 0], -1) * ring[:, 1]) / 2
    sign = np.sign(area)
    angle = sign * 2 * np.pi * np.arange(len(ring)) / len(ring)
    lower = ring.min(axis=0) - 8.0
    gx, gy = np.meshgrid(np.arange(lower[0], ring[:, 0].max() + 8, 8.0), np.arange(lower[1], ring[:, 1].max() + 8, 8.0))
    inside, _ = inside_points(gx.shape, lower, 8.0, ring, np.array([0, len(ring)]), exact=True)
    shape = _Shape(ring, np.c_[gx.ravel(), gy.ravel()][inside], np.c_[np.cos(angle), np.sin(angle)], sign, 4.0)
    plane, disk = _turns(shape.nodes, shape.tri), _turns(shape.uv, shape.tri)
    assert plane.sum() / 2 == pytest.approx(area, rel=1e-9)
    assert (plane * sign > 0).all() and (disk * sign > 0).all()


def test_the_spiral_unrolls_without_the_folds_of_the_composed_maps(spiral_circle):
    """From the spiral to the circle, the composed mean value maps fold over more than 5% of a frame; the disk's
    maps fold in at most 0.5% of every frame (inside it eroded by 2 px, where that picture is seen)."""
    masks, src, tgt, keys = spiral_circle
    disk, composed = DiskMaps(keys[[0, -1]], TIMES[[0, -1]]), TransitionMaps(keys, TIMES)
    canvas = Canvas(512, 512)
    worst = {"disk": 0.0, "composed": 0.0}
    for t in (0.25, 0.5, 0.75):
        f = pipeline.morph(src, tgt, np.array([t]))[0]
        inside = cv2.erode((rasterize(f, canvas) > 127).astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
        for name, maps in (("disk", disk), ("composed", composed)):
            for m in frame_maps(maps, f, t, (0, 0, 512, 512), canvas.affine):
                worst[name] = max(worst[name], float((jacobian(m)[inside] <= 0).mean()))
    assert worst["composed"] > 0.05
    assert worst["disk"] <= 0.005
    f = pipeline.morph(src, tgt, np.array([0.5]))[0]  # the cross-dissolve keeps its weights but where a pixel folds
    s, g, a = frame_maps(disk, f, 0.5, (0, 0, 512, 512), canvas.affine, weights=True)
    cover = rasterize(f, canvas) > 127
    off = np.zeros(cover.shape, bool) if a is None else np.abs(a - 0.5) > 0.1
    assert off[cover].mean() < 0.03  # (from the coarse grid instead, 16%)
    box = (0, 0, 512, 512)  # only the folds at pixels drawn count: none with nothing drawn, and the weights move
    assert a is not None and frame_maps(disk, f, 0.5, box, canvas.affine, weights=True,  # only beside those
                                        drawn=np.zeros((512, 512), bool))[2] is None
    drawn = rasterize(f, canvas) > 0
    b = frame_maps(disk, f, 0.5, box, canvas.affine, weights=True, drawn=drawn)[2]
    folds = ((jacobian(s) <= 0) | (jacobian(g) <= 0)) & drawn
    near = cv2.dilate(folds.astype(np.uint8), np.ones((7, 7), np.uint8)) > 0
    assert b is not None and not (np.abs(b - 0.5) > 1e-4)[~near].any()


@pytest.fixture(scope="module")
def spring_frog():
    """Spring to frog at 1536 points through the disk, and a canvas that holds both."""
    src = archive_contour("spring-1", 1536)
    tgt = pipeline.correspond(src, archive_contour("frog-1", 1536))
    w, h = (np.ceil(np.maximum(src.max(axis=0), tgt.max(axis=0))) + 8).astype(int)
    return src, tgt, DiskMaps(np.stack([src, tgt]), np.array([0.0, 1.0])), Canvas(int(w), int(h))


def _spring_maps(spring_frog, t):
    src, tgt, maps, canvas = spring_frog
    f = pipeline.morph(src, tgt, np.array([t]))[0]
    inside = cv2.erode((rasterize(f, canvas) > 127).astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    return frame_maps(maps, f, t, (0, 0, canvas.width, canvas.height), canvas.affine), inside


def _frame_cells(src, tgt, maps, masks, t, pad=32):
    """Frame t of the morph drawn with a checkerboard for each picture (``masks``, their silhouettes), on a canvas
    ``pad`` px larger on each side than the pictures (the spring's frames reach beyond its picture, and a cell the
    canvas cut would count as torn): the cells torn as drawn (seen in pieces of 4 px of their own colour that pixels
    mostly their colour do not join, beyond the pictures' own; joined beyond the edge, pipeline.testing), and the
    pixels (inside eroded by 2 px) where a map folds with a weight above 0."""
    f = pipeline.morph(src, tgt, np.array([t]))[0]
    h, w = masks[0].shape
    cov = rasterize(f + pad, Canvas(w + 2 * pad, h + 2 * pad))
    to_pixels = np.array([[1.0, 0.0, pad], [0.0, 1.0, pad]])
    s, g, a = frame_maps(maps, f, t, (0, 0, w + 2 * pad, h + 2 * pad), to_pixels, weights=True, coverage=cov)
    a = np.full(cov.shape, 1 - t, np.float32) if a is None else a
    boards = [(pyramid(picture), colours) for picture, colours in (checkerboard((h, w), seed=k) for k in (1, 2))]
    d = drawn_cells(s, g, a, cov, boards)
    seen = ((jacobian(s) <= 0) & (a > 0)) | ((jacobian(g) <= 0) & (a < 1))
    return torn_cells(d.pieces(), picture_pieces(*masks)), int(seen[d.inside].sum())


@pytest.mark.parametrize("t", [0.3, 0.35, 0.5])
def test_the_spirals_cells_are_whole_as_drawn_and_no_folded_map_is_seen(spiral_circle, t):
    """The spiral to the circle through the disk: every cell seen is one piece as drawn (read at one point a pixel, one
    cell of each of these frames was in two: the pixels where the map squeezes a picture show the mean of what they
    span, pipeline.warp.sample), and at every pixel inside, eroded by 2 px, a map whose Jacobian is not positive
    has no weight."""
    masks, src, tgt, keys = spiral_circle
    torn, seen = _frame_cells(src, tgt, DiskMaps(keys[[0, -1]], TIMES[[0, -1]]), masks, t)
    assert torn == [] and seen == 0


@pytest.mark.parametrize("t", [0.05, 0.4, 0.45, 0.5])
def test_the_springs_cells_are_whole_as_drawn_and_no_folded_map_is_seen(spring_frog, t):
    """Spring to frog, likewise (read at one point a pixel, one cell tore at t = 0.4 to 0.5; at t = 0.05 both maps
    folded in the outline's rim, mixed there with the reflections beyond it, pipeline.harmonic.smoothed)."""
    src, tgt, maps, canvas = spring_frog
    masks = [rasterize(p, canvas) > 127 for p in (src, tgt)]
    torn, seen = _frame_cells(src, tgt, maps, masks, t)
    assert torn == [] and seen == 0


def test_the_thin_coils_of_a_spring_are_mapped_pixel_by_pixel(spring_frog):
    """Spring to frog at t = 0.05, the frame nearly the spring: a cell of the output grid spans coils far apart on the
    disk, so there each pixel takes the frame's triangulation itself (pipeline.harmonic.sharpened), and the two maps
    fold together (where neither picture can stand in for the other) in at most 0.05% of the frame, eroded by 2 px
    (upsampled from the grid alone: 0.45%)."""
    (s, g), inside = _spring_maps(spring_frog, 0.05)
    both = (jacobian(s) <= 0) & (jacobian(g) <= 0)
    assert both[inside].mean() <= 0.0005


def test_a_picture_squeezed_into_slivers_is_read_through_a_smoothed_map(spring_frog):
    """Spring to frog at t = 0.95, the frame nearly the frog: the spring's picture is crowded into slivers finer than a
    pixel, and its map read pixel by pixel folds in 0.48% of the frame; smoothed (pipeline.harmonic.SMOOTH), in at
    most 0.2% (0.10)."""
    (s, _), inside = _spring_maps(spring_frog, 0.95)
    assert (jacobian(s)[inside] <= 0).mean() <= 0.002


@pytest.mark.parametrize("shape", [(1, 1), (2, 3), (40, 50)])
def test_the_smoothing_keeps_an_affine_map_to_the_edge_of_its_box(shape):
    """An affine map (a turn, a shear and a shift) comes out of the smoothing as it went in, at every pixel up to the
    box's edge, where the silhouette touches it, and in boxes smaller than the Gaussian."""
    from pipeline.harmonic import smoothed

    ys, xs = np.mgrid[0 : shape[0], 0 : shape[1]].astype(np.float32)
    affine = np.dstack([2 * xs + 0.5 * ys + 3, -xs + 1.5 * ys - 7]).astype(np.float32)
    np.testing.assert_allclose(smoothed(affine), affine, atol=1e-3)


def test_near_the_outline_the_smoothing_takes_the_pixels_drawn_only():
    """An affine map drawn in a disc and anything beyond it (the reflections through the outline, noise here): smoothed
    with the disc's coverage, the pixels drawn keep the affine map (within 0.01 px; the mean over the pixels drawn
    is corrected by the map's slope for its centre's shift), where the plain smoothing takes in what lies beyond."""
    from pipeline.harmonic import outline_fit, smoothed

    ys, xs = np.mgrid[0:80, 0:90].astype(np.float32)
    affine = np.dstack([2 * xs + 0.5 * ys + 3, -xs + 1.5 * ys - 7]).astype(np.float32)
    coverage = np.zeros((80, 90), np.uint8)
    cv2.circle(coverage, (45, 40), 30, 255, -1, lineType=cv2.LINE_AA)
    beyond = affine + np.random.default_rng(5).normal(0, 20, affine.shape).astype(np.float32)
    noisy = np.where((coverage > 0)[..., None], affine, beyond)
    drawn = coverage > 0
    error = np.abs(smoothed(noisy, fit=outline_fit(coverage)) - affine).max(axis=-1)[drawn]
    assert error.max() <= 0.01
    assert np.abs(smoothed(noisy) - affine).max(axis=-1)[drawn].max() > 1.0


@pytest.mark.parametrize("n", [768, 30, -768])  # 30: a coarse level's long edges; -768: the ring clockwise
def test_a_turned_copy_maps_by_the_turn(n):
    """Between a star and its copy turned by 60 degrees, the frame turned by 30 comes from the source turned back
    by 30 and from the target turned on by 30: the map follows the curves' similarity inside (0.5 px on average,
    2 at most)."""
    src = star(abs(n), arms=5, depth=0.35, scale=120.0) + [250.0, 250.0]
    src = src[::-1].copy() if n < 0 else src

    def turned(p, degrees):
        a = np.radians(degrees)
        z = (p[:, 0] - 250) + 1j * (p[:, 1] - 250)
        z = z * np.exp(1j * a)
        return np.c_[z.real + 250, z.imag + 250]

    maps = DiskMaps(np.stack([src, turned(src, 60)]), np.array([0.0, 1.0]))
    frame = turned(src, 30)
    canvas = Canvas(500, 500)
    inside = cv2.erode((rasterize(frame, canvas) > 127).astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    ys, xs = np.nonzero(inside)
    points = np.c_[xs, ys].astype(np.float64)
    drawn = [m[inside] for m in frame_maps(maps, frame, 0.5, (0, 0, 500, 500), canvas.affine)]  # as frames are drawn
    for to_source, to_target in (maps.at(frame, points), drawn):
        err_source = np.hypot(*(to_source - turned(points, -30)).T)
        err_target = np.hypot(*(to_target - turned(points, 30)).T)
        assert err_source.mean() < 0.5 and err_target.mean() < 0.5
        assert err_source.max() < 2.0 and err_target.max() < 2.0


def test_beyond_the_outline_the_maps_are_reflected_through_it():
    """Beside the outline outside, a frame's map goes beyond the disk (not onto its rim, which would squeeze the
    pixels there), and a table beyond the disk mirrors the table inside through the ring: the points at radii
    1 + r and 1 - r, at one angle, average to the ring's point there."""
    src = star(768, arms=5, depth=0.35, scale=120.0) + [250.0, 250.0]
    maps = DiskMaps(np.stack([src, src]), np.array([0.0, 1.0]))
    step = 8.0
    lower = src.min(axis=0) - 3 * step
    gx, gy = np.meshgrid(np.arange(lower[0], src[:, 0].max() + 3 * step, step),
                         np.arange(lower[1], src[:, 1].max() + 3 * step, step))
    inside, band = inside_points(gx.shape, lower, step, src, np.array([0, len(src)]), exact=True)
    uv = maps.frame_disk(src, np.c_[gx.ravel(), gy.ravel()], inside, band, step)[0]
    assert band.sum() > 100 and (np.hypot(*uv[band].T) > 1).all() and (np.hypot(*uv[inside].T) < 1).all()
    k = np.arange(0, len(src), 7) + 0.5  # halfway along every 7th edge
    angle = maps.sign * 2 * np.pi * k / len(src)
    rim = np.c_[np.cos(angle), np.sin(angle)]
    ring = (src[np.floor(k).astype(int)] + src[(np.floor(k).astype(int) + 1) % len(src)]) / 2
    for r in (0.01, 0.02):
        out, back = (maps.lookup((rim * (1 + s * r)).astype(np.float32))[:, :2] for s in (1, -1))
        assert np.hypot(*((out + back) / 2 - ring).T).max() < 0.1


class _Counted(DiskMaps):
    """DiskMaps that counts how many are made (a stand-in for pipeline.texture's own, so a test sees the choice)."""

    made = 0

    def __init__(self, *args, **kwargs):
        type(self).made += 1
        super().__init__(*args, **kwargs)


def test_the_disk_is_chosen_where_the_composed_maps_fold(spiral_circle, monkeypatch):
    import pipeline.texture

    _, _, _, keys = spiral_circle
    monkeypatch.setattr(pipeline.texture, "DiskMaps", lambda keys, times, rings: ("disk", len(keys), rings.tolist()))
    assert choose_maps(keys) == ("disk", 2, [0, len(keys[0])])  # the ends only, one ring
    monkeypatch.undo()
    src = star(768, arms=5, depth=0.3, scale=100.0) + [160.0, 160.0]
    t = np.linspace(0, 2 * np.pi, 768, endpoint=False)
    circle = np.c_[160 + 90 * np.cos(t), 160 + 90 * np.sin(t)]
    tgt = pipeline.correspond(src, circle)
    assert isinstance(choose_maps(pipeline.morph(src, tgt, TIMES)), TransitionMaps)
    with pytest.raises(ValueError, match="one ring"):
        DiskMaps(np.zeros((2, 8, 2)), np.array([0.0, 1.0]), np.array([0, 4, 8]))


def test_a_textured_spiral_keeps_its_silhouette_and_its_ends(spiral_circle, tmp_path, monkeypatch):
    """The command through the disk: the ends are the pictures, every frame the untextured silhouette, painted."""
    masks, _, _, _ = spiral_circle
    rng = np.random.default_rng(3)
    paths = []
    for k, mask in enumerate(masks):
        ys, xs = np.mgrid[0:512, 0:512]
        colours = rng.integers(30, 226, size=(512 // 14 + 1, 512 // 14 + 1, 3))
        pic = np.zeros((512, 512, 4), np.uint8)
        pic[..., :3] = colours[ys // 14, xs // 14]
        pic[..., 3] = mask * 255
        paths.append(tmp_path / f"{k}.png")
        Image.fromarray(pic, "RGBA").save(paths[-1])
    import pipeline.texture

    monkeypatch.setattr(pipeline.texture, "DiskMaps", _Counted)
    pipeline.morph_images(paths, tmp_path / "tex", texture=True, frames=4, points=768)
    assert _Counted.made == 1  # the command's transition went through the disk
    pipeline.morph_images(paths, tmp_path / "plain", frames=4, points=768)
    tex = [np.asarray(Image.open(p)) for p in sorted((tmp_path / "tex").glob("frame_*.png"))]
    plain = [np.asarray(Image.open(p)) for p in sorted((tmp_path / "plain").glob("frame_*.png"))]
    assert len(tex) == len(plain) == 5
    for a, b in zip(tex, plain):
        assert np.array_equal(a[..., 3], b[..., 0])
        assert not (a[a[..., 3] == 255][:, :3] == 0).all(axis=1).any()
    middle = tex[2][tex[2][..., 3] == 255][:, :3]  # the pictures' cells, warped: many colours, not one
    assert len(np.unique(middle, axis=0)) > 200
    for frame, path in ((tex[0], paths[0]), (tex[-1], paths[1])):
        pic = np.asarray(Image.open(path))
        inside = cv2.erode((pic[..., 3] > 0).astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
        assert np.abs(frame[inside][:, :3].astype(float) - pic[inside][:, :3]).mean() <= 2.0


def test_only_the_triangles_that_reach_the_cells_wanted_are_filled(spiral_circle):
    """The pixels' triangles filled for some grid cells only are those of all the triangles, in those cells, while
    far fewer triangles are filled."""
    import pipeline.harmonic as harmonic

    _, src, _, _ = spiral_circle
    shape, _ = _grid_shape(src)
    to_pixels = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    box, grid, first = (0, 0, 512, 512), 8, np.array([-4.5, -4.5])
    cy, cx = np.mgrid[0:66, 0:66]
    wanted = (np.hypot(cx - 33, cy - 33) < 12) | (cx % 17 == 0)  # a disc of cells and some columns
    filled = []

    def counted(size, corners, tri, labels):
        filled.append(len(tri))
        return fill(size, corners, tri, labels)

    fill, harmonic._filled = harmonic._filled, counted
    try:
        every, some = shape.pixels(box, to_pixels), shape.pixels(box, to_pixels, (wanted, first, grid))
    finally:
        harmonic._filled = fill
    x, y = np.meshgrid(np.arange(512), np.arange(512))
    row, col = (np.clip(np.floor((v - f) / grid).astype(int), 0, 65) for v, f in ((y, first[1]), (x, first[0])))
    mine = wanted[row, col]
    assert (every[mine] >= 0).sum() > 10_000
    assert np.array_equal(every[mine], some[mine])
    assert filled[1] < 0.6 * filled[0]
