"""Shared shapes for the tests: small hand-made polygons with exact coordinates, the real
silhouettes of data/ (read with OpenCV, as a plain largest-contour extraction), and hypothesis
strategies for random polygons. Test modules import it as ``shapes`` (tests/ is on pytest's
pythonpath); conftest.py turns the data pairs into a fixture."""

import os
import shutil
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np
from hypothesis import strategies as st

from pipeline.contour import largest_contour
from pipeline.sampling import resample

DATA = Path(__file__).resolve().parent.parent / "data"

# ---- hand-made shapes, counterclockwise, exact coordinates -------------------------------------
SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
#: a 12-gon whose odd vertices lie on both sides of their coarse segments
ZIGZAG = np.array(
    [[0, 0], [2, -1], [4, 0], [5, 2], [6, 4], [4, 4.5], [2, 6], [1.5, 5], [0, 4], [-1, 3], [-2, 2], [-0.5, 1.0]],
    dtype=float,
)
#: 12 vertices with an exactly collinear run, a fold (a vertex going straight back) and a repeated point
SPECIAL = np.array(
    [[0, 0], [1, 0], [2, 0], [3, 0], [4, 0], [4, 1], [4, 2], [5, 2], [4, 2], [4, 2], [2, 3], [0, 2]],
    dtype=float,
)


def star(n, *, arms=5, depth=0.3, phase=0.0, scale=1.0):
    """A smooth star of n vertices, counterclockwise, vertex 0 on the positive x axis."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = scale * (1 + depth * np.cos(arms * t + phase))
    return np.c_[r * np.cos(t), r * np.sin(t)]


def spiral(n):
    """A thick spiral arm: its default coarse triangle (vertices 0, n/3, 2n/3) is clockwise."""
    k = n // 2
    s = np.linspace(0, 1, k)
    ang = 0.3 + 3.6 * np.pi * s
    outer = np.c_[(1.0 + 2.0 * s) * np.cos(ang), (1.0 + 2.0 * s) * np.sin(ang)]
    inner = np.c_[(0.6 + 2.0 * s) * np.cos(ang), (0.6 + 2.0 * s) * np.sin(ang)]
    p = np.concatenate([outer, inner[::-1]])
    return p if _area(p) > 0 else p[::-1].copy()


def u_shape(gap=0.25, arm=30.0, length=150.0, wave=6.0):
    """A U whose two arms' facing sides wave alike ``gap`` px apart, one with vertices every 4 px, the other every
    3.3 (so that they do not face each other): a ring whose parts nearly touch."""
    up, down = np.arange(arm, length, 4.0), np.arange(length, arm, -3.3)
    right = 2 * arm + gap + wave
    ring = [np.c_[np.linspace(0, right, 20, endpoint=False), np.zeros(20)],  # the bottom
            np.c_[np.full(40, right), np.linspace(0, length, 40, endpoint=False)],  # the right arm's outside
            np.c_[np.linspace(right, arm + gap + wave * np.sin(length / 8), 10, endpoint=False), np.full(10, length)],
            np.c_[arm + gap + wave * np.sin(down / 8), down],  # the right arm's inside, down
            np.c_[arm + gap / 2 + wave * np.sin(arm / 8), arm],  # the bottom of the gap
            np.c_[arm + wave * np.sin(up / 8), up],  # the left arm's inside, up
            np.c_[np.linspace(arm + wave * np.sin(length / 8), 0, 10, endpoint=False), np.full(10, length)],
            np.c_[np.zeros(40), np.linspace(length, 0, 40, endpoint=False)]]  # the left arm's outside
    return np.concatenate(ring) + 50.0


def jacobian(m):
    """The Jacobian determinant of a map sampled on pixels, (H, W, 2) -> (H, W), by central differences."""
    m = m.astype(np.float64)
    return (np.gradient(m[..., 0], axis=1) * np.gradient(m[..., 1], axis=0)
            - np.gradient(m[..., 0], axis=0) * np.gradient(m[..., 1], axis=1))


def _area(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)


# ---- real silhouettes ---------------------------------------------------------------------------
@lru_cache(maxsize=None)
def data_contour(name, n=768):
    """Contour of data/<name>.png, resampled to n points (a read-only array)."""
    img = cv2.imread(str(DATA / f"{name}.png"), cv2.IMREAD_GRAYSCALE)
    p = resample(largest_contour(img > 127), n)
    p.setflags(write=False)
    return p


MPEG7_CLASSES = sorted({p.stem.rsplit("-", 1)[0] for p in (DATA / "mpeg7").glob("*.png")})


def mpeg7_pair(cls):
    names = sorted(p.stem for p in (DATA / "mpeg7").glob(f"{cls}-*.png"))
    return f"mpeg7/{names[0]}", f"mpeg7/{names[1]}"


MAPS = sorted(p.stem for p in (DATA / "maps").glob("*.png"))
DATA_PAIRS = [mpeg7_pair(c) for c in MPEG7_CLASSES] + [
    (f"maps/{MAPS[i]}", f"maps/{MAPS[(i + 1) % len(MAPS)]}") for i in range(len(MAPS))
]


@lru_cache(maxsize=None)
def archive_contour(stem, n=768):
    """Contour of one of the 1400 original MPEG-7 GIFs in data/mpeg7/full.tar.gz (held-out shapes:
    members 4 and up are not among data/'s PNGs), resampled to n points (a read-only array)."""
    import io
    import tarfile

    import imageio.v3 as iio

    from pipeline.images import mask_from_pixels

    with tarfile.open(DATA / "mpeg7" / "full.tar.gz") as tar:
        data = tar.extractfile(f"MPEG7_CE-Shape-1/{stem}.gif").read()
    p = resample(largest_contour(mask_from_pixels(iio.imread(io.BytesIO(data), index=0))), n)
    p.setflags(write=False)
    return p


# ---- hypothesis strategies ----------------------------------------------------------------------
@st.composite
def polygons(draw, *, coarse=3, max_level=6, min_level=1):
    """Random star-shaped counterclockwise polygons of coarse * 2**n vertices.

    Radii are random, and random runs of vertices are replaced by exactly collinear points on
    the chord between their ends, so that flat details occur."""
    level = draw(st.integers(min_level, max_level))
    n = coarse * 2**level
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 2 * np.pi, n))
    t = np.linspace(0, 2 * np.pi, n, endpoint=False) * 0.5 + t * 0.5  # keep angles apart
    r = np.exp(rng.normal(0, draw(st.sampled_from([0.05, 0.2, 0.4])), n))
    p = np.c_[r * np.cos(t), r * np.sin(t)] * draw(st.sampled_from([1.0, 300.0]))
    for _ in range(draw(st.integers(0, 3))):
        i, k = int(rng.integers(0, n)), int(rng.integers(2, max(3, n // 4)))
        j = (i + k) % n
        w = np.linspace(0, 1, k + 1)[1:-1, None]
        p[(i + np.arange(1, k)) % n] = (1 - w) * p[i] + w * p[j]
    if _area(p) <= 0:
        p = p[::-1].copy()
    return p


def grey(path):
    """A picture as grey levels (0 background), whatever its colour channels."""
    import imageio.v3 as iio

    image = np.asarray(iio.imread(path), dtype=np.float64)
    return image[..., :3].mean(axis=-1) if image.ndim == 3 else image


def label_rows(sheet, cells):
    """The label strips under each row of a contact sheet whose rows are ``cells`` high (plus label and gap)."""
    from pipeline.render import LABEL_HEIGHT

    step = cells + LABEL_HEIGHT + 4
    count = (sheet.shape[0] + 4) // step
    return [sheet[r * step + cells : r * step + cells + LABEL_HEIGHT] for r in range(count)]


# ---- a real browser: Debian's headless Chromium through its chromedriver ----------------------
CHROMEDRIVER = shutil.which("chromedriver")
#: .ci/run sets this: there a missing browser is a failure, not a skip.
REQUIRE_BROWSER = os.environ.get("MRMORPH_REQUIRE_BROWSER") == "1"


def chromium(*, logging=False):
    """A Selenium driver of headless Chromium at one device pixel per CSS pixel (skips the test, or
    fails it under .ci/run, when the browser is missing)."""
    import pytest

    if CHROMEDRIVER is None:
        if REQUIRE_BROWSER:
            pytest.fail("chromedriver is missing (apt-get install chromium chromium-driver)")
        pytest.skip("no chromedriver: apt-get install chromium chromium-driver")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1200,900",
                "--force-device-scale-factor=1", "--hide-scrollbars", "--disable-background-networking"):
        options.add_argument(arg)
    if logging:
        options.set_capability("goog:loggingPrefs", {"performance": "ALL"})
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser:
        options.binary_location = browser
    return webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=options)
