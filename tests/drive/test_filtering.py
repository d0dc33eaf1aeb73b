"""The temporal stage in a drive: the filter's decision, a pass-through without one; faults never delayed."""

import numpy as np

from bumperlab.bumper.decision import BumperDecision, Decision, stop_for_faults
from bumperlab.drive.filtering import SensorFrame, guard_faults, temporal_stage
from bumperlab.drive.odometry import OdometryPose
from bumperlab.geometry import PointCloud

CLEAR = BumperDecision(Decision.CLEAR, None, 0, "clear")
PHANTOM = BumperDecision(Decision.STOP, 1.0, 40, "obstacle in the stop zone")


def test_without_a_filter_the_stage_passes_the_single_frame_through():
    frame = SensorFrame(0.2, PHANTOM, PointCloud(np.ones((40, 3)), np.zeros(3)),
                        OdometryPose(0.3, 0.0, 0.0))
    decision, memory = temporal_stage(frame, None)
    assert decision is PHANTOM and memory is None


def test_with_a_filter_a_fault_passes_at_once_and_the_filter_is_kept():
    from bumperlab.bumper.temporal import TemporalFilter, TemporalSettings

    filt = TemporalFilter(TemporalSettings())
    fault = stop_for_faults(["missing: no point cloud"])
    frame = SensorFrame(0.2, fault, PointCloud(np.zeros((0, 3)), np.zeros(3)),
                        OdometryPose(0.3, 0.0, 0.0))
    decision, memory = temporal_stage(frame, filt)
    assert decision is fault and memory is filt


def test_a_filter_may_reject_obstacle_points_but_never_a_fault():
    fault = stop_for_faults(["frozen: image left identical to its previous copy"])
    assert guard_faults(fault, CLEAR) is fault                    # same frame, still STOP
    assert guard_faults(PHANTOM, CLEAR) is CLEAR                  # a rejected phantom
    slow = BumperDecision(Decision.SLOW, None, 0, "sensor range does not reach")
    assert guard_faults(slow, CLEAR) is slow                      # nothing made milder
    assert guard_faults(CLEAR, PHANTOM) is PHANTOM                # confirmed from memory
