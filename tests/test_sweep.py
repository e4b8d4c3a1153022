import csv
import json

import pytest
from shapes import DATA

from pipeline import InputError
from pipeline.cli import main
from pipeline.sweep import COLUMNS, find_images, make_pairs, sweep

IMAGES = [DATA / "mpeg7" / f"{n}.png" for n in ("bat-1", "bird-1", "ray-1", "tree-1")]
FAST = {"points": 96, "frames": 9}


def _rows(path):
    with open(path, newline="") as fp:
        return list(csv.DictReader(fp))


def _comparable(rows):
    return sorted(tuple((k, r[k]) for k in COLUMNS if k != "seconds") for r in rows)


def test_find_images_from_files_folders_and_patterns():
    found = find_images([DATA / "maps", str(DATA / "mpeg7" / "bat-*.png"), IMAGES[0]])
    assert found[:6] == sorted((DATA / "maps").glob("*.png"))
    assert [p.name for p in found[6:]] == ["bat-1.png", "bat-2.png"]  # bat-1 only once
    with pytest.raises(InputError, match="no such file, folder or pattern"):
        find_images(["nothing-*.png"])


def test_pair_choices(tmp_path):
    assert len(make_pairs(range(5), "all")) == 10
    assert make_pairs(range(5), "random:3") == make_pairs(range(5), "random:3")  # seeded
    assert make_pairs(range(5), "random:3:1") != make_pairs(range(5), "random:3:2")
    listed = tmp_path / "pairs.csv"
    listed.write_text("source,target\na.png,b.png\nc.png,d.png\n")
    assert make_pairs([], str(listed)) == [(tmp_path / "a.png", tmp_path / "b.png"), (tmp_path / "c.png", tmp_path / "d.png")]
    with pytest.raises(InputError, match="not a valid pair choice"):
        make_pairs(range(3), "every")


def test_sweep_writes_rows_summary_and_sheets_and_fails_only_bad_rows(tmp_path):
    bad = tmp_path / "bad.png"
    bad.write_text("not an image")
    out = tmp_path / "res"
    result = sweep(IMAGES[:3] + [bad], out, methods=["mr", "linear"], workers=1, sheets=True, **FAST)
    rows = _rows(out / "results.csv")
    assert len(rows) == 3 * 2 and list(rows[0]) == list(COLUMNS)
    good = [r for r in rows if r["status"] == "ok"]
    assert len(good) == 4  # bat-bird, bird-ray by two methods
    failed = [r for r in rows if r["status"] != "ok"]
    assert all(r["target"].endswith("bad.png") and "cannot read it as an image" in r["status"] for r in failed)
    assert all(float(r["end_error"]) < 1e-9 for r in good)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["methods"]["mr"]["ok"] == 2 and summary["methods"]["mr"]["failed"] == 1
    assert summary["methods"]["linear"]["self_intersecting_frames"] == sum(
        int(r["self_intersecting_frames"]) for r in good if r["method"] == "linear"
    )
    assert sorted(p.name for p in (out / "sheets").iterdir()) == ["bat-1__bird-1.png", "bird-1__ray-1.png"]
    assert result["skipped"] == 0


def test_rerun_skips_done_rows_and_drops_a_cut_line(tmp_path):
    out = tmp_path / "res"
    sweep(IMAGES, out, methods=["linear"], workers=1, **FAST)
    first = _rows(out / "results.csv")
    # a crash in the middle of writing a row: the file ends in half a line
    with open(out / "results.csv", "a") as fp:
        fp.write("/x/a.png,/x/b.png,mr,96,9")
    again = sweep(IMAGES, out, methods=["linear", "mr"], workers=1, **FAST)
    assert again["skipped"] == 3 and len(again["rows"]) == 3  # only the new method ran
    rows = _rows(out / "results.csv")
    assert len(rows) == 6 and _comparable(rows[:3]) == _comparable(first)
    assert sweep(IMAGES, out, methods=["linear", "mr"], workers=1, **FAST)["rows"] == []
    # other options are other rows
    assert len(sweep(IMAGES, out, methods=["linear"], workers=1, points=192, frames=9)["rows"]) == 3


def test_processes_give_the_same_rows_as_one_process(tmp_path):
    sweep(IMAGES, tmp_path / "one", methods=["mr", "intrinsic"], workers=1, **FAST)
    sweep(IMAGES, tmp_path / "two", methods=["mr", "intrinsic"], workers=2, **FAST)
    assert _comparable(_rows(tmp_path / "one" / "results.csv")) == _comparable(_rows(tmp_path / "two" / "results.csv"))


def test_dask_cluster_gives_the_same_rows(tmp_path):
    distributed = pytest.importorskip("distributed")  # the test extra installs it: this runs in CI
    sweep(IMAGES, tmp_path / "local", methods=["mr", "linear"], workers=1, **FAST)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                  processes=True, silence_logs=50) as cluster:
        sweep(IMAGES, tmp_path / "dask", methods=["mr", "linear"], scheduler=cluster.scheduler_address, **FAST)
    assert _comparable(_rows(tmp_path / "local" / "results.csv")) == _comparable(_rows(tmp_path / "dask" / "results.csv"))


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    pytest.importorskip("distributed")
    with pytest.raises(InputError, match="cannot reach the Dask scheduler"):
        sweep(IMAGES[:2], tmp_path / "r", methods=["linear"], scheduler="tcp://127.0.0.1:9", **FAST)


def test_sweep_command_prints_the_table(tmp_path, capsys):
    code = main(["sweep", *map(str, IMAGES[:3]), "-o", str(tmp_path / "r"), "--methods", "mr,linear",
                 "--points", "96", "--frames", "9", "--workers", "1"])
    out = capsys.readouterr().out
    assert code == 0 and "2 pairs: 4 rows written (0 failed)" in out and "| mr | 2 | 0 |" in out
    assert main(["sweep", str(IMAGES[0]), "-o", str(tmp_path / "r2"), "--methods", "cubic"]) == 2
    assert "'cubic' is not a valid method" in capsys.readouterr().err


def test_a_killed_worker_loses_no_written_row(tmp_path, monkeypatch):
    import os

    import pipeline.sweep as sw

    real = sw.run_pair

    def dies_on_ray(source, target, *args, **kwargs):
        if "ray" in str(source):
            os._exit(9)  # the worker process is killed in the middle of its task
        return real(source, target, *args, **kwargs)

    monkeypatch.setattr(sw, "run_pair", dies_on_ray)  # the forked workers inherit it
    out = tmp_path / "res"
    with pytest.raises(InputError, match="worker process died"):
        sweep(IMAGES, out, methods=["linear"], workers=2, **FAST)
    kept = _rows(out / "results.csv")
    assert all(r["status"] == "ok" for r in kept) and not any("ray-1" in r["source"] for r in kept)
    assert (out / "results.csv").read_text().endswith("\n")
    monkeypatch.setattr(sw, "run_pair", real)
    again = sweep(IMAGES, out, methods=["linear"], workers=2, **FAST)
    assert again["skipped"] == len(kept) and len(_rows(out / "results.csv")) == 3


def test_matchings_are_rows_of_their_own(tmp_path):
    out = tmp_path / "res"
    sweep(IMAGES[:2], out, methods=["mr"], workers=1, **FAST)
    sweep(IMAGES[:2], out, methods=["mr"], workers=1, match="elastic", **FAST)
    rows = _rows(out / "results.csv")
    assert [r["match"] for r in rows] == ["minx", "elastic"] and all(r["status"] == "ok" for r in rows)
    assert float(rows[0]["travel"]) != float(rows[1]["travel"])
    with pytest.raises(InputError, match="not a valid match"):
        sweep(IMAGES[:2], out, methods=["mr"], workers=1, match="best", **FAST)
