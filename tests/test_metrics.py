import numpy as np
import pytest
from shapes import SQUARE, data_contour

from pipeline import morph
from pipeline.metrics import report

BOWTIE = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])


def test_report_on_a_linear_growth_has_the_expected_figures():
    """Square of side 1 to side 2 by linear interpolation: area (1 + t)^2 against the straight
    path 1 + 3t, largest gap 0.25 at t = 0.5, relative to the larger area 4."""
    t = np.linspace(0, 1, 11)
    frames = morph(SQUARE, 2 * SQUARE, t, method="linear")
    r = report(frames, SQUARE, 2 * SQUARE, t=t)
    assert r["frames"] == 11 and r["self_intersecting_frames"] == 0 and r["crossings"] == 0
    assert r["area_deviation"] == pytest.approx(0.25 / 4)
    assert r["end_error"] == pytest.approx(0.0)
    assert r["extent_ratio"] == pytest.approx(1.0)
    assert r["max_jump"] == pytest.approx(0.1 * np.sqrt(2) / (2 * np.sqrt(2)))
    assert r["closure_gap"] == 0.0


def test_report_measures_the_gap_of_open_chains():
    src, tgt = data_contour("mpeg7/bat-1", 192), data_contour("mpeg7/octopus-1", 192)
    t = np.linspace(0, 1, 5)
    chains = morph(src, tgt, t, method="intrinsic")
    r = report(chains, src, tgt, t=t, closed=False)
    size = np.hypot(*(np.concatenate([src, tgt]).max(0) - np.concatenate([src, tgt]).min(0)))
    expected = np.linalg.norm(chains[:, -1] - chains[:, 0], axis=1).max() / size
    assert r["closure_gap"] == pytest.approx(expected) and r["closure_gap"] > 0.01
    assert report(morph(src, tgt, t, method="intrinsic-affine"), src, tgt)["closure_gap"] == 0.0


def test_report_takes_frames_at_a_coarse_level():
    """A frame at level j is the finest frame subsampled: report compares it with the source and
    target subsampled the same way (it used to guess "open chain" from the vertex count)."""
    from pipeline import MRMorph

    src, tgt = data_contour("mpeg7/bat-1", 192), data_contour("mpeg7/bird-1", 192)
    t = np.linspace(0, 1, 9)
    m = MRMorph(src, tgt)
    r = report(m.frames(t, level=3), src, tgt, t=t)
    assert r["end_error"] < 1e-9 and r["closure_gap"] == 0.0 and r["frames"] == 9
    chains = morph(src, tgt, t, method="intrinsic", level=3)  # 24 + 1 points
    assert report(chains, src, tgt, t=t, closed=False)["end_error"] < 1e-9
    with pytest.raises(ValueError, match="no level"):
        report(m.frames(t)[:, :100], src, tgt)
