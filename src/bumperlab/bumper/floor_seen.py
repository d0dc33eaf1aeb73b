"""How far a camera rig sees the path's floor: a stereo CLEAR vouches for floor only where it sees it.

The mount says which Left pixels must show the path's floor between the
view's near edge and the end of the stop zone, and, through the floor's
homography (:func:`~bumperlab.bumper.floor_disparity.floor_homography`),
where the partner camera sees the same floor point. Warped onto Left by that
homography, the partner's image of a floor that is there aligns with Left at
shift 0; a surface lower than the floor (the ground beyond a dock's edge, or
a glossy floor's mirror image) aligns at a shift of ``d·Δh / (h + Δh)``
(``d`` the floor's disparity, ``h`` the camera's height, ``Δh`` how much
lower); a floor with no texture the cameras resolve aligns nowhere.

The path's floor is cut into bands along x (:data:`BAND_M`, ending at the
stop zone's end). In each band and pair, the band-pass filtered Left pixels
are correlated with the warped partner over shifts along the epipolar axis
(:func:`band_correlations`). The band's floor is *confirmed* by a pair when
the correlation has a local maximum within the floor's tolerance
(:data:`FLOOR_TOL_M` of height, at least 1 px) that stands out of the
sensor noise: ``z = c·sqrt(n / A)``, with ``n`` the band's pixels and ``A``
the correlation area of the filtered white noise (the variance of the
correlation of two independent noise images is ``A / n``); the pairs' ``z``
(those > 0) added in quadrature reach :data:`MIN_Z`. A glossy
floor adds its reflection's peak elsewhere; the floor's own texture still
gives a local maximum at 0. The floor is *seen to* the near edge of the first
band, from the view's near edge on, that no pair confirms
(:func:`floor_seen`). Values: docs/decisions/004-drop-offs.md, "Floor seen
only so far".
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import cv2
import numpy as np

from bumperlab.bumper.floor_disparity import floor_homography

#: Length of a band of the path's floor along x, metres.
BAND_M = 0.5
#: A surface within this height of the floor the mount expects counts as the
#: floor (the mount's below-floor rule's 0.15 m), metres.
FLOOR_TOL_M = 0.15
#: Band-pass of both images before correlating, Gaussian σ in pixels: the
#: small one halves the sensor noise, the large one removes shading.
BANDPASS_SIGMAS_PX = (1.0, 3.0)
#: Smallest noise-normalised correlation (both pairs, in quadrature) of a
#: confirmed band.
MIN_Z = 4.0

_PAIRS = (("right", "Left–Right", True), ("up", "Up–Left", False))


@dataclass(frozen=True)
class FloorSeen:
    """How far the path's floor was seen, for one camera rig's frame.

    Attributes
    ----------
    band_x_m : (k + 1,) float
        The judged bands' edges along x, near to far, ending at the stop
        zone's end, vehicle frame, metres.
    z : (k, p) float
        Each band's noise-normalised correlation at its best local maximum
        within the floor's tolerance, per pair (-inf: none).
    pairs : tuple of str
        The pairs' names, in the order of ``z``'s columns.
    confirmed : (k,) bool
        The pairs' positive ``z``, added in quadrature, reach :data:`MIN_Z`.
    """

    band_x_m: np.ndarray
    z: np.ndarray
    pairs: tuple
    confirmed: np.ndarray

    @property
    def seen_to_m(self) -> float:
        """x up to which the floor is seen from the view's near edge on, metres."""
        miss = np.flatnonzero(~self.confirmed)
        return float(self.band_x_m[miss[0]] if len(miss) else self.band_x_m[-1])


def noise_area_px(sigmas_px=BANDPASS_SIGMAS_PX) -> float:
    """Correlation area of white noise through the band-pass, pixels².

    Parameters
    ----------
    sigmas_px : (float, float)
        The band-pass's Gaussian σs, pixels.

    Returns
    -------
    float
        ``Σ ρ(τ)²`` over all 2D lags ``τ``, ``ρ`` the filtered noise's
        normalised autocorrelation: the correlation of two independent noise
        images over ``n`` pixels has variance ``A / n``.
    """
    r = int(np.ceil(6 * max(sigmas_px)))
    impulse = np.zeros((2 * r + 1, 2 * r + 1), np.float32)
    impulse[r, r] = 1.0
    k = _bandpass(impulse, sigmas_px)
    ac = cv2.filter2D(k, -1, k, borderType=cv2.BORDER_CONSTANT)   # k is symmetric
    return float(((ac / ac.max()) ** 2).sum())


def _bandpass(image, sigmas_px=BANDPASS_SIGMAS_PX) -> np.ndarray:
    img = np.asarray(image, np.float32)
    return cv2.GaussianBlur(img, (0, 0), sigmas_px[0]) - cv2.GaussianBlur(img, (0, 0), sigmas_px[1])


def path_floor_pixels(camera, T_left: np.ndarray, volume, band_x_m: np.ndarray, *,
                      floor_height_m: float = 0.0, margin_px: int = 0):
    """The Left pixels that must show the path's floor, by band.

    Parameters
    ----------
    camera : PinholeCamera
        Left's (rectified) intrinsics.
    T_left : (4, 4) float
        Left's calibrated pose in the vehicle frame (optical frame).
    volume : DetectionVolume
        The path (its width and centre line).
    band_x_m : (k + 1,) float
        Band edges along x, increasing, vehicle frame, metres.
    floor_height_m : float
        The floor the mount expects, ``z`` in the vehicle frame, metres.
    margin_px : int
        Pixels this close to the image's border are left out.

    Returns
    -------
    index : (m,) int
        Flat indices (row-major) of the pixels whose ray meets the floor
        plane in the path, inside a band.
    band : (m,) int
        Their bands.
    whole : (k,) bool
        The bands whose near edge, across the whole path, lies inside the
        image (less the margin): the bands the camera must see entirely.
    """
    T = np.asarray(T_left, float)
    height = float(T[2, 3]) - float(floor_height_m)
    w, h = int(camera.width), int(camera.height)
    vv, uu = np.mgrid[0:h, 0:w]
    ray = np.stack([(uu - camera.cx) / camera.fx, (vv - camera.cy) / camera.fy,
                    np.ones((h, w))], -1) @ T[:3, :3].T
    down = -ray[..., 2]
    looks_down = down > 1e-9
    t = np.where(looks_down, height / np.where(looks_down, down, 1.0), np.nan)
    x = T[0, 3] + t * ray[..., 0]
    y = T[1, 3] + t * ray[..., 1]
    m = int(margin_px)
    inner = np.zeros((h, w), bool)
    inner[m:h - m, m:w - m] = True
    half = 0.5 * volume.path_width_m
    with np.errstate(invalid="ignore"):
        keep = (inner & looks_down & (np.abs(y - volume.center_y_m) <= half)
                & (x >= band_x_m[0]) & (x < band_x_m[-1]))
    index = np.flatnonzero(keep)
    band = np.searchsorted(band_x_m, x.ravel()[index], side="right") - 1
    return index, band, _whole_bands(camera, T, volume, band_x_m, floor_height_m, m)


def _whole_bands(camera, T, volume, band_x_m, floor_height_m, margin_px) -> np.ndarray:
    """(k,) bool: the bands whose near edge's ends project inside the image less the margin."""
    half = 0.5 * volume.path_width_m
    ends = np.array([[xe, volume.center_y_m + s * half, floor_height_m]
                     for xe in band_x_m[:-1] for s in (-1.0, 1.0)])
    cam_pts = (ends - T[:3, 3]) @ T[:3, :3]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = camera.fx * cam_pts[:, 0] / cam_pts[:, 2] + camera.cx
        v = camera.fy * cam_pts[:, 1] / cam_pts[:, 2] + camera.cy
    m, w, h = int(margin_px), int(camera.width), int(camera.height)
    inside = (cam_pts[:, 2] > 0) & (u >= m) & (u <= w - 1 - m) & (v >= m) & (v <= h - 1 - m)
    return inside.reshape(-1, 2).all(axis=1)


def band_correlations(left: np.ndarray, warped: np.ndarray, index: np.ndarray, band: np.ndarray,
                      n_bands: int, shifts: np.ndarray, *, horizontal: bool) -> np.ndarray:
    """Correlation of each band's Left pixels with the warped partner, per shift.

    Parameters
    ----------
    left, warped : (h, w) float
        Band-passed Left and partner (warped onto Left's grid).
    index, band : (m,) int
        Flat pixel indices and their bands (:func:`path_floor_pixels`); every
        shifted index must lie inside the image.
    n_bands : int
    shifts : (s,) int
        Shifts along the epipolar axis, pixels.
    horizontal : bool
        Shift along rows (Left–Right) or columns (Up–Left).

    Returns
    -------
    (n_bands, s) float
        ``Σ a·b / sqrt(Σ a² Σ b²)`` over each band (``a`` Left, ``b`` the
        partner shifted); 0 for an empty band.
    """
    step = 1 if horizontal else left.shape[1]
    lf, wf = np.ravel(left), np.ravel(warped)
    a = lf[index]
    saa = np.bincount(band, a * a, n_bands)
    out = np.zeros((n_bands, len(shifts)))
    for j, s in enumerate(np.asarray(shifts, int)):     # ~20 shifts, vectorised over pixels
        b = wf[index + s * step]
        sab = np.bincount(band, a * b, n_bands)
        sbb = np.bincount(band, b * b, n_bands)
        denom = np.sqrt(saa * sbb)
        out[:, j] = np.divide(sab, denom, out=np.zeros(n_bands), where=denom > 0)
    return out


def floor_seen(capture, volume, *, floor_height_m: float = 0.0) -> FloorSeen | None:
    """How far a rectified rig sees the path's floor up to the stop zone's end.

    Parameters
    ----------
    capture : StereoCapture or other
        ``images`` with ``left``, ``right`` and optionally ``up``
        :class:`~bumperlab.sensors.base.CameraImage` (rectified, with their
        calibrated poses); anything else gives None.
    volume : DetectionVolume
        The path; bands end at its stop zone's end.
    floor_height_m : float
        The floor the mount expects, ``z`` in the vehicle frame, metres.

    Returns
    -------
    FloorSeen or None
        None when there is no rig, Left is not above the floor, or no band
        of the stop zone lies wholly in view (the coverage rules' matter).

    Notes
    -----
    Cost: ~50 ms of CPU at 640 x 480 (the floor point of every pixel,
    two warps and band-passes, ≤ 22 shifts of ~40 000 pixels per pair).
    """
    cams = getattr(capture, "images", None)
    if not isinstance(cams, Mapping) or "left" not in cams or "right" not in cams:
        return None
    needed = ("camera", "image", "T_vehicle_camera")
    if not all(all(hasattr(c, a) for a in needed) for c in cams.values()):
        return None
    left = cams["left"]
    cam, T = left.camera, np.asarray(left.T_vehicle_camera, float)
    height = float(T[2, 3]) - float(floor_height_m)
    end = volume.stop_end_x_m
    n = int(np.ceil((end - volume.front_x_m) / BAND_M - 1e-9))
    if not (height > 0 and n > 0):
        return None
    edges = end - BAND_M * np.arange(n, -1, -1)
    edges[0] = max(edges[0], volume.front_x_m)
    # the bands wholly in view; the floor's disparity at their far edges,
    # through the larger baseline (a bound for both pairs), and the floor's
    # tolerance there, at least 1 px
    whole = _whole_bands(cam, T, volume, edges, float(floor_height_m), 0)
    if not whole.any():
        return None
    edges = edges[int(np.argmax(whole)):]
    baseline = max(float(getattr(capture, "baseline_lr_m", 0.0) or 0.0),
                   float(getattr(capture, "baseline_lu_m", 0.0) or 0.0))
    disparity = float(cam.fx) * baseline / np.maximum(edges[1:] - float(T[0, 3]), 1e-3)
    tol = np.maximum(1.0, disparity * FLOOR_TOL_M / (height + FLOOR_TOL_M))
    reach = int(np.ceil(tol.max())) + 1
    index, band, whole = path_floor_pixels(cam, T, volume, edges, floor_height_m=floor_height_m,
                                           margin_px=reach)
    if not whole.any():
        return None
    first = int(np.argmax(whole))
    keep = band >= first
    index, band = index[keep], band[keep] - first
    edges, tol = edges[first:], tol[first:]
    k = len(edges) - 1
    counts = np.bincount(band, minlength=k)
    shifts = np.arange(-reach, reach + 1)
    near = np.abs(shifts)[None, 1:-1] <= tol[:, None]
    area = noise_area_px()
    img = np.asarray(left.image)
    lp = _bandpass(img if img.ndim == 2 else img.mean(axis=2))
    zs, names = [], []
    for key, label, horizontal in _PAIRS:
        partner = cams.get(key)
        H = None if partner is None else floor_homography(cam, T, partner.T_vehicle_camera,
                                                          floor_height_m=floor_height_m)
        if H is None or np.shape(partner.image) != np.shape(left.image):
            continue
        warped = cv2.warpPerspective(np.asarray(partner.image, np.float32), H,
                                     (img.shape[1], img.shape[0]),
                                     flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
        c = band_correlations(lp, _bandpass(warped), index, band, k, shifts,
                              horizontal=horizontal)
        peak = (c[:, 1:-1] > c[:, :-2]) & (c[:, 1:-1] > c[:, 2:]) & near
        best = np.where(peak, c[:, 1:-1], -np.inf).max(axis=1)
        zs.append(best * np.sqrt(counts / area))
        names.append(label)
    if not zs:
        return None
    z = np.column_stack(zs)
    both = np.sqrt((np.where(np.isfinite(z), np.maximum(z, 0.0), 0.0) ** 2).sum(axis=1))
    return FloorSeen(edges, z, tuple(names), both >= MIN_Z)


def floor_unseen_reason(seen: FloorSeen | None, volume) -> str | None:
    """Why a rig's CLEAR cannot vouch for the stop zone's floor; None if it can.

    Parameters
    ----------
    seen : FloorSeen or None
        :func:`floor_seen`'s result (None: not judged, no reason).
    volume : DetectionVolume

    Returns
    -------
    str or None
        When the floor is not seen to the stop zone's end: the distance it is
        seen to and what would confirm the next band.
    """
    if seen is None or seen.confirmed.all():
        return None
    x = seen.seen_to_m
    k = int(np.argmin(seen.confirmed))
    both = float(np.sqrt((np.where(np.isfinite(seen.z[k]), np.maximum(seen.z[k], 0.0),
                                   0.0) ** 2).sum()))
    zs = ", ".join(f"{p} z = {z:.1f}" if np.isfinite(z) else f"{p} no peak"
                   for p, z in zip(seen.pairs, seen.z[k])) + f", together {both:.1f}"
    return (f"floor seen only to x ≈ {x:.2f} m of the stop zone (to "
            f"x = {volume.stop_end_x_m:.2f} m): the path's floor at {seen.band_x_m[k]:.2f}.."
            f"{seen.band_x_m[k + 1]:.2f} m does not match at the floor's disparity ({zs}; "
            f"{MIN_Z:g} needed): a drop-off or a floor too plain or dim to see there; "
            "it cannot vouch for a clear path")
