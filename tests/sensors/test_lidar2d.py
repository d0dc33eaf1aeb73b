"""The LMS200-like 2D lidar: ranges, noise, beam spots, pulses, intensity, limits."""

import numpy as np
import pytest

from bumperlab.errors import InputError
from bumperlab.geometry import make_pose
from bumperlab.rig.primitives import Box, Cylinder
from bumperlab.scenario import Lidar2dConfig, parse_scenario
from bumperlab.sensors import make_sensor
from bumperlab.sensors.lidar2d import (Lidar2D, detect_pulses, range_sigma, scan_points,
                                       spot_diameter, subray_pattern)
from bumperlab.world.scene import Material, Scene, SceneObject

WALL = Material("wall", 0.5, 0.5)
BLACK = Material("black", 0.04, 0.10)
RETRO = Material("retro", 0.5, 0.5, retro=400.0)


def _lidar(**kw):
    return Lidar2D(name="lms", config=Lidar2dConfig(kind="lidar2d", **kw))


def _wall(x_m, material=WALL, *, yaw=0.0):
    """A wall whose front face is at x = x_m on the lidar's line of sight."""
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    centre = np.array([x_m, 0.0, 1.0]) + R @ np.array([0.05, 0.0, 0.0])
    return SceneObject(Box(make_pose(R, centre), (0.1, 40.0, 2.0)).to_mesh(), material)


def _cable(x_m, y_m, material=BLACK):
    """A hanging 13 mm cable (item F) crossing the scan plane."""
    return SceneObject(Cylinder((x_m, y_m, 1.0), (0, 0, 1), 0.0065, 1.8).to_mesh(), material)


def _near_axis(scan, half_angle_deg):
    return np.abs(scan.angles) <= np.deg2rad(half_angle_deg)


def test_scan_geometry_and_registry():
    for res, n in [(1.0, 181), (0.5, 361), (0.25, 721)]:
        lid = _lidar(resolution_deg=res)
        assert len(lid.angles) == n
        assert lid.angles[0] == pytest.approx(-np.pi / 2) and lid.angles[-1] == pytest.approx(np.pi / 2)
        assert lid.angular_resolution == pytest.approx((np.deg2rad(res),) * 2)
    assert _lidar().frame_rate_hz == pytest.approx(37.5)
    assert _lidar(resolution_deg=0.25).frame_rate_hz == pytest.approx(18.75)
    lid = make_sensor("lms", Lidar2dConfig(kind="lidar2d"))
    assert isinstance(lid, Lidar2D) and lid.kind == "lidar2d"
    np.testing.assert_allclose(lid.origin(), [0.0, 0.0, 0.2])  # default mount
    cal = lid.calibration()
    assert cal["beams"] == 361 and cal["max_range_m"] == 8.0
    assert cal["range_resolution_m"] == 0.001 and cal["subrays"] == 9


def test_new_keys_in_a_scenario_file():
    sc = parse_scenario({"version": 1, "name": "x", "sensors": [
        {"kind": "lidar2d", "range_sigma_m": 0.01, "pulse_length_m": 0.1}]})
    assert sc.sensors[0].range_sigma_m == 0.01 and sc.sensors[0].detection_threshold == 2.5e-4
    with pytest.raises(InputError, match="pulse_length_m"):
        parse_scenario({"version": 1, "name": "x", "sensors": [
            {"kind": "lidar2d", "pulse_length_m": 0}]})


def test_spot_model():
    offsets, weights = subray_pattern(9)
    assert offsets.shape == (9, 2) and np.all(np.hypot(*offsets.T) <= 1.0)
    assert weights.sum() == pytest.approx(1.0) and weights[0] > weights[-1]  # Gaussian
    lid = _lidar()
    # 10 mm at the screen + 4.4 mrad: "a few cm at several metres"
    assert lid.spot_diameter(0.0) == pytest.approx(0.010)
    assert lid.spot_diameter(5.0) == pytest.approx(0.0318, abs=5e-4)
    assert spot_diameter(7.0, exit_diameter_m=0.0, divergence_rad=0.0044) == pytest.approx(0.0308, rel=1e-5)


def test_flat_wall_at_3m_is_3000mm_quantised():
    lid = _lidar()
    scan = lid.capture(Scene.from_objects([_wall(3.0)]), np.random.default_rng(0))
    m = _near_axis(scan, 10.0)
    r = scan.ranges[m]
    assert np.all(np.isfinite(r))
    np.testing.assert_allclose(r * 1000.0, np.round(r * 1000.0), atol=1e-6)  # 1 mm steps
    err = r - 3.0 / np.cos(scan.angles[m])
    assert abs(err.mean()) < 0.002
    assert abs(r[np.argmin(np.abs(scan.angles[m]))] - 3.0) < 4 * 0.005
    # Lambertian intensity ~ albedo x cos(incidence)
    np.testing.assert_allclose(scan.intensities[m], 0.5 * np.cos(scan.angles[m]), atol=0.03)


@pytest.mark.parametrize("material, distance_m", [(WALL, 3.0), (Material("dark", 0.02, 0.02), 7.0)])
def test_range_noise_matches_the_model(material, distance_m):
    lid = _lidar()
    scene = Scene.from_objects([_wall(distance_m, material)])
    rng = np.random.default_rng(1)
    errs, expected = [], []
    for _ in range(6):
        scan = lid.capture(scene, rng)
        m = _near_axis(scan, 20.0)
        errs.append(scan.ranges[m] - distance_m / np.cos(scan.angles[m]))
        expected.append(lid.range_sigma(scan.ranges[m], scan.intensities[m]))
    errs, expected = np.concatenate(errs), np.concatenate(expected)
    sigma = float(np.sqrt(np.mean(expected**2)))
    assert np.std(errs) == pytest.approx(sigma, rel=0.12)
    if material is WALL:  # a strong echo: the LMS200's 5 mm (+ 1 mm quantisation)
        assert sigma == pytest.approx(np.hypot(0.005, 0.001 / np.sqrt(12)), rel=0.01)
    else:  # 2 % at 7 m is a weak echo: noisier
        assert sigma > 0.007


def test_noise_grows_for_weak_echoes():
    s = range_sigma(np.array([1.0, 1e-3, 2.5e-4]), sigma_m=0.005, threshold=2.5e-4)
    np.testing.assert_allclose(s, [0.005, 0.005, 0.010])


def test_pulse_detection_merges_close_returns_and_stops_at_the_first():
    d = np.array([[5.00, 5.05, np.inf], [5.0, 7.0, 7.0], [5.0, 7.0, 7.0], [9.0, np.inf, np.inf]])
    s = np.array([[1e-3, 3e-3, 0.0], [1e-3, 2e-3, 2e-3], [1e-4, 2e-3, 2e-3], [1e-5, 0, 0]])
    r, e = detect_pulses(d, s, pulse_length_m=0.3, threshold=2.5e-4)
    assert r[0] == pytest.approx(5.0375) and e[0] == pytest.approx(4e-3)  # mixed range
    assert r[1] == pytest.approx(5.0)  # first echo above threshold wins
    assert r[2] == pytest.approx(7.0) and e[2] == pytest.approx(4e-3)  # weak cable missed
    assert np.isnan(r[3]) and e[3] == 0.0


def test_thin_cable_in_front_of_a_wall_gives_partial_and_missing_returns():
    # 25 hanging 13 mm cables at 5 m, at every phase against the beam grid, wall at 7 m.
    ys = np.linspace(-1.5, 1.5, 25)
    lid = _lidar()
    scene = Scene.from_objects([_wall(7.0)] + [_cable(5.0, y) for y in ys])
    scan = lid.capture(scene, np.random.default_rng(2))
    ranges_to = np.hypot(5.0, ys)
    bearing = np.arctan2(ys, 5.0)
    # Beams whose spot overlaps a cable (geometry only known to the test)
    offset = np.abs(np.sin(scan.angles[:, None] - bearing[None])) * ranges_to[None]
    overlap = offset < lid.spot_diameter(ranges_to)[None] / 2 + 0.0065  # (beams, cables)
    on_cable = np.abs(scan.ranges[:, None] - ranges_to[None]) < 0.03
    n_overlap = int(overlap.any(axis=1).sum())
    n_cable = int((overlap & on_cable).any(axis=1).sum())
    seen = (overlap & on_cable).any(axis=0)
    assert n_overlap >= 25
    assert 5 <= n_cable <= n_overlap - 5  # partial: some beams see past the cable
    assert 0 < (~seen).sum() <= 15  # some cables are missed altogether
    # the beams that miss the cable return the wall behind it
    past = overlap.any(axis=1) & ~(overlap & on_cable).any(axis=1)
    wall_range = 7.0 / np.cos(scan.angles[past])
    assert np.all(np.abs(scan.ranges[past] - wall_range) < 0.03)


def test_cable_just_in_front_of_a_wall_gives_mixed_ranges():
    # 10 cm apart: within the pulse length, so one echo between the two
    ys = np.linspace(-1.0, 1.0, 21)
    lid = _lidar(resolution_deg=0.25)
    scene = Scene.from_objects([_wall(7.0)] + [_cable(6.9, y, Material("grey", 0.4, 0.4))
                                               for y in ys])
    scan = lid.capture(scene, np.random.default_rng(3))
    m = _near_axis(scan, 8.0)
    d_cable = 6.9 / np.cos(scan.angles[m])
    d_wall = 7.0 / np.cos(scan.angles[m])
    mixed = (scan.ranges[m] > d_cable + 0.02) & (scan.ranges[m] < d_wall - 0.02)
    assert mixed.sum() >= 5


def test_reflector_is_far_brighter_than_black_items():
    strip = SceneObject(Box(make_pose(None, (5.002, 0.0, 0.2)), (0.004, 0.2, 0.1)).to_mesh(),
                        RETRO)
    legs = [SceneObject(Box(make_pose(None, (5.0, y, 0.9)), (0.025, 0.025, 1.8)).to_mesh(),
                        BLACK) for y in (-0.9, 0.9)]
    lying = SceneObject(Box(make_pose(None, (5.3, 0.45, 0.2)), (0.2, 0.3, 0.3)).to_mesh(), BLACK)
    scan = _lidar(resolution_deg=0.25).capture(Scene.from_objects([strip, lying] + legs),
                                               np.random.default_rng(4))
    near = np.isfinite(scan.ranges)
    bright = scan.intensities > 2.0
    assert bright.sum() >= 5
    np.testing.assert_allclose(scan.ranges[bright], 5.0 / np.cos(scan.angles[bright]), atol=0.03)
    black = near & ~bright
    assert black.sum() >= 10
    assert scan.intensities[black].max() < 0.15
    assert np.median(scan.intensities[bright]) > 100 * scan.intensities[black].max()


def test_nothing_beyond_max_range():
    lid = _lidar()
    far = lid.capture(Scene.from_objects([_wall(8.5)]), np.random.default_rng(5))
    assert np.isnan(far.ranges).all() and np.all(far.intensities == 0.0)
    # an oblique wall crossing the 8 m limit: returns up to 8 m, none beyond
    scan = lid.capture(Scene.from_objects([_wall(6.0, yaw=np.deg2rad(40))]),
                       np.random.default_rng(5))
    ok = np.isfinite(scan.ranges)
    assert ok.sum() > 20 and np.nanmax(scan.ranges) <= 8.0
    geometric = 6.0 * np.cos(np.deg2rad(40)) / np.cos(scan.angles - np.deg2rad(40))
    inside = (geometric > 0) & (geometric < 7.9)
    assert ok[inside].all() and not ok[(geometric > 8.1) | (geometric < 0)].any()


def test_same_seed_same_scan_and_points_in_vehicle_frame():
    lid = _lidar(mount_x_m=0.4, mount_y_m=0.1, mount_height_m=0.25)
    scene = Scene.from_objects([_wall(3.0)])
    a = lid.capture(scene, np.random.default_rng(6))
    b = lid.capture(scene, np.random.default_rng(6))
    np.testing.assert_array_equal(a.ranges, b.ranges)
    pc = scan_points(a)
    np.testing.assert_allclose(pc.origin, [0.4, 0.1, 0.25])
    assert len(pc) == np.isfinite(a.ranges).sum()
    np.testing.assert_allclose(pc.points[:, 0], 3.0, atol=0.02)
    np.testing.assert_allclose(pc.points[:, 2], 0.25)


def test_tilted_scan_meets_the_floor():
    floor = SceneObject(Box(make_pose(None, (0.0, 0.0, -0.05)), (40.0, 40.0, 0.1)).to_mesh(),
                        Material("floor", 0.35, 0.35))
    lid = _lidar(tilt_deg=5.0)
    scan = lid.capture(Scene.from_objects([floor]), np.random.default_rng(7))
    r0 = scan.ranges[np.argmin(np.abs(scan.angles))]
    assert r0 == pytest.approx(0.2 / np.sin(np.deg2rad(5.0)), abs=0.03)
    np.testing.assert_allclose(scan_points(scan).points[:, 2], 0.0, atol=0.01)


def test_scan_plane_height_and_spot_over_the_floor():
    from bumperlab.scenario import TofConfig
    from bumperlab.sensors.tof import TofCamera

    xy = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 0.75]])
    h, half = _lidar(mount_height_m=0.5).scan_plane(xy)
    np.testing.assert_allclose(h, 0.5)
    # spot 10 mm + 4.36 mrad · r: 27.5 mm across at 4 m
    r = np.hypot(xy[:, 0], xy[:, 1])
    np.testing.assert_allclose(half, 0.5 * (0.01 + 2 * np.tan(np.deg2rad(0.125)) * r))
    assert half[1] == pytest.approx(0.013727, abs=1e-6)
    # tilted 1° up (tilt_deg pitches down): 4 m ahead it is 4·tan 1° = 70 mm higher
    h, _ = _lidar(mount_height_m=0.12, tilt_deg=-1.0).scan_plane(xy)
    np.testing.assert_allclose(h, 0.12 + xy[:, 0] * np.tan(np.deg2rad(1.0)), atol=1e-12)
    # yaw turns the plane about z: a level plane stays at its height
    h, _ = _lidar(mount_height_m=0.2, yaw_deg=30.0).scan_plane(xy)
    np.testing.assert_allclose(h, 0.2)
    # a sensor that measures a volume has no scan plane
    assert TofCamera("tof", TofConfig(kind="tof")).scan_plane(xy) is None
