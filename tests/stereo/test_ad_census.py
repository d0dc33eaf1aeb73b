"""AD-Census codes (:func:`bumperlab.stereo.census.ad_census_transform`): the
Hamming distance of two codes is the census distance plus the grey-level step."""

import numpy as np
import pytest

from bumperlab.stereo.census import (AD_LEVELS, AD_STEP, ad_census_planes, ad_census_transform,
                                     census_part, census_transform)
from bumperlab.stereo.costs import kernel_features, per_pixel_max, window_cost


def test_distance_is_census_plus_grey_steps():
    rng = np.random.default_rng(0)
    a = rng.integers(0, 256, (20, 20), dtype=np.uint8)
    b = np.clip(a.astype(int) + 40, 0, 255).astype(np.uint8)    # brighter by 40
    ca, cb = ad_census_transform(a), ad_census_transform(b)
    assert ca.dtype == np.uint32
    np.testing.assert_array_equal(census_part(ca), census_transform(a, sparse=True))
    census = window_cost(census_part(ca), census_part(cb), "census")
    steps = np.abs(np.minimum(a // AD_STEP, AD_LEVELS).astype(int)
                   - np.minimum(b // AD_STEP, AD_LEVELS).astype(int)).sum()
    assert window_cost(ca, cb, "ad-census") == census + steps
    assert steps > 0


def test_two_dark_bars_on_one_wall_differ_by_their_grey():
    """Census codes of a dark bar's edge are the same for any dark bar; the
    grey-level term tells a bar of 30 from one of 90."""
    wall = np.full((9, 20), 200, np.uint8)
    dark, grey = wall.copy(), wall.copy()
    dark[:, 8:12] = 30
    grey[:, 8:12] = 90
    win = (slice(2, 7), slice(6, 11))
    assert window_cost(census_transform(dark, sparse=True)[win],
                       census_transform(grey, sparse=True)[win], "census") == 0
    assert window_cost(ad_census_transform(dark)[win], ad_census_transform(grey)[win],
                       "ad-census") > 0


def test_per_pixel_maximum_and_bad_pattern():
    assert per_pixel_max("ad-census", 5, "sparse") == 8 + AD_LEVELS
    assert per_pixel_max("census", 5, "full") == 24 and per_pixel_max("sad") == 255
    with pytest.raises(ValueError, match="8-bit census"):
        ad_census_transform(np.zeros((8, 8), np.uint8), window=5, sparse=False)


def test_planes_hold_the_words_census_and_grey_level():
    rng = np.random.default_rng(1)
    a = rng.integers(0, 256, (23, 31), dtype=np.uint8)
    b = rng.integers(0, 256, (23, 31), dtype=np.uint8)
    pa, pb = ad_census_planes(a), ad_census_planes(b)
    assert pa.shape == (2, 23, 31) and pa.dtype == np.uint8
    np.testing.assert_array_equal(pa[0], census_transform(a, sparse=True))
    np.testing.assert_array_equal(pa[1], np.minimum(a // AD_STEP, AD_LEVELS))
    assert census_part(pa) is not None and np.shares_memory(census_part(pa), pa)
    # the words' per-pixel Hamming distance = census Hamming + |Δ level|
    wa, wb = ad_census_transform(a), ad_census_transform(b)
    hamming = np.vectorize(lambda v: bin(int(v)).count("1"))
    planes = (hamming(pa[0] ^ pb[0])
              + np.abs(pa[1].astype(int) - pb[1].astype(int)))
    np.testing.assert_array_equal(hamming(wa ^ wb), planes)
    np.testing.assert_array_equal(kernel_features(a, "ad-census", census_window=5,
                                                  census_pattern="sparse"), pa)
    with pytest.raises(ValueError, match="8-bit census"):
        ad_census_planes(a, window=5, sparse=False)
