"""The vector writers (pipeline.writers.svg, .lottie, .vector): an animated SVG that Chromium shows as the
PNG frames, SVG frames that read back as their rings, a Lottie file that validates and keyframes the
curves, and the options they refuse."""

import io
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from shapes import DATA, REQUIRE_BROWSER, chromium

from pipeline.cli import main
from pipeline.svg import read_svg

CAMEL, HORSE = str(DATA / "mpeg7" / "camel-1.png"), str(DATA / "mpeg7" / "horse-1.png")
GLYPHS = DATA / "parts" / "glyphs"
#: 61 frames of 1536 points drawn at level 8 (768 vertices), black on white as a browser's page.
RUN = ["--points", "1536", "--level", "8", "--color", "black", "--background", "white", "-q"]
SCHEMA = Path(__file__).resolve().parent / "lottie" / "lottie.schema.json"


def _curves(path):
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


def _size(path):
    with Image.open(path) as im:
        return im.size


@pytest.fixture(scope="module")
def camel_horse(tmp_path_factory):
    """Camel to horse as PNG frames, an animated SVG, a Lottie file and the curves, from the same morph."""
    d = tmp_path_factory.mktemp("vector")
    for out in ("frames", "m.svg", "m.json"):
        assert main(["morph", CAMEL, HORSE, "-o", str(d / out), "--curves", str(d / f"{out}.npz")] + RUN) == 0
    return d


def test_the_animated_svg_paused_at_k_over_fps_is_png_frame_k(camel_horse):
    frames = sorted((camel_horse / "frames").glob("*.png"))
    assert len(frames) == 61
    driver = chromium()
    try:
        driver.get((camel_horse / "m.svg").as_uri())
        for k in (0, 13, 30, 47, 60):
            driver.execute_script("const s = document.documentElement; s.pauseAnimations(); "
                                  f"s.setCurrentTime({k} / 30);")
            shot = np.asarray(Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("L"), float)
            ours = np.asarray(Image.open(frames[k]).convert("L"), float)
            theirs = shot[: ours.shape[0], : ours.shape[1]]
            a, b = ours < 128, theirs < 128
            iou = (a & b).sum() / (a | b).sum()
            assert iou >= 0.996 and np.abs(ours - theirs).mean() <= 0.6, (k, iou, np.abs(ours - theirs).mean())
    finally:
        driver.quit()


def test_every_value_has_the_same_commands_and_the_file_is_small(camel_horse):
    text = (camel_horse / "m.svg").read_text()
    assert len(text.encode()) < 2**20
    values = re.search(r'values="([^"]*)"', text).group(1).split(";")
    keys = re.search(r'keyTimes="([^"]*)"', text).group(1).split(";")
    assert len(values) == len(keys) == 61  # no two frames of this morph are the same
    commands = {re.sub(r"[-0-9. ]+", " ", v) for v in values}
    assert len(commands) == 1 and commands.pop().count("L") == 1  # M x y L x y ... Z, 768 vertices each
    assert all(len(re.findall(r"-?[0-9.]+", v)) == 2 * 768 for v in values)
    assert 'fill="#000000"' in text and "background-color:#ffffff" in text
    assert 'dur="2.033333s"' in text and 'repeatCount="indefinite"' in text  # 61 frames at 30 fps, looping


def test_held_frames_are_one_value_shown_as_long(tmp_path):
    """--hold 4 --pingpong: a run of equal frames is one value whose key time is its first frame's, so
    that at every k / fps the value shown is frame k's."""
    out = tmp_path / "h.svg"
    assert main(["morph", CAMEL, HORSE, "-o", str(out), "--frames", "6", "--hold", "4", "--pingpong", "--points", "384",
                 "--curves", str(tmp_path / "c.npz"), "-q"]) == 0
    text = out.read_text()
    values = re.search(r'values="([^"]*)"', text).group(1).split(";")
    keys = np.array([float(k) for k in re.search(r'keyTimes="([^"]*)"', text).group(1).split(";")])
    curves = _curves(tmp_path / "c.npz")
    a = curves["to_pixels"]
    points = curves["points"] @ a[:, :2].T + a[:, 2]  # in the picture, as the SVG has them
    total = len(points)
    assert len(values) < total and np.all(np.diff(keys) > 0)
    dur = float(re.search(r'dur="([0-9.]+)s"', text).group(1))
    assert dur == pytest.approx(total / 30, abs=1e-6)
    for k in range(total):
        shown = int(np.searchsorted(keys, k / total, side="right")) - 1  # the discrete value at k / fps
        numbers = np.array([float(v) for v in re.findall(r"-?[0-9.]+", values[shown])]).reshape(-1, 2)
        assert np.abs(numbers - points[k]).max() <= 0.005 + 1e-9, k


def test_svg_frames_read_back_as_their_rings(tmp_path):
    """Every SVG frame of A to B (several rings) read back gives the frame's rings within 0.01 px."""
    folder = tmp_path / "frames"
    assert main(["morph", str(GLYPHS / "upper_A.png"), str(GLYPHS / "upper_B.png"), "-o", str(folder), "--format", "svg",
                 "--parts", "all", "--frames", "4", "--color", "black", "--background", "white",
                 "--curves", str(tmp_path / "c.npz"), "-q"]) == 0
    curves = _curves(tmp_path / "c.npz")
    files = sorted(folder.glob("frame_*.svg"))
    assert len(files) == len(curves["points"]) == 5
    import shapely

    for k, svg in enumerate(files):
        rings, shape = read_svg(svg, min_area=0)
        assert shape == _size(GLYPHS / "upper_A.png")[::-1]
        pts, off = curves["points"][k], curves["rings"]
        wanted = [pts[a:b] for a, b in zip(off[:-1], off[1:]) if abs(shapely.Polygon(pts[a:b]).area) > 0]
        assert len(rings) == len(wanted)
        for ring in wanted:  # each ring of the frame has a ring read back within 0.01 px (both ways)
            line = shapely.LinearRing(ring)
            best = min(shapely.hausdorff_distance(line, shapely.LinearRing(r)) for r in rings.rings)
            assert best <= 0.01, (k, best)


def test_svg_frames_in_the_default_colours_read_back_too(tmp_path):
    """White on a black page (the defaults): every fill is white, so the fills are the shapes."""
    folder = tmp_path / "frames"
    assert main(["morph", CAMEL, HORSE, "-o", str(folder), "--format", "svg", "--frames", "2", "--points", "384",
                 "--curves", str(tmp_path / "c.npz"), "-q"]) == 0
    curves = _curves(tmp_path / "c.npz")
    a = curves["to_pixels"]
    for k, svg in enumerate(sorted(folder.glob("frame_*.svg"))):
        rings, _ = read_svg(svg, min_area=0)
        import shapely

        want = shapely.LinearRing(curves["points"][k] @ a[:, :2].T + a[:, 2])
        assert shapely.hausdorff_distance(want, shapely.LinearRing(rings.rings[0])) <= 0.01


def test_the_lottie_file_validates_and_keyframes_the_curves(camel_horse):
    jsonschema = pytest.importorskip("jsonschema")
    doc = json.loads((camel_horse / "m.json").read_text())
    jsonschema.Draft202012Validator(json.loads(SCHEMA.read_text())).validate(doc)
    curves = _curves(camel_horse / "m.json.npz")
    picture = _size(sorted((camel_horse / "frames").glob("*.png"))[0])
    assert doc["fr"] == 30 and doc["op"] == 61 and (doc["w"], doc["h"]) == picture
    [path] = [it for it in doc["layers"][0]["shapes"][0]["it"] if it["ty"] == "sh"]
    keys = path["ks"]["k"]
    assert [k["t"] for k in keys] == list(range(61)) and all(k["h"] == 1 for k in keys)
    to_pixels = curves["to_pixels"]
    for k, key in enumerate(keys):
        shape = key["s"][0]
        v = np.array(shape["v"])
        assert shape["c"] is True and len(v) == len(shape["i"]) == len(shape["o"]) == 768  # a constant count
        assert not np.any(shape["i"]) and not np.any(shape["o"])
        want = curves["points"][k] @ to_pixels[:, :2].T + to_pixels[:, 2]
        assert np.abs(v - want).max() <= 0.05
    assert doc["layers"][0]["ks"]["p"]["k"][:2] == [0.5, 0.5]  # pixel (r, c) between c and c + 1


def _lottie_web():
    """lottie-web's player (npm, MIT), which .ci/run fetches and names in MRMORPH_LOTTIE_JS."""
    path = os.environ.get("MRMORPH_LOTTIE_JS")
    if not path or not Path(path).is_file():
        if REQUIRE_BROWSER:
            pytest.fail("MRMORPH_LOTTIE_JS names no lottie.min.js (.ci/run fetches lottie-web with npm)")
        pytest.skip("no lottie-web: set MRMORPH_LOTTIE_JS to its build/player/lottie.min.js (npm pack lottie-web)")
    return Path(path)


def test_lottie_web_draws_keyframe_k_as_png_frame_k(camel_horse):
    """The Lottie file played by lottie-web (its SVG renderer, in headless Chromium), stopped at frame k."""
    from selenium.webdriver.common.by import By

    player = _lottie_web()
    doc = json.loads((camel_horse / "m.json").read_text())
    page = camel_horse / "lottie.html"
    page.write_text(f'<html><body style="margin:0;background:#fff"><div id="c" style="width:{doc["w"]}px;'
                    f'height:{doc["h"]}px"></div><script src="{player.as_uri()}"></script><script>'
                    'window.anim = lottie.loadAnimation({container: document.getElementById("c"), renderer: "svg", '
                    f'loop: false, autoplay: false, animationData: {json.dumps(doc)}}});</script></body></html>')
    frames = sorted((camel_horse / "frames").glob("*.png"))
    driver = chromium()
    try:
        driver.get(page.as_uri())
        for k in (0, 13, 30, 47, 60):
            driver.execute_script(f"window.anim.goToAndStop({k}, true);")
            theirs = np.asarray(Image.open(io.BytesIO(driver.find_element(By.ID, "c").screenshot_as_png)).convert("L"), float)
            ours = np.asarray(Image.open(frames[k]).convert("L"), float)
            a, b = ours < 128, theirs < 128
            iou = (a & b).sum() / (a | b).sum()
            assert iou >= 0.996 and np.abs(ours - theirs).mean() <= 0.6, (k, iou, np.abs(ours - theirs).mean())
    finally:
        driver.quit()


CASES = {
    "svg frames to a file": (["-o", "m.gif", "--format", "svg"], "--format sets the frames of a folder"),
    "levels side by side": (["-o", "m.svg", "--levels", "8,6"], "m.svg: an animated SVG has one level of detail"),
    "outline": (["-o", "m.json", "--outline"], "m.json: a Lottie file fills the shapes"),
    "unknown format": (["-o", "out", "--format", "jpg"], "invalid choice: 'jpg'"),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_what_a_vector_output_cannot_do_is_one_line_exit_2(case, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv, message = CASES[case]
    try:
        code = main(["morph", CAMEL, HORSE] + argv + ["-q"])
    except SystemExit as exc:  # argparse's errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1, err
    assert list(tmp_path.iterdir()) == []
