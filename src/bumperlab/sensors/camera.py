"""A physically modelled grey-level camera: rays → radiance → electrons → 8 bit.

The image chain of one pixel, in order:

1. **Pixel area.** ``rays_per_pixel`` rays on a stratified, jittered
   sqrt(n) x sqrt(n) grid over the pixel (:meth:`PinholeCamera.pixel_rays`,
   rotated into the world by :func:`camera_rays`);
   the pixel value is the mean radiance of its rays, so an object thinner than
   a pixel darkens the pixel in proportion to the area it covers, as in a real
   camera (a 13 mm cable spans f·d/Z = 500·0.013/7 = 0.93 px at 7 m: a faint
   line, not a gap).
2. **Radiance.** The rays' first hits (:func:`bumperlab.world.raster.camera_first_hits`:
   what :meth:`Scene.cast` finds, by rasterisation) are shaded with
   :func:`bumperlab.world.shading.shade_visible` only (linear radiance, about
   1.0 for a white wall under the nominal light).
3. **Lens.** Natural cos⁴ vignetting: the irradiance on the sensor falls as
   cos⁴θ, θ the angle of the pixel centre's ray from the optical axis.
4. **Exposure.** Expected linear signal ``y = exposure · DN_PER_RADIANCE ·
   radiance · cos⁴θ`` in digital numbers (DN) of an 8-bit linear scale
   (0–255): a white wall nominally lit gives 200 DN, a grey wall of albedo 0.3
   ~60 DN, which gamma-encodes to mid-grey (~130), so the default scenes give a
   mid-grey image that does not saturate.
5. **Sensor noise.** Poisson–Gaussian, σ² = a·y + b (y in linear DN; a is the
   DN per photo-electron, b the read-noise variance in DN²), drawn as one
   heteroscedastic Gaussian per pixel (Foi et al. 2008), which is accurate
   where y/a (the electron count) is more than a few electrons.
6. **Encoding.** Clip to [0, 255] (saturation), gamma-encode
   ``255·(y/255)^(1/γ)`` (γ = 1 keeps the linear signal) and round to uint8.

References
----------
.. [1] A. Foi, M. Trimeche, V. Katkovnik, K. Egiazarian, "Practical
   Poissonian-Gaussian noise modeling and fitting for single-image raw-data",
   IEEE Trans. Image Processing 17(10), 2008.
"""

from __future__ import annotations

from functools import lru_cache
from time import perf_counter

import numpy as np

from bumperlab.geometry import PinholeCamera, grid_side
from bumperlab.world.raster import camera_first_hits
from bumperlab.world.shading import shade_visible

#: Linear DN that a radiance of 1.0 (a white wall under the nominal light)
#: gives at ``exposure=1`` on the optical axis.
DN_PER_RADIANCE = 200.0

#: Full scale of the linear signal, DN (saturation).
FULL_SCALE_DN = 255.0

#: Linear DN that automatic exposure puts the median pixel at (18 % grey;
#: 0.18^(1/2.2)·255 ≈ 117 after gamma 2.2).
AUTO_EXPOSURE_TARGET_DN = 0.18 * FULL_SCALE_DN

#: Range automatic exposure may choose from (a real iris and shutter have limits).
AUTO_EXPOSURE_LIMITS = (1.0 / 64.0, 64.0)

#: Rays cast and shaded per call at most (whole rows: 51 rows of 640 pixels
#: at 4 rays per pixel).
_BLOCK_RAYS = 1 << 17


def _check_pose(T: np.ndarray) -> np.ndarray:
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"T_world_camera must be a finite (4, 4) transform, got shape {T.shape}")
    return T


def _check_image(a: np.ndarray, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim != 2:
        raise ValueError(f"{name} must be a (h, w) array, got shape {a.shape}")
    return a


def camera_rays(camera: PinholeCamera, R_world_camera: np.ndarray, rays_per_pixel: int = 1,
                rng: np.random.Generator | None = None) -> np.ndarray:
    """Unit ray directions of every pixel sample, rotated into the world frame.

    ``camera.pixel_rays(rays_per_pixel, rng, rotation=R_world_camera)``
    (:meth:`PinholeCamera.pixel_rays`: the strata, the jitter drawn from
    ``rng`` and the rotation in one fused pass), flattened.

    Parameters
    ----------
    camera : PinholeCamera
    R_world_camera : (3, 3) float
        Rotation of the optical frame in the world frame.
    rays_per_pixel : int
        A square number.
    rng : numpy.random.Generator, optional
        Jitter source (two arrays of ``(h, w, rays_per_pixel)`` uniforms, u
        then v); without it the strata centres.

    Returns
    -------
    dirs : (height * width * rays_per_pixel, 3) float64
        Raster order, the samples of a pixel consecutive.
    """
    if grid_side(rays_per_pixel) is None:
        raise ValueError(f"rays_per_pixel must be a square number, got {rays_per_pixel}")
    R = np.asarray(R_world_camera, dtype=np.float64)
    if R.shape != (3, 3):
        raise ValueError(f"R_world_camera must be (3, 3), got {R.shape}")
    return camera.pixel_rays(rays_per_pixel, rng, rotation=R).reshape(-1, 3)


def render_radiance(scene, camera: PinholeCamera, T_world_camera: np.ndarray, *,
                    rays_per_pixel: int = 4, rng: np.random.Generator | None = None,
                    timings: dict | None = None) -> np.ndarray:
    """Mean scene radiance over each pixel's area (before the lens and sensor).

    Parameters
    ----------
    scene : bumperlab.world.scene.Scene
    camera : PinholeCamera
        Rectified intrinsics.
    T_world_camera : (4, 4) float
        Pose of the camera's optical frame (x right, y down, z forward) in the
        world frame.
    rays_per_pixel : int
        A square number of rays per pixel on a stratified grid.
    rng : numpy.random.Generator, optional
        Jitters each ray inside its stratum (draws ``2·h·w·rays_per_pixel``
        uniforms; none at one ray per pixel); without it the strata centres
        are used.
    timings : dict, optional
        When given, the milliseconds spent in ``"rays"``, ``"cast"`` and
        ``"shade"`` are added to it (for benchmarks).

    Returns
    -------
    radiance : (height, width) float64
        Linear radiance; 0 where no ray hit anything.
    """
    T = _check_pose(T_world_camera)
    if int(rays_per_pixel) != rays_per_pixel or rays_per_pixel < 1:
        raise ValueError(f"rays_per_pixel must be a positive integer, got {rays_per_pixel}")
    t_start = perf_counter()
    rays = camera_rays(camera, T[:3, :3], int(rays_per_pixel), rng)
    # Angle between neighbouring rays: textures are filtered to one ray's
    # footprint, and the pixel's own average does the rest.
    ray_angle = 1.0 / (max(camera.fx, camera.fy) * np.sqrt(rays_per_pixel))
    n = len(rays)
    radiance = np.empty(n)
    spent = {"rays": perf_counter() - t_start, "cast": 0.0, "shade": 0.0}
    # Blocks of whole rows: the result does not depend on the block size, but
    # cache-sized arrays make casting and shading ~1.4x faster than one call.
    per_row = camera.width * int(rays_per_pixel)
    rows = max(1, _BLOCK_RAYS // per_row)
    for row0 in range(0, camera.height, rows):
        t1 = perf_counter()
        block = slice(row0 * per_row, min(row0 + rows, camera.height) * per_row)
        dirs = rays[block]
        hits = camera_first_hits(scene, camera, T, dirs, row0=row0,
                                 samples_per_pixel=int(rays_per_pixel))
        t2 = perf_counter()
        radiance[block] = shade_visible(scene, hits, dirs, pixel_angle_rad=ray_angle)
        t3 = perf_counter()
        spent["cast"] += t2 - t1
        spent["shade"] += t3 - t2
    if timings is not None:
        for key, dt in spent.items():
            timings[key] = timings.get(key, 0.0) + 1e3 * dt
    return _pixel_means(radiance, camera.height, camera.width)


def _pixel_means(rays: np.ndarray, height: int, width: int) -> np.ndarray:
    """Mean of each pixel's consecutive samples, as ``mean(axis=2)`` sums them
    (in order, up to 8 samples), in a third of its time."""
    per = rays.reshape(height * width, -1)
    if per.shape[1] > 8:        # numpy sums longer runs pairwise
        return per.mean(axis=1).reshape(height, width)
    acc = per[:, 0].copy()
    for k in range(1, per.shape[1]):
        acc += per[:, k]
    acc /= per.shape[1]
    return acc.reshape(height, width)


@lru_cache(maxsize=16)
def cos4_vignetting(camera: PinholeCamera) -> np.ndarray:
    """Natural vignetting cos⁴θ of each pixel.

    Parameters
    ----------
    camera : PinholeCamera

    Returns
    -------
    factor : (height, width) float64, read-only
        cos⁴ of the angle between the pixel centre's ray and the optical axis;
        1 at the principal point. Cached per camera.
    """
    cos = camera.pixel_rays(1)[:, :, 0, 2]
    factor = cos**4
    factor.setflags(write=False)
    return factor


def auto_exposure_value(radiance: np.ndarray, *, vignetting: np.ndarray | None = None,
                        target_dn: float = AUTO_EXPOSURE_TARGET_DN) -> float:
    """Exposure that puts the median pixel at ``target_dn`` (deterministic).

    Parameters
    ----------
    radiance : (h, w) float
        Pixel radiance from :func:`render_radiance`.
    vignetting : (h, w) float, optional
        The lens' falloff, applied before the median.
    target_dn : float
        Linear DN wanted for the median pixel.

    Returns
    -------
    exposure : float
        Clipped to :data:`AUTO_EXPOSURE_LIMITS`; 1.0 when the median is 0 (a
        mostly empty view).
    """
    radiance = _check_image(radiance, "radiance")
    signal = radiance if vignetting is None else radiance * vignetting
    median = float(np.median(signal)) * DN_PER_RADIANCE
    if median <= 0.0:
        return 1.0
    return float(np.clip(target_dn / median, *AUTO_EXPOSURE_LIMITS))


def radiance_to_dn(radiance: np.ndarray, *, exposure: float = 1.0,
                   vignetting: np.ndarray | None = None) -> np.ndarray:
    """Expected linear signal of each pixel, DN.

    Parameters
    ----------
    radiance : (h, w) float
    exposure : float
        Relative exposure (shutter x aperture x gain); 1 maps a white wall
        nominally lit to :data:`DN_PER_RADIANCE`.
    vignetting : (h, w) float, optional
        Lens falloff factor (:func:`cos4_vignetting`).

    Returns
    -------
    y : (h, w) float64
        Expected linear DN, not clipped.
    """
    radiance = _check_image(radiance, "radiance")
    if not exposure > 0:
        raise ValueError(f"exposure must be positive, got {exposure}")
    y = radiance * (exposure * DN_PER_RADIANCE)
    if vignetting is not None:
        y *= vignetting
    return y


def add_sensor_noise(dn: np.ndarray, *, noise_a: float = 0.4, noise_b: float = 1.0,
                     rng: np.random.Generator, gain: float = 1.0) -> np.ndarray:
    """Poisson–Gaussian sensor noise, σ² = a·g·y + b·g² (g the analogue gain).

    Parameters
    ----------
    dn : (h, w) float
        Expected linear signal y, DN.
    noise_a : float
        Signal-dependent (shot-noise) coefficient, DN per electron.
    noise_b : float
        Signal-independent (read-noise) variance, DN².
    rng : numpy.random.Generator
        Draws one standard normal per pixel, in raster order.
    gain : float
        Analogue gain behind ``dn`` (:mod:`bumperlab.sensors.exposure`), >= 1.

    Returns
    -------
    noisy : (h, w) float64
        ``y + sqrt(a·g·max(y, 0) + b·g²)·n`` with n ~ N(0, 1); not clipped.
    """
    dn = _check_image(dn, "dn")
    if noise_a < 0 or noise_b < 0 or not gain >= 1:
        raise ValueError(f"noise_a and noise_b must be >= 0 and gain >= 1, got "
                         f"{noise_a}, {noise_b}, {gain}")
    sigma = np.sqrt(noise_a * gain * np.maximum(dn, 0.0) + noise_b * gain * gain)
    return dn + sigma * rng.standard_normal(dn.shape)


def encode_8bit(dn: np.ndarray, *, gamma: float = 2.2) -> np.ndarray:
    """Saturate, gamma-encode and quantise a linear signal.

    Parameters
    ----------
    dn : (h, w) float
        Linear signal, DN (0–255 full scale).
    gamma : float
        Display gamma; the output is ``255·(y/255)^(1/gamma)``; 1 keeps the
        signal linear.

    Returns
    -------
    image : (h, w) uint8
    """
    dn = _check_image(dn, "dn")
    if not gamma > 0:
        raise ValueError(f"gamma must be positive, got {gamma}")
    x = np.clip(dn, 0.0, FULL_SCALE_DN)
    if gamma != 1.0:
        x /= FULL_SCALE_DN
        np.power(x, 1.0 / gamma, out=x)
        x *= FULL_SCALE_DN
    return np.rint(x).astype(np.uint8)


def render_image(scene, camera: PinholeCamera, T_world_camera: np.ndarray, *,
                 rays_per_pixel: int = 4, exposure: float = 1.0, gamma: float = 2.2,
                 noise_a: float = 0.4, noise_b: float = 1.0, vignetting: bool = True,
                 auto_exposure: bool = False,
                 rng: np.random.Generator | None) -> np.ndarray:
    """Render one 8-bit grey image of a scene.

    Parameters
    ----------
    scene, camera, T_world_camera
        As in :func:`render_radiance` (``T_world_camera``: the optical frame,
        x right, y down, z forward).
    rays_per_pixel : int
        Square number of jittered, stratified rays averaged per pixel.
    exposure : float
        Relative exposure (see :func:`radiance_to_dn`); beyond the shutter's
        limit it is gain (:func:`~bumperlab.sensors.exposure.split_exposure`).
    gamma : float
        Encoding gamma (see :func:`encode_8bit`).
    noise_a, noise_b : float
        Sensor noise σ² = a·y + b, y in linear DN (see :func:`add_sensor_noise`).
    vignetting : bool
        Apply cos⁴ lens falloff.
    auto_exposure : bool
        Replace ``exposure`` by the one that puts the median pixel at 18 % grey
        (:func:`auto_exposure_value`); deterministic.
    rng : numpy.random.Generator or None
        Source of the ray jitter, then of the noise (that order). None is only
        allowed for a noise-free image (``noise_a == noise_b == 0``); the rays
        then sit at the strata centres.

    Returns
    -------
    image : (height, width) uint8

    Examples
    --------
    >>> import numpy as np
    >>> from bumperlab.geometry import PinholeCamera, sensor_mount_pose
    >>> from bumperlab.world.scene import Scene
    >>> img = render_image(Scene.from_objects([]), PinholeCamera.from_focal(64, 48, 50.0),
    ...                    sensor_mount_pose(0.9), rng=np.random.default_rng(0))
    >>> img.shape, img.dtype
    ((48, 64), dtype('uint8'))
    """
    if rng is None and (noise_a > 0 or noise_b > 0):
        raise ValueError("render_image needs an rng for the sensor noise "
                         "(or noise_a=0 and noise_b=0 for a noise-free image)")
    radiance = render_radiance(scene, camera, T_world_camera, rays_per_pixel=rays_per_pixel,
                               rng=rng)
    vig = cos4_vignetting(camera) if vignetting else None
    if auto_exposure:
        exposure = auto_exposure_value(radiance, vignetting=vig)
    from bumperlab.sensors.exposure import split_exposure

    shutter, gain = split_exposure(exposure)
    return sensor_image(radiance, exposure=shutter * gain, vignetting=vig, gamma=gamma,
                        noise_a=noise_a, noise_b=noise_b, rng=rng, gain=gain)


def sensor_image(radiance: np.ndarray, *, exposure: float = 1.0,
                 vignetting: np.ndarray | None = None, gamma: float = 2.2,
                 noise_a: float = 0.4, noise_b: float = 1.0,
                 rng: np.random.Generator | None, gain: float = 1.0) -> np.ndarray:
    """Steps 3–6 of the chain: lens falloff, exposure, noise, 8-bit encoding.

    Parameters
    ----------
    radiance : (h, w) float
        Pixel radiance (:func:`render_radiance`).
    exposure : float
    vignetting : (h, w) float, optional
        Lens falloff factor (:func:`cos4_vignetting`); None for none.
    gamma : float
    noise_a, noise_b : float
    rng : numpy.random.Generator or None
        None only when both noise terms are 0.
    gain : float
        The part of ``exposure`` that is analogue gain (it amplifies the
        noise too, :func:`add_sensor_noise`); 1 for none.

    Returns
    -------
    image : (h, w) uint8
    """
    y = radiance_to_dn(radiance, exposure=exposure, vignetting=vignetting)
    if noise_a > 0 or noise_b > 0:
        if rng is None:
            raise ValueError("sensor noise needs an rng")
        y = add_sensor_noise(y, noise_a=noise_a, noise_b=noise_b, rng=rng, gain=gain)
    return encode_8bit(y, gamma=gamma)
