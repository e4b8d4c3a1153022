"""pipeline: multiresolution morphing of planar shapes.

An implementation of S. Hahmann, G.-P. Bonneau, B. Caramiaux, M. Cornillac, "Multiresolution
morphing for planar curves", Computing 79(2-4):197-209, 2007.

Contour convention, everywhere in the package: ``points : ndarray of shape (N, 2), float64``,
(x, y), closed, last vertex not repeated, counterclockwise = positive shoelace area in the
coordinates given (in image coordinates, y down, that is clockwise on the screen). A shape of
several rings (``--parts all``, :mod:`pipeline.rings`) has its parts so and its holes the other way
(clockwise), each hole with its part.

The public names below are loaded on first use, each from the one module that defines it, so that
``import pipeline`` costs nothing and the command answers ``--help`` before numpy is loaded. The
geometry core (``geometry``, ``sampling``, ``correspondence``, ``multires``, ``arap``, ``flow``, ``mr``,
``baselines``, ``methods``) computes with numpy alone, and with GEOS (shapely, in
``pipeline.crossings`` and ``pipeline.validity``) for its predicates, whether a frame is simple and
whether a frame of several rings is valid; scipy's assignment matches rings (``pipeline.ringmatch``). Every submodule resolves
without an explicit import too: ``pipeline.metrics.report``.
"""

#: Every public name, and the module that defines it.
_PUBLIC = {
    "InputError": "errors",
    "METHODS": "choices",
    "MATCHES": "choices",
    "PARTS": "choices",
    "extent": "geometry",
    "orient_ccw": "geometry",
    "signed_area": "geometry",
    "start_at_min_x": "geometry",
    "procrustes_distance": "geometry",
    "resample": "sampling",
    "correspond": "correspondence",
    "Details": "multires",
    "MRCurve": "multires",
    "decompose": "multires",
    "from_angle_length": "multires",
    "to_angle_length": "multires",
    "RigidPath": "arap",
    "common_triangulation": "arap",
    "MRMorph": "mr",
    "morph": "methods",
    "morph_sequence": "methods",
    "largest_contour": "contour",
    "load_contour": "shapes",
    "load_rings": "shapes",
    "trace_rings": "rings",
    "Rings": "rings",
    "PartsMorph": "parts",
    "morph_images": "compose",
    "NotBinaryWarning": "images",
    "read_mask": "images",
    "read_svg": "svg",
    "text_rings": "text",
    "open_writer": "writers",
}
#: The submodules, loaded on first use (``pipeline.metrics`` and so on).
_SUBMODULES = ("arap", "atomic", "baselines", "choices", "cli", "compose", "contour", "correspondence", "coverage",
               "crossings", "errors", "flow", "folds", "geometry", "harmonic", "images", "methods", "metrics", "mr",
               "multires", "mvc", "options", "parsing", "parts", "partsfix", "plan", "regress", "render",
               "ringmatch", "rings", "sampling", "shapes", "signals", "sinks", "stopwatch", "stream", "svg", "sweep",
               "testing", "text", "texture", "tracks", "triangulation", "validity", "warp", "writers")

__all__ = list(_PUBLIC)


def __getattr__(name):
    import importlib  # here, not at the top: the command's first act (pipeline.__main__) loads only what it needs

    if name in _PUBLIC:
        value = getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
        globals()[name] = value
        return value
    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    if name == "__version__":  # the installed distribution's, read when asked
        from importlib import metadata

        try:
            return metadata.version("pipeline")
        except metadata.PackageNotFoundError:  # run from a source tree that is not installed
            return "0+unknown"
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__) | set(_SUBMODULES))
