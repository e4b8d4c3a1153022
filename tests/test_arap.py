import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline import InputError, RigidPath, common_triangulation, signed_area
from pipeline.arap import polar_rotation


def rot(a):
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


@settings(max_examples=50, deadline=None)
@given(st.floats(-3.0, 3.0), st.floats(0.2, 5.0), st.floats(0.2, 5.0), st.floats(-1.0, 1.0))
def test_polar_rotation_is_a_polar_decomposition(angle, s1, s2, shear_angle):
    sym = rot(shear_angle) @ np.diag([s1, s2]) @ rot(shear_angle).T
    a = rot(angle) @ sym
    gamma, s = polar_rotation(a)
    assert gamma == pytest.approx(angle, abs=1e-9)
    np.testing.assert_allclose(s, s.T, atol=1e-9)
    assert np.all(np.linalg.eigvalsh(s) > 0)
    np.testing.assert_allclose(rot(gamma) @ s, a, atol=1e-9)


TRI = np.array([[0.0, 0.0], [2.0, 0.0], [0.5, 1.0]])


def test_triangle_path_ends_and_centroid():
    target = TRI @ rot(2.0).T * 1.5 + [3.0, 1.0]
    path = RigidPath(TRI, target)
    t = np.linspace(0, 1, 11)
    frames = path(t)
    np.testing.assert_allclose(frames[0], TRI, atol=1e-12)
    np.testing.assert_allclose(frames[-1], target, atol=1e-12)
    expected_centroid = (1 - t)[:, None] * TRI.mean(0) + t[:, None] * target.mean(0)
    np.testing.assert_allclose(frames.mean(axis=1), expected_centroid, atol=1e-12)


def test_similarity_pair_moves_by_interpolated_rotation_and_scale():
    """Rotation by 2 rad and scale 1.5: ARAP turns by 2t and scales by 1 + 0.5t."""
    target = TRI @ rot(2.0).T * 1.5
    frames = RigidPath(TRI, target)(np.array([0.25, 0.5, 0.75]))
    for t, f in zip([0.25, 0.5, 0.75], frames):
        centred = (TRI - TRI.mean(0)) @ rot(2.0 * t).T * (1 + 0.5 * t)
        np.testing.assert_allclose(f - f.mean(0), centred, atol=1e-12)


def test_triangle_stays_positive_all_the_way():
    target = np.array([[0.0, 0.0], [0.2, 0.1], [-3.0, 2.0]])  # very different shape
    frames = RigidPath(TRI, target)(np.linspace(0, 1, 201))
    assert np.all(signed_area(frames) > 0)


def test_quadrilateral_uses_a_common_valid_triangulation():
    src = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 1.0], [0.0, 1.0]])
    tgt = np.array([[0.0, 0.0], [1.0, -2.0], [3.0, 1.0], [0.5, 1.5]])
    tri = common_triangulation(src, tgt)
    assert tri.shape == (2, 3)
    for p in (src, tgt):
        assert np.all(signed_area(p[tri]) > 0)
    path = RigidPath(src, tgt)
    f = path(np.linspace(0, 1, 21))
    np.testing.assert_allclose(f[0], src, atol=1e-9)
    np.testing.assert_allclose(f[-1], tgt, atol=1e-9)


def test_reflex_quadrilateral_avoids_the_bad_diagonal():
    # vertex 2 is reflex in the target: only the diagonal 0-2 is valid in both
    src = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    tgt = np.array([[0.0, 0.0], [2.0, 0.0], [0.5, 0.5], [0.0, 2.0]])
    tri = common_triangulation(src, tgt)
    assert sorted(map(tuple, tri.tolist())) == [(0, 1, 2), (0, 2, 3)]


def test_no_common_triangulation_is_a_clear_error():
    src = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    # vertex 3 folded back over the edge 1-2: each of the two triangulations has a clockwise triangle
    bad = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 1.5], [1.8, 0.5]])
    for triangulation in ([[0, 1, 2], [0, 2, 3]], [[0, 1, 3], [1, 2, 3]]):
        assert np.any(signed_area(bad[triangulation]) <= 0)
    assert common_triangulation(src, bad) is None
    with pytest.raises(InputError, match="no triangulation"):
        RigidPath(src, bad)


def test_rotation_angles_of_neighbouring_triangles_agree():
    """Triangles turned by about 180 degrees, some a little more, some a little less: their own atan2
    angles are near +180 and near -180. Without making them agree, neighbours would turn opposite
    ways round and tear the polygon apart half way."""
    from pipeline.arap import polar_rotation

    hexagon = np.c_[np.cos(np.arange(6) * np.pi / 3), np.sin(np.arange(6) * np.pi / 3)] * [2.0, 1.0]
    target = hexagon @ rot(np.radians(180.0)).T
    target[1] = target[1] @ rot(np.radians(4.0)).T  # one side a little further round
    target[4] = target[4] @ rot(np.radians(-4.0)).T  # the other a little less
    path = RigidPath(hexagon, target)
    tri = path.triangles
    own = [float(np.degrees(polar_rotation((np.c_[target[b] - target[a], target[c] - target[a]]
                                             @ np.linalg.inv(np.c_[hexagon[b] - hexagon[a], hexagon[c] - hexagon[a]])))[0]))
           for a, b, c in tri]
    assert max(own) > 175 and min(own) < -175  # the case the wrap exists for
    assert np.ptp(np.degrees(path._gamma)) < 10
    mid = path(np.linspace(0, 1, 21))
    from pipeline import signed_area

    assert np.all(signed_area(mid) > 0.5 * signed_area(hexagon))  # never torn or folded on the way
    turn = np.degrees(np.angle(np.sum(np.conj((hexagon - hexagon.mean(0)) @ [1, 1j]) * ((mid[10] - mid[10].mean(0)) @ [1, 1j]))))
    assert abs(abs(turn) - 90) < 5  # half way round
