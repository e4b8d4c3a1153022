"""PNG: a folder of frames (``frame_00000.png``, ...), and single images (contact sheets, diffs), by Pillow."""

import numpy as np
from PIL import Image

from ..atomic import Transaction, describe
from ..errors import InputError
from . import FrameWriter

__all__ = ["PngFolderWriter", "write_png", "write_png_to"]


class PngFolderWriter(FrameWriter):
    """A folder of ``frame_00000.png``, ``frame_00001.png``, ... (RGB; RGBA for textured frames, transparent
    outside the shape).

    An existing folder is replaced only if it holds nothing but such frames (see
    :func:`pipeline.options.check_frames_folder`).
    """

    def _colour(self, rgba):
        return rgba  # kept as it is: transparent outside the shape

    def _append(self, coverage):
        if coverage.ndim == 3:  # a picture: zlib's fastest level (photo-like frames take 5 times longer at 6)
            Image.fromarray(coverage).save(self.path / f"frame_{self.count:05d}.png", format="PNG", compress_level=1)
        else:
            Image.fromarray(self.colours[coverage]).save(self.path / f"frame_{self.count:05d}.png", format="PNG")


def write_png(path, image):
    """Write an RGB or gray uint8 image to ``path`` (PNG), whole or not at all."""
    with Transaction() as outputs:
        write_png_to(outputs.stage(path), image)


def write_png_to(staged, image):
    """Write a PNG into a staged output."""
    try:
        Image.fromarray(np.asarray(image, dtype=np.uint8)).save(staged.path, format="PNG")
    except OSError as exc:
        raise InputError(f"{staged.target}: cannot write it ({describe(exc)})") from None
