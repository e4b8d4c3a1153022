import json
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


def _one_pixel(path):
    img = np.zeros((20, 20), np.uint8)
    img[10, 10] = 255
    Image.fromarray(img).save(path)


CASES = {
    "missing file": (["nope.png", BIRD], "nope.png: no such file"),
    "not an image": (["text.png", BIRD], "text.png: cannot read it as an image"),
    "truncated": (["cut.png", BIRD], "cut.png: cannot read it as an image"),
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
    "one image": ([BAT], "needs a second image"),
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
    before = sorted(p.name for p in tmp_path.iterdir())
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
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written, nothing left behind
    assert (tmp_path / "morph.gif").read_bytes() == b"an earlier result"


def test_anchors_out_of_order(tmp_path, capsys):
    from pipeline.contour import largest_contour
    from pipeline.io import read_mask

    p = largest_contour(read_mask(BAT))
    good = " ".join(f"{x},{y}" for x, y in p[[10, 600, 1200]])
    bad = " ".join(f"{x},{y}" for x, y in p[[10, 1200, 600]])
    assert main(["morph", BAT, BAT, "-o", str(tmp_path / "a.gif"), "--anchors", good, "--anchors", bad, "--frames", "2"]) == 2
    assert "not in contour order" in capsys.readouterr().err
    assert not (tmp_path / "a.gif").exists()
    assert main(["morph", BAT, BAT, "-o", str(tmp_path / "a.gif"), "--anchors", good, "--anchors", good, "--frames", "2", "-q"]) == 0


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
