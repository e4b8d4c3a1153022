"""The GIF encoder child of :class:`pipeline.writers.gif.GifWriter`, run as a script.

It reads the palette (768 bytes) from stdin, then for each frame a header of five little-endian
uint32 (height, width, left, top, delay in 10 ms) and the pixels of the frame's rectangle (palette
indices), and answers on stdout with the frame's GIF bytes, preceded by their length (uint32).
It imports Pillow and nothing of the package, so that it starts in a few tens of milliseconds.
"""

import os
import struct
import sys

from PIL import GifImagePlugin, Image


def main():
    src, out = sys.stdin.buffer, sys.stdout.buffer
    palette = src.read(768)
    while True:
        head = src.read(20)
        if len(head) < 20:
            break
        h, w, x, y, delay = struct.unpack("<IIIII", head)
        im = Image.frombytes("P", (w, h), src.read(h * w))
        im.putpalette(palette)
        data = b"".join(GifImagePlugin.getdata(im, offset=(x, y), duration=10 * delay, disposal=1))
        out.write(struct.pack("<I", len(data)) + data)
        out.flush()
    # every answer is flushed and nothing else is held: leave without the interpreter's teardown,
    # which the writer would wait for (tens of milliseconds with Pillow loaded)
    os._exit(0)


if __name__ == "__main__":
    main()
