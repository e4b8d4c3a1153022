"""pipeline: multiresolution morphing of planar shapes (Hahmann, Bonneau, Caramiaux, Cornillac 2007)."""
from .errors import InputError
from .geometry import extent, orient_ccw, signed_area
from .multires import Details, MRCurve, decompose, from_angle_length, to_angle_length

__all__ = ["InputError", "extent", "orient_ccw", "signed_area",
           "Details", "MRCurve", "decompose", "from_angle_length", "to_angle_length"]
