import subprocess
import sys

import pipeline


def test_public_names_are_exported():
    for name in pipeline.__all__:
        assert hasattr(pipeline, name), name


def test_geometry_core_imports_without_opencv_or_imageio():
    code = (
        "import sys; sys.modules['cv2'] = None; sys.modules['imageio'] = None; sys.modules['skimage'] = None\n"
        "import numpy as np, pipeline\n"
        "from pipeline import multires, arap, morph, geometry, correspond, resample\n"
        "t = np.linspace(0, 2 * np.pi, 48, endpoint=False)\n"
        "a = np.c_[np.cos(t), np.sin(t)]\n"
        "b = pipeline.correspond(a, 2 * a, match='elastic')\n"
        "print(pipeline.morph(a, b, [0.0, 1.0]).shape)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "(2, 48, 2)"
