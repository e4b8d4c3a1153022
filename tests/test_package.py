import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CORE = ("geometry", "sampling", "correspondence", "multires", "arap", "flow", "mr", "baselines", "methods", "contour", "errors",
        "choices", "options")
HEAVY = ("tqdm", "cv2", "imageio", "imageio_ffmpeg", "skimage", "shapely", "matplotlib", "PIL", "scipy")


def _fresh(code):
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)


def test_the_core_imports_with_every_io_library_blocked():
    """The geometry core imports with none of the heavy libraries, and computes with numpy and
    shapely alone: shapely's is_simple is the one predicate of the hierarchy search and the reports."""
    blocked = "; ".join(f"sys.modules[{m!r}] = None" for m in HEAVY)
    out = _fresh(f"import sys; {blocked}\nimport pipeline\nfrom pipeline import {', '.join(CORE)}\nprint('ok')")
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
    blocked = "; ".join(f"sys.modules[{m!r}] = None" for m in HEAVY if m != "shapely")
    code = (
        f"import sys; {blocked}\n"
        "import numpy as np, pipeline\n"
        f"from pipeline import {', '.join(CORE)}\n"
        "t = np.linspace(0, 2 * np.pi, 48, endpoint=False)\n"
        "a = np.c_[np.cos(t), np.sin(t)]\n"
        "b = pipeline.correspond(a, 2 * a, match='elastic')\n"
        "s = a * (1 + 0.6 * np.cos(5 * t))[:, None]\n"
        "print(pipeline.morph(a, b, [0.0, 1.0]).shape, pipeline.flow.Flow(s).until(0.1).end.shape)\n"
    )
    out = _fresh(code)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "(2, 48, 2) (48, 2)"


def test_importing_the_package_loads_nothing_heavy():
    """Not even numpy, nor the package metadata: the public names load on first use."""
    unwanted = HEAVY + ("numpy", "importlib.metadata")
    out = _fresh("import sys, pipeline; print(sorted(m for m in %r if m in sys.modules))" % (unwanted,))
    assert out.returncode == 0 and out.stdout.strip() == "[]", out.stdout + out.stderr


@pytest.mark.parametrize("argv", [
    ["--help"], ["morph", "--help"], ["sweep", "--help"], ["--version"], ["a.png", "b.png", "--frames", "0"],
    ["a.png", "b.png", "--level", "2", "--levels", "3,4"], ["a.png", "b.png", "-o", "out.avi"],
    ["a.png", "b.png", "--color", "mauve"], ["a.png", "b.png", "--method", "cubic"],
    ["sweep", "a.png", "b.png", "-o", "r", "--frames", "1"],
])
def test_help_and_refusals_of_options_answer_without_numpy(argv, tmp_path):
    code = ("import sys\nfrom pipeline.cli import main\n"
            f"try:\n    code = main({argv!r})\nexcept SystemExit as exc:\n    code = exc.code\n"
            "print(code, 'numpy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[-2:] == ["0" if argv[-1] in ("--help", "--version") else "2", "False"], out.stdout + out.stderr


def test_every_name_the_readme_uses_is_reachable():
    """`pipeline.x` and `pipeline.x.y` in README's code resolve, lazily loaded where they need I/O libraries."""
    text = (ROOT / "README.md").read_text()
    names = sorted(set(re.findall(r"\bpipeline\.([a-z_][A-Za-z_0-9]*(?:\.[A-Za-z_][A-Za-z_0-9]*)?)", text)))
    assert "metrics.report" in names and "morph_images" in names  # the README's own examples
    code = ("import pipeline\n"
            f"for n in {names!r}:\n"
            "    obj = pipeline\n"
            "    for part in n.split('.'):\n"
            "        obj = getattr(obj, part)\n")
    out = _fresh(code)
    assert out.returncode == 0, out.stderr


def test_all_lists_public_names_only_and_each_resolves():
    import pipeline

    for name in pipeline.__all__:
        assert not name.startswith("_"), name
        assert getattr(pipeline, name) is not None
    assert set(pipeline.__all__) <= set(dir(pipeline))
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        _ = pipeline.nothing


def test_one_version_source():
    from importlib import metadata

    import pipeline

    assert pipeline.__version__ == metadata.version("pipeline")
    assert f'version = "{pipeline.__version__}"' in (ROOT / "pyproject.toml").read_text()


def test_the_wheel_ships_the_default_pair(tmp_path):
    """After a plain `pip install .` (not editable), `mrmorph` must still find France and Germany."""
    from pipeline.options import DEFAULT_PAIR

    package = Path(__import__("pipeline").__file__).parent
    assert all(p.is_file() and package in p.parents for p in DEFAULT_PAIR)
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
                           capture_output=True, text=True, timeout=300)
    assert built.returncode == 0, built.stderr
    (wheel,) = tmp_path.glob("pipeline-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert {"pipeline/data/france.png", "pipeline/data/germany.png"} <= set(names)


def test_every_python_example_of_the_readme_runs_and_its_shapes_hold(tmp_path):
    """Each ```python block of README runs as written (from a folder where data/ is the clone's), and
    every shape its comments state, ``name = ...  # (101, 768, 2)``, is the array's shape."""
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
    assert blocks
    (tmp_path / "data").symlink_to(ROOT / "data")
    for block in blocks:
        claims = re.findall(r"^(\w+) = .*#\s*(\([\d, ]+\))", block, flags=re.M)
        checks = "".join(f"\nassert tuple({name}.shape) == {shape}, ({name!r}, {name}.shape)" for name, shape in claims)
        out = subprocess.run([sys.executable, "-c", block + checks], capture_output=True, text=True, cwd=tmp_path)
        assert out.returncode == 0, out.stderr
    assert (tmp_path / "france.npz").is_file()  # the example's level-of-detail compression wrote its file


def test_every_submodule_is_reachable_from_the_package():
    """`pipeline.<module>` loads on first use for every module and subpackage of the package."""
    import pipeline

    names = sorted(p.stem if p.is_file() else p.name for p in (ROOT / "pipeline").iterdir()
                   if (p.suffix == ".py" and not p.stem.startswith("_")) or (p / "__init__.py").exists())
    assert "coverage" in names and "mr" in names
    assert sorted(pipeline._SUBMODULES) == names
