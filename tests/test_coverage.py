"""Exact area coverage of fills (pipeline.coverage), checked pixel by pixel against GEOS."""

import numpy as np
import pytest
import shapely
from shapes import DATA

from pipeline.render import Canvas, rasterize

ALL_SHAPES = sorted(p.relative_to(DATA).with_suffix("").as_posix()
                    for folder in ("maps", "mpeg7") for p in (DATA / folder).glob("*.png"))




def _exact_coverage(shape, height, width):
    """Each pixel's area inside a shapely geometry, pixel by pixel (pixel (r, c) spans c +- 0.5, r +- 0.5)."""
    xs, ys = np.meshgrid(np.arange(width), np.arange(height))
    boxes = shapely.box(xs.ravel() - 0.5, ys.ravel() - 0.5, xs.ravel() + 0.5, ys.ravel() + 0.5)
    return shapely.area(shapely.intersection(boxes, shape)).reshape(height, width)


def _nonzero_region(points):
    """The region a closed polygon covers by the nonzero rule, independently of the renderer:
    GEOS splits the plane into faces, each face's winding number decides."""
    ring = shapely.LinearRing(points)
    faces = shapely.get_parts(shapely.polygonize(shapely.get_parts(shapely.node(ring))))
    p = np.asarray(points)
    q = np.roll(p, -1, axis=0)
    keep = []
    for face in faces:
        x, y = shapely.get_coordinates(shapely.point_on_surface(face))[0]
        up = (p[:, 1] <= y) & (q[:, 1] > y)
        down = (p[:, 1] > y) & (q[:, 1] <= y)
        side = (q[:, 0] - p[:, 0]) * (y - p[:, 1]) - (x - p[:, 0]) * (q[:, 1] - p[:, 1])
        if (up & (side > 0)).sum() - (down & (side < 0)).sum() != 0:
            keep.append(face)
    return shapely.union_all(keep)


@pytest.mark.parametrize("seed", range(6))
def test_fills_are_the_exact_area_coverage_also_off_the_canvas(seed):
    rng = np.random.default_rng(seed)
    height, width = 26, 34
    for _ in range(10):
        n = int(rng.integers(3, 40))
        t = np.sort(rng.uniform(0, 2 * np.pi, n))
        r = rng.uniform(3, 16, n)
        points = np.c_[17 + r * np.cos(t) + rng.uniform(-14, 14), 13 + r * np.sin(t) + rng.uniform(-14, 14)]
        if not shapely.Polygon(points).is_valid:
            continue
        drawn = rasterize(points, Canvas(width, height)) / 255.0
        exact = _exact_coverage(shapely.Polygon(points), height, width)
        assert np.abs(drawn - exact).max() <= 0.5 / 255 + 1e-5  # the area itself, rounded to 8 bits



def test_half_pixel_edges_and_centred_edges_are_exact():
    """A square whose edges lie on pixel edges covers whole pixels only; one whose edges pass
    through pixel centres covers those pixels by half, its corners by a quarter."""
    on_edges = rasterize(np.array([[9.5, 9.5], [49.5, 9.5], [49.5, 30.5], [9.5, 30.5]]), Canvas(60, 40))
    assert on_edges[20, 9] == 0 and on_edges[20, 10] == 255 and on_edges[20, 49] == 255 and on_edges[20, 50] == 0
    assert on_edges[9, 20] == 0 and on_edges[10, 20] == 255 and on_edges[30, 20] == 255 and on_edges[31, 20] == 0
    assert on_edges.sum() == 255 * 40 * 21  # the area, no more: 40 x 21 pixels
    centred = rasterize(np.array([[10.0, 10.0], [30.0, 10.0], [30.0, 20.0], [10.0, 20.0]]), Canvas(40, 30))
    assert centred[15, 10] == 128 and centred[15, 30] == 128 and centred[10, 15] == 128
    assert centred[10, 10] == 64 and centred[15, 15] == 255



def test_a_frame_that_crosses_itself_is_filled_by_the_nonzero_rule():
    rng = np.random.default_rng(7)
    for _ in range(5):
        t = np.linspace(0, 4 * np.pi, 40, endpoint=False)  # a curve that goes round twice: windings 1 and 2
        r = 6 + 4 * np.sin(3 * t / 2) + rng.uniform(-1, 1, len(t))
        points = np.c_[16 + r * np.cos(t), 16 + r * np.sin(t)]
        region = _nonzero_region(points)
        drawn = rasterize(points, Canvas(32, 32)) / 255.0
        assert drawn.sum() == pytest.approx(region.area, rel=0.005)  # no holes where it overlaps itself
        assert np.abs(drawn - _exact_coverage(region, 32, 32)).mean() < 1 / 255



@pytest.mark.parametrize("stem", ["horse-7", "camel-5", "octopus-6", "device9-4", "spring-3"])
def test_held_out_shapes_are_drawn_to_their_exact_coverage(stem):
    """The contour of a held-out MPEG-7 shape drawn at its image's size: the edge pixels within 2 grey
    levels of the exact area (GEOS, pixel by pixel), the whole area within 0.02 px times the perimeter."""
    from shapes import archive_contour

    points = archive_contour(stem, 3072)
    polygon = shapely.Polygon(points)
    height, width = int(points[:, 1].max()) + 4, int(points[:, 0].max()) + 4
    drawn = rasterize(points, Canvas(width, height)).astype(np.float64)
    rows, cols = np.nonzero((drawn > 0) & (drawn < 255))
    boxes = shapely.box(cols - 0.5, rows - 0.5, cols + 0.5, rows + 0.5)
    exact = 255 * shapely.area(shapely.intersection(boxes, polygon))
    assert np.abs(drawn[rows, cols] - exact).mean() < 2
    assert abs(drawn.sum() / 255 - polygon.area) < 0.02 * polygon.length
