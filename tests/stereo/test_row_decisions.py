"""The constraints' building blocks called directly on planted cost rows:
uniqueness, the pass-2 decision with its two candidates, the row entry point
with a window margin, and their work buffers."""

import numpy as np
import pytest

from bumperlab.stereo.constants import (INF_COST, LR_CHECK, OUT_OF_RANGE, UNIQUENESS,
                                        describe_invalid)
from bumperlab.stereo.constraints import (check_range, decide_pixels, exclusion_window,
                                          is_unique, parabola_offset)
from bumperlab.stereo.wta import finish_row, row_workspace


@pytest.mark.parametrize("c1, c2, ratio, unique", [
    (50, 60, 0.2, True),     # (60 − 50)/50 = 0.2: exactly the ratio passes
    (50, 59, 0.2, False),    # 0.18 < 0.2
    (50, 50, 0.0, False),    # a tie is never unique, even at ratio 0
    (0, 1, 5.0, True),       # C1 = 0: any larger C2 is unique
    (0, 0, 0.0, False),
])
def test_is_unique_at_the_ratio_boundary(c1, c2, ratio, unique):
    assert is_unique(c1, c2, ratio) is unique


def _decide(row, *, D, dmin, ratio, subpixel, x=12, w=16):
    """decide_pixels on one evaluated pixel ``x`` whose costs are ``row``
    (descending disparity order, all slots exist)."""
    C = np.full((w, D), 100, np.int32)
    C[x] = row
    computed = np.zeros(w, bool)
    computed[x] = True
    kidx, _, rbest, best = row_workspace(D, np.int32, INF_COST, w)
    best[x] = row.min()
    disp = np.full(w, np.nan, np.float32)
    bits = np.zeros(w, np.uint8)
    alt = np.full((w, 2), np.nan, np.float32)
    decide_pixels(C, computed, np.array([x], np.uint64), 1, D, dmin, 0, False, ratio, -1,
                  subpixel, INF_COST, kidx, exclusion_window(D, np.int32, INF_COST), rbest, best,
                  disp, bits, alt)
    return disp[x], bits[x], alt[x]


def _row(D, costs_by_k):
    row = np.full(D, 100, np.int32)
    for k, c in costs_by_k.items():
        row[D - 1 - k] = c            # slot j holds disparity index k = D − 1 − j
    return row


def test_decide_pixels_keeps_both_candidates_of_an_ambiguous_pixel():
    # winner d = 2 + 2 = 4 at cost 40, its neighbour d = 5 at 41 (the same
    # match), a rival d = 2 + 6 = 8 at 46: uniqueness (46 − 40)/40 = 0.15
    D, dmin = 8, 2
    row = _row(D, {2: 40, 3: 41, 6: 46})
    d, bits, alt = _decide(row, D=D, dmin=dmin, ratio=0.2, subpixel=False)
    assert np.isnan(d) and bits == UNIQUENESS
    assert alt.tolist() == [4.0, 8.0]
    d, bits, alt = _decide(row, D=D, dmin=dmin, ratio=0.1, subpixel=False)
    assert d == 4.0 and bits == 0 and np.isnan(alt).all()   # accepted: no candidates written
    # sub-pixel: the parabola through (d=3: 100, d=4: 40, d=5: 41)
    d, _, _ = _decide(row, D=D, dmin=dmin, ratio=0.1, subpixel=True)
    assert d == pytest.approx(4.0 + 0.5 * (100 - 41) / (100 - 80 + 41), abs=1e-6)
    assert d == pytest.approx(4.0 + parabola_offset(100, 40, 41), abs=1e-6)


def test_decide_pixels_rejects_a_winner_at_either_end_of_the_range():
    D, dmin = 8, 2
    for k in (0, D - 1):
        d, bits, _ = _decide(_row(D, {k: 10}), D=D, dmin=dmin, ratio=0.0, subpixel=False)
        assert np.isnan(d) and bits == OUT_OF_RANGE


def test_finish_row_ignores_candidates_whose_target_window_leaves_the_image():
    # margin 2 (a 5x5 window): reference pixel 5 has no candidate with target
    # x − d < 2, i.e. d >= 4. The planted lowest cost at d = 5 must be ignored
    # and the best existing one, d = 2, win; pixel 1 has no candidate at all.
    w, D, dmin, margin = 10, 8, 0, 2
    C = np.full((w, D), 100, np.int32)
    C[5, D - 1 - 5] = 1          # d = 5: target x = 0, outside
    C[5, D - 1 - 2] = 30         # d = 2: target x = 3, inside
    computed = np.zeros(w, bool)
    computed[[1, 5]] = True
    disp = np.full(w, np.nan, np.float32)
    bits = np.zeros(w, np.uint8)
    finish_row(C, computed, dmin, margin, 0.0, -1, False, INF_COST,
               *row_workspace(D, np.int32, INF_COST, w), disp, bits)
    assert disp[5] == 2.0 and bits[5] == 0
    assert np.isnan(disp[1]) and bits[1] == OUT_OF_RANGE
    assert np.isnan(disp[[0, 2, 3, 4, 6, 7, 8, 9]]).all()   # not evaluated: untouched


def test_exclusion_window_and_row_workspace():
    assert exclusion_window(4, np.uint8, 255).tolist() == [0, 0, 0, 255, 255, 255, 0, 0, 0]
    kidx, scratch, rbest, best = row_workspace(5, np.int16, 32767, 10)
    assert kidx.tolist() == [4, 3, 2, 1, 0] and kidx.dtype == np.int16
    assert (scratch.shape, rbest.shape, best.shape) == ((5,), (15,), (10,))
    assert rbest.dtype == best.dtype == np.int16


def test_check_range_limits():
    check_range(0, 512)
    for bad in ((-1, 16), (0, 0), (0, 513)):
        with pytest.raises(ValueError, match="disparity range"):
            check_range(*bad)


def test_describe_invalid_names_the_set_bits_in_order():
    assert describe_invalid(0) == []
    assert describe_invalid(LR_CHECK | UNIQUENESS) == ["lr_check", "uniqueness"]
    assert describe_invalid(np.uint8(255)) == ["no_edge", "out_of_range", "lr_check",
                                               "uniqueness", "border", "low_texture",
                                               "orientation", "filtered"]
