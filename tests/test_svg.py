"""SVG in (pipeline.svg): shapes, transforms, fill rules, the picture; the first and last frames against
headless Chromium's rendering of the same files; broken and hostile files refused in one line."""

import http.server
import io
import threading

import numpy as np
import pytest
from PIL import Image
from shapes import chromium

from pipeline import InputError
from pipeline.cli import main
from pipeline.svg import read_svg

NS = 'xmlns="http://www.w3.org/2000/svg"'

#: Nested transforms with a skew and a rotation, viewBox scaling (x3), a rounded rect, elliptical
#: arcs, an even-odd hole and a separate part.
SOURCE = f"""<svg {NS} width="480" height="360" viewBox="0 0 160 120">
  <g transform="translate(24 18) rotate(8)">
    <g transform="skewX(-12) scale(1.1 0.9)"><rect x="10" y="10" width="46" height="40" rx="9" ry="6"/></g>
  </g>
  <path fill-rule="evenodd" transform="rotate(-10 110 52)"
        d="M 110 30 A 24 22 0 1 1 110 74 A 24 22 0 1 1 110 30 Z M 103 45 h 14 v 14 h -14 z"/>
  <circle cx="44" cy="92" r="13"/>
</svg>"""
#: A viewBox of another aspect (preserveAspectRatio's default, xMidYMid meet: scale 2.4, 36 px down),
#: quadratic, smooth and cubic Beziers, a hole by the even-odd rule, a white ellipse painted over
#: (the page's colour) and a separate part.
TARGET = f"""<svg {NS} width="480" height="360" viewBox="0 0 200 120">
  <path fill-rule="evenodd" d="M 30 22 Q 70 6 105 22 T 170 24 L 168 96 C 130 112 70 84 32 98 Z
                                M 60 45 h 30 v 30 h -30 Z"/>
  <ellipse cx="130" cy="60" rx="16" ry="10" fill="#fff"/>
  <polygon points="175,104 190,104 190,116 175,116" transform="translate(-4 -6)"/>
</svg>"""


def _write(folder, name, text):
    path = folder / name
    path.write_text(text)
    return path


def _browser_pixels(driver, svg, width, height):
    """The grey levels Chromium draws for ``svg`` in an <img> of its size on a white page."""
    from selenium.webdriver.common.by import By

    page = svg.with_suffix(".html")
    page.write_text(f'<html><body style="margin:0;background:#fff"><img id="i" src="{svg.name}" width="{width}" '
                    f'height="{height}" style="display:block"></body></html>')
    driver.get(page.as_uri())
    return np.asarray(Image.open(io.BytesIO(driver.find_element(By.ID, "i").screenshot_as_png)).convert("L"), float)


def test_first_and_last_frames_are_what_chromium_draws(tmp_path):
    a, b = _write(tmp_path, "a.svg", SOURCE), _write(tmp_path, "b.svg", TARGET)
    out = tmp_path / "frames"
    assert main(["morph", str(a), str(b), "-o", str(out), "--parts", "all", "--frames", "5", "--color", "black",
                 "--background", "white", "--curves", str(tmp_path / "c.npz"), "-q"]) == 0
    with np.load(tmp_path / "c.npz") as curves:
        assert np.allclose(curves["to_pixels"], [[1, 0, 0], [0, 1, 0]])  # the view is the pictures'
    frames = sorted(out.glob("*.png"))
    driver = chromium()
    try:
        for svg, frame in ((a, frames[0]), (b, frames[-1])):
            ours = np.asarray(Image.open(frame).convert("L"), float)
            theirs = _browser_pixels(driver, svg, 480, 360)
            assert ours.shape == theirs.shape == (360, 480)
            inside, browser = ours < 128, theirs < 128
            iou = (inside & browser).sum() / (inside | browser).sum()
            assert iou >= 0.996 and np.abs(ours - theirs).mean() <= 0.4, (svg.name, iou, np.abs(ours - theirs).mean())
    finally:
        driver.quit()


def test_rings_parts_holes_and_the_picture():
    """The parts and holes of SOURCE and TARGET, and their areas worked out by hand."""
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        src, shape_s = read_svg(_write(Path(d), "a.svg", SOURCE))
        tgt, shape_t = read_svg(_write(Path(d), "b.svg", TARGET))
    assert shape_s == shape_t == (360, 480)
    assert src.parent.tolist() == [-1, -1, -1, 1] and tgt.parent.tolist() == [-1, -1, 0, 0]
    areas = np.abs(src.areas())
    ellipse, square, circle = np.pi * 24 * 22 * 9, 14 * 14 * 9, np.pi * 13 * 13 * 9
    assert areas[1] == pytest.approx(ellipse, rel=2e-3) and areas[3] == pytest.approx(square, rel=1e-9)
    assert areas[2] == pytest.approx(circle, rel=2e-3)
    rect = (46 * 40 - (4 - np.pi) * 9 * 6) * 1.1 * 0.9 * 9  # a skew and a rotation keep areas
    assert areas[0] == pytest.approx(rect, rel=2e-3)
    t_areas = np.abs(tgt.areas())
    assert t_areas[1] == pytest.approx(15 * 12 * 2.4**2, rel=1e-9)  # the polygon, as 2.4 scales it
    assert t_areas[2:].tolist() == pytest.approx(sorted([30 * 30 * 2.4**2, np.pi * 16 * 10 * 2.4**2], reverse=True), rel=2e-3)


def test_the_svg_point_is_the_pixel_edge():
    """A rect from x = 2 to 7 covers pixels 2 to 6: its ring runs along their edges, at x = 1.5 and 6.5."""
    import tempfile
    from pathlib import Path

    doc = f'<svg {NS} width="10" height="8"><rect x="2" y="1" width="5" height="4"/></svg>'
    with tempfile.TemporaryDirectory() as d:
        rings, shape = read_svg(_write(Path(d), "r.svg", doc))
    assert shape == (8, 10)
    ring = rings.rings[0]
    assert ring.min(axis=0).tolist() == [1.5, 0.5] and ring.max(axis=0).tolist() == [6.5, 4.5]


def test_fill_rules_nested_subpaths(tmp_path):
    """Two nested squares drawn the same way round: nonzero fills both (one part), even-odd makes a hole;
    drawn opposite ways round, both rules make a hole."""
    same = "M 2 2 H 18 V 18 H 2 Z M 6 6 H 14 V 14 H 6 Z"
    opposite = "M 2 2 H 18 V 18 H 2 Z M 6 6 V 14 H 14 V 6 Z"
    for d, rule, holes in ((same, "nonzero", 0), (same, "evenodd", 1), (opposite, "nonzero", 1), (opposite, "evenodd", 1)):
        doc = f'<svg {NS} width="20" height="20"><path fill-rule="{rule}" d="{d}"/></svg>'
        rings, _ = read_svg(_write(tmp_path, "f.svg", doc))
        assert (rings.parent >= 0).sum() == holes, (rule, d)


def test_strokes_unfilled_and_hidden_shapes_do_not_count(tmp_path):
    doc = f"""<svg {NS} width="40" height="40"><rect x="2" y="2" width="10" height="10"/>
      <rect x="20" y="20" width="10" height="10" fill="none" stroke="black"/>
      <circle cx="30" cy="8" r="5" visibility="hidden"/><circle cx="8" cy="30" r="5" display="none"/>
      <line x1="0" y1="39" x2="39" y2="39" stroke="black"/></svg>"""
    rings, _ = read_svg(_write(tmp_path, "s.svg", doc))
    assert len(rings) == 1 and abs(rings.areas()[0]) == pytest.approx(100)


def test_two_svgs_keep_every_ring_unless_told_the_largest_part(tmp_path, capsys):
    import json

    a, b = _write(tmp_path, "a.svg", SOURCE), _write(tmp_path, "b.svg", TARGET)
    assert main(["morph", str(a), str(b), "-o", str(tmp_path / "m.gif"), "--frames", "3",
                 "--curves", str(tmp_path / "c.npz"), "-q"]) == 0
    with np.load(tmp_path / "c.npz") as c:
        options, parent = json.loads(str(c["options"])), c["ring_parent"]
    assert options["parts"] == "all" and options["input_kinds"] == ["svg", "svg"] and len(parent) >= 4
    assert main(["morph", str(a), str(b), "-o", str(tmp_path / "m.gif"), "--frames", "3", "--parts", "largest"]) == 0
    err = capsys.readouterr().err
    assert "a.svg: 2 other parts and 1 hole ignored" in err and (tmp_path / "m.gif").stat().st_size > 0


class _Counting(http.server.BaseHTTPRequestHandler):
    asked = []

    def do_GET(self):  # noqa: N802 (http.server's name)
        self.asked.append(self.path)
        self.send_response(200)
        self.end_headers()
        self.wfile.write(f'<svg {NS}><rect id="a" width="9" height="9"/></svg>'.encode())

    def log_message(self, *args):
        pass


@pytest.fixture
def server():
    httpd = http.server.HTTPServer(("127.0.0.1", 0), _Counting)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()
    httpd.server_close()


LAUGHS = ('<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY a0 "lol">'
          + "".join(f'<!ENTITY a{i} "{("&a%d;" % (i - 1)) * 10}">' for i in range(1, 10))
          + f']><svg {NS} width="9" height="9"><text>&a9;</text><rect width="5" height="5"/></svg>')
HOSTILE = {
    "not XML": ("<svg><path d='M0 0'></svg", "not a readable SVG file"),
    "not SVG": ("<html><body/></html>", "its root element is <html>"),
    "a billion laughs": (LAUGHS, "not a readable SVG file (limit on input amplification factor"),
    "a path with NaN": (f'<svg {NS} width="9" height="9"><path d="M 1 1 L NaN 5 L 5 5 Z"/></svg>', "a d that is not a number"),
    "a use loop": (f'<svg {NS} width="9" height="9"><g id="a"><use href="#b"/></g><g id="b"><use href="#a"/></g></svg>',
                   "a loop of references"),
    "uses of uses": (f'<svg {NS} width="9" height="9"><rect id="r0" width="1" height="1"/>'
                     + "".join(f'<g id="r{i}">' + f'<use href="#r{i - 1}"/>' * 10 + "</g>" for i in range(1, 7)) + "</svg>",
                     "expands to more than"),
    "an external use": (f'<svg {NS} width="9" height="9"><use href="SERVER/x.svg#a"/></svg>', "never fetched"),
    "an external entity": (f'<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY x SYSTEM "SERVER/e">]><svg {NS} width="9" '
                           'height="9">&x;<rect width="5" height="5"/></svg>', "undefined entity"),
    "nothing filled": (f'<svg {NS} width="9" height="9"><rect width="5" height="5" fill="none"/></svg>', "fills nothing"),
    "outside the picture": (f'<svg {NS} width="9" height="9"><rect x="20" width="5" height="5"/></svg>', "fills nothing"),
    "a symbol": (f'<svg {NS} width="90" height="90"><symbol id="s" viewBox="0 0 10 10"><rect width="5" height="5"/>'
                 '</symbol><use href="#s" width="50" height="50"/></svg>', "<symbol> (a viewport of its own) is not read"),
    "a nested svg": (f'<svg {NS} width="90" height="90"><svg x="30" width="20" height="20"><rect width="9" height="9"/>'
                     "</svg></svg>", "<svg> (a viewport of its own) is not read"),
    "a far arc": (f'<svg {NS} width="9" height="9"><path d="M 1 1 A 2 1e30 0 1 0 5 1 Z"/></svg>', "lies more than 1e+06 pixels"),
    "a curve of subnormal numbers": (f'<svg {NS} width="90" height="90"><rect x="5" y="5" width="40" height="1e-320" '
                                     'rx="10"/></svg>', "a curve does not flatten"),
    "deep nesting": (f'<svg {NS} width="9" height="9">' + "<g>" * 1500 + '<rect width="5" height="5"/>' + "</g>" * 1500
                     + "</svg>", "nest more than 200 deep"),
    "no picture": (f'<svg {NS}><rect width="5" height="5"/></svg>', "the SVG has no size"),
}


@pytest.mark.parametrize("case", HOSTILE, ids=list(HOSTILE))
def test_broken_and_hostile_svgs_are_one_line_exit_2_and_nothing_fetched(case, tmp_path, server, capsys):
    text, message = HOSTILE[case]
    bad = _write(tmp_path, "bad.svg", text.replace("SERVER", server))
    good = _write(tmp_path, "good.svg", SOURCE)
    _Counting.asked.clear()
    code = main(["morph", str(good), str(bad), "-o", str(tmp_path / "m.gif"), "-q"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert "bad.svg" in err and message in err, err
    assert not (tmp_path / "m.gif").exists() and _Counting.asked == []
    with pytest.raises(InputError, match="bad.svg"):
        read_svg(bad)


def test_what_lies_outside_the_picture_is_clipped(tmp_path):
    """preserveAspectRatio slice scales the viewBox beyond the picture: the browser shows the picture's part."""
    doc = (f'<svg {NS} width="200" height="100" viewBox="0 0 10 10" preserveAspectRatio="xMinYMin slice">'
           '<rect width="10" height="10"/></svg>')
    rings, shape = read_svg(_write(tmp_path, "s.svg", doc))
    assert shape == (100, 200) and abs(rings.areas()[0]) == pytest.approx(200 * 100)


def test_white_fills_take_from_what_is_beneath_or_are_the_shapes_on_nothing(tmp_path):
    over = (f'<svg {NS} width="20" height="20"><rect width="20" height="20"/>'
            '<rect x="5" y="5" width="5" height="5" fill="#fff"/></svg>')
    rings, _ = read_svg(_write(tmp_path, "o.svg", over))
    assert rings.parent.tolist() == [-1, 0] and abs(rings.areas()).tolist() == pytest.approx([400, 25])
    alone = f'<svg {NS} width="20" height="20"><rect x="5" y="5" width="5" height="5" fill="white"/></svg>'
    rings, _ = read_svg(_write(tmp_path, "w.svg", alone))
    assert len(rings) == 1 and abs(rings.areas()[0]) == pytest.approx(25)


def test_many_elements_are_read_at_once(tmp_path):
    """Runs of fills are united in one call (a union per element grew with the square of their number)."""
    import time

    circles = "".join(f'<circle cx="{5 + (k % 60) * 10}" cy="{5 + (k // 60) * 10}" r="3"/>' for k in range(1200))
    path = _write(tmp_path, "many.svg", f'<svg {NS} width="600" height="200">{circles}</svg>')
    start = time.perf_counter()
    rings, _ = read_svg(path)
    assert len(rings) == 1200 and time.perf_counter() - start < 30  # a loose bound: quadratic took minutes


def test_an_svg_with_smooth_is_refused(tmp_path, capsys):
    a, b = _write(tmp_path, "a.svg", SOURCE), _write(tmp_path, "b.svg", TARGET)
    assert main(["morph", str(a), str(b), "-o", str(tmp_path / "m.gif"), "--smooth", "3", "-q"]) == 2
    assert "--smooth blurs the mask of an image" in capsys.readouterr().err
