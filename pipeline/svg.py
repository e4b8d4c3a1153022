"""From an SVG file to the rings of its filled shapes: the read and trace stages of a vector input.

    read (XML, checked) -> shapes (svgelements) -> curves flattened -> fill rule -> union -> rings

Every filled ``path``, ``rect``, ``circle``, ``ellipse``, ``polygon`` and ``polyline`` counts, in the
order it is painted: a fill of any colour adds to the silhouette, an opaque white one (the page's
colour) takes from what is beneath it, as a browser shows it on a white page; where every fill is
white (a white drawing for a dark page, as the package's own SVG frames by default), they are the
shapes. What lies outside the picture is clipped. A stroke, text and images do not count: the morph
is of the filled silhouette, in one colour. A ``<symbol>`` or a nested ``<svg>`` (a viewport of its
own, which svgelements places wrongly) is refused. Curves and
arcs are flattened in the picture's pixels, after the element's whole transform (its own, its
groups', the ``viewBox`` with ``preserveAspectRatio``), until no chord strays more than the
tolerance from its curve. Each element's subpaths fill by its ``fill-rule`` (``nonzero`` or
``evenodd``: the subpaths are cut where they cross, and each face kept by its winding number), and
the elements' fills are united.

The rings follow the convention of :mod:`pipeline.rings`: in the picture's pixel coordinates with
the centre of pixel (r, c) at (c, r), so that an SVG's point (x, y) is the rings' (x - 0.5, y - 0.5)
and the first frame covers the pixels a browser fills; the picture is the SVG's own width and height
(its ``viewBox`` when it has none), rounded up to whole pixels.

The document is read by Python's expat first, which refuses entity expansions that grow beyond its
limits (a billion laughs) and never fetches an external entity; a ``<use>`` may only refer to an
element of the same file, and not to one that holds it (a loop); a number that is not one (NaN,
infinity) is refused. Each refusal is one line naming the file.
"""

import re
from pathlib import Path

import numpy as np

from .errors import InputError, one_line
from .options import input_kind
from .rings import fill_region, rings_from_region

__all__ = ["read_svg", "is_svg", "TOLERANCE"]

#: The most a flattened chord strays from its curve, in pixels of the picture.
TOLERANCE = 0.02
#: The farthest a point may lie from the picture's origin (pixels); pictures have at most 16384 a side.
FAR = 1e6
#: The most points a single curve is flattened into, and the most elements a file may expand to.
MAX_CURVE_POINTS = 2**16
MAX_ELEMENTS = 100_000
#: The largest SVG file read (bytes), and the deepest nesting of elements.
MAX_BYTES = 64 * 2**20
MAX_DEPTH = 200
#: Elements that make a viewport of their own, which svgelements places wrongly: refused.
_NOT_READ = ("svg", "symbol")

_NUMBER_ATTRIBUTES = ("d", "points", "x", "y", "width", "height", "cx", "cy", "r", "rx", "ry", "transform", "viewBox")
_NOT_A_NUMBER = re.compile(r"(?i)(?<![a-z])(nan|inf)")
_SHAPES = ("path", "rect", "circle", "ellipse", "polygon", "polyline")


def is_svg(path):
    """Whether ``path`` names an SVG file (by its suffix, as a browser would; :func:`pipeline.options.input_kind`)."""
    return input_kind(path) == "svg"


def _local(tag):
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


def _href(elem):
    return elem.get("href", elem.get("{http://www.w3.org/1999/xlink}href"))


def _checked_tree(data, path):
    """The document parsed by expat, checked for what svgelements would loop on or read wrongly."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise InputError(f"{path}: not a readable SVG file ({one_line(exc)})") from None
    if _local(root.tag) != "svg":
        raise InputError(f"{path}: not an SVG file: its root element is <{_local(root.tag)}>, not <svg>")
    if root.get("viewBox") is None and (root.get("width") is None or root.get("height") is None):
        raise InputError(f"{path}: the SVG has no size: give its <svg> a width and a height, or a viewBox")
    _check_depth(root, path)
    ids = {e.get("id"): e for e in root.iter() if e.get("id") is not None}
    for elem in root.iter():
        if _local(elem.tag) in _NOT_READ and elem is not root:
            raise InputError(f"{path}: <{_local(elem.tag)}> (a viewport of its own) is not read yet: put its shapes "
                             "in a <g> with the transform that places them")
        for name in _NUMBER_ATTRIBUTES:
            value = elem.get(name)
            if value is not None and _NOT_A_NUMBER.search(value):
                raise InputError(f"{path}: <{_local(elem.tag)}> has a {name} that is not a number ({value[:40]!r})")
        if _local(elem.tag) == "use":
            ref = _href(elem)
            if ref is not None and not ref.startswith("#"):
                raise InputError(f"{path}: <use> refers to another file ({ref[:60]!r}), which is never fetched; "
                                 "copy what it shows into this file")
    _expanded_size(root, ids, path)
    return root


def _check_depth(root, path):
    """Refuse elements nested deeper than MAX_DEPTH (svgelements reads the tree recursively)."""
    level, depth = [root], 0
    while level:
        depth += 1
        if depth > MAX_DEPTH:
            raise InputError(f"{path}: the SVG's elements nest more than {MAX_DEPTH} deep")
        level = [child for elem in level for child in elem]


def _expanded_size(root, ids, path):
    """The number of elements the document shows with every ``<use>`` expanded; raises on a loop or
    when it passes MAX_ELEMENTS (uses of uses that multiply)."""
    sizes, busy = {}, set()

    def size(elem):
        key = id(elem)
        if key in sizes:
            return sizes[key]
        if key in busy:
            raise InputError(f"{path}: <use> refers to an element that holds it (a loop of references)")
        busy.add(key)
        total = 1 + sum(size(child) for child in elem)
        if _local(elem.tag) == "use":
            ref = _href(elem)
            target = ids.get(ref[1:]) if ref else None
            total += size(target) if target is not None else 0
        busy.discard(key)
        sizes[key] = total
        if total > MAX_ELEMENTS:
            raise InputError(f"{path}: the SVG expands to more than {MAX_ELEMENTS} elements (uses of uses)")
        return total

    try:
        return size(root)
    except RecursionError:  # uses of uses of uses..., each within MAX_DEPTH
        raise InputError(f"{path}: the SVG's uses refer to uses too deeply") from None


def _matrix(m):
    return np.array([[m.a, m.c, m.e], [m.b, m.d, m.f]], dtype=np.float64)


def _near(points):
    """Refuse points that are not numbers or lie further than FAR pixels from the picture's origin (an
    arc of radius 1e30 would be flattened into millions of chords, and GEOS would overflow on it)."""
    if not (np.isfinite(points).all() and np.abs(points).max(initial=0) <= FAR):
        raise InputError(f"a coordinate is not a number, or lies more than {FAR:g} pixels from the picture")


def _flatten(segment, affine, tolerance):
    """Points of one curve segment in the picture (its end included, its start not), chords within ``tolerance``."""
    n = 4
    while True:
        t = np.linspace(0.0, 1.0, 2 * n + 1)
        local = np.asarray(segment.npoint(t), dtype=np.float64)
        pts = local @ affine[:, :2].T + affine[:, 2]
        _near(pts)
        ends, mids = pts[0::2], pts[1::2]
        stray = np.hypot(*(mids - 0.5 * (ends[:-1] + ends[1:])).T).max() if n else 0.0
        if stray <= tolerance:
            return ends[1:]
        if 2 * n > MAX_CURVE_POINTS:  # a curve of sane numbers within FAR converges long before
            raise InputError(f"a curve does not flatten into {MAX_CURVE_POINTS} chords within {tolerance:g} px "
                             "(its numbers are out of range)")
        n *= 2


def _subpaths(element, tolerance):
    """The element's subpaths in the picture's pixels (SVG coordinates, not yet shifted): list of (n, 2)."""
    import svgelements as se

    affine = _matrix(element.transform)
    out, current = [], []
    for seg in element.segments(transformed=False):
        if isinstance(seg, se.Move):
            if len(current) >= 3:
                out.append(np.array(current))
            current = [np.array([seg.end.x, seg.end.y]) @ affine[:, :2].T + affine[:, 2]]
        elif isinstance(seg, (se.Line, se.Close)):
            if seg.end is not None:
                current.append(np.array([seg.end.x, seg.end.y]) @ affine[:, :2].T + affine[:, 2])
        elif current:
            current.extend(_flatten(seg, affine, tolerance))
    if len(current) >= 3:
        out.append(np.array(current))
    out = [np.vstack(p) for p in out]
    for p in out:
        _near(p)
    return out


def _fraction(value):
    """An opacity: a number, or a percentage ('50%')."""
    text = str(value).strip()
    return float(text[:-1]) / 100 if text.endswith("%") else float(text or 1)


def _paint(e, se):
    """How element ``e`` paints the silhouette: 'shape' (adds to it), 'white' (an opaque white fill,
    the page's colour: takes from what is beneath, as a browser shows it on a white page) or None
    (not a shape, not filled, hidden, or transparent)."""
    if not isinstance(e, se.Shape) or type(e).__name__.lower() not in _SHAPES:
        return None
    if e.fill is None or e.fill.value is None or e.values.get("visibility") in ("hidden", "collapse"):
        return None
    opacity = [_fraction(e.values.get(k, 1)) for k in ("fill-opacity", "opacity")]
    if e.fill.alpha == 0 or min(opacity) <= 0:
        return None
    white = (e.fill.red, e.fill.green, e.fill.blue, e.fill.alpha) == (255, 255, 255, 255) and min(opacity) >= 1
    return "white" if white else "shape"


def _painted(data, path, tolerance):
    """The region the checked document ``data`` paints, in SVG coordinates, and its picture's width and height."""
    import io

    import shapely
    import svgelements as se

    try:
        doc = se.SVG.parse(io.BytesIO(data), reify=False)
        width, height = float(doc.width), float(doc.height)
        if not (np.isfinite(width) and np.isfinite(height) and width >= 1 and height >= 1):
            raise InputError(f"{path}: the SVG's picture is {width:g} x {height:g}: give it a width and a height "
                             "(or a viewBox) of at least one pixel")
        fills = []  # (paint, region) in paint order
        for e in doc.elements():
            paint = _paint(e, se)
            subpaths = [] if paint is None else _subpaths(e, tolerance)
            if subpaths:
                fills.append((paint, fill_region(subpaths, (e.values.get("fill-rule") or "nonzero").strip())))
    except InputError as exc:
        raise exc if str(exc).startswith(f"{path}:") else InputError(f"{path}: {exc}") from None
    except RecursionError:
        raise InputError(f"{path}: the SVG's elements nest too deeply to be read") from None
    except (ValueError, TypeError, ArithmeticError, AttributeError, IndexError, KeyError) as exc:
        raise InputError(f"{path}: cannot read the SVG's shapes ({one_line(exc)})") from None
    if all(paint == "white" for paint, _ in fills):  # white shapes on nothing (a white-on-dark drawing): shapes
        fills = [("shape", r) for _, r in fills]
    region, run = shapely.Polygon(), []
    for paint, filled in fills + [("white", None)]:  # each run of coloured fills united at once
        if paint == "shape":
            run.append(filled)
            continue
        region = shapely.union_all([region] + run) if run else region
        run = []
        if filled is not None:
            region = shapely.difference(region, filled)
    return shapely.intersection(region, shapely.box(0, 0, width, height)), width, height  # the picture clips


def read_svg(path, *, tolerance=TOLERANCE, min_area=None):
    """Read an SVG file: the rings of its filled shapes and the size of its picture.

    Parameters
    ----------
    path : str or Path
    tolerance : float, keyword-only
        The most a flattened chord strays from its curve or arc, in the picture's pixels.
    min_area : float, optional, keyword-only
        Parts and holes smaller than this (square pixels) are left out and counted; by default 0.1%
        of the largest part's area, as for images (:data:`pipeline.rings.MIN_AREA_FRACTION`).

    Returns
    -------
    rings : pipeline.rings.Rings
        In the picture's pixel coordinates (see the module's description).
    shape : tuple of int
        The picture's (height, width).

    Examples
    --------
    A square with a square hole (even-odd) and a dot beside it, in a picture of 40 x 30 pixels (the
    dot's area is a little below pi * 16: its arcs are flattened into chords):

    >>> import tempfile
    >>> doc = ('<svg xmlns="http://www.w3.org/2000/svg" width="40" height="30">'
    ...        '<path fill-rule="evenodd" d="M4 4H24V24H4Z M10 10H18V18H10Z"/><circle cx="32" cy="8" r="4"/></svg>')
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = (Path(d) / "a.svg").write_text(doc)
    ...     rings, shape = read_svg(Path(d) / "a.svg")
    >>> shape, rings.parent.tolist(), [round(float(a), 1) for a in rings.areas()]
    ((30, 40), [-1, -1, 0], [400.0, 49.9, -64.0])
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read it ({one_line(exc.strerror or exc)})") from None
    if len(data) > MAX_BYTES:
        raise InputError(f"{path}: the SVG is {len(data) / 2**20:.0f} MB, more than the {MAX_BYTES // 2**20} MB read")
    if not (isinstance(tolerance, (int, float)) and 0 < tolerance <= 1):
        raise InputError(f"tolerance must be a number of pixels in (0, 1], got {tolerance!r}")
    _checked_tree(data, path)
    import shapely

    region, width, height = _painted(data, path, tolerance)
    region = shapely.affinity.translate(region, -0.5, -0.5)  # pixel (r, c) spans c - 0.5 .. c + 0.5
    try:
        rings = rings_from_region(region, min_area=min_area)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
    if rings is None:
        raise InputError(f"{path}: the SVG fills nothing inside its picture: no path, rect, circle, ellipse, polygon "
                         "or polyline with a fill (an opaque white fill takes from what is beneath it)")
    return rings, (int(np.ceil(height - 1e-9)), int(np.ceil(width - 1e-9)))
