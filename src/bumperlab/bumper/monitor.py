"""Input fault monitor: the bumper fails safe.

A sensor input that is missing, stale, frozen or implausible must give STOP,
never CLEAR. :func:`image_faults` and :func:`point_faults` are stateless
checks of one input, :func:`texture_faults` checks the cameras of one rig
against each other, :func:`frame_image_faults` runs both on a frame's images;
:class:`FaultMonitor` adds what needs the previous frame (timestamps,
identical frames). Every fault is one line starting with its
class: ``missing:``, ``stale:``, ``frozen:``, ``implausible:``.
:func:`bumperlab.bumper.decision.stop_for_faults` turns faults into STOP, and
:func:`bumperlab.bumper.frame.bumper_decision` runs the monitor before
any processing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import cv2
import numpy as np
from numba import njit

from bumperlab.bumper.calibration import calibration_faults
from bumperlab.bumper.impulse_noise import impulse_faults
from bumperlab.geometry import PointCloud

#: A pixel at or below this fraction of full scale is black (5 DN of 255).
DARK_LEVEL = 5.0 / 255.0
#: A pixel at or above this fraction of full scale is saturated (250 DN of 255).
SATURATED_LEVEL = 250.0 / 255.0
#: An image with at least this share of black (or of saturated) pixels is blind.
MAX_EXTREME_FRACTION = 0.98
#: An image whose standard deviation is below this fraction of full scale is
#: constant (0.5 DN of 255: below any real sensor's read noise).
MIN_STD = 0.5 / 255.0
#: Points farther than this from the sensor are impossible, metres (beyond the
#: range of every modelled sensor: stereo 10 m, TOF 7.5 m, lidar 8 m).
MAX_RANGE_M = 50.0
#: Plausible heights in the vehicle frame, metres.
Z_LIMITS_M = (-5.0, 20.0)
#: Fewest points a 3D sensor's frame may hold: it sees at least the floor in
#: front of it (thousands of points in every rendered scene); fewer means the
#: sensor is blind, covered or pointed away.
MIN_3D_POINTS = 100
#: Earlier frames each input is compared with for the frozen test: a stuck
#: double or triple buffer repeats a frame two or three frames later.
FROZEN_HISTORY = 3

# The texture cross-check (:func:`texture_faults`). The values were chosen on
# the 12 rendered empty scenes (corridor, workshop, basement, open hall x 3
# seeds), the demo's 9 scenes and the open hall with the paper4 rig at 4 m:
# there, a tile that is flat in one camera has a partner whose least textured
# tile over the disparity range holds at most 11 % edge pixels (a flat wall
# beside the rig's post, the workshop at 3 m; ≤ 7 % elsewhere); with the Left
# lens covered over the centre quarter of each side (uniform grey, grey with
# sensor noise, or blurred by an 8 px Gaussian) the covered tiles' partners
# hold 57–77 %.
#: Images are averaged over 2 x 2 pixels first: halves the sensor noise
#: (σ ≈ 5–6 DN of 255 in the rendered scenes) and the work.
TEXTURE_BINNING = 2
#: A pixel of the binned image is an edge pixel when its 3 x 3 Sobel gradient
#: |gx| + |gy| exceeds this (DN of 255, Sobel units: 4x a step's height): a
#: 15 DN step, about the weakest edge the sparse-edge matcher uses (Canny's
#: low threshold 50 on the full image's Sobel, a 12 DN step), and 6 σ of the
#: binned noise's gradient, so a covered area's noise is no texture.
TEXTURE_EDGE_LEVEL = 60.0
#: Side of a texture tile, full-resolution pixels (a hand's width at 1 m).
TEXTURE_TILE_PX = 48
#: A tile with fewer edge pixels than this share is flat ...
FLAT_EDGE_FRACTION = 0.02
#: ... and its partner textured there when even the least textured of the
#: partner's tiles along the epipolar line, over the disparity range, has at
#: least this share (2.2x the most the rendered scenes show, see above).
TEXTURED_EDGE_FRACTION = 0.25
#: Nearest depth the cross-check looks for a tile's match at, metres: the
#: disparity range is 0 .. f·B / this (the stereo matchers' default
#: ``min_distance_m``; 100 px for f = 500 px, B = 0.2 m).
TEXTURE_NEAR_M = 1.0


def _full_scale(dtype: np.dtype) -> float:
    if np.issubdtype(dtype, np.integer):
        return float(np.iinfo(dtype).max)
    return 1.0  # float images are 0..1 (CONTRACT: intensity 0–1)


def image_faults(image: np.ndarray, *, name: str = "image", dark_level: float = DARK_LEVEL,
                 saturated_level: float = SATURATED_LEVEL,
                 max_extreme_fraction: float = MAX_EXTREME_FRACTION,
                 min_std: float = MIN_STD) -> list[str]:
    """Faults of one image, judged on its own.

    Parameters
    ----------
    image : (h, w) or (h, w, c) array
        Integer images are judged against their dtype's maximum, float images
        against 1.0.
    name : str
        Used in the messages.
    dark_level, saturated_level : float
        Black / saturated pixel thresholds, fractions of full scale.
    max_extreme_fraction : float
        Share of black, or of saturated, pixels that makes the image blind.
    min_std : float
        Standard deviation below which the image is constant, fraction of
        full scale.

    Returns
    -------
    faults : list of str
        Empty when the image is plausible; an image neither black,
        saturated nor constant is also judged for salt-and-pepper noise
        (:func:`~bumperlab.bumper.impulse_noise.impulse_faults`).
    """
    if image is None:
        return [f"missing: no image {name!r}"]
    img = np.asarray(image)
    if img.ndim not in (2, 3) or img.size == 0:
        return [f"implausible: image {name!r} has shape {img.shape}"]
    if not (np.issubdtype(img.dtype, np.integer) or np.issubdtype(img.dtype, np.floating)):
        return [f"implausible: image {name!r} has dtype {img.dtype}"]
    full = _full_scale(img.dtype)
    if np.issubdtype(img.dtype, np.floating) and not np.isfinite(img).all():
        return [f"implausible: image {name!r} has non-finite pixels"]
    faults = []
    dark = np.count_nonzero(img <= dark_level * full) / img.size
    bright = np.count_nonzero(img >= saturated_level * full) / img.size
    if dark >= max_extreme_fraction:
        faults.append(f"implausible: image {name!r} is black ({dark:.1%} of pixels)")
    elif bright >= max_extreme_fraction:
        faults.append(f"implausible: image {name!r} is saturated ({bright:.1%} of pixels)")
    else:
        std = float(img[::2, ::2].std(dtype=np.float64)) / full   # a quarter of the pixels suffices
        if std < min_std:
            faults.append(f"implausible: image {name!r} is constant "
                          f"(std {std * full:.3g} of full scale {full:g})")
    return faults or impulse_faults(img, name=name)


@njit(cache=True)
def _point_counts(p, origin, max_range2, z_lo, z_hi):
    # one pass instead of five NumPy ones over the cloud (the bumper judges
    # every frame's ~20 000 points): non-finite rows, rows beyond the range,
    # rows outside the z limits (the last two among finite rows only)
    bad = far = out_z = 0
    for i in range(p.shape[0]):
        x, y, z = p[i, 0], p[i, 1], p[i, 2]
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            bad += 1
            continue
        dx, dy, dz = x - origin[0], y - origin[1], z - origin[2]
        far += dx * dx + dy * dy + dz * dz > max_range2
        out_z += z < z_lo or z > z_hi
    return bad, far, out_z


def point_faults(points, *, origin=None, max_range_m: float = MAX_RANGE_M,
                 z_limits_m: tuple[float, float] = Z_LIMITS_M, min_points: int = 1) -> list[str]:
    """Faults of one point cloud, judged on its own.

    Parameters
    ----------
    points : PointCloud or (n, 3) float or None
        Vehicle frame, metres.
    origin : (3,) float, optional
        Sensor origin for the range test; the cloud's own origin for a
        PointCloud, else the vehicle origin.
    max_range_m : float
        Points farther from the origin are impossible, metres.
    z_limits_m : (2,) float
        Plausible z range, metres.
    min_points : int
        Fewer points: the sensor is blind (a 3D sensor sees at least the
        floor). Use 0 for a planar lidar that may legitimately see nothing.

    Returns
    -------
    faults : list of str
    """
    if points is None:
        return ["missing: no point cloud"]
    if isinstance(points, PointCloud):
        origin = points.origin if origin is None else origin
        p = points.points
    else:
        p = np.asarray(points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3:
            return [f"implausible: points have shape {p.shape}, expected (n, 3)"]
    origin = np.zeros(3) if origin is None else np.asarray(origin, dtype=float).reshape(3)
    if not np.isfinite(origin).all():
        # the range test below would pass every point
        return [f"implausible: sensor origin {origin.tolist()} not finite"]
    if len(p) < min_points:
        return [f"missing: {len(p)} point(s), at least {min_points} expected"]
    bad, far, out_z = _point_counts(np.ascontiguousarray(p, dtype=np.float64), origin,
                                    float(max_range_m) ** 2, float(z_limits_m[0]),
                                    float(z_limits_m[1]))
    if bad:
        return [f"implausible: {bad} non-finite point(s) (NaN/inf)"]
    faults = []
    if far:
        faults.append(f"implausible: {far} point(s) beyond {max_range_m:g} m of the sensor")
    if out_z:
        faults.append(f"implausible: {out_z} point(s) with z outside "
                      f"[{z_limits_m[0]:g}, {z_limits_m[1]:g}] m")
    return faults


def age_faults(frame_timestamp_s: float | None, now_s: float, *, max_age_s: float,
               frame_period_s: float) -> list[str]:
    """Faults of a frame's age at ``now_s``, judged on its own.

    Parameters
    ----------
    frame_timestamp_s : float or None
        Capture time of the frame, seconds.
    now_s : float
        Time of the check, same clock, seconds.
    max_age_s : float
        A frame older than this is stale, seconds.
    frame_period_s : float
        A frame more than one period in the future is implausible, seconds.

    Returns
    -------
    faults : list of str
    """
    if frame_timestamp_s is None:
        return ["missing: no frame timestamp"]
    ts = float(frame_timestamp_s)
    if not (math.isfinite(ts) and math.isfinite(now_s)):
        return [f"implausible: timestamp {ts!r} or clock {now_s!r} not finite"]
    age = now_s - ts
    if age > max_age_s:
        return [f"stale: frame is {age:.3f} s old (max {max_age_s:.3f} s)"]
    if age < -frame_period_s:
        return [f"implausible: frame timestamp {-age:.3f} s in the future"]
    return []


def coverage_faults(section: np.ndarray, visible: np.ndarray | None) -> list[str]:
    """Fault when the sensor does not see the whole cross-section of the path.

    A sensor turned away from the path, tilted to the floor or mounted above
    the volume returns a plausible cloud without a point in the path: its
    CLEAR would vouch for space it never looked at.

    Parameters
    ----------
    section : (n, 3) float
        :meth:`~bumperlab.bumper.volume.DetectionVolume.far_section`.
    visible : (n,) bool or None
        Which of them the sensor's field of view holds
        (:meth:`bumperlab.sensors.base.Sensor.in_view`); None: unknown (no check).

    Returns
    -------
    faults : list of str
    """
    if visible is None:
        return []
    from bumperlab.bumper.coverage import checked_mask

    visible, faults = checked_mask(visible, len(section), "the field-of-view callback")
    if faults:
        return faults
    missed = int(np.count_nonzero(~visible))
    if not missed:
        return []
    x = float(section[0, 0]) if len(section) else float("nan")
    return [f"implausible: the field of view misses {missed} of {len(visible)} points of the "
            f"path's cross-section at x = {x:.2f} m: the sensor cannot vouch for the path"]


def named_images(images) -> list:
    """The camera images of a frame's input that are judged, as (name, array) pairs.

    Parameters
    ----------
    images : None, array, CameraImage, mapping, sequence or capture
        A mapping of name to array (or :class:`~bumperlab.sensors.base.CameraImage`),
        a :class:`~bumperlab.sensors.base.StereoCapture`, one image, a
        sequence of them (named ``image[i]``), or a
        :class:`~bumperlab.sensors.base.DepthCapture` or
        :class:`~bumperlab.sensors.base.ScanCapture`.

    Returns
    -------
    list of (str, array or None)
        Empty for None, a depth capture and a scan. A value that is None
        stays None (a missing image, judged by :func:`image_faults`).

    Notes
    -----
    Only camera images are judged: a depth sensor's IR or amplitude image is
    dark by nature (sparse dots, 1/r² LED light: 99.4 % black in the rendered
    open hall at 3 m), and its health shows in its valid depth points instead
    (:func:`point_faults`, the frozen test on the point cloud). The bumper's
    checks with and without a :class:`FaultMonitor` both use this helper, so
    they judge the same images.
    """
    if images is None:
        return []
    if isinstance(images, np.ndarray) or (hasattr(images, "camera") and hasattr(images, "image")):
        items = [("image", images)]                      # one array or CameraImage
    elif hasattr(images, "images"):                      # a StereoCapture
        items = list(images.images.items())
    elif hasattr(images, "intensity") or hasattr(images, "ranges"):
        return []                                        # depth capture, scan: by their points
    elif isinstance(images, Mapping):
        items = list(images.items())
    elif isinstance(images, (list, tuple)):
        items = [(f"image[{i}]", im) for i, im in enumerate(images)]
    else:
        # an input handed over for checking is never skipped unseen
        raise TypeError(f"cannot judge images of type {type(images).__name__}")
    return [(str(k), getattr(v, "image", v)) for k, v in items]


def _edge_sums(image: np.ndarray) -> np.ndarray:
    """Integral image of the edge pixels of the binned image, (h/b + 1, w/b + 1) int32."""
    img = np.asarray(image)
    if img.ndim == 3:
        img = img.mean(axis=2)
    if img.dtype != np.uint8:
        img = img.astype(np.float32) * np.float32(255.0 / _full_scale(np.asarray(image).dtype))
    h, w = img.shape
    b = TEXTURE_BINNING
    small = cv2.resize(img, (w // b, h // b), interpolation=cv2.INTER_AREA)
    gx = cv2.Sobel(small, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(small, cv2.CV_32F, 0, 1, ksize=3)
    edges = (cv2.absdiff(gx, 0) + cv2.absdiff(gy, 0) > TEXTURE_EDGE_LEVEL).view(np.uint8)
    return cv2.integral(edges, sdepth=cv2.CV_32S)


def _tile_density(sums: np.ndarray, y: np.ndarray, x: np.ndarray, tile: int) -> np.ndarray:
    """Share of edge pixels in the tile x tile windows centred on the grid y x x.

    Parameters
    ----------
    sums : (h + 1, w + 1) int
        :func:`_edge_sums` of the binned image.
    y, x : (m,) and (n,) int
        Window centres, binned pixels.
    tile : int
        Window side, binned pixels.

    Returns
    -------
    (m, n) float32
        Outside the image counts as flat: a tile cut by the border is never
        the textured partner (no false alarm from the edge of the view).
    """
    h, w = sums.shape[0] - 1, sums.shape[1] - 1
    y0, y1 = np.clip(y - tile // 2, 0, h), np.clip(y + tile - tile // 2, 0, h)
    x0, x1 = np.clip(x - tile // 2, 0, w), np.clip(x + tile - tile // 2, 0, w)
    band = sums[y1] - sums[y0]                     # (m, w + 1): the rows' column sums
    return (band[:, x1] - band[:, x0]).astype(np.float32) / np.float32(tile * tile)


def _least_along(density: np.ndarray, span: int, axis: int, sign: int) -> np.ndarray:
    """At every element p, the least density over p + sign·k along ``axis``, k = 0 .. span.

    Positions beyond the array count as 0 (flat): where the partner's match
    may lie outside its view, no tile is called covered.
    """
    kernel = np.ones((1, span + 1) if axis == 1 else (span + 1, 1), np.uint8)
    anchor = (span if sign < 0 else 0, 0) if axis == 1 else (0, span if sign < 0 else 0)
    return cv2.erode(density, kernel, anchor=anchor, borderType=cv2.BORDER_CONSTANT,
                     borderValue=0)


def texture_faults(capture) -> list[str]:
    """Faults where one camera of a rectified rig sees no texture that its partner sees.

    The cameras stand 0.2 m apart and see nearly the same scene: what is
    textured in one camera of a pair is textured in the other at the same
    row (Left–Right) or column (Up–Left), shifted by the pair's disparity.
    A tile that is flat in one camera while the partner is textured at
    *every* shift of the disparity range is a covered or smudged lens there
    (the least textured shift is compared, so a scene that is really flat
    there, seen flat by the partner at the true shift, is no fault). The
    whole-image checks (:func:`image_faults`) miss a partly covered lens,
    which leaves a plausible cloud with a hole in it.

    Parameters
    ----------
    capture : StereoCapture or other
        A :class:`~bumperlab.sensors.base.StereoCapture` of ``left``,
        ``right`` and optionally ``up``
        :class:`~bumperlab.sensors.base.CameraImage`; anything else (no
        known rig geometry) is not checked.

    Returns
    -------
    faults : list of str
        One ``implausible:`` line per camera that is flat where its partner
        is textured, naming the camera, its partner and the region (full
        resolution pixels).

    Notes
    -----
    Texture is the share of edge pixels (:data:`TEXTURE_EDGE_LEVEL`) in
    tiles of :data:`TEXTURE_TILE_PX` after 2 x 2 binning; a tile is flat below
    :data:`FLAT_EDGE_FRACTION` and the partner textured from
    :data:`TEXTURED_EDGE_FRACTION`; the disparity range reaches from infinity
    to :data:`TEXTURE_NEAR_M`. Tiles are judged every half tile. Bands of
    the disparity range's width at the image borders where the match may lie
    outside the partner's view are not judged by that pair (Left's left
    band is still judged against Up). Cost: about 1 ms for a 640 x 480
    trinocular frame (OpenCV filters on the binned images, integral images,
    erosions of the judged rows and columns only; no pixel loops).
    """
    cams = getattr(capture, "images", None)
    if not isinstance(cams, Mapping) or "left" not in cams or "right" not in cams:
        return []
    if not all(hasattr(c, "camera") and hasattr(c, "image") for c in cams.values()):
        return []
    shapes = {np.asarray(c.image).shape[:2] for c in cams.values()}
    if len(shapes) != 1:
        return [f"implausible: the cameras' images differ in size {sorted(shapes)}"]
    b = TEXTURE_BINNING
    h, w = next(iter(shapes))
    t = TEXTURE_TILE_PX // b
    if h // b < 2 * t or w // b < 2 * t:
        return []                      # fewer than two tiles a side: not judged
    sums = {name: _edge_sums(c.image) for name, c in cams.items()}
    # (camera, partner, axis of the epipolar line, sign of the partner's shift)
    # u_R = u_L − d (rows), v_U = v_L + d (columns); the sign turns for the other way
    pairs = [("left", "right", 1, -1), ("right", "left", 1, +1)]
    if "up" in cams and getattr(capture, "baseline_lu_m", None):
        pairs += [("left", "up", 0, +1), ("up", "left", 0, -1)]
    ys = np.arange(t // 2, h // b - t // 2 + 1, t // 2)
    xs = np.arange(t // 2, w // b - t // 2 + 1, t // 2)
    # the partner's tiles at every pixel of the judged rows (or columns) only
    along_rows = (ys, np.arange(w // b))
    along_cols = (np.arange(h // b), xs)
    flagged: dict = {}
    for cam, partner, axis, sign in pairs:
        f = cams["left"].camera.fx if axis == 1 else cams["left"].camera.fy
        baseline = capture.baseline_lr_m if axis == 1 else capture.baseline_lu_m
        span = int(math.ceil(float(f) * float(baseline) / TEXTURE_NEAR_M / b))
        line = _tile_density(sums[partner], *(along_rows if axis == 1 else along_cols), t)
        least = _least_along(line, span, axis, sign)
        least = least[:, xs] if axis == 1 else least[ys, :]
        flat = _tile_density(sums[cam], ys, xs, t) < FLAT_EDGE_FRACTION
        hit = flat & (least >= TEXTURED_EDGE_FRACTION)
        if hit.any():
            prev = flagged.get(cam)
            flagged[cam] = (partner if prev is None else f"{prev[0]}, {partner}",
                            hit if prev is None else prev[1] | hit)
    faults = []
    for cam, (partners, hit) in flagged.items():
        r, c = np.nonzero(hit)
        x0, x1 = b * (xs[c.min()] - t // 2), b * (xs[c.max()] + t // 2)
        y0, y1 = b * (ys[r.min()] - t // 2), b * (ys[r.max()] + t // 2)
        faults.append(f"implausible: camera {cam!r} sees no texture in {len(r)} tile(s) of "
                      f"{TEXTURE_TILE_PX} px (x {x0}–{x1}, y {y0}–{y1} px) where {partners} "
                      "sees texture: its lens is covered or smudged there")
    return faults


def frame_image_faults(images, **image_options) -> list[str]:
    """Faults of a frame's images: each judged camera image on its own, then
    the cameras of a rig against each other.

    Parameters
    ----------
    images
        As :func:`named_images` takes them.
    **image_options
        Keyword options for :func:`image_faults`.

    Returns
    -------
    faults : list of str
        :func:`image_faults` of every image of :func:`named_images`; when
        those find none, :func:`texture_faults` (a blind image already
        stops, and would be flat against every partner); when that finds
        none, :func:`~bumperlab.bumper.calibration.calibration_faults` (a
        camera turned away from its calibration).
    """
    faults = []
    for name, img in named_images(images):
        faults += image_faults(img, name=name, **image_options)
    return faults or texture_faults(images) or calibration_faults(images)


def _same(a: np.ndarray, b: np.ndarray | None) -> bool:
    """Byte-identical arrays (same shape, dtype and values)."""
    return b is not None and a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b)


class FaultMonitor:
    """Watches one sensor's inputs frame after frame.

    Parameters
    ----------
    frame_rate_hz : float
        The sensor's frame rate.
    latency_s : float
        Expected delay between exposure and the check (the detector's
        latency, when the check runs on its output), seconds.
    max_age_s : float, optional
        A frame older than this at ``now_s`` is stale; default
        ``latency_s + 2 / frame_rate_hz`` (two frame periods late).
    max_range_m, z_limits_m, min_points
        See :func:`point_faults`.
    image_options : dict, optional
        Keyword options for :func:`image_faults`.

    Notes
    -----
    Faults found:

    - missing: no timestamp, no images and no points, a None image or cloud,
      fewer than ``min_points`` points;
    - stale: ``now_s - frame_timestamp_s > max_age_s``;
    - frozen: the timestamp did not advance, or an image (or the point cloud)
      is byte-identical to one of its last :data:`FROZEN_HISTORY` copies (a
      real sensor's noise never repeats; the copies are kept while a frame
      lacks that input, so A, dropout, A is frozen, and A, B, A, B too);
    - implausible: timestamp not finite, going backwards or more than one
      frame period in the future; NaN/inf or impossible points; black,
      saturated or constant camera images, or a camera of a rig that sees no
      texture where its partner does (:func:`frame_image_faults`).

    The state (last timestamp, the last copies of each input) is updated on every call,
    faulty or not; :meth:`reset` forgets it (after a sensor restart).

    Examples
    --------
    >>> mon = FaultMonitor(frame_rate_hz=25.0)
    >>> pts = np.array([[2.0, 0.0, 0.0], [3.0, 0.1, 0.5]])
    >>> mon.check(0.00, 0.01, points=pts)
    []
    >>> mon.check(0.04, 0.05, points=pts + 0.001)
    []
    >>> mon.check(0.08, 0.40, points=pts + 0.002)[0][:6]
    'stale:'
    """

    def __init__(self, *, frame_rate_hz: float, latency_s: float = 0.0,
                 max_age_s: float | None = None, max_range_m: float = MAX_RANGE_M,
                 z_limits_m: tuple[float, float] = Z_LIMITS_M, min_points: int = 1,
                 image_options: dict | None = None):
        if not (math.isfinite(frame_rate_hz) and frame_rate_hz > 0):
            raise ValueError(f"frame_rate_hz must be > 0, got {frame_rate_hz!r}")
        if not (math.isfinite(latency_s) and latency_s >= 0):
            raise ValueError(f"latency_s must be a finite number >= 0, got {latency_s!r}")
        if max_age_s is not None and not (math.isfinite(max_age_s) and max_age_s > 0):
            # a NaN or infinite limit would never call a frame stale
            raise ValueError(f"max_age_s must be a finite number > 0, got {max_age_s!r}")
        self.frame_period_s = 1.0 / frame_rate_hz
        self.max_age_s = (latency_s + 2.0 * self.frame_period_s) if max_age_s is None \
            else float(max_age_s)
        self.point_options = {"max_range_m": max_range_m, "z_limits_m": z_limits_m,
                              "min_points": min_points}
        self.image_options = dict(image_options or {})
        self.reset()

    def reset(self) -> None:
        """Forget the previous frame."""
        self._last_timestamp_s: float | None = None
        self._history: dict = {}   # input name -> its last FROZEN_HISTORY copies

    def check(self, frame_timestamp_s: float | None, now_s: float, *, images=None,
              points=None, min_points: int | None = None) -> list[str]:
        """Faults of this frame; empty when the input can be trusted.

        Parameters
        ----------
        frame_timestamp_s, now_s : float
            As in :func:`age_faults` (the timestamp may be None: missing).
        images : mapping of name to (h, w) array, or a capture, an array, a sequence, optional
            See :func:`named_images` (a depth sensor's intensity image is
            not judged).
        points : PointCloud or (n, 3) float, optional
        min_points : int, optional
            Replaces the monitor's ``min_points`` for this frame (the
            bumper's one rule, :func:`bumperlab.bumper.frame.bumper_decision`).

        Returns
        -------
        faults : list of str
        """
        faults = []
        if images is None and points is None:
            faults.append("missing: no images and no points")
        faults += self._timestamp_faults(frame_timestamp_s, now_s)

        frames = {}
        if images is not None:
            faults += frame_image_faults(images, **self.image_options)
            for name, img in named_images(images):
                if img is not None:
                    frames["image " + name] = np.array(img, copy=True)
        if points is not None:
            options = dict(self.point_options)
            if min_points is not None:
                options["min_points"] = int(min_points)
            faults += point_faults(points, **options)
            p = points.points if isinstance(points, PointCloud) else np.asarray(points, float)
            if p.size:
                frames["point cloud"] = np.array(p, copy=True)
        for what, frame in frames.items():
            # each input against its own last copies, kept while a frame lacks
            # it (A, none, A is frozen too), several of them (A, B, A, B)
            kept = self._history.setdefault(what, [])
            back = next((k for k, old in enumerate(kept) if _same(frame, old)), None)
            if back is not None:   # counted in frames that held this input
                faults.append(f"frozen: {what} identical to its "
                              + ("previous copy" if back == 0 else f"copy {back + 1} frames back"))
            kept.insert(0, frame)
            del kept[FROZEN_HISTORY:]
        return faults

    def _timestamp_faults(self, ts, now_s) -> list[str]:
        faults = age_faults(ts, now_s, max_age_s=self.max_age_s,
                            frame_period_s=self.frame_period_s)
        if ts is None or not math.isfinite(float(ts)):
            return faults
        ts = float(ts)
        last, self._last_timestamp_s = self._last_timestamp_s, ts
        if last is not None and ts < last:
            faults.insert(0, f"implausible: timestamp went backwards ({ts:.6f} s after "
                             f"{last:.6f} s)")
        elif last is not None and ts == last:
            faults.insert(0, f"frozen: timestamp not advancing ({ts:.6f} s)")
        return faults
