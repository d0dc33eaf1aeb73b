"""Light inside the SR3000's camera: the lens' blur and its scattering.

:func:`lens_blur` is the lens' point-spread function (optics and pixel
cross-talk, :data:`LENS_BLUR_PX`): light from a thin bar spills a little into
its neighbours.

Light reflected between the lens, the filter and the sensor spreads a few per
cent of every pixel's light over the whole image. Mure-Dubois & Hügli (2007)
showed that this acts linearly on the *complex* image and modelled it as a
space-invariant point-spread function ``h = δ + Σ_k w_k·g_k``, a sum of wide
Gaussians: the measured image is ``S + (Σ_k w_k·g_k) ⊛ S`` (:func:`scatter`),
applied to the phasor S and, since scattered light also adds offset, to the
unmodulated light, before sampling and noise. The kernel is the authors' own,
fitted for an SR3000 (:data:`SCATTER_KERNELS`, :func:`scattering_kernel`): a
pixel scatters :data:`SCATTER_ENERGY_SHARE` ≈ 11 % of its light onto the
image, and light falling off the sensor is lost (zero padding). A dark pixel
next to a bright near surface receives a scattered phasor comparable to its
own, and its distance is pulled toward that surface's. The camera leaves it
off by default (:class:`~bumperlab.sensors.tof.TofCamera`); why, what it did
to the demo's rates and the other published kernel:
``docs/decisions/006-tof-sensor-model.md``.

References
----------
J. Mure-Dubois, H. Hügli, "Real-time scattering compensation for
time-of-flight camera", ICVS Workshop on Camera Calibration Methods for
Computer Vision Systems, 2007; and "Optimized scattering compensation for
time-of-flight camera", Proc. SPIE 6762 (2007). Kernel list:
github.com/jmuredubois/libsrpl, ``libSRPLscat/scattering/
kernelList_SR3000_296012_noIPL.xml``, built as ``InitKernels`` in
``libSRPLscat/CamScattering.cpp`` builds it.
"""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np
from scipy.signal import fftconvolve

from bumperlab.errors import InputError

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


def lens_blur(image: np.ndarray, sigma_px: float = LENS_BLUR_PX) -> np.ndarray:
    """The lens' point-spread function on one light image.

    Parameters
    ----------
    image : (h, w) float
        Light (or one part of the phasor), electrons per sample.
    sigma_px : float
        Gaussian radius, pixels; 0 or less returns ``image`` unchanged.

    Returns
    -------
    blurred : (h, w) float64
        Reflecting border.
    """
    if sigma_px <= 0:
        return image
    return cv2.GaussianBlur(np.ascontiguousarray(image, np.float64), (0, 0), sigma_px,
                            borderType=cv2.BORDER_REFLECT)
