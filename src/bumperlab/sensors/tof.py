"""Mesa SwissRanger SR3000 time-of-flight camera, simulated from how it measures.

How the model works
-------------------
LEDs next to the lens light the scene with infrared modulated at
``modulation_hz`` (20 MHz). Every pixel of the 176x144 lock-in sensor
(47.5° x 39.6°, f ≈ 200 px) integrates the returning light of its whole
footprint: the simulation casts ``config.subrays`` (≥ 16, a jittered
stratified grid) rays per pixel and adds their returns as phasors,

    S = Σ_i a_i · exp(j·4π·f_mod·r_i / c),   a_i ∝ ρ_i·cos θ_i / r_i²,

with ρ the IR reflectance (:func:`albedo_at`, band "ir", plus the
retro-reflective gain) and θ the incidence; the lens' point-spread function
(:data:`LENS_BLUR_PX`) spreads the light a little over the neighbours. A
pixel that sees a thin bar and the wall behind gets the sum of both phasors:
a distance in between (a "flying pixel"), nearer the brighter one.

Scattering inside the lens and camera
-------------------------------------
Light reflected between the lens, the filter and the sensor spreads a few
per cent of every pixel's light over the whole image. Mure-Dubois & Hügli
(2007) showed that this acts linearly on the *complex* image and modelled
it as a space-invariant point-spread function ``h = δ + Σ_k w_k·g_k``, a
sum of wide Gaussians: the measured image is the ideal one plus its
convolution with the scattering kernel,

    S_meas = S + (Σ_k w_k·g_k) ⊛ S,

applied here to the phasor S and, since scattered light also adds offset,
to the unmodulated light, before sampling and noise (:func:`scatter`). The
kernel is the authors' own, fitted for an SR3000 (camera 296012) and
published with their compensation library (libSRPLscat,
``kernelList_SR3000_296012_noIPL.xml``): four separable Gaussians, σ_h x σ_v
= 48x16, 32x64, 48x48 and 64x64 pixels, weights 0.030, 0.035, 0.035, 0.060,
their taps cut at 97 or 161 coefficients and not renormalised, as their code
builds them (:data:`SCATTER_KERNELS`, :func:`scattering_kernel`). A pixel
thus scatters :data:`SCATTER_ENERGY_SHARE` ≈ 11 % of its light onto the
image (light falling off the sensor is lost: zero padding). The same
repository's variant for the IPL build of the same camera
(``..._IPL.xml``: 32x64, 48x48, 64x64 px, weights 0.10, 0.07, 0.18) gives
≈ 25 %; the two published lists for this camera thus span 11–25 %, and
the model takes the lower, portable-build one (not fitted to any rate). A dark pixel next to a
bright near surface receives a scattered phasor comparable to its own, and
its distance is pulled toward that surface's (Mure-Dubois & Hügli; Kavli et
al. 2008 report such errors on the SR3000 and reduce them by > 60 % by
compensation).

**Off by default** (``TofCamera(scattering=True)`` turns it on). Measured on
the demo's scenes (3 per distance), the published kernel removed the thin
items (TPR of D and E at 3 and 5 m from 0.66/0.71 and 0.20/0.94 to 0), but
its haze, carrying the scene's amplitude-weighted mean range (3.3–3.5 m in
the 3 m scenes), pulled the black items 12–21 cm nearer and dragged dark
far regions toward the rig: TPR of the lying cylinder A at 3 m fell from
1.00 to 0.37 and FPRs rose to 0.16–0.46, where the thesis' camera saw A at
0.90 with FPR 0.03. The haze is the lidar's retro-reflector's: with its
gain (``rig-retroreflector`` in :mod:`bumperlab.world.materials`, ~400
towards a source beside the lens) its 200 x 100 mm strip returns 82–97 % of all the
modulated light of the demo's 3 and 5 m frames, and its scattered phasor at
the image centre is 0.7–12 times the pixel's own (0.04–0.56 without the
strip's gain). Measured with the strip's gain set to 0, the same kernel
leaves the rates as without scattering (A 1.00 / 0.97 at 3 / 5 m, D
0.69 / 0.43, E 1.00 / 1.00): the scene's own surfaces scatter too little to
hide the thin items. Whether the thesis' camera saw its reflector that
brightly (its LEDs sit a few centimetres off the lens' axis, where the
sheeting's gain already falls with the observation angle) is not published; the default stays the ideal optics,
and the effect is there to study. A weaker strip does not give the thesis'
pattern either: with the strip's gain scaled to 0.1, 0.25 and 0.5 of the
default, the demo's 3 m rates of D and E fall (0.56 → 0.16 → 0 for D) while
their FPRs rise to 0.3–0.5 and A falls (0.93 → 0.66 → 0.58), and the hanging
cable F stays at 0.72: it hangs in the front plane, at the reflector's own
distance, where the haze's phase is the cable's.

Thin items
----------
With this geometry the camera sees the thesis' thin items (the demo: D, E,
F at 3 m 0.66 / 0.71 / 0.69), where the thesis' SR3000 did not (0.07 / 0 /
0). Measured causes: a 25 mm bar at 4 m covers 1.3 pixels, a 13 mm cable at
3 m 0.9; their pixels mix the bar with what lies behind it, and the demo's
backgrounds lie far behind the rig (a wall at 12 m or more returns 1/r² of
the light), so the mixed distance stays within a few centimetres to a
few decimetres of the bar. The 40 x 100 mm tine E covers 2.6 rows at 4.5 m
and survives the median. Neither a higher amplitude threshold nor more noise
removes them without removing the black standard pieces: a threshold that
drops D at 3 m (2e-3) drops every black item at 5 m, the lying cylinder
included; the bumper said CLEAR with the rig in the path until such a
camera's range became its detection range (:meth:`TofCamera.detection_range_m`).

:data:`LENS_BLUR_PX` (0.5 px) has no published basis that was found: no
SR3000 cross-talk figure was found, and the fitted SR3000 kernel list above
gives its short-range (σ = 2 px) component weight 0, i.e. the measurements
show no halo resolvable at a pixel's scale. It is kept as it was.

The pixel samples the correlation of the light with the modulation four
times, a quarter period apart, each tap integrating half a period (natural
sampling), so that

    A_k = B + (2/π)·A·cos(φ − k·π/2),   k = 0..3,

where B (electrons per sample) holds the LED light, the ambient infrared
(``Scene.ambient_ir``, daylight) on the surface and dark current, and A is
the modulated amplitude (the LED modulation times the demodulation contrast
:data:`DEMODULATION_CONTRAST`). Each sample gets shot noise (Poisson), read
noise, a full well and a 16-bit ADC. Demodulation then gives

    φ = atan2(A_1 − A_3, A_0 − A_2),  R = φ/(2π)·L,  L = c/(2·f_mod) = 7.5 m,

so targets beyond L wrap around (a wall at 9 m reads 1.5 m), and the range
noise σ_R = L/√8 · √B/(2A) of Lange (2000) emerges from the shot noise (the
π/2 of the half-period taps is what turns √(2B)/(2·(2/π)A) into Lange's
form; :func:`lange_sigma`). Pixels whose recovered amplitude is below the
threshold, or whose samples saturate (a bright surface at short range), are
invalid. The depth image holds the z-depth ``R·cos`` of the pixel's centre
ray.

On-camera processing
--------------------
The SR3000 delivers its distance image through Mesa's driver (libMesaSR),
whose acquisition mode selects the filters applied to it. Mesa's suggested
default mode for the SR2 and SR3000 is ``AM_COR_FIX_PTRN | AM_MEDIAN``
(``definesSR.h``: "turns on a 3x3 median filter"); the fixed-pattern
correction is a per-camera calibration the simulation does not need (its
pixels have no fixed-pattern offsets). So by default the distance image is
3x3 median filtered (:data:`MEDIAN_KERNEL_PX`, :func:`median_filter_range`),
as the camera hands it over. The filter runs over every pixel's distance (the
camera computes one for every pixel; the amplitude threshold, default 0 on
the real camera, only blanks pixels afterwards), then each pixel is kept or
dropped by its own amplitude and saturation. A 3x3 median keeps a structure
at least two pixels wide (it holds 6 of the 9 values of every window centred
on it) and a straight depth edge, flying pixels included (3 of 9 values on
either side), but replaces any one-pixel-wide line or isolated pixel by its
surroundings: a 13 mm cable or a 25 mm bar whose returns fill a single pixel
column at the SR3000's 0.27° pitch (1 px = 14 mm at 3 m) disappears, while
a cable straddling two columns stays as two columns of flying pixels. It
also moves a near surface's distance onto a background pixel at a concave
corner (five of nine neighbours on the near surface), and, near the
non-ambiguity range, where one surface's raw distances straddle the wrap
(7.48 m and 0.01 m), it keeps whichever side holds the majority.
``TofCamera(median_filter=False)`` gives the unfiltered distances.

Units
-----
Infrared irradiance in the units of :mod:`bumperlab.world.environments`
(a Kinect-class projector has intensity 1.0). The SR3000's 55 LEDs give a
mean of :data:`LED_IRRADIANCE_1M` = 20 at 1 m; its band filter is about
twice as wide as the Kinect's, so it collects :data:`AMBIENT_BAND_FACTOR`
times ``Scene.ambient_ir``.

Mount
-----
Default: the optical centre 0.9 m above the floor at the vehicle origin,
level, like the Kinect; the scenario's ``mount_*``, ``tilt_deg`` and
``yaw_deg`` override it. ``T_vehicle_sensor`` is the optical frame.

References
----------
J. Mure-Dubois, H. Hügli, "Real-time scattering compensation for
time-of-flight camera", ICVS Workshop on Camera Calibration Methods for
Computer Vision Systems, 2007; and "Optimized scattering compensation for
time-of-flight camera", Proc. SPIE 6762 (2007). Kernel list:
github.com/jmuredubois/libsrpl, ``libSRPLscat/scattering/
kernelList_SR3000_296012_noIPL.xml`` (and ``_IPL.xml``), with the kernel
construction in ``libSRPLscat/CamScattering.cpp`` (``InitKernels``:
unnormalised truncated Gaussians; the Dirac added, not energy-conserving).
T. Kavli, T. Kirkhus, J. T. Thielemann, B. Jagielski, "Modelling and
compensating measurement errors caused by scattering in time-of-flight
cameras", Proc. SPIE 7066 (2008).
R. Lange, "3D time-of-flight distance measurement with custom solid-state
image sensors in CMOS/CCD-technology", PhD thesis, Siegen, 2000.
M. Keller, A. Kolb, "Real-time simulation of time-of-flight sensors",
Simulation Modelling Practice and Theory 17 (2009) 967–978.
MESA Imaging, libMesaSR ``definesSR.h`` (2008), enum ``AcquireMode``: "The
suggested default settings are: SR2, SR3k: AM_COR_FIX_PTRN|AM_MEDIAN";
"AM_MEDIAN: turns on a 3x3 median filter"; and ``libMesaSR.h``,
``SR_SetAmplitudeThreshold``: "The default amplitude threshold is 0".
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import ClassVar

import cv2
import numpy as np
from scipy.signal import fftconvolve

from bumperlab.errors import InputError
from bumperlab.geometry import PinholeCamera
from bumperlab.sensors.base import DepthCamera
from bumperlab.world.shading import albedo_at

#: Default height of the optical centre above the floor, metres (as the Kinect).
DEFAULT_MOUNT_HEIGHT_M = 0.9
#: Speed of light, m/s.
SPEED_OF_LIGHT = 299_792_458.0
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
#: Full-well capacity of one sample, electrons (a white surface saturates
#: below ~0.55 m).
FULL_WELL_E = 1.2e6
#: Dark-current electrons per sample.
DARK_E = 200.0
#: Read noise per sample, electrons r.m.s.
READ_NOISE_E = 10.0
#: ADC resolution, bits.
ADC_BITS = 16
#: Gaussian radius of the lens' point-spread function (optics and pixel
#: cross-talk), pixels: light from a thin bar spills into its neighbours.
LENS_BLUR_PX = 0.5
#: Scattering inside the SR3000's lens and housing (Mure-Dubois & Hügli 2007;
#: their fitted kernel list for SR3000 no. 296012, libSRPLscat
#: ``kernelList_SR3000_296012_noIPL.xml``): separable Gaussians as
#: (σ_h px, σ_v px, horizontal taps, vertical taps, weight). The list's
#: fifth entry (σ = 2 px, weight 0) is left out.
SCATTER_KERNELS: tuple[tuple[float, float, int, int, float], ...] = (
    (48.0, 16.0, 97, 161, 0.030),
    (32.0, 64.0, 161, 161, 0.035),
    (48.0, 48.0, 161, 161, 0.035),
    (64.0, 64.0, 161, 161, 0.060),
)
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
#: surface; a retro-reflector saturates farther, see the module notes).
BRIGHTEST_TARGET_REFLECTANCE = 1.0


def unambiguous_range(modulation_hz: float) -> float:
    """Non-ambiguity range ``L = c/(2·f_mod)``, metres (7.49 m at 20 MHz).

    Parameters
    ----------
    modulation_hz : float
        Modulation frequency f_mod, Hz.

    Returns
    -------
    float
        L, metres: a target at distance r reads as ``r mod L``.
    """
    return SPEED_OF_LIGHT / (2.0 * modulation_hz)


def lange_sigma(amplitude_e, offset_e, *, modulation_hz: float):
    """Published range noise of a four-sample lock-in pixel (Lange 2000).

    ``σ_R = L/√8 · √B / (2A)``

    Parameters
    ----------
    amplitude_e : float or array
        A: amplitude of the modulated light, electrons per sample (the
        :attr:`TofFrame.amplitude_e` of a measurement).
    offset_e : float or array
        B: mean of the four samples, electrons.
    modulation_hz : float

    Returns
    -------
    sigma : float or array
        Standard deviation of the radial distance, metres.
    """
    L = unambiguous_range(modulation_hz)
    with np.errstate(divide="ignore", invalid="ignore"):
        return L / np.sqrt(8.0) * np.sqrt(offset_e) / (2.0 * np.asarray(amplitude_e, float))


def sample_correlation(phasor: np.ndarray, offset_e: np.ndarray, *, rng: np.random.Generator,
                       full_well_e: float = FULL_WELL_E, read_noise_e: float = READ_NOISE_E,
                       adc_bits: int = ADC_BITS) -> tuple[np.ndarray, np.ndarray]:
    """The four samples A0..A3 of every pixel, with noise.

    Parameters
    ----------
    phasor : (...) complex
        Modulated amplitude and phase of the returning light: ``A·exp(jφ)``,
        electrons per sample (before the (2/π) of the half-period taps).
    offset_e : (...) float
        B, electrons per sample.
    rng : numpy.random.Generator
        Draws the Poisson counts, then one normal per sample.
    full_well_e, read_noise_e : float
        Full-well capacity and read noise (r.m.s.), electrons.
    adc_bits : int
        ADC resolution, bits.

    Returns
    -------
    samples : (4, ...) float
        Electrons (quantised by the ADC).
    saturated : (...) bool
        A sample reached the full well.
    """
    phasor = np.asarray(phasor)
    offset_e = np.asarray(offset_e, dtype=np.float64)
    k = np.arange(4).reshape((4,) + (1,) * np.ndim(offset_e))
    ideal = offset_e[None] + (2.0 / np.pi) * np.real(phasor[None] * np.exp(-0.5j * np.pi * k))
    e = rng.poisson(np.clip(ideal, 0.0, 10.0 * full_well_e)).astype(np.float64)
    e += rng.normal(0.0, read_noise_e, e.shape)
    saturated = (e >= full_well_e).any(axis=0)
    step = full_well_e / (2 ** adc_bits - 1)
    return np.clip(np.round(e / step), 0, 2 ** adc_bits - 1) * step, saturated


def demodulate(samples: np.ndarray, *, modulation_hz: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Range, amplitude and offset from four samples.

    Parameters
    ----------
    samples : (4, ...) float
        A0..A3, a quarter period apart.
    modulation_hz : float

    Returns
    -------
    range_m : (...) float
        Radial distance in [0, L), metres (wrapped).
    amplitude_e : (...) float
        A = (π/2)·½·|(A0 − A2, A1 − A3)|: the modulated light's amplitude,
        electrons per sample.
    offset_e : (...) float
        B = mean of the samples, electrons.
    """
    a0, a1, a2, a3 = samples
    phase = np.mod(np.arctan2(a1 - a3, a0 - a2), 2.0 * np.pi)
    amplitude = 0.5 * np.hypot(a0 - a2, a1 - a3) * (np.pi / 2.0)
    return phase / (2.0 * np.pi) * unambiguous_range(modulation_hz), amplitude, samples.mean(0)


def median_filter_range(range_m: np.ndarray, kernel_px: int = MEDIAN_KERNEL_PX) -> np.ndarray:
    """The SR3000 driver's median filter (``AM_MEDIAN``) on a distance image.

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


@lru_cache(maxsize=8)
def scattering_kernel(kernels: tuple[tuple[float, float, int, int, float], ...]
                      = SCATTER_KERNELS) -> np.ndarray:
    """The scattering part ``Σ_k w_k·g_k`` of the SR3000's point-spread function.

    Built as Mure-Dubois & Hügli's code builds it (``InitKernels``): each
    Gaussian is the outer product of two 1-D kernels
    ``exp(-j²/2σ²)/(√(2π)·σ)`` cut to their number of taps and not
    renormalised, times its weight.

    Parameters
    ----------
    kernels : tuple of (sigma_h_px, sigma_v_px, taps_h, taps_v, weight)
        Default :data:`SCATTER_KERNELS`.

    Returns
    -------
    kernel : (taps_v_max, taps_h_max) float64, read-only
        Share of a pixel's light scattered onto each pixel around it
        (centre at the middle); its sum is the share scattered in all.

    Examples
    --------
    >>> k = scattering_kernel()
    >>> k.shape
    (161, 161)
    >>> round(float(k.sum()), 3)
    0.114
    """
    if not kernels:
        return np.zeros((1, 1))
    th = max(int(k[2]) for k in kernels)
    tv = max(int(k[3]) for k in kernels)
    if th % 2 != 1 or tv % 2 != 1:
        raise InputError("TOF scattering: kernel tap counts must be odd")
    out = np.zeros((tv, th))
    for sigma_h, sigma_v, taps_h, taps_v, weight in kernels:
        if sigma_h <= 0 or sigma_v <= 0 or taps_h % 2 != 1 or taps_v % 2 != 1:
            raise InputError(f"TOF scattering: bad kernel {(sigma_h, sigma_v, taps_h, taps_v)}")
        jh = np.arange(taps_h) - taps_h // 2
        jv = np.arange(taps_v) - taps_v // 2
        gh = np.exp(-0.5 * (jh / sigma_h) ** 2) / (np.sqrt(2.0 * np.pi) * sigma_h)
        gv = np.exp(-0.5 * (jv / sigma_v) ** 2) / (np.sqrt(2.0 * np.pi) * sigma_v)
        oh, ov = (th - taps_h) // 2, (tv - taps_v) // 2
        out[ov:ov + taps_v, oh:oh + taps_h] += weight * np.outer(gv, gh)
    out.setflags(write=False)
    return out


#: Share of a pixel's light that the lens and housing scatter (the sum of
#: :func:`scattering_kernel`; 0.114 for :data:`SCATTER_KERNELS`).
SCATTER_ENERGY_SHARE = float(scattering_kernel().sum())


def scatter(image: np.ndarray, kernel: np.ndarray | None = None) -> np.ndarray:
    """Add the light scattered in the camera: ``image + kernel ⊛ image``.

    Parameters
    ----------
    image : (h, w) float or complex
        Light (electrons per sample) or phasor image, before sampling.
    kernel : (kh, kw) float, optional
        Default :func:`scattering_kernel`.

    Returns
    -------
    measured : (h, w), the dtype of ``image`` (float64 or complex128)
        Light that scatters off the sensor is lost (zero padding), as in
        Mure-Dubois & Hügli's padded-DFT implementation.

    Examples
    --------
    A uniform image gains the kernel's share in its centre, less near the
    border:

    >>> out = scatter(np.ones((144, 176)))
    >>> round(float(out[72, 88]), 3), bool(out[0, 0] < out[72, 88])
    (1.109, True)
    """
    k = scattering_kernel() if kernel is None else kernel
    img = np.asarray(image)
    # a 161-tap kernel on a 176x144 image: an FFT (zero-padded, linear)
    # convolution is ~10x cheaper than the direct one
    conv = fftconvolve(img, k, mode="same")
    if not np.iscomplexobj(img):
        conv = conv.real
    return img + conv


def _blur(image: np.ndarray, sigma_px: float = LENS_BLUR_PX) -> np.ndarray:
    """The lens' point-spread function on one (h, w) light image."""
    if sigma_px <= 0:
        return image
    return cv2.GaussianBlur(np.ascontiguousarray(image, np.float64), (0, 0), sigma_px,
                            borderType=cv2.BORDER_REFLECT)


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
        Apply the driver's default 3x3 median filter (``AM_MEDIAN``, see the
        module notes) to the distance image; False gives the raw distances.
        A ``median_filter`` key of the scenario's entry, where the scenario
        schema has one and it is not None, takes precedence.
    scattering : bool
        Add the light scattered inside the lens and housing
        (:func:`scatter`, Mure-Dubois & Hügli's SR3000 kernel; off by
        default, see the module notes); False gives an ideal camera. A ``scattering`` key of the scenario's
        entry, where the schema has one and it is not None, takes precedence.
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

    def measure(self, scene, rng: np.random.Generator) -> TofFrame:
        """Integrate the returns, sample, demodulate.

        Parameters
        ----------
        scene : bumperlab.world.scene.Scene
        rng : numpy.random.Generator
            Source of every random draw of this frame (sub-ray jitter, noise).

        Returns
        -------
        TofFrame
        """
        cam = self.camera
        T = self.T_vehicle_sensor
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
        phasor = _blur(phasor.real) + 1j * _blur(phasor.imag)
        light = _blur(light)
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

