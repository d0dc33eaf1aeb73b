"""Microsoft Kinect (v1), simulated from how it measures: structured light.

How the model works
-------------------
An IR projector sits ``baseline_m`` (7.5 cm) to the right of the IR camera
(optical +x), looks the same way and throws a fixed pseudo-random dot pattern
into the scene. The simulation

1. casts one ray per IR-camera pixel (640x480, f = 580 px, 57.8° x 44.9°);
2. casts a ray from the projector to every hit point: where it is blocked, or
   the surface faces away from the projector, no dot lands (projector shadow);
3. renders the IR image: each pixel integrates the pattern over its footprint
   (4x4 sub-samples on the tangent plane of the hit) as the projector would
   paint it there, scaled by IR reflectance (:func:`albedo_at`, band "ir"),
   the cosine of incidence and 1/r² from the projector, multiplied by laser
   speckle (a gamma-distributed factor per pixel), plus the ambient infrared
   ``Scene.ambient_ir`` (daylight) on the same surface; the camera counts
   photo-electrons with shot noise, read noise, a full well and a 10-bit ADC
   at a fixed exposure, so daylight floods the sensor and drowns the dots;
4. matches the IR image against the stored reference image (the pattern as
   the camera sees it on a plane at ``REFERENCE_DEPTH_M``, noise-free, as the
   device stores it) along the rows with a 9x9 zero-mean normalised
   cross-correlation (ZNCC), over the integer disparities of depths from
   ``SEARCH_NEAR``·min to ``SEARCH_FAR``·max of the range (beyond it, so that
   a surface just outside the range is matched and then dropped rather than
   taken for the edge of the search), refines the peak to sub-pixel with a
   three-point Gaussian fit and quantises it to 1/8 px;
5. keeps a pixel only if the correlation peak is strong (``MIN_ZNCC``), unique
   (``UNIQUENESS``: the best cost 1 − ZNCC beats the best one outside the
   peak's neighbours by that ratio), inside the search range and the range
   limits. Windows that straddle two depths, fall in a projector shadow, on a
   black or saturated surface or beyond the range correlate weakly and drop
   out by themselves: the sensor never learns where a depth edge is;
6. invalidates small depth segments (:func:`filter_small_segments`): a
   4-connected region of valid pixels whose neighbouring disparities differ
   by at most ``SEGMENT_MAX_DIFF_PX`` and that holds fewer than
   ``MIN_SEGMENT_PX`` pixels is dropped, as a block matcher's speckle filter
   does. The test looks at the disparity image only, never at what a ray hit.

Small-segment invalidation (step 6)
-----------------------------------
What is documented, and what is not:

* The PS1080 post-processes its depth in firmware: its parameter table has
  a depth "hole filter" (``PARAM_DEPTH_HOLE_FILTER``, firmware parameter 22,
  which OpenNI's PS1080 driver and libfreenect-derived drivers switch on),
  beside decimation and gain control. PrimeSense never published what the
  filter does; the Kinect's depth maps show clean holes with few isolated
  specks, consistent with a segment-size test.
* Konolige & Mihelich (ROS, "Technical description of Kinect calibration")
  infer a 9x9 (or 9x7) correlation window, 1/8 px sub-pixel steps and a
  64-pixel search; the Kinect v1 is also widely quoted as a 320x240 native
  depth camera (e.g. J. Ashley, "The problem with comparing depth camera
  resolutions", 2015), i.e. coarser than its 640x480 output. Neither source
  gives a smallest resolvable object.
* No public source gives the PS1080's segment-size constant. The values
  here are therefore the block-matching convention it is modelled on:
  OpenCV's ``filterSpeckles`` / ``StereoSGBM`` documentation recommends a
  speckle window "somewhere in the 50–200 range" (pixels) and a disparity
  range of "1 or 2" pixels. :data:`MIN_SEGMENT_PX` = 100 and
  :data:`SEGMENT_MAX_DIFF_PX` = 1 lie inside them; they were not tuned
  against the rig's item rates.

Consequence: a fragment of valid depth smaller than ~100 px is dropped.
At 3 m a 25 mm bar is 4.8 px wide, so only a stretch of it longer than
~21 px (≈ 11 cm) that is measured without a gap survives; a 100 mm plate
(19 px square, 360 px) and a wall survive. Windows on a thin black bar or
cable correlate only here and there (see step 5), so most of what is left
of them is fragments, and those go.

Depth follows from the disparity ``d`` relative to the reference plane:
``1/Z = 1/Z0 + d/(f·b)``. Its noise is not added: it emerges from speckle,
shot noise and the 1/8 px quantisation, and matches Khoshelham & Elberink's
σ_Z ≈ 1.43e-3·Z² (see :func:`khoshelham_sigma`; the speckle strength
``SPECKLE_LOOKS`` is the one device constant tuned against that model).

Units of the scene's infrared
-----------------------------
Those of :mod:`bumperlab.world.environments`: irradiance in the units of a
point lamp (intensity / r²), in which this projector (~60 mW at 830 nm over
57° x 43°) has intensity 1.0, so :data:`PROJECTOR_IRRADIANCE_1M` is 1.0;
``Scene.ambient_ir`` is ~0.01 under fluorescent light, ~0.1 under
incandescent bulbs and ~5 with daylight through windows. The IR camera runs
at a fixed exposure: daylight on a surface brighter than ~0.27 in the IR
fills its wells (the image washes out white), on darker ones its shot noise
buries the dots at range.

Retro-reflectors return ``Material.retro`` times a white surface towards the
source, fading with the observation angle between projector and camera seen
from the hit (:data:`RETRO_ANGLE_RAD`).

Mount
-----
Default: the IR camera 0.9 m above the floor at the vehicle origin, looking
forward, level (the thesis mounted its sensors low at the front of the
robot). ``mount_height_m``, ``tilt_deg``, ``yaw_deg``, ``mount_x_m`` and
``mount_y_m`` override it. ``T_vehicle_sensor`` is the IR camera's optical
frame; the depth image is registered to it.

The dot pattern
---------------
A property of the device: drawn once from its own Generator seeded with
``config.pattern_seed`` (default :data:`PATTERN_SEED`), so every Kinect of a
campaign projects the same pattern, independent of the scenario's seed.
Noise in a capture comes from the ``rng`` passed to :meth:`Kinect.capture`.

References
----------
K. Khoshelham, S. O. Elberink, "Accuracy and resolution of Kinect depth data
for indoor mapping applications", Sensors 12 (2012) 1437–1454.
M. Gschwandtner et al., "BlenSor: Blender sensor simulation toolbox", 2011.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import ClassVar

import cv2
import numpy as np
from numba import njit

from bumperlab.errors import InputError
from bumperlab.geometry import PinholeCamera, transform_points
from bumperlab.sensors.base import DepthCamera
from bumperlab.world.shading import albedo_at

#: Default height of the IR camera's optical centre above the floor, metres.
DEFAULT_MOUNT_HEIGHT_M = 0.9
#: Seed of the device's dot pattern (the Kinect's release day, 2010-11-04).
PATTERN_SEED = 20101104
#: Mean number of dots per camera pixel (~34 000 dots over 640x480).
DOTS_PER_PIXEL = 1.0 / 9.0
#: Standard deviation of one dot's image, camera pixels.
DOT_SIGMA_PX = 0.5
#: Pattern raster samples per camera pixel (per axis).
PATTERN_OVERSAMPLE = 4
#: Sub-samples per pixel and axis when a pixel integrates the pattern.
PIXEL_SUBSAMPLES = 4
#: Distance of the stored reference plane, metres.
REFERENCE_DEPTH_M = 2.0
#: Mean irradiance of the projected pattern at 1 m, normal incidence, in the
#: scene's infrared units (see the module notes).
PROJECTOR_IRRADIANCE_1M = 1.0
#: Photo-electrons per pixel per unit irradiance on a white Lambertian
#: surface at the fixed exposure.
ELECTRONS_PER_IRRADIANCE = 3.0e4
#: Full-well capacity of a (2x2-binned) pixel, electrons.
FULL_WELL_E = 40_000.0
#: Read noise, electrons r.m.s.
READ_NOISE_E = 20.0
#: ADC resolution, bits.
ADC_BITS = 10
#: Number of independent speckle grains a pixel averages (speckle contrast
#: 1/sqrt(looks)); tuned so σ_Z meets Khoshelham & Elberink's model.
SPECKLE_LOOKS = 30.0
#: Observation-angle scale of a retro-reflector's gain, radians.
RETRO_ANGLE_RAD = np.deg2rad(1.0)
#: Smallest accepted ZNCC peak.
MIN_ZNCC = 0.65
#: Smallest accepted (C2 − C1)/C1 with C = 1 − ZNCC, C2 the best cost
#: outside the peak's neighbours (SPEC §4, uniqueness).
UNIQUENESS = 0.3
#: The correlator searches depths from SEARCH_NEAR·min to SEARCH_FAR·max of
#: the reported range.
SEARCH_NEAR = 0.75
SEARCH_FAR = 2.0
#: Smallest segment of valid depth kept, pixels (4-connected); smaller ones
#: are invalidated. Inside OpenCV's recommended speckle window of 50–200 px
#: (see the module notes: no PS1080 value is published). 0 disables it.
MIN_SEGMENT_PX = 100
#: Largest disparity step between 4-neighbours of one segment, pixels (inside
#: OpenCV's recommended speckle range of 1–2 px).
SEGMENT_MAX_DIFF_PX = 1.0
#: Closest distance the pattern raster covers, metres (projector field).
_PATTERN_MIN_DEPTH_M = 0.25


# --------------------------------------------------------------------------
# the published model
def khoshelham_sigma(depth_m):
    """Published depth noise of the Kinect v1, σ_Z = 1.43e-3·Z² (metres).

    Parameters
    ----------
    depth_m : float or array
        Depth Z, metres.

    Returns
    -------
    sigma : float or array
        Standard deviation of the depth, metres.

    References
    ----------
    Khoshelham & Elberink, Sensors 12 (2012), eq. 7 with their calibration.
    """
    return 1.43e-3 * np.asarray(depth_m, float) ** 2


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


# --------------------------------------------------------------------------
# the dot pattern
@dataclass(frozen=True)
class DotPattern:
    """The projector's dot pattern on its (virtual) image plane.

    The projector shares the IR camera's intrinsics, so projector pixel
    coordinates are comparable with camera pixels.

    Attributes
    ----------
    raster : (rows, cols) float32
        Radiant intensity per unit area of the projector's image plane,
        normalised to a mean of 1.
    u0, v0 : float
        Projector pixel coordinates of ``raster[0, 0]``.
    oversample : int
        Raster samples per projector pixel (per axis).
    """

    raster: np.ndarray
    u0: float
    v0: float
    oversample: int


@njit(cache=True)
def _splat_dots(raster, xs, ys, amps, sigma):  # pragma: no cover - numba
    rows, cols = raster.shape
    r = int(np.ceil(3.0 * sigma))
    inv2s2 = 1.0 / (2.0 * sigma * sigma)
    for n in range(xs.shape[0]):
        x, y, a = xs[n], ys[n], amps[n]
        ix, iy = int(np.floor(x)), int(np.floor(y))
        for j in range(max(iy - r, 0), min(iy + r + 2, rows)):
            dy = j - y
            for i in range(max(ix - r, 0), min(ix + r + 2, cols)):
                dx = i - x
                raster[j, i] += a * np.exp(-(dx * dx + dy * dy) * inv2s2)


def dot_pattern(camera: PinholeCamera, *, baseline_m: float, rng: np.random.Generator,
                dots_per_pixel: float = DOTS_PER_PIXEL, dot_sigma_px: float = DOT_SIGMA_PX,
                oversample: int = PATTERN_OVERSAMPLE,
                min_depth_m: float = _PATTERN_MIN_DEPTH_M) -> DotPattern:
    """Draw a pseudo-random dot pattern that covers the camera's view.

    Parameters
    ----------
    camera : PinholeCamera
        The IR camera (the projector shares its intrinsics).
    baseline_m : float
        Projector offset along the camera's +x, metres.
    rng : numpy.random.Generator
        The device's own pattern generator (a fixed seed per device).
    dots_per_pixel : float
        Mean number of dots per pixel area.
    dot_sigma_px : float
        Gaussian radius of a dot, pixels.
    oversample : int
        Raster samples per pixel (per axis).
    min_depth_m : float
        The raster covers every surface from this distance outwards.

    Returns
    -------
    DotPattern
        A raster that covers the camera's view plus the shift ``f·b/min_depth``
        to the left and 8 px on every side; ``Poisson(dots_per_pixel · area)``
        dots at uniform positions with amplitudes uniform in [0.5, 1],
        normalised to a mean of 1. The same ``rng`` state gives the same
        pattern.
    """
    shift = camera.fx * baseline_m / min_depth_m
    margin = 8.0
    u0 = -shift - margin
    v0 = -margin
    width_px = camera.width + shift + 2 * margin
    height_px = camera.height + 2 * margin
    cols = int(np.ceil(width_px * oversample))
    rows = int(np.ceil(height_px * oversample))
    n = rng.poisson(dots_per_pixel * width_px * height_px)
    xs = rng.uniform(0.0, cols - 1.0, n)
    ys = rng.uniform(0.0, rows - 1.0, n)
    amps = rng.uniform(0.5, 1.0, n)
    raster = np.zeros((rows, cols), np.float64)
    _splat_dots(raster, xs, ys, amps, dot_sigma_px * oversample)
    raster /= raster.mean()
    return DotPattern(raster.astype(np.float32), float(u0), float(v0), int(oversample))


@njit(cache=True)
def _render_pattern(points, normals, lit, u_first, raster, pu0, pv0, os_, f, cx, cy,
                    baseline, ss, out):  # pragma: no cover - numba
    h, w = lit.shape
    rows, cols = raster.shape
    inv = 1.0 / ss
    for v in range(h):
        for u in range(w):
            if not lit[v, u]:
                out[v, u] = 0.0
                continue
            px, py, pz = points[v, u, 0], points[v, u, 1], points[v, u, 2]
            nx, ny, nz = normals[v, u, 0], normals[v, u, 1], normals[v, u, 2]
            npd = nx * px + ny * py + nz * pz
            acc = 0.0
            for j in range(ss):
                vs = v + (j + 0.5) * inv - 0.5
                ry = (vs - cy) / f
                for i in range(ss):
                    us = u + u_first + (i + 0.5) * inv - 0.5
                    rx = (us - cx) / f
                    # the sub-sample's ray meets the hit's tangent plane
                    den = nx * rx + ny * ry + nz
                    t = pz
                    if abs(den) > 1e-9:
                        t = npd / den
                        if t < 0.5 * pz or t > 2.0 * pz:
                            t = pz
                    up = f * (t * rx - baseline) / t + cx
                    vp = f * ry + cy
                    x = (up - pu0) * os_
                    y = (vp - pv0) * os_
                    ix = int(np.floor(x))
                    iy = int(np.floor(y))
                    if ix < 0 or iy < 0 or ix >= cols - 1 or iy >= rows - 1:
                        continue
                    fx_ = x - ix
                    fy_ = y - iy
                    acc += ((1.0 - fy_) * ((1.0 - fx_) * raster[iy, ix] + fx_ * raster[iy, ix + 1])
                            + fy_ * ((1.0 - fx_) * raster[iy + 1, ix]
                                     + fx_ * raster[iy + 1, ix + 1]))
            out[v, u] = acc * inv * inv


def render_pattern(points: np.ndarray, normals: np.ndarray, lit: np.ndarray,
                   pattern: DotPattern, camera: PinholeCamera, *, baseline_m: float,
                   u_first: int = 0, subsamples: int = PIXEL_SUBSAMPLES) -> np.ndarray:
    """The pattern each camera pixel sees, integrated over its footprint.

    Every pixel is split into ``subsamples`` x ``subsamples`` rays; each one
    meets the tangent plane of the pixel's hit, which is projected into the
    projector and sampled (bilinear). Nothing geometric is added: the pattern
    shifts by ``f·b/Z`` and is sheared by the surface's slant by itself.

    Parameters
    ----------
    points : (h, w, 3) float
        Hit points in the camera's optical frame, metres.
    normals : (h, w, 3) float
        Unit normals in the optical frame.
    lit : (h, w) bool
        False where no dot can land (projector shadow, nothing hit).
    pattern : DotPattern
        The projector's raster (:func:`dot_pattern`).
    camera : PinholeCamera
        The IR camera (only ``fx``, ``cx``, ``cy`` are used, square pixels).
    baseline_m : float
        Projector offset along the optical +x, metres.
    u_first : int
        Camera column of ``points[:, 0]`` (negative for a wider reference).
    subsamples : int
        Sub-samples per pixel and axis.

    Returns
    -------
    image : (h, w) float32
        Mean pattern value (1 = the pattern's average), 0 where not lit.
    """
    h, w = lit.shape
    out = np.zeros((h, w), np.float32)
    _render_pattern(np.ascontiguousarray(points, np.float64),
                    np.ascontiguousarray(normals, np.float64),
                    np.ascontiguousarray(lit, np.bool_), int(u_first), pattern.raster,
                    pattern.u0, pattern.v0, float(pattern.oversample), float(camera.fx),
                    float(camera.cx), float(camera.cy), float(baseline_m), int(subsamples), out)
    return out


def reference_image(pattern: DotPattern, camera: PinholeCamera, *, baseline_m: float,
                    reference_depth_m: float = REFERENCE_DEPTH_M, margin_px: int = 0,
                    subsamples: int = PIXEL_SUBSAMPLES) -> np.ndarray:
    """The stored reference: the pattern as the camera sees it on a plane.

    Parameters
    ----------
    pattern : DotPattern
        The projector's raster (:func:`dot_pattern`).
    camera : PinholeCamera
        The IR camera.
    baseline_m : float
        Projector offset along the optical +x, metres.
    reference_depth_m : float
        Distance of the fronto-parallel reference plane, metres.
    margin_px : int
        Extra columns on each side, so that shifted windows stay inside.
    subsamples : int
        Sub-samples per pixel and axis (:func:`render_pattern`).

    Returns
    -------
    reference : (height, width + 2·margin_px) float32
        Column ``c`` belongs to camera column ``c − margin_px``.
    """
    w = camera.width + 2 * margin_px
    vv, uu = np.mgrid[0:camera.height, 0:w].astype(float)
    uu -= margin_px
    z = np.full(uu.shape, float(reference_depth_m))
    points = np.stack([(uu - camera.cx) / camera.fx * z, (vv - camera.cy) / camera.fy * z, z],
                      axis=-1)
    normals = np.zeros_like(points)
    normals[..., 2] = -1.0
    lit = np.ones(uu.shape, bool)
    return render_pattern(points, normals, lit, pattern, camera, baseline_m=baseline_m,
                          u_first=-margin_px, subsamples=subsamples)


@lru_cache(maxsize=4)
def _device_pattern(width, height, focal, cx, cy, baseline, seed):
    camera = PinholeCamera(width, height, focal, focal, cx, cy)
    return dot_pattern(camera, baseline_m=baseline, rng=np.random.default_rng(seed))


@lru_cache(maxsize=4)
def _device_reference(width, height, focal, cx, cy, baseline, seed, margin):
    camera = PinholeCamera(width, height, focal, focal, cx, cy)
    pattern = _device_pattern(width, height, focal, cx, cy, baseline, seed)
    ref = reference_image(pattern, camera, baseline_m=baseline, margin_px=margin)
    ref.setflags(write=False)
    return ref


# --------------------------------------------------------------------------
# the IR camera
def expose(electrons: np.ndarray, *, rng: np.random.Generator, full_well_e: float = FULL_WELL_E,
           read_noise_e: float = READ_NOISE_E, adc_bits: int = ADC_BITS) -> np.ndarray:
    """Photo-electrons to a digital image: shot noise, read noise, full well, ADC.

    Parameters
    ----------
    electrons : (h, w) float
        Expected photo-electrons per pixel (clipped to 0–10 full wells).
    rng : numpy.random.Generator
        Draws the Poisson counts, then one normal per pixel.
    full_well_e, read_noise_e : float
        Full-well capacity and read noise (r.m.s.), electrons.
    adc_bits : int
        ADC resolution, bits.

    Returns
    -------
    image : (h, w) float32
        0–1 in steps of ``1/(2**adc_bits − 1)`` (1 = full well, saturated):
        ``round((Poisson(e) + N(0, read_noise_e)) / full_well_e · levels)``
        clipped to the levels.
    """
    e = rng.poisson(np.clip(electrons, 0.0, 10.0 * full_well_e)).astype(np.float64)
    e += rng.normal(0.0, read_noise_e, e.shape)
    levels = 2 ** adc_bits - 1
    dn = np.clip(np.round(e / full_well_e * levels), 0, levels)
    return (dn / levels).astype(np.float32)


# --------------------------------------------------------------------------
# correlation against the reference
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


# --------------------------------------------------------------------------
# the sensor
@dataclass(frozen=True)
class KinectFrame:
    """Everything one Kinect measurement produced.

    Attributes
    ----------
    ir : (h, w) float32
        IR image, 0–1 (1 = saturated).
    disparity : (h, w) float32
        Disparity against the reference plane, pixels, 1/8 px steps; nan = none.
    score : (h, w) float32
        ZNCC at the correlation peak.
    depth : (h, w) float32
        z-depth, metres; nan = no return.
    lit : (h, w) bool
        Where the projector's light reached the surface the pixel sees.
    """

    ir: np.ndarray
    disparity: np.ndarray
    score: np.ndarray
    depth: np.ndarray
    lit: np.ndarray


@dataclass(frozen=True)
class Kinect(DepthCamera):
    """Microsoft Kinect v1 (structured light); see the module docstring.

    Parameters
    ----------
    name : str
    config : bumperlab.scenario.KinectConfig
    min_segment_px : int
        Smallest segment of valid depth kept (step 6 of the module notes,
        :data:`MIN_SEGMENT_PX`); 0 keeps every valid pixel.
    """

    kind: str = field(default="kinect", init=False)
    min_segment_px: int = MIN_SEGMENT_PX
    intensity_name: ClassVar[str] = "ir"
    default_mount_height_m: ClassVar[float] = DEFAULT_MOUNT_HEIGHT_M

    # -- geometry ----------------------------------------------------------
    @property
    def camera(self) -> PinholeCamera:
        """The IR camera (depth is registered to it)."""
        w, h = self.config.resolution
        return PinholeCamera.from_focal(w, h, self.config.focal_px)

    @property
    def baseline_m(self) -> float:
        """Projector offset along the IR camera's +x (to its right), metres."""
        return float(self.config.baseline_m)

    @property
    def range_m(self) -> tuple[float, float]:
        """(min, max) depth the device reports: 0.8–4.0 m, near mode 0.4–3.0 m
        (:attr:`bumperlab.scenario.KinectConfig.range_m`, ordered by the scenario)."""
        return self.config.range_m

    @property
    def projector_position(self) -> np.ndarray:
        """(3,) projector centre in the vehicle frame, metres."""
        return transform_points(self.T_vehicle_sensor, [[self.baseline_m, 0.0, 0.0]])[0]

    @property
    def max_range_m(self) -> float:
        """The far end of the valid depth range, metres."""
        return float(self.range_m[1])

    @property
    def min_range_m(self) -> float:
        """The near end of the valid depth range (depth along the optical
        axis), metres: 0.8 m, 0.4 m in near mode; nearer depths are dropped."""
        return float(self.range_m[0])

    @property
    def effective_angular_resolution(self) -> tuple[float, float]:
        """The correlation window's angular size, radians (≈ 0.89°).

        :attr:`angular_resolution` is the pixel pitch (≈ 0.099°): the device
        returns one depth per pixel, and that bounds the points in a cell.
        Its effective lateral resolution is coarser: a depth is the
        correlation of a 9x9 window, so structures narrower than about half a
        window (≈ 0.45°, 2.3 cm at 3 m) rarely survive.
        """
        cam = self.camera
        return (self.config.window / cam.fx, self.config.window / cam.fy)

    def calibration(self) -> dict:
        """Intrinsics, baseline, range and ``T_vehicle_sensor`` as plain data.

        Returns
        -------
        dict
            ``kind``, ``intrinsics`` (:meth:`PinholeCamera.to_dict`, pixels),
            ``baseline_m``, ``reference_depth_m``, ``range_m`` [min, max]
            (metres), ``window`` (pixels), ``subpixel`` (steps per pixel),
            ``T_vehicle_sensor`` (nested lists).
        """
        lo, hi = self.range_m
        return self._calibration(intrinsics=self.camera.to_dict(), baseline_m=self.baseline_m,
                                 reference_depth_m=REFERENCE_DEPTH_M, range_m=[lo, hi],
                                 window=int(self.config.window),
                                 subpixel=int(self.config.subpixel))

    # -- measurement ---------------------------------------------------------
    def _pattern_seed(self) -> int:
        return int(getattr(self.config, "pattern_seed", PATTERN_SEED))

    def measure(self, scene, rng: np.random.Generator) -> KinectFrame:
        """Render the IR image and match it against the reference.

        Parameters
        ----------
        scene : bumperlab.world.scene.Scene
        rng : numpy.random.Generator
            Source of every noise draw of this frame.

        Returns
        -------
        KinectFrame
        """
        cam = self.camera
        b = self.baseline_m
        T = self.T_vehicle_sensor
        R, t = T[:3, :3], T[:3, 3]
        h, w = cam.height, cam.width
        # 1. camera rays
        dirs_opt = cam.pixel_rays().reshape(-1, 3)
        hits = scene.cast(np.broadcast_to(t, dirs_opt.shape), dirs_opt @ R.T)
        hit = hits.hit
        points = np.where(hit[:, None], hits.points, 0.0)
        # 2. rays from the projector to every hit point
        proj = self.projector_position
        to_p = proj - points
        r_p = np.linalg.norm(to_p, axis=1)
        lit = hit & (r_p > 0)
        cos_p = np.zeros(len(hit))
        if lit.any():
            d_p = -to_p[lit] / r_p[lit, None]
            shadow = scene.cast(np.broadcast_to(proj, d_p.shape), d_p)
            reach = shadow.distance >= r_p[lit] * (1.0 - 1e-4) - 1e-3
            cos_p[lit] = np.clip(np.einsum("ij,ij->i", hits.normals[lit], -d_p), 0.0, 1.0)
            lit[np.flatnonzero(lit)[~reach]] = False
            lit &= cos_p > 0.0
        # 3. IR image
        pts_opt = (points - t) @ R
        nrm_opt = np.where(hit[:, None], hits.normals, 0.0) @ R
        pattern = _device_pattern(w, h, cam.fx, cam.cx, cam.cy, b, self._pattern_seed())
        seen = render_pattern(pts_opt.reshape(h, w, 3), nrm_opt.reshape(h, w, 3),
                              lit.reshape(h, w), pattern, cam, baseline_m=b)
        with np.errstate(divide="ignore", invalid="ignore"):
            falloff = np.where(lit, cos_p / np.maximum(r_p, 1e-6) ** 2, 0.0).reshape(h, w)
        rho = albedo_at(scene, hits, band="ir", footprint_m=hits.distance / cam.fx)
        # retro-reflection, fading with the projector-camera observation angle
        retro = scene.material_array("retro")[hits.material]
        if retro.any():
            to_c = t - points
            cos_obs = np.einsum("ij,ij->i", to_c, to_p) / np.maximum(
                np.linalg.norm(to_c, axis=1) * r_p, 1e-12)
            alpha = np.arccos(np.clip(cos_obs, -1.0, 1.0))
            rho = rho + retro * np.exp(-(alpha / RETRO_ANGLE_RAD) ** 2)
        rho = rho.reshape(h, w)
        speckle = rng.gamma(SPECKLE_LOOKS, 1.0 / SPECKLE_LOOKS, (h, w))
        irradiance = PROJECTOR_IRRADIANCE_1M * seen * falloff * speckle + scene.ambient_ir
        ir = expose(ELECTRONS_PER_IRRADIANCE * rho * irradiance, rng=rng)
        # 4. correlation against the stored reference
        fb = cam.fx * b
        lo, hi = self.range_m
        d_min = fb / (SEARCH_FAR * hi) - fb / REFERENCE_DEPTH_M
        d_max = fb / (SEARCH_NEAR * lo) - fb / REFERENCE_DEPTH_M
        margin = int(np.ceil(max(abs(d_min), abs(d_max)))) + 4
        reference = _device_reference(w, h, cam.fx, cam.cx, cam.cy, b, self._pattern_seed(),
                                      margin)
        disparity, score = match_reference(ir, reference, d_min=d_min, d_max=d_max,
                                           ref_offset=margin, window=self.config.window,
                                           subpixel=self.config.subpixel)
        # 5b. the device drops small segments of depth (module notes, step 6)
        disparity = filter_small_segments(disparity, min_size_px=self.min_segment_px,
                                          max_diff_px=SEGMENT_MAX_DIFF_PX,
                                          subpixel=self.config.subpixel)
        depth = disparity_to_depth(disparity, focal_px=cam.fx, baseline_m=b)
        depth[(depth < lo) | (depth > hi)] = np.nan
        return KinectFrame(ir=ir, disparity=disparity, score=score,
                           depth=depth.astype(np.float32), lit=lit.reshape(h, w))

