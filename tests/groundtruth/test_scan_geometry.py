"""The reflector's runs and yaw, and the template's plane geometry, on
hand-made beams and outlines with known answers."""

import numpy as np
import pytest

from bumperlab.errors import InputError
from bumperlab.groundtruth.build import rig_pose
from bumperlab.groundtruth.measurement import BeamPoints
from bumperlab.groundtruth.model import GroundTruth
from bumperlab.groundtruth.reflector import bright_runs, require_bright, strip_yaw
from bumperlab.groundtruth.template import segment_distance, visible_depth


def _beams(xy, intensities, *, sigma=0.01, ranges=None):
    xy = np.asarray(xy, float)
    r = np.hypot(*xy.T) if ranges is None else np.asarray(ranges, float)
    return BeamPoints(xy=xy, bearing=np.arctan2(xy[:, 1], xy[:, 0]), ranges=r,
                      sigma=np.full(len(xy), sigma), intensities=np.asarray(intensities, float),
                      origin=np.zeros(2), height_m=0.2, step_rad=0.005)


def test_bright_runs_split_at_gaps_jumps_and_missing_returns():
    n = 12
    bearing = 0.005 * (np.arange(n) - 6)
    r = np.full(n, 5.0)
    r[8] = 6.0                                   # 1 m behind its neighbour: another object
    xy = r[:, None] * np.stack([np.cos(bearing), np.sin(bearing)], axis=1)
    inten = np.full(n, 0.5)
    inten[[2, 3, 4, 7, 8, 11]] = 300.0
    inten[10] = 2.0                              # exactly the threshold: bright
    ranges = r.copy()
    ranges[11] = np.nan                          # no return: not a reflector beam
    pts = _beams(xy, inten, ranges=ranges)
    runs = bright_runs(pts)
    assert [run.tolist() for run in runs] == [[2, 3, 4], [7], [8], [10]]
    assert [run.tolist() for run in bright_runs(pts, max_jump_m=2.0)] == [[2, 3, 4], [7, 8],
                                                                          [10]]
    assert [run.tolist() for run in require_bright(pts, threshold=100.0)] == [[2, 3, 4],
                                                                              [7], [8]]
    with pytest.raises(InputError, match="no reflector found.*brightest 300.00"):
        require_bright(pts, threshold=1000.0, source="lms")


@pytest.mark.parametrize("psi", [0.0, 0.2, -0.35])
def test_strip_yaw_of_points_along_a_turned_strip(psi):
    s = np.linspace(-0.1, 0.1, 5)                      # Σ s² = 0.025 m²
    along = np.array([-np.sin(psi), np.cos(psi)])      # the rig's y axis
    pts = _beams(np.array([5.0, 0.5]) + s[:, None] * along, np.full(5, 300.0), sigma=0.01)
    yaw, var = strip_yaw(pts, np.arange(5))
    assert yaw == pytest.approx(psi, abs=1e-9)
    assert var == pytest.approx(0.01 ** 2 / 0.025)
    yaw1, var1 = strip_yaw(pts, np.array([2]))         # one beam: facing the lidar
    assert yaw1 == pytest.approx(np.arctan2(0.5, 5.0)) and var1 == 0.25


def test_segment_distance_to_the_nearest_segment():
    segs = np.array([[[0.0, 0.0], [1.0, 0.0]], [[2.0, 0.0], [2.0, 1.0]]])
    pts = np.array([[0.5, 0.3], [-1.0, 0.0], [2.4, 0.5], [1.5, 0.0], [2.0, 1.5]])
    np.testing.assert_allclose(segment_distance(pts, segs), [0.3, 1.0, 0.4, 0.5, 0.5])


def _polygon(n, radius, phase=0.0):
    a = phase + 2 * np.pi * np.arange(n) / n
    p = radius * np.stack([np.cos(a), np.sin(a)], axis=1)
    return np.stack([p, np.roll(p, -1, axis=0)], axis=1)


def test_visible_depth_of_a_square_a_diamond_and_a_circle():
    w = 0.1
    square = _polygon(4, w / np.sqrt(2), np.pi / 4)             # sides along x and y
    assert visible_depth(square, (1.0, 0.0)) == pytest.approx(w / 2, abs=1e-12)
    assert visible_depth(square, (0.0, -1.0)) == pytest.approx(w / 2, abs=1e-12)
    diamond = _polygon(4, w / np.sqrt(2))                        # the square turned 45°
    assert visible_depth(diamond, (1.0, 0.0)) == pytest.approx(w / (2 * np.sqrt(2)), abs=1e-4)
    circle = _polygon(512, 0.05)
    assert visible_depth(circle, (0.6, 0.8)) == pytest.approx(np.pi * 0.05 / 4, abs=1e-4)


def test_rig_pose_and_position_sigma():
    from types import SimpleNamespace

    from bumperlab.geometry import make_pose, rot_z

    x, y, yaw = 4.0, -0.5, 0.3
    rig = SimpleNamespace(T_world_rig=make_pose(rot_z(yaw), (x, y, 0.0)))
    np.testing.assert_allclose(rig_pose(rig), [x, y, yaw])
    cov = np.diag([0.003 ** 2, 0.004 ** 2, 1e-4])
    gt = GroundTruth(rig=rig, method="lidar", pose_xyyaw=rig_pose(rig), pose_covariance=cov)
    assert gt.position_sigma_m() == pytest.approx(0.005)
