"""The temporal stage's slot: a pass-through now; faults are never delayed."""

import numpy as np

from bumperlab.bumper.decision import BumperDecision, Decision, stop_for_faults
from bumperlab.drive.filtering import SensorFrame, guard_faults, temporal_stage
from bumperlab.drive.odometry import OdometryPose
from bumperlab.geometry import PointCloud

CLEAR = BumperDecision(Decision.CLEAR, None, 0, "clear")
PHANTOM = BumperDecision(Decision.STOP, 1.0, 40, "obstacle in the stop zone")


def test_the_stage_passes_the_single_frame_through_for_now():
    frame = SensorFrame(0.2, PHANTOM, PointCloud(np.ones((40, 3)), np.zeros(3)),
                        OdometryPose(0.3, 0.0, 0.0))
    decision, memory = temporal_stage(frame, "state")
    assert decision is PHANTOM and memory == "state"


def test_a_filter_may_reject_obstacle_points_but_never_a_fault():
    fault = stop_for_faults(["frozen: image left identical to its previous copy"])
    assert guard_faults(fault, CLEAR) is fault                    # same frame, still STOP
    assert guard_faults(PHANTOM, CLEAR) is CLEAR                  # a rejected phantom
    slow = BumperDecision(Decision.SLOW, None, 0, "sensor range does not reach")
    assert guard_faults(slow, CLEAR) is slow                      # nothing made milder
    assert guard_faults(CLEAR, PHANTOM) is PHANTOM                # confirmed from memory
