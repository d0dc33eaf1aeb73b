"""A miscalibrated camera: rendered from its turned pose, calibrated as nominal."""

import cv2
import numpy as np
import pytest

from bumperlab import pipeline
from bumperlab.geometry import make_pose
from bumperlab.scenario import parse_scenario
from bumperlab.sensors.trinocular import miscalibration_rotation

FOCAL = 250.0


def _capture(miscalibration=(), kind="trinocular"):
    sc = parse_scenario({
        "version": 1, "name": "m", "seed": 5, "environment": {"preset": "workshop"},
        "rig": {"model": "paper4", "distance_m": 4.0},
        "sensors": [{"kind": kind, "name": "cam", "resolution": [320, 240], "focal_px": FOCAL,
                     "rays_per_pixel": 1, "miscalibration": list(miscalibration)}]})
    sim = pipeline.build(sc)
    sensor = sim.sensors["cam"]
    return sensor, sensor.capture(sim.scene, pipeline.stream(sc.seed, pipeline.STREAM_SENSOR, 0))


def _content_shift(a, b):
    """Median (dx, dy) by which the content of image ``a`` moved in ``b``, pixels."""
    pts = cv2.goodFeaturesToTrack(a, 300, 0.01, 6)
    q, st, _ = cv2.calcOpticalFlowPyrLK(a, b, pts, None, winSize=(15, 15), maxLevel=2)
    d = (q - pts).reshape(-1, 2)[st.ravel() == 1]
    assert len(d) > 50
    return np.median(d, axis=0)


@pytest.fixture(scope="module")
def nominal():
    return _capture()


@pytest.mark.parametrize("camera, key, sign_axis", [("right", "pitch_deg", (0, -1)),
                                                    ("up", "yaw_deg", (1, 0))])
def test_a_turned_camera_sees_its_content_moved_by_f_tan_angle(nominal, camera, key, sign_axis):
    sensor0, cap0 = nominal
    angle = 1.0
    sensor, cap = _capture([{"camera": camera, key: angle}])
    expected = FOCAL * np.tan(np.deg2rad(angle))          # 4.36 px
    dx, dy = _content_shift(cap0.images[camera].image, cap.images[camera].image)
    # pitch nose down: the content moves up; yaw left: it moves right
    assert dx == pytest.approx(sign_axis[0] * expected, abs=0.4)
    assert dy == pytest.approx(sign_axis[1] * expected, abs=0.4)
    # the other cameras see what they saw, byte for byte (same draws)
    for other in set(cap.images) - {camera}:
        assert np.array_equal(cap.images[other].image, cap0.images[other].image)
    # the capture and the calibration keep the nominal poses
    for name, img in cap.images.items():
        assert np.array_equal(img.T_vehicle_camera, cap0.images[name].T_vehicle_camera)
    assert sensor.calibration() == sensor0.calibration()
    assert not np.allclose(sensor.true_poses[camera], sensor.poses[camera])
    # the turn is about the optical centre
    assert np.array_equal(sensor.true_poses[camera][:3, 3], sensor.poses[camera][:3, 3])


def test_miscalibration_rotation_signs():
    z = np.array([0.0, 0.0, 1.0])
    # optical frame: x right, y down, z forward
    assert (miscalibration_rotation(pitch_deg=1.0) @ z)[1] > 0      # nose down: looks lower
    assert (miscalibration_rotation(yaw_deg=1.0) @ z)[0] < 0        # left: looks left
    x = miscalibration_rotation(roll_deg=1.0) @ np.array([1.0, 0.0, 0.0])
    assert x[1] == pytest.approx(np.sin(np.deg2rad(1.0)))          # x turns towards y
    R = miscalibration_rotation(roll_deg=0.3, pitch_deg=-0.2, yaw_deg=0.1)
    assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)
    assert np.array_equal(miscalibration_rotation(), np.eye(3))
    assert make_pose(miscalibration_rotation(pitch_deg=2.0))[:3, 3].tolist() == [0, 0, 0]
