from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from shapes import DATA

from pipeline import InputError, morph_images
from pipeline.cli import main
from pipeline.regress import compare, load_cases, regress

TESTS = Path(__file__).resolve().parent
CASES = TESTS / "cases.toml"
REFERENCE = TESTS / "reference"
BAT, BIRD = DATA / "mpeg7" / "bat-1.png", DATA / "mpeg7" / "bird-1.png"
FRANCE, GERMANY = DATA / "maps" / "france.png", DATA / "maps" / "germany.png"  # same size: the same canvas for every method


def test_the_unchanged_code_matches_its_reference_frames():
    results = regress(CASES, REFERENCE)
    assert [r["name"] for r in results] == ["france-germany", "bat-bird-levels", "sequence-outline", "a-b-parts"]
    assert all(r["passed"] for r in results), [r["line"] for r in results]


@pytest.mark.parametrize("change", ['method = "linear"', "points = 192", "points = 1536", "coarse = 4", 'color = "gray"'])
def test_a_changed_option_fails(tmp_path, change):
    """Each change fails the case it touches: a colour (IoU 1.0, caught by the pixel difference), a
    finer resolution (IoU 0.997, likewise), a method, fewer points, other coarse vertices."""
    base = 'options = { points = 768, frames = 4, size = "128x128" }'
    changed = base.replace("points = 768", change) if change.startswith("points") else base.replace(" }", f", {change} }}")
    cases = tmp_path / "cases.toml"
    cases.write_text(CASES.read_text().replace("../data", str(DATA)).replace(base, changed))
    results = {r["name"]: r for r in regress(cases, REFERENCE)}
    assert not results["france-germany"]["passed"], results["france-germany"]["line"]
    assert results["bat-bird-levels"]["passed"] and results["sequence-outline"]["passed"]


def test_a_failed_update_leaves_no_empty_reference_folder(tmp_path):
    cases = tmp_path / "cases.toml"
    cases.write_text(CASES.read_text().replace("../data", str(DATA)).replace("bat-1.png", "missing.png"))
    with pytest.raises(InputError, match="missing.png: no such file"):
        regress(cases, tmp_path / "ref", update=True)
    assert not (tmp_path / "ref").exists()  # not an empty folder that the next run would blame on the user
    (tmp_path / "kept").mkdir()
    (tmp_path / "kept" / "france-germany").mkdir()
    (tmp_path / "kept" / "france-germany" / "frame_00000.png").write_bytes(b"an old reference")
    with pytest.raises(InputError):
        regress(cases, tmp_path / "kept", update=True)
    assert (tmp_path / "kept" / "france-germany" / "frame_00000.png").read_bytes() == b"an old reference"
    assert sorted(p.name for p in (tmp_path / "kept").iterdir()) == ["france-germany"]  # no temporary folder left


def test_update_writes_references_and_the_command_reports(tmp_path, capsys):
    ref = tmp_path / "ref"
    assert main(["regress", str(CASES), "--reference", str(ref), "--update"]) == 0
    assert sorted(p.name for p in ref.iterdir()) == ["a-b-parts", "bat-bird-levels", "france-germany", "sequence-outline"]
    assert main(["regress", str(CASES), "--reference", str(ref), "-q"]) == 0
    (ref / "bat-bird-levels" / "frame_00002.png").unlink()
    assert main(["regress", str(CASES), "--reference", str(ref)]) == 1
    out = capsys.readouterr().out
    assert "FAIL bat-bird-levels" in out and "4 frames, B has 3" in out


def test_case_file_errors(tmp_path):
    bad = tmp_path / "c.toml"
    bad.write_text('[[case]]\nname = "x"\nimages = ["a.png", "b.png"]\noptions = { speed = 3 }\n')
    with pytest.raises(InputError, match="unknown option 'speed'"):
        load_cases(bad)
    bad.write_text("[[case]\n")
    with pytest.raises(InputError, match="not a valid TOML"):
        load_cases(bad)
    with pytest.raises(InputError, match="no such folder"):
        regress(CASES, tmp_path / "none")


def _render(out, **options):
    morph_images([FRANCE, GERMANY], out, **{"frames": 4, "points": 192, "size": "120x100", **options})
    return out


@pytest.mark.parametrize("suffix", [".gif", ".mp4", ""])
def test_compare_identical_and_different_renders(tmp_path, suffix):
    a = _render(tmp_path / f"a{suffix}")
    b = _render(tmp_path / f"b{suffix}")
    same = compare(a, b)
    assert same["passed"] and len(same["frames"]) == 5 and min(f[1] for f in same["frames"]) == 1.0
    c = _render(tmp_path / f"c{suffix}", method="linear")
    diff = tmp_path / "diff.png"
    other = compare(a, c, diff=diff)
    assert not other["passed"] and "below IoU" in other["reason"]
    assert other["frames"][0][1] > 0.99 and other["frames"][-1][1] > 0.99  # same ends (MP4 is lossy), different middle
    with Image.open(diff) as im:
        colours = {tuple(c) for c in np.asarray(im).reshape(-1, 3)}
    assert colours <= {(0, 0, 0), (255, 0, 0), (0, 0, 255), (255, 255, 255)} and (255, 255, 255) in colours


def test_compare_command_exit_codes(tmp_path, capsys):
    a = _render(tmp_path / "a.gif")
    b = _render(tmp_path / "b.gif", points=96)
    assert main(["compare", str(a), str(a)]) == 0
    assert "PASS" in capsys.readouterr().out
    assert main(["compare", str(a), str(b), "--tolerance", "0.999999", "-q"]) == 1
    assert capsys.readouterr().out.startswith("FAIL")
    assert main(["compare", str(a), str(tmp_path / "missing.gif")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing.gif: no such file" in err
    # two single images, of different frame counts
    (tmp_path / "one").mkdir()
    with Image.open(BAT) as im:
        im.convert("L").save(tmp_path / "one" / "f.png")
    assert main(["compare", str(tmp_path / "one"), str(a), "-q"]) == 1
    assert "A has 1 frames, B has 5" in capsys.readouterr().out
