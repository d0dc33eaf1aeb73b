"""The pose the bumper believes: wheel odometry integrated with noise.

The true truck drives straight along x (the pose the sensors are rendered
from). The odometry integrates each frame's travelled distance with a random
walk in distance and in heading, σ growing with √(distance travelled):
after d metres, σ_distance = ``sigma_per_m``·√d and σ_yaw =
``yaw_sigma_deg_per_m``·√d, whatever the frame rate
(``docs/decisions/017``). Its draws come from their own stream of the
scenario's seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class OdometryPose:
    """A planar pose in the world frame.

    Attributes
    ----------
    x_m, y_m : float
        Position of the vehicle origin, metres.
    yaw_rad : float
        Heading, radians (0 = along +x, positive = left).
    """

    x_m: float
    y_m: float
    yaw_rad: float

    def matrix(self) -> np.ndarray:
        """``T_world_vehicle`` (4, 4) of this pose (z = 0, level)."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        T = np.eye(4)
        T[:2, :2] = [[c, -s], [s, c]]
        T[:2, 3] = [self.x_m, self.y_m]
        return T


def odometry_step(pose: OdometryPose, travelled_m: float, *, sigma_per_m: float,
                  yaw_sigma_rad_per_m: float, rng: np.random.Generator) -> OdometryPose:
    """The believed pose after the truck travelled ``travelled_m`` straight ahead.

    Parameters
    ----------
    pose : OdometryPose
        The believed pose before the step.
    travelled_m : float
        True distance travelled in the step, metres (>= 0).
    sigma_per_m : float
        Distance noise, metres per √metre.
    yaw_sigma_rad_per_m : float
        Heading noise, radians per √metre.
    rng : numpy.random.Generator
        Draws two standard normals every step (also when standing), so the
        stream's draws stay aligned with the frames.

    Returns
    -------
    OdometryPose
        The heading turns first by its noise; the measured distance is
        then travelled along it (half the turn before, half after: the
        midpoint rule of a constant-curvature step).
    """
    if not travelled_m >= 0:
        raise ValueError(f"travelled_m must be >= 0, got {travelled_m!r}")
    n_dist, n_yaw = rng.standard_normal(2)
    root = math.sqrt(travelled_m)
    measured = travelled_m + sigma_per_m * root * n_dist
    turn = yaw_sigma_rad_per_m * root * n_yaw
    mid = pose.yaw_rad + 0.5 * turn
    return OdometryPose(pose.x_m + measured * math.cos(mid), pose.y_m + measured * math.sin(mid),
                        pose.yaw_rad + turn)
