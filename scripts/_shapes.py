"""Helpers shared by the scripts: the shapes of data/ and the pairs the README's tables use."""

from pathlib import Path

from pipeline import load_contour
from pipeline.contour import largest_contour
from pipeline.images import read_mask

DATA = Path(__file__).resolve().parent.parent / "data"


def contour(path, n):
    """The contour of an image, resampled to n = 3 * 2**k points from its minimal-x vertex."""
    return load_contour(path, points=n)


def dense_contour(path):
    """The traced outline of an image (marching squares, from its minimal-x vertex), not resampled:
    what the pipeline hands to pipeline.correspond as the target."""
    return largest_contour(read_mask(path))


def data_pairs():
    """The pairs the README's table uses: each MPEG-7 class (image 1 -> its other image) and the maps in a ring."""
    mpeg = sorted((DATA / "mpeg7").glob("*.png"))
    by_class = {}
    for p in mpeg:
        by_class.setdefault(p.stem.rsplit("-", 1)[0], []).append(p)
    pairs = [tuple(v[:2]) for v in by_class.values() if len(v) >= 2]
    maps = sorted((DATA / "maps").glob("*.png"))
    pairs += [(maps[i], maps[(i + 1) % len(maps)]) for i in range(len(maps))]
    return pairs
