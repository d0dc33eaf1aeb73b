"""The sensor base helpers: mount keys and mount pose from a scenario entry."""

import numpy as np

from bumperlab.geometry import sensor_mount_pose
from bumperlab.scenario import Lidar2dConfig, TofConfig
from bumperlab.sensors.base import mount_pose, mount_settings


def test_mount_settings_fill_in_the_sensor_defaults():
    m = mount_settings(TofConfig(kind="tof"), default_height_m=0.9, default_tilt_deg=2.0)
    assert m == {"mount_height_m": 0.9, "mount_x_m": 0.0, "mount_y_m": 0.0, "tilt_deg": 2.0,
                 "yaw_deg": 0.0}
    cfg = TofConfig(kind="tof", mount_height_m=1.3, tilt_deg=0.0, yaw_deg=-20.0, mount_x_m=0.4,
                    mount_y_m=-0.25)
    m = mount_settings(cfg, default_height_m=0.9, default_tilt_deg=2.0)
    assert m == {"mount_height_m": 1.3, "mount_x_m": 0.4, "mount_y_m": -0.25, "tilt_deg": 0.0,
                 "yaw_deg": -20.0}


def test_mount_pose_is_sensor_mount_pose_of_the_settings():
    cfg = Lidar2dConfig(kind="lidar2d", tilt_deg=12.5, yaw_deg=7.0, mount_x_m=0.4)
    for optical in (True, False):
        T = mount_pose(cfg, default_height_m=0.2, optical=optical)
        expected = sensor_mount_pose(0.2, tilt_deg=12.5, yaw_deg=7.0, x_m=0.4, optical=optical)
        assert T.tobytes() == expected.tobytes()
    np.testing.assert_allclose(mount_pose(cfg, default_height_m=0.2, optical=False)[:3, 3],
                               [0.4, 0.0, 0.2])


def test_in_view_follows_the_mount():
    from bumperlab.sensors.lidar2d import Lidar2D
    from bumperlab.sensors.tof import TofCamera

    ahead = np.array([[6.0, 0.0, 0.9], [6.0, 0.7, 0.05], [6.0, -0.7, 2.0], [-6.0, 0.0, 0.9]])
    level = TofCamera("tof", TofConfig(kind="tof"))
    assert level.in_view(ahead).tolist() == [True, True, True, False]   # 47.5° x 39.6°
    side = TofCamera("tof", TofConfig(kind="tof", yaw_deg=90.0))
    assert not side.in_view(ahead).any()
    down = TofCamera("tof", TofConfig(kind="tof", tilt_deg=60.0))
    assert not down.in_view(ahead).any()
    # the vertical field of view: ±19.8° around the axis at 0.9 m, at 6 m
    edge = 0.9 + 6.0 * np.tan(np.deg2rad(19.8))
    assert level.in_view(np.array([[6.0, 0.0, edge - 0.02], [6.0, 0.0, edge + 0.02]])).tolist() \
        == [True, False]
    # a planar lidar reaches the columns its scan plane crosses in its fan (what
    # its CLEAR vouches for is judged on Lidar2D.scan_plane)
    from bumperlab.bumper.volume import DetectionVolume

    section = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0,
                              stop_length_m=6.0).far_section()
    assert Lidar2D("lidar", Lidar2dConfig(kind="lidar2d")).in_view(section).all()
    for turned in ({"yaw_deg": 180.0}, {"tilt_deg": -60.0}, {"mount_height_m": 2.5}):
        assert not Lidar2D("lidar", Lidar2dConfig(kind="lidar2d", **turned)).in_view(section).any()
    short = Lidar2D("lidar", Lidar2dConfig(kind="lidar2d", max_range_m=4.0))
    assert not short.in_view(section).any()                  # 6 m is beyond its range


def test_a_registered_sensor_that_does_not_import_is_a_bug_not_bad_input():
    import pytest

    import bumperlab.sensors as sensors
    from bumperlab.registry import SENSORS
    from bumperlab.scenario import TofConfig

    with SENSORS.patched("tof", "bumperlab.sensors.no_such_module:TofCamera"):
        with pytest.raises(ModuleNotFoundError):
            sensors.make_sensor("tof", TofConfig(kind="tof"))
    with SENSORS.patched("tof", "bumperlab.sensors.tof:NoSuchClass"):
        with pytest.raises(AttributeError):
            sensors.make_sensor("tof", TofConfig(kind="tof"))
    # a kind the scenario takes but no sensor is registered for: bumperlab's bug
    with SENSORS.patched("tof", None):
        with pytest.raises(ValueError, match="unknown kind 'tof'"):
            sensors.make_sensor("tof", TofConfig(kind="tof"))
    assert type(sensors.make_sensor("tof", TofConfig(kind="tof"))).__name__ == "TofCamera"
