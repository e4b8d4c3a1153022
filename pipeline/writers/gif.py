"""Animated GIF: coverage frames as palette indices, compressed beside the drawing, looping forever.

Frames are compressed by Pillow in child processes (:mod:`pipeline.writers.gif_encoder`): Pillow's
LZW encoder holds the GIL, so in this process it would take turns with the drawing instead of
running beside it, and frames after the first are independent once their changed rectangle is
known (frames are not disposed, so the rest stays). Each child has up to DEPTH frames in hand, so
that it never waits for the next one while the drawing is a frame behind; what it answers is read
as it comes by a thread of its own, so that it never waits for this process to read it either.
"""

from pathlib import Path

import numpy as np

from ..errors import InputError
from . import FrameWriter, widen_pipe

__all__ = ["GifWriter", "gif_delays", "GIF_SHORTEST_DELAY"]

#: The encoder child, run as a script (it imports Pillow only, not this package; ``-P``: nothing
#: beside the script shadows a module).
ENCODER = Path(__file__).with_name("gif_encoder.py")


def gif_delays(count, fps):
    """Frame delays in GIF's 10 ms steps whose sum keeps ``fps``: frame k ends at ``round(100 (k + 1) / fps)``.

    Examples
    --------
    >>> gif_delays(6, 30)
    [3, 4, 3, 3, 4, 3]
    >>> sum(gif_delays(61, 30))   # 61 frames at 30 fps: 2.03 s
    203
    """
    ends = [0]
    for k in range(count):
        ends.append(_gif_end(k, fps, ends[-1]))
    return np.diff(ends).tolist()


def _gif_end(k, fps, previous):
    """When frame k ends, in 10 ms steps: on the fps clock, and at least one step after the frame before."""
    return max(int(round(100.0 * (k + 1) / fps)), previous + 1)


#: GIF frames shorter than this (ms) are slowed down by browsers, often to 100 ms.
GIF_SHORTEST_DELAY = 20
#: Frames each encoder child has in hand at most (sent, not yet answered). With one, a child that
#: finishes a frame waits for this process to hand it the next (the whole command on France to
#: Germany at 8192 points, 120 frames, median of 16 runs: 0.99 s with one, 0.95 s with two, 0.94 s
#: with three).
DEPTH = 3


class GifWriter(FrameWriter):
    """Animated GIF, coverage frames as palette indices; loops forever.

    Frames are compressed by Pillow in ``workers`` child processes, in turn, each after the first
    only within the rectangle that changed (as Pillow's own ``save_all`` does, but one frame at a
    time, so memory does not grow with the frames); this process writes the file. Frame delays
    keep ``fps`` over the whole animation (GIF counts in 10 ms steps, so at 30 fps they alternate
    between 30 and 40 ms, see :func:`gif_delays`).
    """

    #: The drawing runs at the niceness of the rest of the process: it is the GIF's longest stage
    #: (one thread, about 3 ms a frame of 8192 vertices at 1024x1024, where the two encoders
    #: together take about 2.3 ms), so it must not give way to them (see
    #: :attr:`pipeline.writers.FrameWriter.drawing_nice`; the same run with two frames in hand,
    #: median of 10: 0.95 s at 0, 0.99 s at 10).
    drawing_nice = 0

    def __init__(self, path, colours, *, fps, name=None, workers=None, textured=False):
        import os

        super().__init__(path, colours, name=name, textured=textured)
        self._lut = _nearest_colours(self.colours) if self.textured else None
        self.fps = fps
        self._ends = 0  # the running sum of delays, so that any number of frames keeps fps
        self._previous = None
        self._fp = open(self.path, "wb")  # noqa: SIM115 - closed in _finish
        self._workers = workers or max(1, min(2, os.cpu_count() or 1))
        self._children, self._answers, self._collectors = [], [], []

    def _begin(self, shape):
        """Start the encoder processes (they take a few tens of milliseconds to import Pillow), and a
        thread for each that reads its answers as they come."""
        import queue
        import subprocess
        import sys
        import threading

        for k in range(self._workers):
            child = subprocess.Popen([sys.executable, "-P", str(ENCODER)], stdin=subprocess.PIPE, stdout=subprocess.PIPE)
            self._children.append(child)
            self._answers.append(queue.SimpleQueue())
            self._collectors.append(threading.Thread(target=_collect, args=(child.stdout, self._answers[-1]),
                                                     name=f"pipeline-gif_{k}", daemon=True))
            self._collectors[-1].start()
            widen_pipe(child.stdin)
            self._send(child, self.colours.tobytes())

    def _send(self, child, data):
        try:
            child.stdin.write(data)
            child.stdin.flush()
        except BrokenPipeError:
            raise InputError(f"{self.name}: the GIF encoder stopped") from None

    def _receive(self, index):
        """Write the GIF bytes of frame ``index`` (sent to child ``index % workers``)."""
        data = self._answers[index % len(self._children)].get()
        if data is None:
            raise InputError(f"{self.name}: the GIF encoder stopped")
        self._fp.write(data)

    @property
    def _lag(self):
        """How many frames are sent and not yet answered, at most."""
        return DEPTH * len(self._children)

    def _colour(self, rgba):
        """A textured frame over the background, as indices of the nearest of the palette's colours (by a
        table of 32 x 32 x 32 boxes of RGB; the boxes' numbers in uint16, 5 ms at 1024x1024 where intp took 16)."""
        import cv2

        r, g, b = cv2.split(super()._colour(rgba))
        box = np.left_shift(r >> 3, 10, dtype=np.uint16)
        box |= np.left_shift(g >> 3, 5, dtype=np.uint16)
        box |= b >> 3
        return np.take(self._lut, box)

    def _append(self, coverage):
        import struct

        h, w = coverage.shape
        if self._previous is None:  # the header, with the screen size, the palette and the loop
            from PIL import GifImagePlugin, Image

            im = Image.frombytes("P", (w, h), bytes(w * h))
            im.putpalette(self.colours.tobytes())  # given to getheader instead, it takes 40 ms to remap
            header, _ = GifImagePlugin.getheader(im, None, {"loop": 0})
            self._fp.writelines(header)
            box = (0, 0, w, h)
        else:  # only the rectangle that changed is drawn again
            import cv2

            x, y, bw, bh = cv2.boundingRect(cv2.absdiff(coverage, self._previous))  # of the pixels that differ
            box = (x, y, x + bw, y + bh) if bw else (0, 0, 1, 1)
        end = _gif_end(self.count, self.fps, self._ends)
        delay, self._ends = end - self._ends, end
        part = np.ascontiguousarray(coverage[box[1]:box[3], box[0]:box[2]])
        child = self._children[self.count % len(self._children)]
        self._send(child, struct.pack("<IIIII", part.shape[0], part.shape[1], box[0], box[1], delay))
        self._send(child, memoryview(part).cast("B"))
        self._previous = coverage
        if self.count >= self._lag - 1:  # the oldest frame in hand: its bytes are ready first
            self._receive(self.count - self._lag + 1)

    def _finish(self):
        try:
            if not self._fp.closed:
                try:
                    for index in range(max(0, self.count - self._lag + 1), self.count):
                        self._receive(index)
                    self._fp.write(b";")
                finally:
                    self._fp.close()  # a full disk may refuse even this: the children are stopped all the same
        finally:
            self._stop()

    def _stop(self):
        for child in self._children:  # all told first, so that they end together
            try:
                child.stdin.close()
            except OSError:
                pass
        for child in self._children:
            if child.poll() is None:
                try:
                    child.wait(timeout=5)
                except Exception:  # noqa: BLE001 - a child that does not end is killed
                    child.kill()
                    child.wait()
        for collector in self._collectors:  # they end at the children's end of their pipes
            collector.join(timeout=5)
        for child in self._children:
            child.stdout.close()

    def abort(self):
        for child in self._children:
            child.kill()
        super().abort()


def _nearest_colours(colours):
    """For each of the 32 x 32 x 32 boxes of RGB (5 bits a channel), the index of the colour of
    ``colours`` (256, 3) nearest its centre: (32768,) uint8 (OpenCV's brute-force search: 12 ms, where numpy's
    distances and argmin took 50 to 120)."""
    import cv2

    centres = (np.stack(np.meshgrid(np.arange(32), np.arange(32), np.arange(32), indexing="ij"), -1).reshape(-1, 3) * 8
               + 4).astype(np.float32)
    _, nearest = cv2.batchDistance(centres, np.asarray(colours, np.float32), cv2.CV_32F, normType=cv2.NORM_L2SQR, K=1)
    return nearest.ravel().astype(np.uint8)


def _collect(stream, answers):
    """Put each answer of an encoder child (its frame's GIF bytes) in ``answers`` as it comes; None
    once the child has stopped (at the end, or killed)."""
    try:
        while True:
            head = stream.read(4)
            if len(head) < 4:
                break
            size = int.from_bytes(head, "little")
            data = stream.read(size)
            if len(data) < size:
                break
            answers.put(data)
    except (OSError, ValueError):  # the pipe closed under it (the writer aborted)
        pass
    answers.put(None)
