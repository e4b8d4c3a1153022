"""Time and memory of the whole pipeline against the encoder alone on the same frames, in the same run.

    python scripts/bench_pipeline.py [--frames 120] [--memory-frames 2000] [--repeat 3]
    python scripts/bench_pipeline.py --presets      # x264 presets and crf on the same frames: time, size, PSNR
    python scripts/bench_pipeline.py --texture      # textured morphs (--texture): the warp per frame, the command

France to Germany at 8192 points with 4 coarse vertices (``--points 8192 --coarse 4``), 120
frames at 1024 x 1024, to MP4 (x264 at the default preset and crf) and to GIF. Each measurement
runs in a fresh Python process, best of ``--repeat``:

* ``pipeline``: the ``mrmorph`` command's own code, ``pipeline.cli.main`` with the command's
  arguments, in a process whose libraries are imported first, as the encoder's are: reading,
  contours, morph, rendering, encoding, writing; and its seconds per stage (the encoders run in
  their own processes beside the rendering, so stages overlap);
* ``command``: the whole ``mrmorph`` command (its console script) in a fresh interpreter, its start and imports
  included (a fixed cost, whatever the number of frames), with the package's bytecode caches, as installed;
* ``encoder alone``: the very same frames, decoded beforehand from the pipeline's own PNG frames
  into memory, encoded the way a user would without this project, with the same settings: raw
  ``imageio_ffmpeg.write_frames`` (gray frames, libx264 with the same preset and crf, yuv420p) for
  MP4, and Pillow's ``Image.save(save_all=True)`` of palette images (same palette, same frame
  delays) for GIF. Only the encoding is timed.

The ratios are pipeline / encoder alone (the warm one) and command / encoder alone (the whole one).
Then one long run (``--memory-frames``) of each format checks that peak memory does not grow with
the number of frames, and the default run (``mrmorph`` with no arguments: France to Germany, 6144
points, 61 frames to GIF) is timed with each ``--match``. Prints Markdown tables.
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAIR = [str(ROOT / "data" / "maps" / "france.png"), str(ROOT / "data" / "maps" / "germany.png")]
ARGS = ["--points", "8192", "--coarse", "4"]
#: The command as a user runs it: the console script beside this interpreter (python -m pipeline otherwise).
MRMORPH = ([str(Path(sys.executable).with_name("mrmorph"))] if Path(sys.executable).with_name("mrmorph").exists()
           else [sys.executable, "-m", "pipeline"])


def _warm():
    """Import what the command loads (the encoder's child imports its own libraries too)."""
    import cv2  # noqa: F401
    import PIL.Image  # noqa: F401
    from PIL import GifImagePlugin, PngImagePlugin  # noqa: F401

    import pipeline.compose  # noqa: F401
    import pipeline.crossings  # noqa: F401 - shapely, for the robust morph's check
    import pipeline.writers.gif  # noqa: F401
    import pipeline.writers.mp4  # noqa: F401


def child(kind, fmt, frames, out):
    import numpy as np

    import pipeline

    if kind == "pipeline":  # the command's own code, pipeline.cli.main, with the command's arguments
        _warm()
        import pipeline.cli
        import pipeline.compose

        kept, morph_images = {}, pipeline.compose.morph_images

        def keeping(*args, **kwargs):  # morph_images as the command calls it, its result kept for the stages
            kept.update(morph_images(*args, **kwargs))
            return kept

        pipeline.compose.morph_images = keeping
        start = time.perf_counter()
        code = pipeline.cli.main([*PAIR, "-q", "-o", out, "--frames", str(frames - 1), *ARGS])
        result = {"wall": time.perf_counter() - start, "seconds": kept["seconds"], "frames": kept["frames"]}
        assert code == 0, code
    else:  # the encoder alone on the frames of the pipeline's own PNG output, decoded into memory first
        import imageio.v3 as iio

        images = [iio.imread(p)[..., 0].copy() for p in sorted(Path(kind).glob("frame_*.png"))]
        h, w = images[0].shape
        if fmt == "mp4":
            import imageio_ffmpeg

            from pipeline.options import MP4_CRF, MP4_PRESET

            start = time.perf_counter()
            writer = imageio_ffmpeg.write_frames(out, (w, h), fps=30, codec="libx264", pix_fmt_in="gray",
                                                 pix_fmt_out="yuv420p", macro_block_size=1, ffmpeg_log_level="error",
                                                 output_params=["-preset", MP4_PRESET, "-crf", str(MP4_CRF)])
            writer.send(None)
            for im in images:
                writer.send(im)
            writer.close()
        else:
            from PIL import Image

            from pipeline.writers.gif import gif_delays

            palette = np.repeat(np.arange(256, dtype=np.uint8), 3).tobytes()
            start = time.perf_counter()
            pictures = []
            for im in images:
                p = Image.frombytes("P", (w, h), im.tobytes())
                p.putpalette(palette)
                pictures.append(p)
            durations = [10 * d for d in gif_delays(len(pictures), 30)]
            pictures[0].save(out, save_all=True, append_images=pictures[1:], duration=durations, loop=0, optimize=False)
        result = {"wall": time.perf_counter() - start, "frames": len(images)}
    result["rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    result["children_rss_mb"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    result["bytes"] = Path(out).stat().st_size
    print(json.dumps(result))


def run(kind, fmt, frames, folder):
    out = str(Path(folder) / f"bench.{fmt}")
    p = subprocess.run([sys.executable, __file__, "--child", kind, fmt, str(frames), out],
                       capture_output=True, text=True, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def presets(frames, settings=(("ultrafast", 18), ("superfast", 18), ("superfast", 20), ("veryfast", 14), ("veryfast", 16),
                               ("veryfast", 18), ("faster", 16), ("medium", 16), ("medium", 10))):
    """x264 on the pipeline's own frames (gray, 1024x1024): wall and CPU seconds, size, PSNR, 99.99th percentile error."""
    import os

    import imageio.v3 as iio
    import imageio_ffmpeg
    import numpy as np

    with tempfile.TemporaryDirectory() as folder:
        subprocess.run([sys.executable, "-m", "pipeline", *PAIR, "-q", "-o", f"{folder}/frames", "--frames", str(frames - 1),
                        *ARGS], check=True)
        images = np.stack([iio.imread(p)[..., 0] for p in sorted(Path(folder, "frames").glob("*.png"))])
        h, w = images.shape[1:]
        exe = imageio_ffmpeg.get_ffmpeg_exe()
        print(f"x264 on the {len(images)} frames of France to Germany ({w}x{h}, gray in, yuv420p out), best of 2\n")
        print("| preset | crf | wall (s) | CPU (s) | MB | PSNR (dB) | 99.99th percentile error |")
        print("|---|---|---|---|---|---|---|")
        for preset, crf in settings:
            out = f"{folder}/{preset}-{crf}.mp4"
            cmd = [exe, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "gray", "-s", f"{w}x{h}", "-framerate", "30",
                   "-i", "-", "-c:v", "libx264", "-preset", preset, "-crf", str(crf), "-pix_fmt", "yuv420p", out]
            runs = []
            for _ in range(2):
                start, before = time.perf_counter(), os.times()
                subprocess.run(cmd, input=images.tobytes(), check=True)
                after = os.times()
                runs.append((time.perf_counter() - start, after.children_user - before.children_user
                             + after.children_system - before.children_system))
            wall, cpu = min(runs)
            back = subprocess.run([exe, "-v", "error", "-i", out, "-f", "rawvideo", "-pix_fmt", "gray", "-"], capture_output=True)
            back = np.frombuffer(back.stdout, np.uint8).reshape(images.shape).astype(float)
            error = np.abs(back - images)
            psnr = 10 * np.log10(255**2 / np.mean(error**2))
            print(f"| {preset} | {crf} | {wall:.2f} | {cpu:.2f} | {Path(out).stat().st_size / 1e6:.2f} | {psnr:.1f} "
                  f"| {np.percentile(error, 99.99):.0f} |")


def _pictures(folder):
    """France and Germany cut out of two public-domain photographs of scikit-image's data (the Hubble Deep Field,
    NASA; the astronaut Eileen Collins, NASA) as scripts/texture_pictures.py cuts its pictures: the textured pair."""
    import skimage.data
    from PIL import Image
    from texture_pictures import cut_out  # beside this script

    from pipeline.images import read_mask

    out = []
    for path, photo in zip(PAIR, (skimage.data.hubble_deep_field(), skimage.data.astronaut())):
        target = Path(folder) / (Path(path).stem + "_picture.png")
        Image.fromarray(cut_out(read_mask(path), photo[..., :3]), "RGBA").save(target)
        out.append(str(target))
    return out


def texture_child(pictures, frames):
    """The warp alone, in this process: every frame's textured picture (pipeline.texture.Texture, its maps' set-up
    included) from the frames and silhouettes the command draws; and the floor a user has without us on the very same
    frames: OpenCV warping both pictures by maps given in full (cv2.remap) and cross-dissolving (cv2.addWeighted)."""
    import cv2
    import numpy as np

    from pipeline.cli import tune_allocator
    from pipeline.images import read_picture
    from pipeline.options import MorphOptions
    from pipeline.plan import plan_morph
    from pipeline.render import choose_canvas, rasterize
    from pipeline.shapes import prepare_shapes
    from pipeline.stopwatch import Stopwatch
    from pipeline.texture import Texture, frame_maps

    tune_allocator()  # as the command does
    o = MorphOptions.check(pictures, None, points=8192, coarse=4, frames=frames - 1)
    watch = Stopwatch()
    shapes, _ = prepare_shapes(pictures, points=o.points, coarse=o.coarse, watch=watch)
    plan = plan_morph(shapes, o, watch=watch)
    canvas, _ = choose_canvas([s.image_shape for s in shapes], np.full(2, np.inf), np.full(2, -np.inf))
    pics = [read_picture(p) for p in pictures]
    frames_ = plan.frames(0, plan.t)
    covers = [rasterize(f, canvas) for f in frames_]
    from concurrent.futures import ThreadPoolExecutor

    from pipeline.harmonic import DiskMaps
    from pipeline.stream import DRAWING
    from pipeline.texture import TIMES, textured

    def timed(setup, draw, threads):  # seconds of setup() and of draw(k, made) for every frame, in order
        start = time.perf_counter()
        made = setup()
        if threads == 1:
            for k in range(len(frames_)):
                draw(k, made)
        else:  # as the command draws them (pipeline.stream.draw)
            with ThreadPoolExecutor(threads) as pool:
                list(pool.map(lambda k: draw(k, made), range(len(frames_))))
        return time.perf_counter() - start

    def texture():
        tex = Texture(plan, pics)
        tex.prepare(0, 1)
        return tex

    def disk():  # the same frames through the disk, as a transition whose composed maps fold goes
        keys = plan.level_views(plan.frames(0, TIMES))[0]
        return DiskMaps(keys[[0, -1]], TIMES[[0, -1]]), Texture(plan, pics).pictures

    tex = texture()
    maps = [frame_maps(tex.maps(0, 0), f, t, (0, 0, canvas.width, canvas.height), canvas.affine)
            for f, t in zip(frames_[:: max(1, len(frames_) // 8)], plan.t[:: max(1, len(frames_) // 8)])]
    rgb = [levels[0] for levels in tex.pictures]  # the pictures themselves (Texture keeps their pyramids)

    def floor(k, _):  # OpenCV alone, the maps given
        s, g = maps[k % len(maps)]
        t = float(plan.t[k])
        a = cv2.remap(rgb[0], s, None, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        b = cv2.remap(rgb[1], g, None, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        cv2.merge([cv2.addWeighted(a, 1 - t, b, t, 0.0), covers[k]])

    out = {"frames": len(frames_), "threads": DRAWING}
    for n in (1, DRAWING):
        out[f"ours{n}"] = timed(texture, lambda k, tex: tex.draw(k, 0, frames_[k], covers[k], canvas), n)
        out[f"floor{n}"] = timed(lambda: None, floor, n)
        out[f"disk{n}"] = timed(disk, lambda k, d: textured(d[0], frames_[k], float(plan.t[k]), d[1], covers[k],
                                                           canvas.affine), n)
    print(json.dumps(out))


def texture(frames, memory_frames, repeat):
    """The tables of textured morphs: the warp per frame, the command against the untextured one, memory."""
    print(f"France -> Germany filled with two photographs, 8192 points, coarse 4, {frames} frames at 1024x1024; best "
          f"of {repeat} fresh processes\n")
    with tempfile.TemporaryDirectory() as folder:
        pictures = _pictures(folder)
        runs = []
        for _ in range(repeat):
            p = subprocess.run([sys.executable, __file__, "--texture-child", *pictures, str(frames)], capture_output=True,
                               text=True, check=True)
            runs.append(json.loads(p.stdout.strip().splitlines()[-1]))
        r = {key: min(run[key] for run in runs) for key in runs[0]}  # each figure's best run
        n, two = r["frames"], r["threads"]
        print(f"| the warp of every frame (ms a frame, set-up included) | one thread | {two} threads, as the command "
              f"draws | OpenCV alone, maps given: one thread | {two} threads | ratio, {two} threads |")
        print("|---|---:|---:|---:|---:|---:|")
        for name, key in (("pipeline.texture.Texture", "ours"),
                          ("the same frames through the disk (pipeline.harmonic.DiskMaps)", "disk")):
            print(f"| {name} | {1000 * r[key + '1'] / n:.1f} | {1000 * r[f'{key}{two}'] / n:.1f} "
                  f"| {1000 * r['floor1'] / n:.1f} | {1000 * r[f'floor{two}'] / n:.1f} "
                  f"| {r[f'{key}{two}'] / r[f'floor{two}']:.1f} |")
        print("\n| output | untextured command (s) | textured command (s) | ratio |")
        print("|---|---:|---:|---:|")
        for fmt in ("mp4", "gif"):
            args = ["--frames", str(frames - 1), *ARGS]
            plain = min(command([*pictures, "-o", f"p.{fmt}", *args], folder) for _ in range(repeat))
            tex = min(command([*pictures, "-o", f"t.{fmt}", "--texture", *args], folder) for _ in range(repeat))
            print(f"| {fmt} | {plain:.2f} | {tex:.2f} | {tex / plain:.2f} |")
        if memory_frames:
            print("\n| output | frames | textured command (s) | peak RSS (MB) |")
            print("|---|---:|---:|---:|")
            for fmt in ("mp4", "gif"):
                for count in (frames, memory_frames):
                    start = time.perf_counter()
                    out = str(Path(folder) / f"m.{fmt}")
                    p = subprocess.run(["/usr/bin/time", "-f", "%M", *MRMORPH, "-q", *pictures, "-o", out, "--texture",
                                        "--frames", str(count - 1), *ARGS], capture_output=True, text=True, check=True)
                    wall = time.perf_counter() - start
                    print(f"| {fmt} | {count} | {wall:.1f} | {int(p.stderr.strip().splitlines()[-1]) / 1024:.0f} |")


def command(args, folder):
    """Seconds of the whole command, with the bytecode caches an installed package has (written to
    ``folder`` by the first run, whatever ``PYTHONDONTWRITEBYTECODE`` says: an editable install
    under it compiles the package's modules at every start, which no user's install does)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = str(Path(folder) / "pycache")
    if not (Path(folder) / "pycache").exists():  # the first run writes the caches
        subprocess.run([*MRMORPH, "-q", *args], check=True, cwd=folder, env=env)
    start = time.perf_counter()
    subprocess.run([*MRMORPH, "-q", *args], check=True, cwd=folder, env=env)
    return time.perf_counter() - start


def best(runs):
    return min(runs, key=lambda r: r["wall"])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--memory-frames", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--presets", action="store_true", help="only the table of x264 presets and crf")
    ap.add_argument("--texture", action="store_true", help="only the tables of textured morphs")
    ap.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    ap.add_argument("--texture-child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.texture_child:
        a, b, frames = args.texture_child
        return texture_child([a, b], int(frames))
    if args.child:
        kind, fmt, frames, out = args.child
        return child(kind, fmt, int(frames), out)
    if args.presets:
        return presets(args.frames)
    if args.texture:
        return texture(args.frames, args.memory_frames, args.repeat)
    from pipeline.options import MP4_CRF, MP4_PRESET

    stages = ("read", "contour", "resample", "morph", "render", "encode")
    print(f"France -> Germany, 8192 points, coarse 4, {args.frames} frames at 1024x1024; x264 {MP4_PRESET} crf {MP4_CRF}; "
          f"best of {args.repeat} fresh processes\n")
    print("| output | " + " | ".join(f"{s} (s)" for s in stages)
          + " | pipeline (s) | encoder alone (s) | ratio | command (s) | command ratio | peak RSS (MB) | encoder RSS (MB) |")
    print("|---" * (len(stages) + 8) + "|")
    with tempfile.TemporaryDirectory() as folder:
        frames_dir = Path(folder) / "frames"
        subprocess.run([sys.executable, "-m", "pipeline", *PAIR, "-q", "-o", str(frames_dir), "--frames", str(args.frames - 1),
                        *ARGS], check=True)
        for fmt in ("mp4", "gif"):
            full = best([run("pipeline", fmt, args.frames, folder) for _ in range(args.repeat)])
            alone = best([run(str(frames_dir), fmt, args.frames, folder) for _ in range(args.repeat)])
            cmd = min(command([*PAIR, "-o", f"c.{fmt}", "--frames", str(args.frames - 1), *ARGS], folder)
                      for _ in range(args.repeat))
            sec = " | ".join(f"{full['seconds'].get(s, 0):.2f}" for s in stages)
            print(f"| {fmt} | {sec} | {full['wall']:.2f} | {alone['wall']:.2f} | {full['wall'] / alone['wall']:.2f} | {cmd:.2f} "
                  f"| {cmd / alone['wall']:.2f} | {full['rss_mb']:.0f} | {full['children_rss_mb']:.0f} |")
        if args.memory_frames:
            print("\nPeak memory against the number of frames (same pair, 1024x1024):\n")
            print("| output | frames | pipeline (s) | peak RSS (MB) | encoder RSS (MB) | file (MB) |")
            print("|---|---|---|---|---|---|")
            for fmt in ("mp4", "gif"):
                for n in (args.frames, args.memory_frames):
                    r = run("pipeline", fmt, n, folder)
                    print(f"| {fmt} | {r['frames']} | {r['wall']:.1f} | {r['rss_mb']:.0f} | {r['children_rss_mb']:.0f} "
                          f"| {r['bytes'] / 1e6:.1f} |")
        print("\nThe default run (mrmorph -q, France to Germany, 6144 points, 61 frames to GIF) by --match, "
              f"best of {args.repeat} fresh processes:\n")
        print("| match | command (s) | against minx |")
        print("|---|---|---|")
        base = None
        for match in ("minx", "shift", "elastic"):
            wall = min(command(["-o", "morph.gif", "--match", match], folder) for _ in range(args.repeat))
            base = base or wall
            print(f"| {match} | {wall:.2f} | {wall / base - 1:+.1%} |")


if __name__ == "__main__":
    main()
