"""drive.html's pieces: thumbnails and the points the player shows."""

import base64

import cv2
import numpy as np

from bumperlab.bumper.decision import BumperDecision, Decision
from bumperlab.bumper.volume import DetectionVolume
from bumperlab.drive.loop import SensorSetup, player_frame
from bumperlab.drive.player import THUMB_WIDTH, thumbnail
from bumperlab.geometry import PinholeCamera, PointCloud
from bumperlab.pipeline import SensorOutput
from bumperlab.sensors.base import CameraImage, StereoCapture


def _decode(uri):
    data = base64.b64decode(uri.split(",", 1)[1])
    return cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)


def test_a_thumbnail_is_a_small_jpeg_of_the_image():
    grey = np.tile(np.arange(640, dtype=np.uint8)[None, :] // 3, (480, 1))
    uri = thumbnail(grey)
    assert uri.startswith("data:image/jpeg;base64,")
    small = _decode(uri)
    assert small.shape == (150, THUMB_WIDTH)
    assert abs(int(small[75, 100]) - int(grey[240, 320])) <= 3
    depth = thumbnail(np.full((144, 176), 0.5, np.float32))       # a 0–1 image
    assert abs(int(_decode(depth)[10, 10]) - 128) <= 2
    assert thumbnail(None) == ""


def test_the_player_shows_only_points_in_the_detection_volume():
    volume = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=3.0)
    setup = SensorSetup(0.05, 3.0, volume, monitor=None)
    inside, beside, far = [2.0, 0.1, 0.5], [2.0, 3.0, 0.5], [9.0, 0.0, 0.5]
    cloud = PointCloud(np.array([inside, beside, far]), np.zeros(3))
    cam = PinholeCamera(fx=500.0, fy=500.0, cx=320.0, cy=240.0, width=640, height=480)
    left = CameraImage(np.zeros((480, 640), np.uint8), cam, np.eye(4))
    out = SensorOutput(sensor=None, capture=StereoCapture({"left": left}, 0.2),
                       obstacles=cloud)
    shown = player_frame({"trino": out}, {"trino": setup},
                         BumperDecision(Decision.STOP, 2.0, 1, "obstacle"))
    assert shown["points"] == [[2.0, 0.1]] and shown["decision"] == "stop"
    assert shown["image"] is left.image
