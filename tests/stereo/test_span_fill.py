"""Span filling (:mod:`bumperlab.stereo.span_fill`): the untextured inside of a
surface between edges of one depth, and the holes it must leave alone."""

import numpy as np
import pytest

from bumperlab.stereo.constants import SOURCE_FILL
from bumperlab.stereo.methods import match_capture
from bumperlab.stereo.span_fill import span_fill
from bumperlab.stereo.synthetic import Layer, planted_capture, texture

F, B = 500.0, 0.2                       # f·B = 100 px·m


def _plate(shape, lo, hi, *, inside=60, outside=150, axis=1):
    """A flat image, darker from index lo to hi along ``axis`` (a plate on a wall)."""
    img = np.full(shape, outside, np.uint8)
    idx = [slice(None), slice(None)]
    idx[axis] = slice(lo, hi + 1)
    img[tuple(idx)] = inside
    return img


def _edges(shape, cols, rho):
    """An inverse-depth map known only on the given columns (matched edges)."""
    out = np.full(shape, np.nan, np.float32)
    out[:, cols] = rho
    return out


def test_fills_a_flat_span_between_edges_at_their_depth():
    left = _plate((30, 200), 50, 80)
    rho = _edges(left.shape, [50, 80], 0.3)            # d = 30 px: 30 px ↔ 0.2 m at 3.3 m
    filled = span_fill(rho, left, focal_px=F, right=np.roll(left, -30, axis=1),
                       baseline_lr_m=B)
    assert np.isfinite(filled[:, 51:80]).all()
    np.testing.assert_allclose(filled[:, 51:80], 0.3, rtol=1e-6)
    assert not np.isfinite(filled[:, :50]).any() and not np.isfinite(filled[:, 81:]).any()
    assert not np.isfinite(filled[:, [50, 80]]).any()  # known pixels are not returned


def test_interpolates_inverse_depth_linearly_on_a_slanted_plane():
    left = _plate((10, 200), 60, 80)
    rho = np.full(left.shape, np.nan, np.float32)
    rho[:, 60], rho[:, 80] = 0.30, 0.31                 # 1 px of disparity over 20 px
    filled = span_fill(rho, left, focal_px=F, right=np.roll(left, -30, axis=1),
                       baseline_lr_m=B)
    np.testing.assert_allclose(filled[0, 70], 0.305, atol=1e-6)


@pytest.mark.parametrize("span_m, filled_expected", [(0.3, True), (0.1, False)])
def test_span_longer_than_span_fill_m_is_left(span_m, filled_expected):
    left = _plate((10, 300), 100, 140)
    rho = _edges(left.shape, [100, 140], 0.5)          # 39 px at 2 m = 0.16 m
    filled = span_fill(rho, left, focal_px=F, right=np.roll(left, -50, axis=1),
                       baseline_lr_m=B, span_fill_m=span_m)
    assert bool(np.isfinite(filled[:, 101:140]).all()) is filled_expected


def test_ends_at_different_depths_are_not_bridged():
    left = _plate((10, 200), 60, 80)
    rho = np.full(left.shape, np.nan, np.float32)
    rho[:, 60], rho[:, 80] = 0.30, 0.25                 # 5 px apart: foreground vs background
    assert not np.isfinite(span_fill(rho, left, focal_px=F, right=np.roll(left, -30, axis=1),
                                     baseline_lr_m=B)).any()


def test_noisy_dark_surface_is_filled_textured_hole_is_not():
    """Noise relative to the span's own pixel noise: a dark plate with σ = 8
    grey levels (a black surface after the gamma) is filled; a gap showing a
    textured background at another depth is not."""
    rng = np.random.default_rng(0)
    h, w, d = 40, 240, 30
    plate = _plate((h, w), 80, 110, inside=40).astype(float) + rng.normal(0, 8, (h, w))
    right = np.roll(_plate((h, w), 80, 110, inside=40), -d, axis=1) + rng.normal(0, 8, (h, w))
    rho = _edges((h, w), [80, 110], d / (F * B))
    filled = span_fill(rho, np.clip(plate, 0, 255).astype(np.uint8), focal_px=F,
                       right=np.clip(right, 0, 255).astype(np.uint8), baseline_lr_m=B)
    assert np.isfinite(filled[:, 81:110]).mean() > 0.9
    # a hole: brick-like texture at d = 10 seen between two bars at d = 30
    bg = texture((h, w), seed=3, sigma=2.0).astype(np.float32)
    left = bg.copy()
    right = np.roll(bg, -10, axis=1)
    hole = span_fill(rho, left.astype(np.uint8), focal_px=F, right=right.astype(np.uint8),
                     baseline_lr_m=B)
    assert not np.isfinite(hole[:, 81:110]).any()


def test_columns_are_filled_and_checked_in_the_up_view():
    up_shift = 30
    left = _plate((120, 60), 30, 55, axis=0)
    up = np.roll(left, up_shift, axis=0)
    rho = np.full(left.shape, np.nan, np.float32)
    rho[30, :], rho[55, :] = 0.3, 0.3                   # top and bottom edge of a lying plate
    filled = span_fill(rho, left, focal_px=F, up=up, baseline_ul_m=B)
    assert np.isfinite(filled[31:55, :]).all()
    # the Up view shows texture where the plane maps: refuted
    up_textured = np.where(np.arange(120)[:, None] >= 30 + up_shift,
                           texture(up.shape, seed=5, sigma=1.5), up)
    refuted = span_fill(rho, left, focal_px=F, up=up_textured, baseline_ul_m=B)
    assert not np.isfinite(refuted[31:55, :]).any()


def test_the_background_between_two_bars_is_not_taken_for_a_plate():
    """Figure or ground: two dark bars at one depth with the same flat wall
    between and beyond them (the test frame's uprights, the U of the cable):
    no image tells a hole from a plate as grey as the wall, so it stays open;
    a plate darker than the wall is filled."""
    wall = np.full((20, 200), 150, np.uint8)
    wall[:, 57:61] = wall[:, 80:84] = 30                # bars 4 px wide
    rho = np.full(wall.shape, np.nan, np.float32)
    rho[:, 56:62] = rho[:, 79:85] = 0.3                 # their edge bands
    hole = span_fill(rho, wall, focal_px=F, right=np.roll(wall, -30, axis=1),
                     baseline_lr_m=B)
    assert not np.isfinite(hole).any()
    plate = wall.copy()
    plate[:, 61:80] = 90
    filled = span_fill(rho, plate, focal_px=F, right=np.roll(plate, -30, axis=1),
                       baseline_lr_m=B)
    assert np.isfinite(filled[:, 62:79]).all()


def test_a_view_that_sees_another_grey_there_refutes_the_span():
    left = _plate((10, 200), 50, 80)
    rho = _edges(left.shape, [50, 80], 0.3)
    unshifted = span_fill(rho, left, focal_px=F, right=left.copy(), baseline_lr_m=B)
    assert not np.isfinite(unshifted).any()     # Right shows the wall (150) where 60 belongs


def test_bad_input_is_refused():
    rho = np.full((10, 10), np.nan, np.float32)
    img = np.zeros((10, 10), np.uint8)
    with pytest.raises(ValueError, match="right or the up"):
        span_fill(rho, img, focal_px=F)
    with pytest.raises(ValueError, match="same 2D shape"):
        span_fill(rho, np.zeros((5, 10), np.uint8), focal_px=F, right=img, baseline_lr_m=B)
    with pytest.raises(ValueError, match=">= 0"):
        span_fill(rho, img, focal_px=F, right=img, baseline_lr_m=B, span_fill_m=-1)


def test_off_returns_nothing():
    left = _plate((10, 200), 50, 80)
    rho = _edges(left.shape, [50, 80], 0.3)
    out = span_fill(rho, left, focal_px=F, right=left, baseline_lr_m=B, span_fill_m=0)
    assert not np.isfinite(out).any()


def test_sparse_edge_fills_an_untextured_plate_in_front_of_texture():
    """End to end: a plate (d = 30, 40x24 px, 0.27 x 0.16 m at 3.3 m) with a
    textured rim and a flat grey inside, before a textured wall (d = 10).
    Sparse edges give its rim only; with filling its inside is measured at its
    depth, and the wall beside it keeps its own depth."""
    h, w = 120, 200
    yy, xx = np.mgrid[0:h, 0:w]
    plate = (abs(xx - 100) < 20) & (abs(yy - 60) < 12)
    flat = (abs(xx - 100) < 16) & (abs(yy - 60) < 8)
    layers = [Layer(10, seed=2), Layer(30, mask=plate & ~flat, seed=7),
              Layer(30, mask=flat, value=70.0)]
    cap, views = planted_capture((h, w), layers, focal_px=F, baseline_m=B, noise=1.0, seed=1)
    opts = dict(min_distance_m=1.0, max_distance_m=20.0, search_max_distance_m=20.0)
    off = match_capture(cap, options={**opts, "span_fill_m": 0})
    on = match_capture(cap, options=opts)
    inside = flat & (abs(xx - 100) < 13) & (abs(yy - 60) < 5)
    d_off, d_on = off.disparity[inside], on.disparity[inside]
    assert np.isfinite(d_off).mean() < 0.2
    assert np.isfinite(d_on).mean() > 0.8
    assert np.nanmax(np.abs(d_on - 30)) < 1.0
    assert (on.source[inside] & SOURCE_FILL).any()
    wall = ~plate & (abs(xx - 100) > 30) & np.isfinite(on.disparity)
    assert np.mean(np.abs(on.disparity[wall] - 10) <= 1) > 0.9


def test_docstring_example():
    import doctest

    import bumperlab.stereo.span_fill as module

    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0


def test_a_one_pixel_span_is_accepted_like_a_short_one_even_with_short_px_0():
    """With ``short_px=0`` every span is tested, but a one-pixel gap has no
    noise to measure (it used to divide by zero): it is filled as a short one."""
    left = np.full((20, 200), 150, np.uint8)
    left[:, 60:62] = 40
    right = np.roll(left, -50, axis=1)
    rho = np.full((20, 200), np.nan, np.float32)
    rho[:, 60] = rho[:, 62] = 0.5
    filled = span_fill(rho, left, focal_px=500.0, right=right, baseline_lr_m=0.2, short_px=0)
    np.testing.assert_allclose(filled[:, 61], 0.5)
    assert np.isnan(filled[:, 63:]).all()
