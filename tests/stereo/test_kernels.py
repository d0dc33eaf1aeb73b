"""Parity tests of the optimised kernels against direct (slow, obvious) versions.

The window kernel pads its cost rows to a multiple of 64 slots, writes the
vertical pair's map through a view of the image grid, and finds the winner
and C2 with vector tricks; the third-view check reads census rows as 64-bit
words; smoothing runs a 3x3 Gaussian where OpenCV's 8-bit 5-tap kernel has
zero outer taps. Each must give exactly what the plain definition gives.
"""

import math

import cv2
import numpy as np
import pytest

from bumperlab.stereo.constants import (BORDER, INF_COST, LR_CHECK, NO_EDGE, ORIENTATION,
                                        OUT_OF_RANGE, UNIQUENESS)
from bumperlab.stereo.census import ad_census_transform, census_transform
from bumperlab.stereo.costs import column_dtype, kernel_features
from bumperlab.stereo.third_view import third_view_check
from bumperlab.stereo.window import match_rows, scratch
from bumperlab.stereo.masked import match_masked
from bumperlab.stereo.pairs import from_working, to_working
from bumperlab.stereo.preprocess import smooth, sobel_gradients
from bumperlab.stereo.edges import edge_map, pair_masks


def _direct_costs(ref, tgt, dmin, D, r, cost):
    """(h, w, D) window costs by direct summation; INF where the target window leaves.

    ``ref``, ``tgt``: grey values, census codes or AD-Census words (Hamming).
    """
    h, w = ref.shape
    ref, tgt = ref.astype(np.int64), tgt.astype(np.int64)
    if cost in ("census", "ad-census"):
        def dist(a, b):
            return np.vectorize(lambda v: bin(int(v)).count("1"))(a ^ b)
    else:
        def dist(a, b):
            return np.abs(a - b)
    vol = np.full((h, w, D), INF_COST, np.int64)
    for y in range(r, h - r):
        for x in range(r, w - r):
            win = ref[y - r:y + r + 1, x - r:x + r + 1]
            for k in range(D):
                xt = x - dmin - k
                if xt - r >= 0:
                    vol[y, x, k] = dist(win, tgt[y - r:y + r + 1, xt - r:xt + r + 1]).sum()
    return vol


def _direct_constraints(vol, evaluated, dmin, ratio, lr_tol, subpixel):
    """The constraints as the module docstring of ``constraints`` states them, pixel by pixel."""
    h, w, D = vol.shape
    disp = np.full((h, w), np.nan, np.float32)
    bits = np.zeros((h, w), np.uint8)
    for y in range(h):
        xs = [x for x in range(w) if evaluated[y, x]]
        rbest = {}  # target pixel -> best cost over the row's evaluated pixels
        for x in xs:
            for k in range(D):
                if vol[y, x, k] < INF_COST:
                    t = x - dmin - k
                    rbest[t] = min(rbest.get(t, INF_COST), vol[y, x, k])
        for x in xs:
            c = vol[y, x]
            c1 = c.min()
            if c1 >= INF_COST:
                bits[y, x] |= OUT_OF_RANGE
                continue
            k1 = int(np.flatnonzero(c == c1)[0])           # lowest disparity on a tie
            if D > 2 and k1 in (0, D - 1):
                bits[y, x] |= OUT_OF_RANGE
                continue
            others = [c[k] for k in range(D) if abs(k - k1) > 1]
            c2 = min(others) if others else INF_COST
            if not (c2 > c1 and c2 - c1 >= ratio * c1):
                bits[y, x] |= UNIQUENESS
                continue
            if lr_tol >= 0:
                t = x - dmin - k1
                near = min((vol[y, t + dmin + k, k] for k in range(max(0, k1 - lr_tol),
                                                                    min(D, k1 + lr_tol + 1))
                            if 0 <= t + dmin + k < w and evaluated[y, t + dmin + k]),
                           default=INF_COST)
                if rbest[t] < c1 and near > rbest[t]:
                    bits[y, x] |= LR_CHECK
                    continue
            d = float(k1 + dmin)
            if subpixel and 0 < k1 < D - 1 and c[k1 - 1] < INF_COST and c[k1 + 1] < INF_COST:
                cm, cp = float(c[k1 - 1]), float(c[k1 + 1])
                den = cm - 2.0 * c1 + cp
                if den > 0:
                    d += min(0.5, max(-0.5, 0.5 * (cm - cp) / den))
            disp[y, x] = d
    return disp, bits


@pytest.mark.parametrize("cost,pattern,block,dmin,D,lr_tol", [
    ("census", "sparse", 5, 2, 9, 1),      # uint8 costs, 64 slots for 9
    ("census", "sparse", 5, 0, 64, 1),     # exactly the slot multiple (no padding)
    ("census", "sparse", 3, 1, 70, 0),     # 128 slots for 70; most pixels near the left border
    ("census", "full", 5, 3, 12, -1),      # 24-bit codes, int16 costs, no left-right check
    ("sad", "sparse", 5, 2, 16, 1),        # grey values, int16 costs
    ("sad", "sparse", 11, 1, 8, 2),        # int32 costs
    ("ad-census", "sparse", 5, 2, 16, 1),  # byte planes, uint8 column sums, int16 costs
    ("ad-census", "sparse", 7, 0, 70, 1),  # column sums up to 224: still uint8
    ("ad-census", "sparse", 9, 1, 9, -1),  # column sums up to 288: int16
])
def test_window_kernel_equals_the_direct_definition(cost, pattern, block, dmin, D, lr_tol):
    rng = np.random.default_rng(D + block)
    h, w = 17, 83
    ref = rng.integers(0, 256, (h, w)).astype(np.uint8)
    # a shifted copy with noise, so that most pixels have a clear winner
    tgt = np.clip(np.roll(ref, -(dmin + 3), axis=1).astype(int)
                  + rng.integers(-6, 7, (h, w)), 0, 255).astype(np.uint8)
    mask = rng.random((h, w)) < 0.5
    feats = [kernel_features(a, cost, census_window=5, census_pattern=pattern) for a in (ref, tgt)]
    disp = np.empty((h, w), np.float32)
    bits = np.empty((h, w), np.uint8)
    match_rows(*feats, mask, min_disparity=dmin, num_disparities=D, block_size=block, cost=cost,
               census_window=5, census_pattern=pattern, uniqueness_ratio=0.1,
               lr_tolerance=lr_tol, subpixel=True, out_disp=disp, out_bits=bits)
    r = block // 2
    ev = mask.copy()
    ev[:r] = ev[h - r:] = False
    ev[:, :r] = ev[:, w - r:] = False
    # the direct costs of AD-Census: the Hamming distances of its 32-bit words
    direct = ([ad_census_transform(a) for a in (ref, tgt)] if cost == "ad-census" else feats)
    vol = _direct_costs(*direct, dmin, D, r, cost)
    d_ref, b_ref = _direct_constraints(vol, ev, dmin, 0.1, lr_tol, True)
    np.testing.assert_array_equal(np.isnan(disp), np.isnan(d_ref))
    np.testing.assert_allclose(disp[ev], d_ref[ev], rtol=0, atol=1e-6)
    known = np.where(mask, 0, NO_EDGE).astype(np.uint8)
    known[:r] |= BORDER
    known[h - r:] |= BORDER
    known[:, :r] |= BORDER
    known[:, w - r:] |= BORDER
    np.testing.assert_array_equal(bits, known | b_ref)
    assert np.isfinite(disp).sum() > 0 and (b_ref & (UNIQUENESS | OUT_OF_RANGE)).any()


@pytest.mark.parametrize("shape", [(40, 56), (37, 61)])
def test_vertical_map_written_in_place_equals_the_rotated_one(shape):
    rng = np.random.default_rng(shape[1])
    ref = cv2.GaussianBlur(rng.integers(0, 256, shape).astype(np.uint8), (0, 0), 1.0)
    tgt = np.roll(ref, 4, axis=0)                      # Up: the match of (y, x) is (y + 4, x)
    edge = rng.random(shape) < 0.4
    mask = edge & (rng.random(shape) < 0.7)
    opts = dict(min_disparity=1, num_disparities=16, block_size=5, cost="census",
                census_window=5, census_pattern="sparse", uniqueness_ratio=0.2,
                lr_tolerance=1, subpixel=True)
    dm = match_masked(ref, tgt, mask, axis="vertical", prefilter="none", edge_mask=edge, **opts)
    # the same through explicit rotations into the working frame and back
    feats = [to_working(census_transform(a, window=5, sparse=True), "vertical") for a in (ref, tgt)]
    wshape = feats[0].shape
    disp = np.empty(wshape, np.float32)
    bits = np.empty(wshape, np.uint8)
    match_rows(*feats, to_working(mask, "vertical"), out_disp=disp, out_bits=bits,
               edge_mask=to_working(edge, "vertical"),
               **{k: v for k, v in opts.items()})
    np.testing.assert_array_equal(dm.disparity, from_working(disp, "vertical"))
    np.testing.assert_array_equal(dm.invalid, from_working(bits, "vertical"))
    assert dm.count() > 0 and np.any(dm.invalid & ORIENTATION)


def _direct_third_view(ref, third, disp, scale, vertical, r, max_cost):
    h, w = ref.shape
    out = disp.copy()
    for y in range(r, h - r):
        for x in range(r, w - r):
            d = disp[y, x]
            if np.isnan(d):
                continue
            lo = math.floor(d * scale)
            seen = fits = False
            for k in (lo, lo + 1):
                yt, xt = (y + k, x) if vertical else (y, x - k)
                if not (r <= yt < h - r and r <= xt < w - r):
                    continue
                seen = True
                a = ref[y - r:y + r + 1, x - r:x + r + 1].astype(np.int64)
                b = third[yt - r:yt + r + 1, xt - r:xt + r + 1].astype(np.int64)
                if sum(bin(int(v)).count("1") for v in (a ^ b).ravel()) <= max_cost:
                    fits = True
                    break
            if seen and not fits:
                out[y, x] = np.nan
    return out


@pytest.mark.parametrize("axis", ["vertical", "horizontal"])
@pytest.mark.parametrize("block", [3, 5, 7])
def test_third_view_check_equals_the_direct_window_costs(axis, block):
    rng = np.random.default_rng(block)
    h, w = 33, 47                                      # the last rows reach the buffer's end
    img = cv2.GaussianBlur(rng.integers(0, 256, (h, w)).astype(np.uint8), (0, 0), 0.8)
    shift = (3, 0) if axis == "vertical" else (0, -3)
    third = np.clip(np.roll(img, shift, axis=(0, 1)).astype(int) + rng.integers(-8, 9, (h, w)),
                    0, 255).astype(np.uint8)
    ref_f, third_f = (census_transform(a, window=5, sparse=True) for a in (img, third))
    disp = np.where(rng.random((h, w)) < 0.6, rng.uniform(0, 6, (h, w)), np.nan).astype(np.float32)
    bits = np.zeros((h, w), np.uint8)
    max_cost = 0.28 * 8 * block * block
    expect = _direct_third_view(ref_f, third_f, disp, 1.0, axis == "vertical", block // 2,
                                max_cost)
    got = disp.copy()
    n = third_view_check(ref_f, third_f, got, bits, scale=1.0, third_axis=axis,
                         block_size=block, cost="census", max_cost=max_cost, reject_bit=128)
    np.testing.assert_array_equal(got, expect)
    assert n == int(np.sum(np.isnan(expect) & ~np.isnan(disp))) > 0
    assert np.array_equal(bits == 128, np.isnan(expect) & ~np.isnan(disp))


@pytest.mark.parametrize("sigma", [0.3, 0.45, 0.5, 0.8])
def test_smoothing_equals_opencvs_own_kernel_size(sigma):
    rng = np.random.default_rng(int(sigma * 100))
    for shape in [(48, 64), (7, 5), (31, 33)]:
        img = rng.integers(0, 256, shape).astype(np.uint8)
        ref = cv2.GaussianBlur(img, (0, 0), sigmaX=sigma, sigmaY=sigma,
                               borderType=cv2.BORDER_REPLICATE)
        np.testing.assert_array_equal(smooth(img, sigma), ref)
    impulse = np.zeros((9, 9), np.uint8)
    impulse[4, 4] = 255
    np.testing.assert_array_equal(
        smooth(impulse, sigma), cv2.GaussianBlur(impulse, (0, 0), sigmaX=sigma, sigmaY=sigma,
                                                 borderType=cv2.BORDER_REPLICATE))


@pytest.mark.parametrize("shape", ["square", "across"])
@pytest.mark.parametrize("width", [61, 64, 67])
def test_orientation_gate_on_any_width(width, shape):
    rng = np.random.default_rng(width)
    img = cv2.GaussianBlur(rng.integers(0, 256, (45, width)).astype(np.uint8), (0, 0), 1.5)
    # thresholds low enough for this blurred noise to have edges of both kinds
    em = edge_map(img, canny_low=40.0, canny_high=120.0)
    angle = math.pi / 6
    lr, ul = pair_masks(em, angle, dilation_shape=shape)
    gx, gy = sobel_gradients(em.image)
    fx, fy = gx.astype(float), gy.astype(float)
    jxx, jyy, jxy = fx * fx, fy * fy, fx * fy
    den = np.sqrt((jxx - jyy) ** 2 + 4 * jxy * jxy)
    with np.errstate(invalid="ignore", divide="ignore"):
        c2 = np.where(den == 0, 0.5, 0.5 * (1 + (jxx - jyy) / den))
    # square: the edge map's 3x3; across: a row for Left–Right, a column for Up–Left
    k_lr = np.ones((3, 3) if shape == "square" else (1, 3), np.uint8)
    k_ul = np.ones((3, 3) if shape == "square" else (3, 1), np.uint8)
    m = math.sin(angle) ** 2
    lr_ref = cv2.dilate((em.edges & (c2 >= m)).astype(np.uint8), k_lr) > 0
    ul_ref = cv2.dilate((em.edges & (1 - c2 >= m)).astype(np.uint8), k_ul) > 0
    np.testing.assert_array_equal(lr, lr_ref)
    np.testing.assert_array_equal(ul, ul_ref)
    assert lr.any() and ul.any()
    if shape == "across":   # a fifth or so fewer pixels than the square element
        assert lr.sum() + ul.sum() < 0.9 * sum(m.sum() for m in pair_masks(em, angle,
                                                                             dilation_shape="square"))


def test_column_sums_are_bytes_where_they_fit():
    assert column_dtype(5, "ad-census", 5, "sparse") == np.uint8      # 5 * 32 = 160
    assert column_dtype(7, "ad-census", 5, "sparse") == np.uint8      # 224
    assert column_dtype(9, "ad-census", 5, "sparse") == np.int16      # 288
    assert column_dtype(5, "sad") == np.int16
    assert column_dtype(5, "census", 5, "sparse") == np.uint8


def test_planes_rotate_plane_by_plane():
    rng = np.random.default_rng(7)
    planes = rng.integers(0, 256, (2, 13, 21)).astype(np.uint8)
    work = to_working(planes, "vertical")
    assert work.shape == (2, 21, 13) and work.flags.c_contiguous
    for p, wp in zip(planes, work):
        np.testing.assert_array_equal(wp, to_working(p, "vertical"))
    np.testing.assert_array_equal(from_working(work, "vertical"), planes)


def test_scratch_arrays_are_kept_per_name_shape_and_thread():
    import threading

    a = scratch("test.a", (3, 4), np.int16)
    assert scratch("test.a", (3, 4), np.int16) is a
    assert scratch("test.b", (3, 4), np.int16) is not a
    b = scratch("test.a", (4, 4), np.int16)
    assert b.shape == (4, 4) and b is not a
    assert scratch("test.a", (4, 4), np.uint8).dtype == np.uint8
    other = []
    t = threading.Thread(target=lambda: other.append(scratch("test.a", (4, 4), np.uint8)))
    t.start()
    t.join()
    assert other[0] is not scratch("test.a", (4, 4), np.uint8)


def test_scratch_keeps_one_array_per_shape_when_shapes_alternate():
    # the two pairs of a frame work in transposed frames, call after call
    a = scratch("test.alt", (3, 5), np.uint8)
    b = scratch("test.alt", (5, 3), np.uint8)
    assert b is not a
    assert scratch("test.alt", (3, 5), np.uint8) is a
    assert scratch("test.alt", (5, 3), np.uint8) is b
    # a bounded number of shapes: the least recently used is dropped
    c = scratch("test.alt", (2, 2), np.uint8)
    assert scratch("test.alt", (5, 3), np.uint8) is b
    assert scratch("test.alt", (2, 2), np.uint8) is c
    assert scratch("test.alt", (3, 5), np.uint8) is not a


def test_pair_masks_refuses_unknown_shapes_and_angles():
    
    img = cv2.GaussianBlur(np.random.default_rng(1).integers(0, 256, (45, 64)).astype(np.uint8),
                           (0, 0), 1.5)
    em = edge_map(img, canny_low=40.0, canny_high=120.0)
    with pytest.raises(ValueError, match="dilation_shape"):
        pair_masks(em, math.pi / 6, dilation_shape="round")
    with pytest.raises(ValueError, match="gate angle"):
        pair_masks(em, math.pi / 3)
