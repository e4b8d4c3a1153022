"""The MR morph (pipeline.mr): continuity, levels, invariance, the coarse-vertex search, the robust path."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from shapes import DATA_PAIRS, archive_contour, data_contour, polygons, spiral, star

from pipeline import METHODS, MRMorph, extent, morph, signed_area
from pipeline.crossings import self_intersecting
from pipeline.flow import convexity_defect
from pipeline.metrics import report
from pipeline.multires import Details, synthesize_step
from pipeline.testing import assert_contours_equal

T101 = np.linspace(0, 1, 101)


def size(a, b):
    return float(extent(np.concatenate([a, b])))


def test_mr_is_continuous_bounded_and_consistent_across_levels(data_pair):
    src, tgt = data_pair
    m = MRMorph(src, tgt)
    f = m.frames(T101)
    s = size(src, tgt)
    assert np.all(np.isfinite(f))
    assert np.hypot(*np.diff(f, axis=0).transpose(2, 0, 1)).max() <= 0.05 * s
    assert extent(f).max() <= 1.5 * s
    for level in (0, 3, 6):
        step = 2 ** (m.levels - level)
        coarse = m.frames(T101[::10], level=level)
        np.testing.assert_allclose(coarse, f[::10, ::step], atol=1e-9 * s)


def test_mr_has_the_fewest_self_intersecting_frames_on_the_data():
    """The paper's claim, on every pair of data/ (41 frames): fewer self-intersecting frames than every
    baseline; and the robust morph none at all but the ends where an input crosses itself (Norway's
    fjords at 768 points)."""
    t = np.linspace(0, 1, 41)
    totals = dict.fromkeys(METHODS, 0)
    for a, b in DATA_PAIRS:
        src, tgt = data_contour(a), data_contour(b)
        forced = int(self_intersecting(np.stack([src, tgt])).sum())
        assert forced == 0 or "norway" in a + b
        for method in METHODS:
            frames = morph(src, tgt, t, method=method)
            totals[method] += report(frames, src, tgt, t=t, closed=method != "intrinsic")["self_intersecting_frames"]
        totals["mr"] -= forced
    assert all(totals["mr-plain"] < totals[m] for m in METHODS if not m.startswith("mr")), totals
    assert totals["mr"] == 0, totals


@settings(max_examples=40, deadline=None)
@given(polygons(max_level=6, min_level=2), polygons(max_level=6, min_level=2))
def test_mr_on_random_polygons_with_collinear_runs(a, b):
    n = min(len(a), len(b))
    a, b = a[:: len(a) // n], b[:: len(b) // n]
    m = MRMorph(a, b)
    t = np.linspace(0, 1, 21)
    f = m.frames(t)
    assert np.all(np.isfinite(f))
    s = size(a, b)
    assert_contours_equal(f[0], a, rtol=1e-9)
    assert_contours_equal(f[-1], b, rtol=1e-9)
    # all frames together equal frames one at a time (no hidden state across the frame axis)
    np.testing.assert_allclose(m.frames(t[7]), f[7], atol=1e-12 * s)
    # a coarser level is the finest frame subsampled
    step = 2 ** (m.levels - 1)
    np.testing.assert_allclose(m.frames(t, level=1), f[:, ::step], atol=1e-9 * s)


def test_rotating_both_shapes_rotates_every_frame():
    src, tgt = data_contour("mpeg7/camel-1"), data_contour("mpeg7/camel-2")
    c, s = np.cos(1.1), np.sin(1.1)
    r = np.array([[c, -s], [s, c]])
    f = morph(src, tgt, T101[::5])
    m = MRMorph(src @ r.T, tgt @ r.T, shift=MRMorph(src, tgt).shift)
    np.testing.assert_allclose(m.frames(T101[::5]), f @ r.T, atol=1e-9 * size(src, tgt))


def test_translating_and_scaling_both_shapes_does_the_same_to_the_frames():
    src, tgt = data_contour("mpeg7/frog-1"), data_contour("mpeg7/frog-2")
    f = morph(src, tgt, T101[::10])
    g = morph(3 * src + [100.0, -50.0], 3 * tgt + [100.0, -50.0], T101[::10])
    np.testing.assert_allclose(g, 3 * f + [100.0, -50.0], atol=1e-9 * 3 * size(src, tgt))


def test_spiral_gets_other_coarse_vertices_and_no_reflection():
    src = spiral(96)
    tgt = star(96, depth=0.2)
    assert signed_area(src[::32]) < 0  # the default coarse triangle is clockwise
    m = MRMorph(src, tgt)
    assert m.shift != 0
    coarse = m.coarse_path(T101)
    assert np.all(signed_area(coarse) > 0)  # no mirrored coarse triangle on the way
    f = m.frames(np.array([0.0, 1.0]))
    assert_contours_equal(f[0], src, rtol=1e-9)  # vertex k is still vertex k
    assert_contours_equal(f[1], tgt, rtol=1e-9)


def test_forced_shift_keeps_the_vertex_order():
    src, tgt = data_contour("mpeg7/bird-1", 192), data_contour("mpeg7/bird-2", 192)
    for shift in (0, 5, 33):
        m = MRMorph(src, tgt, shift=shift)
        assert m.shift == shift
        f = m.frames(np.array([0.0, 0.5, 1.0]))
        np.testing.assert_allclose(f[0], src, atol=1e-9 * 300)
        np.testing.assert_allclose(f[2], tgt, atol=1e-9 * 300)
        for level in range(m.levels + 1):  # whatever the shift, a level is the finest frame subsampled
            step = 2 ** (m.levels - level)
            np.testing.assert_allclose(m.frames(np.array([0.0, 0.5, 1.0]), level=level), f[:, ::step], atol=1e-9 * 300)


def _chunky(radii):
    """12-gon with vertex k at angle 2 pi k / 12 and radius radii[k % len(radii)]."""
    k = np.arange(12)
    r = np.asarray(radii)[k % len(radii)]
    a = 2 * np.pi * k / 12
    return np.c_[r * np.cos(a), r * np.sin(a)]


def test_stable_details_follow_formula_5_exactly():
    """Every detail on the same side in both shapes: frames equal the paper's synthesis from
    linearly interpolated (alpha, beta) over the as-rigid-as-possible coarse triangle."""
    src, tgt = _chunky([1.0, 1.6, 1.2, 1.5]), _chunky([1.0, 1.3, 0.9, 1.9]) * [1.4, 0.8]
    m = MRMorph(src, tgt, shift=0)
    assert all(r["formula5"] == sum(r.values()) for r in m.rules)
    t = np.linspace(0, 1, 7)
    p = m.coarse_path(t)
    for ds, dt in zip(m.source_mr.details, m.target_mr.details):
        tt = t[:, None]
        lerp = Details((1 - tt) * ds.alpha + tt * dt.alpha, (1 - tt) * ds.beta + tt * dt.beta,
                       np.zeros_like(tt * ds.alpha, dtype=bool), 0 * tt * ds.u, 0 * tt * ds.v)
        p = synthesize_step(p, lerp)
    np.testing.assert_allclose(m.frames(t), p, atol=1e-12)


def test_detail_that_flips_side_does_not_blow_up():
    """Vertex 1 bulges out of segment 0-2 in the source and into it in the target: formula (5)
    alone passes alpha_t + beta_t = 0 with beta_t != 0 (an infinite length)."""
    src = _chunky([1.0, 1.3])
    tgt = src.copy()
    tgt[1] = 0.5 * tgt[1] + 0.2 * (src[2] - src[0])  # now inside the segment 0-2, off its middle
    m = MRMorph(src, tgt, shift=0)
    d_s, d_t = m.source_mr.details[-1], m.target_mr.details[-1]
    assert d_s.alpha[0] * d_t.alpha[0] < 0  # the detail flips side
    sum_s, sum_t = d_s.alpha[0] + d_s.beta[0], d_t.alpha[0] + d_t.beta[0]
    t_star = sum_s / (sum_s - sum_t)  # plain formula (5): alpha_t + beta_t = 0 here ...
    beta_star = (1 - t_star) * d_s.beta[0] + t_star * d_t.beta[0]
    assert 0 < t_star < 1 and abs(np.sin(beta_star)) > 0.01  # ... with sin(beta_t) != 0: infinite length
    f = m.frames(np.linspace(0, 1, 201))
    assert np.all(np.isfinite(f))
    s = size(src, tgt)
    assert extent(f).max() <= 1.01 * s
    assert np.hypot(*np.diff(f, axis=0).transpose(2, 0, 1)).max() < 0.02 * s
    path = f[:, 1]  # ... while the vertex moves straight in, between its end positions
    assert np.all(np.linalg.norm(path - src[1], axis=1) <= np.linalg.norm(src[1] - tgt[1]) + 1e-9)


@pytest.mark.parametrize("pair", [("device9-9", "sea_snake-17"), ("sea_snake-17", "device9-4")])
def test_spirals_without_a_common_positive_coarse_triangle_still_morph(pair):
    """No shift makes (s, s + 256, s + 512) counterclockwise in both shapes: a finer level moves
    rigidly, or as a last resort the coarse triangle moves linearly; never an error, never a reflection."""
    from pipeline.arap import triangle_quality as _quality

    src, tgt = (archive_contour(p) for p in pair)
    idx = (np.arange(256)[:, None] + 256 * np.arange(3)) % 768
    tri = np.array([[0, 1, 2]])
    assert not np.any((_quality(src[idx], tri) > 1e-3) & (_quality(tgt[idx], tri) > 1e-3))
    m = MRMorph(src, tgt)
    assert m.rigid_level > 0 or m.linear_coarse
    f = m.frames(T101)
    s = size(src, tgt)
    assert_contours_equal(f[0], src, rtol=1e-9)
    assert_contours_equal(f[-1], tgt, rtol=1e-9)
    assert np.hypot(*np.diff(f, axis=0).transpose(2, 0, 1)).max() <= 0.05 * s
    assert extent(f).max() <= 1.5 * s
    np.testing.assert_allclose(m.frames(T101[::10], level=0), f[::10, ::256], atol=1e-9 * s)


def test_long_runs_of_frames_in_blocks_equal_frames_one_at_a_time():
    """Runs longer than a block are synthesised block by block (FRAME_BLOCK vertex-frames): every
    frame must still be the frame of its own time, in order, whatever the order of the times."""
    from pipeline.mr.hierarchy import FRAME_BLOCK

    src, tgt = data_contour("mpeg7/bird-1", 3072), data_contour("mpeg7/bird-2", 3072)
    m = MRMorph(src, tgt)
    t = np.random.default_rng(1).permutation(np.linspace(0, 1, 401))
    assert len(t) * len(src) > 3 * FRAME_BLOCK  # at least three blocks
    f = m.frames(t)
    for k in (0, 1, 150, 151, 260, 400):  # across block boundaries
        np.testing.assert_allclose(f[k], m.frames(t[k]), atol=1e-9 * size(src, tgt))


def test_a_zero_length_coarse_segment_moves_its_vertex_all_the_way():
    """A spike out and straight back makes two even vertices coincide: the removed vertex between
    them has no segment to be measured against, and its offset is interpolated instead."""
    from shapes import SPECIAL

    src = SPECIAL  # vertices 6 and 8 are the same point (4, 2); vertex 7 is the spike's tip
    t = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    tgt = np.c_[2.5 + 2.5 * np.cos(t), 1.5 + 1.5 * np.sin(t)]
    m = MRMorph(src, tgt, shift=0)
    assert sum(r["offset"] for r in m.rules) >= 1  # the rule under test is used
    f = m.frames(np.linspace(0, 1, 11))
    assert_contours_equal(f[-1], tgt, atol=1e-9)  # the spike's tip arrives too
    path = f[:, 7]
    steps = np.hypot(*np.diff(path, axis=0).T)
    assert steps.max() < 3 * steps.mean() + 1e-9  # it moves on the way, not at the end


# ---- the robust path: where the MR morph crosses itself ------------------------------------------
def _drawn(name):
    from pipeline.shapes import prepare_shapes

    return prepare_shapes([f"{DRAWN}/{name[0]}.png", f"{DRAWN}/{name[1]}.png"])[0]


DRAWN = Path(__file__).resolve().parent.parent / "data" / "drawn"


def _simple_whole_path(m, src, tgt, *, jump=0.025):
    f = m.frames(T101)
    s = size(src, tgt)
    assert not self_intersecting(f).any()
    assert_contours_equal(f[0], src, rtol=1e-12)
    assert_contours_equal(f[-1], tgt, rtol=1e-12)
    assert np.hypot(*np.diff(f, axis=0).transpose(2, 0, 1)).max() <= jump * s
    assert extent(f).max() <= 1.3 * s
    for level in (0, 2, m.levels - 1):  # every level is the finest frame subsampled
        np.testing.assert_array_equal(m.frames(T101[::25], level=level), f[::25, :: 2 ** (m.levels - level)])
    return f


@pytest.mark.parametrize("pair", [("spiral", "circle"), ("circle", "spiral"), ("square", "spiral")])
def test_a_hand_drawn_spiral_morphs_without_crossing_itself(pair):
    """data/drawn at the command line's resolution (6144 points): the plain MR morph crosses in most
    frames; the robust one takes the flow path, and every one of 101 frames is simple."""
    src, tgt = (s.points for s in _drawn(pair))
    plain = MRMorph(src, tgt, robust=False)
    assert self_intersecting(plain.frames(T101)).sum() > 20
    m = MRMorph(src, tgt)
    assert m.path == "flow" and min(m.flow_defect) > 0
    _simple_whole_path(m, src, tgt)


@pytest.mark.parametrize("spring", ["spring-1", "spring-8", "spring-10"])
def test_a_spring_morphs_into_a_frog_without_crossing_itself(spring):
    src, tgt = archive_contour(spring), data_contour("mpeg7/frog-1")
    assert self_intersecting(MRMorph(src, tgt, robust=False).frames(T101)).sum() > 20
    m = MRMorph(src, tgt)
    assert m.path == "flow"
    _simple_whole_path(m, src, tgt, jump=0.02)
    back = MRMorph(tgt, src)  # and the other way
    _simple_whole_path(back, tgt, src, jump=0.02)


def test_the_flow_path_goes_through_the_flowed_shapes():
    """source -> flowed source -> (MR) -> flowed target -> target, in that order, continuously."""
    src, tgt = archive_contour("spring-8"), data_contour("mpeg7/frog-1")
    m = MRMorph(src, tgt)
    fl = m.flow_morph
    assert 0 < fl.t1 < fl.t2 < 1
    np.testing.assert_allclose(m.frames(fl.t1), fl.fs.end, atol=1e-9)
    np.testing.assert_allclose(m.frames(fl.t2), fl.ft.end, atol=1e-9)
    assert convexity_defect(fl.fs.end) <= m.flow_defect[0] < convexity_defect(src)
    assert convexity_defect(fl.ft.end) <= m.flow_defect[1] < convexity_defect(tgt)
    eps = 1e-9
    for t in (fl.t1, fl.t2):  # continuous where the parts meet
        np.testing.assert_allclose(m.frames(t - eps), m.frames(t + eps), atol=1e-5 * size(src, tgt))


def test_where_the_mr_morph_is_clean_its_frames_are_kept():
    """On the data pairs the robust morph is the plain one, frame for frame, unless it was re-timed
    (then it shows the very same frames at other times) or the plain one is not clean (then it
    takes the flow path)."""
    kept = 0
    for a, b in DATA_PAIRS:
        src, tgt = data_contour(a), data_contour(b)
        m, plain = MRMorph(src, tgt), MRMorph(src, tgt, robust=False)
        if m.path == "flow":
            assert self_intersecting(plain.frames(T101)[1:-1]).any(), (a, b)
            continue
        assert m.shift == plain.shift
        if m.pacing is None:
            np.testing.assert_array_equal(m.frames(T101), plain.frames(T101))
            kept += 1
        else:
            np.testing.assert_allclose(m.frames(T101), plain.frames(np.interp(T101, *m.pacing)), atol=1e-12)
    assert kept >= len(DATA_PAIRS) - 6


def test_a_crossing_between_the_preview_frames_is_found():
    """device6-1 to horse-11: the first hierarchy whose 19 preview frames are simple crosses in two of
    101 frames; the robust morph previews 39 frames and takes a later one that does not."""
    src, tgt = archive_contour("device6-1"), archive_contour("horse-11")
    plain, m = MRMorph(src, tgt, robust=False), MRMorph(src, tgt)
    assert plain.preview_crossings == 0 and self_intersecting(plain.frames(T101)).sum() > 0
    assert m.path == "mr" and m.shift != plain.shift and m.tried > plain.tried
    assert not self_intersecting(m.frames(T101)).any()


def test_an_uneven_mr_morph_is_re_timed_to_an_even_pace():
    """bottle-20 to lizzard-14: the coarse triangle speeds up at the end, and one vertex jumps 2.7% of
    the size between the last two of 101 frames; re-timed, no vertex jumps more than 2%."""
    src, tgt = archive_contour("bottle-20"), archive_contour("lizzard-14")
    plain, m = MRMorph(src, tgt, robust=False), MRMorph(src, tgt)
    s = size(src, tgt)

    def jump(f):
        return np.hypot(*np.diff(f, axis=0).transpose(2, 0, 1)).max() / s

    assert m.path == "mr" and m.pacing is not None
    assert jump(plain.frames(T101)) > 0.025
    f = m.frames(T101)
    assert jump(f) <= 0.02
    assert_contours_equal(f[0], src, rtol=1e-12)
    assert_contours_equal(f[-1], tgt, rtol=1e-12)


def test_mr_plain_is_the_multiresolution_morph_alone():
    src, tgt = archive_contour("spring-8"), data_contour("mpeg7/frog-1")
    np.testing.assert_array_equal(morph(src, tgt, T101, method="mr-plain"), MRMorph(src, tgt, robust=False).frames(T101))
    assert MRMorph(src, tgt, robust=False).path == "mr"


def test_a_flow_path_that_grows_beyond_the_wild_extent_is_not_taken(monkeypatch):
    """spring-16 -> spring-17: the first clean flow path grows to 1.31 times the inputs' extent; the
    robust morph takes the next rung instead, which stays within 1.3 and is simple."""
    import pipeline.mr.robust as robust

    src, tgt = archive_contour("spring-16"), archive_contour("spring-17")
    size = extent(np.concatenate([src, tgt]))
    m = MRMorph(src, tgt)
    f = m.frames(T101)
    assert m.path == "flow" and extent(f).max() <= robust.WILD_GROW * size
    assert not self_intersecting(f[1:-1]).any()
    monkeypatch.setattr(robust, "WILD_GROW", 10.0)  # no extent check: the wide path is taken
    wide = MRMorph(src, tgt).frames(T101)
    assert extent(wide).max() > 1.3 * size


# one pair for each way a morph made with settle=False settles (found among the data's pairs at 384 points)
SETTLING = {
    "as it is": ("mpeg7/bat-1", "mpeg7/bat-2"),
    "re-timed": ("mpeg7/bat-1", "mpeg7/octopus-1"),
    "searched again": ("mpeg7/beetle-1", "mpeg7/butterfly-1"),
    "at once": ("mpeg7/bat-1", "drawn/spiral"),  # no choice previews clean on the quick frames
}


def test_a_settling_that_searches_again_goes_on_where_the_search_stopped(monkeypatch):
    """The choices looked at before the search stopped, and the one it stopped at (just checked at full
    resolution), are not previewed again: fewer previews than the search made at once."""
    from pipeline.mr import search

    a, b = (data_contour(name, 384) for name in SETTLING["searched again"])
    later = MRMorph(a, b, settle=False)
    previews = []
    real = search.Previewer.frames
    monkeypatch.setattr(search.Previewer, "frames", lambda self, *args: (previews.append(args[0]), real(self, *args))[1])
    final = later.settle()
    resumed, previews[:] = list(previews), []
    now = MRMorph(a, b)
    assert final.shift == now.shift != later.shift
    assert len(resumed) < len(previews) and later._built.hierarchy.choice not in resumed


@pytest.mark.parametrize("way", SETTLING)
def test_a_morph_settled_later_is_the_morph_settled_at_once(way):
    a, b = (data_contour(name, 384) for name in SETTLING[way])
    now = MRMorph(a, b)
    later = MRMorph(a, b, settle=False)
    t = np.linspace(0, 1, 23)
    drawn = later.frames(t)  # frames may be drawn from it while it settles
    assert later.settled == (way == "at once")
    final = later.settle()
    kind = {"as it is": final.same_frames(later) and not final.paced,
            "re-timed": not final.same_frames(later) and final.source_mr is later.source_mr,
            "searched again": final.source_mr is not later.source_mr, "at once": final is later}
    assert kind[way] and final.settled and final.settle() is final
    for name in ("shift", "rigid_level", "linear_coarse", "path", "flow_defect", "paced", "preview_crossings", "tried"):
        assert getattr(final, name) == getattr(now, name), name
    np.testing.assert_array_equal(final.frames(t), now.frames(t))
    np.testing.assert_array_equal(later.frames(t), drawn)  # settling never changes the morph it settles
    assert final.paced or way != "re-timed"
