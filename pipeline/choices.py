"""Every named choice of the package: morph methods, matchings, easings, foregrounds, x264 presets.

Nothing here imports numpy: the command checks its options against these names before it loads
anything heavy, and every module that dispatches on a name takes its facts from here, so that a
method's facts are written once (:data:`METHODS`: whether it is the multiresolution morph, whether
it is checked for crossings, whether its frames are closed polygons).

Examples
--------
>>> METHODS["intrinsic"].closed, METHODS["mr-plain"].multires
(False, True)
>>> check_choice("ease", "bouncy")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
pipeline.errors.InputError: 'bouncy' is not a valid ease, must be one of 'linear', 'smooth'
"""

from dataclasses import dataclass

from .errors import InputError

__all__ = ["Method", "METHODS", "MATCHES", "PARTS", "EASES", "FOREGROUNDS", "MP4_PRESETS", "SCATTER_FIGURES", "check_choice"]


@dataclass(frozen=True)
class Method:
    """What the package needs to know of a morph method, by its name."""

    name: str
    summary: str
    #: The multiresolution morph: its frames exist at every level, it chooses its coarse vertices
    #: (``shift``) and says which path it took (``path``).
    multires: bool = False
    #: Checked for crossings at full resolution, and made clean where it would cross (the flow path).
    robust: bool = False
    #: Its frames are closed polygons; ``'intrinsic'`` gives open chains of N + 1 points.
    closed: bool = True


#: The morph methods, for ``method=`` everywhere (``--method``, ``morph``, sweeps).
METHODS = {m.name: m for m in (
    Method("mr", "the MR morph, and where it would cross itself a path that does not", multires=True, robust=True),
    Method("mr-plain", "the MR morph alone", multires=True),
    Method("linear", "vertex positions along straight lines"),
    Method("intrinsic", "angles and lengths (Sederberg et al. 1993), not closed: open chains", closed=False),
    Method("intrinsic-affine", "intrinsic, its closing gap spread linearly"),
    Method("intrinsic-tweak", "intrinsic, closed by Sederberg's edge tweaking"),
)}
#: Which target point each source vertex meets (:func:`pipeline.correspond`).
MATCHES = ("minx", "shift", "elastic")
#: Which rings of an image the morph follows: the outer boundary of the largest part, or every part and hole.
PARTS = ("largest", "all")
#: Time easings within a transition.
EASES = ("linear", "smooth")
#: Which side of a binary image is the shape.
FOREGROUNDS = ("auto", "white", "black")
#: The presets x264 knows, fastest first.
MP4_PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow")

#: The columns of a sweep's results.csv that its page's scatter can compare, method against method.
SCATTER_FIGURES = ("area_deviation", "self_intersecting_frames", "max_jump", "extent_ratio", "travel", "morph_seconds")

_CHOICES = {"method": tuple(METHODS), "match": MATCHES, "ease": EASES, "foreground": FOREGROUNDS, "preset": MP4_PRESETS,
            "figure": SCATTER_FIGURES, "parts": PARTS}
_NOUNS = {"preset": "an x264 preset"}


def check_choice(kind, value):
    """``value`` if it is one of the choices of ``kind`` ('method', 'match', 'ease', 'foreground',
    'preset', 'parts'), else an InputError that names the valid ones."""
    valid = _CHOICES[kind]
    if not isinstance(value, str) or value not in valid:
        noun = _NOUNS.get(kind, f"a valid {kind}")
        raise InputError(f"{value!r} is not {noun}, must be one of {', '.join(repr(v) for v in valid)}")
    return value
