"""The Kinect's dot pattern: drawn once, painted onto surfaces, stored as a reference.

The projector shares the IR camera's intrinsics, so projector pixel
coordinates are comparable with camera pixels. :func:`dot_pattern` draws the
pattern (a fixed seed per device, see :mod:`bumperlab.sensors.kinect`);
:func:`render_pattern` gives what each camera pixel sees of it: the pattern
integrated over the pixel's footprint (4x4 sub-samples on the tangent plane of
the hit, each projected into the projector), as the projector would paint it
there. Nothing geometric is added: the pattern shifts by ``f·b/Z`` and is
sheared by a slanted surface by itself. :func:`reference_image` is the stored
reference the device matches against: the pattern as the camera sees it on a
plane at :data:`REFERENCE_DEPTH_M`, noise-free.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from bumperlab.geometry import PinholeCamera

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
#: Closest distance the pattern raster covers, metres (projector field).
_PATTERN_MIN_DEPTH_M = 0.25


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
