"""Ground-plane removal ("the final system needs ground plane removal", Paper III).

The floor is fitted by RANSAC held to the mount's prior: in the vehicle frame
the floor is expected at ``z = prior_height_m`` and horizontal, and the
calibration's tolerance bounds how far it may lie from there. A plane is
admissible only if its height at the sensor's foot (the vehicle-frame x, y
of the sensor's origin, ``pivot_xy``) is within :data:`MAX_OFFSET_M` of the
prior and its tilt within :data:`MAX_TILT_DEG`. The offset is judged at the
foot because a tilt of the sensor (its calibration drifting, the truck
pitching under load) turns the floor it sees about that point: there, only
the mount's height (tyres wearing and deflecting, the floor under the wheels)
moves it. The numbers come from that physics (decision 003): a wall, a box
top or a pallet's deck 6 cm up is never admissible as a level floor.

Within the tolerance a tilted plane could still pass through a low plate's
top; four rules keep it from being the floor (the lowest surface wins, a
surface under the chosen plane is fitted again, a plane rising above the
prior must meet the expected floor, a plane bent up near the sensor is not
the floor: ``docs/decisions/003-floor-held-to-the-mount.md``, "The four rules").

The best plane is refined by least squares (total least squares, SVD) on its
inliers, as long as the refined plane keeps to the same rules. With fewer than
``min_floor_points`` inliers the prior itself is the floor.

A plane is ``(a, b, c, d)`` with a unit normal ``(a, b, c)``, ``c > 0`` (up),
so ``a·x + b·y + c·z + d`` is the signed height of a point above it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from bumperlab.geometry import PointCloud
# Points up to this height above the fitted floor are removed, metres; defined
# with the scenario, whose vehicle height it bounds.
from bumperlab.scenario import FLOOR_MARGIN_M  # noqa: F401  (re-exported)


#: Largest offset of the floor's height at the sensor's foot from the mount's
#: prior, metres (module notes, docs/decisions/003-floor-held-to-the-mount.md).
MAX_OFFSET_M = 0.03
#: Largest tilt of the floor from the mount's prior, degrees (same notes).
MAX_TILT_DEG = 1.0
#: A point more than this many inlier thresholds below a plane ...
BELOW_FACTOR = 1.5
#: ... costs that plane this many inliers (the floor is the lowest surface).
BELOW_WEIGHT = 4
#: Times the fit looks for a surface under the plane it chose (module notes).
PEEL_DEPTH = 2


def prior_plane(height_m: float = 0.0) -> np.ndarray:
    """The horizontal plane ``z = height_m``, as (4,) ``(0, 0, 1, -height_m)``."""
    return np.array([0.0, 0.0, 1.0, -float(height_m)])


def height_above(points: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """Signed height of (n, 3) points above a plane, (n,) metres."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    plane = np.asarray(plane, dtype=float)
    return p @ plane[:3] + plane[3]


def level_points(points: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """Points with z replaced by their height above the floor plane.

    x and y are kept; for a floor within a few degrees of the vehicle's x–y
    plane the error of that is below ``1 - cos(tilt)`` (0.4 % at 5°).

    Parameters
    ----------
    points : (n, 3) float
        Vehicle frame, metres.
    plane : (4,) float
        Floor plane, see the module notes.

    Returns
    -------
    levelled : (n, 3) float
    """
    p = np.array(points, dtype=float).reshape(-1, 3)
    p[:, 2] = height_above(p, plane)
    return p


def _admissible(normals: np.ndarray, d: np.ndarray, *, prior_height_m: float,
                max_tilt_rad: float, max_offset_m: float) -> np.ndarray:
    """Which (k,) planes (unit normals with c > 0) satisfy the prior."""
    c = normals[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        h0 = -d / c
    return (c >= np.cos(max_tilt_rad)) & (np.abs(h0 - prior_height_m) <= max_offset_m)


#: Relative bound on |sqrt(x² + y²) − hypot(x, y)| that :func:`_band_mask` trusts
#: (both are within a few ulp of the true radius; this is ~45 ulp).
_RADIUS_SLACK = 1e-14


@njit(cache=True)
def _band_mask(p, prior_height, max_offset, tan_tilt, threshold, out):
    # |z − prior| <= max_offset + hypot(x, y)·tan_tilt + threshold, per point,
    # exactly as NumPy evaluates it; libm's hypot costs ~12 ns a point, so the
    # radius is taken as sqrt(x² + y²) and hypot is called only when the test
    # could come out differently within that value's error (the right-hand
    # side rises monotonically with the radius)
    for i in range(p.shape[0]):
        x = p[i, 0]
        y = p[i, 1]
        lhs = abs(p[i, 2] - prior_height)
        r = math.sqrt(x * x + y * y)
        if r > 1e-100 and r < 1e100:
            lo = r * (1.0 - _RADIUS_SLACK)
            hi = r * (1.0 + _RADIUS_SLACK)
            if lhs <= max_offset + lo * tan_tilt + threshold:
                out[i] = True
                continue
            if not lhs <= max_offset + hi * tan_tilt + threshold:
                out[i] = False
                continue
        out[i] = lhs <= max_offset + math.hypot(x, y) * tan_tilt + threshold
    return out


def band_mask(points: np.ndarray, *, prior_height_m: float, max_offset_m: float,
              tan_tilt: float, threshold_m: float) -> np.ndarray:
    """The RANSAC candidates: points in the band every admissible plane lies in.

    Parameters
    ----------
    points : (n, 3) float
        Vehicle frame, metres.
    prior_height_m, max_offset_m, threshold_m : float
        Metres (see :func:`fit_floor`).
    tan_tilt : float
        tan of the largest admissible tilt.

    Returns
    -------
    (n,) bool
        ``|z − prior_height_m| <= max_offset_m + hypot(x, y)·tan_tilt + threshold_m``,
        bit for bit as NumPy evaluates it.
    """
    p = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
    return _band_mask(p, float(prior_height_m), float(max_offset_m), float(tan_tilt),
                      float(threshold_m), np.empty(len(p), np.bool_))


@njit(cache=True)
def _scores(h, z_prior, threshold, below_m, below_weight, anchor_m, out, anchored, raised):
    # per hypothesis (column of h): inliers minus below_weight x the points more
    # than below_m below it; and its inliers where the plane (z − h) lies within
    # anchor_m of the prior (anchored) or more than anchor_m above it (raised).
    # A loop over the rows: NumPy's axis-0 counts of the temporaries cost 3x.
    for k in range(h.shape[1]):
        out[k] = 0
        anchored[k] = 0
        raised[k] = 0
    for i in range(h.shape[0]):
        zp = z_prior[i]
        for k in range(h.shape[1]):
            v = h[i, k]
            if abs(v) < threshold:
                out[k] += 1
                rise = zp - v
                anchored[k] += np.int64(abs(rise) <= anchor_m)
                raised[k] += np.int64(rise > anchor_m)
            elif v < -below_m:
                out[k] -= below_weight
    return out


def _refine(points: np.ndarray) -> np.ndarray:
    """Total-least-squares plane through (m, 3) points, normal up."""
    # moments by BLAS products: much faster than axis-0 reductions on (m, 3)
    centre = np.ones(len(points)) @ points / len(points)
    cov = points.T @ points / len(points) - np.outer(centre, centre)
    _, vecs = np.linalg.eigh(cov)
    n = vecs[:, 0]
    n = n if n[2] >= 0 else -n
    return np.append(n, -n @ centre)


def _anchor_ok(heights: np.ndarray, z_prior: np.ndarray, *, threshold_m: float,
               anchor_m: float, need: int) -> bool:
    """The anchor rule (module notes) for one plane: (n,) heights of points
    above it and above the prior, metres."""
    inl = np.abs(heights) < threshold_m
    rise = z_prior - heights                    # the plane's height above the prior
    if not np.any(inl & (rise > anchor_m)):
        return True
    return int(np.count_nonzero(inl & (np.abs(rise) <= anchor_m))) >= need


def _is_surface(heights: np.ndarray, threshold_m: float) -> bool:
    """Whether a plane is a surface of its own, not the lower tail of a noisy
    surface above it: more points lie within half a threshold of it than
    within half a threshold of the plane one threshold higher; (n,) heights
    above it, metres."""
    half = 0.5 * threshold_m
    on = np.count_nonzero(np.abs(heights) < half)
    return on > np.count_nonzero(np.abs(heights - threshold_m) < half)


#: Share of a plane's inliers, nearest the pivot first, that give the floor
#: near the sensor in :func:`_near_floor_if_bent`.
NEAR_SHARE = 0.2
#: Fewest near inliers fitted alone (fewer: the anchor rule judges the plane).
NEAR_MIN_POINTS = 10
#: Standard errors of the near floor's prediction a point must lie above it,
#: beyond the inlier threshold, to count as a raised surface there.
NEAR_SIGMAS = 3.0


def _near_floor_if_bent(cand: np.ndarray, plane: np.ndarray, *, threshold_m: float,
                        min_points: int, prior_height_m: float, max_tilt_rad: float,
                        max_offset_m: float) -> np.ndarray | None:
    """The floor nearest the sensor, when the chosen plane bends up onto a step.

    A plane tilted up within the tolerance can hold the floor near the sensor
    and, farther on, the top of a low plate or step that covers the rest of
    the view: nothing lies under it, so the lowest-surface rules do not
    apply, and the plate (6 cm over the whole view from 4 m on) is taken for
    floor. A real floor continues the plane of its nearest part; a step does
    not. So the nearest of the inliers where the plane keeps within
    ``max_offset_m`` of the prior (its anchor) are fitted alone: as many as
    :data:`NEAR_SHARE` of all inliers, or all the anchored ones if fewer, at
    least :data:`NEAR_MIN_POINTS`; and when at least ``min_points`` of the
    farther inliers lie above that near plane by more than ``threshold_m``
    plus :data:`NEAR_SIGMAS` standard errors of its prediction there (its
    residual spread, extrapolated as a least-squares plane's is), the
    near plane is the floor (the prior, when the near plane does not keep to it).

    Parameters
    ----------
    cand : (m, 3) float
        Candidate points about the pivot, metres.
    plane : (4,) float
        The chosen plane, same frame.
    threshold_m, min_points, prior_height_m, max_tilt_rad, max_offset_m
        As :func:`fit_floor`.

    Returns
    -------
    (4,) float or None
        The near plane (or the prior), or None when the chosen plane continues it.
    """
    inl = np.compress(np.abs(height_above(cand, plane)) < threshold_m, cand, axis=0)
    need = max(3, int(min_points))
    # the plane's own height above the prior at each inlier: where it is
    # within the offset tolerance, the floor the mount expects (the anchor)
    rise = (inl[:, 2] - prior_height_m) - height_above(inl, plane)
    anchored = np.flatnonzero(np.abs(rise) <= max_offset_m)
    n_near = min(math.ceil(NEAR_SHARE * len(inl)), len(anchored))
    if n_near < NEAR_MIN_POINTS or len(inl) - n_near < need:
        return None
    r2 = inl[anchored, 0] ** 2 + inl[anchored, 1] ** 2       # squared distance from the pivot
    near_idx = anchored[np.argpartition(r2, n_near - 1)[:n_near]]
    is_near = np.zeros(len(inl), bool)
    is_near[near_idx] = True
    near_pts, far_pts = inl[is_near], inl[~is_near]
    near = _refine(near_pts)
    # the standard error of the near plane's height at each far point (a
    # least-squares plane over (x, y): σ²·(1/n + qᵀ S⁻¹ q), q about the near centroid)
    sigma = float(np.std(height_above(near_pts, near)))
    centre = near_pts[:, :2].mean(axis=0)
    q_near = near_pts[:, :2] - centre
    try:
        s_inv = np.linalg.inv(q_near.T @ q_near)
    except np.linalg.LinAlgError:
        return None
    qx, qy = far_pts[:, 0] - centre[0], far_pts[:, 1] - centre[1]
    quad = s_inv[0, 0] * qx * qx + 2.0 * s_inv[0, 1] * qx * qy + s_inv[1, 1] * qy * qy
    se = sigma * np.sqrt(1.0 / n_near + quad)
    raised = height_above(far_pts, near) > threshold_m + NEAR_SIGMAS * se
    if int(np.count_nonzero(raised)) < need:
        return None
    if not _admissible(near[None, :3], near[3:], prior_height_m=prior_height_m,
                       max_tilt_rad=max_tilt_rad, max_offset_m=max_offset_m)[0]:
        return prior_plane(prior_height_m)     # bent, and its near part no floor either
    return near


def fit_floor(points: np.ndarray, *, rng: np.random.Generator, prior_height_m: float = 0.0,
              pivot_xy=(0.0, 0.0), iterations: int = 64, max_tilt_deg: float = MAX_TILT_DEG,
              max_offset_m: float = MAX_OFFSET_M, inlier_threshold_m: float = 0.02,
              min_floor_points: int = 50, score_points: int = 2048,
              _depth: int = 0) -> tuple[np.ndarray, int]:
    """Fit the floor plane, held to the mount's prior (module notes).

    Parameters
    ----------
    points : (n, 3) float
        Vehicle frame, metres, finite.
    rng : numpy.random.Generator
        Source of the RANSAC samples.
    prior_height_m : float
        Expected floor height in the vehicle frame (0 by REP 103), metres.
    pivot_xy : (2,) float
        Vehicle-frame (x, y) where the height offset is judged: the sensor's
        foot (its origin's x, y), metres (module notes).
    iterations : int
        RANSAC hypotheses (three points each) besides the prior plane; 64
        find the floor with p > 0.9998 when half the points are not floor.
    max_tilt_deg, max_offset_m : float
        Admissible tilt of the normal from z (degrees) and height offset at
        ``pivot_xy`` (metres; also the anchor band) from the prior.
    inlier_threshold_m : float
        Distance to the plane that counts a point as floor, metres.
    min_floor_points : int
        Fewer inliers: the prior plane is returned (the floor out of view;
        the mount is then the best knowledge). A plane above the prior needs
        this many anchored inliers too.
    score_points : int
        Hypotheses are scored on a random subset of this many candidate
        points (keeps scoring O(iterations · score_points)).

    Returns
    -------
    plane : (4,) float
        ``(a, b, c, d)``, unit normal, ``c > 0``, vehicle frame.
    n_inliers : int
        Points within ``inlier_threshold_m`` of the returned plane; 0 when the
        prior was used as the fallback.
    """
    if not math.isfinite(prior_height_m):
        raise ValueError(f"prior_height_m must be finite, got {prior_height_m!r}")
    pivot = np.asarray(pivot_xy, dtype=float).reshape(2)
    if not np.isfinite(pivot).all():
        raise ValueError(f"pivot_xy must be finite, got {pivot_xy!r}")
    # work about the pivot: there the plane's height is its offset
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    if pivot.any():
        p = p.copy()
        p[:, :2] -= pivot
    max_tilt = np.deg2rad(max_tilt_deg)
    prior = prior_plane(prior_height_m)
    thr = float(inlier_threshold_m)
    # Candidates: the band every admissible plane (plus threshold) lies in.
    band = band_mask(p, prior_height_m=prior_height_m, max_offset_m=max_offset_m,
                     tan_tilt=np.tan(max_tilt), threshold_m=thr)
    cand = np.compress(band, p, axis=0)  # rows: ~6x faster than p[band]
    m = len(cand)
    if m < max(3, min_floor_points):
        return prior, 0

    tri = cand[rng.integers(0, m, size=(iterations, 3))]            # (k, 3, 3)
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(normals, axis=1)
    ok = norm > 1e-9
    normals = np.where(ok[:, None], normals / np.where(ok, norm, 1.0)[:, None], prior[:3])
    normals *= np.where(normals[:, 2] < 0, -1.0, 1.0)[:, None]
    d = -np.einsum("ij,ij->i", normals, tri[:, 0])
    ok &= _admissible(normals, d, prior_height_m=prior_height_m, max_tilt_rad=max_tilt,
                      max_offset_m=max_offset_m)
    hyp = np.vstack([prior, np.column_stack([normals, d])[ok]])     # prior first

    sample = cand if m <= score_points else cand[rng.integers(0, m, size=score_points)]
    h = sample @ hyp[:, :3].T + hyp[:, 3]                            # (s, k) heights
    z_prior = sample[:, 2] - prior_height_m
    k = h.shape[1]
    scores, anchored, raised = (np.empty(k, np.int64) for _ in range(3))
    _scores(h, z_prior, thr, BELOW_FACTOR * thr, BELOW_WEIGHT, float(max_offset_m), scores,
            anchored, raised)
    need_sample = max(1, math.ceil(min_floor_points * len(sample) / m))
    scores[(raised > 0) & (anchored < need_sample)] = np.iinfo(np.int64).min  # never the prior
    plane = hyp[np.argmax(scores)]

    cand_prior = cand[:, 2] - prior_height_m
    for _ in range(2):  # least squares on the inliers, twice
        inl = np.compress(np.abs(height_above(cand, plane)) < thr, cand, axis=0)
        if len(inl) < max(3, min_floor_points):
            break
        refined = _refine(inl)
        if not (_admissible(refined[None, :3], refined[3:], prior_height_m=prior_height_m,
                            max_tilt_rad=max_tilt, max_offset_m=max_offset_m)[0]
                and _anchor_ok(height_above(cand, refined), cand_prior, threshold_m=thr,
                               anchor_m=max_offset_m, need=min_floor_points)):
            break
        plane = refined
    heights = height_above(cand, plane)
    n_inliers = int(np.count_nonzero(np.abs(heights) < thr))
    if n_inliers < min_floor_points:
        return prior, 0
    below = heights < -BELOW_FACTOR * thr
    if _depth < PEEL_DEPTH and np.count_nonzero(below) >= min_floor_points:
        # the floor is the lowest surface: a surface under the chosen plane wins
        lower, n_lower = fit_floor(
            np.compress(below, cand, axis=0), rng=rng, prior_height_m=prior_height_m,
            iterations=iterations, max_tilt_deg=max_tilt_deg, max_offset_m=max_offset_m,
            inlier_threshold_m=thr, min_floor_points=min_floor_points,
            score_points=score_points, _depth=_depth + 1)
        if n_lower and _is_surface(height_above(cand, lower), thr):
            plane = lower
            n_inliers = int(np.count_nonzero(np.abs(height_above(cand, plane)) < thr))
    if _depth == 0:
        # the anchor rule on the final plane, counted on every candidate (the
        # hypotheses were judged on a sample: 47 anchored inliers passed for 50)
        if not _anchor_ok(height_above(cand, plane), cand_prior, threshold_m=thr,
                          anchor_m=max_offset_m, need=min_floor_points):
            return prior, 0
        near = _near_floor_if_bent(cand, plane, threshold_m=thr, min_points=min_floor_points,
                                   prior_height_m=prior_height_m, max_tilt_rad=max_tilt,
                                   max_offset_m=max_offset_m)
        if near is not None:
            plane = near
            n_inliers = int(np.count_nonzero(np.abs(height_above(cand, plane)) < thr))
    plane = plane.copy()
    plane[3] -= plane[:2] @ pivot                                   # back to the vehicle frame
    return plane, n_inliers


def remove_floor(cloud: PointCloud, *, margin_m: float = FLOOR_MARGIN_M,
                 prior_height_m: float = 0.0, rng: np.random.Generator, iterations: int = 64,
                 max_tilt_deg: float = MAX_TILT_DEG, max_offset_m: float = MAX_OFFSET_M,
                 inlier_threshold_m: float = 0.02, min_floor_points: int = 50
                 ) -> tuple[PointCloud, np.ndarray]:
    """Remove the floor (and everything below it) from a point cloud.

    Parameters
    ----------
    cloud : PointCloud
        Vehicle frame, finite points.
    margin_m : float
        Points up to this height above the fitted floor are removed, metres.
    prior_height_m, rng, iterations, max_tilt_deg, max_offset_m, inlier_threshold_m, min_floor_points
        See :func:`fit_floor` (the offset is judged at the foot of
        ``cloud.origin``); with too few floor points the prior plane
        ``z = prior_height_m`` is used.

    Returns
    -------
    obstacles : PointCloud
        The points more than ``margin_m`` above the floor, vehicle frame
        (coordinates unchanged).
    plane : (4,) float
        The floor ``(a, b, c, d)``: ``a·x + b·y + c·z + d`` is the height
        above it.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> floor = np.column_stack([rng.uniform(1, 8, 500), rng.uniform(-2, 2, 500),
    ...                          rng.normal(0.0, 0.003, 500)])
    >>> box = np.array([[4.0, 0.0, 0.3], [4.0, 0.1, 0.4]])
    >>> obstacles, plane = remove_floor(PointCloud(np.vstack([floor, box]), np.zeros(3)),
    ...                                 rng=rng)
    >>> len(obstacles), bool(abs(plane[3]) < 0.01)
    (2, True)
    """
    if margin_m < 0:
        raise ValueError(f"margin_m must be >= 0, got {margin_m!r}")
    plane, _ = fit_floor(cloud.points, rng=rng, prior_height_m=prior_height_m,
                         pivot_xy=np.asarray(cloud.origin, float)[:2], iterations=iterations,
                         max_tilt_deg=max_tilt_deg,
                         max_offset_m=max_offset_m, inlier_threshold_m=inlier_threshold_m,
                         min_floor_points=min_floor_points)
    above = height_above(cloud.points, plane) > margin_m
    # np.compress: the same rows as cloud.select(above), ~6x faster
    return PointCloud(np.compress(above, cloud.points, axis=0), cloud.origin), plane
