import numpy as np
import pytest

from bumperlab.stereo.census import census_offsets, census_transform
from bumperlab.stereo.costs import window_cost
from bumperlab.stereo.window import match_rows
from bumperlab.stereo.wta import winner_takes_all


def _census_reference(img, window, sparse):
    r = window // 2
    pad = np.pad(img, r, mode="edge")
    out = np.zeros(img.shape, np.int64)
    for dy, dx in census_offsets(window, sparse):
        nb = pad[r + dy:r + dy + img.shape[0], r + dx:r + dx + img.shape[1]]
        out = (out << 1) | (nb < img)
    return out


@pytest.mark.parametrize("window,sparse,dtype", [(3, False, np.uint8), (5, False, np.uint32),
                                                  (5, True, np.uint8)])
def test_census_matches_its_definition(window, sparse, dtype):
    img = np.random.default_rng(0).integers(0, 256, (17, 23)).astype(np.uint8)
    codes = census_transform(img, window=window, sparse=sparse)
    assert codes.dtype == dtype
    np.testing.assert_array_equal(codes.astype(np.int64), _census_reference(img, window, sparse))


def test_window_costs():
    a = np.array([[1, 2], [3, 4]])
    b = np.array([[2, 2], [3, 6]])
    assert window_cost(a, b, "sad") == 3
    assert window_cost(a, b, "ssd") == 5
    assert window_cost(a, 2 * a + 7, "vnc") == pytest.approx(1.0)   # gain and offset
    assert window_cost(a, -a, "vnc") == pytest.approx(-1.0)
    assert window_cost(np.array([[0b1010]]), np.array([[0b0110]]), "census") == 2
    assert np.isnan(window_cost(a, np.ones((2, 2)), "vnc"))
    with pytest.raises(ValueError):
        window_cost(a, np.ones((3, 3)), "sad")


def _brute_volume(ref, tgt, dmin, D, r, cost):
    """Window costs by direct summation, (h, w, D), INF where the target
    window leaves the image; the parity oracle of the running-sum kernel."""
    h, w = ref.shape
    if cost == "census":
        ref = census_transform(ref, window=5, sparse=True).astype(np.int64)
        tgt = census_transform(tgt, window=5, sparse=True).astype(np.int64)
        dist = lambda a, b: np.vectorize(lambda v: bin(int(v)).count("1"))(a ^ b)  # noqa: E731
    else:
        ref, tgt = ref.astype(np.int64), tgt.astype(np.int64)
        dist = lambda a, b: np.abs(a - b)  # noqa: E731
    vol = np.full((h, w, D), 2**22 - 1, np.int64)
    for y in range(r, h - r):
        for x in range(r, w - r):
            win = ref[y - r:y + r + 1, x - r:x + r + 1]
            for k in range(D):
                xt = x - dmin - k
                if xt - r < 0:
                    continue
                vol[y, x, k] = dist(win, tgt[y - r:y + r + 1, xt - r:xt + r + 1]).sum()
    return vol


@pytest.mark.parametrize("cost", ["sad", "census"])
def test_running_sum_kernel_equals_direct_window_sums(cost):
    rng = np.random.default_rng(4)
    ref = rng.integers(0, 256, (14, 30)).astype(np.uint8)
    tgt = rng.integers(0, 256, (14, 30)).astype(np.uint8)
    mask = rng.random(ref.shape) < 0.4       # a sparse mask: runs of every length
    dmin, D, r = 2, 9, 2
    feats = [census_transform(a, window=5, sparse=True) if cost == "census" else a
             for a in (ref, tgt)]
    disp = np.empty(ref.shape, np.float32)
    bits = np.empty(ref.shape, np.uint8)
    match_rows(*feats, mask, min_disparity=dmin, num_disparities=D, block_size=2 * r + 1,
               cost=cost, census_window=5, census_pattern="sparse", uniqueness_ratio=0.1,
               lr_tolerance=1, subpixel=True, out_disp=disp, out_bits=bits)
    vol = _brute_volume(ref, tgt, dmin, D, r, cost)
    ev = mask.copy()
    ev[:r] = ev[-r:] = False
    ev[:, :r] = ev[:, -r:] = False
    d_ref, _ = winner_takes_all(vol, min_disparity=dmin, uniqueness_ratio=0.1, lr_tolerance=1,
                                evaluated=ev)
    np.testing.assert_array_equal(np.isnan(disp), np.isnan(d_ref))
    np.testing.assert_allclose(disp[~np.isnan(disp)], d_ref[~np.isnan(d_ref)], atol=1e-5)
    assert np.isfinite(disp).sum() > 0
