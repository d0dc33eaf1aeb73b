"""One sensor, one frame: checks → floor removal → detection volume → clusters → decision."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from bumperlab.bumper.cluster import MIN_CLUSTER_EXTENT_M, MIN_CLUSTER_POINTS, VOXEL_M
from bumperlab.bumper.coverage import measured_end_faults, reach_x_m
from bumperlab.bumper.decision import (BumperDecision, Decision, ObstacleRule, decide,
                                       stop_for_faults)
from bumperlab.bumper.floor import FLOOR_MARGIN_M, fit_floor, height_above, prior_plane
from bumperlab.bumper.floor_disparity import (floor_disparities, floor_faults,
                                              floor_unvouched_reason)
from bumperlab.bumper.floor_gap import floor_gap
from bumperlab.bumper.floor_seen import floor_seen, floor_unseen_reason
from bumperlab.bumper.freshness import decision_age_faults
from bumperlab.bumper.image_checks import frame_image_faults
from bumperlab.bumper.monitor import MIN_3D_POINTS, FaultMonitor, age_faults, point_faults
from bumperlab.bumper.stopping import from_vehicle
from bumperlab.bumper.volume import DetectionVolume
from bumperlab.geometry import PointCloud
from bumperlab.rig.standards import LYING_HUMAN


#: This many points (and more than the floor's own, and half the cloud) ...
BELOW_FLOOR_POINTS = 50
#: ... lying more than this below the floor (metres; three times the floor
#: removal's margin) mean the mount calibration is off.
BELOW_FLOOR_M = 0.15
#: A planar scanner's CLEAR vouches for the path only if its scan plane cuts
#: the lowest test piece the standards ask a truck's bumper to detect: the
#: lying human of EN 1525 / ISO 3691-4 / B56.5 (a Ø200 mm cylinder lying on
#: the floor, :data:`bumperlab.rig.standards.LYING_HUMAN`), whose top is this
#: high above the floor, metres.
LYING_PIECE_TOP_M = LYING_HUMAN.height_m


def bumper_decision(cloud: PointCloud | None, vehicle_cfg, *, detector_latency_s: float,
                    frame_rate_hz: float, rng: np.random.Generator,
                    timestamp_s: float | None = None, now_s: float | None = None,
                    monitor: FaultMonitor | None = None, images=None,
                    min_cluster_points: int = MIN_CLUSTER_POINTS,
                    min_cluster_extent_m: float = MIN_CLUSTER_EXTENT_M, voxel_m: float = VOXEL_M,
                    floor_margin_m: float = FLOOR_MARGIN_M, prior_height_m: float = 0.0,
                    front_x_m: float = 0.0, slow_length_m: float | None = None,
                    min_points: int = MIN_3D_POINTS, sensor_range_m: float | None = None,
                    in_view=None, scan_plane=None, distance=None, min_range_m: float = 0.0,
                    clock=None, dense: bool = False,
                    detection_frames: int = 1) -> tuple[BumperDecision, PointCloud]:
    """The virtual bumper's decision for one sensor's frame.

    1. Input checks: with a ``monitor``, :meth:`FaultMonitor.check` (missing,
       stale, frozen, implausible, images too); without one, the stateless
       :func:`~bumperlab.bumper.monitor.point_faults`; ``min_points`` both
       ways. Any fault: STOP.
    2. Floor removal (:func:`~bumperlab.bumper.floor.remove_floor`).
    3. Stopping distance S (:func:`~bumperlab.bumper.stopping.from_vehicle`)
       and the detection volume (:class:`DetectionVolume`), tested on the
       obstacle points' heights above the fitted floor.
    4. Clusters and the decision (:func:`~bumperlab.bumper.decision.decide`).
    5. Missing floor in the path (a drop-off, :func:`~bumperlab.bumper.floor_gap.floor_gap`):
       STOP in the stop zone, else at least SLOW.
    6. A camera rig's depth scale against the floor the mount expects
       (:mod:`~bumperlab.bumper.floor_disparity`): off, STOP; the floor in
       view but not confirming it, at least SLOW. A rig's CLEAR vouches for
       the path's floor only as far as the rig sees it: not seen from the
       view's near edge to the stop zone's end, SLOW
       (:mod:`~bumperlab.bumper.floor_seen`).
    7. With a ``clock``: the frame's age when the decision is made
       (:func:`~bumperlab.bumper.freshness.decision_age_faults`).

    Parameters
    ----------
    cloud : PointCloud or None
        The sensor's points, vehicle frame, metres; None = no input (STOP).
    vehicle_cfg : bumperlab.scenario.Vehicle
    detector_latency_s : float
        Exposure-to-decision latency of this sensor and its detector, s.
    frame_rate_hz : float
        The sensor's frame rate, Hz.
    rng : numpy.random.Generator
        For the floor RANSAC.
    timestamp_s : float, optional
        Capture time of the frame (required with a ``monitor``).
    now_s : float, optional
        Time the frame arrives for the input checks (default: ``clock()``
        when given).
    monitor : FaultMonitor, optional
        This sensor's monitor (keep one per sensor across frames).
    images : optional
        The images the cloud came from, for the image checks (with or
        without a monitor) and, for a camera rig's capture, the floor check.
    min_cluster_points, min_cluster_extent_m, voxel_m
        See :mod:`bumperlab.bumper.cluster`.
    floor_margin_m : float
        Floor removal margin and bottom of the volume, metres.
    prior_height_m : float
        Expected floor height in the vehicle frame, metres.
    front_x_m, slow_length_m
        See :class:`DetectionVolume`.
    min_points : int
        Fewer points is a fault, with or without a monitor (it replaces the
        monitor's own): a 3D sensor sees at least the floor; default
        :data:`~bumperlab.bumper.monitor.MIN_3D_POINTS`, 0 for a planar lidar.
    sensor_range_m : float, optional
        The farthest the sensor measures from its origin, metres. A sensor
        that cannot see to the end of the stop zone (``front_x_m + S``)
        cannot vouch for a clear path: its CLEAR becomes SLOW (the truck must
        slow to a speed whose stopping distance fits the sensor's range); so
        does an unknown (NaN) range.
    in_view : callable, optional
        ``in_view(points) -> (n,) bool``: which vehicle-frame points the
        sensor's field of view holds
        (:meth:`bumperlab.sensors.base.Sensor.in_view`). Unless the sensor
        measures (in view, at least ``min_range_m`` away) the path's
        cross-section at the end of its stop zone
        (:func:`~bumperlab.bumper.coverage.measured_end_faults`), or if the
        callback returns anything but such an array, the decision is STOP.
    distance : callable, optional
        ``distance(points) -> (n,) float``, metres, in the metric of the
        sensor's range (:meth:`bumperlab.sensors.base.Sensor.distance_m`).
    min_range_m : float
        The sensor's minimum range in that metric, metres
        (:attr:`bumperlab.sensors.base.Sensor.min_range_m`).
    scan_plane : callable, optional
        ``scan_plane(xy) -> (height_m, half_spot_m) or None``: for a planar
        scanner, the height of its scan plane over vehicle-frame (x, y) and
        half its beam spot there (:meth:`bumperlab.sensors.base.Sensor.scan_plane`);
        None (or a callable returning None): the sensor measures a volume.
        A planar scanner sees only what its plane cuts: its CLEAR becomes
        SLOW unless the plane, over the whole stop zone, stays above the
        floor margin and, with half its spot, below the top of the lying
        test piece (:data:`LYING_PIECE_TOP_M`) (:func:`_scan_plane_reason`).
        Its floor is the expected one (``prior_height_m``), never fitted.
    clock : callable, optional
        ``clock() -> float``, seconds, the clock of ``timestamp_s``: read
        when the decision is made; a frame older then than
        ``detector_latency_s`` (the latency S assumes) is stale: STOP.
    dense : bool
        The sensor measures along every ray of its image or returns nothing
        there (a depth camera): floor in view (``in_view``) and range with no
        return is then evidence of a drop-off (:func:`~bumperlab.bumper.floor_gap.floor_gap`).

    Notes
    -----
    Fail-safe rules besides the input checks: with a ``monitor`` the frame's
    age needs the clock (``now_s`` or ``clock``; without: STOP); without a monitor a
    given ``timestamp_s`` and ``now_s`` are still judged
    (:func:`~bumperlab.bumper.monitor.age_faults`, the monitor's default
    limit). The floor is the lowest surface in view: when at least
    :data:`BELOW_FLOOR_POINTS` points, more than half of the cloud and more
    than the floor's own points, lie more than :data:`BELOW_FLOOR_M` below the
    fitted floor (the expected one when none was found), the floor is not
    where the mount says (a calibration fault): STOP. Fewer points below a
    floor are dropped as its reflections (a glossy floor mirrors the scene)
    and mismatches (measured: 714 below and 634 on the floor of the rendered
    open hall at 5 m, out of ~10 000 trinocular points). A planar scanner's
    points all lie in its scan plane, which the floor fit would take for the
    floor when the plane is low (a lidar 0.1 m up said CLEAR with the lying
    test piece 3 m ahead): its floor is the expected one instead.

    Returns
    -------
    decision : BumperDecision
        Unless it is a fault's or a drop-off's STOP, with its
        ``obstacle_rule`` (:class:`~bumperlab.bumper.decision.ObstacleRule`):
        the verdict the frame's other rules give without obstacle points,
        and the obstacle points' heights above the fitted floor (for
        :func:`~bumperlab.bumper.temporal.temporal_decision`).
    obstacles : PointCloud
        The points above the floor, vehicle frame (empty on a fault).
    """
    origin = cloud.origin if isinstance(cloud, PointCloud) else np.zeros(3)
    if not np.isfinite(prior_height_m):
        raise ValueError(f"prior_height_m must be finite, got {prior_height_m!r}")
    if now_s is None and clock is not None:
        now_s = float(clock())
    if monitor is not None:
        faults = [] if now_s is not None else [
            "missing: no clock (now_s): the frame's age cannot be judged"]
        # without a clock the other checks still run (and update the monitor)
        faults += monitor.check(timestamp_s, timestamp_s if now_s is None else now_s,
                                images=images, points=cloud, min_points=min_points)
        if cloud is None:
            faults.append("missing: no point cloud")
    else:
        faults = point_faults(cloud, min_points=min_points)
        faults += frame_image_faults(images)
        if timestamp_s is not None and now_s is not None:
            period = 1.0 / float(frame_rate_hz)
            faults += age_faults(timestamp_s, now_s, frame_period_s=period,
                                 max_age_s=float(detector_latency_s) + 2.0 * period)
    if faults:
        return stop_for_faults(faults), PointCloud(np.zeros((0, 3)), origin)
    # a rig's depth scale against the floor the mount expects (a camera turned
    # about its pair's epipolar direction biases every depth)
    floors = floor_disparities(images, floor_height_m=prior_height_m)
    faults = floor_faults(floors)
    if faults:
        return stop_for_faults(faults), PointCloud(np.zeros((0, 3)), origin)

    stop_length = from_vehicle(vehicle_cfg, detector_latency_s=detector_latency_s,
                               frame_rate_hz=frame_rate_hz, detection_frames=detection_frames)
    volume = DetectionVolume.from_vehicle(vehicle_cfg, stop_length_m=stop_length,
                                          slow_length_m=slow_length_m, front_x_m=front_x_m,
                                          floor_margin_m=floor_margin_m)
    reach = reach_x_m(origin, sensor_range_m)
    if math.isnan(reach):
        reach = -math.inf        # an unknown (NaN) range vouches for nothing
    if in_view is not None:
        faults = measured_end_faults(volume, in_view=in_view, floor_height_m=prior_height_m,
                                     reach_x=reach, speed_mps=vehicle_cfg.speed_mps,
                                     frame_rate_hz=frame_rate_hz, distance=distance,
                                     min_range_m=min_range_m)
        if faults:
            return stop_for_faults(faults), PointCloud(np.zeros((0, 3)), origin)
    if floor_margin_m < 0:
        raise ValueError(f"floor_margin_m must be >= 0, got {floor_margin_m!r}")
    corners = _stop_zone_corners(volume)
    crossing = None if scan_plane is None else scan_plane(corners)
    planar = crossing is not None
    if planar:
        # a scan's points all lie in one plane: a low one is no floor
        plane, n_floor = prior_plane(prior_height_m), 0
    else:
        plane, n_floor = fit_floor(cloud.points, rng=rng, prior_height_m=prior_height_m,
                                   pivot_xy=origin[:2])   # the offset is judged at its foot
    # one pass of heights above the floor for the removal, the below-floor
    # test and the levelled cloud (as remove_floor and level_points give them)
    height = height_above(cloud.points, plane)
    above = height > floor_margin_m
    obstacles = PointCloud(np.compress(above, cloud.points, axis=0), origin)
    # the floor is the lowest surface in view: most of the points well below
    # the fitted plane (or, with no floor found, below the expected one), and
    # more than on it, is a floor that is not where the mount says
    below = int(np.count_nonzero(height < -BELOW_FLOOR_M))
    if below >= BELOW_FLOOR_POINTS and below > n_floor and below > 0.5 * len(cloud):
        return stop_for_faults([
            f"implausible: {below} point(s) more than {BELOW_FLOOR_M:.2f} m below the floor "
            f"{'fitted' if n_floor else 'expected'} near {prior_height_m:.2f} m, "
            f"{n_floor} on it: is the mount calibrated?"]), PointCloud(np.zeros((0, 3)), origin)
    # missing floor in the path (a drop-off): rays through the floor plane, or
    # none back from floor a depth camera must see (a floor all below the
    # expected one is the mount's fault, above)
    gap = None if planar else floor_gap(cloud.points, height, origin, plane, volume,
                                        in_view=in_view if dense else None,
                                        range_m=sensor_range_m)
    if gap is not None and gap.decision is Decision.STOP:
        return gap, obstacles
    levelled_points = obstacles.points.copy()
    levelled_points[:, 2] = np.compress(above, height)
    levelled = PointCloud(levelled_points, origin)
    decide_options = dict(min_cluster_points=min_cluster_points,
                          min_cluster_extent_m=min_cluster_extent_m, voxel_m=voxel_m)
    obstacle_decision = decide(levelled, volume, **decide_options)
    # the rules below judge a path with no obstacle point counted; they run
    # either way, so that a later stage that redoes the obstacle verdict
    # (the temporal filter) keeps them (ObstacleRule.otherwise)
    decision = (obstacle_decision if obstacle_decision.decision is Decision.CLEAR else
                BumperDecision(Decision.CLEAR, None, 0, "no obstacle point counted"))
    # the stop zone ends at front_x_m + S, measured from the sensor's origin
    if decision.decision is Decision.CLEAR and reach < volume.stop_end_x_m:
        decision = BumperDecision(Decision.SLOW, None, 0,
                                  f"sensor range {sensor_range_m:.2f} m does not reach the end "
                                  f"of the stop zone (x = {volume.stop_end_x_m:.2f} m, "
                                  f"S = {volume.stop_length_m:.2f} m): it cannot vouch for a "
                                  "clear path")
    if decision.decision is Decision.CLEAR and gap is not None:
        decision = gap                 # a drop-off in the slow zone
    unvouched = floor_unvouched_reason(floors)
    if decision.decision is Decision.CLEAR and unvouched:
        # SLOW, not STOP: a floor too plain or too glossy to judge is no fault
        # of the sensor; its depths are unverified, not known to be wrong
        decision = BumperDecision(Decision.SLOW, None, 0, unvouched)
    if decision.decision is Decision.CLEAR:
        # SLOW, not STOP: floor the rig does not see may be a drop-off, or a
        # floor too plain or dim to match; obstacle points that hide it are
        # already a STOP or SLOW, and positive evidence of a gap is floor_gap's
        unseen = floor_unseen_reason(floor_seen(images, volume, floor_height_m=prior_height_m),
                                     volume)
        if unseen:
            decision = BumperDecision(Decision.SLOW, None, 0, unseen)
    if decision.decision is Decision.CLEAR and planar:
        reason = _scan_plane_reason(volume, crossing, prior_height_m)
        if reason:
            # SLOW, not STOP: the fused decision is STOP if any sensor says
            # STOP, so a planar lidar beside a 3D sensor would otherwise stop
            # the truck on every clear path
            decision = BumperDecision(Decision.SLOW, None, 0, reason)
    rule = ObstacleRule(decision, levelled_points[:, 2], volume, decide_options)
    if obstacle_decision.decision is not Decision.CLEAR:
        decision = obstacle_decision
    decision = replace(decision, obstacle_rule=rule)
    if clock is not None:
        # judged when the decision is made, after the work (not before it)
        faults = decision_age_faults(timestamp_s, float(clock()), latency_s=detector_latency_s,
                                     frame_rate_hz=frame_rate_hz)
        if faults:
            return stop_for_faults(faults), PointCloud(np.zeros((0, 3)), origin)
    return decision, obstacles


def _stop_zone_corners(volume: DetectionVolume) -> np.ndarray:
    """(4, 2) vehicle-frame (x, y) of the stop zone's corners, metres."""
    half_w = 0.5 * volume.path_width_m
    return np.array([[x, y] for x in (volume.front_x_m, volume.stop_end_x_m)
                     for y in (volume.center_y_m - half_w, volume.center_y_m + half_w)])


def _scan_plane_reason(volume: DetectionVolume, crossing, floor_height_m: float) -> str | None:
    """Why a planar scanner's CLEAR cannot vouch for the stop zone; None if it can.

    The standards accept a planar scanner as a truck's bumper when its plane
    is low enough to detect the lying test piece (:data:`LYING_PIECE_TOP_M`):
    over the whole stop zone (``front_x_m`` to its end, across the path) the
    beam axis must stay above the floor margin (below it, what the beam hits
    is dropped as floor, and the floor it meets hides what lies beyond), and
    the spot's top edge (axis + half the spot) below the piece's top, so
    that the whole spot falls on the piece. The plane's height is affine in
    (x, y) and the spot grows linearly with the distance, a convex function
    of (x, y): both bounds are extreme at the zone's four corners, which are
    all that is judged.

    Parameters
    ----------
    volume : DetectionVolume
    crossing : ((4,) float, (4,) float)
        ``scan_plane`` (see :func:`bumper_decision`) at
        :func:`_stop_zone_corners`: the plane's height and half its spot
        there, metres.
    floor_height_m : float
        The floor's height in the vehicle frame, metres.

    Returns
    -------
    str or None
    """
    height, half_spot = (np.asarray(v, dtype=float) for v in crossing)
    height = height - floor_height_m
    zone = f"the stop zone (x {volume.front_x_m:.2f}..{volume.stop_end_x_m:.2f} m)"
    if not (np.isfinite(height).all() and np.isfinite(half_spot).all()):
        return f"its scan plane does not cross {zone} level enough to vouch for a clear path"
    lo, hi = float(height.min()), float(height.max())
    at = f"{lo:.2f} m" if hi - lo < 0.005 else f"{lo:.2f}–{hi:.2f} m"
    if float((height + half_spot).max()) > LYING_PIECE_TOP_M:
        return (f"its scan plane at {at} cannot see the lying test piece (top "
                f"{LYING_PIECE_TOP_M:.2f} m) everywhere in {zone}, beam spot up to "
                f"{2000.0 * float(half_spot.max()):.0f} mm: it cannot vouch for a clear path")
    if lo <= volume.floor_margin_m:
        return (f"its scan plane at {at} dips into the floor margin "
                f"({volume.floor_margin_m:.2f} m) in {zone}: what it meets there is dropped "
                "as floor, and the floor hides what lies beyond; it cannot vouch for a clear path")
    return None
