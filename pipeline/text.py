"""From a text and a font to the rings of its glyphs: the read and trace stages of a text input (``--font``).

    font (fontTools) -> glyphs laid out -> outlines (composites decomposed) -> flattened -> nonzero fill -> rings

Each character is its glyph of the font's character map, set one after the other by their advance
widths (no kerning, no shaping: one line of text), at :data:`EM` pixels to the em. The glyphs'
outlines are read with a fontTools pen (composite glyphs decomposed, TrueType's implied on-curve
points and CFF's cubics both), flattened within :data:`TOLERANCE` pixels, y flipped (fonts run y
up, pictures down), and filled by the nonzero rule, so that overlapping contours fill once. The
picture holds the line: from the font's descender to its ascender, from the pen's start to its end,
with :data:`MARGIN` of the em around; texts of one font share the baseline.

The rings follow :mod:`pipeline.rings` (a word is a shape of several parts). The package ships DejaVu
Sans Bold (:data:`DEFAULT_FONT`, its licence beside it), used when text is asked for without a font.
"""

import io
from pathlib import Path
from struct import error as struct_error

import numpy as np

from .errors import InputError, one_line

__all__ = ["text_rings", "DEFAULT_FONT", "EM", "TOLERANCE"]

#: The font shipped with the package (DejaVu Sans Bold; licence: data/fonts/DejaVu-LICENSE.txt).
DEFAULT_FONT = Path(__file__).resolve().parent / "data" / "fonts" / "DejaVuSans-Bold.ttf"
#: Pixels to the em.
EM = 400
#: The margin around the line, in ems.
MARGIN = 0.1
#: The most a flattened chord strays from its curve, in pixels.
TOLERANCE = 0.02
#: The longest text (characters).
MAX_CHARACTERS = 64


def _flattener():
    """A fontTools pen class that collects each contour as a polygon in font units, its curves flattened.

    A curve of control polygon length L pixels is cut into ``ceil(sqrt(L / (4 tolerance)))`` chords:
    on a circular arc that keeps every chord within ``tolerance`` of the curve, and the control
    polygon is never shorter than the curve."""
    from math import comb

    from fontTools.pens.basePen import BasePen

    class Flattening(BasePen):
        def __init__(self, glyphset, *, scale, tolerance):
            super().__init__(glyphset)
            self.scale, self.tolerance, self.contours, self.current = scale, tolerance, [], []

        def _moveTo(self, p):
            self.current = [p]

        def _lineTo(self, p):
            self.current.append(p)

        def _bezier(self, points):
            ctrl = np.array([self.current[-1]] + list(points), dtype=np.float64)
            length = np.hypot(*np.diff(ctrl, axis=0).T).sum() * self.scale
            n = max(2, int(np.ceil(np.sqrt(length / (4 * self.tolerance)))))
            t, d = np.linspace(0, 1, n + 1)[1:, None], len(ctrl) - 1
            basis = np.hstack([comb(d, i) * (1 - t) ** (d - i) * t**i for i in range(d + 1)])  # Bernstein
            self.current.extend(map(tuple, basis @ ctrl))

        def _curveToOne(self, p1, p2, p3):
            self._bezier([p1, p2, p3])

        def _qCurveToOne(self, p1, p2):
            self._bezier([p1, p2])

        def _closePath(self):
            if len(self.current) >= 3:
                self.contours.append(np.array(self.current, dtype=np.float64))
            self.current = []

        _endPath = _closePath

    return Flattening


def _set(tt, text, name):
    """The text set in the open font ``tt``: its glyphs' contours in the picture's pixels, the pen's advance,
    the font's ascender and descender (font units) and its pixels per font unit."""
    from fontTools.ttLib import TTLibError

    try:
        cmap, glyphs, upem = tt.getBestCmap() or {}, tt.getGlyphSet(), tt["head"].unitsPerEm
        ascender, descender = tt["hhea"].ascent, tt["hhea"].descent
    except (OSError, TTLibError, KeyError, AssertionError, ValueError, TypeError, struct_error) as exc:
        raise InputError(f"{name}: not a font that can be read ({one_line(exc)})") from None
    missing = [c for c in text if ord(c) not in cmap and not c.isspace()]
    if missing:
        raise InputError(f"{name}: the font has no glyph for {missing[0]!r} (in {text!r})")
    scale, margin = EM / upem, MARGIN * EM
    pen_x, contours = 0.0, []
    flattening = _flattener()
    for c in text:
        glyph_name = cmap.get(ord(c), ".notdef")
        flat = flattening(glyphs, scale=scale, tolerance=TOLERANCE)
        glyphs[glyph_name].draw(flat)  # a pen of the glyph set draws a composite's components itself
        contours += [np.c_[margin + (pen_x + k[:, 0]) * scale, margin + (ascender - k[:, 1]) * scale] for k in flat.contours]
        pen_x += glyphs[glyph_name].width
    return contours, pen_x, ascender, descender, scale


def text_rings(text, font=None, *, min_area=None):
    """The rings of ``text`` set in ``font`` (a .ttf or .otf file; :data:`DEFAULT_FONT` when None).

    Parameters
    ----------
    text : str
        One line, at most :data:`MAX_CHARACTERS` characters, each in the font's character map.
    font : str or Path, optional
    min_area : float, optional, keyword-only
        As for :func:`pipeline.read_svg` (the dot of an i is well above the default).

    Returns
    -------
    rings : pipeline.rings.Rings
        Glyph outlines at :data:`EM` pixels to the em, y down, in the picture's pixel coordinates.
    shape : tuple of int
        The picture's (height, width): the font's line height and the text's advance, with margins.

    Examples
    --------
    An A has a counter, a B two; a word is a shape of several parts:

    >>> [text_rings(c)[0].parent.tolist() for c in ("A", "B")]
    [[-1, 0], [-1, 0, 0]]
    >>> rings, shape = text_rings("Hi")
    >>> len(rings.parts), shape
    (3, (546, 552))
    """
    from fontTools.ttLib import TTFont, TTLibError

    from .rings import fill_region, rings_from_region

    font = DEFAULT_FONT if font is None else Path(font)
    name = f"{font}"
    if not isinstance(text, str) or not text.strip():
        raise InputError(f"a text to set in {font.name} must have a character that is not a space, got {text!r}")
    if len(text) > MAX_CHARACTERS:
        raise InputError(f"the text {text[:20]!r}... has {len(text)} characters, more than the {MAX_CHARACTERS} set")
    if not text.isprintable():
        raise InputError(f"the text {text!r} has a control character (a tab, a newline): one line is set, "
                         "with spaces only")
    try:
        data = font.read_bytes()  # from bytes: a file that is no font is not left open
    except OSError as exc:
        raise InputError(f"{name}: cannot read it ({one_line(exc.strerror or exc)})") from None
    if data[:4] in (b"wOFF", b"wOF2"):
        raise InputError(f"{name}: a web font (WOFF): give the .ttf or .otf it was made from")
    try:
        tt = TTFont(io.BytesIO(data), lazy=True)
    except (OSError, TTLibError, AssertionError, ValueError, TypeError, ImportError, struct_error) as exc:
        raise InputError(f"{name}: not a font that can be read ({one_line(exc)})") from None
    with tt:
        contours, advance, ascender, descender, scale = _set(tt, text, name)
    margin = MARGIN * EM
    height, width = int(np.ceil((ascender - descender) * scale + 2 * margin)), int(np.ceil(advance * scale + 2 * margin))
    region = fill_region(contours, "nonzero") if contours else None
    rings = None if region is None else rings_from_region(region, min_area=min_area)
    if rings is None:
        raise InputError(f"{name}: the text {text!r} has no outline (spaces only?)")
    return rings, (height, width)
