import json
import sys

import numpy as np
import pytest
from PIL import Image
from shapes import DATA

from pipeline import InputError, load_contour, morph_images, signed_area
from pipeline.options import parse_anchors
from pipeline.plan import timeline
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


def test_timeline_hold_pingpong_ease():
    seg, t = timeline(3, 2)
    assert seg.tolist() == [0, 0, 1, 1, 1] and t.tolist() == [0.0, 0.5, 0.0, 0.5, 1.0]
    seg, t = timeline(2, 4, pingpong=True)
    assert t.tolist() == [0.0, 0.25, 0.5, 0.75, 1.0, 0.75, 0.5, 0.25]
    _, t = timeline(2, 4, ease="smooth")
    np.testing.assert_allclose(t, [0.0, 0.15625, 0.5, 0.84375, 1.0])
    with pytest.raises(InputError, match="ease"):
        timeline(2, 4, ease="bounce")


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


def test_parse_anchors():
    assert parse_anchors("1,2 3,4 5,6") == ((1.0, 2.0), (3.0, 4.0), (5.0, 6.0))
    for bad in ("1;2 3", "1,2,3 4,5", "1,2 3"):
        with pytest.raises(InputError, match="x,y"):
            parse_anchors(bad)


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


def test_every_frame_is_computed_once(tmp_path, monkeypatch):
    """Video, sheet, curves and two levels: the frames of the morph are computed once, all of them."""
    import pipeline.plan

    times = []
    real = pipeline.plan.Plan.frames

    def counting(self, transition, t):
        times.extend(np.atleast_1d(t).tolist())
        return real(self, transition, t)

    monkeypatch.setattr(pipeline.plan.Plan, "frames", counting)
    for method in ("mr", "intrinsic"):
        times.clear()
        summary = morph_images([BAT, BIRD, RAY], tmp_path / f"{method}.gif", method=method, frames=5, points=192,
                               levels=[6, 4], sheet=tmp_path / f"{method}.png", curves=tmp_path / f"{method}.npz")
        assert len(times) == summary["frames"] == 11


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


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="threads have their own niceness on Linux only")
def test_frames_are_drawn_in_a_thread_that_gives_way_to_the_encoder(tmp_path, monkeypatch):
    import os
    import threading

    import pipeline.stream

    seen = []
    draw = pipeline.stream.draw

    def recording(*args, **kwargs):
        for image in draw(*args, **kwargs):
            seen.append((threading.get_native_id(), os.getpriority(os.PRIO_PROCESS, threading.get_native_id())))
            yield image

    monkeypatch.setattr(pipeline.stream, "draw", recording)
    caller = os.getpriority(os.PRIO_PROCESS, threading.get_native_id())
    morph_images([BAT, BIRD], tmp_path / "a.gif", frames=4, points=96)
    assert len(seen) == 5 and {tid for tid, _ in seen} != {threading.get_native_id()}
    assert caller < 19 and pipeline.stream.DRAWING_NICE > 0
    assert {nice for _, nice in seen} == {min(19, caller + pipeline.stream.DRAWING_NICE)}  # lower than the caller
    assert os.getpriority(os.PRIO_PROCESS, threading.get_native_id()) == caller  # the caller keeps its own


@pytest.mark.parametrize("pair, restarts, slow", [(("bat-1", "bat-2"), 0, False), (("bat-1", "octopus-1"), 1, False),
                                                   (("bat-1", "octopus-1"), 1, True)], ids=["as-it-is", "re-timed", "late"])
def test_settling_beside_the_drawing_writes_what_settling_first_writes(tmp_path, monkeypatch, pair, restarts, slow):
    import time

    import pipeline.compose
    import pipeline.stream
    from pipeline import MRMorph

    if slow:  # the morph settles only after every frame is drawn: the last one must wait for it
        settle = MRMorph.settle
        monkeypatch.setattr(MRMorph, "settle", lambda self: (time.sleep(0.5), settle(self))[1])
    paths = [DATA / "mpeg7" / f"{name}.png" for name in pair]
    written, reset, resets = {}, pipeline.stream.FrameStore.reset, []
    monkeypatch.setattr(pipeline.stream.FrameStore, "reset", lambda self, plan: (resets.append(1), reset(self, plan))[1])
    for beside in (False, True):
        monkeypatch.setattr(pipeline.compose, "SETTLE_BESIDE", beside)
        resets.clear()
        out = tmp_path / f"beside-{beside}"
        out.mkdir()
        r = morph_images(paths, out / "frames", points=384, frames=12, curves=out / "c.npz", sheet=out / "s.png")
        written[beside] = ({p.name: p.read_bytes() for p in sorted((out / "frames").iterdir())}, (out / "s.png").read_bytes(),
                           np.load(out / "c.npz")["points"], r["notes"], r["paths"], r["shifts"])
        assert len(resets) == (restarts if beside else 0)
    (frames, sheet, points, notes, paths_taken, shifts), first = written[True], written[False]
    assert frames == first[0] and sheet == first[1] and notes == first[3] and paths_taken == first[4] and shifts == first[5]
    np.testing.assert_array_equal(points, first[2])
    assert any("re-timed" in n for n in notes) == bool(restarts)
