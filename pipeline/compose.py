"""From images to a morph video: the stages of the package, composed in order.

    read mask -> largest contour -> counterclockwise -> start vertex -> resample
              -> correspond -> morph -> render -> write

:func:`load_contour` runs the first five stages for one image. :func:`morph_images` runs them
all, as five steps that each do one thing:

1. :meth:`~pipeline.options.MorphOptions.check`: every option checked once, outputs included;
2. :func:`prepare_shapes`: read, trace, resample and match each image's contour to the one before
   (two images at a time); the picture's size is now known, and the encoder starts;
3. :func:`plan_morph`: the morph of every transition, the timeline and the levels to draw (the
   robust morph's last check runs beside the first frames: :class:`Settler`);
4. :class:`FrameStore`: every frame computed once, kept on disk (memory stays flat in the number of
   frames) with the bounds of them all, from which :func:`choose_canvas` frames the picture;
5. the sinks: the video, the contact sheet and the curves, written inside one
   :class:`~pipeline.atomic.Transaction`, so that they appear together or not at all.

Contours are ``points : ndarray of shape (N, 2), float64`` in the pixel coordinates of their
image (x right, y down), closed, last vertex not repeated, counterclockwise in those coordinates
(clockwise on the screen).
"""

import logging
import queue
import tempfile
import threading
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .atomic import Transaction
from .contour import contour_length, snap_anchors, trace
from .correspond import correspond
from .errors import InputError
from .geometry import bounds
from .io import MAX_PIXELS, frame_writer, palette, read_mask, stage_video, write_png_to
from .morph import MRMorph, morph
from .options import MorphOptions, timeline
from .render import Canvas, contact_sheet, label, panels, rasterize
from .resample import resample

__all__ = ["load_contour", "morph_images", "prepare_shapes", "choose_points", "choose_canvas", "DEFAULT_PAIR",
           "MAX_POINTS", "MAX_SIDE"]

log = logging.getLogger("pipeline")

DATA = Path(__file__).resolve().parent / "data"
#: The pair morphed when no image is given (the paper's Figure 5), shipped with the package.
DEFAULT_PAIR = (DATA / "france.png", DATA / "germany.png")
#: The default number of points is capped at the largest ``D * 2**n`` not above this.
DEFAULT_POINTS_CAP = 2**15
#: No contour is resampled to more points than this.
MAX_POINTS = 2**20
#: Frames computed together by the core; rendering and writing go one frame at a time.
CHUNK = 32
#: The first chunk is shorter, so that the encoder gets its first frame sooner.
FIRST_CHUNK = 4
#: The robust morph's check at full resolution runs beside the drawing of the first frames
#: instead of before them (:class:`Settler`): France to Germany at 8192 points starts drawing
#: 0.05 s sooner. The frames written are those of the settled morph either way.
SETTLE_BESIDE = True
#: Without ``size``, a picture larger than this on a side is scaled down to fit (and says so).
MAX_SIDE = 2048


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
        self._lock = threading.Lock()

    def __call__(self, stage):
        return _Lap(self, stage)

    def add(self, stage, seconds):
        with self._lock:  # stages run in threads too (the images are read two at a time)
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
    points: np.ndarray = None  # resampled (and matched to the shape before)
    anchors: np.ndarray = None  # vertex indices of the anchors in ``contour``


def _read_shape(path, *, smooth, foreground, coarse, max_pixels, watch):
    """One image read and traced: (Shape, the note of what its contour ignores or None)."""
    path = Path(path)
    with watch("read"):
        mask = read_mask(path, foreground=foreground, max_pixels=max_pixels)
    if not mask.any():
        raise InputError(f"{path}: the image has no foreground pixels")
    with watch("contour"):
        outline = trace(mask, smooth=smooth)
    if len(outline.points) < max(coarse, 8):
        raise InputError(
            f"{path}: the foreground is too small: its outline has {len(outline.points)} points, at least {max(coarse, 8)} needed"
        )
    return Shape(path, mask.shape, outline.points), outline.ignored(path)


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
                   max_pixels=MAX_PIXELS, watch=None):
    """Read every image, resample every contour to the same N and match each to the one before it.

    The first six stages. ``coarse`` is 3 by default, or the number of anchors (one set per
    image). ``match`` is the matching of :func:`pipeline.correspond`; with ``anchors`` the anchors
    fix the correspondence themselves, so only ``'minx'`` (the default, which anchors replace)
    goes with them.

    Returns
    -------
    shapes : list of Shape
    notes : list of str
        What the user should know: rounded points, ignored holes and components.
    """
    options = MorphOptions.check(paths, least=1, points=points, coarse=coarse, anchors=anchors, smooth=smooth,
                                 foreground=foreground, match=match, max_pixels=max_pixels)
    coarse, anchors = options.coarse, options.anchors
    watch = watch or Stopwatch()
    read = _read_shapes(paths, smooth=options.smooth, foreground=foreground, coarse=coarse,
                        max_pixels=options.max_pixels, watch=watch)
    shapes, notes = [s for s, _ in read], [note for _, note in read if note]
    n, note = choose_points(max(contour_length(s.contour) for s in shapes), coarse, points)
    notes[:0] = [note] if note else []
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


# ---- 3. the plan ---------------------------------------------------------------------------------


@dataclass
class Plan:
    """What to compute and draw: one morph per transition, the frames' times, the levels."""

    shapes: list
    options: MorphOptions
    transition: np.ndarray  # (F,) which transition each output frame shows
    t: np.ndarray  # (F,) at which time
    levels: list  # levels to draw side by side
    morphers: list  # MRMorph per transition (methods "mr" and "mr-plain"), else empty

    @property
    def top(self):
        """The finest level the contours have."""
        return (len(self.shapes[0].points) // self.options.coarse).bit_length() - 1

    @property
    def closed(self):
        """Whether the frames are closed polygons ('intrinsic' gives open chains)."""
        return self.options.method != "intrinsic"

    def frames(self, transition, t):
        """Frames of one transition at times ``t``, at the finest level drawn: (len(t), M, 2)."""
        level = max(self.levels)
        if self.morphers:
            return self.morphers[transition].frames(t, level=level)
        a, b = self.shapes[transition].points, self.shapes[transition + 1].points
        return morph(a, b, t, method=self.options.method, level=level, coarse=self.options.coarse)

    def level_views(self, frames):
        """The frames at every drawn level: every level is the finest drawn one subsampled from vertex 0."""
        top = max(self.levels)
        return [frames[:, :: 2 ** (top - lv)] for lv in self.levels]

    def chunks(self):
        """Runs of at most CHUNK consecutive output frames of one transition (FIRST_CHUNK for the very
        first run): (start, stop, transition)."""
        seg, start = self.transition, 0
        while start < len(seg):
            stop, most = start + 1, FIRST_CHUNK if start == 0 else CHUNK
            while stop < len(seg) and stop - start < most and seg[stop] == seg[start]:
                stop += 1
            yield start, stop, int(seg[start])
            start = stop


def plan_morph(shapes, options, watch, *, settle=True):
    """The :class:`Plan` of a run: levels checked against N, timeline, one morph per transition.

    ``settle=False``: the robust morphs are left to be checked whole by :class:`Settler` while the
    first frames are drawn (see :meth:`pipeline.MRMorph.settle`). What the user should know of the
    final morphs is :func:`morph_notes`."""
    n_points = len(shapes[0].points)
    top = (n_points // options.coarse).bit_length() - 1
    levels = list(options.levels) if options.levels is not None else [top if options.level is None else options.level]
    for lv in levels:
        if lv > top:
            raise InputError(f"level {lv} is out of range: {n_points} points give levels 0 to {top}")
    seg, ts = timeline(len(shapes), options.frames, hold=options.hold, pingpong=options.pingpong, ease=options.ease)
    morphers = []
    if options.method in ("mr", "mr-plain"):
        robust = options.method == "mr"
        with watch("morph"):
            morphers = [MRMorph(a.points, b.points, coarse=options.coarse, robust=robust, settle=settle or not robust)
                        for a, b in zip(shapes[:-1], shapes[1:])]
    return Plan(shapes, options, seg, ts, levels, morphers)


def morph_notes(plan):
    """What the user should know of the plan's (final) morphs: flow paths, shifted coarse vertices, re-timing."""
    notes = []
    for i, m in enumerate(plan.morphers):
        if m.path == "flow":
            notes.append(f"transition {i + 1}: the MR morph would cross itself, so both shapes flow towards convex "
                         f"first (to convexity defects {m.flow_defect[0]:g} and {m.flow_defect[1]:g}; see pipeline.flow)")
        elif m.shift:
            notes.append(f"transition {i + 1}: coarse vertices shifted by {m.shift} (see pipeline.MRMorph)")
        if m.paced:
            notes.append(f"transition {i + 1}: re-timed to an even pace (see pipeline.MRMorph)")
    return notes


class MorphChanged(Exception):
    """A morph settled into another than the one drawn so far: compute and draw again."""


class Settler:
    """Settles a plan's unsettled morphs (:meth:`pipeline.MRMorph.settle`) in a thread of its own.

    The morphs drawn meanwhile are never changed; :meth:`changed` says whether any settled into
    another one (rare: 5 of 100 random MPEG-7 pairs, re-timed or checked unclean), and
    :meth:`adopt` puts the settled ones into the plan, once nothing is being drawn from it.
    """

    def __init__(self, plan):
        self.plan = plan
        self._todo = [i for i, m in enumerate(plan.morphers) if not m.settled]
        self._settled, self._error = {}, None
        self._done, self._started = threading.Event(), False
        if not self._todo:
            self._done.set()

    def start(self):
        """Begin settling (the drawing calls it once its first frames are out: until then they go first)."""
        if not self._started and self._todo:
            self._started = True
            threading.Thread(target=self._run, name="pipeline-settle", daemon=True).start()

    def _run(self):
        try:
            for i in self._todo:
                self._settled[i] = self.plan.morphers[i].settle()
        except BaseException as exc:  # noqa: BLE001 - raised where the result is asked for
            self._error = exc
        finally:
            self._done.set()

    def changed(self, *, wait=False):
        """Whether a settled morph differs from the one in the plan (False while still settling, unless ``wait``)."""
        if wait:
            self.start()
            self._done.wait()
        if not self._done.is_set():
            return False
        if self._error is not None:
            raise self._error
        return any(m is not self.plan.morphers[i] for i, m in self._settled.items())

    def adopt(self):
        """Wait for the morphs to settle and put them into the plan; returns whether any changed."""
        changed = self.changed(wait=True)
        for i, m in self._settled.items():
            self.plan.morphers[i] = m
        return changed


# ---- 4. frames, computed once, and the canvas -----------------------------------------------------


class FrameStore:
    """Every frame of a plan computed once, chunk by chunk, and kept in an unnamed temporary file.

    Iterating computes the chunks not yet computed (so the first pass streams: frames are drawn
    while the next ones are computed) and reads back those already kept. Memory holds one chunk
    at a time whatever the number of frames; :attr:`lower` and :attr:`upper` bound every vertex of
    the frames computed so far (of all of them after :meth:`complete`).
    """

    def __init__(self, plan, watch):
        self.plan, self.watch = plan, watch
        self._file = tempfile.TemporaryFile()  # noqa: SIM115 - closed in close(); gone even after a crash
        self._chunks = []
        self._todo = list(plan.chunks())
        self.lower, self.upper = np.full(2, np.inf), np.full(2, -np.inf)

    def _compute(self):
        start, stop, i = self._todo.pop(0)
        with self.watch("morph"):
            f = np.ascontiguousarray(self.plan.frames(i, self.plan.t[start:stop]), dtype=np.float64)
        lower, upper = bounds(f)
        self.lower, self.upper = np.minimum(self.lower, lower), np.maximum(self.upper, upper)
        self._file.seek(0, 2)
        self._chunks.append((start, self._file.tell(), f.shape))
        self._file.write(memoryview(f).cast("B"))
        return start, f

    def reset(self):
        """Forget every frame (the plan's morphs changed): the next pass computes them all again."""
        self._file.seek(0)
        self._file.truncate()
        self._chunks, self._todo = [], list(self.plan.chunks())
        self.lower, self.upper = np.full(2, np.inf), np.full(2, -np.inf)

    def complete(self):
        """Compute the frames not computed yet."""
        while self._todo:
            self._compute()

    def __iter__(self):
        """(start, frames (c, M, 2)) for every chunk, in order."""
        for k in range(len(self._chunks) + len(self._todo)):
            if k == len(self._chunks):
                yield self._compute()
            else:
                start, offset, shape = self._chunks[k]
                self._file.seek(offset)
                yield start, np.frombuffer(self._file.read(8 * int(np.prod(shape))), dtype=np.float64).reshape(shape)

    def close(self):
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class LeavesPicture(Exception):
    """A frame leaves the picture chosen before all frames were known: choose again, draw again."""


def choose_canvas(image_shapes, lower, upper, *, size=None, max_side=MAX_SIDE):
    """The picture: its size from the inputs only, its view zoomed out only where a frame would leave it.

    The size is that of the inputs (the largest width and height when they differ), or ``size``;
    without ``size`` a side beyond ``max_side`` pixels is scaled down to fit. The view shows the
    inputs' own pixels (fitted to the size, centred); when the frames' bounds ``lower``-``upper``
    leave that view, it covers both, with a margin, so that no frame is ever clipped. The same
    inputs thus give the same picture size whatever the method or the number of frames.

    Returns
    -------
    canvas : Canvas
    note : str or None
        Says so when the view was zoomed out or the picture scaled down.

    Examples
    --------
    >>> choose_canvas([(100, 200)], np.array([10.0, 5.0]), np.array([150.0, 90.0]))
    (Canvas(width=200, height=100, scale=1.0, origin=(0.0, 0.0)), None)
    """
    h = max(s[0] for s in image_shapes)
    w = max(s[1] for s in image_shapes)
    lo, hi = np.array([-0.5, -0.5]), np.array([w - 0.5, h - 0.5])
    notes = []
    if size is None and max(w, h) > max_side:
        k = max_side / max(w, h)
        notes.append(f"the {w}x{h} picture is scaled down to fit {max_side} pixels (choose another with --size)")
        w, h = max(8, round(w * k)), max(8, round(h * k))
    w, h = size or (w, h)
    canvas = Canvas.fitting(lo, hi, w, h)
    shown = canvas.view()
    if np.any(lower < shown[0]) or np.any(upper > shown[1]):
        span = np.maximum(upper, hi) - np.minimum(lower, lo)
        pad = 0.02 * span.max() + 1.0
        canvas = Canvas.fitting(np.minimum(lower, lo) - pad, np.maximum(upper, hi) + pad, w, h)
        notes.append("some frames leave the images' frame: the view is zoomed out to show them whole")
    return canvas, ("; ".join(notes) or None)


# ---- 5. drawing and the sinks ---------------------------------------------------------------------


class _Failure:
    def __init__(self, exc):
        self.exc = exc


#: The drawing thread's niceness above the rest of the process (Linux only). The encoder is the
#: pipeline's longest stage, and any moment it waits for a core is lost for good, while the
#: drawing is up to a few frames ahead and can fill the moments the encoder leaves; so where both
#: want the two cores, the encoder goes first (France to Germany, 120 frames to MP4: 1.41-1.44 s
#: instead of 1.49-1.51 s). Only this thread is lowered, and it ends with the run.
DRAWING_NICE = 10


def _lower_priority(nice):
    """Raise the calling thread's niceness by ``nice`` (Linux: a thread is a task of its own there;
    elsewhere the call would name a process, so nothing is done)."""
    import os
    import sys

    if nice and sys.platform.startswith("linux"):
        try:
            tid = threading.get_native_id()
            os.setpriority(os.PRIO_PROCESS, tid, min(19, os.getpriority(os.PRIO_PROCESS, tid) + nice))
        except OSError:
            pass


def _ahead(items, depth=4, *, nice=0):
    """Iterate over ``items``, produced in a background thread at most ``depth`` items ahead.

    OpenCV and the encoders release the GIL, so rendering the next frames overlaps with writing
    this one; memory stays bounded by ``depth`` frames. An exception in the producer is raised
    here; stopping early (an exception in the consumer) stops the producer. ``nice``: the
    producer thread's niceness above the caller's (see :data:`DRAWING_NICE`).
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
        _lower_priority(nice)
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


class SheetSink:
    """The contact sheet: ``count`` evenly spaced frames, one row per level, at most 240 pixels high.

    Each cell is labelled with the method, its level and its time t (and the transition, for
    sequences of more than two keys).
    """

    def __init__(self, staged, canvas, count, colours, *, plan):
        self.staged, self.colours, self.plan = staged, colours, plan
        total = len(plan.t)
        self.canvas = canvas.resized((max(8, int(canvas.width * min(1.0, 240 / canvas.height))), min(240, canvas.height)))
        self.picks = set(np.linspace(0, total - 1, min(count, total)).round().astype(int).tolist())
        self.cells = {}

    def add(self, index, per_level, style):
        if index in self.picks:
            self.cells[index] = [rasterize(f, self.canvas, **style) for f in per_level]

    def caption(self, index, level):
        """The label of frame ``index`` at ``level``: 'mr level 8 t=0.25', '2: ...' for the second transition."""
        p = self.plan
        prefix = f"{int(p.transition[index]) + 1}: " if len(p.shapes) > 2 else ""
        return f"{prefix}{p.options.method} level {level} t={p.t[index]:.2f}"

    def write(self):
        picked = sorted(self.cells)
        rows = [[self.cells[k][r] for k in picked] for r in range(len(self.plan.levels))]
        labels = [[self.caption(k, lv) for k in picked] for lv in self.plan.levels]
        write_png_to(self.staged, self.colours[contact_sheet(rows, labels=labels)])


def write_curves_streamed(staged, store, plan, record):
    """The ``--curves`` file, written array by array from the frame store (memory stays flat).

    Arrays: ``t`` and ``transition`` (T,), ``keys`` (K, N, 2), ``source`` and ``target`` (N, 2),
    ``levels`` (L,), ``points`` (T, M, 2) at the first drawn level and ``points_level_L`` for
    every drawn level L, and ``options`` (JSON, every option of the run).
    """
    import json

    keys = np.stack([s.points for s in plan.shapes])
    small = {"t": plan.t, "transition": plan.transition, "keys": keys, "source": keys[0], "target": keys[-1],
             "levels": np.array(plan.levels), "options": np.array(json.dumps(record, sort_keys=True))}
    names = [("points", 0)] + [(f"points_level_{lv}", k) for k, lv in enumerate(plan.levels)]
    try:
        with zipfile.ZipFile(staged.path, "w", compression=zipfile.ZIP_DEFLATED, allowZip64=True) as zf:
            for name, value in small.items():
                with zf.open(f"{name}.npy", "w") as fp:
                    np.lib.format.write_array(fp, np.asarray(value))
            for name, k in names:
                first = next(iter(store))[1]
                view = plan.level_views(first)[k]
                shape = (len(plan.t),) + view.shape[1:]
                with zf.open(f"{name}.npy", "w", force_zip64=True) as fp:
                    np.lib.format.write_array_header_2_0(fp, {"descr": "<f8", "fortran_order": False, "shape": shape})
                    for _, frames in store:
                        fp.write(np.ascontiguousarray(plan.level_views(frames)[k]).tobytes())
    except OSError as exc:
        from .atomic import describe

        raise InputError(f"{staged.target}: cannot write it ({describe(exc)})") from None


def _level_names(levels, canvas):
    """'level L' for each panel of ``--levels``, sized to the canvas's bottom margin (fit_canvas leaves 5%)."""
    height = max(10, min(40, int(0.04 * canvas.height)))
    return [label(f"level {lv}", min(canvas.width, 6 * height), height=height) for lv in levels]


def _draw(store, plan, canvas, style, sheet, watch, settler, inside=None):
    """Every output frame as one coverage image (its levels side by side); fills the sheet on the way.

    A morph that ``settler`` settled into another raises MorphChanged (the last frame is not
    handed over before the morphs have settled). With ``inside`` = (lower, upper), a chunk of
    frames that leaves that box raises LeavesPicture.
    """
    names = _level_names(plan.levels, canvas) if len(plan.levels) > 1 else None
    for start, frames in store:
        if settler.changed():
            raise MorphChanged()
        if inside is not None:
            lower, upper = bounds(frames)
            if np.any(lower < inside[0]) or np.any(upper > inside[1]):
                raise LeavesPicture()
        views = plan.level_views(frames)
        for k in range(len(frames)):
            with watch("render"):
                per_level = [v[k] for v in views]
                drawn = [rasterize(f, canvas, **style) for f in per_level]
                if names is not None:
                    for panel, name in zip(drawn, names):
                        corner = panel[-name.shape[0]:, : name.shape[1]]
                        np.maximum(corner, name, out=corner)
                image = panels(drawn)
                if sheet is not None:
                    sheet.add(start + k, per_level, style)
            if start + k == len(plan.t) - 1 and settler.changed(wait=True):
                raise MorphChanged()
            yield image
        settler.start()  # once the first frames are out


def morph_images(paths, out, **options):
    """Morph two or more binary images and write the result: the whole pipeline.

    Parameters
    ----------
    paths : sequence of str or Path
        Two images, or more for a keyframe sequence.
    out : str or Path
        ``.gif``, ``.mp4``, or a folder for PNG frames.
    method : str, keyword-only
        One of :data:`pipeline.METHODS` (default ``'mr'``).
    points, coarse, smooth, foreground, max_pixels
        As for :func:`load_contour` (``coarse`` defaults to 3, or the number of anchors).
    anchors : sequence of array_like (K, 2) or str, keyword-only
        One set per image; they fix the correspondence (not with ``match``).
    match : {'minx', 'shift', 'elastic'}, keyword-only
        How each image's contour is matched to the one before it (:func:`pipeline.correspond`):
        from the vertices of minimal x (the default), by the best cyclic shift under a
        similarity, or elastically.
    frames : int, keyword-only
        Frames per transition (default 60).
    fps : float, keyword-only
    hold : int, keyword-only
        Extra frames on every key shape.
    pingpong : bool, keyword-only
        There and back.
    ease : {'linear', 'smooth'}, keyword-only
    level : int, optional, keyword-only
        Draw the morph at this level of detail (finest when None).
    levels : sequence of int, optional, keyword-only
        Draw these levels side by side (the paper's Figure 5); not with ``level``.
    outline : bool, keyword-only
        Draw outlines ``thickness`` pixels wide instead of filled shapes (open chains stay open).
    color, background : str or tuple, keyword-only
        Colours (names, ``#rrggbb``, ``r,g,b`` or a tuple).
    size : str or tuple, optional, keyword-only
        ``'WxH'``: the picture's size. By default the inputs' size (the largest width and height
        when they differ), at most :data:`MAX_SIDE` on a side; the view zooms out only when a
        frame would leave the inputs' frame, so no frame is clipped.
    curves : str or Path, optional, keyword-only
        Also write the curves to this ``.npz`` (see :func:`write_curves_streamed`).
    sheet : str or Path, optional, keyword-only
        Also write a contact sheet of ``sheet_frames`` (default 6) evenly spaced frames, one row per level.
    crf, preset : float and str, optional, keyword-only
        x264's constant rate factor (0 lossless to 51) and preset for an MP4 (default
        :data:`pipeline.io.MP4_CRF` and :data:`pipeline.io.MP4_PRESET`).
    progress : bool, keyword-only
        Show a progress bar on stderr.

    Returns
    -------
    dict
        What was written: ``output``, ``frames``, ``size`` (width, height), ``points``,
        ``method``, ``levels``, ``notes``, for ``mr`` and ``mr-plain`` the coarse-vertex ``shifts``
        and the ``paths`` taken (per transition: ``'mr'``, or ``'flow'`` where the MR morph would
        cross itself; see :class:`~pipeline.MRMorph`), the ``canvas``
        (a :class:`~pipeline.render.Canvas`: ``canvas.to_pixels`` maps the curves to the picture's
        pixels), and ``seconds`` spent per stage (read, contour, resample, correspond, morph, render,
        encode).
    """
    paths = [Path(p) for p in paths]
    o = MorphOptions.check(paths, out, **options)
    watch = Stopwatch()
    with Transaction() as outputs:  # every output appears when all are written, or none does
        sinks = Sinks(outputs, Path(out), o)
        try:
            shapes, notes = prepare_shapes(paths, points=o.points, coarse=o.coarse, anchors=o.anchors, smooth=o.smooth,
                                           foreground=o.foreground, match=o.match, max_pixels=o.max_pixels, watch=watch)
            canvas = _first_canvas(shapes, o)
            sinks.begin(canvas, o)  # the picture's size is the inputs': the encoder can start before the morph
            plan = plan_morph(shapes, o, watch, settle=not SETTLE_BESIDE)
            with FrameStore(plan, watch) as store:
                canvas = _stream(store, plan, sinks, shapes, canvas, watch, notes)
            notes += morph_notes(plan)  # the morphs are final now
        except BaseException:
            sinks.abort()
            raise
    return {
        "output": str(out), "frames": len(plan.t), "size": (canvas.width * len(plan.levels), canvas.height),
        "points": len(shapes[0].points), "method": o.method, "levels": plan.levels, "notes": notes,
        "shifts": [m.shift for m in plan.morphers], "paths": [m.path for m in plan.morphers], "canvas": canvas,
        "seconds": watch.seconds,
    }


def _first_canvas(shapes, options):
    """The canvas of the inputs' own view (:func:`choose_canvas` before any frame is known)."""
    return choose_canvas([s.image_shape for s in shapes], np.full(2, np.inf), np.full(2, -np.inf), size=options.size)[0]


def _stream(store, plan, sinks, shapes, canvas, watch, notes):
    """Draw the frames as they are computed, in the inputs' own view ``canvas``, while the morphs
    settle beside (:class:`Settler`). Two things, both rare, make it draw again from the start: a
    morph that settles into another (its frames are computed again), and a frame that leaves the
    view (chosen before all frames are known: the rest are computed, the view chosen again, and
    the frames kept are drawn again). Returns the canvas drawn on."""
    images, size = [s.image_shape for s in shapes], plan.options.size
    settler, inside = Settler(plan), canvas.view()
    while True:
        try:
            sinks.write(store, plan, canvas, watch, settler, inside=inside)
            break
        except MorphChanged:
            settler.adopt()
            store.reset()
            sinks.restart(canvas, plan.options)
        except LeavesPicture:
            if settler.adopt():
                store.reset()
            store.complete()
            canvas, _ = choose_canvas(images, store.lower, store.upper, size=size)
            sinks.restart(canvas, plan.options)
            inside = None
    note = choose_canvas(images, store.lower, store.upper, size=size)[1]
    notes += [note] if note else []
    return canvas


class Sinks:
    """Where the frames go: the video (its encoder started at once), the contact sheet and the curves.

    All are staged in one :class:`~pipeline.atomic.Transaction`; :meth:`write` fills them.
    """

    def __init__(self, outputs, out, options):
        self.options = options
        self.colours = palette(options.color, options.background)
        self.kind, self.video = stage_video(outputs, out)
        self.sheet = None if options.sheet is None else outputs.stage(options.sheet)
        self.curves = None if options.curves is None else outputs.stage(options.curves)
        self.writer = self._writer()

    def _writer(self):
        o = self.options
        mp4 = {k: v for k, v in (("crf", o.crf), ("preset", o.preset)) if v is not None}
        return frame_writer(self.kind, self.video, self.colours, fps=o.fps, **mp4)

    def begin(self, canvas, options):
        """Start the encoder for frames of this canvas (its levels side by side)."""
        count = len(options.levels) if options.levels is not None else 1
        self.writer.begin((canvas.height, canvas.width * count))

    def restart(self, canvas, options):
        """Begin the video again (the frames drawn so far were in a view that is too small)."""
        self.writer.abort()
        if self.video.folder:
            for frame in self.video.path.iterdir():
                frame.unlink()
        self.writer = self._writer()
        self.begin(canvas, options)

    def write(self, store, plan, canvas, watch, settler, *, inside=None):
        """Draw every frame into the video (the sheet's frames on the way), then the sheet and the curves.

        ``settler``: the :class:`Settler` of the plan's morphs (a changed morph: :class:`MorphChanged`);
        ``inside``: the box (lower, upper) the frames must stay in, else :class:`LeavesPicture`.
        """
        from tqdm import tqdm

        o = self.options
        style = {"outline": o.outline, "thickness": o.thickness, "closed": plan.closed}
        sheet = None if self.sheet is None else SheetSink(self.sheet, canvas, o.sheet_frames, self.colours, plan=plan)
        with tqdm(total=len(plan.t), desc="rendering", unit="frame", disable=not o.progress, leave=False) as bar:
            for image in _ahead(_draw(store, plan, canvas, style, sheet, watch, settler, inside), nice=DRAWING_NICE):
                with watch("encode"):
                    self.writer.append(image)
                bar.update(1)
        with watch("encode"):  # the writer's close (flushing the encoder) counts as encoding
            self.writer.close()
        if sheet is not None:
            sheet.write()
        if self.curves is not None:
            record = o.as_record([s.path for s in plan.shapes], len(plan.shapes[0].points))
            write_curves_streamed(self.curves, store, plan, record)

    def abort(self):
        self.writer.abort()
