"""Where the temporal bumper slots into a drive (issue 15, item 3).

Each frame, per sensor, the drive hands :func:`temporal_stage` what a
filter over frames needs: the single frame's decision, its obstacle points
(vehicle frame, floor removed: what :func:`bumperlab.bumper.frame.bumper_decision`
returns) and the pose the odometry believes. Until ``bumper/temporal.py``
(a world-frame evidence grid) lands, the stage passes the frame's decision
through, so ``nearest_obstacle_m`` equals ``nearest_obstacle_raw_m``.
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


def temporal_stage(frame: SensorFrame, memory):
    """The decision over frames; for now the single frame's (a pass-through).

    Parameters
    ----------
    frame : SensorFrame
    memory : object or None
        The stage's state from this sensor's previous frame (None at first).

    Returns
    -------
    (BumperDecision, object)
        The filtered decision (its ``nearest_obstacle_m`` is the drive's
        ``nearest_obstacle_m``) and the state for the next frame. The
        temporal filter replaces this function.
    """
    return frame.decision, memory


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
