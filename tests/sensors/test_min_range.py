"""Each sensor's minimum range and the distance its range limits apply to (issue 12, item 2)."""

import numpy as np
import pytest

from bumperlab.scenario import KinectConfig, Lidar2dConfig, TofConfig, TrinocularConfig
from bumperlab.sensors import make_sensor


@pytest.mark.parametrize("options, expected", [
    ({}, 1.0),                                        # the matcher's min_distance_m
    ({"min_distance_m": 0.6}, 0.6),
    ({"num_disparities": 16}, 100.0 / 15),            # f·B / 15 px: it searches 0..15 at most
    ({"num_disparities": 16, "pairs": "vertical", "vertical_baseline_m": 0.1}, 50.0 / 15),
])
def test_a_stereo_rig_measures_from_the_nearest_depth_its_matcher_searches(options, expected):
    from bumperlab.stereo.methods import SEARCH_MAX_DISTANCE_M, pair_ranges

    cam = make_sensor("trino", TrinocularConfig(kind="trinocular", **options))
    assert cam.min_range_m == pytest.approx(expected)
    # never nearer than the matcher really searches (pair_ranges: d_min + num − 1 px)
    from types import SimpleNamespace

    fake = SimpleNamespace(images={"left": SimpleNamespace(camera=cam.camera)},
                           baseline_lr_m=cam.baseline_lr_m, baseline_lu_m=cam.baseline_lu_m)
    lr, ul = pair_ranges(fake, min_distance_m=cam.config.min_distance_m,
                         max_distance_m=SEARCH_MAX_DISTANCE_M,
                         num_disparities=cam.config.num_disparities)
    pairs = cam.config.pairs
    used = ([(cam.camera.fx * cam.baseline_lr_m, lr)] if pairs != "vertical" else []) \
        + ([(cam.camera.fy * cam.baseline_lu_m, ul)] if pairs != "horizontal" else [])
    for fb, (d_min, num) in used:
        assert fb / (d_min + num - 1) <= cam.min_range_m + 1e-12


def test_a_stereo_rigs_distance_is_its_depth_along_the_optical_axis():
    cam = make_sensor("trino", TrinocularConfig(kind="trinocular"))
    o = cam.origin()
    pts = o + np.array([[3.0, 0.0, 0.0], [3.0, 1.0, 0.0], [3.0, 0.0, -0.8]])
    np.testing.assert_allclose(cam.distance_m(pts), [3.0, 3.0, 3.0])


@pytest.mark.parametrize("options, expected", [({}, 0.8), ({"near_mode": True}, 0.4),
                                               ({"min_range_m": 1.2}, 1.2)])
def test_a_kinect_measures_from_the_near_end_of_its_depth_range(options, expected):
    kinect = make_sensor("kinect", KinectConfig(kind="kinect", **options))
    assert kinect.min_range_m == expected
    o = kinect.origin()
    np.testing.assert_allclose(kinect.distance_m(o + [[2.0, 1.0, 0.0]]), [2.0])   # depth z


def test_a_tof_measures_from_where_a_white_target_stops_saturating():
    from bumperlab.sensors import tof
    from bumperlab.sensors.tof_demodulation import sample_correlation

    cam = make_sensor("tof", TofConfig(kind="tof"))
    r = cam.min_range_m
    assert r == pytest.approx(0.574, abs=1e-3) and r == cam.saturation_range_m(1.0)
    # the model's own samples: a white target facing the camera, in phase with
    # the first tap (its brightest sample), just nearer and just farther
    rng = np.random.default_rng(0)
    for dist, saturates in ((0.99 * r, True), (1.01 * r, False)):
        signal = np.full(1000, tof.ELECTRONS_PER_IRRADIANCE * tof.LED_IRRADIANCE_1M / dist ** 2)
        _, saturated = sample_correlation(tof.DEMODULATION_CONTRAST * signal + 0j,
                                          signal + tof.DARK_E, rng=rng)
        assert saturated.all() if saturates else not saturated.any()
    o = cam.origin()
    np.testing.assert_allclose(cam.distance_m(o + [[3.0, 4.0, 0.0]]), [5.0])   # along the ray


def test_a_planar_lidar_measures_from_its_window_in_its_plane():
    lidar = make_sensor("lidar", Lidar2dConfig(kind="lidar2d"))
    assert lidar.min_range_m == 0.0
    # level at 0.2 m: the column at (3, 4) is crossed 5 m from the scanner
    np.testing.assert_allclose(lidar.distance_m([[3.0, 4.0, 1.5], [3.0, 4.0, 0.05]]), [5.0, 5.0])
