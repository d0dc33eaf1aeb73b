"""Stopping distance, SPEC eq. 2.1."""

import pytest

from bumperlab.bumper.stopping import from_vehicle, sensor_reaction_time, stopping_distance
from bumperlab.scenario import Vehicle


def test_sensor_reaction_time_is_latency_plus_one_frame():
    assert sensor_reaction_time(0.1, 25.0) == pytest.approx(0.14)
    assert sensor_reaction_time(0.0, 10.0) == pytest.approx(0.1)


def test_paper4_agv_matches_hand_computed_formula():
    # 10 km/h, B = 5 m, t1 = 0.1 s + 1/25 s, t2 = 0.1 s, ZM = 0.1 m, F = 0.15 m:
    # 1.1 * (2.7778 * 0.24 + 5) + 0.1 + 0.15 = 6.48333 m
    s = stopping_distance(speed_mps=10 / 3.6, sensor_reaction_s=sensor_reaction_time(0.1, 25.0),
                          truck_reaction_s=0.1, braking_distance_m=5.0)
    assert s == pytest.approx(6.483333, abs=1e-5)


def test_every_term_enters():
    base = dict(speed_mps=3.0, sensor_reaction_s=0.2, truck_reaction_s=0.3,
                braking_distance_m=4.0, measuring_error_m=0.2, foot_clearance_m=0.1,
                wear_factor=1.2)
    assert stopping_distance(**base) == pytest.approx(1.2 * (3.0 * 0.5 + 4.0) + 0.3)
    # standing still: only the braking distance and the margins remain
    assert stopping_distance(**{**base, "speed_mps": 0.0}) == pytest.approx(1.2 * 4.0 + 0.3)


def test_from_vehicle_uses_the_scenario_block():
    v = Vehicle(speed_mps=3.0, braking_distance_m=2.0, truck_reaction_s=0.2,
                measuring_error_m=0.05, foot_clearance_m=0.1)
    s = from_vehicle(v, detector_latency_s=0.05, frame_rate_hz=20.0)
    assert s == pytest.approx(1.1 * (3.0 * (0.05 + 0.05 + 0.2) + 2.0) + 0.15)


@pytest.mark.parametrize("bad", [dict(speed_mps=-1.0), dict(braking_distance_m=float("nan")),
                                 dict(wear_factor=0.9)])
def test_refuses_impossible_inputs(bad):
    args = dict(speed_mps=1.0, sensor_reaction_s=0.1, truck_reaction_s=0.1,
                braking_distance_m=1.0)
    with pytest.raises(ValueError):
        stopping_distance(**{**args, **bad})
    with pytest.raises(ValueError):
        sensor_reaction_time(0.1, 0.0)


def test_detection_frames_add_frame_periods_to_t1_and_s():
    """A detector that needs 3 frames reports 2 frame periods later: at
    15 Hz and 2.78 m/s, S grows by 1.1 x 2.78 x 2 / 15 = 0.4077 m."""
    from types import SimpleNamespace

    from bumperlab.bumper.stopping import from_vehicle, sensor_reaction_time

    assert sensor_reaction_time(0.05, 15.0, detection_frames=3) == pytest.approx(0.25)
    veh = SimpleNamespace(speed_mps=2.78, braking_distance_m=5.0, truck_reaction_s=0.1,
                          measuring_error_m=0.1, foot_clearance_m=0.15)
    one = from_vehicle(veh, detector_latency_s=0.05, frame_rate_hz=15.0)
    three = from_vehicle(veh, detector_latency_s=0.05, frame_rate_hz=15.0, detection_frames=3)
    assert three - one == pytest.approx(1.1 * 2.78 * 2 / 15.0)
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError):
            sensor_reaction_time(0.05, 15.0, detection_frames=bad)
