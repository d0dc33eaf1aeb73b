"""Camera image checks: each image on its own, and the cameras of a rig against each other.

:func:`image_faults` judges one image (black, saturated, constant,
salt-and-pepper: :func:`impulse_faults`); :func:`texture_faults` finds a
camera that sees no texture where its partner in the rig does (a covered or
smudged lens); :func:`frame_image_faults` runs both, then the calibration
check (:func:`bumperlab.bumper.calibration.calibration_faults`), on a frame's
images. A salt-and-pepper pixel is at an extreme (:data:`DARK_LEVEL` or
:data:`SATURATED_LEVEL`) and differs from the median of its 3 x 3
neighbourhood by at least :data:`IMPULSE_STEP`: real edges and highlights
are not isolated, so their median follows them. A failing sensor or link
(dead or hot pixels, bit errors) scatters such pixels over an image that is
otherwise plausible, and the matchers would take them for texture.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import cv2
import numpy as np

from bumperlab.bumper.calibration import calibration_faults

#: A pixel at or below this fraction of full scale is black (5 DN of 255).
DARK_LEVEL = 5.0 / 255.0
#: A pixel at or above this fraction of full scale is saturated (250 DN of 255).
SATURATED_LEVEL = 250.0 / 255.0
#: An image with at least this share of black (or of saturated) pixels is blind.
MAX_EXTREME_FRACTION = 0.98
#: An image whose standard deviation is below this fraction of full scale is
#: constant (0.5 DN of 255: below any real sensor's read noise).
MIN_STD = 0.5 / 255.0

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
#: disparity range is 0 .. f·B / this (200 px for f = 500 px, B = 0.2 m).
#: Nearer than the matchers' ``min_distance_m`` (1 m): a blank panel 0.7 m
#: beside the path (143 px) is seen flat in both cameras at its true shift,
#: which a 1 m search never reached (a false STOP in a narrow aisle). Not the
#: calibration check's 0.3 m (333 px): a search that wide reaches past the
#: image's border from most tiles, and those are not judged, so a covered
#: lens over the centre would go unseen (tests/bumper/test_monitor.py).
TEXTURE_NEAR_M = 0.5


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
        (:func:`impulse_faults`).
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
    full = _full_scale(img.dtype)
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
