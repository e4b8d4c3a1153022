"""Where a run's frames go: the video, the contact sheet and the curves, all in one transaction.

Every output is staged in one :class:`~pipeline.atomic.Transaction` by :class:`Sinks`, filled as the
frames stream (:mod:`pipeline.stream`), and appears when all of them are written, or none does.
Frames arrive as coverage images (:mod:`pipeline.render`) and as contours ``(T, M, 2)`` in the pixel
coordinates of the inputs (the curves).
"""

import json

import numpy as np

from .render import contact_sheet, rasterize
from .writers import VECTOR_KINDS, frame_writer, palette, picture_palette, stage_video
from .writers.npz import Streamed, write_npz
from .writers.png import write_png_to

__all__ = ["Sinks", "SheetSink", "write_curves"]


class Sinks:
    """The video (its encoder started as soon as the picture's size is known), the contact sheet and the curves.

    All are staged in the transaction ``outputs``; :meth:`write` fills them.
    """

    def __init__(self, outputs, out, options):
        self.options = options
        self.colours = palette(options.color, options.background)
        self.kind, self.video = stage_video(outputs, out, options.frame_format)
        self.pictures = None  # with --texture: each key shape's picture (set_pictures)
        self.sheet = None if options.sheet is None else outputs.stage(options.sheet)
        self.curves = None if options.curves is None else outputs.stage(options.curves)
        self.writer = self._writer()

    def _writer(self):
        o = self.options
        mp4 = {k: v for k, v in (("crf", o.crf), ("preset", o.preset)) if v is not None}
        colours = self.colours
        if self.textured and self.kind == "gif":
            colours = picture_palette(self.pictures, o.background)
        return frame_writer(self.kind, self.video, colours, fps=o.fps, textured=self.textured, **mp4)

    @property
    def textured(self):
        """Whether the frames are textured (pictures given, and an output of pixels)."""
        return self.pictures is not None and self.kind not in VECTOR_KINDS

    def set_pictures(self, pictures):
        """Texture the frames with these pictures, one a key shape (before :meth:`begin`)."""
        self.pictures = list(pictures)
        if self.textured:
            self.writer.abort()
            self.writer = self._writer()

    def begin(self, canvas):
        """Start the encoder for frames of this canvas (its levels side by side)."""
        o = self.options
        if getattr(self.writer, "vector", False):
            return  # a vector writer begins in write(), given the canvas and the plan's rings at once
        self.writer.begin((canvas.height, canvas.width * (len(o.levels) if o.levels is not None else 1)))

    def restart(self, canvas):
        """Begin the video again (for frames drawn again: the morphs changed, or the view was too small)."""
        self.writer.abort()
        if self.video.folder:
            for frame in self.video.path.iterdir():
                frame.unlink()
        self.writer = self._writer()
        self.begin(canvas)

    def write(self, store, canvas, *, settler, inside, watch):
        """Draw every frame of the store into the video (the sheet's frames on the way), then the sheet and the curves.

        ``settler``: the :class:`~pipeline.stream.Settler` of the plan's morphs; ``inside``: the box
        (lower, upper) the frames must stay in (see :func:`pipeline.stream.draw`).
        """
        from .stream import ahead, draw

        o, plan = self.options, store.plan
        style = {"outline": o.outline, "thickness": o.thickness, "closed": plan.closed}
        sheet = None if self.sheet is None else SheetSink(self.sheet, canvas, o.sheet_frames, self.colours, plan=plan)
        vector = getattr(self.writer, "vector", False)
        if vector:  # curves, not pixels: the frames' points at the drawn level, with the rings' layout
            rings = plan.level_rings()[0]
            self.writer.begin(canvas, rings, None if rings is None else plan.layout.parent)
        images = ahead(draw(store, canvas, style=style, sheet=sheet, watch=watch, settler=settler, inside=inside,
                            raster=not vector, pictures=self.pictures if self.textured else None,
                            background=None if self.kind == "folder" else o.background),
                       nice=self.writer.drawing_nice)
        with _progress(len(plan.t), o.progress) as bar:
            for image in images:
                with watch("encode"):
                    self.writer.append(image)
                bar.update(1)
        with watch("encode"):  # the writer's close (flushing the encoder) counts as encoding
            self.writer.close()
        if sheet is not None:
            sheet.write()
        if self.curves is not None:
            write_curves(self.curves, store, o.as_record([s.path for s in plan.shapes], plan_points(plan)), canvas)

    def abort(self):
        self.writer.abort()


class _NoBar:
    def update(self, count):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def _progress(total, shown):
    """A progress bar on stderr (tqdm, loaded only when shown)."""
    if not shown:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, desc="rendering", unit="frame", leave=False)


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
        self.texture = None  # a pipeline.texture.Texture: the cells textured too

    def add(self, index, per_level, style):
        if index in self.picks:
            cells = [rasterize(f, self.canvas, rings=r, **style) for f, r in zip(per_level, self.plan.level_rings())]
            if self.texture is not None:
                cells = [self.texture.draw(index, k, f, cov, self.canvas, background=tuple(self.colours[0].tolist()))
                         for k, (f, cov) in enumerate(zip(per_level, cells))]
            self.cells[index] = cells

    def caption(self, index, level):
        """The label of frame ``index`` at ``level``: 'mr level 8 t=0.25', '2: ...' for the second transition."""
        p = self.plan
        prefix = f"{int(p.transition[index]) + 1}: " if len(p.shapes) > 2 else ""
        return f"{prefix}{p.options.method} level {level} t={p.t[index]:.2f}"

    def write(self):
        picked = sorted(self.cells)
        rows = [[self.cells[k][r] for k in picked] for r in range(len(self.plan.drawn))]
        labels = [[self.caption(k, lv) for k in picked] for lv in self.plan.drawn]
        if self.texture is not None:
            write_png_to(self.staged, contact_sheet(rows, labels=labels, colours=self.colours))
        else:
            write_png_to(self.staged, self.colours[contact_sheet(rows, labels=labels)])


def plan_points(plan):
    """The points of a frame at the finest level (every ring's, for several rings)."""
    return len(plan.shapes[0].points) if plan.layout is None else int(plan.layout.layout()[-1])


def write_curves(staged, store, record, canvas):
    """The ``--curves`` file, written array by array from the frame store (memory stays flat).

    Arrays: ``t`` and ``transition`` (T,), ``keys`` (K, N, 2), ``source`` and ``target`` (N, 2),
    ``levels`` (L,), ``points`` (T, M, 2) at the first drawn level and ``points_level_L`` for
    every drawn level L, ``rings`` (R + 1,): the offsets of each ring in ``points`` (ring i is
    ``points[:, rings[i]:rings[i + 1]]``; ``[0, M]`` for one ring) and ``rings_level_L`` for
    every drawn level, ``ring_parent`` (R,): -1 for a part, else the part a hole belongs to,
    ``to_pixels`` (2, 3): the affine map from these coordinates to the picture's pixels
    (:attr:`pipeline.render.Canvas.affine`), and ``options`` (JSON, every option of the run,
    ``record``). With several rings, ``keys`` are the first and last frames at the first drawn level,
    as ``points`` (a ring not there is a point).
    """
    plan = store.plan
    if plan.layout is None:
        keys = np.stack([s.points for s in plan.shapes])
        parent = np.array([-1])
    else:
        keys = plan.level_views(plan.layout.frames(np.array([0.0, 1.0]), level=max(plan.drawn)))[0]
        parent = plan.layout.parent
    first = plan.level_views(next(iter(store))[1])
    rings = [np.array([0, first[k].shape[1]]) if r is None else r for k, r in enumerate(plan.level_rings())]
    arrays = {"t": plan.t, "transition": plan.transition, "keys": keys, "source": keys[0], "target": keys[-1],
              "levels": np.array(plan.drawn), "rings": rings[0], "ring_parent": parent, "to_pixels": canvas.affine,
              "options": np.array(json.dumps(record, sort_keys=True))}
    arrays.update({f"rings_level_{lv}": r for lv, r in zip(plan.drawn, rings)})
    for name, k in [("points", 0)] + [(f"points_level_{lv}", k) for k, lv in enumerate(plan.drawn)]:
        shape = (len(plan.t),) + first[k].shape[1:]
        arrays[name] = Streamed(shape, _level_chunks(store, k))
    write_npz(staged, arrays)


def _level_chunks(store, k):
    """The frames of the store at its plan's k-th drawn level, chunk by chunk."""
    for _, frames in store:
        yield store.plan.level_views(frames)[k]
