"""Integer keys for the cells of a grid aligned to the world origin.

Cell ``(i, j, k)`` of edge ``c`` covers ``[i·c, (i+1)·c) x [j·c, (j+1)·c) x
[k·c, (k+1)·c)``; one int64 key per cell (21 bits per axis) makes building a
sparse grid a ``np.unique`` and querying it a ``np.searchsorted``.
"""

from __future__ import annotations

import numpy as np

_BITS = 21
_BIAS = 1 << (_BITS - 1)           # cell indices in [-2^20, 2^20) per axis
_MASK = (1 << _BITS) - 1


def cell_index(points: np.ndarray, cell_m: float) -> np.ndarray:
    """Integer cell coordinates of points, grid aligned to the world origin.

    Parameters
    ----------
    points : (n, 3) float
        World frame, metres.
    cell_m : float
        Cell edge, metres.

    Returns
    -------
    index : (n, 3) int64
        ``floor(points / cell_m)``.
    """
    idx = np.floor(np.asarray(points, float).reshape(-1, 3) / cell_m)
    if idx.size and np.abs(idx).max() >= _BIAS:
        raise ValueError(f"points lie more than {_BIAS} cells ({_BIAS * cell_m:.0f} m) from "
                         "the world origin; the grid cannot index them")
    return idx.astype(np.int64)


def pack_keys(index: np.ndarray) -> np.ndarray:
    """One int64 key per cell index.

    Parameters
    ----------
    index : (n, 3) int
        Cell coordinates (:func:`cell_index`), each in [−2²⁰, 2²⁰).

    Returns
    -------
    keys : (n,) int64
        21 bits per axis, x most significant: order-preserving per axis, so
        neighbours are found by packing ``index + offset``.
    """
    b = np.asarray(index, np.int64).reshape(-1, 3) + _BIAS
    return (b[:, 0] << (2 * _BITS)) | (b[:, 1] << _BITS) | b[:, 2]


def unpack_keys(keys: np.ndarray) -> np.ndarray:
    """Inverse of :func:`pack_keys`.

    Parameters
    ----------
    keys : (n,) int64

    Returns
    -------
    index : (n, 3) int64
        Cell coordinates.
    """
    k = np.asarray(keys, np.int64).reshape(-1)
    return np.stack([(k >> (2 * _BITS)) & _MASK, (k >> _BITS) & _MASK, k & _MASK],
                    axis=1) - _BIAS


def cell_keys(points: np.ndarray, cell_m: float) -> np.ndarray:
    """The key of the cell holding each point.

    Parameters
    ----------
    points, cell_m
        As :func:`cell_index`.

    Returns
    -------
    keys : (n,) int64
        :func:`pack_keys` of :func:`cell_index`.
    """
    return pack_keys(cell_index(points, cell_m))


def cell_centers(keys: np.ndarray, cell_m: float) -> np.ndarray:
    """The centres of cells.

    Parameters
    ----------
    keys : (n,) int64
        Cell keys (:func:`cell_keys`).
    cell_m : float
        Cell edge, metres.

    Returns
    -------
    centers : (n, 3) float
        ``(index + 0.5) · cell_m``, metres.
    """
    return (unpack_keys(keys) + 0.5) * cell_m


def lookup(sorted_keys: np.ndarray, query: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Find query keys among sorted unique keys.

    Parameters
    ----------
    sorted_keys : (k,) int64
        Ascending, unique (may be empty).
    query : (n,) int64

    Returns
    -------
    position : (n,) int
        Index into ``sorted_keys`` (meaningless where not found).
    found : (n,) bool
    """
    pos = np.searchsorted(sorted_keys, query)
    pos = np.minimum(pos, max(len(sorted_keys) - 1, 0))
    found = (sorted_keys[pos] == query) if len(sorted_keys) else np.zeros(len(query), bool)
    return pos, found
