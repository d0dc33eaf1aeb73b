"""Window matching costs of SPEC §4, and the per-pixel distances the window kernel sums.

Over a (2r+1) x (2r+1) window W around a reference pixel and its candidate:

* SAD  = Σ_W |Il − Ir|
* SSD  = Σ_W (Il − Ir)²
* VNC  = mean_W[(Il − μl)(Ir − μr)] / (σl·σr), in [−1, 1], 1 = identical up
  to gain and offset (variance-normalised correlation, Paper I); as a cost the
  matchers minimise 1 − VNC.
* census: Σ_W of the Hamming distances of census codes
  (:mod:`~bumperlab.stereo.census`); AD-Census adds the grey-level steps.

:func:`window_cost` is the direct form of each (for reading and tests). The
window kernel (:mod:`~bumperlab.stereo.window`) takes the kernel costs of
:data:`KERNEL_COSTS` on :func:`kernel_features`, in the narrowest integer
type that holds a window's cost (:func:`cost_dtype`, :func:`column_dtype`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from bumperlab.stereo.bits import popcount
from bumperlab.stereo.census import (AD_LEVELS, ad_census_planes, census_offsets,
                                     census_transform)
from bumperlab.stereo.constants import INF_COST

#: Costs the window kernel accepts, with their metric codes (:func:`feature_distance`).
KERNEL_COSTS = {"sad": 0, "census": 1, "ad-census": 2}
#: Every cost by name.
COSTS = ("sad", "ssd", "vnc", "census", "ad-census")
#: "No candidate" in uint8 and int16 cost rows.
INF_COST8 = 255
INF_COST16 = 32767


@njit(cache=True, inline="always")
def pixel_distance(a, b, metric):
    """|a − b| (metric 0, SAD on grey values) or Hamming(a, b) (metric 1, census codes).

    Parameters
    ----------
    a, b : unsigned int (uint8, uint16 or uint32)
        Grey values (0–255) or census codes of one type.
    metric : int
        0 = absolute difference, 1 = Hamming distance (population count of
        ``a ^ b``).

    Returns
    -------
    int
        Grey levels (metric 0) or differing bits (metric 1), in ``a``'s type.
    """
    if metric == 0:
        return max(a, b) - min(a, b)
    return popcount(a ^ b)


@njit(cache=True, inline="always")
def feature_distance(ref, tgt, yr, xr, yt, xt, metric):
    """The distance of the kernel features of pixel (yr, xr) of ``ref`` and (yt, xt) of ``tgt``.

    Parameters
    ----------
    ref, tgt : (planes, h, w) uint8 or uint32
        :func:`kernel_features` with a leading plane axis (1 plane for SAD and
        census, 2 for AD-Census).
    yr, xr, yt, xt : int
        Pixel (row, column) in ``ref`` and in ``tgt``.
    metric : int
        0: |Δ grey| (SAD); 1: Hamming of census codes; 2: AD-Census planes,
        the census plane's Hamming distance plus the grey-level plane's |Δ|
        (the Hamming distance of :func:`ad_census_transform`'s words).

    Returns
    -------
    int
        Grey levels (0), bits (1) or bits + grey steps of :data:`AD_STEP` (2).
    """
    if metric == 2:
        return (pixel_distance(ref[0, yr, xr], tgt[0, yt, xt], 1)
                + pixel_distance(ref[1, yr, xr], tgt[1, yt, xt], 0))
    return pixel_distance(ref[0, yr, xr], tgt[0, yt, xt], metric)


def kernel_features(image: np.ndarray, cost: str, *, census_window: int = 5,
                    census_pattern: str = "full") -> np.ndarray:
    """What the window kernel compares per pixel.

    Parameters
    ----------
    image : (h, w) uint8
        Grey image.
    cost : {"sad", "census", "ad-census"}
        A key of :data:`KERNEL_COSTS`.
    census_window : {3, 5}
        Census neighbourhood side, pixels.
    census_pattern : {"full", "sparse"}
        Every neighbour, or the 8 border anchors (:func:`census_offsets`).

    Returns
    -------
    features : (h, w) uint8 or uint32, or (2, h, w) uint8
        ``image`` itself for ``sad``; census codes (:func:`census_transform`)
        for ``census``; the byte planes of :func:`ad_census_planes` for
        ``ad-census``.

    Raises
    ------
    ValueError
        Unknown cost.
    """
    if cost not in KERNEL_COSTS:
        raise ValueError(f"cost must be one of {', '.join(KERNEL_COSTS)}, got {cost!r}")
    if cost == "census":
        return census_transform(image, window=census_window, sparse=census_pattern == "sparse")
    if cost == "ad-census":
        return ad_census_planes(image, window=census_window, sparse=census_pattern == "sparse")
    return image


def per_pixel_max(cost: str, census_window: int = 5, census_pattern: str = "full") -> int:
    """The largest per-pixel distance of a kernel cost.

    Parameters
    ----------
    cost : {"sad", "census", "ad-census"}
    census_window : {3, 5}
    census_pattern : {"full", "sparse"}
        The census neighbourhood (ignored for ``sad``).

    Returns
    -------
    int
        255 grey levels for SAD; the census code's bits (8 or 24); for
        AD-Census those bits plus :data:`AD_LEVELS` (24) grey steps.
    """
    if cost == "sad":
        return 255
    bits = len(census_offsets(census_window, census_pattern == "sparse"))
    return bits + (AD_LEVELS if cost == "ad-census" else 0)


def column_dtype(block_size: int, cost: str, census_window: int = 5,
                 census_pattern: str = "full"):
    """The integer type of the window kernel's column sums (of ``block_size`` pixels).

    uint8 when every column sum fits in 8 bits (AD-Census or census on a 5x5
    window: at most 160): the running sums then add and subtract in byte
    lanes, exactly, since their true value never leaves 0–255 (the wrap-around
    of the intermediate steps cancels); else :func:`cost_dtype`'s type.

    Parameters
    ----------
    block_size : int
        Window side, pixels (a column sum adds this many pixel distances).
    cost, census_window, census_pattern
        As in :func:`per_pixel_max`.

    Returns
    -------
    numpy dtype class
        ``np.uint8`` when ``block_size · per_pixel_max <= 255``, else
        :func:`cost_dtype`'s type.
    """
    if block_size * per_pixel_max(cost, census_window, census_pattern) <= 255:
        return np.uint8
    return cost_dtype(block_size, cost, census_window, census_pattern)[0]


def cost_dtype(block_size: int, cost: str, census_window: int = 5, census_pattern: str = "full"):
    """The narrowest integer type that holds every window cost, and its "inf".

    uint8 (inf 255) when the largest cost is below 255 (census 3x3 on a 5x5
    window: 200), int16 (inf 32767) up to SAD 11x11, else int32; narrower
    lanes vectorise wider.

    Parameters
    ----------
    block_size : int
        Window side, pixels.
    cost, census_window, census_pattern
        As in :func:`per_pixel_max`.

    Returns
    -------
    dtype : numpy dtype class
        ``np.uint8``, ``np.int16`` or ``np.int32``.
    inf : int
        Its "no candidate" cost: 255, 32767 or :data:`INF_COST`; above the
        largest window cost ``block_size² · per_pixel_max``.
    """
    top = block_size * block_size * per_pixel_max(cost, census_window, census_pattern)
    if top < INF_COST8:
        return np.uint8, INF_COST8
    if top < INF_COST16:
        return np.int16, INF_COST16
    return np.int32, INF_COST


def window_cost(a: np.ndarray, b: np.ndarray, cost: str) -> float:
    """The cost between two equal windows (direct form, for reading and tests).

    Parameters
    ----------
    a, b : (n, n) array
        Grey windows (census: codes from :func:`census_transform`).
    cost : {"sad", "ssd", "vnc", "census", "ad-census"}

    Returns
    -------
    float
        SAD, SSD, (AD-)census Hamming sum; for ``vnc`` the correlation itself
        (1 = best), ``nan`` for a flat window.
    """
    if cost not in COSTS:
        raise ValueError(f"cost must be one of {', '.join(COSTS)}, got {cost!r}")
    a = np.asarray(a)
    b = np.asarray(b)
    if a.shape != b.shape:
        raise ValueError(f"window_cost: windows of different sizes, {a.shape} and {b.shape}")
    if cost in ("census", "ad-census"):
        x = np.bitwise_xor(a.astype(np.int64), b.astype(np.int64))
        return float(sum(bin(int(v)).count("1") for v in x.ravel()))
    fa, fb = a.astype(np.float64), b.astype(np.float64)
    if cost == "sad":
        return float(np.abs(fa - fb).sum())
    if cost == "ssd":
        return float(((fa - fb) ** 2).sum())
    sa, sb = fa.std(), fb.std()
    if sa == 0 or sb == 0:
        return float("nan")
    return float(((fa - fa.mean()) * (fb - fb.mean())).mean() / (sa * sb))
