"""Missing floor in the path: a drop-off (a loading-dock edge, a pit) ahead.

Where the floor has ended, a ray that should have met it passes through the
floor plane and meets something lower: its point lies *below* the fitted
floor. Such a ray crosses the floor plane where the floor is missing, so the
crossing ``c = o + t·(p − o)`` (``o`` the sensor's origin, ``t`` where the
ray's height above the plane is 0) is the evidence, not the point itself.

Three other things put points below a floor, and the rule keeps them apart:

- a glossy floor mirrors the scene: the reflection of a point at height h
  lies at −h below the same (x, y), and the floor is there, seen with its own
  texture at the crossings. A point below the floor whose mirror image above
  it is in the cloud is dropped (:data:`MIRROR_TOL_M`, :data:`MIRROR_TOL_REL`);
- stereo mismatches scatter a few points below the floor;
- a floor is missing over a whole band across the path (the dock edge runs
  across the room), beyond which the sensor sees no floor of its own.

A gap is reported at the nearest ``x_e`` (steps of :data:`EDGE_STEP_M`)
beyond which, in the path's footprint, at least :data:`MIN_GAP_POINTS` rays
cross the floor plane and go on below it (:data:`GAP_DEPTH_M`), at least
:data:`GAP_RATIO` times the floor points seen beyond ``x_e``, spread over at
least :data:`MIN_COLUMNS` of the :data:`COLUMNS` strips across the path.
No evidence (a plain floor that stereo does not see, a floor below the view)
is no gap: the coverage rules judge what a sensor does not see. The numbers
were chosen and checked on rendered scenes (docs/decisions/004-drop-offs.md).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from bumperlab.bumper.decision import BumperDecision, Decision
from bumperlab.bumper.floor import height_above
from bumperlab.bumper.volume import DetectionVolume

#: A point this far below the floor plane, metres, is a ray that went through
#: it (deeper than a floor's unevenness and its stereo noise; a step of this
#: much is a fall hazard for a truck's wheel).
GAP_DEPTH_M = 0.3
#: A point below the floor is a mirror image when a point above the floor lies
#: within ``MIRROR_TOL_M + MIRROR_TOL_REL · range`` of its mirror position
#: (stereo depth errors grow with the range), metres.
MIRROR_TOL_M = 0.1
MIRROR_TOL_REL = 0.03
#: Candidate edge positions are this far apart along x, metres.
EDGE_STEP_M = 0.1
#: Fewest rays through the floor beyond the edge that make a gap.
MIN_GAP_POINTS = 30
#: Rays through the floor beyond the edge per floor point seen there.
GAP_RATIO = 3.0
#: Strips across the path, and how many of them the rays through the floor
#: must reach (each with at least :data:`MIN_COLUMN_POINTS`).
COLUMNS = 6
MIN_COLUMNS = 3
MIN_COLUMN_POINTS = 2


def floor_crossings(points: np.ndarray, height: np.ndarray, origin: np.ndarray,
                    plane: np.ndarray, *, depth_m: float = GAP_DEPTH_M,
                    floor_margin_m: float = 0.05) -> np.ndarray:
    """Where the rays to points below the floor cross the floor plane.

    Parameters
    ----------
    points : (n, 3) float
        Vehicle frame, metres.
    height : (n,) float
        Their heights above ``plane``, metres.
    origin : (3,) float
        The rays' origin (the sensor), vehicle frame, metres.
    plane : (4,) float
        The floor (:mod:`bumperlab.bumper.floor`).
    depth_m : float
        Only points more than this below the plane count, metres.
    floor_margin_m : float
        Points more than this above the plane are the candidates for mirror
        images, metres.

    Returns
    -------
    (m, 3) float
        The crossings (on the plane) of the rays to points more than
        ``depth_m`` below it that are no mirror image of a point above it;
        empty when the origin is not above the plane.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    h = np.asarray(height, dtype=float).reshape(-1)
    o = np.asarray(origin, dtype=float).reshape(3)
    h_o = float(height_above(o[None], plane)[0])
    below = h < -float(depth_m)
    if not (h_o > 0 and below.any()):
        return np.zeros((0, 3))
    low, h_low = p[below], h[below]
    above = h > floor_margin_m
    if above.any():
        n = np.asarray(plane[:3], dtype=float)
        # the mirror position of a low point: reflected through the plane
        mirror = low - 2.0 * h_low[:, None] * n
        tol = MIRROR_TOL_M + MIRROR_TOL_REL * np.linalg.norm(low - o, axis=1)
        dist, _ = cKDTree(p[above]).query(mirror, distance_upper_bound=float(tol.max()))
        keep = ~(dist <= tol)
        low, h_low = low[keep], h_low[keep]
    t = h_o / (h_o - h_low)
    return o + t[:, None] * (low - o)


def floor_gap(points: np.ndarray, height: np.ndarray, origin: np.ndarray, plane: np.ndarray,
              volume: DetectionVolume) -> BumperDecision | None:
    """STOP or SLOW when the floor is missing in the path ahead; None if not.

    Parameters
    ----------
    points : (n, 3) float
        The sensor's points, vehicle frame, metres.
    height : (n,) float
        Their heights above the fitted floor ``plane``, metres.
    origin : (3,) float
        The sensor's origin, vehicle frame, metres.
    plane : (4,) float
        The fitted (or expected) floor.
    volume : DetectionVolume
        The path: the gap must lie in its footprint (``front_x_m`` to the
        slow zone's end, across the path width).

    Returns
    -------
    BumperDecision or None
        STOP when the edge (the nearest crossing beyond the gap's start) lies
        in the stop zone, SLOW when in the slow zone, with a reason naming
        it; None when the rule (module notes) finds no gap.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    c = floor_crossings(p, height, origin, plane, floor_margin_m=volume.floor_margin_m)
    half = 0.5 * volume.path_width_m
    x0, x1 = volume.front_x_m, volume.slow_end_x_m

    def in_path(q):
        return (np.abs(q[:, 1] - volume.center_y_m) <= half) & (q[:, 0] >= x0) & (q[:, 0] <= x1)

    c = c[in_path(c)]
    if len(c) < MIN_GAP_POINTS:
        return None
    on_floor = np.abs(np.asarray(height, dtype=float)) <= volume.floor_margin_m
    floor_x = np.sort(p[on_floor & in_path(p), 0])
    gap_x = np.sort(c[:, 0])
    edges = np.arange(x0, x1, EDGE_STEP_M)
    n_gap = len(gap_x) - np.searchsorted(gap_x, edges)
    n_floor = len(floor_x) - np.searchsorted(floor_x, edges)
    column = np.clip(((c[:, 1] - volume.center_y_m + half) / volume.path_width_m
                      * COLUMNS).astype(int), 0, COLUMNS - 1)
    columns = np.zeros(len(edges), int)
    for k in range(COLUMNS):       # a strip reaches past x_e with its 2nd-farthest crossing
        xs = np.sort(c[column == k, 0])
        if len(xs) >= MIN_COLUMN_POINTS:
            columns += edges <= xs[-MIN_COLUMN_POINTS]
    found = (n_gap >= MIN_GAP_POINTS) & (n_gap >= GAP_RATIO * n_floor) & (columns >= MIN_COLUMNS)
    if not found.any():
        return None
    k = int(np.argmax(found))
    beyond = gap_x[gap_x >= edges[k]]
    edge_x = float(np.percentile(beyond, 5.0))
    stop = edge_x <= volume.stop_end_x_m
    zone = (f"stop zone (x {volume.front_x_m:.2f}..{volume.stop_end_x_m:.2f} m)" if stop
            else f"slow zone (x {volume.stop_end_x_m:.2f}..{volume.slow_end_x_m:.2f} m)")
    return BumperDecision(
        Decision.STOP if stop else Decision.SLOW, max(edge_x - volume.front_x_m, 0.0), 0,
        f"floor missing/drop-off at x ≈ {edge_x:.2f} m in the {zone}: {int(n_gap[k])} ray(s) "
        f"pass through the floor beyond x = {edges[k]:.2f} m across {int(columns[k])} of "
        f"{COLUMNS} strips of the path, {int(n_floor[k])} floor point(s) there")
