"""The whole chain on synthetic scenes: floor + objects -> stop / slow / clear."""

import numpy as np
import pytest

from bumperlab.bumper import Decision, FaultMonitor
from bumperlab.bumper.stopping import from_vehicle
from bumperlab.geometry import PointCloud
from bumperlab.scenario import Vehicle


def test_stopping_distance_of_the_test_agv(vehicle, timing):
    # 1.1 * (2.78 * (0.1 + 0.04 + 0.1) + 5) + 0.1 + 0.15
    s = from_vehicle(vehicle, detector_latency_s=timing.latency_s,
                     frame_rate_hz=timing.frame_rate_hz)
    assert s == pytest.approx(6.48392, abs=1e-5)


def test_rig_box_and_standing_cylinder_at_4m_stop(scene, run):
    rng = np.random.default_rng(10)
    pc = scene.cloud(scene.floor(rng), scene.box(rng, x=(4.0, 4.3), y=(-0.3, 0.3)),
                     scene.cylinder(rng, centre=(4.5, 0.5)), scene.wall(rng))
    d, obstacles = run(pc)
    assert d.decision is Decision.STOP
    assert d.nearest_obstacle_m == pytest.approx(4.0, abs=0.02)
    assert d.to_dict()["decision"] == "stop"
    assert np.count_nonzero(np.abs(obstacles.points[:, 2]) < 0.03) < 0.01 * 20000


def test_standing_human_cylinder_alone_stops(scene, run):
    rng = np.random.default_rng(11)
    d, _ = run(scene.cloud(scene.floor(rng), scene.cylinder(rng, n=60, centre=(3.0, -0.2))))
    assert d.decision is Decision.STOP and d.nearest_obstacle_m == pytest.approx(2.965, abs=0.01)


@pytest.mark.parametrize("pitch_deg", [0.0, 0.8])
def test_floor_and_far_wall_only_is_clear(scene, run, pitch_deg):
    # a 0.8° floor is 0.2 m above z = 0 at 14 m: only the floor fit keeps it from stopping
    rng = np.random.default_rng(12)
    d, _ = run(scene.cloud(scene.floor(rng, pitch_deg=pitch_deg, offset_m=0.02),
                           scene.wall(rng, x=15.0)))
    assert d.decision is Decision.CLEAR and d.nearest_obstacle_m is None


def test_a_floor_tilted_beyond_the_mounts_tolerance_is_not_clear(scene, run):
    # 2° is twice MAX_TILT_DEG: the mount (or the floor) is not what the
    # calibration says; the floor ahead rises into the volume (decision 003)
    rng = np.random.default_rng(12)
    d, _ = run(scene.cloud(scene.floor(rng, pitch_deg=2.0, offset_m=0.03),
                           scene.wall(rng, x=15.0)))
    assert d.decision is not Decision.CLEAR


def test_object_beyond_s_in_slow_zone_slows(scene, run):
    rng = np.random.default_rng(13)
    d, _ = run(scene.cloud(scene.floor(rng), scene.box(rng, x=(9.0, 9.3)), scene.wall(rng)))
    assert d.decision is Decision.SLOW
    assert d.nearest_obstacle_m == pytest.approx(9.0, abs=0.02)


def test_object_outside_the_path_width_is_clear(scene, run):
    rng = np.random.default_rng(14)
    # path half-width 0.75 m: a box from y = 0.85 to 1.4 m at 4 m is beside the path
    d, _ = run(scene.cloud(scene.floor(rng), scene.box(rng, x=(4.0, 4.3), y=(0.85, 1.4))))
    assert d.decision is Decision.CLEAR


@pytest.mark.parametrize("seed", range(20))
def test_thin_hanging_cable_of_30_points_at_4m_stops(scene, run, seed):
    rng = np.random.default_rng(100 + seed)
    d, _ = run(scene.cloud(scene.floor(rng), scene.cable(rng, n=30, x=4.0)), seed=seed)
    assert d.decision is Decision.STOP
    assert d.nearest_obstacle_m == pytest.approx(4.0, abs=0.2)


@pytest.mark.parametrize("seed", range(10))
def test_sparse_cable_of_20_points_at_5m_stops(scene, run, seed):
    # 20 points over 1 m at 5 m, stereo depth noise σ = 6 cm along x
    rng = np.random.default_rng(200 + seed)
    cable = scene.cable(rng, n=20, x=5.0, z=(0.8, 1.8), sigma_x=0.06)
    d, _ = run(scene.cloud(scene.floor(rng), cable), seed=seed)
    assert d.decision is Decision.STOP


def test_three_isolated_noise_points_are_clear(scene, run):
    rng = np.random.default_rng(15)
    noise = np.array([[2.0, 0.1, 0.8], [3.5, -0.4, 1.2], [5.0, 0.3, 0.3]])
    d, _ = run(scene.cloud(scene.floor(rng), noise))
    assert d.decision is Decision.CLEAR and "3 point(s) dropped" in d.reason


def test_faulty_inputs_stop(scene, run):
    rng = np.random.default_rng(16)
    floor = scene.floor(rng)
    assert run(None)[0].decision is Decision.STOP
    bad = floor.copy()
    bad[5] = np.nan
    d, obstacles = run(scene.cloud(bad))
    assert d.decision is Decision.STOP and "non-finite" in d.reason and len(obstacles) == 0
    far = np.vstack([floor, [[1e6, 0.0, 1.0]]])
    assert run(scene.cloud(far))[0].decision is Decision.STOP


def test_monitor_in_the_pipeline(scene, run, timing):
    rng = np.random.default_rng(17)
    mon = FaultMonitor(frame_rate_hz=timing.frame_rate_hz, latency_s=timing.latency_s)
    frames = [scene.cloud(scene.floor(rng, n=5000)) for _ in range(3)]
    lat = timing.latency_s
    d0, _ = run(frames[0], monitor=mon, timestamp_s=0.0, now_s=lat)
    d1, _ = run(frames[1], monitor=mon, timestamp_s=0.04, now_s=0.04 + lat)
    assert d0.decision is d1.decision is Decision.CLEAR
    # the same cloud again, new timestamp: frozen
    assert run(frames[1], monitor=mon, timestamp_s=0.08, now_s=0.08 + lat)[0].decision \
        is Decision.STOP
    # a monitor without the clock cannot judge the frame's age
    d, _ = run(scene.cloud(scene.floor(rng, n=5000)), monitor=mon, timestamp_s=0.10)
    assert d.decision is Decision.STOP and "no clock" in d.reason
    # a good frame but decided 1 s after capture: stale
    d, _ = run(frames[2], monitor=mon, timestamp_s=0.12, now_s=1.12)
    assert d.decision is Decision.STOP and "stale" in d.reason
    # no timestamp with a monitor: missing
    assert run(frames[2], monitor=mon)[0].decision is Decision.STOP
    # a black image beside a good cloud
    d, _ = run(scene.cloud(scene.floor(rng, n=5000)), monitor=mon, timestamp_s=0.20,
               now_s=0.20 + lat, images={"left": np.zeros((48, 64), np.uint8)})
    assert d.decision is Decision.STOP and "black" in d.reason


def test_planar_lidar_needs_its_own_thresholds(run):
    # a 2D lidar 0.2 m up, 0.5° steps: a 70 mm leg at 4 m is 2 beams, no floor in view
    ang = np.deg2rad(np.arange(-0.5, 1.0, 0.5))
    leg = np.column_stack([4.0 * np.cos(ang), 4.0 * np.sin(ang), np.full(3, 0.2)])
    pc = PointCloud(leg, [0.0, 0.0, 0.2])
    # 3 points: a blind 3D sensor (it sees at least the floor), but a planar lidar
    d, _ = run(pc)
    assert d.decision is Decision.STOP and "3 point(s), at least 100" in d.reason
    assert run(pc, min_points=0)[0].decision is Decision.CLEAR   # 3 points < 10: noise
    d, _ = run(pc, min_points=0, min_cluster_points=2)
    assert d.decision is Decision.STOP and d.nearest_obstacle_m == pytest.approx(3.9998, abs=1e-3)
    empty = PointCloud(np.zeros((0, 3)), [0.0, 0.0, 0.2])
    assert run(empty)[0].decision is Decision.STOP               # a blind 3D sensor
    assert run(empty, min_points=0)[0].decision is Decision.CLEAR


def test_a_sensor_that_cannot_see_to_the_end_of_the_stop_zone_slows(scene, run):
    rng = np.random.default_rng(30)
    pc = scene.cloud(scene.floor(rng), scene.wall(rng, x=15.0))
    d, _ = run(pc, sensor_range_m=4.0)  # a Kinect's 4 m against S ≈ 6.5 m
    assert d.decision is Decision.SLOW and "cannot vouch" in d.reason
    d, _ = run(pc, sensor_range_m=10.0)
    assert d.decision is Decision.CLEAR


@pytest.mark.parametrize("value", [0, 255])
def test_black_or_saturated_image_stops_without_a_monitor(scene, run, value):
    rng = np.random.default_rng(31)
    pc = scene.cloud(scene.floor(rng), scene.wall(rng, x=15.0))
    d, _ = run(pc, images={"left": np.full((48, 64), value, np.uint8)})
    assert d.decision is Decision.STOP
    ok = (np.arange(48 * 64) % 251).astype(np.uint8).reshape(48, 64)
    assert run(pc, images={"left": ok})[0].decision is Decision.CLEAR


def test_a_depth_sensors_dark_intensity_image_is_no_fault(scene, run):
    from bumperlab.geometry import PinholeCamera
    from bumperlab.sensors.base import DepthCapture

    rng = np.random.default_rng(32)
    pc = scene.cloud(scene.floor(rng), scene.wall(rng, x=15.0))
    dark_amplitude = DepthCapture(np.ones((4, 4), np.float32), np.zeros((4, 4), np.float32),
                                  "amplitude", PinholeCamera.from_focal(4, 4, 2.0), np.eye(4))
    assert run(pc, images=dark_amplitude)[0].decision is Decision.CLEAR


def test_a_floor_far_below_the_expected_one_stops(scene, run):
    rng = np.random.default_rng(40)
    # the mount is 1 m off: the floor lies 1 m below where the truck believes
    low = scene.cloud(scene.floor(rng, offset_m=-1.0), scene.box(rng, z=(-1.0, -0.4)))
    d, obstacles = run(low)
    assert d.decision is Decision.STOP and "mount" in d.reason and len(obstacles) == 0
    # a floor found where expected: what lies below it is its reflection, dropped
    glossy = scene.cloud(scene.floor(rng), scene.box(rng, z=(-0.6, -0.2)))
    assert run(glossy)[0].decision is Decision.CLEAR
    with pytest.raises(ValueError):
        run(glossy, prior_height_m=float("nan"))


def test_stale_without_a_monitor_and_an_unknown_range(scene, run, timing):
    rng = np.random.default_rng(41)
    pc = scene.cloud(scene.floor(rng), scene.wall(rng, x=15.0))
    assert run(pc, timestamp_s=0.0, now_s=timing.latency_s)[0].decision is Decision.CLEAR
    d, _ = run(pc, timestamp_s=0.0, now_s=100.0)
    assert d.decision is Decision.STOP and "stale" in d.reason
    d, _ = run(pc, sensor_range_m=float("nan"))
    assert d.decision is Decision.SLOW and "cannot vouch" in d.reason


def test_a_sensor_that_does_not_see_the_path_stops(scene, run):
    rng = np.random.default_rng(42)
    pc = scene.cloud(scene.floor(rng), scene.wall(rng, x=15.0))
    assert run(pc, in_view=lambda p: np.ones(len(p), bool))[0].decision is Decision.CLEAR
    # a callback that answers nothing vouches for nothing (it passed until issue 12)
    d, _ = run(pc, in_view=lambda p: None)
    assert d.decision is Decision.STOP and "returned None" in d.reason
    d, obstacles = run(pc, in_view=lambda p: p[:, 2] < 1.0)   # the volume's top out of view
    assert d.decision is Decision.STOP and "cannot vouch" in d.reason and len(obstacles) == 0


def test_a_short_stop_zone_below_the_cameras_view_stops(scene, run):
    # a slow truck: S = 0.93 m, whose 2 m tall cross-section a ±20° camera at
    # 0.9 m sees only in part there; it saw all of it from 3.0 m on, which
    # passed until issue 12 (the stop zone's end is what it must measure)
    from bumperlab.scenario import Vehicle

    slow = Vehicle(speed_mps=0.5, braking_distance_m=0.5, width_m=1.0, height_m=2.0)
    half_fov = np.tan(np.deg2rad(20.0))

    def camera(p):   # level at 0.9 m, ±20° vertically, ±30° horizontally
        return (np.abs(p[:, 2] - 0.9) <= half_fov * p[:, 0]) & (np.abs(p[:, 1]) <= 0.58 * p[:, 0])

    rng = np.random.default_rng(43)
    pc = scene.cloud(scene.floor(rng), scene.wall(rng, x=15.0))
    for reach in (7.5, 2.5):
        d, _ = run(pc, vehicle_cfg=slow, in_view=camera, sensor_range_m=reach)
        assert d.decision is Decision.STOP and "x = 0.89..0.93 m" in d.reason
        assert "outside its field of view" in d.reason


def test_the_range_is_measured_from_the_sensor_to_the_stop_zones_end(scene, run):
    rng = np.random.default_rng(44)
    pc = scene.cloud(scene.floor(rng), scene.wall(rng, x=15.0), origin=(0.0, 0.0, 0.9))
    # S ≈ 6.5 m from the front at x = 1 m: the zone ends 7.5 m from the sensor
    d, _ = run(pc, sensor_range_m=7.0, front_x_m=1.0)
    assert d.decision is Decision.SLOW and "cannot vouch" in d.reason
    assert run(pc, sensor_range_m=8.0, front_x_m=1.0)[0].decision is Decision.CLEAR


def test_the_cross_section_must_be_seen_at_the_stop_zones_end(scene, run):
    # a camera 1.5 m up, tilted 18° down, ±21.5° vertically (the Kinect on the
    # thesis' Paper III mount): its top ray rises 3.5°, so it sees the top of a
    # 2 m path only from 8.2 m on, beyond the stop zone's end (6.48 m): what
    # hangs at the top of the path at the zone's end is never seen as the
    # truck drives towards it (a 10 m range passed until issue 12)
    rng = np.random.default_rng(45)
    pc = scene.cloud(scene.floor(rng), scene.wall(rng, x=15.0), origin=(0.0, 0.0, 1.5))
    top, bottom = np.tan(np.deg2rad(-18.0 + 21.5)), np.tan(np.deg2rad(18.0 + 21.5))

    def camera(p):
        dz = p[:, 2] - 1.5
        return (dz <= top * p[:, 0]) & (dz >= -bottom * p[:, 0]) & (np.abs(p[:, 1]) <= p[:, 0])

    def level(p):
        dz = p[:, 2] - 1.5
        return (np.abs(dz) <= np.tan(np.deg2rad(21.5)) * p[:, 0]) & (np.abs(p[:, 1]) <= p[:, 0])

    for reach in (10.0, 4.0):
        d, _ = run(pc, in_view=camera, sensor_range_m=reach)
        assert d.decision is Decision.STOP and "outside its field of view" in d.reason
    assert run(pc, in_view=level, sensor_range_m=10.0)[0].decision is Decision.CLEAR


# --- a partly covered lens -------------------------------------------------------------

def test_a_partly_covered_lens_stops_with_and_without_a_monitor(scene, run, timing, lens):
    rng = np.random.default_rng(50)
    pc = scene.cloud(scene.floor(rng), scene.wall(rng, x=15.0))
    cap = lens.capture(rng)
    assert run(pc, images=cap)[0].decision is Decision.CLEAR
    covered = lens.covered(cap, "left", (120, 360, 160, 480), rng)     # the centre 25 %
    d, obstacles = run(pc, images=covered)
    assert d.decision is Decision.STOP and "camera 'left'" in d.reason and len(obstacles) == 0
    mon = FaultMonitor(frame_rate_hz=timing.frame_rate_hz, latency_s=timing.latency_s)
    d, _ = run(pc, monitor=mon, timestamp_s=0.0, now_s=timing.latency_s, images=covered)
    assert d.decision is Decision.STOP and "covered or smudged" in d.reason


def test_a_rendered_left_lens_covered_over_its_centre_is_a_fault():
    # the reviewer's case: paper4 rig 4 m ahead in the open hall; with the
    # centre half (each side) of the Left image a uniform grey the matcher
    # finds ~700 points, none on the rig, and said CLEAR
    from dataclasses import replace

    from bumperlab.bumper.image_checks import texture_faults
    from bumperlab.pipeline import build, capture_all
    from bumperlab.scenario import parse_scenario

    sc = parse_scenario({"version": 1, "name": "cover", "environment": {"preset": "open-hall"},
                         "rig": {"model": "paper4", "distance_m": 4.0},
                         "sensors": [{"kind": "trinocular"}], "ground_truth": "exact"},
                        source="test")
    cap = capture_all(build(sc))["trinocular"].capture
    assert texture_faults(cap) == []
    for side in (0.25, 0.5, 0.7):          # share of each side of the image
        left = cap.images["left"].image.copy()
        h, w = left.shape
        y0, x0 = int(h * (1 - side) / 2), int(w * (1 - side) / 2)
        left[y0:h - y0, x0:w - x0] = int(np.median(left))
        f = texture_faults(replace(cap, images={**cap.images, "left": replace(
            cap.images["left"], image=left)}))
        assert len(f) == 1 and "camera 'left'" in f[0], side


# --- a planar lidar vouches for its plane only -----------------------------------------

def _lidar(**mount):
    from bumperlab.scenario import Lidar2dConfig
    from bumperlab.sensors.lidar2d import Lidar2D

    return Lidar2D("lms", Lidar2dConfig(kind="lidar2d", **mount))


def _empty_scan(lidar):
    return PointCloud(np.zeros((0, 3)), lidar.origin())


@pytest.mark.parametrize("mount, decision, words", [
    ({"mount_height_m": 0.12}, Decision.CLEAR, "no cluster"),
    ({"mount_height_m": 0.07}, Decision.CLEAR, "no cluster"),
    # level at 0.5 m: it passes over the Ø200 mm lying test piece
    ({"mount_height_m": 0.5}, Decision.SLOW,
     "its scan plane at 0.50 m cannot see the lying test piece (top 0.20 m)"),
    # at 0.2 m the spot's top half (up to 38 mm across at 6.5 m) passes over the piece
    ({}, Decision.SLOW, "at 0.20 m cannot see the lying test piece"),
    # 0.12 m, tilted 1° up: 0.23 m at the stop zone's end (S = 6.48 m)
    ({"mount_height_m": 0.12, "tilt_deg": -1.0}, Decision.SLOW, "at 0.12–0.23 m cannot see"),
    # 0.03 m, tilted 1° up: within the 0.05 m floor margin for the first 1.1 m
    ({"mount_height_m": 0.03, "tilt_deg": -1.0}, Decision.SLOW, "dips into the floor margin"),
])
def test_a_planar_lidar_clears_the_path_only_when_its_plane_cuts_the_lying_piece(
        run, mount, decision, words):
    lidar = _lidar(**mount)
    d, _ = run(_empty_scan(lidar), min_points=0, min_cluster_points=2, in_view=lidar.in_view,
               sensor_range_m=lidar.max_range_m, scan_plane=lidar.scan_plane)
    assert d.decision is decision and words in d.reason, d.reason
    # without the plane's height the bumper takes the scan's CLEAR at its word
    d, _ = run(_empty_scan(lidar), min_points=0, in_view=lidar.in_view,
               sensor_range_m=lidar.max_range_m)
    assert d.decision is Decision.CLEAR


def test_a_planar_lidar_turned_away_still_stops(run):
    # backwards; short of the stop zone's end (6.48 m); 0.12 m up tilted 1°
    # down, into the floor 6.9 m ahead: below the path from its stop zone's end on
    for mount in ({"yaw_deg": 180.0}, {"mount_height_m": 0.12, "max_range_m": 4.0},
                  {"mount_height_m": 0.12, "tilt_deg": 1.0}):
        lidar = _lidar(**mount)
        d, _ = run(_empty_scan(lidar), min_points=0, in_view=lidar.in_view,
                   sensor_range_m=lidar.max_range_m, scan_plane=lidar.scan_plane)
        assert d.decision is Decision.STOP and "outside its field of view" in d.reason


def test_a_low_scan_plane_is_not_taken_for_the_floor(run):
    # a lidar 0.1 m up: a fitted "floor" through its own scan would remove the
    # lying piece 3 m ahead (and the walls) as floor; its floor is the
    # expected one, and the fit, held to the mount's prior (3 cm), no longer
    # admits a plane 0.1 m up either (decision 003)
    lidar = _lidar(mount_height_m=0.1)
    a = np.deg2rad(np.arange(-90.0, 90.5, 0.5))
    r = np.where(np.abs(a) < np.deg2rad(5.0), 3.0 / np.cos(a), 7.0)
    scan = PointCloud(np.column_stack([r * np.cos(a), r * np.sin(a), np.full(len(a), 0.1)]),
                      lidar.origin())
    d, _ = run(scan, min_points=0, min_cluster_points=2, in_view=lidar.in_view,
               sensor_range_m=lidar.max_range_m, scan_plane=lidar.scan_plane)
    assert d.decision is Decision.STOP and d.nearest_obstacle_m == pytest.approx(3.0, abs=0.01)
    d, _ = run(scan, min_points=0, min_cluster_points=2, in_view=lidar.in_view,
               sensor_range_m=lidar.max_range_m)          # the floor fitted
    assert d.decision is Decision.STOP and d.nearest_obstacle_m == pytest.approx(3.0, abs=0.01)


@pytest.mark.parametrize("height_m, decision", [(0.5, "slow"), (0.1, "stop")])
def test_a_rendered_lidar_over_the_lying_piece_slows(height_m, decision):
    # EN 1525 rig 3 m ahead: the lying Ø200 mm cylinder and the standing Ø70 mm one
    from bumperlab import pipeline
    from bumperlab.scenario import parse_scenario

    sc = parse_scenario({"version": 1, "name": "lid", "environment": {"preset": "open-hall"},
                         "rig": {"model": "en1525", "distance_m": 3.0},
                         "sensors": [{"kind": "lidar2d", "mount_height_m": height_m}],
                         "ground_truth": "exact"}, source="test")
    _, outputs = pipeline.simulate_and_detect(sc)
    d = outputs["lidar2d"].decision
    assert d.to_dict()["decision"] == decision, d.reason
    if decision == "stop":
        assert d.nearest_obstacle_m == pytest.approx(3.0, abs=0.05)


def test_a_tof_frame_under_a_monitor_is_judged_by_its_points_not_its_amplitude():
    from bumperlab.bumper import bumper_decision
    from bumperlab.pipeline import build, capture_all
    from bumperlab.scenario import Vehicle, parse_scenario
    from bumperlab.sensors.base import depth_to_points

    sc = parse_scenario({"version": 1, "name": "tof", "environment": {"preset": "open-hall"},
                         "rig": {"model": "paper4", "distance_m": 3.0},
                         "sensors": [{"kind": "tof"}], "ground_truth": "exact"}, source="test")
    cap = capture_all(build(sc))["tof"].capture
    assert np.mean(cap.intensity <= 5 / 255) > 0.9          # dark by nature
    cloud = depth_to_points(cap.depth, cap.camera, cap.T_vehicle_sensor)
    mon = FaultMonitor(frame_rate_hz=25.0, latency_s=0.05)
    d, _ = bumper_decision(cloud, Vehicle(), detector_latency_s=0.05, frame_rate_hz=25.0,
                           rng=np.random.default_rng(0), monitor=mon, images=cap,
                           timestamp_s=0.0, now_s=0.05)
    # the rig 3 m ahead stops it: an obstacle, not a fault
    assert d.decision is Decision.STOP and d.reason.startswith("obstacle"), d.reason


def test_a_tof_whose_threshold_blanks_the_black_rig_slows_instead_of_clearing():
    """Raised until the standards' black pieces (reflectance < 6 %) are invalid
    beyond 3.1 m, the TOF sees none of the rig at 5 m; its missing pixels do
    not vouch for free space, so the path is not CLEAR (it was)."""
    from bumperlab.pipeline import STREAM_DETECT, build, capture_all, detect_sensor, stream
    from bumperlab.scenario import parse_scenario

    sc = parse_scenario({"version": 1, "name": "tof", "seed": 3,
                         "environment": {"preset": "workshop"},
                         "rig": {"model": "paper4", "distance_m": 5.0},
                         "sensors": [{"kind": "tof", "amplitude_threshold": 0.002}],
                         "ground_truth": "exact"}, source="test")
    out = capture_all(build(sc))["tof"]
    assert out.sensor.max_range_m == pytest.approx(3.14, abs=0.01)
    detect_sensor(out, sc, stream(sc.seed, STREAM_DETECT, 0))
    # since issue 12 it STOPs rather than SLOWs: near its 3.14 m reach (x =
    # 2.92..3.14 m, two frame periods) its ±19.8° view misses the path's top
    # (2 m) below 3.05 m, so it does not measure the end of what it vouches for
    assert out.decision.decision is Decision.STOP, out.decision.reason
    assert "does not measure the end of its stop zone (x = 2.92..3.14 m)" in out.decision.reason
    assert "5 outside its field of view" in out.decision.reason


def test_the_obstacle_rule_keeps_what_the_frame_says_without_obstacle_points(scene, run):
    """A box 4 m ahead seen by a sensor of 4.5 m range: the decision is the
    box's STOP; its ObstacleRule says SLOW (the range cannot vouch) for a path
    without obstacle points, carries one height per returned obstacle point
    (above the fitted floor, the tilted one too) and the volume judged; a
    fault has no rule."""
    rng = np.random.default_rng(31)
    pc = scene.cloud(scene.floor(rng, pitch_deg=1.0), scene.box(rng, x=(4.0, 4.3)))
    d, obstacles = run(pc, sensor_range_m=4.5)
    rule = d.obstacle_rule
    assert d.decision is Decision.STOP
    assert rule.otherwise.decision is Decision.SLOW and "cannot vouch" in rule.otherwise.reason
    assert rule.heights_m.shape == (len(obstacles),)
    p = obstacles.points
    floor_z = np.tan(np.deg2rad(1.0)) * p[:, 0]          # the floor rises 7 cm by 4 m
    assert np.allclose(rule.heights_m, p[:, 2] - floor_z, atol=0.02)
    assert rule.volume.stop_length_m == pytest.approx(
        from_vehicle(Vehicle(speed_mps=2.78, braking_distance_m=5.0), detector_latency_s=0.1,
                     frame_rate_hz=25.0))
    assert rule.decide_options["min_cluster_points"] == 10
    clear, _ = run(scene.cloud(scene.floor(rng)), sensor_range_m=20.0)
    assert clear.decision is Decision.CLEAR and clear.obstacle_rule.otherwise == clear
    fault, _ = run(None)
    assert fault.decision is Decision.STOP and fault.obstacle_rule is None


def test_detection_frames_lengthen_the_volume(scene, run, vehicle, timing):
    rng = np.random.default_rng(32)
    pc = scene.cloud(scene.floor(rng))
    one, _ = run(pc)
    three, _ = run(pc, detection_frames=3)
    s3 = from_vehicle(vehicle, detector_latency_s=timing.latency_s,
                      frame_rate_hz=timing.frame_rate_hz, detection_frames=3)
    assert three.obstacle_rule.volume.stop_length_m == pytest.approx(s3)
    assert s3 - one.obstacle_rule.volume.stop_length_m == pytest.approx(
        1.1 * vehicle.speed_mps * 2 / timing.frame_rate_hz)
