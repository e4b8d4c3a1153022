"""Every morph method by its name: :func:`morph`, :func:`morph_sequence` and the :func:`morpher` behind them.

Contour convention: ``points : ndarray of shape (N, 2), float64``, (x, y), closed, last vertex
not repeated, counterclockwise; source and target correspond vertex by vertex, and frames come as
``t.shape + (M, 2)``: vertex k of every frame is vertex k of source and target.

The methods are those of :data:`pipeline.choices.METHODS`: ``"mr"`` (the MR morph, made robust:
:class:`pipeline.MRMorph`), ``"mr-plain"`` (the MR morph alone) and the baselines of
:mod:`pipeline.baselines`. The morph of any of them is prepared once for any times and levels by
:func:`morpher`, which the pipeline, the sweeps and :func:`morph` all use.
"""

import numpy as np

from .baselines import Baseline
from .choices import METHODS, check_choice
from .errors import InputError
from .geometry import check_times
from .mr import MRMorph

__all__ = ["morph", "morph_sequence", "morpher"]


def morpher(method, source, target, *, coarse=3, settle=True):
    """The morph of ``method`` between two contours, prepared once: ``frames(t, level=...)``.

    An :class:`pipeline.MRMorph` for ``'mr'`` and ``'mr-plain'`` (``settle=False``: the robust
    morph's last check is left for its ``settle()``), a :class:`pipeline.baselines.Baseline` for
    the others; both have ``frames``, ``shift`` and ``path`` (None for a baseline), ``settle()``
    and ``same_frames()``.
    """
    spec = METHODS[check_choice("method", method)]
    if spec.multires:
        return MRMorph(source, target, coarse=coarse, robust=spec.robust, settle=settle or not spec.robust)
    return Baseline(method, source, target, coarse=coarse)


def morph(source, target, t, *, method="mr", level=None, coarse=3):
    """Morph ``source`` into ``target``: the frames at times ``t``, all computed together.

    Parameters
    ----------
    source, target : ndarray of shape (N, 2), float64
        Counterclockwise contours corresponding vertex by vertex; ``N = coarse * 2**n`` for
        the MR morph or whenever ``level`` is given.
    t : float or ndarray of shape (T,)
        Times in [0, 1].
    method : str, keyword-only
        One of :data:`pipeline.METHODS`: ``'mr'`` (default), ``'mr-plain'``, ``'linear'``,
        ``'intrinsic'``, ``'intrinsic-affine'``, ``'intrinsic-tweak'``.
    level : int, optional, keyword-only
        Level of detail of the frames, M = ``coarse * 2**level`` vertices (finest when None). For
        the baselines this subsamples every ``2**(n - level)``-th vertex.
    coarse : int, keyword-only
        Number of coarse vertices D.

    Returns
    -------
    frames : ndarray of shape ``t.shape + (M, 2)``, float64
        ``M = N`` (or ``coarse * 2**level``); ``M = N + 1`` for ``'intrinsic'``, whose frames are
        open chains.

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    >>> a, b = np.c_[np.cos(t), np.sin(t)], np.c_[2 * np.cos(t), np.sin(t)]
    >>> morph(a, b, [0.0, 0.5, 1.0]).shape
    (3, 24, 2)
    >>> morph(a, b, 0.5, method="linear", level=1).shape
    (6, 2)
    >>> morph(a, b, 0.5, method="cubic")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pipeline.errors.InputError: 'cubic' is not a valid method, must be one of 'mr', 'mr-plain', 'linear', ...
    """
    check_choice("method", method)
    t = check_times(t)
    return morpher(method, source, target, coarse=coarse).frames(t, level=level)


def morph_sequence(keyframes, frames_per_transition, **options):
    """Morph through a sequence of key shapes (the paper's crocodile - hedgehog - sea horse).

    Parameters
    ----------
    keyframes : sequence of ndarray of shape (N, 2), float64
        Two or more contours with the same N, corresponding vertex by vertex.
    frames_per_transition : int
        Frames from one key to the next (the key itself included, the next one not).
    **options
        Passed to :func:`morph` (``method``, ``level``, ``coarse``).

    Returns
    -------
    frames : ndarray of shape ((K - 1) * frames_per_transition + 1, M, 2), float64
        Frame ``i * frames_per_transition`` is key i exactly: the sequence is continuous at the keys.

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    >>> keys = [np.c_[s * np.cos(t), np.sin(t)] for s in (1, 2, 3)]
    >>> morph_sequence(keys, 10).shape
    (21, 24, 2)
    """
    keys = list(keyframes)
    if len(keys) < 2:
        raise InputError(f"a sequence needs at least 2 key shapes, got {len(keys)}")
    f = frames_per_transition
    if not isinstance(f, (int, np.integer)) or f < 1:
        raise InputError(f"frames_per_transition must be a positive integer, got {f!r}")
    t = np.arange(f) / f
    parts = [morph(a, b, t, **options) for a, b in zip(keys[:-1], keys[1:])]
    parts.append(morph(keys[-2], keys[-1], np.array([1.0]), **options))
    return np.concatenate(parts, axis=0)
