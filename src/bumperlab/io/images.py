"""PNG images: 8-bit camera frames, 16-bit depth in millimetres."""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path

import cv2
import numpy as np

from bumperlab.errors import InputError
from bumperlab.io import read_input_bytes
from bumperlab.io.atomic import write_bytes_atomic


def encode_png(image: np.ndarray) -> bytes:
    """PNG bytes of a (h, w) uint8 or uint16 image (deterministic).

    Parameters
    ----------
    image : (h, w) uint8 or uint16
        Grey levels; a 16-bit image is stored with 16 bits a pixel.

    Returns
    -------
    bytes
        The whole PNG file (zlib level 6): the same image gives the same bytes.

    Raises
    ------
    ValueError
        Another dtype or number of dimensions (a colour image included).
    """
    if image.dtype not in (np.uint8, np.uint16) or image.ndim != 2:
        raise ValueError(f"expected a 2D uint8/uint16 image, got {image.dtype} {image.shape}")
    ok, buf = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, 6])
    if not ok:  # pragma: no cover - OpenCV failure
        raise RuntimeError("PNG encoding failed")
    return buf.tobytes()


def write_png(path: str | Path, image: np.ndarray) -> Path:
    """Write a (h, w) uint8/uint16 image as PNG, atomically.

    Parameters
    ----------
    path : str or Path
        The file (see :func:`~bumperlab.io.atomic.write_bytes_atomic`).
    image : (h, w) uint8 or uint16
        As :func:`encode_png`.

    Returns
    -------
    Path
        ``path``.
    """
    return write_bytes_atomic(path, encode_png(image))


def depth_to_mm16(depth_m: np.ndarray) -> np.ndarray:
    """Depth in metres (nan = no return) → uint16 millimetres (0 = no return).

    Depths beyond 65.535 m are stored as 0 (no return) rather than clipped, so
    a file never claims a range the sensor did not measure.

    Parameters
    ----------
    depth_m : array_like of float
        Depth, metres; nan (or any non-finite value) = no return.

    Returns
    -------
    numpy.ndarray
        uint16 of ``depth_m``'s shape: ``round(depth_m · 1000)`` millimetres;
        0 where that is not in 1..65535 (no return, 0.5 mm or less, negative,
        or over 65.535 m).
    """
    d = np.asarray(depth_m, dtype=np.float64)
    mm = np.rint(d * 1000.0)
    ok = np.isfinite(mm) & (mm > 0) & (mm <= 65535)
    return np.where(ok, mm, 0).astype(np.uint16)


def unit_to_u8(image: np.ndarray) -> np.ndarray:
    """A float image in [0, 1] (nan = 0) → uint8, clipped.

    Parameters
    ----------
    image : array_like of float
        Intensity, 0–1 (1 = full scale); nan counts as 0.

    Returns
    -------
    numpy.ndarray
        uint8 of ``image``'s shape: ``round(255 · image)`` clipped to 0–255
        (+inf gives 255, −inf 0).
    """
    # clipped before scaling: 255·inf would overflow (a warning, not an error)
    x = np.clip(np.nan_to_num(np.asarray(image, dtype=np.float64), nan=0.0), -1.0, 2.0)
    return np.clip(np.rint(x * 255.0), 0, 255).astype(np.uint8)


def disparity_to_u16(disparity: np.ndarray) -> np.ndarray:
    """Disparity in pixels (nan = invalid) → uint16 in 1/256 px (0 = invalid),
    the KITTI convention, so sub-pixel values survive.

    Parameters
    ----------
    disparity : array_like of float
        Disparity, pixels; nan = invalid.

    Returns
    -------
    numpy.ndarray
        uint16 of ``disparity``'s shape: ``round(256 · disparity)``; 0 where
        that is not in 1..65535 (invalid, 1/512 px or less, negative, or
        255.998 px and more).
    """
    d = np.asarray(disparity, dtype=np.float64)
    v = np.rint(d * 256.0)
    ok = np.isfinite(v) & (v > 0) & (v <= 65535)
    return np.where(ok, v, 0).astype(np.uint16)


@contextmanager
def _stderr_silenced():
    """Point the process's stderr (file descriptor 2) at the null device for
    the block.

    A corrupt PNG makes libpng print its own error on stderr, which OpenCV's
    log level does not reach; the caller raises one InputError line instead.
    """
    try:
        saved = os.dup(2)
    except OSError:  # no stderr: nothing to silence
        yield
        return
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 2)
        os.close(null)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def read_grey(path: str | Path, *, shape: tuple[int, int] | None = None) -> np.ndarray:
    """Read an 8-bit image as grey (a colour one is converted).

    Parameters
    ----------
    path : str or Path
        The image file (PNG or any format OpenCV decodes).
    shape : (int, int), optional
        The (h, w) the image must have.

    Returns
    -------
    numpy.ndarray
        (h, w) uint8.

    Raises
    ------
    InputError
        One line naming the file: missing or unreadable, not an image, not
        8 bits a channel (a 16-bit depth PNG is no camera frame), or a size
        other than ``shape``.
    """
    data = read_input_bytes(path)
    if not data:
        raise InputError(f"{path}: empty file, not an image")
    # Decoded from the bytes read above, so a missing file is reported once
    # (not also by OpenCV's own warning); OpenCV and libpng stay silent.
    with _stderr_silenced():
        img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise InputError(f"{path}: not a readable image")
    if img.dtype != np.uint8:
        raise InputError(f"{path}: a {img.dtype.itemsize * 8}-bit image ({img.dtype}), "
                         f"expected an 8-bit image")
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    if shape is not None and img.shape[:2] != tuple(shape):
        raise InputError(f"{path}: image is {img.shape[1]}x{img.shape[0]}, expected "
                         f"{shape[1]}x{shape[0]}")
    return img
