"""Compare the morph methods and the matchings with pipeline.metrics over shape pairs; prints the README's tables.

    python scripts/compare_methods.py                     # the 26 pairs of data/ (default)
    python scripts/compare_methods.py --heldout 60        # 60 random same-class MPEG-7 pairs
    python scripts/compare_methods.py --heldout 38 --cross-class
    python scripts/compare_methods.py --matches minx      # one matching only

Contours: the largest contour of each PNG (pipeline.contour); the source resampled to --points
(default 768) from its vertex of minimal x, the target's traced outline matched to it by each of
--matches (pipeline.correspond: minx, shift, elastic); --frames frames (default 101). --heldout
reads the original GIFs from data/mpeg7/full.tar.gz and never uses the images that are in data/
(numbers 1 to 3). "travel" is the median over pairs of how far a vertex moves once each frame's
best similarity is removed (pipeline.metrics.report), in RMS radii of the source.
"""

import argparse
import io
import tarfile
import time
from pathlib import Path

import numpy as np
from _shapes import DATA, data_pairs, dense_contour

import pipeline.metrics as metrics
from pipeline import MATCHES, METHODS, correspond, morph
from pipeline.contour import largest_contour
from pipeline.images import mask_from_pixels
from pipeline.sampling import resample


def heldout_pairs(count, *, cross_class, seed, n):
    """Random pairs of MPEG-7 images that are not in data/ (class members 4 and up)."""
    import imageio.v3 as iio

    with tarfile.open(DATA / "mpeg7" / "full.tar.gz") as tar:
        members = {Path(m.name).stem: m for m in tar.getmembers() if m.name.endswith(".gif")}
        by_class = {}
        for stem in members:
            cls, num = stem.rsplit("-", 1)
            if int(num) > 3:
                by_class.setdefault(cls, []).append(stem)
        classes = sorted(by_class)
        rng = np.random.default_rng(seed)
        out = []
        while len(out) < count:
            if cross_class:
                ca, cb = rng.choice(len(classes), 2, replace=False)
                a = rng.choice(sorted(by_class[classes[ca]]))
                b = rng.choice(sorted(by_class[classes[cb]]))
            else:
                names = sorted(by_class[classes[rng.integers(len(classes))]])
                a, b = rng.choice(names, 2, replace=False)
            pair = []
            for stem in (a, b):
                img = iio.imread(io.BytesIO(tar.extractfile(members[stem]).read()), index=0)
                pair.append(largest_contour(mask_from_pixels(img, name=stem)))
            out.append((a, b, resample(pair[0], n), pair[1]))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=768)
    ap.add_argument("--frames", type=int, default=101)
    ap.add_argument("--heldout", type=int, default=0, help="use this many random MPEG-7 pairs not in data/")
    ap.add_argument("--cross-class", action="store_true", help="held-out pairs from two different classes")
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--matches", default=",".join(MATCHES), help="comma-separated matchings (default: all)")
    ap.add_argument("--methods", default=",".join(METHODS), help="comma-separated methods (default: all)")
    ap.add_argument("--verbose", action="store_true", help="one line per pair")
    args = ap.parse_args()
    if args.heldout:
        pairs = heldout_pairs(args.heldout, cross_class=args.cross_class, seed=args.seed, n=args.points)
        what = f"{len(pairs)} held-out {'cross' if args.cross_class else 'same'}-class MPEG-7 pairs (seed {args.seed})"
    else:
        pairs = [(a.stem, b.stem, resample(dense_contour(a), args.points), dense_contour(b)) for a, b in data_pairs()]
        what = f"the {len(pairs)} pairs of data/"
    matches = [m for m in args.matches.split(",") if m]
    methods = [m for m in args.methods.split(",") if m]
    t = np.linspace(0, 1, args.frames)
    rows = {(k, m): [] for k in matches for m in methods}
    seconds = dict.fromkeys(rows, 0.0)
    for a, b, src, dense in pairs:
        line = []
        for k in matches:
            tgt = correspond(src, dense, match=k)
            for m in methods:
                start = time.perf_counter()
                frames = morph(src, tgt, t, method=m)
                seconds[k, m] += time.perf_counter() - start
                r = metrics.report(frames, src, tgt, t=t, closed=METHODS[m].closed)
                rows[k, m].append(r)
                line.append(f"{k}/{m}={r['self_intersecting_frames']}")
        if args.verbose:
            print(a, b, " ".join(line), flush=True)
    total = len(pairs) * args.frames
    print(f"\n{what}, {args.points} points, {args.frames} frames\n")
    print("| match | method | self-intersecting frames | pairs with any | worst closure gap | median area deviation "
          "| worst jump | worst extent | worst end error | median travel | morph seconds |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for (k, m), r in rows.items():
        bad = sum(x["self_intersecting_frames"] for x in r)
        print(
            f"| {k} | {m} | {bad} ({bad / total:.1%}) | {sum(x['self_intersecting_frames'] > 0 for x in r)} of {len(r)} "
            f"| {max(x['closure_gap'] for x in r):.3f} | {np.median([x['area_deviation'] for x in r]):.3f} "
            f"| {max(x['max_jump'] for x in r):.3f} | {max(x['extent_ratio'] for x in r):.2f} "
            f"| {max(x['end_error'] for x in r):.1e} | {np.median([x['travel'] for x in r]):.3f} | {seconds[k, m]:.1f} |"
        )


if __name__ == "__main__":
    main()
