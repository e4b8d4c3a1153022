"""The inside of a ring as triangles (pipeline.triangulation): a Delaunay that keeps the ring, and point location."""

import numpy as np
import pytest
from scipy.spatial import Delaunay
from shapes import spiral, u_shape

from pipeline.geometry import signed_area
from pipeline.triangulation import (
    barycentric,
    beyond_hull,
    delaunay_inside,
    gabriel,
    inside_points,
    longest_edge,
    lost_edges,
    search,
    turns,
    walk,
)


def _inside_grid(ring, step):
    lower = ring.min(axis=0) - step
    gx, gy = np.meshgrid(np.arange(lower[0], ring[:, 0].max() + step, step),
                         np.arange(lower[1], ring[:, 1].max() + step, step))
    inside, _ = inside_points(gx.shape, lower, step, ring, np.array([0, len(ring)]), exact=True)
    points = np.c_[gx.ravel(), gy.ravel()][inside]
    far = np.min(np.hypot(*(points[:, None] - ring[None]).transpose(2, 0, 1)), axis=1) > longest_edge(ring)
    return points[far]


@pytest.mark.parametrize("flip", [False, True])
def test_gabriel_edges_stay_in_the_delaunay_where_parts_nearly_touch(flip):
    """Arms 0.25 px apart with 4 px edges: halved until no other vertex lies in an edge's diametral circle, every ring
    edge is in the Delaunay of the ring and the points inside it away from it, and the triangles kept inside tile
    the ring's inside exactly, all turning one way (unhalved, the Delaunay loses edges across the gap)."""
    ring = u_shape()[::-1] if flip else u_shape()
    sign = np.sign(signed_area(ring))
    nodes = np.r_[ring, _inside_grid(ring, 8.0)]
    assert len(lost_edges(Delaunay(nodes).simplices, ring)) > 0
    split, _ = gabriel(ring, ring.copy())
    points = _inside_grid(split, 8.0)
    nodes = np.r_[split, points]
    d, kept, tri = delaunay_inside(nodes, len(split), sign)
    assert len(lost_edges(d.simplices, split)) == 0
    area = turns(nodes, tri)
    assert (area * sign > 0).all()
    assert area.sum() / 2 == pytest.approx(signed_area(ring), rel=1e-9)


def test_the_walk_finds_the_simplex_that_holds_each_point():
    """From a simplex a few steps from each point's, the walk ends in the simplex scipy's search finds;
    a point left out (start -1) stays out, and one beyond the hull is -1."""
    ring = spiral(400)
    nodes = np.r_[ring, _inside_grid(ring, 0.05)]
    d = Delaunay(nodes)
    rng = np.random.default_rng(3)
    points = rng.uniform(nodes.min(axis=0), nodes.max(axis=0), (3000, 2))
    truth = d.find_simplex(points)
    points, truth = points[truth >= 0], truth[truth >= 0]
    start = truth.copy()
    for _ in range(4):  # a few random steps away, within the hull
        step = d.neighbors[start, rng.integers(0, 3, len(start))]
        start = np.where(step >= 0, step, start)
    found = walk(d, points, start)
    lam = np.einsum("pij,pj->pi", d.transform[found, :2], points - d.transform[found, 2])
    lam = np.c_[lam, 1 - lam.sum(axis=1)]
    assert (lam >= -1e-9).all()  # each point lies in the simplex found (ties on an edge may pick either side)
    assert (found == truth).mean() > 0.99
    assert (start != truth).mean() > 0.5
    assert walk(d, points[:5], np.full(5, -1)).tolist() == [-1] * 5
    assert walk(d, nodes.max(axis=0)[None] + 1.0, np.array([truth[0]])).tolist() == [-1]


def test_the_walk_crosses_the_flat_slivers_of_a_hull_of_collinear_points():
    """A square whose sides are rows of collinear points: Qhull leaves slivers along them, whose transforms are NaN
    (numpy's barycentric transforms as scipy's: same values, same flat simplices). A walk that starts in a sliver
    still ends in the simplex that holds the point, and the brute-force search agrees."""
    side = np.linspace(0, 100, 41)
    border = np.r_[np.c_[side, 0 * side], np.c_[side, 0 * side + 100], np.c_[0 * side, side], np.c_[0 * side + 100, side]]
    rng = np.random.default_rng(8)
    border += rng.normal(0, 1e-12, border.shape)  # nearly collinear, as a densified ring's points are
    d = Delaunay(np.unique(np.r_[border, rng.uniform(10, 90, (200, 2))], axis=0))
    mine, theirs = barycentric(d), d.transform
    flat = np.isnan(theirs).any(axis=(1, 2))
    assert flat.sum() > 50 and np.array_equal(np.isnan(mine).any(axis=(1, 2)), flat)
    corners = d.points[d.simplices]
    e1, e2 = corners[:, 0] - corners[:, 2], corners[:, 1] - corners[:, 2]
    solid = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) > 1e-3  # the slivers nearly flat are ill-conditioned
    assert np.allclose(mine[solid], theirs[solid])
    lam = np.einsum("pij,pj->pi", mine[solid, :2], corners[solid].mean(axis=1) - mine[solid, 2])
    assert np.allclose(lam, 1 / 3)
    points = rng.uniform(1, 99, (500, 2))
    truth = d.find_simplex(points)
    start = np.full(len(points), np.flatnonzero(flat)[0])
    found = walk(d, points, start, transform=mine)
    assert np.array_equal(found, truth)
    assert np.array_equal(search(mine, points), truth)


def test_points_beyond_a_hull_of_collinear_points_are_found_beyond_it():
    """Points just outside a square whose sides are rows of collinear points (Qhull's flat slivers along them, where
    a walk circles): beyond_hull finds all but those within 1e-9 of the hull, and never a point the triangulation
    holds; the walk from a sliver ends at -1 for them, as scipy's find_simplex does."""
    side = np.linspace(0, 100, 41)
    border = np.r_[np.c_[side, 0 * side], np.c_[side, 0 * side + 100], np.c_[0 * side, side], np.c_[0 * side + 100, side]]
    rng = np.random.default_rng(3)
    border += rng.normal(0, 1e-12, border.shape)
    d = Delaunay(np.unique(np.r_[border, rng.uniform(10, 90, (200, 2))], axis=0))
    near = rng.uniform(-2, 102, (4000, 2))  # inside and just outside, near the sides
    truth = d.find_simplex(near)
    beyond = beyond_hull(d, near)
    assert not (beyond & (truth >= 0)).any()  # never a point held
    outside = truth < 0
    assert outside.sum() > 100 and beyond[outside].mean() > 0.99
    flat = np.flatnonzero(np.isnan(barycentric(d)).any(axis=(1, 2)))
    start = flat[np.argmin(np.abs(d.points[d.simplices[flat]].mean(axis=1)[:, None] - near[outside][None]).sum(-1), axis=0)]
    assert (walk(d, near[outside], start) == -1).all()


def test_edges_too_short_for_qhull_are_not_counted_lost():
    """Two vertices of a square's ring 1e-7 of its side apart: Qhull merges them, and the edge between them is not
    reported lost (halving it would only lose more); an edge that no triangle has is."""
    ring = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0 - 1e-7], [1.0, 1.0], [0.0, 1.0]])
    assert lost_edges(np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4]]), ring).tolist() == []
    merged = np.array([[0, 1, 2], [0, 2, 4]])  # vertex 3 left out, as Qhull leaves a vertex it merges
    assert lost_edges(merged, ring).tolist() == [3]  # (2, 3) too short to count; (3, 4) no triangle has
