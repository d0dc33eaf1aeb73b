"""The floor's disparity against the mount's prior (bumper/floor_disparity.py).

The rigs are the project's own (``make_sensor``, with ``miscalibration``);
their images are a textured floor rendered analytically from each camera's
true pose, so the planted offset is known: f·tan θ for a Right camera yawed
by θ (2.62 px at 0.3°, f = 500 px).
"""

import cv2
import numpy as np
import pytest

from bumperlab.bumper import floor_disparity as fd
from bumperlab.bumper.decision import Decision
from bumperlab.geometry import PinholeCamera, PointCloud
from bumperlab.scenario import Vehicle, parse_scenario
from bumperlab.sensors import make_sensor
from bumperlab.sensors.base import CameraImage, StereoCapture

#: The floor texture: smooth random greys over x 0–12 m, y ±6 m, 5 mm a texel.
_TEXEL_M = 0.005


def _texture(seed=0):
    rng = np.random.default_rng(seed)
    tex = rng.normal(0.0, 1.0, (2400, 2400)).astype(np.float32)
    tex = cv2.GaussianBlur(tex, (0, 0), 3.0)
    return (128.0 + 40.0 * tex / tex.std()).astype(np.float32)


def _render(camera, T, texture, rng, *, plain=False):
    """The floor z = 0 seen from pose T (above the horizon: a grey wall), σ 2 DN."""
    v, u = np.mgrid[0:camera.height, 0:camera.width].astype(np.float64)
    rays = np.stack([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy,
                     np.ones_like(u)], -1) @ T[:3, :3].T
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = -T[2, 3] / rays[..., 2]
    x, y = T[0, 3] + depth * rays[..., 0], T[1, 3] + depth * rays[..., 1]
    floor = (depth > 0) & (x < 12.0)
    img = np.full(u.shape, 90.0, np.float32)
    if not plain:
        mx = np.where(floor, x / _TEXEL_M, -1).astype(np.float32)
        my = np.where(floor, (y + 6.0) / _TEXEL_M, -1).astype(np.float32)
        img = np.where(floor, cv2.remap(texture, mx, my, cv2.INTER_LINEAR), img)
    else:
        img = np.where(floor, 128.0, img)
    return np.clip(img + rng.normal(0.0, 2.0, img.shape), 0, 255).astype(np.uint8)


def _capture(kind="stereo", miscalibration=(), *, plain=False, seed=0, **mount):
    sc = parse_scenario({"version": 1, "name": "floor", "rig": {"model": "none"},
                         "sensors": [{"kind": kind, "name": "cam", **mount,
                                      "miscalibration": list(miscalibration)}],
                         "ground_truth": "exact"}, source="test")
    sensor = make_sensor("cam", sc.sensors[0])
    rng, tex = np.random.default_rng(seed), _texture(seed)
    images = {name: CameraImage(_render(sensor.camera, sensor.true_poses[name], tex, rng,
                                        plain=plain), sensor.camera, T)
              for name, T in sensor.poses.items()}
    return StereoCapture(images=images, baseline_lr_m=sensor.baseline_lr_m,
                         baseline_lu_m=sensor.baseline_lu_m)


def test_the_floor_homography_takes_a_floor_point_to_where_the_partner_sees_it():
    cap = _capture("trinocular", tilt_deg=4.0, height_m=1.2)
    cam = cap.images["left"].camera
    T_l = cap.images["left"].T_vehicle_camera
    for partner in ("right", "up"):
        T_p = cap.images[partner].T_vehicle_camera
        H = fd.floor_homography(cam, T_l, T_p)
        for X in ([3.0, 0.4, 0.0], [7.5, -1.0, 0.0]):
            px = []
            for T in (T_l, T_p):
                Xc = np.linalg.inv(T) @ np.append(X, 1.0)
                px.append([cam.fx * Xc[0] / Xc[2] + cam.cx, cam.fy * Xc[1] / Xc[2] + cam.cy])
            q = H @ np.append(px[0], 1.0)
            assert q[:2] / q[2] == pytest.approx(px[1], abs=1e-6)
    # a camera not above the floor sees no floor plane to map
    assert fd.floor_homography(cam, np.eye(4), np.eye(4)) is None


def test_tile_shifts_find_a_planted_sub_pixel_shift_and_refuse_a_flat_tile():
    rng = np.random.default_rng(3)
    img = cv2.GaussianBlur(rng.normal(128, 30, (120, 400)).astype(np.float32), (0, 0), 1.5)
    shifted = cv2.warpAffine(img, np.float32([[1, 0, 2.3], [0, 1, 0]]), (400, 120),
                             flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)  # s(u) = img(u + 2.3)
    corners = np.array([[20, 60], [50, 150], [80, 250]])
    got = fd.tile_shifts(img, shifted, corners, horizontal=True)
    # warped[p + s] = left[p]: shifted(u − 2.3) = img(u), s = −2.3
    assert got == pytest.approx([-2.3] * 3, abs=0.1)
    down = cv2.warpAffine(img, np.float32([[1, 0, 0], [0, 1, -1.6]]), (400, 120),
                          flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
    assert fd.tile_shifts(img, down, corners, horizontal=False) == pytest.approx([1.6] * 3,
                                                                                 abs=0.1)
    flat = np.full_like(img, 128.0)
    assert np.isnan(fd.tile_shifts(flat, flat, corners[:1], horizontal=True)).all()


def test_the_robust_offset_is_the_floors_own_not_the_median_of_everything():
    rng = np.random.default_rng(1)
    floor = -2.6 + rng.normal(0.0, 0.15, 30)
    other = rng.uniform(-1.5, 6.0, 40)         # a pallet's face, walls, reflections: spread
    offsets = np.concatenate([floor, other, [np.nan] * 5])
    rows = np.concatenate([np.arange(30) % 4, np.zeros(40), np.zeros(5)])
    off, se, n, nrows = fd.robust_floor_offset(offsets, rows)
    assert off == pytest.approx(-2.6, abs=0.1) and 30 <= n <= 34 and nrows >= 4
    assert 0.01 < se < 0.08                      # 1.25·σ/√n = 0.034 px for the floor's 30
    assert np.median(offsets[np.isfinite(offsets)]) > -1.0       # a plain median: 2 px off
    assert fd.robust_floor_offset([np.nan, np.nan], [0, 1])[2:] == (0, 0)


def test_a_healthy_rigs_floor_lies_where_the_mount_says():
    for kind in ("stereo", "trinocular"):
        floors = fd.floor_disparities(_capture(kind))
        assert [f.pair for f in floors] == ["Left–Right", "Up–Left"][:len(floors)]
        for f in floors:
            assert f.judged and f.vouches and abs(f.offset_px) < 0.2, f
            # 1° of pitch at 0.9 m: f·B·tan 1° / h = 500·0.2·0.01746 / 0.9 = 1.94 px
            assert f.tolerance_px == pytest.approx(1.94, abs=0.02)
        assert fd.floor_faults(floors) == [] and fd.floor_unvouched_reason(floors) is None


@pytest.mark.parametrize("kind, drift, expect", [
    ("stereo", [{"camera": "right", "yaw_deg": 0.3}], {"Left–Right": -2.62}),
    ("stereo", [{"camera": "right", "yaw_deg": -0.3}], {"Left–Right": 2.62}),
    # both pairs drifted in proportion: the pairs agree, the floor does not
    ("trinocular", [{"camera": "right", "yaw_deg": 0.3}, {"camera": "up", "pitch_deg": 0.3}],
     {"Left–Right": -2.62, "Up–Left": -2.62}),
])
def test_a_camera_turned_about_the_epipolar_direction_moves_the_floor(kind, drift, expect):
    floors = fd.floor_disparities(_capture(kind, drift))
    got = {f.pair: f.offset_px for f in floors}
    assert got == pytest.approx(expect, abs=0.35)
    faults = fd.floor_faults(floors)
    assert len(faults) == len(expect)
    assert all(f.startswith("implausible: ") and "floor disparity" in f and " px" in f
               and "calibration" in f for f in faults)
    assert faults[0].startswith("implausible: Left–Right floor disparity")


def test_a_small_turn_within_the_mounts_pitch_tolerance_is_no_fault():
    # 0.15° of yaw: 1.31 px, less than 1° of pitch gives (1.94 px)
    floors = fd.floor_disparities(_capture("stereo", [{"camera": "right", "yaw_deg": 0.15}]))
    assert floors[0].judged and floors[0].offset_px == pytest.approx(-1.31, abs=0.3)
    assert fd.floor_faults(floors) == [] and floors[0].vouches


def test_a_floor_near_the_tolerance_neither_faults_nor_vouches():
    def floor(offset, se, inliers=30, tiles=50, rows=4):
        return fd.FloorDisparity("Left–Right", offset, se, tiles, inliers, rows, 1.94)

    assert floor(-2.0, 0.1).fault and not floor(-2.0, 0.1).vouches
    # −1.80 ± 0.10 px: inside 1.94 px, but 2 standard errors reach 2.00 px
    near = floor(-1.80, 0.10)
    assert near.judged and not near.fault and not near.vouches
    reason = fd.floor_unvouched_reason([near])
    assert "-1.80 ± 0.10 px" in reason and "not by 2 standard errors" in reason
    assert floor(-1.70, 0.10).vouches and fd.floor_unvouched_reason([floor(-1.7, 0.1)]) is None
    # too few tiles, rows, share or too scattered: not judged either way
    for f in (floor(-3.0, 0.1, inliers=11), floor(-3.0, 0.1, rows=2),
              floor(-3.0, 0.1, inliers=12, tiles=60), floor(-3.0, 0.36)):
        assert not f.judged and not f.fault and not f.vouches
    # one pair that vouches is enough (the pairs' agreement is the other check's)
    assert fd.floor_unvouched_reason([floor(0.1, 0.05), floor(0.0, 0.0, inliers=0)]) is None


def test_a_plain_floor_cannot_be_judged_and_a_floor_out_of_view_does_not_apply():
    floors = fd.floor_disparities(_capture("stereo", plain=True))
    assert floors[0].tiles > 20 and not floors[0].judged
    reason = fd.floor_unvouched_reason(floors)
    assert "floor tiles agree" in reason and "cannot vouch" in reason
    # a rig looking up (identity poses: the camera's z is the vehicle's up)
    cam = PinholeCamera.from_focal(640, 480, 500.0)
    img = np.full((480, 640), 128, np.uint8)
    up = StereoCapture(images={k: CameraImage(img, cam, np.eye(4)) for k in ("left", "right")},
                       baseline_lr_m=0.2)
    floors = fd.floor_disparities(up)
    assert [f.tiles for f in floors] == [0] and fd.floor_unvouched_reason(floors) is None
    assert fd.floor_disparities({"left": img}) == [] and fd.floor_disparities(None) == []


def _decide(cap):
    from bumperlab.bumper import bumper_decision

    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(2, 9, 3000), rng.uniform(-2, 2, 3000),
                           rng.normal(0, 0.005, 3000)])        # the floor's points
    return bumper_decision(PointCloud(pts, np.array([0.0, 0.0, 0.9])), Vehicle(),
                           detector_latency_s=0.05, frame_rate_hz=30.0, rng=rng,
                           images=cap)[0]


def test_the_bumper_stops_for_a_floor_off_the_mount_and_slows_for_one_it_cannot_judge():
    assert _decide(_capture("stereo")).decision is Decision.CLEAR
    d = _decide(_capture("stereo", [{"camera": "right", "yaw_deg": 0.3}]))
    assert d.decision is Decision.STOP and "Left–Right floor disparity" in d.reason
    d = _decide(_capture("stereo", plain=True))
    assert d.decision is Decision.SLOW and "does not confirm the depth scale" in d.reason
