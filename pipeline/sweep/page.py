"""The sweep report: ``DIR/report.html``, one page to look at the results of a sweep.

``mrmorph sweep ... -o DIR`` writes it at the end of every run, and ``mrmorph report DIR``
rebuilds it from whatever ``DIR/results.csv`` holds (for example rows of several resumed runs).
The page is self-contained and readable offline: its style and script are inline, its plots are
PNG files in ``DIR/report/`` and its pair sheets those of ``DIR/sheets/`` (``--sheets``), all
linked by relative paths, so the folder can be copied or zipped as it is. Nothing is fetched.

What it shows, top to bottom:

* the summary per method (the printed table of ``mrmorph sweep``), over the latest row of each
  pair, method and options;
* the distributions per method of self-intersecting frames per pair, area deviation and morph
  seconds, and the scatter of one figure (``figure``, default the area deviation) of the first
  method against each other method, pair by pair;
* the worst pairs of each method: most self-intersecting frames, largest extent, and every
  failure with its message, with their sheets;
* the table of all rows: click a column's head to sort by it (again to reverse), pick a method
  or a status to filter; a pair's name links to its sheet when there is one.

Examples
--------
>>> import tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> build_page(folder)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
pipeline.errors.InputError: ...: no results.csv there; run mrmorph sweep IMAGES -o ... first
"""

import html
import json
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..atomic import Transaction, describe
from ..choices import check_choice
from ..errors import InputError
from .results import OPTIONS, key, parse_results, sheet_name, summarize

__all__ = ["build_page", "read_results", "PAGE"]

PAGE = "report.html"
#: Columns of the table, in order (the rest of results.csv is in the CSV itself).
TABLE = ("source", "target", "method", "status", "points", "match", "self_intersecting_frames", "area_deviation",
         "max_jump", "extent_ratio", "travel", "morph_seconds", "path", "vertices")
#: How many pairs of each method each list of worst pairs shows.
WORST = 3


def read_results(folder):
    """The whole rows of ``folder/results.csv`` and how many lines were skipped (cut or malformed).

    Reads only: a line cut short by a crash is left in the file (the next sweep drops it) and
    counted here.

    Returns
    -------
    rows : list of dict
    skipped : int
    """
    path = Path(folder) / "results.csv"
    if Path(folder).exists() and not Path(folder).is_dir():
        raise InputError(f"{folder}: not a folder; give the results folder of mrmorph sweep (its -o)")
    if not path.is_file():
        raise InputError(f"{folder}: no results.csv there; run mrmorph sweep IMAGES -o {folder} first")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read it ({describe(exc)})") from None
    rows, skipped = parse_results(data, path)
    if not rows:
        raise InputError(f"{path}: no whole result rows in it ({skipped} lines skipped)")
    return rows, skipped


def _num(value):
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def _latest(rows):
    return list({key(r): r for r in rows}.values())


def _plots(rows, methods, figure, out):
    """The distribution and scatter PNGs in folder ``out``; returns their file names."""
    ok = [r for r in rows if r["status"] == "ok"]
    names = []
    fig = Figure(figsize=(12, 3.4), dpi=100)
    FigureCanvasAgg(fig)
    panels = (("self_intersecting_frames", "self-intersecting frames per pair", False),
              ("area_deviation", "area deviation", False), ("morph_seconds", "morph seconds", True))
    for k, (column, title, log) in enumerate(panels):
        ax = fig.add_subplot(1, 3, k + 1)
        values = {m: np.array([v for r in ok if r["method"] == m and (v := _num(r[column])) is not None]) for m in methods}
        allv = np.concatenate([v for v in values.values() if len(v)] or [np.zeros(1)])
        if log:
            low = max(float(allv[allv > 0].min()) if np.any(allv > 0) else 1e-4, 1e-5)
            bins = np.geomspace(low, max(float(allv.max()), low * 10), 30)
            ax.set_xscale("log")
        else:
            bins = np.linspace(0, max(float(allv.max()), 1e-9), 30)
        for m, v in values.items():
            if len(v):
                ax.hist(np.clip(v, bins[0], bins[-1]), bins=bins, histtype="step", linewidth=1.5, label=m)
        ax.set_title(title)
        ax.set_ylabel("pairs")
    fig.axes[0].legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(out / "distributions.png")
    names.append("distributions.png")
    if len(methods) > 1:
        base = methods[0]
        pair = lambda r: (r["source"], r["target"]) + tuple(r[k] for k in OPTIONS)  # noqa: E731
        x_of = {pair(r): _num(r[figure]) for r in ok if r["method"] == base}
        others = methods[1:]
        fig = Figure(figsize=(3.6 * len(others) + 0.4, 3.6), dpi=100)
        FigureCanvasAgg(fig)
        for k, m in enumerate(others):
            ax = fig.add_subplot(1, len(others), k + 1)
            xy = np.array([(x_of[pair(r)], _num(r[figure])) for r in ok if r["method"] == m and x_of.get(pair(r)) is not None
                           and _num(r[figure]) is not None]).reshape(-1, 2)
            ax.scatter(xy[:, 0], xy[:, 1], s=8, alpha=0.6)
            top = float(xy.max()) if len(xy) else 1.0
            ax.plot([0, top], [0, top], color="0.6", linewidth=0.8)
            ax.set_xlabel(f"{base}: {figure}")
            ax.set_ylabel(f"{m}: {figure}")
            ax.set_title(f"{len(xy)} pairs")
        fig.tight_layout()
        fig.savefig(out / "scatter.png")
        names.append("scatter.png")
    return names


def _sheet_of(row, folder):
    """The relative path of the row's pair sheet, or None."""
    rel = f"sheets/{sheet_name(row['source'], row['target'])}"
    return rel if (Path(folder) / rel).is_file() else None


def _summary_table(summary):
    heads = ("method", "pairs", "failed", "pairs with self-intersecting frames", "self-intersecting frames",
             "median area deviation", "median jump", "median travel", "median morph seconds")
    fmt = lambda v, d=3: "" if v is None else f"{v:.{d}f}"  # noqa: E731
    body = "".join(
        f"<tr><td>{html.escape(m)}</td><td>{s['pairs']}</td><td>{s['failed']}</td><td>{s['pairs_with_self_intersections']}</td>"
        f"<td>{s['self_intersecting_frames']}</td><td>{fmt(s['median_area_deviation'])}</td><td>{fmt(s['median_max_jump'])}</td>"
        f"<td>{fmt(s['median_travel'])}</td><td>{fmt(s['median_morph_seconds'], 4)}</td></tr>"
        for m, s in summary.items())
    return f"<table class='summary'><tr>{''.join(f'<th>{h}</th>' for h in heads)}</tr>{body}</table>"


def _short(value):
    """A figure of results.csv as shown: 4 significant digits, whole numbers and messages as they are."""
    num = _num(value)
    return value if num is None or value.lstrip("-").isdigit() else f"{num:.4g}"


def _pair_label(row):
    return f"{Path(row['source']).stem} → {Path(row['target']).stem}"


def _worst(rows, methods, folder):
    """The worst pairs of each method (WORST of each), by crossing frames and by extent, and every failure."""
    ok = [r for r in rows if r["status"] == "ok"]

    def top(column, keep):
        out = []
        for m in methods:
            mine = [r for r in ok if r["method"] == m and _num(r[column]) is not None and keep(_num(r[column]))]
            out += sorted(mine, key=lambda r: -_num(r[column]))[:WORST]
        return out

    crossing = top("self_intersecting_frames", lambda v: v > 0)
    wide = top("extent_ratio", lambda v: True)
    failed = [r for r in rows if r["status"] != "ok"]
    parts = []
    for title, chosen, what in (("Most self-intersecting frames", crossing, "self_intersecting_frames"),
                                ("Largest extent", wide, "extent_ratio"), ("Failures", failed, "status")):
        items = []
        for r in chosen:
            sheet = _sheet_of(r, folder)
            img = f"<br><img src='{html.escape(sheet)}' alt='sheet of {html.escape(_pair_label(r))}'>" if sheet else ""
            value = f"{what.replace('_', ' ')}: {_short(r[what])}"
            items.append(f"<li><b>{html.escape(_pair_label(r))}</b> ({html.escape(r['method'])}): "
                         f"<span class='value'>{html.escape(value)}</span>{img}</li>")
        parts.append(f"<h3>{title}</h3>" + (f"<ul class='worst'>{''.join(items)}</ul>" if items else "<p>none</p>"))
    return "".join(parts)


def _rows_table(rows, folder):
    head = "".join(f"<th data-col='{i}'>{html.escape(c.replace('_', ' '))}</th>" for i, c in enumerate(TABLE))
    lines = []
    for r in rows:
        cells = []
        for c in TABLE:
            value = r[c]
            if c in ("source", "target"):
                sheet = _sheet_of(r, folder) if c == "source" else None
                text = html.escape(Path(value).stem)
                inner = f"<a href='{html.escape(sheet)}'>{text}</a>" if sheet else text
                cells.append(f"<td title='{html.escape(value)}'>{inner}</td>")
            else:
                num = _num(value)
                sort = f" data-v='{num!r}'" if num is not None else ""
                cells.append(f"<td{sort}>{html.escape(_short(value))}</td>")
        status = "ok" if r["status"] == "ok" else "failed"
        lines.append(f"<tr data-method='{html.escape(r['method'])}' data-status='{status}'>{''.join(cells)}</tr>")
    return f"<table id='rows'><thead><tr>{head}</tr></thead><tbody>{''.join(lines)}</tbody></table>"


_STYLE = """
body { font-family: sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
td:nth-child(-n+4), .summary td:first-child { text-align: left; }
#rows th { cursor: pointer; background: #eee; position: sticky; top: 0; }
#rows th.up::after { content: " \\25B2"; } #rows th.down::after { content: " \\25BC"; }
tr[data-status='failed'] td { background: #fdd; }
img { max-width: 100%; border: 1px solid #ccc; margin: 4px 0; }
ul.worst li { margin-bottom: 1em; }
"""

_SCRIPT = """
(function () {
  var table = document.getElementById('rows'), body = table.tBodies[0];
  var heads = table.tHead.rows[0].cells;
  function key(row, col) {
    var cell = row.cells[col], v = cell.getAttribute('data-v');
    return v === null ? cell.textContent : parseFloat(v);
  }
  for (var i = 0; i < heads.length; i++) {
    heads[i].addEventListener('click', function () {
      var col = +this.getAttribute('data-col'), up = !this.classList.contains('up');
      for (var j = 0; j < heads.length; j++) heads[j].classList.remove('up', 'down');
      this.classList.add(up ? 'up' : 'down');
      var rows = Array.prototype.map.call(body.rows, function (r) { return [key(r, col), r]; });
      rows.sort(function (a, b) {
        var x = a[0], y = b[0];
        if (typeof x !== typeof y) { x = String(x); y = String(y); }
        return (x < y ? -1 : x > y ? 1 : 0) * (up ? 1 : -1);
      });
      var sorted = document.createDocumentFragment();  // one re-layout, not one per row
      rows.forEach(function (p) { sorted.appendChild(p[1]); });
      body.appendChild(sorted);
    });
  }
  var method = document.getElementById('method'), status = document.getElementById('status');
  function filter() {
    var shown = 0;
    Array.prototype.forEach.call(body.rows, function (r) {
      var on = (!method.value || r.getAttribute('data-method') === method.value) &&
               (!status.value || r.getAttribute('data-status') === status.value);
      r.style.display = on ? '' : 'none';
      shown += on;
    });
    document.getElementById('shown').textContent = shown;
  }
  method.addEventListener('change', filter);
  status.addEventListener('change', filter);
})();
"""


def build_page(folder, *, figure="area_deviation"):
    """Write ``folder/report.html`` (and its plots in ``folder/report/``) from ``folder/results.csv``.

    Parameters
    ----------
    folder : str or Path
        A results folder of ``mrmorph sweep``.
    figure : str, keyword-only
        The column of results.csv the method-against-method scatter compares (one of
        :data:`pipeline.choices.SCATTER_FIGURES`).

    Returns
    -------
    dict
        ``path`` of the page, ``rows`` in its table, ``skipped`` lines of results.csv (cut or
        malformed), ``methods``.
    """
    check_choice("figure", figure)
    folder = Path(folder)
    rows, skipped = read_results(folder)
    methods = list(dict.fromkeys(r["method"] for r in rows))
    latest = _latest(rows)
    summary = summarize(latest, methods)
    options = sorted({json.dumps({k: r[k] for k in OPTIONS}) for r in rows})
    with Transaction() as outputs:
        plots = outputs.stage(folder / "report", folder=True)
        names = _plots(latest, methods, figure, plots.path)
        page = outputs.stage(folder / PAGE)
        choose = "".join(f"<option>{html.escape(m)}</option>" for m in methods)
        images = "".join(f"<img src='report/{n}' alt='{n[:-4]}'>" for n in names)
        scatter_note = "" if len(methods) > 1 else "<p>One method only: no scatter.</p>"
        skipped_note = (f"<p class='warn'>{skipped} line(s) of results.csv skipped (cut short or malformed).</p>"
                        if skipped else "")
        page.path.write_text(f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>mrmorph sweep: {html.escape(folder.name)}</title>
<style>{_STYLE}</style></head><body>
<h1>Sweep report: {html.escape(folder.name)}</h1>
<p>{len(rows)} rows, {len({(r['source'], r['target']) for r in rows})} pairs, methods {html.escape(', '.join(methods))};
options {html.escape('; '.join(options))}.</p>{skipped_note}
<h2>Summary</h2>{_summary_table(summary)}
<h2>Distributions</h2>{images}{scatter_note}
<p>Scatter: {html.escape(figure.replace('_', ' '))} of {html.escape(methods[0])} (x) against each other method (y),
one point per pair; points above the grey line are worse for the other method.</p>
<h2>Worst pairs</h2><p>Per method, the {WORST} pairs with the most self-intersecting frames and with the
largest extent (relative to the inputs'), and every failure.</p>{_worst(latest, methods, folder)}
<h2>All rows</h2>
<p>Method <select id="method"><option value="">all</option>{choose}</select>
status <select id="status"><option value="">all</option><option value="ok">ok</option>
<option value="failed">failed</option></select>
<span id="shown">{len(rows)}</span> rows shown. Click a column's head to sort.</p>
{_rows_table(rows, folder)}
<script>{_SCRIPT}</script>
</body></html>
""", encoding="utf-8")
    return {"path": folder / PAGE, "rows": len(rows), "skipped": skipped, "methods": methods}
