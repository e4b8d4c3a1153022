"""Outputs of the command on a fixed set of runs, to show that a change of structure changes nothing.

    python scripts/snapshot.py OUT [--sweep]       # write the outputs of this checkout's code
    python scripts/snapshot.py --compare A B       # are two snapshots identical? (exit 1 if not)

Another checkout's code: ``PYTHONPATH=<checkout> python scripts/snapshot.py OUT``. Every run is the
command itself (``python -m pipeline``) in the snapshot's folder with relative paths, so that the
options recorded in the curves files are the same strings in any folder:

- France to Germany, the defaults, to PNG frames, with ``--curves`` and ``--sheet``;
- horse-1 to horse-2 with ``--match elastic``;
- camel, elephant and horse, 1536 points, ``--levels 8,6,4`` (the paper's Figure 4 and 5);
- spring-1 to frog-1 of the whole MPEG-7 archive (the flow path);
- bat-1 to bird-1 with ``--method linear``;
- the default job to GIF, and the sequence to MP4 (compared byte for byte);
- the regression cases of ``tests/cases.toml``, rendered as ``mrmorph regress --update`` does;
- with ``--sweep``: ``mrmorph sweep`` over ``data/maps`` and ``data/mpeg7`` (every method, 768
  points), whose ``results.csv`` is compared without the seconds and with file names for paths.

The comparison is exact: the same pixels in every PNG, the same arrays in every ``.npz``, the same
bytes in every GIF and MP4, the same figures in every row.
"""

import argparse
import csv
import io
import os
import shutil
import subprocess
import sys
import tarfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "data"

RUNS = {
    "maps": ["in/maps/france.png", "in/maps/germany.png", "-o", "maps", "--curves", "maps.npz", "--sheet", "maps-sheet.png"],
    "elastic": ["in/mpeg7/horse-1.png", "in/mpeg7/horse-2.png", "--match", "elastic", "-o", "elastic", "--curves", "elastic.npz"],
    "sequence": ["in/mpeg7/camel-1.png", "in/mpeg7/elephant-1.png", "in/mpeg7/horse-1.png", "--points", "1536",
                 "--levels", "8,6,4", "-o", "sequence", "--curves", "sequence.npz", "--sheet", "sequence-sheet.png"],
    "spring": ["in/spring-1.gif", "in/frog-1.gif", "-o", "spring", "--curves", "spring.npz"],
    "linear": ["in/mpeg7/bat-1.png", "in/mpeg7/bird-1.png", "--method", "linear", "-o", "linear", "--curves", "linear.npz"],
    "gif": ["-o", "default.gif"],
    "mp4": ["in/mpeg7/camel-1.png", "in/mpeg7/elephant-1.png", "in/mpeg7/horse-1.png", "--points", "1536", "-o", "sequence.mp4"],
}
SECONDS = ("contour_seconds", "morph_seconds", "measure_seconds")


def _run(args, cwd):
    done = subprocess.run([sys.executable, "-m", "pipeline", *args], cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"snapshot: {' '.join(args)} failed: {done.stderr.strip()}")
    return done


def write(out, *, sweep=False):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=False)
    for folder in ("maps", "mpeg7"):
        shutil.copytree(DATA / folder, out / "in" / folder, ignore=shutil.ignore_patterns("*.tar.gz", "*.geojson", "*.md"))
    with tarfile.open(DATA / "mpeg7" / "full.tar.gz") as tar:
        for name in ("spring-1.gif", "frog-1.gif"):
            (out / "in" / name).write_bytes(tar.extractfile(f"MPEG7_CE-Shape-1/{name}").read())
    for name, args in RUNS.items():
        _run(["morph", *args, "-q"], out)
        print(f"snapshot: {name}")
    cases = (ROOT / "tests" / "cases.toml").read_text().replace("../data/", "in/")
    (out / "cases.toml").write_text(cases)
    _run(["regress", "cases.toml", "--reference", "regress", "--update", "-q"], out)
    print("snapshot: regress")
    if sweep:
        _run(["sweep", "in/maps", "in/mpeg7", "-o", "sweep", "-q"], out)
        print("snapshot: sweep")


def _rows(path):
    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    for r in rows:
        r["source"], r["target"] = Path(r["source"]).name, Path(r["target"]).name
        for k in SECONDS:
            r.pop(k, None)
    return sorted(rows, key=lambda r: (r["source"], r["target"], r["method"]))


def _same(a, b):
    """None when files a and b hold the same thing, else what differs."""
    suffix = a.suffix.lower()
    if suffix == ".png":
        import imageio.v3 as iio

        x, y = iio.imread(a), iio.imread(b)
        if x.shape != y.shape:
            return f"shape {x.shape} against {y.shape}"
        n = int(np.count_nonzero(x != y))
        return None if n == 0 else f"{n} values differ, by up to {int(np.abs(x.astype(int) - y).max())}"
    if suffix == ".npz":
        with np.load(a) as x, np.load(b) as y:
            if sorted(x.files) != sorted(y.files):
                return f"arrays {sorted(x.files)} against {sorted(y.files)}"
            bad = [k for k in x.files if x[k].shape != y[k].shape or not np.array_equal(x[k], y[k])]
            return None if not bad else f"arrays differ: {', '.join(bad)}"
    if a.name == "results.csv":
        x, y = _rows(a), _rows(b)
        bad = [(r["source"], r["target"], r["method"]) for r, s in zip(x, y) if r != s]
        return None if len(x) == len(y) and not bad else f"{len(bad)} rows differ, e.g. {bad[:3]} ({len(x)} and {len(y)} rows)"
    if suffix in (".gif", ".mp4"):
        return None if a.read_bytes() == b.read_bytes() else "the bytes differ"
    return "skip"


def compare(a, b):
    a, b = Path(a), Path(b)
    skip = ("in/", "sweep/report/")  # the inputs; the page's plots (one of them shows seconds)
    names = sorted(str(p.relative_to(a)) for p in a.rglob("*") if p.is_file() and not str(p.relative_to(a)).startswith(skip))
    failures, compared = 0, 0
    for name in names:
        if not (b / name).is_file():
            print(f"missing in {b}: {name}")
            failures += 1
            continue
        why = _same(a / name, b / name)
        if why == "skip":
            continue
        compared += 1
        if why is not None:
            print(f"differs: {name}: {why}")
            failures += 1
    extra = [str(p.relative_to(b)) for p in b.rglob("*") if p.is_file() and not (a / p.relative_to(b)).exists()]
    for name in extra:
        if not name.startswith(skip):
            print(f"missing in {a}: {name}")
            failures += 1
    print(f"{compared} files compared, {failures} differ or are missing")
    return 1 if failures else 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", help="the folder to write (must not exist)")
    parser.add_argument("--sweep", action="store_true", help="also run the data sweep (a few minutes)")
    parser.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two snapshots")
    args = parser.parse_args()
    if args.compare:
        return compare(*args.compare)
    if not args.out:
        parser.error("give OUT, or --compare A B")
    write(args.out, sweep=args.sweep)
    print(f"snapshot written to {args.out} by the pipeline of {os.environ.get('PYTHONPATH') or ROOT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
