import numpy as np
import pytest

from bumperlab.errors import InputError
from bumperlab.stereo.middlebury import _opencv, evaluate_motorcycle, load_motorcycle, truth_range


def test_ground_truth_convention_is_left_referenced_match_at_x_minus_d():
    # cv2.StereoBM (Left reference, Right match at x − d) agrees with the
    # shipped ground truth; scikit-image's docstring states the reverse
    left, right, truth = load_motorcycle(0.125)
    dmin, num = truth_range(truth)
    d = _opencv("opencv-bm", left, right, dmin, num)
    ok = np.isfinite(d) & np.isfinite(truth)
    assert np.median(np.abs(d[ok] - truth[ok])) < 1.0


def test_scale_halves_the_disparities():
    _, _, full = load_motorcycle(0.25)
    _, _, half = load_motorcycle(0.125)
    assert half.shape == (250, 370)
    assert np.nanmax(half) == pytest.approx(np.nanmax(full) / 2, rel=0.05)
    with pytest.raises(ValueError):
        load_motorcycle(0.5)


def test_quarter_size_sparse_edge_and_dense_no_worse_than_stereobm():
    res = evaluate_motorcycle(methods=["sparse-edge", "dense", "opencv-bm"], repeats=1)
    m = res["methods"]
    assert set(m["sparse-edge"]) >= {"bad2", "density", "ms"}
    assert m["sparse-edge"]["bad2"] <= m["opencv-bm"]["bad2"]
    assert m["dense"]["bad2"] <= m["opencv-bm"]["bad2"]
    assert 0.1 < m["sparse-edge"]["density"] < m["dense"]["density"]
    assert res["num_disparities"] % 16 == 0


def test_poi_combination_has_fewer_false_matches_and_fewer_matches():
    res = evaluate_motorcycle(methods=["poi-ssd", "poi-vnc", "poi-ssd-vnc"], scale=0.125,
                              repeats=1)["methods"]
    both = res["poi-ssd-vnc"]
    for single in ("poi-ssd", "poi-vnc"):
        assert both["false_match_share"] < res[single]["false_match_share"]
        assert both["matches"] < res[single]["matches"]


def test_unknown_methods_are_refused_as_the_users_input():
    # the names come from the command line (--methods): bad input, exit 2
    with pytest.raises(InputError, match="unknown method.*sgm.*one of sparse-edge, dense"):
        evaluate_motorcycle(methods=["sgm"])
