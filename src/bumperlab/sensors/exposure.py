"""Exposure as a real camera sets it: integration time first, then gain.

A relative exposure ``E`` (1 = the nominal one, :mod:`bumperlab.sensors.camera`)
is made of the shutter's integration time (and the iris) up to
:data:`MAX_SHUTTER` times the nominal — longer smears a moving truck's view —
and an analogue gain for the rest, up to :data:`MAX_GAIN`. Gain amplifies the
signal and its noise alike: with gain g the shot noise's variance grows by g
and the read noise's by g² (σ² = a·g·y + b·g², y in output DN), so a dim
scene brightened by gain is as noisy as its photon count says.
"""

from __future__ import annotations

import numpy as np

#: Longest integration time (with the iris), relative to the nominal exposure.
MAX_SHUTTER = 4.0
#: Shortest integration time, relative to the nominal exposure.
MIN_SHUTTER = 1.0 / 64.0
#: Highest analogue gain of the default cameras (24 dB, a machine-vision CMOS's).
MAX_GAIN = 16.0


def split_exposure(exposure: float, *, max_shutter: float = MAX_SHUTTER,
                   max_gain: float = MAX_GAIN) -> tuple[float, float]:
    """The shutter and gain a camera uses for a wanted exposure.

    Parameters
    ----------
    exposure : float
        Wanted relative exposure, > 0.
    max_shutter, max_gain : float
        The camera's limits (>= 1).

    Returns
    -------
    (shutter, gain) : (float, float)
        ``shutter`` in [:data:`MIN_SHUTTER`, ``max_shutter``], ``gain`` in
        [1, ``max_gain``]; their product is ``exposure`` unless a limit
        stops it (then the image is darker or brighter than wanted).

    Examples
    --------
    >>> split_exposure(0.5), split_exposure(10.0), split_exposure(1000.0)
    ((0.5, 1.0), (4.0, 2.5), (4.0, 16.0))
    """
    if not exposure > 0 or not np.isfinite(exposure):
        raise ValueError(f"exposure must be a positive number, got {exposure}")
    if max_shutter < 1 or max_gain < 1:
        raise ValueError(f"max_shutter and max_gain must be >= 1, got {max_shutter}, {max_gain}")
    shutter = float(np.clip(exposure, MIN_SHUTTER, max_shutter))
    gain = float(np.clip(exposure / shutter, 1.0, max_gain))
    return shutter, gain
