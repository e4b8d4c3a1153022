"""Reproduce the paper's figures from data/ as PNG files in data/figures/, and the sweep table.

    python scripts/paper_figures.py [--skip-sweep]

* Figure 4: a keyframe sequence of three MPEG-7 animals at 1536 points (camel, elephant, horse;
  the paper's crocodile, hedgehog and sea horse are not in the data set).
* Figure 5: France to Germany at 8192 points (4 coarse vertices), at the paper's levels
  n = 13, 10, 8, 6, 4, i.e. 2**n points, one row each.
* Figures 6 and 9: the same pair, France to Germany, and MPEG-7 horse-1 to horse-2 (the paper's
  own pairs are not in the data set; the horses show every failure the paper names), at 768
  points, by mr, intrinsic (open chains, not closed), intrinsic with affine closing and with
  edge tweaking, one row each; self-intersecting frames are drawn in red.
* Matchings: horse-1 and a copy of it turned by 90 degrees, and horse-1 to horse-2, each morphed
  after ``--match minx``, ``shift`` and ``elastic`` (pipeline.correspond), one row each.
* Shapes of several rings (``--parts all``, ``--match elastic``): A to B, Italy to Japan, i to j
  (data/parts), one row each.
* SVG in, SVG out: data/svg/ring.svg to star.svg (``--match elastic``, level 6, 40 frames) as an animated SVG
  (data/figures/vector.svg) with its contact sheet (vector.png).
* Textured: data/pictures/camel_chelsea.png to horse_coffee.png with ``--texture`` (61 frames, its
  contact sheet of six: data/figures/texture.png; the pictures are scripts/texture_pictures.py's).
* The table: ``mrmorph sweep`` over the 45 consecutive pairs of the 46 images of data/ by every
  method, written to data/figures/sweep/ (results.csv, summary.json) and printed.
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np

import pipeline
from pipeline.crossings import self_intersecting
from pipeline.render import LABEL_HEIGHT, contact_sheet, fit_canvas, rasterize
from pipeline.sweep import sweep
from pipeline.sweep.results import format_summary
from pipeline.writers.png import write_png

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "data"
OUT = DATA / "figures"
WHITE, RED = np.array([255, 255, 255], np.uint8), np.array([230, 40, 40], np.uint8)


def _canvas(frames, height):
    pts = np.concatenate([f.reshape(-1, 2) for f in frames])
    c = fit_canvas(pts.min(axis=0), pts.max(axis=0))
    return c.resized((max(8, int(height * c.width / c.height)), height))


def _colour_rows(rows, colours, labels):
    """Coverage rows -> one RGB sheet; colours[r][k] is the colour of cell k of row r (and its label's)."""
    gap = 6
    sheet = contact_sheet(rows, gap=gap, labels=labels).astype(np.float64) / 255
    rgb = np.zeros(sheet.shape + (3,), np.float64)
    h, w = rows[0][0].shape
    h += LABEL_HEIGHT
    for r, row in enumerate(rows):
        for k in range(len(row)):
            y, x = r * (h + gap), k * (w + gap)
            rgb[y : y + h, x : x + w] = sheet[y : y + h, x : x + w, None] * colours[r][k]
    return np.round(rgb).astype(np.uint8)


def figure4(k=11, height=200):
    names = ["camel-1", "elephant-1", "horse-1"]
    keys = [pipeline.load_contour(DATA / "mpeg7" / f"{n}.png", points=1536) for n in names]
    frames = pipeline.morph_sequence(keys, 50)
    pick = np.linspace(0, len(frames) - 1, k).round().astype(int)
    canvas = _canvas(frames[pick], height)
    row = [rasterize(frames[i], canvas) for i in pick]
    t = np.linspace(0, 1, len(frames))
    write_png(OUT / "figure4_sequence.png", _colour_rows([row], [[WHITE] * k], [[f"mr t={t[i]:.2f}" for i in pick]]))
    return "figure4_sequence.png"


def figure5(k=6, height=170):
    src = pipeline.load_contour(DATA / "maps" / "france.png", points=8192, coarse=4)
    tgt = pipeline.load_contour(DATA / "maps" / "germany.png", points=8192, coarse=4)
    m = pipeline.MRMorph(src, tgt, coarse=4)
    t = np.linspace(0, 1, k)
    levels = [11, 8, 6, 4, 2]  # 4 * 2**j points = 2**13, 2**10, 2**8, 2**6, 2**4: the paper's n
    rows_frames = [m.frames(t, level=lv) for lv in levels]
    canvas = _canvas(rows_frames[0], height)
    rows = [[rasterize(f, canvas, outline=True, thickness=1.5) for f in frames] for frames in rows_frames]
    labels = [[f"mr level {lv} t={x:.2f}" for x in t] for lv in levels]
    write_png(OUT / "figure5_levels.png", _colour_rows(rows, [[WHITE] * k] * len(rows), labels))
    return "figure5_levels.png"


def figure6_9(pair, name, k=8, height=170, points=768):
    src = pipeline.load_contour(pair[0], points=points)
    tgt = pipeline.load_contour(pair[1], points=points)
    t = np.linspace(0, 1, k)
    methods = ["mr", "intrinsic", "intrinsic-affine", "intrinsic-tweak"]
    per = {m: pipeline.morph(src, tgt, t, method=m) for m in methods}
    canvas = _canvas([per["mr"], per["intrinsic-affine"]], height)
    rows, colours, counts = [], [], {}
    for m in methods:
        closed = pipeline.METHODS[m].closed
        bad = self_intersecting(per[m], closed=closed)
        counts[m] = int(bad.sum())
        rows.append([rasterize(f, canvas, outline=True, thickness=1.5, closed=closed) for f in per[m]])
        colours.append([RED if b else WHITE for b in bad])
    write_png(OUT / name, _colour_rows(rows, colours, [[f"{m} t={x:.2f}" for x in t] for m in methods]))
    return name, counts


def figure_matching(k=6, height=150):
    from PIL import Image

    from pipeline.shapes import prepare_shapes

    horse = DATA / "mpeg7" / "horse-1.png"
    with tempfile.TemporaryDirectory() as tmp:
        turned = Path(tmp) / "horse-1-turned.png"
        with Image.open(horse) as im:
            im.convert("L").rotate(90, expand=True).save(turned)
        rows = []
        for pair in ((horse, turned), (horse, DATA / "mpeg7" / "horse-2.png")):
            per_match = []
            for match in pipeline.MATCHES:
                shapes, _ = prepare_shapes(pair, points=1536, match=match)
                per_match.append(pipeline.morph(shapes[0].points, shapes[1].points, np.linspace(0, 1, k)))
            canvas = _canvas(per_match, height)
            rows += [[rasterize(f, canvas, outline=True, thickness=1.5) for f in frames] for frames in per_match]
    t = np.linspace(0, 1, k)
    labels = [[f"{name} {match} t={x:.2f}" for x in t] for name in ("turned", "horse-2") for match in pipeline.MATCHES]
    write_png(OUT / "matching.png", _colour_rows(rows, [[WHITE] * k] * len(rows), labels))
    return "matching.png"


def figure_parts(k=6, height=170):
    from pipeline.shapes import prepare_shapes

    parts = DATA / "parts"
    pairs = [("A -> B", parts / "glyphs" / "upper_A.png", parts / "glyphs" / "upper_B.png"),
             ("Italy -> Japan", parts / "maps" / "italy.png", parts / "maps" / "japan.png"),
             ("i -> j", parts / "glyphs" / "i.png", parts / "glyphs" / "j.png")]
    t = np.linspace(0, 1, k)
    rows, labels = [], []
    for name, a, b in pairs:
        shapes, _ = prepare_shapes([a, b], parts="all")
        m = pipeline.PartsMorph(shapes[0].rings, shapes[1].rings, match="elastic", times=np.linspace(0, 1, 61))
        frames = m.frames(t)
        canvas = _canvas([frames], height)
        rows.append([rasterize(f, canvas, rings=m.layout()) for f in frames])
        labels.append([f"{name} t={x:.2f}" for x in t])
    width = max(r[0].shape[1] for r in rows)  # rows of one width: each cell padded to the widest
    rows = [[np.pad(c, ((0, 0), (0, width - c.shape[1]))) for c in r] for r in rows]
    write_png(OUT / "parts.png", _colour_rows(rows, [[WHITE] * k] * len(rows), labels))
    return "parts.png"


def figure_vector():
    """SVG in, SVG out: data/svg/ring.svg to star.svg as an animated SVG, and its contact sheet."""
    from pipeline import morph_images

    a, b = DATA / "svg" / "ring.svg", DATA / "svg" / "star.svg"
    morph_images([a, b], OUT / "vector.svg", match="elastic", level=6, frames=40, color="#1d4ed8", background="white",
                 sheet=OUT / "vector.png", sheet_frames=6)
    return "vector.svg, vector.png"


def figure_texture():
    """Textured: the camel cut out of a photograph of a cat into the horse cut out of a cup of coffee."""

    from pipeline import morph_images

    a, b = DATA / "pictures" / "camel_chelsea.png", DATA / "pictures" / "horse_coffee.png"
    with tempfile.TemporaryDirectory() as folder:
        morph_images([a, b], Path(folder) / "texture.mp4", texture=True, frames=60, sheet=OUT / "texture.png",
                     sheet_frames=6)
    return "texture.png"


def figure_texture_spiral():
    """The spiral to the circle, checkered, at t = 0.25, 0.5, 0.75: through the composed mean value maps (top row) and
    through the disk (bottom), the pixels where the source's map folds red."""
    import cv2

    from pipeline.contour import largest_contour
    from pipeline.harmonic import DiskMaps
    from pipeline.images import read_mask
    from pipeline.render import Canvas
    from pipeline.texture import TIMES, TransitionMaps, frame_maps

    masks = [read_mask(DATA / "drawn" / f"{name}.png") for name in ("spiral", "circle")]
    src = pipeline.resample(largest_contour(masks[0]), 1536)
    tgt = pipeline.correspond(src, pipeline.resample(largest_contour(masks[1]), 1536))
    keys = pipeline.morph(src, tgt, TIMES)
    h, w = masks[0].shape
    canvas = Canvas(w, h)
    rows = []
    for maps in (TransitionMaps(keys, TIMES), DiskMaps(keys[[0, -1]], TIMES[[0, -1]])):
        row = []
        for t in (0.25, 0.5, 0.75):
            f = pipeline.morph(src, tgt, np.array([t]))[0]
            s, _ = frame_maps(maps, f, t, (0, 0, w, h), canvas.affine)
            cover = rasterize(f, canvas) > 127
            m = s.astype(np.float64)
            jac = (np.gradient(m[..., 0], axis=1) * np.gradient(m[..., 1], axis=0)
                   - np.gradient(m[..., 0], axis=0) * np.gradient(m[..., 1], axis=1))
            cell = (np.floor(s[..., 0] / 14) + np.floor(s[..., 1] / 14)) % 2 == 1
            img = np.zeros((h, w, 3), np.uint8)
            img[cover] = (40, 40, 40)
            img[cover & cell] = (230, 200, 60)
            img[cover & (jac <= 0)] = (255, 0, 0)
            row.append(cv2.resize(img, (w // 2, h // 2), interpolation=cv2.INTER_AREA))
        rows.append(np.hstack(row))
    write_png(OUT / "texture_spiral.png", np.vstack(rows))
    return "texture_spiral.png"


def sweep_table():
    images = sorted((DATA / "maps").glob("*.png")) + sorted((DATA / "mpeg7").glob("*.png"))
    for old in ("results.csv", "summary.json"):  # a fresh sweep, not a resumed one
        (OUT / "sweep" / old).unlink(missing_ok=True)
    result = sweep(images, OUT / "sweep", pairs="consecutive", points=768, frames=101, workers=None)
    return format_summary(result["summary"]), result["pairs"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--skip-sweep", action="store_true", help="only the figures")
    args = ap.parse_args()
    OUT.mkdir(exist_ok=True)
    print("wrote", figure4())
    print("wrote", figure5())
    print("wrote", figure_matching())
    print("wrote", figure_parts())
    print("wrote", figure_vector())
    print("wrote", figure_texture())
    print("wrote", figure_texture_spiral())
    for pair, name in (((DATA / "maps" / "france.png", DATA / "maps" / "germany.png"), "figure6_9_france_germany.png"),
                       ((DATA / "mpeg7" / "horse-1.png", DATA / "mpeg7" / "horse-2.png"), "figure6_9_methods.png")):
        name, counts = figure6_9(pair, name)
        print("wrote", name, "self-intersecting frames of 8:", counts)
    if not args.skip_sweep:
        table, pairs = sweep_table()
        print(f"\nmrmorph sweep over the {pairs} consecutive pairs of data/ (768 points, 101 frames):\n")
        print(table)


if __name__ == "__main__":
    main()
