"""Assertions for tests of code that produces contours (``ndarray (N, 2)``, last vertex not repeated)."""

import numpy as np

__all__ = ["assert_contours_equal"]


def assert_contours_equal(actual, expected, *, atol=0.0, rtol=0.0, cyclic=False):
    """Assert that two contours (or stacks of frames) are equal within ``atol + rtol * size``.

    Parameters
    ----------
    actual, expected : array_like of shape (..., N, 2)
    atol : float, keyword-only
        Absolute tolerance on each vertex's distance.
    rtol : float, keyword-only
        Tolerance relative to the bounding-box diagonal of ``expected``.
    cyclic : bool, keyword-only
        Accept any cyclic shift of the vertices (same order).

    Examples
    --------
    >>> sq = np.array([[0., 0.], [1., 0.], [1., 1.], [0., 1.]])
    >>> assert_contours_equal(np.roll(sq, 1, axis=0), sq, cyclic=True)
    """
    __tracebackhide__ = True
    a = np.asarray(actual, dtype=np.float64)
    b = np.asarray(expected, dtype=np.float64)
    if a.shape != b.shape:
        raise AssertionError(f"contours differ in shape: {a.shape} and {b.shape}")
    span = b.reshape(-1, 2).max(axis=0) - b.reshape(-1, 2).min(axis=0)
    tol = atol + rtol * float(np.hypot(*span))
    shifts = range(a.shape[-2]) if cyclic else [0]
    best = None
    for s in shifts:
        err = float(np.hypot(*(np.roll(a, -s, axis=-2) - b).reshape(-1, 2).T).max(initial=0.0))
        if err <= tol:
            return
        best = err if best is None else min(best, err)
    raise AssertionError(f"contours differ by up to {best:.3g}, more than the tolerance {tol:.3g}")
