"""Every method by its name: ends exact, baselines, sequences, broadcasting, bad input."""

import numpy as np
import pytest
from shapes import data_contour, star

from pipeline import METHODS, InputError, extent, morph, morph_sequence
from pipeline.testing import assert_contours_equal

T101 = np.linspace(0, 1, 101)


@pytest.mark.parametrize("method", METHODS)
def test_every_method_starts_at_source_and_ends_at_target(data_pair, method):
    src, tgt = data_pair
    f = morph(src, tgt, np.array([0.0, 1.0]), method=method)
    n = len(src)
    assert f.shape == (2, n + (method == "intrinsic"), 2)
    assert_contours_equal(f[0, :n], src, rtol=1e-9)
    assert_contours_equal(f[1, :n], tgt, rtol=1e-9)



def test_baseline_intrinsic_is_open_and_its_closings_close():
    src, tgt = data_contour("mpeg7/deer-1", 384), data_contour("mpeg7/horse-1", 384)
    t = np.array([0.5])
    chain = morph(src, tgt, t, method="intrinsic")[0]
    gap = np.linalg.norm(chain[-1] - chain[0])
    assert chain.shape == (385, 2) and gap > 1.0  # the open chain misses its start
    affine = morph(src, tgt, t, method="intrinsic-affine")[0]
    k = np.arange(384)[:, None] / 384
    np.testing.assert_allclose(affine, chain[:-1] - k * (chain[-1] - chain[0]), atol=1e-9)
    tweak = morph(src, tgt, t, method="intrinsic-tweak")[0]
    # edge tweaking changes lengths only: every edge keeps the direction of the open chain's edge
    e_chain = np.diff(chain, axis=0)
    e_tweak = np.roll(tweak, -1, axis=0) - tweak
    cross = e_chain[:, 0] * e_tweak[:, 1] - e_chain[:, 1] * e_tweak[:, 0]
    np.testing.assert_allclose(cross, 0, atol=1e-6 * np.linalg.norm(e_chain, axis=1).max() ** 2)
    assert np.abs(np.linalg.norm(e_tweak, axis=1) - np.linalg.norm(e_chain, axis=1)).sum() < 2 * gap



def test_baseline_levels_subsample():
    src, tgt = star(96), star(96, phase=1.0)
    full = morph(src, tgt, T101[:3], method="linear")
    np.testing.assert_array_equal(morph(src, tgt, T101[:3], method="linear", level=2), full[:, ::8])
    assert morph(src, tgt, T101[:3], method="intrinsic", level=2).shape == (3, 13, 2)



def test_sequence_is_continuous_at_the_keys():
    keys = [data_contour(f"mpeg7/{n}", 384) for n in ("bat-1", "bird-1", "ray-1")]
    f = morph_sequence(keys, 20)
    assert f.shape == (41, 384, 2)
    for i, key in enumerate(keys):
        assert_contours_equal(f[20 * i], key, rtol=1e-9)
    step = np.hypot(*np.diff(f, axis=0).transpose(2, 0, 1)).max()
    assert step < 0.1 * extent(np.concatenate(keys))



def test_frames_broadcast_over_time_shapes():
    src, tgt = star(48), star(48, depth=0.1)
    assert morph(src, tgt, 0.3).shape == (48, 2)
    assert morph(src, tgt, np.zeros((2, 3))).shape == (2, 3, 48, 2)



def test_inputs_are_not_modified():
    src, tgt = star(48), star(48, depth=0.1)
    before = src.copy(), tgt.copy()
    for method in METHODS:
        morph(src, tgt, T101, method=method)
    np.testing.assert_array_equal(src, before[0])
    np.testing.assert_array_equal(tgt, before[1])



@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"method": "cubic"}, "'cubic' is not a valid method, must be one of 'mr', 'mr-plain', 'linear'"),
        ({"level": 9}, "level must be an integer from 0 to 4"),
        ({"coarse": 4}, "not coarse \\* 2\\*\\*n"),
    ],
)
def test_bad_options_are_clear_errors(kwargs, message):
    with pytest.raises(InputError, match=message):
        morph(star(48), star(48, depth=0.1), T101, **kwargs)



def test_bad_inputs_are_clear_errors():
    with pytest.raises(InputError, match="same number of vertices"):
        morph(star(48), star(96), T101)
    with pytest.raises(InputError, match="between 0 and 1"):
        morph(star(48), star(48), [0.0, 1.5])
    with pytest.raises(InputError, match="orient_ccw"):
        morph(star(48), star(48)[::-1], T101)
    with pytest.raises(InputError, match="at least 2 key shapes"):
        morph_sequence([star(48)], 10)
