"""The frame stream: every frame computed once, drawn as it comes, while the robust morphs settle beside.

Frames are ``(T, M, 2)`` in the pixel coordinates of the inputs; drawn frames are coverage images
(:mod:`pipeline.render`). :func:`stream` draws the frames of a :class:`~pipeline.plan.Plan` into the
sinks (:mod:`pipeline.sinks`) in the inputs' own view, while:

* :class:`FrameStore` computes each chunk of frames once and keeps it on disk, with the bounds of
  every vertex so far (memory stays flat in the number of frames);
* :class:`Settler` settles the plan's robust morphs in a thread of its own once the first frames
  are out (:meth:`pipeline.MRMorph.settle`);
* the drawing runs in a thread of its own a few frames ahead of the encoder (:func:`ahead`).

Two things, both rare, make it draw again from the start: a morph that settles into another (its
frames are computed again), and a frame that leaves the view (chosen before all frames are known:
the rest are computed, the view chosen again, and the frames kept are drawn again).
"""

import collections
import queue
import sys
import tempfile
import threading

import numpy as np

from .geometry import bounds
from .render import choose_canvas, level_labels, panels, rasterize

__all__ = ["FrameStore", "Settler", "stream", "ahead", "DRAWING"]

#: Textured frames drawn at once, by as many threads (the warp's numpy steps hold one core while OpenCV's
#: take both; see README, Textured morphs).
DRAWING = 2


class MorphChanged(Exception):
    """A morph settled into another than the one drawn so far: compute and draw again."""


class LeavesPicture(Exception):
    """A frame leaves the picture chosen before all frames were known: choose again, draw again."""


class Settler:
    """Settles a plan's unsettled morphs (:meth:`pipeline.MRMorph.settle`) in a thread of its own.

    The morphs drawn meanwhile are never changed; :meth:`changed` says whether any settled into
    another one (rare: 5 of 100 random MPEG-7 pairs, re-timed or checked unclean), and
    :meth:`final` gives the plan with the settled morphs, once nothing is being drawn from it.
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
        """Whether a settled morph gives other frames than the one in the plan (False while still settling, unless ``wait``)."""
        if wait:
            self.start()
            self._done.wait()
        if not self._done.is_set():
            return False
        if self._error is not None:
            raise self._error
        return any(not self.plan.morphers[i].same_frames(m) for i, m in self._settled.items())

    def final(self):
        """Wait for the morphs to settle: the plan with the settled morphs."""
        self.changed(wait=True)
        return self.plan.with_morphers(self._settled.get(i, m) for i, m in enumerate(self.plan.morphers))


class FrameStore:
    """Every frame of a plan computed once, chunk by chunk, and kept in an unnamed temporary file.

    Iterating computes the chunks not yet computed (so the first pass streams: frames are drawn
    while the next ones are computed) and reads back those already kept. Memory holds one chunk
    at a time whatever the number of frames; :attr:`lower` and :attr:`upper` bound every vertex of
    the frames computed so far (of all of them after :meth:`complete`).
    """

    def __init__(self, plan, *, watch):
        self.watch = watch
        self._file = tempfile.TemporaryFile()  # noqa: SIM115 - closed in close(); gone even after a crash
        self._begin(plan)

    def _begin(self, plan):
        self.plan = plan
        self._chunks, self._todo = [], list(plan.chunks())
        self.lower, self.upper = np.full(2, np.inf), np.full(2, -np.inf)

    def reset(self, plan):
        """Forget every frame and compute those of ``plan`` (the same timeline, other morphs) from now on."""
        self._file.seek(0)
        self._file.truncate()
        self._begin(plan)

    def use(self, plan):
        """Compute the frames still to come from ``plan``, whose morphs give the very frames of the one before."""
        self.plan = plan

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


def _lower_priority(nice):
    """Raise the calling thread's niceness by ``nice`` (Linux: a thread is a task of its own there;
    elsewhere the call would name a process, so nothing is done)."""
    import os

    if nice and sys.platform.startswith("linux"):
        try:
            tid = threading.get_native_id()
            os.setpriority(os.PRIO_PROCESS, tid, min(19, os.getpriority(os.PRIO_PROCESS, tid) + nice))
        except OSError:
            pass


class _Failure:
    def __init__(self, exc):
        self.exc = exc


def ahead(items, depth=4, *, nice=0):
    """Iterate over ``items``, produced in a background thread at most ``depth`` items ahead.

    OpenCV and the encoders release the GIL, so drawing the next frames overlaps with writing
    this one; memory stays bounded by ``depth`` frames. An exception in the producer is raised
    here; stopping early (an exception in the consumer) stops the producer. ``nice``: the
    producer thread's niceness above the caller's (see :attr:`pipeline.writers.FrameWriter.drawing_nice`).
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


def _picture(per_level, canvas, rings, names, style, texture=None, index=None, background=None):
    """One frame's coverage image: its levels drawn side by side, each labelled when there are several;
    with a :class:`~pipeline.texture.Texture`, frame ``index``'s RGBA picture instead (RGB over ``background``
    when given; labels in white)."""
    drawn = [rasterize(f, canvas, rings=r, **style) for f, r in zip(per_level, rings)]
    if texture is not None:
        drawn = [texture.draw(index, k, f, cov, canvas, background=background)
                 for k, (f, cov) in enumerate(zip(per_level, drawn))]
    if names is not None:
        for panel, name in zip(drawn, names):
            corner = panel[-name.shape[0]:, : name.shape[1]]
            if corner.ndim == 3:
                np.maximum(corner, name[..., None], out=corner)
            else:
                np.maximum(corner, name, out=corner)
    return panels(drawn)


def draw(store, canvas, *, style, sheet, watch, settler, inside=None, raster=True, pictures=None, background=None):
    """Every output frame of the store's plan as one coverage image (its levels side by side); fills
    the contact sheet on the way. With ``raster`` False, each frame's points at the first drawn level
    instead (for the vector writers), the sheet filled all the same. With ``pictures`` (one RGBA
    picture a key shape, ``--texture``), RGBA frames of the pictures warped into the shapes
    (:mod:`pipeline.texture`), or RGB frames over ``background``.

    A morph that ``settler`` settled into another raises MorphChanged (the last frame is not handed
    over before the morphs have settled). With ``inside`` = (lower, upper), a chunk of frames that
    leaves that box raises LeavesPicture.
    """
    plan = store.plan
    names = level_labels(plan.drawn, canvas) if len(plan.drawn) > 1 else None
    rings = plan.level_rings()
    texture = None
    if pictures is not None:
        from .texture import Texture

        texture = Texture(plan, pictures)
        if sheet is not None:
            sheet.texture = texture
    pool = None
    if texture is not None and raster:  # textured frames drawn DRAWING at once, handed over in order
        from concurrent.futures import ThreadPoolExecutor

        pool = ThreadPoolExecutor(DRAWING, thread_name_prefix="pipeline-texture")
    pending, last = collections.deque(), len(plan.t) - 1
    try:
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
                    if pool is not None:
                        texture.prepare(start + k, len(rings))  # its maps made here, in order: the drawers only read
                        pending.append(pool.submit(_picture, per_level, canvas, rings, names, style, texture, start + k,
                                                   background))
                    else:
                        pending.append(_picture(per_level, canvas, rings, names, style, texture, start + k, background)
                                       if raster else per_level[0])
                    if sheet is not None:
                        sheet.add(start + k, per_level, style)
                while pending and (pool is None or len(pending) >= DRAWING or start + k == last):
                    with watch("render"):
                        image = pending.popleft() if pool is None else pending.popleft().result()
                    if start + k == last and not pending and settler.changed(wait=True):
                        raise MorphChanged()
                    yield image
            settler.start()  # once the first frames are out
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


def stream(store, sinks, canvas, *, watch):
    """Draw the store's frames into ``sinks`` in the inputs' own view ``canvas``, while the morphs
    settle beside, drawing again where a morph settled into another or a frame left the view.

    Returns
    -------
    plan : Plan
        The plan drawn (its morphs settled).
    canvas : Canvas
        The canvas drawn on.
    note : str or None
        Says so when the view was zoomed out or the picture scaled down.
    """
    plan = store.plan
    images, size = [s.image_shape for s in plan.shapes], plan.options.size
    settler, inside = Settler(plan), canvas.view()
    while True:
        try:
            sinks.write(store, canvas, settler=settler, inside=inside, watch=watch)
            break
        except MorphChanged:
            store.reset(settler.final())
            settler = Settler(store.plan)
            sinks.restart(canvas)
        except LeavesPicture:
            final = settler.final()
            (store.reset if settler.changed() else store.use)(final)
            settler = Settler(final)
            store.complete()
            canvas, _ = choose_canvas(images, store.lower, store.upper, size=size)
            sinks.restart(canvas)
            inside = None
    return store.plan, canvas, choose_canvas(images, store.lower, store.upper, size=size)[1]
