"""Microsoft Kinect (v1), simulated from how it measures: structured light.

An IR projector sits ``baseline_m`` (7.5 cm) to the right of the IR camera
(optical +x), looks the same way and throws a fixed pseudo-random dot pattern
into the scene. :meth:`Kinect.measure`

1. casts one ray per IR-camera pixel (640x480, f = 580 px, 57.8° x 44.9°);
2. casts a ray from the projector to every hit point: where it is blocked, or
   the surface faces away from the projector, no dot lands (projector shadow);
3. renders the IR image: the pattern over each pixel's footprint
   (:mod:`bumperlab.sensors.kinect_pattern`), scaled by IR reflectance
   (:func:`albedo_at`, band "ir"), the cosine of incidence and 1/r² from the
   projector, times laser speckle (gamma-distributed per pixel), plus the
   ambient infrared ``Scene.ambient_ir`` on the same surface; :func:`expose`
   counts photo-electrons at a fixed exposure, so daylight floods the sensor;
4. matches it against the stored reference and keeps strong, unique peaks in
   large enough segments (steps 4–6, :mod:`bumperlab.sensors.kinect_matching`).

Depth noise is not added: it emerges from speckle, shot noise and the 1/8 px
quantisation and matches Khoshelham & Elberink's σ_Z ≈ 1.43e-3·Z² (:func:`khoshelham_sigma`;
:data:`SPECKLE_LOOKS` is the one device constant tuned against that model).

Infrared is in the units of :mod:`bumperlab.world.environments` (a point
lamp's intensity / r²; this projector, ~60 mW at 830 nm over 57° x 43°, has
intensity 1.0). ``Scene.ambient_ir`` is ~0.01 under fluorescent light, ~0.1
under incandescent bulbs and ~5 with daylight through windows: daylight on a
surface brighter than ~0.27 in the IR fills the wells (the image washes out
white), on darker ones its shot noise buries the dots at range.
Retro-reflectors return ``Material.retro`` times a white surface, fading with
the projector–camera observation angle seen from the hit
(:data:`RETRO_ANGLE_RAD`). The dot pattern is the device's, drawn from its own
Generator seeded with ``config.pattern_seed`` (:data:`PATTERN_SEED`), the same
for every Kinect of a campaign; noise comes from the ``rng`` of a capture.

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

import numpy as np

from bumperlab.geometry import PinholeCamera, transform_points
from bumperlab.sensors.base import DepthCamera, in_world
from bumperlab.sensors.kinect_matching import (MIN_SEGMENT_PX, SEGMENT_MAX_DIFF_PX,
                                               disparity_to_depth, filter_small_segments,
                                               match_reference)
from bumperlab.sensors.kinect_pattern import (REFERENCE_DEPTH_M, dot_pattern, reference_image,
                                              render_pattern)
from bumperlab.world.shading import albedo_at

#: Default height of the IR camera's optical centre above the floor, metres.
DEFAULT_MOUNT_HEIGHT_M = 0.9
#: Seed of the device's dot pattern (the Kinect's release day, 2010-11-04).
PATTERN_SEED = 20101104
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
#: The correlator searches depths from SEARCH_NEAR·min to SEARCH_FAR·max of
#: the reported range.
SEARCH_NEAR = 0.75
SEARCH_FAR = 2.0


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


# --------------------------------------------------------------------------
# the device's stored pattern and reference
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

    Default mount: the IR camera 0.9 m above the floor at the vehicle origin,
    looking forward, level (the thesis mounted its sensors low at the front of
    the robot); ``mount_height_m``, ``tilt_deg``, ``yaw_deg``, ``mount_x_m``
    and ``mount_y_m`` override it. ``T_vehicle_sensor`` is the IR camera's
    optical frame; the depth image is registered to it.

    Parameters
    ----------
    name : str
    config : bumperlab.scenario.KinectConfig
    min_segment_px : int
        Smallest segment of valid depth kept (step 6 of
        :mod:`bumperlab.sensors.kinect_matching`, :data:`MIN_SEGMENT_PX`); 0
        keeps every valid pixel.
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

    def measure(self, scene, rng: np.random.Generator, *, T_world_vehicle=None) -> KinectFrame:
        """Render the IR image and match it against the reference.

        Parameters
        ----------
        scene : bumperlab.world.scene.Scene
        rng : numpy.random.Generator
            Source of every noise draw of this frame.
        T_world_vehicle : (4, 4) array_like, optional
            Where the vehicle stands (:func:`~bumperlab.sensors.base.in_world`).

        Returns
        -------
        KinectFrame
        """
        cam = self.camera
        b = self.baseline_m
        T = in_world(T_world_vehicle, self.T_vehicle_sensor)
        R, t = T[:3, :3], T[:3, 3]
        h, w = cam.height, cam.width
        # 1. camera rays
        dirs_opt = cam.pixel_rays().reshape(-1, 3)
        hits = scene.cast(np.broadcast_to(t, dirs_opt.shape), dirs_opt @ R.T)
        hit = hits.hit
        points = np.where(hit[:, None], hits.points, 0.0)
        # 2. rays from the projector to every hit point
        proj = transform_points(T, [[b, 0.0, 0.0]])[0]   # the projector, where the rays are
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
        # 5b. the device drops small segments of depth (kinect_matching, step 6)
        disparity = filter_small_segments(disparity, min_size_px=self.min_segment_px,
                                          max_diff_px=SEGMENT_MAX_DIFF_PX,
                                          subpixel=self.config.subpixel)
        depth = disparity_to_depth(disparity, focal_px=cam.fx, baseline_m=b)
        depth[(depth < lo) | (depth > hi)] = np.nan
        return KinectFrame(ir=ir, disparity=disparity, score=score,
                           depth=depth.astype(np.float32), lit=lit.reshape(h, w))
