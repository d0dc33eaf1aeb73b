"""A campaign's rates split by parameter: pooled per value, parameters ranked
by the spread of TPR (hand-counted rows)."""

import pytest

from bumperlab.evaluation.intervals import mean_rate_interval
from bumperlab.evaluation.splits import (STORE_COLUMNS, job_rates, parameter_columns,
                                         rates_by_parameter, split_labels)


def _row(job, item, tp, fn, fp=1, tn=9, sensor="trino", **params):
    return {"job_id": job, "sensor": sensor, "kind": "trinocular", "item": item, "tp": tp,
            "fn": fn, "fp": fp, "tn": tn, "tpr": tp / (tp + fn) if tp + fn else None,
            "fpr": fp / (fp + tn), "error": None, "traceback": None, **params}


#: Six jobs, one item each: basement jobs see 2, 3, 1 of 10, corridor jobs 9, 8, 10.
COUNTS = [(2, 8), (3, 7), (1, 9), (9, 1), (8, 2), (10, 0)]


def _rows(sensor="trino"):
    return [_row(f"{j:04d}", "A", tp, fn, sensor=sensor,
                 **{"environment.preset": "basement" if j < 3 else "corridor",
                    "rig.yaw_deg": -10 if j % 2 == 0 else 10, "rig.model": "paper4"})
            for j, (tp, fn) in enumerate(COUNTS)]


def test_the_store_columns_are_the_stores():
    from bumperlab.campaign.store import COLUMNS

    assert STORE_COLUMNS == frozenset(COLUMNS.names)
    assert parameter_columns(_rows()) == ["environment.preset", "rig.yaw_deg", "rig.model"]


def test_job_rates_pool_a_jobs_items_and_skip_failures_and_empty_scenes():
    rows = [_row("0000", "A", 8, 2), _row("0000", "B", 1, 9, fp=0, tn=10),
            {**_row("0001", None, 0, 0), "tp": None, "fn": None, "tpr": None},
            {"job_id": "0002", "sensor": None, "item": None, "error": "ValueError: x"}]
    rates = job_rates(rows)
    assert list(rates) == [("0000", "trino")]
    r = rates[("0000", "trino")]
    assert (r["tp"], r["fn"], r["fp"], r["tn"]) == (9, 11, 1, 19)
    assert r["tpr"] == pytest.approx(0.45) and r["fpr"] == pytest.approx(0.05)
    assert (r["worst_item"], r["worst_item_tpr"]) == ("B", pytest.approx(0.1))


def test_split_labels_by_value_and_in_bins_of_equal_jobs():
    labels, order = split_labels(["corridor", "basement", "corridor", None])
    assert labels == ["corridor", "basement", "corridor", None]
    assert order == ["basement", "corridor"]
    assert split_labels([10, -10, 10]) == ([10, -10, 10], [-10, 10])   # numbers by value
    values = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    labels, order = split_labels(values)
    assert order == [(0.1, 0.3), (0.3, 0.5), (0.5, 0.7), (0.7, 0.9)]
    assert labels == [order[0]] * 2 + [order[1]] * 2 + [order[2]] * 2 + [order[3]] * 3
    # outer edges widen to 0.01 m steps so the smallest and largest are inside
    labels, order = split_labels([0.304, 0.5, 0.6, 0.7, 1.496, 0.8, 0.9])
    assert order[0][0] == 0.3 and order[-1][1] == 1.5 and len(order) == 4
    assert labels[0] == order[0] and labels[4] == order[-1]
    assert split_labels([1, 2, 3, 4, 5, 6, 7], max_categories=6)[1] == [
        (1.0, 2.5), (2.5, 4.0), (4.0, 5.5), (5.5, 7.0)]


def test_rates_by_parameter_pool_each_value_and_rank_by_spread():
    ranked = rates_by_parameter(_rows())
    # rig.model takes one value: nothing to split
    assert [e["parameter"] for e in ranked] == ["environment.preset", "rig.yaw_deg"]
    preset, yaw = ranked
    base, corr = preset["splits"]
    assert (base["value"], base["n_jobs"], base["tp"], base["fn"]) == ("basement", 3, 6, 24)
    assert base["tpr"] == pytest.approx(0.2) and corr["tpr"] == pytest.approx(0.9)
    assert base["tpr_ci"] == mean_rate_interval([0.2, 0.3, 0.1], [10, 10, 10])
    assert base["fpr"] == pytest.approx(0.1)
    assert base["fpr_ci"] == mean_rate_interval([0.1] * 3, [10] * 3)
    assert preset["spread"] == pytest.approx(0.7) and not preset["numeric"]
    assert (preset["lowest"], preset["highest"]) == ("basement", "corridor")
    assert preset["separated"] and base["tpr_ci"][1] < corr["tpr_ci"][0]
    # yaw -10: jobs 0, 2, 4 see 11 of 30; yaw 10: jobs 1, 3, 5 see 22 of 30
    assert [s["tpr"] for s in yaw["splits"]] == pytest.approx([11 / 30, 22 / 30])
    assert yaw["spread"] == pytest.approx(11 / 30) and (yaw["lowest"], yaw["highest"]) == (-10, 10)


def test_thin_values_do_not_rank_and_sensors_stay_apart():
    ranked = rates_by_parameter(_rows() + _rows("kinect"), min_jobs=4)
    assert [(e["sensor"], e["parameter"]) for e in ranked] == [
        ("trino", "environment.preset"), ("trino", "rig.yaw_deg"),
        ("kinect", "environment.preset"), ("kinect", "rig.yaw_deg")]
    assert all(e["spread"] is None and not e["separated"] for e in ranked)
    assert all(s["n_jobs"] == 3 for e in ranked for s in e["splits"])
