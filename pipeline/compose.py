"""From images to a morph video: the stages of the package, composed in order.

    read mask -> largest contour -> counterclockwise -> start vertex -> resample
              -> correspond -> morph -> render -> write

:func:`morph_images` is the whole command as a function, five steps that each do one thing:

1. :meth:`~pipeline.options.MorphOptions.check`: every option checked once, outputs included;
2. :func:`~pipeline.shapes.prepare_shapes`: read, trace, resample and match each image's contour
   to the one before (two images at a time); the picture's size is now known, and the encoder
   starts (:class:`~pipeline.sinks.Sinks`);
3. :func:`~pipeline.plan.plan_morph`: the morph of every transition, the timeline and the levels
   to draw (the robust morph's last check runs beside the first frames);
4. :func:`~pipeline.stream.stream`: every frame computed once (:class:`~pipeline.stream.FrameStore`)
   and drawn into the sinks as it comes;
5. the sinks: the video, the contact sheet and the curves, written inside one
   :class:`~pipeline.atomic.Transaction`, so that they appear together or not at all.

Contours are ``points : ndarray of shape (N, 2), float64`` in the pixel coordinates of their
image (x right, y down), closed, last vertex not repeated, counterclockwise in those coordinates
(clockwise on the screen).
"""

from pathlib import Path

import numpy as np

from .atomic import Transaction
from .choices import METHODS
from .errors import InputError
from .options import MorphOptions, check_picture, output_kind
from .plan import morph_notes, plan_morph
from .render import choose_canvas
from .shapes import prepare_shapes
from .sinks import Sinks, plan_points
from .stopwatch import Stopwatch
from .stream import FrameStore, stream

__all__ = ["morph_images", "SETTLE_BESIDE"]

#: The robust morph's check at full resolution runs beside the drawing of the first frames
#: instead of before them (:class:`pipeline.stream.Settler`). The frames written are those of the
#: settled morph either way.
SETTLE_BESIDE = True


def morph_images(paths, out, **options):
    """Morph two or more binary images and write the result: the whole pipeline.

    Parameters
    ----------
    paths : sequence of str or Path
        Two images or SVG files (:func:`pipeline.read_svg`), or more for a keyframe sequence.
    out : str or Path
        ``.gif``, ``.mp4``, ``.svg`` (animated, :mod:`pipeline.writers.svg`), ``.json`` (Lottie,
        :mod:`pipeline.writers.lottie`), or a folder of frames, ``frame_format`` ``'png'`` or ``'svg'``.
    method : str, keyword-only
        One of :data:`pipeline.METHODS` (default ``'mr'``).
    points, coarse, smooth, foreground, max_pixels
        As for :func:`load_contour` (``coarse`` defaults to 3, or the number of anchors).
    anchors : sequence of array_like (K, 2) or str, keyword-only
        One set per image; they fix the correspondence (not with ``match``).
    parts, min_area : {'largest', 'all'} and float, optional, keyword-only
        The largest part's outline, or every ring (:class:`pipeline.PartsMorph`, the default for two
        SVGs or texts), leaving out parts and holes below ``min_area`` square pixels.
    text, font : bool and str or Path, optional, keyword-only
        The inputs are texts in ``font`` (:func:`pipeline.text.text_rings`); a font implies text.
    match : {'minx', 'shift', 'elastic'}, keyword-only
        How each contour is matched to the one before it (:func:`pipeline.correspond`): from the
        vertices of minimal x (the default), by the best cyclic shift under a similarity, or elastically.
    frames, fps, hold, pingpong, ease : keyword-only
        Timing: frames per transition (default 60), frames per second (30), extra frames on every
        key shape (0), there and back (False), ``'linear'`` or ``'smooth'`` easing.
    level, levels : int, or sequence of int, optional, keyword-only
        Draw the morph at this level of detail (finest when None), or these levels side by side
        (the paper's Figure 5); one or the other.
    outline, texture : bool, keyword-only
        Draw outlines ``thickness`` pixels wide instead of filled shapes (open chains stay open), or
        fill the shapes with the pictures' own colours, warped into them (:mod:`pipeline.texture`).
    color, background : str or tuple, keyword-only
        Colours (names, ``#rrggbb``, ``r,g,b`` or a tuple).
    size : str or tuple, optional, keyword-only
        ``'WxH'``: the picture's size; by default the inputs' (at most :data:`pipeline.options.MAX_SIDE`
        on a side), the view zooming out only where a frame would leave it, so no frame is clipped.
    curves, sheet : str or Path, optional, keyword-only
        Also write the curves to this ``.npz`` (:func:`pipeline.sinks.write_curves`), a contact sheet of
        ``sheet_frames`` (default 6) evenly spaced frames to this PNG, one row per level.
    crf, preset : float and str, optional, keyword-only
        x264's constant rate factor (0 lossless to 51) and preset for an MP4 (default
        :data:`pipeline.options.MP4_CRF`, :data:`~pipeline.options.MP4_PRESET`).
    progress : bool, keyword-only
        A progress bar on stderr.

    Returns
    -------
    dict
        What was written: ``output``, ``frames``, ``size`` (width, height), ``points``, ``method``,
        ``levels``, ``notes``, for ``mr`` and ``mr-plain`` the coarse-vertex ``shifts`` and the ``paths``
        taken (per transition: ``'mr'``, or ``'flow'`` where the MR morph would cross itself), the
        ``canvas`` (:class:`~pipeline.render.Canvas`; ``canvas.to_pixels`` maps the curves to the
        picture), and ``seconds`` spent per stage (read, contour, resample, correspond, morph, render, encode).
    """
    if out is None:
        raise InputError("out must be where the morph goes: a .gif, .mp4, .svg, .json or a folder of frames, got None")
    checked = MorphOptions.check(paths, out, **options)
    return _run(list(paths) if checked.text else [Path(p) for p in paths], out, checked)  # a text stays as typed


def _textures(sinks, shapes, o, watch):
    """Read each key shape's picture for ``--texture`` (its alpha the very mask its contour was traced in):
    the notes for the user."""
    from concurrent.futures import ThreadPoolExecutor

    from .images import read_picture
    from .texture import preload

    def read(shape):  # the shapes warned already where a mask was thresholded
        return read_picture(shape.path, foreground=o.foreground, max_pixels=o.max_pixels, warn=False)

    preload()
    with watch("read"):
        with ThreadPoolExecutor(2, thread_name_prefix="pipeline-read") as pool:  # decoders let go of the GIL
            pictures = list(pool.map(read, shapes))
        sinks.set_pictures(pictures)
    if not sinks.textured:
        return [f"--texture: {sinks.video.target} is a vector output, whose frames stay silhouettes"]
    return []


def _run(paths, out, o):
    """The stages in order, for checked options ``o``: the result of :func:`morph_images`."""
    watch = Stopwatch()
    with Transaction() as outputs:  # every output appears when all are written, or none does
        sinks = Sinks(outputs, Path(out), o)
        try:
            shapes, notes = prepare_shapes(paths, points=o.points, coarse=o.coarse, anchors=o.anchors, smooth=o.smooth,
                                           foreground=o.foreground, match=o.match, max_pixels=o.max_pixels,
                                           parts=o.parts, min_area=o.min_area, text=o.text, font=o.font, watch=watch)
            images = [s.image_shape for s in shapes]
            if o.texture:
                notes += _textures(sinks, shapes, o, watch)
            canvas, _ = choose_canvas(images, np.full(2, np.inf), np.full(2, -np.inf), size=o.size)  # the inputs' view
            panels = len(o.levels) if o.levels is not None else 1
            check_picture(canvas.width * panels, canvas.height, kind=output_kind(out), why="the inputs' size")
            sinks.begin(canvas)  # the picture's size is the inputs': the encoder can start before the morph
            plan = plan_morph(shapes, o, watch=watch, settle=not SETTLE_BESIDE)
            known = plan.known_bounds()
            if known is not None:  # every frame is known: the view that shows them all, before any is drawn
                canvas, _ = choose_canvas(images, *known, size=o.size)
            with FrameStore(plan, watch=watch) as store:
                plan, canvas, note = stream(store, sinks, canvas, watch=watch)
            notes += ([note] if note else []) + morph_notes(plan)  # the morphs are final now
        except BaseException:
            sinks.abort()
            raise
    multires = METHODS[o.method].multires
    return {
        "output": str(out), "frames": len(plan.t), "size": (canvas.width * len(plan.drawn), canvas.height),
        "points": plan_points(plan), "method": o.method, "levels": list(plan.drawn), "notes": notes,
        "shifts": [m.shift for m in plan.morphers] if multires else [],
        "paths": [m.path for m in plan.morphers] if multires else [], "canvas": canvas, "seconds": watch.seconds,
    }
