"""Throughput of pipeline.morph against linear interpolation, measured in the same run.

    python scripts/bench_core.py [--frames 101] [--repeat 5]

For N in {3*2**8, 3*2**10, 3*2**12} points and T frames, times the MR morph (preparation: both
decompositions, the coarse-vertex search and the detail paths; and the frames themselves) and
linear vertex interpolation of the same two contours, best of --repeat runs, and prints a
Markdown table: vertex-frames per second and the ratio mr / linear.

Then the correspondence stage (pipeline.correspond) on the same contours: the shift matching
against the same search done directly in plain numpy (one complex dot product per shift), and
the elastic matching, whose time does not depend on N beyond sampling the two curves.
"""

import argparse
import time
from pathlib import Path

import numpy as np

from pipeline import MRMorph, correspond, load_contour, morph

DATA = Path(__file__).resolve().parent.parent / "data"


def contour(name, n):
    return load_contour(DATA / name, points=n)


def best_of(repeat, fn, *args, **kwargs):
    """The shortest of ``repeat`` runs of ``fn(*args, **kwargs)``, in seconds."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn(*args, **kwargs)
        times.append(time.perf_counter() - start)
    return min(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=101)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    t = np.linspace(0, 1, args.frames)
    print(f"France -> Germany, T = {args.frames} frames, best of {args.repeat}\n")
    print("| N | linear (s) | mr total (s) | mr prepare (s) | mr frames (s) | linear Mvf/s | mr Mvf/s | mr / linear |")
    print("|---|---|---|---|---|---|---|---|")
    for n in (3 * 2**8, 3 * 2**10, 3 * 2**12):
        src, tgt = contour("maps/france.png", n), contour("maps/germany.png", n)
        lin = best_of(args.repeat, morph, src, tgt, t, method="linear")
        prep = best_of(args.repeat, MRMorph, src, tgt)
        frames = best_of(args.repeat, MRMorph(src, tgt).frames, t)
        total = best_of(args.repeat, morph, src, tgt, t)
        vf = n * args.frames / 1e6
        print(f"| {n} | {lin:.4f} | {total:.4f} | {prep:.4f} | {frames:.4f} | {vf / lin:.1f} | {vf / total:.1f} "
              f"| {total / lin:.1f} |")
    print("\nCorrespondence (pipeline.correspond), same contours, best of", args.repeat, "\n")
    print("| N | shift (ms) | direct numpy search (ms) | direct / shift | elastic (ms) |")
    print("|---|---|---|---|---|")
    for n in (3 * 2**8, 3 * 2**10, 3 * 2**12):
        src, tgt = contour("maps/france.png", n), contour("maps/germany.png", n)
        shift = best_of(args.repeat, correspond, src, tgt, match="shift")
        direct = best_of(max(1, args.repeat // 2), direct_search, src, tgt)
        elastic = best_of(args.repeat, correspond, src, tgt, match="elastic")
        print(f"| {n} | {1e3 * shift:.2f} | {1e3 * direct:.1f} | {direct / shift:.0f} | {1e3 * elastic:.0f} |")


def direct_search(src, tgt):
    """The best shift by brute force: the similarity fit of every cyclic shift, one dot product each."""
    z = src[:, 0] + 1j * src[:, 1]
    w = tgt[:, 0] + 1j * tgt[:, 1]
    z, w = z - z.mean(), w - w.mean()
    fit = [abs(np.vdot(np.roll(w, -s), z)) for s in range(len(z))]
    return int(np.argmax(fit))


if __name__ == "__main__":
    main()
