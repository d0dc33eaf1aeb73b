"""The working frame (a vertical pair rotated into rows), the features the
kernel reads there, the option checks, and the edge orientation helpers."""

import math

import numpy as np
import pytest

from bumperlab.stereo.masked import check_match_options, features_for, working_view
from bumperlab.stereo.pairs import (check_axis, check_pair, from_working, points_to_working,
                                    to_working)
from bumperlab.stereo.bits import mask_words, pop_pixel
from bumperlab.stereo.preprocess import (orientation_gate, sobel_gradients, structure_tensor,
                                         vertical_edge_weight)
from bumperlab.stereo.sparse_edge import DEFAULTS


def test_points_to_working_follows_the_rotation_of_the_image():
    img = np.zeros((5, 7), np.uint8)
    img[1, 4] = 9
    img[3, 0] = 5
    W = to_working(img, "vertical")
    assert W.shape == (7, 5)
    r, c = points_to_working(np.array([1, 3]), np.array([4, 0]), img.shape, "vertical")
    assert W[r, c].tolist() == [9, 5]
    assert (r.tolist(), c.tolist()) == ([4, 0], [3, 1])          # (col, h − 1 − row)
    np.testing.assert_array_equal(from_working(W, "vertical"), img)
    r, c = points_to_working(np.array([1]), np.array([4]), img.shape, "horizontal")
    assert (int(r[0]), int(c[0])) == (1, 4)


def test_working_view_writes_the_image_grid_in_place():
    grid = np.arange(35, dtype=np.float32).reshape(5, 7)
    out = np.zeros_like(grid)
    view = working_view(out, "vertical")
    assert view.shape == (7, 5) and np.shares_memory(view, out)
    view[...] = to_working(grid, "vertical")
    np.testing.assert_array_equal(out, grid)
    assert working_view(out, "horizontal") is out


def test_features_for_prefilters_along_the_search_axis():
    # rows brighten by 2 grey levels per row: no gradient along the rows
    # (horizontal search: xsobel = cap 31) but −8·2 along the working frame's
    # rows of the vertical pair (Left row y is working column h − 1 − y)
    img = np.repeat((50 + 2 * np.arange(20, dtype=np.uint8))[:, None], 16, axis=1)
    opts = dict(cost="sad", census_window=5, census_pattern="full", prefilter="xsobel")
    horizontal = features_for(img, axis="horizontal", **opts)
    vertical = features_for(img, axis="vertical", **opts)
    assert horizontal.shape == (20, 16) and vertical.shape == (16, 20)
    assert np.all(horizontal == 31)
    assert np.all(vertical[:, 1:-1] == 31 - 16)
    # without a prefilter: the image's own features, rotated
    census = features_for(img, axis="vertical", cost="census", census_window=3,
                          census_pattern="full", prefilter="none")
    from bumperlab.stereo.census import census_transform
    np.testing.assert_array_equal(census, to_working(census_transform(img, window=3),
                                                     "vertical"))


@pytest.mark.parametrize("bad, message", [
    (dict(block_size=4), "odd"), (dict(cost="ssd"), "cost"),
    (dict(census_window=7), "census_window"), (dict(census_pattern="dense"), "census_pattern"),
    (dict(uniqueness_ratio=-0.1), "uniqueness_ratio"), (dict(lr_tolerance=1.5), "integer"),
    (dict(prefilter="median"), "prefilter")])
def test_check_match_options_names_the_bad_option(bad, message):
    good = {k: DEFAULTS[k] for k in ("block_size", "cost", "census_window", "census_pattern",
                                     "uniqueness_ratio", "lr_tolerance", "prefilter")}
    check_match_options("m", **good)
    with pytest.raises(ValueError, match=message):
        check_match_options("m", **{**good, **bad})


def test_check_axis_and_check_pair_refuse_bad_input():
    check_axis("vertical")
    with pytest.raises(ValueError, match="axis"):
        check_axis("diagonal")
    a = np.zeros((4, 6), np.uint8)
    check_pair(a, a, "t")
    with pytest.raises(ValueError, match="different sizes, 6x4 and 5x4"):
        check_pair(a, np.zeros((4, 5), np.uint8), "t")
    with pytest.raises(TypeError, match="target image must be a 2D uint8"):
        check_pair(a, a.astype(np.float32), "t")


def test_mask_words_and_pop_pixel_visit_each_set_pixel_once_in_order():
    mask = np.zeros((2, 11), bool)
    mask[0, [0, 7, 8, 10]] = True
    mask8, words = mask_words(mask)
    assert mask8.shape == (2, 16) and words.shape == (2, 2) and words.dtype == np.uint64
    assert not mask8[:, 11:].any() and not words[1].any()
    seen = []
    for q in range(2):
        v = words[0, q]
        while v:
            t, v = pop_pixel(v)
            seen.append(8 * q + t)
    assert seen == [0, 7, 8, 10]


def test_structure_tensor_sums_over_the_clipped_box():
    gx = np.full((5, 5), 3, np.int16)
    gy = np.full((5, 5), 4, np.int16)
    assert structure_tensor(gx, gy, 2, 2, 1) == (81.0, 144.0, 108.0)   # 9 pixels
    assert structure_tensor(gx, gy, 0, 0, 1) == (36.0, 64.0, 48.0)     # 4 inside the image


def _edges():
    img = np.full((40, 40), 60, np.uint8)
    img[:, 20:] = 200          # a vertical edge at column 20 (rows 0–19 only below)
    img[25:, :] = 120          # a horizontal edge at row 25
    return img


def test_vertical_edge_weight_is_one_on_vertical_and_zero_on_horizontal_edges():
    gx, gy = sobel_gradients(_edges())
    assert vertical_edge_weight(gx, gy, 10, 20, 1) == pytest.approx(1.0)
    assert vertical_edge_weight(gx, gy, 25, 8, 1) == pytest.approx(0.0)
    assert vertical_edge_weight(gx, gy, 5, 5, 1) == 0.5                # flat
    diag = np.full((5, 5), 7, np.int16)
    assert vertical_edge_weight(diag, diag, 2, 2, 1) == pytest.approx(0.5)


def test_orientation_gate_sends_each_edge_to_its_pair():
    gx, gy = sobel_gradients(_edges())
    mask = np.zeros((40, 40), bool)
    mask[5:15, 20] = True                     # on the vertical edge
    mask[25, 3:12] = True                     # on the horizontal edge
    lr = np.zeros((40, 40), np.uint8)
    ul = np.zeros((40, 40), np.uint8)
    orientation_gate(gx, gy, mask_words(mask)[1], 1, math.sin(math.pi / 6) ** 2, lr, ul)
    assert lr[5:15, 20].all() and not ul[5:15, 20].any()
    assert ul[25, 3:12].all() and not lr[25, 3:12].any()
    assert not (lr.astype(bool) & ~mask).any() and not (ul.astype(bool) & ~mask).any()
