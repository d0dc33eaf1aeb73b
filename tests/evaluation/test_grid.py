"""Occupancy grid: cell keys, the expected count per cell, the 0.1 threshold."""

import numpy as np
import pytest

from bumperlab.evaluation.cells import cell_centers, cell_index, cell_keys, pack_keys, unpack_keys
from bumperlab.evaluation.grid import OccupancyGrid, max_points
from bumperlab.geometry import PointCloud

ORIGIN = np.array([0.0, 0.0, 0.5])


def test_cells_are_aligned_to_the_world_origin():
    p = np.array([[0.149, 0.0, 0.0], [0.151, 0.0, 0.0], [-0.01, -0.16, 0.3]])
    np.testing.assert_array_equal(cell_index(p, 0.15), [[0, 0, 0], [1, 0, 0], [-1, -2, 2]])
    np.testing.assert_allclose(cell_centers(cell_keys(p, 0.15), 0.15),
                               [[0.075, 0.075, 0.075], [0.225, 0.075, 0.075],
                                [-0.075, -0.225, 0.375]])


def test_keys_round_trip_and_refuse_far_points():
    idx = np.random.default_rng(0).integers(-(2 ** 20), 2 ** 20, size=(1000, 3))
    np.testing.assert_array_equal(unpack_keys(pack_keys(idx)), idx)
    assert len(np.unique(pack_keys(idx))) == len(np.unique(idx, axis=0))
    with pytest.raises(ValueError):
        cell_index(np.array([[2e6, 0.0, 0.0]]), 0.15)


@pytest.mark.parametrize("res", [(0.002, 0.002), (0.003, 0.0015)])
def test_n_max_is_the_face_on_count_and_scales_as_inverse_square(res):
    direction = np.array([0.9, 0.3, -0.1]) / np.linalg.norm([0.9, 0.3, -0.1])
    r = np.array([2.0, 4.0, 8.0])
    n = max_points(ORIGIN + r[:, None] * direction, ORIGIN, cell_m=0.15, angular_resolution=res)
    np.testing.assert_allclose(n, (0.15 / (r * res[0])) * (0.15 / (r * res[1])), rtol=1e-12)
    np.testing.assert_allclose(n * r ** 2, n[0] * 4.0, rtol=1e-12)   # 1/r²
    assert n[0] / n[1] == pytest.approx(4.0) and n[1] / n[2] == pytest.approx(4.0)


def test_n_max_is_at_least_one():
    far = max_points(np.array([[1000.0, 0.0, 0.5], [0.0, 0.0, 0.5]]), ORIGIN, cell_m=0.15,
                     angular_resolution=(0.002, 0.002))
    assert far[0] == 1.0
    assert far[1] == pytest.approx((1 / 0.002) ** 2)   # r clipped to one cell


def _cell_with(n_points, rng, key_index=(20, 1, 6)):
    lo = np.array(key_index) * 0.15
    return rng.uniform(lo + 1e-6, lo + 0.15 - 1e-6, size=(n_points, 3))


@pytest.mark.parametrize("res", [(0.002, 0.002), (0.0015, 0.003)])
def test_threshold_0_09_is_free_and_0_11_occupied(res):
    rng = np.random.default_rng(3)
    center = cell_centers(pack_keys(np.array([[20, 1, 6]])), 0.15)
    n_max = max_points(center, ORIGIN, cell_m=0.15, angular_resolution=res)[0]
    assert n_max > 200            # both counts below are well apart
    for fraction, expected in ((0.09, False), (0.11, True)):
        k = int(np.floor(fraction * n_max)) if not expected else int(np.ceil(fraction * n_max))
        pts = _cell_with(k, rng)
        grid = OccupancyGrid.from_cloud(PointCloud(pts, ORIGIN), angular_resolution=res)
        assert grid.count(center)[0] == k
        assert grid.occupied(center)[0] == expected
        assert grid.occupied(pts).all() == expected
        # a neighbouring, empty cell is free
        assert not grid.occupied(center + [0.15, 0.0, 0.0])[0]


def test_occupied_fraction_is_honoured():
    rng = np.random.default_rng(4)
    pts = _cell_with(50, rng)
    center = pts.mean(axis=0, keepdims=True)
    n_max = max_points(cell_centers(cell_keys(center, 0.15), 0.15), ORIGIN,
                       angular_resolution=(0.002, 0.002))[0]
    for fraction in (0.5 * 50 / n_max, 2.0 * 50 / n_max):
        grid = OccupancyGrid.from_cloud(PointCloud(pts, ORIGIN), angular_resolution=(0.002, 0.002),
                                        occupied_fraction=fraction)
        assert grid.occupied(center)[0] == (fraction < 50 / n_max)


def test_empty_cloud_is_all_free():
    grid = OccupancyGrid.from_cloud(PointCloud(np.zeros((0, 3)), ORIGIN),
                                    angular_resolution=(0.002, 0.002))
    assert len(grid.keys) == 0
    assert not grid.occupied(np.array([[3.0, 0.0, 0.5]])).any()
    assert grid.count(np.array([[3.0, 0.0, 0.5]]))[0] == 0


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_points_are_refused(bad):
    pts = np.array([[3.0, 0.0, 0.5], [3.0, bad, 0.5]])
    with pytest.raises(ValueError, match="not finite"):
        OccupancyGrid.from_cloud(PointCloud(pts, ORIGIN), angular_resolution=(0.002, 0.002))


@pytest.mark.parametrize("res", [(0.0, 0.002), (np.nan, 0.002), (0.002,)])
def test_bad_angular_resolution_is_refused(res):
    with pytest.raises(ValueError, match="angular_resolution"):
        OccupancyGrid.from_cloud(PointCloud(np.zeros((1, 3)), ORIGIN), angular_resolution=res)


# -- the maximum possible count from the ground truth's samples ------------------

from bumperlab.evaluation.grid import TRUTH_TOLERANCE_M, cell_max_points, reach_keys  # noqa: E402

RES2 = (0.002, 0.002)


def _cable(n=30, x=3.05, y=0.25, z0=0.62, z1=0.73):
    """n samples of a vertical cable inside cell (20, 1, 4), away from its faces."""
    return np.column_stack([np.full(n, x), np.full(n, y), np.linspace(z0, z1, n)])


def test_a_cell_with_ground_truth_is_capped_by_its_samples_others_keep_the_face_on_count():
    cable = _cable()
    keys = cell_keys(np.array([[3.05, 0.25, 0.65], [3.05, 0.55, 0.65]]), 0.15)
    face = max_points(cell_centers(keys, 0.15), ORIGIN, angular_resolution=RES2)
    n = cell_max_points(keys, ORIGIN, angular_resolution=RES2, surface=cable)
    assert face[0] > 100
    np.testing.assert_allclose(n, [30.0, face[1]])
    np.testing.assert_allclose(cell_max_points(keys, ORIGIN, angular_resolution=RES2), face)
    # never above the face-on count
    many = np.repeat(cable, 50, axis=0)
    assert cell_max_points(keys[:1], ORIGIN, angular_resolution=RES2, surface=many)[0] == face[0]


def test_a_thin_cable_occupies_its_cell_against_its_own_samples():
    cable = _cable()
    for n_seen, expected in ((3, True), (2, False), (30, True)):
        seen = cable[:n_seen]
        grid = OccupancyGrid.from_cloud(PointCloud(seen, ORIGIN), angular_resolution=RES2,
                                        surface=cable)
        assert grid.occupied(cable[:1])[0] == expected, n_seen
        # without the ground truth the face-on count rules: 30 of > 600 is free
        plain = OccupancyGrid.from_cloud(PointCloud(seen, ORIGIN), angular_resolution=RES2)
        assert not plain.occupied(cable[:1])[0]


def test_a_sample_within_the_tolerance_of_a_face_counts_for_both_cells():
    t = TRUTH_TOLERANCE_M
    p = np.array([[3.0 - 0.4 * t, 0.2, 0.65],          # 4 mm before the face x = 3.0
                  [3.0 - 2.0 * t, 0.2, 0.65],          # 2 cm before it
                  [3.0 + 0.1 * t, 0.3 + 0.1 * t, 0.6 + 0.1 * t]])   # near a corner
    keys, point = reach_keys(p, 0.15, t)
    cells = [set(map(tuple, unpack_keys(keys[point == i]))) for i in range(3)]
    assert cells[0] == {(19, 1, 4), (20, 1, 4)}
    assert cells[1] == {(19, 1, 4)}
    assert len(cells[2]) == 8
    # so a sensor surface 2 mm across the face from the ground truth's is judged alike
    gt = _cable(x=2.999)
    sensor = _cable(x=3.001)
    grid = OccupancyGrid.from_cloud(PointCloud(sensor[::5], ORIGIN), angular_resolution=RES2,
                                    surface=gt)
    assert grid.occupied(sensor[:1])[0]                      # 6 of 30, not of ~600
    assert grid.occupied_near(gt[:1], np.full(3, t))[0]      # the positive's box reaches it


def test_occupied_near_probes_every_cell_of_the_box():
    pts = _cell_with(200, np.random.default_rng(5), key_index=(20, 1, 4))
    grid = OccupancyGrid.from_cloud(PointCloud(pts, ORIGIN), angular_resolution=RES2)
    q = np.array([[3.0 - 0.004, 0.2, 0.65],      # 4 mm outside the face x = 3.0
                  [3.0 - 0.02, 0.2, 0.65],       # 2 cm outside
                  [3.0 - 0.14, 0.3 + 0.14, 0.65]])   # 14 cm outside two faces
    assert not grid.occupied(q).any()
    np.testing.assert_array_equal(grid.occupied_near(q, np.full(3, 0.01)), [True, False, False])
    np.testing.assert_array_equal(grid.occupied_near(q, [[0.01] * 3, [0.03] * 3, [0.15] * 3]),
                                  [True, True, True])
    with pytest.raises(ValueError, match="tolerance"):
        grid.occupied_near(q, np.full(3, -0.01))


def test_occupied_against_judges_each_query_by_the_maximum_it_is_given():
    """Ten points in one cell: occupied against a maximum of 100 (0.1 of it),
    not against 101; an empty cell never, whatever its maximum."""
    pts = np.full((10, 3), 3.01)
    grid = OccupancyGrid.from_cloud(PointCloud(pts, np.zeros(3)),
                                    angular_resolution=(0.002, 0.002))
    query = np.array([[3.02, 3.02, 3.02], [3.02, 3.02, 3.02], [5.0, 5.0, 5.0]])
    assert grid.occupied_against(query, np.array([100.0, 101.0, 1.0])).tolist() == [
        True, False, False]
    with pytest.raises(ValueError, match="n_max"):
        grid.occupied_against(query, np.ones(2))
