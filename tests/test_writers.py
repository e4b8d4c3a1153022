"""The writers: GIF, MP4, PNG frames and NPZ, each read back by an independent reader."""

import json
import subprocess

import imageio.v3 as iio
import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image
from shapes import DATA

from pipeline import InputError, open_writer
from pipeline.images import read_frames
from pipeline.writers import palette
from pipeline.writers.png import write_png

MASK = iio.imread(DATA / "mpeg7" / "bird-1.png") > 127  # white shape on black


def _frames(n, shape=(31, 45)):
    """Coverage frames with a moving white bar, odd size on purpose."""
    out = []
    for k in range(n):
        f = np.zeros(shape, np.uint8)
        f[5:20, 2 + 3 * k : 10 + 3 * k] = 255
        f[21, :] = 128
        out.append(f)
    return out


def _ffmpeg_stream_info(path):
    """The video stream line that the ffmpeg binary itself prints for a file."""
    run = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(path)], capture_output=True, text=True)
    return next(line for line in run.stderr.splitlines() if "Video:" in line)


def test_gif_frames_loop_and_duration_read_back_by_pillow(tmp_path):
    out = tmp_path / "m.gif"
    frames = _frames(7)
    with open_writer(out, fps=25, foreground=(255, 128, 0), background=(0, 0, 40)) as w:
        for f in frames:
            w.append(f)
    with Image.open(out) as im:
        assert im.n_frames == 7 and im.info["loop"] == 0 and im.info["duration"] == 40
        assert im.size == (45, 31)
        colours = palette((255, 128, 0), (0, 0, 40))
        for k in range(7):
            im.seek(k)
            np.testing.assert_array_equal(np.asarray(im.convert("RGB")), colours[frames[k]])


def test_mp4_read_back_by_ffmpeg(tmp_path):
    out = tmp_path / "m.mp4"
    with open_writer(out, fps=30) as w:
        for f in _frames(9):
            w.append(f)
    info = _ffmpeg_stream_info(out)
    assert "h264" in info and "yuv420p" in info
    assert "46x32" in info  # odd sizes padded to even for yuv420p
    assert "30 fps" in info
    assert imageio_ffmpeg.count_frames_and_secs(str(out))[0] == 9


@pytest.mark.parametrize("colours", [((255, 255, 255), (0, 0, 0)), ((255, 128, 0), (0, 0, 40))], ids=["gray", "colour"])
def test_mp4_frames_read_back_as_written(tmp_path, colours):
    # flat areas of several levels: x264 keeps them to a level or two, while luma in the wrong range
    # (full-range gray sent as studio-range Y) is 8 to 14 levels off at 64 and 200
    frame = np.zeros((48, 64), np.uint8)
    frame[:, 16:32], frame[:, 32:48], frame[:, 48:] = 64, 200, 255
    frames = [np.roll(frame, k, axis=0) for k in range(4)]
    out = tmp_path / "levels.mp4"
    with open_writer(out, fps=30, foreground=colours[0], background=colours[1]) as w:
        for f in frames:
            w.append(f)
    expected = palette(*colours)
    luma = expected.astype(float) @ [0.299, 0.587, 0.114]  # what ffmpeg's gray decoding approximates
    back = read_frames(out)
    assert len(back) == len(frames)
    inner = (slice(4, -4), [c for c in range(64) if 3 <= c % 16 <= 12])  # off the edges between levels (chroma is 2x2)
    for f, b in zip(frames, back):
        err = np.abs(b.astype(float)[..., :64][inner] - luma[f][inner])
        assert err.max() <= (2 if colours[1] == (0, 0, 0) else 4), err.max()
    # and in colour: gray frames stay gray (neutral chroma), coloured ones keep their colours
    run = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(out), "-f", "rawvideo", "-pix_fmt",
                          "rgb24", "-"], capture_output=True, check=True)
    rgb = np.frombuffer(run.stdout, np.uint8).reshape(len(frames), 48, 64, 3)
    for f, b in zip(frames, rgb):
        err = np.abs(b.astype(float)[inner] - expected[f][inner])
        assert err.max() <= 6, err.max()


def test_png_folder(tmp_path):
    out = tmp_path / "frames"
    with open_writer(out) as w:
        for f in _frames(3):
            w.append(f)
    files = sorted(out.glob("*.png"))
    assert [f.name for f in files] == ["frame_00000.png", "frame_00001.png", "frame_00002.png"]
    img = iio.imread(files[1])
    assert img.shape == (31, 45, 3) and img.dtype == np.uint8


def test_a_folder_with_other_files_is_not_replaced(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="holds other files"):
        open_writer(tmp_path)
    assert (tmp_path / "notes.txt").read_text() == "mine"
    frames = tmp_path / "frames"
    for n in (2, 1):  # a folder of our own frames is replaced whole
        with open_writer(frames) as w:
            for f in _frames(n):
                w.append(f)
    assert sorted(p.name for p in frames.iterdir()) == ["frame_00000.png"]


def test_failed_write_keeps_the_old_output_and_leaves_no_temporary(tmp_path):
    out = tmp_path / "m.gif"
    out.write_bytes(b"old result")
    with pytest.raises(RuntimeError):
        with open_writer(out) as w:
            w.append(_frames(1)[0])
            raise RuntimeError("crash in the middle")
    assert out.read_bytes() == b"old result"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.gif"]


def test_writer_refuses_bad_targets(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        open_writer(tmp_path / "nowhere" / "m.gif")
    with pytest.raises(InputError, match="'.avi' is not a valid output"):
        open_writer(tmp_path / "m.avi")


def test_npz_arrays_whole_or_streamed_and_png(tmp_path):
    from pipeline.writers.npz import Streamed, save_npz

    pts = np.random.default_rng(0).normal(size=(4, 12, 2))
    chunks = (pts[:1], pts[1:3], pts[3:])  # streamed chunk by chunk, read back as one array
    save_npz(tmp_path / "c.npz", {"t": np.linspace(0, 1, 4), "points": Streamed(pts.shape, iter(chunks)),
                                  "options": np.array(json.dumps({"a": 1}))})
    with np.load(tmp_path / "c.npz") as z:
        np.testing.assert_array_equal(z["points"], pts)
        np.testing.assert_array_equal(z["t"], np.linspace(0, 1, 4))
        assert json.loads(str(z["options"])) == {"a": 1}
    write_png(tmp_path / "x.png", np.zeros((5, 6, 3), np.uint8))
    assert iio.imread(tmp_path / "x.png").shape == (5, 6, 3)


@pytest.mark.parametrize("count, fps", [(61, 30), (61, 24), (61, 25), (61, 50), (7, 30)])
def test_gif_frame_delays_keep_the_frame_rate(tmp_path, count, fps):
    """GIF delays come in 10 ms steps: they alternate so that the whole lasts count / fps (61 frames at
    30 fps: 2.03 s), read back by Pillow."""
    from PIL import Image, ImageSequence

    out = tmp_path / "t.gif"
    with open_writer(out, fps=fps) as w:
        for k in range(count):
            w.append(np.full((6, 8), (k * 37) % 256, np.uint8))
    with Image.open(out) as im:
        delays = [f.info["duration"] for f in ImageSequence.Iterator(im)]
    assert len(delays) == count and set(delays) <= {10 * (100 // fps), 10 * (100 // fps + 1)}
    assert abs(sum(delays) - 1000 * count / fps) <= 10


def test_gif_above_50_fps_warns_that_browsers_slow_it(tmp_path):
    with pytest.warns(UserWarning, match="browsers slow down"):
        with open_writer(tmp_path / "t.gif", fps=60) as w:
            w.append(np.zeros((4, 4), np.uint8))


def test_gif_frames_after_the_first_encode_only_what_changed(tmp_path):
    """The GIF encoder draws a frame's changed rectangle only; the frames read back are the frames given."""
    from PIL import Image, ImageSequence

    frames = [np.zeros((40, 50), np.uint8) for _ in range(4)]
    frames[1][10:20, 5:15] = 255
    frames[2] = frames[1].copy()  # no change at all
    frames[3][30:35, 40:45] = 128
    out = tmp_path / "t.gif"
    with open_writer(out, fps=10) as w:
        for f in frames:
            w.append(f)
    with Image.open(out) as im:
        back = [np.asarray(f.convert("L")) for f in ImageSequence.Iterator(im)]
    assert all(np.array_equal(a, b) for a, b in zip(back, frames))
    assert out.stat().st_size < 4 * 40 * 50 / 4  # far less than four whole frames


def test_gif_encoders_with_several_frames_in_hand_and_answers_larger_than_a_pipe(tmp_path):
    """Noise compresses to more than it weighs: each frame fills a pipe, and so does each answer. The
    encoder children, each with several frames in hand, never wait on an answer nobody reads (no
    deadlock), and the frames come back whole and in order (in a fresh process, so that a deadlock
    fails by the timeout)."""
    import sys

    from pipeline.writers.gif import DEPTH

    count = 2 * DEPTH * 2 + 1  # more frames than both children hold, an odd number to end on
    script = f"""
import numpy as np
from pipeline import open_writer
rng = np.random.default_rng(0)
with open_writer({str(tmp_path / "noise.gif")!r}, fps=10) as w:
    for k in range({count}):
        w.append(rng.integers(0, 256, (1024, 1024), dtype=np.uint8))
"""
    subprocess.run([sys.executable, "-c", script], check=True, timeout=60)
    rng = np.random.default_rng(0)
    with Image.open(tmp_path / "noise.gif") as im:
        assert im.n_frames == count
        for k in range(count):
            im.seek(k)
            np.testing.assert_array_equal(np.asarray(im.convert("L")), rng.integers(0, 256, (1024, 1024), dtype=np.uint8))
    assert (tmp_path / "noise.gif").stat().st_size > count * (1 << 20)  # each answer more than a widened pipe


def test_mp4_settings_reach_x264(tmp_path):
    """x264 writes its options into the stream: the preset and crf asked for are the ones used."""
    from pipeline import morph_images

    bat, bird = DATA / "mpeg7" / "bat-1.png", DATA / "mpeg7" / "bird-1.png"
    morph_images([bat, bird], tmp_path / "d.mp4", frames=2, points=96, size="64x48")
    morph_images([bat, bird], tmp_path / "u.mp4", frames=2, points=96, size="64x48", crf=10, preset="ultrafast")
    default, fast = (tmp_path / "d.mp4").read_bytes(), (tmp_path / "u.mp4").read_bytes()
    assert b"crf=16.0" in default and b"cabac=1" in default  # veryfast keeps CABAC
    assert b"crf=10.0" in fast and b"cabac=0" in fast  # ultrafast turns it off
    with pytest.raises(InputError, match="--crf and --preset set the MP4 encoder"):
        morph_images([bat, bird], tmp_path / "g.gif", crf=10)
    with pytest.raises(InputError, match="'quick' is not an x264 preset"):
        morph_images([bat, bird], tmp_path / "q.mp4", preset="quick")


def test_textured_gif_colours_are_the_nearest_of_the_palette():
    """Each 5-bit RGB box's colour is the palette's nearest to its centre (checked against every distance)."""
    from pipeline.writers.gif import _nearest_colours

    colours = np.random.default_rng(3).integers(0, 256, (256, 3)).astype(np.uint8)
    table = _nearest_colours(colours)
    centres = np.stack(np.meshgrid(*[np.arange(32)] * 3, indexing="ij"), -1).reshape(-1, 3) * 8 + 4
    d = ((centres[:, None, :] - colours[None].astype(np.int64)) ** 2).sum(-1)
    assert table.shape == (32768,) and table.dtype == np.uint8
    assert np.array_equal(d[np.arange(len(d)), table], d.min(axis=1))


@pytest.mark.parametrize("background", [(0, 0, 0), (255, 255, 255), (10, 200, 37)])
def test_colours_over_a_background_are_each_share_rounded_then_added(background):
    """Every alpha from 0 to 255 at random colours: each pixel is round(c a / 255) + round(b (255 - a) / 255), the
    colour where the alpha is 255 and the background where it is 0 (computed here in float64)."""
    from pipeline.writers import colour_over

    rng = np.random.default_rng(3)
    rgb = rng.integers(0, 256, (64, 256, 3), dtype=np.uint8)
    alpha = np.tile(np.arange(256, dtype=np.uint8), (64, 1))
    a = alpha[..., None].astype(np.float64)
    expected = np.rint(rgb * a / 255) + np.rint(np.asarray(background, np.float64) * (255 - a) / 255)
    np.testing.assert_array_equal(colour_over(rgb, alpha, background), np.minimum(expected, 255).astype(np.uint8))
    one = colour_over(rgb[:1, 128:129], alpha[:1, 128:129], background)  # a single pixel, as a tiny shape's box
    np.testing.assert_array_equal(one, np.minimum(expected[:1, 128:129], 255).astype(np.uint8))
