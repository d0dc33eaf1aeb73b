"""One interface to every stereo method: a capture in, a :class:`StereoResult` out.

:func:`match_capture` runs a registered method (:data:`METHODS`, the names of
:data:`bumperlab.registry.STEREO_METHODS`) on the Left–Right and/or Up–Left
pairs of a :class:`~bumperlab.sensors.base.StereoCapture`, fuses the two maps
(:mod:`~bumperlab.stereo.fusion`), applies the method's steps after fusion
(:func:`refine_fused`) and triangulates the result into the vehicle frame
(:mod:`~bumperlab.stereo.triangulation`). :func:`match_pair` runs a method on
one rectified pair (the stereo-eval datasets).

Options
-------
Every method takes the scenario's stereo keys (:func:`options_from_config`):
``num_disparities``, ``block_size`` and ``uniqueness_ratio`` (None = the
method's default), and ``min_distance_m`` / ``max_distance_m``, the
distances of interest that set each pair's disparity range
(:func:`~bumperlab.stereo.constraints.disparity_range`; ``num_disparities``,
when given, replaces the range's count). Method-specific options go in
``options`` (see each method's ``defaults``).
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
from numba import njit

from bumperlab.registry import STEREO_METHODS
from bumperlab.scenario.fields import SEARCH_MAX_DISTANCE_M as _SEARCH_MAX_DISTANCE_M
from bumperlab.sensors.base import StereoCapture
from bumperlab.stereo.constants import PAIRS, SOURCE_FILL
from bumperlab.stereo.constraints import disparity_range
from bumperlab.stereo.fusion import fuse, support_filter
from bumperlab.stereo.registry import Method, get_method
from bumperlab.stereo.span_fill import DEFAULTS as FILL_DEFAULTS
from bumperlab.stereo.span_fill import merge_fill, span_fill
from bumperlab.stereo.triangulation import triangulate_inverse_depth
from bumperlab.stereo.types import FusedDepth, PairSet, StereoResult

#: name → :class:`~bumperlab.stereo.registry.Method`: the registry of
#: stereo methods (:data:`bumperlab.registry.STEREO_METHODS`), loaded on use.
METHODS = STEREO_METHODS

#: Distances of interest when neither config nor options give them, metres.
DEFAULT_DISTANCES_M = (1.0, 10.0)
#: The matchers search out to this distance, metres, then keep the distances
#: of interest (:data:`bumperlab.scenario.fields.SEARCH_MAX_DISTANCE_M`).
SEARCH_MAX_DISTANCE_M = _SEARCH_MAX_DISTANCE_M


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
    # API misuse, not a user's input: the scenario and the sensors make captures
    if not isinstance(capture, StereoCapture):
        raise TypeError(f"match_capture: expected a StereoCapture, got {type(capture).__name__}")
    if pairs not in PAIRS:
        raise ValueError(f"match_capture: pairs must be one of {', '.join(PAIRS)}, got {pairs!r}")
    need = {"left"}
    if pairs in ("both", "horizontal"):
        need.add("right")
    if pairs in ("both", "vertical"):
        need.add("up")
    missing = need - set(capture.images)
    if missing:
        raise ValueError(f"match_capture: pairs={pairs!r} needs the {', '.join(sorted(missing))} "
                         "image(s), which the capture does not have")
    if "up" in need and not capture.baseline_lu_m:
        raise ValueError("match_capture: the Up–Left pair needs baseline_lu_m")
    shapes = {name: img.image.shape for name, img in capture.images.items() if name in need}
    if len(set(shapes.values())) > 1:
        raise ValueError(f"match_capture: images of different sizes: {shapes}")
    for name in need:
        img = capture.images[name].image
        if img.dtype != np.uint8 or img.ndim != 2:
            raise TypeError(f"match_capture: the {name} image must be 2D uint8, got "
                            f"{img.dtype} {img.shape}")


def method_options(m: Method, options: dict) -> tuple[dict, dict, int, dict]:
    """Split options into the method's, fusion's, the support filter's and span filling's.

    Parameters
    ----------
    m : Method
        The method (its defaults of ``min_support`` and ``span_fill_m``).
    options : dict
        Without the distances and ``num_disparities`` (taken before).

    Returns
    -------
    method_options, fuse_options : dict
        ``fuse_options`` holds ``min_edge_angle`` if given (also passed to
        a ``gated`` method).
    min_support : int
    fill_options : dict
        :func:`~bumperlab.stereo.span_fill.span_fill`'s, with ``span_fill_m``.
    """
    opts = dict(options)
    fuse_kw = {k: opts.pop(k) for k in ("min_edge_angle",) if k in opts}
    min_support = int(opts.pop("min_support", m.min_support))
    fill_kw = {k: opts.pop(k) for k in FILL_DEFAULTS if k in opts}
    fill_kw.setdefault("span_fill_m", m.span_fill_m)
    if m.gated:
        opts.update(fuse_kw)
    return opts, fuse_kw, min_support, fill_kw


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
        A name of :data:`METHODS`.
    pairs : {"both", "horizontal", "vertical"}
        Left–Right, Up–Left, or both (fused).
    config : TrinocularConfig or StereoConfig, optional
        The scenario entry; its stereo keys become options
        (:func:`options_from_config`).
    options : dict, optional
        More options (override ``config``): ``min_distance_m``,
        ``max_distance_m``, ``search_max_distance_m`` (the matchers search
        out to it, then drop what lies beyond ``max_distance_m``; default
        :data:`SEARCH_MAX_DISTANCE_M`), ``num_disparities``,
        ``min_edge_angle`` (fusion, radians), ``min_support``, span filling's
        (:func:`method_options`) and the method's own (its ``defaults``).
    post : callable, optional
        ``post(result)``, called on the finished result and timed with it
        (``timing_ms["post"]``): the hook for the bumper's floor removal and
        decision in the frame benchmark. Its return value is discarded.

    Returns
    -------
    StereoResult

    Raises
    ------
    ValueError, TypeError
        Unknown method or options, missing images, images of different sizes
        (misuse of the API: a scenario's values are checked when it is read).
    """
    m = get_method(method)
    _check_capture(capture, pairs)
    opts = {**options_from_config(config), **(options or {})}
    t0 = time.perf_counter()
    zmin = opts.pop("min_distance_m", DEFAULT_DISTANCES_M[0])
    zmax = opts.pop("max_distance_m", DEFAULT_DISTANCES_M[1])
    zsearch = max(opts.pop("search_max_distance_m", SEARCH_MAX_DISTANCE_M), zmax)
    lr_range, ul_range = pair_ranges(capture, min_distance_m=zmin, max_distance_m=zsearch,
                                     num_disparities=opts.pop("num_disparities", None))
    opts, fuse_kw, min_support, fill_kw = method_options(m, opts)
    left = capture.images["left"]
    cam = left.camera
    pair_set = PairSet.from_images(
        right=capture.images["right"].image if pairs in ("both", "horizontal") else None,
        up=capture.images["up"].image if pairs in ("both", "vertical") else None,
        lr_range=lr_range, ul_range=ul_range, focal_lr=cam.fx, focal_ul=cam.fy,
        baseline_lr=capture.baseline_lr_m, baseline_ul=capture.baseline_lu_m)
    d_lr, d_ul, grads = m.views(left.image, pair_set, **opts)
    t1 = time.perf_counter()
    fused = fuse(d_lr, d_ul, left=left.image, gradients=grads, **fuse_kw)
    refine_fused(fused, left.image, focal_px=cam.fx, baseline_lr_m=capture.baseline_lr_m,
                 right=pair_set.right and pair_set.right.target,
                 up=pair_set.up and pair_set.up.target,
                 baseline_ul_m=capture.baseline_lu_m or 0.0, focal_ul_px=cam.fy,
                 min_support=min_support, **fill_kw)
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


def match_pair(method: str, left: np.ndarray, right: np.ndarray, *, min_disparity: int,
               num_disparities: int, focal_px: float | None = None,
               baseline_m: float | None = None, **options) -> np.ndarray:
    """Run one stereo method on one rectified Left–Right pair (a dataset's pair).

    The method's steps after matching run as in :func:`match_capture`: the
    support filter and span filling (which need ``focal_px`` and
    ``baseline_m``) where the method uses them.

    Parameters
    ----------
    method : str
        A name of :data:`METHODS`.
    left, right : (h, w) uint8
        The reference and the target (match of (y, x) at (y, x − d)).
    min_disparity, num_disparities : int
        The range searched, pixels.
    focal_px, baseline_m : float, optional
        Pixels and metres (span filling measures spans in metres).
    **options
        As :func:`match_capture`'s ``options`` (no distances).

    Returns
    -------
    (h, w) float32
        Disparity, pixels; ``nan`` = none.
    """
    m = get_method(method)
    opts, fuse_kw, min_support, fill_kw = method_options(m, options)
    pair_set = PairSet.from_images(right=right, lr_range=(min_disparity, num_disparities),
                                   focal_lr=focal_px, baseline_lr=baseline_m)
    d_lr, _, _ = m.views(left, pair_set, **opts)
    if not (min_support or fill_kw["span_fill_m"] > 0):
        return d_lr.disparity
    fused = fuse(d_lr, None, **fuse_kw)
    refine_fused(fused, left, focal_px=focal_px, baseline_lr_m=baseline_m, right=right,
                 min_support=min_support, **fill_kw)
    return fused.inverse_depth * np.float32(focal_px * baseline_m)
