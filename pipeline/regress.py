"""Regression comparisons of rendered morphs against reference images.

:func:`compare` measures two renders frame by frame: the IoU of their foreground masks (the
side that does not dominate the border, as for input images) and the largest pixel difference;
a frame passes when both are within their tolerances (the IoU alone misses a changed colour,
and the half-pixel moves of a changed resolution).
:func:`regress` renders the cases of a TOML file and compares them with stored reference
frames, or writes those references with ``update=True``.

A case file::

    [[case]]
    name = "france-germany"                      # the reference frames live in DIR/france-germany/
    images = ["../data/maps/france.png", "../data/maps/germany.png"]   # relative to the file
    options = { points = 768, frames = 4, size = "128x128" }          # keywords of morph_images

The default tolerances (IoU 0.99 and a largest difference of 16 grey levels per frame) survive
floating-point noise between platforms, which moves anti-aliased edge pixels by a grey level or
so, but not a change of method, colour, number of points or coarse vertices.
"""

from pathlib import Path

import numpy as np

from .atomic import Transaction
from .compose import morph_images
from .errors import InputError
from .images import mask_from_pixels, read_frames
from .options import MorphOptions
from .writers.png import write_png

#: Largest pixel difference (grey levels, any channel) a passing frame may have.
PIXEL_TOLERANCE = 16

__all__ = ["compare", "format_comparison", "regress", "load_cases"]


def _gray(frame):
    f = np.asarray(frame)
    return f if f.ndim == 2 else f[..., :3].mean(axis=-1)


def compare(a, b, *, tolerance=0.99, pixel_tolerance=PIXEL_TOLERANCE, diff=None):
    """Compare two renders frame by frame.

    Parameters
    ----------
    a, b : str or Path
        Two images, two GIF or MP4 files, or two folders of frames.
    tolerance : float, keyword-only
        Smallest acceptable IoU of a frame's foreground masks.
    pixel_tolerance : int, keyword-only
        Largest acceptable difference of one pixel value (0 to 255).
    diff : str or Path, optional, keyword-only
        Write the worst frame's difference here (PNG): A only red, B only blue, both white.

    Returns
    -------
    dict
        ``frames``: a list of (index, IoU, largest pixel difference); ``passed``; ``reason``
        (why not, or None); ``worst`` (index of the lowest IoU).
    """
    if not (isinstance(tolerance, (int, float)) and 0 <= tolerance <= 1):
        raise InputError(f"tolerance must be an IoU between 0 and 1, got {tolerance!r}")
    if not (isinstance(pixel_tolerance, (int, np.integer)) and 0 <= pixel_tolerance <= 255):
        raise InputError(f"pixel tolerance must be a whole number of grey levels from 0 to 255, got {pixel_tolerance!r}")
    fa, fb = read_frames(a), read_frames(b)
    result = {"a": str(a), "b": str(b), "tolerance": tolerance, "pixel_tolerance": int(pixel_tolerance), "frames": [],
              "passed": True, "reason": None, "worst": None}
    if len(fa) != len(fb):
        result.update(passed=False, reason=f"A has {len(fa)} frames, B has {len(fb)}")
        return result
    worst = (2.0, None, None)
    for i, (x, y) in enumerate(zip(fa, fb)):
        gx, gy = _gray(x), _gray(y)
        if gx.shape != gy.shape:
            result.update(passed=False, reason=f"frame {i}: A is {gx.shape[1]}x{gx.shape[0]}, B is {gy.shape[1]}x{gy.shape[0]}")
            return result
        ma = mask_from_pixels(x, warn=False) if gx.min() != gx.max() else np.zeros(gx.shape, bool)
        mb = mask_from_pixels(y, warn=False) if gy.min() != gy.max() else np.zeros(gy.shape, bool)
        union = np.count_nonzero(ma | mb)
        iou = 1.0 if union == 0 else np.count_nonzero(ma & mb) / union
        largest = int(np.abs(np.asarray(x, np.int32) - np.asarray(y, np.int32)).max()) if np.shape(x) == np.shape(y) else 255
        result["frames"].append((i, float(iou), largest))
        if iou < worst[0]:
            worst = (iou, i, (ma, mb))
    result["worst"] = worst[1]
    low = [f for f in result["frames"] if f[1] < tolerance]
    off = [f for f in result["frames"] if f[2] > pixel_tolerance]
    if low:
        result.update(passed=False, reason=f"{len(low)} of {len(fa)} frames below IoU {tolerance}")
    elif off:
        result.update(passed=False, reason=f"{len(off)} of {len(fa)} frames differ by more than {pixel_tolerance} grey levels "
                      f"(up to {max(f[2] for f in off)})")
    if diff is not None and worst[2] is not None:
        ma, mb = worst[2]
        img = np.zeros(ma.shape + (3,), np.uint8)
        img[ma & ~mb] = (255, 0, 0)
        img[mb & ~ma] = (0, 0, 255)
        img[ma & mb] = (255, 255, 255)
        write_png(diff, img)
    return result


def _verdict(result, what):
    if result["frames"]:
        i, iou, _ = min(result["frames"], key=lambda f: f[1])
        largest = max(f[2] for f in result["frames"])
        stats = (f"{len(result['frames'])} frames, lowest IoU {iou:.4f} (frame {i}), largest difference {largest}, "
                 f"tolerances {result['tolerance']} and {result['pixel_tolerance']}")
    else:
        stats = "no frames compared"
    if result["passed"]:
        return f"PASS {what}: {stats}"
    return f"FAIL {what}: {result['reason']}; {stats}"


def format_comparison(result, *, quiet=False):
    """A table of the frames and a verdict line."""
    lines = []
    if not quiet and result["frames"]:
        lines += ["| frame | IoU | largest pixel difference |", "|---|---|---|"]
        lines += [f"| {i} | {iou:.4f} | {d} |" for i, iou, d in result["frames"]]
    lines.append(_verdict(result, f"{result['a']} vs {result['b']}"))
    return "\n".join(lines)


def load_cases(path):
    """The ``[[case]]`` tables of a TOML file, with image paths made absolute."""
    import tomllib

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a valid TOML file ({exc})") from None
    cases = data.get("case")
    if not isinstance(cases, list) or not cases:
        raise InputError(f"{path}: no [[case]] tables")
    allowed = set(MorphOptions.names()) - {"progress"}
    names = set()
    for k, case in enumerate(cases):
        name = case.get("name")
        if not isinstance(name, str) or not name or "/" in name or name in names:
            raise InputError(f"{path}: case {k + 1} needs a unique name without '/'")
        names.add(name)
        images = case.get("images")
        if not isinstance(images, list) or len(images) < 2:
            raise InputError(f"{path}: case {name!r} needs a list of at least two images")
        case["images"] = [(path.parent / p).resolve() for p in images]
        options = case.setdefault("options", {})
        unknown = sorted(set(options) - allowed)
        if unknown:
            raise InputError(f"{path}: case {name!r}: unknown option {unknown[0]!r}, must be one of {', '.join(sorted(allowed))}")
    return cases


def regress(cases, reference, *, update=False, tolerance=0.99, pixel_tolerance=PIXEL_TOLERANCE):
    """Render every case and compare it with ``reference/<name>/`` (or write it there with ``update``).

    ``update`` renders every case first and replaces the reference folders only when all of
    them rendered (:class:`pipeline.atomic.Transaction`); a failure leaves the references, and
    the folder itself, as they were.

    Returns
    -------
    list of dict
        Per case: ``name``, ``passed``, ``line`` (a one-line verdict) and the ``comparison``.
    """
    import tempfile

    cases = load_cases(cases)
    reference = Path(reference)
    if update:
        return _update(cases, reference)
    if not reference.is_dir():
        raise InputError(f"{reference}: no such folder of reference frames (write them with --update)")
    out = []
    for case in cases:
        name, target = case["name"], reference / case["name"]
        if not target.is_dir():
            line = f"FAIL {name}: no reference frames in {target} (run with --update)"
            out.append({"name": name, "passed": False, "line": line})
            continue
        with tempfile.TemporaryDirectory() as tmp:
            rendered = Path(tmp) / name
            morph_images(case["images"], rendered, **case["options"])
            result = compare(rendered, target, tolerance=tolerance, pixel_tolerance=pixel_tolerance)
        line = _verdict(result, name)
        out.append({"name": name, "passed": result["passed"], "line": line, "comparison": result})
    return out


def _update(cases, reference):
    if not reference.parent.is_dir():
        raise InputError(f"{reference}: the folder {reference.parent} does not exist")
    created = not reference.exists()
    reference.mkdir(exist_ok=True)
    out = []
    try:
        with Transaction(final=True) as outputs:  # the run's result: committed, the run is done
            for case in cases:
                staged = outputs.stage(reference / case["name"], folder=True)
                summary = morph_images(case["images"], staged.path, **case["options"])
                out.append({"name": case["name"], "passed": True,
                            "line": f"UPDATED {case['name']}: {summary['frames']} frames in {reference / case['name']}"})
    except BaseException:
        if created and not any(reference.iterdir()):
            reference.rmdir()
        raise
    return out
