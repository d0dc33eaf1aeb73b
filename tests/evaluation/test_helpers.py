"""The evaluation's small parts with planted numbers: input checks, key
lookup, sample counts per cell, the model chosen by the settings, and the
report fields of a sensor's evaluation."""

import numpy as np
import pytest

from bumperlab.evaluation.base import (check_angular_resolution, check_origin, check_points,
                                       check_positive)
from bumperlab.evaluation.evaluate import SensorEvaluation, build_model
from bumperlab.evaluation.cells import cell_keys, lookup, pack_keys, unpack_keys
from bumperlab.evaluation.grid import OccupancyGrid, surface_counts
from bumperlab.evaluation.ndt import NDTMap
from bumperlab.evaluation.rates import rate
from bumperlab.geometry import PointCloud
from bumperlab.scenario import Evaluation


def test_input_checks_return_clean_values_and_refuse_bad_ones():
    assert check_points([]).shape == (0, 3)
    np.testing.assert_array_equal(check_points([[1, 2, 3]]), [[1.0, 2.0, 3.0]])
    with pytest.raises(ValueError, match="1 of 2 points are not finite"):
        check_points([[0, 0, 0], [np.nan, 0, 0]])
    with pytest.raises(ValueError, match=r"expected \(n, 3\)"):
        check_points(np.zeros((4, 2)))
    np.testing.assert_array_equal(check_origin([[0.0], [1.0], [2.0]]), [0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="sensor origin"):
        check_origin([0.0, np.inf, 0.0])
    assert check_angular_resolution([0.002, 0.003]) == (0.002, 0.003)
    for bad in ((0.002,), (0.002, 0.0), (0.002, np.nan)):
        with pytest.raises(ValueError, match="angular_resolution"):
            check_angular_resolution(bad)
    assert check_positive("0.15", "cell_m") == 0.15
    for bad in (0, -1, np.inf):
        with pytest.raises(ValueError, match="cell_m"):
            check_positive(bad, "cell_m")


def test_rate_is_none_without_a_denominator():
    assert rate(3, 4) == 0.75 and rate(0, 5) == 0.0 and rate(0, 0) is None


def test_keys_pack_and_lookup():
    idx = np.array([[-3, 0, 7], [2, -1, 0], [2, -1, 1]])
    keys = pack_keys(idx)
    np.testing.assert_array_equal(unpack_keys(keys), idx)
    assert keys[1] < keys[2]                       # +1 along z: the next key
    pos, found = lookup(np.array([2, 5, 9]), np.array([5, 1, 9, 10]))
    assert found.tolist() == [True, False, True, False]
    assert pos[found].tolist() == [1, 2]
    pos, found = lookup(np.zeros(0, np.int64), np.array([5]))
    assert not found.any()


def test_surface_counts_count_a_sample_for_every_cell_within_the_tolerance():
    c = 0.15
    samples = np.array([[3.005, 0.07, 0.07],      # 5 mm past the face x = 3.0
                        [3.07, 0.07, 0.07],       # deep inside cell (20, 0, 0)
                        [2.9, 0.07, 0.07]])       # inside cell (19, 0, 0)
    keys = cell_keys(np.array([[3.07, 0.07, 0.07], [2.93, 0.07, 0.07], [5.0, 5.0, 5.0]]), c)
    assert surface_counts(keys, samples, c, 0.01).tolist() == [2, 2, 0]
    assert surface_counts(keys, samples, c, 0.0).tolist() == [2, 1, 0]


def test_occupied_cells_and_count_of_a_planted_cloud():
    res = (0.01, 0.01)
    origin = np.array([0.075, 0.075, 0.075])     # 3 m before the centre of cell (20, 0, 0)
    pts = np.vstack([np.full((3, 3), [3.07, 0.07, 0.07]),      # 3 >= 0.1 · 25: occupied
                     np.full((2, 3), [3.07, 0.37, 0.07])])     # 2 < 0.1 · 24.75: free
    grid = OccupancyGrid.from_cloud(PointCloud(pts, origin), angular_resolution=res)
    # face-on counts (c / (r·Δθ))²: r = 3 m, and r² = 3² + 0.3² beside it
    np.testing.assert_allclose(grid.n_max, [25.0, 0.15 ** 2 / (9.09 * 1e-4)], rtol=1e-9)
    assert grid.counts.tolist() == [3, 2] and grid.occupied_cells.tolist() == [True, False]
    q = np.array([[3.01, 0.01, 0.14], [3.01, 0.31, 0.01], [1.0, 1.0, 1.0]])
    assert grid.count(q).tolist() == [3, 2, 0]
    assert grid.occupied(q).tolist() == [True, False, False]


def test_build_model_follows_the_settings():
    rng = np.random.default_rng(0)
    pts = np.array([3.07, 0.07, 0.07]) + rng.normal(0.0, 0.01, (40, 3))
    cloud = PointCloud(pts, np.zeros(3))
    grid = build_model(cloud, angular_resolution=(0.01, 0.01), settings=Evaluation(model="grid"))
    ndt = build_model(cloud, angular_resolution=(0.01, 0.01), settings=Evaluation(model="ndt"))
    assert isinstance(grid, OccupancyGrid) and isinstance(ndt, NDTMap)
    q = np.array([[3.07, 0.07, 0.07], [3.07, 1.07, 0.07]])
    assert grid.occupied(q).tolist() == [True, False]
    assert ndt.occupied(q).tolist() == [True, False]
    coarse = build_model(cloud, angular_resolution=(0.01, 0.01),
                         settings=Evaluation(model="grid", cell_m=0.3))
    assert coarse.cell_m == 0.3


def _evaluation(sigma):
    obj = {"A": {"tp": 8, "fn": 2, "fp": 1, "tn": 9, "tpr": 0.8, "fpr": 0.1,
                 "matched_points": 40}}
    return SensorEvaluation(objects=obj, model="grid", n_points=50, n_visible={"A": 10},
                            n_positive={"A": 10}, n_negative={"A": 10}, n_false_points=10,
                            point_matched=np.ones(50, bool), point_item=np.zeros(50, int),
                            item_names=("A",), truth_sigma_m=sigma, cell_m=0.15)


def test_sensor_evaluation_reports_plain_data_and_the_absorbed_uncertainty():
    ev = _evaluation(0.02)                       # 3σ = 0.06 m <= half a cell, 0.075 m
    assert ev.uncertainty_absorbed
    assert ev.extras() == {"model": "grid", "n_points": 50, "n_false_points": 10,
                           "n_visible": {"A": 10}, "n_positive": {"A": 10},
                           "n_negative": {"A": 10}, "truth_sigma_m": 0.02,
                           "uncertainty_absorbed": True}
    block = ev.to_dict()
    assert block == ev.objects and block["A"] is not ev.objects["A"]   # a copy
    assert not _evaluation(0.03).extras()["uncertainty_absorbed"]    # 0.09 m > 0.075 m
