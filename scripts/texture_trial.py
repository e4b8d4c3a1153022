"""Where the interior map of textured morphs folds: the Jacobian's sign and a checkerboard's cells, frame by frame.

For each pair (a star, a C and a hand-drawn spiral each to a circle, a thin limb turning by 90
degrees, a spring to a frog, camel to horse, France to Germany), the morph's frames and their maps
to both pictures (as :func:`pipeline.texture.choose_maps` chooses them, or with ``--map`` the
composed mean value maps or the maps through the disk); in each frame, inside the frame's
silhouette eroded by 2 px:

* source (target) map folded: the share of pixels where that map's Jacobian is not positive, in
  the worst frame where that picture's weight is above 0 (the source's is 1 - t, the target's t);
* folded and seen: the share of pixels (and their number) where a folded map still has a weight above 0.02
  once :func:`pipeline.texture.fold_weights` gave the other picture the places where one map folds;
* torn cells: checkerboard cells (14 px, one colour each, :func:`pipeline.testing.checkerboard`; cell k
  from 14 k - 1/2 to 14 (k + 1) - 1/2, as pixel i covers i - 1/2 to i + 1/2) of the picture seen most at each pixel
  that show in more pieces (8-connected, of 4 px and up) than in their own picture, where the
  outline may cut a cell already -- a folded map shows a cell twice;
* torn, joined beyond the edge: the same, a cell's pieces in the frame joined through pixels up
  to 2 px beyond its silhouette (the frame's outline cuts a cell where the picture's does not, and
  the piece beyond comes back), against its pieces within its own picture (two parts of a shape
  close in the picture part in the frames, and a cell across the gap between them was in two
  pieces already);
* torn in either picture where it weighs 1/4 or more: each picture's cells under its own map, in
  the frames where its weight (1 - t, t) is at least 1/4 (a picture faint in the cross-dissolve is
  seen too), joined beyond the edge likewise, the source's and the target's worst frames apart
  ("source / target"); the fold weights do not enter (the column before counts their patches).
* the morph's path and its crushed runs: ``mr`` or ``flow`` (:attr:`pipeline.MRMorph.path`: the robust
  morph sends a pair whose multiresolution morph would cross itself through curve-shortening flow,
  whose vertices gather where coils and thin parts retract, :mod:`pipeline.flow`), and the longest
  run of consecutive edges of a frame shorter than a tenth of the shorter of the two pictures' own
  (the worst frame's): a stretch of both pictures' outlines that the frame holds in a spot, where
  a map exact at the outline must crush what lies along it.
* torn as drawn: the checkerboards drawn as the frames are (:func:`pipeline.warp.sample`, where a
  pixel spans more than 2 of a picture's, the mean of what it spans), each pixel showing the cell of
  the picture seen most there (:func:`pipeline.testing.shows`) when its colour is that cell's own
  (within 6 levels) or mostly that cell's (nearer to it than to its 8 neighbours'), joined beyond
  the edge, three ways: the cells seen (4 px of their own colour in a piece), their pieces joined
  through the cell's pixels; the same joined only through pixels mostly its colour (the reading
  README takes); and any piece of 4 px mostly its colour, seen or not (a sliver thinner than a pixel,
  its pixels a blend). ``--plain`` draws them without the pyramids, each pixel one bilinear read.

All figures are the worst frame's, on a canvas a quarter larger on each side than the pictures (a
cell the canvas cut would count as torn).

Run: ``python scripts/texture_trial.py [--frames 21] [--points 1536] [--map auto|disk|mvc] [--only spiral] [--plain]``.
"""

import argparse
import io
import sys
import tarfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import cv2  # noqa: E402

import pipeline  # noqa: E402
from pipeline.contour import largest_contour  # noqa: E402
from pipeline.geometry import cyclic_next  # noqa: E402
from pipeline.harmonic import DiskMaps  # noqa: E402
from pipeline.images import mask_from_pixels, read_mask  # noqa: E402
from pipeline.methods import morpher  # noqa: E402
from pipeline.render import Canvas, rasterize  # noqa: E402
from pipeline.testing import APART, cell_pieces, checkerboard, drawn_cells, picture_pieces, torn_cells  # noqa: E402
from pipeline.texture import GRID, LARGE, TIMES, TransitionMaps, choose_maps, frame_maps  # noqa: E402
from pipeline.warp import pyramid  # noqa: E402

SIDE = 512


def _polygon_mask(points):
    mask = np.zeros((SIDE, SIDE), np.uint8)
    cv2.fillPoly(mask, [np.round(np.asarray(points) * 16).astype(np.int32)], 1, shift=4)
    return mask.astype(bool)


def star_mask():
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    r = 150 * (1 + 0.45 * np.cos(5 * t))
    return _polygon_mask(np.c_[256 + r * np.cos(t), 256 + r * np.sin(t)])


def c_mask():
    mask = np.zeros((SIDE, SIDE), np.uint8)
    cv2.ellipse(mask, (256, 256), (170, 170), 0, 40, 320, 1, thickness=60)
    return mask.astype(bool)


def circle_mask():
    mask = np.zeros((SIDE, SIDE), np.uint8)
    cv2.circle(mask, (256, 256), 150, 1, -1)
    return mask.astype(bool)


def limb_mask(angle):
    """A disc with a limb 10 px wide and 150 px long, at ``angle`` degrees."""
    mask = np.zeros((SIDE, SIDE), np.uint8)
    cv2.circle(mask, (200, 300), 90, 1, -1)
    a = np.radians(angle)
    tip = (int(200 + 230 * np.cos(a)), int(300 - 230 * np.sin(a)))
    cv2.line(mask, (200, 300), tip, 1, thickness=10)
    return mask.astype(bool)


def archive_mask(stem):
    import imageio.v3 as iio

    with tarfile.open(ROOT / "data" / "mpeg7" / "full.tar.gz") as tar:
        data = tar.extractfile(f"MPEG7_CE-Shape-1/{stem}.gif").read()
    return mask_from_pixels(iio.imread(io.BytesIO(data), index=0))


def pairs():
    data = ROOT / "data"
    return {
        "star to circle": (star_mask(), circle_mask()),
        "C to circle": (c_mask(), circle_mask()),
        "spiral to circle": (read_mask(data / "drawn" / "spiral.png"), read_mask(data / "drawn" / "circle.png")),
        "thin limb turning 90 degrees": (limb_mask(0), limb_mask(90)),
        "spring to frog": (archive_mask("spring-1"), archive_mask("frog-1")),
        "camel to horse": (read_mask(data / "mpeg7" / "camel-1.png"), read_mask(data / "mpeg7" / "horse-1.png")),
        "France to Germany": (read_mask(data / "maps" / "france.png"), read_mask(data / "maps" / "germany.png")),
    }


def _common(a, b):
    """Both masks on one canvas (the larger of each side, and a quarter of it on each side: a frame between them may
    reach beyond both, and a cell the canvas cut would count as torn), at the same place."""
    h, w = max(a.shape[0], b.shape[0]), max(a.shape[1], b.shape[1])
    pad = max(h, w) // 4
    out = []
    for m in (a, b):
        big = np.zeros((h + 2 * pad, w + 2 * pad), bool)
        big[pad : pad + m.shape[0], pad : pad + m.shape[1]] = m
        out.append(big)
    return out


def jacobian(m):
    m = m.astype(np.float64)
    return (np.gradient(m[..., 0], axis=1) * np.gradient(m[..., 1], axis=0)
            - np.gradient(m[..., 0], axis=0) * np.gradient(m[..., 1], axis=1))


def torn(mapping, inside, baseline, domain=None, joined=None, counted=None):
    """How many cells are seen in more pieces than in their own picture (``baseline``,
    :func:`pipeline.testing.cell_pieces`)."""
    return len(torn_cells(cell_pieces(mapping, inside, domain=domain, joined=joined, counted=counted), baseline))


def edge_lengths(ring):
    """The length of each edge of a ring (n, 2), edge k from vertex k to k + 1: (n,)."""
    return np.linalg.norm(cyclic_next(ring) - ring, axis=-1)


def crushed_run(frame, shortest):
    """The longest run of consecutive edges of ``frame`` shorter than a tenth of ``shortest`` (the shorter of the two
    pictures' edges, edge by edge), around the ring."""
    short = edge_lengths(frame) < 0.1 * shortest
    if short.all():
        return len(short)
    short = np.roll(short, -int(np.flatnonzero(~short)[0]))  # starts with a long edge: no run wraps round
    ends = np.flatnonzero(np.diff(np.r_[0, short.astype(np.int8), 0]))
    return int((ends[1::2] - ends[::2]).max()) if len(ends) else 0


def trial(name, a, b, frames, *, match="minx", points=1536, kind=choose_maps, plain=False):
    a, b = _common(a, b)
    src = pipeline.resample(largest_contour(a), points)
    tgt = pipeline.correspond(src, pipeline.resample(largest_contour(b), points), match=match)
    morph = morpher("mr", src, tgt)  # pipeline.morph's, kept: its frames, then its path
    maps = kind(morph.frames(TIMES))
    h, w = a.shape
    canvas = Canvas(w, h)
    worst = {"map": [0.0, 0.0], "seen": 0.0, "torn": 0, "joined": 0, "each": [0, 0], "run": 0, "drawn": [0, 0, 0], "seen px": 0}
    boards = [checkerboard((h, w), seed=seed) for seed in (1, 2)]
    boards = [([pic] if plain else pyramid(pic), colours) for pic, colours in boards]
    shortest = np.minimum(edge_lengths(src), edge_lengths(tgt))
    identity = np.stack(np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32)), axis=-1)
    erode = np.ones((5, 5), np.uint8)
    own = [cell_pieces(identity, cv2.erode(m.astype(np.uint8), erode).astype(bool)) for m in (a, b)]
    baseline = picture_pieces(a, b)  # the pieces the pictures' own outlines cut the cells into
    times = np.linspace(0, 1, frames)
    for t, f in zip(times, morph.frames(times)):
        worst["run"] = max(worst["run"], crushed_run(f, shortest))
        cov = rasterize(f, canvas)
        inside = cv2.erode((cov > 127).astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
        box = cv2.boundingRect(cov)
        grid = 2 * GRID if max(box[2], box[3]) >= LARGE else GRID  # as pipeline.texture.textured chooses it
        s, g, weight, wide = frame_maps(maps, f, t, (0, 0, w, h), canvas.affine, weights=True, grid=grid,
                                        coverage=cov, wide=True)
        weight = np.full((h, w), 1 - t, np.float32) if weight is None else weight
        seen = np.zeros((h, w), bool)
        for side, (m, wt) in enumerate(((s, weight), (g, 1 - weight))):
            bad = inside & (jacobian(m) <= 0)
            if (1 - t if side == 0 else t) > 0:
                worst["map"][side] = max(worst["map"][side], 100 * float(bad[inside].mean()))
            seen |= bad & (wt > 0.02)
        worst["seen"] = max(worst["seen"], 100 * float(seen[inside].mean()))
        worst["seen px"] = max(worst["seen px"], int(seen[inside].sum()))
        dominant = np.where((weight >= 0.5)[..., None], s, g + APART)  # the target's cells apart from the source's
        worst["torn"] = max(worst["torn"], torn(dominant, inside, baseline))
        beyond = cv2.dilate((cov > 0).astype(np.uint8), erode) > 0  # the silhouette and 2 px beyond it
        worst["joined"] = max(worst["joined"], torn(dominant, inside, baseline, beyond))
        d = drawn_cells(s, g, weight, cov, boards, wide=wide)  # as pipeline.texture's _mix draws them
        for k, (joined, counted) in enumerate(((None, d.pure), (d.mostly, d.pure), (d.mostly, d.mostly))):
            worst["drawn"][k] = max(worst["drawn"][k], torn(d.mapping, d.inside, baseline, d.beyond, joined, counted))
        for side, m in enumerate((s, g)):
            if (1 - t if side == 0 else t) >= 0.25:
                worst["each"][side] = max(worst["each"][side], torn(m, inside, own[side], beyond))
    m = worst["map"]
    kind_name = "disk" if isinstance(maps, DiskMaps) else "composed"
    print(f"| {name} | {match} | {kind_name} | {m[0]:.2f} | {m[1]:.2f} | {worst['seen']:.2f} ({worst['seen px']} px) "
          f"| {worst['torn']} "
          f"| {worst['joined']} | {worst['each'][0]} / {worst['each'][1]} | {morph.path} "
          f"| {worst['run']} | {' / '.join(map(str, worst['drawn']))} |", flush=True)


KINDS = {"auto": choose_maps, "disk": lambda keys: DiskMaps(keys[[0, -1]], TIMES[[0, -1]]),
         "mvc": lambda keys: TransitionMaps(keys, TIMES)}
MATCH = {"thin limb turning 90 degrees": "shift"}  # minx slides the limb's root along the disc instead of turning it


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=21)
    ap.add_argument("--only", help="run the pairs whose name holds this")
    ap.add_argument("--points", type=int, default=1536, help="the contours' points (default 1536)")
    ap.add_argument("--map", choices=("auto", "disk", "mvc"), default="auto",
                    help="the interior map: as the command chooses it (pipeline.texture.choose_maps, the default), "
                         "through the disk (pipeline.harmonic) or the composed mean value maps")
    ap.add_argument("--plain", action="store_true",
                    help="draw the checkerboards without their pyramids (every pixel one bilinear read, as before)")
    args = ap.parse_args()
    print("| pair | --match | map | source map folded (%) | target map folded (%) | folded and seen (%) | torn cells "
          "| torn, joined beyond the edge | torn in either picture where it weighs 1/4 or more | path | longest crushed run "
          "| torn as drawn, joined beyond the edge (seen: through the cell's pixels / through pixels mostly its colour / "
          "any piece mostly its colour) |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---|---:|---:|")
    for name, (a, b) in pairs().items():
        if args.only is None or args.only.lower() in name.lower():
            trial(name, a, b, args.frames, match=MATCH.get(name, "minx"), points=args.points, kind=KINDS[args.map],
                  plain=args.plain)


if __name__ == "__main__":
    main()
