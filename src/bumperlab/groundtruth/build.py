"""Ground truth of a rig: from a 2D lidar scan (the thesis' method) or exact.

``ground_truth_from_lidar`` knows the rig *model* (the catalogue: its shape
and where the reflector sits on it) and finds the rig's *pose* only from the
scan; it then places the catalogue's model at that pose.
``ground_truth_exact`` takes the simulator's own placement.
"""

from __future__ import annotations

import numpy as np

from bumperlab.errors import InputError
from bumperlab.groundtruth.measurement import beam_points
from bumperlab.groundtruth.model import GroundTruth
from bumperlab.groundtruth.pose import estimate_rig_pose
from bumperlab.groundtruth.reflector import find_reflector, require_bright
from bumperlab.groundtruth.template import rig_template
from bumperlab.scenario import Lidar2dConfig
from bumperlab.sensors.lidar2d import Lidar2D

#: Where the reference rig is built to cut the template (any pose would do).
_REFERENCE_DISTANCE_M = 5.0


def _build(model: str, *, distance_m: float, lateral_m: float, yaw_rad: float, surface: str):
    from bumperlab.rig.catalogue import build_rig  # the catalogue pulls in every model

    rig = build_rig(model, distance_m=distance_m, lateral_m=lateral_m, yaw_rad=yaw_rad,
                    surface=surface)
    if rig is None:
        raise InputError(f"rig model '{model}' places no rig: there is nothing for a "
                         "ground truth to find")
    return rig


def rig_pose(rig) -> np.ndarray:
    """The pose of a placed rig's frame in the floor plane.

    Parameters
    ----------
    rig : bumperlab.rig.items.Rig
        Its ``T_world_rig`` is read.

    Returns
    -------
    (3,) float
        x and y of the frame's origin (metres) and its yaw about z
        (``atan2(T[1, 0], T[0, 0])``, radians), world frame.
    """
    T = np.asarray(rig.T_world_rig, float)
    return np.array([T[0, 3], T[1, 3], np.arctan2(T[1, 0], T[0, 0])])


def place_rig(model: str, pose_xyyaw, *, surface: str = "black"):
    """The catalogue's rig with its frame at a pose.

    Parameters
    ----------
    model : str
        Catalogue name.
    pose_xyyaw : (3,) float
        Rig frame origin (x, y, metres; the centre of its front plane on the
        floor) and yaw (radians), world frame.
    surface : str
        The rig's surface class.

    Returns
    -------
    bumperlab.rig.items.Rig
        Whose ``T_world_rig`` has exactly that origin and yaw, whatever point
        the catalogue turns the rig about.
    """
    x, y, psi = (float(v) for v in pose_xyyaw)
    rig = _build(model, distance_m=x, lateral_m=y, yaw_rad=psi, surface=surface)
    dx, dy = np.array([x, y]) - rig_pose(rig)[:2]
    if abs(dx) > 1e-9 or abs(dy) > 1e-9:  # the catalogue turns about another point
        rig = _build(model, distance_m=x + dx, lateral_m=y + dy, yaw_rad=psi, surface=surface)
    return rig


def ground_truth_from_lidar(scan, *, rig_model: str, surface: str = "black", rng=None,
                            lidar_config: Lidar2dConfig | None = None,
                            source: str = "lidar scan") -> GroundTruth:
    """The rig's ground truth from one 2D lidar scan (thesis Fig. 2.11).

    Parameters
    ----------
    scan : bumperlab.sensors.base.ScanCapture
        A scan that sees the rig's reflector and, ideally, its front legs.
    rig_model : str
        Catalogue name of the rig in the scene (its shape is known, its pose
        is not).
    surface : str
        The rig's surface class (for the placed model).
    rng : numpy.random.Generator, optional
        Not used: the estimate draws nothing. Accepted so that every
        ground-truth builder takes the scenario's generator alike.
    lidar_config : Lidar2dConfig, optional
        The scanner that took the scan (its noise and spot); default the
        LMS200 defaults.
    source : str
        Names the scan (the sensor) in messages.

    Returns
    -------
    GroundTruth
        ``method="lidar"``, the pose and its propagated covariance, and the
        :class:`~bumperlab.groundtruth.pose.PoseEstimate` as ``estimate``.

    Raises
    ------
    InputError
        The scan shows no reflector, or the rig model has none.
    """
    del rng
    lidar = Lidar2D(name=source, config=lidar_config or Lidar2dConfig(kind="lidar2d"))
    points = beam_points(scan, lidar)
    require_bright(points, source=source)
    reference = _build(rig_model, distance_m=_REFERENCE_DISTANCE_M, lateral_m=0.0,
                       yaw_rad=0.0, surface=surface)
    template = rig_template(reference, scan_height_m=points.height_m)
    reflector = find_reflector(points, lidar, width_m=template.reflector_width_m,
                               source=source)
    estimate = estimate_rig_pose(points, template, reflector, lidar)
    rig = place_rig(rig_model, estimate.pose_xyyaw, surface=surface)
    return GroundTruth(rig=rig, method="lidar", pose_xyyaw=estimate.pose_xyyaw,
                       pose_covariance=estimate.covariance, estimate=estimate)


def ground_truth_exact(rig) -> GroundTruth:
    """The simulator's own placement of the rig: zero uncertainty.

    Parameters
    ----------
    rig : bumperlab.rig.items.Rig

    Returns
    -------
    GroundTruth
        ``method="exact"``, zero covariance.
    """
    return GroundTruth(rig=rig, method="exact", pose_xyyaw=rig_pose(rig),
                       pose_covariance=np.zeros((3, 3)))
