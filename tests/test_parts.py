"""The morph of shapes of several rings: every frame valid, the ends exact, births and deaths smooth."""

import numpy as np
import pytest
import shapely
from shapes import DATA

import pipeline.partsfix as partsfix
import pipeline.ringmatch as ringmatch
from pipeline.coverage import fill_coverage
from pipeline.images import read_mask
from pipeline.parts import PartsMorph
from pipeline.rings import trace_rings

GLYPHS = DATA / "parts" / "glyphs"
T = np.linspace(0, 1, 101)


def _polygons(frame, offsets, parent):
    """The frame as shapely polygons, built here from the rings (zero-area rings left out)."""
    rings = [frame[a:b] for a, b in zip(offsets[:-1], offsets[1:])]
    alive = [shapely.Polygon(r).area > 0 for r in rings]
    return shapely.MultiPolygon([
        shapely.Polygon(rings[p], [rings[h] for h in np.flatnonzero(parent == p) if alive[h]])
        for p in np.flatnonzero(parent < 0) if alive[p]])


def _morph(a, b, **options):
    ma, mb = read_mask(GLYPHS / f"{a}.png"), read_mask(GLYPHS / f"{b}.png")
    return ma, mb, PartsMorph(trace_rings(ma), trace_rings(mb), times=T, **options)


@pytest.fixture(scope="module", params=[("upper_A", "upper_B"), ("i", "j"), ("8", "upper_B"), ("u0025", "u0026")],
                ids=lambda p: "-".join(p))
def glyph_morph(request):
    return _morph(*request.param)


def test_every_frame_is_a_valid_set_of_polygons(glyph_morph):
    _, _, m = glyph_morph
    frames, offsets, parent = m.frames(T), m.layout(), m.parent
    assert all(_polygons(f, offsets, parent).is_valid for f in frames)


def test_the_first_and_last_frames_cover_the_input_masks(glyph_morph):
    ma, mb, m = glyph_morph
    frames = m.frames(np.array([0.0, 1.0]))
    for frame, mask in zip(frames, (ma, mb)):
        drawn = fill_coverage(frame, mask.shape[1], mask.shape[0], rings=m.layout()) >= 128
        assert (drawn & mask).sum() / (drawn | mask).sum() >= 0.97
        holes = sum(1 for k in np.flatnonzero(m.parent >= 0) if abs(_ring_area(frame, m.layout(), k)) > 0)
        assert holes == len(trace_rings(mask)) - len(trace_rings(mask).parts)  # every hole shows


def _ring_area(frame, offsets, k):
    return shapely.Polygon(frame[offsets[k] : offsets[k + 1]]).area


def test_no_vertex_jumps_more_than_two_percent_of_the_size(glyph_morph):
    ma, _, m = glyph_morph
    frames = m.frames(T)
    size = np.hypot(*ma.shape)
    assert np.hypot(*np.diff(frames, axis=0).transpose(2, 0, 1)).max() <= 0.02 * size


def test_a_born_ring_is_a_point_inside_where_it_appears_until_its_window():
    _, _, m = _morph("upper_A", "upper_B")
    born = [k for k, tr in enumerate(m.tracks) if tr.kind == "born"]
    assert born, "the B has a second counter to be born"
    offsets = m.layout()
    for k in born:
        tr = m.tracks[k]
        window = m.windows[1] if tr.wait else m.window(m.tracks, tr)
        times = np.array([0.0, 0.5, 1.0 - window, 1.0 - window / 2])
        frames = m.frames(times)
        ring = frames[:, offsets[k] : offsets[k + 1]]
        assert np.ptp(ring[:3], axis=1).max() == 0  # every vertex on one point until its window
        part = shapely.Polygon(frames[2, offsets[tr.parent] : offsets[tr.parent + 1]])
        assert part.contains(shapely.Point(ring[2, 0]))  # born inside its part
        assert 0 < shapely.Polygon(ring[3]).area < shapely.Polygon(tr.target).area


def test_a_hole_turns_with_its_part():
    m = np.zeros((120, 120), bool)
    m[20:100, 30:90] = True
    m[30:50, 40:60] = False  # a hole near one corner
    turned = np.rot90(m)
    morph = PartsMorph(trace_rings(m), trace_rings(turned), times=T)
    assert [tr.kind for tr in morph.tracks] == ["matched", "matched"]
    frames, offsets, parent = morph.frames(T), morph.layout(), morph.parent
    assert all(_polygons(f, offsets, parent).is_valid for f in frames)


def _crossing(monkeypatch):
    """A big part and two dots that trade places across it (a matching forced to cross)."""
    m = np.zeros((100, 200), bool)
    m[20:80, 60:140] = True
    m[45:55, 20:30] = True
    m[40:60, 170:190] = True
    target = m[:, ::-1].copy()
    real = ringmatch.match_parts

    def crossed(source, target_rings):  # each dot to the dot of its own size, on the other side
        if len(source) != 3:
            return real(source, target_rings)
        size = [round(shapely.Polygon(r).area) for r in target_rings]
        return [(k, size.index(round(shapely.Polygon(r).area))) for k, r in enumerate(source)], [], []

    monkeypatch.setattr("pipeline.tracks.match_parts", crossed)
    return trace_rings(m), trace_rings(target)


def test_rings_that_would_meet_on_their_way_are_unmatched_until_every_frame_is_valid(monkeypatch):
    source, target = _crossing(monkeypatch)
    m = PartsMorph(source, target, times=T)
    assert m.drift is None and any("vanishes and its target is born" in n for n in m.notes)
    assert all(_polygons(f, m.layout(), m.parent).is_valid for f in m.frames(T))


def test_the_last_resort_shrinks_the_whole_shape_and_is_valid(monkeypatch):
    source, target = _crossing(monkeypatch)
    monkeypatch.setattr(partsfix, "ROUNDS", 0)
    m = PartsMorph(source, target, times=T)
    assert m.drift is not None and {tr.kind for tr in m.tracks} == {"gone", "born"}
    frames = m.frames(T)
    assert all(_polygons(f, m.layout(), m.parent).is_valid for f in frames)
    assert np.array_equal(frames[0][: len(m.tracks[0].source)], m.tracks[0].source)


def test_levels_subsample_every_ring_from_its_vertex_zero():
    _, _, m = _morph("upper_A", "upper_B")
    fine, coarse = m.frames(T[:5]), m.frames(T[:5], level=2)
    fo, co = m.layout(), m.layout(2)
    for k in range(len(m.tracks)):
        ring = fine[:, fo[k] : fo[k + 1]]
        step = ring.shape[1] // (co[k + 1] - co[k])
        assert np.allclose(coarse[:, co[k] : co[k + 1]], ring[:, ::step], atol=1e-9)


def test_the_ends_are_the_resampled_rings_to_the_bit(glyph_morph):
    _, _, m = glyph_morph
    first, last = m.frames(np.array([0.0, 1.0]))
    offsets = m.layout()
    for k, tr in enumerate(m.tracks):
        if tr.source is not None:
            assert np.array_equal(first[offsets[k] : offsets[k + 1]], tr.source)
        if tr.target is not None:
            assert np.array_equal(last[offsets[k] : offsets[k + 1]], tr.target)


def _c_and_dot():
    """A big square, and a C with a dot inside that both vanish (the target has the square alone).

    The C's walls are thin but for the right one, where its pole is: shrinking towards it, the left wall
    sweeps over where the dot is."""
    m = np.zeros((120, 220), bool)
    m[10:110, 10:90] = True
    m[20:100, 120:200] = True
    m[30:90, 130:170] = False  # thin walls left, top and bottom, a thick one right
    m[20:30, 140:160] = False  # the mouth: a C, not a ring
    m[52:68, 135:150] = True  # the dot, near the left wall
    target = np.zeros_like(m)
    target[10:110, 10:90] = True
    return trace_rings(m), trace_rings(target)


def test_rings_that_would_meet_while_vanishing_vanish_one_after_the_other():
    source, target = _c_and_dot()
    m = PartsMorph(source, target, times=T)
    kinds = {round(tr.area): (tr.kind, tr.stage) for tr in m.tracks}
    assert m.drift is None and sorted(k for k, _ in kinds.values()) == ["gone", "gone", "matched"]
    dot, c = sorted((a for a, (k, _) in kinds.items() if k == "gone"))
    assert kinds[dot][1] < kinds[c][1]  # the dot vanishes first, then the C closes over where it was
    assert all(_polygons(f, m.layout(), m.parent).is_valid for f in m.frames(T))


def test_a_level_finer_than_the_largest_ring_is_refused_before_any_ring_is_morphed(monkeypatch):
    import pipeline.parts
    from pipeline import InputError

    made = []
    monkeypatch.setattr(pipeline.parts, "prepare_tracks", lambda *a, **k: made.append(1))
    ma, mb = read_mask(GLYPHS / "upper_A.png"), read_mask(GLYPHS / "upper_B.png")
    with pytest.raises(InputError, match=r"level 30 is out of range: the largest ring's \d+ points give levels 0 to \d+"):
        PartsMorph(trace_rings(ma), trace_rings(mb), times=T, level=30)
    assert not made
