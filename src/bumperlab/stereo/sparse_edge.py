"""Sparse edge stereo (SPEC §4.3, Papers II–IV): the virtual bumper's method.

Per image: smoothing, Sobel gradients, Canny edges and their dilation
(:mod:`~bumperlab.stereo.edges`). Then a small-window cost (AD-Census by
default, :mod:`~bumperlab.stereo.census`) on the reference's dilated edge
pixels only, under the three constraints of
:mod:`~bumperlab.stereo.constraints` (epipolar range, uniqueness,
left–right), with the running-sum window kernel of
:mod:`~bumperlab.stereo.window` (columns no edge window touches are never
computed). The Left–Right pair searches along rows, the Up–Left pair along
columns (:mod:`~bumperlab.stereo.pairs`); Left is the reference of both, so
the two maps share a grid and fuse by the gradient orientation of Left
(:mod:`~bumperlab.stereo.fusion`). Pixels that uniqueness left undecided
take the candidate their edge agrees with (:mod:`~bumperlab.stereo.propagate`);
with both pairs, every match must also fit the third image
(:mod:`~bumperlab.stereo.third_view`).

:data:`DEFAULTS` are one set for the bumper on rendered rig scenes and for
the Middlebury Motorcycle evaluation alike (no per-dataset tuning); why each
value was chosen, with the figures measured for it and for its alternatives,
is in ``docs/decisions/011-sparse-edge-defaults.md``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from bumperlab.stereo.costs import kernel_features
from bumperlab.stereo.edges import (DILATION_SHAPES, EDGE_DEFAULTS, GATE_DEFAULTS, EdgeMap,
                                    edge_map, pair_masks, target_image)
from bumperlab.stereo.fusion import MIN_EDGE_ANGLE, MIN_SUPPORT
from bumperlab.stereo.masked import check_match_options, features_for, match_masked
from bumperlab.stereo.pairs import check_pair, to_working
from bumperlab.stereo.propagate import propagate_along_edges
from bumperlab.stereo.registry import Method
from bumperlab.stereo.span_fill import DEFAULTS as FILL_DEFAULTS
from bumperlab.stereo.third_view import max_window_cost, verify_third_view
from bumperlab.stereo.types import DisparityMap, PairSet

__all__ = ["DEFAULTS", "DILATION_SHAPES", "METHOD", "EdgeMap", "edge_map", "match_edges",
           "max_window_cost", "pair_masks", "sparse_edge", "sparse_edge_views",
           "split_options", "target_image", "verify_third_view"]

#: Defaults of :func:`sparse_edge` (the bumper's and the evaluation's).
DEFAULTS = dict(block_size=5, cost="ad-census", census_window=5, census_pattern="sparse",
                prefilter="none", uniqueness_ratio=0.2, lr_tolerance=1, subpixel=True,
                **EDGE_DEFAULTS, orientation_gate=True, gate_angle=GATE_DEFAULTS["gate_angle"],
                dilation_shape=GATE_DEFAULTS["dilation_shape"], third_view_max=0.28,
                propagate=True)
_EDGE_KEYS = tuple(EDGE_DEFAULTS)
_MATCH_KEYS = ("block_size", "cost", "census_window", "census_pattern", "prefilter",
               "uniqueness_ratio", "lr_tolerance", "subpixel")


def match_edges(ref: EdgeMap, tgt: np.ndarray, *, axis: str = "horizontal", min_disparity: int,
                num_disparities: int, block_size: int = DEFAULTS["block_size"],
                cost: str = DEFAULTS["cost"], census_window: int = DEFAULTS["census_window"],
                census_pattern: str = DEFAULTS["census_pattern"],
                prefilter: str = DEFAULTS["prefilter"],
                uniqueness_ratio: float = DEFAULTS["uniqueness_ratio"],
                lr_tolerance: int = DEFAULTS["lr_tolerance"], subpixel: bool = DEFAULTS["subpixel"],
                focal_px: float | None = None, baseline_m: float | None = None,
                ref_features=None, tgt_features=None,
                edge_mask: np.ndarray | None = None) -> DisparityMap:
    """Match the dilated edge pixels of a prepared reference (:func:`edge_map`).

    Parameters
    ----------
    ref : EdgeMap
        Reference (Left): its dilated edges are the pixels matched.
    tgt : (h, w) uint8
        Target (Right, or Up for ``axis="vertical"``), smoothed like ``ref``
        (:func:`target_image`); every pixel of it is a candidate.
    axis : {"horizontal", "vertical"}
        Horizontal: the target's match of (y, x) is at (y, x − d). Vertical
        (Up above Left): at (y + d, x).
    min_disparity, num_disparities : int
        The searched range (:func:`~bumperlab.stereo.constraints.disparity_range`).
    block_size : int
        Odd window side, pixels.
    cost : {"sad", "census", "ad-census"}
        The window cost (:mod:`~bumperlab.stereo.costs`).
    census_window, census_pattern : {3, 5}, {"full", "sparse"}
        The census neighbourhood (:func:`~bumperlab.stereo.census.census_offsets`).
    prefilter : {"none", "xsobel", "normalized"}
        Applied along the search axis before the cost.
    uniqueness_ratio, lr_tolerance, subpixel : float, int, bool
        Least (C2 − C1)/C1 (a fraction); left–right tolerance, px (< 0 = off);
        the sub-pixel parabola.
    focal_px, baseline_m : float, optional
        Stored in the map for depth.
    ref_features, tgt_features : array, optional
        :func:`features_for` of ``ref.image`` / ``tgt`` to reuse.
    edge_mask : (h, w) bool, optional
        The full dilated edge map when ``ref.mask`` is a gated part of it
        (the rest is marked ``ORIENTATION``).

    Returns
    -------
    DisparityMap
        Pixels off the dilated edges carry ``NO_EDGE``; with the
        ``candidates`` of the pixels rejected by uniqueness (for
        :func:`~bumperlab.stereo.propagate.propagate_along_edges`).
    """
    check_match_options("sparse-edge", block_size=block_size, cost=cost,
                        census_window=census_window, census_pattern=census_pattern,
                        uniqueness_ratio=uniqueness_ratio, lr_tolerance=lr_tolerance,
                        prefilter=prefilter)
    return match_masked(ref.image, tgt, ref.mask, axis=axis, min_disparity=min_disparity,
                        num_disparities=num_disparities, block_size=block_size, cost=cost,
                        census_window=census_window, census_pattern=census_pattern,
                        prefilter=prefilter,
                        uniqueness_ratio=uniqueness_ratio, lr_tolerance=lr_tolerance,
                        subpixel=subpixel, focal_px=focal_px, baseline_m=baseline_m,
                        ref_features=ref_features, tgt_features=tgt_features,
                        edge_mask=edge_mask, candidates=True)


def split_options(options: dict, name: str = "sparse-edge") -> tuple[dict, dict]:
    """Split keyword options into :func:`edge_map`'s and :func:`match_edges`'.

    Parameters
    ----------
    options : dict
        Any keys of :data:`DEFAULTS`.
    name : str
        The method's name, for the message.

    Returns
    -------
    edge_options : dict
        ``smoothing_sigma``, ``canny_low``, ``canny_high``, ``dilation``.
    match_options : dict
        ``block_size``, ``cost``, ``census_window``, ``census_pattern``,
        ``prefilter``, ``uniqueness_ratio``, ``lr_tolerance``, ``subpixel``.
        Both with :data:`DEFAULTS` filled in; the gate, third-view and
        propagation keys are in neither.

    Raises
    ------
    ValueError
        A key not in :data:`DEFAULTS`.
    """
    unknown = set(options) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"{name}: unknown option(s) {', '.join(sorted(unknown))}; "
                         f"known: {', '.join(DEFAULTS)}")
    full = {**DEFAULTS, **options}
    return ({k: full[k] for k in _EDGE_KEYS}, {k: full[k] for k in _MATCH_KEYS})


def sparse_edge(ref: np.ndarray, tgt: np.ndarray, *, axis: str = "horizontal",
                min_disparity: int, num_disparities: int, focal_px: float | None = None,
                baseline_m: float | None = None, **options) -> DisparityMap:
    """Sparse edge stereo on one rectified pair.

    Parameters
    ----------
    ref, tgt : (h, w) uint8
        Reference (Left) and target (Right; Up for ``axis="vertical"``).
    axis : {"horizontal", "vertical"}
    min_disparity, num_disparities : int
    focal_px, baseline_m : float, optional
        Stored in the map for depth.
    **options
        Any of :data:`DEFAULTS` (see :func:`edge_map` and :func:`match_edges`).

    Returns
    -------
    DisparityMap

    Examples
    --------
    >>> from bumperlab.stereo.synthetic import planted_pair
    >>> left, right, truth = planted_pair((60, 80), disparity=6, seed=1)
    >>> dm = sparse_edge(left, right, min_disparity=0, num_disparities=16)
    >>> bool(abs(np.nanmedian(dm.disparity) - 6) < 0.25)
    True
    """
    check_pair(ref, tgt, "sparse-edge")
    e, m = split_options(options)  # (the both-pair options are ignored here)
    ref_e, tgt_img = edge_map(ref, **e), target_image(tgt, **e)
    dm = match_edges(ref_e, tgt_img, axis=axis, min_disparity=min_disparity,
                     num_disparities=num_disparities, focal_px=focal_px,
                     baseline_m=baseline_m, **m)
    if options.get("propagate", DEFAULTS["propagate"]):
        propagate_along_edges(dm.disparity, dm.invalid, dm.candidates, axis=axis)
    return dm


def sparse_edge_views(left: np.ndarray, pairs: PairSet, *,
                      min_edge_angle: float = MIN_EDGE_ANGLE, **options):
    """Both pairs of a trinocular set, Left prepared once.

    With both pairs and ``orientation_gate`` (default), each pair matches
    only the edge pixels whose orientation suits it (:func:`pair_masks`, at
    ``gate_angle``, dilated by ``dilation_shape``): the values fusion would
    drop or weigh by less than sin²(gate_angle) are never computed. This
    saves a third of the matching and replaces the formula's small
    contribution of the ill-posed pair on those edges by the well-posed
    pair's value alone.

    Parameters
    ----------
    left : (h, w) uint8
    pairs : PairSet
        The Right and/or Up targets with their ranges and calibration.
    min_edge_angle : float
        Radians, fusion's tolerance: the orientation gate's when
        ``gate_angle`` is None.
    **options
        Any of :data:`DEFAULTS`.

    Returns
    -------
    d_lr, d_ul : DisparityMap or None
    gradients : (gx, gy)
        Left's Sobel derivatives (for the fusion's orientation).
    """
    gate = options.pop("orientation_gate", DEFAULTS["orientation_gate"])
    gate_angle = options.pop("gate_angle", DEFAULTS["gate_angle"])
    dilation_shape = options.pop("dilation_shape", DEFAULTS["dilation_shape"])
    third_max = options.pop("third_view_max", DEFAULTS["third_view_max"])
    propagate = options.pop("propagate", DEFAULTS["propagate"])
    e, m = split_options(options)
    check_match_options("sparse-edge", **m)
    left_e = edge_map(left, **e)
    refs = {"right": left_e, "up": left_e}
    if gate and pairs.both:
        lr_mask, ul_mask = pair_masks(left_e, min_edge_angle if gate_angle is None else gate_angle,
                                      dilation=e["dilation"], dilation_shape=dilation_shape)
        refs = {"right": replace(left_e, mask=lr_mask), "up": replace(left_e, mask=ul_mask)}
    feat = dict(cost=m["cost"], census_window=m["census_window"],
                census_pattern=m["census_pattern"], prefilter=m["prefilter"])
    shared = (kernel_features(left_e.image, m["cost"], census_window=m["census_window"],
                              census_pattern=m["census_pattern"])
              if m["prefilter"] == "none" else None)

    def left_features(axis):
        if shared is None:
            return features_for(left_e.image, axis=axis, **feat)
        return to_working(shared, axis)

    check = (third_max is not None and pairs.both
             and None not in (pairs.right.focal_px, pairs.up.focal_px,
                              pairs.right.baseline_m, pairs.up.baseline_m))
    targets = {p.name: target_image(p.target, **e) for p in pairs.each()}
    # the targets' own features (image grid), shared by matching and the check
    tgt_grid = {name: kernel_features(t, m["cost"], census_window=m["census_window"],
                                      census_pattern=m["census_pattern"])
                for name, t in targets.items()} if check else {}

    def target_features(name, axis):
        if name in tgt_grid and m["prefilter"] == "none":
            return to_working(tgt_grid[name], axis)
        return None

    maps = {p.name: match_edges(refs[p.name], targets[p.name], **p.match_kwargs(),
                                ref_features=left_features(p.axis),
                                tgt_features=target_features(p.name, p.axis),
                                edge_mask=left_e.mask, **m)
            for p in pairs.each()}
    if propagate:
        for dm in maps.values():
            propagate_along_edges(dm.disparity, dm.invalid, dm.candidates, axis=dm.axis)
    d_lr, d_ul = maps.get("right"), maps.get("up")
    if check:
        verify_third_view(d_lr, d_ul, left_e.image, targets["right"], targets["up"],
                          left_grid=shared, right_grid=tgt_grid["right"],
                          up_grid=tgt_grid["up"], max_fraction=third_max, **m)
    return d_lr, d_ul, (left_e.gx, left_e.gy)


#: The method registered as ``sparse-edge`` (:data:`bumperlab.registry.STEREO_METHODS`).
METHOD = Method(sparse_edge_views, DEFAULTS, gated=True, min_support=MIN_SUPPORT,
                span_fill_m=FILL_DEFAULTS["span_fill_m"])
