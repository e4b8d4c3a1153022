import numpy as np
import pytest
import shapely
from shapes import SQUARE, data_contour

from pipeline import InputError, extent, orient_ccw, signed_area
from pipeline.geometry import check_points, require_ccw
from pipeline.testing import assert_contours_equal


def test_signed_area_sign_in_both_vertex_orders():
    # counterclockwise in (x, y) as given: positive; the reversed order: negative
    assert signed_area(SQUARE) == pytest.approx(1.0)
    assert signed_area(SQUARE[::-1]) == pytest.approx(-1.0)


def test_signed_area_matches_shapely_on_real_contour():
    p = data_contour("mpeg7/camel-1")
    assert signed_area(p) == pytest.approx(shapely.Polygon(p).area, rel=1e-12)


def test_signed_area_broadcasts_over_frames():
    frames = np.stack([SQUARE, 2 * SQUARE, SQUARE[::-1]])
    np.testing.assert_allclose(signed_area(frames), [1.0, 4.0, -1.0])


def test_orient_ccw_reverses_clockwise_and_keeps_start():
    cw = SQUARE[::-1].copy()
    out = orient_ccw(cw)
    assert signed_area(out) > 0
    assert out[0].tolist() == cw[0].tolist()
    assert cw.tolist() == SQUARE[::-1].tolist()  # input untouched
    np.testing.assert_array_equal(orient_ccw(SQUARE), SQUARE)


def test_require_ccw_names_the_function_that_fixes_it():
    with pytest.raises(InputError, match="orient_ccw"):
        require_ccw(SQUARE[::-1], func="pipeline.decompose")


def test_extent_is_bounding_box_diagonal():
    assert extent(np.array([[0.0, 0.0], [3.0, 1.0], [1.0, 4.0]])) == pytest.approx(5.0)


@pytest.mark.parametrize(
    "bad, message",
    [([[0, 0], [1, 1]], "at least 3"), (np.zeros((4, 3)), "shape"), ([[0, 0], [1, np.nan], [0, 1]], "NaN")],
)
def test_check_points_rejects_bad_arrays(bad, message):
    with pytest.raises(InputError, match=message):
        check_points(bad)


@pytest.mark.parametrize(
    "bad, message",
    [
        ("a square", "got strings"),
        ([[0, 0], [1, 2, 3], [4, 5]], "ragged list"),
        (np.array([[0, 0], [1, 0], [0, 1]], dtype=complex), "got complex numbers"),
        (np.array([[0, 0], [1, 0], [0, 1]], dtype=bool), "got booleans"),
        (SQUARE * 1e160, "beyond the 1e\\+100"),
        (SQUARE * 1e300, "beyond the 1e\\+100"),
        (SQUARE * 1e-170, "too small to compute with"),
        (SQUARE * 1e-9 + 1e6, "too small to compute with"),  # a tiny shape far from the origin
    ],
)
def test_what_cannot_be_computed_is_refused_with_the_reason(bad, message):
    from pipeline import morph

    with pytest.raises(InputError, match=message):
        check_points(bad)
    with pytest.raises(InputError, match=message):  # and through the API, never NaN frames or raw numpy errors
        morph(bad, SQUARE, [0.0, 1.0], method="linear")


def test_coordinates_within_range_still_work():
    from pipeline import morph

    t = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    a = np.c_[np.cos(t), np.sin(t)]
    for scale in (1e-90, 1e90):
        f = morph(a * scale, 2 * a * scale, [0.0, 0.5, 1.0])
        assert np.all(np.isfinite(f))
        assert_contours_equal(f[-1], 2 * a * scale, rtol=1e-12)
