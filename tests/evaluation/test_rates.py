"""Confusion counts, rates with None denominators, the summary over scenes."""

import numpy as np
import pytest

from bumperlab.evaluation.rates import confusion, rate, summarise


def test_counts_and_rates_per_item():
    rows = confusion(("A", "B", "C"),
                     positive_item=np.array([0, 0, 0, 0, 1]),
                     positive_occupied=np.array([True, False, True, True, False]),
                     negative_item=np.array([0, 0, 1, 1, 1]),
                     negative_occupied=np.array([False, False, True, False, False]))
    assert rows["A"] == {"tp": 3, "fn": 1, "fp": 0, "tn": 2, "tpr": 0.75, "fpr": 0.0}
    assert rows["B"] == {"tp": 0, "fn": 1, "fp": 1, "tn": 2, "tpr": 0.0,
                         "fpr": pytest.approx(1 / 3)}
    assert rows["C"] == {"tp": 0, "fn": 0, "fp": 0, "tn": 0, "tpr": None, "fpr": None}
    assert list(rows) == ["A", "B", "C"]
    assert all(type(v) is int for v in list(rows["A"].values())[:4])


def test_rate_is_none_without_denominator():
    assert rate(0, 0) is None
    assert rate(1, 4) == 0.25


def test_bad_indices_are_refused():
    with pytest.raises(ValueError):
        confusion(("A",), np.array([1]), np.array([True]), np.zeros(0, int), np.zeros(0, bool))


def test_summary_mean_and_std_ignore_undefined_scenes():
    scenes = [{"A": {"tpr": 0.9, "fpr": 0.1}, "B": {"tpr": None, "fpr": 0.2}},
              {"A": {"tpr": 0.6, "fpr": 0.3}, "B": {"tpr": 0.5, "fpr": None}},
              {"A": {"tpr": 0.3, "fpr": 0.2}}]
    s = summarise(scenes)
    assert list(s) == ["A", "B"]
    assert s["A"]["tpr_mean"] == pytest.approx(0.6)
    assert s["A"]["tpr_std"] == pytest.approx(np.std([0.9, 0.6, 0.3]))
    assert s["A"]["fpr_mean"] == pytest.approx(0.2)
    assert s["A"]["n_scenes"] == 3
    assert s["B"] == {"tpr_mean": 0.5, "tpr_std": 0.0, "fpr_mean": pytest.approx(0.2),
                      "fpr_std": 0.0, "n_scenes": 2}
    s1 = summarise(scenes, ddof=1)
    assert s1["A"]["tpr_std"] == pytest.approx(0.3)       # MATLAB's std
    assert s1["B"]["tpr_std"] == 0.0                       # a single defined value


def test_summary_of_nothing_defined_is_none():
    s = summarise([{"F": {"tpr": None, "fpr": None}}])
    assert s["F"] == {"tpr_mean": None, "tpr_std": None, "fpr_mean": None, "fpr_std": None,
                      "n_scenes": 1}
    assert summarise([]) == {}
