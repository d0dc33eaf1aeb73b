"""Sparse edge stereo (SPEC §4.3, Papers II–IV): the virtual bumper's method.

Per image: Gaussian smoothing, 3x3 Sobel gradients (``cv2.Sobel``), a Canny
edge map from those gradients (``cv2.Canny``'s gradient overload, so both
share one Sobel), and a dilation of the edges (3x3; with both pairs, each
pair's share across its edges only, :func:`pair_masks`). Then a small-window cost
(census + Hamming, or the thesis' SAD) on the reference's dilated edge pixels
only, under the three constraints of :mod:`~bumperlab.stereo.constraints`
(epipolar range, uniqueness, left–right), with the window kernel of
:mod:`~bumperlab.stereo.costs` (running sums; columns no edge window touches
are never computed). The Left–Right pair searches along rows, the Up–Left pair
along columns (:mod:`~bumperlab.stereo.pairs`); Left is the reference of both,
so the two maps share a grid and fuse by the gradient orientation of Left
(:mod:`~bumperlab.stereo.fusion`).

Defaults and why
----------------
One set for the bumper on rendered rig scenes and for the Middlebury
Motorcycle evaluation alike (no per-dataset tuning). Figures below: bad2 on
Motorcycle (StereoBM: 0.069), and on five rendered paper4 scenes (workshop
3 and 5 m, corridor 5 m, basement 7 m, open hall 5 m) the share of points
more than 1 px off the true disparity and the points within 1 px on the
rig items A–J.

``block_size=5``
    The thesis used 3x3 ("a small window is necessary if thin obstacles
    should be located"). A 5x5 window still resolves a 13 mm cable at
    1–10 m (0.65–6.5 px at f = 500 px): the matched pixels are the cable's
    *edges*, and the window's background half agrees between the views.
    3x3 raised Motorcycle's bad2 from 0.059 to 0.091 and, on the rig scenes,
    the bad share from 0.45 to 0.59 while finding fewer item points.
``cost="ad-census"``, ``census_window=5``, ``census_pattern="sparse"``
    Census compares the order of grey values, blind to the gain, offset and
    vignetting differences between cameras; SAD (with StereoBM's xsobel
    prefilter) had bad2 0.115 on Motorcycle. The sparse 5x5 pattern (the 8
    corner and edge-centre neighbours) keeps 8-bit codes, as fast as a 3x3
    census, but found a quarter more item points on the rig scenes than 3x3.
    Census alone, though, sees every dark bar in front of a bright wall alike:
    on the test rig (frame bars, uprights, the standards' cylinder and plate)
    its winner among them was chance, and uniqueness rejected most of the
    edges of items B and C. AD-Census (:func:`~bumperlab.stereo.costs.ad_census_transform`,
    Mei et al. 2011) adds the grey-level difference in steps of 11, at most
    24 per pixel: mean TPR over the demo's 3 and 5 m scenes went from
    A .68 B .48 C .40 D .91 E .87 F .73 to A .89 B .88 C .78 D .95 E .99 F .91,
    at FPR <= 0.02, no phantom in 12 empty scenes (4 environments x 3 seeds,
    with the third view judged on the census bits only, see
    :func:`verify_third_view`), Motorcycle bad2 0.062 at density 0.50
    (census: 0.059 at 0.49; StereoBM 0.069 at 0.79).
``smoothing_sigma=0.5``
    "Rectify and smooth" with a light Gaussian: the rendered cameras already
    average 4 rays per pixel and Middlebury's images are area-downsampled.
    σ = 1 blurred thin items into the wall (Motorcycle bad2 0.088); σ = 0
    found a sixth fewer item points.
``canny_low=50``, ``canny_high=145``
    On the L2 norm of the 3x3 Sobel (about 4x the grey step across an edge):
    a 36-level step starts an edge, a 12-level one continues it, camera noise
    (σ ≈ 1–3 grey levels) rarely does. 20/60 gave 1.6x the points on the rig
    scenes, mostly wall noise (bad share 0.54), for 3 % more item points and
    twice the time. 40/120 (the earlier default) found the demo's items at 3
    and 5 m alike (at 7 m within 0.03) with a sixth more edge pixels (about
    1.5 ms a trinocular frame); Motorcycle bad2 0.066 at density 0.51
    against 0.067 at 0.48 now. Beyond: ``canny_low`` 55 or 60 made a 24-point phantom in
    one of the 12 empty scenes (the corridor's ceiling corners on the top
    image rows), ``canny_high`` 150 lost items at 7 m (A 0.66 → 0.34,
    B 1.00 → 0.84).
``uniqueness_ratio=0.2``
    Eq. 2.5's threshold (a fraction; OpenCV's 20 %): rejects repeated
    texture (brick, tiles) and edges along the search axis; 0.1 raised
    Motorcycle's bad2 to 0.072.
``lr_tolerance=1``
    OpenCV's ``disp12MaxDiff``.
``dilation=3``
    The thesis' 3x3 structuring element.
``orientation_gate=True``, ``gate_angle=π/4``
    With both pairs, each matches only the edge pixels whose orientation
    suits it (:func:`pair_masks`): a third less work, the same fused map up
    to the small weight fusion gives the ill-posed pair there. Split at 45°,
    every edge pixel goes to one pair (``None``: fusion's
    ``min_edge_angle``, 30°, sends the 30–60° diagonals to both, where
    fusion cross-checks them): 8 % fewer pixels to match for the same demo
    rates at 3 and 5 m.
``dilation_shape="across"``
    With the gate, each pair's edge pixels are dilated across the edges
    they match only (1 x ``dilation`` for Left–Right's near-vertical edges,
    ``dilation`` x 1 for Up–Left's): a square element adds, along an edge,
    pixels its neighbours on the edge already cover, and at its ends
    windows on no edge. A fifth fewer matched pixels; demo TPR unchanged at
    3 m and within 0.04 at 5 m (F 0.91 → 0.87). Keeping one neighbour only
    (the stronger side of the step) lost item C at 5 m (0.83 → 0.66).
``propagate=True``
    Pixels that uniqueness left undecided between two candidates take the
    one the decided pixels of their edge agree with, above and below the
    gap (:mod:`~bumperlab.stereo.propagate`). Like bars on the same rows
    (the standards' cylinder B and plate C, the frame's uprights) made most
    of C's edge undecided: mean TPR of item C on the demo's 5 m scenes went
    from 0.70 to 0.86 (every item A–F >= 0.86 at 3 and 5 m, FPR <= 0.06),
    with 12 of 12 empty scenes still CLEAR and Motorcycle bad2 0.066 at
    density 0.51 (without: 0.062 at 0.50). About 1 ms a frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np

from bumperlab.errors import InputError
from bumperlab.stereo.constants import FILTERED
from bumperlab.stereo.costs import census_part, kernel_features, per_pixel_max, third_view_check
from bumperlab.stereo.masked import check_match_options, features_for, match_masked
from bumperlab.stereo.fusion import MIN_EDGE_ANGLE
from bumperlab.stereo.pairs import check_pair, to_working
from bumperlab.stereo.propagate import propagate_along_edges
from bumperlab.stereo.preprocess import mask_words, orientation_gate, smooth, sobel_gradients
from bumperlab.stereo.types import DisparityMap, PairSet

#: Defaults of :func:`sparse_edge` (the bumper's and the evaluation's).
DEFAULTS = dict(block_size=5, cost="ad-census", census_window=5, census_pattern="sparse",
                prefilter="none", uniqueness_ratio=0.2, lr_tolerance=1, subpixel=True,
                smoothing_sigma=0.5, canny_low=50.0, canny_high=145.0, dilation=3,
                orientation_gate=True, gate_angle=math.pi / 4, dilation_shape="across",
                third_view_max=0.28, propagate=True)
_EDGE_KEYS = ("smoothing_sigma", "canny_low", "canny_high", "dilation")
#: Shapes of the pairs' dilation (:func:`pair_masks`).
DILATION_SHAPES = ("square", "across")
_MATCH_KEYS = ("block_size", "cost", "census_window", "census_pattern", "prefilter",
               "uniqueness_ratio", "lr_tolerance", "subpixel")


@dataclass(frozen=True)
class EdgeMap:
    """Edges of one smoothed image.

    Attributes
    ----------
    image : (h, w) uint8
        The smoothed image the edges were found in (what is matched).
    edges : (h, w) bool
        Canny edges.
    mask : (h, w) bool
        The edges dilated with a square element (the pixels that are matched).
    gx, gy : (h, w) int16
        3x3 Sobel derivatives of ``image`` along x and y (for the orientation).
    """

    image: np.ndarray
    edges: np.ndarray
    mask: np.ndarray
    gx: np.ndarray
    gy: np.ndarray


def edge_map(image: np.ndarray, *, smoothing_sigma: float = DEFAULTS["smoothing_sigma"],
             canny_low: float = DEFAULTS["canny_low"], canny_high: float = DEFAULTS["canny_high"],
             dilation: int = DEFAULTS["dilation"]) -> EdgeMap:
    """Smooth, find Canny edges, dilate.

    Parameters
    ----------
    image : (h, w) uint8
    smoothing_sigma : float
        Gaussian σ in pixels (0 = none).
    canny_low, canny_high : float
        Canny hysteresis thresholds on the L2 norm of the 3x3 Sobel gradient.
    dilation : int
        Side of the square structuring element (1 = no dilation; thesis 3).

    Returns
    -------
    EdgeMap
    """
    if not isinstance(image, np.ndarray) or image.ndim != 2 or image.dtype != np.uint8:
        raise InputError("edge_map: the image must be a 2D uint8 array")
    if not 0 <= canny_low <= canny_high:
        raise InputError(f"edge_map: need 0 <= canny_low <= canny_high, got {canny_low}, "
                         f"{canny_high}")
    if dilation < 1:
        raise InputError(f"edge_map: dilation must be >= 1, got {dilation}")
    img = smooth(image, smoothing_sigma)
    gx, gy = sobel_gradients(img)
    edges = cv2.Canny(gx, gy, float(canny_low), float(canny_high), L2gradient=True)
    mask = edges if dilation == 1 else cv2.dilate(edges, np.ones((dilation, dilation), np.uint8))
    return EdgeMap(img, edges > 0, mask > 0, gx, gy)


def target_image(image: np.ndarray, *, smoothing_sigma: float = DEFAULTS["smoothing_sigma"],
                 **_) -> np.ndarray:
    """A target image prepared like the reference (smoothed; its edges are not needed).

    Parameters
    ----------
    image : (h, w) uint8
    smoothing_sigma : float
        Gaussian σ, pixels (0 = none), as for :func:`edge_map`.
    **_
        :func:`edge_map`'s other options, ignored.

    Returns
    -------
    (h, w) uint8
    """
    if not isinstance(image, np.ndarray) or image.ndim != 2 or image.dtype != np.uint8:
        raise InputError("sparse-edge: the target image must be a 2D uint8 array")
    return smooth(image, smoothing_sigma)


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
    census_window : {3, 5}
        Census neighbourhood, for ``cost="census"`` or ``"ad-census"``.
    census_pattern : {"full", "sparse"}
        Every pixel of the neighbourhood, or its 8 border anchors
        (:func:`~bumperlab.stereo.costs.census_offsets`).
    prefilter : {"none", "xsobel", "normalized"}
        Applied along the search axis before the cost.
    uniqueness_ratio : float
        Reject when (C2 − C1)/C1 is below it (a fraction).
    lr_tolerance : int
        Left–right check tolerance, px (< 0 = off).
    subpixel : bool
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
    InputError
        A key not in :data:`DEFAULTS`.
    """
    unknown = set(options) - set(DEFAULTS)
    if unknown:
        raise InputError(f"{name}: unknown option(s) {', '.join(sorted(unknown))}; "
                         f"known: {', '.join(DEFAULTS)}")
    full = {**DEFAULTS, **options}
    return ({k: full[k] for k in _EDGE_KEYS}, {k: full[k] for k in _MATCH_KEYS})


def pair_masks(edges: EdgeMap, min_edge_angle: float, *,
               dilation: int = DEFAULTS["dilation"],
               dilation_shape: str = DEFAULTS["dilation_shape"]) -> tuple[np.ndarray, np.ndarray]:
    """The orientation gate: which edge pixels each pair matches.

    Left–Right takes the Canny edge pixels whose edge lies at least
    ``min_edge_angle`` from horizontal, Up–Left those at least that far from
    vertical (below π/4 the rule fusion applies to single-pair values,
    :mod:`~bumperlab.stereo.fusion`, and diagonal edges go to both; at π/4
    each pixel goes to one), judged by the pixel's own Sobel gradient
    (strong on an edge pixel); each set is then dilated.

    Parameters
    ----------
    edges : EdgeMap
    min_edge_angle : float
        Radians, in [0, π/4].
    dilation : int
        Side of the structuring element (1 = none).
    dilation_shape : {"square", "across"}
        ``"square"``: like the edge map (together the sets make up
        ``edges.mask``); ``"across"``: across each pair's edges only, a row
        of ``dilation`` pixels for Left–Right, a column for Up–Left.

    Returns
    -------
    lr_mask, ul_mask : (h, w) bool
    """
    if dilation_shape not in DILATION_SHAPES:
        raise InputError(f"sparse-edge: dilation_shape must be one of {', '.join(DILATION_SHAPES)}, "
                         f"got {dilation_shape!r}")
    if not 0 <= min_edge_angle <= math.pi / 4:
        raise InputError(f"sparse-edge: the gate angle must be in [0, π/4] radians, got "
                         f"{min_edge_angle}")
    lr = np.zeros(edges.edges.shape, np.uint8)
    ul = np.zeros(edges.edges.shape, np.uint8)
    orientation_gate(edges.gx, edges.gy, mask_words(edges.edges)[1], 0,
                     float(np.sin(min_edge_angle) ** 2), lr, ul)
    if dilation > 1:
        if dilation_shape == "across":
            lr = cv2.dilate(lr, np.ones((1, dilation), np.uint8))
            ul = cv2.dilate(ul, np.ones((dilation, 1), np.uint8))
        else:
            k = np.ones((dilation, dilation), np.uint8)
            lr, ul = cv2.dilate(lr, k), cv2.dilate(ul, k)
    # the gate writes 0/1 and a dilation keeps them: already bool bytes
    return lr.view(bool), ul.view(bool)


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


def max_window_cost(block_size: int, cost: str, census_window: int, census_pattern: str) -> int:
    """The largest window cost of a cost type.

    Parameters
    ----------
    block_size : int
        Window side, pixels.
    cost, census_window, census_pattern
        As in :func:`~bumperlab.stereo.costs.per_pixel_max`.

    Returns
    -------
    int
        ``block_size² · per_pixel_max``: SAD 255 grey levels per pixel,
        census its bits per pixel (AD-Census also its 24 grey steps).
    """
    return int(block_size) ** 2 * per_pixel_max(cost, census_window, census_pattern)


def verify_third_view(d_lr: DisparityMap, d_ul: DisparityMap, left: np.ndarray,
                      right: np.ndarray, up: np.ndarray, *, max_fraction: float,
                      left_grid=None, right_grid=None, up_grid=None, **m) -> tuple[int, int]:
    """Trinocular verification: every match of one pair must fit the third image.

    A Left–Right match at disparity d puts the point at inverse depth
    ρ = d/(f·B_LR); the Up image must then show Left's window at row
    y + ρ·f·B_UL (and an Up–Left match must fit Right at x − ρ·f·B_LR).
    Where the window cost there exceeds ``max_fraction`` of the largest
    window cost (:func:`max_window_cost`) the match is dropped (bit
    ``FILTERED``, :func:`~bumperlab.stereo.costs.third_view_check`). This is
    what rejects the single-pair matches of repeated structure (shelf
    uprights, tile joints, bench tops) and of view-dependent highlights on
    glossy floors at a wrong disparity, which no two-view constraint can
    tell from a true match; an edge parallel to the third pair's axis passes
    at any depth (the check cannot refute it, the orientation rule of fusion
    already trusts the pair that can). In place; returns the rejected counts.

    Parameters
    ----------
    d_lr, d_ul : DisparityMap
    left, right, up : (h, w) uint8
        The smoothed images the maps were matched on.
    max_fraction : float
        In (0, 1].
    left_grid, right_grid, up_grid : array, optional
        Their :func:`kernel_features` (image grid), to reuse.
    **m
        The match options (``block_size``, ``cost``, ``census_window``,
        ``census_pattern``; others ignored).

    Returns
    -------
    n_lr, n_ul : int
        Matches rejected in ``d_lr`` (checked in Up) and in ``d_ul``
        (checked in Right).
    """
    if not 0 < max_fraction <= 1:
        raise InputError(f"sparse-edge: third_view_max must be in (0, 1], got {max_fraction}")
    kw = dict(census_window=m["census_window"], census_pattern=m["census_pattern"])
    lf = kernel_features(left, m["cost"], **kw) if left_grid is None else left_grid
    rf = kernel_features(right, m["cost"], **kw) if right_grid is None else right_grid
    uf = kernel_features(up, m["cost"], **kw) if up_grid is None else up_grid
    cost = m["cost"]
    if cost == "ad-census":
        # the third view judges structure only: a grey-level term would let a
        # wrong window through on brightness alone (and a glossy floor's
        # brightness depends on the view)
        lf, rf, uf = (census_part(f) for f in (lf, rf, uf))
        cost = "census"
    max_cost = max_fraction * max_window_cost(m["block_size"], cost, **kw)
    fb_lr = d_lr.focal_px * d_lr.baseline_m
    fb_ul = d_ul.focal_px * d_ul.baseline_m
    n_lr = third_view_check(lf, uf, d_lr.disparity, d_lr.invalid, scale=fb_ul / fb_lr,
                            third_axis="vertical", block_size=m["block_size"], cost=cost,
                            max_cost=max_cost, reject_bit=FILTERED)
    n_ul = third_view_check(lf, rf, d_ul.disparity, d_ul.invalid, scale=fb_lr / fb_ul,
                            third_axis="horizontal", block_size=m["block_size"], cost=cost,
                            max_cost=max_cost, reject_bit=FILTERED)
    return n_lr, n_ul
