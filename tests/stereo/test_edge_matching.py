"""Sparse edge stereo's steps one at a time: match_edges on a prepared
reference, its uniqueness candidates, the option split and the cost bound."""

import numpy as np
import pytest

from bumperlab.stereo.constants import NO_EDGE, ORIENTATION, UNIQUENESS
from bumperlab.stereo.sparse_edge import (DEFAULTS, EdgeMap, edge_map, match_edges,
                                          max_window_cost, split_options, target_image)
from bumperlab.stereo.synthetic import planted_pair


@pytest.mark.parametrize("axis", ["horizontal", "vertical"])
def test_match_edges_recovers_a_planted_shift_on_the_edge_pixels(axis):
    ref, tgt, _ = planted_pair((60, 80), 6, axis=axis, seed=1)
    e = edge_map(ref)
    assert isinstance(e, EdgeMap) and e.mask.sum() > 0.5 * e.mask.size
    dm = match_edges(e, target_image(tgt), axis=axis, min_disparity=0, num_disparities=16,
                     focal_px=500.0, baseline_m=0.2)
    assert dm.axis == axis and (dm.focal_px, dm.baseline_m) == (500.0, 0.2)
    # every pixel off the dilated edges is marked, none of them matched
    np.testing.assert_array_equal((dm.invalid & NO_EDGE) > 0, ~e.mask)
    assert not dm.valid[~e.mask].any()
    d = dm.disparity[dm.valid]
    assert d.size > 0.7 * e.mask.sum()
    assert np.median(np.abs(d - 6)) < 0.05 and np.max(np.abs(d - 6)) <= 1.0


def test_match_edges_keeps_the_two_candidates_of_a_repeated_bar():
    # two identical dark bars 20 px apart, shifted by 5: the second bar's edges
    # match it (d = 5) and the first bar (d = 25) equally well (a tie),
    # the first bar's only at d = 5 (its rival would be d = −15)
    ref = np.full((30, 90), 100, np.uint8)
    ref[:, 30:34] = 40
    ref[:, 50:54] = 40
    e = edge_map(ref)
    dm = match_edges(e, target_image(np.roll(ref, -5, axis=1)), min_disparity=0,
                     num_disparities=32, subpixel=False)
    row = 15
    first = [x for x in range(26, 38) if e.mask[row, x]]
    second = [x for x in range(46, 58) if e.mask[row, x]]
    assert len(first) >= 4 and len(second) >= 4
    assert dm.disparity[row, first].tolist() == [5.0] * len(first)
    assert np.all(dm.invalid[row, second] == UNIQUENESS)
    assert dm.candidates[row, second].tolist() == [[5.0, 25.0]] * len(second)


def test_match_edges_marks_gated_edge_pixels_orientation():
    ref, tgt, _ = planted_pair((40, 60), 4, seed=3)
    e = edge_map(ref)
    gated = e.mask.copy()
    gated[:, :30] = False                      # the gate gave the left half to the other pair
    dm = match_edges(EdgeMap(e.image, e.edges, gated, e.gx, e.gy), target_image(tgt),
                     min_disparity=0, num_disparities=16, edge_mask=e.mask)
    left = e.mask[:, :30]
    assert np.all(dm.invalid[:, :30][left] & ORIENTATION)
    assert not dm.valid[:, :30].any()
    assert np.all(dm.invalid[:, :30][~left] & NO_EDGE)


def test_target_image_is_prepared_like_the_reference():
    ref, tgt, _ = planted_pair((30, 40), 3, seed=5)
    np.testing.assert_array_equal(target_image(tgt), edge_map(tgt).image)
    assert target_image(tgt, smoothing_sigma=0.0) is tgt
    assert not np.array_equal(target_image(tgt), tgt)             # σ = 0.5 smooths
    with pytest.raises(TypeError, match="uint8"):
        target_image(tgt.astype(float))


def test_split_options_fills_defaults_and_refuses_unknown_keys():
    edge, match = split_options({"block_size": 3, "canny_low": 10.0, "propagate": False})
    assert edge == {"smoothing_sigma": 0.5, "canny_low": 10.0, "canny_high": 145.0,
                    "dilation": 3}
    assert match == {**{k: DEFAULTS[k] for k in match}, "block_size": 3}
    assert set(match) == {"block_size", "cost", "census_window", "census_pattern", "prefilter",
                          "uniqueness_ratio", "lr_tolerance", "subpixel"}
    with pytest.raises(ValueError, match="unknown option"):
        split_options({"blocksize": 3})


def test_max_window_cost_of_each_cost():
    assert max_window_cost(5, "ad-census", 5, "sparse") == 25 * (8 + 24)
    assert max_window_cost(5, "census", 5, "full") == 25 * 24
    assert max_window_cost(3, "sad", 5, "full") == 9 * 255
