"""H.264 MP4 (yuv420p) by the ffmpeg of imageio-ffmpeg, fed raw frames on a pipe."""

import tempfile

import numpy as np

from ..errors import InputError
from ..options import MP4_CRF, MP4_PRESET
from . import FrameWriter, widen_pipe

__all__ = ["Mp4Writer"]

class Mp4Writer(FrameWriter):
    """H.264 MP4 (yuv420p) by the ffmpeg of imageio-ffmpeg, fed raw frames on a pipe.

    Gray colours go to x264 in its own format, yuv420p: the luma plane by a lookup table from the
    coverage (the studio range ffmpeg's own gray conversion gives, ``round(16 + 219 g / 255)``,
    so the video is the same bit for bit) and constant chroma planes, so that ffmpeg converts
    nothing; other colours go as RGB by a lookup table (OpenCV). Odd sizes are padded by one
    background pixel. ffmpeg's messages are kept in a file and its exit status is checked on
    close, so a full disk is an error, not a broken video.
    """

    def __init__(self, path, colours, *, fps, name=None, crf=MP4_CRF, preset=MP4_PRESET, textured=False):
        super().__init__(path, colours, name=name, textured=textured)
        self.fps, self.crf, self.preset = fps, crf, preset
        self.gray = not self.textured and bool(np.all(self.colours == self.colours[:, :1]))
        if self.gray:  # full-range gray to studio-range luma, as ffmpeg's swscale does it
            self._lut = np.round(16 + self.colours[:, 0] * (219 / 255)).astype(np.uint8)
        else:
            self._lut = self.colours[:, None, :]
        self._chroma = None
        self._proc = None
        self._log = None

    def _begin(self, shape):
        import subprocess

        import imageio_ffmpeg

        h, w = shape[0] + shape[0] % 2, shape[1] + shape[1] % 2  # yuv420p: even sides

        cmd = [
            imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-nostdin", "-loglevel", "error", "-y",
            "-f", "rawvideo", "-pix_fmt", "yuv420p" if self.gray else "rgb24", "-s", f"{w}x{h}", "-framerate", f"{self.fps}",
            "-i", "-", "-an", "-c:v", "libx264", "-preset", self.preset, "-crf", str(self.crf), "-pix_fmt", "yuv420p",
            "-f", "mp4", str(self.path),
        ]
        self._log = tempfile.TemporaryFile()  # noqa: SIM115 - closed in _finish
        self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self._log)
        widen_pipe(self._proc.stdin)
        if self.gray:  # both chroma planes of every frame: neutral
            self._chroma = memoryview(np.full(2 * (h // 2) * (w // 2), 128, dtype=np.uint8)).cast("B")

    def _append(self, coverage):
        import cv2

        h, w = coverage.shape[:2]
        ph, pw = h + h % 2, w + w % 2
        if (ph, pw) != (h, w):
            fill = tuple(int(c) for c in self.colours[0]) if coverage.ndim == 3 else 0
            coverage = cv2.copyMakeBorder(coverage, 0, ph - h, 0, pw - w, cv2.BORDER_CONSTANT, value=fill)
        if coverage.ndim == 3:  # a textured frame, drawn over the background already
            frame = coverage
        elif self.gray:
            frame = cv2.LUT(coverage, self._lut)
        else:
            frame = cv2.LUT(cv2.merge([coverage] * 3), self._lut)
        try:
            self._proc.stdin.write(memoryview(np.ascontiguousarray(frame)).cast("B"))
            if self._chroma is not None:
                self._proc.stdin.write(self._chroma)
        except BrokenPipeError:
            self._proc.wait()
            raise InputError(f"{self.name}: ffmpeg stopped ({self._reason()})") from None

    def _reason(self):
        self._log.seek(0)
        lines = [ln.strip() for ln in self._log.read().decode(errors="replace").splitlines() if ln.strip()]
        return lines[-1] if lines else f"exit status {self._proc.returncode}"

    def _finish(self):
        if self._proc is None:
            return
        proc, self._proc = self._proc, None
        try:
            try:
                proc.stdin.close()
            except BrokenPipeError:
                pass
            proc.wait()
            if proc.returncode != 0:
                self._proc = proc
                reason = self._reason()
                self._proc = None
                raise InputError(f"{self.name}: ffmpeg could not write it ({reason})")
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            self._log.close()

    def abort(self):
        if self._proc is not None:
            self._proc.kill()
        super().abort()
