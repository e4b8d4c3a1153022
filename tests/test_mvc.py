"""Mean value coordinates (pipeline.mvc): sums of one, linear precision, holes, the boundary."""

import cv2
import numpy as np
import pytest
from shapes import star

from pipeline.mvc import mean_value_coordinates


def _inside(polygon, count, rng, rings=None):
    """``count`` random points strictly inside ``polygon`` (its rings by the even-odd rule; OpenCV's test)."""
    rings = [0, len(polygon)] if rings is None else rings
    lo, hi = polygon.min(axis=0), polygon.max(axis=0)
    contours = [polygon[a:b].astype(np.float32).reshape(-1, 1, 2) for a, b in zip(rings[:-1], rings[1:])]
    out = []
    while len(out) < count:
        p = rng.uniform(lo, hi)
        d = [cv2.pointPolygonTest(c, (float(p[0]), float(p[1])), True) for c in contours]
        if sum(x > 0 for x in d) % 2 == 1 and min(abs(x) for x in d) > 1e-3:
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


def test_coordinates_of_a_polygon_with_a_hole_reproduce_affine_maps():
    rng = np.random.default_rng(7)
    outer = star(48, arms=4, depth=0.2, scale=60.0) + 80.0
    hole = (star(24, arms=3, depth=0.1, scale=20.0) + 80.0)[::-1]  # the other way round
    poly, rings = np.concatenate([outer, hole]), [0, 48, 72]
    pts = _inside(poly, 150, rng, rings)
    lam = mean_value_coordinates(pts, poly, rings=np.array(rings))
    a, b = np.array([[1.2, 0.3], [-0.4, 0.9]]), np.array([5.0, -3.0])
    assert np.allclose(lam @ (poly @ a.T + b), pts @ a.T + b, atol=1e-8)
    assert np.abs(lam[:, 48:]).sum(axis=1).min() > 0  # the hole's vertices count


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


