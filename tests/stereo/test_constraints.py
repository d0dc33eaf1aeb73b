import numpy as np
import pytest

from bumperlab.stereo.constants import INF_COST, LR_CHECK, OUT_OF_RANGE, UNIQUENESS
from bumperlab.stereo.constraints import disparity_range
from bumperlab.stereo.wta import winner_takes_all


def test_disparity_range_of_the_bumper_defaults():
    # f·B = 100 px·m: 10 m → d = 10, 1 m → d = 100; count rounded to 16
    assert disparity_range(500.0, 0.2, 1.0, 10.0) == (10, 96)
    assert disparity_range(500.0, 0.2, 1.0, 10.0, multiple=1) == (10, 91)


@pytest.mark.parametrize("args", [(0.0, 0.2, 1, 10), (500.0, 0.2, 5, 2), (500.0, -1, 1, 10)])
def test_disparity_range_refuses_bad_input(args):
    with pytest.raises(ValueError):
        disparity_range(*args)


def _volume(w=12, D=8, base=100):
    return np.full((1, w, D), base, np.int32)


def test_wta_finds_planted_minimum_with_subpixel_parabola():
    vol = _volume()
    x = 9
    # a parabola with its vertex at d = 3.25: C(d) = 10 + 8 (d − 3.25)²
    for k in range(8):
        vol[0, x, k] = round(10 + 8 * (k - 3.25) ** 2)
    d, bits = winner_takes_all(vol, lr_tolerance=-1, evaluated=_only(x, 12))
    assert d[0, x] == pytest.approx(3.25, abs=0.05)
    assert bits[0, x] == 0


def _only(x, w):
    ev = np.zeros((1, w), bool)
    ev[0, x] = True
    return ev


def test_uniqueness_rejects_an_ambiguous_match_and_keeps_a_clear_one():
    vol = _volume()
    vol[0, 9, 2] = 50
    vol[0, 9, 6] = 55          # second best outside ±1: C = (55 − 50)/50 = 0.1
    d, bits = winner_takes_all(vol, uniqueness_ratio=0.2, lr_tolerance=-1, evaluated=_only(9, 12))
    assert np.isnan(d[0, 9]) and bits[0, 9] & UNIQUENESS
    d, bits = winner_takes_all(vol, uniqueness_ratio=0.05, lr_tolerance=-1,
                               evaluated=_only(9, 12), subpixel=False)
    assert d[0, 9] == 2.0


def test_uniqueness_ignores_the_winners_neighbours_but_rejects_ties():
    vol = _volume()
    vol[0, 9, 2] = 50
    vol[0, 9, 3] = 51          # a neighbour: the same match, not a rival
    d, _ = winner_takes_all(vol, uniqueness_ratio=0.5, lr_tolerance=-1, evaluated=_only(9, 12))
    assert np.isfinite(d[0, 9])
    vol[0, 9, 6] = 50          # an exact tie far away
    d, bits = winner_takes_all(vol, uniqueness_ratio=0.0, lr_tolerance=-1, evaluated=_only(9, 12))
    assert np.isnan(d[0, 9]) and bits[0, 9] & UNIQUENESS


def test_left_right_check_rejects_a_pixel_whose_target_prefers_another():
    # reference pixels 8 and 10 both claim target pixel 6 (d = 2 and d = 4);
    # pixel 10 matches it better, so pixel 8 is occluded and must go
    vol = _volume()
    vol[0, 8, 2] = 30
    vol[0, 10, 4] = 10
    d, bits = winner_takes_all(vol, lr_tolerance=0, subpixel=False)
    assert d[0, 10] == 4.0
    assert np.isnan(d[0, 8]) and bits[0, 8] & LR_CHECK


def test_no_candidate_inside_the_target_is_out_of_range():
    vol = _volume()
    vol[0, 3, :] = INF_COST
    d, bits = winner_takes_all(vol, lr_tolerance=-1)
    assert np.isnan(d[0, 3]) and bits[0, 3] & OUT_OF_RANGE


def test_refined_disparity_equals_the_parabola_on_the_cost_row():
    # the direct form: index k's disparity, plus the vertex offset of the
    # parabola through its cost and its two neighbours' where both exist
    from bumperlab.stereo.constraints import parabola_offset, refined_disparity

    rng = np.random.default_rng(3)
    D, dmin, inf = 12, 5, 255
    row = rng.integers(0, 60, D).astype(np.int64)
    row[[2, 9]] = inf                      # two slots without a candidate
    for j0 in (0, 3):
        for k in range(D):
            j = D - 1 - k
            want = float(k + dmin)
            if j0 < j < D - 1 and row[j + 1] < inf and row[j - 1] < inf:
                want += parabola_offset(row[j + 1], row[j], row[j - 1])
            got = refined_disparity(row[min(j + 1, D - 1)], row[j], row[max(j - 1, 0)], k, j0,
                                    D, dmin, True, inf)
            assert got == want
            assert refined_disparity(row[min(j + 1, D - 1)], row[j], row[max(j - 1, 0)], k, j0,
                                     D, dmin, False, inf) == float(k + dmin)
