"""Morphing whole data sets: every pair x every method, measured, in parallel, resumable.

One *task* is one pair of images: both contours are taken once and morphed by every method asked
for; each method gives one row of ``results.csv`` (:mod:`pipeline.sweep.results`). The rooms:

* :mod:`~pipeline.sweep.pairs`: which pairs (files, folders, patterns; all, consecutive, random, a CSV);
* :mod:`~pipeline.sweep.pair`: one pair morphed and measured by every method (:func:`run_pair`);
* :mod:`~pipeline.sweep.workers`: where the tasks run (this process, local workers, Dask);
* :mod:`~pipeline.sweep.results`: results.csv, its lock and its summaries;
* :mod:`~pipeline.sweep.page`: the page of a results folder, ``report.html``.

Rows are appended by the main process only, one whole synced line at a time, so an interrupted
sweep keeps every row it wrote, and running it again skips the rows already there. The summary is
taken over the pairs of this run only; ``report.html``, written at the end of each run, shows every
row of the folder.
"""

import json
import warnings

from ..atomic import Transaction, describe
from ..choices import METHODS, check_choice
from ..errors import InputError
from ..options import SweepOptions, whole
from .pairs import absolute, find_images, make_pairs
from .results import Lock, Results, key, read_done, sheet_name, summarize

__all__ = ["sweep"]


def sweep(images, out_dir, *, pairs="consecutive", ordered=False, methods=tuple(METHODS), points=768, frames=101, coarse=3,
          match="minx", parts="largest", workers=None, scheduler=None, sheets=False, progress=False):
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
    parts : {'largest', 'all'}, keyword-only
        The outer boundary of each image's largest part, or every part and hole
        (:class:`pipeline.PartsMorph`); the rows then say how many rings each shape has and in how
        many frames two rings meet.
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
    methods = [check_choice("method", m) for m in methods]
    options = SweepOptions.check(points=points, frames=frames, coarse=coarse, match=match, parts=parts).as_dict()
    if workers is not None:
        whole("workers", workers, 1)
    images = find_images(images) if not (isinstance(pairs, str) and pairs.endswith(".csv")) else []
    pair_list = make_pairs(images, pairs, ordered=ordered)
    if not pair_list:
        raise InputError("the sweep has no pairs: give at least two images")
    out_dir = _results_folder(out_dir, sheets=sheets)
    lock = Lock(out_dir)
    try:
        tasks, skipped = _tasks(pair_list, out_dir, methods=methods, options=options, sheets=sheets)
        written = _run(tasks, out_dir, workers=workers, scheduler=scheduler, progress=progress)
        return _finish(out_dir, pair_list, methods=methods, options=options, written=written, skipped=skipped)
    finally:
        lock.release()


def _results_folder(out_dir, *, sheets):
    """The results folder, made (with ``sheets/``) if missing."""
    out_dir = absolute(out_dir)
    if not out_dir.parent.is_dir():
        raise InputError(f"{out_dir}: the folder {out_dir.parent} does not exist")
    try:
        out_dir.mkdir(exist_ok=True)
        if sheets:
            (out_dir / "sheets").mkdir(exist_ok=True)
    except OSError as exc:
        raise InputError(f"{out_dir}: cannot make the results folder ({describe(exc)})") from None
    return out_dir


def _tasks(pair_list, out_dir, *, methods, options, sheets):
    """The tasks whose rows are not in results.csv yet, and how many rows were already done."""
    done = {key(r) for r in read_done(out_dir / "results.csv")}
    tasks = []
    for a, b in pair_list:
        todo = [m for m in methods if key({"source": a, "target": b, "method": m, **options}) not in done]
        if todo:
            sheet = out_dir / "sheets" / sheet_name(a, b) if sheets else None
            tasks.append((str(a), str(b), todo, options, sheet))
    return tasks, len(methods) * len(pair_list) - sum(len(t[2]) for t in tasks)


def _run(tasks, out_dir, *, workers, scheduler, progress):
    """Run the tasks and append their rows to results.csv as they come: the rows written."""
    from .workers import execute

    written = []
    results = Results(out_dir / "results.csv")
    bar = _bar(len(tasks), progress)
    try:
        for rows in execute(tasks, workers=workers, scheduler=scheduler):
            for row in rows:
                results.append(row)
                written.append(row)
            if bar is not None:
                bar.set_postfix(failed=sum(r["status"] != "ok" for r in written))
                bar.update(1)
    finally:
        results.close()
        if bar is not None:
            bar.close()
    return written


def _bar(total, shown):
    """A progress bar of pairs on stderr (tqdm, loaded only when shown), or None."""
    if not shown:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc="pairs", unit="pair")


def _finish(out_dir, pair_list, *, methods, options, written, skipped):
    """summary.json over this run's pairs, and report.html over every row of the folder."""
    from .page import build_page

    mine = {key({"source": a, "target": b, "method": m, **options}) for a, b in pair_list for m in methods}
    latest = {key(r): r for r in read_done(out_dir / "results.csv")}
    summary = summarize([r for k, r in latest.items() if k in mine], methods)
    with Transaction() as outputs:
        staged = outputs.stage(out_dir / "summary.json")
        staged.path.write_text(json.dumps({"options": options, "pairs": len(pair_list), "methods": summary}, indent=2))
    try:  # over every row of the folder, as `mrmorph report` would
        page = build_page(out_dir)["path"]
    except InputError as exc:  # the rows are written and stand: a missing page is a warning, not a failed sweep
        warnings.warn(f"the report was not written ({exc}); the results are complete: run mrmorph report {out_dir}",
                      stacklevel=3)
        page = None
    return {"summary": summary, "rows": written, "skipped": skipped, "pairs": len(pair_list), "report": page}
