"""One interface to every stereo method: a capture in, a :class:`StereoResult` out.

:func:`match_capture` runs a method (registered under the scenario's names,
:data:`METHODS`) on the Left–Right and/or Up–Left pairs of a
:class:`~bumperlab.sensors.base.StereoCapture`, fuses the two maps
(:mod:`~bumperlab.stereo.fusion`) and triangulates the result into the
vehicle frame (:mod:`~bumperlab.stereo.triangulation`).

Options
-------
Every method takes the scenario's stereo keys (:func:`options_from_config`):
``num_disparities``, ``block_size`` and ``uniqueness_ratio`` (None = the
method's default), and ``min_distance_m`` / ``max_distance_m``, the
distances of interest that set each pair's disparity range
(:func:`~bumperlab.stereo.constraints.disparity_range`; ``num_disparities``,
when given, replaces the range's count). Method-specific options go in
``options`` (see each module's ``DEFAULTS``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import partial
from typing import Callable

import numpy as np
from numba import njit

from bumperlab.errors import InputError
from bumperlab.sensors.base import StereoCapture
from bumperlab.stereo.dense import DEFAULTS as DENSE_DEFAULTS
from bumperlab.stereo.dense import dense_views
from bumperlab.stereo.poi import DEFAULTS as POI_DEFAULTS
from bumperlab.stereo.poi import poi_views
from bumperlab.stereo.rowcol import rowcol_views
from bumperlab.stereo.sparse_edge import DEFAULTS as SPARSE_DEFAULTS
from bumperlab.stereo.sparse_edge import sparse_edge_views
from bumperlab.stereo.constants import PAIRS, SOURCE_FILL
from bumperlab.stereo.constraints import disparity_range
from bumperlab.stereo.fusion import MIN_SUPPORT, fuse, support_filter
from bumperlab.stereo.span_fill import DEFAULTS as FILL_DEFAULTS
from bumperlab.stereo.span_fill import merge_fill, span_fill
from bumperlab.stereo.triangulation import triangulate_inverse_depth
from bumperlab.stereo.types import FusedDepth, PairSet, StereoResult

#: Distances of interest when neither config nor options give them, metres.
DEFAULT_DISTANCES_M = (1.0, 10.0)
#: The matchers search out to this distance, then keep the distances of
#: interest: a wall beyond ``max_distance_m`` whose true disparity lies outside
#: the search would otherwise match a repeated structure inside it and land as
#: a phantom obstacle (it halves the phantoms on the rendered workshop).
SEARCH_MAX_DISTANCE_M = 100.0


@dataclass(frozen=True)
class Method:
    """A registered stereo method.

    Attributes
    ----------
    name : str
        The scenario's name.
    views : callable
        ``views(left, pairs: PairSet, **options) -> (d_lr, d_ul, gradients)``.
    defaults : dict
        The method's own options and defaults.
    gated : bool
        ``views`` takes ``min_edge_angle`` (the orientation gate of
        sparse-edge, which must agree with fusion's).
    min_support : int
        Default of the ``min_support`` option: fused pixels with fewer
        pixels of about their depth around them are dropped
        (:func:`~bumperlab.stereo.fusion.support_filter`; 0 = off).
    span_fill_m : float
        Default of the ``span_fill_m`` option: untextured spans up to this
        long between edges of one depth are filled
        (:func:`~bumperlab.stereo.span_fill.span_fill`; 0 = off).
    """

    name: str
    views: Callable
    defaults: dict
    gated: bool = False
    min_support: int = 0
    span_fill_m: float = 0.0


#: name → Method, the names of the scenario file (``sensors[].method``).
METHODS = {
    "sparse-edge": Method("sparse-edge", sparse_edge_views, SPARSE_DEFAULTS, gated=True,
                          min_support=MIN_SUPPORT, span_fill_m=FILL_DEFAULTS["span_fill_m"]),
    "dense": Method("dense", dense_views, DENSE_DEFAULTS),
    "dense-rowcol": Method("dense-rowcol", rowcol_views, {**DENSE_DEFAULTS, "tolerance": 1.0}),
    "poi-ssd": Method("poi-ssd", partial(poi_views, cost="ssd"), POI_DEFAULTS),
    "poi-vnc": Method("poi-vnc", partial(poi_views, cost="vnc"), POI_DEFAULTS),
    "poi-ssd-vnc": Method("poi-ssd-vnc", partial(poi_views, cost="ssd-vnc"), POI_DEFAULTS),
}


def options_from_config(config) -> dict:
    """The stereo options a scenario entry sets (TrinocularConfig / StereoConfig).

    Keys left None in the scenario are omitted, so the method's defaults apply.

    Parameters
    ----------
    config : TrinocularConfig, StereoConfig or None
        Any object; its attributes of those names are read (None = no
        options).

    Returns
    -------
    dict
        Some of ``num_disparities``, ``block_size``, ``uniqueness_ratio``,
        ``min_distance_m``, ``max_distance_m``.
    """
    if config is None:
        return {}
    out = {}
    for key in ("num_disparities", "block_size", "uniqueness_ratio", "min_distance_m",
                "max_distance_m"):
        value = getattr(config, key, None)
        if value is not None:
            out[key] = value
    return out


def pair_ranges(capture: StereoCapture, *, min_distance_m: float, max_distance_m: float,
                num_disparities: int | None = None) -> tuple[tuple, tuple | None]:
    """(min_disparity, num_disparities) of the Left–Right and Up–Left pairs.

    Parameters
    ----------
    capture : StereoCapture
        Its Left camera's ``fx`` / ``fy`` (pixels) and the baselines
        ``baseline_lr_m`` / ``baseline_lu_m`` (metres) set the ranges.
    min_distance_m, max_distance_m : float
        Distances of interest, metres
        (:func:`~bumperlab.stereo.constraints.disparity_range`).
    num_disparities : int, optional
        Replaces both ranges' count (their minimum is kept).

    Returns
    -------
    lr : (int, int)
        The Left–Right range, pixels.
    ul : (int, int) or None
        The Up–Left range; None when the capture has no Up–Left baseline.
    """
    cam = capture.images["left"].camera
    lr = disparity_range(cam.fx, capture.baseline_lr_m, min_distance_m, max_distance_m)
    ul = None
    if capture.baseline_lu_m:
        ul = disparity_range(cam.fy, capture.baseline_lu_m, min_distance_m, max_distance_m)
    if num_disparities is not None:
        lr = (lr[0], int(num_disparities))
        ul = None if ul is None else (ul[0], int(num_disparities))
    return lr, ul


@njit(cache=True)
def limit_depth(rho, min_rho, fb, disparity):
    """Drop the inverse depths below ``min_rho`` (in place) and write the disparities.

    Parameters
    ----------
    rho : (h, w) float32
        1/Z, 1/m, ``nan`` = none; values below ``min_rho`` (beyond the
        distances of interest) become ``nan``.
    min_rho : float32
        1/m; ``-inf`` keeps every value.
    fb : float32
        f·B of the Left–Right pair, pixels·metres.
    disparity : (h, w) float32
        Receives ``rho · fb`` (``nan`` where ``rho`` is), Left–Right pixels.
    """
    # float32 throughout (the compare and the product as NumPy evaluates them
    # on float32 arrays and scalars); one vectorised pass instead of three
    nan = np.float32(np.nan)
    h, w = rho.shape
    for y in range(h):
        for x in range(np.uint64(w)):
            v = rho[y, x]
            v = nan if v < min_rho else v
            rho[y, x] = v
            disparity[y, x] = v * fb


def _check_capture(capture: StereoCapture, pairs: str) -> None:
    if not isinstance(capture, StereoCapture):
        raise InputError(f"match_capture: expected a StereoCapture, got {type(capture).__name__}")
    if pairs not in PAIRS:
        raise InputError(f"match_capture: pairs must be one of {', '.join(PAIRS)}, got {pairs!r}")
    need = {"left"}
    if pairs in ("both", "horizontal"):
        need.add("right")
    if pairs in ("both", "vertical"):
        need.add("up")
    missing = need - set(capture.images)
    if missing:
        raise InputError(f"match_capture: pairs={pairs!r} needs the {', '.join(sorted(missing))} "
                         "image(s), which the capture does not have")
    if "up" in need and not capture.baseline_lu_m:
        raise InputError("match_capture: the Up–Left pair needs baseline_lu_m")
    shapes = {name: img.image.shape for name, img in capture.images.items() if name in need}
    if len(set(shapes.values())) > 1:
        raise InputError(f"match_capture: images of different sizes: {shapes}")
    for name in need:
        img = capture.images[name].image
        if img.dtype != np.uint8 or img.ndim != 2:
            raise InputError(f"match_capture: the {name} image must be 2D uint8, got "
                             f"{img.dtype} {img.shape}")


def refine_fused(fused: FusedDepth, left: np.ndarray, *, focal_px: float, baseline_lr_m: float,
                 right: np.ndarray | None = None, up: np.ndarray | None = None,
                 baseline_ul_m: float = 0.0, focal_ul_px: float | None = None,
                 min_support: int = 0, **fill_options) -> None:
    """The steps after fusion, in place: the depth-support filter, then span filling.

    Parameters
    ----------
    fused : FusedDepth
        Modified: dropped pixels become ``nan``, filled ones get their 1/Z
        and the ``SOURCE_FILL`` bit.
    left, right, up : (h, w) uint8
        The reference and the other views (None = not used).
    focal_px, baseline_lr_m, baseline_ul_m, focal_ul_px : float
        The pairs' geometry (pixels, metres).
    min_support : int
        :func:`~bumperlab.stereo.fusion.support_filter`'s count; 0 = off.
    **fill_options
        :func:`~bumperlab.stereo.span_fill.span_fill`'s options;
        ``span_fill_m`` = 0 (the default here) = off.
    """
    if min_support:
        support_filter(fused, focal_px=focal_px, baseline_m=baseline_lr_m,
                       min_support=int(min_support))
    if fill_options.get("span_fill_m", 0.0) > 0:
        filled = span_fill(fused.inverse_depth, left, focal_px=focal_px, right=right,
                           baseline_lr_m=baseline_lr_m, up=up, baseline_ul_m=baseline_ul_m,
                           focal_ul_px=focal_ul_px, **fill_options)
        merge_fill(filled, fused.inverse_depth, fused.source, SOURCE_FILL)


def match_capture(capture: StereoCapture, *, method: str = "sparse-edge", pairs: str = "both",
                  config=None, options: dict | None = None,
                  post: Callable | None = None) -> StereoResult:
    """Run one stereo method on a capture: disparity maps, fusion, 3D points.

    Parameters
    ----------
    capture : StereoCapture
        Rectified ``left``, ``right`` and (trinocular) ``up`` images.
    method : str
        One of :data:`METHODS`.
    pairs : {"both", "horizontal", "vertical"}
        Left–Right, Up–Left, or both (fused).
    config : TrinocularConfig or StereoConfig, optional
        The scenario entry; its stereo keys become options
        (:func:`options_from_config`).
    options : dict, optional
        More options (override ``config``): ``min_distance_m``,
        ``max_distance_m``, ``search_max_distance_m`` (the matchers search
        out to it, then drop what lies beyond ``max_distance_m``; default
        :data:`SEARCH_MAX_DISTANCE_M`), ``num_disparities``, ``min_edge_angle`` (fusion,
        radians), ``min_support`` (:func:`~bumperlab.stereo.fusion.support_filter`) and the method's own (``METHODS[method].defaults``).
    post : callable, optional
        ``post(result)``, called on the finished result and timed with it
        (``timing_ms["post"]``): the hook for the bumper's floor removal and
        decision in the frame benchmark. Its return value is discarded.

    Returns
    -------
    StereoResult

    Raises
    ------
    InputError
        Unknown method or options, missing images, images of different sizes.
    """
    if method not in METHODS:
        raise InputError(f"match_capture: unknown method {method!r}; one of "
                         f"{', '.join(METHODS)}")
    _check_capture(capture, pairs)
    opts = {**options_from_config(config), **(options or {})}
    t0 = time.perf_counter()
    zmin = opts.pop("min_distance_m", DEFAULT_DISTANCES_M[0])
    zmax = opts.pop("max_distance_m", DEFAULT_DISTANCES_M[1])
    zsearch = max(opts.pop("search_max_distance_m", SEARCH_MAX_DISTANCE_M), zmax)
    lr_range, ul_range = pair_ranges(capture, min_distance_m=zmin, max_distance_m=zsearch,
                                     num_disparities=opts.pop("num_disparities", None))
    fuse_kw = {k: opts.pop(k) for k in ("min_edge_angle",) if k in opts}
    min_support = opts.pop("min_support", METHODS[method].min_support)
    fill_kw = {k: opts.pop(k) for k in FILL_DEFAULTS if k in opts}
    fill_kw.setdefault("span_fill_m", METHODS[method].span_fill_m)
    if METHODS[method].gated:
        opts.update(fuse_kw)
    left = capture.images["left"]
    cam = left.camera
    pair_set = PairSet.from_images(
        right=capture.images["right"].image if pairs in ("both", "horizontal") else None,
        up=capture.images["up"].image if pairs in ("both", "vertical") else None,
        lr_range=lr_range, ul_range=ul_range, focal_lr=cam.fx, focal_ul=cam.fy,
        baseline_lr=capture.baseline_lr_m, baseline_ul=capture.baseline_lu_m)
    d_lr, d_ul, grads = METHODS[method].views(left.image, pair_set, **opts)
    t1 = time.perf_counter()
    fused = fuse(d_lr, d_ul, left=left.image, gradients=grads, **fuse_kw)
    refine_fused(fused, left.image, focal_px=cam.fx, baseline_lr_m=capture.baseline_lr_m,
                 right=pair_set.right and pair_set.right.target,
                 up=pair_set.up and pair_set.up.target,
                 baseline_ul_m=capture.baseline_lu_m or 0.0, focal_ul_px=cam.fy,
                 min_support=int(min_support), **fill_kw)
    # keep the distances of interest only (when the search went beyond them),
    # and the Left–Right disparity of what is kept, in one pass
    disparity = np.empty(fused.inverse_depth.shape, np.float32)
    limit_depth(fused.inverse_depth, np.float32(1.0 / zmax if zsearch > zmax else -np.inf),
                np.float32(cam.fx * capture.baseline_lr_m), disparity)
    t2 = time.perf_counter()
    cloud, p_opt, pixels = triangulate_inverse_depth(fused.inverse_depth, camera=cam,
                                                     T_vehicle_camera=left.T_vehicle_camera)
    t3 = time.perf_counter()
    timing = {"match": (t1 - t0) * 1e3, "fuse": (t2 - t1) * 1e3, "triangulate": (t3 - t2) * 1e3}
    result = StereoResult(method, pairs, d_lr, d_ul, fused.inverse_depth, disparity,
                          fused.source, cloud, p_opt, pixels, timing)
    if post is not None:
        t4 = time.perf_counter()
        post(result)
        timing["post"] = (time.perf_counter() - t4) * 1e3
    timing["total"] = sum(v for k, v in timing.items() if k != "total")
    return result
