"""The options of a run, checked once before any work (and without numpy: a refusal costs nothing).

:class:`MorphOptions` holds every keyword of :func:`pipeline.morph_images` with its default.
:meth:`MorphOptions.check` validates each (type, range, name), refuses combinations that contradict
each other (``level`` with ``levels``, ``coarse`` with anchors of another count, ``sheet_frames``
without ``sheet``, anchors with a matching), and checks the outputs: their endings, that none
overwrites an input or lies inside a frames folder that will be replaced, that a frames folder
holds nothing else, and that each can be written where it goes
(:func:`pipeline.atomic.check_target`). :class:`SweepOptions` does the same for
:func:`pipeline.sweep.sweep`, with the same checks of the options both have. The command line
parses its strings into these values with :mod:`pipeline.parsing` (``parse_anchors``,
``parse_levels``, ``parse_color``, ``parse_size``, here too).
"""

import numbers
import os
import re
from dataclasses import dataclass, fields, replace
from pathlib import Path

from .atomic import check_target
from .choices import METHODS, check_choice
from .errors import InputError
from .parsing import parse_anchors, parse_color, parse_levels, parse_size  # the values of the command's words

__all__ = ["MorphOptions", "SweepOptions", "parse_anchors", "parse_levels", "parse_color", "parse_size", "output_kind",
           "check_fps", "check_frames_folder", "check_picture", "whole", "DEFAULT_PAIR", "MAX_PICTURE", "MP4_MAX_SIDE",
           "MAX_PIXELS", "MAX_POINTS", "DEFAULT_POINTS_CAP", "MAX_SIDE", "MP4_PRESET", "MP4_CRF"]

#: The pair morphed when no image is given (the paper's Figure 5), shipped with the package.
DEFAULT_PAIR = tuple(Path(__file__).resolve().parent / "data" / name for name in ("france.png", "germany.png"))
#: The largest image read by default (pixels): a 40-megapixel image goes through the whole
#: pipeline in about 10 s and under 1 GB here. ``max_pixels`` (``--max-pixels``) raises it.
MAX_PIXELS = 40_000_000
#: No contour is resampled to more points than this.
MAX_POINTS = 2**20
#: The default number of points is capped at the largest ``D * 2**n`` not above this.
DEFAULT_POINTS_CAP = 2**15
#: Without ``size``, a picture larger than this on a side is scaled down to fit (and says so).
MAX_SIDE = 2048
#: The largest picture a run draws (its levels side by side): 4096 x 2048 pixels. Every output of a
#: picture this large is written in under 1 GB (x264 keeps about 100 bytes a pixel, MP4 at 8 MP:
#: 0.86 GB at its peak; GIF and PNG frames much less); ``--size`` beyond it is refused at once.
MAX_PICTURE = 8_388_608
#: The widest and tallest picture x264 takes (its sides, padded to even).
MP4_MAX_SIDE = 16384
#: x264 settings of the MP4 writer, chosen by measurement on France to Germany at 1024x1024, 120
#: frames (README, Speed): near 50 dB PSNR, veryfast at crf 16 makes the smallest file but for
#: medium's in two thirds of its time; superfast is faster still but its file is 25% larger.
MP4_PRESET = "veryfast"
MP4_CRF = 16
#: Output kinds by file-name ending; any other path names a folder of PNG frames.
VIDEO_SUFFIXES = (".gif", ".mp4")
#: Vector outputs by their ending: an animated SVG, a Lottie animation (JSON).
VECTOR_SUFFIXES = {".svg": "svg", ".json": "lottie"}
#: The formats of a folder of frames (``--format``).
FRAME_FORMATS = ("png", "svg")


def output_kind(path):
    """``'gif'``, ``'mp4'``, ``'svg'`` (animated), ``'lottie'`` (``.json``) or ``'folder'`` (of frames)
    for an output path; other endings are refused."""
    suffix = Path(path).suffix.lower()
    if suffix in VIDEO_SUFFIXES:
        return suffix[1:]
    if suffix in VECTOR_SUFFIXES:
        return VECTOR_SUFFIXES[suffix]
    if suffix == "" or Path(path).is_dir():
        return "folder"
    raise InputError(f"{path}: {suffix!r} is not a valid output, must be '.gif', '.mp4', '.svg' (animated), '.json' "
                     "(Lottie) or a folder of frames")


def check_fps(fps):
    """Frames per second as a float, from 0 (excluded) to 240."""
    if not (isinstance(fps, numbers.Real) and not isinstance(fps, bool) and 0 < fps <= 240):
        raise InputError(f"fps must be a number between 0 and 240, got {fps!r}")
    return float(fps)


def check_frames_folder(target):
    """Refuse to replace a folder that holds anything but frames (``frame_NNNNN.png`` or ``.svg`` files)."""
    target = Path(target)
    if target.is_dir():
        others = [p.name for p in target.iterdir() if not re.fullmatch(r"frame_\d{5}\.(png|svg)", p.name)]
        if others:
            raise InputError(
                f"{target}: the folder exists and holds other files ({others[0]}, ...); "
                "give a new folder, or one that holds only frame_*.png or frame_*.svg"
            )


def check_picture(width, height, *, kind, why="--size"):
    """Refuse a picture of ``width`` x ``height`` pixels (its levels side by side) that is too large to
    draw, or, for ``kind`` 'mp4', that x264 cannot take; ``why`` says where its size comes from."""
    if width * height > MAX_PICTURE:
        raise InputError(f"{why} makes a picture of {width}x{height} = {width * height} pixels, more than the {MAX_PICTURE} "
                         "a run draws (4096x2048); give a smaller --size or draw fewer --levels")
    if kind == "mp4" and max(width + width % 2, height + height % 2) > MP4_MAX_SIDE:
        raise InputError(f"{why} makes a picture of {width}x{height} pixels; an MP4 (x264) takes at most {MP4_MAX_SIDE} "
                         "on a side: give a smaller --size, or write a GIF or PNG frames")


def whole(name, value, low, high=None):
    """``value`` as an int if it is a whole number from ``low`` to ``high``, else an InputError naming ``name``."""
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < low or (high is not None and value > high):
        span = f"from {low} to {high}" if high is not None else f"of at least {low}"
        raise InputError(f"{name} must be a whole number {span}, got {value!r}")
    return int(value)


def _number(name, value, low, high):
    if not isinstance(value, numbers.Real) or isinstance(value, bool) or not low <= value <= high:
        raise InputError(f"{name} must be a number from {low} to {high}, got {value!r}")
    return float(value)


def _points(value, coarse):
    """``--points``: a whole number from ``coarse`` to MAX_POINTS (rounded up to ``coarse * 2**n`` later)."""
    if value is None or value == "auto":
        return value
    whole("points", value, 1)
    if value < coarse:
        raise InputError(f"--points {value} is below the {coarse} coarse vertices")
    if value > MAX_POINTS:
        raise InputError(f"--points {value} is too large (at most {MAX_POINTS})")
    return int(value)


def _path(what, value):
    """``value`` as a Path, if it is a path (a string or os.PathLike) at all."""
    if not isinstance(value, (str, os.PathLike)) or not str(value):
        raise InputError(f"{what} must be a file name (a str or a Path), got {value!r}")
    return Path(value)


def _anchor_set(a):
    """One image's anchors as a tuple of (x, y) floats (from a string, pairs, or a flat list)."""
    if isinstance(a, str):
        return parse_anchors(a)
    try:
        items = [tuple(float(v) for v in p) for p in a] if all(not isinstance(p, numbers.Real) for p in a) else None
        if items is None:
            flat = [float(v) for v in a]
            items = list(zip(flat[0::2], flat[1::2])) if len(flat) % 2 == 0 else [()]
    except (TypeError, ValueError):
        items = [()]
    if any(len(p) != 2 for p in items):
        raise InputError(f"{a!r} are not anchors: give (x, y) points")
    return tuple(items)


def _check_anchor_sets(anchors, count):
    if anchors is None:
        return None
    if isinstance(anchors, (str, numbers.Number)) or not hasattr(anchors, "__len__"):
        raise InputError(f"anchors must be one set of points per image, got {anchors!r}")
    if len(anchors) != count:
        raise InputError(f"--anchors was given {len(anchors)} times for {count} images: give it once per image")
    parsed = [_anchor_set(a) for a in anchors]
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
    parts: str = None
    min_area: float = None
    text: bool = False
    font: Path = None
    max_pixels: int = None
    frames: int = 60
    fps: float = 30.0
    hold: int = 0
    pingpong: bool = False
    ease: str = "linear"
    level: int = None
    levels: tuple = None
    outline: bool = False
    texture: bool = False
    thickness: float = 2.0
    color: tuple = (255, 255, 255)
    background: tuple = (0, 0, 0)
    size: tuple = None
    curves: Path = None
    sheet: Path = None
    sheet_frames: int = None
    crf: float = None
    preset: str = None
    frame_format: str = "png"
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
        if isinstance(paths, (str, bytes, os.PathLike)):
            raise InputError(f"paths must be a list of image files, got one: {paths!r}; give [source, target, ...]")
        texts = o.text or o.font is not None
        if texts and any(not isinstance(p, str) or not p for p in paths):
            bad = next(p for p in paths if not isinstance(p, str) or not p)
            raise InputError(f"a text must be a string of at least one character, got {bad!r}")
        paths = [_path("an image", p) for p in paths] if not texts else list(paths)
        if out is not None:
            out = _path("the output", out)
        if len(paths) < least:
            raise InputError(f"a morph needs at least {least} images, got {len(paths)}")
        checked = replace(o, **_contour_fields(o, paths), **_picture_fields(o, out))
        if checked.texture:
            drawn = next((p for p in paths if input_kind(p, text=checked.text) != "image"), None)
            if drawn is not None:
                raise InputError(f"{drawn}: --texture warps the pictures' own pixels, and "
                                 f"{'a text' if checked.text else 'an SVG'} has none: give raster images (PNG, JPEG, ...)")
        if out is not None:
            out = Path(out)
            _check_outputs(out, output_kind(out), checked, [] if checked.text else paths)  # a text is no file
            if checked.size is not None:
                panels = len(checked.levels) if checked.levels is not None else 1
                check_picture(checked.size[0] * panels, checked.size[1], kind=output_kind(out))
        return checked

    def as_record(self, paths, n_points):
        """The options as plain JSON values, as ``--curves`` stores them."""
        record = {f: getattr(self, f) for f in self.names() if f != "progress"}
        record.update(
            points=n_points, inputs=[str(p) for p in paths],
            anchors=None if self.anchors is None else [[list(p) for p in a] for a in self.anchors],
            levels=None if self.levels is None else list(self.levels),
            curves=None if self.curves is None else str(self.curves), sheet=None if self.sheet is None else str(self.sheet),
            color=list(self.color), background=list(self.background), size=None if self.size is None else list(self.size),
            font=str(self.font) if self.font is not None else _default_font() if self.text else None,
            input_kinds=[input_kind(p, text=self.text) for p in paths],
        )
        return record


def _real(path):
    """The path with links resolved, or made absolute where they cannot be (a link loop)."""
    try:
        return path.resolve()
    except (OSError, RuntimeError):
        return Path(os.path.abspath(path))


def _default_font():
    from .text import DEFAULT_FONT

    return str(DEFAULT_FONT)


def input_kind(path, *, text=False):
    """What an input is: 'text' (set in a font), 'svg' (by its ending) or 'image'."""
    return "text" if text else "svg" if Path(path).suffix.lower() == ".svg" else "image"


def _font(o):
    """The checked font and text options: (text, font), the font a Path or None (the package's own)."""
    font = None if o.font is None else _path("the font", o.font)
    if font is not None and not font.is_file():
        raise InputError(f"{font}: no such font file (give a .ttf or .otf; without --font, --text uses DejaVu Sans Bold)")
    if not isinstance(o.text, bool):
        raise InputError(f"text must be True or False, got {o.text!r}")
    return o.text or font is not None, font


def _contour_fields(o, paths):
    """The checked options of the contours and their correspondence: method, match, anchors, coarse, points,
    parts (by default every ring of texts and SVGs where that goes, the largest part's outline otherwise)."""
    count = len(paths)
    text, font = _font(o)
    check_choice("method", o.method)
    check_choice("match", o.match)
    check_choice("foreground", o.foreground)
    anchors = _check_anchor_sets(o.anchors, count)
    coarse = o.coarse
    if anchors is not None:
        if o.match != "minx":
            raise InputError(f"anchors and match {o.match!r} both fix the correspondence: give one or the other")
        if coarse is not None and coarse != len(anchors[0]):
            raise InputError(f"--coarse {coarse} and {len(anchors[0])} anchors per image: the anchors are the "
                             "coarse vertices, so give one or the other")
        coarse = len(anchors[0])
    coarse = 3 if coarse is None else whole("coarse", coarse, 3, 64)
    vector = [input_kind(p, text=text) != "image" for p in paths]
    if o.smooth and any(vector):
        raise InputError("--smooth blurs the mask of an image; SVGs and texts are read as outlines: leave it out")
    parts = o.parts
    if parts is None:  # a text or an SVG is a shape of several rings, where the morph of several rings goes
        parts = "all" if all(vector) and anchors is None and count == 2 and METHODS[o.method].closed else "largest"
    o = replace(o, parts=parts)
    _check_parts(o, count, anchors)
    min_area = o.min_area
    if min_area is not None and (not isinstance(min_area, numbers.Real) or isinstance(min_area, bool)
                                 or not 0 <= min_area < float("inf")):
        raise InputError(f"min_area (--min-area) must be an area of 0 or more square pixels, got {min_area!r}")
    return {"coarse": coarse, "min_area": min_area, "anchors": anchors, "points": _points(o.points, coarse),
            "parts": parts, "text": text, "font": font,
            "smooth": _number("smooth", o.smooth, 0, 50),
            "max_pixels": MAX_PIXELS if o.max_pixels is None else whole("max_pixels", o.max_pixels, 1)}


def _check_parts(o, count, anchors):
    """Refuse what ``parts='all'`` does not go with: anchors, a sequence, open chains."""
    check_choice("parts", o.parts)
    if o.parts != "all":
        if o.min_area is not None:
            raise InputError("--min-area goes with --parts all (with --parts largest there is only one ring)")
        return
    if anchors is not None:
        raise InputError("--anchors place the coarse vertices of one outline; with --parts all there are several: "
                         "give one or the other")
    if count > 2:
        raise InputError(f"--parts all morphs two images, got {count}: a sequence of shapes of several rings is not "
                         "supported yet (morph each pair on its own)")
    if o.smooth:
        raise InputError("--smooth blurs one outline; with --parts all the rings are traced from the mask as it is: "
                         "give one or the other")
    if not METHODS[o.method].closed:
        raise InputError(f"--method {o.method} gives open chains, which cannot hold holes: with --parts all choose "
                         "another method")


def _picture_fields(o, out):
    """The checked options of the timeline, the picture and the outputs."""
    if o.level is not None and o.levels is not None:
        raise InputError("--level and --levels both choose what to render: give one or the other")
    levels = None
    if o.levels is not None:
        raw = parse_levels(o.levels) if isinstance(o.levels, str) else list(o.levels)
        levels = tuple(whole("a level", lv, 0, 30) for lv in raw)
        if not levels:
            raise InputError("--levels names no level")
    if o.sheet_frames is not None and o.sheet is None:
        raise InputError("--sheet-frames sets the frames of the contact sheet: it needs --sheet FILE.png")
    if (o.crf is not None or o.preset is not None) and out is not None and output_kind(out) != "mp4":
        raise InputError(f"--crf and --preset set the MP4 encoder, but {out} is not an .mp4")
    if o.preset is not None:
        check_choice("preset", o.preset)
    check_choice("ease", o.ease)
    _check_vector(o, out, levels)
    return {
        "levels": levels, "level": None if o.level is None else whole("level", o.level, 0, 30),
        "crf": None if o.crf is None else _number("crf", o.crf, 0, 51),
        "frame_format": o.frame_format, "frames": whole("frames", o.frames, 1, 100_000),
        "hold": whole("hold", o.hold, 0, 100_000),
        "fps": check_fps(o.fps), "thickness": _number("thickness", o.thickness, 0.25, 64),
        "color": parse_color(o.color), "background": parse_color(o.background),
        "size": None if o.size is None else parse_size(o.size),
        "sheet_frames": None if o.sheet is None else whole("sheet frames", o.sheet_frames or 6, 1, 64),
        "curves": None if o.curves is None else _path("curves", o.curves),
        "sheet": None if o.sheet is None else _path("sheet", o.sheet),
        "pingpong": bool(o.pingpong), "progress": bool(o.progress), "texture": _texture(o, out),
    }


def _texture(o, out):
    """The checked ``texture``: True or False, with raster inputs and filled shapes."""
    if not isinstance(o.texture, bool):
        raise InputError(f"texture must be True or False, got {o.texture!r}")
    if o.texture and o.outline:
        raise InputError("--texture fills the shapes with the pictures, --outline draws their outlines: give one")
    return o.texture


def _check_vector(o, out, levels):
    """The options that a vector output (an animated SVG, Lottie, SVG frames) cannot honour."""
    if o.frame_format not in FRAME_FORMATS:
        raise InputError(f"--format {o.frame_format!r} is not a format of frames, must be one of {', '.join(FRAME_FORMATS)}")
    kind = None if out is None else output_kind(out)
    if o.frame_format != "png" and kind != "folder":
        raise InputError(f"--format sets the frames of a folder, but {out} is not one: give -o FOLDER/")
    if kind not in ("svg", "lottie") and o.frame_format != "svg":
        return
    what = f"{out}: an animated SVG" if kind == "svg" else f"{out}: a Lottie file" if kind == "lottie" else "SVG frames"
    if levels is not None and len(levels) > 1:
        raise InputError(f"{what} has one level of detail: give --level L, not --levels")
    if o.outline:
        raise InputError(f"{what} fills the shapes: --outline draws them in pixels only (PNG, GIF, MP4)")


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
    if kind == "folder":
        check_frames_folder(out)
    for t in targets[1:]:
        check_target(t)


@dataclass(frozen=True)
class SweepOptions:
    """The options of :func:`pipeline.sweep.sweep` that each pair's rows record, checked as for a morph."""

    points: object = 768
    frames: int = 101
    coarse: int = 3
    match: str = "minx"
    parts: str = "largest"

    @classmethod
    def check(cls, *, points=768, frames=101, coarse=3, match="minx", parts="largest"):
        """Checked options: ``points`` a whole number from ``coarse`` up, or ``'auto'``; ``frames`` at least 2."""
        check_choice("match", match)
        check_choice("parts", parts)
        coarse = whole("coarse", coarse, 3, 64)
        if points != "auto" and (not isinstance(points, numbers.Integral) or isinstance(points, bool) or points < coarse):
            raise InputError(f"points must be 'auto' or a whole number of at least coarse ({coarse}), got {points!r}")
        return cls(points=_points(points, coarse), frames=whole("frames", frames, 2, 100_000), coarse=coarse, match=match,
                   parts=parts)

    def as_dict(self):
        return {"points": self.points, "frames": self.frames, "coarse": self.coarse, "match": self.match,
                "parts": self.parts}
