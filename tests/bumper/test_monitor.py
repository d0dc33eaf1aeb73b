"""FaultMonitor: missing, stale, frozen and implausible inputs are faults."""

import numpy as np
import pytest

from bumperlab.bumper.image_checks import (frame_image_faults, image_faults, named_images,
                                           texture_faults)
from bumperlab.bumper.monitor import FaultMonitor, age_faults, coverage_faults, point_faults
from bumperlab.geometry import PinholeCamera, PointCloud
from bumperlab.sensors.base import CameraImage, StereoCapture


def _image(rng, shape=(48, 64)):
    base = np.tile(np.linspace(40, 200, shape[1]), (shape[0], 1))
    return np.clip(base + rng.normal(0, 2, shape), 0, 255).astype(np.uint8)


def _points(rng, n=200):
    return rng.uniform([0.5, -2, 0], [8, 2, 2], (n, 3))


def _kinds(faults):
    return sorted({f.split(":")[0] for f in faults})


def test_good_frames_have_no_faults():
    rng = np.random.default_rng(0)
    mon = FaultMonitor(frame_rate_hz=25.0)
    for i in range(5):
        t = 0.04 * i
        assert mon.check(t, t + 0.01, images={"left": _image(rng), "right": _image(rng)},
                         points=_points(rng)) == []
    assert mon.max_age_s == pytest.approx(0.08)
    assert FaultMonitor(frame_rate_hz=25.0, latency_s=0.1).max_age_s == pytest.approx(0.18)


def test_missing_inputs():
    mon = FaultMonitor(frame_rate_hz=25.0)
    assert _kinds(mon.check(0.0, 0.0)) == ["missing"]
    assert _kinds(mon.check(None, 0.1, points=np.zeros((3, 3)))) == ["missing"]
    assert _kinds(mon.check(0.2, 0.2, images={"left": None})) == ["missing"]
    assert _kinds(mon.check(0.3, 0.3, points=np.zeros((0, 3)))) == ["missing"]


def test_stale_and_future_timestamps():
    rng = np.random.default_rng(1)
    mon = FaultMonitor(frame_rate_hz=25.0)
    faults = mon.check(1.0, 1.0 + 0.081, points=_points(rng))
    assert _kinds(faults) == ["stale"] and "0.081 s old" in faults[0]
    assert mon.check(1.04, 1.04 + 0.079, points=_points(rng)) == []
    assert _kinds(mon.check(2.0, 1.9, points=_points(rng))) == ["implausible"]
    assert _kinds(mon.check(float("nan"), 2.1, points=_points(rng))) == ["implausible"]


def test_timestamps_not_advancing_or_going_backwards():
    rng = np.random.default_rng(2)
    mon = FaultMonitor(frame_rate_hz=25.0, max_age_s=10.0)
    assert mon.check(1.0, 1.0, points=_points(rng)) == []
    assert _kinds(mon.check(1.0, 1.0, points=_points(rng))) == ["frozen"]
    f = mon.check(0.96, 1.0, points=_points(rng))
    assert _kinds(f) == ["implausible"] and "backwards" in f[0]
    mon.reset()
    assert mon.check(0.5, 0.5, points=_points(rng)) == []


def test_frozen_identical_image_or_cloud():
    rng = np.random.default_rng(3)
    mon = FaultMonitor(frame_rate_hz=25.0)
    img, pts = _image(rng), _points(rng)
    assert mon.check(0.0, 0.0, images={"left": img}, points=pts) == []
    f = mon.check(0.04, 0.04, images={"left": img.copy()}, points=_points(rng))
    assert f == ["frozen: image left identical to its previous copy"]
    pts = _points(rng)
    assert mon.check(0.08, 0.08, images={"left": _image(rng)}, points=pts) == []
    f = mon.check(0.12, 0.12, images={"left": _image(rng)}, points=PointCloud(pts, np.zeros(3)))
    assert f == ["frozen: point cloud identical to its previous copy"]


@pytest.mark.parametrize("image, word", [
    (np.zeros((48, 64), np.uint8), "black"),
    (np.full((48, 64), 255, np.uint8), "saturated"),
    (np.full((48, 64), 128, np.uint8), "constant"),
    (np.full((48, 64), 30000, np.uint16), "constant"),
    (np.full((48, 64), np.nan, np.float32), "non-finite"),
    (np.zeros((0, 64), np.uint8), "shape"),
])
def test_implausible_images(image, word):
    f = image_faults(image, name="left")
    assert len(f) == 1 and f[0].startswith("implausible") and word in f[0]


def test_dim_but_real_image_is_fine():
    rng = np.random.default_rng(4)
    dim = np.clip(rng.normal(12, 3, (48, 64)), 0, 255).astype(np.uint8)   # a dim corridor
    assert image_faults(dim) == []
    mostly_black = np.zeros((100, 100), np.uint8)
    mostly_black[:, :5] = 120                                             # 5 % lit
    assert image_faults(mostly_black) == []


def test_implausible_points():
    assert "non-finite" in point_faults(np.array([[1.0, 0.0, np.inf]]))[0]
    assert "beyond 50 m" in point_faults(PointCloud([[60.0, 0, 1]], [0, 0, 0.5]))[0]
    assert "z outside" in point_faults(np.array([[3.0, 0.0, -9.0]]))[0]
    assert "shape" in point_faults(np.zeros((4, 2)))[0]
    assert point_faults(np.zeros((0, 3)), min_points=0) == []
    assert point_faults(np.array([[3.0, 0.0, 1.0]])) == []


def test_accepts_a_stereo_capture():
    rng = np.random.default_rng(5)
    cam = PinholeCamera.from_focal(64, 48, 50.0)
    good = {n: CameraImage(_image(rng), cam, np.eye(4)) for n in ("left", "right")}
    black = {**good, "up": CameraImage(np.zeros((48, 64), np.uint8), cam, np.eye(4))}
    mon = FaultMonitor(frame_rate_hz=25.0)
    cap = StereoCapture(images=black, baseline_lr_m=0.2, baseline_lu_m=0.2, timestamp_s=0.0)
    f = mon.check(cap.timestamp_s, 0.0, images=cap)
    assert len(f) == 1 and "'up' is black" in f[0]


def test_frozen_across_a_dropout_and_a_stuck_double_buffer():
    rng = np.random.default_rng(4)
    mon = FaultMonitor(frame_rate_hz=25.0)
    a, b = _image(rng), _image(rng)
    assert mon.check(0.00, 0.00, images={"left": a}) == []
    assert _kinds(mon.check(0.04, 0.04, points=_points(rng))) == []   # no image this frame
    f = mon.check(0.08, 0.08, images={"left": a.copy()})             # A, dropout, A
    assert f == ["frozen: image left identical to its previous copy"]
    mon.reset()
    assert mon.check(0.00, 0.00, images={"left": a}) == []
    assert mon.check(0.04, 0.04, images={"left": b}) == []
    f = mon.check(0.08, 0.08, images={"left": a.copy()})                          # A, B, A
    assert f == ["frozen: image left identical to its copy 2 frames back"]
    assert _kinds(mon.check(0.12, 0.12, images={"left": b.copy()})) == ["frozen"]  # ..., B


@pytest.mark.parametrize("options", [dict(max_age_s=float("nan")), dict(max_age_s=float("inf")),
                                     dict(max_age_s=-0.1), dict(latency_s=float("inf")),
                                     dict(latency_s=float("nan"))])
def test_limits_that_would_never_call_a_frame_stale_are_refused(options):
    with pytest.raises(ValueError):
        FaultMonitor(frame_rate_hz=25.0, **options)


def test_a_non_finite_origin_is_implausible():
    rng = np.random.default_rng(5)
    far = np.vstack([_points(rng), [[1e6, 0.0, 1.0]]])
    assert _kinds(point_faults(far, origin=np.zeros(3))) == ["implausible"]
    f = point_faults(PointCloud(far, np.full(3, np.nan)))
    assert _kinds(f) == ["implausible"] and "origin" in f[0]


def test_age_faults():
    assert age_faults(1.0, 1.05, max_age_s=0.08, frame_period_s=0.04) == []
    assert _kinds(age_faults(1.0, 1.09, max_age_s=0.08, frame_period_s=0.04)) == ["stale"]
    assert _kinds(age_faults(1.0, 0.95, max_age_s=0.08, frame_period_s=0.04)) == ["implausible"]
    assert _kinds(age_faults(None, 1.0, max_age_s=0.08, frame_period_s=0.04)) == ["missing"]


def test_coverage_faults():
    section = np.zeros((4, 3)) + [6.3, 0.0, 1.0]
    assert coverage_faults(section, None) == []
    assert coverage_faults(section, np.ones(4, bool)) == []
    f = coverage_faults(section, np.array([True, False, False, True]))
    assert _kinds(f) == ["implausible"] and "misses 2 of 4" in f[0] and "x = 6.30 m" in f[0]


# --- a partly covered lens: texture_faults ---------------------------------------------

def _region(fault):
    import re

    m = re.search(r"x (\d+)–(\d+), y (\d+)–(\d+) px", fault)
    x0, x1, y0, y1 = map(int, m.groups())
    return y0, y1, x0, x1


def test_a_textured_rig_view_has_no_texture_fault(lens):
    rng = np.random.default_rng(20)
    assert texture_faults(lens.capture(rng)) == []
    # a region that is flat in the scene is flat in every camera: no fault
    assert texture_faults(lens.capture(rng, flat=(100, 300, 150, 450))) == []


@pytest.mark.parametrize("camera, partners", [("left", "right, up"), ("right", "left"),
                                              ("up", "left")])
def test_a_partly_covered_lens_is_a_fault_naming_the_camera_and_region(lens, camera, partners):
    rng = np.random.default_rng(21)
    cap = lens.capture(rng)
    patch = (180, 300, 240, 400)               # 160 x 120 px: 6 % of the image
    f = texture_faults(lens.covered(cap, camera, patch, rng))
    assert len(f) == 1 and f[0].startswith("implausible")
    assert f"camera {camera!r}" in f[0] and f"where {partners} sees texture" in f[0]
    y0, y1, x0, x1 = _region(f[0])
    # the reported region lies within the patch, to a tile's width
    assert patch[0] - 48 <= y0 <= y1 <= patch[1] + 48 and patch[2] - 48 <= x0 <= x1 <= patch[3] + 48
    assert (y1 - y0) * (x1 - x0) >= 0.5 * 120 * 160
    # a patch smaller than a tile (32 x 32 px) is not caught
    assert texture_faults(lens.covered(cap, camera, (220, 252, 300, 332), rng)) == []


def test_the_partner_is_searched_over_the_disparity_range(lens):
    # a fronto-parallel plane 1.25 m away: 80 px disparity; the scene is flat
    # where Left looks (x 200–300 px) and textured 80 px further in Right
    rng = np.random.default_rng(22)
    cap = lens.capture(rng, disparity_px=80, flat=(150, 350, 200, 300))
    assert texture_faults(cap) == []
    # a grey Left lens there, where the scene is textured, is caught
    near = lens.capture(rng, disparity_px=80)
    f = texture_faults(lens.covered(near, "left", (150, 350, 200, 300), rng))
    assert len(f) == 1 and "camera 'left'" in f[0]


def test_content_nearer_than_the_matchers_range_is_no_covered_lens(lens):
    # a textured plane 0.7 m away (143 px of disparity, a rack beside a
    # narrow aisle) with a blank panel on it: flat in every camera at its
    # true shift, which lies beyond the matchers' 1 m (100 px)
    for seed in (24, 25):
        rng = np.random.default_rng(seed)
        assert texture_faults(lens.capture(rng, disparity_px=143,
                                           flat=(150, 350, 200, 300))) == []
    # ... and a lens covered there is still caught, in every camera
    rng = np.random.default_rng(26)
    near = lens.capture(rng, disparity_px=143)
    for camera in ("left", "right", "up"):
        f = texture_faults(lens.covered(near, camera, (180, 300, 240, 400), rng))
        assert len(f) == 1 and f"camera {camera!r}" in f[0]


def test_frame_image_faults_judge_images_alone_first(lens):
    rng = np.random.default_rng(23)
    cap = lens.capture(rng)
    black = lens.covered(cap, "left", (0, 480, 0, 640), rng, noise=0.0)
    from dataclasses import replace

    black = replace(black, images={**black.images, "left": replace(
        black.images["left"], image=np.zeros((480, 640), np.uint8))})
    f = frame_image_faults(black)
    assert len(f) == 1 and "'left' is black" in f[0]
    assert frame_image_faults(cap) == []
    assert len(frame_image_faults(lens.covered(cap, "up", (100, 300, 200, 500), rng))) == 1


# --- one helper for the images the bumper judges ----------------------------------------

def test_named_images_skip_a_depth_sensors_intensity_image():
    from bumperlab.sensors.base import DepthCapture, ScanCapture

    cam = PinholeCamera.from_focal(64, 48, 50.0)
    img = np.zeros((48, 64), np.uint8)
    depth = DepthCapture(np.ones((48, 64), np.float32), np.zeros((48, 64), np.float32),
                         "amplitude", cam, np.eye(4))
    scan = ScanCapture(np.zeros(3), np.ones(3), np.ones(3), np.eye(4))
    assert named_images(depth) == [] and named_images(scan) == [] and named_images(None) == []
    assert [n for n, _ in named_images({"left": img, "right": None})] == ["left", "right"]
    assert [n for n, _ in named_images([img, img])] == ["image[0]", "image[1]"]
    assert named_images(CameraImage(img, cam, np.eye(4)))[0][1] is img
    with pytest.raises(TypeError):
        named_images(42)


def test_a_tof_frame_under_a_monitor_is_not_stopped_for_its_dark_amplitude():
    # the amplitude image of a TOF is 99 % black by nature (1/r² LED light)
    from bumperlab.sensors.base import DepthCapture

    rng = np.random.default_rng(24)
    cam = PinholeCamera.from_focal(176, 144, 200.0)
    amplitude = np.zeros((144, 176), np.float32)
    amplitude[60:62, 80:82] = 0.3
    mon = FaultMonitor(frame_rate_hz=25.0)
    for i in range(3):
        cap = DepthCapture(np.full((144, 176), 3.0, np.float32), amplitude + 1e-4 * i,
                           "amplitude", cam, np.eye(4), timestamp_s=0.04 * i)
        assert image_faults(cap.intensity, name="amplitude")       # alone: "black"
        assert mon.check(cap.timestamp_s, cap.timestamp_s + 0.01, images=cap,
                         points=_points(rng)) == []
