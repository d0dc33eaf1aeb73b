"""Point-cloud files: PLY through ``plyfile``, PCD through ``pypcd4``, ``.npy``.

A thin wrapper over maintained libraries: whatever they raise on a broken
file (a bad header, truncated data, no x/y/z) becomes one :class:`InputError`
line naming the file. :func:`read_cloud` is what a user's cloud goes
through: NaN / infinite points dropped, none left refused. PLY is written
binary little-endian, the same bytes for the same points.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np

from bumperlab.errors import InputError
from bumperlab.yaml12 import open_regular_file
from bumperlab.io import read_input_bytes
from bumperlab.io.atomic import write_bytes_atomic
from bumperlab.text import shorten

#: The file suffixes :func:`read_cloud` reads.
CLOUD_SUFFIXES = (".pcd", ".ply", ".npy")
#: Largest point-cloud file read, bytes (4 GiB: 10^8 points of 40 bytes).
MAX_CLOUD_BYTES = 4 << 30


def _why(exc: Exception) -> str:
    """A library's exception as a few words on one line."""
    errors = getattr(exc, "errors", None)
    if callable(errors):   # pypcd4 checks its header with pydantic: name the keys
        try:
            keys = sorted({str(e["loc"][0]).upper() for e in errors() if e.get("loc")})
        except Exception:  # not pydantic's errors() after all
            keys = []
        if keys:
            return f"header lacks or garbles {', '.join(keys)}"
    text = " ".join(str(exc).split()) or type(exc).__name__
    return shorten(text, 160)


def ply_bytes(points: np.ndarray, *, colors: np.ndarray | None = None,
              faces: np.ndarray | None = None, source: str = "<points>") -> bytes:
    """Binary little-endian PLY of (n, 3) float points, optional colours and faces.

    Parameters
    ----------
    points : array_like
        (n, 3) coordinates, metres; stored as float32, so each must be finite
        and within float32's range.
    colors : array_like, optional
        (n, 3) uint8 colours (``red``, ``green``, ``blue``).
    faces : array_like, optional
        (m, 3) vertex indices of triangles.
    source : str
        The file the bytes are for, named in messages.

    Returns
    -------
    bytes
        The whole file (written by ``plyfile``; same points, same bytes).

    Raises
    ------
    InputError
        ``"<source>: point <i> has a NaN or infinite coordinate (...)"`` for
        the first point that is not finite as float32 (nothing is written).
    """
    from plyfile import PlyData, PlyElement

    given = np.asarray(points, dtype=float).reshape(-1, 3)
    with np.errstate(over="ignore"):
        xyz = given.astype(np.float32)
    bad = ~np.isfinite(xyz).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        why = "" if not np.isfinite(given[i]).all() else ", beyond float32's range"
        raise InputError(f"{source}: point {i} has a NaN or infinite coordinate "
                         f"({', '.join(repr(float(v)) for v in given[i])}{why}); "
                         f"a PLY holds finite points only")
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if colors is not None:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    vertex = np.empty(len(xyz), dtype=fields)
    vertex["x"], vertex["y"], vertex["z"] = xyz.T
    if colors is not None:
        vertex["red"], vertex["green"], vertex["blue"] = \
            np.asarray(colors, dtype=np.uint8).reshape(-1, 3).T
    elements = [PlyElement.describe(vertex, "vertex")]
    if faces is not None:
        face = np.empty(len(faces), dtype=[("vertex_indices", "<i4", (3,))])
        face["vertex_indices"] = np.asarray(faces, dtype=np.int32).reshape(-1, 3)
        elements.append(PlyElement.describe(face, "face", len_types={"vertex_indices": "u1"},
                                            val_types={"vertex_indices": "i4"}))
    buffer = io.BytesIO()
    PlyData(elements, text=False, byte_order="<").write(buffer)
    return buffer.getvalue()


def write_ply(path: str | Path, points: np.ndarray, **kwargs) -> Path:
    """Write a PLY atomically (see :func:`ply_bytes`).

    Parameters
    ----------
    path : str or Path
        The file; replaced whole, or left as it was when the points are refused.
    points : array_like
        (n, 3) finite coordinates, metres.
    **kwargs
        ``colors``, ``faces``: as :func:`ply_bytes`.

    Returns
    -------
    Path
        ``path``.
    """
    return write_bytes_atomic(path, ply_bytes(points, source=str(path), **kwargs))


def read_ply_points(path: str | Path) -> np.ndarray:
    """The vertices of a PLY (ASCII or binary, either byte order), through ``plyfile``.

    Parameters
    ----------
    path : str or Path
        The PLY file.

    Returns
    -------
    numpy.ndarray
        (n, 3) float64 ``x, y, z`` of every vertex in file order, metres as
        written; non-finite values kept (:func:`read_cloud` drops them); n may be 0.

    Raises
    ------
    InputError
        One line naming the file: missing or unreadable, not a PLY, a broken
        header, truncated data, no vertex element or no ``x, y, z``.
    """
    from plyfile import PlyData

    data = read_input_bytes(path)
    if not data.startswith(b"ply"):
        raise InputError(f"{path}: not a PLY file (no 'ply' … 'end_header' header)")
    try:
        ply = PlyData.read(io.BytesIO(data))
    except Exception as exc:  # plyfile's header, type and truncation errors alike
        raise InputError(f"{path}: not a readable PLY file ({_why(exc)})") from None
    if "vertex" not in ply:
        raise InputError(f"{path}: PLY has no vertex element")
    vertex = ply["vertex"].data
    if not {"x", "y", "z"} <= set(vertex.dtype.names or ()):
        raise InputError(f"{path}: PLY vertices have no x, y, z properties")
    return np.stack([vertex[c].astype(np.float64) for c in "xyz"], axis=1).reshape(-1, 3)


def read_pcd_points(path: str | Path) -> np.ndarray:
    """The points of a PCD (``DATA ascii``, ``binary`` or ``binary_compressed``), via ``pypcd4``.

    Parameters
    ----------
    path : str or Path
        The PCD file (any field layout; extra fields such as intensity are
        not read).

    Returns
    -------
    numpy.ndarray
        (n, 3) float64 ``x, y, z`` in file order, metres; non-finite values
        kept (an organized cloud's holes are NaN); n may be 0.

    Raises
    ------
    InputError
        One line naming the file: missing or unreadable, a broken header,
        truncated data (fewer points than the header's ``POINTS``), no
        ``x, y, z`` fields.
    """
    from pypcd4 import PointCloud as PcdCloud

    data = read_input_bytes(path)
    try:
        pcd = PcdCloud.from_fileobj(io.BytesIO(data))
        fields = tuple(pcd.fields)
        declared = int(pcd.metadata.points)
    except Exception as exc:  # pypcd4 raises pydantic, Index, Value and Runtime errors
        raise InputError(f"{path}: not a readable PCD file: broken header or data "
                         f"({_why(exc)})") from None
    if not {"x", "y", "z"} <= set(fields):
        raise InputError(f"{path}: PCD has no x, y, z fields (fields: {' '.join(fields)})")
    points = np.asarray(pcd.numpy(("x", "y", "z")), dtype=np.float64).reshape(-1, 3)
    if len(points) != declared:
        raise InputError(f"{path}: truncated PCD: {len(points)} of {declared} points present")
    return points


def read_npy_points(path: str | Path) -> np.ndarray:
    """The points of a ``.npy``: (..., 3) numbers or a structured array with x, y, z.

    Parameters
    ----------
    path : str or Path
        The file (read without pickles).

    Returns
    -------
    numpy.ndarray
        (n, 3) float64, metres; an organized (h, w, 3) array flattened row by
        row; non-finite values kept.

    Raises
    ------
    InputError
        Missing, unreadable or truncated, pickled objects, or neither shape.
    """
    data = read_input_bytes(path)
    try:
        arr = np.load(io.BytesIO(data), allow_pickle=False)
    except Exception as exc:
        raise InputError(f"{path}: not a readable .npy file ({_why(exc)})") from None
    if not isinstance(arr, np.ndarray):
        raise InputError(f"{path}: holds several arrays (.npz); expected one .npy array")
    if arr.dtype.names:
        if not {"x", "y", "z"} <= set(arr.dtype.names):
            raise InputError(f"{path}: structured array has no x, y, z fields")
        return np.stack([arr[c].astype(np.float64).reshape(-1) for c in "xyz"], axis=1)
    if arr.dtype.kind not in "iuf" or arr.ndim < 2 or arr.shape[-1] != 3:
        raise InputError(f"{path}: a {arr.dtype} array of shape {arr.shape}; expected "
                         "(n, 3) or (h, w, 3) numbers, or fields x, y, z")
    return arr.reshape(-1, 3).astype(np.float64)


_READERS = {".pcd": read_pcd_points, ".ply": read_ply_points, ".npy": read_npy_points}


def finite_points(points: np.ndarray, source: str) -> np.ndarray:
    """The rows of a cloud with finite x, y and z; none left is bad input.

    Parameters
    ----------
    points : (n, 3) float
        Metres; NaN / infinite rows are what a sensor writes for no return.
    source : str
        The file (or bag and topic) named in the message.

    Returns
    -------
    numpy.ndarray
        (m, 3) float64, 0 < m <= n, in the input's order.

    Raises
    ------
    InputError
        ``"<source>: no points"`` or ``"<source>: none of the N points is finite"``.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(points) == 0:
        raise InputError(f"{source}: no points")
    keep = np.isfinite(points).all(axis=1)
    if not keep.any():
        raise InputError(f"{source}: none of the {len(points)} points is finite (all NaN "
                         "or infinite)")
    return points[keep]


def read_cloud(path: str | Path) -> np.ndarray:
    """A user's point cloud: ``.pcd``, ``.ply`` or ``.npy``, non-finite points dropped.

    Parameters
    ----------
    path : str or Path
        The file; its suffix (:data:`CLOUD_SUFFIXES`, any case) picks the reader.

    Returns
    -------
    numpy.ndarray
        (n, 3) float64 finite points in the file's frame, metres, n >= 1.

    Raises
    ------
    InputError
        Another suffix, anything its reader refuses, no points or only
        non-finite ones; one line naming the file.
    """
    reader = _READERS.get(Path(path).suffix.lower())
    if reader is None:
        raise InputError(f"{path}: unknown point-cloud format '{Path(path).suffix}'; "
                         f"expected one of {', '.join(CLOUD_SUFFIXES)}")
    # a FIFO would block the reader, a device (/dev/zero) feed it without end
    fd = open_regular_file(path, what="a point-cloud file")
    size = os.fstat(fd).st_size
    os.close(fd)
    if size > MAX_CLOUD_BYTES:
        raise InputError(f"{path}: the file is larger than {MAX_CLOUD_BYTES:,} bytes; "
                         "expected a point-cloud file")
    return finite_points(reader(path), str(path))
