"""Dense SAD stereo (Paper II; the map that found the glossy lying cylinder, Paper III).

SAD over a square window at every pixel, for the Left–Right and the Up–Left
pairs, with the epipolar range, uniqueness and mutual (left–right)
constraints: the window kernel of :mod:`~bumperlab.stereo.window` with every
pixel in the mask, so the window costs come from running sums (O(1) per pixel
and disparity whatever the window).

Defaults and why
----------------
``block_size=11``
    Paper II's 11x11: large enough for the textureless surfaces of a hall
    (floor, walls, the lying cylinder), where a dense map is wanted.
``cost="sad"``, ``prefilter="xsobel"``
    The thesis' SAD, on StereoBM's prefilter (the Sobel along the search
    axis, clamped to ±31): it removes the brightness offset between cameras,
    which raw SAD takes for texture; on Motorcycle it lowered bad2 from 0.089
    to 0.053 and raised the density from 0.69 to 0.82 (StereoBM, block 11:
    0.069 at 0.79). ``cost="census"`` is available (bad2 0.030 at 0.77).
``uniqueness_ratio=0.15``
    OpenCV's default for StereoBM (15 %), as a fraction.
``lr_tolerance=1``
    OpenCV's ``disp12MaxDiff``.
"""

from __future__ import annotations

import numpy as np

from bumperlab.stereo.masked import check_match_options, features_for, match_masked
from bumperlab.stereo.pairs import check_pair
from bumperlab.stereo.registry import Method
from bumperlab.stereo.types import DisparityMap, PairSet

#: Defaults of :func:`dense_sad`.
DEFAULTS = dict(block_size=11, cost="sad", census_window=5, census_pattern="full",
                prefilter="xsobel",
                uniqueness_ratio=0.15, lr_tolerance=1, subpixel=True)


def _options(options: dict, name: str = "dense") -> dict:
    unknown = set(options) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"{name}: unknown option(s) {', '.join(sorted(unknown))}; "
                         f"known: {', '.join(DEFAULTS)}")
    full = {**DEFAULTS, **options}
    check_match_options(name, **full)
    return full


def dense_sad(ref: np.ndarray, tgt: np.ndarray, *, axis: str = "horizontal", min_disparity: int,
              num_disparities: int, focal_px: float | None = None,
              baseline_m: float | None = None, ref_features=None, **options) -> DisparityMap:
    """Dense window stereo on one rectified pair.

    Parameters
    ----------
    ref, tgt : (h, w) uint8
        Reference (Left) and target (Right; Up for ``axis="vertical"``).
    axis : {"horizontal", "vertical"}
        Horizontal: the target's match of (y, x) is at (y, x − d); vertical
        (Up above Left): at (y + d, x).
    min_disparity, num_disparities : int
    focal_px, baseline_m : float, optional
        Stored in the map for depth.
    ref_features : array, optional
        :func:`~bumperlab.stereo.masked.features_for` of ``ref`` to reuse.
    **options
        ``block_size``, ``cost`` ("sad" | "census"), ``census_window``,
        ``census_pattern``,
        ``prefilter`` ("none" | "xsobel" | "normalized"), ``uniqueness_ratio``
        (a fraction), ``lr_tolerance`` (px, < 0 = off), ``subpixel``; see
        :data:`DEFAULTS`.

    Returns
    -------
    DisparityMap
        ``BORDER`` where the window does not fit.

    Examples
    --------
    >>> from bumperlab.stereo.synthetic import planted_pair
    >>> left, right, truth = planted_pair((60, 80), disparity=9, seed=2)
    >>> dm = dense_sad(left, right, min_disparity=0, num_disparities=16)
    >>> bool(abs(np.nanmedian(dm.disparity) - 9) < 0.25)
    True
    """
    check_pair(ref, tgt, "dense")
    o = _options(options)
    return match_masked(ref, tgt, np.ones(ref.shape, bool), axis=axis,
                        min_disparity=min_disparity, num_disparities=num_disparities,
                        focal_px=focal_px, baseline_m=baseline_m, ref_features=ref_features, **o)


def dense_views(left: np.ndarray, pairs: PairSet, **options):
    """Dense SAD on both pairs of a trinocular set, Left's features computed per axis.

    Parameters
    ----------
    left : (h, w) uint8
        The reference image.
    pairs : PairSet
        The Right and/or Up targets with their ranges and calibration.
    **options
        Any of :data:`DEFAULTS` (as in :func:`dense_sad`).

    Returns
    -------
    d_lr, d_ul : DisparityMap or None
    gradients : None
        (fusion computes Left's gradients itself)
    """
    o = _options(options)
    feat = dict(cost=o["cost"], census_window=o["census_window"],
                census_pattern=o["census_pattern"], prefilter=o["prefilter"])
    maps = {p.name: dense_sad(left, p.target, **p.match_kwargs(),
                              ref_features=features_for(left, axis=p.axis, **feat), **o)
            for p in pairs.each()}
    return maps.get("right"), maps.get("up"), None


#: The method registered as ``dense`` (:data:`bumperlab.registry.STEREO_METHODS`).
METHOD = Method(dense_views, DEFAULTS)
