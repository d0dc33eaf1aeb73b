"""Where the temporal bumper slots into a drive (issue 15, item 3).

Each frame, per sensor, the drive hands :func:`temporal_stage` what a
filter over frames needs: the single frame's decision, its obstacle points
(vehicle frame, floor removed: what :func:`bumperlab.bumper.frame.bumper_decision`
returns) and the pose the odometry believes; the temporal bumper
(:mod:`bumperlab.bumper.temporal`, a world-frame evidence grid) confirms the
obstacle points over frames. Without it (``motion.temporal: false``) the
frame's decision passes through, and ``nearest_obstacle_m`` equals
``nearest_obstacle_raw_m``.
:func:`guard_faults` keeps the rule the filter may never break: a STOP
without obstacle evidence (a sensor fault, a drop-off, a path the sensor
cannot measure) is never delayed, nor any other decision made milder.
"""

from __future__ import annotations

from dataclasses import dataclass

from bumperlab.bumper.decision import BumperDecision
from bumperlab.drive.odometry import OdometryPose
from bumperlab.geometry import PointCloud


@dataclass(frozen=True)
class SensorFrame:
    """One sensor's frame as the temporal stage sees it.

    Attributes
    ----------
    t_s : float
        Capture time, seconds.
    decision : BumperDecision
        The single frame's decision.
    obstacles : PointCloud
        Its obstacle points, vehicle frame, metres (empty on a fault).
    pose : OdometryPose
        The pose the odometry believes at capture (never the true one).
    """

    t_s: float
    decision: BumperDecision
    obstacles: PointCloud
    pose: OdometryPose


def temporal_stage(frame: SensorFrame, memory, sensor=None):
    """The decision over frames: the temporal bumper's, or the frame's without one.

    Parameters
    ----------
    frame : SensorFrame
    memory : TemporalFilter or None
        This sensor's filter (kept across frames); None: no filter.
    sensor : bumperlab.sensors.base.Sensor, optional
        For the filter's free space (range and field of view).

    Returns
    -------
    (BumperDecision, object)
        The filtered decision (its ``nearest_obstacle_m`` is the drive's
        ``nearest_obstacle_m``) and the filter for the next frame.
    """
    if memory is None:
        return frame.decision, memory
    from bumperlab.bumper.temporal import temporal_decision

    pose = (frame.pose.x_m, frame.pose.y_m, frame.pose.yaw_rad)
    decision = temporal_decision(frame.decision, frame.obstacles, None, memory, pose, frame.t_s,
                                 range_m=None if sensor is None else sensor.max_range_m,
                                 in_view=None if sensor is None else sensor.in_view)
    return decision, memory


def guard_faults(raw: BumperDecision, filtered: BumperDecision) -> BumperDecision:
    """The filtered decision, but never milder than a single frame's verdict
    that rests on no obstacle points.

    Parameters
    ----------
    raw, filtered : BumperDecision
        The single frame's and the temporal stage's decision.

    Returns
    -------
    BumperDecision
        ``filtered`` when ``raw`` counted obstacle points (the filter may
        confirm or reject those); otherwise the more severe of the two, ``raw``
        on a tie: a fault's STOP passes in the same frame.
    """
    if raw.nearest_obstacle_m is not None and raw.n_obstacle_points > 0:
        return filtered
    return filtered if filtered.decision.severity > raw.decision.severity else raw
