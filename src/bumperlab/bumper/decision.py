"""The bumper's decision (stop, slow, clear) for one sensor, and the safe fusion of several.

``nearest_obstacle_m`` is the longitudinal distance (along x, the direction of
travel) from the vehicle front to the nearest obstacle point that counted: the
quantity that is compared with the stopping distance S. It is None when no
obstacle counted (CLEAR) or when the decision comes from a fault.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from bumperlab.bumper.cluster import (MIN_CLUSTER_EXTENT_M, MIN_CLUSTER_POINTS, VOXEL_M,
                                      cluster_extents, label_clusters)
from bumperlab.bumper.volume import DetectionVolume, Zone
from bumperlab.geometry import PointCloud


class Decision(Enum):
    """What the truck must do. Ordered by severity: STOP > SLOW > CLEAR."""

    STOP = "stop"
    SLOW = "slow"
    CLEAR = "clear"

    @property
    def severity(self) -> int:
        """2 for STOP, 1 for SLOW, 0 for CLEAR."""
        return _SEVERITY[self]


_SEVERITY = {Decision.CLEAR: 0, Decision.SLOW: 1, Decision.STOP: 2}


@dataclass(frozen=True)
class BumperDecision:
    """One decision with the evidence behind it.

    Attributes
    ----------
    decision : Decision
    nearest_obstacle_m : float or None
        Distance along x from the vehicle front to the nearest counted
        obstacle point, metres; None when there is none.
    n_obstacle_points : int
        Obstacle points that counted (in the volume, in large clusters).
    reason : str
        One line a safety engineer can read.
    obstacle_rule : ObstacleRule or None
        What the obstacle-point part of a frame's decision rests on, for a
        later stage to redo it (:mod:`bumperlab.bumper.temporal`); None when
        the decision does not rest on obstacle points (a fault, a drop-off's
        STOP): pass it on as it is. Not compared, not in :meth:`to_dict`.
    """

    decision: Decision
    nearest_obstacle_m: float | None
    n_obstacle_points: int
    reason: str
    obstacle_rule: ObstacleRule | None = field(default=None, compare=False, repr=False)

    def to_dict(self) -> dict:
        """The results.json ``bumper`` block (CONTRACT), plus evidence keys.

        Examples
        --------
        >>> BumperDecision(Decision.STOP, 4.9, 42, "obstacle").to_dict()["decision"]
        'stop'
        """
        return {"decision": self.decision.value,
                "nearest_obstacle_m": (None if self.nearest_obstacle_m is None
                                       else float(self.nearest_obstacle_m)),
                "n_obstacle_points": int(self.n_obstacle_points),
                "reason": self.reason}


@dataclass(frozen=True)
class ObstacleRule:
    """The obstacle-point part of one frame's decision, separated from the rest.

    A frame's decision is the obstacle verdict (:func:`decide` on the points
    above the floor) unless that is CLEAR, and then ``otherwise``.

    Attributes
    ----------
    otherwise : BumperDecision
        The frame's decision had no obstacle point counted: what its other
        rules (sensor range, drop-off in the slow zone, floor not vouched or
        not seen, scan plane) say; with obstacles counted and
        ``detection_frames == 1`` (no filter over frames), without the
        floor-seen check.
    heights_m : (n,) float
        Height above the fitted floor of each point of the obstacle cloud
        returned beside the decision (same order), metres.
    volume : DetectionVolume
        The volume the frame judged.
    decide_options : dict
        The keyword options the frame passed to :func:`decide`.
    """

    otherwise: BumperDecision
    heights_m: np.ndarray = field(compare=False, repr=False)
    volume: DetectionVolume | None = None
    decide_options: dict = field(default_factory=dict)


def stop_for_faults(faults: Iterable[str]) -> BumperDecision:
    """The fail-safe decision for a faulty input: STOP, with the faults as the reason."""
    faults = list(faults)
    return BumperDecision(Decision.STOP, None, 0,
                          "sensor fault: " + ("; ".join(faults) or "unspecified"))


def decide(cloud: PointCloud, volume: DetectionVolume, *,
           min_cluster_points: int = MIN_CLUSTER_POINTS,
           min_cluster_extent_m: float = MIN_CLUSTER_EXTENT_M,
           voxel_m: float = VOXEL_M) -> BumperDecision:
    """Decide stop / slow / clear from obstacle points.

    The points inside the volume (either zone) are clustered together, so a
    cable reaching across the end of the stop zone is one cluster; clusters
    with fewer than ``min_cluster_points``, or spanning less than
    ``min_cluster_extent_m`` along every axis, are dropped as noise. STOP if a
    remaining point is in the stop zone, else SLOW if one is in the slow zone,
    else CLEAR.

    Parameters
    ----------
    cloud : PointCloud
        Obstacle points (floor removed), vehicle frame, z = height above the
        floor (see :func:`bumperlab.bumper.floor.level_points`), metres.
    volume : DetectionVolume
    min_cluster_points : int
        Smallest cluster that counts (>= 1); see :mod:`bumperlab.bumper.cluster`.
    min_cluster_extent_m : float
        Smallest bounding-box side, along the cluster's longest axis, that
        counts, metres (>= 0; 0 = any); see :mod:`bumperlab.bumper.cluster`.
    voxel_m : float
        Clustering voxel size, metres.

    Returns
    -------
    BumperDecision
        STOP with a fault reason if a point is not finite (fail safe).
    """
    if min_cluster_points < 1:
        raise ValueError(f"min_cluster_points must be >= 1, got {min_cluster_points!r}")
    if not min_cluster_extent_m >= 0:
        raise ValueError(f"min_cluster_extent_m must be >= 0, got {min_cluster_extent_m!r}")
    pts = cloud.points
    if not np.isfinite(pts).all():
        return stop_for_faults(["non-finite obstacle points"])
    zones = volume.contains(pts)
    inside = zones > Zone.OUTSIDE
    p_in, z_in = np.compress(inside, pts, axis=0), zones[inside]  # rows: faster than pts[inside]
    labels, sizes = label_clusters(p_in, voxel_m=voxel_m)
    real = sizes >= min_cluster_points
    if min_cluster_extent_m > 0 and len(sizes):
        real &= cluster_extents(p_in, labels, len(sizes)) >= min_cluster_extent_m
    keep = real[labels] if len(sizes) else np.zeros(0, bool)
    n_keep = int(np.count_nonzero(keep))
    n_noise = len(p_in) - n_keep
    if n_keep == 0:
        return BumperDecision(
            Decision.CLEAR, None, 0,
            f"no cluster of >= {min_cluster_points} points and "
            f">= {min_cluster_extent_m:.2f} m in the volume "
            f"(x {volume.front_x_m:.2f}..{volume.slow_end_x_m:.2f} m, "
            f"{len(p_in)} point(s) dropped as noise)")
    decision = Decision.STOP if (z_in[keep] == Zone.STOP).any() else Decision.SLOW
    nearest = float(p_in[:, 0][keep].min() - volume.front_x_m)
    n_clusters = int(np.count_nonzero(real))
    where = (f"stop zone (S = {volume.stop_length_m:.2f} m)" if decision is Decision.STOP
             else f"slow zone ({volume.stop_length_m:.2f}..{volume.stop_length_m + volume.slow_length_m:.2f} m)")
    return BumperDecision(
        decision, nearest, n_keep,
        f"obstacle in the {where}: {n_keep} point(s) in {n_clusters} cluster(s), "
        f"nearest {nearest:.2f} m ({n_noise} noise point(s) dropped)")


def fuse_decisions(decisions) -> BumperDecision:
    """Fuse several sensors' decisions, fail safe.

    STOP if any says STOP, else SLOW if any says SLOW, else CLEAR; no
    decision at all is STOP (no sensor, no evidence that the path is free).

    Parameters
    ----------
    decisions : sequence of BumperDecision, or mapping of sensor name to one
        A mapping names the sensors in the reason. A None entry (a sensor
        that produced no decision) counts as STOP.

    Returns
    -------
    BumperDecision
        ``nearest_obstacle_m`` is the smallest any sensor reported;
        ``n_obstacle_points`` the sum over the sensors.

    Examples
    --------
    >>> fuse_decisions([]).decision
    <Decision.STOP: 'stop'>
    >>> a = BumperDecision(Decision.CLEAR, None, 0, "clear")
    >>> b = BumperDecision(Decision.SLOW, 8.0, 20, "slow")
    >>> fuse_decisions({"tof": a, "trino": b}).to_dict()["decision"]
    'slow'
    """
    named = (list(decisions.items()) if isinstance(decisions, Mapping)
             else [(f"#{i}", d) for i, d in enumerate(decisions)])
    named = [(name, stop_for_faults(["no decision from this sensor"]) if d is None else d)
             for name, d in named]
    if not named:
        return BumperDecision(Decision.STOP, None, 0,
                              "no sensor decision to fuse: fail safe")
    worst = max((d.decision for _, d in named), key=lambda x: x.severity)
    nearest = [d.nearest_obstacle_m for _, d in named if d.nearest_obstacle_m is not None]
    deciders = [f"{name}: {d.reason}" for name, d in named if d.decision is worst]
    return BumperDecision(
        worst, min(nearest) if nearest else None,
        sum(int(d.n_obstacle_points) for _, d in named),
        f"{len(deciders)} of {len(named)} sensor(s) say {worst.value} | " + " | ".join(deciders))
