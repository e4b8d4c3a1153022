import numpy as np
import pytest
from shapes import SQUARE, archive_contour, spiral, star

from pipeline import extent
from pipeline.crossings import self_intersecting
from pipeline.flow import Flow, convexity_defect, solve_cyclic


@pytest.mark.parametrize("n", [3, 7, 12, 48, 96, 100, 192, 3 * 2**10])
def test_solve_cyclic_matches_a_dense_solve(n):
    rng = np.random.default_rng(n)
    a, c = -rng.uniform(0.1, 2, n), -rng.uniform(0.1, 2, n)
    b = np.abs(a) + np.abs(c) + rng.uniform(0.01, 1, n)  # diagonally dominant, as the flow's
    dense = np.diag(b)
    for i in range(n):
        dense[i, (i - 1) % n] += a[i]
        dense[i, (i + 1) % n] += c[i]
    d = rng.normal(size=(n, 2))
    np.testing.assert_allclose(solve_cyclic(a, b, c, d), np.linalg.solve(dense, d), rtol=1e-10, atol=1e-12)


def test_convexity_defect_counts_the_turning_beyond_one_turn():
    assert convexity_defect(SQUARE) == pytest.approx(0.0, abs=1e-12)
    # an L: five left turns and one right turn of 90 degrees, 540 degrees of turning in all
    ell = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], dtype=float)
    assert convexity_defect(ell) == pytest.approx(0.5)
    hexagon = np.c_[np.cos(np.arange(6) * np.pi / 3), np.sin(np.arange(6) * np.pi / 3)]
    assert convexity_defect(np.stack([hexagon, ell])) == pytest.approx([0.0, 0.5])  # broadcasts over frames


def _between(path, k=4):
    """The polygons between consecutive checkpoints, as FlowPath.at shows them."""
    w = np.linspace(0, 1, k + 1)[1:-1, None, None, None]
    c = path.checkpoints
    return ((1 - w) * c[:-1] + w * c[1:]).reshape(-1, *c.shape[1:])


@pytest.mark.parametrize("shape", ["star", "spiral", "spring-6", "device9-9"])
def test_the_flow_never_crosses_itself_and_turns_convex_in_place(shape):
    p = {"star": lambda: star(192, depth=0.6, arms=7), "spiral": lambda: spiral(384)}.get(shape, lambda: archive_contour(shape))()
    flow = Flow(p)
    path = flow.until(0.05)
    assert path.defects[-1] <= 0.05 < convexity_defect(p)
    np.testing.assert_array_equal(path.checkpoints[0], p)  # the flow starts at the shape itself, exactly
    assert path.checkpoints.shape[1:] == p.shape
    assert not self_intersecting(path.checkpoints).any()
    assert not self_intersecting(_between(path)).any()
    size = float(extent(p))
    np.testing.assert_allclose(extent(path.checkpoints), size, rtol=1e-9)  # no shrinking
    np.testing.assert_allclose(path.checkpoints.mean(axis=1), np.broadcast_to(p.mean(axis=0), (len(path.motion), 2)),
                               atol=1e-9 * size)
    assert np.all(np.diff(path.motion) > 0)


def test_flow_paths_are_paced_by_the_largest_vertex_motion():
    path = Flow(archive_contour("spring-6")).until(0.4)
    u = np.linspace(0, 1, 51)
    f = path.at(u)
    np.testing.assert_array_equal(f[0], path.checkpoints[0])
    np.testing.assert_allclose(f[-1], path.end, atol=1e-12)
    moved = np.hypot(*np.diff(f, axis=0).transpose(2, 0, 1)).max(axis=1)
    assert moved.max() <= path.length / 50 * (1 + 1e-9)  # no vertex outruns its share
    assert moved.min() >= 0.3 * path.length / 50  # and the path does not stall


def test_the_flow_goes_on_from_where_it_stopped():
    p = archive_contour("device9-9")
    flow = Flow(p)
    first = flow.until(2.0)
    again = flow.until(0.3)
    fresh = Flow(p).until(0.3)
    np.testing.assert_array_equal(again.checkpoints, fresh.checkpoints)
    np.testing.assert_array_equal(again.checkpoints[: len(first.motion)], first.checkpoints)
    assert flow.until(2.0).checkpoints.shape == first.checkpoints.shape  # asking for less is free


def test_the_flow_stops_after_max_steps():
    flow = Flow(archive_contour("spring-6"))
    path = flow.until(0.0, max_steps=5)
    assert flow.steps == 5
    assert path.defects[-1] > 0 and np.array_equal(path.end, flow.until(0.0, max_steps=5).end)
