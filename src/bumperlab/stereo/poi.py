"""Stereo on points of interest (Paper I): Shi–Tomasi corners, SSD and VNC.

Points: ``cv2.goodFeaturesToTrack`` (the KLT/Shi–Tomasi detector: the smaller
eigenvalue of the gradient matrix above ``quality_level`` times the best one,
non-maximum suppression within ``min_distance``), at most ``max_points`` in
the region of interest of the reference (Left) image. Both images are
smoothed with a 5x5 average (Paper I). Each point is matched along its
epipolar line with

* ``ssd``: the mean squared difference over the window, or
* ``vnc``: 1 − VNC, the variance-normalised correlation (Paper I;
  :mod:`~bumperlab.stereo.costs`),

each with the left–right check: the matched target pixel is matched back
into the reference row (over every reference pixel, not only points) and
must land within ``lr_tolerance`` of the origin. ``ssd-vnc`` keeps a point
only when both costs found a consistent match and the two agree within
``agree_tolerance`` px (1 px, Paper I's "both must agree"), reporting the SSD
disparity; Paper I found that this cut the false matches from 5 % to 1 % at
the price of fewer matches.

Both costs come from the windows' sums and sums of squares (box filters over
the whole image, i.e. running sums) and one cross term Σ Il·Ir per
candidate, summed for all candidates of a point at once. The winner,
uniqueness and sub-pixel steps are those of every method
(:func:`~bumperlab.stereo.wta.finish_row`); the costs are quantised
to integers for it (SSD ×16, 1 − VNC ×2²⁰, far below the costs' noise).

Defaults and why
----------------
``max_points=50`` (Paper I's 50 points in the region of interest; the
Motorcycle evaluation asks for 2000 so the statistics mean something),
``quality_level=0.01``, ``min_distance=5`` px (OpenCV's usual values; 5 px
keeps the points as far apart as the smoothing kernel), ``block_size=9``
(a 9x9 window, the middle of the 5–11 px windows of Papers I–II),
``uniqueness_ratio=0`` (Paper I used the left–right check only; 0 still
rejects exact ties), ``lr_tolerance=1``.
"""

from __future__ import annotations

from functools import partial

import cv2
import numpy as np
from numba import njit

from bumperlab.stereo.constants import BORDER, FILTERED, INF_COST, LOW_TEXTURE, LR_CHECK, NO_EDGE
from bumperlab.stereo.constraints import check_range
from bumperlab.stereo.pairs import (check_axis, check_pair, from_working, points_to_working,
                                    to_working)
from bumperlab.stereo.registry import Method
from bumperlab.stereo.types import DisparityMap, PairSet
from bumperlab.stereo.wta import finish_row, row_workspace

#: Defaults of :func:`poi_stereo`.
DEFAULTS = dict(max_points=50, quality_level=0.01, min_distance=5, block_size=9, smoothing=5,
                uniqueness_ratio=0.0, lr_tolerance=1, subpixel=True, agree_tolerance=1.0)
#: The POI costs by name.
POI_COSTS = {"ssd": 0, "vnc": 1}
_SSD_SCALE = 16.0
_VNC_SCALE = float(1 << 20)


def poi_points(image: np.ndarray, *, max_points: int = DEFAULTS["max_points"],
               quality_level: float = DEFAULTS["quality_level"],
               min_distance: float = DEFAULTS["min_distance"],
               roi: np.ndarray | None = None) -> np.ndarray:
    """Shi–Tomasi points of interest.

    Parameters
    ----------
    image : (h, w) uint8
    max_points : int
    quality_level : float
        Minimum eigenvalue relative to the strongest point's.
    min_distance : float
        Pixels between points.
    roi : (h, w) bool, optional
        Region of interest (default: the whole image).

    Returns
    -------
    points : (n, 2) int
        (row, column), strongest first.
    """
    if not isinstance(image, np.ndarray) or image.ndim != 2 or image.dtype != np.uint8:
        raise TypeError("poi_points: the image must be a 2D uint8 array")
    if max_points < 1:
        raise ValueError(f"poi_points: max_points must be >= 1, got {max_points}")
    mask = None
    if roi is not None:
        if roi.shape != image.shape:
            raise ValueError(f"poi_points: roi of size {roi.shape[::-1]} for an image of "
                             f"{image.shape[::-1]}")
        mask = roi.astype(np.uint8)
    pts = cv2.goodFeaturesToTrack(image, int(max_points), float(quality_level),
                                  float(min_distance), mask=mask, blockSize=3,
                                  useHarrisDetector=False)
    if pts is None:
        return np.zeros((0, 2), np.int64)
    xy = np.rint(pts.reshape(-1, 2)).astype(np.int64)
    return np.stack([xy[:, 1], xy[:, 0]], axis=1)


@njit(cache=True, inline="always")
def _cost(cross, mean_r, sq_r, mt, qt, metric):
    # SSD (metric 0): mean squared difference ×16; VNC (1): (1 − ncc)·2^20.
    # The window sums come from box filters; only the cross term is summed.
    if metric == 0:
        msd = max(0.0, sq_r - 2.0 * cross + qt)
        return min(INF_COST - 1, int(msd * _SSD_SCALE + 0.5))
    var_t = qt - mt * mt
    var_r = sq_r - mean_r * mean_r
    if var_t <= 1e-6:
        return INF_COST
    ncc = (cross - mean_r * mt) / np.sqrt(var_r * var_t)
    return int((1.0 - min(1.0, max(-1.0, ncc))) * _VNC_SCALE + 0.5)


@njit(cache=True)
def _match_points(ref, tgtp, mean_r, sq_r, mean_tp, sq_tp, ys, xs, dmin, D, r, metric, ratio,
                  subpixel, C, computed, kidx, scratch, rbest, best, out_disp, out_bits):
    # points sorted by row; one finish_row per row holding points. `tgtp` and
    # its window stats are padded on the left by dmin + D − 1 columns, so
    # slot j of reference column x meets padded target column x + j; the
    # cross term Σ r·t of all D candidates is summed as D-long vectors.
    h, w = ref.shape
    n = float((2 * r + 1) * (2 * r + 1))
    off = dmin + D - 1
    cross = np.zeros(D)
    i = 0
    npts = ys.shape[0]
    while i < npts:
        y = ys[i]
        i0 = i
        while i < npts and ys[i] == y:
            i += 1
        any_pt = False
        for p in range(i0, i):
            x = xs[p]
            if y < r or y >= h - r or x < r or x >= w - r:
                out_bits[y, x] |= BORDER
                continue
            mr = mean_r[y, x]
            qr = sq_r[y, x]
            if metric == 1 and qr - mr * mr <= 1e-6:
                out_bits[y, x] |= LOW_TEXTURE
                continue
            cross[:] = 0.0
            for dy in range(-r, r + 1):
                for dx in range(-r, r + 1):
                    a = ref[y + dy, x + dx]
                    trow = tgtp[y + dy, x + dx:x + dx + D]
                    for j in range(D):
                        cross[j] += a * trow[j]
            mt = mean_tp[y, x:x + D]
            qt = sq_tp[y, x:x + D]
            for j in range(D):
                if x - off + j < r:
                    C[x, j] = INF_COST
                else:
                    C[x, j] = _cost(cross[j] / n, mr, qr, mt[j], qt[j], metric)
            computed[x] = True
            any_pt = True
        if any_pt:
            finish_row(C, computed, dmin, r, ratio, -1, subpixel, INF_COST, kidx, scratch, rbest,
                       best, out_disp[y], out_bits[y])
            for p in range(i0, i):
                computed[xs[p]] = False


def _window_stats(image: np.ndarray, r: int) -> tuple[np.ndarray, np.ndarray]:
    """Window mean and mean of squares at every pixel (box filters, float64)."""
    img = image.astype(np.float64)
    k = (2 * r + 1, 2 * r + 1)
    return (cv2.boxFilter(img, -1, k, borderType=cv2.BORDER_REPLICATE),
            cv2.boxFilter(img * img, -1, k, borderType=cv2.BORDER_REPLICATE))


def _match_list(ref_s, tgt_s, rows, cols, *, dmin, D, r, metric, ratio, subpixel, stats):
    """Match points (working frame) → (disparity (n,), bits (n,)); ``stats``
    the :func:`_window_stats` of ``ref_s`` and ``tgt_s``."""
    h, w = ref_s.shape
    order = np.lexsort((cols, rows))
    ys = np.ascontiguousarray(rows[order], dtype=np.int64)
    xs = np.ascontiguousarray(cols[order], dtype=np.int64)
    disp = np.full((h, w), np.nan, np.float32)
    bits = np.zeros((h, w), np.uint8)
    C = np.zeros((w, D), np.int32)
    off = int(dmin) + int(D) - 1
    tgt_p, mean_tp, sq_tp = (_pad_left(a, off) for a in (tgt_s, *stats[1]))
    _match_points(ref_s, tgt_p, *stats[0], mean_tp, sq_tp, ys, xs,
                  int(dmin), int(D), int(r), int(metric), float(ratio), bool(subpixel), C,
                  np.zeros(w, np.bool_), *row_workspace(D, np.int32, INF_COST, w), disp, bits)
    return disp[rows, cols], bits[rows, cols]


def _pad_left(a: np.ndarray, n: int) -> np.ndarray:
    return cv2.copyMakeBorder(a, 0, 0, n, 0, cv2.BORDER_CONSTANT, value=0)


def _mirrored(stats):
    return tuple(np.ascontiguousarray(a[:, ::-1]) for a in stats)


def _smooth(image: np.ndarray, size: int) -> np.ndarray:
    img = image.astype(np.float32)
    return img if size <= 1 else cv2.blur(img, (size, size), borderType=cv2.BORDER_REPLICATE)


def poi_match(ref: np.ndarray, tgt: np.ndarray, points: np.ndarray, *, axis: str = "horizontal",
              min_disparity: int, num_disparities: int, cost: str = "ssd",
              block_size: int = DEFAULTS["block_size"], smoothing: int = DEFAULTS["smoothing"],
              uniqueness_ratio: float = DEFAULTS["uniqueness_ratio"],
              lr_tolerance: int = DEFAULTS["lr_tolerance"], subpixel: bool = DEFAULTS["subpixel"],
              focal_px: float | None = None, baseline_m: float | None = None) -> DisparityMap:
    """Match given points of the reference with SSD or VNC and the left–right check.

    Parameters
    ----------
    ref, tgt : (h, w) uint8
        Reference (Left) and target (Right; Up for ``axis="vertical"``).
    points : (n, 2) int
        (row, column) on the reference image.
    axis : {"horizontal", "vertical"}
    min_disparity, num_disparities : int
    cost : {"ssd", "vnc"}
    block_size : int
        Odd window side, pixels.
    smoothing : int
        Side of the average filter applied first (Paper I: 5; 1 = none).
    uniqueness_ratio : float
        Reject when (C2 − C1)/C1 is below it (a fraction).
    lr_tolerance : int
        Px; < 0 disables the check.
    subpixel : bool
    focal_px, baseline_m : float, optional

    Returns
    -------
    DisparityMap
        Non-points carry ``NO_EDGE``.
    """
    check_axis(axis)
    check_pair(ref, tgt, "poi")
    check_range(min_disparity, num_disparities)
    if cost not in POI_COSTS:
        raise ValueError(f"poi: cost must be one of {', '.join(POI_COSTS)}, got {cost!r}")
    if block_size < 1 or block_size % 2 == 0:
        raise ValueError(f"poi: block_size must be odd and >= 1, got {block_size}")
    pts = np.asarray(points, dtype=np.int64).reshape(-1, 2)
    h, w = ref.shape
    if len(pts) and (pts.min() < 0 or pts[:, 0].max() >= h or pts[:, 1].max() >= w):
        raise ValueError("poi: points must lie inside the image")
    rs = to_working(_smooth(ref, smoothing), axis)
    ts = to_working(_smooth(tgt, smoothing), axis)
    rows, cols = points_to_working(pts[:, 0], pts[:, 1], ref.shape, axis)
    r = block_size // 2
    D = int(num_disparities)
    kw = dict(dmin=int(min_disparity), D=D, r=r, metric=POI_COSTS[cost])
    st_r, st_t = _window_stats(rs, r), _window_stats(ts, r)
    d, b = _match_list(rs, ts, rows, cols, ratio=uniqueness_ratio, subpixel=subpixel,
                       stats=(st_r, st_t), **kw)
    if lr_tolerance >= 0 and len(pts):
        # match back: the target pixel as reference in the mirrored pair,
        # whose search runs the other way along the row
        ok = np.isfinite(d)
        k = np.rint(d[ok]).astype(np.int64)
        ww = rs.shape[1]
        back = np.full(len(pts), np.nan, np.float32)
        back[ok], _ = _match_list(np.ascontiguousarray(ts[:, ::-1]),
                                  np.ascontiguousarray(rs[:, ::-1]), rows[ok],
                                  ww - 1 - (cols[ok] - k), ratio=0.0, subpixel=False,
                                  stats=(_mirrored(st_t), _mirrored(st_r)), **kw)
        bad = ok & ~(np.abs(back - np.rint(np.nan_to_num(d))) <= lr_tolerance)
        d = np.where(bad, np.float32(np.nan), d)
        b = np.where(bad, b | LR_CHECK, b)
    disp_w = np.full(rs.shape, np.nan, np.float32)
    bits_w = np.full(rs.shape, NO_EDGE, np.uint8)
    disp_w[rows, cols] = d
    bits_w[rows, cols] = b
    return DisparityMap(from_working(disp_w, axis), from_working(bits_w, axis), axis,
                        int(min_disparity), D, focal_px, baseline_m)


def combine_ssd_vnc(ssd: DisparityMap, vnc: DisparityMap, *,
                    agree_tolerance: float = DEFAULTS["agree_tolerance"]) -> DisparityMap:
    """``ssd-vnc``: keep a point that SSD and VNC both matched, to within a tolerance.

    Parameters
    ----------
    ssd, vnc : DisparityMap
        The two costs' maps of the same points (one grid).
    agree_tolerance : float
        Largest disparity difference, pixels.

    Returns
    -------
    DisparityMap
        The SSD disparity where both are valid and agree (reason bits 0
        there); elsewhere nan, with the union of both maps' reason bits and
        ``FILTERED`` where both matched but disagree. Range and calibration
        from ``ssd``.
    """
    both = ssd.valid & vnc.valid
    agree = both & (np.abs(np.nan_to_num(ssd.disparity) - np.nan_to_num(vnc.disparity))
                    <= agree_tolerance)
    disp = np.where(agree, ssd.disparity, np.float32(np.nan)).astype(np.float32)
    bits = (ssd.invalid | vnc.invalid | np.where(both & ~agree, FILTERED, 0)).astype(np.uint8)
    bits[agree] = 0
    return DisparityMap(disp, bits, ssd.axis, ssd.min_disparity, ssd.num_disparities,
                        ssd.focal_px, ssd.baseline_m)


def _split(options: dict, name: str) -> tuple[dict, dict, float]:
    unknown = set(options) - set(DEFAULTS) - {"roi"}
    if unknown:
        raise ValueError(f"{name}: unknown option(s) {', '.join(sorted(unknown))}; "
                         f"known: {', '.join(DEFAULTS)}, roi")
    full = {**DEFAULTS, **options}
    pt = {k: full[k] for k in ("max_points", "quality_level", "min_distance")}
    pt["roi"] = options.get("roi")
    mt = {k: full[k] for k in ("block_size", "smoothing", "uniqueness_ratio", "lr_tolerance",
                               "subpixel")}
    return pt, mt, full["agree_tolerance"]


def _match_cost(ref, tgt, points, cost, agree, **kw) -> DisparityMap:
    if cost == "ssd-vnc":
        return combine_ssd_vnc(poi_match(ref, tgt, points, cost="ssd", **kw),
                               poi_match(ref, tgt, points, cost="vnc", **kw),
                               agree_tolerance=agree)
    return poi_match(ref, tgt, points, cost=cost, **kw)


def poi_stereo(ref: np.ndarray, tgt: np.ndarray, *, cost: str = "ssd-vnc",
               axis: str = "horizontal", min_disparity: int, num_disparities: int,
               focal_px: float | None = None, baseline_m: float | None = None,
               **options) -> DisparityMap:
    """POI stereo on one pair: detect points on ``ref``, match them.

    Parameters
    ----------
    ref, tgt : (h, w) uint8
    cost : {"ssd", "vnc", "ssd-vnc"}
    axis, min_disparity, num_disparities, focal_px, baseline_m
        As in :func:`poi_match`.
    **options
        Any of :data:`DEFAULTS`, and ``roi`` ((h, w) bool).

    Returns
    -------
    DisparityMap
    """
    if cost not in ("ssd", "vnc", "ssd-vnc"):
        raise ValueError(f"poi: cost must be ssd, vnc or ssd-vnc, got {cost!r}")
    pt, mt, agree = _split(options, f"poi-{cost}")
    points = poi_points(ref, **pt)
    return _match_cost(ref, tgt, points, cost, agree, axis=axis, min_disparity=min_disparity,
                       num_disparities=num_disparities, focal_px=focal_px,
                       baseline_m=baseline_m, **mt)


def poi_views(left: np.ndarray, pairs: PairSet, *, cost: str, **options):
    """Both pairs of a trinocular set, on the same points of Left.

    Parameters
    ----------
    left : (h, w) uint8
        The reference; its points are detected once (:func:`poi_points`).
    pairs : PairSet
        The Right and/or Up targets with their ranges and calibration.
    cost : {"ssd", "vnc", "ssd-vnc"}
    **options
        Any of :data:`DEFAULTS`, and ``roi`` ((h, w) bool).

    Returns
    -------
    d_lr, d_ul : DisparityMap or None
    gradients : None
    """
    if cost not in ("ssd", "vnc", "ssd-vnc"):
        raise ValueError(f"poi: cost must be ssd, vnc or ssd-vnc, got {cost!r}")
    pt, mt, agree = _split(options, f"poi-{cost}")
    points = poi_points(left, **pt)
    maps = {p.name: _match_cost(left, p.target, points, cost, agree, **p.match_kwargs(), **mt)
            for p in pairs.each()}
    return maps.get("right"), maps.get("up"), None


#: The methods registered as ``poi-ssd``, ``poi-vnc`` and ``poi-ssd-vnc``
#: (:data:`bumperlab.registry.STEREO_METHODS`).
SSD_METHOD = Method(partial(poi_views, cost="ssd"), DEFAULTS, point_matcher=True)
VNC_METHOD = Method(partial(poi_views, cost="vnc"), DEFAULTS, point_matcher=True)
SSD_VNC_METHOD = Method(partial(poi_views, cost="ssd-vnc"), DEFAULTS, point_matcher=True)
