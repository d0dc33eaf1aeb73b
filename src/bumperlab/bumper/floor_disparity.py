"""The floor's disparity against the mount's prior: a pair's depth scale, judged on every frame.

A camera turned about its pair's epipolar direction (Right yawed, Up
pitched) keeps the epipolar lines and shifts all of that pair's disparities
by about f·tan θ (2.6 px at 0.3°, f = 500 px): depths are biased, and a
pallet 5.5 m ahead reads 6.4 m off, below the floor margin. Neither the
offsets across the lines (:mod:`~bumperlab.bumper.calibration`) nor, when
both pairs drift alike or there is one pair, the pairs' agreement
(:mod:`~bumperlab.bumper.disparity_agreement`) can see it. The floor can: the
mount says where it is, so each Left pixel below the horizon has a predicted
floor disparity, and a constant disparity offset shows as a measured minus
predicted floor disparity that is the same on every row.

:func:`floor_disparities` warps the partner image onto Left by the floor's
homography (:func:`floor_homography`), finds in tiles of the floor in front
of the truck (nearer than :data:`FLOOR_MAX_DEPTH_M`) the shift along the
epipolar line that best aligns them (ZNCC, :func:`tile_shifts`) and takes
their robust common value (:func:`robust_floor_offset`); :func:`floor_faults`
calls the pair miscalibrated when that offset is beyond what a pitch of the
mount by :data:`~bumperlab.bumper.floor.MAX_TILT_DEG` (the floor fit's
tolerance) would give. A floor in view that does not confirm the depth scale
(too plain or mirror-like to judge, or too near the tolerance to tell)
cannot vouch for a clear path: :func:`floor_unvouched_reason`. Values:
docs/decisions/001-calibration-health.md.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import cv2
import numpy as np

from bumperlab.bumper.floor import MAX_TILT_DEG

#: Tile of the floor matched on its own, rows x columns, pixels.
FLOOR_TILE_PX = (24, 48)
#: Shifts searched along the line either way, pixels of the pair: ±16 px is
#: ±1.8° of yaw at f = 500 px (the tiles' ZNCC peak must lie inside).
FLOOR_SEARCH_PX = 16
#: Only floor nearer than this is used, metres (farther tiles hold the walls'
#: feet, shelves and their mirror images on a glossy floor).
FLOOR_MAX_DEPTH_M = 6.0
#: Gaussian blur of both images before matching, σ in pixels (the floor's
#: texture is coarse; this halves the sensor noise).
FLOOR_BLUR_PX = 1.5
#: Tiles within this of the common offset are its inliers, pixels.
FLOOR_INLIER_PX = 1.0
#: The offset is judged with at least this many inlier tiles ...
MIN_FLOOR_TILES = 12
#: ... on at least this many tile rows (the same on every row: a pallet's
#: deck or a box top is one or two rows of tiles) ...
MIN_FLOOR_ROWS = 3
#: ... making at least this share of the floor's tiles (a mirror-like floor
#: gives tiles that agree on nothing) ...
MIN_FLOOR_SHARE = 0.25
#: ... and with a standard error of at most this, pixels.
MAX_FLOOR_SE_PX = 0.35
#: A judged floor vouches for the depth scale when its offset lies inside the
#: tolerance by this many standard errors; nearer the tolerance it is not
#: known to lie on either side.
VOUCH_SIGMAS = 2.0

_PAIRS = (("right", "Left–Right", "baseline_lr_m"), ("up", "Up–Left", "baseline_lu_m"))


@dataclass(frozen=True)
class FloorDisparity:
    """The floor's measured minus predicted disparity in one pair.

    Attributes
    ----------
    pair : str
        ``"Left–Right"`` or ``"Up–Left"``.
    offset_px : float
        Robust common offset of the floor tiles, the pair's pixels along the
        line; positive: the floor reads nearer than the mount says (NaN:
        none found).
    se_px : float
        Its standard error, pixels.
    tiles, inliers, rows : int
        Floor tiles in view, tiles within :data:`FLOOR_INLIER_PX` of the
        offset, and the tile rows they lie on.
    tolerance_px : float
        The offset a pitch of the mount by ``MAX_TILT_DEG`` gives on these
        tiles, pixels.
    """

    pair: str
    offset_px: float
    se_px: float
    tiles: int
    inliers: int
    rows: int
    tolerance_px: float

    @property
    def judged(self) -> bool:
        """Whether the floor was seen well enough to judge the offset."""
        return (self.inliers >= MIN_FLOOR_TILES and self.rows >= MIN_FLOOR_ROWS
                and self.inliers >= MIN_FLOOR_SHARE * self.tiles
                and bool(self.se_px <= MAX_FLOOR_SE_PX))

    @property
    def fault(self) -> bool:
        """Judged, and beyond the tolerance."""
        return self.judged and bool(abs(self.offset_px) > self.tolerance_px)

    @property
    def vouches(self) -> bool:
        """Judged, and inside the tolerance by :data:`VOUCH_SIGMAS` standard errors."""
        return self.judged and bool(abs(self.offset_px) + VOUCH_SIGMAS * self.se_px
                                    <= self.tolerance_px)


def floor_homography(camera, T_left: np.ndarray, T_partner: np.ndarray, *,
                     floor_height_m: float = 0.0) -> np.ndarray | None:
    """The homography taking a Left pixel to the partner pixel of the floor point it sees.

    Parameters
    ----------
    camera : PinholeCamera
        Both cameras' (rectified) intrinsics.
    T_left, T_partner : (4, 4) float
        The cameras' calibrated poses in the vehicle frame (optical frames).
    floor_height_m : float
        The floor plane ``z = floor_height_m``, vehicle frame, metres.

    Returns
    -------
    (3, 3) float or None
        ``H`` with ``(u_P, v_P, 1) ~ H (u, v, 1)``; None when the Left camera
        is not above the floor.
    """
    T_left, T_partner = np.asarray(T_left, float), np.asarray(T_partner, float)
    height = T_left[2, 3] - float(floor_height_m)
    if not height > 0:
        return None
    K = np.array([[camera.fx, 0.0, camera.cx], [0.0, camera.fy, camera.cy], [0.0, 0.0, 1.0]])
    rel = np.linalg.inv(T_partner) @ T_left            # Left optical -> partner optical
    down = -T_left[2, :3]                 # the floor's downward normal in Left's frame
    # X_L on the floor: down·X_L = height, so X_P = (R + t·downᵀ / height) X_L
    H = K @ (rel[:3, :3] + np.outer(rel[:3, 3], down) / height) @ np.linalg.inv(K)
    return H / H[2, 2]


def tile_shifts(left: np.ndarray, warped: np.ndarray, corners: np.ndarray, *,
                horizontal: bool, tile=FLOOR_TILE_PX, search_px: int = FLOOR_SEARCH_PX
                ) -> np.ndarray:
    """Shift along the line that aligns each Left tile with the warped partner.

    Parameters
    ----------
    left, warped : (h, w) float32
        Left and the partner warped onto Left's grid.
    corners : (n, 2) int
        Each tile's top-left (row, column), pixels; the tile and its search
        window must lie inside the images.
    horizontal : bool
        Search along rows (Left–Right) or columns (Up–Left).
    tile : (int, int)
        Rows, columns, pixels.
    search_px : int
        Shifts −search_px … search_px are searched.

    Returns
    -------
    (n,) float
        ``s`` with ``warped[p + s·e] ≈ left[p]`` (``e`` the search axis),
        sub-pixel (a parabola through the peak of ``cv2.matchTemplate``'s ZNCC),
        pixels; NaN where the peak lies at the search's end or the tile is flat.
    """
    th, tw = tile
    r = int(search_px)
    out = np.full(len(corners), np.nan)
    for i, (y, x) in enumerate(np.asarray(corners, int).reshape(-1, 2)):   # ≤ 100 tiles
        win = warped[y:y + th, x - r:x + tw + r] if horizontal else \
            warped[y - r:y + th + r, x:x + tw]
        c = cv2.matchTemplate(win, left[y:y + th, x:x + tw], cv2.TM_CCOEFF_NORMED).ravel()
        k = int(np.argmax(c))
        if 0 < k < len(c) - 1 and np.isfinite(c[k - 1:k + 2]).all():
            curv = c[k - 1] - 2.0 * c[k] + c[k + 1]
            out[i] = k - r + (0.5 * (c[k - 1] - c[k + 1]) / curv if curv < 0 else 0.0)
    return out


def robust_floor_offset(offsets, rows, *, inlier_px: float = FLOOR_INLIER_PX,
                        iterations: int = 3) -> tuple[float, float, int, int]:
    """The floor tiles' common offset: the densest cluster's median.

    Parameters
    ----------
    offsets : (n,) array_like of float
        Each tile's offset, pixels (NaN: not found).
    rows : (n,) array_like
        Each tile's row (any label).
    inlier_px : float
        Tiles within this of the estimate are its inliers, pixels.
    iterations : int
        Times the median is taken again on the inliers.

    Returns
    -------
    offset_px, se_px : float
        Start: the median of the most tiles a window ``2·inlier_px`` wide
        holds (surfaces other than the floor, a pallet's face or a wall,
        spread their offsets; the floor's agree), then the median of the
        tiles within ``inlier_px`` of it; and its standard error (1.25 ·
        1.4826 · MAD / √n), pixels. NaN without finite offsets.
    inliers, inlier_rows : int
    """
    x = np.asarray(offsets, float)
    row = np.asarray(rows)
    ok = np.isfinite(x)
    x, row = x[ok], row[ok]
    if len(x) == 0:
        return float("nan"), float("nan"), 0, 0
    xs = np.sort(x)
    ends = np.searchsorted(xs, xs + 2.0 * inlier_px, side="right")
    i = int(np.argmax(ends - np.arange(len(xs))))
    m = float(np.median(xs[i:ends[i]]))
    for _ in range(iterations):
        m = float(np.median(x[np.abs(x - m) <= inlier_px]))
    inl = np.abs(x - m) <= inlier_px
    n = int(np.count_nonzero(inl))
    se = 1.2533 * 1.4826 * float(np.median(np.abs(x[inl] - m))) / np.sqrt(n)
    return m, se, n, len(np.unique(row[inl]))


def _tile_grid(camera, T_left, H, floor_height_m, horizontal, tile, search_px):
    """The floor tiles in view: top-left corners (n, 2) int, and at their centres the
    ray's forward (vehicle x) component per metre of camera height (n,), 1/m, and
    d(partner coordinate)/d(Left coordinate) along the search axis (n,)."""
    th, tw = tile
    w, h = int(camera.width), int(camera.height)
    yy, xx = (a.ravel() for a in np.meshgrid(np.arange(h - th, -1, -th),
                                             np.arange((w % tw) // 2, w - tw + 1, tw),
                                             indexing="ij"))
    R = np.asarray(T_left, float)[:3, :3]
    height = float(T_left[2, 3]) - floor_height_m
    r = int(search_px)

    def rays(u, v):                      # vehicle-frame rays, optical z = 1
        return np.stack([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy,
                         np.ones_like(u, dtype=float)], -1) @ R.T

    # the tile's corners on the floor, nearer than FLOOR_MAX_DEPTH_M (1/depth is
    # affine in the pixel for a plane: the corners bound the tile) ...
    cu, cv = xx[:, None] + np.array([0, tw, 0, tw]), yy[:, None] + np.array([0, 0, th, th])
    down = -rays(cu, cv)[..., 2]
    on_floor = (down * FLOOR_MAX_DEPTH_M >= height).all(axis=1)
    # ... and its search window's corners inside Left and, through H, the partner
    su = cu + (np.array([-r, r, -r, r]) if horizontal else 0)
    sv = cv + (0 if horizontal else np.array([-r, -r, r, r]))
    p = np.stack([su, sv, np.ones_like(su)], -1).astype(float) @ H.T
    with np.errstate(divide="ignore", invalid="ignore"):
        pu, pv = p[..., 0] / p[..., 2], p[..., 1] / p[..., 2]
    inside = ((su >= 0) & (su <= w) & (sv >= 0) & (sv <= h) & (p[..., 2] > 0)
              & (pu >= 0) & (pu <= w - 1) & (pv >= 0) & (pv <= h - 1)).all(axis=1)
    keep = on_floor & inside
    yy, xx = yy[keep], xx[keep]
    uc, vc = xx + 0.5 * tw, yy + 0.5 * th
    forward = rays(uc, vc)[:, 0] / height
    q = np.stack([uc, vc, np.ones_like(uc)], -1) @ H.T
    i = 0 if horizontal else 1
    jac = (H[i, i] * q[:, 2] - q[:, i] * H[2, i]) / q[:, 2] ** 2
    return np.column_stack([yy, xx]).astype(int), forward, jac


def _as_f32(image) -> np.ndarray:
    img = np.asarray(image)
    return (img.mean(axis=2) if img.ndim == 3 else img).astype(np.float32)


def _blurred(image, top: int, bottom: int) -> np.ndarray:
    """Rows ``top:bottom`` of a grey image, float32, blurred by :data:`FLOOR_BLUR_PX`
    (the rows around them feed the blur)."""
    img = np.asarray(image)
    pad = int(np.ceil(3 * FLOOR_BLUR_PX))
    lo, hi = max(0, top - pad), min(img.shape[0], bottom + pad)
    out = cv2.GaussianBlur(_as_f32(img[lo:hi]), (0, 0), FLOOR_BLUR_PX)
    return out[top - lo:bottom - lo]


def floor_disparities(capture, *, floor_height_m: float = 0.0) -> list[FloorDisparity]:
    """The floor's disparity offset in each pair of a rectified rig (module notes).

    Parameters
    ----------
    capture : StereoCapture or other
        ``images`` with ``left``, ``right`` and optionally ``up``
        :class:`~bumperlab.sensors.base.CameraImage` (rectified, with their
        calibrated poses); anything else gives [].
    floor_height_m : float
        The floor the mount expects, ``z`` in the vehicle frame, metres.

    Returns
    -------
    list of FloorDisparity
        Left–Right, then Up–Left when there is an Up camera. A pair whose
        Left camera sees no floor within :data:`FLOOR_MAX_DEPTH_M` (above the
        floor, looking at it) has ``tiles == 0``.

    Notes
    -----
    Cost: ~5 ms of CPU a pair at 640 x 480, single thread (the floor's rows
    blurred and warped; a ZNCC search of ~50 tiles of 24 x 48 px over ±16 px,
    ~45 µs each).
    """
    cams = getattr(capture, "images", None)
    if not isinstance(cams, Mapping) or "left" not in cams or "right" not in cams:
        return []
    needed = ("camera", "image", "T_vehicle_camera")
    if not all(all(hasattr(c, a) for a in needed) for c in cams.values()):
        return []
    left_cam = cams["left"]
    T_left = np.asarray(left_cam.T_vehicle_camera, float)
    out = []
    for name, label, baseline_key in _PAIRS:
        partner = cams.get(name)
        baseline = getattr(capture, baseline_key, None)
        if partner is None or not baseline:
            continue
        horizontal = name == "right"
        cam = left_cam.camera
        H = floor_homography(cam, T_left, partner.T_vehicle_camera, floor_height_m=floor_height_m)
        corners = np.zeros((0, 2), int)
        if H is not None and np.shape(partner.image) == np.shape(left_cam.image):
            corners, forward, jac = _tile_grid(cam, T_left, H, float(floor_height_m),
                                               horizontal, FLOOR_TILE_PX, FLOOR_SEARCH_PX)
        if len(corners) == 0:
            out.append(FloorDisparity(label, float("nan"), float("nan"), 0, 0, 0, float("nan")))
            continue
        # only the rows the tiles and their search windows cover are blurred and warped
        r = 0 if horizontal else FLOOR_SEARCH_PX
        top = int(corners[:, 0].min()) - r
        bottom = int(corners[:, 0].max()) + FLOOR_TILE_PX[0] + r
        left = _blurred(left_cam.image, top, bottom)
        shift = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, float(top)], [0.0, 0.0, 1.0]])
        warped = cv2.warpPerspective(_as_f32(partner.image), H @ shift,
                                     (left.shape[1], bottom - top),
                                     flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
        warped = cv2.GaussianBlur(warped, (0, 0), FLOOR_BLUR_PX)
        corners = corners - [top, 0]
        s = tile_shifts(left, warped, corners, horizontal=horizontal)
        # Right: the floor's true partner column is u_P − offset; Up: v_P + offset
        offsets = -s * jac if horizontal else s * jac
        off, se, n, rows = robust_floor_offset(offsets, corners[:, 0])
        fb = float(cam.fx if horizontal else cam.fy) * float(baseline)
        tol = float(np.median(fb * np.tan(np.deg2rad(MAX_TILT_DEG)) * forward))
        out.append(FloorDisparity(label, off, se, len(corners), n, rows, tol))
    return out


def floor_faults(floors) -> list[str]:
    """``implausible:`` faults of the pairs whose floor lies off the mount's prior.

    Parameters
    ----------
    floors : list of FloorDisparity

    Returns
    -------
    list of str
        One line per judged pair whose offset exceeds its tolerance, naming
        the pair and the offset, pixels.
    """
    return [f"implausible: {f.pair} floor disparity {f.offset_px:+.2f} px off the mount's "
            f"prior (median of {f.inliers} of {f.tiles} floor tiles on {f.rows} rows, "
            f"standard error {f.se_px:.2f} px; a {MAX_TILT_DEG:g}° pitch gives "
            f"{f.tolerance_px:.2f} px): depths biased {'near' if f.offset_px > 0 else 'far'}, "
            "calibration lost (a camera turned about the epipolar direction)"
            for f in floors if f.fault]


def floor_unvouched_reason(floors) -> str | None:
    """Why a rig's CLEAR cannot vouch for the path: the floor in view does not
    show its depth scale right (not seen well enough, or too near the
    tolerance to tell); None otherwise.

    Parameters
    ----------
    floors : list of FloorDisparity

    Returns
    -------
    str or None
        None when a pair vouches, or when no pair sees the floor at all
        (``tiles == 0``: the check does not apply to the mount).
    """
    seen = [f for f in floors if f.tiles > 0]
    if not seen or any(f.vouches for f in seen):
        return None

    def why(f):
        if f.judged:
            return (f"{f.pair} {f.offset_px:+.2f} ± {f.se_px:.2f} px, within "
                    f"{f.tolerance_px:.2f} px but not by {VOUCH_SIGMAS:g} standard errors")
        se = f", standard error {f.se_px:.2f} px" if np.isfinite(f.se_px) else ""
        return f"{f.pair}: {f.inliers} of {f.tiles} floor tiles agree on {f.rows} rows{se}"
    gates = (f"; judged with at least {MIN_FLOOR_TILES} tiles and {MIN_FLOOR_SHARE:.0%} on "
             f"{MIN_FLOOR_ROWS} rows, standard error at most {MAX_FLOOR_SE_PX:g} px"
             if not all(f.judged for f in seen) else "")
    return ("the floor in view does not confirm the depth scale against the mount ("
            + "; ".join(why(f) for f in seen) + gates + "): it cannot vouch for a clear path")
