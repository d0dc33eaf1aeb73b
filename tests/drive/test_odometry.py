"""The believed pose: a random walk in distance and heading (bumperlab.drive.odometry)."""

import math

import numpy as np
import pytest

from bumperlab.drive.odometry import OdometryPose, odometry_step


def _walk(seed, steps, step_m, sigma, yaw_sigma):
    rng = np.random.default_rng(seed)
    pose = OdometryPose(0.0, 0.0, 0.0)
    for _ in range(steps):
        pose = odometry_step(pose, step_m, sigma_per_m=sigma, yaw_sigma_rad_per_m=yaw_sigma,
                             rng=rng)
    return pose


def test_without_noise_the_pose_is_the_distance_travelled():
    pose = _walk(0, 30, 0.1, 0.0, 0.0)
    assert (pose.x_m, pose.y_m, pose.yaw_rad) == (pytest.approx(3.0), 0.0, 0.0)


@pytest.mark.parametrize("steps", [10, 40])
def test_sigma_after_a_metre_is_sigma_per_m_whatever_the_frame_rate(steps):
    sigma, yaw = 0.02, math.radians(0.5)
    poses = [_walk(seed, steps, 1.0 / steps, sigma, yaw) for seed in range(1500)]
    dx = np.array([p.x_m - 1.0 for p in poses])
    dyaw = np.array([p.yaw_rad for p in poses])
    # 1500 draws: the sample σ lies within ~4 % of the true one (2σ)
    assert dx.std() == pytest.approx(sigma, rel=0.08)
    assert dyaw.std() == pytest.approx(yaw, rel=0.08)
    assert abs(dx.mean()) < 3 * sigma / math.sqrt(len(dx))


def test_standing_still_draws_but_does_not_move():
    rng = np.random.default_rng(1)
    pose = odometry_step(OdometryPose(2.0, 0.5, 0.1), 0.0, sigma_per_m=0.1,
                         yaw_sigma_rad_per_m=0.1, rng=rng)
    assert pose == OdometryPose(2.0, 0.5, 0.1)
    assert rng.bit_generator.state != np.random.default_rng(1).bit_generator.state
    with pytest.raises(ValueError):
        odometry_step(pose, -0.1, sigma_per_m=0.0, yaw_sigma_rad_per_m=0.0, rng=rng)


def test_matrix_is_the_planar_pose():
    T = OdometryPose(1.0, 2.0, math.pi / 2).matrix()
    assert np.allclose(T @ [1.0, 0.0, 0.0, 1.0], [1.0, 3.0, 0.0, 1.0])
