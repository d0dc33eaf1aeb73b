"""The matching constraints of SPEC §4: epipolar range, WTA, uniqueness, mutual
consistency, and the sub-pixel parabola.

One implementation serves every method: :func:`decide_pixels` applies them
to one row of costs, called by the window kernel (:mod:`~bumperlab.stereo.window`)
and by :mod:`~bumperlab.stereo.wta` (the POI matcher, any cost volume).

Conventions
-----------
A cost row ``C`` is (w, D) integer, in *descending* disparity order:
``C[x, j]`` is the window cost of reference pixel x at disparity
``d = min_disparity + D − 1 − j``, whose match in the target image is at
``x − d`` on the same row (the working frame of every kernel: a vertical pair
is rotated into it, :mod:`bumperlab.stereo.pairs`). In this order both the
target row a pixel's candidates come from and a target pixel's candidates
among the reference pixels are contiguous in memory. Lower is better;
``inf`` (a parameter: the cost type's "no candidate" value) marks excluded
candidates; candidates whose target window leaves the image do not exist.

* **WTA**: the winner is the lowest cost, the lowest disparity on a tie
  (found with min reductions in the costs' own 8-, 16- or 32-bit type, which
  vectorise; D <= 512).
* **Uniqueness** (thesis eq. 2.5): C = (C2 − C1) / C1 with C1 the best cost
  and C2 the best cost *outside ±1* of the winner (the winner's neighbours are
  the same match, sub-pixel shifted). Rejected when C < ``uniqueness_ratio``
  or on a tie (C2 == C1). A fraction, where OpenCV's ``uniquenessRatio`` is a
  percentage (OpenCV 15 = 0.15 here).
* **Left–right check**: the target pixel ``xr = x − d`` is matched back over
  every reference pixel ``xr + d'`` evaluated on the row (the same cost table,
  no new costs); rejected when ``|d' − d| > lr_tolerance`` (OpenCV's
  ``disp12MaxDiff``). ``lr_tolerance < 0`` switches the check off. Checked
  only for pixels that passed uniqueness (a pixel carries the first reason
  that rejected it, in the order range, uniqueness, left–right). A row's
  target pixels get their best cost by one scatter-min, compared with the
  best cost over the reference pixels within the tolerance; a tie counts
  as consistent.
* **Sub-pixel**: the vertex of the parabola through the costs at d − 1, d,
  d + 1 (offset in [−0.5, 0.5]); none at the ends of the range.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from bumperlab.scenario.fields import MAX_DISPARITIES
from bumperlab.stereo.constants import LR_CHECK, OUT_OF_RANGE, UNIQUENESS

#: Most disparities one search may cover (the scenario's limit; the WTA's
#: index fits :data:`KEY_SHIFT` bits).
KEY_SHIFT = MAX_DISPARITIES.bit_length() - 1


def disparity_range(focal_px: float, baseline_m: float, min_distance_m: float = 1.0,
                    max_distance_m: float = 10.0, *, multiple: int = 16) -> tuple[int, int]:
    """The disparities of the distances of interest (the epipolar constraint's range).

    d = f·B / Z, so the far limit gives the smallest disparity and the near
    limit the largest. ``num_disparities`` is rounded up to a multiple of
    ``multiple`` (OpenCV requires 16), so our methods and ``cv2.StereoBM``
    search the same range.

    Parameters
    ----------
    focal_px : float
        Focal length along the search axis, pixels.
    baseline_m : float
        Baseline, metres.
    min_distance_m, max_distance_m : float
        Distances of interest along the optical axis, metres (default 1–10 m).
    multiple : int
        Round ``num_disparities`` up to a multiple of this (1 = no rounding).

    Returns
    -------
    min_disparity : int
        floor(f·B / max_distance).
    num_disparities : int
        Covers up to at least ceil(f·B / min_distance).

    Examples
    --------
    >>> disparity_range(500.0, 0.2, 1.0, 10.0)
    (10, 96)
    """
    if not (focal_px > 0 and baseline_m > 0):
        raise ValueError(f"disparity_range: focal_px and baseline_m must be > 0, got "
                         f"{focal_px}, {baseline_m}")
    if not (0 < min_distance_m < max_distance_m):
        raise ValueError(f"disparity_range: need 0 < min_distance_m < max_distance_m, got "
                         f"{min_distance_m}, {max_distance_m}")
    fb = focal_px * baseline_m
    d_min = int(math.floor(fb / max_distance_m))
    d_max = int(math.ceil(fb / min_distance_m))
    n = d_max - d_min + 1
    m = max(1, int(multiple))
    return d_min, int(-(-n // m) * m)


def check_range(min_disparity: int, num_disparities: int) -> None:
    """Raise ValueError for a disparity range no kernel can search.

    Parameters
    ----------
    min_disparity : int
        Smallest disparity searched, pixels; must be >= 0.
    num_disparities : int
        Disparities searched; must be in ``1 … MAX_DISPARITIES`` (512).

    Raises
    ------
    ValueError
        Either value out of range.
    """
    if int(min_disparity) < 0 or not 1 <= int(num_disparities) <= MAX_DISPARITIES:
        raise ValueError(f"disparity range: need min_disparity >= 0 and 1 <= num_disparities "
                         f"<= {MAX_DISPARITIES}, got {min_disparity}, {num_disparities}")


@njit(cache=True, inline="always")
def is_unique(c1, c2, ratio):
    """Uniqueness (thesis eq. 2.5): whether the best cost stands out from the runner-up.

    Parameters
    ----------
    c1 : int or float
        Best window cost C1 (>= 0, cost units).
    c2 : int or float
        Best cost outside ±1 of the winner, C2 (same units).
    ratio : float
        Least relative margin (C2 − C1) / C1, a fraction (0.2 = 20 %).

    Returns
    -------
    bool
        True when ``C2 − C1 >= ratio · C1`` and ``C2 > C1`` (a tie is never
        unique; with C1 = 0 any C2 > 0 is).
    """
    return c2 > c1 and (c2 - c1) >= ratio * c1


@njit(cache=True, inline="always")
def parabola_offset(cm, c0, cp):
    """Sub-pixel offset of the parabola vertex through (−1, cm), (0, c0), (1, cp).

    Parameters
    ----------
    cm, c0, cp : int or float
        Costs at disparity d − 1, d and d + 1 (any one unit).

    Returns
    -------
    float
        Offset of the vertex from d, pixels of disparity, clipped to
        [−0.5, 0.5]; 0.0 where the three costs are not convex
        (``cm − 2·c0 + cp <= 0``).
    """
    den = float(cm) - 2.0 * float(c0) + float(cp)
    if den <= 0.0:
        return 0.0
    off = 0.5 * (float(cm) - float(cp)) / den
    return min(0.5, max(-0.5, off))


def exclusion_window(slots: int, dtype, inf: int) -> np.ndarray:
    """(2·slots + 1,) zeros with ``inf`` on the centre and its two neighbours.

    :func:`decide_pixels` reads it shifted so that the centre falls on the
    winner's slot: raising every cost to it leaves the costs outside ±1 of
    the winner.

    Parameters
    ----------
    slots : int
        Disparity slots of a cost row (``Dc``), >= 1.
    dtype : numpy dtype
        The costs' type (uint8, int16 or int32).
    inf : int
        The type's "no candidate" cost.

    Returns
    -------
    excl : (2·slots + 1,) ``dtype``
        0 everywhere but ``inf`` at indices ``slots − 1 … slots + 1``.
    """
    excl = np.zeros(2 * slots + 1, dtype)
    excl[slots - 1:slots + 2] = inf
    return excl


@njit(cache=True)
def decide_pixels(C, computed, xs, n, D, dmin, margin, masked, ratio, lr_tol, subpixel, inf, kidx,
                  excl, rbest, best, out_disp, out_bits, out_alt):
    """Pass 2 of the constraints on a row's evaluated pixels, given their best costs.

    Parameters
    ----------
    C : (w, Dc) uint8, int16 or int32
        The row's costs (``Dc >= D`` columns); this and ``dmin``, ``margin``,
        ``ratio``, ``lr_tol``, ``subpixel``, ``inf``, ``out_disp``,
        ``out_bits`` as in :func:`~bumperlab.stereo.wta.finish_row`.
    computed : (w,) bool
        The evaluated pixels (the left–right check's candidates).
    xs : (>= n,) uint64
        The evaluated pixels in increasing order; the first ``n`` are decided.
    D : int
        Disparities searched (slots ``0 … D − 1``).
    masked : bool
        The row was built by the window kernel: every slot that is no
        candidate (target outside the image, padding ``j >= D``) holds
        ``inf``, so the reductions run over all ``Dc`` slots (a multiple of
        the vector width: no remainder loop). Else over the existing slots
        ``j0 … D − 1`` of each pixel.
    kidx : (>= Dc,) int16
        ``kidx[j] = D − 1 − j`` (the disparity index of slot j) for j < D.
    excl : (2·Dc + 1,) the costs' type
        :func:`exclusion_window` of ``Dc``.
    rbest : (>= w + Dc,)
        Best cost of every target slot over the row's evaluated pixels
        (pass 1; read only with ``lr_tol >= 0``).
    best : (w,)
        Each evaluated pixel's best cost C1 (pass 1).
    out_alt : (w, 2) float32, or (0, 2) for none
        For a pixel rejected by uniqueness: its two candidates, the winner's
        disparity and the best one outside ±1 of it, sub-pixel refined like
        an accepted match (the other pixels are left untouched). Read by
        :func:`~bumperlab.stereo.propagate.propagate_along_edges`.

    Notes
    -----
    uint64 indices and 2D indexing, no per-pixel views: the habits of
    :mod:`~bumperlab.stereo.window` that let LLVM vectorise.
    """
    w = C.shape[0]
    Dc = C.shape[1]
    one = np.uint64(1)
    top = dmin + D - 1 + margin  # slot j exists when j >= top - x
    # int16 "not the minimum", above every index: the winner's search is an
    # int16 min reduction over a select (no arithmetic on the int16 values:
    # numba would widen `|`/`<<` to int64 and the loop would run in 64-bit
    # lanes, several times slower)
    none = np.int16((1 << (KEY_SHIFT + 1)) - 1)
    for i in range(n):
        x = xs[i]
        xi = int(x)
        j0 = max(0, top - xi)
        if j0 >= D:
            out_bits[x] |= OUT_OF_RANGE
            continue
        c1 = best[x]
        if c1 >= inf:
            out_bits[x] |= OUT_OF_RANGE
            continue
        if masked:
            jlo = np.uint64(0)
            jhi = np.uint64(Dc)
        else:
            jlo = np.uint64(j0)
            jhi = np.uint64(D)
        # winner: the lowest disparity index holding the minimum
        kmin = none
        for j in range(jlo, jhi):
            kmin = min(kmin, kidx[j] if C[x, j] == c1 else none)
        k1 = int(kmin)
        jw = D - 1 - k1
        # A winner on an end of the search range is no minimum: the true
        # disparity most likely lies beyond it (a surface nearer than
        # min_distance drifts to the largest d), and such pixels land as
        # phantom obstacles at the range limit.
        if D > 2 and (k1 == 0 or k1 == D - 1):
            out_bits[x] |= OUT_OF_RANGE
            continue
        # C2: the best cost outside ±1 of the winner: each slot raised to the
        # exclusion window centred on the winner (inf on its three slots).
        # Setting the three slots to inf and restoring them after costs more:
        # the vector loads stall on the byte stores just before them.
        jwu = np.uint64(jw)
        base = np.uint64(Dc) - jwu  # excl[base + j] is inf for j = jw − 1 … jw + 1
        c2 = excl[Dc]  # inf in the costs' own type
        for j in range(jlo, jhi):
            c2 = min(c2, max(C[x, j], excl[base + j]))
        cost1 = int(c1)
        if not is_unique(cost1, int(c2), ratio):
            out_bits[x] |= UNIQUENESS
            if out_alt.shape[0]:  # the two candidates (the runner-up: its lowest disparity)
                kmin = none
                for j in range(jlo, jhi):
                    kmin = min(kmin, kidx[j] if max(C[x, j], excl[base + j]) == c2 else none)
                k2 = int(kmin)
                j2 = D - 1 - k2
                out_alt[x, 0] = refined_disparity(
                    C[x, np.uint64(min(jw + 1, D - 1))], C[x, jwu],
                    C[x, np.uint64(max(jw - 1, 0))], k1, j0, D, dmin, subpixel, inf)
                out_alt[x, 1] = refined_disparity(
                    C[x, np.uint64(min(j2 + 1, D - 1))], C[x, np.uint64(j2)],
                    C[x, np.uint64(max(j2 - 1, 0))], k2, j0, D, dmin, subpixel, inf)
            continue
        if lr_tol >= 0:
            # the target pixel's best match must lie within lr_tol of the
            # origin: its best cost over those reference pixels equals its
            # best cost over all (a tie counts as consistent)
            t = xi + jw
            rb = rbest[t]
            if rb < cost1:
                near = inf
                for k in range(max(0, k1 - lr_tol), min(D, k1 + lr_tol + 1)):
                    j = D - 1 - k
                    xr = t - j
                    if 0 <= xr < w and computed[xr] and j >= top - xr:
                        near = min(near, int(C[xr, j]))
                if near > rb:
                    out_bits[x] |= LR_CHECK
                    continue
        out_disp[x] = refined_disparity(C[x, np.uint64(min(jw + 1, D - 1))], C[x, jwu],
                                        C[x, np.uint64(max(jw - 1, 0))], k1, j0, D, dmin,
                                        subpixel, inf)


@njit(cache=True, inline="always")
def refined_disparity(cm, c0, cp, k, j0, D, dmin, subpixel, inf):
    """Disparity index ``k`` as a disparity, with the sub-pixel parabola when both
    neighbours exist.

    Parameters
    ----------
    cm, c0, cp : int
        Costs of disparity index k − 1, k and k + 1 (slots j + 1, j, j − 1).
    k : int
        Disparity index of the winner (d = dmin + k).
    j0 : int
        First existing slot of the pixel.
    D : int
        Disparities searched.
    dmin : int
        Smallest disparity, pixels.
    subpixel : bool
        Add :func:`parabola_offset` where both neighbours are candidates.
    inf : int
        The costs' "no candidate" value.

    Returns
    -------
    float
        ``dmin + k`` (+ the parabola offset in [−0.5, 0.5]), pixels.

    Notes
    -----
    ``c0`` is the cost of slot ``j = D − 1 − k`` (costs as in
    :func:`~bumperlab.stereo.wta.finish_row`, slots from ``j0``), ``cm`` and ``cp`` those of slots
    ``j + 1`` (disparity k − 1) and ``j − 1`` (k + 1), read clamped to the
    slots ``0 … D − 1``: they are used only when both exist (``j0 < j < D −
    1``) and hold a candidate (< ``inf``). The costs are passed rather than
    the cost array: numba reference-counts an array argument with two atomic
    operations per call, which cost as much as the rest of the decision.
    """
    d = float(k + dmin)
    j = D - 1 - k
    if subpixel and j > j0 and j < D - 1 and cm < inf and cp < inf:
        d += parabola_offset(cm, c0, cp)
    return d
