"""The window kernel's small helpers: pixel distances, cost types and slot
counts, the reasons set before matching, and the nan scans of sparse maps."""

import numpy as np
import pytest

from bumperlab.stereo.constants import BORDER, INF_COST, NO_EDGE, ORIENTATION
from bumperlab.stereo.bits import is_number, row_numbers
from bumperlab.stereo.costs import (column_dtype, cost_dtype, feature_distance, per_pixel_max,
                                    pixel_distance)
from bumperlab.stereo.window import initial_reasons, padded_slots


def test_pixel_distance_is_absolute_difference_or_hamming():
    assert pixel_distance(np.uint8(200), np.uint8(55), 0) == 145
    assert pixel_distance(np.uint8(55), np.uint8(200), 0) == 145      # no uint8 wrap-around
    assert pixel_distance(np.uint8(0b10110000), np.uint8(0b00110001), 1) == 2
    assert pixel_distance(np.uint32(0xFFFFFF), np.uint32(0), 1) == 24


def test_feature_distance_of_ad_census_planes_adds_bits_and_grey_steps():
    ref = np.zeros((2, 1, 3), np.uint8)
    tgt = np.zeros((2, 1, 3), np.uint8)
    ref[0, 0, 1], ref[1, 0, 1] = 0b11110000, 10     # census code, grey level
    tgt[0, 0, 2], tgt[1, 0, 2] = 0b00000001, 3
    assert feature_distance(ref, tgt, 0, 1, 0, 2, 2) == 5 + 7     # 5 bits differ, |10 − 3|
    assert feature_distance(ref, tgt, 0, 1, 0, 2, 1) == 5          # census plane only
    assert feature_distance(ref, tgt, 0, 1, 0, 2, 0) == 0b11110000 - 1


@pytest.mark.parametrize("block, cost, window, pattern, dtype, inf", [
    (5, "census", 3, "full", np.uint8, 255),          # 25 · 8 = 200 < 255
    (5, "ad-census", 5, "sparse", np.int16, 32767),   # 25 · (8 + 24) = 800
    (11, "sad", 5, "full", np.int16, 32767),          # 121 · 255 = 30855 < 32767
    (13, "sad", 5, "full", np.int32, INF_COST),       # 169 · 255 = 43095
])
def test_cost_dtype_is_the_narrowest_that_holds_every_window_cost(block, cost, window, pattern,
                                                                 dtype, inf):
    assert cost_dtype(block, cost, window, pattern) == (dtype, inf)
    assert block * block * per_pixel_max(cost, window, pattern) < inf


def test_column_dtype_uses_bytes_when_a_column_sum_fits():
    assert column_dtype(5, "ad-census", 5, "sparse") == np.uint8     # 5 · 32 = 160
    assert column_dtype(11, "sad") == np.int16                        # 11 · 255: cost_dtype's
    assert per_pixel_max("census", 5, "full") == 24


def test_padded_slots_round_up_to_64():
    assert [padded_slots(n) for n in (1, 64, 65, 96, 512)] == [64, 64, 128, 128, 512]


def test_initial_reasons_mark_mask_gate_and_border():
    h, w, r = 5, 6, 1
    mask = np.zeros((h, w), bool)
    mask[2, 2] = mask[0, 3] = True
    edges = mask.copy()
    edges[2, 4] = True                      # an edge pixel the gate left out
    disp = np.zeros((h, w), np.float32)
    bits = np.full((h, w), 77, np.uint8)
    initial_reasons(mask, edges, r, disp, bits)
    want = np.full((h, w), NO_EDGE, np.uint8)
    want[2, 2] = want[0, 3] = 0
    want[2, 4] = ORIENTATION
    want[[0, -1], :] |= BORDER
    want[:, [0, -1]] |= BORDER
    np.testing.assert_array_equal(bits, want)
    assert np.isnan(disp).all()
    assert bits[0, 3] == BORDER               # on the mask but within r of the top


def test_is_number_and_row_numbers_find_the_non_nan_columns():
    v = np.array([1.0, np.nan, np.inf, -0.0, -np.nan], np.float32).view(np.uint32)
    assert [bool(is_number(b)) for b in v] == [True, False, True, True, False]
    row = np.full((2, 70), np.nan, np.float32)
    row[1, [3, 33, 34, 69]] = (1.0, 2.0, 0.0, -5.0)
    xs = np.zeros(70, np.int64)
    n = row_numbers(row.view(np.uint32), 1, 0, 70, xs)
    assert xs[:n].tolist() == [3, 33, 34, 69]
    n = row_numbers(row.view(np.uint32), 1, 4, 69, xs)
    assert xs[:n].tolist() == [33, 34]
    assert row_numbers(row.view(np.uint32), 0, 0, 70, xs) == 0
