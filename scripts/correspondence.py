"""How close each matching brings a shape's copy to the shape itself; prints the README's figures.

    python scripts/correspondence.py [--points 768]

Three kinds of copy, each morphed back to its source by the MR morph (21 frames) after
``pipeline.correspond`` with every matching; the figure is the worst frame's Procrustes distance
from the source (``pipeline.procrustes_distance``: 0 = the same shape moved, turned, scaled):

* similarity copies of held-out MPEG-7 shapes (images 4 and up of data/mpeg7/full.tar.gz): a
  random rotation, scale 0.5 to 2 and translation, started at the copy's own minimal-x vertex;
* the same shapes sampled by a smooth monotone warp of their arc length (local speed 0.4 to 1.6)
  and moved likewise: no cyclic shift can undo that;
* images of data/ and their copies turned by Pillow (``rotate(angle, expand=True)``) by 30, 90
  and 180 degrees, through the whole pipeline (raster noise included).
"""

import argparse
import io
import sys
import tarfile
import tempfile
from pathlib import Path

import numpy as np
from _shapes import DATA

from pipeline import MATCHES, MRMorph, correspond, procrustes_distance
from pipeline.contour import largest_contour
from pipeline.geometry import start_at_min_x
from pipeline.images import mask_from_pixels
from pipeline.sampling import points_at, resample
from pipeline.shapes import prepare_shapes

T = np.linspace(0, 1, 21)
HELD_OUT = ["horse-7", "camel-5", "elephant-4", "lizzard-9", "octopus-6", "bird-11", "deer-8", "dog-12"]
IMAGES = ["mpeg7/horse-1", "mpeg7/camel-1", "maps/italy", "mpeg7/bat-1", "mpeg7/lizzard-1"]


def worst(source, target):
    return float(procrustes_distance(MRMorph(source, target).frames(T), source).max())


def moved(points, rng):
    a = rng.uniform(-np.pi, np.pi)
    rot = np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
    return start_at_min_x(rng.uniform(0.5, 2) * points @ rot + rng.uniform(-300, 300, 2))


def warped(points, rng, speed=0.6):
    n, waves, phase = len(points), int(rng.integers(1, 4)), rng.uniform(0, 2 * np.pi)
    u = np.arange(n) / n
    return points_at(points, u + speed * (np.sin(2 * np.pi * waves * u + phase) - np.sin(phase)) / (2 * np.pi * waves)
                     + rng.uniform())


def held_out(n):
    import imageio.v3 as iio

    with tarfile.open(DATA / "mpeg7" / "full.tar.gz") as tar:
        for stem in HELD_OUT:
            data = tar.extractfile(f"MPEG7_CE-Shape-1/{stem}.gif").read()
            yield stem, resample(largest_contour(mask_from_pixels(iio.imread(io.BytesIO(data), index=0))), n)


def table(title, rows):
    print(f"\n{title}\n")
    print("| shape | " + " | ".join(MATCHES) + " |")
    print("|---" * (len(MATCHES) + 1) + "|")
    for name, values in rows:
        print(f"| {name} | " + " | ".join(f"{v:.4f}" for v in values) + " |")
    arr = np.array([v for _, v in rows])
    print("| median | " + " | ".join(f"{v:.4f}" for v in np.median(arr, axis=0)) + " |")
    print("| worst | " + " | ".join(f"{v:.4f}" for v in arr.max(axis=0)) + " |")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=768)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    shapes = list(held_out(args.points))
    table("Similarity copies of held-out shapes (worst frame's Procrustes distance)",
          [(stem, [worst(src, correspond(src, moved(src, rng), match=m)) for m in MATCHES]) for stem, src in shapes])
    rows = []
    for stem, src in shapes:
        tgt = moved(warped(src, rng), rng)
        rows.append((stem, [worst(src, correspond(src, tgt, match=m)) for m in MATCHES]))
    table("Warped copies (arc-length speed 0.4 to 1.6), moved", rows)
    from PIL import Image

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in IMAGES:
            for angle in (30, 90, 180):
                turned = Path(tmp) / "turned.png"
                with Image.open(DATA / f"{name}.png") as im:
                    im.convert("L").rotate(angle, expand=True).save(turned)
                values = []
                for m in MATCHES:
                    shapes_, _ = prepare_shapes([DATA / f"{name}.png", turned], match=m)
                    values.append(worst(shapes_[0].points, shapes_[1].points))
                rows.append((f"{name} turned {angle}", values))
                print(".", end="", file=sys.stderr, flush=True)
    table("Images and their copies turned by Pillow, default resolution, through prepare_shapes", rows)


if __name__ == "__main__":
    main()
