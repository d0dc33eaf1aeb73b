"""Calibration health: a camera turned after calibration breaks the epipolar lines."""

import cv2
import numpy as np
import pytest

from bumperlab.bumper.image_checks import frame_image_faults
from bumperlab.bumper.monitor import FaultMonitor
from bumperlab.geometry import PinholeCamera
from bumperlab.sensors.base import CameraImage, StereoCapture

H, W = 480, 640


def epipolar_offsets(capture):
    from bumperlab.bumper.calibration import epipolar_offsets as offsets

    return offsets(capture)


def calibration_faults(capture):
    # imported here: the bumper's own checks below fail (not error) on the code before it
    from bumperlab.bumper.calibration import calibration_faults as faults

    return faults(capture)


def _texture(rng, shape=(H + 80, W + 160)):
    # blobs of a few pixels: corners everywhere, smooth enough to shift by a subpixel
    noise = rng.uniform(0, 255, shape).astype(np.float32)
    return cv2.GaussianBlur(noise, (0, 0), 2.0) * 4.0 - 382.0


def _view(plane, dx, dy, angle_deg=0.0):
    """The plane's content moved by (dx, dy) pixels (right, down): pixel (u, v)
    shows plane (u + 80 − dx, v + 40 − dy), turned by ``angle_deg`` about the
    image centre."""
    M = cv2.getRotationMatrix2D((W / 2 - 0.5, H / 2 - 0.5), angle_deg, 1.0)
    M[:, 2] += (80 - dx, 40 - dy)
    return cv2.warpAffine(plane, M, (W, H), flags=cv2.INTER_CUBIC | cv2.WARP_INVERSE_MAP)


def _capture(rng, *, disparity=30.0, right=(0.0, 0.0, 0.0), up=(0.0, 0.0, 0.0), noise=3.0):
    """A fronto-parallel textured plane at one disparity; ``right`` and ``up``
    are each camera's extra content shift (dx, dy) in pixels and turn, degrees."""
    plane = _texture(rng)
    views = {"left": _view(plane, 0, 0),
             "right": _view(plane, -disparity + right[0], right[1], right[2]),  # u_R = u_L − d
             "up": _view(plane, up[0], disparity + up[1], up[2])}              # v_U = v_L + d
    cam = PinholeCamera.from_focal(W, H, 500.0)
    images = {k: CameraImage(np.clip(v + rng.normal(0, noise, v.shape), 0, 255).astype(np.uint8),
                             cam, np.eye(4)) for k, v in views.items()}
    return StereoCapture(images=images, baseline_lr_m=0.2, baseline_lu_m=0.2)


def test_a_calibrated_rig_has_no_offset_and_no_fault():
    cap = _capture(np.random.default_rng(0))
    lr, ul = epipolar_offsets(cap)
    assert (lr.pair, ul.pair) == ("Left–Right", "Up–Left")
    assert lr.matches > 100 and ul.matches > 100
    assert abs(lr.offset_px) < 0.1 and abs(ul.offset_px) < 0.1
    assert calibration_faults(cap) == []
    assert frame_image_faults(cap) == []


@pytest.mark.parametrize("camera, shift, pair, planted", [
    ("right", (0.0, -2.0, 0.0), "Left–Right vertical", -2.0),    # Right pitched down 0.23°
    ("right", (0.0, 1.0, 0.0), "Left–Right vertical", 1.0),
    ("up", (3.0, 0.0, 0.0), "Up–Left horizontal", 3.0),          # Up yawed left 0.34°
])
def test_a_shifted_camera_is_a_fault_naming_the_pair_and_offset(camera, shift, pair, planted):
    cap = _capture(np.random.default_rng(1), **{camera: shift})
    offsets = {po.pair: po.offset_px for po in epipolar_offsets(cap)}
    measured = offsets[pair.split()[0]]
    assert measured == pytest.approx(planted, abs=0.15)
    other = offsets["Up–Left" if camera == "right" else "Left–Right"]
    assert abs(other) < 0.1
    f = calibration_faults(cap)
    assert len(f) == 1 and f[0].startswith("implausible: " + pair)
    assert f"{measured:+.2f} px" in f[0] and "calibration" in f[0]


def test_the_threshold_is_the_largest_offset_tolerated():
    from bumperlab.bumper.calibration import MAX_EPIPOLAR_OFFSET_PX

    rng = np.random.default_rng(2)
    small = _capture(rng, right=(0.0, 0.5 * MAX_EPIPOLAR_OFFSET_PX, 0.0))
    large = _capture(rng, right=(0.0, 1.6 * MAX_EPIPOLAR_OFFSET_PX, 0.0))
    assert calibration_faults(small) == []
    assert len(calibration_faults(large)) == 1


def test_a_rolled_camera_shows_opposite_offsets_at_the_sides():
    # 0.4° of roll about the centre: ±0.007·213 = ±1.5 px at the side strips' centres
    cap = _capture(np.random.default_rng(3), right=(0.0, 0.0, 0.4))
    lr = epipolar_offsets(cap)[0]
    left_strip, mid, right_strip = lr.strip_px
    assert abs(mid) < 0.3
    assert left_strip * right_strip < 0 and min(abs(left_strip), abs(right_strip)) > 1.0
    assert len(calibration_faults(cap)) == 1


def test_a_featureless_frame_is_not_judged():
    rng = np.random.default_rng(4)
    cap = _capture(rng)
    flat = {k: CameraImage(np.clip(128 + rng.normal(0, 2, (H, W)), 0, 255).astype(np.uint8),
                           c.camera, c.T_vehicle_camera) for k, c in cap.images.items()}
    from dataclasses import replace

    flat_cap = replace(cap, images=flat)
    assert all(np.isnan(po.offset_px) for po in epipolar_offsets(flat_cap))
    assert calibration_faults(flat_cap) == []


def test_a_camera_turned_far_off_sees_another_view():
    rng = np.random.default_rng(5)
    cap = _capture(rng)
    from dataclasses import replace

    other = _capture(np.random.default_rng(99)).images["right"]
    knocked = replace(cap, images={**cap.images, "right": other})
    f = calibration_faults(knocked)
    assert len(f) == 1 and f[0].startswith("implausible: Left–Right")


def test_the_bumper_stops_with_and_without_a_monitor(run, scene):
    rng = np.random.default_rng(6)
    cap = _capture(rng, right=(0.0, -2.5, 0.0))
    pc = scene.cloud(scene.floor(rng), scene.wall(rng))
    d, _ = run(pc, images=cap)
    assert d.decision.value == "stop" and "calibration" in d.reason
    mon = FaultMonitor(frame_rate_hz=25.0)
    d, _ = run(pc, images=cap, monitor=mon, timestamp_s=0.0, now_s=0.01)
    assert d.decision.value == "stop" and "calibration" in d.reason
    good, _ = run(pc, images=_capture(rng))
    assert good.decision.value == "clear", good.reason


def test_a_stereo_pair_is_judged_on_its_one_pair():
    from dataclasses import replace

    cap = _capture(np.random.default_rng(7), right=(0.0, 2.0, 0.0))
    pair = replace(cap, images={k: cap.images[k] for k in ("left", "right")}, baseline_lu_m=None)
    assert [po.pair for po in epipolar_offsets(pair)] == ["Left–Right"]
    assert len(calibration_faults(pair)) == 1


@pytest.mark.parametrize("camera, shift, planted", [
    ("right", (2.6, 0.0, 0.0), -2.6),   # Right yawed 0.3°: d_LR 2.6 px smaller, lines kept
    ("up", (0.0, -2.6, 0.0), 2.6),      # Up pitched 0.3°: d_UL 2.6 px smaller
])
def test_a_disparity_bias_of_one_pair_is_a_fault(camera, shift, planted):
    cap = _capture(np.random.default_rng(7), **{camera: shift})
    assert all(abs(po.offset_px) < 0.15 for po in epipolar_offsets(cap))   # lines kept
    f = calibration_faults(cap)
    assert len(f) == 1
    assert f[0].startswith("implausible: Left–Right and Up–Left disparities disagree by ")
    assert "calibration" in f[0]
    measured = float(f[0].split("disagree by ")[1].split(" px")[0])
    assert measured == pytest.approx(planted, abs=0.2)
    assert frame_image_faults(cap) and "disparities disagree" in frame_image_faults(cap)[0]


def test_agreeing_disparities_are_silent_at_any_depth():
    from bumperlab.bumper.calibration import epipolar_offsets as offsets
    from bumperlab.bumper.disparity_agreement import (MAX_DISPARITY_DISAGREEMENT_PX,
                                                      disparity_disagreement)

    for disparity in (12.0, 30.0, 55.0):
        cap = _capture(np.random.default_rng(8), disparity=disparity)
        lr, ul = offsets(cap)
        med, se, n = disparity_disagreement(lr.along_px, ul.along_px, lr.fb_px, ul.fb_px)
        assert n > 100 and abs(med) < 0.1 and se < 0.05
        assert calibration_faults(cap) == []
    # just below and above the threshold
    rng = np.random.default_rng(9)
    assert calibration_faults(_capture(rng, right=(0.6 * MAX_DISPARITY_DISAGREEMENT_PX, 0, 0))) == []
    assert len(calibration_faults(_capture(rng, right=(1.5 * MAX_DISPARITY_DISAGREEMENT_PX, 0, 0)))) == 1
