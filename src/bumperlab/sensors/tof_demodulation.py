"""The SR3000's lock-in pixel: four correlation samples, their noise, demodulation.

The pixel samples the correlation of the light with the modulation four
times, a quarter period apart, each tap integrating half a period (natural
sampling), so that

    A_k = B + (2/π)·A·cos(φ − k·π/2),   k = 0..3,

where B (electrons per sample) holds the LED light, the ambient infrared
(``Scene.ambient_ir``, daylight) on the surface and dark current, and A is
the modulated amplitude (the LED modulation times the demodulation contrast,
:data:`bumperlab.sensors.tof.DEMODULATION_CONTRAST`).
:func:`sample_correlation` gives each sample shot noise (Poisson), read
noise, a full well and a 16-bit ADC; :func:`demodulate` then gives

    φ = atan2(A_1 − A_3, A_0 − A_2),  R = φ/(2π)·L,  L = c/(2·f_mod) = 7.5 m,

so targets beyond L wrap around (a wall at 9 m reads 1.5 m), and the range
noise σ_R = L/√8 · √B/(2A) of Lange (2000) emerges from the shot noise (the
π/2 of the half-period taps is what turns √(2B)/(2·(2/π)A) into Lange's
form; :func:`lange_sigma`).

References
----------
R. Lange, "3D time-of-flight distance measurement with custom solid-state
image sensors in CMOS/CCD-technology", PhD thesis, Siegen, 2000.
"""

from __future__ import annotations

import numpy as np

#: Speed of light, m/s.
SPEED_OF_LIGHT = 299_792_458.0
#: Full-well capacity of one sample, electrons (a white surface saturates
#: below ~0.55 m).
FULL_WELL_E = 1.2e6
#: Read noise per sample, electrons r.m.s.
READ_NOISE_E = 10.0
#: ADC resolution, bits.
ADC_BITS = 16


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
        :attr:`~bumperlab.sensors.tof.TofFrame.amplitude_e` of a measurement).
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
