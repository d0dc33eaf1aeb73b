import numpy as np
import pytest

from bumperlab.geometry import PinholeCamera, sensor_mount_pose
from bumperlab.stereo.triangulation import points_from_inverse_depth, triangulate


def test_planted_depth_comes_back_in_the_vehicle_frame():
    cam = PinholeCamera.from_focal(64, 48, 50.0)
    T = sensor_mount_pose(1.2)                  # 1.2 m high, looking along vehicle x
    d = np.full((48, 64), np.nan, np.float32)
    d[10:20, 30:40] = 5.0                       # f·B/d = 50·0.2/5 = 2 m
    cloud = triangulate(d, camera=cam, baseline_m=0.2, T_vehicle_camera=T)
    assert len(cloud) == 100
    np.testing.assert_allclose(cloud.points[:, 0], 2.0)          # forward = optical z
    np.testing.assert_allclose(cloud.origin, [0.0, 0.0, 1.2])
    # rows 10..19 lie above the principal point (23.5): up in the vehicle frame;
    # columns right of cx = 31.5 are to the right, i.e. at negative y (REP 103)
    assert np.all(cloud.points[:, 2] > 1.2)
    right = np.repeat(np.arange(30, 40)[None], 10, axis=0).ravel() > cam.cx
    assert np.all(cloud.points[right, 1] < 0) and np.all(cloud.points[~right, 1] > 0)
    p, px = points_from_inverse_depth(d / (50.0 * 0.2), cam)
    np.testing.assert_allclose(p[:, 2], 2.0)
    np.testing.assert_allclose(p[:, 0], (px[:, 1] - cam.cx) / cam.fx * 2.0)


def test_refuses_a_map_of_another_size():
    cam = PinholeCamera.from_focal(64, 48, 50.0)
    with pytest.raises(ValueError):
        triangulate(np.ones((10, 10)), camera=cam, baseline_m=0.2, T_vehicle_camera=np.eye(4))


def test_triangulate_inverse_depth_places_planted_points_exactly():
    from bumperlab.geometry import make_pose
    from bumperlab.stereo.triangulation import triangulate_inverse_depth

    cam = PinholeCamera.from_focal(8, 6, 100.0)          # cx = 3.5, cy = 2.5
    rho = np.full((6, 8), np.nan, np.float32)
    rho[2, 6] = 0.25                                     # Z = 4 m
    rho[4, 1] = 0.5                                      # Z = 2 m
    rho[0, 0] = -1.0                                     # no point (<= 0)
    T = make_pose(translation=(1.0, 2.0, 3.0))
    cloud, p_opt, pixels = triangulate_inverse_depth(rho, camera=cam, T_vehicle_camera=T)
    assert pixels.tolist() == [[2, 6], [4, 1]]
    np.testing.assert_allclose(p_opt, [[(6 - 3.5) / 100 * 4, (2 - 2.5) / 100 * 4, 4.0],
                                       [(1 - 3.5) / 100 * 2, (4 - 2.5) / 100 * 2, 2.0]],
                               rtol=1e-6)
    np.testing.assert_allclose(cloud.points, p_opt + [1.0, 2.0, 3.0], rtol=1e-6)
    np.testing.assert_allclose(cloud.origin, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="4x4"):
        triangulate_inverse_depth(rho, camera=cam, T_vehicle_camera=np.eye(3))
