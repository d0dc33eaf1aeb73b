"""BumperSettings and SensorView: what bumper_decision takes besides the frame."""

import numpy as np
import pytest

from bumperlab.bumper.settings import BumperSettings, SensorView


def test_settings_refuse_impossible_values_and_know_a_planar_scanner():
    for bad in ({"prior_height_m": np.nan}, {"floor_margin_m": -0.01}, {"detection_frames": 0}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            BumperSettings(**bad)
    planar, volume = BumperSettings.for_planar(True), BumperSettings.for_planar(False)
    assert (planar.min_cluster_points, planar.min_cluster_extent_m, planar.min_points) == (2, 0.0, 0)
    assert volume == BumperSettings() and volume.min_points == 100
    assert BumperSettings.for_planar(True, min_points=5).min_points == 5


def test_a_sensor_view_takes_what_the_sensor_measures():
    class Cam:
        max_range_m, min_range_m = 7.5, 0.8

        def in_view(self, p):
            return np.ones(len(p), bool)

        def distance_m(self, p):
            return np.linalg.norm(p, axis=1)

        def scan_plane(self, xy):
            return None

    cam = Cam()
    v = SensorView.of(cam, dense=True)
    assert (v.range_m, v.min_range_m, v.dense) == (7.5, 0.8, True)
    assert v.in_view(np.zeros((3, 3))).all() and v.distance(np.array([[3.0, 4.0, 0.0]]))[0] == 5.0
    assert SensorView().in_view is None and SensorView().range_m is None
