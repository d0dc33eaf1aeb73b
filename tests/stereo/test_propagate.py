"""Edge propagation: undecided pixels of an edge take the candidate their edge agrees with."""

import numpy as np
import pytest

from bumperlab.stereo.constants import NO_EDGE, UNIQUENESS
from bumperlab.stereo.propagate import _undecided, propagate_along_edges
from bumperlab.stereo.sparse_edge import sparse_edge


def _column_edge(h=20, gap=(8, 11), d=8.0, cand=(30.0, 8.2)):
    """A vertical edge (column 1 of 3) decided at ``d`` but for a gap of undecided rows."""
    disp = np.full((h, 3), np.nan, np.float32)
    disp[:, 1] = d
    bits = np.full((h, 3), NO_EDGE, np.uint8)
    bits[:, 1] = 0
    disp[gap[0]:gap[1], 1] = np.nan
    bits[gap[0]:gap[1], 1] = UNIQUENESS
    candidates = np.zeros((h, 3, 2), np.float32)
    candidates[gap[0]:gap[1], 1] = cand
    return disp, bits, candidates


def test_a_gap_in_an_edge_takes_the_agreeing_candidate():
    disp, bits, cand = _column_edge()
    assert propagate_along_edges(disp, bits, cand, axis="horizontal") == 3
    assert disp[8:11, 1] == pytest.approx([8.2] * 3)
    assert not bits[8:11, 1].any()


def test_a_fragment_does_not_grow_past_its_end():
    # seeds above the undecided rows only: nothing is extrapolated
    disp, bits, cand = _column_edge(h=20, gap=(8, 20))
    assert propagate_along_edges(disp, bits, cand, axis="horizontal") == 0
    assert np.isnan(disp[8:, 1]).all() and (bits[8:, 1] == UNIQUENESS).all()


def test_a_long_gap_closes_over_two_passes_from_both_ends():
    # 7 rows, reach 6: the end rows see no seed beyond the far end at first
    disp, bits, cand = _column_edge(h=40, gap=(10, 17))
    assert propagate_along_edges(disp, bits, cand, axis="horizontal", passes=1) == 5
    disp, bits, cand = _column_edge(h=40, gap=(10, 17))
    assert propagate_along_edges(disp, bits, cand, axis="horizontal", passes=2) == 7
    # 11 rows: too few seeds reach the middle (4 needed), the gap stays open
    disp, bits, cand = _column_edge(h=40, gap=(10, 21))
    assert propagate_along_edges(disp, bits, cand, axis="horizontal") == 0


def test_a_wrong_seed_is_outvoted_and_too_many_block():
    disp, bits, cand = _column_edge()
    disp[6, 1] = 30.0                                      # one wrong unique match
    assert propagate_along_edges(disp, bits, cand, axis="horizontal") == 3
    assert disp[8:11, 1] == pytest.approx([8.2] * 3)
    disp, bits, cand = _column_edge()
    disp[2:8, 1] = 30.0                                    # above: all on the other bar
    assert propagate_along_edges(disp, bits, cand, axis="horizontal") == 0


def test_neither_candidate_agrees_nothing_changes():
    disp, bits, cand = _column_edge(cand=(30.0, 14.0))
    assert propagate_along_edges(disp, bits, cand, axis="horizontal") == 0


def test_the_vertical_pair_looks_along_rows():
    disp, bits, cand = _column_edge()
    t = (np.ascontiguousarray(disp.T), np.ascontiguousarray(bits.T),
         np.ascontiguousarray(cand.transpose(1, 0, 2)))
    assert propagate_along_edges(*t, axis="vertical") == 3
    assert propagate_along_edges(*_column_edge(), axis="vertical") == 0


def test_bad_arguments_are_refused():
    disp, bits, cand = _column_edge()
    with pytest.raises(ValueError):
        propagate_along_edges(disp, bits, cand[:, :, :1], axis="horizontal")
    with pytest.raises(ValueError):
        propagate_along_edges(disp, bits, cand, axis="diagonal")
    with pytest.raises(TypeError):
        propagate_along_edges(disp.astype(np.float64), bits, cand, axis="horizontal")


def _two_bars():
    """Left and Right images: a tall dark bar (C) and a short one (B) on its rows,
    both at disparity 10 on a flat bright background."""
    left = np.full((100, 120), 200, np.uint8)
    right = left.copy()
    left[10:90, 60:67] = 40
    right[10:90, 50:57] = 40
    left[42:54, 30:37] = 40
    right[42:54, 20:27] = 40
    return left, right


def test_end_to_end_two_like_bars_on_the_same_rows():
    """The rig's B and C: a short dark bar on the rows of a tall one, both at
    disparity 10. Along their shared rows C's left edge matches B's left edge
    (at d = 40) exactly as well as its own: uniqueness rejects it; the rows of
    C above and below decide it, and no pixel gets a wrong disparity."""
    left, right = _two_bars()
    off = sparse_edge(left, right, min_disparity=0, num_disparities=64, propagate=False)
    on = sparse_edge(left, right, min_disparity=0, num_disparities=64)
    edge = np.s_[40:56, 59:62]                             # C's left edge, dilated
    assert (off.invalid[edge] == UNIQUENESS).sum() >= 2
    assert (on.invalid[edge] == UNIQUENESS).sum() == 0
    assert np.nanmax(np.abs(on.disparity - 10.0)) < 0.5    # nothing wrong anywhere
    assert np.isfinite(on.disparity).sum() > np.isfinite(off.disparity).sum()


def test_the_kernel_keeps_both_candidates_of_a_tie():
    dm = sparse_edge(*_two_bars(), min_disparity=0, num_disparities=64, propagate=False)
    tied = dm.invalid == UNIQUENESS
    c = dm.candidates[tied]
    assert tied.any()
    # every undecided pixel on C's left edge is torn between its own bar and B's
    on_c = tied[:, 59:62].any(axis=1)
    pairs = np.sort(dm.candidates[:, 59:62][tied[:, 59:62]], axis=1)
    assert pairs == pytest.approx(np.tile([10.0, 40.0], (len(pairs), 1)), abs=0.5)
    assert on_c.any() and np.isfinite(c).all()


@pytest.mark.parametrize("shape", [(1, 1), (2, 4), (3, 5), (7, 9), (13, 17), (48, 64)])
@pytest.mark.parametrize("share", [0.0, 0.1, 0.5, 1.0])
def test_the_undecided_pixels_are_those_flatnonzero_finds(shape, share):
    # the 64-bit word test, sizes that are and are not a multiple of 8, and
    # bytes that differ from UNIQUENESS by one bit (other reasons, or-ed)
    rng = np.random.default_rng(shape[0] * 100 + shape[1])
    other = rng.choice(np.array([0, UNIQUENESS - 1, UNIQUENESS + 1, UNIQUENESS | 1,
                                 UNIQUENESS ^ 0x80, 255], np.uint8), size=shape)
    bits = np.where(rng.random(shape) < share, np.uint8(UNIQUENESS), other).astype(np.uint8)
    assert np.array_equal(_undecided(bits), np.flatnonzero(bits == UNIQUENESS))
