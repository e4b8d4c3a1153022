"""Text in (pipeline.text, --text and --font): glyphs of a font as rings, their areas the font's own."""

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.text import DEFAULT_FONT, EM, MARGIN, text_rings


def _font_measures(char):
    """fontTools' own area (AreaPen) and box (BoundsPen) of a character's glyph, in pixels at EM."""
    from fontTools.pens.areaPen import AreaPen
    from fontTools.pens.boundsPen import BoundsPen
    from fontTools.ttLib import TTFont

    with TTFont(DEFAULT_FONT) as tt:
        glyphs, scale = tt.getGlyphSet(), EM / tt["head"].unitsPerEm
        glyph = glyphs[tt.getBestCmap()[ord(char)]]
        area, box = AreaPen(glyphs), BoundsPen(glyphs)
        glyph.draw(area)
        glyph.draw(box)
        x0, y0, x1, y1 = box.bounds
        return abs(area.value) * scale**2, (x1 - x0) * (y1 - y0) * scale**2, tt["hhea"].ascent * scale


@pytest.mark.parametrize("char", list("AB8%&ij@") + ["\u00c5", "\u00e9"])  # Å and é are composite glyphs
def test_a_glyphs_area_is_the_fonts_own(char):
    rings, _ = text_rings(char)
    area, box, _ = _font_measures(char)
    assert abs(rings.areas().sum() - area) <= 0.01 * box


def test_a_and_b_have_two_and_three_rings_and_sit_on_the_baseline():
    a, shape_a = text_rings("A")
    b, shape_b = text_rings("B")
    assert a.parent.tolist() == [-1, 0] and b.parent.tolist() == [-1, 0, 0]
    assert shape_a[0] == shape_b[0]  # one font, one line height: the baselines meet
    _, _, ascender = _font_measures("A")
    outer = a.rings[0]
    assert outer[:, 1].max() == pytest.approx(MARGIN * EM + ascender, abs=1e-6)  # y down: the baseline at the bottom
    top = outer[outer[:, 1] == outer[:, 1].min(), 0].mean()  # the apex (flat in a bold A) at the top, halfway across
    assert abs(top - (outer[:, 0].min() + outer[:, 0].max()) / 2) < 0.05 * np.ptp(outer[:, 0])


def test_a_word_is_a_shape_of_several_parts():
    rings, shape = text_rings("HELLO")
    assert len(rings.parts) == 5 and len(rings) == 6  # H E L L O, and the O's counter
    wide, _ = text_rings("HELLO  ")[1], None
    assert wide[1] > shape[1]  # spaces advance the pen


def test_the_command_morphs_texts_and_records_the_font(tmp_path):
    import json

    out = tmp_path / "ab.gif"
    assert main(["morph", "A", "B", "--font", str(DEFAULT_FONT), "-o", str(out), "--frames", "4",
                 "--curves", str(tmp_path / "c.npz"), "-q"]) == 0
    with np.load(tmp_path / "c.npz") as c:
        points, rings, options = c["points"], c["rings"], json.loads(str(c["options"]))
    from pipeline.validity import ring_areas

    areas = ring_areas(points, rings)
    assert (areas[0] != 0).sum() == 2 and (areas[-1] != 0).sum() == 3  # A's two rings, B's three
    assert options["parts"] == "all" and options["input_kinds"] == ["text", "text"]
    assert options["font"] == str(DEFAULT_FONT) and options["inputs"] == ["A", "B"]


def test_a_text_is_taken_as_typed(tmp_path):
    """Slashes are no path: "a//b" sets three characters."""
    import json

    assert main(["morph", "a//b", "B/", "--text", "-o", str(tmp_path / "m.gif"), "--frames", "2",
                 "--curves", str(tmp_path / "c.npz"), "-q"]) == 0
    with np.load(tmp_path / "c.npz") as c:
        assert json.loads(str(c["options"]))["inputs"] == ["a//b", "B/"]
    assert len(text_rings("a//b")[0].parts) == 4


CASES = {
    "no glyph": (["A", "\u4e00"], "the font has no glyph for '\u4e00'"),
    "a tab": (["A", "B\tC"], "has a control character"),
    "a web font": (["A", "B", "--font", "web.woff2"], "web.woff2: a web font (WOFF)"),
    "no texts": (["--text"], "--text and --font set the inputs as texts: give two or more"),
    "an empty text": (["A", ""], "a text must be a string of at least one character"),
    "only spaces": (["A", "   "], "must have a character that is not a space"),
    "not a font": (["A", "B", "--font", "fake.ttf"], "fake.ttf: not a font that can be read"),
    "no font file": (["A", "B", "--font", "missing.ttf"], "missing.ttf: no such font file"),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_bad_texts_and_fonts_are_one_line_exit_2(case, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fake.ttf").write_text("not a font")
    (tmp_path / "web.woff2").write_bytes(b"wOF2" + bytes(60))
    argv, message = CASES[case]
    code = main(["morph"] + argv + ([] if "--font" in argv or "--text" in argv else ["--text"]) + ["-o", "m.gif", "-q"])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1, err
    assert not (tmp_path / "m.gif").exists()
