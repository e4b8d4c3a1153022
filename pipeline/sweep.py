"""Morphing whole data sets: every pair x every method, measured, in parallel, resumable.

One *task* is one pair of images: both contours are taken once and morphed by every method
asked for; each method gives one row of ``results.csv`` with the figures of
:func:`pipeline.metrics.report`, the seconds it took and a status (``ok``, or the one-line
message of what went wrong: a bad image fails its own rows and nothing else).

Rows are appended by the main process only, each as one whole line followed by a flush, so an
interrupted sweep (Ctrl-C, a killed worker) keeps every row it wrote; a line cut short by a
crash is dropped when the sweep is run again, and rows already present (same pair, method and
options) are skipped.

Tasks run in separate processes on this machine (``workers``), or on an existing Dask
distributed cluster (``scheduler="tcp://host:port"``, the optional ``dask`` extra).
"""

import csv
import glob
import io
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np

from .errors import InputError
from .correspond import check_match
from .morph import METHODS, check_method

__all__ = ["find_images", "make_pairs", "run_pair", "sweep", "summarize", "COLUMNS"]

OPTIONS = ("points", "frames", "coarse", "match")
FIGURES = ("self_intersecting_frames", "crossings", "closure_gap", "area_deviation", "max_jump", "extent_ratio", "end_error",
           "travel")
COLUMNS = ("source", "target", "method") + OPTIONS + ("status", "seconds") + FIGURES + ("shift",)
IMAGE_SUFFIXES = {".png", ".gif", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp"}


def find_images(items):
    """Image files from files, folders (their images, sorted) and glob patterns, in order, once each."""
    out, seen = [], set()
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(q for q in p.iterdir() if q.suffix.lower() in IMAGE_SUFFIXES)
        elif p.exists():
            found = [p]
        else:
            found = sorted(Path(q) for q in glob.glob(str(item)) if Path(q).suffix.lower() in IMAGE_SUFFIXES)
            if not found:
                raise InputError(f"{item}: no such file, folder or pattern")
        for q in found:
            if q.resolve() not in seen:
                seen.add(q.resolve())
                out.append(q)
    return out


def make_pairs(images, spec="consecutive"):
    """Pairs of images: ``'all'``, ``'consecutive'``, ``'random:K'`` (``random:K:SEED``) or a CSV file.

    A CSV file has two columns (source, target; a header line is allowed), paths relative to
    the file.

    Examples
    --------
    >>> make_pairs(["a", "b", "c"], "all")
    [('a', 'b'), ('a', 'c'), ('b', 'c')]
    >>> make_pairs(["a", "b", "c"], "consecutive")
    [('a', 'b'), ('b', 'c')]
    """
    images = list(images)
    if spec == "all":
        return [(a, b) for i, a in enumerate(images) for b in images[i + 1 :]]
    if spec == "consecutive":
        return list(zip(images[:-1], images[1:]))
    if str(spec).startswith("random:"):
        parts = str(spec).split(":")
        try:
            k = int(parts[1])
            seed = int(parts[2]) if len(parts) > 2 else 0
        except (ValueError, IndexError):
            raise InputError(f"{spec!r} is not a valid pair choice, use random:K or random:K:SEED") from None
        if len(images) < 2 or k < 1:
            raise InputError(f"{spec!r} needs at least 2 images and K >= 1")
        rng = np.random.default_rng(seed)
        picks = [tuple(rng.choice(len(images), 2, replace=False)) for _ in range(k)]
        return [(images[i], images[j]) for i, j in picks]
    path = Path(spec)
    if path.suffix.lower() == ".csv":
        if not path.exists():
            raise InputError(f"{path}: no such file")
        rows = [r for r in csv.reader(io.StringIO(path.read_text())) if r and not r[0].startswith("#")]
        if rows and rows[0][:2] == ["source", "target"]:
            rows = rows[1:]
        if any(len(r) < 2 for r in rows):
            raise InputError(f"{path}: every line needs two columns, source and target")
        return [(path.parent / r[0].strip(), path.parent / r[1].strip()) for r in rows]
    raise InputError(f"{spec!r} is not a valid pair choice, must be one of 'all', 'consecutive', 'random:K' or a .csv file")


def _one_line(exc):
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__  # the csv module quotes any commas


def run_pair(source, target, methods, options, sheet=None):
    """Morph one pair by every method and measure it: a list of rows (dicts of :data:`COLUMNS`).

    Never raises for bad input: a row's ``status`` says what failed.
    """
    from .compose import prepare_shapes
    from .metrics import report
    from .morph import MRMorph, morph

    base = {"source": str(source), "target": str(target), **{k: options[k] for k in OPTIONS}}
    t = np.linspace(0, 1, options["frames"])
    try:
        start = time.perf_counter()
        shapes, _ = prepare_shapes([source, target], points=options["points"], coarse=options["coarse"], match=options["match"])
        load = time.perf_counter() - start
    except Exception as exc:  # noqa: BLE001 - a bad image fails its own rows only
        return [{**base, "method": m, "status": _one_line(exc)} for m in methods]
    src, tgt = shapes[0].points, shapes[1].points
    rows, sheet_rows = [], []
    for m in methods:
        start = time.perf_counter()
        try:
            if m == "mr":
                morpher = MRMorph(src, tgt, coarse=options["coarse"])
                frames, shift = morpher.frames(t), morpher.shift
            else:
                frames, shift = morph(src, tgt, t, method=m, coarse=options["coarse"]), ""
            figures = report(frames, src, tgt, t=t)
            rows.append({**base, "method": m, "status": "ok", "seconds": round(time.perf_counter() - start + load, 4),
                         **{k: figures[k] for k in FIGURES}, "shift": shift})
            if sheet is not None:
                sheet_rows.append(frames)
        except Exception as exc:  # noqa: BLE001 - one failing method fails its own row only
            rows.append({**base, "method": m, "status": _one_line(exc)})
    if sheet is not None and sheet_rows:
        _write_sheet(sheet, sheet_rows, len(src))
    return rows


def _write_sheet(path, per_method, n, k=6):
    from .io import palette, write_png
    from .render import contact_sheet, fit_canvas, rasterize

    allp = np.concatenate([f[:, :n].reshape(-1, 2) for f in per_method])
    lo, hi = np.percentile(allp, 0.5, axis=0), np.percentile(allp, 99.5, axis=0)
    canvas = fit_canvas(lo, hi)
    canvas = canvas.resized((max(8, int(160 * canvas.width / canvas.height)), 160))
    pick = np.linspace(0, len(per_method[0]) - 1, k).round().astype(int)
    rows = [[rasterize(f[i, :n], canvas) for i in pick] for f in per_method]
    write_png(path, palette()[contact_sheet(rows)])


def _key(row):
    return (str(row["source"]), str(row["target"]), str(row["method"])) + tuple(str(row[k]) for k in OPTIONS)


def _read_done(path):
    """Rows already in results.csv, after dropping a last line cut short by a crash."""
    if not path.exists():
        return []
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with open(path, "r+b") as fp:
            fp.truncate(data.rfind(b"\n") + 1)
        data = path.read_bytes()
    rows = list(csv.DictReader(io.StringIO(data.decode())))
    if rows and list(rows[0].keys()) != list(COLUMNS):
        raise InputError(f"{path}: not a results file of this version of mrmorph sweep (its columns differ)")
    return rows


class _Results:
    """results.csv, appended one whole row at a time."""

    def __init__(self, path):
        self.path = path
        new = not path.exists() or path.stat().st_size == 0
        self.fp = open(path, "a", newline="")  # noqa: SIM115 - closed in close()
        if new:
            self._write(dict(zip(COLUMNS, COLUMNS)))

    def _write(self, row):
        buf = io.StringIO()
        csv.DictWriter(buf, COLUMNS, extrasaction="ignore", lineterminator="\n").writerow(row)
        self.fp.write(buf.getvalue())  # one line, one write
        self.fp.flush()
        os.fsync(self.fp.fileno())

    def append(self, row):
        self._write({k: row.get(k, "") for k in COLUMNS})

    def close(self):
        self.fp.close()


def _median(values):
    values = [float(v) for v in values if v not in ("", None)]
    return float(np.median(values)) if values else None


def summarize(rows, methods):
    """Per method: pairs, ok, failed, totals of self-intersecting frames and crossings, medians."""
    out = {}
    for m in methods:
        mine = [r for r in rows if r["method"] == m]
        ok = [r for r in mine if r["status"] == "ok"]
        out[m] = {
            "pairs": len(mine), "ok": len(ok), "failed": len(mine) - len(ok),
            "self_intersecting_frames": int(sum(int(float(r["self_intersecting_frames"])) for r in ok)),
            "pairs_with_self_intersections": int(sum(int(float(r["self_intersecting_frames"])) > 0 for r in ok)),
            "crossings": int(sum(int(float(r["crossings"])) for r in ok)),
            **{f"median_{k}": _median(r[k] for r in ok) for k in ("area_deviation", "max_jump", "extent_ratio", "closure_gap", "end_error", "travel", "seconds")},
        }
    return out


def format_summary(summary):
    """The printed table of :func:`summarize`."""
    head = "| method | pairs | failed | self-intersecting frames | pairs with any | median area deviation | median jump | median closure gap | median seconds |"
    lines = [head, "|---|---|---|---|---|---|---|---|---|"]
    fmt = lambda v, d=3: "" if v is None else f"{v:.{d}f}"  # noqa: E731
    for m, s in summary.items():
        lines.append(
            f"| {m} | {s['pairs']} | {s['failed']} | {s['self_intersecting_frames']} | {s['pairs_with_self_intersections']} "
            f"| {fmt(s['median_area_deviation'])} | {fmt(s['median_max_jump'])} | {fmt(s['median_closure_gap'])} | {fmt(s['median_seconds'], 2)} |"
        )
    return "\n".join(lines)


def sweep(images, out_dir, *, pairs="consecutive", methods=METHODS, points=768, frames=101, coarse=3, match="minx",
          workers=None, scheduler=None, sheets=False, progress=False):
    """Run a sweep and write ``results.csv``, ``summary.json`` (and ``sheets/``) in ``out_dir``.

    Parameters
    ----------
    images : sequence of str or Path
        Files, folders or glob patterns.
    out_dir : str or Path
        Created if missing; an existing results.csv is resumed.
    pairs : str, keyword-only
        ``'all'``, ``'consecutive'``, ``'random:K[:SEED]'`` or a CSV file of pairs.
    methods : sequence of str, keyword-only
    points, frames, coarse : int, keyword-only
        Contour points (rounded up to ``coarse * 2**n``), frames per morph, coarse vertices.
    match : {'minx', 'shift', 'elastic'}, keyword-only
        How the target's contour is matched to the source's (:func:`pipeline.correspond`).
    workers : int, keyword-only
        Processes on this machine (default: the number of cores); 1 runs in this process.
    scheduler : str, optional, keyword-only
        ``tcp://host:port`` of a Dask distributed scheduler to run the tasks on instead.
    sheets : bool, keyword-only
        Also write a contact sheet per pair, one row per method, to ``out_dir/sheets/``.

    Returns
    -------
    dict
        ``summary`` (per method), ``rows`` written now, ``skipped`` rows already done.
    """
    methods = [check_method(m) for m in methods]
    check_match(match)
    for name, value, low in (("points", points, coarse), ("frames", frames, 2), ("coarse", coarse, 3)):
        if not isinstance(value, (int, np.integer)) or value < low:
            raise InputError(f"{name} must be a whole number of at least {low}, got {value!r}")
    images = find_images(images) if not (isinstance(pairs, str) and pairs.endswith(".csv")) else []
    pair_list = make_pairs(images, pairs)
    if not pair_list:
        raise InputError("the sweep has no pairs: give at least two images")
    out_dir = Path(out_dir)
    if not out_dir.parent.is_dir():
        raise InputError(f"{out_dir}: the folder {out_dir.parent} does not exist")
    out_dir.mkdir(exist_ok=True)
    if sheets:
        (out_dir / "sheets").mkdir(exist_ok=True)
    options = {"points": int(points), "frames": int(frames), "coarse": int(coarse), "match": match}
    results_path = out_dir / "results.csv"
    done = _read_done(results_path)
    done_keys = {_key(r) for r in done}
    tasks = []
    for a, b in pair_list:
        todo = [m for m in methods if _key({"source": a, "target": b, "method": m, **options}) not in done_keys]
        if todo:
            sheet = out_dir / "sheets" / f"{Path(a).stem}__{Path(b).stem}.png" if sheets else None
            tasks.append((str(a), str(b), todo, options, sheet))
    skipped = sum(len(methods) for _ in pair_list) - sum(len(t[2]) for t in tasks)

    from tqdm import tqdm

    bar = tqdm(total=len(tasks), desc="pairs", unit="pair", disable=not progress)
    written, failed = [], 0
    results = _Results(results_path)
    try:
        for rows in _execute(tasks, workers=workers, scheduler=scheduler):
            for row in rows:
                results.append(row)
                written.append(row)
                failed += row["status"] != "ok"
            bar.set_postfix(failed=failed)
            bar.update(1)
    finally:
        results.close()
        bar.close()
    all_rows = [r for r in _read_done(results_path) if all(str(r[k]) == str(options[k]) for k in OPTIONS)]
    summary = summarize(all_rows, methods)
    tmp = out_dir / ".summary.json.part"
    tmp.write_text(json.dumps({"options": options, "methods": summary}, indent=2))
    os.replace(tmp, out_dir / "summary.json")
    return {"summary": summary, "rows": written, "skipped": skipped, "pairs": len(pair_list)}


def _task(args):
    return run_pair(*args)


def _execute(tasks, *, workers, scheduler):
    """Yield each task's rows as it completes: here, in local processes, or on a Dask cluster."""
    if not tasks:
        return
    if scheduler is not None:
        try:
            from distributed import Client, as_completed as dask_completed
        except ImportError:
            raise InputError("--scheduler needs Dask distributed: pip install -e '.[dask]'") from None
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError) as exc:
            raise InputError(f"{scheduler}: cannot reach the Dask scheduler ({_one_line(exc)})") from None
        try:
            futures = client.map(_task, tasks, pure=False)
            for fut in dask_completed(futures):
                yield fut.result()
        finally:
            client.close()
        return
    if workers is None:
        workers = os.cpu_count() or 1
    if not isinstance(workers, (int, np.integer)) or workers < 1:
        raise InputError(f"workers must be a positive whole number, got {workers!r}")
    if workers == 1 or len(tasks) == 1:
        for task in tasks:
            yield _task(task)
        return
    pool = ProcessPoolExecutor(max_workers=workers)
    try:
        futures = [pool.submit(_task, task) for task in tasks]
        for fut in as_completed(futures):
            try:
                rows = fut.result()
            except BrokenProcessPool:
                raise InputError(
                    "a worker process died (killed, or out of memory); the rows written so far are kept: "
                    "run the same command again to resume"
                ) from None
            yield rows
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
