"""Calibration health with near content: a disparity beyond what Lucas–Kanade's
pyramid follows (f·B/Z = 167 px at 0.6 m) is not a camera that moved."""

import numpy as np
import pytest

from bumperlab.geometry import PinholeCamera
from bumperlab.sensors.base import CameraImage, StereoCapture

H, W = 480, 640


def calibration_faults(capture):
    from bumperlab.bumper.calibration import calibration_faults as faults

    return faults(capture)


def _plane_capture(rng, disparity_px, dy_px):
    """A textured fronto-parallel plane at one (integer) disparity: Right shows
    it ``disparity_px`` to the left and ``dy_px`` lower than Left, Up
    ``disparity_px`` lower (v_U = v_L + d)."""
    import cv2

    plane = cv2.GaussianBlur(rng.uniform(0, 255, (H + 400, W + 400)).astype(np.float32),
                             (0, 0), 2.0) * 4.0 - 382.0
    y0, x0 = 200, 200
    views = {"left": plane[y0:y0 + H, x0:x0 + W],
             "right": plane[y0 - dy_px:y0 - dy_px + H, x0 + disparity_px:x0 + disparity_px + W],
             "up": plane[y0 - disparity_px:y0 - disparity_px + H, x0:x0 + W]}
    cam = PinholeCamera.from_focal(W, H, 500.0)
    images = {k: CameraImage(np.clip(v + rng.normal(0, 3.0, v.shape), 0, 255).astype(np.uint8),
                             cam, np.eye(4)) for k, v in views.items()}
    return StereoCapture(images=images, baseline_lr_m=0.2, baseline_lu_m=0.2)


def test_a_plane_at_150_px_of_disparity_is_healthy_and_its_offset_is_measured():
    from bumperlab.bumper.calibration import epipolar_offsets

    healthy = _plane_capture(np.random.default_rng(10), 150, 0)
    lr, ul = epipolar_offsets(healthy)
    # found again wherever the partner sees it (Right: u_L >= 150, 3/4 of the view)
    assert lr.matches > 0.5 * lr.corners and ul.matches > 0.5 * ul.corners
    assert abs(lr.offset_px) < 0.1 and abs(ul.offset_px) < 0.1
    assert calibration_faults(healthy) == []
    pitched = _plane_capture(np.random.default_rng(10), 150, 2)
    f = calibration_faults(pitched)
    assert len(f) == 1 and f[0].startswith("implausible: Left–Right vertical offset +2.0")


def _rendered(preset, model, distance_m, lateral_m=0.0, drift=None, seed=0):
    """The trinocular images ``bumperlab run`` renders (with a Kinect beside,
    as tests/cli/test_fail_safe_near.py has it); ``drift``: one
    ``miscalibration`` entry."""
    from bumperlab import pipeline
    from bumperlab.scenario import parse_scenario

    sensor = {"kind": "trinocular"}
    if drift:
        sensor["miscalibration"] = [drift]
    sc = parse_scenario({"version": 1, "name": "near", "seed": seed,
                         "environment": {"preset": preset},
                         "rig": {"model": model, "distance_m": distance_m, "lateral_m": lateral_m},
                         "sensors": [sensor, {"kind": "kinect"}],
                         "vehicle": {"speed_mps": 0.1, "braking_distance_m": 0.37}})
    sim = pipeline.build(sc)
    return sim.sensors["trinocular"].capture(sim.scene,
                                             pipeline._sensor_rngs(sim)["trinocular"])


@pytest.mark.parametrize("preset, model, distance_m, lateral_m", [
    ("workshop", "paper3", 0.6, 0.0),     # the rig's poles and hose 0.6 m ahead: 167 px
    ("workshop", "paper3", 1.0, 0.0),
    ("corridor", "paper3", 0.6, 0.0),
    ("workshop", "paper4", 0.7, 0.6),     # a frame close beside the path
])
def test_near_content_is_healthy_and_a_pitched_right_camera_still_fires(preset, model, distance_m,
                                                                        lateral_m):
    healthy = _rendered(preset, model, distance_m, lateral_m)
    assert calibration_faults(healthy) == []
    f = calibration_faults(_rendered(preset, model, distance_m, lateral_m,
                                     {"camera": "right", "pitch_deg": 0.3}))
    assert len(f) == 1 and f[0].startswith("implausible: Left–Right vertical offset")
    # 0.3° at f = 500 px: 500·tan(0.3°) = 2.6 px, content up (Right's v smaller)
    offset = float(f[0].split("offset ")[1].split(" px")[0])
    assert -3.0 < offset < -2.2


@pytest.mark.parametrize("drift, pair, lo, hi", [
    ({"camera": "right", "pitch_deg": 10.0}, "Left–Right vertical", -95.0, -80.0),
    ({"camera": "up", "yaw_deg": 5.0}, "Up–Left horizontal", 40.0, 50.0),
    # a roll's offsets change sign across the view (±50 px at the sides)
    ({"camera": "right", "roll_deg": 10.0}, "Left–Right vertical", -5.0, 5.0),
])
def test_a_camera_turned_by_degrees_is_a_fault_though_its_offsets_are_uneven(drift, pair, lo, hi):
    # the content moves by tens of pixels, unevenly across the view: no strip
    # passes its standard-error gate, yet LK finds most corners (no "only N of M")
    f = calibration_faults(_rendered("workshop", "paper4", 4.0, drift=drift))
    assert len(f) == 1 and f[0].startswith("implausible: " + pair + " offset")
    offset = float(f[0].split("offset ")[1].split(" px")[0])
    magnitude = float(f[0].split(" matches, ")[1].split(" px")[0])
    assert lo < offset < hi and magnitude > 10.0
