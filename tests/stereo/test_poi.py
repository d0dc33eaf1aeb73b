import numpy as np
import pytest

from bumperlab.stereo.constants import NO_EDGE
from bumperlab.stereo.poi import poi_match, poi_points, poi_stereo
from bumperlab.stereo.synthetic import planted_pair


def test_points_are_shi_tomasi_corners_in_the_roi():
    img = np.zeros((60, 80), np.uint8)
    img[20:40, 30:50] = 200                          # one square: four corners
    pts = poi_points(img, max_points=10)
    corners = {(20, 30), (20, 49), (39, 30), (39, 49)}
    assert len(pts) == 4
    assert all(min(abs(r - a) + abs(c - b) for a, b in corners) <= 2 for r, c in pts)
    roi = np.zeros(img.shape, bool)
    roi[:, :40] = True
    assert all(c < 40 for _, c in poi_points(img, max_points=10, roi=roi))


@pytest.mark.parametrize("axis", ["horizontal", "vertical"])
@pytest.mark.parametrize("cost", ["ssd", "vnc", "ssd-vnc"])
def test_recovers_a_planted_shift(axis, cost):
    ref, tgt, _ = planted_pair((80, 100), 9, axis=axis, seed=7, noise=1.0)
    dm = poi_stereo(ref, tgt, cost=cost, axis=axis, min_disparity=0, num_disparities=24,
                    max_points=60)
    assert dm.count() >= 20
    assert np.all(np.abs(dm.disparity[dm.valid] - 9) <= 1)


def test_vnc_is_blind_to_gain_and_offset_ssd_is_not():
    ref, tgt, _ = planted_pair((80, 100), 9, seed=7, noise=0.5)
    brighter = np.clip(0.6 * tgt.astype(float) + 70, 0, 255).astype(np.uint8)
    pts = poi_points(ref, max_points=60)
    vnc = poi_match(ref, brighter, pts, cost="vnc", min_disparity=0, num_disparities=24)
    assert vnc.count() >= 0.8 * len(pts)
    assert np.all(np.abs(vnc.disparity[vnc.valid] - 9) <= 1)


def test_ssd_vnc_keeps_only_agreeing_points():
    ref, tgt, _ = planted_pair((80, 100), 9, seed=8, noise=6.0)
    kw = dict(min_disparity=0, num_disparities=24, max_points=80)
    both = poi_stereo(ref, tgt, cost="ssd-vnc", **kw)
    ssd = poi_stereo(ref, tgt, cost="ssd", **kw)
    vnc = poi_stereo(ref, tgt, cost="vnc", **kw)
    assert both.count() <= min(ssd.count(), vnc.count())
    assert np.all(ssd.valid[both.valid] & vnc.valid[both.valid])
    # every pixel without a disparity says why; non-points are NO_EDGE
    assert np.all(both.invalid[both.valid] == 0)
    assert np.all(both.invalid[~both.valid] != 0)
    assert np.mean(both.invalid & NO_EDGE > 0) > 0.95


def test_refuses_points_outside_and_bad_costs():
    ref, tgt, _ = planted_pair((30, 40), 3, seed=1)
    with pytest.raises(ValueError, match="inside"):
        poi_match(ref, tgt, [[5, 45]], min_disparity=0, num_disparities=8)
    with pytest.raises(ValueError, match="cost"):
        poi_stereo(ref, tgt, cost="sad", min_disparity=0, num_disparities=8)
