"""Detection volume: B56.5 path width, floor margin to vehicle height, stop and slow zones."""

import numpy as np
import pytest

from bumperlab.bumper.volume import DetectionVolume, Zone


def test_path_width_is_vehicle_width_plus_half_a_metre(vehicle):
    vol = DetectionVolume.from_vehicle(vehicle, stop_length_m=6.0)
    assert vol.path_width_m == pytest.approx(vehicle.width_m + 0.5)
    assert vol.vehicle_height_m == vehicle.height_m


def test_zone_bounds():
    vol = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=6.0,
                          front_x_m=0.5)
    assert vol.slow_length_m == 6.0           # default: another S
    assert vol.stop_end_x_m == 6.5 and vol.slow_end_x_m == 12.5
    pts = np.array([
        [0.4, 0.0, 1.0],    # behind the front
        [0.5, 0.0, 1.0],    # at the front: stop
        [6.5, 0.0, 1.0],    # end of the stop zone
        [6.6, 0.0, 1.0],    # slow
        [12.5, 0.0, 1.0],   # end of the slow zone
        [12.6, 0.0, 1.0],   # beyond
        [3.0, 0.75, 1.0],   # on the path edge (half of 1.5 m)
        [3.0, -0.76, 1.0],  # just outside the path
        [3.0, 0.0, 0.05],   # at the floor margin: outside
        [3.0, 0.0, 0.06],   # above it: stop
        [3.0, 0.0, 2.0],    # at the vehicle height: stop
        [3.0, 0.0, 2.01],   # above the vehicle
    ])
    assert vol.contains(pts).tolist() == [0, 2, 2, 1, 1, 0, 2, 0, 0, 2, 2, 0]
    assert vol.contains(pts).dtype == np.int8
    assert Zone(vol.contains(pts)[3]) is Zone.SLOW


def test_slow_zone_can_be_disabled_or_set():
    pts = np.array([[7.0, 0.0, 1.0], [20.0, 0.0, 1.0]])
    off = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=6.0,
                          slow_length_m=0.0)
    far = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=6.0,
                          slow_length_m=15.0)
    assert off.contains(pts).tolist() == [0, 0]
    assert far.contains(pts).tolist() == [1, 1]


def test_contains_is_vectorised_and_ignores_nan():
    vol = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=6.0)
    rng = np.random.default_rng(1)
    pts = rng.uniform([-1, -2, -0.5], [14, 2, 3], (50_000, 3))
    z = vol.contains(pts)
    inside = (np.abs(pts[:, 1]) <= 0.75) & (pts[:, 2] > 0.05) & (pts[:, 2] <= 2.0)
    assert np.array_equal(z == 2, inside & (pts[:, 0] >= 0) & (pts[:, 0] <= 6))
    assert np.array_equal(z == 1, inside & (pts[:, 0] > 6) & (pts[:, 0] <= 12))
    assert vol.contains(np.array([[np.nan, 0.0, 1.0]])).tolist() == [0]


@pytest.mark.parametrize("bad", [dict(vehicle_width_m=0.0), dict(stop_length_m=-1.0),
                                 dict(floor_margin_m=3.0), dict(slow_length_m=float("inf"))])
def test_refuses_impossible_volumes(bad):
    with pytest.raises(ValueError):
        DetectionVolume(**{**dict(vehicle_width_m=1.0, vehicle_height_m=2.0,
                                  stop_length_m=6.0), **bad})


def test_far_section_spans_the_stop_zones_far_end():
    vol = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=6.0,
                          front_x_m=0.5, center_y_m=0.2)
    s = vol.far_section(floor_height_m=0.1, n=5)
    assert s.shape == (25, 3)
    assert np.all(s[:, 0] == 6.5)
    assert s[:, 1].min() == pytest.approx(-0.55) and s[:, 1].max() == pytest.approx(0.95)
    assert s[:, 2].min() == pytest.approx(0.15) and s[:, 2].max() == pytest.approx(2.1)
