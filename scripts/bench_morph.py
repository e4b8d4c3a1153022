"""Time the morph stage on random MPEG-7 pairs at the command line's default resolution.

    python scripts/bench_morph.py [--pairs 300] [--seed 4242] [--frames 101]
    PYTHONPATH=/path/to/an/older/checkout python scripts/bench_morph.py   # the same pairs, older code
    python scripts/bench_morph.py --parts [--frames 101]   # shapes of several rings against one ring

Draws ``--pairs`` distinct unordered pairs of different shapes from the whole MPEG-7 archive
(``data/mpeg7/full.tar.gz``, unpacked to a temporary folder), prepares them as ``mrmorph morph``
does (largest contour, counterclockwise, minimal-x start, resampled to the default number of
points of the pair), and times, per pair, building the morph and synthesising ``--frames`` frames:
the robust MR morph (``mr``), the MR morph alone (``mr-plain``, when the installed pipeline has
it), and plain numpy linear interpolation of the same two contours as the floor. Reading and
preparing the images is not timed. Prints the median, 90th percentile and largest time per
method, and the largest per resolution.

The pairs depend on the seed and the archive only, so the same command with an older checkout
first on ``PYTHONPATH`` times the same pairs with the older code in the same session.

``--parts`` times the morph of several rings (:class:`pipeline.PartsMorph`, ``--parts all``: matching,
the ring pairs' morphs, the check of every frame, and the frames) on the consecutive glyph pairs and
the 56 ordered map pairs of ``data/parts``, each against the robust MR morph of one ring of as many
points, frames included, in the same process: the two largest parts resampled to the ``D * 2**n``
just below and just above the rings' M points, and the time at M read off the line between the two.
It prints the ratio per set: the total time of the rings over that
of the single rings, and the median and largest ratio of a pair, and beside it the floor a user has
without the package: plain numpy moving every vertex along a line between the same first and last
frames; then the whole command on Italy to
Greece with ``--parts all`` and without (the best of three fresh processes each).
"""

import argparse
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

import pipeline
from pipeline import MRMorph
from pipeline.shapes import prepare_shapes

ARCHIVE = Path(__file__).resolve().parent.parent / "data" / "mpeg7" / "full.tar.gz"


def draw_pairs(files, count, seed):
    """``count`` distinct unordered pairs of different files, in a seeded random order."""
    rng = np.random.default_rng(seed)
    seen, pairs = set(), []
    while len(pairs) < count:
        i, j = rng.choice(len(files), size=2, replace=False)
        key = (min(i, j), max(i, j))
        if key not in seen:
            seen.add(key)
            pairs.append((files[i], files[j]))
    return pairs


def timed(fn, *args):
    """Seconds that ``fn(*args)`` takes."""
    start = time.perf_counter()
    fn(*args)
    return time.perf_counter() - start


def parts(times):
    """The ``--parts`` benchmark (see the module's description)."""
    from pipeline import PartsMorph, load_rings

    root = Path(__file__).resolve().parent.parent / "data" / "parts"
    order = ["0", "1", "2", "3", "4", "5", "6", "7", "8", "9", "a", "b", "d", "e", "g", "i", "j", "o", "p", "q", "u0021",
             "u0025", "u0026", "u003a", "u003b", "u003f", "u0040", "upper_A", "upper_B", "upper_D", "upper_O",
             "upper_P", "upper_Q", "upper_R"]
    glyphs = [root / "glyphs" / f"{n}.png" for n in order]
    maps = sorted((root / "maps").glob("*.png"))
    sets = {"glyphs": list(zip(glyphs[:-1], glyphs[1:])), "maps": [(a, b) for a in maps for b in maps if a != b]}
    PartsMorph(load_rings(glyphs[0]), load_rings(glyphs[8]), times=times).frames(times)  # warm up
    print(f"pipeline: {Path(pipeline.__file__).parent}; {len(times)} frames")
    print("| set | pairs | rings (median) | points (median) | rings s (total) | one ring s (total) | ratio of totals "
          "| median ratio | largest ratio | numpy lerp s (total) | rings / numpy |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, pairs in sets.items():
        rows = []
        for a, b in pairs:
            ra, rb = load_rings(a), load_rings(b)
            start = time.perf_counter()
            m = PartsMorph(ra, rb, times=times)
            f = m.frames(times)
            many = time.perf_counter() - start
            one = _one_ring(ra.rings[0], rb.rings[0], f.shape[1], times)
            ends = f[[0, -1]]  # the floor: plain numpy, every vertex along a line between the same two frames
            lerp = timed(lambda a, b: (1.0 - times)[:, None, None] * a + times[:, None, None] * b, ends[0], ends[1])
            rows.append((len(ra) + len(rb), f.shape[1], many, one, lerp))
        r = np.array(rows, dtype=float)
        ratio = r[:, 2] / r[:, 3]
        print(f"| {name} | {len(rows)} | {np.median(r[:, 0]):.0f} | {np.median(r[:, 1]):.0f} | {r[:, 2].sum():.2f} | "
              f"{r[:, 3].sum():.2f} | {r[:, 2].sum() / r[:, 3].sum():.2f} | {np.median(ratio):.2f} | {ratio.max():.2f} | "
              f"{r[:, 4].sum():.3f} | {r[:, 2].sum() / r[:, 4].sum():.0f} |",
              flush=True)
    _command(root / "maps" / "italy.png", root / "maps" / "greece.png")


def _one_ring(a, b, m, times):
    """The seconds of the robust MR morph of one ring of ``m`` points, frames included: the two rings
    resampled to the ``D * 2**n`` just below and just above ``m`` (D = 3), timed, and the time at ``m``
    read off the line between them (the MR morph needs ``D * 2**n`` points, the rings' total is any)."""
    from pipeline.sampling import resample

    low = 3 * 2 ** int(np.floor(np.log2(m / 3)))
    if low == m:
        return timed(lambda x, y: MRMorph(x, y).frames(times), resample(a, m), resample(b, m))
    t_low, t_high = (timed(lambda x, y: MRMorph(x, y).frames(times), resample(a, n), resample(b, n)) for n in (low, 2 * low))
    return t_low + (m - low) / low * (t_high - t_low)


def _command(a, b, repeat=3):
    """The whole command on one pair, with ``--parts all`` and without, and Pillow alone writing the very
    GIF frames of the ``--parts all`` run (decoded from its PNG frames first; the encoder-alone child
    of ``scripts/bench_pipeline.py``): the best of ``repeat`` fresh processes each."""
    import subprocess
    import sys

    import bench_pipeline

    print(f"\nthe command, {a.stem} -> {b.stem} at its default resolution, GIF, best of {repeat} fresh processes:\n")
    print("| run | seconds | / one ring | / Pillow alone |")
    print("|---|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        frames = Path(tmp) / "frames"
        subprocess.run([sys.executable, "-m", "pipeline", "morph", str(a), str(b), "-o", str(frames), "-q", "--parts", "all"],
                       check=True)
        pillow = min(bench_pipeline.run(str(frames), "gif", 0, tmp)["wall"] for _ in range(repeat))
        best = {}
        for name, extra in (("one ring (default)", []), ("--parts all", ["--parts", "all"])):
            runs = []
            for _ in range(repeat):
                start = time.perf_counter()
                subprocess.run([sys.executable, "-m", "pipeline", "morph", str(a), str(b), "-o", f"{tmp}/m.gif", "-q", *extra],
                               check=True)
                runs.append(time.perf_counter() - start)
            best[name] = min(runs)
            print(f"| {name} | {best[name]:.2f} | {best[name] / best['one ring (default)']:.2f} | {best[name] / pillow:.2f} |",
                  flush=True)
        print(f"| Pillow alone, the same frames | {pillow:.2f} | | 1.00 |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pairs", type=int, default=300)
    ap.add_argument("--seed", type=int, default=4242)
    ap.add_argument("--frames", type=int, default=101)
    ap.add_argument("--parts", action="store_true", help="shapes of several rings against one ring (data/parts)")
    args = ap.parse_args()
    times = np.linspace(0.0, 1.0, args.frames)
    if args.parts:
        return parts(times)
    methods = {
        "mr": lambda a, b: MRMorph(a, b).frames(times),
        "mr-plain": lambda a, b: MRMorph(a, b, robust=False).frames(times),
        "linear (numpy)": lambda a, b: (1.0 - times)[:, None, None] * a + times[:, None, None] * b,
    }
    with tempfile.TemporaryDirectory() as tmp:
        with tarfile.open(ARCHIVE) as tar:
            tar.extractall(tmp, filter="data")
        files = sorted(str(p) for p in Path(tmp).rglob("*.gif"))
        pairs = draw_pairs(files, args.pairs, args.seed)
        shapes = [prepare_shapes(list(pair))[0] for pair in pairs]
    try:
        MRMorph(shapes[0][0].points, shapes[0][1].points, robust=False)
    except TypeError:  # an older pipeline: its MR morph is the plain one
        del methods["mr-plain"]
    MRMorph(shapes[0][0].points, shapes[0][1].points).frames(times)  # warm up (imports, caches)
    sizes = np.array([len(a.points) for a, _ in shapes])
    print(f"pipeline: {Path(pipeline.__file__).parent}; {len(pairs)} pairs, seed {args.seed}, "
          f"{args.frames} frames; points per pair: " + ", ".join(
              f"{n} x{int((sizes == n).sum())}" for n in np.unique(sizes)))
    print("| method | median s | 90th percentile s | largest s | " + " | ".join(
        f"largest at {n} s" for n in np.unique(sizes)) + " |")
    print("|---|---:|---:|---:|" + "---:|" * len(np.unique(sizes)))
    for name, fn in methods.items():
        s = np.array([timed(fn, a.points, b.points) for a, b in shapes])
        per_n = " | ".join(f"{s[sizes == n].max():.3f}" for n in np.unique(sizes))
        print(f"| {name} | {np.median(s):.4f} | {np.percentile(s, 90):.3f} | {s.max():.3f} | {per_n} |")


if __name__ == "__main__":
    main()
