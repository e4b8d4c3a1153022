"""Helpers shared by the scripts: a plain largest-contour extraction of the PNGs in data/."""

from pathlib import Path

import cv2

from pipeline.contour import largest_contour
from pipeline.resample import resample

DATA = Path(__file__).resolve().parent.parent / "data"


def contour(path, n):
    """Largest contour of a white-on-black PNG, resampled to n points from its minimal-x vertex."""
    img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise ValueError(f"{path}: cannot read")
    return resample(largest_contour(img > 127), n)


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
