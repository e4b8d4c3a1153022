import numpy as np
import pytest
from hypothesis import given, settings
from shapes import SPECIAL, ZIGZAG, data_contour, polygons, star

from pipeline import InputError, MRCurve, decompose, from_angle_length, to_angle_length
from pipeline.multires import analyze_step, check_resolution, synthesize_step
from pipeline.testing import assert_contours_equal

TWO_PI = 2 * np.pi


def wrapped(a):
    """Angles modulo 2 pi, to [-pi, pi): the formulas hold up to whole turns."""
    return (np.asarray(a) + np.pi) % TWO_PI - np.pi


def test_alpha_beta_are_signed_by_side():
    # odd vertex 1 lies to the right of segment 0 -> 2, odd vertex 3 to its left
    p = np.array([[0.0, 0.0], [1.0, -1.0], [2.0, 0.0], [1.0, 1.5], [1.0, 3.0], [0.5, 1.0]])
    _, d = analyze_step(p)
    assert d.alpha[0] == pytest.approx(-np.pi / 4) and d.beta[0] == pytest.approx(-np.pi / 4)
    assert np.sign(d.alpha[1]) == np.sign(d.beta[1]) == 1


@pytest.mark.parametrize("points", [ZIGZAG, star(48, depth=0.4), data_contour("mpeg7/bat-1", 96)], ids=["zigzag", "star", "bat"])
def test_coefficients_satisfy_formulas_1_to_4(points):
    """(theta, l) of the fine and the coarse polygon, computed independently from (x, y)."""
    coarse, d = analyze_step(points)
    th1, l1 = to_angle_length(points)  # level n + 1
    th0, l0 = to_angle_length(coarse)  # level n
    a, b = d.alpha, d.beta
    assert np.any(a > 0) and np.any(a < 0), "the test needs details on both sides"
    # (1) coarse angles and lengths
    np.testing.assert_allclose(wrapped(th0 - (th1[0::2] + np.roll(th1[1::2], 1) + a - np.roll(a, 1) - np.pi)), 0, atol=1e-9)
    law_of_cosines = np.sqrt(l1[1::2] ** 2 + l1[0::2] ** 2 - 2 * l1[1::2] * l1[0::2] * np.cos(th1[1::2]))
    np.testing.assert_allclose(l0, law_of_cosines, rtol=1e-9)
    # (2) details: |alpha| is the paper's arccos, beta = theta_{2i+1} - alpha - pi
    cos_alpha = np.clip((l1[0::2] - l1[1::2] * np.cos(th1[1::2])) / l0, -1, 1)
    np.testing.assert_allclose(np.abs(a), np.arccos(cos_alpha), atol=1e-7)
    np.testing.assert_allclose(wrapped(b - (th1[1::2] - a - np.pi)), 0, atol=1e-9)
    # (3) lengths back from the coarse length and the details (degenerate triangles excepted:
    # section 2.3 stores them as ratios, tested below)
    ok = ~d.flat
    a, b, l0 = a[ok], b[ok], l0[ok]
    np.testing.assert_allclose(l1[0::2][ok], l0 * np.sin(b) / np.sin(a + b), rtol=1e-9)
    np.testing.assert_allclose(l1[1::2][ok], l0 * np.sin(a) / np.sin(a + b), rtol=1e-9)
    a, b = d.alpha, d.beta
    # (4) angles back
    np.testing.assert_allclose(wrapped(th1[0::2] - (th0 - a - np.roll(b, 1))), 0, atol=1e-9)
    np.testing.assert_allclose(wrapped(th1[1::2] - (np.pi + a + b)), 0, atol=1e-9)


def test_special_cases_are_flagged_and_exact():
    coarse, d = analyze_step(SPECIAL)
    # segment 0 -> 2 with 1 between: (0, 0); 6 -> 8 with 7 beyond 8 seen from 6? 7 = (5, 2) is beyond 8 = (4, 2)
    assert d.flat[0] and d.alpha[0] == 0 and d.beta[0] == 0 and d.u[0] == pytest.approx(0.5)
    # vertices 6, 7, 8 = (4, 2), (5, 2), (4, 2): a fold over a segment of length 0 (repeated point)
    assert d.flat[3]
    np.testing.assert_allclose(synthesize_step(coarse, d), SPECIAL, rtol=0, atol=1e-15)


def test_fold_cases_zero_pi_and_pi_zero():
    # (0, pi): the removed vertex beyond the end; (pi, 0): behind the start
    beyond = np.array([[0.0, 0.0], [3.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [0.0, 1.0]])
    behind = np.array([[0.0, 0.0], [-1.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [0.0, 1.0]])
    for p, (a, b), r in [(beyond, (0, np.pi), 1.5), (behind, (np.pi, 0), -0.5)]:
        coarse, d = analyze_step(p)
        assert d.flat[0]
        assert abs(d.alpha[0]) == pytest.approx(a) and abs(d.beta[0]) == pytest.approx(b)
        assert d.u[0] == pytest.approx(r)  # the paper's ratio, signed
        np.testing.assert_allclose(synthesize_step(coarse, d), p, rtol=0, atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(polygons(max_level=7))
def test_round_trip_random_polygons_with_collinear_runs(p):
    mr = decompose(p)
    assert_contours_equal(mr.reconstruct(), p, rtol=1e-9)


@pytest.mark.parametrize("levels", [10, 14])
def test_round_trip_large_real_contour(levels):
    n = 3 * 2**levels
    p = data_contour("maps/norway", n)
    mr = decompose(p)
    assert mr.levels == levels and mr.coarse.shape == (3, 2)
    assert_contours_equal(mr.reconstruct(), p, rtol=1e-9)


def test_partial_reconstruction_is_subsampling():
    p = data_contour("maps/france", 3 * 2**9)
    mr = decompose(p)
    for j in range(mr.levels + 1):
        np.testing.assert_allclose(mr.reconstruct(level=j), p[:: 2 ** (mr.levels - j)], atol=1e-9)
    assert [len(x) for x in mr.polygons()] == [3 * 2**j for j in range(mr.levels + 1)]


def test_details_are_coarsest_first():
    mr = decompose(star(96), coarse=3)
    assert [len(d) for d in mr.details] == [3, 6, 12, 24, 48]
    mr4 = decompose(star(64), coarse=4)
    assert mr4.coarse_count == 4 and mr4.levels == 4


def test_decompose_broadcasts_over_frames():
    frames = np.stack([star(48), star(48, phase=0.5), 2 * star(48)])
    mr = decompose(frames)
    for k in range(3):
        np.testing.assert_allclose(mr.reconstruct()[k], decompose(frames[k]).reconstruct(), atol=1e-12)


def test_decompose_does_not_modify_input():
    p = star(48)
    before = p.copy()
    decompose(p).edit(2, decompose(p).reconstruct(2) * 2)
    np.testing.assert_array_equal(p, before)


def test_wrong_vertex_count_says_which_would_do():
    with pytest.raises(InputError, match=r"1000 vertices.*768 or 1536"):
        decompose(star(1000))
    with pytest.raises(InputError, match="coarse"):
        check_resolution(12, 2)


def test_clockwise_input_is_refused():
    with pytest.raises(InputError, match="orient_ccw"):
        decompose(star(48)[::-1])


def test_edit_rotation_and_scale_carry_every_finer_vertex():
    p = data_contour("mpeg7/horse-1", 384)
    mr = decompose(p)
    c, s, k = np.cos(0.7), np.sin(0.7), 1.8
    rot = np.array([[c, -s], [s, c]])
    move = lambda q: k * q @ rot.T + [5.0, -3.0]  # noqa: E731
    for level in (0, 3, 5):
        edited = mr.edit(level, move(mr.reconstruct(level)))
        assert_contours_equal(edited.reconstruct(), move(p), rtol=1e-9)


def test_edit_changes_only_the_shape_not_the_details():
    p = star(96, depth=0.2)
    mr = decompose(p)
    lv = mr.reconstruct(level=2).copy()
    lv[3] += [0.3, 0.1]  # move one level-2 vertex
    edited = mr.edit(2, lv)
    for d_old, d_new in zip(mr.details[2:], edited.details[2:]):
        np.testing.assert_array_equal(d_old.alpha, d_new.alpha)
    np.testing.assert_allclose(edited.reconstruct(level=2), lv, atol=1e-12)
    with pytest.raises(InputError, match="vertices"):
        mr.edit(2, lv[:-1])


def test_save_and_load_round_trip_and_lod_compression(tmp_path):
    p = data_contour("maps/italy", 3 * 2**8)
    mr = decompose(p)
    mr.save(tmp_path / "full.npz")
    back = MRCurve.load(tmp_path / "full.npz")
    np.testing.assert_array_equal(back.reconstruct(), mr.reconstruct())
    mr.save(tmp_path / "lod.npz", level=5)
    lod = MRCurve.load(tmp_path / "lod.npz")
    assert lod.levels == 5
    np.testing.assert_allclose(lod.reconstruct(), p[:: 2**3], atol=1e-9)
    assert (tmp_path / "lod.npz").stat().st_size < (tmp_path / "full.npz").stat().st_size / 2


def test_load_names_a_bad_file(tmp_path):
    bad = tmp_path / "x.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(InputError, match="x.npz"):
        MRCurve.load(bad)


def test_angle_length_round_trip():
    p = data_contour("mpeg7/deer-1", 200)
    theta, lengths = to_angle_length(p)
    assert np.all((theta >= 0) & (theta < TWO_PI))
    d = p[1] - p[0]
    back = from_angle_length(theta, lengths, anchor=p[0], direction=np.arctan2(d[1], d[0]))
    assert_contours_equal(back, p, rtol=1e-9)
    chain = from_angle_length(theta, lengths, anchor=p[0], direction=np.arctan2(d[1], d[0]), closed=False)
    assert chain.shape == (201, 2)
    np.testing.assert_allclose(chain[-1], p[0], atol=1e-9 * 1000)
