"""The ground-truth model handed to the evaluator."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GroundTruth:
    """The rig as the ground truth places it.

    Attributes
    ----------
    rig : bumperlab.rig.items.Rig
        The rig model placed at the estimated pose: every item's primitives in
        the world/vehicle frame.
    method : str
        ``"lidar"`` (reflector method of the thesis) or ``"exact"`` (the
        simulator's own pose).
    pose_xyyaw : (3,) float
        Estimated rig pose (x m, y m, yaw rad) in the world frame.
    pose_covariance : (3, 3) float
        Its covariance (m², m·rad, rad²), propagated from the lidar's noise;
        zeros for ``exact``.
    estimate : bumperlab.groundtruth.pose.PoseEstimate or None
        For ``lidar``: what the scan showed (the reflector, the legs found);
        None for ``exact``.
    """

    rig: object
    method: str
    pose_xyyaw: np.ndarray
    pose_covariance: np.ndarray
    estimate: object = None

    @property
    def items(self) -> tuple:
        """The evaluated items (the rig's letters or standard pieces)."""
        return self.rig.test_items

    def position_sigma_m(self) -> float:
        """1-σ radius of the position uncertainty.

        Returns
        -------
        float
            ``sqrt(σx² + σy²)`` from ``pose_covariance``, metres; 0 for
            ``exact``.
        """
        return float(np.sqrt(np.trace(np.asarray(self.pose_covariance)[:2, :2])))
