import math

import numpy as np
import pytest

from bumperlab.stereo.constants import FILTERED, ORIENTATION, SOURCE_LR, SOURCE_UL
from bumperlab.stereo.fusion import fuse
from bumperlab.stereo.methods import match_capture
from bumperlab.stereo.preprocess import gradient_orientation, sobel_gradients
from bumperlab.stereo.synthetic import Layer, planted_capture
from bumperlab.stereo.types import DisparityMap

H, W = 120, 160
#: focal 100 px, baseline 0.2 m: f·B = 20 px·m, so d = 20 / Z.
FOCAL, BASELINE = 100.0, 0.2
#: distances of interest for these scenes: d in [4, 40]
# span filling off: these tests look at what each pair matched
OPTIONS = dict(min_distance_m=0.5, max_distance_m=5.0, span_fill_m=0)


def bars_capture(seed=3):
    """A textured wall at d = 8 with a dark horizontal bar (d = 24) and a
    bright vertical bar (d = 30), both 6 px thick."""
    yy, xx = np.mgrid[0:H, 0:W]
    hbar = (yy >= 50) & (yy < 56) & (xx >= 30) & (xx < 130)
    vbar = (xx >= 100) & (xx < 106) & (yy >= 15) & (yy < 105)
    layers = [Layer(8, seed=1), Layer(24, mask=hbar, value=20.0),
              Layer(30, mask=vbar, value=230.0)]
    cap, views = planted_capture((H, W), layers, focal_px=FOCAL, baseline_m=BASELINE,
                                 noise=1.0, seed=seed)
    return cap, views, hbar & ~vbar, vbar


def _found(result, mask, d):
    return int((mask & (np.abs(result.disparity - d) <= 1)).sum())


def test_a_horizontal_bar_is_found_by_the_vertical_pair_a_vertical_bar_by_the_horizontal():
    cap, _, hbar, vbar = bars_capture()
    lr = match_capture(cap, method="sparse-edge", pairs="horizontal", options=OPTIONS)
    ul = match_capture(cap, method="sparse-edge", pairs="vertical", options=OPTIONS)
    both = match_capture(cap, method="sparse-edge", pairs="both", options=OPTIONS)
    # (the bar's two ends have 2D structure: a few horizontal matches there)
    assert _found(ul, hbar, 24) > 60 and _found(lr, hbar, 24) <= 0.05 * _found(ul, hbar, 24)
    assert _found(lr, vbar, 30) > 60 and _found(ul, vbar, 30) <= 10
    assert _found(both, hbar, 24) > 60 and _found(both, vbar, 30) > 60
    # and the fused map says which pair each came from
    h_src = both.source[hbar & np.isfinite(both.disparity) & (np.abs(both.disparity - 24) <= 1)]
    v_src = both.source[vbar & np.isfinite(both.disparity) & (np.abs(both.disparity - 30) <= 1)]
    assert np.mean(h_src & SOURCE_UL > 0) > 0.9
    assert np.mean(v_src & SOURCE_LR > 0) > 0.9
    # with both pairs, Left–Right does not even try the horizontal bar's edges
    assert np.mean(both.disparity_lr.invalid[hbar] & ORIENTATION > 0) > 0.3


def _maps(d_lr, d_ul, *, f=100.0, b_lr=0.2, b_ul=0.2):
    mk = lambda d, axis, b: DisparityMap(np.asarray(d, np.float32),  # noqa: E731
                                         np.zeros(np.shape(d), np.uint8), axis,
                                         focal_px=f, baseline_m=b)
    return mk(d_lr, "horizontal", b_lr), mk(d_ul, "vertical", b_ul)


def _edge_image(angle):
    """A soft step edge through the centre whose gradient points at ``angle``."""
    yy, xx = np.mgrid[0:21, 0:21] - 10.0
    s = np.cos(angle) * xx + np.sin(angle) * yy
    return (40 + 160 / (1 + np.exp(-1.5 * s))).astype(np.uint8)


@pytest.mark.parametrize("phi", [0.0, math.pi / 2, math.pi / 4, math.pi / 3])
def test_paper4_formula_in_inverse_depth(phi):
    # unequal baselines: the same depth Z = 2 m is d = 10 px in Left–Right
    # (B 0.2 m) and d = 15 px in Up–Left (B 0.3 m); fused they must agree
    img = _edge_image(phi)
    lr, ul = _maps(np.full((21, 21), 10.0), np.full((21, 21), 15.0), b_ul=0.3)
    fz = fuse(lr, ul, left=img)
    assert fz.inverse_depth[10, 10] == pytest.approx(0.5, rel=0.02)
    assert fz.source[10, 10] == SOURCE_LR | SOURCE_UL
    # different depths: ρ = sqrt((ρ_UL sin φ)² + (ρ_LR cos φ)²), φ the
    # orientation of Left's gradient at the pixel
    gx, gy = sobel_gradients(img)
    phi_hat = float(gradient_orientation(gx, gy)[10, 10])
    assert abs(math.remainder(phi_hat - phi, math.pi)) < 0.05
    # (the consistency rule is switched off to see the blend itself)
    lr, ul = _maps(np.full((21, 21), 10.0), np.full((21, 21), 20.0))
    rho = fuse(lr, ul, left=img, consistency_px=np.inf).inverse_depth[10, 10]
    want = math.sqrt((1.0 * math.sin(phi_hat)) ** 2 + (0.5 * math.cos(phi_hat)) ** 2)
    assert rho == pytest.approx(want, rel=1e-4)


def test_disagreeing_pairs_are_dropped():
    img = _edge_image(math.pi / 4)
    # 10 px against 11 px agree within 1.5 px; 10 against 20 do not
    fz = fuse(*_maps(np.full((21, 21), 10.0), np.full((21, 21), 11.0)), left=img)
    assert np.isfinite(fz.inverse_depth[10, 10])
    fz = fuse(*_maps(np.full((21, 21), 10.0), np.full((21, 21), 20.0)), left=img)
    assert np.isnan(fz.inverse_depth[10, 10]) and fz.rejected[10, 10] == FILTERED
    assert fz.source[10, 10] == 0


def test_single_pair_values_need_a_valid_orientation():
    nan = np.full((21, 21), np.nan)
    ten = np.full((21, 21), 10.0)
    vertical_edge, horizontal_edge = _edge_image(0.0), _edge_image(math.pi / 2)
    # Left–Right alone: kept on a vertical edge, dropped on a horizontal one
    assert np.isfinite(fuse(*_maps(ten, nan), left=vertical_edge).inverse_depth[10, 10])
    fz = fuse(*_maps(ten, nan), left=horizontal_edge)
    assert np.isnan(fz.inverse_depth[10, 10]) and fz.rejected[10, 10] == ORIENTATION
    # Up–Left alone: the other way round
    assert np.isfinite(fuse(*_maps(nan, ten), left=horizontal_edge).inverse_depth[10, 10])
    assert np.isnan(fuse(*_maps(nan, ten), left=vertical_edge).inverse_depth[10, 10])


def test_fuse_needs_calibrated_maps():
    d = DisparityMap(np.ones((3, 3), np.float32), np.zeros((3, 3), np.uint8), "horizontal")
    with pytest.raises(ValueError, match="focal_px"):
        fuse(d, None)
