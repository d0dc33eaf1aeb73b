"""Agreement of a trinocular rig's two disparities, judged on every frame.

A camera turned about its pair's epipolar direction (Right yawed, Up
pitched) keeps the epipolar lines and only shifts that pair's disparities,
by f·tan θ (2.6 px at 0.3°, f = 500 px): the offsets across the lines
(:mod:`~bumperlab.bumper.calibration`) do not see it, and the depths are
biased. The same Left corner seen in both pairs must show disparities in the
ratio of the pairs' f·B (d_LR / fB_LR = d_UL / fB_LU, whatever its depth), so
:func:`disparity_disagreement` compares the two along-line shifts the
calibration check already measured (no new image pass) and
:func:`disparity_faults` calls the rig miscalibrated when their robust
difference exceeds :data:`MAX_DISPARITY_DISAGREEMENT_PX`. Both cameras
turned so that the two shifts agree (Right yawed and Up pitched alike) are
left to the floor (:mod:`~bumperlab.bumper.floor_disparity`). Values:
``docs/decisions/001-calibration-health.md``.
"""

from __future__ import annotations

import numpy as np

#: Largest median difference of the two disparities of the corners matched in
#: both pairs, in Left–Right pixels (d_LR − d_UL · fB_LR / fB_LU; 0.1° of
#: Right's yaw or Up's pitch at f = 500 px is 0.87 px). Chosen on the healthy
#: rendered demo's and empty scenes, at most 0.33 px there; 0.3° of drift
#: shows 2.5–3.2 px (docs/decisions/001-calibration-health.md).
MAX_DISPARITY_DISAGREEMENT_PX = 1.0
#: Fewest corners matched in both pairs for the difference to be judged ...
MIN_COMMON_MATCHES = 12
#: ... and the largest standard error its median may have, pixels
#: (1.25 · 1.4826 · MAD / √n, as the calibration check's strips; healthy
#: rendered frames: at most 0.22 px, 0.3° of drift: at most 0.15 px).
MAX_DISAGREEMENT_SE_PX = 0.3


def disparity_disagreement(d_lr, d_ul, fb_lr: float, fb_lu: float) -> tuple[float, float, int]:
    """Median difference of two pairs' disparities of the same Left corners.

    Parameters
    ----------
    d_lr, d_ul : (n,) array_like of float
        Along-line shift of each Left corner in Left–Right (u_L − u_R) and in
        Up–Left (v_U − v_L), pixels; NaN where the corner was not matched.
    fb_lr, fb_lu : float
        Each pair's focal length times baseline, pixel·metres.

    Returns
    -------
    median_px, se_px : float
        Median of d_LR − d_UL · fb_lr / fb_lu over the corners matched in
        both, in Left–Right pixels, and its standard error (NaN with fewer
        than :data:`MIN_COMMON_MATCHES` of them).
    n : int
        Corners matched in both pairs.
    """
    d_lr, d_ul = np.asarray(d_lr, float), np.asarray(d_ul, float)
    diff = d_lr - d_ul * (fb_lr / fb_lu)
    diff = diff[np.isfinite(diff)]
    n = len(diff)
    if n < MIN_COMMON_MATCHES:
        return float("nan"), float("nan"), n
    med = float(np.median(diff))
    se = 1.2533 * 1.4826 * float(np.median(np.abs(diff - med))) / np.sqrt(n)
    return med, float(se), n


def disparity_faults(pair_offsets, *,
                     max_px: float = MAX_DISPARITY_DISAGREEMENT_PX) -> list[str]:
    """An ``implausible:`` fault when a trinocular rig's disparities disagree.

    Parameters
    ----------
    pair_offsets : list of PairOffset
        :func:`~bumperlab.bumper.calibration.epipolar_offsets` of one frame;
        judged when it holds both pairs with their along-line shifts.
    max_px : float
        Largest median disagreement tolerated, pixels.

    Returns
    -------
    list of str
        One line naming the disagreement, or none (also when the median's
        standard error exceeds :data:`MAX_DISAGREEMENT_SE_PX`: not judged).
    """
    by = {po.pair: po for po in pair_offsets}
    lr, ul = by.get("Left–Right"), by.get("Up–Left")
    if lr is None or ul is None or lr.along_px is None or ul.along_px is None:
        return []
    if len(lr.along_px) != len(ul.along_px) or not (lr.fb_px > 0 and ul.fb_px > 0):
        return []
    med, se, n = disparity_disagreement(lr.along_px, ul.along_px, lr.fb_px, ul.fb_px)
    if not (np.isfinite(med) and se <= MAX_DISAGREEMENT_SE_PX and abs(med) > max_px):
        return []
    return [f"implausible: Left–Right and Up–Left disparities disagree by {med:+.2f} px "
            f"(median of {n} corners matched in both, d_LR − d_UL·fB_LR/fB_LU, standard "
            f"error {se:.2f} px; at most {max_px:g} px): a camera turned about the epipolar "
            "direction (calibration)"]
