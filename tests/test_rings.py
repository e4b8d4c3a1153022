"""The rings of a mask: every part (8-connected) with its holes (4-connected), specks left out."""

import numpy as np
import pytest
import shapely
from shapes import DATA

from pipeline.contour import trace
from pipeline.images import read_mask
from pipeline.rings import MIN_AREA_FRACTION, trace_rings

GLYPHS = DATA / "parts" / "glyphs"


def _square_hole_dot():
    m = np.zeros((12, 16), bool)
    m[1:10, 1:10] = True
    m[4:7, 4:7] = False
    m[3:6, 12:15] = True
    return m


def test_parts_run_counterclockwise_and_holes_clockwise_with_their_parent():
    r = trace_rings(_square_hole_dot())
    assert r.parent.tolist() == [-1, -1, 0]
    # marching squares through the pixel edges' midpoints cut each corner pixel by 1/8: a k x k block
    # of pixels has area k**2 - 4/8, a k x k hole k**2 - 4/8 too
    assert np.allclose(r.areas(), [81 - 0.5, 9 - 0.5, -(9 - 0.5)])
    assert all(float(ring[:, 0].min()) == float(ring[0, 0]) for ring in r.rings)  # each starts at minimal x


def test_the_rings_make_a_valid_multipolygon_that_covers_the_mask():
    m = _square_hole_dot()
    r = trace_rings(m)
    shape = shapely.MultiPolygon([shapely.Polygon(r.rings[0], [r.rings[2]]), shapely.Polygon(r.rings[1])])
    assert shape.is_valid
    # each outer ring loses half a pixel at its four corners, the hole's cut corners give half a pixel back
    assert abs(shape.area - (m.sum() - 0.5 - 0.5 + 0.5)) < 1e-9


def test_one_ring_is_the_very_contour_of_the_one_ring_stage():
    m = read_mask(DATA / "drawn" / "spiral.png")
    r = trace_rings(m)
    assert len(r) == 1 and np.array_equal(r.rings[0], trace(m).points)


def test_specks_below_the_least_area_are_dropped_and_counted():
    m = np.zeros((200, 200), bool)
    m[10:190, 10:190] = True
    m[50, 50] = False  # a one-pixel pocket
    m[100:140, 100:140] = False  # a real hole
    m[195, 195] = True  # a one-pixel islet
    r = trace_rings(m)
    assert r.parent.tolist() == [-1, 0] and r.dropped == 2
    assert "2 specks" in r.note("x.png")
    everything = trace_rings(m, min_area=0)
    assert sorted(everything.parent.tolist()) == [-1, -1, 0, 0]


def test_the_default_least_area_is_a_thousandth_of_the_largest_part():
    m = np.zeros((400, 400), bool)
    m[0:300, 0:300] = True
    side = int(np.ceil(np.sqrt(MIN_AREA_FRACTION * 300 * 300))) + 1  # just above
    m[350 : 350 + side, 350 : 350 + side] = True
    m[320 : 320 + side - 2, 10 : 10 + side - 2] = True  # just below
    r = trace_rings(m)
    assert len(r) == 2 and r.dropped == 1


def test_diagonal_pixels_are_one_part_and_diagonal_background_two_holes():
    m = np.zeros((8, 8), bool)
    m[2, 2] = m[3, 3] = True  # touching at a corner: one 8-connected part
    m[2:4, 2:4] = m[2:4, 2:4]
    assert len(trace_rings(m, min_area=0).parts) == 1
    h = np.ones((6, 6), bool)
    h[2, 2] = h[3, 3] = False  # background touching at a corner: two 4-connected holes
    r = trace_rings(h, min_area=0)
    assert r.parent.tolist() == [-1, 0, 0]


def test_an_island_in_a_lake_is_a_part_of_its_own():
    m = np.zeros((60, 60), bool)
    m[5:55, 5:55] = True
    m[15:45, 15:45] = False
    m[25:35, 25:35] = True
    r = trace_rings(m)
    assert r.parent.tolist() == [-1, -1, 0]
    polygons = [shapely.Polygon(r.rings[0], [r.rings[2]]), shapely.Polygon(r.rings[1])]
    assert shapely.MultiPolygon(polygons).is_valid


@pytest.mark.parametrize("name, parts, holes", [("upper_B", 1, 2), ("u0025", 3, 2), ("i", 2, 0), ("8", 1, 2),
                                                ("upper_A", 1, 1), ("u003b", 2, 0)])
def test_glyphs_have_the_rings_their_data_readme_counts(name, parts, holes):
    """The counts of data/parts/README.md (OpenCV's RETR_CCOMP, an independent tracer)."""
    r = trace_rings(read_mask(GLYPHS / f"{name}.png"))
    assert (len(r.parts), len(r) - len(r.parts)) == (parts, holes)


@pytest.mark.parametrize("name", ["norway", "japan", "indonesia", "south_africa"])
def test_every_hole_opencv_finds_of_a_thousandth_of_the_largest_part_is_kept(name):
    import cv2

    mask = read_mask(DATA / "parts" / "maps" / f"{name}.png")
    contours, hierarchy = cv2.findContours(mask.astype(np.uint8), cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    areas = [cv2.contourArea(c) for c in contours]
    largest = max(a for a, h in zip(areas, hierarchy[0]) if h[3] < 0)
    theirs = [c[:, 0, :].astype(float) for c, a, h in zip(contours, areas, hierarchy[0]) if h[3] >= 0 and a >= 1e-3 * largest]
    r = trace_rings(mask)
    ours = [shapely.Polygon(r.rings[k]) for k in np.flatnonzero(r.parent >= 0)]
    for hole in theirs:  # theirs runs through the pixel centres around the hole, ours half a pixel further in
        other = shapely.Polygon(hole).buffer(0)
        assert any(h.intersection(other).area > 0.5 * h.area for h in ours), f"{name}: a hole at {hole[0]} is missing"
