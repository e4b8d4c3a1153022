"""pipeline: multiresolution morphing of planar shapes.

An implementation of S. Hahmann, G.-P. Bonneau, B. Caramiaux, M. Cornillac, "Multiresolution
morphing for planar curves", Computing 79(2-4):197-209, 2007.

Contour convention, everywhere in the package: ``points : ndarray of shape (N, 2), float64``,
(x, y), closed, last vertex not repeated, counterclockwise = positive shoelace area in the
coordinates given (in image coordinates, y down, that is clockwise on the screen).
"""

__version__ = "0.1.0"

from .arap import RigidPath, common_triangulation
from .compose import load_contour, morph_images
from .contour import largest_contour, start_at_min_x
from .correspond import MATCHES, correspond
from .errors import InputError
from .geometry import crossing_frames, extent, orient_ccw, procrustes_distance, signed_area
from .morph import METHODS, MRMorph, morph, morph_sequence
from .multires import Details, MRCurve, decompose, from_angle_length, to_angle_length
from .io import NotBinaryWarning, open_writer, read_mask
from .resample import resample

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
    "load_contour",
    "morph_images",
    "largest_contour",
    "start_at_min_x",
    "NotBinaryWarning",
    "open_writer",
    "read_mask",
]
