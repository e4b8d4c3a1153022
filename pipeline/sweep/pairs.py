"""Which pairs a sweep morphs: images from files, folders and patterns; pairs drawn without repeats.

Pairs are unordered unless ``ordered`` (``a, b`` and ``b, a`` are then two pairs), and every path
is made absolute once, so that ``data/x.png`` and its absolute path are one image and workers
anywhere read the same file.
"""

import csv
import glob
import io
import os
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..images import IMAGE_SUFFIXES

__all__ = ["find_images", "make_pairs", "absolute"]


def absolute(path):
    """An absolute path without resolving links (a link loop stays a path that fails to read)."""
    return Path(os.path.abspath(path))


def find_images(items):
    """Image files from files, folders (their images, sorted) and glob patterns, in order, once each, absolute."""
    out, seen = [], set()
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(q for q in p.iterdir() if q.suffix.lower() in IMAGE_SUFFIXES)
        elif p.exists() or p.is_symlink():
            found = [p]
        else:
            found = sorted(Path(q) for q in glob.glob(str(item)) if Path(q).suffix.lower() in IMAGE_SUFFIXES)
            if not found:
                raise InputError(f"{item}: no such file, folder or pattern")
        for q in map(absolute, found):
            if q not in seen:
                seen.add(q)
                out.append(q)
    return out


def _decode_pairs(index, n, ordered):
    """Pair number ``index`` (array) of the n images: ordered pairs (i != j), or unordered ones (i < j)."""
    if ordered:
        i, j = np.divmod(index, n - 1)
        return i, j + (j >= i)
    starts = np.cumsum(np.r_[0, np.arange(n - 1, 0, -1)])  # first pair index of each row i
    i = np.searchsorted(starts, index, side="right") - 1
    return i, index - starts[i] + i + 1


def make_pairs(images, spec="consecutive", *, ordered=False):
    """Pairs of images, none twice: ``'all'``, ``'consecutive'``, ``'random:K'`` (``random:K:SEED``) or a CSV file.

    Pairs are unordered (``(a, b)`` and ``(b, a)`` are the same pair) unless ``ordered``. A CSV
    file has two columns (source, target; a header line is allowed), paths relative to the file;
    a pair listed twice is kept once.

    Examples
    --------
    >>> make_pairs(["a", "b", "c"], "all")
    [('a', 'b'), ('a', 'c'), ('b', 'c')]
    >>> make_pairs(["a", "b", "c"], "consecutive")
    [('a', 'b'), ('b', 'c')]
    >>> sorted(make_pairs(["a", "b", "c"], "random:3"))
    [('a', 'b'), ('a', 'c'), ('b', 'c')]
    """
    images = list(images)
    n = len(images)
    if spec == "all":
        return [(a, b) for i, a in enumerate(images) for j, b in enumerate(images) if (i != j if ordered else i < j)]
    if spec == "consecutive":
        return list(zip(images[:-1], images[1:]))
    if str(spec).startswith("random:"):
        parts = str(spec).split(":")
        try:
            k = int(parts[1])
            seed = int(parts[2]) if len(parts) > 2 else 0
            if len(parts) > 3:
                raise ValueError
        except (ValueError, IndexError):
            raise InputError(f"{spec!r} is not a valid pair choice, use random:K or random:K:SEED") from None
        total = n * (n - 1) // (1 if ordered else 2)
        if n < 2 or k < 1:
            raise InputError(f"{spec!r} needs at least 2 images and K >= 1")
        if k > total:
            raise InputError(f"{spec!r} asks for {k} pairs, but {n} images give only {total} {'ordered ' * ordered}pairs")
        index = np.random.default_rng(seed).choice(total, size=k, replace=False)
        i, j = _decode_pairs(index, n, ordered)
        return [(images[a], images[b]) for a, b in zip(i.tolist(), j.tolist())]
    path = Path(spec)
    if path.suffix.lower() == ".csv":
        if not path.is_file():
            raise InputError(f"{path}: no such file")
        rows = [r for r in csv.reader(io.StringIO(path.read_text())) if r and not r[0].startswith("#")]
        if rows and rows[0][:2] == ["source", "target"]:
            rows = rows[1:]
        if any(len(r) < 2 for r in rows):
            raise InputError(f"{path}: every line needs two columns, source and target")
        pairs, seen = [], set()
        for r in rows:
            a, b = absolute(path.parent / r[0].strip()), absolute(path.parent / r[1].strip())
            key = (a, b) if ordered else tuple(sorted((a, b)))
            if key not in seen:
                seen.add(key)
                pairs.append((a, b))
        return pairs
    raise InputError(f"{spec!r} is not a valid pair choice, must be one of 'all', 'consecutive', 'random:K' or a .csv file")
