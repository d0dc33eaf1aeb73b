"""The temporal bumper: phantoms never confirmed, real obstacles within N frames, faults at once."""

import math

import numpy as np
import pytest

from bumperlab.bumper import temporal_grid as grid
from bumperlab.bumper.decision import Decision
from bumperlab.bumper.frame import bumper_decision
from bumperlab.bumper.stopping import from_vehicle
from bumperlab.bumper.temporal import (TemporalFilter, TemporalSettings, free_space,
                                       temporal_decision, temporal_reaction_s,
                                       temporal_stopping_distance)
from bumperlab.bumper.volume import DetectionVolume
from bumperlab.geometry import PointCloud
from bumperlab.scenario import Vehicle
from bumperlab.bumper.settings import BumperSettings, SensorView

RATE_HZ = 15.0
DT = 1.0 / RATE_HZ
SPEED = 1.0                      # m/s: 6.7 cm per frame
LATENCY_S = 0.05
ORIGIN = np.array([0.0, 0.0, 0.9])
SETTINGS = TemporalSettings()
N, M = SETTINGS.confirm_frames, SETTINGS.window_frames
VOLUME = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=4.0)
AGV = Vehicle(speed_mps=SPEED, braking_distance_m=2.0, width_m=1.0, height_m=2.0)


def bar(rng, x, y=0.0, n=150, sigma=0.01):
    """A standing bar's face, vehicle frame, with depth noise along x."""
    return np.column_stack([x + rng.normal(0.0, sigma, n), y + rng.uniform(-0.03, 0.03, n),
                            rng.uniform(0.1, 1.5, n)])


def floor(rng, n=4000):
    return np.column_stack([rng.uniform(0.5, 12.0, n), rng.uniform(-2.0, 2.0, n),
                            rng.normal(0.0, 0.003, n)])


def poses(n, *, speed=SPEED, dist_sigma=0.0, yaw_sigma_deg=0.0, bias=(0.0, 0.0), seed=0):
    """True x along the drive and the odometry poses: a random walk of sigma
    ``dist_sigma`` of each step's length and ``yaw_sigma_deg`` per metre, plus a
    ``bias`` (scale error, yaw drift in degrees per metre)."""
    rng = np.random.default_rng(seed)
    step = speed * DT
    odo, out = np.zeros(3), []
    for _ in range(n):
        out.append(odo.copy())
        d = step * (1.0 + bias[0] + rng.normal(0.0, dist_sigma))
        odo[2] += np.deg2rad(bias[1] * step + rng.normal(0.0, yaw_sigma_deg * step))
        odo[0] += d * np.cos(odo[2])
        odo[1] += d * np.sin(odo[2])
    return np.arange(n) * step, out


def confirmed_frames(clouds, pose_list, settings=SETTINGS, **update):
    """Per frame, how many points of each cloud the filter confirms."""
    f = TemporalFilter(settings)
    return [int(f.update(p, pose, k * DT, volume=VOLUME, origin=ORIGIN, **update)
                .frame_mask.sum()) for k, (p, pose) in enumerate(zip(clouds, pose_list))]


def test_a_phantom_at_a_fixed_distance_from_the_moving_truck_is_never_confirmed():
    """1 m/s, 15 Hz, 90 frames: a phantom bar 1.0 / 1.5 / 3.0 m ahead slides
    through the world; none of its points is ever confirmed (the bar is
    thinner than a cell, the truck crosses a cell in 1.5 frames)."""
    rng = np.random.default_rng(7)
    x_true, odo = poses(90)
    for ahead in (1.0, 1.5, 3.0):
        clouds = [bar(rng, ahead, y=0.1, sigma=0.002 * ahead ** 2) for _ in x_true]
        assert max(confirmed_frames(clouds, odo)) == 0, ahead


@pytest.mark.parametrize("ratio", [0.3, 0.45])
def test_a_phantom_of_repeated_bars_drifting_with_the_truck_is_never_confirmed(ratio):
    """A mismatch of bars at Z lies at ratio x Z (the issue's: 1.0-1.5 m with
    the rig at 3.3 m): the rig from 6 m to 1.5 m at 1 m/s, the phantom comes
    closer at ratio x 1 m/s and drifts forward through the world at the rest;
    never confirmed. The rig's own bar, world-static, is."""
    rng = np.random.default_rng(14)
    x_true, odo = poses(67)
    rig = [6.0 - x for x in x_true]
    phantoms = [bar(rng, ratio * z, y=0.1, sigma=0.002 * (ratio * z) ** 2) for z in rig]
    assert max(confirmed_frames(phantoms, odo)) == 0
    real = [bar(rng, z, y=0.1, sigma=0.002 * z ** 2) for z in rig]
    assert min(confirmed_frames(real, odo)[N + 2:]) >= 100


def test_a_real_static_bar_is_confirmed_in_exactly_n_frames_and_stays():
    """A bar 5 m ahead at the start (static in the world): none of its points
    in the first N - 1 frames, most of them from frame N on, in every frame."""
    rng = np.random.default_rng(8)
    x_true, odo = poses(40)
    counts = confirmed_frames([bar(rng, 5.0 - x) for x in x_true], odo)
    assert counts[:N - 1] == [0] * (N - 1)
    assert min(counts[N - 1:]) >= 100          # of 150


@pytest.mark.parametrize("bias", [(0.0, 0.0), (0.01, 0.1), (-0.01, -0.1)])
def test_odometry_noise_within_its_sigma_keeps_confirmation(bias):
    """1 % of distance and 0.1 deg/m, as a random walk and as a 1-sigma bias:
    the bar 6 m ahead is confirmed from frame N and in every frame after."""
    rng = np.random.default_rng(9)
    x_true, odo = poses(60, dist_sigma=0.01, yaw_sigma_deg=0.1, bias=bias, seed=3)
    counts = confirmed_frames([bar(rng, 6.0 - x) for x in x_true], odo)
    assert counts[:N - 1] == [0] * (N - 1)
    assert min(counts[N - 1:]) >= 100


def test_odometry_far_off_loses_the_bar():
    """The grid needs the odometry: one that says 3 m/s while the truck
    drives at 1 m/s moves the bar away by 13 cm a frame in the grid; never
    confirmed."""
    rng = np.random.default_rng(10)
    x_true, odo = poses(30)
    assert min(confirmed_frames([bar(rng, 5.0 - x) for x in x_true], odo)[N - 1:]) >= 100
    fast = [np.array([3.0 * x, 0.0, 0.0]) for x in x_true]
    assert max(confirmed_frames([bar(rng, 5.0 - x) for x in x_true], fast)) == 0


def test_confirmed_cells_are_held_at_most_m_minus_n_frames():
    """Without free space (no misses), a bar that vanishes is remembered
    (odometry carries its points) for exactly ``hold_frames`` frames."""
    rng = np.random.default_rng(11)
    f = TemporalFilter()
    pose = np.zeros(3)
    for k in range(10):
        f.update(bar(rng, 4.0 - k * 0.05), pose + [0.05 * k, 0, 0], k * DT)
    held = [f.update(np.zeros((0, 3)), [0.05 * k, 0, 0], k * DT)
            for k in range(10, 10 + SETTINGS.hold_frames + 2)]
    assert [c.n_held > 0 for c in held] == [True] * SETTINGS.hold_frames + [False, False]
    x = held[0].points[:, 0]             # the bar at world x = 4.0, seen from x = 0.5
    assert abs(float(np.median(x)) - 3.5) < 0.02


def test_misses_clear_a_cell_the_sensor_sees_free():
    """A bar confirmed 4 m ahead (log-odds at its clamp, 2), then the same bar
    1 m farther: the sensor sees through the old place; with 1.5 per miss
    its cells hold after one miss (0.5) and not after two (-1), while the
    8-frame window alone would hold them 5 frames."""
    rng = np.random.default_rng(12)
    s = TemporalSettings(confirm_frames=3, window_frames=8, miss_log_odds=1.5)
    f = TemporalFilter(s)
    for k in range(6):
        f.update(bar(rng, 4.0), np.zeros(3), k * DT, volume=VOLUME, origin=ORIGIN)
    after = [f.update(bar(rng, 5.0), np.zeros(3), k * DT, volume=VOLUME, origin=ORIGIN)
             for k in (6, 7)]
    assert after[0].n_missed > 100 and after[0].n_held > 100
    assert after[1].n_held == 0
    f2 = TemporalFilter(s)                       # behind a nearer bar: not seen, so held
    for k in range(6):
        f2.update(bar(rng, 4.0), np.zeros(3), k * DT, volume=VOLUME, origin=ORIGIN)
    for k in (6, 7):
        c2 = f2.update(bar(rng, 3.0, n=400), np.zeros(3), k * DT, volume=VOLUME, origin=ORIGIN)
    assert c2.n_held > 100


def frame_pair(cloud, range_m=None, **options):
    return bumper_decision(cloud, AGV, detector_latency_s=LATENCY_S + SETTINGS.processing_s,
                           frame_rate_hz=RATE_HZ, rng=np.random.default_rng(0),
                           settings=BumperSettings(detection_frames=N),
                           view=SensorView(range_m=range_m), **options)


def test_the_frame_volume_has_the_temporal_stopping_distance():
    d, _ = frame_pair(PointCloud(floor(np.random.default_rng(1)), ORIGIN))
    s = temporal_stopping_distance(AGV, SETTINGS, detector_latency_s=LATENCY_S,
                                   frame_rate_hz=RATE_HZ)
    assert d.obstacle_rule.volume.stop_length_m == pytest.approx(s)


def drive_decisions(make_cloud, frames, *, faults_at=(), **options):
    """Single-frame and temporal decisions of a drive at 1 m/s."""
    f = TemporalFilter()
    rng = np.random.default_rng(2)
    x_true, odo = poses(frames)
    single, temporal = [], []
    for k, x in enumerate(x_true):
        pts = make_cloud(rng, k, x)
        cloud = None if k in faults_at else PointCloud(pts, ORIGIN)
        d, obstacles = frame_pair(cloud, **options)
        single.append(d.decision)
        temporal.append(temporal_decision(d, obstacles, None, f, odo[k], k * DT).decision)
    return single, temporal


def test_a_phantom_that_stops_every_single_frame_never_stops_the_temporal_bumper():
    single, temporal = drive_decisions(
        lambda rng, k, x: np.vstack([floor(rng), bar(rng, 1.2, y=0.1)]), 30)
    assert single == [Decision.STOP] * 30
    assert temporal == [Decision.CLEAR] * 30


def test_a_fault_stops_in_the_same_frame_and_a_real_bar_after_n_frames():
    """A real bar 2.5 m ahead at the start (in the stop zone): STOP from frame N (not before); no
    cloud in frames 12 and 20: STOP in those very frames (the filter passes
    faults on), then the bar's STOP again."""
    single, temporal = drive_decisions(
        lambda rng, k, x: np.vstack([floor(rng), bar(rng, 2.5 - x)]), 24, faults_at=(1, 12, 20))
    assert single == [Decision.STOP] * 24
    assert temporal[1] is Decision.STOP                       # the fault, frame 1
    assert temporal[:N] == [Decision.CLEAR, Decision.STOP] + [Decision.CLEAR] * (N - 2)
    assert temporal[N:] == [Decision.STOP] * (24 - N)


def test_other_rules_of_the_frame_pass_at_once():
    """A sensor whose range does not reach the stop zone's end: its CLEAR is
    SLOW in the frame; the temporal decision keeps the SLOW from the first
    frame, with or without a phantom's STOP."""
    single, temporal = drive_decisions(
        lambda rng, k, x: np.vstack([floor(rng), bar(rng, 1.2, y=0.1)]), 8, range_m=1.5)
    assert single == [Decision.STOP] * 8
    assert temporal == [Decision.SLOW] * 8


def test_a_clear_after_an_obstacle_is_delayed_at_most_the_hold_frames():
    """The bar is taken away at frame 15: the single-frame bumper says CLEAR
    at once; the temporal one within ``hold_frames`` more frames."""
    gone = 15
    single, temporal = drive_decisions(
        lambda rng, k, x: np.vstack([floor(rng)] + ([bar(rng, 2.5 - x)] if k < gone else [])),
        gone + M + 2)
    assert single[gone:] == [Decision.CLEAR] * (M + 2)
    assert temporal[gone - 1] is Decision.STOP
    first_clear = temporal.index(Decision.CLEAR, gone)
    assert first_clear - gone <= SETTINGS.hold_frames
    assert temporal[first_clear:] == [Decision.CLEAR] * (len(temporal) - first_clear)


def test_temporal_decision_checks_its_inputs():
    d, obstacles = frame_pair(PointCloud(np.vstack([floor(np.random.default_rng(3)),
                                                    bar(np.random.default_rng(4), 3.0)]), ORIGIN))
    f = TemporalFilter()
    with pytest.raises(ValueError, match="volume differs"):
        temporal_decision(d, obstacles, VOLUME, f, (0, 0, 0), 0.0)
    with pytest.raises(ValueError, match="pass the cloud"):
        temporal_decision(d, obstacles.select(slice(1, None)), None, f, (0, 0, 0), 0.0)
    out = temporal_decision(d, obstacles, d.obstacle_rule.volume, f, (0, 0, 0), 0.0)
    assert out.decision is Decision.CLEAR and "temporal (" in out.reason
    # odometry that cannot place the frame: STOP at once, the filter untouched
    for pose, t in (((0, math.nan, 0), 0.1), ((0, 0, 0), 0.0), ((0, 0, 0), math.inf)):
        bad = temporal_decision(d, obstacles, None, f, pose, t)
        assert bad.decision is Decision.STOP and bad.reason.startswith("sensor fault")
    assert f.frames == 1


def test_the_added_latency_enters_s():
    """N = 3 at 15 Hz, 2 ms processing, at 2.78 m/s: S grows by
    1.1 x 2.78 x (2 / 15 + 0.002) = 0.4138 m over the single-frame S."""
    veh = Vehicle(speed_mps=2.78, braking_distance_m=5.0)
    s3 = TemporalSettings(confirm_frames=3, window_frames=4, processing_s=0.002)
    single = from_vehicle(veh, detector_latency_s=0.1, frame_rate_hz=15.0)
    temporal = temporal_stopping_distance(veh, s3, detector_latency_s=0.1, frame_rate_hz=15.0)
    assert temporal - single == pytest.approx(0.41385, abs=1e-5)
    assert temporal_reaction_s(s3, 15.0) == pytest.approx(0.202)
    assert TemporalFilter(s3).added_reaction_s(15.0) == pytest.approx(2 / 15 + 0.002)
    with pytest.raises(ValueError):
        temporal_reaction_s(s3, 0.0)


@pytest.mark.parametrize("bad", [
    {"cell_m": 0.0}, {"cell_m": math.nan}, {"confirm_frames": 0}, {"confirm_frames": 2.5},
    {"confirm_frames": True}, {"confirm_frames": 5, "window_frames": 4},
    {"confirm_frames": 3, "window_frames": 33}, {"hit_log_odds": -1.0},
    {"miss_log_odds": -0.1}, {"min_log_odds": 0.5}, {"min_log_odds": -float(N)},
    {"min_cell_points": 0}, {"grid_cells": 500}, {"grid_cells": 256},
    {"processing_s": -1.0}, {"max_range_m": math.inf}])
def test_bad_settings_are_value_errors(bad):
    with pytest.raises(ValueError):
        TemporalSettings(**bad)


def test_update_refuses_time_going_back_and_reset_forgets():
    f = TemporalFilter()
    rng = np.random.default_rng(5)
    for k in range(5):
        f.update(bar(rng, 4.0), (0, 0, 0), k * DT)
    assert f.frames == 5
    with pytest.raises(ValueError, match="increase"):
        f.update(bar(rng, 4.0), (0, 0, 0), 3 * DT)
    with pytest.raises(ValueError, match="finite"):
        f.update(bar(rng, 4.0), (0, math.nan, 0), 10.0)
    f.reset()
    assert f.frames == 0
    assert f.update(bar(rng, 4.0), (0, 0, 0), 0.0).frame_mask.sum() == 0
    with pytest.raises(ValueError):
        TemporalFilter({"cell_m": 0.1})
    far = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=13.0)
    with pytest.raises(ValueError, match="max_range_m"):
        f.update(bar(rng, 4.0), (0, 0, 0), 1.0, volume=far)


def test_free_space_keeps_range_and_view_and_fails_safe():
    full = free_space(VOLUME, ORIGIN, cell_m=0.1)
    x = full.samples[:, 0]
    assert x.min() < 0.1 and x.max() > 7.9 and np.all(np.abs(full.samples[:, 1]) <= 0.75)
    near = free_space(VOLUME, ORIGIN, cell_m=0.1, range_m=3.0)
    assert near.samples[:, 0].max() < 3.0 and len(near.samples) < len(full.samples)
    ahead = free_space(VOLUME, ORIGIN, cell_m=0.1, in_view=lambda p: p[:, 0] > 2.0)
    assert ahead.samples[:, 0].min() > 2.0
    assert len(free_space(VOLUME, ORIGIN, cell_m=0.1, in_view=lambda p: "yes").samples) == 0
    assert len(free_space(VOLUME, ORIGIN, cell_m=0.1, range_m=math.nan).samples) == 0


def test_grid_kernels_agree_with_a_plain_reference():
    """hit_cells, miss_cells and held_points on a handful of points, against
    the cell arithmetic done by hand."""
    st = grid.new_state(64)
    nearest = np.empty(grid.BEARING_BINS)
    pts = np.array([[2.05, 0.05, 1.0], [2.06, 0.04, 1.0], [3.55, -0.25, 1.0]])
    band = np.array([0.05, 2.0, 10.0])
    foot = np.array([0.0, 8.0, -0.75, 0.75])
    pose = np.array([1.0, 0.0, 0.0])
    args = (st["key_x"], st["key_y"], st["log_odds"], st["history"], st["last_frame"],
            st["hit_frame"], st["count"], st["count_frame"], st["conf"], st["conf_frame"],
            nearest)
    for frame in range(2):
        conf, world = grid.hit_cells(pts, band, foot, pose, np.zeros(2), frame, 0.1, 64, 2, 3,
                                     2, 1.0, 2.0, np.zeros(0, np.int64), *args)
    assert conf.tolist() == [True, True, False]            # the lone point is no hit
    assert np.allclose(world[:, 0], pts[:, 0] + 1.0)
    assert grid.world_cell(3.05, 0.05, 0.1) == (30, 0)
    slot = 30 * 64 + 0
    assert st["log_odds"][slot] == 2.0 and st["history"][slot] == 3
    bins = grid.bearing_bins(np.array([1.0, 0.0]), np.array([0.0, 1.0]))
    assert bins.tolist() == [360, 540]
    b0 = grid.bearing_bins(np.array([2.05]), np.array([0.05]))[0]
    assert nearest[b0] == pytest.approx(np.hypot(2.05, 0.05), abs=1e-9)
    wide = grid.widen_nearest(np.array([np.inf, 1.0, np.inf, np.inf]))
    assert wide.tolist() == [1.0, 1.0, 1.0, np.inf]
    samples = np.array([[1.05, 0.05], [2.95, 0.05]])     # in front of / behind the hit
    r = np.hypot(samples[:, 0], samples[:, 1])
    b = grid.bearing_bins(samples[:, 0], samples[:, 1])
    missed = grid.miss_cells(samples, r, b, grid.widen_nearest(nearest), 0.1, pose, 2, 0.1, 64,
                             0.6, -1.0, *args[:6])
    assert missed == 1 and st["log_odds"][20 * 64] == pytest.approx(-0.6)
    keep = grid.held_points(np.array([[3.05, 0.05], [9.0, 9.0]]), 2, 0.1, 64, 2, 3,
                            *args[:6])
    assert keep.tolist() == [True, False]
    v, w = grid.gather(pts, world, np.array([False, True, False]))
    assert v.tolist() == [pts[1].tolist()] and w[0].tolist() == [3.06, 0.04, 1.0]


def test_approach_masks_reach_as_far_as_a_walker_comes():
    """1.6 m/s at 15 Hz: 10.7 cm a frame; the cell 1 ahead counts from 1
    frame ago, the cell 3 ahead (20-30 cm) from 2 frames ago, ..., the cell
    7 ahead (60 cm) from 6 frames ago, nothing beyond; speed 0: none."""
    masks = grid.approach_masks(0.1, 7, 1 / 15, 1.6)
    first_age = [int(m & -m).bit_length() - 1 for m in masks]
    assert first_age == [1, 1, 2, 3, 4, 5, 6]
    assert all(int(m) >> 7 == 0 for m in masks)
    assert len(grid.approach_masks(0.1, 7, 1 / 15, 0.0)) == 0
    assert len(grid.approach_masks(0.1, 7, math.inf, 1.6)) == 0


def test_an_obstacle_coming_toward_the_truck_is_confirmed():
    """A person's front (0.4 m wide) walking at 1.5 m/s toward the truck
    driving at 1 m/s: moving in the world, yet confirmed from frame N (the
    hits it left ahead count); with approach_mps = 0 it is lost."""
    rng = np.random.default_rng(13)
    x_true, odo = poses(25)
    fronts = [np.column_stack([7.0 - 2.5 * x + rng.normal(0, 0.01, 200),
                               rng.uniform(-0.2, 0.2, 200), rng.uniform(0.1, 1.8, 200)])
              for x in x_true]
    assert min(confirmed_frames(fronts, odo)[N - 1:]) >= 150
    static_only = TemporalSettings(approach_mps=0.0)
    assert np.mean([c >= 10 for c in confirmed_frames(fronts, odo, static_only)[N:]]) < 0.2


def test_a_person_crossing_the_path_is_confirmed():
    """A person's front (0.4 m wide) 4 m ahead crossing at 1.4 m/s (9 cm a
    frame, its width in 4.3 frames, fewer than N): from frame N on, at least
    a quarter of its points are confirmed (by the hits it left in the two
    cells beside; the decision needs 10); with approach_mps = 0 mostly lost."""
    rng = np.random.default_rng(15)
    x_true, odo = poses(25)
    fronts = [np.column_stack([4.0 - x + rng.normal(0, 0.01, 200),
                               -1.0 + 1.4 * k * DT + rng.uniform(-0.2, 0.2, 200),
                               rng.uniform(0.1, 1.8, 200)]) for k, x in enumerate(x_true)]
    assert min(confirmed_frames(fronts, odo)[N - 1:]) >= 50
    static_only = TemporalSettings(approach_mps=0.0)
    assert np.mean([c >= 10 for c in confirmed_frames(fronts, odo, static_only)[N:]]) < 0.5
