"""From images to a morph video: the stages of the package, composed in order.

    read mask -> largest contour -> counterclockwise -> start vertex -> resample
              -> correspond -> morph -> render -> write

:func:`load_contour` runs the first five stages for one image; :func:`morph_images` runs them
all (``correspond`` matches each image's contour to the one before it). Contours are ``points : ndarray of shape (N, 2), float64`` in the pixel coordinates of
their image (x right, y down), closed, last vertex not repeated, counterclockwise in those
coordinates (clockwise on the screen).
"""

import logging
import queue
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from .contour import contour_length, largest_contour, snap_anchors
from .correspond import check_match, correspond
from .errors import InputError
from .io import open_writer, output_kind, palette, read_mask, write_curves, write_png
from .morph import MRMorph, check_method, morph
from .render import Canvas, contact_sheet, fit_canvas, panels, parse_color, parse_size, rasterize
from .resample import resample

__all__ = ["load_contour", "morph_images", "timeline", "choose_points", "DEFAULT_PAIR", "MAX_POINTS"]

log = logging.getLogger("pipeline")

DATA = Path(__file__).resolve().parent.parent / "data"
#: The pair morphed when no image is given: the paper's Figure 5.
DEFAULT_PAIR = (DATA / "maps" / "france.png", DATA / "maps" / "germany.png")
#: The default number of points is capped at the largest ``D * 2**n`` not above this.
DEFAULT_POINTS_CAP = 2**15
#: No contour is resampled to more points than this.
MAX_POINTS = 2**20
#: Frames computed together by the core; rendering and writing go one frame at a time.
CHUNK = 32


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
        n = coarse
        while n < length and n * 2 <= DEFAULT_POINTS_CAP:
            n *= 2
        return n, None
    if not isinstance(points, (int, np.integer)) or isinstance(points, bool):
        raise InputError(f"points must be a whole number, got {points!r}")
    if points < coarse:
        raise InputError(f"--points {points} is below the {coarse} coarse vertices")
    if points > MAX_POINTS:
        raise InputError(f"--points {points} is too large (at most {MAX_POINTS})")
    n = coarse
    while n < points:
        n *= 2
    if n > MAX_POINTS:
        raise InputError(f"--points {points} rounds up to {n}, more than {MAX_POINTS}")
    note = None if n == points else f"--points {points} rounded up to {n} = {coarse} * 2**{(n // coarse).bit_length() - 1}"
    return n, note


class Stopwatch:
    """Seconds spent per stage, summed: ``with watch("render"): ...``; ``watch.seconds`` is a dict."""

    def __init__(self):
        self.seconds = {}

    def __call__(self, stage):
        return _Lap(self, stage)

    def add(self, stage, seconds):
        self.seconds[stage] = self.seconds.get(stage, 0.0) + seconds


class _Lap:
    def __init__(self, watch, stage):
        self.watch, self.stage = watch, stage

    def __enter__(self):
        self.start = time.perf_counter()

    def __exit__(self, *exc):
        self.watch.add(self.stage, time.perf_counter() - self.start)
        return False


@dataclass
class Shape:
    """One input image and its contour."""

    path: Path
    image_shape: tuple
    contour: np.ndarray  # dense, from marching squares, starting at minimal x
    points: np.ndarray = None  # resampled
    anchors: np.ndarray = None  # vertex indices of the anchors in ``contour``


def _read_shape(path, *, smooth, foreground, coarse, watch):
    path = Path(path)
    with watch("read"):
        mask = read_mask(path, foreground=foreground)
    if not mask.any():
        raise InputError(f"{path}: the image has no foreground pixels")
    with watch("contour"):
        contour = largest_contour(mask, smooth=smooth)
    if len(contour) < max(coarse, 8):
        raise InputError(
            f"{path}: the foreground is too small: its outline has {len(contour)} points, at least {max(coarse, 8)} needed"
        )
    return Shape(path, mask.shape, contour)


def _check_anchors(anchors, count):
    if anchors is None:
        return None
    if len(anchors) != count:
        raise InputError(f"--anchors was given {len(anchors)} times for {count} images: give it once per image")
    parsed = [np.asarray(a, dtype=np.float64).reshape(-1, 2) for a in anchors]
    sizes = {len(a) for a in parsed}
    if len(sizes) > 1:
        raise InputError(f"every image needs the same number of anchors, got {sorted(len(a) for a in parsed)}")
    k = sizes.pop()
    if not 3 <= k <= 8:
        raise InputError(f"anchors must be 3 to 8 points per image, got {k}")
    return parsed


def parse_anchors(text):
    """``"x,y x,y x,y"`` as an array of shape (K, 2).

    Examples
    --------
    >>> parse_anchors("10,20 30.5,40 50,60").tolist()
    [[10.0, 20.0], [30.5, 40.0], [50.0, 60.0]]
    """
    try:
        return np.array([[float(v) for v in pair.split(",")] for pair in str(text).split()], dtype=np.float64).reshape(-1, 2)
    except ValueError:
        raise InputError(f"{text!r} are not anchors: write them as \"x,y x,y x,y\" in pixels") from None


def prepare_shapes(paths, *, points=None, coarse=3, anchors=None, smooth=0.0, foreground="auto", match="minx",
                   watch=None):
    """Read every image, resample every contour to the same N and match each to the one before it.

    The first six stages. ``match`` is the matching of :func:`pipeline.correspond`; with
    ``anchors`` the anchors fix the correspondence themselves, so only ``'minx'`` (the default,
    which anchors replace) goes with them.

    Returns
    -------
    shapes : list of Shape
    notes : list of str
    """
    paths = [Path(p) for p in paths]
    anchors = _check_anchors(anchors, len(paths))
    check_match(match)
    if anchors is not None and match != "minx":
        raise InputError(f"anchors and match {match!r} both fix the correspondence: give one or the other")
    if anchors is not None:
        coarse = len(anchors[0])
    if not isinstance(coarse, (int, np.integer)) or isinstance(coarse, bool) or coarse < 3:
        raise InputError(f"coarse must be a whole number of at least 3, got {coarse!r}")
    if not (isinstance(smooth, (int, float)) and 0 <= smooth <= 50):
        raise InputError(f"smooth must be a number of pixels from 0 to 50, got {smooth!r}")
    watch = watch or Stopwatch()
    shapes = [_read_shape(p, smooth=smooth, foreground=foreground, coarse=coarse, watch=watch) for p in paths]
    length = max(contour_length(s.contour) for s in shapes)
    n, note = choose_points(length, coarse, points)
    notes = [note] if note else []
    for i, s in enumerate(shapes):
        if anchors is not None:
            with watch("resample"):
                idx = snap_anchors(s.contour, anchors[i], name=str(s.path))
                ring = np.roll(s.contour, -int(idx[0]), axis=0)
                s.anchors = idx
                s.points = resample(ring, n, anchors=(idx - idx[0]) % len(ring))
        elif i == 0 or match == "minx":
            with watch("resample"):
                s.points = resample(s.contour, n)
        else:  # the dense contour, so that an elastic match samples the traced outline itself
            with watch("correspond"):
                s.points = correspond(shapes[i - 1].points, s.contour, match=match)
    return shapes, notes


def load_contour(path, *, points=None, coarse=3, anchors=None, smooth=0.0, foreground="auto"):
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
    anchors : array_like of shape (K, 2), optional, keyword-only
        3 to 8 points on the outline, in contour order; they become the coarse vertices, the first
        is vertex 0, and every arc between two of them gets the same number of points.
    smooth : float, keyword-only
        Gaussian blur of the mask (pixels) before taking the contour.
    foreground : {'auto', 'white', 'black'}, keyword-only

    Returns
    -------
    points : ndarray of shape (N, 2), float64

    Examples
    --------
    >>> from pipeline import signed_area
    >>> p = load_contour(DEFAULT_PAIR[0], points=768)
    >>> p.shape, bool(signed_area(p) > 0)
    ((768, 2), True)
    """
    shapes, notes = prepare_shapes(
        [path], points=points, coarse=coarse,
        anchors=None if anchors is None else [anchors], smooth=smooth, foreground=foreground,
    )
    for n in notes:
        log.info(n)
    return shapes[0].points


def _ease(t, ease):
    if ease == "linear":
        return t
    if ease == "smooth":
        return t * t * (3 - 2 * t)
    raise InputError(f"{ease!r} is not a valid ease, must be one of 'linear', 'smooth'")


def timeline(keys, frames, *, hold=0, pingpong=False, ease="linear"):
    """Which transition and which time each output frame shows.

    Parameters
    ----------
    keys : int
        Number of key shapes (2 or more).
    frames : int
        Frames per transition, the first key included, the next excluded.
    hold : int, keyword-only
        Extra copies of every key frame.
    pingpong : bool, keyword-only
        Go back to the first shape after the last (without repeating the ends).
    ease : {'linear', 'smooth'}, keyword-only
        ``'smooth'``: ``3t**2 - 2t**3`` within each transition.

    Returns
    -------
    transition : ndarray of shape (F,), int
    t : ndarray of shape (F,), float64

    Examples
    --------
    >>> seg, t = timeline(2, 4, hold=1)
    >>> seg.tolist(), t.tolist()
    ([0, 0, 0, 0, 0, 0, 0], [0.0, 0.0, 0.25, 0.5, 0.75, 1.0, 1.0])
    """
    for name, value, low in (("frames", frames, 1), ("hold", hold, 0)):
        if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < low:
            raise InputError(f"{name} must be a whole number of at least {low}, got {value!r}")
    if frames > 100_000 or hold > 100_000:
        raise InputError("frames and hold must be at most 100000")
    seg, ts = [], []
    for i in range(keys - 1):
        local = _ease(np.arange(frames) / frames, ease)
        seg += [i] * (hold + frames)
        ts += [0.0] * hold + local.tolist()
    seg += [keys - 2] * (1 + hold)
    ts += [1.0] * (1 + hold)
    seg, ts = np.array(seg), np.array(ts)
    if pingpong and len(seg) > 2:
        seg = np.concatenate([seg, seg[-2:0:-1]])
        ts = np.concatenate([ts, ts[-2:0:-1]])
    return seg, ts


@dataclass
class _Plan:
    """What to render: the morphs of every transition and how to draw them."""

    shapes: list
    method: str
    coarse: int
    levels: list
    morphers: list = field(default_factory=list)

    def frames(self, transition, t, level):
        src, tgt = self.shapes[transition].points, self.shapes[transition + 1].points
        if self.method == "mr":
            return self.morphers[transition].frames(t, level=level)
        return morph(src, tgt, t, method=self.method, level=level, coarse=self.coarse)


class _Failure:
    def __init__(self, exc):
        self.exc = exc


def _ahead(items, depth=4):
    """Iterate over ``items``, produced in a background thread at most ``depth`` items ahead.

    OpenCV and the encoders release the GIL, so rendering the next frames overlaps with writing
    this one; memory stays bounded by ``depth`` frames. An exception in the producer is raised
    here; stopping early (an exception in the consumer) stops the producer.
    """
    box = queue.Queue(maxsize=depth)
    stop = threading.Event()
    done = object()

    def put(item):
        while not stop.is_set():
            try:
                box.put(item, timeout=0.1)
                return True
            except queue.Full:
                pass
        return False

    def work():
        try:
            for item in items:
                if not put(item):
                    return
            put(done)
        except BaseException as exc:  # noqa: BLE001 - handed to the consumer
            put(_Failure(exc))

    worker = threading.Thread(target=work, name="pipeline-render", daemon=True)
    worker.start()
    try:
        while True:
            item = box.get()
            if item is done:
                return
            if isinstance(item, _Failure):
                raise item.exc
            yield item
    finally:
        stop.set()
        worker.join()


def _chunks(seg, ts):
    """Runs of at most CHUNK consecutive frames of one transition: (start, stop, transition)."""
    start = 0
    while start < len(seg):
        stop = start + 1
        while stop < len(seg) and stop - start < CHUNK and seg[stop] == seg[start]:
            stop += 1
        yield start, stop, int(seg[start])
        start = stop


def _check_output(out, inputs, extra):
    out = Path(out)
    for p in [out] + [Path(e) for e in extra if e is not None]:
        for src in inputs:
            if p.resolve() == Path(src).resolve():
                raise InputError(f"{p}: the output would overwrite an input image")
    output_kind(out)  # refuses an unknown ending
    for p in [out] + [Path(e) for e in extra if e is not None]:
        if not p.parent.is_dir():
            raise InputError(f"{p}: the output folder {p.parent} does not exist")
    return out


def morph_images(
    paths,
    out,
    *,
    method="mr",
    points=None,
    coarse=3,
    anchors=None,
    smooth=0.0,
    foreground="auto",
    match="minx",
    frames=60,
    fps=30,
    hold=0,
    pingpong=False,
    ease="linear",
    level=None,
    levels=None,
    outline=False,
    thickness=2,
    color="white",
    background="black",
    size=None,
    curves=None,
    sheet=None,
    sheet_frames=6,
    progress=False,
):
    """Morph two or more binary images and write the result: the whole pipeline.

    Parameters
    ----------
    paths : sequence of str or Path
        Two images, or more for a keyframe sequence.
    out : str or Path
        ``.gif``, ``.mp4``, or a folder for PNG frames.
    method : str, keyword-only
        One of :data:`pipeline.METHODS`.
    points, coarse, anchors, smooth, foreground
        As for :func:`load_contour`; ``anchors`` is one array per image.
    match : {'minx', 'shift', 'elastic'}, keyword-only
        How each image's contour is matched to the one before it (:func:`pipeline.correspond`):
        from the vertices of minimal x (the default), by the best cyclic shift under a
        similarity, or elastically. Not with ``anchors``, which fix the correspondence themselves.
    frames : int, keyword-only
        Frames per transition.
    fps : float, keyword-only
    hold : int, keyword-only
        Extra frames on every key shape.
    pingpong : bool, keyword-only
        There and back.
    ease : {'linear', 'smooth'}, keyword-only
    level : int, optional, keyword-only
        Render the morph at this level of detail (finest when None).
    levels : sequence of int, optional, keyword-only
        Render these levels side by side (the paper's Figure 5); overrides ``level``.
    outline : bool, keyword-only
        Draw outlines ``thickness`` pixels wide instead of filled shapes.
    color, background : str or tuple, keyword-only
        Colours (names, ``#rrggbb`` or ``r,g,b``).
    size : str or tuple, optional, keyword-only
        ``'WxH'``: scale the picture to fit. By default the inputs' size when they agree,
        otherwise the union of all frames' bounding boxes with a margin.
    curves : str or Path, optional, keyword-only
        Also write the curves to this ``.npz``: ``t``, ``points`` (T, M, 2) at the first rendered
        level, ``source``, ``target``, ``options`` (JSON). They are kept in memory until then.
    sheet : str or Path, optional, keyword-only
        Also write a contact sheet of ``sheet_frames`` evenly spaced frames (one row per level).
    progress : bool, keyword-only
        Show a progress bar on stderr.

    Returns
    -------
    dict
        What was written: ``output``, ``frames``, ``size`` (width, height), ``points``,
        ``method``, ``levels``, ``notes``, for ``mr`` the coarse-vertex ``shifts``, and ``seconds``
        spent per stage (read, contour, resample, correspond, morph, render, encode).
    """
    check_method(method)
    paths = [Path(p) for p in paths]
    if len(paths) < 2:
        raise InputError(f"a morph needs at least 2 images, got {len(paths)}")
    out = _check_output(out, paths, [curves, sheet])
    if curves is not None and Path(curves).suffix.lower() != ".npz":
        raise InputError(f"{curves}: the curves file must end in .npz")
    if sheet is not None and Path(sheet).suffix.lower() != ".png":
        raise InputError(f"{sheet}: the contact sheet must end in .png")
    fg, bg = parse_color(color), parse_color(background)
    seg, ts = timeline(len(paths), frames, hold=hold, pingpong=pingpong, ease=ease)
    if not (isinstance(sheet_frames, (int, np.integer)) and 1 <= sheet_frames <= 64):
        raise InputError(f"sheet frames must be 1 to 64, got {sheet_frames!r}")
    fixed = parse_size(size) if isinstance(size, str) else size

    watch = Stopwatch()
    shapes, notes = prepare_shapes(
        paths, points=points, coarse=coarse, anchors=anchors, smooth=smooth, foreground=foreground, match=match,
        watch=watch,
    )
    if shapes[0].anchors is not None:  # the anchors are the coarse vertices
        coarse = len(shapes[0].anchors)
    n_points = len(shapes[0].points)
    top = (n_points // coarse).bit_length() - 1
    wanted = [level] if levels is None else list(levels)
    wanted = [top if lv is None else lv for lv in wanted]
    for lv in wanted:
        if not isinstance(lv, (int, np.integer)) or not 0 <= lv <= top:
            raise InputError(f"level {lv!r} is out of range: {n_points} points give levels 0 to {top}")

    plan = _Plan(shapes, method, coarse, wanted)
    if method == "mr":
        with watch("morph"):
            plan.morphers = [MRMorph(a.points, b.points, coarse=coarse) for a, b in zip(shapes[:-1], shapes[1:])]
        for i, m in enumerate(plan.morphers):
            if m.shift:
                notes.append(f"transition {i + 1}: coarse vertices shifted by {m.shift} (see pipeline.MRMorph)")

    with watch("morph"):
        canvas = _canvas(plan, seg, ts, fixed)
    if fixed is not None:
        canvas = canvas.resized(fixed)
    style = {"outline": outline, "thickness": thickness}
    keep = [] if curves is not None else None
    picks = set(np.linspace(0, len(ts) - 1, min(sheet_frames, len(ts))).round().astype(int).tolist()) if sheet else set()
    sheet_cells = {}
    sheet_canvas = canvas.resized((max(8, int(canvas.width * min(1.0, 240 / canvas.height))), min(240, canvas.height)))

    def rendered():
        for start, stop, i in _chunks(seg, ts):
            with watch("morph"):
                per_level = [plan.frames(i, ts[start:stop], lv) for lv in wanted]
            if keep is not None:
                keep.append(per_level[0])
            for k in range(stop - start):
                with watch("render"):
                    image = panels([rasterize(f[k], canvas, **style) for f in per_level])
                    if start + k in picks:
                        sheet_cells[start + k] = [rasterize(f[k], sheet_canvas, **style) for f in per_level]
                yield image

    bar = tqdm(total=len(ts), desc="rendering", unit="frame", disable=not progress, leave=False)
    with open_writer(out, fps=fps, foreground=fg, background=bg) as writer:
        for image in _ahead(rendered()):  # rendering runs beside encoding, a few frames ahead
            with watch("encode"):
                writer.append(image)
            bar.update(1)
        closing = time.perf_counter()  # the writer's close (flushing the encoder) counts as encoding
    watch.add("encode", time.perf_counter() - closing)
    bar.close()
    if curves is not None:
        options = {
            "method": method, "points": n_points, "coarse": coarse, "level": wanted[0], "frames": frames, "fps": fps,
            "hold": hold, "pingpong": pingpong, "ease": ease, "smooth": smooth, "foreground": foreground, "match": match,
            "inputs": [str(p) for p in paths],
        }
        write_curves(curves, t=ts, points=np.concatenate(keep), source=shapes[0].points, target=shapes[-1].points, options=options)
    if sheet is not None:
        rows = [[sheet_cells[k][r] for k in sorted(sheet_cells)] for r in range(len(wanted))]
        write_png(sheet, palette(fg, bg)[contact_sheet(rows)])
    return {
        "output": str(out), "frames": len(ts), "size": (canvas.width * len(wanted), canvas.height),
        "points": n_points, "method": method, "levels": wanted, "notes": notes,
        "shifts": [m.shift for m in plan.morphers], "seconds": watch.seconds,
    }


def _canvas(plan, seg, ts, fixed):
    """The inputs' size when they all agree; else the union of every frame's bounding box."""
    shapes = {s.image_shape for s in plan.shapes}
    if len(shapes) == 1:
        h, w = shapes.pop()
        return Canvas(w, h)
    lo, hi = np.full(2, np.inf), np.full(2, -np.inf)
    for start, stop, i in _chunks(seg, ts):
        f = plan.frames(i, ts[start:stop], None)
        lo, hi = np.minimum(lo, f.min(axis=(0, 1))), np.maximum(hi, f.max(axis=(0, 1)))
    return fit_canvas(lo, hi)

