"""What the bumper needs besides a frame: how to judge it, and what the sensor measures.

:class:`BumperSettings` holds the decision's own numbers (clusters, floor,
volume); :class:`SensorView` what a sensor vouches for (its range, field of
view, minimum range, a planar scanner's plane). Both are frozen and handed
to :func:`bumperlab.bumper.frame.bumper_decision` with every frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from bumperlab.bumper.cluster import MIN_CLUSTER_EXTENT_M, MIN_CLUSTER_POINTS, VOXEL_M
from bumperlab.bumper.floor import FLOOR_MARGIN_M
from bumperlab.bumper.monitor import MIN_3D_POINTS

#: A planar lidar sees a 70 mm leg at 4 m with 2–3 beams, 3.5 cm apart, and
#: may see nothing at all in an open hall: its clusters and its point minimum.
PLANAR_CLUSTER_POINTS = 2


@dataclass(frozen=True)
class BumperSettings:
    """How one sensor's frame is judged.

    Attributes
    ----------
    min_cluster_points, min_cluster_extent_m, voxel_m
        Clusters that count (:mod:`bumperlab.bumper.cluster`; points, metres).
    floor_margin_m : float
        Floor removal margin and bottom of the volume, metres (>= 0).
    prior_height_m : float
        Expected floor height in the vehicle frame, metres.
    front_x_m, slow_length_m
        See :class:`~bumperlab.bumper.volume.DetectionVolume`, metres.
    min_points : int
        Fewer points is a fault (a 3D sensor sees at least the floor).
    detection_frames : int
        Frames an obstacle takes to count (a temporal filter's N), >= 1; its
        latency enters the stopping distance.
    """

    min_cluster_points: int = MIN_CLUSTER_POINTS
    min_cluster_extent_m: float = MIN_CLUSTER_EXTENT_M
    voxel_m: float = VOXEL_M
    floor_margin_m: float = FLOOR_MARGIN_M
    prior_height_m: float = 0.0
    front_x_m: float = 0.0
    slow_length_m: float | None = None
    min_points: int = MIN_3D_POINTS
    detection_frames: int = 1

    def __post_init__(self):
        if not math.isfinite(self.prior_height_m):
            raise ValueError(f"prior_height_m must be finite, got {self.prior_height_m!r}")
        if not self.floor_margin_m >= 0:
            raise ValueError(f"floor_margin_m must be >= 0, got {self.floor_margin_m!r}")
        if self.detection_frames < 1:
            raise ValueError(f"detection_frames must be >= 1, got {self.detection_frames!r}")

    @classmethod
    def for_planar(cls, planar: bool, **values) -> "BumperSettings":
        """The settings for a planar scanner (2-point clusters, no extent or point minimum) or not.

        Examples
        --------
        >>> BumperSettings.for_planar(True).min_points, BumperSettings.for_planar(False).min_points
        (0, 100)
        """
        if planar:
            values = {"min_cluster_points": PLANAR_CLUSTER_POINTS, "min_cluster_extent_m": 0.0,
                      "min_points": 0, **values}
        return cls(**values)


@dataclass(frozen=True)
class SensorView:
    """What a sensor measures, so that its CLEAR vouches only for that.

    Attributes
    ----------
    range_m : float or None
        The farthest it measures from its origin, metres; short of the stop
        zone's end (or NaN): CLEAR becomes SLOW. None: not judged.
    in_view : callable or None
        ``in_view(points) -> (n,) bool`` (vehicle frame); the path's
        cross-section at the stop zone's end not measured: STOP.
    distance : callable or None
        ``distance(points) -> (n,) float``, metres, the metric of the range.
    min_range_m : float
        Nearest it measures in that metric, metres.
    scan_plane : callable or None
        A planar scanner's ``scan_plane(xy) -> (height_m, half_spot_m) or None``.
    dense : bool
        A depth camera: floor in view with no return is a drop-off's evidence.
    """

    range_m: float | None = None
    in_view: Callable | None = None
    distance: Callable | None = None
    min_range_m: float = 0.0
    scan_plane: Callable | None = None
    dense: bool = False

    @classmethod
    def of(cls, sensor, *, dense: bool = False) -> "SensorView":
        """The view of a :class:`bumperlab.sensors.base.Sensor` (or any object alike)."""
        return cls(range_m=sensor.max_range_m, in_view=sensor.in_view,
                   distance=sensor.distance_m, min_range_m=sensor.min_range_m,
                   scan_plane=sensor.scan_plane, dense=dense)
