"""Mesa SwissRanger SR3000 time-of-flight camera, simulated from how it measures.

LEDs next to the lens light the scene with infrared modulated at
``modulation_hz`` (20 MHz). Every pixel of the 176x144 lock-in sensor
(47.5° x 39.6°, f ≈ 200 px) integrates the returning light of its whole
footprint: :meth:`TofCamera.measure` casts ``config.subrays`` (≥ 16, a
jittered stratified grid) rays per pixel and adds their returns as phasors,

    S = Σ_i a_i · exp(j·4π·f_mod·r_i / c),   a_i ∝ ρ_i·cos θ_i / r_i²,

with ρ the IR reflectance (:func:`albedo_at`, band "ir", plus the
retro-reflective gain) and θ the incidence. A pixel that sees a thin bar and
the wall behind gets the sum of both phasors: a distance in between (a
"flying pixel"), nearer the brighter one. The lens spreads the light a little
and, if asked, scatters it (:mod:`bumperlab.sensors.tof_optics`); the pixel
samples and demodulates it (:mod:`bumperlab.sensors.tof_demodulation`); the
driver median-filters the distances (:func:`median_filter_range`); a pixel
whose amplitude is below the threshold, or whose samples saturate, is
invalid. The depth image holds the z-depth ``R·cos`` of the centre ray.

Infrared irradiance is in the units of :mod:`bumperlab.world.environments`
(a Kinect-class projector has intensity 1.0): the SR3000's 55 LEDs give a mean
of :data:`LED_IRRADIANCE_1M` = 20 at 1 m, and its band filter, about twice as
wide as the Kinect's, collects :data:`AMBIENT_BAND_FACTOR` times
``Scene.ambient_ir``. Default mount: the optical centre 0.9 m above the floor
at the vehicle origin, level, like the Kinect; the scenario's ``mount_*``,
``tilt_deg`` and ``yaw_deg`` override it. ``T_vehicle_sensor`` is the
optical frame.

Why the scattering is off, what the model makes of the thesis' thin items,
the basis of the lens blur and the median filter, with the rates measured:
``docs/decisions/006-tof-sensor-model.md``.

References
----------
M. Keller, A. Kolb, "Real-time simulation of time-of-flight sensors",
Simulation Modelling Practice and Theory 17 (2009) 967–978. MESA Imaging,
libMesaSR ``definesSR.h`` (2008), enum ``AcquireMode``; the pixel's and the
optics' sources are in their modules.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import cv2
import numpy as np

from bumperlab.errors import InputError
from bumperlab.geometry import PinholeCamera
from bumperlab.sensors.base import DepthCamera, in_world
from bumperlab.sensors.tof_demodulation import (FULL_WELL_E, SPEED_OF_LIGHT, demodulate,
                                                sample_correlation, unambiguous_range)
from bumperlab.sensors.tof_optics import lens_blur, scatter
from bumperlab.world.shading import albedo_at

#: Default height of the optical centre above the floor, metres (as the Kinect).
DEFAULT_MOUNT_HEIGHT_M = 0.9
#: Mean LED irradiance at 1 m, normal incidence (scene infrared units).
LED_IRRADIANCE_1M = 20.0
#: Ambient infrared the sensor collects per unit of ``Scene.ambient_ir``
#: (its band filter is wider than the Kinect's).
AMBIENT_BAND_FACTOR = 2.0
#: Electrons per sample (half-period tap) per unit irradiance on a white
#: Lambertian surface.
ELECTRONS_PER_IRRADIANCE = 15_000.0
#: LED modulation depth times the pixel's demodulation contrast.
DEMODULATION_CONTRAST = 0.5
#: Dark-current electrons per sample.
DARK_E = 200.0
#: Kernel of the SR3000's default on-camera median filter (Mesa's
#: ``AM_MEDIAN``, "a 3x3 median filter"), pixels per side.
MEDIAN_KERNEL_PX = 3
#: Default validity threshold on the amplitude image (0–1; 2.5e-4 is an
#: amplitude A of ~110 e-, about 9 σ of the dark noise: a black (0.1)
#: surface stays valid to ~12 m, wrap-around included).
AMPLITUDE_THRESHOLD = 2.5e-4
#: Reflectance of the darkest target the camera must vouch for: ANSI/ITSDF
#: B56.5's test pieces are "black, reflectance < 6 % (if optical)"
#: (:mod:`bumperlab.rig.standards`).
DARKEST_TARGET_REFLECTANCE = 0.06
#: Reflectance of the brightest Lambertian target the camera must vouch for
#: (white paint reflects 0.85 in the near infrared; 1.0 bounds every matte
#: surface; a retro-reflector saturates farther, see decision 006).
BRIGHTEST_TARGET_REFLECTANCE = 1.0


def median_filter_range(range_m: np.ndarray, kernel_px: int = MEDIAN_KERNEL_PX) -> np.ndarray:
    """The SR3000 driver's median filter (``AM_MEDIAN``) on a distance image.

    Mesa's suggested default acquisition mode for the SR3000 is
    ``AM_COR_FIX_PTRN | AM_MEDIAN``, so the camera hands over its distances
    3x3 median filtered: a structure one pixel wide is replaced by its
    surroundings, one two pixels wide stays (decision 006).

    Parameters
    ----------
    range_m : (h, w) float
        Distance of every pixel, metres (finite everywhere: the camera
        computes a distance for each pixel before any threshold).
    kernel_px : int
        Odd side of the square window, pixels (3 on the SR3000; 1 = off).

    Returns
    -------
    filtered : (h, w) float64
        Median of each pixel's ``kernel_px`` x ``kernel_px`` neighbourhood,
        metres; the border repeats the edge pixels.

    Examples
    --------
    A one-pixel-wide line at 2.5 m before a wall at 3 m is replaced by the
    wall, a two-pixel-wide one stays:

    >>> img = np.full((5, 7), 3.0); img[:, 3] = 2.5
    >>> float(median_filter_range(img)[2, 3])
    3.0
    >>> img[:, 4] = 2.5
    >>> float(median_filter_range(img)[2, 3])
    2.5
    """
    k = int(kernel_px)
    if k < 1 or k % 2 != 1:
        raise InputError(f"TOF median filter: the kernel must be odd and >= 1, got {kernel_px}")
    if k == 1:
        return np.asarray(range_m, np.float64)
    # cv2.medianBlur takes float32 for 3x3 and 5x5 only (float32 resolves
    # 0.5 µm at 7.5 m, far below the range noise)
    if k in (3, 5):
        return cv2.medianBlur(np.ascontiguousarray(range_m, np.float32), k).astype(np.float64)
    from scipy.ndimage import median_filter
    return median_filter(np.asarray(range_m, np.float64), size=k, mode="nearest")



@dataclass(frozen=True)
class TofFrame:
    """Everything one TOF measurement produced.

    Attributes
    ----------
    range_m : (h, w) float32
        Radial distance along the pixel's centre ray, metres (wrapped);
        nan = invalid.
    depth : (h, w) float32
        z-depth, metres; nan = invalid.
    amplitude_e : (h, w) float32
        Lange's A, electrons per sample.
    offset_e : (h, w) float32
        Lange's B, electrons per sample.
    amplitude : (h, w) float32
        The amplitude image, 0–1 (1 = a saturating return).
    saturated : (h, w) bool
    """

    range_m: np.ndarray
    depth: np.ndarray
    amplitude_e: np.ndarray
    offset_e: np.ndarray
    amplitude: np.ndarray
    saturated: np.ndarray


@dataclass(frozen=True)
class TofCamera(DepthCamera):
    """Mesa SwissRanger SR3000 (continuous-wave TOF); see the module docstring.

    Parameters
    ----------
    name : str
    config : bumperlab.scenario.TofConfig
    median_filter : bool
        Apply the driver's default 3x3 median filter (``AM_MEDIAN``,
        :func:`median_filter_range`) to the distance image; False gives the
        raw distances. A ``median_filter`` key of the scenario's entry, where
        the scenario schema has one and it is not None, takes precedence.
    scattering : bool
        Add the light scattered inside the lens and housing
        (:func:`~bumperlab.sensors.tof_optics.scatter`, Mure-Dubois & Hügli's
        SR3000 kernel; off by default, see decision 006); False gives an
        ideal camera. A ``scattering`` key of the scenario's entry, where the
        schema has one and it is not None, takes precedence.
    """

    kind: str = field(default="tof", init=False)
    median_filter: bool = True
    scattering: bool = False
    intensity_name: ClassVar[str] = "amplitude"
    default_mount_height_m: ClassVar[float] = DEFAULT_MOUNT_HEIGHT_M

    # -- geometry ----------------------------------------------------------
    @property
    def camera(self) -> PinholeCamera:
        """176x144 pixels, square, from the horizontal field of view."""
        w, h = self.config.resolution
        return PinholeCamera.from_fov(w, h, self.config.hfov_deg)

    @property
    def modulation_hz(self) -> float:
        """Modulation frequency of the LEDs, Hz (20 MHz on the SR3000)."""
        return float(self.config.modulation_hz)

    @property
    def unambiguous_range_m(self) -> float:
        """``c/(2·f_mod)``, metres."""
        return unambiguous_range(self.modulation_hz)

    @property
    def median_filtered(self) -> bool:
        """Whether the distance image is 3x3 median filtered (``AM_MEDIAN``)."""
        m = getattr(self.config, "median_filter", None)
        return bool(self.median_filter if m is None else m)

    @property
    def scatters(self) -> bool:
        """Whether the in-camera scattering is simulated."""
        m = getattr(self.config, "scattering", None)
        return bool(self.scattering if m is None else m)

    @property
    def amplitude_threshold(self) -> float:
        """Smallest valid amplitude, in the amplitude image's 0–1 units."""
        t = self.config.amplitude_threshold
        return AMPLITUDE_THRESHOLD if t is None else float(t)

    def detection_range_m(self, reflectance: float = DARKEST_TARGET_REFLECTANCE) -> float:
        """How far a dark target still returns a valid pixel.

        A Lambertian target of ``reflectance`` facing the camera returns the
        amplitude ``A = DEMODULATION_CONTRAST · ELECTRONS_PER_IRRADIANCE · ρ ·
        LED_IRRADIANCE_1M / r²`` electrons; beyond the distance where ``A``
        falls to the amplitude threshold its pixels are invalid, and a
        missing pixel does not say the space in front of it is free.

        Parameters
        ----------
        reflectance : float
            The target's near-infrared reflectance, 0–1 (default
            :data:`DARKEST_TARGET_REFLECTANCE`, the standards' black pieces).

        Returns
        -------
        float
            Metres along the optical axis (inf with a zero threshold).

        Examples
        --------
        >>> from bumperlab.scenario import TofConfig
        >>> round(TofCamera(name="tof", config=TofConfig(kind="tof")).detection_range_m(), 1)
        8.9
        """
        a_min = self.amplitude_threshold * self._saturating_amplitude()
        if a_min <= 0:
            return float("inf")
        a_1m = DEMODULATION_CONTRAST * ELECTRONS_PER_IRRADIANCE * reflectance * LED_IRRADIANCE_1M
        return float(np.sqrt(a_1m / a_min))

    @property
    def max_range_m(self) -> float:
        """How far the camera vouches for free space, metres: the unambiguous
        range c/(2·f_mod) (beyond it, depth wraps), or less when a raised
        amplitude threshold blanks the standards' black test pieces nearer
        (:meth:`detection_range_m`). The bumper's range rule then turns its
        CLEAR into SLOW."""
        return float(min(self.unambiguous_range_m, self.detection_range_m()))

    def saturation_range_m(self, reflectance: float = BRIGHTEST_TARGET_REFLECTANCE) -> float:
        """Nearer than this, a target facing the camera saturates its pixels.

        Its brightest sample, ``(1 + DEMODULATION_CONTRAST·2/π) ·
        ELECTRONS_PER_IRRADIANCE · ρ · LED_IRRADIANCE_1M / r²`` electrons
        (ambient light and dark current left out: they only add), fills the
        well (:data:`FULL_WELL_E`), and a saturated pixel is no return.

        Parameters
        ----------
        reflectance : float
            Near-infrared reflectance, 0–1 (default
            :data:`BRIGHTEST_TARGET_REFLECTANCE`).

        Returns
        -------
        float
            Metres from the camera.

        Examples
        --------
        >>> from bumperlab.scenario import TofConfig
        >>> round(TofCamera(name="tof", config=TofConfig(kind="tof")).saturation_range_m(), 2)
        0.57
        """
        peak_1m = ((1.0 + DEMODULATION_CONTRAST * 2.0 / np.pi) * ELECTRONS_PER_IRRADIANCE
                   * reflectance * LED_IRRADIANCE_1M)
        return float(np.sqrt(peak_1m / FULL_WELL_E))

    @property
    def min_range_m(self) -> float:
        """The nearest distance (from the lens) at which the camera measures
        every Lambertian target: a white one nearer saturates
        (:meth:`saturation_range_m`); the phase itself has no minimum."""
        return self.saturation_range_m()

    def distance_m(self, points: np.ndarray) -> np.ndarray:
        """Distance from the lens, metres: the camera measures range along
        each ray (its phase), and its limits are ranges."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        return np.linalg.norm(p - self.T_vehicle_sensor[:3, 3], axis=1)

    def calibration(self) -> dict:
        """Intrinsics, modulation and ``T_vehicle_sensor`` as plain data.

        Returns
        -------
        dict
            ``kind``, ``intrinsics`` (:meth:`PinholeCamera.to_dict`, pixels),
            ``modulation_hz``, ``unambiguous_range_m`` (metres),
            ``amplitude_threshold`` (0–1), ``median_filter_px`` (3, or 1 when
            the median filter is off), ``T_vehicle_sensor`` (nested lists).
        """
        return self._calibration(intrinsics=self.camera.to_dict(),
                                 modulation_hz=self.modulation_hz,
                                 unambiguous_range_m=self.unambiguous_range_m,
                                 amplitude_threshold=self.amplitude_threshold,
                                 median_filter_px=MEDIAN_KERNEL_PX if self.median_filtered else 1)

    # -- measurement ---------------------------------------------------------
    def _saturating_amplitude(self) -> float:
        """Amplitude (electrons) of a return whose brightest sample just fills
        the well: the 1.0 of the amplitude image."""
        m = DEMODULATION_CONTRAST * 2.0 / np.pi
        return FULL_WELL_E * DEMODULATION_CONTRAST / (1.0 + m)

    def measure(self, scene, rng: np.random.Generator, *, T_world_vehicle=None) -> TofFrame:
        """Integrate the returns, sample, demodulate.

        Parameters
        ----------
        scene : bumperlab.world.scene.Scene
        rng : numpy.random.Generator
            Source of every random draw of this frame (sub-ray jitter, noise).
        T_world_vehicle : (4, 4) array_like, optional
            Where the vehicle stands (:func:`~bumperlab.sensors.base.in_world`).

        Returns
        -------
        TofFrame
        """
        cam = self.camera
        T = in_world(T_world_vehicle, self.T_vehicle_sensor)
        R, t = T[:3, :3], T[:3, 3]
        h, w = cam.height, cam.width
        n = int(self.config.subrays)
        dirs = cam.pixel_rays(n, rng=rng).reshape(-1, 3) @ R.T
        hits = scene.cast(t, dirs)
        hit = hits.hit
        r = np.where(hit, hits.distance, np.inf)
        cos = np.where(hit, np.clip(-np.einsum("ij,ij->i", hits.normals, dirs), 0.0, 1.0), 0.0)
        footprint = np.where(hit, r, 0.0) / (cam.fx * np.sqrt(n))
        rho = albedo_at(scene, hits, band="ir", footprint_m=footprint)
        rho_back = rho + scene.material_array("retro")[hits.material]
        with np.errstate(divide="ignore", invalid="ignore"):
            led = np.where(hit, LED_IRRADIANCE_1M * cos / np.maximum(r, 1e-6) ** 2, 0.0)
        k = ELECTRONS_PER_IRRADIANCE / n  # each sub-ray carries 1/n of the pixel
        signal = k * rho_back * led
        phase = 4.0 * np.pi * self.modulation_hz * np.where(hit, r, 0.0) / SPEED_OF_LIGHT
        phasor = (DEMODULATION_CONTRAST * signal * np.exp(1j * phase)).reshape(h, w, n).sum(-1)
        background = k * rho * AMBIENT_BAND_FACTOR * scene.ambient_ir
        light = (signal + background).reshape(h, w, n).sum(-1)
        phasor = lens_blur(phasor.real) + 1j * lens_blur(phasor.imag)
        light = lens_blur(light)
        if self.scatters:
            # scattered light carries its source's phase and adds offset too
            phasor = scatter(phasor)
            light = scatter(light)
        offset = light + DARK_E
        samples, saturated = sample_correlation(phasor, offset, rng=rng)
        range_m, amplitude_e, offset_e = demodulate(samples, modulation_hz=self.modulation_hz)
        if self.median_filtered:
            range_m = median_filter_range(range_m)
        amplitude = np.clip(amplitude_e / self._saturating_amplitude(), 0.0, 1.0)
        amplitude[saturated] = 1.0
        valid = (amplitude >= self.amplitude_threshold) & ~saturated
        range_m = np.where(valid, range_m, np.nan)
        z_cos = cam.pixel_rays()[..., 0, 2]
        return TofFrame(range_m=range_m.astype(np.float32),
                        depth=(range_m * z_cos).astype(np.float32),
                        amplitude_e=amplitude_e.astype(np.float32),
                        offset_e=offset_e.astype(np.float32),
                        amplitude=amplitude.astype(np.float32), saturated=saturated)
