"""Time and memory of the whole pipeline against the encoder alone, measured in the same run.

    python scripts/bench_pipeline.py [--frames 120] [--memory-frames 2000]

France to Germany at 8192 points with 4 coarse vertices (``--points 8192 --coarse 4``), 120
frames at 1024 x 1024, to MP4 and to GIF. Each measurement runs in a fresh Python process, so
that its peak resident memory (``ru_maxrss``) is its own:

* ``pipeline``: ``pipeline.morph_images``; seconds per stage (read, contour, resample, morph,
  render, encode; rendering runs in a thread beside encoding, so the stages add up to more than
  the wall time) and the wall time;
* ``encoder alone``: the same frames, rendered beforehand and kept in memory, written with the
  same writer; only the writing is timed.

Then one long run (``--memory-frames``, default 2000 frames) of each format checks that peak
memory does not grow with the number of frames, and the default run (``mrmorph`` with no
arguments: France to Germany, 6144 points, 61 frames to GIF) is timed with each ``--match``,
best of ``--repeat`` fresh processes. Prints Markdown tables.
"""

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAIR = [str(ROOT / "data" / "maps" / "france.png"), str(ROOT / "data" / "maps" / "germany.png")]


def child(kind, fmt, frames, out):
    import numpy as np

    import pipeline
    from pipeline.io import open_writer
    from pipeline.render import Canvas, rasterize

    if kind == "pipeline":
        start = time.perf_counter()
        r = pipeline.morph_images(PAIR, out, points=8192, coarse=4, frames=frames - 1)
        wall = time.perf_counter() - start
        result = {"wall": wall, "seconds": r["seconds"], "frames": r["frames"]}
    else:
        a = pipeline.load_contour(PAIR[0], points=8192, coarse=4)
        b = pipeline.load_contour(PAIR[1], points=8192, coarse=4)
        images = [rasterize(f, Canvas(1024, 1024)) for f in pipeline.morph(a, b, np.linspace(0, 1, frames), coarse=4)]
        start = time.perf_counter()
        with open_writer(out) as w:
            for im in images:
                w.append(im)
        result = {"wall": time.perf_counter() - start, "frames": len(images)}
    result["rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    result["children_rss_mb"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    result["bytes"] = Path(out).stat().st_size
    print(json.dumps(result))


def run(kind, fmt, frames):
    with tempfile.TemporaryDirectory() as d:
        out = str(Path(d) / f"bench.{fmt}")
        p = subprocess.run([sys.executable, __file__, "--child", kind, fmt, str(frames), out],
                           capture_output=True, text=True, check=True)
        return json.loads(p.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--memory-frames", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=5, help="runs of the default command per matching")
    ap.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        kind, fmt, frames, out = args.child
        return child(kind, fmt, int(frames), out)
    stages = ("read", "contour", "resample", "morph", "render", "encode")
    print(f"France -> Germany, 8192 points, coarse 4, {args.frames} frames at 1024x1024\n")
    print("| output | " + " | ".join(f"{s} (s)" for s in stages)
          + " | pipeline wall (s) | encoder alone (s) | ratio | peak RSS (MB) | ffmpeg RSS (MB) |")
    print("|---" * (len(stages) + 6) + "|")
    for fmt in ("mp4", "gif"):
        full = run("pipeline", fmt, args.frames)
        enc = run("encoder", fmt, args.frames)
        sec = " | ".join(f"{full['seconds'].get(s, 0):.2f}" for s in stages)
        print(f"| {fmt} | {sec} | {full['wall']:.2f} | {enc['wall']:.2f} | {full['wall'] / enc['wall']:.2f} "
              f"| {full['rss_mb']:.0f} | {full['children_rss_mb']:.0f} |")
    if args.memory_frames:
        print("\nPeak memory against the number of frames (same pair, 1024x1024):\n")
        print("| output | frames | wall (s) | peak RSS (MB) | ffmpeg RSS (MB) | file (MB) |")
        print("|---|---|---|---|---|---|")
        for fmt in ("mp4", "gif"):
            for n in (args.frames, args.memory_frames):
                r = run("pipeline", fmt, n)
                print(f"| {fmt} | {r['frames']} | {r['wall']:.1f} | {r['rss_mb']:.0f} | {r['children_rss_mb']:.0f} "
                      f"| {r['bytes'] / 1e6:.1f} |")
    print("\nThe default run (mrmorph -q, France to Germany, 6144 points, 61 frames to GIF) by --match, "
          f"best of {args.repeat} fresh processes:\n")
    print("| match | wall (s) | against minx |")
    print("|---|---|---|")
    base = None
    for match in ("minx", "shift", "elastic"):
        wall = min(default_run(match) for _ in range(args.repeat))
        base = base or wall
        print(f"| {match} | {wall:.2f} | {wall / base - 1:+.1%} |")


def default_run(match):
    with tempfile.TemporaryDirectory() as d:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "pipeline", "-q", "-o", str(Path(d) / "morph.gif"), "--match", match], check=True)
        return time.perf_counter() - start


if __name__ == "__main__":
    main()
