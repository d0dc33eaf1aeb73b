"""One sensor, one frame: checks → floor removal → detection volume → clusters → decision."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from bumperlab.bumper.coverage import measured_end_faults, reach_x_m
from bumperlab.bumper.decision import (BumperDecision, Decision, ObstacleRule, decide,
                                       stop_for_faults)
from bumperlab.bumper.floor import fit_floor, height_above, prior_plane
from bumperlab.bumper.floor_disparity import (floor_disparities, floor_faults,
                                              floor_unvouched_reason)
from bumperlab.bumper.floor_gap import floor_gap
from bumperlab.bumper.floor_seen import floor_seen, floor_unseen_reason
from bumperlab.bumper.freshness import decision_age_faults
from bumperlab.bumper.image_checks import frame_image_faults
from bumperlab.bumper.monitor import FaultMonitor, age_faults, point_faults
from bumperlab.bumper.settings import BumperSettings, SensorView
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
                    clock=None, monitor: FaultMonitor | None = None, images=None,
                    settings: BumperSettings = BumperSettings(),
                    view: SensorView = SensorView()) -> tuple[BumperDecision, PointCloud]:
    """The virtual bumper's decision for one sensor's frame.

    In order, the first that fails decides: input checks (a ``monitor``'s, or
    the stateless ones; ``settings.min_points``): STOP. The rig's floor
    against the mount (:mod:`~bumperlab.bumper.floor_disparity`): STOP. The
    stop zone not measured at its end (``view``, :mod:`~bumperlab.bumper.coverage`):
    STOP. Floor fit, and most points below it (a mount off its
    calibration): STOP. A drop-off in the stop zone
    (:mod:`~bumperlab.bumper.floor_gap`): STOP. Then obstacle clusters in
    the detection volume (:func:`~bumperlab.bumper.decision.decide`), and a
    CLEAR only where the sensor vouches for the path: its range reaches the
    stop zone's end, its floor confirms the depth scale and is seen to
    there (:mod:`~bumperlab.bumper.floor_seen`), a planar scanner's plane
    cuts the lying test piece; else SLOW. With a ``clock``, the frame's age
    at the decision (:mod:`~bumperlab.bumper.freshness`). Why: decisions 001–004.

    Parameters
    ----------
    cloud : PointCloud or None
        The sensor's points, vehicle frame, metres; None = no input (STOP).
    vehicle_cfg : bumperlab.scenario.Vehicle
    detector_latency_s, frame_rate_hz, rng
        Exposure-to-decision latency (s) and frame rate (Hz), both in S; the
        floor RANSAC's numpy Generator.
    timestamp_s, now_s : float, optional
        Capture and arrival time, s (a ``monitor`` needs both; ``now_s``
        defaults to ``clock()``, read again at the decision).
    clock, monitor, images : optional
        The timestamps' clock; this sensor's monitor, kept across frames; the
        frame's images (image checks; a camera rig's floor checks).
    settings, view : BumperSettings, SensorView

    Returns
    -------
    decision : BumperDecision
        With its ``obstacle_rule`` (for :mod:`~bumperlab.bumper.temporal`)
        unless it is a fault's or a drop-off's STOP.
    obstacles : PointCloud
        The points above the floor, vehicle frame (empty on a fault).
    """
    origin = cloud.origin if isinstance(cloud, PointCloud) else np.zeros(3)
    if now_s is None and clock is not None:
        now_s = float(clock())
    if monitor is not None:
        faults = [] if now_s is not None else [
            "missing: no clock (now_s): the frame's age cannot be judged"]
        # without a clock the other checks still run (and update the monitor)
        faults += monitor.check(timestamp_s, timestamp_s if now_s is None else now_s,
                                images=images, points=cloud, min_points=settings.min_points)
        if cloud is None:
            faults.append("missing: no point cloud")
    else:
        faults = point_faults(cloud, min_points=settings.min_points)
        faults += frame_image_faults(images)
        if timestamp_s is not None and now_s is not None:
            period = 1.0 / float(frame_rate_hz)
            faults += age_faults(timestamp_s, now_s, frame_period_s=period,
                                 max_age_s=float(detector_latency_s) + 2.0 * period)
    if faults:
        return stop_for_faults(faults), PointCloud(np.zeros((0, 3)), origin)
    # a rig's depth scale against the floor the mount expects (a camera turned
    # about its pair's epipolar direction biases every depth)
    floors = floor_disparities(images, floor_height_m=settings.prior_height_m)
    faults = floor_faults(floors)
    if faults:
        return stop_for_faults(faults), PointCloud(np.zeros((0, 3)), origin)

    stop_length = from_vehicle(vehicle_cfg, detector_latency_s=detector_latency_s,
                               frame_rate_hz=frame_rate_hz,
                               detection_frames=settings.detection_frames)
    volume = DetectionVolume.from_vehicle(vehicle_cfg, stop_length_m=stop_length,
                                          slow_length_m=settings.slow_length_m,
                                          front_x_m=settings.front_x_m,
                                          floor_margin_m=settings.floor_margin_m)
    reach = reach_x_m(origin, view.range_m)
    if math.isnan(reach):
        reach = -math.inf        # an unknown (NaN) range vouches for nothing
    if view.in_view is not None:
        faults = measured_end_faults(volume, in_view=view.in_view,
                                     floor_height_m=settings.prior_height_m,
                                     reach_x=reach, speed_mps=vehicle_cfg.speed_mps,
                                     frame_rate_hz=frame_rate_hz, distance=view.distance,
                                     min_range_m=view.min_range_m)
        if faults:
            return stop_for_faults(faults), PointCloud(np.zeros((0, 3)), origin)
    corners = _stop_zone_corners(volume)
    crossing = None if view.scan_plane is None else view.scan_plane(corners)
    planar = crossing is not None
    if planar:
        # a scan's points all lie in one plane: a low one is no floor
        plane, n_floor = prior_plane(settings.prior_height_m), 0
    else:
        plane, n_floor = fit_floor(cloud.points, rng=rng, prior_height_m=settings.prior_height_m,
                                   pivot_xy=origin[:2])   # the offset is judged at its foot
    # one pass of heights above the floor for the removal, the below-floor
    # test and the levelled cloud (as remove_floor and level_points give them)
    height = height_above(cloud.points, plane)
    above = height > settings.floor_margin_m
    obstacles = PointCloud(np.compress(above, cloud.points, axis=0), origin)
    # the floor is the lowest surface in view: most of the points well below
    # the fitted plane (or, with no floor found, below the expected one), and
    # more than on it, is a floor that is not where the mount says
    below = int(np.count_nonzero(height < -BELOW_FLOOR_M))
    if below >= BELOW_FLOOR_POINTS and below > n_floor and below > 0.5 * len(cloud):
        return stop_for_faults([
            f"implausible: {below} point(s) more than {BELOW_FLOOR_M:.2f} m below the floor "
            f"{'fitted' if n_floor else 'expected'} near {settings.prior_height_m:.2f} m, "
            f"{n_floor} on it: is the mount calibrated?"]), PointCloud(np.zeros((0, 3)), origin)
    # missing floor in the path (a drop-off): rays through the floor plane, or
    # none back from floor a depth camera must see (a floor all below the
    # expected one is the mount's fault, above)
    gap = None if planar else floor_gap(cloud.points, height, origin, plane, volume,
                                        in_view=view.in_view if view.dense else None,
                                        range_m=view.range_m)
    if gap is not None and gap.decision is Decision.STOP:
        return gap, obstacles
    levelled_points = obstacles.points.copy()
    levelled_points[:, 2] = np.compress(above, height)
    levelled = PointCloud(levelled_points, origin)
    decide_options = dict(min_cluster_points=settings.min_cluster_points,
                          min_cluster_extent_m=settings.min_cluster_extent_m,
                          voxel_m=settings.voxel_m)
    obstacle_decision = decide(levelled, volume, **decide_options)
    # the rules below judge a path with no obstacle point counted; they run
    # either way, so that a later stage that redoes the obstacle verdict
    # (the temporal filter) keeps them (ObstacleRule.otherwise)
    decision = (obstacle_decision if obstacle_decision.decision is Decision.CLEAR else
                BumperDecision(Decision.CLEAR, None, 0, "no obstacle point counted"))
    # the stop zone ends at front_x_m + S, measured from the sensor's origin
    if decision.decision is Decision.CLEAR and reach < volume.stop_end_x_m:
        decision = BumperDecision(Decision.SLOW, None, 0,
                                  f"sensor range {view.range_m:.2f} m does not reach the end "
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
    # the floor-seen check (~50 ms a rig frame) matters when no obstacle
    # decides, or for a filter over frames that may reject the obstacle
    floor_needed = (obstacle_decision.decision is Decision.CLEAR
                    or settings.detection_frames > 1)
    if decision.decision is Decision.CLEAR and floor_needed:
        # SLOW, not STOP: floor the rig does not see may be a drop-off, or a
        # floor too plain or dim to match; obstacle points that hide it are
        # already a STOP or SLOW, and positive evidence of a gap is floor_gap's
        seen = floor_seen(images, volume, floor_height_m=settings.prior_height_m)
        unseen = floor_unseen_reason(seen,
                                     volume)
        if unseen:
            decision = BumperDecision(Decision.SLOW, None, 0, unseen)
    if decision.decision is Decision.CLEAR and planar:
        reason = _scan_plane_reason(volume, crossing, settings.prior_height_m)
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
