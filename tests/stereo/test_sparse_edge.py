import numpy as np
import pytest

from bumperlab.stereo.constants import BORDER, NO_EDGE
from bumperlab.stereo.sparse_edge import DEFAULTS, edge_map, sparse_edge
from bumperlab.stereo.synthetic import planted_pair


@pytest.mark.parametrize("axis", ["horizontal", "vertical"])
@pytest.mark.parametrize("cost", ["census", "sad"])
def test_recovers_a_planted_shift(axis, cost):
    # vertical: the Up camera is above Left, so a point appears LOWER in Up,
    # at row y + d (planted that way by planted_pair) and is found as +d
    ref, tgt, truth = planted_pair((80, 100), 7, axis=axis, seed=2, noise=1.0)
    dm = sparse_edge(ref, tgt, axis=axis, min_disparity=2, num_disparities=16, cost=cost,
                     prefilter="xsobel" if cost == "sad" else "none")
    assert dm.axis == axis
    good = dm.valid & np.isfinite(truth)
    assert good.sum() > 0.3 * dm.shape[0] * dm.shape[1]
    assert np.median(np.abs(dm.disparity[good] - 7)) < 0.2
    assert np.mean(np.abs(dm.disparity[good] - 7) > 1) < 0.02


def test_only_edge_pixels_are_matched():
    ref = np.full((40, 60), 100, np.uint8)
    ref[:, 30:] = 200                                    # one vertical step edge
    tgt = np.roll(ref, -5, axis=1)                       # disparity 5
    dm = sparse_edge(ref, tgt, min_disparity=0, num_disparities=16, cost="sad")
    edge = edge_map(ref, **{k: DEFAULTS[k] for k in ("smoothing_sigma", "canny_low",
                                                     "canny_high", "dilation")}).mask
    assert np.all(dm.invalid[~edge] & NO_EDGE)
    assert not np.any(dm.valid[~edge])
    assert np.all(dm.invalid[:2] & BORDER)
    found = dm.disparity[dm.valid]
    assert found.size and np.allclose(found, 5, atol=0.5)


def test_refuses_images_of_different_sizes_or_types():
    a = np.zeros((20, 30), np.uint8)
    with pytest.raises(ValueError, match="different sizes"):
        sparse_edge(a, np.zeros((20, 31), np.uint8), min_disparity=0, num_disparities=8)
    with pytest.raises(TypeError, match="uint8"):
        sparse_edge(a, a.astype(np.float32), min_disparity=0, num_disparities=8)
    with pytest.raises(ValueError, match="unknown option"):
        sparse_edge(a, a, min_disparity=0, num_disparities=8, blocksize=3)
    with pytest.raises(ValueError, match="odd"):
        sparse_edge(a, a, min_disparity=0, num_disparities=8, block_size=4)
