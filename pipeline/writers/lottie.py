"""Lottie out (``-o morph.json``): the morph as a Lottie animation, written here (the Python ``lottie``
package is AGPL).

One shape layer holds one group per part: a path (``sh``) per ring of the part, its holes running
the other way round, and the part's fill (``fl``, nonzero). Every path is keyframed, one keyframe
per frame (runs of equal frames merged), each with the same number of vertices (``c: true``, zero
tangents: straight edges, as the PNG frames draw them) and held until the next (``h: 1``), so that
frame k of the Lottie is PNG frame k. ``fr`` is the run's frames per second, ``op`` its frame count.
A second layer beneath, a rectangle of the whole picture, is the background. Coordinates as
:mod:`pipeline.writers.vector` says: the vertices are the curves' own in the picture (``to_pixels``),
and the shape layer's position moves them by half a pixel.
"""

import json

from .vector import HALF_PIXEL, VectorWriter

__all__ = ["LottieWriter"]


def _colour(hex_rgb):
    return [round(int(hex_rgb[i : i + 2], 16) / 255, 4) for i in (1, 3, 5)] + [1]


def _static(value):
    return {"a": 0, "k": value}


def _transform():
    return {"ty": "tr", "a": _static([0, 0]), "p": _static([0, 0]), "s": _static([100, 100]), "r": _static(0),
            "o": _static(100)}


def _layer(index, name, shapes, total, shift=0.0):
    return {"ddd": 0, "ind": index, "ty": 4, "nm": name, "sr": 1, "ip": 0, "op": total, "st": 0,
            "ks": {"a": _static([0, 0, 0]), "p": _static([shift, shift, 0]), "s": _static([100, 100, 100]),
                   "r": _static(0), "o": _static(100)},
            "shapes": shapes}


class LottieWriter(VectorWriter):
    """One Lottie JSON file of every frame (see the module's description)."""

    def __init__(self, path, colours, *, fps, name=None):
        super().__init__(path, colours, fps=fps, name=name)
        self._keys = []  # per kept frame: (first frame index, [vertex lists of each ring])

    def _frame(self, xy):
        rings = [r.tolist() for r in self.rings(xy)]
        if not self._keys or self._keys[-1][1] != rings:
            self._keys.append((self.count, rings))

    def _path(self, r):
        zeros = [[0, 0]] * (self.offsets[r + 1] - self.offsets[r])
        frames = [{"t": k, "s": [{"c": True, "v": rings[r], "i": zeros, "o": zeros}], "h": 1} for k, rings in self._keys]
        ks = {"a": 1, "k": frames} if len(frames) > 1 else _static(frames[0]["s"][0])
        return {"ty": "sh", "nm": f"ring {r}", "ks": ks}

    def _write(self):
        h, w = self.size
        total = max(self.count, 1)
        groups = [{"ty": "gr", "nm": f"part {j}", "it": [self._path(r) for r in part]
                   + [{"ty": "fl", "c": _static(_colour(self.foreground)), "o": _static(100), "r": 1}, _transform()]}
                  for j, part in enumerate(self.parts)] if self._keys else []
        box = [{"ty": "rc", "p": _static([w / 2, h / 2]), "s": _static([w, h]), "r": _static(0)},
               {"ty": "fl", "c": _static(_colour(self.background)), "o": _static(100), "r": 1}, _transform()]
        doc = {"v": "5.7.0", "fr": self.fps, "ip": 0, "op": total, "w": w, "h": h, "nm": "mrmorph", "ddd": 0, "assets": [],
               "layers": [_layer(1, "shapes", groups, total, HALF_PIXEL),
                          _layer(2, "background", [{"ty": "gr", "nm": "background", "it": box}], total)]}
        with open(self.path, "w", encoding="ascii") as f:
            json.dump(doc, f, separators=(",", ":"))


