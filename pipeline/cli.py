"""The ``mrmorph`` command.

Bad input (a missing or unreadable file, an impossible option, a full disk) is reported as one
line on stderr, naming the file and the problem, with exit status 2 and no output file; an
existing output survives. Warnings are printed only when the run succeeds, so a refusal is one
line. SIGINT and SIGTERM stop a run cleanly (no temporary file left, exit 130 or 143); once one
came, further ones are ignored while the run stops. Anything else is a bug and keeps its traceback.

Nothing here imports numpy: ``--help``, ``--version`` and every refusal of the options
(:mod:`pipeline.options`) answer before anything heavy is loaded.
"""

import argparse
import os
import signal
import sys
import warnings

from . import signals
from .choices import EASES, FOREGROUNDS, MATCHES, METHODS, MP4_PRESETS, PARTS, SCATTER_FIGURES, check_choice
from .errors import InputError, one_line
from .options import (
    DEFAULT_PAIR,
    FRAME_FORMATS,
    MAX_PIXELS,
    MAX_SIDE,
    MP4_CRF,
    MP4_PRESET,
    MorphOptions,
    SweepOptions,
    parse_anchors,
    parse_color,
    parse_levels,
    parse_size,
    whole,
)

__all__ = ["main"]

DEFAULTS = MorphOptions()

SUBCOMMANDS = ("morph", "sweep", "report", "compare", "regress")

EXAMPLES = """\
examples:
  mrmorph                                     France to Germany (data/) -> morph.gif
  mrmorph morph a.png b.png -o ab.mp4         two silhouettes, H.264 video
  mrmorph morph a.png b.png c.png -o abc.gif  a keyframe sequence
  mrmorph morph a.png b.png -o out/ --levels 8,6,4 --sheet sheet.png
  mrmorph morph a.png b.png --points 1536 --method intrinsic-affine
  mrmorph morph a.png b.png --match elastic    features meet features (nose to nose)
  mrmorph morph A.png B.png --parts all        every part and hole: letters, islands, lakes
  mrmorph morph logo1.svg logo2.svg -o m.svg   vector in, an animated SVG out (or .json: Lottie)
  mrmorph morph HELLO WORLD --text -o hw.gif   words set in a font (--font F.ttf; default DejaVu Sans Bold)
  mrmorph morph cat.png cup.png --texture -o frames/   the pictures' own colours (RGBA PNG frames)
  mrmorph morph a.png b.png --anchors "10,40 200,35 120,300" --anchors "5,60 180,20 90,250"
  mrmorph sweep data/mpeg7 -o results --pairs random:40 --methods mr,linear
  mrmorph report results                      rebuild results/report.html (open it in a browser)
  mrmorph compare a.gif b.gif --tolerance 0.99 --diff diff.png
  mrmorph regress tests/cases.toml --reference tests/reference
"""


MATCH_HELP = (
    "which target point each source vertex meets: minx (default) starts both at their vertex of minimal x; "
    "shift finds the best start under a rotation, scale and move (a shape and its turned copy turn); "
    "elastic also lets the points slide along the outline so that features meet features; "
    "not with --anchors, which fix the correspondence themselves"
)


class _Parser(argparse.ArgumentParser):
    """argparse, but errors are one line (and say where the help is)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _Version(argparse.Action):
    """``--version``: the installed version, read from the package's metadata only when asked."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, **kwargs):
        super().__init__(option_strings, dest, nargs=0, help="show the version and exit", **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        from . import __version__

        parser.exit(0, f"{parser.prog} {__version__}\n")


def _parsed(parse):
    """An argparse type from one of the package's parsers (their InputError becomes argparse's one line)."""

    def convert(text):
        try:
            return parse(text)
        except InputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    convert.__name__ = parse.__name__
    return convert


def _points_or_auto(text):
    """``--points`` of a sweep: a whole number or ``auto``."""
    if text == "auto":
        return text
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number or auto, got {text!r}") from None


def _command(sub, name, *, help, description, epilog=None):
    """A subcommand whose description and examples keep their line breaks."""
    return sub.add_parser(name, help=help, description=description, epilog=epilog,
                          formatter_class=argparse.RawDescriptionHelpFormatter)


def build_parser():
    """The parser of every subcommand of ``mrmorph``."""
    top = _Parser(
        prog="mrmorph",
        description="Multiresolution morphing of planar shapes (Hahmann et al. 2007): binary images in, "
        "a morph out. With no command, 'morph' is meant.",
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    top.add_argument("--version", action=_Version)
    sub = top.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    for add in (_morph_parser, _sweep_parser, _report_parser, _compare_parser, _regress_parser):
        add(sub)
    return top


def _morph_parser(sub):
    """``mrmorph morph``: its options, grouped as --help shows them."""

    m = _command(
        sub,
        "morph",
        help="morph two or more binary images, SVGs or texts into a GIF, an MP4, an SVG, a Lottie file or frames",
        description="Morph binary images: largest contour of each (every part and hole with --parts all, the "
        "default for two SVGs or texts), counterclockwise, from its vertex of minimal x (or the first anchor), "
        "resampled to N = D * 2**n points, morphed, rendered and written. "
        "With no image, morphs France to Germany from the package's data/.",
        epilog=EXAMPLES,
    )
    m.add_argument("images", nargs="*", metavar="IMAGE",
                   help="PNG, GIF, JPEG, TIFF or BMP silhouettes, or SVG files (2 or more)")
    m.add_argument("-o", "--output", default="morph.gif",
                   help="output: .gif, .mp4, .svg (animated SVG), .json (Lottie), or a folder for PNG frames "
                   "(SVG frames with --format svg) (default: morph.gif)")
    m.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary")
    # the options of MorphOptions: only those given reach it, so that its defaults are the only ones
    _contour_options(m)
    _picture_options(m)


def _contour_options(m):
    """The options that decide the contours and their correspondence."""
    g = m.add_argument_group("contours", argument_default=argparse.SUPPRESS)
    g.add_argument("--points", type=int,
                   help="points per contour, rounded up to D * 2**n (default: the smallest not below the outline's length)")
    g.add_argument("--coarse", type=int, help="coarse vertices D (default: 3; with --anchors, their number)")
    g.add_argument("--anchors", action="append", metavar='"x,y x,y x,y"', type=_parsed(parse_anchors),
                   help="3 to 8 corresponding points on the outline, in pixels, clockwise on the screen; give it once per image")
    g.add_argument("--smooth", type=float, metavar="SIGMA", help="blur the mask by SIGMA pixels first")
    g.add_argument("--parts", choices=PARTS,
                   help="largest: the outer boundary of the largest part (the default for images); all: every part and "
                        "every hole (letters, logos, countries with islands), rings matched to rings, the others born or "
                        "vanishing (the default for two SVGs or texts)")
    g.add_argument("--text", action="store_true",
                   help="the inputs are texts, one line each, set in --font (default: DejaVu Sans Bold, shipped)")
    g.add_argument("--font", metavar="FILE.ttf", help="set every input as a text in this font (.ttf or .otf)")
    g.add_argument("--min-area", type=float, metavar="PX",
                   help="with --parts all, leave out parts and holes smaller than PX square pixels "
                        "(default: 0.1%% of the largest part)")
    g.add_argument("--foreground", choices=FOREGROUNDS,
                   help="which side is the shape (default: the one not dominating the image border)")
    g.add_argument("--match", choices=MATCHES, help=MATCH_HELP)
    g.add_argument("--max-pixels", type=int, metavar="N",
                   help=f"refuse images of more than N pixels (default: {MAX_PIXELS}, about 10 s and 1 GB of work)")


def _picture_options(m):
    """The options of the morph, its timing, its picture and the other outputs."""
    d = DEFAULTS
    g = m.add_argument_group("morph", argument_default=argparse.SUPPRESS)
    g.add_argument("--method", choices=METHODS, help=f"{d.method} (default: the MR morph, made crossing-free where it "
                   "would cross), mr-plain (the MR morph alone), or a baseline of the paper's comparisons")
    g.add_argument("--level", type=int, help="render at this level of detail (default: the finest)")
    g.add_argument("--levels", type=_parsed(parse_levels), metavar="L1,L2,...",
                   help="render these levels side by side (the paper's Figure 5); not with --level")
    g = m.add_argument_group("timing", argument_default=argparse.SUPPRESS)
    g.add_argument("--frames", type=int, help=f"frames per transition (default: {d.frames})")
    g.add_argument("--fps", type=float, help=f"frames per second (default: {d.fps:g})")
    g.add_argument("--hold", type=int, metavar="K", help="extra frames on every key shape")
    g.add_argument("--pingpong", action="store_true", help="there and back")
    g.add_argument("--ease", choices=EASES, help=f"time easing within a transition (default: {d.ease})")
    g = m.add_argument_group("picture", argument_default=argparse.SUPPRESS)
    g.add_argument("--outline", action="store_true", help="draw outlines instead of filled shapes")
    g.add_argument("--texture", action="store_true",
                   help="fill the shapes with the pictures' own colours: the source picture warped into each frame, "
                   "cross-dissolved with the target's (raster inputs; transparent outside in PNG frames; vector "
                   "outputs stay silhouettes)")
    g.add_argument("--thickness", type=float, help=f"outline width in pixels (default: {d.thickness:g})")
    g.add_argument("--color", type=_parsed(parse_color), help="shape colour: a name, #rrggbb or r,g,b (default: white)")
    g.add_argument("--background", type=_parsed(parse_color), help="background colour (default: black)")
    g.add_argument("--size", metavar="WxH", type=_parsed(parse_size),
                   help=f"the picture's size (default: the inputs' size, at most {MAX_SIDE} on a side; "
                   "the view zooms out only where a frame would leave it)")
    g.add_argument("--format", dest="frame_format", choices=FRAME_FORMATS,
                   help="the frames of -o FOLDER/: png (default) or svg, one static SVG per frame")
    g.add_argument("--crf", type=float, help=f"MP4: x264's quality, 0 (lossless) to 51 (default: {MP4_CRF:g})")
    g.add_argument("--preset", help=f"MP4: x264's speed, {MP4_PRESETS[0]} ... {MP4_PRESETS[-1]} (default: {MP4_PRESET})")
    g = m.add_argument_group("other outputs", argument_default=argparse.SUPPRESS)
    g.add_argument("--curves", metavar="FILE.npz", help="also write the curves: t, points (T, M, 2), source, target, options")
    g.add_argument("--sheet", metavar="FILE.png", help="also write a contact sheet of evenly spaced frames")
    g.add_argument("--sheet-frames", type=int, metavar="K", help="frames on the contact sheet (default: 6; needs --sheet)")


def _sweep_parser(sub):
    """``mrmorph sweep``."""
    d = SweepOptions()
    s = _command(
        sub,
        "sweep",
        help="morph many pairs by several methods and tabulate the quality figures",
        description="Morph pairs of images by every method asked for and write RESULTS_DIR/results.csv "
        "(one row per pair and method: the figures of pipeline.metrics, seconds, status), summary.json and "
        "report.html (open it in a browser: summary, plots, worst pairs, every row). "
        "Running the same command again skips the rows already written.",
        epilog="examples:\n  mrmorph sweep data/mpeg7/*.png -o results --pairs consecutive\n"
        "  mrmorph sweep mpeg7/ -o results --pairs random:200 --workers 2\n"
        "  mrmorph sweep mpeg7/ -o results --pairs random:300:7 --methods mr,mr-plain --points auto\n"
        "  mrmorph sweep -o results --pairs pairs.csv --scheduler tcp://scheduler-host:8786",
    )
    s.add_argument("images", nargs="*", metavar="IMAGES", help="image files, folders or glob patterns")
    s.add_argument("-o", "--output", required=True, metavar="RESULTS_DIR", help="folder for results.csv, summary.json, sheets/")
    s.add_argument("--pairs", default="consecutive",
                   help="all, consecutive (default), random:K[:SEED] (K distinct pairs), or a CSV file of source,target")
    s.add_argument("--ordered", action="store_true", help="a,b and b,a are two pairs (for all and random:K)")
    s.add_argument("--methods", default=",".join(METHODS), help=f"comma-separated (default: {','.join(METHODS)})")
    s.add_argument("--points", type=_points_or_auto, default=d.points,
                   help=f"points per contour, rounded up to D * 2**n (default: {d.points}); auto: as mrmorph morph chooses them")
    s.add_argument("--frames", type=int, default=d.frames, help=f"frames per morph (default: {d.frames})")
    s.add_argument("--coarse", type=int, default=d.coarse, help=f"coarse vertices (default: {d.coarse})")
    s.add_argument("--match", choices=MATCHES, default=d.match,
                   help=f"{d.match} (default), shift or elastic: see mrmorph morph --help")
    s.add_argument("--parts", choices=PARTS, default="largest",
                   help="largest (default) or all: every part and hole, see mrmorph morph --help; the rows then "
                        "count the rings and the frames where two rings meet")
    s.add_argument("--workers", type=int, help="processes on this machine (default: the number of cores)")
    s.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on a Dask distributed cluster, e.g. tcp://host:8786 (pip install -e '.[dask]')")
    s.add_argument("--sheets", action="store_true", help="also write a contact sheet per pair, one row per method")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no table")


def _report_parser(sub):
    """``mrmorph report``."""
    r = _command(
        sub,
        "report",
        help="rebuild the page of a sweep's results (RESULTS_DIR/report.html)",
        description="Write RESULTS_DIR/report.html from RESULTS_DIR/results.csv: the summary per method, the "
        "distributions of the figures, the worst pairs with their sheets, and every row in a table to sort and filter. "
        "mrmorph sweep writes it too; this rebuilds it, for example after several resumed runs. Open it in any browser: "
        "it needs no network.",
        epilog="examples:\n  mrmorph report results\n  mrmorph report results --figure self_intersecting_frames\n"
        "  xdg-open results/report.html",
    )
    r.add_argument("folder", metavar="RESULTS_DIR", help="a folder written by mrmorph sweep")
    r.add_argument("--figure", choices=SCATTER_FIGURES, default="area_deviation",
                   help="the figure the method-against-method scatter compares (default: area_deviation)")
    r.add_argument("-q", "--quiet", action="store_true", help="print nothing")


def _compare_parser(sub):
    """``mrmorph compare``."""

    c = _command(
        sub,
        "compare",
        help="compare two renders frame by frame (IoU of the foreground)",
        description="Compare A and B: two images, two GIF or MP4 files, or two folders of PNG frames. Prints, per "
        "frame, the IoU of the foreground masks and the largest pixel difference; exits 1 when a frame's IoU is below "
        "--tolerance or its largest difference above --pixel-tolerance (or the frame counts differ), 0 otherwise, "
        "2 on bad input.",
    )
    c.add_argument("a", metavar="A")
    c.add_argument("b", metavar="B")
    c.add_argument("--tolerance", type=float, default=0.99, metavar="IOU", help="smallest acceptable IoU (default: 0.99)")
    c.add_argument("--pixel-tolerance", type=int, default=16, metavar="LEVELS",
                   help="largest acceptable difference of a pixel value, 0 to 255 (default: 16)")
    c.add_argument("--diff", metavar="OUT.png", help="write the worst frame's difference: A only red, B only blue, both white")
    c.add_argument("-q", "--quiet", action="store_true", help="only the verdict line")


def _regress_parser(sub):
    """``mrmorph regress``."""

    r = _command(
        sub,
        "regress",
        help="render the cases of a TOML file and compare them with stored reference frames",
        description="Render every [[case]] of CASES.toml (images and morph options, paths relative to the file) to PNG "
        "frames and compare them with DIR/<case name>/. --update writes the references instead.",
    )
    r.add_argument("cases", metavar="CASES.toml")
    r.add_argument("--reference", required=True, metavar="DIR", help="folder of reference frames, one subfolder per case")
    r.add_argument("--update", action="store_true", help="(re)write the reference frames")
    r.add_argument("--tolerance", type=float, default=0.99, metavar="IOU", help="smallest acceptable IoU (default: 0.99)")
    r.add_argument("--pixel-tolerance", type=int, default=16, metavar="LEVELS",
                   help="largest acceptable difference of a pixel value, 0 to 255 (default: 16)")
    r.add_argument("-q", "--quiet", action="store_true", help="only the verdict lines")


def _run_morph(args):
    if not args.images and (getattr(args, "text", False) or getattr(args, "font", None)):
        raise InputError("--text and --font set the inputs as texts: give two or more, e.g. mrmorph morph A B --text")
    images = args.images or [str(p) for p in DEFAULT_PAIR]
    if len(images) == 1:
        raise InputError(f"{images[0]}: a morph needs a second input")
    options = {k: v for k, v in vars(args).items() if k in DEFAULTS.names()}
    options["progress"] = not args.quiet and sys.stderr.isatty()
    MorphOptions.check(images, args.output, **options)  # a refusal before anything heavy is loaded
    from .compose import morph_images

    summary = morph_images(images, args.output, **options)
    if not args.quiet:
        for note in summary["notes"]:
            print(f"mrmorph: note: {note}", file=sys.stderr)
        w, h = summary["size"]
        extra = "".join(f", {k} {options[k]}" for k in ("curves", "sheet") if options.get(k))
        print(
            f"wrote {summary['output']}: {summary['frames']} frames of {w}x{h}, {summary['points']} points, "
            f"method {summary['method']}, level {','.join(map(str, summary['levels']))}{extra}"
        )
    return 0


def _run_sweep(args):
    methods = [check_choice("method", m.strip()) for m in args.methods.split(",") if m.strip()]
    SweepOptions.check(points=args.points, frames=args.frames, coarse=args.coarse, match=args.match, parts=args.parts)
    if args.workers is not None:
        whole("workers", args.workers, 1)
    from .sweep import sweep  # a refusal of the options above is one line before anything heavy is loaded
    from .sweep.results import format_summary

    result = sweep(
        args.images, args.output, pairs=args.pairs, ordered=args.ordered, methods=methods, points=args.points, frames=args.frames,
        coarse=args.coarse, match=args.match, parts=args.parts, workers=args.workers, scheduler=args.scheduler,
        sheets=args.sheets, progress=not args.quiet and sys.stderr.isatty(),
    )
    if not args.quiet:
        failed = sum(r["status"] != "ok" for r in result["rows"])
        print(f"{result['pairs']} pairs: {len(result['rows'])} rows written ({failed} failed), {result['skipped']} already done")
        print(format_summary(result["summary"]))
        if result["report"] is not None:
            print(f"report: {result['report']} (open it in a browser; mrmorph report {args.output} rebuilds it)")
    return 0


def _run_report(args):
    from .sweep.page import build_page

    result = build_page(args.folder, figure=args.figure)
    if not args.quiet:
        note = f", {result['skipped']} line(s) of results.csv skipped (cut short or malformed)" if result["skipped"] else ""
        print(f"wrote {result['path']}: {result['rows']} rows, methods {', '.join(result['methods'])}{note}")
    return 0


def _run_compare(args):
    from .regress import compare, format_comparison

    result = compare(args.a, args.b, tolerance=args.tolerance, pixel_tolerance=args.pixel_tolerance, diff=args.diff)
    print(format_comparison(result, quiet=args.quiet))
    return 0 if result["passed"] else 1


def _run_regress(args):
    from .regress import regress

    results = regress(args.cases, args.reference, update=args.update, tolerance=args.tolerance,
                      pixel_tolerance=args.pixel_tolerance)
    for r in results:
        if not args.quiet or not r["passed"]:
            print(r["line"])
    return 0 if all(r["passed"] for r in results) else 1


#: The command's BLAS runs on one thread: its linear algebra is on 2 x 2 and D x D matrices, where a
#: pool of threads only costs (OpenBLAS starts one per core when numpy is imported, 0.3 s of CPU
#: here, and they spin after each call, taking the core the encoder needs). Set before numpy is
#: loaded; a value in the environment wins.
BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}


#: The C library's allocator gives every block this large and larger pages of its own, and takes them back
#: when the block is freed (glibc's M_MMAP_THRESHOLD, 128 KiB at start, raised as large blocks are freed). A
#: frame's arrays are megabytes each, so below this each would come in fresh pages to be faulted in and zeroed,
#: frame after frame: France to Germany's textured frames took 25 ms each at the threshold a run happened to have,
#: 13 at 64 MiB (scripts/bench_pipeline.py's pair). Freed memory up to twice this stays with the process for the
#: next frame (M_TRIM_THRESHOLD).
MMAP_THRESHOLD = 64 << 20


def tune_allocator():
    """Set :data:`MMAP_THRESHOLD` in glibc's allocator, where there is one (elsewhere nothing is done)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # another C library than glibc
        return
    mallopt(-3, MMAP_THRESHOLD)  # M_MMAP_THRESHOLD
    mallopt(-1, 2 * MMAP_THRESHOLD)  # M_TRIM_THRESHOLD


def main(argv=None):
    """The ``mrmorph`` command with the arguments ``argv`` (the process's by default): its exit status."""
    for name, value in BLAS_THREADS.items():
        os.environ.setdefault(name, value)
    tune_allocator()
    previous = signals.install()  # {} where the entry point (pipeline.__main__) installed them first
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0] not in SUBCOMMANDS and argv[0] not in ("-h", "--help", "--version")):
        argv.insert(0, "morph")
    command = None
    try:
        args = build_parser().parse_args(argv)
        command = args.command
        signals.hold(command in HELD)
        run = {"morph": _run_morph, "sweep": _run_sweep, "report": _run_report, "compare": _run_compare,
               "regress": _run_regress}[command]
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            code = run(args)
        signals.done()  # the outcome is known: a signal from now on comes too late to change it
        if not getattr(args, "quiet", False):
            for w in caught:
                print(f"mrmorph: warning: {one_line(w.message)}", file=sys.stderr)
        if signals.late() is not None:
            name = "SIGTERM" if signals.late() == signal.SIGTERM else "SIGINT"
            print(f"mrmorph: note: {name} came after the outputs began to be committed: they are whole", file=sys.stderr)
        return code
    except InputError as exc:
        signals.done()
        print(f"mrmorph: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        return stopped(exc, command=command)
    finally:
        signals.restore(previous)


#: The commands whose outputs are their result: once those are committed, no signal stops them.
HELD = ("morph", "report", "compare")


def stopped(exc, *, command):
    """Say that a signal stopped the run (one line): its exit status, 130 for SIGINT, 143 for SIGTERM."""
    what = "terminated" if isinstance(exc, signals.Terminated) else "interrupted"
    if command == "sweep":
        print(f"mrmorph: {what}; the rows written so far are kept: run the same command to resume", file=sys.stderr)
    elif command == "regress":
        print(f"mrmorph: {what}; the reference frames are as they were", file=sys.stderr)
    else:
        print(f"mrmorph: {what}; no output was written", file=sys.stderr)
    return signals.status(exc)


if __name__ == "__main__":
    sys.exit(main())
