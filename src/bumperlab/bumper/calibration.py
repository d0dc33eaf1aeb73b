"""Calibration health of a rectified camera rig, judged on every frame.

In a rectified rig a scene point lies on the same row in Left and Right and
on the same column in Left and Up, whatever its depth. A camera that turned
after calibration breaks this: pitching Right by θ moves its content
vertically by f·tan θ (2.6 px at 0.3°, f = 500 px), rolling it by θ by up to
θ·w/2 at the image's sides, yawing Up moves its content horizontally. The row
(column) matchers then search the wrong line and the cloud thins out unseen
(the rendered paper4 rig's mean TPR falls below 0.8 from 0.1–0.2° of pitch
or yaw). No epipolar-preserving drift (Right's yaw, Up's pitch) is visible
this way: those shift the disparities alone, i.e. bias the depths (the
pairs' agreement, :mod:`~bumperlab.bumper.disparity_agreement`, and the
floor, :mod:`~bumperlab.bumper.floor_disparity`, judge them).

:func:`epipolar_offsets` tracks corners of the Left image into each partner
with pyramidal Lucas–Kanade (a 2-D search, not bound to the epipolar line;
corners it loses are tracked again from a guess of a coarse search along the
line, :mod:`~bumperlab.bumper.epipolar_search`, which reaches the disparities
of near content) and measures, in vertical strips (Left–Right) or horizontal bands (Up–Left)
and along a robust line across them, the offset across the epipolar line;
:func:`calibration_faults` calls the rig miscalibrated when one exceeds
:data:`MAX_EPIPOLAR_OFFSET_PX`, or when the Left's corners are many and
almost none is found in the partner (a camera knocked far off). The values
were chosen on rendered scenes, see ``docs/decisions/001-calibration-health.md``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import cv2
import numpy as np

from bumperlab.bumper.disparity_agreement import disparity_faults
from bumperlab.bumper.epipolar_search import coarse, line_search, patch_variance

#: Largest offset across the epipolar lines a strip of matches (or the line
#: fitted across them) may show, pixels: 0.07° of pitch at f = 500 px. Chosen
#: on rendered workshop scenes to fire one sweep step before the rates fall
#: below 0.8; healthy rendered frames show at most 0.28 px (see
#: docs/decisions/001-calibration-health.md).
MAX_EPIPOLAR_OFFSET_PX = 0.6
#: Corners of the Left image tracked: the strongest FAST corners, at most
#: :data:`CORNERS_PER_CELL` in each cell of a :data:`CORNER_GRID` grid, so
#: that the matches cover the whole view, not one textured object.
CORNER_GRID = (8, 6)
CORNERS_PER_CELL = 6
#: FAST threshold, DN of 255 (3–4 σ of the rendered sensor noise).
FAST_THRESHOLD = 20
#: Lucas–Kanade window side, pixels, and pyramid levels of the first track
#: (a 2^4 = 16x coarser top level turns 112 px of disparity, 0.9 m, into 7 px;
#: nearer content is found from the line search's guess).
LK_WINDOW_PX = 9
LK_LEVELS = 4
#: Smallest normalised minimum eigenvalue of a window's gradient matrix
#: (OpenCV's ``minEigThreshold``): flatter windows are not tracked.
LK_MIN_EIGEN = 1e-3
#: A match is kept when tracking it back lands within this of its corner, pixels.
MAX_ROUND_TRIP_PX = 0.5
#: Fewest matches a strip needs for its median to be judged ...
MIN_STRIP_MATCHES = 12
#: ... and the largest standard error its median may have, pixels
#: (1.25 · 1.4826 · MAD / √n, the median's for normal scatter, the scatter
#: taken about a robust line across the image): weak corners of a dim, noisy
#: image scatter by a pixel, and a dozen of them can put a median 0.5 px off
#: (the rendered empty basement); such a strip is not judged.
MAX_STRIP_SE_PX = 0.15
#: The same for the line's offset near the matches' ends (an extrapolation,
#: noisier: at 0.15 px it reached 0.34 px in a healthy rendered basement).
MAX_LINE_SE_PX = 0.07
#: Strips across the epipolar lines' direction (Left–Right: by column).
STRIPS = 3
#: With at least this many corners in Left, fewer than this share found
#: again in a partner means the partner sees another view (a camera turned
#: far off): a fault. Healthy rendered frames find at least 33 % (the empty
#: basement; the demo's, the empty and 16 other scenes), 30 % with the rig
#: 0.6 m ahead (docs/decisions/001-calibration-health.md, "Near content").
MIN_CORNERS_JUDGED = 60
MIN_FOUND_SHARE = 0.1
#: A pair whose matches' median offset magnitude across the line exceeds
#: this, pixels, is off whatever their scatter: a camera turned by degrees
#: (10° of Right's pitch: −88 px; 5° of Up's yaw: +45 px; 10° of Right's
#: roll) moves its content unevenly, the strips' standard errors exceed
#: their gates and no strip is judged. 5x :data:`MAX_EPIPOLAR_OFFSET_PX`;
#: healthy rendered frames: see docs/decisions/001-calibration-health.md.
GROSS_OFFSET_PX = 3.0
#: Nearest depth a match may have, metres: the along-line shift is at most
#: f·B / this (+10 %), 367 px at f = 500 px, B = 0.2 m. Nearer than the
#: matchers' ``min_distance_m`` (1 m): a rack beside an aisle or an obstacle
#: in front at 0.5 m must not read as a camera that sees another view.
NEAR_M = 0.3
#: Pyramid levels of the second track, from the line search's guess (off by
#: at most 2 px along the line and by the offset across it): 1. More levels
#: let the track slide along edges across the line (the rig's poles 0.6 m
#: away: 19 % of the corners found with 3 levels, 37 % with 1).
GUIDED_LK_LEVELS = 1


@dataclass(frozen=True)
class PairOffset:
    """The epipolar health of one camera pair.

    Attributes
    ----------
    pair : str
        ``"Left–Right"`` or ``"Up–Left"``.
    direction : str
        ``"vertical"`` (rows, Left–Right) or ``"horizontal"`` (columns, Up–Left).
    corners : int
        Corners tracked from Left.
    matches : int
        Matches kept (found, round trip consistent, along-line shift in range).
    strip_px : tuple of float
        Median offset across the epipolar line in each strip, pixels (NaN:
        too few or too scattered matches there, :data:`MAX_STRIP_SE_PX`);
        partner minus Left.
    line_px : (float, float)
        A robust line's offset near either end of the matches, pixels (NaN:
        not judged); see :func:`_strip_medians`.
    median_px, median_abs_px : float
        Median offset across the line of all matches, and median of its
        magnitude, pixels (NaN with fewer than :data:`MIN_STRIP_MATCHES`
        matches); the latter judged against :data:`GROSS_OFFSET_PX` whatever
        the scatter (a roll's offsets change sign across the view).
    along_px : ndarray or None
        Each Left corner's shift along the line (its disparity, u_L − u_R or
        v_U − v_L), pixels, NaN where not matched; for
        :mod:`~bumperlab.bumper.disparity_agreement`.
    fb_px : float
        The pair's focal length times baseline, pixel·metres.
    """

    pair: str
    direction: str
    corners: int
    matches: int
    strip_px: tuple
    line_px: tuple = (float("nan"), float("nan"))
    median_px: float = float("nan")
    median_abs_px: float = float("nan")
    along_px: np.ndarray | None = field(default=None, repr=False, compare=False)
    fb_px: float = float("nan")

    @property
    def offset_px(self) -> float:
        """The strip median or line end of largest magnitude, pixels (NaN if
        none judged)."""
        s = np.asarray(self.strip_px + tuple(self.line_px), dtype=float)
        s = s[np.isfinite(s)]
        return float(s[np.argmax(np.abs(s))]) if len(s) else float("nan")


def _corners(image: np.ndarray) -> np.ndarray:
    """(n, 1, 2) float32 corners: the strongest FAST corners per grid cell."""
    kps = cv2.FastFeatureDetector_create(FAST_THRESHOLD, True).detect(image)
    if not kps:
        return np.zeros((0, 1, 2), np.float32)
    xy = cv2.KeyPoint_convert(kps).astype(np.float32)
    response = np.fromiter((k.response for k in kps), np.float32, len(kps))
    h, w = image.shape
    gx, gy = CORNER_GRID
    cell = (np.minimum(xy[:, 1] * gy // h, gy - 1) * gx
            + np.minimum(xy[:, 0] * gx // w, gx - 1)).astype(np.int64)
    order = np.lexsort((-response, cell))          # by cell, strongest first
    cell_sorted = cell[order]
    first = np.searchsorted(cell_sorted, cell_sorted)   # start of each one's cell
    rank = np.arange(len(order)) - first
    keep = order[rank < CORNERS_PER_CELL]
    return xy[keep].reshape(-1, 1, 2)


def _track(src: np.ndarray, dst: np.ndarray, pts: np.ndarray, guess=None, back_guess=None):
    """Track ``pts`` from ``src`` into ``dst`` and back; (found (n, 2), ok (n,) bool).

    Without guesses each track starts where the point is; with them (a
    function of the points in ``dst`` giving their guesses in ``src``,
    pixels) the forward track starts at ``guess`` ((n, 2) pixels in ``dst``)
    and the track back at ``back_guess(found)``, over
    :data:`GUIDED_LK_LEVELS` levels.
    """
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 20, 0.01)
    kw = dict(winSize=(LK_WINDOW_PX, LK_WINDOW_PX), criteria=crit,
              minEigThreshold=LK_MIN_EIGEN)
    if guess is None:
        fwd, st, _ = cv2.calcOpticalFlowPyrLK(src, dst, pts, None, maxLevel=LK_LEVELS, **kw)
        back, st2, _ = cv2.calcOpticalFlowPyrLK(dst, src, fwd, None, maxLevel=LK_LEVELS, **kw)
    else:
        init = dict(maxLevel=GUIDED_LK_LEVELS, flags=cv2.OPTFLOW_USE_INITIAL_FLOW, **kw)
        fwd, st, _ = cv2.calcOpticalFlowPyrLK(src, dst, pts,
                                              np.asarray(guess, np.float32).reshape(-1, 1, 2),
                                              **init)
        back0 = fwd.copy()                   # tracks lost forward: searched no further
        found = st.ravel() == 1
        if found.any():
            back0[found] = np.asarray(back_guess(fwd[found].reshape(-1, 2)),
                                      np.float32).reshape(-1, 1, 2)
        back, st2, _ = cv2.calcOpticalFlowPyrLK(dst, src, fwd, back0, **init)
    p, q, b = pts.reshape(-1, 2), fwd.reshape(-1, 2), back.reshape(-1, 2)
    ok = (st.ravel() == 1) & (st2.ravel() == 1) & np.isfinite(q).all(axis=1)
    ok &= np.hypot(*(b - p).T) < MAX_ROUND_TRIP_PX
    return q, ok


def _in_range(p: np.ndarray, q: np.ndarray, partner: str, max_shift_px: float) -> np.ndarray:
    """(n,) bool: the shift along the line is a disparity of the range."""
    along = p[:, 0] - q[:, 0] if partner == "right" else q[:, 1] - p[:, 1]
    return (along > -1.0) & (along < max_shift_px)


def _track_pair(left, left_c, left_var, dst, pts, partner: str, fb: float):
    """Corners of Left found in one partner; (found (n, 2), ok (n,) bool).

    First a track from where each corner is (far content); the corners it
    loses (not found, round trip off, shift out of range) are tracked again
    from the best match of a coarse search along the line over the whole
    range (near content, beyond what the pyramid follows), and back from
    the best match of a search of its own (a track back started at the
    corner would land there whatever it found: no test). Right: u_R = u_L −
    d; Up: v_U = v_L + d. ``left_c``, ``left_var``: :func:`coarse` Left and
    its :func:`patch_variance`.
    """
    p = pts.reshape(-1, 2)
    max_shift = 1.1 * fb / NEAR_M
    q, ok = _track(left, dst, pts)
    ok &= _in_range(p, q, partner, max_shift)
    lost = ~ok
    if lost.any():
        dst_c = coarse(dst)
        sign, horizontal = (-1, True) if partner == "right" else (1, False)
        guess = line_search(left_c, dst_c, patch_variance(dst_c), p[lost], sign, horizontal,
                             max_shift)
        back = lambda found: line_search(dst_c, left_c, left_var, found, -sign,  # noqa: E731
                                         horizontal, max_shift)
        q2, ok2 = _track(left, dst, pts[lost], guess, back)
        q[lost] = q2
        ok[lost] = ok2 & _in_range(p[lost], q2, partner, max_shift)
    return q, ok


def _strip_medians(where: np.ndarray, across: np.ndarray) -> tuple[tuple, tuple]:
    """Median offset in each strip, and a robust line's at the matches' ends, pixels.

    ``where`` is each match's position across the strips, 0–1. A line is
    fitted to the offsets across the image (a rolled camera's offset grows
    linearly across it) by least squares on its inliers; the scatter is
    judged about it. A strip's offset is its median, NaN with fewer than
    :data:`MIN_STRIP_MATCHES` matches or a standard error above
    :data:`MAX_STRIP_SE_PX`; the line's offsets at the 10th and 90th
    percentile of the inliers' positions (so that a roll is seen where the
    side strips hold too few corners) are NaN with fewer than twice the
    matches or a standard error above :data:`MAX_LINE_SE_PX`.
    """
    nan = float("nan")
    strip = np.minimum((where * STRIPS).astype(int), STRIPS - 1)
    resid = across - np.median(across) if len(across) else across
    keep = np.abs(resid) < 10.0
    x_mean = y_mean = slope = var = scale = 0.0
    for _ in range(3):                           # a line fitted to the inliers
        if np.count_nonzero(keep) < 2:
            break
        x, y = where[keep], across[keep]
        x_mean, y_mean = float(x.mean()), float(y.mean())
        dx = x - x_mean
        var = float(dx @ dx)
        slope = float(dx @ (y - y_mean)) / var if var > 0 else 0.0
        resid = across - (y_mean + slope * (where - x_mean))
        scale = 1.4826 * float(np.median(np.abs(resid[keep])))
        keep = np.abs(resid) < max(3.0 * scale, 0.5)
    strips = []
    for k in range(STRIPS):
        sel = strip == k
        n = int(np.count_nonzero(sel))
        if n < MIN_STRIP_MATCHES:
            strips.append(nan)
            continue
        r = resid[sel]
        se = 1.2533 * 1.4826 * float(np.median(np.abs(r - np.median(r)))) / np.sqrt(n)
        strips.append(float(np.median(across[sel])) if se <= MAX_STRIP_SE_PX else nan)
    n = int(np.count_nonzero(keep))
    ends = (nan, nan)
    if n >= 2 * MIN_STRIP_MATCHES and var > 0:
        at = np.percentile(where[keep], (10, 90))
        se = scale * np.sqrt(1.0 / n + (at - x_mean) ** 2 / var)
        ends = tuple(float(y_mean + slope * (a - x_mean)) if e <= MAX_LINE_SE_PX else nan
                     for a, e in zip(at, se))
    return tuple(strips), ends


def _gray_u8(image) -> np.ndarray:
    img = np.asarray(image)
    if img.ndim == 3:
        img = img.mean(axis=2)
    if img.dtype == np.uint8:
        return np.ascontiguousarray(img)
    full = float(np.iinfo(img.dtype).max) if np.issubdtype(img.dtype, np.integer) else 1.0
    return np.clip(np.rint(img.astype(np.float32) * np.float32(255.0 / full)), 0,
                   255).astype(np.uint8)


def epipolar_offsets(capture) -> list[PairOffset]:
    """Offsets across the epipolar lines of a rectified rig's pairs.

    Parameters
    ----------
    capture : StereoCapture or other
        ``images`` with ``left``, ``right`` and optionally ``up``
        :class:`~bumperlab.sensors.base.CameraImage` (same size, rectified,
        as :mod:`bumperlab.sensors.trinocular` gives them); anything else has
        no known geometry and gives [].

    Returns
    -------
    list of PairOffset
        Left–Right (vertical offsets, strips by column), then Up–Left
        (horizontal offsets, bands by row) when there is an Up camera.

    Notes
    -----
    Cost: ~3–8 ms for a 640 x 480 trinocular frame, single thread (one FAST
    pass, four pyramidal tracks of ≤ 288 corners, and for the corners they
    lose a line search and four more tracks).
    """
    cams = getattr(capture, "images", None)
    if not isinstance(cams, Mapping) or "left" not in cams or "right" not in cams:
        return []
    if not all(hasattr(c, "camera") and hasattr(c, "image") for c in cams.values()):
        return []
    imgs = {name: _gray_u8(c.image) for name, c in cams.items()}
    if len({im.shape for im in imgs.values()}) != 1:
        return []                       # judged by the texture check
    left = imgs["left"]
    h, w = left.shape
    pts = _corners(left)
    cam = cams["left"].camera
    pairs = [("right", "Left–Right", "vertical", float(cam.fx) * float(capture.baseline_lr_m))]
    if "up" in imgs and getattr(capture, "baseline_lu_m", None):
        pairs.append(("up", "Up–Left", "horizontal",
                      float(cam.fy) * float(capture.baseline_lu_m)))
    if len(pts) == 0:
        return [PairOffset(label, d, 0, 0, (float("nan"),) * STRIPS) for _, label, d, _ in pairs]
    p = pts.reshape(-1, 2)
    left_c = coarse(left)
    left_var = patch_variance(left_c)
    out = []
    for partner, label, direction, fb in pairs:
        q, ok = _track_pair(left, left_c, left_var, imgs[partner], pts, partner, fb)
        d = q - p
        # Right: u_R = u_L − disparity; Up: v_U = v_L + disparity
        along, across = (-d[:, 0], d[:, 1]) if partner == "right" else (d[:, 1], d[:, 0])
        where = p[ok, 0] / w if partner == "right" else p[ok, 1] / h
        strips, ends = _strip_medians(where.astype(np.float64), across[ok].astype(np.float64))
        n_ok = int(np.count_nonzero(ok))
        med = mag = float("nan")
        if n_ok >= MIN_STRIP_MATCHES:
            med, mag = float(np.median(across[ok])), float(np.median(np.abs(across[ok])))
        along_ok = np.where(ok, along, np.nan).astype(np.float64)
        out.append(PairOffset(label, direction, len(p), n_ok, strips, ends, med, mag,
                              along_ok, fb))
    return out


def calibration_faults(capture, *, max_offset_px: float = MAX_EPIPOLAR_OFFSET_PX) -> list[str]:
    """Faults of a rectified rig whose cameras left their calibration.

    Parameters
    ----------
    capture : StereoCapture or other
        As :func:`epipolar_offsets` takes it (anything else: no fault).
    max_offset_px : float
        Largest strip median offset across the epipolar line, pixels.

    Returns
    -------
    faults : list of str
        One ``implausible:`` line per pair that is off (a strip or line end
        beyond ``max_offset_px``; else the matches' median magnitude beyond
        :data:`GROSS_OFFSET_PX`; else too few corners found again), naming
        the pair and the measured offset, pixels; then a trinocular rig's
        disparity disagreement (:func:`~bumperlab.bumper.disparity_agreement.disparity_faults`). A frame with too few good corners to
        judge (no strip with :data:`MIN_STRIP_MATCHES` consistent matches)
        gives none: its stereo cloud is as thin, and judged by its points.
    """
    faults = []
    pos = epipolar_offsets(capture)
    for po in pos:
        off = po.offset_px
        strips = "/".join("n/a" if not np.isfinite(s) else f"{s:+.2f}"
                          for s in po.strip_px + tuple(po.line_px))
        if np.isfinite(off) and abs(off) > max_offset_px:
            faults.append(f"implausible: {po.pair} {po.direction} offset {off:+.2f} px across "
                          f"the epipolar lines (strips {strips} px, {po.matches} matches; at "
                          f"most {max_offset_px:g} px): calibration lost, a camera has moved")
        elif np.isfinite(po.median_abs_px) and po.median_abs_px > GROSS_OFFSET_PX:
            faults.append(f"implausible: {po.pair} {po.direction} offset {po.median_px:+.2f} px "
                          f"across the epipolar lines (median of {po.matches} matches, "
                          f"{po.median_abs_px:.2f} px in magnitude, too uneven for strips; at "
                          f"most {GROSS_OFFSET_PX:g} px): calibration lost, a camera has moved")
        elif po.corners >= MIN_CORNERS_JUDGED and po.matches < MIN_FOUND_SHARE * po.corners:
            faults.append(f"implausible: {po.pair}: only {po.matches} of {po.corners} corners "
                          "found again in the partner camera: calibration lost, a camera has "
                          "moved or sees another view")
    return faults + disparity_faults(pos)
