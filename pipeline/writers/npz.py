"""The one NPZ writer: arrays into a ``.npz`` file (``np.load`` reads it), whole or not at all.

It writes ``--curves`` (where the frames' arrays are streamed chunk by chunk from the frame store,
so that memory stays flat in the number of frames) and :meth:`pipeline.MRCurve.save`.
"""

import zipfile
from typing import Iterable, NamedTuple

import numpy as np

from ..atomic import Transaction, describe
from ..errors import InputError

__all__ = ["Streamed", "write_npz", "save_npz"]


class Streamed(NamedTuple):
    """A float64 array of ``shape`` given as consecutive ``chunks`` along its first axis."""

    shape: tuple
    chunks: Iterable


def write_npz(staged, arrays):
    """Write ``arrays`` (name -> ndarray or :class:`Streamed`) into the staged output ``staged``."""
    try:
        with zipfile.ZipFile(staged.path, "w", compression=zipfile.ZIP_DEFLATED, allowZip64=True) as zf:
            for name, value in arrays.items():
                if isinstance(value, Streamed):
                    with zf.open(f"{name}.npy", "w", force_zip64=True) as fp:
                        header = {"descr": "<f8", "fortran_order": False, "shape": tuple(value.shape)}
                        np.lib.format.write_array_header_2_0(fp, header)
                        for chunk in value.chunks:
                            fp.write(np.ascontiguousarray(chunk, dtype="<f8").tobytes())
                else:
                    with zf.open(f"{name}.npy", "w") as fp:
                        np.lib.format.write_array(fp, np.asarray(value), allow_pickle=False)
    except OSError as exc:
        raise InputError(f"{staged.target}: cannot write it ({describe(exc)})") from None


def save_npz(path, arrays):
    """:func:`write_npz` to ``path``, renamed over it only when complete (:mod:`pipeline.atomic`)."""
    with Transaction() as outputs:
        write_npz(outputs.stage(path), arrays)
