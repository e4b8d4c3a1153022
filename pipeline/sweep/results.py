"""A sweep's results folder: ``results.csv`` (its columns, keys, parsing, durable rows), the lock, the summaries.

One row per pair and method: the two files, the options, the status (``ok`` or the one-line reason
of a failure), the seconds spent, the figures of :func:`pipeline.metrics.report`, the coarse-vertex
``shift``, the ``path`` the MR morph took, the contours' ``vertices``, and with ``parts='all'`` the rings
of source and target and the frames where two rings meet. Rows are appended by the
sweep's main process only, each as one whole line followed by a flush and an fsync, so an
interrupted sweep keeps every row it wrote; a line cut short is dropped when the sweep is run again
(:func:`read_done`) and only counted when the page is built (:func:`parse_results`). Both the sweep
and its page (:mod:`pipeline.sweep.page`) read the file through this module. Nothing here needs
numpy.
"""

import csv
import io
import os
import statistics
from pathlib import Path

from ..errors import InputError, one_line

__all__ = ["COLUMNS", "OPTIONS", "FIGURES", "SECONDS", "key", "parse_results", "read_done", "Results",
           "Lock", "summarize", "format_summary", "sheet_name"]

#: The options each row records (a rerun with other options makes other rows).
OPTIONS = ("points", "frames", "coarse", "match", "parts")
#: The figures of pipeline.metrics.report each row records.
FIGURES = ("self_intersecting_frames", "crossings", "closure_gap", "area_deviation", "max_jump", "extent_ratio", "end_error",
           "travel")
#: Seconds spent on the contours, on the morph and on the measurement, apart.
SECONDS = ("contour_seconds", "morph_seconds", "measure_seconds")
#: How many rings the source and the target have, and in how many frames two rings meet (``parts='all'``).
RINGS = ("source_rings", "target_rings", "ring_crossing_frames")
COLUMNS = ("source", "target", "method") + OPTIONS + ("status",) + SECONDS + FIGURES + ("shift", "path", "vertices") + RINGS
#: The columns of the version before rings (its rows are read as ``parts='largest'``, of one ring each).
BEFORE_RINGS = tuple(c for c in COLUMNS if c != "parts" and c not in RINGS)
#: The medians a summary gives per method.
MEDIANS = ("area_deviation", "max_jump", "extent_ratio", "closure_gap", "end_error", "travel") + SECONDS


def key(row):
    """What makes a row the same result: the pair, the method and the options."""
    return (str(row["source"]), str(row["target"]), str(row["method"])) + tuple(str(row[k]) for k in OPTIONS)


def sheet_name(source, target):
    """The file name of a pair's contact sheet in ``sheets/``."""
    return f"{Path(source).stem}__{Path(target).stem}.png"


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
        raise InputError(f"{path}: not a results file of mrmorph sweep ({one_line(exc)})") from None
    before = reader.fieldnames is not None and list(reader.fieldnames) == list(BEFORE_RINGS)
    if reader.fieldnames is not None and list(reader.fieldnames) != list(COLUMNS) and not before:
        raise InputError(f"{path}: not a results file of this version of mrmorph sweep (its columns differ); "
                         "give another folder")
    rows = [r for r in raw if None not in r and None not in r.values()]
    if before:  # the version before rings: every row of one ring each, the default parts
        rows = [{**r, "parts": "largest", **dict.fromkeys(RINGS, "")} for r in rows]
    return rows, skipped + len(raw) - len(rows)


def _header(data):
    """The column names of results.csv's first line, read as the csv module reads them (any line ending)."""
    return next(csv.reader(io.StringIO(data.decode(errors="replace"))), []) if data else []


def read_done(path):
    """Rows already in results.csv, after dropping a last line cut short by a crash."""
    if not path.exists():
        return []
    data = path.read_bytes()
    rows, _ = parse_results(data, path)  # refuses a foreign file before anything is cut
    if _header(data) == list(BEFORE_RINGS):
        _rewrite(path, rows)  # in this version's columns, so that new rows can follow
        return rows
    if data and not data.endswith(b"\n"):
        with open(path, "r+b") as fp:
            fp.truncate(data.rfind(b"\n") + 1)
            fp.flush()
            os.fsync(fp.fileno())
    return rows


def _rewrite(path, rows):
    """results.csv written again whole in this version's columns, in place of the old one (one rename)."""
    staged = path.with_name(f".{path.name}.upgrade")
    with open(staged, "w", newline="") as fp:
        writer = csv.DictWriter(fp, COLUMNS, extrasaction="ignore", lineterminator="\n")
        writer.writeheader()
        writer.writerows({k: r.get(k, "") for k in COLUMNS} for r in rows)
        fp.flush()
        os.fsync(fp.fileno())
    os.replace(staged, path)
    _sync_folder(path.parent)


def _sync_folder(path):
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class Results:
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


class Lock:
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
    return float(statistics.median(values)) if values else None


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
            **{f"median_{k}": _median(r[k] for r in ok) for k in MEDIANS},
        }
    return out


def format_summary(summary):
    """The printed table of :func:`summarize`."""
    head = ("| method | pairs | failed | self-intersecting frames | pairs with any | median area deviation | median jump "
            "| median closure gap | median travel | median morph seconds | median measure seconds |")
    lines = [head, "|---" * 11 + "|"]

    def fmt(v, d=3):
        return "" if v is None else f"{v:.{d}f}"

    for m, s in summary.items():
        lines.append(
            f"| {m} | {s['pairs']} | {s['failed']} | {s['self_intersecting_frames']} | {s['pairs_with_self_intersections']} "
            f"| {fmt(s['median_area_deviation'])} | {fmt(s['median_max_jump'])} | {fmt(s['median_closure_gap'])} "
            f"| {fmt(s['median_travel'])} | {fmt(s['median_morph_seconds'], 4)} | {fmt(s['median_measure_seconds'], 3)} |"
        )
    return "\n".join(lines)
