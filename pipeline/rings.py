"""A shape of several rings: every part of a mask with its holes (``--parts all``).

Ring convention: each ring is a contour as everywhere in the package, ``(N, 2) float64`` in the
pixel coordinates of its image (x right, y down), closed, last vertex not repeated, starting at
its vertex of minimal x; a part's outer ring runs counterclockwise in those coordinates (positive
shoelace area), a hole clockwise (negative), so that the nonzero and the even-odd fill rules
draw the same picture. ``parent[i]`` is -1 for a part, otherwise the index of the part whose hole
ring ``i`` is. Parts come first, largest first, each followed by nothing: holes come after all
the parts, grouped by their part.

The foreground is 8-connected and the background 4-connected, as for the single outline of
:func:`pipeline.contour.trace`; the outer ring of every part is traced exactly as that function
traces the largest one, so that a mask of one ring gives the very same contour.
"""

from dataclasses import dataclass

import numpy as np

from .contour import _binary_cycles, components, contour_length, trace
from .errors import InputError
from .geometry import orient_ccw, signed_area, start_at_min_x

__all__ = ["Rings", "trace_rings", "fill_region", "rings_from_region", "MIN_AREA_FRACTION"]

#: Parts and holes smaller than this fraction of the largest part's area are dropped by default.
MIN_AREA_FRACTION = 1e-3


@dataclass(frozen=True)
class Rings:
    """The rings of one shape, parts first (see the module's description for the convention)."""

    rings: tuple  #: of ndarray (N_i, 2) float64
    parent: np.ndarray  #: (R,) int: -1 for a part, else the index of its part
    dropped: int = 0  #: specks (parts and holes) left out for being below the least area

    def __len__(self):
        return len(self.rings)

    @property
    def parts(self):
        """Indices of the parts (outer rings)."""
        return np.flatnonzero(self.parent < 0)

    def holes_of(self, part):
        """Indices of the holes of part ``part``."""
        return np.flatnonzero(self.parent == part)

    @property
    def offsets(self):
        """(R + 1,) int: ring i is ``points[offsets[i]:offsets[i + 1]]``."""
        return np.concatenate([[0], np.cumsum([len(r) for r in self.rings])]).astype(np.int64)

    @property
    def points(self):
        """(M, 2): every ring, one after the other."""
        return np.concatenate(self.rings)

    def areas(self):
        """(R,) signed areas: positive for parts, negative for holes."""
        return np.array([signed_area(r) for r in self.rings])

    def note(self, name):
        """A one-line note of the specks left out, or None."""
        if not self.dropped:
            return None
        return (f"{name}: {self.dropped} speck{'s' * (self.dropped > 1)} (parts or holes below --min-area) "
                "left out")


def _hole_area(ring):
    """A hole's area as a tracer through the centres of the pixels around it measures it (OpenCV's): the
    area inside its outline (which runs half a pixel further in) and half a pixel along that outline."""
    return -signed_area(ring) + 0.5 * contour_length(ring)


def _component_rings(component, box):
    """The outer ring of one 8-connected component and all its holes (4-connected), in the image's coordinates."""
    r0, c0 = box
    outer = trace(component).points + [c0, r0]  # exactly the contour of the one-ring stage
    cycles = [np.stack([rc[:, 1] - 2 + c0, rc[:, 0] - 2 + r0], axis=-1) for rc in _binary_cycles(np.pad(component, 2))]
    areas = [abs(signed_area(c)) for c in cycles]
    del cycles[int(np.argmax(areas))]  # the outer boundary encloses the others
    return outer, [start_at_min_x(orient_ccw(c)[::-1]) for c in cycles]


def trace_rings(mask, *, min_area=None):
    """Every part of a mask (8-connected) with its holes (4-connected), as :class:`Rings`.

    Parameters
    ----------
    mask : ndarray of shape (H, W), bool
    min_area : float, optional, keyword-only
        Parts and holes of a smaller area (square pixels) are dropped and counted in ``dropped``; by
        default :data:`MIN_AREA_FRACTION` of the largest part's area. A part's area is the area inside
        its sub-pixel outline; a hole's is measured through the centres of the pixels around it (half
        a pixel further out), so that every hole that OpenCV's tracer finds that large is kept.

    Returns
    -------
    Rings

    Examples
    --------
    A 9 x 9 square with a 3 x 3 hole, and a 3 x 3 dot beside it (the outline cuts each corner by 1/8 of a pixel):

    >>> m = np.zeros((12, 16), bool); m[1:10, 1:10] = True; m[4:7, 4:7] = False; m[3:6, 12:15] = True
    >>> r = trace_rings(m)
    >>> r.parent.tolist(), [round(float(a), 1) for a in r.areas()]
    ([-1, -1, 0], [80.5, 8.5, -8.5])
    """
    labels, stats = components(mask)
    count = len(stats)
    order = 1 + np.argsort(-stats[1:, 4], kind="stable")  # by area (cv2.CC_STAT_AREA), largest first
    found, least = [], None
    for k in order:
        if least is not None and stats[k, 4] < least / 2:
            break  # a sub-pixel outline never holds more than twice fewer pixels: the rest are specks
        x, y, w, h = (int(v) for v in stats[k, :4])
        outer, holes = _component_rings(labels[y : y + h, x : x + w] == k, (y, x))
        if least is None:
            least = MIN_AREA_FRACTION * signed_area(outer) if min_area is None else float(min_area)
        found.append((outer, holes))
    dropped = count - 1 - len(found)
    parts, holes = [], []
    for outer, part_holes in sorted(found, key=lambda f: -signed_area(f[0])):
        if signed_area(outer) < least:
            dropped += 1 + len(part_holes)
            continue
        kept = [h for h in part_holes if _hole_area(h) >= least]
        dropped += len(part_holes) - len(kept)
        holes += [(len(parts), h) for h in kept]
        parts.append(outer)
    if not parts:
        raise InputError(f"no part of the mask is at least {least:g} square pixels (--min-area): nothing is left to morph")
    rings = tuple(parts + [h for _, h in holes])
    parent = np.array([-1] * len(parts) + [i for i, _ in holes], dtype=np.int64)
    return Rings(rings, parent, dropped)


def _winding(points, ring):
    """The winding number of ``ring`` (n, 2) about each of ``points`` (F, 2)."""
    a, b = ring, np.roll(ring, -1, axis=0)
    x, y = points[:, :1], points[:, 1:]
    cross = (b[:, 0] - a[:, 0]) * (y - a[:, 1]) - (x - a[:, 0]) * (b[:, 1] - a[:, 1])
    up = (a[:, 1] <= y) & (b[:, 1] > y) & (cross > 0)
    down = (a[:, 1] > y) & (b[:, 1] <= y) & (cross < 0)
    return up.sum(axis=1) - down.sum(axis=1)


def fill_region(subpaths, rule):
    """The area that closed ``subpaths`` (list of (n, 2)) fill by the fill rule ``rule`` ('nonzero' or
    'evenodd'), as a shapely geometry: the subpaths are cut where they cross (GEOS), and each face is kept
    by the winding number of a point inside it, so that crossing and overlapping subpaths fill as a
    browser or a font rasteriser fills them."""
    import shapely

    closed = [np.vstack([p, p[:1]]) for p in subpaths]
    lines = shapely.linestrings(np.concatenate(closed), indices=np.repeat(np.arange(len(closed)), [len(c) for c in closed]))
    faces = shapely.get_parts(shapely.polygonize(shapely.get_parts(shapely.union_all(lines))))
    if not len(faces):
        return shapely.Polygon()
    inside = shapely.get_coordinates(shapely.point_on_surface(faces))
    step = max(1, 2**22 // max(sum(len(p) for p in subpaths), 1))  # faces at a time: memory stays bounded
    winding = np.concatenate([sum(_winding(inside[i : i + step], p) for p in subpaths)
                              for i in range(0, len(inside), step)])
    keep = winding != 0 if rule != "evenodd" else winding % 2 == 1
    return shapely.union_all(faces[keep])


def rings_from_region(region, *, min_area=None):
    """The polygons of a shapely ``region`` as :class:`Rings` (parts largest first, then their holes, each
    ring started at its vertex of minimal x), or None when it has none; parts and holes below
    ``min_area`` (by default :data:`MIN_AREA_FRACTION` of the largest part) are dropped and counted."""
    import shapely

    polygons = sorted(shapely.get_parts(region), key=lambda g: -g.area)
    polygons = [g for g in polygons if isinstance(g, shapely.Polygon) and g.area > 0]
    if not polygons:
        return None
    least = MIN_AREA_FRACTION * polygons[0].area if min_area is None else float(min_area)
    parts, holes, dropped = [], [], 0
    for g in polygons:
        if g.area < least:
            dropped += 1 + len(g.interiors)
            continue
        parts.append(start_at_min_x(orient_ccw(np.asarray(g.exterior.coords)[:-1])))
        for ring in g.interiors:
            hole = np.asarray(ring.coords)[:-1]
            if abs(signed_area(hole)) < least:
                dropped += 1
                continue
            holes.append((len(parts) - 1, start_at_min_x(orient_ccw(hole)[::-1])))
    if not parts:
        raise InputError(f"no part is at least {least:g} square pixels (--min-area): nothing is left to morph")
    parent = np.array([-1] * len(parts) + [i for i, _ in holes], dtype=np.int64)
    return Rings(tuple(parts + [h for _, h in holes]), parent, dropped)
