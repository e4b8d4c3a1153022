"""Draw the shapes of data/drawn/: a spiral stroke, a circle and a square, as a user would by hand.

    python scripts/draw_shapes.py          # writes data/drawn/{spiral,circle,square}.png

Nobody's hand drew them: the spiral is a pen stroke along an Archimedean spiral of three turns
whose radius and pen width wobble smoothly (seeded noise, as a mouse or a tablet gives), drawn
with OpenCV's anti-aliased polylines and thresholded; the circle and the square are filled
with their outlines wobbling a little. 512 x 512 pixels, white on black.
"""

from pathlib import Path

import cv2
import numpy as np

OUT = Path(__file__).resolve().parent.parent / "data" / "drawn"
SIZE = 512


def wobble(count, rng, *, amount, smooth=40):
    """Smooth noise of ``count`` samples, about ``amount`` in size."""
    raw = rng.normal(size=count + 2 * smooth)
    kernel = np.hanning(2 * smooth + 1)
    return np.convolve(raw, kernel / kernel.sum(), mode="same")[smooth:-smooth] * amount * 4


def spiral(rng):
    img = np.zeros((SIZE, SIZE), np.uint8)
    s = np.linspace(0, 1, 1500)
    angle = 0.4 + 3 * 2 * np.pi * s
    radius = 18 + 205 * s + wobble(len(s), rng, amount=3)
    pts = np.c_[SIZE / 2 + radius * np.cos(angle), SIZE / 2 - radius * np.sin(angle)]
    width = 20 + wobble(len(s), rng, amount=2)
    for i in range(len(s) - 1):  # a pen of varying width: short pieces
        a, b = pts[i], pts[i + 1]
        cv2.line(img, tuple(np.round(a * 16).astype(int)), tuple(np.round(b * 16).astype(int)), 255,
                 int(round(width[i])), cv2.LINE_AA, shift=4)
    return np.where(img > 127, 255, 0).astype(np.uint8)


def filled(rng, outline):
    img = np.zeros((SIZE, SIZE), np.uint8)
    cv2.fillPoly(img, [np.round(outline * 16).astype(np.int32)], 255, cv2.LINE_AA, shift=4)
    return np.where(img > 127, 255, 0).astype(np.uint8)


def circle(rng):
    t = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    r = 190 + wobble(len(t), rng, amount=2.5)
    return filled(rng, np.c_[SIZE / 2 + r * np.cos(t), SIZE / 2 + r * np.sin(t)])


def square(rng):
    side = np.linspace(-170, 170, 200, endpoint=False)
    edges = [np.c_[side, -170 + 0 * side], np.c_[170 + 0 * side, side], np.c_[-side, 170 + 0 * side],
             np.c_[-170 + 0 * side, -side]]
    p = np.concatenate(edges)
    p += np.c_[wobble(len(p), rng, amount=1.5), wobble(len(p), rng, amount=1.5)]
    return filled(rng, p + SIZE / 2)


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    for name, draw in (("spiral", spiral), ("circle", circle), ("square", square)):
        cv2.imwrite(str(OUT / f"{name}.png"), draw(np.random.default_rng(2026)))
        print(OUT / f"{name}.png")


if __name__ == "__main__":
    main()
