"""The 0.25 m point-to-item matching of Paper IV on planted points."""

import numpy as np
import pytest

from bumperlab.evaluation.matching import match_points


def _offset_from(item, n, distance, rng, toward):
    """n points ``distance`` from the item's surface, found by bisection on a ray."""
    start = np.asarray(toward, float)
    pts = []
    for d in rng.normal(size=(n, 3)):    # a handful of planted points
        d = d / np.linalg.norm(d)
        d[0] = -abs(d[0])                 # off the sensor-facing side
        lo, hi = 0.0, 2.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            inside = item.distance((start + mid * d)[None])[0] < distance
            lo, hi = (mid, hi) if inside else (lo, mid)
        pts.append(start + lo * d)
    return np.array(pts)


def test_planted_points_are_counted_per_item(items):
    rng = np.random.default_rng(0)
    frame, a, b, c, f, g = items
    pa = _offset_from(a, 10, 0.10, rng, (2.9, 0.45, 0.1))
    pb = _offset_from(b, 7, 0.20, rng, (2.965, -0.45, 0.2))
    pframe = _offset_from(frame, 3, 0.05, rng, (3.0875, 0.0, 1.8))
    far = np.array([[1.0, 0.0, 0.5], [2.0, 1.5, 1.0], [3.0, 0.0, 0.5], [5.0, 0.0, 1.0],
                    [2.5, 0.45, 1.5]])
    np.testing.assert_allclose(a.distance(pa), 0.10, atol=1e-9)
    m = match_points(np.vstack([pa, pb, pframe, far]), items, radius_m=0.25)
    assert m.matched_points() == {"A": 10, "B": 7, "C": 0, "F": 0, "G": 0}
    assert m.n_false == 5
    np.testing.assert_array_equal(m.flags, [True] * 20 + [False] * 5)
    assert (m.item[17:20] == 0).all()        # the frame: matched, but not counted


def test_radius_is_a_sharp_euclidean_bound(items):
    a = items[1]
    rng = np.random.default_rng(1)
    inside = _offset_from(a, 4, 0.249, rng, (2.9, 0.45, 0.1))
    outside = _offset_from(a, 4, 0.251, rng, (2.9, 0.45, 0.1))
    m = match_points(np.vstack([inside, outside]), (a,), radius_m=0.25)
    np.testing.assert_array_equal(m.flags, [True] * 4 + [False] * 4)
    assert match_points(outside, (a,), radius_m=0.3).matched_points() == {"A": 4}


def test_a_point_between_two_items_goes_to_the_nearer(items):
    b, g = items[2], items[5]               # B at y = -0.45, G at y = -0.7 (different heights)
    p = np.array([[3.0, -0.6, 0.55], [3.0, -0.55, 0.5]])
    db, dg = b.distance(p), g.distance(p)
    assert (db < 0.25).all() and (dg < 0.25).all()
    assert dg[0] < db[0] - 0.01 and db[1] < dg[1] - 0.01   # first nearer G, second nearer B
    m = match_points(p, items)
    assert m.matched_points() == {"A": 0, "B": 1, "C": 0, "F": 0, "G": 1}
    np.testing.assert_array_equal(m.item, [5, 2])


def test_nan_is_refused(items):
    with pytest.raises(ValueError, match="not finite"):
        match_points(np.array([[np.nan, 0.0, 0.0]]), items)
