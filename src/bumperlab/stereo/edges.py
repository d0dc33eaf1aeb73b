"""Edge maps of sparse edge stereo: smoothing, Canny edges, dilation, and the
orientation gate that shares an edge map between the two pairs.

Per image: Gaussian smoothing, 3x3 Sobel gradients (``cv2.Sobel``), a Canny
edge map from those gradients (``cv2.Canny``'s gradient overload, so both
share one Sobel), and a dilation of the edges (3x3). With both pairs,
:func:`pair_masks` gives each pair the edge pixels whose orientation suits
it, dilated across those edges only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from bumperlab.stereo.bits import mask_words
from bumperlab.stereo.preprocess import orientation_gate, smooth, sobel_gradients

#: Defaults of :func:`edge_map` (sparse-edge's; docs/decisions/011-sparse-edge-defaults.md).
EDGE_DEFAULTS = dict(smoothing_sigma=0.5, canny_low=50.0, canny_high=145.0, dilation=3)
#: Shapes of the pairs' dilation (:func:`pair_masks`).
DILATION_SHAPES = ("square", "across")
#: Defaults of :func:`pair_masks`: the gate angle, radians, and the dilation's shape.
GATE_DEFAULTS = dict(gate_angle=math.pi / 4, dilation_shape="across")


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


def edge_map(image: np.ndarray, *,
             smoothing_sigma: float = EDGE_DEFAULTS["smoothing_sigma"],
             canny_low: float = EDGE_DEFAULTS["canny_low"],
             canny_high: float = EDGE_DEFAULTS["canny_high"],
             dilation: int = EDGE_DEFAULTS["dilation"]) -> EdgeMap:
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
        raise TypeError("edge_map: the image must be a 2D uint8 array")
    if not 0 <= canny_low <= canny_high:
        raise ValueError(f"edge_map: need 0 <= canny_low <= canny_high, got {canny_low}, "
                         f"{canny_high}")
    if dilation < 1:
        raise ValueError(f"edge_map: dilation must be >= 1, got {dilation}")
    img = smooth(image, smoothing_sigma)
    gx, gy = sobel_gradients(img)
    edges = cv2.Canny(gx, gy, float(canny_low), float(canny_high), L2gradient=True)
    mask = edges if dilation == 1 else cv2.dilate(edges, np.ones((dilation, dilation), np.uint8))
    return EdgeMap(img, edges > 0, mask > 0, gx, gy)


def target_image(image: np.ndarray, *,
                 smoothing_sigma: float = EDGE_DEFAULTS["smoothing_sigma"],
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
        raise TypeError("sparse-edge: the target image must be a 2D uint8 array")
    return smooth(image, smoothing_sigma)


def pair_masks(edges: EdgeMap, min_edge_angle: float, *,
               dilation: int = EDGE_DEFAULTS["dilation"],
               dilation_shape: str = GATE_DEFAULTS["dilation_shape"]
               ) -> tuple[np.ndarray, np.ndarray]:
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
        raise ValueError(f"sparse-edge: dilation_shape must be one of "
                         f"{', '.join(DILATION_SHAPES)}, got {dilation_shape!r}")
    if not 0 <= min_edge_angle <= math.pi / 4:
        raise ValueError(f"sparse-edge: the gate angle must be in [0, π/4] radians, got "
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
