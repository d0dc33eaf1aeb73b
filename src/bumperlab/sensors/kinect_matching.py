"""The Kinect's correlator: disparity against the reference, segment filter, depth.

Steps 4–6 of the device (:mod:`bumperlab.sensors.kinect`):

4. :func:`match_reference` matches the IR image against the stored reference
   along the rows with a 9x9 zero-mean normalised cross-correlation (ZNCC),
   over the integer disparities of depths from ``SEARCH_NEAR``·min to
   ``SEARCH_FAR``·max of the range (beyond it, so that a surface just outside
   the range is matched and then dropped rather than taken for the edge of the
   search), refines the peak with a three-point Gaussian fit and quantises it
   to 1/8 px;
5. it keeps a pixel only if the peak is strong (:data:`MIN_ZNCC`), unique
   (:data:`UNIQUENESS`: the best cost 1 − ZNCC beats the best one outside the
   peak's neighbours by that ratio) and inside the search range; windows that
   straddle two depths, fall in a projector shadow, on a black or saturated
   surface or beyond the range correlate weakly and drop out by themselves;
6. :func:`filter_small_segments` drops every 4-connected region of valid
   pixels (neighbours within :data:`SEGMENT_MAX_DIFF_PX`) smaller than
   :data:`MIN_SEGMENT_PX`, as a block matcher's speckle filter does, looking
   at the disparity image only, never at what a ray hit.

Depth follows from the disparity ``d`` against the reference plane:
``1/Z = 1/Z0 + d/(f·b)`` (:func:`disparity_to_depth`).

The segment constants: the PS1080 filters its depth in firmware (a "hole
filter", ``PARAM_DEPTH_HOLE_FILTER``, parameter 22, switched on by OpenNI's and
libfreenect-derived drivers), but PrimeSense never published what it does;
Konolige & Mihelich (ROS, "Technical description of Kinect calibration") infer
a 9x9 (or 9x7) window, 1/8 px steps and a 64 px search, and the device is
quoted as a 320x240 native depth camera (J. Ashley, 2015). No source gives a
segment size or a smallest resolvable object, so the values are OpenCV's
``filterSpeckles`` / ``StereoSGBM`` convention (a speckle window "somewhere in
the 50–200 range", a range of "1 or 2" px), not tuned on the rig's rates.
Hence a fragment under ~100 px goes: at 3 m a 25 mm bar is 4.8 px wide and only
a gap-free stretch longer than ~21 px (≈ 11 cm) survives, a 100 mm plate
(19 px square, 360 px) and a wall do; a thin black bar or cable correlates only
here and there (step 5), so most of what is left of it is fragments.
"""

from __future__ import annotations

import cv2
import numpy as np
from numba import njit

from bumperlab.errors import InputError
from bumperlab.sensors.kinect_pattern import REFERENCE_DEPTH_M

#: Smallest accepted ZNCC peak.
MIN_ZNCC = 0.65
#: Smallest accepted (C2 − C1)/C1 with C = 1 − ZNCC, C2 the best cost
#: outside the peak's neighbours (SPEC §4, uniqueness).
UNIQUENESS = 0.3
#: Smallest segment of valid depth kept, pixels (4-connected); smaller ones
#: are invalidated. Inside OpenCV's recommended speckle window of 50–200 px
#: (see the module notes: no PS1080 value is published). 0 disables it.
MIN_SEGMENT_PX = 100
#: Largest disparity step between 4-neighbours of one segment, pixels (inside
#: OpenCV's recommended speckle range of 1–2 px).
SEGMENT_MAX_DIFF_PX = 1.0


def disparity_to_depth(disparity, *, focal_px: float, baseline_m: float,
                       reference_depth_m: float = REFERENCE_DEPTH_M):
    """Depth from the disparity against the reference plane.

    ``1/Z = 1/Z0 + d/(f·b)``: a surface closer than the reference plane shifts
    the pattern to positive ``d``.

    Parameters
    ----------
    disparity : array
        Disparity ``d`` in pixels; nan = no match.
    focal_px, baseline_m : float
        Focal length (pixels) and projector–camera baseline (metres).
    reference_depth_m : float
        Distance Z0 of the reference plane, metres.

    Returns
    -------
    depth : array
        Z in metres; nan where the disparity is nan or the inverse depth is
        not positive.
    """
    inv = 1.0 / reference_depth_m + np.asarray(disparity, float) / (focal_px * baseline_m)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(inv > 0, 1.0 / inv, np.nan)



@njit(cache=True)
def _zncc_step(S, mu_i, sd_i, mu_r, sd_r, k, prev1, prev2, run, c1, k1, cm, cp, left,
               right):  # pragma: no cover - numba
    h, w = S.shape
    for v in range(h):
        for u in range(w):
            den = sd_i[v, u] * sd_r[v, u]
            cur = 0.0
            if den > 1e-12:
                cur = (S[v, u] - mu_i[v, u] * mu_r[v, u]) / den
            r = run[v, u]
            if prev2[v, u] > r:
                r = prev2[v, u]
            run[v, u] = r
            kk = k1[v, u]
            if k == kk + 1:
                cp[v, u] = cur
            elif k >= kk + 2 and cur > right[v, u]:
                right[v, u] = cur
            if cur > c1[v, u]:
                c1[v, u] = cur
                k1[v, u] = k
                cm[v, u] = prev1[v, u]
                cp[v, u] = -np.inf
                left[v, u] = r
                right[v, u] = -np.inf
            prev2[v, u] = prev1[v, u]
            prev1[v, u] = cur


@njit(cache=True)
def _finish(c1, k1, cm, cp, left, right, n, d_first, min_zncc, uniqueness, border,
            disparity):  # pragma: no cover - numba
    h, w = c1.shape
    for v in range(h):
        for u in range(w):
            disparity[v, u] = np.nan
            if v < border or u < border or v >= h - border or u >= w - border:
                continue
            k = k1[v, u]
            if k <= 0 or k >= n - 1:
                continue  # no peak inside the search range
            best = c1[v, u]
            if best < min_zncc:
                continue
            second = max(left[v, u], right[v, u])
            cost1 = 1.0 - best
            cost2 = 1.0 - second
            if cost2 - cost1 < uniqueness * max(cost1, 1e-6):
                continue
            a, b, c = cm[v, u], best, cp[v, u]
            if a > 0.1 * b and c > 0.1 * b:  # three-point Gaussian fit
                la, lb, lc = np.log(a), np.log(b), np.log(c)
                den = la - 2.0 * lb + lc
            else:  # parabola
                la, lb, lc = a, b, c
                den = a - 2.0 * b + c
            delta = 0.0
            if den < 0.0:
                delta = 0.5 * (la - lc) / den
                if delta > 0.5:
                    delta = 0.5
                elif delta < -0.5:
                    delta = -0.5
            disparity[v, u] = d_first + k + delta


def _box_mean(image: np.ndarray, window: int) -> np.ndarray:
    return cv2.boxFilter(image, cv2.CV_32F, (window, window), normalize=True,
                         borderType=cv2.BORDER_REPLICATE)


def match_reference(image: np.ndarray, reference: np.ndarray, *, d_min: float, d_max: float,
                    ref_offset: int, window: int = 9, subpixel: int = 8,
                    min_zncc: float = MIN_ZNCC, uniqueness: float = UNIQUENESS
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Disparity of an IR image against the reference by 9x9 ZNCC.

    For every integer disparity ``d`` of the search range the ZNCC of the
    window around ``(v, u)`` in ``image`` and around ``(v, u − d)`` in the
    reference is built with box filters (a streamed cost volume); the peak is
    refined with a three-point Gaussian fit and quantised to ``1/subpixel``.

    Parameters
    ----------
    image : (h, w) float
        IR image.
    reference : (h, w + 2·ref_offset) float
        Reference image; column ``c`` belongs to image column ``c − ref_offset``.
    d_min, d_max : float
        Disparities to accept, pixels (the search runs one pixel beyond, so
        that a peak on the edge of the range is recognised and dropped).
    ref_offset : int
        Margin of the reference, at least ``max(|d|) + 1``.
    window : int
        Odd window size, pixels.
    subpixel : int
        Disparity steps per pixel (8 on the Kinect).
    min_zncc, uniqueness : float
        Validity tests (see :data:`MIN_ZNCC`, :data:`UNIQUENESS`).

    Returns
    -------
    disparity : (h, w) float32
        Pixels; nan where invalid.
    score : (h, w) float32
        ZNCC at the integer peak.
    """
    image = np.asarray(image, np.float32)
    reference = np.asarray(reference, np.float32)
    h, w = image.shape
    if window % 2 != 1 or window < 3:
        raise InputError(f"Kinect: window must be odd and >= 3, got {window}")
    d_first = int(np.floor(d_min)) - 1
    d_last = int(np.ceil(d_max)) + 1
    if ref_offset < max(abs(d_first), abs(d_last)) or reference.shape[1] < w + 2 * ref_offset:
        raise InputError("Kinect: the reference image is too narrow for the disparity range")
    mu_i = _box_mean(image, window)
    sd_i = np.sqrt(np.maximum(_box_mean(image * image, window) - mu_i * mu_i, 0.0))
    mu_r_all = _box_mean(reference, window)
    sd_r_all = np.sqrt(np.maximum(_box_mean(reference * reference, window)
                                  - mu_r_all * mu_r_all, 0.0))
    shape = (h, w)
    prev1 = np.full(shape, -np.inf, np.float32)
    prev2 = np.full(shape, -np.inf, np.float32)
    run = np.full(shape, -np.inf, np.float32)
    c1 = np.full(shape, -np.inf, np.float32)
    k1 = np.full(shape, -10, np.int32)
    cm = np.full(shape, -np.inf, np.float32)
    cp = np.full(shape, -np.inf, np.float32)
    left = np.full(shape, -np.inf, np.float32)
    right = np.full(shape, -np.inf, np.float32)
    n = d_last - d_first + 1
    for k in range(n):  # loop over disparities; each step is whole-image
        c0 = ref_offset - (d_first + k)
        ref = reference[:, c0:c0 + w]
        S = _box_mean(image * ref, window)
        _zncc_step(S, mu_i, sd_i, mu_r_all[:, c0:c0 + w], sd_r_all[:, c0:c0 + w], k, prev1,
                   prev2, run, c1, k1, cm, cp, left, right)
    disparity = np.empty(shape, np.float64)
    _finish(c1, k1, cm, cp, left, right, n, d_first, float(min_zncc), float(uniqueness),
            window // 2, disparity)
    disparity = np.round(disparity * subpixel) / subpixel
    disparity[(disparity < d_min) | (disparity > d_max)] = np.nan
    score = np.where(np.isfinite(c1), c1, 0.0).astype(np.float32)
    return disparity.astype(np.float32), score


def filter_small_segments(disparity: np.ndarray, *, min_size_px: int = MIN_SEGMENT_PX,
                          max_diff_px: float = SEGMENT_MAX_DIFF_PX,
                          subpixel: int = 8) -> np.ndarray:
    """Invalidate small connected segments of a disparity image.

    A segment is a 4-connected set of valid pixels in which neighbours differ
    by at most ``max_diff_px``; every segment with fewer than ``min_size_px``
    pixels is set to nan (OpenCV's ``filterSpeckles`` on the disparity in
    ``1/subpixel`` px units, which it takes as int16).

    Parameters
    ----------
    disparity : (h, w) float
        Disparity, pixels; nan = invalid. Values are multiples of
        ``1/subpixel`` (the device's quantisation).
    min_size_px : int
        Smallest segment kept, pixels; 0 returns the input unchanged.
    max_diff_px : float
        Largest disparity step inside a segment, pixels.
    subpixel : int
        Disparity steps per pixel.

    Returns
    -------
    disparity : (h, w) float32
        A copy with the small segments set to nan.
    """
    out = np.array(disparity, np.float32, copy=True)
    if min_size_px <= 0:
        return out
    valid = np.isfinite(out)
    steps = np.round(np.where(valid, out, 0.0) * subpixel)
    if steps.size and (np.abs(steps).max() > 32000):
        raise InputError("Kinect: disparity too large for the segment filter")
    invalid = np.int16(-32768)    # filterSpeckles skips pixels already at newVal
    d16 = np.where(valid, steps, invalid).astype(np.int16)
    # maxSpeckleSize counts pixels of a blob *kept* below it: blobs of up to
    # min_size_px − 1 pixels are painted off
    cv2.filterSpeckles(d16, int(invalid), int(min_size_px) - 1,
                       int(round(max_diff_px * subpixel)))
    out[d16 == invalid] = np.nan
    return out
