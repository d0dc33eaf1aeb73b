"""Every method's two-pair entry point on one planted trinocular capture, the
pair ranges and pair set they are handed, and the steps after matching."""

import cv2
import numba
import numpy as np
import pytest

from bumperlab.stereo.constants import FILTERED, LR_CHECK, SOURCE_FILL, SOURCE_LR, UNIQUENESS
from bumperlab.stereo.dense import dense_views
from bumperlab.stereo.methods import pair_ranges, refine_fused
from bumperlab.stereo.middlebury import score, single_thread
from bumperlab.stereo.poi import combine_ssd_vnc, poi_views
from bumperlab.stereo.rowcol import rowcol_views
from bumperlab.stereo.span_fill import merge_fill
from bumperlab.stereo.sparse_edge import sparse_edge_views
from bumperlab.stereo.synthetic import Layer, planted_capture
from bumperlab.stereo.types import DisparityMap, FusedDepth, PairSet

D = 8     # planted disparity, both pairs (equal baselines): Z = 500·0.2/8 = 12.5 m


@pytest.fixture(scope="module")
def planted():
    cap, views = planted_capture((72, 96), [Layer(D, seed=3)], focal_px=500.0, baseline_m=0.2,
                                 noise=1.0, seed=4)
    lr, ul = pair_ranges(cap, min_distance_m=5.0, max_distance_m=20.0)
    pairs = PairSet.from_images(right=views["right"], up=views["up"], lr_range=lr,
                                ul_range=ul, focal_lr=500.0, focal_ul=500.0, baseline_lr=0.2,
                                baseline_ul=0.2)
    return cap, views, pairs


def test_pair_ranges_follow_the_distances_of_interest(planted):
    cap, _, _ = planted
    # f·B = 100 px·m: 20 m → d = 5, 5 m → d = 20, 16 disparities
    assert pair_ranges(cap, min_distance_m=5.0, max_distance_m=20.0) == ((5, 16), (5, 16))
    assert pair_ranges(cap, min_distance_m=5.0, max_distance_m=20.0,
                       num_disparities=32) == ((5, 32), (5, 32))
    half, _ = planted_capture((8, 8), [Layer(2)], baseline_m=0.2, vertical_baseline_m=0.1)
    # Up–Left f·B = 50: 20 m → 2, 5 m → 10
    assert pair_ranges(half, min_distance_m=5.0, max_distance_m=20.0) == ((5, 16), (2, 16))


def test_pair_set_from_images(planted):
    _, views, pairs = planted
    assert pairs.both and [p.name for p in pairs.each()] == ["right", "up"]
    assert pairs.up.target is views["up"] and pairs.up.axis == "vertical"
    assert pairs.right.match_kwargs() == {"axis": "horizontal", "min_disparity": 5,
                                          "num_disparities": 16, "focal_px": 500.0,
                                          "baseline_m": 0.2}
    one = PairSet.from_images(right=views["right"], lr_range=(3, 32))
    assert not one.both and one.up is None and len(one.each()) == 1
    two = PairSet.from_images(right=views["right"], up=views["up"], lr_range=(3, 32))
    assert (two.up.min_disparity, two.up.num_disparities) == (3, 32)   # ul_range defaults


@pytest.mark.parametrize("views_fn", [dense_views, rowcol_views, sparse_edge_views,
                                      lambda left, pairs: poi_views(left, pairs, cost="ssd",
                                                                    max_points=200)],
                         ids=["dense", "dense-rowcol", "sparse-edge", "poi-ssd"])
def test_every_method_finds_the_planted_disparity_in_both_pairs(planted, views_fn):
    _, views, pairs = planted
    d_lr, d_ul, grads = views_fn(views["left"], pairs)
    assert (d_lr.axis, d_ul.axis) == ("horizontal", "vertical")
    for dm in (d_lr, d_ul):
        d = dm.disparity[dm.valid]
        assert d.size >= 100
        assert np.median(np.abs(d - D)) < 0.1
        assert np.mean(np.abs(d - D) > 1) < 0.03
        assert (dm.focal_px, dm.baseline_m) == (500.0, 0.2)
    if views_fn is sparse_edge_views:
        assert [g.shape for g in grads] == [views["left"].shape] * 2
    else:
        assert grads is None


def test_rowcol_views_keep_a_single_plane_whole(planted):
    _, views, pairs = planted
    dense = dense_views(views["left"], pairs)
    filtered = rowcol_views(views["left"], pairs)
    for a, b in zip(dense[:2], filtered[:2]):
        np.testing.assert_array_equal(a.valid, b.valid)   # one disparity: nothing to filter


def _map(values, bits=None):
    d = np.array([values], np.float32)
    b = np.zeros(d.shape, np.uint8) if bits is None else np.array([bits], np.uint8)
    return DisparityMap(d, b, "horizontal", 0, 16, 500.0, 0.2)


def test_combine_ssd_vnc_keeps_agreeing_points_only():
    nan = np.nan
    ssd = _map([5.0, 6.0, nan, 7.0, 3.0], [0, 0, LR_CHECK, 0, 0])
    vnc = _map([5.5, 8.0, 4.0, nan, 3.9], [0, 0, 0, UNIQUENESS, 0])
    out = combine_ssd_vnc(ssd, vnc, agree_tolerance=1.0)
    np.testing.assert_array_equal(out.disparity[0], [5.0, nan, nan, nan, 3.0])
    assert out.invalid[0].tolist() == [0, FILTERED, LR_CHECK, UNIQUENESS, 0]
    assert (out.focal_px, out.baseline_m, out.num_disparities) == (500.0, 0.2, 16)


def _plate():
    """A dark plate at 2 m (ρ = 0.5, d = 50 px at f·B = 100) whose 3 px edge
    bands were matched, and one isolated pixel at 5 m."""
    left = np.full((20, 200), 150, np.uint8)
    left[:, 60:81] = 40
    right = np.roll(left, -50, axis=1)
    rho = np.full(left.shape, np.nan, np.float32)
    rho[:, 59:62] = rho[:, 79:82] = 0.5
    rho[10, 150] = 0.2
    src = np.where(np.isfinite(rho), SOURCE_LR, 0).astype(np.uint8)
    return left, right, FusedDepth(rho, src, np.zeros(left.shape, np.uint8))


def test_refine_fused_drops_the_unsupported_pixel_and_fills_the_plate():
    left, right, fused = _plate()
    refine_fused(fused, left, focal_px=500.0, baseline_lr_m=0.2, right=right, min_support=10,
                 span_fill_m=0.3)
    assert np.isnan(fused.inverse_depth[10, 150]) and fused.rejected[10, 150] == FILTERED
    inside = fused.inverse_depth[:, 62:79]
    np.testing.assert_allclose(inside, 0.5, atol=1e-6)
    assert np.all(fused.source[:, 62:79] == SOURCE_FILL)
    assert np.all(fused.source[:, 59:62] == SOURCE_LR)               # measured, kept
    assert np.isfinite(fused.inverse_depth).sum() == 20 * (3 + 17 + 3)


def test_refine_fused_does_nothing_by_default():
    left, right, fused = _plate()
    before = fused.inverse_depth.copy()
    refine_fused(fused, left, focal_px=500.0, baseline_lr_m=0.2, right=right)
    np.testing.assert_array_equal(fused.inverse_depth, before)
    assert not fused.rejected.any()


def test_merge_fill_writes_values_and_source_bit():
    filled = np.full((2, 4), np.nan, np.float32)
    filled[0, 1:3] = (0.25, 0.3)
    rho = np.full((2, 4), 0.1, np.float32)
    source = np.full((2, 4), SOURCE_LR, np.uint8)
    assert merge_fill(filled, rho, source, SOURCE_FILL) == 2
    np.testing.assert_allclose(rho, [[0.1, 0.25, 0.3, 0.1], [0.1] * 4])
    assert source.tolist() == [[1, 5, 5, 1], [1] * 4]


def test_score_counts_bad_pixels_against_the_truth():
    truth = np.full((10, 12), 10.0, np.float32)
    truth[:, 10:] = np.nan                               # 100 pixels with truth
    disp = np.full(truth.shape, np.nan, np.float32)
    disp[:5, :10] = 10.25                                # 50 right
    disp[5:7, :10] = 11.5                                # 20 off by 1.5
    disp[7, :10] = 7.0                                   # 10 off by 3
    disp[:, 10:] = 1.0                                   # no truth: not scored
    s = score(disp, truth)
    assert s == {"bad2": pytest.approx(10 / 80), "density": pytest.approx(0.8),
                 "false_1px": pytest.approx(30 / 80), "with_truth": 80}
    assert score(np.full(truth.shape, np.nan, np.float32), truth)["bad2"] is None
    # no ground truth at all: neither rate is defined (it divided by zero)
    none = score(disp, np.full(truth.shape, np.nan, np.float32))
    assert none["bad2"] is None and none["density"] is None and none["with_truth"] == 0


def test_single_thread_sets_one_thread_and_restores():
    cv_before, nb_before = cv2.getNumThreads(), numba.get_num_threads()
    with single_thread():
        assert cv2.getNumThreads() == 1 and numba.get_num_threads() == 1
    assert (cv2.getNumThreads(), numba.get_num_threads()) == (cv_before, nb_before)
