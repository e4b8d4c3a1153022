"""The textured pictures of data/pictures/: two MPEG-7 silhouettes filled with two CC0 photographs of scikit-image's data.

    python scripts/texture_pictures.py

* ``camel_chelsea.png``: data/mpeg7/camel-1.png filled with ``skimage.data.chelsea()`` (Stefan van der
  Walt's cat Chelsea, CC0);
* ``horse_coffee.png``: data/mpeg7/horse-1.png filled with ``skimage.data.coffee()`` (a cup of coffee
  at Pikolo Espresso Bar by Rachel Michetti, CC0).

Each photograph is scaled to cover the silhouette's box (its aspect kept, centred) and cut out by the
mask: RGBA, alpha 255 inside the silhouette and 0 outside, so that ``mrmorph --texture`` reads the very
outline the silhouette has. Writes the files again only when they differ.
"""

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def cut_out(mask, photo):
    """``photo`` (h, w, 3) scaled to cover the box of ``mask`` and cut out by it: (H, W, 4) uint8."""
    import cv2

    ys, xs = np.nonzero(mask)
    y0, y1, x0, x1 = ys.min(), ys.max() + 1, xs.min(), xs.max() + 1
    k = max((y1 - y0) / photo.shape[0], (x1 - x0) / photo.shape[1])
    big = cv2.resize(photo, (int(np.ceil(photo.shape[1] * k)), int(np.ceil(photo.shape[0] * k))),
                     interpolation=cv2.INTER_AREA if k < 1 else cv2.INTER_CUBIC)
    oy, ox = (big.shape[0] - (y1 - y0)) // 2, (big.shape[1] - (x1 - x0)) // 2
    out = np.zeros(mask.shape + (4,), np.uint8)
    out[y0:y1, x0:x1, :3] = big[oy : oy + y1 - y0, ox : ox + x1 - x0]
    out[..., 3] = mask * np.uint8(255)
    out[..., :3][~mask] = 0
    return out


def main():
    import skimage.data
    from PIL import Image

    from pipeline.images import read_mask

    folder = ROOT / "data" / "pictures"
    folder.mkdir(exist_ok=True)
    for name, shape, photo in (("camel_chelsea.png", "camel-1.png", skimage.data.chelsea()),
                               ("horse_coffee.png", "horse-1.png", skimage.data.coffee())):
        picture = cut_out(read_mask(ROOT / "data" / "mpeg7" / shape), photo)
        target = folder / name
        if target.exists() and np.array_equal(np.asarray(Image.open(target)), picture):
            continue
        Image.fromarray(picture, "RGBA").save(target, optimize=True)
        print(f"wrote {target.relative_to(ROOT)}: {picture.shape[1]}x{picture.shape[0]}")


if __name__ == "__main__":
    main()
