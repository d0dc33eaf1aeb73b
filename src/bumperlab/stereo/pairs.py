"""The working frame of every matcher: search along rows, match at x − d.

A Left–Right pair is already in it. For the Up–Left pair (Up above Left,
optical y down) a point at row y of Left appears at row ``y + d`` of Up: in
Up's optical frame the point's y is larger by the baseline, y_up = y + B, so
v_up = v + f·B/Z. Transposing and flipping the column order,
``W = image.T[:, ::-1]``, maps Left row y to working column ``h − 1 − y`` and
Up row ``y + d`` to ``h − 1 − y − d``: the same "x − d" as the horizontal
pair, so one kernel serves both (tested with a planted shift).
"""

from __future__ import annotations

import cv2
import numpy as np

from bumperlab.stereo.constants import AXES


def check_axis(axis: str) -> None:
    """Raise ValueError unless ``axis`` is "horizontal" or "vertical".

    Parameters
    ----------
    axis : str
        A pair's search axis (:data:`~bumperlab.stereo.constants.AXES`).
    """
    if axis not in AXES:
        raise ValueError(f"axis must be one of {', '.join(AXES)}, got {axis!r}")


def _rotate(array: np.ndarray, code: int) -> np.ndarray:
    a = np.ascontiguousarray(array)
    if a.ndim == 3:  # (planes, h, w): each plane, written in place into one array
        out = np.empty((a.shape[0], a.shape[2], a.shape[1]), a.dtype)
        for plane, dst in zip(a, out):
            cv2.rotate(plane, code, dst=dst)
        return out
    if a.dtype == np.bool_:
        return cv2.rotate(a.view(np.uint8), code).view(np.bool_)
    if a.dtype == np.uint32:
        return cv2.rotate(a.view(np.int32), code).view(np.uint32)
    return cv2.rotate(a, code)


def to_working(image: np.ndarray, axis: str) -> np.ndarray:
    """An image-grid array in the working frame of ``axis`` (C-contiguous).

    Parameters
    ----------
    image : (h, w) or (planes, h, w) array
        Any dtype ``cv2.rotate`` takes, and bool and uint32.
    axis : {"horizontal", "vertical"}

    Returns
    -------
    (h, w) or (w, h) array, or (planes, w, h)
        Horizontal: the array itself (made contiguous). Vertical:
        ``W = image.T[:, ::-1]`` of each plane, a 90° clockwise rotation, so
        Left row y becomes working column ``h − 1 − y``.
    """
    if axis == "horizontal":
        return np.ascontiguousarray(image)
    return _rotate(image, cv2.ROTATE_90_CLOCKWISE)


def from_working(array: np.ndarray, axis: str) -> np.ndarray:
    """Back from the working frame to the image grid (inverse of :func:`to_working`).

    Parameters
    ----------
    array : (h, w) or (w, h) array, or a stack of planes
        In the working frame of ``axis``.
    axis : {"horizontal", "vertical"}

    Returns
    -------
    array
        On the image grid: ``array`` itself (horizontal), or rotated 90°
        counter-clockwise (vertical).
    """
    if axis == "horizontal":
        return array
    return _rotate(array, cv2.ROTATE_90_COUNTERCLOCKWISE)


def points_to_working(rows: np.ndarray, cols: np.ndarray, shape: tuple[int, int],
                      axis: str) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates (row, col) of the image grid in the working frame.

    Parameters
    ----------
    rows, cols : (n,) int
        Image-grid pixels.
    shape : (h, w)
        The image's shape.
    axis : {"horizontal", "vertical"}

    Returns
    -------
    rows, cols : (n,) int
        The same pixels in :func:`to_working`'s frame: unchanged
        (horizontal), or ``(col, h − 1 − row)`` (vertical).
    """
    if axis == "horizontal":
        return rows, cols
    return cols, shape[0] - 1 - rows


def check_pair(ref: np.ndarray, tgt: np.ndarray, name: str) -> None:
    """Raise TypeError unless ``ref`` and ``tgt`` are 2D uint8, ValueError unless of one size.

    Parameters
    ----------
    ref, tgt : numpy.ndarray
        The images of a pair.
    name : str
        The caller's name, for the message.
    """
    for label, img in (("reference", ref), ("target", tgt)):
        if not isinstance(img, np.ndarray) or img.ndim != 2 or img.dtype != np.uint8:
            what = (f"{img.dtype} {img.shape}" if isinstance(img, np.ndarray)
                    else type(img).__name__)
            raise TypeError(f"{name}: the {label} image must be a 2D uint8 array, got {what}")
    if ref.shape != tgt.shape:
        raise ValueError(f"{name}: images of different sizes, {ref.shape[1]}x{ref.shape[0]} "
                         f"and {tgt.shape[1]}x{tgt.shape[0]}")

