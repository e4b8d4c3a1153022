"""What the vector writers share: frames as curves in, one file (or a folder) of outlines out.

A vector writer takes the frames' *curves*, not their pixels: ``points (M, 2)`` in the inputs' pixel
coordinates (as ``--curves`` has them), with the rings' offsets and parents of
:mod:`pipeline.rings` (one ring: offsets ``[0, M]``, parent ``[-1]``). The canvas's affine map
(:attr:`pipeline.render.Canvas.affine`, the curves' ``to_pixels``) takes them into the picture,
where the centre of pixel (r, c) is (c, r), and these are the coordinates written, to
:data:`DECIMALS` decimals (0.005 px at most). SVG and Lottie put pixel (r, c) between c and c + 1:
each file moves its outlines by half a pixel (:data:`HALF_PIXEL`, a translation of the group or
layer), so that they cover the very pixels that the PNG frame fills.

The writers keep each frame's outlines as text until :meth:`VectorWriter.close` writes the file to
the temporary path of its :class:`pipeline.atomic.Staged` output (committed by the caller, as for
every writer).
"""

from pathlib import Path

import numpy as np

from ..atomic import describe
from ..errors import InputError
from ..validity import part_rings

__all__ = ["VectorWriter", "DECIMALS", "HALF_PIXEL", "hex_colour"]

#: Decimals of the coordinates written.
DECIMALS = 2
#: What a vector file adds to the picture's coordinates (pixel centres at integers) to reach its own.
HALF_PIXEL = 0.5


def hex_colour(rgb):
    """'#rrggbb' of an (r, g, b) triple of 0..255."""
    return "#" + "".join(f"{int(v):02x}" for v in rgb)


class VectorWriter:
    """Base of the vector writers (animated SVG, SVG frames, Lottie): curves in, outlines out.

    ``colours`` is the run's :func:`pipeline.writers.palette` (its first entry the background,
    its last the shapes' colour); ``fps`` the frames' rate. :meth:`begin` gives the canvas and
    the rings' layout, :meth:`append` one frame's points, :meth:`close` writes the file.
    """

    #: The drawing thread's niceness while this writer runs (see :class:`pipeline.writers.FrameWriter`):
    #: there is no encoder to give the cores to.
    drawing_nice = 0
    #: Vector writers take curves (see :func:`pipeline.stream.draw`).
    vector = True

    def __init__(self, path, colours, *, fps, name=None):
        self.path = Path(path)
        self.name = Path(name) if name is not None else self.path
        colours = np.asarray(colours, dtype=np.uint8)
        self.background, self.foreground = hex_colour(colours[0]), hex_colour(colours[-1])
        self.fps = float(fps)
        self.count = 0
        self.size = self.affine = self.offsets = self.parts = None

    def begin(self, canvas, offsets=None, parent=None):
        """Frames of ``canvas`` (its size and affine map) with rings at ``offsets`` (R + 1,) and ``parent`` (R,);
        one ring when None."""
        self.size = (int(canvas.height), int(canvas.width))
        self.affine = np.asarray(canvas.affine, dtype=np.float64)
        if offsets is not None:
            self.offsets = np.asarray(offsets, dtype=np.int64)
            self.parts = part_rings(parent)

    def append(self, points):
        """One frame: ``points`` (M, 2) in the inputs' pixel coordinates."""
        points = np.asarray(points, dtype=np.float64)
        if self.offsets is None:
            self.offsets, self.parts = np.array([0, len(points)]), [[0]]
        xy = points @ self.affine[:, :2].T + self.affine[:, 2]  # the picture's coordinates (--curves' to_pixels)
        try:
            self._frame(np.round(xy, DECIMALS))
        except OSError as exc:
            raise InputError(f"{self.name}: cannot write it ({describe(exc)})") from None
        self.count += 1

    def rings(self, xy):
        """The frame's rings (list of (n, 2)) from its points in file coordinates."""
        return [xy[a:b] for a, b in zip(self.offsets[:-1], self.offsets[1:])]

    def _frame(self, xy):
        raise NotImplementedError

    def close(self):
        """Write the file (raises InputError when that fails)."""
        try:
            self._write()
        except OSError as exc:
            raise InputError(f"{self.name}: cannot write it ({describe(exc)})") from None

    def _write(self):
        raise NotImplementedError

    def abort(self):
        """Stop: nothing is written (the staged output is discarded by the caller)."""
