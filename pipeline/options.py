"""The options of a morph run, checked once before any work, and the run's timeline.

:class:`MorphOptions` holds every keyword of :func:`pipeline.morph_images`. :meth:`MorphOptions.check`
validates each (type, range, name), refuses combinations that contradict each other (``level``
with ``levels``, ``coarse`` with anchors of another count, ``sheet_frames`` without ``sheet``,
anchors with a matching), and checks the outputs: their endings, that none overwrites an input
or lies inside a frames folder that will be replaced, and that each can be written where it goes
(:func:`pipeline.atomic.check_target`). The command line parses its strings into these values.
"""

from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from .atomic import check_target
from .correspond import check_match
from .errors import InputError
from .morph import check_method

__all__ = ["MorphOptions", "timeline", "parse_anchors", "parse_levels", "EASES"]

EASES = ("linear", "smooth")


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


def parse_levels(text):
    """``"13,10,8"`` as a list of levels.

    Examples
    --------
    >>> parse_levels("8, 6,4")
    [8, 6, 4]
    """
    try:
        levels = [int(v) for v in str(text).split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{text!r} is not a list of levels such as 13,10,8") from None
    if not levels:
        raise InputError(f"{text!r} names no level")
    return levels


def _whole(name, value, low, high=None):
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < low or (high is not None and value > high):
        span = f"from {low} to {high}" if high is not None else f"of at least {low}"
        raise InputError(f"{name} must be a whole number {span}, got {value!r}")
    return int(value)


def _number(name, value, low, high):
    if not isinstance(value, (int, float, np.integer, np.floating)) or isinstance(value, bool) or not low <= value <= high:
        raise InputError(f"{name} must be a number from {low} to {high}, got {value!r}")
    return float(value)


def _check_anchor_sets(anchors, count):
    if anchors is None:
        return None
    if len(anchors) != count:
        raise InputError(f"--anchors was given {len(anchors)} times for {count} images: give it once per image")
    parsed = [parse_anchors(a) if isinstance(a, str) else np.asarray(a, dtype=np.float64).reshape(-1, 2) for a in anchors]
    sizes = sorted(len(a) for a in parsed)
    if sizes[0] != sizes[-1]:
        raise InputError(f"every image needs the same number of anchors, got {sizes}")
    if not 3 <= sizes[0] <= 8:
        raise InputError(f"anchors must be 3 to 8 points per image, got {sizes[0]}")
    return tuple(parsed)


@dataclass(frozen=True)
class MorphOptions:
    """Every option of :func:`pipeline.morph_images`, checked; see there for their meaning."""

    method: str = "mr"
    points: int = None
    coarse: int = None
    anchors: tuple = None
    smooth: float = 0.0
    foreground: str = "auto"
    match: str = "minx"
    max_pixels: int = None
    frames: int = 60
    fps: float = 30.0
    hold: int = 0
    pingpong: bool = False
    ease: str = "linear"
    level: int = None
    levels: tuple = None
    outline: bool = False
    thickness: float = 2.0
    color: tuple = (255, 255, 255)
    background: tuple = (0, 0, 0)
    size: tuple = None
    curves: Path = None
    sheet: Path = None
    sheet_frames: int = None
    crf: float = None
    preset: str = None
    progress: bool = False

    @classmethod
    def names(cls):
        return [f.name for f in fields(cls)]

    @classmethod
    def check(cls, paths, out=None, *, least=2, **options):
        """Checked options for morphing ``paths`` into ``out``; raises InputError naming what is wrong.

        ``out=None`` checks no output (the contour stages alone); ``least`` is the fewest images.
        """
        unknown = sorted(set(options) - set(cls.names()))
        if unknown:
            raise InputError(f"{unknown[0]!r} is not an option of morph_images, must be one of {', '.join(cls.names())}")
        o = replace(cls(), **options)
        paths = [Path(p) for p in paths]
        if len(paths) < least:
            raise InputError(f"a morph needs at least {least} images, got {len(paths)}")
        checked = replace(o, **_contour_fields(o, len(paths)), **_picture_fields(o, out))
        if out is not None:
            from .io import output_kind

            out = Path(out)
            _check_outputs(out, output_kind(out), checked, paths)
        return checked

    def as_record(self, paths, n_points):
        """The options as plain JSON values, as ``--curves`` stores them."""
        record = {f: getattr(self, f) for f in self.names() if f != "progress"}
        record.update(
            points=n_points, inputs=[str(p) for p in paths],
            anchors=None if self.anchors is None else [a.tolist() for a in self.anchors],
            levels=None if self.levels is None else list(self.levels),
            curves=None if self.curves is None else str(self.curves), sheet=None if self.sheet is None else str(self.sheet),
            color=list(self.color), background=list(self.background), size=None if self.size is None else list(self.size),
        )
        return record


def _real(path):
    """The path with links resolved, or made absolute where they cannot be (a link loop)."""
    try:
        return path.resolve()
    except (OSError, RuntimeError):
        import os

        return Path(os.path.abspath(path))


def _contour_fields(o, count):
    """The checked options of the contours and their correspondence: method, match, anchors, coarse, points."""
    from .io import MAX_PIXELS

    check_method(o.method)
    check_match(o.match)
    anchors = _check_anchor_sets(o.anchors, count)
    coarse = o.coarse
    if anchors is not None:
        if o.match != "minx":
            raise InputError(f"anchors and match {o.match!r} both fix the correspondence: give one or the other")
        if coarse is not None and coarse != len(anchors[0]):
            raise InputError(f"--coarse {coarse} and {len(anchors[0])} anchors per image: the anchors are the "
                             "coarse vertices, so give one or the other")
        coarse = len(anchors[0])
    if o.points is not None:
        _whole("points", o.points, 1)
    if o.foreground not in ("auto", "white", "black"):
        raise InputError(f"{o.foreground!r} is not a valid foreground, must be one of 'auto', 'white', 'black'")
    return {"coarse": 3 if coarse is None else _whole("coarse", coarse, 3, 64), "anchors": anchors,
            "smooth": _number("smooth", o.smooth, 0, 50),
            "max_pixels": MAX_PIXELS if o.max_pixels is None else _whole("max_pixels", o.max_pixels, 1)}


def _picture_fields(o, out):
    """The checked options of the timeline, the picture and the outputs."""
    from .io import MP4_PRESETS, check_fps, output_kind
    from .render import parse_color, parse_size

    if o.level is not None and o.levels is not None:
        raise InputError("--level and --levels both choose what to render: give one or the other")
    levels = None
    if o.levels is not None:
        raw = parse_levels(o.levels) if isinstance(o.levels, str) else list(o.levels)
        levels = tuple(_whole("a level", lv, 0, 30) for lv in raw)
        if not levels:
            raise InputError("--levels names no level")
    if o.sheet_frames is not None and o.sheet is None:
        raise InputError("--sheet-frames sets the frames of the contact sheet: it needs --sheet FILE.png")
    if (o.crf is not None or o.preset is not None) and out is not None and output_kind(out) != "mp4":
        raise InputError(f"--crf and --preset set the MP4 encoder, but {out} is not an .mp4")
    if o.preset is not None and o.preset not in MP4_PRESETS:
        raise InputError(f"{o.preset!r} is not an x264 preset, must be one of {', '.join(MP4_PRESETS)}")
    if o.ease not in EASES:
        raise InputError(f"{o.ease!r} is not a valid ease, must be one of 'linear', 'smooth'")
    return {
        "levels": levels, "level": None if o.level is None else _whole("level", o.level, 0, 30),
        "crf": None if o.crf is None else _number("crf", o.crf, 0, 51),
        "frames": _whole("frames", o.frames, 1, 100_000), "hold": _whole("hold", o.hold, 0, 100_000),
        "fps": check_fps(o.fps), "thickness": _number("thickness", o.thickness, 0.25, 64),
        "color": parse_color(o.color), "background": parse_color(o.background),
        "size": None if o.size is None else parse_size(o.size),
        "sheet_frames": None if o.sheet is None else _whole("sheet frames", o.sheet_frames or 6, 1, 64),
        "curves": None if o.curves is None else Path(o.curves), "sheet": None if o.sheet is None else Path(o.sheet),
        "pingpong": bool(o.pingpong), "progress": bool(o.progress),
    }


def _check_outputs(out, kind, o, paths):
    extra = [(o.curves, ".npz", "the curves file"), (o.sheet, ".png", "the contact sheet")]
    targets = [out] + [p for p, _, _ in extra if p is not None]
    resolved = [_real(t) for t in targets]
    sources = [_real(src) for src in paths]
    for t, r in zip(targets, resolved):
        for src in sources:
            if r == src:
                raise InputError(f"{t}: the output would overwrite an input image")
    if len(set(resolved)) < len(resolved):
        raise InputError(f"{targets[-1]}: two outputs of the run have the same name")
    for path, ending, what in extra:
        if path is not None and path.suffix.lower() != ending:
            raise InputError(f"{path}: {what} must end in {ending}")
    if kind == "folder":
        inside = resolved[0]
        for src, real in zip(paths, sources):
            if inside in real.parents:
                raise InputError(f"{out}: the output folder holds the input image {src}, and the folder is replaced")
        for t, r in zip(targets[1:], resolved[1:]):
            if inside in r.parents:
                raise InputError(f"{t}: is inside the frames folder {out}, which is replaced: put it elsewhere")
    check_target(out, folder=kind == "folder")
    for t in targets[1:]:
        check_target(t)


def _ease(t, ease):
    return t if ease == "linear" else t * t * (3 - 2 * t)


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
    frames = _whole("frames", frames, 1, 100_000)
    hold = _whole("hold", hold, 0, 100_000)
    if ease not in EASES:
        raise InputError(f"{ease!r} is not a valid ease, must be one of 'linear', 'smooth'")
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
