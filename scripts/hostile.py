"""A hostile trial of the command: signals at random moments, double Ctrl-C on sweeps, broken images, sizes.

    python scripts/hostile.py signals [--runs 60] [--output gif|mp4|frames] [--seed 1]
    python scripts/hostile.py early [--runs 20]
    python scripts/hostile.py sweeps [--runs 20]
    python scripts/hostile.py images [--count 300]
    python scripts/hostile.py svgs [--count 300]
    python scripts/hostile.py sizes

Every run must end one of the two ways README promises:

* (a) it wrote every output: exit 0, the new outputs whole;
* (b) it did not: exit exactly 130 (SIGINT) or 143 (SIGTERM) by the command itself, one line on
  stderr, every earlier output byte for byte as it was, no temporary file left.

``signals``: ``mrmorph morph`` (France to Germany, ``--curves``) over existing outputs, SIGINT or
SIGTERM at a random moment from 0.01 s to half as long again as a run measured first. ``early``: the same signals at fixed
moments of the first 0.1 s, beside the floor, a Python program whose first line installs a handler:
from which moment on each ends as (b) every time (before it, a signal ends the interpreter as its
default does, before anything was read or written). ``sweeps``: Ctrl-C twice, 50 ms
apart, to the process group of a running sweep: exit 130, one line, no worker alive 5 s later, and
its rerun ends with the rows of an uninterrupted sweep. ``images``: damaged, truncated and odd
files of every format the command reads: every refusal is exactly one line. ``svgs``: the same for
damaged SVG files (cut, flipped, extreme numbers, elements repeated or attributes dropped). ``sizes``: a picture
beyond the limit is refused at once; the largest accepted one is written as GIF, MP4 and frames in
under 1 GB. Prints a Markdown table; exits 1 if any run broke a promise.
"""

import argparse
import os
import random
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAIR = [str(ROOT / "data" / "maps" / "france.png"), str(ROOT / "data" / "maps" / "germany.png")]
#: The command as a user runs it: the console script beside this interpreter (python -m pipeline otherwise).
MRMORPH = ([str(Path(sys.executable).with_name("mrmorph"))] if Path(sys.executable).with_name("mrmorph").exists()
           else [sys.executable, "-m", "pipeline"])


def _files(folder):
    """Every file under ``folder`` and its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(Path(folder).rglob("*")) if p.is_file()}


def _leftovers(folder):
    return [p.name for p in Path(folder).rglob(".mrmorph-*")]


def _whole(out, curves):
    """Whether the outputs read back whole (an independent reader for each)."""
    import imageio.v3 as iio
    import numpy as np

    try:
        with np.load(curves) as z:
            frames = len(z["t"])
        if out.is_dir():
            return len(list(out.glob("frame_*.png"))) == frames and iio.imread(sorted(out.glob("*.png"))[-1]).size > 0
        return len(iio.imread(out, index=None)) == frames if out.suffix == ".gif" else out.stat().st_size > 1000
    except Exception:  # noqa: BLE001 - anything unreadable is not whole
        return False


#: How far past the length of an undisturbed run the signals reach: a loaded machine runs longer
#: than the two runs that measured the length, and the trial must see runs signalled after their end.
REACH = 1.5


def signals_trial(runs, output, seed):
    rng = random.Random(seed)
    work = Path(tempfile.mkdtemp(prefix="hostile-"))
    name = {"gif": "m.gif", "mp4": "m.mp4", "frames": "frames"}[output]
    out, curves = work / name, work / "c.npz"
    base = [*MRMORPH, "morph", *PAIR, "-o", str(out), "--curves", str(curves), "-q"]
    start = time.perf_counter()
    subprocess.run(base + ["--frames", "20"], check=True)  # the earlier outputs
    length = 0.0
    for _ in range(2):  # how long a whole run takes here
        t = time.perf_counter()
        subprocess.run(base, check=True)
        length = max(length, time.perf_counter() - t)
    subprocess.run(base + ["--frames", "20"], check=True)
    tally = {"a": 0, "b": 0, "broken": []}
    for _ in range(runs):
        before, sig = _files(work), rng.choice([signal.SIGINT, signal.SIGTERM])
        moment = 0.01 + rng.random() * REACH * length
        with subprocess.Popen(base, stderr=subprocess.PIPE, text=True) as run:
            time.sleep(moment)
            run.send_signal(sig)
            err = run.stderr.read()
            code = run.wait()
        lines = [line for line in err.splitlines() if line.strip()]
        left = _leftovers(work)
        if code == 0 and not left and len(lines) <= 1 and _whole(out, curves):
            tally["a"] += 1
        elif code == 128 + sig and len(lines) == 1 and _files(work) == before and not left:
            tally["b"] += 1
        else:
            tally["broken"].append(f"{sig.name} at {moment:.3f} s: exit {code}, {len(lines)} lines, {len(left)} leftovers: "
                                   f"{' / '.join(lines)[:200]}")
        if code == 0:  # back to the earlier outputs for the next run
            subprocess.run(base + ["--frames", "20"], check=True)
    shutil.rmtree(work, ignore_errors=True)
    print(f"| signals to {output} | {runs} | {tally['a']} | {tally['b']} | {len(tally['broken'])} | "
          f"{length:.2f} s a run, {time.perf_counter() - start:.0f} s in all |")
    for b in tally["broken"]:
        print(f"  broken: {b}")
    return not tally["broken"]


#: The floor: a Python program whose first line installs a handler that exits as the command does.
FLOOR = ("import _signal, os; _signal.signal(2, lambda *a: os._exit(130)); _signal.signal(15, lambda *a: os._exit(143)); "
         "import time; time.sleep(5)")


def _before_the_handlers(code, sig, err):
    """Whether a run ended as Python ends a signal that comes before the command's handlers are in
    place (while the interpreter starts, or while it imports the entry point, before calling it):
    killed by it, or Python's own KeyboardInterrupt (a traceback, exit 1 or -2; now and then, during
    the interpreter's start, it prints one and goes on, and the run ends as (a))."""
    return "sys.exit(run())" not in err and (code == -sig or (code in (0, 1) and "KeyboardInterrupt" in err))


def early_trial(runs, seed):
    rng = random.Random(seed)
    work = Path(tempfile.mkdtemp(prefix="hostile-early-"))
    out, curves = work / "m.gif", work / "c.npz"
    base = [*MRMORPH, "morph", *PAIR, "-o", str(out), "--curves", str(curves), "-q"]
    subprocess.run(base + ["--frames", "20"], check=True)
    before = _files(work)
    moments = (0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.04, 0.06, 0.1)
    handled = {(who, m): 0 for who in ("mrmorph", "floor") for m in moments}
    own, broken = 0, []
    for _ in range(runs):
        for moment in moments:
            for who, argv in (("mrmorph", base), ("floor", [sys.executable, "-c", FLOOR])):
                sig = rng.choice([signal.SIGINT, signal.SIGTERM])
                with subprocess.Popen(argv, stderr=subprocess.PIPE, text=True) as run:
                    time.sleep(moment)
                    run.send_signal(sig)
                    err = run.stderr.read()
                    code = run.wait()
                lines = [line for line in err.splitlines() if line.strip()]
                handled[who, moment] += code == 128 + sig and len(lines) <= 1
                if who != "mrmorph":
                    continue
                whole = code == 0 and _whole(out, curves)
                now = _files(work)
                if _leftovers(work) or (now != before and not whole):
                    changed = sorted(k for k in set(now) | set(before) if now.get(k) != before.get(k))
                    broken.append(f"{sig.name} at {moment:.3f} s: exit {code}: changed {changed}, left {_leftovers(work)}")
                    before = now
                elif not (code == 128 + sig and len(lines) == 1):
                    if _before_the_handlers(code, sig, err):
                        own += 1
                    else:
                        broken.append(f"{sig.name} at {moment:.3f} s: exit {code}, {len(lines)} lines: "
                                      f"{' / '.join(lines)[:200]}")
                if code == 0:  # it went on to the end: back to the earlier outputs
                    subprocess.run(base + ["--frames", "20"], check=True)
                    before = _files(work)
    shutil.rmtree(work, ignore_errors=True)
    figures = ", ".join(f"{1000 * m:g} ms {handled['mrmorph', m]}/{handled['floor', m]}" for m in moments)
    print(f"| early signals | {runs * len(moments)} | | {sum(handled[('mrmorph', m)] for m in moments)} | {len(broken)} | "
          f"ended as (b) at each moment, the command / the floor, of {runs}: {figures}; the other {own} came before "
          "the handlers and ended as Python ends them (killed, or its own KeyboardInterrupt), outputs untouched |")
    for b in broken:
        print(f"  broken: {b}")
    return not broken


def _children(pid):
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def _alive(pid):
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _rows(path):
    import csv

    skip = ("contour_seconds", "morph_seconds", "measure_seconds")
    with open(path) as fp:
        return sorted(tuple((k, v) for k, v in r.items() if k not in skip) for r in csv.DictReader(fp))


def sweeps_trial(runs, seed):
    rng = random.Random(seed)
    work = Path(tempfile.mkdtemp(prefix="hostile-sweep-"))
    images = sorted((ROOT / "data" / "mpeg7").glob("*.png"))[:12]
    command = [*MRMORPH, "sweep", *map(str, images), "--methods", "mr,linear", "--points", "768", "--workers", "2",
               "-q", "-o"]
    start = time.perf_counter()
    subprocess.run(command + [str(work / "clean")], check=True)
    length = time.perf_counter() - start  # the Ctrl-C come while a sweep runs: from 0.3 s to 80% of this
    expected = _rows(work / "clean" / "results.csv")
    tally = {"ok": 0, "broken": []}
    for k in range(runs):
        out = work / f"run{k}"
        with subprocess.Popen(command + [str(out)], stderr=subprocess.PIPE, text=True, start_new_session=True) as run:
            time.sleep(rng.uniform(0.3, max(0.4, 0.8 * length)))
            workers = _children(run.pid)
            for _ in range(2):
                os.killpg(run.pid, signal.SIGINT)
                time.sleep(0.05)
            err = run.stderr.read()
            code = run.wait()
        time.sleep(5)
        alive = [p for p in workers if _alive(p)]
        subprocess.run(command + [str(out)], check=True)  # resumed
        same = _rows(out / "results.csv") == expected
        lines = [line for line in err.splitlines() if line.strip()]
        if code == 130 and len(lines) == 1 and not alive and same:
            tally["ok"] += 1
        else:
            tally["broken"].append(f"exit {code}, {len(lines)} lines, {len(alive)} workers alive, rows intact: {same}: "
                                   f"{' / '.join(lines)[:200]}")
    shutil.rmtree(work, ignore_errors=True)
    print(f"| double Ctrl-C on a sweep | {runs} | {tally['ok']} | - | {len(tally['broken'])} | to the process group, "
          f"50 ms apart, from 0.3 s to 80% of an undisturbed sweep ({length:.1f} s) |")
    for b in tally["broken"]:
        print(f"  broken: {b}")
    return not tally["broken"]


def _hostile_images(folder, count, seed):
    """``count`` broken or odd image files: truncations, flipped bytes, wrong headers, odd modes and sizes."""
    import io

    import numpy as np
    from PIL import Image

    rng = np.random.default_rng(seed)
    mask = np.zeros((64, 80), np.uint8)
    mask[10:50, 15:60] = 255
    sources = {}
    for fmt, ext in (("PNG", ".png"), ("GIF", ".gif"), ("JPEG", ".jpg"), ("TIFF", ".tif"), ("BMP", ".bmp")):
        buf = io.BytesIO()
        Image.fromarray(mask).save(buf, format=fmt)
        sources[ext] = buf.getvalue()
    made = []
    png, gif = sources[".png"], sources[".gif"]
    ihdr = png.index(b"IHDR")
    bad_crc = bytearray(png)
    bad_crc[ihdr + 17] ^= 0xFF  # the header's checksum
    zero_width = bytearray(png)
    zero_width[ihdr + 4 : ihdr + 8] = bytes(4)
    for name, data in [("bad-crc.png", bad_crc), ("zero-width.png", zero_width)] + [
            (f"gif-cut-at-{n}.gif", gif[:n]) for n in (77, 119, 177)]:  # the kinds the first trial found noisy
        (folder / name).write_bytes(bytes(data))
        made.append(folder / name)
    kinds = ("truncated", "flipped", "header", "empty", "noise", "tiny", "one colour")
    for k in range(count - len(made)):
        ext = list(sources)[k % len(sources)]
        data = bytearray(sources[ext])
        kind = kinds[(k // len(sources)) % len(kinds)]
        if kind == "truncated":
            data = data[: int(rng.integers(1, len(data)))]
        elif kind == "flipped":
            for i in rng.integers(0, len(data), int(rng.integers(1, 20))):
                data[i] ^= 0xFF
        elif kind == "header":
            data[: int(rng.integers(1, 24))] = rng.integers(0, 256, int(rng.integers(1, 24)), dtype=np.uint8).tobytes()[:24]
        elif kind == "empty":
            data = bytearray()
        elif kind == "noise":
            data = bytearray(rng.integers(0, 256, int(rng.integers(1, 4096)), dtype=np.uint8).tobytes())
        elif kind == "tiny":
            buf = io.BytesIO()
            Image.fromarray(np.zeros((1, int(rng.integers(1, 4))), np.uint8)).save(buf, format="PNG")
            data = bytearray(buf.getvalue())
        else:
            buf = io.BytesIO()
            Image.fromarray(np.full((20, 30), int(rng.integers(0, 256)), np.uint8)).save(buf, format="PNG")
            data = bytearray(buf.getvalue())
        path = folder / f"{kind.replace(' ', '_')}-{k}{ext}"
        path.write_bytes(bytes(data))
        made.append(path)
    return made


def images_trial(count, seed):
    work = Path(tempfile.mkdtemp(prefix="hostile-images-"))
    paths = _hostile_images(work, count, seed)
    refused, accepted, broken = 0, 0, []
    for path in paths:
        run = subprocess.run([*MRMORPH, "morph", str(path), PAIR[1], "-o", str(work / "out.gif"), "--frames", "2",
                              "--points", "96", "-q"], capture_output=True, text=True)
        lines = [line for line in run.stderr.splitlines() if line.strip()]
        if run.returncode == 2 and len(lines) == 1 and str(path) in lines[0]:
            refused += 1
        elif run.returncode == 0 and not lines:
            accepted += 1  # damage that leaves a readable image (a flipped pixel byte, say)
        else:
            broken.append(f"{path.name}: exit {run.returncode}, {len(lines)} lines: {' / '.join(lines)[:200]}")
    shutil.rmtree(work, ignore_errors=True)
    print(f"| broken images | {count} | {accepted} read | {refused} refused in one line | {len(broken)} | |")
    for b in broken:
        print(f"  broken: {b}")
    return not broken


def _hostile_svgs(folder, count, seed):
    """``count`` damaged or odd SVG files made from data/svg: cut short, bytes flipped, numbers replaced by
    extreme ones (1e308, -1e-320, 0, huge counts), attributes and elements duplicated or dropped."""
    import re

    import numpy as np

    rng = np.random.default_rng(seed)
    sources = [p.read_text() for p in sorted((ROOT / "data" / "svg").glob("*.svg"))]
    extreme = ["1e308", "-1e308", "1e-320", "0", "-0", "999999999", "1e30", ".", "-", "1e", "0x10", "∞", ""]
    kinds = ("truncated", "flipped", "numbers", "duplicated", "dropped")
    made = []
    for k in range(count):
        text = sources[k % len(sources)]
        kind = kinds[(k // len(sources)) % len(kinds)]
        if kind == "truncated":
            data = text.encode()[: int(rng.integers(1, len(text)))]
        elif kind == "flipped":
            data = bytearray(text.encode())
            for i in rng.integers(0, len(data), int(rng.integers(1, 12))):
                data[i] = int(rng.integers(32, 127))
            data = bytes(data)
        elif kind == "numbers":
            numbers = list(re.finditer(r"-?\d+(\.\d+)?", text))
            for m in sorted(rng.choice(numbers, size=min(len(numbers), int(rng.integers(1, 6))), replace=False).tolist(),
                            key=lambda m: -m.start()):
                text = text[: m.start()] + str(rng.choice(extreme)) + text[m.end():]
            data = text.encode()
        elif kind == "duplicated":
            body = re.findall(r"<(?:path|rect|circle|g)[^>]*/?>", text)
            extra = "".join(str(rng.choice(body)) for _ in range(int(rng.integers(1, 200))))
            data = text.replace("</svg>", extra + "</svg>").encode()
        else:
            data = re.sub(r'\s(width|height|viewBox|d|points|r|rx)="[^"]*"', "", text, count=int(rng.integers(1, 4))).encode()
        path = folder / f"{kind}-{k}.svg"
        path.write_bytes(data)
        made.append(path)
    return made


def svgs_trial(count, seed):
    """Damaged SVGs as the source of a morph to a good one: each is read (exit 0, the output whole) or refused
    in exactly one line naming it (exit 2); never a traceback, never a hang (each run at most 60 s)."""
    work = Path(tempfile.mkdtemp(prefix="hostile-svgs-"))
    paths = _hostile_svgs(work, count, seed)
    good = str(ROOT / "data" / "svg" / "star.svg")
    refused, accepted, broken, slowest = 0, 0, [], 0.0
    for path in paths:
        t = time.perf_counter()
        try:
            run = subprocess.run([*MRMORPH, "morph", str(path), good, "-o", str(work / "out.svg"), "--frames", "2",
                                  "--points", "96", "-q"], capture_output=True, text=True, timeout=60)
        except subprocess.TimeoutExpired:
            broken.append(f"{path.name}: no answer in 60 s")
            continue
        slowest = max(slowest, time.perf_counter() - t)
        lines = [line for line in run.stderr.splitlines() if line.strip()]
        if run.returncode == 2 and len(lines) == 1 and str(path) in lines[0]:
            refused += 1
        elif run.returncode == 0 and not lines and (work / "out.svg").stat().st_size > 0:
            accepted += 1
        else:
            broken.append(f"{path.name}: exit {run.returncode}, {len(lines)} lines: {' / '.join(lines)[:200]}")
    shutil.rmtree(work, ignore_errors=True)
    print(f"| broken SVGs | {count} | {accepted} read | {refused} refused in one line | {len(broken)} | "
          f"slowest run {slowest:.1f} s |")
    for b in broken:
        print(f"  broken: {b}")
    return not broken


def sizes_trial():
    from pipeline.options import MAX_PICTURE

    work = Path(tempfile.mkdtemp(prefix="hostile-sizes-"))
    ok, notes = True, []
    t = time.perf_counter()
    run = subprocess.run([*MRMORPH, "morph", *PAIR, "-o", str(work / "m.gif"), "--size", "16384x16384"],
                         capture_output=True, text=True)
    refused = time.perf_counter() - t
    ok &= run.returncode == 2 and len(run.stderr.splitlines()) == 1
    notes.append(f"16384x16384 refused in {refused:.2f} s: {run.stderr.strip()}")
    width, height = 4096, MAX_PICTURE // 4096
    for name in ("m.gif", "m.mp4", "frames"):
        argv = [*MRMORPH, "morph", *PAIR, "-o", str(work / name), "--size", f"{width}x{height}", "-q", "--frames", "20"]
        code = (f"import resource, subprocess, sys\nr = subprocess.run({argv!r})\n"
                "print(r.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024)")
        t = time.perf_counter()
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        code_, peak = out.stdout.split()
        ok &= code_ == "0" and float(peak) < 1024
        notes.append(f"{width}x{height} to {name}: exit {code_}, {time.perf_counter() - t:.1f} s, "
                     f"peak RSS of a process {float(peak):.0f} MB")
    shutil.rmtree(work, ignore_errors=True)
    print(f"| sizes | {len(notes)} | | | {0 if ok else 1} | {'; '.join(notes)} |")
    return ok


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("trial", choices=("signals", "early", "sweeps", "images", "svgs", "sizes"))
    ap.add_argument("--runs", type=int, default=None)
    ap.add_argument("--count", type=int, default=300)
    ap.add_argument("--output", choices=("gif", "mp4", "frames"), default="gif")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:  # started in a script's background (`... &`): the
        signal.signal(signal.SIGINT, signal.default_int_handler)  # commands tried must not inherit SIGINT ignored
    print("| trial | runs | (a) / ok | (b) | broken | notes |\n|---|---|---|---|---|---|")
    if args.trial == "signals":
        good = signals_trial(args.runs or 60, args.output, args.seed)
    elif args.trial == "early":
        good = early_trial(args.runs or 20, args.seed)
    elif args.trial == "sweeps":
        good = sweeps_trial(args.runs or 20, args.seed)
    elif args.trial == "images":
        good = images_trial(args.count, args.seed)
    elif args.trial == "svgs":
        good = svgs_trial(args.count, args.seed)
    else:
        good = sizes_trial()
    return 0 if good else 1


if __name__ == "__main__":
    sys.exit(main())
