"""The sweep's page (pipeline.sweep.page, report.html): summary, plots, worst pairs, every row, in a real browser."""

import csv
from html.parser import HTMLParser

import numpy as np
import pytest
from shapes import DATA, chromium, grey, label_rows

from pipeline import InputError
from pipeline.cli import main
from pipeline.render import LABEL_HEIGHT
from pipeline.sweep import sweep
from pipeline.sweep.page import build_page, read_results

IMAGES = [DATA / "mpeg7" / f"{n}.png" for n in ("bat-1", "bird-1", "ray-1")]
FAST = {"points": 96, "frames": 9}


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A small sweep with sheets: two good pairs and one whose target is not an image."""
    folder = tmp_path_factory.mktemp("sweep")
    bad = folder / "broken.png"
    bad.write_text("not an image")
    out = folder / "res"
    sweep(IMAGES + [bad], out, methods=["mr", "linear"], workers=1, sheets=True, **FAST)
    with open(out / "results.csv", newline="") as fp:
        rows = list(csv.DictReader(fp))
    return out, rows


class _Page(HTMLParser):
    """The rows of the table #rows and the sources of the images of a page."""

    def __init__(self):
        super().__init__()
        self.rows, self.images, self.refs, self._in = [], [], [], False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table":
            self._in = a.get("id") == "rows"
        if tag == "tr" and self._in and "data-method" in a:
            self.rows.append(a)
        if tag == "img":
            self.images.append(a["src"])
        for key in ("src", "href"):
            if key in a:
                self.refs.append(a[key])


def test_the_sweep_writes_a_report_whose_table_has_every_row(swept):
    out, rows = swept
    page = _Page()
    page.feed((out / "report.html").read_text())
    assert len(page.rows) == len(rows) == 6
    assert sum(r["data-status"] == "failed" for r in page.rows) == 2
    for src in page.images:  # every image is a file beside the page
        assert (out / src).is_file() and not src.startswith(("http:", "https:", "//", "/"))
    assert {"report/distributions.png", "report/scatter.png"} <= set(page.images)
    assert any(src.startswith("sheets/") for src in page.images)  # the worst pairs show their sheets
    assert not [r for r in page.refs if "://" in r]


def test_report_of_a_folder_without_results_is_one_line_exit_2(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no results.csv" in err[0] and str(tmp_path) in err[0]
    assert not (tmp_path / "report.html").exists()
    assert main(["report", str(tmp_path / "missing")]) == 2
    (tmp_path / "results.txt").write_text("x")
    assert main(["report", str(tmp_path / "results.txt")]) == 2
    assert "not a folder" in capsys.readouterr().err


def test_report_of_a_cut_results_file_keeps_the_whole_rows_and_says_what_it_skipped(swept, tmp_path, capsys):
    out, rows = swept
    folder = tmp_path / "cut"
    folder.mkdir()
    data = (out / "results.csv").read_bytes()
    cut = data + data.splitlines(keepends=True)[1][:40]  # a crash in the middle of writing a row
    (folder / "results.csv").write_bytes(cut)
    assert main(["report", str(folder)]) == 0
    said = capsys.readouterr().out
    assert f"{len(rows)} rows" in said and "1 line(s) of results.csv skipped" in said
    page = _Page()
    page.feed((folder / "report.html").read_text())
    assert len(page.rows) == len(rows)
    assert (folder / "results.csv").read_bytes() == cut  # the report only reads
    whole, skipped = read_results(folder)
    assert len(whole) == len(rows) and skipped == 1


def test_bad_figure_and_foreign_csv_are_clear_errors(swept, tmp_path):
    out, _ = swept
    with pytest.raises(InputError, match="'colour' is not a valid figure, must be one of 'area_deviation'"):
        build_page(out, figure="colour")
    (tmp_path / "results.csv").write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="not a results file"):
        build_page(tmp_path)


def _driver():
    return chromium(logging=True)


def test_the_report_in_a_real_browser(swept):
    """Headless Chromium: images load, one table row per result row, sorting, the failure's message, no network."""
    import json

    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    out, rows = swept
    driver = _driver()
    try:
        driver.get((out / "report.html").as_uri())
        widths = driver.execute_script(
            "return Array.from(document.images).map(i => i.complete ? i.naturalWidth : 0)")
        assert len(widths) >= 3 and min(widths) > 0
        body = driver.find_elements(By.CSS_SELECTOR, "#rows tbody tr")
        assert len(body) == len(rows)
        heads = driver.find_elements(By.CSS_SELECTOR, "#rows thead th")
        col = [h.text.strip().lower() for h in heads].index("area deviation")

        def column():
            cells = driver.execute_script(
                f"return Array.from(document.querySelectorAll('#rows tbody tr')).map(r => r.cells[{col}].textContent)")
            return [float(c) for c in cells if c]

        before = column()
        heads[col].click()
        up = column()
        assert up == sorted(up) and sorted(up) == sorted(before)
        heads[col].click()
        assert column() == sorted(up, reverse=True)
        failed = driver.find_elements(By.CSS_SELECTOR, "#rows tbody tr[data-status='failed']")
        messages = {r["status"] for r in rows if r["status"] != "ok"}
        assert len(failed) == 2 and all(any(m in f.text for m in messages) for f in failed)
        assert all("not an image: it starts like no PNG" in m for m in messages)
        Select(driver.find_element(By.ID, "method")).select_by_visible_text("linear")
        shown = [r for r in driver.find_elements(By.CSS_SELECTOR, "#rows tbody tr") if r.is_displayed()]
        assert len(shown) == sum(r["method"] == "linear" for r in rows)
        Select(driver.find_element(By.ID, "status")).select_by_value("failed")
        shown = [r for r in driver.find_elements(By.CSS_SELECTOR, "#rows tbody tr") if r.is_displayed()]
        assert len(shown) == 1 and "linear" in shown[0].text
        requested = [json.loads(e["message"])["message"] for e in driver.get_log("performance")]
        urls = [m["params"]["request"]["url"] for m in requested if m["method"] == "Network.requestWillBeSent"]
        assert urls and all(u.startswith(("file://", "data:")) for u in urls), urls
    finally:
        driver.quit()


def test_sweep_sheets_name_the_pair_and_each_row_its_method(swept):
    out, _ = swept
    sheet = grey(out / "sheets" / "bat-1__bird-1.png")
    title, body = sheet[:LABEL_HEIGHT], sheet[LABEL_HEIGHT + 4 :]
    assert title.any()  # the pair
    strips = label_rows(body, 160)
    assert len(strips) == 2  # mr, linear
    assert all(s.any() for s in strips) and not np.array_equal(strips[0], strips[1])


def test_a_report_that_cannot_be_written_leaves_the_sweep_done(tmp_path, monkeypatch, capsys):
    import pipeline.sweep.page as page

    def full_disk(folder, **kwargs):
        raise InputError(f"{folder}/report.html: cannot write it (no space left on the device)")

    monkeypatch.setattr(page, "build_page", full_disk)
    out = tmp_path / "res"
    code = main(["sweep", *map(str, IMAGES[:2]), "-o", str(out), "--methods", "linear", "--points", "96",
                 "--frames", "9", "--workers", "1"])
    captured = capsys.readouterr()
    assert code == 0 and "report was not written" in captured.err and "mrmorph report" in captured.err
    rows, skipped = read_results(out)
    assert len(rows) == 1 and skipped == 0 and not (out / "report.html").exists()


def test_rows_of_the_wrong_number_of_fields_are_skipped_and_counted(swept, tmp_path):
    from pipeline.sweep.results import parse_results

    out, rows = swept
    lines = (out / "results.csv").read_bytes().splitlines(keepends=True)
    bad = lines[:2] + [b"/x/a.png,/x/b.png,mr\n", b"/x/a.png,/x/b.png,mr" + b",1" * 40 + b"\n"] + lines[2:]
    whole, skipped = parse_results(b"".join(bad), tmp_path / "results.csv")
    assert skipped == 2 and whole == rows
