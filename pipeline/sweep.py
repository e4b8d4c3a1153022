"""Morphing whole data sets: every pair x every method, measured, in parallel, resumable.

One *task* is one pair of images: both contours are taken once and morphed by every method
asked for; each method gives one row of ``results.csv`` with the figures of
:func:`pipeline.metrics.report`, the seconds spent (contours, morph, measurement, apart) and a
status (``ok``, or the one-line message of what went wrong: a bad image, a sheet that cannot be
written or a worker that died fails its own rows and nothing else).

Pairs are drawn without repeats, unordered unless ``ordered`` (``a, b`` and ``b, a`` are then two
pairs), and every path is made absolute once, so that ``data/x.png`` and its absolute path are
one image and workers anywhere read the same file. Rows are appended by the main process only,
each as one whole line followed by a flush and an fsync, so an interrupted sweep (Ctrl-C,
SIGTERM, SIGKILL, a power cut) keeps every row it wrote; a line cut short is dropped when the
sweep is run again, and rows already present (same pair, method and options) are skipped. A
lock file refuses a second sweep on the same folder while one runs. The summary is taken over
the pairs of this run only; ``report.html`` (:mod:`pipeline.report`), written at the end of each
run, shows every row of the folder.

Tasks run in worker processes on this machine (``workers``; started by ``spawn``, so the same on
every platform; each ends with the main process), or on an existing Dask distributed cluster
(``scheduler="tcp://host:port"``, the optional ``dask`` extra). Each worker warms up once (one
tiny morph and measurement per method) before it times anything.
"""

import csv
import glob
import io
import json
import os
import time
import warnings
from pathlib import Path

import numpy as np

from .correspond import check_match
from .errors import InputError
from .morph import METHODS, check_method

__all__ = ["find_images", "make_pairs", "run_pair", "sweep", "summarize", "format_summary", "sheet_name", "parse_results",
           "COLUMNS"]

OPTIONS = ("points", "frames", "coarse", "match")
FIGURES = ("self_intersecting_frames", "crossings", "closure_gap", "area_deviation", "max_jump", "extent_ratio", "end_error",
           "travel")
SECONDS = ("contour_seconds", "morph_seconds", "measure_seconds")
COLUMNS = ("source", "target", "method") + OPTIONS + ("status",) + SECONDS + FIGURES + ("shift", "path", "vertices")
IMAGE_SUFFIXES = {".png", ".gif", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp"}
#: Seconds to wait for a Dask scheduler to answer.
CONNECT_TIMEOUT = 10


def _absolute(path):
    """An absolute path without resolving links (a link loop stays a path that fails to read)."""
    return Path(os.path.abspath(path))


def find_images(items):
    """Image files from files, folders (their images, sorted) and glob patterns, in order, once each, absolute."""
    out, seen = [], set()
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(q for q in p.iterdir() if q.suffix.lower() in IMAGE_SUFFIXES)
        elif p.exists() or p.is_symlink():
            found = [p]
        else:
            found = sorted(Path(q) for q in glob.glob(str(item)) if Path(q).suffix.lower() in IMAGE_SUFFIXES)
            if not found:
                raise InputError(f"{item}: no such file, folder or pattern")
        for q in map(_absolute, found):
            if q not in seen:
                seen.add(q)
                out.append(q)
    return out


def _decode_pairs(index, n, ordered):
    """Pair number ``index`` (array) of the n images: ordered pairs (i != j), or unordered ones (i < j)."""
    if ordered:
        i, j = np.divmod(index, n - 1)
        return i, j + (j >= i)
    starts = np.cumsum(np.r_[0, np.arange(n - 1, 0, -1)])  # first pair index of each row i
    i = np.searchsorted(starts, index, side="right") - 1
    return i, index - starts[i] + i + 1


def make_pairs(images, spec="consecutive", *, ordered=False):
    """Pairs of images, none twice: ``'all'``, ``'consecutive'``, ``'random:K'`` (``random:K:SEED``) or a CSV file.

    Pairs are unordered (``(a, b)`` and ``(b, a)`` are the same pair) unless ``ordered``. A CSV
    file has two columns (source, target; a header line is allowed), paths relative to the file;
    a pair listed twice is kept once.

    Examples
    --------
    >>> make_pairs(["a", "b", "c"], "all")
    [('a', 'b'), ('a', 'c'), ('b', 'c')]
    >>> make_pairs(["a", "b", "c"], "consecutive")
    [('a', 'b'), ('b', 'c')]
    >>> sorted(make_pairs(["a", "b", "c"], "random:3"))
    [('a', 'b'), ('a', 'c'), ('b', 'c')]
    """
    images = list(images)
    n = len(images)
    if spec == "all":
        return [(a, b) for i, a in enumerate(images) for j, b in enumerate(images) if (i != j if ordered else i < j)]
    if spec == "consecutive":
        return list(zip(images[:-1], images[1:]))
    if str(spec).startswith("random:"):
        parts = str(spec).split(":")
        try:
            k = int(parts[1])
            seed = int(parts[2]) if len(parts) > 2 else 0
            if len(parts) > 3:
                raise ValueError
        except (ValueError, IndexError):
            raise InputError(f"{spec!r} is not a valid pair choice, use random:K or random:K:SEED") from None
        total = n * (n - 1) // (1 if ordered else 2)
        if n < 2 or k < 1:
            raise InputError(f"{spec!r} needs at least 2 images and K >= 1")
        if k > total:
            raise InputError(f"{spec!r} asks for {k} pairs, but {n} images give only {total} {'ordered ' * ordered}pairs")
        index = np.random.default_rng(seed).choice(total, size=k, replace=False)
        i, j = _decode_pairs(index, n, ordered)
        return [(images[a], images[b]) for a, b in zip(i.tolist(), j.tolist())]
    path = Path(spec)
    if path.suffix.lower() == ".csv":
        if not path.is_file():
            raise InputError(f"{path}: no such file")
        rows = [r for r in csv.reader(io.StringIO(path.read_text())) if r and not r[0].startswith("#")]
        if rows and rows[0][:2] == ["source", "target"]:
            rows = rows[1:]
        if any(len(r) < 2 for r in rows):
            raise InputError(f"{path}: every line needs two columns, source and target")
        pairs, seen = [], set()
        for r in rows:
            a, b = _absolute(path.parent / r[0].strip()), _absolute(path.parent / r[1].strip())
            key = (a, b) if ordered else tuple(sorted((a, b)))
            if key not in seen:
                seen.add(key)
                pairs.append((a, b))
        return pairs
    raise InputError(f"{spec!r} is not a valid pair choice, must be one of 'all', 'consecutive', 'random:K' or a .csv file")


def _one_line(exc):
    text = [line.strip() for line in str(exc).strip().splitlines() if line.strip()]
    return "; ".join(text) if text else type(exc).__name__  # the csv module quotes any commas


_WARM = False


def _warm_up(methods, coarse):
    """One tiny read, trace, morph and measurement per method, once per process: imports and first calls are not timed."""
    global _WARM
    if _WARM:
        return
    import imageio.v3 as iio

    from .contour import trace
    from .io import mask_from_pixels
    from .metrics import report
    from .morph import morph

    square = np.pad(np.full((8, 8), 255, np.uint8), 4)
    trace(mask_from_pixels(iio.imread(iio.imwrite("<bytes>", square, extension=".png"))))

    t = np.linspace(0, 2 * np.pi, coarse * 16, endpoint=False)
    a = np.c_[np.cos(t), np.sin(t)]
    b = a * (1 + 0.2 * np.cos(3 * t))[:, None]
    times = np.linspace(0, 1, 5)
    for m in methods:
        report(morph(a, b, times, method=m, coarse=coarse), a, b, t=times, closed=m != "intrinsic")
    _WARM = True


def run_pair(source, target, methods, options, sheet=None):
    """Morph one pair by every method and measure it: a list of rows (dicts of :data:`COLUMNS`).

    Never raises for bad input: a row's ``status`` says what failed.
    """
    from .compose import prepare_shapes
    from .metrics import report
    from .morph import MRMorph, morph

    _warm_up(methods, options["coarse"])
    base = {"source": str(source), "target": str(target), **{k: options[k] for k in OPTIONS}}
    t = np.linspace(0, 1, options["frames"])
    try:
        start = time.perf_counter()
        points = None if options["points"] == "auto" else options["points"]
        shapes, _ = prepare_shapes([source, target], points=points, coarse=options["coarse"], match=options["match"])
        load = round(time.perf_counter() - start, 4)
    except Exception as exc:  # noqa: BLE001 - a bad image fails its own rows only
        return [{**base, "method": m, "status": _one_line(exc)} for m in methods]
    src, tgt = shapes[0].points, shapes[1].points
    rows, drawn = [], []  # drawn: (method, frames) of the methods that worked
    for m in methods:
        try:
            start = time.perf_counter()
            if m in ("mr", "mr-plain"):
                morpher = MRMorph(src, tgt, coarse=options["coarse"], robust=m == "mr")
                frames, shift, path = morpher.frames(t), morpher.shift, morpher.path
            else:
                frames, shift, path = morph(src, tgt, t, method=m, coarse=options["coarse"]), "", ""
            middle = time.perf_counter()
            figures = report(frames, src, tgt, t=t, closed=m != "intrinsic")
            end = time.perf_counter()
            rows.append({**base, "method": m, "status": "ok", "contour_seconds": load,
                         "morph_seconds": round(middle - start, 4), "measure_seconds": round(end - middle, 4),
                         **{k: figures[k] for k in FIGURES}, "shift": shift, "path": path, "vertices": len(src)})
            drawn.append((m, frames))
        except Exception as exc:  # noqa: BLE001 - one failing method fails its own row only
            rows.append({**base, "method": m, "status": _one_line(exc)})
    if sheet is not None and drawn:
        try:
            _write_sheet(sheet, drawn, len(src), t=t, title=f"{Path(source).stem} -> {Path(target).stem}")
        except Exception as exc:  # noqa: BLE001 - the measurements stand, but the row says the sheet failed
            for row in rows:
                if row["status"] == "ok":
                    row["status"] = f"the contact sheet failed: {_one_line(exc)}"
    return rows


def _write_sheet(path, drawn, n, *, t, title, k=6):
    """The pair's contact sheet: ``title`` over it, one row per method, each cell labelled with its method and t."""
    from .io import palette, write_png
    from .render import contact_sheet, fit_canvas, rasterize

    allp = np.concatenate([f[:, :n].reshape(-1, 2) for _, f in drawn])
    lo, hi = np.percentile(allp, 0.5, axis=0), np.percentile(allp, 99.5, axis=0)
    canvas = fit_canvas(lo, hi)
    canvas = canvas.resized((max(8, int(160 * canvas.width / canvas.height)), 160))
    pick = np.linspace(0, len(t) - 1, k).round().astype(int)
    rows = [[rasterize(f[i, :n], canvas) for i in pick] for _, f in drawn]
    labels = [[f"{m} t={t[i]:.2f}" for i in pick] for m, _ in drawn]
    write_png(path, palette()[contact_sheet(rows, labels=labels, title=title)])


def sheet_name(source, target):
    """The file name of a pair's contact sheet in ``sheets/``."""
    return f"{Path(source).stem}__{Path(target).stem}.png"


def _key(row):
    return (str(row["source"]), str(row["target"]), str(row["method"])) + tuple(str(row[k]) for k in OPTIONS)


def _read_done(path):
    """Rows already in results.csv, after dropping a last line cut short by a crash."""
    if not path.exists():
        return []
    data = path.read_bytes()
    rows, _ = parse_results(data, path)  # refuses a foreign file before anything is cut
    if data and not data.endswith(b"\n"):
        with open(path, "r+b") as fp:
            fp.truncate(data.rfind(b"\n") + 1)
            fp.flush()
            os.fsync(fp.fileno())
    return rows


def parse_results(data, path):
    """The whole rows in the bytes ``data`` of results.csv ``path``, and how many lines were skipped.

    A last line cut short by a crash and rows of the wrong number of fields are skipped (and
    counted); a file that is not a results file of this version raises :class:`InputError`.
    """
    skipped = 0
    if data and not data.endswith(b"\n"):
        data, skipped = data[: data.rfind(b"\n") + 1], 1
    try:
        reader = csv.DictReader(io.StringIO(data.decode()))
        raw = list(reader)
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{path}: not a results file of mrmorph sweep ({_one_line(exc)})") from None
    if reader.fieldnames is not None and list(reader.fieldnames) != list(COLUMNS):
        raise InputError(f"{path}: not a results file of this version of mrmorph sweep (its columns differ); "
                         "give another folder")
    rows = [r for r in raw if None not in r and None not in r.values()]
    return rows, skipped + len(raw) - len(rows)


class _Results:
    """results.csv, appended one whole, synced row at a time."""

    def __init__(self, path):
        self.path = path
        new = not path.exists() or path.stat().st_size == 0
        self.fp = open(path, "a", newline="")  # noqa: SIM115 - closed in close()
        if new:
            self._write(dict(zip(COLUMNS, COLUMNS)))
            _sync_folder(path.parent)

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


def _sync_folder(path):
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class _Lock:
    """``.sweep.lock`` in the results folder, held (flock) while a sweep writes there.

    The lock dies with its process, so a killed sweep never blocks the next one.
    """

    def __init__(self, folder):
        import fcntl

        self.path = folder / ".sweep.lock"
        self.fp = open(self.path, "a+")  # noqa: SIM115 - closed in release()
        try:
            fcntl.flock(self.fp.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.fp.seek(0)
            holder = self.fp.read().strip() or "another process"
            self.fp.close()
            raise InputError(f"{folder}: another sweep (pid {holder}) is writing there; wait for it to end or use "
                             "another folder") from None
        self.fp.seek(0)
        self.fp.truncate()
        self.fp.write(str(os.getpid()))
        self.fp.flush()

    def release(self):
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
            **{f"median_{k}": _median(r[k] for r in ok)
               for k in ("area_deviation", "max_jump", "extent_ratio", "closure_gap", "end_error", "travel") + SECONDS},
        }
    return out


def format_summary(summary):
    """The printed table of :func:`summarize`."""
    head = ("| method | pairs | failed | self-intersecting frames | pairs with any | median area deviation | median jump "
            "| median closure gap | median travel | median morph seconds | median measure seconds |")
    lines = [head, "|---" * 11 + "|"]
    fmt = lambda v, d=3: "" if v is None else f"{v:.{d}f}"  # noqa: E731
    for m, s in summary.items():
        lines.append(
            f"| {m} | {s['pairs']} | {s['failed']} | {s['self_intersecting_frames']} | {s['pairs_with_self_intersections']} "
            f"| {fmt(s['median_area_deviation'])} | {fmt(s['median_max_jump'])} | {fmt(s['median_closure_gap'])} "
            f"| {fmt(s['median_travel'])} | {fmt(s['median_morph_seconds'], 4)} | {fmt(s['median_measure_seconds'], 3)} |"
        )
    return "\n".join(lines)


def sweep(images, out_dir, *, pairs="consecutive", ordered=False, methods=METHODS, points=768, frames=101, coarse=3,
          match="minx", workers=None, scheduler=None, sheets=False, progress=False):
    """Run a sweep and write ``results.csv``, ``summary.json``, ``report.html`` (and ``sheets/``) in ``out_dir``.

    Parameters
    ----------
    images : sequence of str or Path
        Files, folders or glob patterns.
    out_dir : str or Path
        Created if missing; an existing results.csv is resumed.
    pairs : str, keyword-only
        ``'all'``, ``'consecutive'``, ``'random:K[:SEED]'`` or a CSV file of pairs.
    ordered : bool, keyword-only
        ``(a, b)`` and ``(b, a)`` are two pairs (for ``'all'`` and ``'random:K'``).
    methods : sequence of str, keyword-only
    points : int or 'auto', keyword-only
        Contour points, rounded up to ``coarse * 2**n``; ``'auto'``: per pair, as ``mrmorph morph``
        chooses them (the smallest such number not below the longer outline's length in pixels).
    frames, coarse : int, keyword-only
        Frames per morph, coarse vertices.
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
        ``summary`` (per method, over this run's pairs), ``rows`` written now, ``skipped`` rows
        already done, ``pairs`` in this run, ``report``: the path of report.html (None, with a
        warning, if it could not be written).
    """
    methods = [check_method(m) for m in methods]
    check_match(match)
    for name, value, low in (("frames", frames, 2), ("coarse", coarse, 3)):
        if not isinstance(value, (int, np.integer)) or value < low:
            raise InputError(f"{name} must be a whole number of at least {low}, got {value!r}")
    if points != "auto" and (not isinstance(points, (int, np.integer)) or points < coarse):
        raise InputError(f"points must be 'auto' or a whole number of at least coarse ({coarse}), got {points!r}")
    if workers is not None and (not isinstance(workers, (int, np.integer)) or workers < 1):
        raise InputError(f"workers must be a positive whole number, got {workers!r}")
    images = find_images(images) if not (isinstance(pairs, str) and pairs.endswith(".csv")) else []
    pair_list = make_pairs(images, pairs, ordered=ordered)
    if not pair_list:
        raise InputError("the sweep has no pairs: give at least two images")
    out_dir = _absolute(out_dir)
    if not out_dir.parent.is_dir():
        raise InputError(f"{out_dir}: the folder {out_dir.parent} does not exist")
    try:
        out_dir.mkdir(exist_ok=True)
        if sheets:
            (out_dir / "sheets").mkdir(exist_ok=True)
    except OSError as exc:
        from .atomic import describe

        raise InputError(f"{out_dir}: cannot make the results folder ({describe(exc)})") from None
    lock = _Lock(out_dir)
    try:
        options = {"points": points if points == "auto" else int(points), "frames": int(frames),
                   "coarse": int(coarse), "match": match}
        return _run(pair_list, out_dir, methods, options, workers, scheduler, sheets, progress)
    finally:
        lock.release()


def _run(pair_list, out_dir, methods, options, workers, scheduler, sheets, progress):
    from tqdm import tqdm

    results_path = out_dir / "results.csv"
    done_keys = {_key(r) for r in _read_done(results_path)}
    tasks = []
    for a, b in pair_list:
        todo = [m for m in methods if _key({"source": a, "target": b, "method": m, **options}) not in done_keys]
        if todo:
            sheet = out_dir / "sheets" / sheet_name(a, b) if sheets else None
            tasks.append((str(a), str(b), todo, options, sheet))
    skipped = len(methods) * len(pair_list) - sum(len(t[2]) for t in tasks)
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
    mine = {_key({"source": a, "target": b, "method": m, **options}) for a, b in pair_list for m in methods}
    latest = {_key(r): r for r in _read_done(results_path)}
    summary = summarize([r for k, r in latest.items() if k in mine], methods)
    from .atomic import Transaction

    with Transaction() as outputs:
        staged = outputs.stage(out_dir / "summary.json")
        staged.path.write_text(json.dumps({"options": options, "pairs": len(pair_list), "methods": summary}, indent=2))
    from .report import build_report

    try:  # over every row of the folder, as `mrmorph report` would
        report = build_report(out_dir)["path"]
    except InputError as exc:  # the rows are written and stand: a missing page is a warning, not a failed sweep
        warnings.warn(f"the report was not written ({exc}); the results are complete: run mrmorph report {out_dir}",
                      stacklevel=2)
        report = None
    return {"summary": summary, "rows": written, "skipped": skipped, "pairs": len(pair_list), "report": report}


def _task(args):
    return run_pair(*args)


def _failure(task, message):
    source, target, methods, options, _ = task
    return [{"source": source, "target": target, "method": m, **{k: options[k] for k in OPTIONS}, "status": message}
            for m in methods]


def _execute(tasks, *, workers, scheduler):
    """Yield each task's rows as it completes: here, in local worker processes, or on a Dask cluster."""
    if not tasks:
        return
    if scheduler is not None:
        yield from _on_dask(tasks, scheduler)
        return
    workers = workers or os.cpu_count() or 1
    if workers == 1 or len(tasks) == 1:
        for task in tasks:
            yield _task(task)
        return
    yield from _WorkerPool(min(workers, len(tasks))).run(tasks)


def _on_dask(tasks, scheduler):
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise InputError("--scheduler needs Dask distributed: pip install -e '.[dask]'") from None
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except Exception as exc:  # noqa: BLE001 - bad addresses raise ValueError, TypeError, OSError, TimeoutError...
        raise InputError(f"{scheduler}: cannot reach the Dask scheduler ({_one_line(exc)})") from None
    try:
        futures = client.map(_task, tasks, pure=False)
        which = {f.key: task for f, task in zip(futures, tasks)}
        for fut in dask_completed(futures):
            try:
                yield fut.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker and the like: the task's rows say so
                yield _failure(which[fut.key], f"the Dask worker failed on this pair ({type(exc).__name__}: {_one_line(exc)})")
    finally:
        client.close()


# ---- local worker processes ------------------------------------------------------------------


def _worker_start():
    """In a new worker: end when the parent ends, and leave Ctrl-C to the parent."""
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:  # Linux: the kernel kills this worker when the sweep's process dies, even by SIGKILL
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    parent = os.getppid()

    def watch():  # everywhere else: notice that the parent is gone
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _worker_loop(conn):
    """A worker process: run the tasks sent over ``conn`` one at a time, send back their rows."""
    _worker_start()
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        try:
            rows = _task(task)
        except Exception as exc:  # noqa: BLE001 - a bug in one task is that task's rows, not the sweep's end
            rows = _failure(task, f"error: {type(exc).__name__}: {_one_line(exc)}")
        conn.send(rows)


class _WorkerPool:
    """``count`` worker processes, one task each at a time, so a worker that dies names its task exactly."""

    def __init__(self, count):
        import multiprocessing

        self.ctx = multiprocessing.get_context("spawn")
        self.count = count
        self.busy = {}  # process -> (connection, task)

    def _start(self):
        here, there = self.ctx.Pipe()
        proc = self.ctx.Process(target=_worker_loop, args=(there,), daemon=True)
        proc.start()
        there.close()
        return proc, here

    def run(self, tasks):
        from multiprocessing.connection import wait

        pending = list(reversed(tasks))
        idle = [self._start() for _ in range(self.count)]
        try:
            while pending or self.busy:
                while idle and pending:
                    proc, conn = idle.pop()
                    task = pending.pop()
                    conn.send(task)
                    self.busy[proc] = (conn, task)
                ready = wait([c for c, _ in self.busy.values()] + [p.sentinel for p in self.busy])
                for proc, (conn, task) in list(self.busy.items()):
                    if conn in ready and conn.poll():
                        try:
                            rows = conn.recv()
                        except EOFError:
                            continue  # died while answering: its sentinel says so below
                        del self.busy[proc]
                        idle.append((proc, conn))
                        yield rows
                    elif proc.sentinel in ready and not proc.is_alive():
                        del self.busy[proc]
                        conn.close()
                        code = proc.exitcode
                        how = f"killed by signal {-code}" if code is not None and code < 0 else f"exit status {code}"
                        yield _failure(task, f"the worker process died on this pair ({how}: killed, or out of memory)")
                        if pending:
                            idle.append(self._start())
            for _, conn in idle:
                conn.send(None)
        finally:
            self._stop([p for p, _ in idle] + list(self.busy))

    def _stop(self, procs):
        for proc in procs:
            if proc.is_alive():
                proc.kill()
        for proc in procs:
            proc.join(timeout=5)
