"""The floor fit is held to the mount's prior: a low wide plate is an obstacle, never the floor
(issue 12 item 5; docs/decisions/003-floor-held-to-the-mount.md)."""

import numpy as np
import pytest

from bumperlab.bumper import Decision
from bumperlab.bumper.floor import MAX_OFFSET_M, MAX_TILT_DEG, fit_floor, height_above
from bumperlab.geometry import PointCloud

SENSOR_HEIGHT_M = 0.9


def _plate_scene(rng, *, height_m, front_m, ratio, n_floor=1000, sigma=0.01, depth_m=0.8,
                 width_m=1.2, x=(1.5, 10.0)):
    """Floor seen from a 0.9 m mount (what the plate and its shadow hide is
    missing) and a plate across the path, its top seen with ``ratio`` times the
    floor's points, its front face with a tenth of that; vehicle frame."""
    f = np.column_stack([rng.uniform(*x, n_floor), rng.uniform(-2, 2, n_floor),
                         rng.normal(0, sigma, n_floor)])
    shadow_end = (front_m + depth_m) * SENSOR_HEIGHT_M / (SENSOR_HEIGHT_M - height_m)
    f = f[~((f[:, 0] > front_m) & (f[:, 0] < shadow_end) & (np.abs(f[:, 1]) < width_m / 2))]
    m = int(ratio * len(f))
    top = np.column_stack([rng.uniform(front_m, front_m + depth_m, m),
                           rng.uniform(-width_m / 2, width_m / 2, m),
                           height_m + rng.normal(0, sigma, m)])
    k = m // 10
    face = np.column_stack([front_m + rng.normal(0, sigma, k),
                            rng.uniform(-width_m / 2, width_m / 2, k), rng.uniform(0, height_m, k)])
    return np.vstack([f, top, face])


def _z_at(plane, x, y=0.0):
    return -(plane[0] * x + plane[1] * y + plane[3]) / plane[2]


def _assert_at_the_prior(plane, front_m, tol_m=0.01):
    # near the prior from the nearest floor in view to the plate's back
    for x in (1.5, front_m, front_m + 0.8):
        assert abs(_z_at(plane, x)) < tol_m, (x, _z_at(plane, x))


@pytest.mark.parametrize("ratio", [2.0, 3.0])
@pytest.mark.parametrize("front_m", [2.5, 4.0, 6.0])
@pytest.mark.parametrize("height_m", [0.06, 0.10, 0.16])
def test_a_low_plate_with_more_points_than_the_floor_is_an_obstacle(run, height_m, front_m, ratio):
    rng = np.random.default_rng(int(100 * height_m + 10 * front_m + ratio))
    pts = _plate_scene(rng, height_m=height_m, front_m=front_m, ratio=ratio)
    plane, n = fit_floor(pts, rng=np.random.default_rng(1))
    _assert_at_the_prior(plane, front_m)
    assert n >= 500                                   # the floor's own points, not the plate's
    decision, obstacles = run(PointCloud(pts, np.array([0.0, 0.0, SENSOR_HEIGHT_M])))
    # the test AGV's stop zone ends at S = 6.34 m: every plate front is inside it
    assert decision.decision is Decision.STOP
    assert abs(decision.nearest_obstacle_m - front_m) < 0.05
    # the plate's top (and the face above the margin) reaches the decision
    top = (obstacles.points[:, 0] > front_m + 0.05) & (obstacles.points[:, 0] < front_m + 0.8)
    assert np.count_nonzero(top) > 0.5 * ratio * 600


@pytest.mark.parametrize("front_m", [2.5, 6.0])
@pytest.mark.parametrize("ratio, n_floor", [(10.0, 1000), (30.0, 100)])
def test_a_plate_that_outnumbers_the_floor_many_times_is_still_no_floor(run, front_m, ratio,
                                                                        n_floor):
    # a plane tilted within the tolerance from the floor near the truck up to
    # the plate's top (6 cm) holds more points than the floor: the floor under
    # it is found (the floor is the lowest surface); the plate's front face
    # near the floor, 30x the floor's points, pulls it up by up to 1.5 cm
    rng = np.random.default_rng(int(front_m * 10 + ratio))
    pts = _plate_scene(rng, height_m=0.06, front_m=front_m, ratio=ratio, n_floor=n_floor)
    plane, _ = fit_floor(pts, rng=np.random.default_rng(1))
    _assert_at_the_prior(plane, front_m, tol_m=0.016)
    assert run(PointCloud(pts, np.array([0.0, 0.0, SENSOR_HEIGHT_M])))[0].decision is Decision.STOP


@pytest.mark.parametrize("height_m", [0.06, 0.16])
def test_a_plate_with_hardly_any_floor_in_view_is_no_floor(run, height_m):
    # a textureless floor gives a stereo camera 40 points, the pallet's top
    # thousands: a plane above the prior that is nowhere near it is no floor
    # (what the fit finds is the floor: its 40 points and the foot of the
    # plate's front face)
    rng = np.random.default_rng(11)
    pts = _plate_scene(rng, height_m=height_m, front_m=5.5, ratio=60, n_floor=40)
    plane, _ = fit_floor(pts, rng=np.random.default_rng(1))
    _assert_at_the_prior(plane, 5.5, tol_m=0.016)
    assert run(PointCloud(pts, np.array([0.0, 0.0, SENSOR_HEIGHT_M])))[0].decision is Decision.STOP


def test_a_tilted_plane_from_the_near_floor_to_the_plate_top_loses():
    # only the floor in front of the plate (1.3 .. 2.5 m) and beyond its
    # shadow, and a 6 cm plate: the plane through the floor at 1.3 m and the
    # plate's top (1.4°) is not admissible, and one 1° up from +3 cm at the
    # sensor's foot through the plate's top leaves the near floor under it
    rng = np.random.default_rng(12)
    pts = _plate_scene(rng, height_m=0.06, front_m=2.5, ratio=3.0, n_floor=400, x=(1.3, 4.0))
    plane, _ = fit_floor(pts, rng=np.random.default_rng(2))
    _assert_at_the_prior(plane, 2.5)


@pytest.mark.parametrize("offset_m, pitch_deg, roll_deg", [
    (0.025, 0.0, 0.0), (-0.03, 0.0, 0.0), (0.0, 0.8, 0.0), (0.0, -0.9, 0.0), (0.0, 0.0, 0.8),
    (0.015, 0.5, 0.3), (-0.02, -0.6, 0.4)])
def test_a_real_floor_within_the_tolerance_is_found(scene, run, offset_m, pitch_deg, roll_deg):
    rng = np.random.default_rng(13)
    floor = scene.floor(rng, n=4000, x=(1.3, 12.0), y=(-3, 3), sigma=0.01, offset_m=offset_m,
                        pitch_deg=pitch_deg, roll_deg=roll_deg)
    plane, n = fit_floor(floor, rng=np.random.default_rng(1))
    true = np.array([-np.tan(np.deg2rad(pitch_deg)), -np.tan(np.deg2rad(roll_deg)), 1.0])
    assert np.rad2deg(np.arccos(abs(plane[:3] @ true) / np.linalg.norm(true))) < 0.1
    assert abs(_z_at(plane, 0.0) - offset_m) < 0.005
    assert n > 0.9 * len(floor)
    assert run(PointCloud(floor, np.array([0.0, 0.0, SENSOR_HEIGHT_M])))[0].decision \
        is Decision.CLEAR


def test_the_offset_is_judged_at_the_sensors_foot(run, scene):
    # a sensor 4 m ahead of the vehicle origin, pitched 0.8°: the floor turns
    # about its foot (x = 4 m), where its height is the prior's; under the
    # vehicle origin the plane is 5.6 cm off, beyond MAX_OFFSET_M
    rng = np.random.default_rng(14)
    tp = np.tan(np.deg2rad(0.8))
    floor = scene.floor(rng, n=4000, x=(5.3, 16.0), y=(-3, 3), sigma=0.01)
    floor[:, 2] += tp * (floor[:, 0] - 4.0)
    assert tp * 4.0 > MAX_OFFSET_M and 0.8 < MAX_TILT_DEG
    plane, n = fit_floor(floor, rng=np.random.default_rng(1), pivot_xy=(4.0, 0.0))
    assert abs(_z_at(plane, 4.0)) < 0.005 and n > 0.9 * len(floor)
    np.testing.assert_allclose(height_above(floor, plane), 0.0, atol=0.05)
    decision, _ = run(PointCloud(floor, np.array([4.0, 0.0, SENSOR_HEIGHT_M])), front_x_m=4.0)
    assert decision.decision is Decision.CLEAR
