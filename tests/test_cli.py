import functools
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from shapes import DATA

from pipeline.cli import main

BAT, BIRD = str(DATA / "mpeg7" / "bat-1.png"), str(DATA / "mpeg7" / "bird-1.png")
CAMEL = str(DATA / "mpeg7" / "camel-1.png")


def test_no_arguments_morphs_the_default_pair(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main([]) == 0
    out = capsys.readouterr().out
    assert out.startswith("wrote morph.gif: 61 frames of 1024x1024")
    with Image.open(tmp_path / "morph.gif") as im:
        assert im.n_frames == 61 and im.info["loop"] == 0


def test_console_script_help_teaches():
    run = subprocess.run([sys.executable, "-m", "pipeline", "morph", "--help"], capture_output=True, text=True)
    assert run.returncode == 0
    assert "examples:" in run.stdout and "--anchors" in run.stdout and "--levels" in run.stdout


def test_progress_and_quiet(tmp_path, capsys):
    out = tmp_path / "q.gif"
    assert main(["morph", BAT, BIRD, "-o", str(out), "--frames", "2", "--points", "192", "-q"]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == "" and out.exists()


@functools.lru_cache(maxsize=None)
def _huge_png():
    """A 9000 x 9000 PNG of 100 KB: too many pixels for the default limit."""
    import io

    buf = io.BytesIO()
    Image.fromarray(np.zeros((9000, 9000), np.uint8)).save(buf, format="PNG")
    return buf.getvalue()


def _files(*folders):
    """Every file and folder under the folders, with the bytes of the files (links and pipes by name)."""
    out = {}
    for folder in folders:
        for p in sorted(Path(folder).rglob("*")):
            if p.is_symlink() or not (p.is_file() or p.is_dir()):
                out[p] = "special"
            else:
                out[p] = p.read_bytes() if p.is_file() else "folder"
    return out


def _one_pixel(path):
    img = np.zeros((20, 20), np.uint8)
    img[10, 10] = 255
    Image.fromarray(img).save(path)


CASES = {
    "missing file": (["nope.png", BIRD], "nope.png: no such file"),
    "not an image": (["text.png", BIRD], "text.png: not an image: it starts like no PNG, GIF, JPEG, TIFF or BMP file"),
    "truncated": (["cut.png", BIRD], "cut.png: truncated PNG: the file ends before the image does"),
    "one colour": (["flat.png", BIRD], "flat.png: the image has one colour only"),
    "too small": (["dot.png", BIRD], "dot.png: the foreground is too small"),
    "unknown method": ([BAT, BIRD, "--method", "cubic"], "invalid choice: 'cubic'"),
    "unknown ease": ([BAT, BIRD, "--ease", "bounce"], "invalid choice: 'bounce'"),
    "unknown colour": ([BAT, BIRD, "--color", "sky"], "'sky' is not a colour"),
    "bad extension": ([BAT, BIRD, "-o", "out.avi"], "'.avi' is not a valid output"),
    "points below D": ([BAT, BIRD, "--points", "2"], "--points 2 is below the 3 coarse vertices"),
    "points absurd": ([BAT, BIRD, "--points", "100000000"], "--points 100000000 is too large"),
    "points not a number": ([BAT, BIRD, "--points", "many"], "invalid int value: 'many'"),
    "level out of range": ([BAT, BIRD, "--points", "192", "--level", "9"], "level 9 is out of range"),
    "two anchors": ([BAT, BIRD, "--anchors", "1,2 3,4", "--anchors", "1,2 3,4"], "anchors must be 3 to 8 points"),
    "nine anchors": ([BAT, BIRD] + ["--anchors", " ".join(f"{i},1" for i in range(9))] * 2, "anchors must be 3 to 8 points"),
    "anchor off shape": ([BAT, BIRD, "--anchors", "300,300 1,1 600,1", "--anchors", "1,1 2,2 3,3"], "px from the outline"),
    "anchor counts differ": ([BAT, BIRD, "--anchors", "1,1 2,2 3,3", "--anchors", "1,1 2,2 3,3 4,4"], "same number of anchors"),
    "anchors once": ([BAT, BIRD, "--anchors", "1,1 2,2 3,3"], "once per image"),
    "no output folder": ([BAT, BIRD, "-o", "missing/out.gif"], "does not exist"),
    "output is input": (["copy.gif", BIRD, "-o", "copy.gif"], "would overwrite an input"),
    "one image": ([BAT], "needs a second input"),
    "output is a folder": ([BAT, BIRD, "-o", "afolder.gif"], "afolder.gif: is a folder"),
    "frames output is a file": ([BAT, BIRD, "-o", "afile"], "afile: is a file, not a folder"),
    "input inside the frames folder": (["fr/frame_00000.png", BIRD, "-o", "fr"], "fr: the output folder holds the input image"),
    "sheet names a folder": ([BAT, BIRD, "--sheet", "afolder.png", "-o", "morph.gif"], "afolder.png: is a folder"),
    "a pipe as input": (["pipe.png", BIRD], "pipe.png: is not a regular file"),
    "a link loop as input": (["loop.png", BIRD], "loop.png: cannot open it (too many levels of symbolic links)"),
    "a device as input": (["/dev/zero", BIRD], "/dev/zero: is not a regular file"),
    "NaN in a float TIFF": (["nan.tif", BIRD], "nan.tif: the image holds NaN or infinite values"),
    "too many pixels": (["huge.png", BIRD], "huge.png: the image is 9000x9000 = 81000000 pixels, more than the 40000000 allowed"),
    "a raised pixel limit": (["huge.png", BIRD, "--max-pixels", "90000000"], "huge.png: the image has one colour only"),
    "level and levels": ([BAT, BIRD, "--level", "3", "--levels", "3,2"], "--level and --levels both choose what to render"),
    "coarse and anchors": ([BAT, BIRD, "--coarse", "4", "--anchors", "1,1 2,2 3,3", "--anchors", "1,1 2,2 3,3"],
                           "--coarse 4 and 3 anchors per image"),
    "sheet frames without sheet": ([BAT, BIRD, "--sheet-frames", "4"], "--sheet-frames sets the frames of the contact sheet"),
    "unknown colour syntax": ([BAT, BIRD, "--background", "1,2"], "argument --background: '1,2' is not a colour"),
    "picture too large": ([BAT, BIRD, "--size", "16384x16384"], "16384x16384 = 268435456 pixels, more than the 8388608"),
    "levels make it too large": ([BAT, BIRD, "--size", "2048x2048", "--levels", "5,4,3"], "6144x2048 = 12582912 pixels"),
    "too wide for x264": ([BAT, BIRD, "--size", "8200x500", "--levels", "3,2", "-o", "m.mp4"],
                          "an MP4 (x264) takes at most 16384 on a side"),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_bad_input_is_one_line_exit_2_and_no_output(case, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "text.png").write_text("not an image")
    (tmp_path / "cut.png").write_bytes(Path(BAT).read_bytes()[:400])
    Image.fromarray(np.full((30, 30), 200, np.uint8)).save(tmp_path / "flat.png")
    _one_pixel(tmp_path / "dot.png")
    with Image.open(BAT) as im:
        im.save(tmp_path / "copy.gif")
    (tmp_path / "morph.gif").write_bytes(b"an earlier result")
    (tmp_path / "afolder.gif").mkdir()
    (tmp_path / "afolder.png").mkdir()
    (tmp_path / "afile").write_bytes(b"a file")
    (tmp_path / "fr").mkdir()
    (tmp_path / "fr" / "frame_00000.png").write_bytes(Path(BAT).read_bytes())
    os.mkfifo(tmp_path / "pipe.png")
    (tmp_path / "loop.png").symlink_to(tmp_path / "loop.png")
    Image.fromarray(np.array([[0.0, np.nan], [1.0, 1.0]] * 8, dtype=np.float32)).save(tmp_path / "nan.tif")
    (tmp_path / "huge.png").write_bytes(_huge_png())
    before = _files(tmp_path)
    argv, message = CASES[case]
    code = None
    try:
        code = main(["morph"] + argv + (["-q"] if "-o" not in argv else []))
    except SystemExit as exc:  # argparse's errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert message in err, err
    assert _files(tmp_path) == before  # nothing written, nothing left behind, every byte as it was


def test_anchors_out_of_order(tmp_path, capsys):
    from pipeline.contour import largest_contour
    from pipeline.images import read_mask

    p = largest_contour(read_mask(BAT))
    good = " ".join(f"{x},{y}" for x, y in p[[10, 600, 1200]])
    bad = " ".join(f"{x},{y}" for x, y in p[[10, 1200, 600]])
    assert main(["morph", BAT, BAT, "-o", str(tmp_path / "a.gif"), "--anchors", good, "--anchors", bad, "--frames", "2"]) == 2
    assert "not in contour order" in capsys.readouterr().err
    assert not (tmp_path / "a.gif").exists()
    argv = ["morph", BAT, BAT, "-o", str(tmp_path / "a.gif"), "--anchors", good, "--anchors", good, "--frames", "2", "-q"]
    assert main(argv) == 0


def test_a_bug_keeps_its_traceback(monkeypatch):
    import pipeline.compose

    def broken(*args, **kwargs):
        raise RuntimeError("a bug")

    monkeypatch.setattr(pipeline.compose, "morph_images", broken)
    with pytest.raises(RuntimeError, match="a bug"):
        main(["morph", BAT, BIRD])


@pytest.mark.parametrize("match", ["shift", "elastic"])
@pytest.mark.parametrize("angle", [30, 90, 180])
def test_an_image_and_its_turned_copy_turn_rigidly(tmp_path, match, angle):
    from pipeline import procrustes_distance

    turned = tmp_path / "turned.png"
    with Image.open(CAMEL) as im:
        im.convert("L").rotate(angle, expand=True).save(turned)
    curves = tmp_path / "c.npz"
    argv = [CAMEL, str(turned), "-o", str(tmp_path / "m.gif"), "--match", match, "--curves", str(curves),
            "--frames", "12", "--size", "64x64", "-q"]
    assert main(["morph", *argv]) == 0
    with np.load(curves) as z:
        worst = procrustes_distance(z["points"], z["source"]).max()
        assert json.loads(str(z["options"]))["match"] == match
    assert worst < 0.03  # raster noise of the turned image only
    if angle == 90:  # from the vertices of minimal x, the same pair squeezes through a blob
        assert main(["morph", *argv[:4], "--curves", str(curves), "--frames", "12", "--size", "64x64", "-q"]) == 0
        with np.load(curves) as z:
            assert procrustes_distance(z["points"], z["source"]).max() > 0.2


def test_anchors_with_a_match_is_one_clear_error(tmp_path, capsys):
    out = tmp_path / "m.gif"
    code = main(["morph", BAT, BIRD, "-o", str(out), "--match", "shift", "--anchors", "1,1 2,2 3,3", "--anchors", "1,1 2,2 3,3"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "anchors and match 'shift' both fix the correspondence" in err
    assert not out.exists()


FRANCE, GERMANY = str(DATA / "maps" / "france.png"), str(DATA / "maps" / "germany.png")


def _leftovers(*folders):
    return [p for f in folders for p in Path(f).rglob(".mrmorph-*")]


def _refused(argv, capsys, message):
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert message.lower() in err.lower(), err


def _earlier(path):
    """An earlier output at path: a file, or a frames folder."""
    if path.suffix:
        path.write_bytes(b"an earlier result")
    else:
        path.mkdir()
        (path / "frame_00000.png").write_bytes(b"an earlier frame")


@pytest.mark.parametrize("name", ["m.gif", "m.mp4", "frames"])
def test_a_full_disk_is_one_line_and_the_earlier_output_survives(tmpfs, capsys, name):
    disk = tmpfs(64)  # less than any of the outputs of 21 frames of France to Germany
    _earlier(disk / name)
    before = _files(disk)
    _refused(["morph", FRANCE, GERMANY, "-o", str(disk / name), "--frames", "20", "-q"], capsys, "no space left on")
    assert _files(disk) == before and not _leftovers(disk)


@pytest.mark.parametrize("option, name", [("--curves", "c.npz"), ("--sheet", "s.png")])
def test_curves_or_a_sheet_that_cannot_be_written_leave_the_video_alone(tmp_path, tmpfs, capsys, option, name):
    disk = tmpfs(96, leave=8)
    (disk / name).write_bytes(b"an earlier result")
    _earlier(tmp_path / "m.gif")
    before = _files(disk, tmp_path)
    _refused(["morph", FRANCE, GERMANY, "-o", str(tmp_path / "m.gif"), option, str(disk / name), "--frames", "20", "-q"],
             capsys, "no space left on the device")
    assert _files(disk, tmp_path) == before and not _leftovers(disk, tmp_path)  # all outputs or none


def test_a_read_only_folder_is_one_line(tmpfs, capsys):
    disk = tmpfs(64, read_only=True)
    _refused(["morph", BAT, BIRD, "-o", str(disk / "m.gif")], capsys, "cannot write in the folder")
    _refused(["morph", BAT, BIRD, "-o", str(disk / "m.gif")], capsys, "the file system is read-only")


def test_a_long_but_legal_output_name_works(tmp_path, capsys):
    out = tmp_path / ("x" * 250 + ".gif")  # 254 bytes: legal, but too long for a temporary name built on it
    assert main(["morph", BAT, BIRD, "-o", str(out), "--frames", "2", "--points", "192", "-q"]) == 0
    assert out.exists() and not _leftovers(tmp_path)
    _refused(["morph", BAT, BIRD, "-o", str(tmp_path / ("y" * 260 + ".gif"))], capsys, "is longer than the 255 bytes")


def test_a_commit_that_the_file_system_refuses_is_one_line(tmp_path, monkeypatch, capsys):
    """What a sticky folder does to another user's file, simulated: the rename is refused."""
    import pipeline.atomic

    _earlier(tmp_path / "m.gif")
    before = _files(tmp_path)

    def refuse(src, dst):
        raise PermissionError(1, "Operation not permitted", str(dst))

    monkeypatch.setattr(pipeline.atomic.os, "replace", refuse)
    _refused(["morph", BAT, BIRD, "-o", str(tmp_path / "m.gif"), "--frames", "2", "--points", "192"], capsys,
             "m.gif: cannot replace it (operation not permitted)")
    assert _files(tmp_path) == before and not _leftovers(tmp_path)


def _as_nobody(*argv, cwd):
    return subprocess.run(["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", sys.executable, *argv],
                          capture_output=True, text=True, cwd=cwd, timeout=120)


def test_a_sticky_folder_keeps_another_users_output(capsys):
    """For real: a file of root's in a sticky folder, and mrmorph run by nobody."""
    import shutil
    import tempfile

    if os.geteuid() != 0 or shutil.which("setpriv") is None:
        pytest.skip("needs root and setpriv to run as another user")
    folder = Path(tempfile.mkdtemp(dir="/tmp"))
    try:
        os.chmod(folder, 0o1777)
        probe = _as_nobody("-c", "import pipeline", cwd=folder)
        if probe.returncode != 0:
            pytest.skip(f"nobody cannot run this Python ({probe.stderr.strip()[-200:]})")
        for image in (BAT, BIRD):
            shutil.copy(image, folder)
        (folder / "m.gif").write_bytes(b"root's earlier result")
        before = _files(folder)
        run = _as_nobody("-m", "pipeline", "morph", "bat-1.png", "bird-1.png", "-o", "m.gif", "--frames", "2", cwd=folder)
        assert run.returncode == 2 and run.stderr.count("\n") == 1, run.stderr
        assert "m.gif: belongs to another user in a sticky folder" in run.stderr
        assert _files(folder) == before and not _leftovers(folder)
        os.chmod(folder, 0o555)  # and a folder nobody may write in
        run = _as_nobody("-m", "pipeline", "morph", "bat-1.png", "bird-1.png", "-o", "n.gif", "--frames", "2", cwd=folder)
        assert run.returncode == 2 and "cannot write in the folder" in run.stderr and "permission denied" in run.stderr
    finally:
        os.chmod(folder, 0o755)
        shutil.rmtree(folder)


def test_sigterm_stops_cleanly_and_leaves_no_temporary_file(tmp_path):
    import signal
    import time

    out = tmp_path / "m.gif"
    _earlier(out)
    with subprocess.Popen([sys.executable, "-m", "pipeline", "morph", FRANCE, GERMANY, "-o", str(out), "--frames", "600", "-q"],
                          stderr=subprocess.PIPE, text=True) as run:
        deadline = time.monotonic() + 60
        while not _leftovers(tmp_path) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _leftovers(tmp_path), "the run never started writing"
        time.sleep(0.3)
        run.send_signal(signal.SIGTERM)
        assert run.wait(timeout=30) == 143
        assert run.stderr.read() == "mrmorph: terminated; no output was written\n"
    assert out.read_bytes() == b"an earlier result" and not _leftovers(tmp_path)


# The command run as `mrmorph` is (pipeline.__main__.run), in a fresh interpreter whose output is a
# pipe with Python's own buffering; it says, through files, which of its exit's steps ran.
_LEAVING = """
import atexit, sys, threading, time
from pathlib import Path
import pipeline.__main__
here = Path.cwd()
atexit.register(lambda: (here / "exit functions").write_text("ran"))
class Torn:
    def __del__(self):
        (here / "teardown").write_text("ran")
torn = Torn()
def straggle():  # until the main thread has ended, however long the command takes
    while threading.main_thread().is_alive():
        time.sleep(0.02)
    (here / "straggler").write_text("done")
if {straggler!r}:  # a thread that is not a daemon: the exit must wait for it
    threading.Thread(target=straggle).start()
sys.argv = ["mrmorph", *{argv!r}]
sys.exit(pipeline.__main__.run())
"""


@pytest.mark.parametrize("straggler", [False, True], ids=["alone", "beside a thread"])
@pytest.mark.parametrize("good", [True, False], ids=["done", "refused"])
def test_the_command_leaves_without_the_teardown_yet_says_everything(tmp_path, good, straggler):
    """Once the command is over the process ends at once, with its status: what it printed reaches
    the pipe, the exit functions run, the interpreter's teardown does not (it only frees memory),
    unless a thread that is not a daemon still runs: then the exit waits for it, as Python's does."""
    argv = ["morph", BAT, BIRD if good else str(tmp_path / "missing.png"), "-o", "m.gif", "--points", "96",
            "--frames", "3"]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    run = subprocess.run([sys.executable, "-c", _LEAVING.format(argv=argv, straggler=straggler)], capture_output=True,
                         text=True, cwd=tmp_path, env=env, timeout=120)
    assert run.returncode == (0 if good else 2), run.stderr
    if good:
        assert run.stdout.startswith("wrote m.gif: 4 frames") and (tmp_path / "m.gif").exists()
    else:
        assert run.stderr.count("\n") == 1 and "missing.png" in run.stderr and not (tmp_path / "m.gif").exists()
    assert (tmp_path / "exit functions").exists()
    assert (tmp_path / "teardown").exists() == straggler == (tmp_path / "straggler").exists()


# A signal at a chosen moment of the command, run as `mrmorph` is (pipeline.__main__.run): the moment
# is a function of the package that sends the signal to the process when it is first called.
_SIGNAL_AT = """
import os, signal, sys
import builtins, importlib
import pipeline.__main__
owner = getattr(importlib.import_module({module!r}), {owner!r}) if {owner!r} else importlib.import_module({module!r})
real = getattr(owner, {name!r}, getattr(builtins, {name!r}, None))
def signalling(*args, **kwargs):
    os.kill(os.getpid(), signal.{signal})
    return real(*args, **kwargs)
setattr(owner, {name!r}, signalling)
sys.argv = ["mrmorph", *{argv!r}]
sys.exit(pipeline.__main__.run())
"""


def _signalled(at, sig, argv, cwd):
    module, owner, name = at
    code = _SIGNAL_AT.format(module=module, owner=owner, name=name, signal=sig, argv=argv)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, timeout=300)


@pytest.mark.parametrize("sig, status", [("SIGTERM", 143), ("SIGINT", 130)])
@pytest.mark.parametrize("at", [("pipeline.shapes", "Shape", "__init__"), ("pipeline.plan", "Plan", "frames"),
                                ("pipeline.writers.gif", "GifWriter", "_finish"), ("pipeline.atomic", "Staged", "finish")],
                         ids=["reading", "drawing", "closing the video", "syncing the outputs"])
def test_a_signal_before_the_commit_writes_nothing_and_exits_by_the_command(tmp_path, at, sig, status):
    """(b): exit 130 or 143 from the command itself (not death by the signal), one line, every earlier
    output byte for byte as it was, no temporary file."""
    out, curves = tmp_path / "m.gif", tmp_path / "c.npz"
    _earlier(out)
    curves.write_bytes(b"earlier curves")
    run = _signalled(at, sig, ["morph", BAT, BIRD, "-o", str(out), "--curves", str(curves), "--points", "96",
                              "--frames", "4", "-q"], tmp_path)
    assert run.returncode == status, run.stderr
    assert run.stderr.count("\n") == 1 and "no output was written" in run.stderr, run.stderr
    assert out.read_bytes() == b"an earlier result" and curves.read_bytes() == b"earlier curves"
    assert not _leftovers(tmp_path)


# The signal comes while the entry point loads the command (the import of pipeline.cli, which brings
# argparse and the options), before pipeline.cli could catch anything itself.
_SIGNAL_LOADING = """
import os, signal, sys
import pipeline.__main__
class Signalling:
    def find_spec(self, name, path=None, target=None):
        if name == "pipeline.cli":
            os.kill(os.getpid(), signal.{signal})
        return None
sys.meta_path.insert(0, Signalling())
sys.argv = ["mrmorph", *{argv!r}]
sys.exit(pipeline.__main__.run())
"""


@pytest.mark.parametrize("sig, status", [("SIGTERM", 143), ("SIGINT", 130)])
def test_a_signal_while_the_command_loads_ends_it_by_its_status(tmp_path, sig, status):
    out = tmp_path / "m.gif"
    _earlier(out)
    code = _SIGNAL_LOADING.format(signal=sig, argv=["morph", BAT, BIRD, "-o", str(out), "-q"])
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert run.returncode == status, run.stderr
    assert run.stderr == f"mrmorph: {'terminated' if sig == 'SIGTERM' else 'interrupted'}; no output was written\n"
    assert out.read_bytes() == b"an earlier result" and not _leftovers(tmp_path)


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
@pytest.mark.parametrize("at", [("pipeline.atomic", "Staged", "commit"), ("pipeline.cli", "", "print")],
                         ids=["renaming the outputs", "saying what it wrote"])
def test_a_signal_once_the_commit_has_begun_ends_the_run_done(tmp_path, at, sig):
    """(a): the outputs are committed whole, the exit status is 0, and one line says the signal came too late."""
    out, curves = tmp_path / "m.gif", tmp_path / "c.npz"
    _earlier(out)
    run = _signalled(at, sig, ["morph", BAT, BIRD, "-o", str(out), "--curves", str(curves), "--points", "96",
                              "--frames", "4"], tmp_path)
    assert run.returncode == 0, run.stderr
    with Image.open(out) as im:
        assert im.n_frames == 5
    with np.load(curves) as z:
        assert z["points"].shape == (5, 96, 2)
    late = f"mrmorph: note: {sig} came after the outputs began to be committed: they are whole"
    assert run.stderr.splitlines()[-1] == late and run.stderr.count(late) == 1, run.stderr
    assert run.stdout.startswith("wrote ") and not _leftovers(tmp_path)


@pytest.mark.parametrize("sig, status", [("SIGINT", 0), ("SIGTERM", 143)])
def test_a_signal_the_command_was_started_ignoring_stays_ignored(tmp_path, sig, status):
    """Started with SIGINT ignored (a script's background command), a Ctrl-C does not stop the run; SIGTERM still does."""
    import signal

    out = tmp_path / "m.gif"
    _earlier(out)
    code = _SIGNAL_AT.format(module="pipeline.plan", owner="Plan", name="frames", signal=sig,
                             argv=["morph", BAT, BIRD, "-o", str(out), "--points", "96", "--frames", "4", "-q"])
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=300,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    assert run.returncode == status, run.stderr
    if status == 0:
        assert run.stderr == "" and out.read_bytes()[:6] == b"GIF89a"
    else:
        assert run.stderr == "mrmorph: terminated; no output was written\n" and out.read_bytes() == b"an earlier result"
    assert not _leftovers(tmp_path)


def test_a_red_shape_on_blue_is_two_colours_not_one(tmp_path, capsys):
    a = np.zeros((60, 80, 3), np.uint8)
    a[:] = (0, 0, 255)
    a[15:45, 20:60] = (255, 0, 0)  # the same mean gray as the blue
    Image.fromarray(a).convert("P", palette=Image.Palette.ADAPTIVE, colors=2).save(tmp_path / "redblue.png")
    assert main(["morph", str(tmp_path / "redblue.png"), BIRD, "-o", str(tmp_path / "m.gif"), "--frames", "2", "-q"]) == 0
    from pipeline.images import read_mask

    assert read_mask(tmp_path / "redblue.png").sum() == 30 * 40


def _limited(argv, cwd):
    """Run mrmorph in a child and return (status, stderr, CPU seconds, peak resident MiB).

    CPU seconds, not wall seconds: the work a refusal or a huge input costs, whatever else the
    machine is doing (a wall clock fails this test beside a busy neighbour)."""
    with subprocess.Popen([sys.executable, "-m", "pipeline", *argv], cwd=cwd, stderr=subprocess.PIPE, text=True) as child:
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
        return child.returncode, child.stderr.read(), usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024


@pytest.mark.parametrize("case", ["thin", "checkerboard", "huge", "zero"])
def test_any_input_stays_within_ten_seconds_and_a_gigabyte(tmp_path, case):
    """The inputs that used to take minutes and gigabytes: each ends in seconds, one line if refused."""
    if case == "thin":  # 304 bytes, 10 x 20000 pixels
        a = np.zeros((10, 20000), np.uint8)
        a[2:8, 5:19995] = 255
    elif case == "checkerboard":
        a = (np.indices((1024, 1024)).sum(axis=0) % 2 * 255).astype(np.uint8)
    if case in ("thin", "checkerboard"):
        Image.fromarray(a).save(tmp_path / "in.png")
        source = "in.png"
    else:
        source = "/dev/zero" if case == "zero" else "huge.png"
        (tmp_path / "huge.png").write_bytes(_huge_png())
    status, err, seconds, mib = _limited(["morph", source, BAT, "-o", "m.gif", "-q"], tmp_path)
    assert seconds < 10 and mib < 1024, (seconds, mib, err)
    if case in ("thin", "checkerboard"):
        assert status == 0, err
    else:
        assert status == 2 and err.count("\n") == 1, err


def test_holes_and_other_components_are_said_once_naming_the_file(tmp_path, capsys):
    a = np.zeros((80, 80), np.uint8)
    a[10:70, 10:70] = 255
    a[30:50, 30:50] = 0  # a hole
    a[74:78, 74:78] = 255  # a speck
    Image.fromarray(a).save(tmp_path / "donut.png")
    assert main(["morph", str(tmp_path / "donut.png"), BIRD, "-o", str(tmp_path / "m.gif"), "--frames", "2"]) == 0
    err = capsys.readouterr().err
    assert err.count("donut.png: 1 other component and 1 hole ignored") == 1


def test_corner_touching_blocks_are_one_shape(tmp_path):
    """Two blocks that touch at a corner are one 8-connected component: the contour goes round both."""
    from pipeline import load_contour, signed_area

    a = np.zeros((40, 40), np.uint8)
    a[5:20, 5:20] = 255
    a[20:35, 20:35] = 255
    Image.fromarray(a).save(tmp_path / "blocks.png")
    area = signed_area(load_contour(tmp_path / "blocks.png", points=384))
    assert area == pytest.approx(2 * 15 * 15, rel=0.02)  # not half of it


def test_an_open_chain_is_drawn_open(tmp_path):
    from pipeline import morph_images
    from pipeline.render import rasterize

    frames = tmp_path / "frames"
    curves = tmp_path / "c.npz"
    summary = morph_images([BAT, BIRD], frames, method="intrinsic", outline=True, frames=2, points=192, curves=curves)
    with np.load(curves) as z:
        middle = z["points"][1]
        assert middle.shape == (193, 2)
        gap = np.hypot(*(middle[-1] - middle[0]))
    assert gap > 3  # the intrinsic morph does not close
    drawn = np.asarray(Image.open(frames / "frame_00001.png").convert("L"))
    canvas = summary["canvas"]
    open_chain = rasterize(middle, canvas, outline=True, thickness=2, closed=False)
    closed = rasterize(middle, canvas, outline=True, thickness=2, closed=True)
    assert np.abs(drawn.astype(int) - open_chain).max() <= 1 and np.abs(drawn.astype(int) - closed).max() > 100


def test_curves_of_a_sequence_keep_every_key_transition_level_and_option(tmp_path):
    curves = tmp_path / "c.npz"
    argv = [BAT, BIRD, str(DATA / "mpeg7" / "ray-1.png"), "-o", str(tmp_path / "m.gif"), "--frames", "3", "--points", "192",
            "--levels", "6,3", "--curves", str(curves), "--color", "red", "--size", "80x60", "-q"]
    assert main(["morph", *argv]) == 0
    with np.load(curves) as z:
        assert z["keys"].shape == (3, 192, 2) and z["transition"].tolist() == [0, 0, 0, 1, 1, 1, 1]
        assert z["t"].tolist() == pytest.approx([0, 1 / 3, 2 / 3, 0, 1 / 3, 2 / 3, 1])
        assert z["levels"].tolist() == [6, 3]
        assert z["points_level_6"].shape == (7, 192, 2) and z["points_level_3"].shape == (7, 24, 2)
        np.testing.assert_array_equal(z["points_level_3"], z["points_level_6"][:, ::8])
        np.testing.assert_allclose(z["points"][3], z["keys"][1], atol=1e-9)  # the middle key, exactly
        options = json.loads(str(z["options"]))
    assert options["levels"] == [6, 3] and options["color"] == [220, 30, 30] and options["size"] == [80, 60]
    assert options["anchors"] is None and len(options["inputs"]) == 3


def _odd_images(folder):
    """Broken, odd and hostile image files: truncations, random bytes, odd layouts and types."""
    import io
    import struct
    import zlib

    rng = np.random.default_rng(11)
    good = Path(BAT).read_bytes()
    out = {}
    for cut in (0, 8, 16, 33, 57, 100, 400, len(good) // 2, len(good) - 12):
        out[f"cut{cut}.png"] = good[:cut]
    for name in ("noise.png", "noise.tif", "noise.jpg", "noise.gif", "noise.bmp"):
        out[name] = bytes(rng.integers(0, 256, 300, dtype=np.uint8))
    out["header-and-noise.png"] = good[:33] + bytes(rng.integers(0, 256, 500, dtype=np.uint8))
    # a PNG header claiming 100000 x 100000 pixels, with one tiny compressed row
    ihdr = struct.pack(">IIBBBBB", 100000, 100000, 8, 0, 0, 0, 0)
    chunk = lambda kind, data: struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))  # noqa: E731
    body = chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 10)) + chunk(b"IEND", b"")
    out["claims-huge.png"] = b"\x89PNG\r\n\x1a\n" + body
    out["text.png"] = b"not an image at all\n" * 10

    def save(name, array, **kw):
        buf = io.BytesIO()
        Image.fromarray(array).save(buf, format=kw.pop("format", Path(name).suffix[1:].replace("tif", "tiff")), **kw)
        out[name] = buf.getvalue()

    save("one-pixel.png", np.full((1, 1), 255, np.uint8))
    save("one-row.png", np.full((1, 50), 255, np.uint8))
    save("two-by-two.png", np.array([[0, 255], [255, 0]], np.uint8))
    save("all-white.png", np.full((30, 30), 255, np.uint8))
    save("sixteen-bit.png", (np.indices((40, 40)).sum(0) * 800).astype(np.uint16))
    save("float-constant.tif", np.full((20, 20), 3.5, np.float32))
    save("float-inf.tif", np.where(np.indices((20, 20))[0] > 10, np.inf, 0).astype(np.float32))
    save("noise-gray.png", rng.integers(0, 256, (64, 64), dtype=np.uint8))
    save("rgba-flat-alpha.png", np.dstack([rng.integers(0, 256, (30, 30, 3), dtype=np.uint8), np.full((30, 30), 255, np.uint8)]))
    save("speckles.png", (rng.random((80, 80)) > 0.5).astype(np.uint8) * 255)
    cmyk = Image.fromarray(rng.integers(0, 256, (30, 30, 3), dtype=np.uint8)).convert("CMYK")
    buf = io.BytesIO()
    cmyk.save(buf, format="JPEG")
    out["cmyk.jpg"] = buf.getvalue()
    for name, data in out.items():
        (folder / name).write_bytes(data)
    (folder / "folder.png").mkdir()
    return sorted(out) + ["folder.png"]


def test_every_refusal_is_one_line(tmp_path, capsys):
    names = _odd_images(tmp_path)
    outcomes = {}
    for name in names:
        code = main(["morph", str(tmp_path / name), BIRD, "-o", str(tmp_path / "m.gif"), "--frames", "2", "--points", "96", "-q"])
        err = capsys.readouterr().err
        outcomes[name] = code
        assert code in (0, 2), (name, err)
        if code == 2:
            assert err.count("\n") == 1 and "Traceback" not in err and name in err, (name, err)
        assert not _leftovers(tmp_path)
    assert sum(c == 2 for c in outcomes.values()) >= 20, outcomes  # most of them are refused


GLYPHS = DATA / "parts" / "glyphs"


def test_parts_all_gives_one_ring_inputs_the_very_same_frames(tmp_path):
    circle, square = str(DATA / "drawn" / "circle.png"), str(DATA / "drawn" / "square.png")
    common = [circle, square, "--frames", "6", "--size", "128x128", "-q"]
    assert main(["morph", *common, "-o", str(tmp_path / "one.gif")]) == 0
    assert main(["morph", *common, "--parts", "all", "-o", str(tmp_path / "all.gif")]) == 0
    assert (tmp_path / "one.gif").read_bytes() == (tmp_path / "all.gif").read_bytes()


def test_parts_all_draws_holes_and_writes_the_rings_of_every_frame(tmp_path):
    a, b = GLYPHS / "upper_A.png", GLYPHS / "upper_B.png"
    out, curves = tmp_path / "frames", tmp_path / "c.npz"
    assert main(["morph", str(a), str(b), "--parts", "all", "--frames", "4", "--size", "256x256",
                 "--curves", str(curves), "-o", str(out), "-q"]) == 0
    d = np.load(curves)
    rings, parent, affine = d["rings"], d["ring_parent"], d["to_pixels"]
    assert rings[0] == 0 and rings[-1] == d["points"].shape[1] and len(parent) == len(rings) - 1
    assert parent.tolist()[:1] == [-1] and (parent >= 0).sum() == 2  # the A's counter and the B's two
    last = sorted(out.iterdir())[-1]
    with Image.open(last) as im:
        picture = np.asarray(im.convert("L")) > 127
    mask = np.asarray(Image.open(b).convert("L").resize((256, 256), Image.NEAREST)) > 127
    assert (picture & mask).sum() / (picture | mask).sum() > 0.95  # the B with its counters, at half size
    pixels = d["points"][-1] @ affine[:, :2].T + affine[:, 2]
    inside = pixels[rings[0] : rings[1]]
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    box = [cols[0] - 0.5, rows[0] - 0.5, cols[-1] + 0.5, rows[-1] + 0.5]  # the B's edges, in the picture's pixels
    assert np.allclose([*inside.min(axis=0), *inside.max(axis=0)], box, atol=1.5)


def test_one_ring_curves_say_so(tmp_path):
    curves = tmp_path / "c.npz"
    circle, square = str(DATA / "drawn" / "circle.png"), str(DATA / "drawn" / "square.png")  # both 512 x 512
    assert main(["morph", circle, square, "--frames", "2", "--points", "192", "--curves", str(curves),
                 "-o", str(tmp_path / "m.gif"), "-q"]) == 0
    d = np.load(curves)
    assert d["rings"].tolist() == [0, 192] and d["ring_parent"].tolist() == [-1]
    assert np.allclose(d["to_pixels"], [[1, 0, 0], [0, 1, 0]])  # the inputs' own pixels


@pytest.mark.parametrize("extra, words", [
    (["--min-area", "10"], "--min-area goes with --parts all"),
    (["--parts", "all", "--anchors", "1,1 5,5 9,1", "--anchors", "1,1 5,5 9,1"], "--anchors"),
    (["--parts", "all", "--smooth", "2"], "--smooth"),
    (["--parts", "all", "--method", "intrinsic"], "open chains"),
])
def test_parts_all_refuses_what_it_does_not_go_with(tmp_path, capsys, extra, words):
    out = tmp_path / "m.gif"
    assert main(["morph", str(GLYPHS / "i.png"), str(GLYPHS / "j.png"), *extra, "-o", str(out)]) != 0
    err = capsys.readouterr().err.strip()
    assert words in err and len(err.splitlines()) == 1 and not out.exists()


def test_parts_all_refuses_a_sequence(tmp_path, capsys):
    i = str(GLYPHS / "i.png")
    assert main(["morph", i, i, i, "--parts", "all", "-o", str(tmp_path / "m.gif")]) != 0
    assert "two images" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["-5", "nan", "inf"])
def test_an_impossible_least_area_is_refused(tmp_path, capsys, value):
    out = tmp_path / "m.gif"
    assert main(["morph", str(GLYPHS / "i.png"), str(GLYPHS / "j.png"), "--parts", "all", "--min-area", value,
                 "-o", str(out)]) == 2
    assert "--min-area" in capsys.readouterr().err and not out.exists()


def test_a_default_matching_that_turns_the_shape_gets_a_hint(tmp_path, capsys):
    a, b = str(GLYPHS / "upper_A.png"), str(GLYPHS / "upper_B.png")
    common = ["--frames", "2", "--points", "384", "--size", "64x64"]
    assert main(["morph", a, b, *common, "-o", str(tmp_path / "ab.gif")]) == 0
    assert "try --match elastic" in capsys.readouterr().err  # the A's and B's first vertices are a quarter turn apart
    assert main(["morph", a, b, *common, "--match", "elastic", "-o", str(tmp_path / "e.gif")]) == 0
    assert "try --match" not in capsys.readouterr().err
    france, germany = str(DATA / "maps" / "france.png"), str(DATA / "maps" / "germany.png")
    assert main(["morph", france, germany, *common, "-o", str(tmp_path / "fg.gif")]) == 0
    assert "try --match" not in capsys.readouterr().err


def test_a_least_area_larger_than_every_part_names_the_file(tmp_path, capsys):
    i = GLYPHS / "i.png"
    assert main(["morph", str(i), str(GLYPHS / "j.png"), "--parts", "all", "--min-area", "1e9",
                 "-o", str(tmp_path / "m.gif")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(i) in err and "--min-area" in err


def test_the_keys_of_several_rings_are_split_by_the_rings_of_the_first_level_drawn(tmp_path):
    curves = tmp_path / "c.npz"
    assert main(["morph", str(GLYPHS / "upper_A.png"), str(GLYPHS / "upper_B.png"), "--parts", "all", "--levels", "5,3",
                 "--frames", "2", "--size", "64x64", "--curves", str(curves), "-o", str(tmp_path / "m.gif"), "-q"]) == 0
    d = np.load(curves)
    assert d["keys"].shape[1] == d["points"].shape[1] == d["rings"][-1] == d["rings_level_5"][-1]
    assert d["points_level_3"].shape[1] == d["rings_level_3"][-1] < d["rings"][-1]
    assert np.array_equal(d["keys"][0], d["points"][0]) and np.array_equal(d["keys"][1], d["points"][-1])
