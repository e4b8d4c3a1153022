"""SVG out: an animated SVG (``-o morph.svg``) and a folder of one SVG per frame (``--format svg``).

Both write one ``<path>`` per part, its holes as subpaths running the other way round, filled by the
nonzero rule (as the PNG frames are drawn; on a valid frame even-odd draws the same), in the
shapes' colour on the picture's background (the root element's CSS background, so that an SVG
frame read back gives only its shapes). Coordinates as :mod:`pipeline.writers.vector` says: the
curves' own in the picture, in a group moved by half a pixel.

The animated SVG animates each path's ``d`` by SMIL: ``<animate attributeName="d" calcMode="discrete">``,
one value per frame (runs of equal frames, as ``--hold`` makes, merged into one), the same commands in
every value (``M``, ``L``, ``Z`` for every ring), looping forever like the GIF. Frame k is shown from
t = k / fps (a thousandth of a frame earlier, so that a clock paused at k / fps is inside it) until
frame k + 1: paused at that time, the SVG is PNG frame k. SMIL runs where scripts do not, in an
``<img>`` too.
"""

import numpy as np

from .vector import HALF_PIXEL, VectorWriter

__all__ = ["SvgAnimationWriter", "SvgFramesWriter", "path_data"]

#: A frame starts this part of a frame before k / fps.
LEAD = 1e-3


def _numbers(xy):
    return " ".join(f"{v:.2f}".rstrip("0").rstrip(".") for v in np.asarray(xy).ravel().tolist())


def path_data(rings):
    """SVG path data of closed rings (list of (n, 2)): ``M x y L x y ... Z`` for each.

    Examples
    --------
    >>> path_data([np.array([[0.5, 1.0], [3.25, 1.0], [3.25, 4.0]])])
    'M0.5 1L3.25 1 3.25 4Z'
    """
    out = []
    for r in rings:
        out.append(f"M{_numbers(r[:1])}L{_numbers(r[1:])}Z")
    return "".join(out)


def _header(size, background):
    h, w = size
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" '
            f'style="background-color:{background}">\n<g transform="translate({HALF_PIXEL:g} {HALF_PIXEL:g})">\n')


_FOOTER = "</g>\n</svg>\n"


class SvgAnimationWriter(VectorWriter):
    """One animated SVG file of every frame (see the module's description)."""

    def __init__(self, path, colours, *, fps, name=None):
        super().__init__(path, colours, fps=fps, name=name)
        self._values = []  # per kept frame: (first frame index, [d of each part])

    def _frame(self, xy):
        rings = self.rings(xy)
        d = [path_data([rings[r] for r in part]) for part in self.parts]
        if not self._values or self._values[-1][1] != d:
            self._values.append((self.count, d))

    def _write(self):
        total = max(self.count, 1)
        keys = ";".join("0" if k == 0 else f"{(k - LEAD) / total:.9f}".rstrip("0") for k, _ in self._values)
        dur = f"{total / self.fps:.6f}".rstrip("0").rstrip(".")
        with open(self.path, "w", encoding="ascii") as f:
            f.write(_header(self.size, self.background))
            for j in range(len(self.parts)):
                first = self._values[0][1][j] if self._values else ""
                f.write(f'<path fill="{self.foreground}" fill-rule="nonzero" d="{first}">')
                if len(self._values) > 1:
                    values = ";".join(d[j] for _, d in self._values)
                    f.write(f'<animate attributeName="d" dur="{dur}s" repeatCount="indefinite" calcMode="discrete" '
                            f'keyTimes="{keys}" values="{values}"/>')
                f.write("</path>\n")
            f.write(_FOOTER)


class SvgFramesWriter(VectorWriter):
    """A folder of static SVG frames, ``frame_00000.svg`` and on (the SVG sequence of animators)."""

    def _frame(self, xy):
        rings = self.rings(xy)
        body = "".join(f'<path fill="{self.foreground}" fill-rule="nonzero" d="{path_data([rings[r] for r in part])}"/>\n'
                       for part in self.parts)
        (self.path / f"frame_{self.count:05d}.svg").write_text(_header(self.size, self.background) + body + _FOOTER,
                                                               encoding="ascii")

    def _write(self):
        pass
