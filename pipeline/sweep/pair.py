"""One task of a sweep: one pair of images morphed by every method asked for, measured, and drawn.

:func:`run_pair` takes both contours once and gives one row per method (:mod:`pipeline.sweep.results`):
the figures of :func:`pipeline.metrics.report`, the seconds spent (contours, morph, measurement,
apart) and a status. It never raises for bad input: a bad image, a sheet that cannot be written or a
method that fails makes its own rows say so. Each process warms up once (one tiny morph and
measurement per method) before it times anything.
"""

import time
from pathlib import Path

import numpy as np

from ..choices import METHODS
from ..contour import trace
from ..errors import one_line
from ..images import mask_from_pixels
from ..methods import morph, morpher
from ..metrics import report
from ..render import contact_sheet, fit_canvas, rasterize
from ..shapes import prepare_shapes
from ..writers import palette
from ..writers.png import write_png
from .results import FIGURES, OPTIONS

__all__ = ["run_pair", "failure_rows"]


_WARM = False


def _warm_up(methods, coarse):
    """One tiny read, trace, morph and measurement per method, once per process: imports and first calls are not timed."""
    global _WARM
    if _WARM:
        return
    trace(mask_from_pixels(np.pad(np.full((8, 8), 255, np.uint8), 4)))

    t = np.linspace(0, 2 * np.pi, coarse * 16, endpoint=False)
    a = np.c_[np.cos(t), np.sin(t)]
    b = a * (1 + 0.2 * np.cos(3 * t))[:, None]
    times = np.linspace(0, 1, 5)
    for m in methods:
        report(morph(a, b, times, method=m, coarse=coarse), a, b, t=times, closed=METHODS[m].closed)
    _WARM = True


def run_pair(source, target, methods, options, *, sheet=None):
    """Morph one pair by every method and measure it: a list of rows (dicts of :data:`COLUMNS`).

    ``options``: :meth:`pipeline.options.SweepOptions.as_dict`. Never raises for bad input: a row's
    ``status`` says what failed.
    """
    _warm_up(methods, options["coarse"])
    t = np.linspace(0, 1, options["frames"])
    try:
        start = time.perf_counter()
        points = None if options["points"] == "auto" else options["points"]
        shapes, _ = prepare_shapes([source, target], points=points, coarse=options["coarse"], match=options["match"],
                                   parts=options.get("parts", "largest"))
        load = round(time.perf_counter() - start, 4)
    except Exception as exc:  # noqa: BLE001 - a bad image fails its own rows only
        return failure_rows((source, target, methods, options), one_line(exc))
    base = {"source": str(source), "target": str(target), **{k: options[k] for k in OPTIONS}, "contour_seconds": load}
    if options.get("parts") == "all":
        rings = [1, 1] if shapes[0].rings is None else [len(s.rings) for s in shapes]
        base.update(source_rings=rings[0], target_rings=rings[1])
    rows, drawn = [], []  # drawn: (method, frames, ring offsets or None) of the methods that worked
    for m in methods:
        try:
            if shapes[0].rings is not None:
                row, frames, layout = _measured_rings(m, shapes, t, options, points=points)
            else:
                (row, frames), layout = _measured(m, shapes[0].points, shapes[1].points, t, coarse=options["coarse"]), None
                if options.get("parts") == "all":
                    row["ring_crossing_frames"] = 0  # one ring each: no two rings to meet
            rows.append({**base, **row})
            drawn.append((m, frames, layout))
        except Exception as exc:  # noqa: BLE001 - one failing method fails its own row only
            rows.append({**base, "method": m, "status": one_line(exc), "contour_seconds": ""})
    if sheet is not None and drawn:
        try:
            _write_sheet(sheet, drawn, t=t, title=f"{Path(source).stem} -> {Path(target).stem}")
        except Exception as exc:  # noqa: BLE001 - the measurements stand, but the row says the sheet failed
            for row in rows:
                if row["status"] == "ok":
                    row["status"] = f"the contact sheet failed: {one_line(exc)}"
    return rows


def _measured(method, src, tgt, t, *, coarse):
    """One method's row (without the pair's columns) and its frames."""
    start = time.perf_counter()
    m = morpher(method, src, tgt, coarse=coarse)
    frames = m.frames(t)
    middle = time.perf_counter()
    figures = report(frames, src, tgt, t=t, closed=METHODS[method].closed)
    end = time.perf_counter()
    row = {"method": method, "status": "ok", "morph_seconds": round(middle - start, 4),
           "measure_seconds": round(end - middle, 4), **{k: figures[k] for k in FIGURES},
           "shift": "" if m.shift is None else m.shift, "path": m.path or "", "vertices": len(src)}
    return row, frames


def _measured_rings(method, shapes, t, options, *, points):
    """One method's row, frames and ring offsets for shapes of several rings (:class:`pipeline.PartsMorph`)."""
    from ..metrics import report_rings
    from ..parts import PartsMorph

    start = time.perf_counter()
    m = PartsMorph(shapes[0].rings, shapes[1].rings, coarse=options["coarse"], points=points, match=options["match"],
                   method=method, times=t)
    frames = m.frames(t)
    middle = time.perf_counter()
    ends = m.frames(np.array([0.0, 1.0]))
    figures = report_rings(frames, ends[0], ends[1], m.layout(), m.parent, t=t)
    end = time.perf_counter()
    row = {"method": method, "status": "ok", "morph_seconds": round(middle - start, 4),
           "measure_seconds": round(end - middle, 4), **{k: figures[k] for k in FIGURES if figures[k] is not None},
           "shift": "", "path": "parts", "vertices": frames.shape[1], "ring_crossing_frames": figures["ring_crossing_frames"]}
    return row, frames, m.layout()


def failure_rows(task, message):
    """The rows of a task (source, target, methods, options, ...) that failed as a whole, with ``message``."""
    source, target, methods, options = task[:4]
    return [{"source": str(source), "target": str(target), "method": m, **{k: options[k] for k in OPTIONS}, "status": message}
            for m in methods]


def _write_sheet(path, drawn, *, t, title, k=6):
    """The pair's contact sheet: ``title`` over it, one row per method, each cell labelled with its method and t.

    ``drawn``: (method, frames, ring offsets or None); the open chains of 'intrinsic' are drawn closed."""
    n = {id(f): f.shape[1] - (0 if layout is not None or METHODS[m].closed else 1) for m, f, layout in drawn}
    allp = np.concatenate([f[:, : n[id(f)]].reshape(-1, 2) for _, f, _ in drawn])
    lo, hi = np.percentile(allp, 0.5, axis=0), np.percentile(allp, 99.5, axis=0)
    canvas = fit_canvas(lo, hi)
    canvas = canvas.resized((max(8, int(160 * canvas.width / canvas.height)), 160))
    pick = np.linspace(0, len(t) - 1, k).round().astype(int)
    rows = [[rasterize(f[i, : n[id(f)]], canvas, rings=layout) for i in pick] for _, f, layout in drawn]
    labels = [[f"{m} t={t[i]:.2f}" for i in pick] for m, _, _ in drawn]
    write_png(path, palette()[contact_sheet(rows, labels=labels, title=title)])
