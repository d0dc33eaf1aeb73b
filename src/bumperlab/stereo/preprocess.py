"""Image preparation before matching: smoothing, gradients, edge orientation,
and the OpenCV-style prefilters (OpenCV primitives; the orientation, needed
only at a few pixels, in numba).
"""

from __future__ import annotations

import cv2
import numpy as np
from numba import njit

from bumperlab.stereo.bits import pop_pixel

#: Prefilters a matcher accepts (OpenCV's ``prefilter`` vocabulary).
PREFILTERS = ("none", "xsobel", "normalized")
#: Largest σ that :func:`smooth` runs as a 3x3 Gaussian (the same 8-bit result).
SMALL_SIGMA = 0.5


def smooth(image: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian smoothing; ``sigma`` in pixels, 0 returns the image unchanged.

    Parameters
    ----------
    image : (h, w) uint8
    sigma : float

    Returns
    -------
    (h, w) uint8
    """
    if sigma < 0:
        raise ValueError(f"smoothing_sigma must be >= 0, got {sigma}")
    if sigma == 0:
        return image
    # OpenCV sizes an 8-bit Gaussian 5 taps from σ ≈ 0.42 on, but up to
    # σ = 0.5 the outer taps of its 8-bit fixed-point kernel are 0: the 3-tap
    # kernel gives the same image, in two thirds of the time (pinned by
    # tests/stereo/test_kernels.py)
    ksize = (3, 3) if sigma <= SMALL_SIGMA else (0, 0)
    return cv2.GaussianBlur(image, ksize, sigmaX=float(sigma), sigmaY=float(sigma),
                            borderType=cv2.BORDER_REPLICATE)


def sobel_gradients(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """3x3 Sobel derivatives along x (columns) and y (rows).

    Parameters
    ----------
    image : (h, w) uint8
        Borders replicate the edge pixels.

    Returns
    -------
    gx, gy : (h, w) int16
        In the form :func:`cv2.Canny` accepts for its gradient overload.
    """
    gx = cv2.Sobel(image, cv2.CV_16S, 1, 0, ksize=3, borderType=cv2.BORDER_REPLICATE)
    gy = cv2.Sobel(image, cv2.CV_16S, 0, 1, ksize=3, borderType=cv2.BORDER_REPLICATE)
    return gx, gy


@njit(cache=True, inline="always")
def structure_tensor(gx, gy, y, x, r):
    """The structure tensor's sums over a box around one pixel.

    Parameters
    ----------
    gx, gy : (h, w) int16 or float
        Image derivatives along x (columns) and y (rows), grey levels per pixel.
    y, x : int
        The pixel.
    r : int
        Box radius, pixels: the (2r+1)² box, clipped to the image.

    Returns
    -------
    jxx, jyy, jxy : float
        Σgx², Σgy² and Σgx·gy over the box.
    """
    h, w = gx.shape
    jxx = 0.0
    jyy = 0.0
    jxy = 0.0
    for yy in range(max(0, y - r), min(h, y + r + 1)):
        for xx in range(max(0, x - r), min(w, x + r + 1)):
            fx = float(gx[yy, xx])
            fy = float(gy[yy, xx])
            jxx += fx * fx
            jyy += fy * fy
            jxy += fx * fy
    return jxx, jyy, jxy


@njit(cache=True, inline="always")
def vertical_edge_weight(gx, gy, y, x, r):
    """cos²φ of the structure tensor's orientation φ at (y, x).

    From cos 2φ = (Jxx − Jyy) / |(Jxx − Jyy, 2·Jxy)|, without an angle.

    Parameters
    ----------
    gx, gy, y, x, r
        As in :func:`structure_tensor`.

    Returns
    -------
    float
        In [0, 1]: 1 on a vertical edge (horizontal gradient), 0 on a
        horizontal one, 0.5 on a 45° diagonal and where flat (no gradient).
    """
    jxx, jyy, jxy = structure_tensor(gx, gy, y, x, r)
    den = np.sqrt((jxx - jyy) * (jxx - jyy) + 4.0 * jxy * jxy)
    return 0.5 if den == 0.0 else 0.5 * (1.0 + (jxx - jyy) / den)


@njit(cache=True)
def orientation_gate(gx, gy, words, r, min_weight, lr_mask, ul_mask):
    """Split a mask by :func:`vertical_edge_weight`, in place.

    Parameters
    ----------
    gx, gy : (h, w) int16
        Sobel derivatives (:func:`sobel_gradients`).
    words : (h, w8 // 8) uint64
        The mask's :func:`~bumperlab.stereo.bits.mask_words`: a few % of the
        pixels are edges, and the set pixels of a word are found without a
        branch per pixel.
    r : int
        Box radius of the structure tensor, pixels (0 = the pixel's own gradient).
    min_weight : float
        Threshold on the weight, e.g. sin²(gate angle).
    lr_mask, ul_mask : (h, w) bool or uint8
        Written at the mask's pixels only: ``lr_mask`` True where the weight
        is >= ``min_weight`` (edge near vertical: Left–Right), ``ul_mask``
        where 1 − weight is (edge near horizontal: Up–Left); both may hold.
    """
    h = words.shape[0]
    for y in range(h):
        for q in range(words.shape[1]):
            v = words[y, q]
            while v:
                t, v = pop_pixel(v)
                x = 8 * q + t
                c2 = vertical_edge_weight(gx, gy, y, x, r)
                lr_mask[y, x] = c2 >= min_weight
                ul_mask[y, x] = 1.0 - c2 >= min_weight


@njit(cache=True)
def _orientation_at(gx, gy, mask, r, out):
    h, w = gx.shape
    for y in range(h):
        for x in range(w):
            if not mask[y, x]:
                continue
            jxx, jyy, jxy = structure_tensor(gx, gy, y, x, r)
            phi = 0.5 * np.arctan2(2.0 * jxy, jxx - jyy)
            out[y, x] = phi + np.pi if phi < 0.0 else phi


def gradient_orientation(gx: np.ndarray, gy: np.ndarray, *, mask: np.ndarray | None = None,
                         window: int = 3) -> np.ndarray:
    """Dominant gradient orientation φ of each pixel's neighbourhood.

    The orientation of the structure tensor summed over a ``window`` x
    ``window`` box, φ = ½·atan2(2·Σgx·gy, Σgx² − Σgy²): the gradient direction
    of the strongest edge nearby, so pixels that the 3x3 dilation added next to
    an edge take the edge's orientation. Computed only where ``mask`` is set.

    Parameters
    ----------
    gx, gy : (h, w) int16 or float
        Image derivatives along x (columns) and y (rows).
    mask : (h, w) bool, optional
        Pixels to compute (default all).
    window : int
        Odd box size of the tensor sum (1 = the pixel's own gradient).

    Returns
    -------
    phi : (h, w) float32
        Radians in [0, π) from the image x axis: 0 for a vertical edge
        (horizontal gradient), π/2 for a horizontal edge; 0 where flat,
        ``nan`` outside ``mask``.
    """
    if gx.shape != gy.shape or gx.ndim != 2:
        raise ValueError(f"gradient_orientation: gx and gy must be 2D of one shape, got "
                         f"{gx.shape} and {gy.shape}")
    if window < 1 or window % 2 == 0:
        raise ValueError(f"gradient_orientation: window must be odd and >= 1, got {window}")
    m = np.ones(gx.shape, bool) if mask is None else np.ascontiguousarray(mask, dtype=bool)
    out = np.full(gx.shape, np.nan, np.float32)
    _orientation_at(np.ascontiguousarray(gx), np.ascontiguousarray(gy), m, window // 2, out)
    return out


def prefilter(image: np.ndarray, kind: str, *, cap: int = 31, size: int = 9) -> np.ndarray:
    """OpenCV StereoBM's prefilters, applied in the working frame (rows = search axis).

    Parameters
    ----------
    image : (h, w) uint8
    kind : {"none", "xsobel", "normalized"}
        ``xsobel``: the 3x3 Sobel derivative along the search axis, clamped to
        [−cap, cap] and offset by ``cap`` (StereoBM's ``PREFILTER_XSOBEL``);
        insensitive to a brightness offset between the cameras.
        ``normalized``: the image minus its ``size`` x ``size`` local mean,
        clamped the same way (``PREFILTER_NORMALIZED_RESPONSE``, simplified).
    cap : int
        Clamp, 1..63 (StereoBM's ``preFilterCap``).

    Returns
    -------
    (h, w) uint8
    """
    if kind not in PREFILTERS:
        raise ValueError(f"prefilter must be one of {', '.join(PREFILTERS)}, got {kind!r}")
    if not 1 <= cap <= 63:
        raise ValueError(f"prefilter cap must be in 1..63, got {cap}")
    if kind == "none":
        return image
    if kind == "xsobel":
        g = cv2.Sobel(image, cv2.CV_16S, 1, 0, ksize=3, borderType=cv2.BORDER_REPLICATE)
    else:
        mean = cv2.blur(image.astype(np.int16), (size, size), borderType=cv2.BORDER_REPLICATE)
        g = image.astype(np.int16) - mean
    return (np.clip(g, -cap, cap) + cap).astype(np.uint8)
