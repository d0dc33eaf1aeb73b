"""How far a camera rig sees the path's floor (bumperlab.bumper.floor_seen), on synthetic images."""

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter, map_coordinates

from bumperlab.bumper import floor_seen as fs
from bumperlab.bumper.decision import Decision
from bumperlab.bumper.stopping import from_vehicle
from bumperlab.bumper.volume import DetectionVolume
from bumperlab.geometry import PinholeCamera, PointCloud
from bumperlab.scenario import Vehicle
from bumperlab.sensors.base import CameraImage, StereoCapture
from bumperlab.sensors.trinocular import l_shaped_poses

CAMERA = PinholeCamera(width=640, height=480, fx=500.0, fy=500.0, cx=319.5, cy=239.5)
#: The default truck's volume, as the trinocular's nominal timing gives it (stop zone to 6.31 m).
VOLUME = DetectionVolume.from_vehicle(Vehicle(), stop_length_m=from_vehicle(
    Vehicle(), detector_latency_s=0.05, frame_rate_hz=30.0))
#: A floor texture, 2 cm cells over x 0..20 m, y -5..5 m, smoothed over 2 cells.
_TEX = gaussian_filter(np.random.default_rng(7).normal(0.0, 1.0, (1000, 500)), 2.0)
_TEX *= 40.0 / _TEX.std()


def _image(T, *, drop_m=None, plain=False, rng):
    """The grey image a camera at pose T sees of a textured floor z = 0 (with the
    same texture on a lower ground 1.2 m down beyond x = drop_m), with noise."""
    vv, uu = np.mgrid[0:CAMERA.height, 0:CAMERA.width]
    ray = np.stack([(uu - CAMERA.cx) / CAMERA.fx, (vv - CAMERA.cy) / CAMERA.fy,
                    np.ones(uu.shape)], -1) @ T[:3, :3].T
    down = np.maximum(-ray[..., 2], 1e-9)
    t = T[2, 3] / down
    x, y = T[0, 3] + t * ray[..., 0], T[1, 3] + t * ray[..., 1]
    if drop_m is not None:
        low = x > drop_m
        t2 = (T[2, 3] + 1.2) / down
        x = np.where(low, T[0, 3] + t2 * ray[..., 0], x)
        y = np.where(low, T[1, 3] + t2 * ray[..., 1], y)
    tex = 0.0 if plain else map_coordinates(_TEX, [x / 0.02, (y + 5.0) / 0.02], order=1,
                                            mode="nearest")
    img = np.where(ray[..., 2] < 0, 120.0 + tex, 200.0) + rng.normal(0.0, 2.0, uu.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


def _capture(seed=0, **scene):
    rng = np.random.default_rng(seed)
    poses = l_shaped_poses()
    images = {k: CameraImage(_image(T, rng=rng, **scene), CAMERA, T) for k, T in poses.items()}
    return StereoCapture(images, baseline_lr_m=0.2, baseline_lu_m=0.2)


def test_the_noise_area_predicts_the_correlation_of_independent_noise():
    """200 pairs of independent white-noise images through the band-pass: the
    spread of their correlation over n = 40 000 pixels is sqrt(A / n)."""
    rng = np.random.default_rng(0)
    area = fs.noise_area_px()
    assert 3.0 < area < 8.0                      # a few pixels², the filter's spot
    c = []
    for _ in range(200):
        a, b = (fs._bandpass(rng.normal(0.0, 1.0, (240, 240)))[20:-20, 20:-20] for _ in "ab")
        c.append(float((a * b).sum() / np.sqrt((a * a).sum() * (b * b).sum())))
    assert np.std(c) == pytest.approx(np.sqrt(area / 200 ** 2), rel=0.15)


def test_path_floor_pixels_by_band():
    """The default mount (0.9 m, level): the floor at x = 3 m lies 150 px below
    the centre row; the view's bottom edge meets the floor at 1.875 m, so the
    band 1.81-2.31 m is not whole, 2.31-2.81 m is."""
    T = l_shaped_poses()["left"]
    edges = np.array([1.81, 2.31, 2.81, 3.31])
    index, band, whole = fs.path_floor_pixels(CAMERA, T, VOLUME, edges)
    assert whole.tolist() == [False, True, True]
    row, col = np.divmod(index, CAMERA.width)
    at_3m = band[(row == 390) & (col == 320)]
    assert at_3m.tolist() == [2]                 # row 389.5 + ½: x = 2.99 m, band 2.81-3.31
    # the path's y -0.75..0.75 m from Left's y = +0.1 m: u = 319.5 - 500 (y - 0.1) / x,
    # widest at the band's near edge (2.81 m): 203.8..470.7
    cols = col[band == 2]
    assert cols.min() == pytest.approx(204, abs=1) and cols.max() == pytest.approx(470, abs=1)


def test_band_correlations_find_the_shift():
    """A partner that is Left shifted by 3 px along the rows: correlation 1 at +3."""
    rng = np.random.default_rng(1)
    left = fs._bandpass(rng.normal(0.0, 1.0, (60, 80)))
    warped = np.roll(left, 3, axis=1)
    index = np.flatnonzero(np.pad(np.ones((20, 40), bool), ((20, 20), (20, 20))))
    c = fs.band_correlations(left, warped, index, np.zeros(len(index), int), 1,
                             np.arange(-5, 6), horizontal=True)
    assert int(np.argmax(c[0])) - 5 == 3 and c[0].max() == pytest.approx(1.0, abs=1e-6)
    assert abs(c[0, 5]) < 0.2                    # shift 0: another patch of noise


def test_a_textured_floor_is_seen_to_the_end_of_the_stop_zone():
    seen = fs.floor_seen(_capture(), VOLUME)
    assert seen.band_x_m[0] == pytest.approx(2.31, abs=0.01)      # the first whole band
    assert seen.band_x_m[-1] == pytest.approx(VOLUME.stop_end_x_m)
    assert seen.confirmed.all() and seen.seen_to_m == pytest.approx(6.31, abs=0.01)
    assert seen.z.min() > 3 * fs.MIN_Z
    assert fs.floor_unseen_reason(seen, VOLUME) is None


@pytest.mark.parametrize("drop_m, seen_to", [(3.0, 3.31), (3.5, 3.81), (4.6, 4.81)])
def test_a_drop_off_ends_the_floor_seen(drop_m, seen_to):
    """Beyond a dock edge the rows show the lower ground, 1.2 m down: it aligns
    at 0.57 of the floor's disparity, not at the floor's: the floor is seen to
    the far edge of the band holding the edge (bands end at 6.31 m)."""
    seen = fs.floor_seen(_capture(drop_m=drop_m), VOLUME)
    assert seen.seen_to_m == pytest.approx(seen_to, abs=0.01)
    beyond = seen.band_x_m[:-1] >= seen_to - 1e-6
    assert not seen.confirmed[beyond].any()
    reason = fs.floor_unseen_reason(seen, VOLUME)
    assert reason.startswith(f"floor seen only to x ≈ {seen_to:.2f} m of the stop zone "
                             "(to x = 6.31 m)")


def test_a_plain_floor_is_not_seen():
    seen = fs.floor_seen(_capture(plain=True), VOLUME)
    assert not seen.confirmed.any() and seen.seen_to_m == pytest.approx(2.31, abs=0.01)
    assert np.nanmax(np.where(np.isfinite(seen.z), seen.z, np.nan)) < fs.MIN_Z


def test_no_rig_or_no_floor_in_view_is_not_judged():
    assert fs.floor_seen(None, VOLUME) is None
    assert fs.floor_unseen_reason(None, VOLUME) is None
    cap = _capture()
    up = {k: CameraImage(v.image, v.camera, v.T_vehicle_camera @ np.diag([1.0, -1.0, -1.0, 1.0]))
          for k, v in cap.images.items()}                     # turned to look up: no floor
    assert fs.floor_seen(StereoCapture(up, 0.2, 0.2), VOLUME) is None


def _frame(capture):
    from bumperlab.bumper import bumper_decision

    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(2.0, 6.0, 600), rng.uniform(-0.7, 0.7, 600),
                           rng.normal(0.0, 0.005, 600)])
    return bumper_decision(PointCloud(pts, [0.0, 0.1, 0.9]), Vehicle(), detector_latency_s=0.05,
                           frame_rate_hz=30.0, rng=rng, images=capture)[0]


def test_the_bumper_says_slow_where_the_floor_is_not_seen():
    """Through bumper_decision: the same floor points, images of a floor seen to
    the end (CLEAR) and of a dock edge at 3.5 m (SLOW, naming the distance)."""
    assert _frame(_capture()).decision is Decision.CLEAR
    d = _frame(_capture(drop_m=3.5))
    assert d.decision is Decision.SLOW
    assert d.reason.startswith("floor seen only to x ≈ 3.81 m")
