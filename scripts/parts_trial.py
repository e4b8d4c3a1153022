"""The trial of ``--parts all`` on glyphs and maps: every frame valid, the ends exact, no jumps, the inputs covered.

    python scripts/parts_trial.py                      # glyphs (consecutive + 50 random pairs) and maps (56 pairs)
    python scripts/parts_trial.py --set glyphs --random 10
    python scripts/parts_trial.py --pair data/parts/glyphs/upper_A.png data/parts/glyphs/upper_B.png

Each pair runs through the command's own function (``pipeline.morph_images`` with ``parts='all'``,
101 frames, ``--curves``), and the curves are checked here, by means independent of the package:

* **valid**: every frame's MultiPolygon, built here from ``rings`` and ``ring_parent`` (rings of zero
  area left out), is valid for GEOS (``shapely.is_valid``);
* **ends**: every vertex of the first frame lies on an outline that OpenCV traces in the source
  mask (RETR_CCOMP, within 0.75 px: OpenCV's outline runs through pixel centres, ours through the
  pixel edges' midpoints), and the same for the last frame and the target;
* **jump**: no vertex moves more than 2% of the size (the diagonal of the larger bounding box)
  between two consecutive frames;
* **IoU**: the first and last frames, filled after ``to_pixels`` in the picture, overlap the input
  masks brought into the picture by the same map with IoU >= 0.97 (the view zooms out when frames
  would leave the images: the picture is then smaller than the masks, and so is the IoU);
* **holes**: every hole that OpenCV finds of at least 0.1% of the largest part is empty in those pictures
  (a point well inside it, its pole, is background).

Prints one line per pair and a summary table (markdown).
"""

import argparse
import random
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import shapely
from shapely.ops import polylabel

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from pipeline import morph_images  # noqa: E402
from pipeline.coverage import fill_coverage  # noqa: E402
from pipeline.images import read_mask  # noqa: E402

GLYPHS = ROOT / "data" / "parts" / "glyphs"
MAPS = ROOT / "data" / "parts" / "maps"
#: The glyph list, in the order of data/parts/README.md.
GLYPH_ORDER = ["0", "1", "2", "3", "4", "5", "6", "7", "8", "9", "a", "b", "d", "e", "g", "i", "j", "o", "p", "q",
               "u0021", "u0025", "u0026", "u003a", "u003b", "u003f", "u0040", "upper_A", "upper_B", "upper_D",
               "upper_O", "upper_P", "upper_Q", "upper_R"]


def _opencv_rings(mask):
    """OpenCV's outer rings and holes of a mask, with their areas (an independent tracer)."""
    contours, hierarchy = cv2.findContours(mask.astype(np.uint8), cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    outer, holes = [], []
    for c, h in zip(contours, hierarchy[0]):
        (holes if h[3] >= 0 else outer).append(c[:, 0, :].astype(np.float64))
    return outer, holes


def _polygons(frame, rings, parent):
    pieces = [frame[a:b] for a, b in zip(rings[:-1], rings[1:])]
    alive = [len(p) >= 3 and shapely.Polygon(p).area > 0 for p in pieces]
    return shapely.MultiPolygon([
        shapely.Polygon(pieces[p], [pieces[h] for h in np.flatnonzero(parent == p) if alive[h]])
        for p in np.flatnonzero(parent < 0) if alive[p]])


def _on_outline(frame, rings, mask):
    """The largest distance of a vertex of a ring of non-zero area to OpenCV's outline of the mask."""
    outer, holes = _opencv_rings(mask)
    lines = shapely.MultiLineString([np.vstack([c, c[:1]]) for c in outer + holes if len(c) >= 2])
    alive = [k for k, (a, b) in enumerate(zip(rings[:-1], rings[1:])) if shapely.Polygon(frame[a:b]).area > 0]
    pts = np.concatenate([frame[rings[k] : rings[k + 1]] for k in alive])
    return float(shapely.distance(shapely.points(pts), lines).max())


def _iou_and_holes(frame, rings, affine, mask, size):
    """IoU of the frame drawn in the picture with the mask brought into the picture by the same map,
    and how many of the mask's holes the picture fills."""
    xy = frame @ affine[:, :2].T + affine[:, 2]
    drawn = fill_coverage(xy, size[0], size[1], rings=rings) >= 128
    # the pixel (r, c) of the mask covers [c - 0.5, c + 0.5]: the map of pixel centres is the affine itself
    warped = cv2.warpAffine(mask.astype(np.float32), affine, size, flags=cv2.INTER_LINEAR) >= 0.5
    iou = (drawn & warped).sum() / max((drawn | warped).sum(), 1)
    outer, holes = _opencv_rings(mask)
    largest = max(cv2.contourArea(c.astype(np.float32)) for c in outer)
    missed = 0
    for h in holes:
        if cv2.contourArea(h.astype(np.float32)) < 1e-3 * largest or len(h) < 4:
            continue
        p = polylabel(shapely.Polygon(h).buffer(0), tolerance=0.5)
        c, r = np.rint(affine[:, :2] @ [p.x, p.y] + affine[:, 2]).astype(int)
        missed += bool(drawn[r, c])
    return float(iou), missed


def trial(a, b, *, frames=101, folder):
    ma, mb = read_mask(a), read_mask(b)
    curves = Path(folder) / "c.npz"
    start = time.perf_counter()
    result = morph_images([a, b], Path(folder) / "m.gif", parts="all", frames=frames - 1, curves=curves)
    seconds = time.perf_counter() - start
    d = np.load(curves)
    points, rings, parent, affine = d["points"], d["rings"], d["ring_parent"], d["to_pixels"]
    valid = sum(_polygons(f, rings, parent).is_valid for f in points)
    span = max(np.hypot(*np.ptp(np.argwhere(m), axis=0)) for m in (ma, mb))
    jump = float(np.hypot(*np.diff(points, axis=0).transpose(2, 0, 1)).max() / span)
    ends = max(_on_outline(points[0], rings, ma), _on_outline(points[-1], rings, mb))
    size = tuple(result["size"])
    (iou_a, miss_a), (iou_b, miss_b) = (_iou_and_holes(points[i], rings, affine, m, size) for i, m in ((0, ma), (-1, mb)))
    return {"pair": f"{Path(a).stem} -> {Path(b).stem}", "rings": len(rings) - 1, "frames": len(points),
            "valid": valid, "ends": ends, "jump": jump, "iou": min(iou_a, iou_b), "missed": miss_a + miss_b,
            "seconds": seconds, "notes": len(result["notes"])}


def _ok(r):
    return r["valid"] == r["frames"] and r["ends"] <= 0.75 and r["jump"] <= 0.02 and r["iou"] >= 0.97 and not r["missed"]


def pairs_of(which, count, seed):
    out = []
    if which in ("glyphs", "all"):
        names = [GLYPHS / f"{n}.png" for n in GLYPH_ORDER]
        out += list(zip(names[:-1], names[1:]))
        rng = random.Random(seed)
        out += [tuple(rng.sample(names, 2)) for _ in range(count)]
    if which in ("maps", "all"):
        maps = sorted(MAPS.glob("*.png"))
        out += [(a, b) for a in maps for b in maps if a != b]
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--set", choices=["glyphs", "maps", "all"], default="all")
    p.add_argument("--random", type=int, default=50, help="random glyph pairs besides the consecutive ones")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--pair", nargs=2, metavar="IMAGE")
    args = p.parse_args(argv)
    pairs = [tuple(args.pair)] if args.pair else pairs_of(args.set, args.random, args.seed)
    results = []
    with tempfile.TemporaryDirectory() as folder:
        for a, b in pairs:
            r = trial(str(a), str(b), folder=folder)
            results.append(r)
            print(f"{'ok ' if _ok(r) else 'BAD'} {r['pair']}: {r['rings']} rings, valid {r['valid']}/{r['frames']}, "
                  f"ends {r['ends']:.2f} px, jump {100 * r['jump']:.2f}%, IoU {r['iou']:.4f}, holes missed {r['missed']}, "
                  f"{r['seconds']:.1f} s", flush=True)
    bad = [r for r in results if not _ok(r)]
    print("\n| pairs | all frames valid | ends on the outline | jump <= 2% | IoU >= 0.97 | holes shown | worst jump | "
          "worst IoU | median s |")
    print("|---|---|---|---|---|---|---|---|---|")
    n = len(results)
    print(f"| {n} | {sum(r['valid'] == r['frames'] for r in results)} | {sum(r['ends'] <= 0.75 for r in results)} | "
          f"{sum(r['jump'] <= 0.02 for r in results)} | {sum(r['iou'] >= 0.97 for r in results)} | "
          f"{sum(not r['missed'] for r in results)} | {100 * max(r['jump'] for r in results):.2f}% | "
          f"{min(r['iou'] for r in results):.4f} | {np.median([r['seconds'] for r in results]):.1f} |")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
