"""pipeline: multiresolution morphing of planar shapes.

An implementation of S. Hahmann, G.-P. Bonneau, B. Caramiaux, M. Cornillac, "Multiresolution
morphing for planar curves", Computing 79(2-4):197-209, 2007.

Contour convention, everywhere in the package: ``points : ndarray of shape (N, 2), float64``,
(x, y), closed, last vertex not repeated, counterclockwise = positive shoelace area in the
coordinates given (in image coordinates, y down, that is clockwise on the screen).

The geometry core (``geometry``, ``resample``, ``correspond``, ``multires``, ``arap``, ``flow``,
``morph``) is imported with the package and computes with numpy, and with GEOS (shapely, loaded
when first needed) for its one predicate, whether a frame is simple: the morph's search asks it
of the same function as the reports (``pipeline.metrics.self_intersecting``). Everything that
reads or writes images, measures or runs sweeps is loaded on first use: ``pipeline.morph_images``,
``pipeline.metrics``, ``pipeline.sweep`` and the like resolve without an explicit import.
"""

import importlib
from importlib import metadata

from .arap import RigidPath, common_triangulation
from .contour import start_at_min_x
from .correspond import MATCHES, correspond
from .errors import InputError
from .geometry import crossing_frames, extent, orient_ccw, procrustes_distance, signed_area
from .morph import METHODS, MRMorph, morph, morph_sequence
from .multires import Details, MRCurve, decompose, from_angle_length, to_angle_length
from .resample import resample

try:
    __version__ = metadata.version("pipeline")
except metadata.PackageNotFoundError:  # run from a source tree that is not installed
    __version__ = "0+unknown"

#: Public names loaded on first use, and the module that defines each.
_LAZY = {
    "load_contour": "compose",
    "morph_images": "compose",
    "largest_contour": "contour",
    "NotBinaryWarning": "io",
    "open_writer": "io",
    "read_mask": "io",
}
#: Submodules loaded on first use (``pipeline.metrics`` and so on).
_SUBMODULES = ("atomic", "cli", "compose", "contour", "io", "metrics", "options", "regress", "render", "sweep", "testing")

__all__ = [
    "InputError",
    "crossing_frames",
    "extent",
    "orient_ccw",
    "signed_area",
    "procrustes_distance",
    "MATCHES",
    "correspond",
    "Details",
    "MRCurve",
    "decompose",
    "from_angle_length",
    "to_angle_length",
    "RigidPath",
    "common_triangulation",
    "METHODS",
    "MRMorph",
    "morph",
    "morph_sequence",
    "resample",
    "start_at_min_x",
    *_LAZY,
]


def __getattr__(name):
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__) | set(_SUBMODULES))
