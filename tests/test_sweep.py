import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from shapes import DATA

from pipeline import InputError
from pipeline.cli import main
from pipeline.sweep import sweep
from pipeline.sweep.pairs import find_images, make_pairs
from pipeline.sweep.results import COLUMNS, SECONDS, Lock

IMAGES = [DATA / "mpeg7" / f"{n}.png" for n in ("bat-1", "bird-1", "ray-1", "tree-1")]
FAST = {"points": 96, "frames": 9}


def _rows(path):
    with open(path, newline="") as fp:
        return list(csv.DictReader(fp))


def _comparable(rows):
    return sorted(tuple((k, r[k]) for k in COLUMNS if k not in SECONDS) for r in rows)


def _sweep_command(images, out, *extra):
    return [sys.executable, "-m", "pipeline", "sweep", *map(str, images), "-o", str(out), "-q", *extra]


def _children(pid):
    """Process ids whose parent is ``pid`` (Linux /proc)."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def _alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _wait_for(predicate, timeout=30.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def test_find_images_from_files_folders_and_patterns():
    found = find_images([DATA / "maps", str(DATA / "mpeg7" / "bat-*.png"), IMAGES[0]])
    assert found[:6] == sorted((DATA / "maps").glob("*.png"))
    assert [p.name for p in found[6:]] == ["bat-1.png", "bat-2.png"]  # bat-1 only once
    assert all(p.is_absolute() for p in found)
    with pytest.raises(InputError, match="no such file, folder or pattern"):
        find_images(["nothing-*.png"])


def test_random_pairs_never_repeat_and_are_unordered_unless_asked():
    pairs = make_pairs(range(46), "random:600")
    assert len(pairs) == 600 and len({frozenset(p) for p in pairs}) == 600  # no repeat, no (b, a) after (a, b)
    assert all(a != b for a, b in pairs)
    assert sorted(map(sorted, make_pairs(range(3), "random:3"))) == [[0, 1], [0, 2], [1, 2]]
    with pytest.raises(InputError, match="3 images give only 3 pairs"):
        make_pairs(range(3), "random:6")
    ordered = make_pairs(range(3), "random:6", ordered=True)
    assert len(set(ordered)) == 6
    assert make_pairs(range(5), "random:3") == make_pairs(range(5), "random:3")  # seeded
    assert make_pairs(range(5), "random:3:1") != make_pairs(range(5), "random:3:2")
    assert len(make_pairs(range(4), "all")) == 6 and len(make_pairs(range(4), "all", ordered=True)) == 12


def test_pair_files_are_read_relative_and_once(tmp_path):
    listed = tmp_path / "pairs.csv"
    listed.write_text("source,target\na.png,b.png\nc.png,d.png\na.png,b.png\nb.png,a.png\n")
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
    assert all(r["target"].endswith("bad.png") and "not an image: it starts like no PNG" in r["status"] for r in failed)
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


def test_a_path_and_its_absolute_path_are_one_image(tmp_path, monkeypatch):
    monkeypatch.chdir(DATA / "mpeg7")
    out = tmp_path / "res"
    sweep(["bat-1.png", "bird-1.png"], out, methods=["linear"], workers=1, **FAST)
    again = sweep([DATA / "mpeg7" / "bat-1.png", DATA / "mpeg7" / "bird-1.png"], out, methods=["linear"], workers=1, **FAST)
    assert again["rows"] == [] and again["skipped"] == 1
    assert _rows(out / "results.csv")[0]["source"] == str(DATA / "mpeg7" / "bat-1.png")  # absolute for every worker


def test_the_summary_is_over_this_runs_pairs(tmp_path):
    out = tmp_path / "res"
    sweep(IMAGES[:3], out, methods=["linear"], workers=1, **FAST)  # two pairs
    result = sweep(IMAGES[2:], out, methods=["linear"], workers=1, **FAST)  # one other pair
    assert result["summary"]["linear"]["pairs"] == 1 and result["pairs"] == 1
    assert json.loads((out / "summary.json").read_text())["methods"]["linear"]["pairs"] == 1


def test_seconds_are_apart_and_the_warm_up_is_not_counted(tmp_path, monkeypatch):
    """Three seconds apart (contours, morph, measure) in every row, and none holds the warm-up: a warm-up
    made to take 5 s leaves every figure far below it, whatever the machine is doing."""
    import pipeline.sweep.pair as sw

    def slow_warm_up(methods, coarse):
        time.sleep(5.0)
        sw._WARM = True

    monkeypatch.setattr(sw, "_WARM", False)
    monkeypatch.setattr(sw, "_warm_up", slow_warm_up)
    sweep(IMAGES[:2], tmp_path / "res", methods=["mr", "linear"], workers=1, **FAST)
    rows = _rows(tmp_path / "res" / "results.csv")
    assert len(rows) == 2
    for r in rows:
        assert all(0 <= float(r[k]) < 2.5 for k in SECONDS), r  # the five seconds of warm-up are in none


def test_a_sheet_that_cannot_be_written_is_a_row_not_the_end(tmp_path):
    out = tmp_path / "res"
    (out / "sheets" / "bat-1__bird-1.png").mkdir(parents=True)  # a folder where the sheet goes
    result = sweep(IMAGES[:3], out, methods=["linear"], workers=1, sheets=True, **FAST)
    status = {Path(r["source"]).stem: r["status"] for r in result["rows"]}
    assert status["bird-1"] == "ok"
    assert status["bat-1"].startswith("the contact sheet failed") and "is a folder" in status["bat-1"]


def test_processes_give_the_same_rows_as_one_process(tmp_path):
    sweep(IMAGES, tmp_path / "one", methods=["mr", "intrinsic"], workers=1, **FAST)
    sweep(IMAGES, tmp_path / "two", methods=["mr", "intrinsic"], workers=2, **FAST)
    assert _comparable(_rows(tmp_path / "one" / "results.csv")) == _comparable(_rows(tmp_path / "two" / "results.csv"))


def test_dask_cluster_gives_the_same_rows_and_a_dead_worker_is_a_row(tmp_path):
    distributed = pytest.importorskip("distributed")  # the test extra installs it: this runs in CI
    import dask

    sweep(IMAGES, tmp_path / "local", methods=["mr", "linear"], workers=1, **FAST)
    # a worker that dies on one pair, made so by a preload script in the workers (no hook in the package)
    preload = tmp_path / "die_on_ray.py"
    preload.write_text(  # a worker may import it twice: patch once
        "import os\nimport pipeline.sweep.workers as sw\n"
        "if not hasattr(sw, '_real_run_pair'):\n"
        "    sw._real_run_pair = sw.run_pair\n"
        "    def run_pair(source, target, *args, **kwargs):\n"
        "        if 'ray-1' in str(source):\n            os._exit(9)\n"
        "        return sw._real_run_pair(source, target, *args, **kwargs)\n"
        "    sw.run_pair = run_pair\n"
    )
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):  # no retries: a death is final
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                      processes=True, silence_logs=50) as cluster:
            sweep(IMAGES, tmp_path / "dask", methods=["mr", "linear"], scheduler=cluster.scheduler_address, **FAST)
        # one worker per pair: Dask hands a few tasks to each worker at once, and with two workers a
        # second pair could be waiting on the dying one and die with it (1 run in 15)
        with distributed.LocalCluster(n_workers=len(IMAGES) - 1, threads_per_worker=1, host="127.0.0.1",
                                      dashboard_address=None, processes=True, silence_logs=50,
                                      preload=[str(preload)]) as cluster:
            result = sweep(IMAGES, tmp_path / "dying", methods=["linear"], scheduler=cluster.scheduler_address, **FAST)
    assert _comparable(_rows(tmp_path / "local" / "results.csv")) == _comparable(_rows(tmp_path / "dask" / "results.csv"))
    status = {Path(r["source"]).stem: r["status"] for r in result["rows"]}
    assert status["bat-1"] == "ok" and status["bird-1"] == "ok"
    assert status["ray-1"].startswith("the Dask worker failed on this pair")


def test_unreachable_or_nonsense_scheduler_is_a_clear_error(tmp_path, monkeypatch, capsys):
    pytest.importorskip("distributed")
    import pipeline.sweep.workers as sw

    monkeypatch.setattr(sw, "CONNECT_TIMEOUT", 1)
    with pytest.raises(InputError, match="cannot reach the Dask scheduler"):
        sweep(IMAGES[:2], tmp_path / "r", methods=["linear"], scheduler="tcp://127.0.0.1:9", **FAST)
    argv = ["sweep", *map(str, IMAGES[:2]), "-o", str(tmp_path / "r2"), "--scheduler", "nonsense://x", "--methods", "linear"]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "nonsense://x: cannot reach the Dask scheduler" in err


def test_sweep_command_prints_the_table(tmp_path, capsys):
    code = main(["sweep", *map(str, IMAGES[:3]), "-o", str(tmp_path / "r"), "--methods", "mr,linear",
                 "--points", "96", "--frames", "9", "--workers", "1"])
    out = capsys.readouterr().out
    assert code == 0 and "2 pairs: 4 rows written (0 failed)" in out and "| mr | 2 | 0 |" in out
    assert main(["sweep", str(IMAGES[0]), "-o", str(tmp_path / "r2"), "--methods", "cubic"]) == 2
    assert "'cubic' is not a valid method" in capsys.readouterr().err


def test_matchings_are_rows_of_their_own(tmp_path):
    out = tmp_path / "res"
    sweep(IMAGES[:2], out, methods=["mr"], workers=1, **FAST)
    sweep(IMAGES[:2], out, methods=["mr"], workers=1, match="elastic", **FAST)
    rows = _rows(out / "results.csv")
    assert [r["match"] for r in rows] == ["minx", "elastic"] and all(r["status"] == "ok" for r in rows)
    assert float(rows[0]["travel"]) != float(rows[1]["travel"])
    with pytest.raises(InputError, match="not a valid match"):
        sweep(IMAGES[:2], out, methods=["mr"], workers=1, match="best", **FAST)


def test_a_link_loop_in_a_sweep_folder_fails_its_own_rows(tmp_path):
    folder = tmp_path / "images"
    folder.mkdir()
    for p in IMAGES[:2]:
        (folder / p.name).write_bytes(p.read_bytes())
    (folder / "loop.png").symlink_to(folder / "loop.png")
    result = sweep([folder], tmp_path / "res", methods=["linear"], workers=1, **FAST)
    status = {Path(r["target"]).name: r["status"] for r in result["rows"]}
    assert status["loop.png"].endswith("cannot open it (too many levels of symbolic links)") and status["bird-1.png"] == "ok"


def test_a_second_sweep_on_the_same_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "res"
    out.mkdir()
    lock = Lock(out)  # a sweep that runs
    try:
        code = main(["sweep", *map(str, IMAGES[:2]), "-o", str(out), "--methods", "linear"])
    finally:
        lock.release()
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and f"pid {os.getpid()}" in err and "another sweep" in err
    assert not (out / "results.csv").exists()
    assert main(["sweep", *map(str, IMAGES[:2]), "-o", str(out), "--methods", "linear", "-q"]) == 0  # free again


SLOW = ["--methods", "mr,linear", "--points", "1536", "--frames", "101", "--workers", "2"]


def test_a_killed_worker_fails_its_pair_and_nothing_else(tmp_path):
    out = tmp_path / "res"
    with subprocess.Popen(_sweep_command(IMAGES, out, *SLOW), stderr=subprocess.PIPE, text=True) as run:
        assert _wait_for(lambda: len(_children(run.pid)) >= 2 and (out / "results.csv").exists())
        time.sleep(0.3)
        victim = _children(run.pid)[0]
        os.kill(victim, signal.SIGKILL)
        assert run.wait(timeout=120) == 0, run.stderr.read()
    rows = _rows(out / "results.csv")
    assert len(rows) == 3 * 2  # every pair has its rows
    dead = [r for r in rows if r["status"] != "ok"]
    assert all("the worker process died on this pair (killed by signal 9" in r["status"] for r in dead)
    assert len({(r["source"], r["target"]) for r in dead}) <= 1  # only the pair it was running
    again = subprocess.run(_sweep_command(IMAGES, out, *SLOW), capture_output=True, text=True)
    assert again.returncode == 0 and len(_rows(out / "results.csv")) == 6  # failures are rows: done, not redone


@pytest.mark.parametrize("how, code", [(signal.SIGKILL, -9), (signal.SIGTERM, 143)])
def test_workers_end_with_the_sweep(tmp_path, how, code):
    with subprocess.Popen(_sweep_command(IMAGES, tmp_path / "res", *SLOW), stderr=subprocess.PIPE, text=True) as run:
        assert _wait_for(lambda: len(_children(run.pid)) >= 2)
        workers = _children(run.pid)
        time.sleep(0.5)
        run.send_signal(how)
        assert run.wait(timeout=30) == code
        err = run.stderr.read().strip()
    if how == signal.SIGTERM:
        assert err == "mrmorph: terminated; the rows written so far are kept: run the same command to resume"
    assert _wait_for(lambda: not any(_alive(p) for p in workers), timeout=10)


@pytest.mark.parametrize("to_group", [False, True], ids=["to-the-sweep", "to-its-group"])
@pytest.mark.parametrize("wait", [0.0, 0.5])
def test_two_quick_ctrl_c_stop_the_sweep(tmp_path, to_group, wait):
    """Ctrl-C twice, 50 ms apart, to the sweep or to its whole process group (as a terminal sends it), while
    its workers start or after: exit 130 and one line; no worker survives, none prints a word."""
    command = _sweep_command(IMAGES, tmp_path / "res", *SLOW)
    with subprocess.Popen(command, stderr=subprocess.PIPE, text=True, start_new_session=True) as run:
        assert _wait_for(lambda: len(_children(run.pid)) >= (2 if wait else 1))
        workers = _children(run.pid)
        time.sleep(wait)
        for _ in range(2):
            os.killpg(run.pid, signal.SIGINT) if to_group else run.send_signal(signal.SIGINT)
            time.sleep(0.05)
        code = run.wait(timeout=30)
        err = run.stderr.read()
    assert code == 130 and err == "mrmorph: interrupted; the rows written so far are kept: run the same command to resume\n", err
    assert _wait_for(lambda: not any(_alive(p) for p in workers + _children(run.pid)), timeout=10)


def test_killed_at_random_moments_and_rerun_it_ends_with_the_rows_of_one_run(tmp_path):
    """The durability check of the issue: 60 MPEG-7 images, SIGKILL at 10 random moments, rerun each time (and at more
    moments while fewer than 3 kills landed in the middle of writing rows: on a loaded machine a run may finish its
    rows before the kill, and the suite once saw 2)."""
    import tarfile

    import numpy as np

    folder = tmp_path / "images"
    with tarfile.open(DATA / "mpeg7" / "full.tar.gz") as tar:
        members = sorted((m for m in tar.getmembers() if m.name.endswith(".gif")), key=lambda m: m.name)
        for m in members[::23][:60]:  # 60 images across the classes
            (folder / Path(m.name).name).parent.mkdir(exist_ok=True)
            (folder / Path(m.name).name).write_bytes(tar.extractfile(m).read())
    command = [sys.executable, "-m", "pipeline", "sweep", str(folder), "-q", "--methods", "mr,linear",
               "--points", "384", "--frames", "21", "--workers", "2", "-o"]  # rows come from 1 s to about 4 s
    subprocess.run(command + [str(tmp_path / "clean")], check=True)
    expected = _comparable(_rows(tmp_path / "clean" / "results.csv"))
    assert len(expected) == 59 * 2
    out, cut = tmp_path / "killed", 0
    rng = np.random.default_rng(5)
    count = lambda: len(_rows(out / "results.csv")) if (out / "results.csv").exists() else 0  # noqa: E731
    for k in range(20):  # 10 kills, and more (up to 20) until 3 have landed while rows were written
        if k >= 10 and cut >= 3:
            break
        before = count()
        with subprocess.Popen(command + [str(out)]) as run:
            if k % 4 == 3:  # now and then a moment during start-up, before any row
                time.sleep(rng.uniform(0.0, 1.0))
            else:  # else a random moment once this run is writing rows
                _wait_for(lambda: count() > before or run.poll() is not None, timeout=60)  # noqa: B023
                time.sleep(rng.uniform(0.0, 0.3))
            run.kill()
        cut += before < count() < len(expected)  # killed in the middle of writing rows
    subprocess.run(command + [str(out)], check=True)
    assert cut >= 3  # the kills did land while rows were being written
    assert _comparable(_rows(out / "results.csv")) == expected  # no duplicate, no lost row, no cut line
    assert (out / "results.csv").read_bytes().endswith(b"\n")


def test_points_auto_and_the_path_each_pair_took(tmp_path):
    """``--points auto`` gives each pair the command line's resolution (the smallest D * 2**n not
    below the longer outline's length); the path column says where the robust morph took the flow
    path: the drawn spiral to the circle, which crosses itself under mr-plain."""
    from pipeline.contour import contour_length
    from pipeline.shapes import prepare_shapes

    drawn = [DATA / "drawn" / "spiral.png", DATA / "drawn" / "circle.png"]
    out = tmp_path / "res"
    assert main(["sweep", *map(str, drawn), "-o", str(out), "-q", "--workers", "1", "--points", "auto",
                 "--methods", "mr,mr-plain", "--frames", "41"]) == 0
    rows = {r["method"]: r for r in _rows(out / "results.csv")}
    longest = max(contour_length(s.contour) for s in prepare_shapes(drawn, points=96)[0])
    assert int(rows["mr"]["vertices"]) == 3 * 2 ** int(np.ceil(np.log2(longest / 3))) == 6144
    assert rows["mr"]["points"] == "auto"
    assert rows["mr"]["path"] == "flow" and int(rows["mr"]["self_intersecting_frames"]) == 0
    assert rows["mr-plain"]["path"] == "mr" and int(rows["mr-plain"]["self_intersecting_frames"]) > 10
    with pytest.raises(InputError, match="points must be 'auto' or a whole number"):
        sweep(drawn, tmp_path / "x", points="many")


GLYPHS = DATA / "parts" / "glyphs"


def test_parts_all_rows_count_the_rings_and_their_meetings(tmp_path):
    out = tmp_path / "res"
    images = [GLYPHS / "upper_A.png", GLYPHS / "upper_B.png", DATA / "drawn" / "circle.png"]
    sweep(images, out, methods=["mr", "intrinsic"], workers=1, parts="all", points=384, frames=21, sheets=True)
    rows = {(Path(r["source"]).stem, r["method"]): r for r in _rows(out / "results.csv")}
    ab = rows["upper_A", "mr"]
    assert ab["status"] == "ok" and ab["parts"] == "all" and ab["path"] == "parts"
    assert (ab["source_rings"], ab["target_rings"], ab["ring_crossing_frames"], ab["self_intersecting_frames"]) == ("2", "3",
                                                                                                                    "0", "0")
    assert "open chains" in rows["upper_A", "intrinsic"]["status"]  # a failed row, not a failed sweep
    one = rows["upper_B", "mr"]  # B to a circle: the circle has one ring, the B three
    assert (one["source_rings"], one["target_rings"]) == ("3", "1")
    assert (out / "sheets" / "upper_A__upper_B.png").exists()
    # the same pairs with the default parts are other rows
    sweep(images, out, methods=["mr"], workers=1, points=384, frames=21)
    assert sorted(r["parts"] for r in _rows(out / "results.csv") if r["method"] == "mr") == ["all", "all", "largest",
                                                                                              "largest"]


@pytest.mark.parametrize("ending", ["\n", "\r\n"])
def test_a_results_file_of_the_version_before_rings_is_resumed(tmp_path, ending):
    from pipeline.sweep.results import BEFORE_RINGS

    out = tmp_path / "res"
    sweep(IMAGES[:2], out, methods=["linear"], workers=1, **FAST)
    rows = _rows(out / "results.csv")
    with open(out / "results.csv", "w", newline="") as fp:  # as the version before rings wrote it
        writer = csv.DictWriter(fp, BEFORE_RINGS, extrasaction="ignore", lineterminator=ending)
        writer.writeheader()
        writer.writerows(rows)
    again = sweep(IMAGES[:2], out, methods=["linear", "mr"], workers=1, **FAST)
    assert again["skipped"] == 1 and len(again["rows"]) == 1  # the old row counts as done
    now = _rows(out / "results.csv")
    assert list(now[0]) == list(COLUMNS) and len(now) == 2
    assert _comparable(now[:1]) == _comparable(rows) and now[0]["parts"] == "largest"
