"""What every depth camera (Kinect, TOF) shares through DepthCamera."""

import numpy as np
import pytest

from bumperlab.scenario import KinectConfig, TofConfig
from bumperlab.sensors import make_sensor
from bumperlab.sensors.base import DepthCamera, DepthCapture, depth_to_points

CONFIGS = {"kinect": KinectConfig(kind="kinect"), "tof": TofConfig(kind="tof")}


@pytest.fixture(scope="module", params=sorted(CONFIGS))
def sensor(request):
    return make_sensor(request.param, CONFIGS[request.param])


def test_same_seed_same_bytes_other_seed_other_noise(sensor, ir):
    sc = ir.scene(ir.wall(2.0, size_m=(0.1, 40.0, 10.0)))
    a = sensor.capture(sc, np.random.default_rng(11))
    b = sensor.capture(sc, np.random.default_rng(11))
    c = sensor.capture(sc, np.random.default_rng(12))
    assert a.depth.tobytes() == b.depth.tobytes()
    assert a.intensity.tobytes() == b.intensity.tobytes()
    assert a.intensity.tobytes() != c.intensity.tobytes()
    assert a.intensity_name == sensor.intensity_name and a.camera == sensor.camera


#: Per kind: depth image shape, least share of valid pixels on a flat wall at
#: 2 m, and the tolerance of its median range (Kinect: 1/8 px steps, ~6 mm at
#: 2 m; TOF: every pixel valid, σ of a few mm after the median filter).
CAPTURE = {"kinect": ((480, 640), 0.9, 0.005), "tof": ((144, 176), 1.0, 0.01)}


def test_capture_contract_and_points(sensor, ir):
    shape, valid_share, tol = CAPTURE[sensor.kind]
    cap = sensor.capture(ir.scene(ir.wall(2.0, size_m=(0.1, 40.0, 10.0))),
                         np.random.default_rng(5))
    assert isinstance(cap, DepthCapture)
    assert cap.intensity_name == sensor.intensity_name
    assert cap.depth.shape == shape and cap.depth.dtype == np.float32
    assert cap.intensity.dtype == np.float32
    assert 0.0 <= cap.intensity.min() and cap.intensity.max() <= 1.0
    cloud = depth_to_points(cap.depth, cap.camera, cap.T_vehicle_sensor)
    assert len(cloud) >= valid_share * cap.depth.size
    # the wall's front face is the plane x = 2 in the vehicle frame
    assert abs(np.median(cloud.points[:, 0]) - 2.0) < tol
    np.testing.assert_allclose(cloud.origin, [0.0, 0.0, 0.9])


def test_calibration_pose_and_pixel_pitch(sensor):
    assert isinstance(sensor, DepthCamera)
    cal = sensor.calibration()
    assert cal["kind"] == sensor.kind
    T = np.array(cal["T_vehicle_sensor"])
    np.testing.assert_allclose(T, sensor.T_vehicle_sensor)
    np.testing.assert_allclose(T[:3, 3], [0.0, 0.0, 0.9])        # default mount
    np.testing.assert_allclose(T[:3, :3] @ [0, 0, 1], [1, 0, 0])  # looks forward
    assert sensor.angular_resolution == pytest.approx((1 / sensor.camera.fx,
                                                       1 / sensor.camera.fy))


def test_mount_keys_move_the_sensor():
    s = make_sensor("tof", TofConfig(kind="tof", mount_height_m=0.5, tilt_deg=10.0))
    T = s.T_vehicle_sensor
    assert T[2, 3] == pytest.approx(0.5)
    assert np.degrees(np.arcsin(-(T[:3, :3] @ [0, 0, 1])[2])) == pytest.approx(10.0)


def test_an_unknown_sensor_kind_is_a_value_error_naming_the_known_ones():
    # the scenario refuses an unknown kind as bad input (exit 2); here it is misuse
    from types import SimpleNamespace

    with pytest.raises(ValueError, match=r"sensor 'x': unknown kind 'sonar' \(known: .*tof"):
        make_sensor("x", SimpleNamespace(kind="sonar"))
