"""Row and column mode filters on a disparity map (Paper II, after its ref. [16]).

A **column filter** keeps, in every image column, the most frequent
disparity and drops the rest: a thin vertical object at one distance fills
its columns with one disparity, and the floor (whose disparity changes down a
column) is removed. A **row filter** does the same per row and keeps long
horizontal objects (forks, bars, a table top), but also the floor (constant
disparity along a row). Both fail on short objects and on things spanning
several rows and columns at varying distance (the hanging cable), as the
thesis found.

``dense-rowcol`` (this module's :func:`rowcol_filter`) keeps a pixel that
*either* filter keeps: the union of the row-filtered and the column-filtered
map, so the vertical and the horizontal thin structures both survive, for
each pair before fusion.

Disparities are binned to whole pixels (rounded); "the most frequent" is the
fullest bin (the smaller disparity on a tie, i.e. the farther surface), and
a pixel is kept when it lies within ``tolerance`` px of that bin's centre
(default 1: sub-pixel noise around an integer must not split one surface
over two bins).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from bumperlab.stereo.constants import FILTERED
from bumperlab.stereo.dense import DEFAULTS as DENSE_DEFAULTS
from bumperlab.stereo.dense import dense_views
from bumperlab.stereo.registry import Method
from bumperlab.stereo.types import DisparityMap


@njit(cache=True)
def _mode_keep(disp, nbins, tolerance, keep):
    # per row of `disp`: histogram of rounded disparities, keep near the mode
    h, w = disp.shape
    hist = np.zeros(nbins, np.int32)
    for y in range(h):
        hist[:] = 0
        for x in range(w):
            v = disp[y, x]
            if v == v:
                hist[min(nbins - 1, max(0, int(v + 0.5)))] += 1
        best = 0
        for b in range(nbins):
            if hist[b] > hist[best]:
                best = b
        if hist[best] == 0:
            continue
        for x in range(w):
            v = disp[y, x]
            if v == v and abs(v - best) <= tolerance:
                keep[y, x] = True


def mode_mask(disparity: np.ndarray, *, along: str, tolerance: float = 1.0) -> np.ndarray:
    """Pixels within ``tolerance`` of the most frequent disparity of their row or column.

    Parameters
    ----------
    disparity : (h, w) float32
        ``nan`` = invalid.
    along : {"row", "column"}
    tolerance : float
        Pixels, >= 0.

    Returns
    -------
    keep : (h, w) bool
    """
    if along not in ("row", "column"):
        raise ValueError(f"mode filter: along must be 'row' or 'column', got {along!r}")
    if tolerance < 0:
        raise ValueError(f"mode filter: tolerance must be >= 0, got {tolerance}")
    d = np.asarray(disparity, dtype=np.float32)
    if d.ndim != 2:
        raise ValueError(f"mode filter: disparity must be 2D, got shape {d.shape}")
    finite = d[np.isfinite(d)]
    nbins = int(np.ceil(finite.max())) + 2 if finite.size else 1
    work = np.ascontiguousarray(d if along == "row" else d.T)
    keep = np.zeros(work.shape, bool)
    _mode_keep(work, nbins, float(tolerance), keep)
    return keep if along == "row" else np.ascontiguousarray(keep.T)


def _apply(dm: DisparityMap, keep: np.ndarray) -> DisparityMap:
    drop = dm.valid & ~keep
    disp = np.where(drop, np.float32(np.nan), dm.disparity).astype(np.float32)
    bits = (dm.invalid | np.where(drop, FILTERED, 0)).astype(np.uint8)
    return DisparityMap(disp, bits, dm.axis, dm.min_disparity, dm.num_disparities,
                        dm.focal_px, dm.baseline_m)


def row_filter(dm: DisparityMap, *, tolerance: float = 1.0) -> DisparityMap:
    """Keep the most frequent disparity of every row (``FILTERED`` on the rest).

    Parameters
    ----------
    dm : DisparityMap
        One pair's map.
    tolerance : float
        Pixels kept either side of the mode bin's integer disparity
        (:func:`mode_mask`).

    Returns
    -------
    DisparityMap
        A new map: the dropped pixels nan with ``FILTERED`` added; range and
        calibration kept (no ``candidates``).
    """
    return _apply(dm, mode_mask(dm.disparity, along="row", tolerance=tolerance))


def column_filter(dm: DisparityMap, *, tolerance: float = 1.0) -> DisparityMap:
    """Keep the most frequent disparity of every column (``FILTERED`` on the rest).

    Parameters and result as :func:`row_filter`, along columns.
    """
    return _apply(dm, mode_mask(dm.disparity, along="column", tolerance=tolerance))


def rowcol_filter(dm: DisparityMap, *, tolerance: float = 1.0) -> DisparityMap:
    """Keep what the row filter *or* the column filter keeps (``dense-rowcol``).

    Parameters and result as :func:`row_filter`.
    """
    keep = (mode_mask(dm.disparity, along="row", tolerance=tolerance)
            | mode_mask(dm.disparity, along="column", tolerance=tolerance))
    return _apply(dm, keep)


def rowcol_views(left: np.ndarray, pairs, *, tolerance: float = 1.0, **kwargs):
    """Dense SAD on both pairs, each map row/column-filtered.

    Parameters
    ----------
    left : (h, w) uint8
    pairs : PairSet
    tolerance : float
        :func:`rowcol_filter`'s, pixels.
    **kwargs
        :func:`~bumperlab.stereo.dense.dense_views`' options.

    Returns
    -------
    d_lr, d_ul : DisparityMap or None
        :func:`rowcol_filter` of each pair's dense map.
    gradients : None
    """
    d_lr, d_ul, grads = dense_views(left, pairs, **kwargs)
    return (None if d_lr is None else rowcol_filter(d_lr, tolerance=tolerance),
            None if d_ul is None else rowcol_filter(d_ul, tolerance=tolerance), grads)


#: The method registered as ``dense-rowcol`` (:data:`bumperlab.registry.STEREO_METHODS`).
METHOD = Method(rowcol_views, {**DENSE_DEFAULTS, "tolerance": 1.0})
