"""What a sensor vouches for (issue 12, items 2, 3, 7 and the frame's age at the decision).

Synthetic clouds and callbacks: the sensors' real geometry is in
``tests/sensors/test_min_range.py`` and the scenes in
``tests/cli/test_fail_safe_near.py``.
"""

import doctest

import numpy as np
import pytest

from bumperlab.bumper import Decision, FaultMonitor
from bumperlab.bumper.monitor import coverage_faults
from bumperlab.bumper.stopping import from_vehicle
from bumperlab.bumper.volume import DetectionVolume
from bumperlab.geometry import PointCloud
from bumperlab.scenario import Vehicle

#: The slow truck of the scenes: S = 1.1·(0.1·(0.1 + 0.04 + 0.1) + 0.37) + 0.25 = 0.683 m
#: with the tests' sensor (100 ms latency, 25 Hz).
SLOW = Vehicle(speed_mps=0.1, braking_distance_m=0.37, width_m=1.0, height_m=2.0)


def _camera(half_vfov_deg=25.6, height_m=0.9):
    """A level camera at ``height_m`` (vehicle x = 0), ±half_vfov vertically, ±32.6° across."""
    t = np.tan(np.deg2rad(half_vfov_deg))
    return lambda p: (p[:, 0] > 0) & (np.abs(p[:, 2] - height_m) <= t * p[:, 0]) \
        & (np.abs(p[:, 1]) <= 0.64 * p[:, 0])


def _depth(p):
    return p[:, 0]            # a level camera at x = 0: depth along its axis is x


def _floor(scene, seed=0):
    rng = np.random.default_rng(seed)
    return scene.cloud(scene.floor(rng), scene.wall(rng, x=15.0), origin=(0.0, 0.0, 0.9))


def test_the_slow_truck_stops_within_0_68_m(timing):
    s = from_vehicle(SLOW, detector_latency_s=timing.latency_s, frame_rate_hz=timing.frame_rate_hz)
    assert s == pytest.approx(0.6834, abs=1e-4)


# --- item 2: the three branches --------------------------------------------------

def test_a_stop_zone_ending_nearer_than_the_minimum_range_stops(scene, run):
    # everything in view, but the matcher starts at 1 m: the zone ends at 0.68 m
    pc = _floor(scene)
    d, obstacles = run(pc, vehicle_cfg=SLOW, in_view=lambda p: np.ones(len(p), bool),
                       distance=_depth, min_range_m=1.0)
    assert d.decision is Decision.STOP and len(obstacles) == 0
    assert "does not measure the end of its stop zone (x = 0.68 m)" in d.reason
    assert "25 lie nearer than its minimum range (1.00 m)" in d.reason
    assert "field of view" not in d.reason
    # a sensor measuring from 0.5 m on vouches for it
    d, _ = run(pc, vehicle_cfg=SLOW, in_view=lambda p: np.ones(len(p), bool),
               distance=_depth, min_range_m=0.5)
    assert d.decision is Decision.CLEAR


def test_a_stop_zone_ending_below_the_view_stops(scene, run):
    # ±25.6° at 0.9 m sees the floor margin (0.85 m below) only from 1.78 m on
    d, _ = run(_floor(scene), vehicle_cfg=SLOW, in_view=_camera())
    assert d.decision is Decision.STOP
    assert "outside its field of view" in d.reason and "minimum range" not in d.reason
    assert "at x = 0.68 m" in d.reason


def test_a_stop_zone_ending_in_view_beyond_the_minimum_range_is_clear(scene, run):
    # the default truck: S = 6.48 m, seen whole by the same camera from 1 m on
    d, _ = run(_floor(scene), in_view=_camera(), distance=_depth, min_range_m=1.0,
               sensor_range_m=10.0)
    assert d.decision is Decision.CLEAR, d.reason


def test_the_window_is_two_frame_periods_of_driving_before_the_zones_end(vehicle, timing):
    from bumperlab.bumper.coverage import window_x_m

    s = from_vehicle(vehicle, detector_latency_s=timing.latency_s,
                     frame_rate_hz=timing.frame_rate_hz)
    vol = DetectionVolume.from_vehicle(vehicle, stop_length_m=s)
    xs = window_x_m(vol, np.inf, speed_mps=2.78, frame_rate_hz=25.0)
    # δ = 2 · 2.78 m/s / 25 Hz = 0.2224 m before x_e = S = 6.4839 m
    np.testing.assert_allclose(xs, 6.48392 - 0.2224 * np.array([1, 2 / 3, 1 / 3, 0]), atol=1e-4)
    # the range ends first: x_e = origin x + range = 4 m
    np.testing.assert_allclose(window_x_m(vol, 4.0, speed_mps=2.78, frame_rate_hz=25.0)[[0, -1]],
                               [3.7776, 4.0], atol=1e-4)
    # a standing truck: the zone's end alone; a window never reaches behind the front
    assert np.all(window_x_m(vol, np.inf, speed_mps=0.0, frame_rate_hz=25.0) == s)
    np.testing.assert_allclose(window_x_m(vol, 0.1, speed_mps=2.78, frame_rate_hz=25.0),
                               [0.0, 0.1 / 3, 0.2 / 3, 0.1])


@pytest.mark.parametrize("seen_from_x, decision", [(6.27, Decision.STOP), (6.26, Decision.CLEAR)])
def test_the_whole_window_must_be_measured(scene, run, seen_from_x, decision):
    # the window's near end is 6.2615 m: a view that starts after it misses it
    d, _ = run(_floor(scene), in_view=lambda p: p[:, 0] >= seen_from_x)
    assert d.decision is decision, d.reason


def test_a_range_short_of_the_zone_still_slows_and_a_nan_range_too(scene, run):
    pc = _floor(scene)
    d, _ = run(pc, in_view=_camera(), distance=_depth, min_range_m=0.8, sensor_range_m=4.0)
    assert d.decision is Decision.SLOW and "sensor range 4.00 m does not reach" in d.reason
    d, _ = run(pc, in_view=_camera(), sensor_range_m=float("nan"))
    assert d.decision is Decision.SLOW and "cannot vouch" in d.reason


def test_a_min_range_without_a_distance_is_an_api_error(scene, run):
    with pytest.raises(ValueError, match="distance"):
        run(_floor(scene), in_view=_camera(), min_range_m=1.0)
    with pytest.raises(ValueError, match="min_range_m"):
        run(_floor(scene), in_view=_camera(), distance=_depth, min_range_m=float("nan"))


# --- item 7: the callbacks' results are checked ------------------------------------

@pytest.mark.parametrize("bad", [
    lambda p: [],                                   # nothing
    lambda p: np.ones(len(p) - 1, bool),            # one short
    lambda p: np.full(len(p), np.nan),              # NaN (np.asarray(nan, bool) is True)
    lambda p: np.ones(len(p)),                      # numbers, not bools
    lambda p: None,                                 # no answer
    lambda p: np.ones((len(p), 1), bool),           # wrong shape
], ids=["empty", "short", "nan", "float", "none", "2d"])
def test_an_implausible_field_of_view_result_stops(scene, run, bad):
    d, _ = run(_floor(scene), in_view=bad)
    assert d.decision is Decision.STOP and "implausible: the field-of-view callback" in d.reason


@pytest.mark.parametrize("bad", [lambda p: np.full(len(p), np.nan), lambda p: p[:-1, 0],
                                 lambda p: None], ids=["nan", "short", "none"])
def test_an_implausible_distance_result_stops(scene, run, bad):
    d, _ = run(_floor(scene), in_view=_camera(), distance=bad, min_range_m=1.0)
    assert d.decision is Decision.STOP and "implausible: the distance callback" in d.reason


def test_the_monitors_coverage_check_refuses_a_wrong_result():
    section = np.zeros((4, 3))
    for bad in ([], [True] * 3, np.full(4, np.nan)):
        f = coverage_faults(section, bad)
        assert len(f) == 1 and f[0].startswith("implausible: the field-of-view callback")
    assert coverage_faults(section, np.ones(4, bool)) == []


def test_no_cloud_under_a_monitor_stops_instead_of_raising(run, timing):
    ok = (np.arange(48 * 64) % 251).astype(np.uint8).reshape(48, 64)
    for images in ({"left": ok}, None):
        mon = FaultMonitor(frame_rate_hz=timing.frame_rate_hz, latency_s=timing.latency_s)
        d, obstacles = run(None, monitor=mon, images=images, timestamp_s=0.0, now_s=0.05)
        assert d.decision is Decision.STOP and "missing: no point cloud" in d.reason
        assert len(obstacles) == 0
    d, _ = run(None, images={"left": ok})
    assert d.decision is Decision.STOP and "missing: no point cloud" in d.reason


# --- item 3: one too-few-points rule -------------------------------------------------

@pytest.mark.parametrize("n", [1, 5])
def test_a_few_points_stop_with_and_without_a_monitor(run, timing, n):
    pts = np.column_stack([np.linspace(3.0, 3.4, n), np.zeros(n), np.full(n, 0.5)])
    pc = PointCloud(pts, [0.0, 0.0, 0.9])
    d, _ = run(pc)
    assert d.decision is Decision.STOP and f"{n} point(s), at least 100 expected" in d.reason
    mon = FaultMonitor(frame_rate_hz=timing.frame_rate_hz, latency_s=timing.latency_s)
    d, _ = run(pc, monitor=mon, timestamp_s=0.0, now_s=0.05)
    assert d.decision is Decision.STOP and f"{n} point(s), at least 100 expected" in d.reason
    assert d.reason.count("point(s), at least") == 1          # one rule, one message


def test_a_planar_lidar_seeing_nothing_is_no_fault_under_a_monitor(run, timing):
    empty = PointCloud(np.zeros((0, 3)), [0.0, 0.0, 0.2])
    mon = FaultMonitor(frame_rate_hz=timing.frame_rate_hz, latency_s=timing.latency_s)
    d, _ = run(empty, monitor=mon, timestamp_s=0.0, now_s=0.05, min_points=0)
    assert d.decision is Decision.CLEAR, d.reason


# --- the frame's age at the decision --------------------------------------------------

class _Clock:
    """A fake clock; the clustering (the work) advances it by ``work_s``."""

    def __init__(self, start_s, work_s):
        self.t, self.work_s = start_s, work_s

    def __call__(self):
        return self.t


def _slow_work(monkeypatch, clock):
    import bumperlab.bumper.frame as bp

    decide = bp.decide

    def decide_and_wait(*args, **kwargs):
        clock.t += clock.work_s
        return decide(*args, **kwargs)
    monkeypatch.setattr(bp, "decide", decide_and_wait)


@pytest.mark.parametrize("with_monitor", [False, True])
def test_a_frame_decided_1_7_s_late_is_stale(scene, run, timing, monkeypatch, with_monitor):
    clock = _Clock(100.01, 1.7)           # fresh when the work begins: 10 ms old
    _slow_work(monkeypatch, clock)
    mon = FaultMonitor(frame_rate_hz=timing.frame_rate_hz, latency_s=timing.latency_s) \
        if with_monitor else None
    d, obstacles = run(_floor(scene), timestamp_s=100.0, clock=clock, monitor=mon)
    assert d.decision is Decision.STOP and len(obstacles) == 0
    assert "stale: at the decision the frame is 1.710 s old, more than the 0.100 s latency" \
        in d.reason and "t1 = 0.140 s" in d.reason


@pytest.mark.parametrize("with_monitor", [False, True])
def test_a_prompt_decision_is_not_stale(scene, run, timing, monkeypatch, with_monitor):
    clock = _Clock(100.01, 0.05)          # decided 60 ms after the exposure (budget 100 ms)
    _slow_work(monkeypatch, clock)
    mon = FaultMonitor(frame_rate_hz=timing.frame_rate_hz, latency_s=timing.latency_s) \
        if with_monitor else None
    d, _ = run(_floor(scene), timestamp_s=100.0, clock=clock, monitor=mon)
    assert d.decision is Decision.CLEAR, d.reason


def test_a_clock_without_a_timestamp_stops(scene, run):
    d, _ = run(_floor(scene), clock=lambda: 5.0)
    assert d.decision is Decision.STOP and "no frame timestamp" in d.reason


def test_the_simulated_clock_is_the_capture_time_plus_the_nominal_latency():
    # detect_sensor decides as if exactly on time, on any machine
    from bumperlab.bumper.freshness import decision_age_faults

    for stamp in (0.0, 0.1, 12345.678):
        assert decision_age_faults(stamp, stamp + 0.05, latency_s=0.05, frame_rate_hz=30.0) == []
    assert decision_age_faults(1.0, 1.06, latency_s=0.05, frame_rate_hz=30.0)[0].startswith(
        "stale:")


def test_docstring_examples():
    from bumperlab.bumper import freshness

    result = doctest.testmod(freshness)
    assert result.attempted == 2 and result.failed == 0


def test_floor_returns_at_the_stop_zone_end_count_only_floor_in_the_path_from_there_on():
    from bumperlab.bumper.coverage import END_BAND_M, floor_returns_at_end
    from bumperlab.bumper.volume import DetectionVolume

    vol = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=6.0)
    end = vol.stop_end_x_m
    x = np.linspace(0.5, 9.0, 86)
    floor = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    far = int(np.count_nonzero(x >= end - END_BAND_M))
    assert floor_returns_at_end(floor, vol) == far > 0
    assert floor_returns_at_end(floor + [0, 2.0, 0], vol) == 0          # beside the path
    assert floor_returns_at_end(floor + [0, 0, 0.3], vol) == 0          # not on the floor
    assert floor_returns_at_end(floor[x < end - 1.0], vol) == 0         # floor seen short of it
    assert floor_returns_at_end(floor + [0, 0, 0.3], vol, floor_height_m=0.3) == far
