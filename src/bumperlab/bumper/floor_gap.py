"""Missing floor in the path: a drop-off (a loading-dock edge, a pit) ahead.

Where the floor has ended, a ray that should have met it passes through the
floor plane and meets something lower: its point lies *below* the fitted
floor. Such a ray crosses the floor plane where the floor is missing, so the
crossing ``c = o + t·(p − o)`` (``o`` the sensor's origin, ``t`` where the
ray's height above the plane is 0) is the evidence, not the point itself.

Two other things put points below a floor, and the rule keeps them apart:

- a glossy floor mirrors the scene: the reflection of a point at height h
  lies at −h below the same (x, y), and the floor is there, seen with its own
  texture at the crossings. A point below the floor whose mirror image above
  it is in the cloud is dropped (:data:`MIRROR_TOL_M`, :data:`MIRROR_TOL_REL`);
- stereo mismatches scatter a few points below the floor, at scattered
  depths, whereas beyond a missing floor the rays meet one lower surface (the
  ground below a dock, a pit's bottom): their points lie at one depth.

A gap is reported at the nearest ``x_e`` (steps of :data:`EDGE_STEP_M`)
beyond which, in the path's footprint, at least :data:`MIN_GAP_POINTS` rays
cross the floor plane and go on below it (:data:`GAP_DEPTH_M`) to points
within :data:`SURFACE_BAND_M` of one depth, and the rays through the floor
there are at least :data:`GAP_RATIO` times the floor points seen beyond
``x_e``. How far across the path they reach is no criterion: stereo sees the
lower ground only along a few of its edges (tile joints, a wall's foot), each
a narrow line of crossings, and a hole under one wheel is a hazard too.
No evidence (a plain floor that stereo does not see, a floor below the view)
is no gap: the coverage rules judge what a sensor does not see.

A depth camera (Kinect, TOF) measures along every ray of its image or
returns nothing there, so the floor cells it must see (in its view, within
:data:`RANGE_FRACTION` of its range) that no ray of it reaches are missing
returns (:func:`missing_returns`): every ray that goes down crosses the floor
plane (at its point on the floor, beyond an obstacle in the obstacle's
shadow, or through a hole), so a cell with no crossing had no return. A
window of :data:`WINDOW_M` along x with no return over at least
:data:`MIN_COLUMNS` strips, beyond floor that was seen, is a gap. A floor
that returns nothing at all (a black floor) is no evidence either way. The numbers
were chosen and checked on rendered scenes (docs/decisions/004-drop-offs.md).
"""

from __future__ import annotations

import math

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
#: Rays through the floor beyond the edge per floor point seen there.
GAP_RATIO = 3.0
#: Fewest rays through the floor beyond the edge, onto one surface, that make
#: a gap.
MIN_GAP_POINTS = 15
#: Depth band, metres, that holds the points of one lower surface (a level
#: ground 6-10 m from a stereo camera, with its depth noise).
SURFACE_BAND_M = 0.2
#: Strips across the path for a depth camera's missing returns, and how many
#: of them a window with no return must cover.
COLUMNS = 6
MIN_COLUMNS = 3
#: A depth camera's floor cells are judged up to this fraction of its range.
RANGE_FRACTION = 0.95
#: Length along x of a window with no return that makes a gap, metres
#: (longer than the spacing of a TOF's pixel rows on the floor at 7 m).
WINDOW_M = 0.4


def floor_crossings(points: np.ndarray, height: np.ndarray, origin: np.ndarray,
                    plane: np.ndarray, *, depth_m: float = GAP_DEPTH_M,
                    floor_margin_m: float = 0.05, with_height: bool = False):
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
    with_height : bool
        Also return the heights of those points above the plane.

    Returns
    -------
    (m, 3) float
        The crossings (on the plane) of the rays to points more than
        ``depth_m`` below it that are no mirror image of a point above it;
        empty when the origin is not above the plane.
    (m,) float
        With ``with_height`` only: those points' heights above the plane
        (negative), metres.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    h = np.asarray(height, dtype=float).reshape(-1)
    o = np.asarray(origin, dtype=float).reshape(3)
    h_o = float(height_above(o[None], plane)[0])
    below = h < -float(depth_m)
    if not (h_o > 0 and below.any()):
        return (np.zeros((0, 3)), np.zeros(0)) if with_height else np.zeros((0, 3))
    low, h_low = p[below], h[below]
    # the mirror position of a low point: reflected through the plane
    mirror = low - 2.0 * h_low[:, None] * np.asarray(plane[:3], dtype=float)
    tol = MIRROR_TOL_M + MIRROR_TOL_REL * np.linalg.norm(low - o, axis=1)
    reach = float(tol.max())
    # candidates: above the floor, near some mirror position
    above = ((h > max(floor_margin_m, float(depth_m) - reach))
             & np.all(p >= mirror.min(axis=0) - reach, axis=1)
             & np.all(p <= mirror.max(axis=0) + reach, axis=1))
    if above.any():
        dist, _ = cKDTree(p[above]).query(mirror, distance_upper_bound=reach)
        keep = ~(dist <= tol)
        low, h_low = low[keep], h_low[keep]
    t = h_o / (h_o - h_low)
    c = o + t[:, None] * (low - o)
    return (c, h_low) if with_height else c


def missing_returns(points: np.ndarray, height: np.ndarray, origin: np.ndarray,
                    plane: np.ndarray, volume: DetectionVolume, in_view, *,
                    range_m: float = math.inf) -> BumperDecision | None:
    """STOP or SLOW where a depth camera got no return from floor it must see.

    Parameters
    ----------
    points, height, origin, plane, volume
        As :func:`floor_gap`.
    in_view : callable
        ``in_view(points) -> (n,) bool``: the sensor's field of view
        (:meth:`bumperlab.sensors.base.Sensor.in_view`).
    range_m : float
        The sensor's range from ``origin``, metres.

    Returns
    -------
    BumperDecision or None
        See the module notes; None when every window of floor in view and
        range had a return, or when no floor was seen nearer than the gap.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    h = np.asarray(height, dtype=float).reshape(-1)
    o = np.asarray(origin, dtype=float).reshape(3)
    h_o = float(height_above(o[None], plane)[0])
    if not h_o > 0:
        return None
    down = h < h_o
    t = h_o / (h_o - h[down])
    c = o + t[:, None] * (p[down] - o)                 # every downward ray's floor crossing
    half = 0.5 * volume.path_width_m
    xs = np.arange(volume.front_x_m, volume.slow_end_x_m, EDGE_STEP_M)
    ys = volume.center_y_m - half + (np.arange(COLUMNS) + 0.5) * volume.path_width_m / COLUMNS
    gx, gy = np.meshgrid(xs + 0.5 * EDGE_STEP_M, ys, indexing="ij")
    cells = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
    cells[:, 2] = -(plane[0] * cells[:, 0] + plane[1] * cells[:, 1] + plane[3]) / plane[2]
    seen = in_view(cells)
    if seen is None or np.shape(seen) != (len(cells),):
        return None                    # no view to judge by (the coverage rules' matter)
    seen = np.asarray(seen, dtype=bool)
    reach = float(RANGE_FRACTION * range_m) if math.isfinite(range_m) else math.inf
    must = (seen & (np.linalg.norm(cells - o, axis=1) <= reach)).reshape(gx.shape)
    row = np.floor((c[:, 0] - volume.front_x_m) / EDGE_STEP_M).astype(int)
    col = np.floor((c[:, 1] - volume.center_y_m + half) / volume.path_width_m
                   * COLUMNS).astype(int)
    ok = (row >= 0) & (row < len(xs)) & (col >= 0) & (col < COLUMNS)
    hit = np.zeros(gx.shape, bool)
    hit[row[ok], col[ok]] = True
    n = max(1, int(round(WINDOW_M / EDGE_STEP_M)))
    if len(xs) < n:
        return None
    # a strip misses a window when none of its n cells, all of which it must
    # see, had a return
    miss = must & ~hit
    window = np.lib.stride_tricks.sliding_window_view(miss, n, axis=0).all(axis=-1)
    gap = window.sum(axis=1) >= MIN_COLUMNS
    # floor returned in some row before the window's first
    before = np.concatenate([[0], np.cumsum((must & hit).any(axis=1))[:-1]])
    gap &= before[: len(gap)] > 0
    if not gap.any():
        return None
    k = int(np.argmax(gap))
    edge_x = float(xs[k])
    return _gap_decision(volume, edge_x, f"no return from the floor over {WINDOW_M:.2f} m "
                         f"from x = {edge_x:.2f} m across {int(window[k].sum())} of {COLUMNS} "
                         "strips of the path, in view and range")


def _gap_decision(volume: DetectionVolume, edge_x: float, evidence: str) -> BumperDecision:
    """STOP for a gap in the stop zone, SLOW in the slow zone, with the reason."""
    stop = edge_x <= volume.stop_end_x_m
    zone = (f"stop zone (x {volume.front_x_m:.2f}..{volume.stop_end_x_m:.2f} m)" if stop
            else f"slow zone (x {volume.stop_end_x_m:.2f}..{volume.slow_end_x_m:.2f} m)")
    return BumperDecision(Decision.STOP if stop else Decision.SLOW,
                          max(edge_x - volume.front_x_m, 0.0), 0,
                          f"floor missing/drop-off at x ≈ {edge_x:.2f} m in the {zone}: "
                          + evidence)


def floor_gap(points: np.ndarray, height: np.ndarray, origin: np.ndarray, plane: np.ndarray,
              volume: DetectionVolume, *, in_view=None,
              range_m: float | None = None) -> BumperDecision | None:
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
    in_view : callable, optional
        For a depth camera only: its field of view; the floor it must see is
        then also judged for missing returns (:func:`missing_returns`).
    range_m : float, optional
        The depth camera's range, metres (None: unlimited).

    Returns
    -------
    BumperDecision or None
        STOP when the edge (the nearest crossing beyond the gap's start, or
        the start of the window with no return) lies in the stop zone, SLOW
        when in the slow zone, with a reason naming it; None when the rules
        (module notes) find no gap. Of two findings, the nearer.
    """
    found = [d for d in (_rays_through(points, height, origin, plane, volume),
                         None if in_view is None else missing_returns(
                             points, height, origin, plane, volume, in_view,
                             range_m=math.inf if range_m is None else float(range_m)))
             if d is not None]
    return min(found, key=lambda d: d.nearest_obstacle_m) if found else None


def _rays_through(points, height, origin, plane, volume) -> BumperDecision | None:
    """The rays-through-the-floor rule of the module notes."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    c, h_low = floor_crossings(p, height, origin, plane, floor_margin_m=volume.floor_margin_m,
                               with_height=True)
    half = 0.5 * volume.path_width_m
    x0, x1 = volume.front_x_m, volume.slow_end_x_m

    def in_path(q):
        return (np.abs(q[:, 1] - volume.center_y_m) <= half) & (q[:, 0] >= x0) & (q[:, 0] <= x1)

    keep = in_path(c)
    c, h_low = c[keep], h_low[keep]
    if len(c) < MIN_GAP_POINTS:
        return None
    on_floor = np.abs(np.asarray(height, dtype=float)) <= volume.floor_margin_m
    floor_x = np.sort(p[on_floor & in_path(p), 0])
    order = np.argsort(c[:, 0], kind="stable")
    gap_x, gap_h = c[order, 0], h_low[order]
    edges = np.arange(x0, x1, EDGE_STEP_M)
    first = np.searchsorted(gap_x, edges)
    n_gap = len(gap_x) - first
    n_floor = len(floor_x) - np.searchsorted(floor_x, edges)
    surface = np.zeros(len(edges), int)
    depth = np.zeros(len(edges))
    for k in np.flatnonzero((n_gap >= MIN_GAP_POINTS) & (n_gap >= GAP_RATIO * n_floor)):
        # the most points beyond edges[k] within one depth band: one lower surface
        hs = np.sort(gap_h[first[k]:])
        inside = np.searchsorted(hs, hs + SURFACE_BAND_M, side="right") - np.arange(len(hs))
        j = int(np.argmax(inside))
        surface[k], depth[k] = inside[j], -float(np.median(hs[j:j + inside[j]]))
    found = surface >= MIN_GAP_POINTS
    if not found.any():
        return None
    k = int(np.argmax(found))
    edge_x = float(np.percentile(gap_x[first[k]:], 5.0))
    return _gap_decision(volume, edge_x, f"{int(surface[k])} of {int(n_gap[k])} ray(s) through "
                         f"the floor beyond x = {edges[k]:.2f} m meet one surface "
                         f"{depth[k]:.2f} m below it, {int(n_floor[k])} floor point(s) there")
