"""The virtual bumper: floor removal, detection volume, stopping distance, decision, fault monitor.

Per sensor and frame, :func:`bumper_decision` runs the whole chain; the
fused result of several sensors is :func:`fuse_decisions` (STOP > SLOW >
CLEAR, no sensor = STOP). Over frames of a moving truck,
:func:`temporal_decision` confirms the obstacle points in the world
(:mod:`bumperlab.bumper.temporal`) before they count.
"""

from bumperlab.bumper.cluster import MIN_CLUSTER_POINTS, VOXEL_M, label_clusters
from bumperlab.bumper.decision import (BumperDecision, Decision, ObstacleRule, decide,
                                       fuse_decisions, stop_for_faults)
from bumperlab.bumper.floor import fit_floor, height_above, level_points, remove_floor
from bumperlab.bumper.frame import bumper_decision
from bumperlab.bumper.image_checks import image_faults
from bumperlab.bumper.monitor import FaultMonitor, point_faults
from bumperlab.bumper.settings import BumperSettings, SensorView
from bumperlab.bumper.stopping import sensor_reaction_time, stopping_distance
from bumperlab.bumper.temporal import (TemporalFilter, TemporalSettings, temporal_decision,
                                       temporal_stopping_distance)
from bumperlab.bumper.volume import PATH_MARGIN_M, DetectionVolume, Zone

__all__ = [
    "BumperDecision", "BumperSettings", "Decision", "DetectionVolume", "FaultMonitor", "MIN_CLUSTER_POINTS",
    "ObstacleRule", "PATH_MARGIN_M", "SensorView", "TemporalFilter", "TemporalSettings", "VOXEL_M", "Zone",
    "bumper_decision", "decide", "fit_floor", "fuse_decisions", "height_above",
    "image_faults", "label_clusters", "level_points", "point_faults", "remove_floor",
    "sensor_reaction_time", "stop_for_faults", "stopping_distance", "temporal_decision",
    "temporal_stopping_distance",
]
