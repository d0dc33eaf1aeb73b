"""Salt-and-pepper (impulse) noise in a camera image: isolated black or white pixels.

A failing sensor or link (dead or hot pixels, bit errors on the cable)
scatters pixels stuck at 0 or full scale over an otherwise plausible image:
neither black nor saturated nor constant as a whole, yet the matchers take
the impulses for texture. A pixel is an impulse when it is at an extreme
(:data:`~bumperlab.bumper.monitor.DARK_LEVEL` or
:data:`~bumperlab.bumper.monitor.SATURATED_LEVEL` of full scale, the same
levels) and differs from the median of its 3 x 3 neighbourhood by at least
:data:`IMPULSE_STEP` of full scale; real edges and highlights are not
isolated, so their median follows them.
"""

from __future__ import annotations

import cv2
import numpy as np

#: Extremes, fractions of full scale (as the monitor's black and saturated levels).
DARK_LEVEL = 5.0 / 255.0
SATURATED_LEVEL = 250.0 / 255.0
#: Least difference to the 3 x 3 median that makes an extreme pixel an
#: impulse, fraction of full scale (100 DN of 255).
IMPULSE_STEP = 100.0 / 255.0
#: An image with at least this share of impulse pixels is faulty (0.1 %,
#: 307 pixels of 640 x 480; the rendered camera images of the demo's 9 and
#: the 12 empty scenes: at most 0.0075 %, 23 pixels, see
#: docs/decisions/001-calibration-health.md).
MAX_IMPULSE_FRACTION = 1e-3


def impulse_fraction(image: np.ndarray) -> float:
    """Share of the image's pixels that are salt-and-pepper impulses.

    Parameters
    ----------
    image : (h, w) or (h, w, c) array
        Integer images against their dtype's maximum, float ones against 1.0
        (finite); a colour image is judged on its mean channel.

    Returns
    -------
    float
        In [0, 1].
    """
    img = np.asarray(image)
    full = float(np.iinfo(img.dtype).max) if np.issubdtype(img.dtype, np.integer) else 1.0
    if img.ndim == 3:
        img = img.mean(axis=2)
    if img.dtype == np.uint8:
        u8 = np.ascontiguousarray(img)
    else:
        u8 = np.clip(np.rint(img.astype(np.float32) * np.float32(255.0 / full)), 0,
                     255).astype(np.uint8)
    med = cv2.medianBlur(u8, 3)
    extreme = (u8 <= round(255 * DARK_LEVEL)) | (u8 >= round(255 * SATURATED_LEVEL))
    step = cv2.absdiff(u8, med) >= round(255 * IMPULSE_STEP)
    return float(np.count_nonzero(extreme & step)) / u8.size


def impulse_faults(image: np.ndarray, *, name: str = "image",
                   max_fraction: float = MAX_IMPULSE_FRACTION) -> list[str]:
    """A fault when ``image`` holds salt-and-pepper noise.

    Parameters
    ----------
    image : array
        As :func:`impulse_fraction` takes it.
    name : str
        Used in the message.
    max_fraction : float
        Share of impulse pixels from which the image is faulty.

    Returns
    -------
    faults : list of str
        One ``implausible:`` line, or none.
    """
    share = impulse_fraction(image)
    if share >= max_fraction:
        return [f"implausible: image {name!r} has salt-and-pepper noise ({share:.2%} of pixels "
                f"isolated black or white, at most {max_fraction:.2%})"]
    return []
