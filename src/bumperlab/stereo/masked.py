"""The window matcher on a mask of pixels, in image coordinates.

Shared by sparse edge stereo (the mask = the dilated edges) and dense SAD
(the mask = every pixel): features in the working frame of the pair's axis,
the running-sum kernel of :mod:`~bumperlab.stereo.window`, and the result back
on the Left image grid as a :class:`~bumperlab.stereo.types.DisparityMap`.
"""

from __future__ import annotations

import numpy as np

from bumperlab.stereo.constraints import check_range
from bumperlab.stereo.census import CENSUS_PATTERNS
from bumperlab.stereo.costs import KERNEL_COSTS, kernel_features
from bumperlab.stereo.window import initial_reasons, match_rows
from bumperlab.stereo.pairs import check_axis, check_pair, to_working
from bumperlab.stereo.preprocess import PREFILTERS
from bumperlab.stereo.preprocess import prefilter as apply_prefilter
from bumperlab.stereo.types import DisparityMap


def check_match_options(name: str, *, block_size: int, cost: str, census_window: int,
                        census_pattern: str,
                        uniqueness_ratio: float, lr_tolerance: int, prefilter: str = "none",
                        **_) -> None:
    """Raise ValueError for options no window kernel accepts.

    Parameters
    ----------
    name : str
        The method's name, for the message.
    block_size : int
        Must be odd and >= 1 (pixels).
    cost : str
        Must be a key of :data:`~bumperlab.stereo.costs.KERNEL_COSTS`.
    census_window : int
        Must be 3 or 5.
    census_pattern : str
        Must be one of :data:`~bumperlab.stereo.census.CENSUS_PATTERNS`.
    uniqueness_ratio : float
        Must be >= 0 (a fraction).
    lr_tolerance : int
        Must be integral (pixels; < 0 = off).
    prefilter : str
        Must be one of :data:`~bumperlab.stereo.preprocess.PREFILTERS`.
    **_
        Other options, ignored.

    Raises
    ------
    ValueError
        The first option out of range.
    """
    if not isinstance(block_size, (int, np.integer)) or block_size < 1 or block_size % 2 == 0:
        raise ValueError(f"{name}: block_size must be odd and >= 1, got {block_size}")
    if cost not in KERNEL_COSTS:
        raise ValueError(f"{name}: cost must be one of {', '.join(KERNEL_COSTS)}, got {cost!r}")
    if census_window not in (3, 5):
        raise ValueError(f"{name}: census_window must be 3 or 5, got {census_window}")
    if census_pattern not in CENSUS_PATTERNS:
        raise ValueError(f"{name}: census_pattern must be one of {', '.join(CENSUS_PATTERNS)}, "
                         f"got {census_pattern!r}")
    if uniqueness_ratio < 0:
        raise ValueError(f"{name}: uniqueness_ratio must be >= 0, got {uniqueness_ratio}")
    if int(lr_tolerance) != lr_tolerance:
        raise ValueError(f"{name}: lr_tolerance must be an integer, got {lr_tolerance}")
    if prefilter not in PREFILTERS:
        raise ValueError(f"{name}: prefilter must be one of {', '.join(PREFILTERS)}, got "
                         f"{prefilter!r}")


def features_for(image: np.ndarray, *, axis: str, cost: str, census_window: int,
                 census_pattern: str, prefilter: str) -> np.ndarray:
    """An image's kernel features in the working frame of ``axis``.

    Census codes and grey values are computed on the image grid and rotated
    (a rotation permutes a census code's bits the same way in both images, so
    Hamming distances are unchanged); a prefilter runs along the search axis,
    in the working frame.

    Parameters
    ----------
    image : (h, w) uint8
        Image grid.
    axis : {"horizontal", "vertical"}
        The pair's search axis.
    cost, census_window, census_pattern
        As in :func:`~bumperlab.stereo.costs.kernel_features`.
    prefilter : {"none", "xsobel", "normalized"}
        :func:`~bumperlab.stereo.preprocess.prefilter`, applied first.

    Returns
    -------
    features : (h, w) or (2, h, w) array
        :func:`~bumperlab.stereo.costs.kernel_features` in the working frame:
        (h, w) for the horizontal axis, (w, h) for the vertical one (``image.T[:, ::-1]``).
    """
    if prefilter == "none":
        return to_working(kernel_features(image, cost, census_window=census_window,
                                          census_pattern=census_pattern), axis)
    work = apply_prefilter(to_working(image, axis), prefilter)
    return kernel_features(work, cost, census_window=census_window, census_pattern=census_pattern)


def match_masked(ref: np.ndarray, tgt: np.ndarray, mask: np.ndarray, *, axis: str,
                 min_disparity: int, num_disparities: int, block_size: int, cost: str,
                 census_window: int, census_pattern: str, prefilter: str,
                 uniqueness_ratio: float,
                 lr_tolerance: int, subpixel: bool, focal_px: float | None = None,
                 baseline_m: float | None = None, ref_features=None,
                 tgt_features=None, edge_mask: np.ndarray | None = None,
                 candidates: bool = False) -> DisparityMap:
    """The window kernel on the ``mask`` pixels of a pair, in image coordinates.

    Shared by sparse-edge (mask = dilated edges) and dense SAD (mask = all).

    Parameters
    ----------
    ref, tgt : (h, w) uint8
        Reference (Left) and target (Right, or Up for ``axis="vertical"``).
    mask : (h, w) bool
        Reference pixels to match.
    ref_features, tgt_features : array, optional
        :func:`features_for` results to reuse (e.g. Left's census for both pairs).
    edge_mask : (h, w) bool, optional
        Superset of ``mask`` whose other pixels are marked ``ORIENTATION``
        (:func:`bumperlab.stereo.window.match_rows`).
    candidates : bool
        Keep the two candidate disparities of the pixels rejected by
        uniqueness (``DisparityMap.candidates``).
    Other parameters as in :func:`bumperlab.stereo.sparse_edge.match_edges`.

    Returns
    -------
    DisparityMap
        ``NO_EDGE`` off the mask, ``BORDER`` where the window does not fit.
    """
    check_axis(axis)
    check_pair(ref, tgt, "stereo")
    check_range(min_disparity, num_disparities)
    if mask.shape != ref.shape:
        raise ValueError(f"stereo: mask of size {mask.shape[::-1]} for images of "
                         f"{ref.shape[::-1]}")
    opts = dict(cost=cost, census_window=census_window, census_pattern=census_pattern,
                prefilter=prefilter)
    rf = features_for(ref, axis=axis, **opts) if ref_features is None else ref_features
    tf = features_for(tgt, axis=axis, **opts) if tgt_features is None else tgt_features
    mask = np.ascontiguousarray(mask, dtype=bool)
    edges = mask if edge_mask is None else np.ascontiguousarray(edge_mask, dtype=bool)
    # the map is made on the image grid: the reasons known before matching
    # there, then the kernel writes its pixels through a working-frame view
    # (no rotation of the results back)
    disp = np.empty(mask.shape, np.float32)
    bits = np.empty(mask.shape, np.uint8)
    # defined only where the kernel rejects by uniqueness: no fill needed
    alt = np.empty(mask.shape + (2,), np.float32) if candidates else None
    initial_reasons(mask, edges, block_size // 2, disp, bits)
    match_rows(rf, tf, to_working(mask, axis), min_disparity=min_disparity,
               num_disparities=num_disparities, block_size=block_size, cost=cost,
               census_window=census_window, census_pattern=census_pattern,
               uniqueness_ratio=uniqueness_ratio, lr_tolerance=lr_tolerance, subpixel=subpixel,
               out_disp=working_view(disp, axis), out_bits=working_view(bits, axis),
               initialise=False,
               out_candidates=None if alt is None else working_view(alt, axis))
    return DisparityMap(disp, bits, axis, int(min_disparity), int(num_disparities), focal_px,
                        baseline_m, candidates=alt)


def working_view(array: np.ndarray, axis: str) -> np.ndarray:
    """A view of an image-grid array in the working frame of ``axis`` (no copy).

    The same elements as :func:`~bumperlab.stereo.pairs.to_working`, for
    writing results in place.

    Parameters
    ----------
    array : (h, w, ...) array
        Image grid; any trailing axes are kept.
    axis : {"horizontal", "vertical"}

    Returns
    -------
    view : (h, w, ...) or (w, h, ...) array
        ``array`` itself (horizontal), or its first two axes swapped and the
        columns reversed (``array.T[:, ::-1]`` of a 2D array; vertical).
    """
    return array if axis == "horizontal" else array.swapaxes(0, 1)[:, ::-1]
