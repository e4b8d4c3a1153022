"""The frame stream: every frame computed once, drawn in a thread that gives way, settled beside."""

import sys

import numpy as np
import pytest
from shapes import DATA

from pipeline import morph_images

BAT, BIRD, RAY = (DATA / "mpeg7" / f"{n}.png" for n in ("bat-1", "bird-1", "ray-1"))


def test_every_frame_is_computed_once(tmp_path, monkeypatch):
    """Video, sheet, curves and two levels: the frames of the morph are computed once, all of them."""
    import pipeline.plan

    times = []
    real = pipeline.plan.Plan.frames

    def counting(self, transition, t):
        times.extend(np.atleast_1d(t).tolist())
        return real(self, transition, t)

    monkeypatch.setattr(pipeline.plan.Plan, "frames", counting)
    for method in ("mr", "intrinsic"):
        times.clear()
        summary = morph_images([BAT, BIRD, RAY], tmp_path / f"{method}.gif", method=method, frames=5, points=192,
                               levels=[6, 4], sheet=tmp_path / f"{method}.png", curves=tmp_path / f"{method}.npz")
        assert len(times) == summary["frames"] == 11



@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="threads have their own niceness on Linux only")
@pytest.mark.parametrize("out, lower", [("a.mp4", True), ("a.gif", False)])
def test_frames_are_drawn_in_a_thread_that_gives_way_to_x264_only(tmp_path, monkeypatch, out, lower):
    """x264 is MP4's longest stage, the drawing is GIF's: it gives way to the one, not to the other."""
    import os
    import threading

    import pipeline.stream
    from pipeline.writers.gif import GifWriter
    from pipeline.writers.mp4 import Mp4Writer

    seen = []
    draw = pipeline.stream.draw

    def recording(*args, **kwargs):
        for image in draw(*args, **kwargs):
            seen.append((threading.get_native_id(), os.getpriority(os.PRIO_PROCESS, threading.get_native_id())))
            yield image

    monkeypatch.setattr(pipeline.stream, "draw", recording)
    caller = os.getpriority(os.PRIO_PROCESS, threading.get_native_id())
    morph_images([BAT, BIRD], tmp_path / out, frames=4, points=96)
    assert len(seen) == 5 and {tid for tid, _ in seen} != {threading.get_native_id()}
    nice = (Mp4Writer if lower else GifWriter).drawing_nice
    assert caller < 19 and (nice > 0) == lower
    assert {n for _, n in seen} == {min(19, caller + nice)}  # lower than the caller for MP4 only
    assert os.getpriority(os.PRIO_PROCESS, threading.get_native_id()) == caller  # the caller keeps its own


@pytest.mark.parametrize("pair, restarts, slow", [(("bat-1", "bat-2"), 0, False), (("bat-1", "octopus-1"), 1, False),
                                                   (("bat-1", "octopus-1"), 1, True)], ids=["as-it-is", "re-timed", "late"])
def test_settling_beside_the_drawing_writes_what_settling_first_writes(tmp_path, monkeypatch, pair, restarts, slow):
    import time

    import pipeline.compose
    import pipeline.stream
    from pipeline import MRMorph

    if slow:  # the morph settles only after every frame is drawn: the last one must wait for it
        settle = MRMorph.settle
        monkeypatch.setattr(MRMorph, "settle", lambda self: (time.sleep(0.5), settle(self))[1])
    paths = [DATA / "mpeg7" / f"{name}.png" for name in pair]
    written, reset, resets = {}, pipeline.stream.FrameStore.reset, []
    monkeypatch.setattr(pipeline.stream.FrameStore, "reset", lambda self, plan: (resets.append(1), reset(self, plan))[1])
    for beside in (False, True):
        monkeypatch.setattr(pipeline.compose, "SETTLE_BESIDE", beside)
        resets.clear()
        out = tmp_path / f"beside-{beside}"
        out.mkdir()
        r = morph_images(paths, out / "frames", points=384, frames=12, curves=out / "c.npz", sheet=out / "s.png")
        written[beside] = ({p.name: p.read_bytes() for p in sorted((out / "frames").iterdir())}, (out / "s.png").read_bytes(),
                           np.load(out / "c.npz")["points"], r["notes"], r["paths"], r["shifts"])
        assert len(resets) == (restarts if beside else 0)
    (frames, sheet, points, notes, paths_taken, shifts), first = written[True], written[False]
    assert frames == first[0] and sheet == first[1] and notes == first[3] and paths_taken == first[4] and shifts == first[5]
    np.testing.assert_array_equal(points, first[2])
    assert any("re-timed" in n for n in notes) == bool(restarts)
