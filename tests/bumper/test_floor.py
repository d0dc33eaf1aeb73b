"""Floor removal: RANSAC constrained by the mount geometry, least-squares refined."""

import numpy as np
import pytest

from bumperlab.bumper.floor import (band_mask, fit_floor, height_above, level_points,
                                    remove_floor)
from bumperlab.geometry import PointCloud


def _angle_deg(plane, normal):
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    return np.rad2deg(np.arccos(np.clip(abs(plane[:3] @ n), -1, 1)))


# within the mount's tolerance (MAX_TILT_DEG = 1°, MAX_OFFSET_M = 3 cm; decision 003)
@pytest.mark.parametrize("pitch_deg, roll_deg", [(0.8, 0.0), (0.0, -0.8), (0.6, 0.6)])
def test_tilted_offset_floor_is_recovered_and_removed(scene, pitch_deg, roll_deg):
    rng = np.random.default_rng(3)
    floor = scene.floor(rng, pitch_deg=pitch_deg, roll_deg=roll_deg, offset_m=0.02)
    tp, tr = np.tan(np.deg2rad(pitch_deg)), np.tan(np.deg2rad(roll_deg))
    box = scene.box(rng, z=(0.0, 0.6))
    box[:, 2] += 0.02 + tp * box[:, 0] + tr * box[:, 1]          # stands on the tilted floor
    true_h = box[:, 2] - (0.02 + tp * box[:, 0] + tr * box[:, 1])
    pc = scene.cloud(floor, box)
    obstacles, plane = remove_floor(pc, rng=rng)

    assert _angle_deg(plane, [-tp, -tr, 1.0]) < 0.1
    assert abs(-plane[3] / plane[2] - 0.02) < 0.005               # height under the origin
    # >= 99 % of the floor removed, every obstacle point above the margin kept
    kept = {tuple(p) for p in obstacles.points}
    floor_kept = sum(tuple(p) in kept for p in floor)
    assert floor_kept <= 0.01 * len(floor)
    high = box[true_h > 0.07]
    assert all(tuple(p) in kept for p in high)
    assert len(obstacles) >= len(high)


def test_a_big_wall_is_not_taken_as_floor(scene):
    rng = np.random.default_rng(4)
    floor = scene.floor(rng, n=3000, x=(0.3, 3.0))
    wall = scene.wall(rng, n=30000, x=3.0, y=(-3, 3), z=(0.0, 3.0))   # 10x the floor
    obstacles, plane = remove_floor(scene.cloud(floor, wall), rng=rng)
    assert _angle_deg(plane, [0, 0, 1]) < 0.5 and abs(plane[3]) < 0.01
    assert len(obstacles) >= 0.97 * np.count_nonzero(wall[:, 2] > 0.05)


def test_a_wide_box_top_is_not_taken_as_floor(scene):
    rng = np.random.default_rng(5)
    floor = scene.floor(rng, n=2000, x=(0.3, 2.0))
    top = np.column_stack([rng.uniform(2.0, 6.0, 20000), rng.uniform(-2, 2, 20000),
                           rng.normal(0.3, 0.003, 20000)])          # a table top 0.3 m up
    obstacles, plane = remove_floor(scene.cloud(floor, top), rng=rng)
    assert abs(-plane[3] / plane[2]) < 0.01
    assert len(obstacles) == len(top)


def test_no_floor_in_view_falls_back_to_the_prior(scene):
    rng = np.random.default_rng(6)
    wall = scene.wall(rng, n=5000, x=2.0, z=(0.5, 3.0))
    plane, n_inliers = fit_floor(wall, rng=rng, prior_height_m=0.02)
    assert n_inliers == 0
    np.testing.assert_allclose(plane, [0, 0, 1, -0.02])
    obstacles, plane = remove_floor(PointCloud(wall, np.zeros(3)), rng=rng)
    assert len(obstacles) == len(wall)
    assert len(remove_floor(PointCloud(np.zeros((0, 3)), np.zeros(3)), rng=rng)[0]) == 0


def test_points_below_the_floor_are_removed_and_levelling_gives_heights():
    plane = np.array([0.0, 0.0, 1.0, -0.1])                   # z = 0.1
    pts = np.array([[1.0, 0.0, -0.5], [1.0, 0.0, 0.12], [1.0, 0.0, 0.5]])
    np.testing.assert_allclose(height_above(pts, plane), [-0.6, 0.02, 0.4])
    np.testing.assert_allclose(level_points(pts, plane)[:, 2], [-0.6, 0.02, 0.4])
    rng = np.random.default_rng(7)
    obstacles, _ = remove_floor(PointCloud(pts, np.zeros(3)), rng=rng, prior_height_m=0.1)
    np.testing.assert_allclose(obstacles.points, [[1.0, 0.0, 0.5]])


def test_same_seed_same_plane(scene):
    pc = scene.cloud(scene.floor(np.random.default_rng(8), sigma=0.01))
    a = remove_floor(pc, rng=np.random.default_rng(1))[1]
    b = remove_floor(pc, rng=np.random.default_rng(1))[1]
    assert np.array_equal(a, b)


def test_band_mask_equals_numpys_test_bit_for_bit():
    rng = np.random.default_rng(8)
    tan_tilt, off, thr = np.tan(np.deg2rad(5.0)), 0.10, 0.02
    p = rng.uniform(-8, 8, (20000, 3)) * [1, 1, 0.1]
    rho = np.hypot(p[:, 0], p[:, 1])
    # points on the band's edge, to the last ulp either side (where the fast
    # radius alone could decide wrongly)
    edge = off + rho * tan_tilt + thr
    p[:5000, 2] = np.nextafter(edge[:5000], 0)
    p[5000:10000, 2] = np.nextafter(edge[5000:10000], 1)
    p[10000:10010, :2] = [[1e-200, 0.0]] * 10                  # tiny and huge radii
    p[10010:10020, :2] = [[3e150, 1e150]] * 10
    rho = np.hypot(p[:, 0], p[:, 1])
    want = np.abs(p[:, 2] - 0.0) <= off + rho * tan_tilt + thr
    got = band_mask(p, prior_height_m=0.0, max_offset_m=off, tan_tilt=tan_tilt, threshold_m=thr)
    np.testing.assert_array_equal(got, want)
    assert want[:10000].any() and not want[:10000].all()
