"""From image files to the contours the morph works on: read, trace, resample, match.

    read mask -> largest contour -> counterclockwise -> start vertex -> resample -> correspond

:func:`load_contour` runs these stages for one image, :func:`prepare_shapes` for every image of a
run (two images at a time), resampled to the same N and each matched to the one before it.

Contours are ``points : ndarray of shape (N, 2), float64`` in the pixel coordinates of their
image (x right, y down), closed, last vertex not repeated, counterclockwise in those coordinates
(clockwise on the screen).
"""

import logging
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .contour import contour_length, snap_anchors, trace
from .errors import InputError
from .images import read_mask
from .options import DEFAULT_POINTS_CAP, MAX_PIXELS, MAX_POINTS, MorphOptions
from .sampling import resample
from .stopwatch import Stopwatch
from .svg import is_svg

__all__ = ["Shape", "load_contour", "load_rings", "prepare_shapes", "choose_points", "DEFAULT_POINTS_CAP"]

log = logging.getLogger("pipeline")



def choose_points(length, coarse, points=None):
    """The number of points N = coarse * 2**n for a contour of ``length`` pixels.

    By default the smallest ``coarse * 2**n`` not below ``length`` (capped at the largest one not
    above ``DEFAULT_POINTS_CAP``); a requested ``points`` is rounded up to the next
    ``coarse * 2**n``.

    Returns
    -------
    n_points : int
    note : str or None
        Says so when a requested number was rounded.

    Examples
    --------
    >>> choose_points(5000.0, 3)
    (6144, None)
    >>> choose_points(5000.0, 3, 1000)
    (1536, '--points 1000 rounded up to 1536 = 3 * 2**9')
    """
    if points is None:
        count = coarse
        while count < length and count * 2 <= DEFAULT_POINTS_CAP:
            count *= 2
        return count, None
    if not isinstance(points, (int, np.integer)) or isinstance(points, bool):
        raise InputError(f"points must be a whole number, got {points!r}")
    if points < coarse:
        raise InputError(f"--points {points} is below the {coarse} coarse vertices")
    if points > MAX_POINTS:
        raise InputError(f"--points {points} is too large (at most {MAX_POINTS})")
    count = coarse
    while count < points:
        count *= 2
    if count > MAX_POINTS:
        raise InputError(f"--points {points} rounds up to {count}, more than {MAX_POINTS}")
    power = (count // coarse).bit_length() - 1
    note = None if count == points else f"--points {points} rounded up to {count} = {coarse} * 2**{power}"
    return count, note


@dataclass(frozen=True)
class Shape:
    """One input image and its contour."""

    path: Path
    image_shape: tuple
    contour: np.ndarray  # dense, from marching squares, starting at minimal x
    points: np.ndarray = None  # resampled (and matched to the shape before)
    anchors: np.ndarray = None  # vertex indices of the anchors in ``contour``
    rings: object = None  # with parts='all': every part and hole (pipeline.rings.Rings), dense; resampled by the morph


def _read_shape(path, *, smooth, foreground, coarse, max_pixels, watch, parts="largest", min_area=None, text=False,
                font=None):
    """One image (an SVG, or a text set in ``font`` with ``text``) read and traced: (Shape, the note of what
    its contour ignores or None).

    With ``parts='all'`` the shape keeps every ring (``rings``) when it has more than one."""
    if text:  # the text as typed ("a//b" is no path)
        from .text import text_rings

        with watch("read"):
            rings, shape = text_rings(str(path), font, min_area=min_area)
        return _vector_shape(path, rings, shape, parts=parts, coarse=coarse, what="text")
    path = Path(path)
    if is_svg(path):
        from .svg import read_svg

        with watch("read"):
            rings, shape = read_svg(path, min_area=min_area)
        return _vector_shape(path, rings, shape, parts=parts, coarse=coarse, what="SVG")
    with watch("read"):
        mask = read_mask(path, foreground=foreground, max_pixels=max_pixels)
    if not mask.any():
        raise InputError(f"{path}: the image has no foreground pixels")
    if parts == "all":  # (MorphOptions refuses --smooth with it)
        from .rings import trace_rings

        with watch("contour"):
            try:
                rings = trace_rings(mask, min_area=min_area)
            except InputError as exc:
                raise InputError(f"{path}: {exc}") from None
        if len(rings) > 1:
            return Shape(path, mask.shape, rings.rings[0], rings=rings), rings.note(path)
    with watch("contour"):
        outline = trace(mask, smooth=smooth)
    if len(outline.points) < max(coarse, 8):
        raise InputError(
            f"{path}: the foreground is too small: its outline has {len(outline.points)} points, at least {max(coarse, 8)} needed"
        )
    return Shape(path, mask.shape, outline.points), outline.ignored(path)


def _vector_shape(path, rings, shape, *, parts, coarse, what):
    """The Shape of an SVG's or a text's rings: (Shape, note), as :func:`_read_shape` for an image.

    With ``parts='largest'`` the contour is the outer ring of the largest part, and the note names
    what it leaves out, as for an image."""
    notes = [rings.note(path)] if rings.note(path) else []
    if parts == "all" and len(rings) > 1:
        return Shape(path, shape, rings.rings[0], rings=rings), "; ".join(notes) or None
    outline = rings.rings[0]
    if len(outline) < 3 or contour_length(outline) < max(coarse, 8):
        raise InputError(f"{path}: the {what}'s largest shape is too small: its outline is {contour_length(outline):.1f} "
                         f"pixels long, at least {max(coarse, 8)} needed")
    others, holes = len(rings.parts) - 1, len(rings) - len(rings.parts)
    left = [f"{n} {w}{'s' * (n > 1)}" for n, w in ((others, "other part"), (holes, "hole")) if n]
    if left:
        notes.append(f"{path}: {' and '.join(left)} ignored: the morph follows the outer boundary of the largest "
                     "shape (--parts all keeps them)")
    return Shape(path, shape, outline), "; ".join(notes) or None


def _read_shapes(paths, **options):
    """Every image read and traced, two at a time (decoding, labelling and OpenCV's work release the
    GIL, so the second core takes half the images); the first failure in the order of ``paths`` is raised."""
    from concurrent.futures import ThreadPoolExecutor

    def read(path):
        return _read_shape(path, **options)

    if len(paths) == 1:
        return [read(paths[0])]
    with ThreadPoolExecutor(max_workers=2, thread_name_prefix="pipeline-read") as pool:
        return list(pool.map(read, paths))


def prepare_shapes(paths, *, points=None, coarse=None, anchors=None, smooth=0.0, foreground="auto", match="minx",
                   max_pixels=MAX_PIXELS, parts="largest", min_area=None, text=False, font=None, watch=None):
    """Read every image, resample every contour to the same N and match each to the one before it.

    The first six stages. ``coarse`` is 3 by default, or the number of anchors (one set per
    image). ``match`` is the matching of :func:`pipeline.correspond`; with ``anchors`` the anchors
    fix the correspondence themselves, so only ``'minx'`` (the default, which anchors replace)
    goes with them. With ``parts='all'``, when an image has more than one ring (part or hole), every
    shape keeps its rings (``Shape.rings``) instead: the morph of several rings resamples and
    matches them itself (:class:`pipeline.parts.PartsMorph`); inputs of one ring each go the one-ring way.

    Returns
    -------
    shapes : list of Shape
    notes : list of str
        What the user should know: rounded points, ignored holes and components.
    """
    options = MorphOptions.check(paths, least=1, points=points, coarse=coarse, anchors=anchors, smooth=smooth,
                                 foreground=foreground, match=match, max_pixels=max_pixels, parts=parts,
                                 min_area=min_area, text=text, font=font)
    watch = watch or Stopwatch()
    read = _read_shapes(paths, smooth=options.smooth, foreground=options.foreground, coarse=options.coarse,
                        max_pixels=options.max_pixels, parts=options.parts, min_area=options.min_area, text=options.text,
                        font=options.font, watch=watch)
    shapes, notes = [s for s, _ in read], [note for _, note in read if note]
    if any(s.rings is not None for s in shapes):
        from .rings import Rings

        return [s if s.rings is not None else replace(s, rings=Rings((s.contour,), np.array([-1]))) for s in shapes], notes
    n_points, note = choose_points(max(contour_length(s.contour) for s in shapes), options.coarse, options.points)
    notes[:0] = [note] if note else []
    done = []
    for i, s in enumerate(shapes):
        anchors = None if options.anchors is None else options.anchors[i]
        done.append(_sampled(s, n_points, anchors=anchors, before=done[-1] if i else None, match=match, watch=watch))
    return done, notes


def _sampled(shape, n_points, *, anchors, before, match, watch):
    """The shape with its contour resampled to ``n_points`` points: from the first anchor with every arc
    between two anchors the same number of points, or matched to the shape ``before`` it."""
    if anchors is not None:
        with watch("resample"):
            idx = snap_anchors(shape.contour, anchors, name=str(shape.path))
            ring = np.roll(shape.contour, -int(idx[0]), axis=0)
            return replace(shape, anchors=idx, points=resample(ring, n_points, anchors=(idx - idx[0]) % len(ring)))
    if before is None or match == "minx":
        with watch("resample"):
            return replace(shape, points=resample(shape.contour, n_points))
    from .correspondence import correspond  # loaded only for a matching other than minx

    with watch("correspond"):  # the dense contour, so that an elastic match samples the traced outline itself
        return replace(shape, points=correspond(before.points, shape.contour, match=match))


def load_contour(path, *, points=None, coarse=3, smooth=0.0, foreground="auto", anchors=None, max_pixels=MAX_PIXELS):
    """Read a binary image and return the contour the morph works on.

    Read the mask, take the outer boundary of its largest component (marching squares, so
    sub-pixel), orient it counterclockwise in pixel coordinates, start it at its vertex of
    minimal x (ties: minimal y) or at the first anchor, and resample it uniformly by arc length.

    Parameters
    ----------
    path : str or Path
    points : int, optional, keyword-only
        Rounded up to the next ``coarse * 2**n``; by default the smallest such N not below the
        outline's length in pixels (at most 2**15).
    coarse : int, keyword-only
        Coarse vertices D (ignored with anchors: D is their number).
    smooth : float, keyword-only
        Gaussian blur of the mask (pixels) before taking the contour.
    foreground : {'auto', 'white', 'black'}, keyword-only
    anchors : array_like of shape (K, 2), optional, keyword-only
        3 to 8 points on the outline, in contour order; they become the coarse vertices, the first
        is vertex 0, and every arc between two of them gets the same number of points.
    max_pixels : int, keyword-only
        The largest image accepted.

    Returns
    -------
    points : ndarray of shape (N, 2), float64

    Examples
    --------
    >>> from pipeline import signed_area
    >>> from pipeline.options import DEFAULT_PAIR
    >>> p = load_contour(DEFAULT_PAIR[0], points=768)
    >>> p.shape, bool(signed_area(p) > 0)
    ((768, 2), True)
    """
    shapes, notes = prepare_shapes([path], points=points, coarse=None if anchors is not None else coarse,
                                   anchors=None if anchors is None else [anchors], smooth=smooth, foreground=foreground,
                                   max_pixels=max_pixels)
    for n in notes:
        log.info(n)
    return shapes[0].points


def load_rings(path, *, min_area=None, foreground="auto", max_pixels=MAX_PIXELS):
    """Read a binary image and return every part and hole of it: the shape of ``--parts all``.

    Parameters
    ----------
    path : str or Path
    min_area : float, optional, keyword-only
        Parts and holes smaller than this (square pixels) are left out; by default 0.1% of the
        largest part (:data:`pipeline.rings.MIN_AREA_FRACTION`).
    foreground, max_pixels : keyword-only
        As for :func:`load_contour`.

    Returns
    -------
    pipeline.rings.Rings
        Dense rings (about a vertex a pixel); :class:`pipeline.PartsMorph` resamples them.

    Examples
    --------
    >>> from pathlib import Path
    >>> import pipeline
    >>> b = load_rings(Path(pipeline.__file__).parent.parent / "data" / "parts" / "glyphs" / "upper_B.png")
    >>> b.parent.tolist()
    [-1, 0, 0]
    """
    from .rings import trace_rings

    MorphOptions.check([path], least=1, foreground=foreground, max_pixels=max_pixels, parts="all", min_area=min_area)
    path = Path(path)
    if is_svg(path):
        from .svg import read_svg

        rings = read_svg(path, min_area=min_area)[0]
        if rings.note(path):
            log.info(rings.note(path))
        return rings
    mask = read_mask(path, foreground=foreground, max_pixels=max_pixels)
    if not mask.any():
        raise InputError(f"{path}: the image has no foreground pixels")
    rings = trace_rings(mask, min_area=min_area)
    if rings.note(path):
        log.info(rings.note(path))
    return rings
