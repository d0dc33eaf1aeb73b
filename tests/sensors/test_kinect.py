"""Kinect v1 model: depth noise, quantisation, range, daylight, projector shadow,
thin black objects.

Scenes are built by hand (a wall from the ``ir`` fixture, a box) so that the
expected answers follow from geometry and the published model alone.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from bumperlab.errors import InputError
from bumperlab.geometry import PinholeCamera, make_pose
from bumperlab.rig.primitives import Box, pose_tuple
from bumperlab.scenario import KinectConfig
from bumperlab.sensors import make_sensor
from bumperlab.sensors.kinect import Kinect, expose, khoshelham_sigma
from bumperlab.sensors.kinect_matching import (
    MIN_SEGMENT_PX,
    SEGMENT_MAX_DIFF_PX,
    disparity_to_depth,
    filter_small_segments,
    match_reference,
)
from bumperlab.sensors.kinect_pattern import (
    REFERENCE_DEPTH_M,
    DotPattern,
    dot_pattern,
    reference_image,
    render_pattern,
)
from bumperlab.world.scene import Material, SceneObject


@pytest.fixture(scope="module")
def kinect() -> Kinect:
    return make_sensor("kinect", KinectConfig(kind="kinect"))


def test_registry_builds_a_kinect(kinect):
    assert isinstance(kinect, Kinect)
    assert kinect.kind == "kinect"
    assert kinect.range_m == (0.8, 4.0)
    near = Kinect(name="k", config=KinectConfig(kind="kinect", near_mode=True))
    assert near.range_m == (0.4, 3.0)


@pytest.mark.parametrize("z", [1.0, 2.0, 3.0])
def test_depth_noise_follows_khoshelham(kinect, z, ir):
    frame = kinect.measure(ir.scene(ir.wall(z)), np.random.default_rng(7))
    patch = frame.depth[140:340, 220:420]
    assert np.isfinite(patch).mean() > 0.99
    sigma = np.nanstd(patch)
    model = khoshelham_sigma(z)
    assert abs(sigma / model - 1.0) < 0.3, (z, sigma, model)
    # no bias beyond a fraction of the noise
    assert abs(np.nanmean(patch) - z) < 0.3 * model


def test_depth_levels_are_eighth_pixel_steps(kinect, ir):
    """A slanted wall shows distinct depth levels: 1/8 px disparity steps."""
    frame = kinect.measure(ir.scene(ir.wall(3.0, yaw=np.deg2rad(35.0))),
                           np.random.default_rng(1))
    d = frame.depth[np.isfinite(frame.depth)]
    levels = np.unique(d[(d > 2.85) & (d < 3.15)])
    assert 8 <= len(levels) <= 16
    steps = np.diff(levels)
    cam = kinect.camera
    z_mid = 0.5 * (levels[1:] + levels[:-1])
    expected = z_mid ** 2 / (8.0 * cam.fx * kinect.baseline_m)   # 2.59 cm at 3 m
    np.testing.assert_allclose(steps, expected, rtol=0.05)
    step_at_3m = np.interp(3.0, z_mid, steps)
    assert 0.024 < step_at_3m < 0.029


def test_daylight_drowns_the_pattern(kinect, ir):
    indoor = kinect.measure(ir.scene(ir.wall(2.5)), np.random.default_rng(2))
    sunny = kinect.measure(ir.scene(ir.wall(2.5), ambient_ir=ir.AMBIENT_IR["daylight"]),
                           np.random.default_rng(2))
    n_indoor = np.isfinite(indoor.depth).sum()
    n_sunny = np.isfinite(sunny.depth).sum()
    assert n_indoor > 0.95 * indoor.depth.size
    assert n_sunny < 0.2 * n_indoor
    assert np.median(sunny.ir) > 0.99          # the IR image washes out


def test_surface_beyond_range_gives_no_depth(kinect, ir):
    far = kinect.capture(ir.scene(ir.wall(5.0)), np.random.default_rng(3))
    assert np.isfinite(far.depth).sum() == 0
    near = kinect.capture(ir.scene(ir.wall(3.8)), np.random.default_rng(3))
    assert np.isfinite(near.depth).mean() > 0.95


def test_projector_shadow_band(kinect, ir):
    """A box 2 m away in front of a wall at 3 m: the projector (to the camera's
    right) cannot light a band of the wall left of the box, as wide as the
    disparity jump f·b·(1/Z1 − 1/Z2) = 7.25 px."""
    z1, z2, half = 2.0, 3.0, 0.15
    box = SceneObject(Box(pose_tuple(make_pose(None, (z1 + 0.1, 0.0, 0.9))),
                          (0.2, 2 * half, 2 * half)).to_mesh(), ir.GREY)
    frame = kinect.measure(ir.scene(ir.wall(z2), box), np.random.default_rng(4))
    cam = kinect.camera
    predicted = cam.fx * kinect.baseline_m * (1.0 / z1 - 1.0 / z2)
    u_left = int(round(cam.cx - cam.fx * half / z1))    # the box's left edge
    u_right = int(round(cam.cx + cam.fx * half / z1))
    rows = slice(int(cam.cy) - 20, int(cam.cy) + 20)
    left_band = np.isnan(frame.depth[rows, u_left - 30:u_left + 8]).sum(axis=1)
    right_band = np.isnan(frame.depth[rows, u_right - 8:u_right + 30]).sum(axis=1)
    assert abs(np.median(left_band) - predicted) <= 2.0
    assert np.median(right_band) <= 0.5 * predicted
    # the band is dark because no dot reaches it, not because of a flag
    unlit = (~frame.lit[rows, u_left - 30:u_left + 8]).sum(axis=1)
    assert abs(np.median(unlit) - predicted) <= 1.0
    # the wall and the box themselves measure right
    assert abs(np.nanmedian(frame.depth[rows, u_left - 60:u_left - 30]) - z2) < 0.03
    assert abs(np.nanmedian(frame.depth[rows, u_left + 10:u_right - 10]) - z1) < 0.02


def test_calibration_and_resolution(kinect):
    assert kinect.calibration()["intrinsics"]["fx"] == pytest.approx(580.0)
    # the projector sits 7.5 cm to the camera's right: vehicle -y
    np.testing.assert_allclose(kinect.projector_position, [0.0, -0.075, 0.9], atol=1e-12)
    h, v = kinect.angular_resolution
    assert h == pytest.approx(1.0 / 580.0)
    assert kinect.effective_angular_resolution[0] == pytest.approx(9.0 / 580.0)


def test_reference_plane_is_zero_disparity():
    z = disparity_to_depth(np.array([0.0, 43.5 / 2.0, np.nan]), focal_px=580.0,
                           baseline_m=0.075)
    assert z[0] == pytest.approx(REFERENCE_DEPTH_M)
    assert z[1] == pytest.approx(1.0 / (1.0 / REFERENCE_DEPTH_M + 0.5))
    assert np.isnan(z[2])


_RIG_BLACK = Material("rig-black", albedo=0.04, ir_albedo=0.10)   # bumperlab.world.materials


def _black_strip(z_m, width_m, height_m):
    """A black strip (the rig's paint), face-on, centred on the optical axis."""
    return SceneObject(Box(pose_tuple(make_pose(None, (z_m + 0.005, 0.0, 0.9))),
                           (0.01, width_m, height_m)).to_mesh(), _RIG_BLACK)


@pytest.mark.parametrize("width_m, behind", [(0.013, None), (0.013, 3.5), (0.025, 3.5)])
def test_thin_black_strip_at_3m_gives_almost_no_depth(kinect, ir, width_m, behind):
    """A 13 mm cable or a 25 mm bar, black (IR 0.10), 3 m away, is 2.5 or
    4.8 px wide: under a third of the 9x9 correlation window. Before a grey
    wall at 3.5 m the wall's dots dominate every window (the strip's own
    dots return a tenth as much light); with nothing behind, the few dim
    dots on the strip do not make a strong enough peak. Either way almost
    none of the strip's pixels reads its depth: the model's smallest
    visible black object at 3 m is a few window widths, not a pixel."""
    z, h = 3.0, 0.3
    objs = [_black_strip(z, width_m, h)] + ([ir.wall(behind)] if behind else [])
    frame = kinect.measure(ir.scene(*objs), np.random.default_rng(21))
    cam = kinect.camera
    half_w, half_h = width_m * cam.fx / z / 2.0, h * cam.fy / z / 2.0
    rows = slice(int(cam.cy - half_h), int(np.ceil(cam.cy + half_h)))
    around = frame.depth[rows, int(cam.cx - half_w) - 12:int(np.ceil(cam.cx + half_w)) + 12]
    at_strip = np.abs(around - z) < 0.1
    n_strip_px = 2.0 * half_w * 2.0 * half_h
    assert at_strip.sum() < 0.1 * n_strip_px
    if behind:       # and the wall around it is measured
        assert np.nanmedian(around) == pytest.approx(behind, abs=0.05)


def test_black_plate_a_window_wide_is_seen(kinect, ir):
    """A black 100 x 100 mm plate 3 m away (19 px square, two windows wide)
    before a wall at 3.5 m: a good part of it reads its depth."""
    z = 3.0
    frame = kinect.measure(ir.scene(_black_strip(z, 0.1, 0.1), ir.wall(3.5)),
                           np.random.default_rng(22))
    cam = kinect.camera
    half = 0.05 * cam.fx / z
    inside = frame.depth[int(cam.cy - half):int(cam.cy + half),
                         int(cam.cx - half):int(cam.cx + half)]
    assert np.mean(np.abs(inside - z) < 0.1) > 0.3


# --------------------------------------------------------------------------
# small-segment invalidation (module notes, step 6)
def test_segment_filter_keeps_a_steeply_turned_wall_whole(kinect, ir):
    """A grey wall at 2 m turned 60° away: its disparity slopes across the
    image in 1/8 px steps, so neighbours differ by a step now and then. With
    the default tolerance (SEGMENT_MAX_DIFF_PX, 1 px) the wall stays one
    segment: >= 99 % of its valid pixels are kept (measured 99.9 %). Without
    a tolerance (neighbours must be equal) it falls apart into fragments
    smaller than MIN_SEGMENT_PX and most of it is lost (measured: 17 % kept).
    The sensor applies exactly the default filter."""
    scene = ir.scene(ir.wall(2.0, yaw=np.deg2rad(60.0)))
    raw = replace(kinect, min_segment_px=0).measure(scene, np.random.default_rng(9))
    n_raw = np.isfinite(raw.disparity).sum()
    assert n_raw > 0.3 * raw.disparity.size
    kept = filter_small_segments(raw.disparity, min_size_px=MIN_SEGMENT_PX,
                                 max_diff_px=SEGMENT_MAX_DIFF_PX)
    assert np.isfinite(kept).sum() >= 0.99 * n_raw
    exact = filter_small_segments(raw.disparity, min_size_px=MIN_SEGMENT_PX, max_diff_px=0.0)
    assert np.isfinite(exact).sum() < 0.3 * n_raw
    on = kinect.measure(scene, np.random.default_rng(9))
    np.testing.assert_array_equal(np.isfinite(on.disparity), np.isfinite(kept))


def test_segment_filter_drops_fragments_and_keeps_segments():
    """On a 1/8-px disparity image: a 4.8 px x 20 px fragment (96 px, a
    25 mm bar's 10 cm at 3 m) goes; 5 x 21 px (105 px, the smallest bar
    stretch kept at 3 m) and a 19 x 19 px plate (361 px) stay; a surface
    whose disparity jumps by more than 1 px is two segments, each judged on
    its own size; a nan gap splits a segment."""
    d = np.full((120, 160), np.nan, np.float32)
    d[10:30, 10:15] = 3.125                     # 100 px exactly: kept
    d[10:29, 20:25] = 3.125                     # 95 px: dropped
    d[40:61, 10:15] = 2.0                       # 105 px: kept
    d[40:59, 30:49] = -1.5                      # plate, 361 px: kept
    d[70:90, 10:14] = 1.0                       # 80 px ...
    d[70:90, 14:18] = 1.0 + 1.125               # ... next to 80 px 1.125 px away: both dropped
    d[70:90, 30:34] = 1.0                       # 80 px ...
    d[70:90, 34:38] = 1.0 + 0.875               # ... joined by a 0.875 px step: 160 px, kept
    d[100:110, 60:80] = 0.5                     # 200 px cut by a nan column:
    d[100:110, 70] = np.nan                     # 100 px kept, 90 px dropped
    out = filter_small_segments(d)
    kept = np.isfinite(out)
    assert kept[10:30, 10:15].all()
    assert not kept[10:29, 20:25].any()
    assert kept[40:61, 10:15].all()
    assert kept[40:59, 30:49].all()
    assert not kept[70:90, 10:18].any()
    assert kept[70:90, 30:38].all()
    assert kept[100:110, 60:70].all() and not kept[100:110, 71:80].any()
    np.testing.assert_array_equal(out[kept], d[kept])      # values untouched
    # off: no change at all
    np.testing.assert_array_equal(filter_small_segments(d, min_size_px=0), d)


def test_segment_filter_off_changes_nothing_and_walls_are_untouched(kinect, ir):
    """Same frame with the filter on and off: a wall at 2 m is one segment,
    bit-identical either way (the noise tests above are not affected)."""
    scene = ir.scene(ir.wall(2.0))
    on = kinect.measure(scene, np.random.default_rng(5))
    off = replace(kinect, min_segment_px=0).measure(scene, np.random.default_rng(5))
    patch = (slice(140, 340), slice(220, 420))
    np.testing.assert_array_equal(on.depth[patch], off.depth[patch])
    assert np.isfinite(off.depth).sum() - np.isfinite(on.depth).sum() < 0.005 * on.depth.size


@pytest.mark.parametrize("width_m", [0.013, 0.025])
def test_thin_black_strip_in_free_space_is_dropped_whole(kinect, ir, width_m):
    """A black cable (13 mm) or bar (25 mm), 0.6 m long, 3 m away with nothing
    behind: without the filter fragments of it read its depth (49 of 292 px
    for the cable, 206 of 561 px for the bar with this seed); with it none
    survives (every fragment is under 100 px)."""
    z, h = 3.0, 0.6
    scene = ir.scene(_black_strip(z, width_m, h))
    cam = kinect.camera
    half_w, half_h = width_m * cam.fx / z / 2.0, h * cam.fy / z / 2.0
    rows = slice(int(cam.cy - half_h), int(np.ceil(cam.cy + half_h)))
    cols = slice(int(cam.cx - half_w) - 12, int(np.ceil(cam.cx + half_w)) + 12)

    def at_strip(frame):
        return int((np.abs(frame.depth[rows, cols] - z) < 0.1).sum())

    on = at_strip(kinect.measure(scene, np.random.default_rng(31)))
    off = at_strip(replace(kinect, min_segment_px=0).measure(scene, np.random.default_rng(31)))
    assert on == 0
    assert off >= 20


def test_grey_bar_long_enough_is_kept(kinect, ir):
    """A grey 25 mm bar at 2 m (7 px wide, 0.5 m = 145 px tall) before a wall
    at 3.5 m correlates along its whole length: one segment of > 100 px,
    kept. The filter removes fragments, not thin objects as such."""
    z, w, h = 2.0, 0.025, 0.5
    bar = SceneObject(Box(pose_tuple(make_pose(None, (z + 0.005, 0.0, 0.9))),
                          (0.01, w, h)).to_mesh(), ir.GREY)
    frame = kinect.measure(ir.scene(bar, ir.wall(3.5)), np.random.default_rng(32))
    cam = kinect.camera
    half_w, half_h = w * cam.fx / z / 2.0, h * cam.fy / z / 2.0
    inside = frame.depth[int(cam.cy - half_h) + 5:int(cam.cy + half_h) - 5,
                         int(cam.cx - half_w) + 1:int(np.ceil(cam.cx + half_w)) - 1]
    assert np.mean(np.abs(inside - z) < 0.05) > 0.5


# -- the pattern, the reference and the correlator on a small camera ----------------
# 80x60 px, f = 100 px, b = 0.1 m, reference plane at 2 m: f·b = 10 px·m, so a
# fronto-parallel plane at Z shows the pattern shifted by d = 10·(1/Z − 1/2) px.
_CAM = PinholeCamera.from_focal(80, 60, 100.0)
_B, _Z0, _MARGIN = 0.1, 2.0, 12


def _plane(z_m):
    """Points and normals of a fronto-parallel plane at ``z_m`` seen by ``_CAM``."""
    vv, uu = np.mgrid[0:_CAM.height, 0:_CAM.width].astype(float)
    z = np.full(uu.shape, z_m)
    points = np.stack([(uu - _CAM.cx) / _CAM.fx * z, (vv - _CAM.cy) / _CAM.fy * z, z], axis=-1)
    normals = np.zeros_like(points)
    normals[..., 2] = -1.0
    return points, normals


@pytest.fixture(scope="module")
def small_pattern():
    pattern = dot_pattern(_CAM, baseline_m=_B, rng=np.random.default_rng(5), min_depth_m=0.5)
    reference = reference_image(pattern, _CAM, baseline_m=_B, reference_depth_m=_Z0,
                                margin_px=_MARGIN)
    return pattern, reference


def test_dot_pattern_covers_the_shifted_view_and_is_the_seeds(small_pattern):
    """The raster spans the view plus f·b/min_depth = 20 px to the left and
    8 px on each side, 4 samples a pixel, mean 1; one seed, one pattern."""
    pattern, _ = small_pattern
    assert (pattern.u0, pattern.v0, pattern.oversample) == (-28.0, -8.0, 4)
    assert pattern.raster.shape == ((60 + 16) * 4, (80 + 20 + 16) * 4)
    assert pattern.raster.dtype == np.float32
    assert float(pattern.raster.mean()) == pytest.approx(1.0, abs=1e-5)
    again = dot_pattern(_CAM, baseline_m=_B, rng=np.random.default_rng(5), min_depth_m=0.5)
    np.testing.assert_array_equal(again.raster, pattern.raster)
    other = dot_pattern(_CAM, baseline_m=_B, rng=np.random.default_rng(6), min_depth_m=0.5)
    assert np.abs(other.raster - pattern.raster).mean() > 0.5


def test_render_pattern_samples_the_projector_plane_exactly():
    """A raster that is its own column index (a ramp, which bilinear
    interpolation reproduces exactly): a plane at 1.25 m shows, at camera
    column u, projector column u − f·b/Z = u − 8, i.e. raster value
    (u − 8 − u0)·oversample, whatever the row; unlit pixels are 0."""
    ramp = DotPattern(np.tile(np.arange(600, dtype=np.float32), (300, 1)), u0=-50.0, v0=-10.0,
                      oversample=2)
    points, normals = _plane(1.25)
    lit = np.ones((60, 80), bool)
    lit[:, :10] = False
    seen = render_pattern(points, normals, lit, ramp, _CAM, baseline_m=_B)
    expected = (np.arange(80) - 8.0 + 50.0) * 2.0
    np.testing.assert_allclose(seen[:, 10:], np.broadcast_to(expected[10:], (60, 70)), atol=1e-4)
    assert (seen[:, :10] == 0).all()


def test_reference_is_the_pattern_shifted_by_the_plane_disparity(small_pattern):
    """The view of a plane at 1.25 m (d = 10·(1/1.25 − 1/2) = 3 px) is the
    reference plane's view moved 3 px right: column u is reference column
    u − 3 (stored at index u − 3 + margin)."""
    pattern, reference = small_pattern
    assert reference.shape == (60, 80 + 2 * _MARGIN)
    seen = render_pattern(*_plane(1.25), np.ones((60, 80), bool), pattern, _CAM, baseline_m=_B)
    shifted = reference[:, _MARGIN - 3:_MARGIN - 3 + 80]
    np.testing.assert_allclose(seen, shifted, atol=1e-5)
    assert np.abs(seen - reference[:, _MARGIN:_MARGIN + 80]).mean() > 0.3  # not a flat image


def test_match_reference_recovers_planted_shifts(small_pattern):
    """Left half the reference moved by 2 px, right half by 5 px: the
    correlator finds 2 and 5 (median exact, 99 % within 1/8 px, all within
    1/4 px, on the 1/8 grid, ZNCC 1); searched only to 4 px, the 5 px half
    has no peak inside the range and is dropped whole; the border of half a
    window is never valid; a flat image has nothing to correlate."""
    _, ref = small_pattern
    m = _MARGIN
    image = np.concatenate([ref[:, m - 2:m - 2 + 40], ref[:, m - 5 + 40:m - 5 + 80]], axis=1)
    disparity, score = match_reference(image, ref, d_min=-4, d_max=8, ref_offset=m)
    assert disparity.dtype == score.dtype == np.float32
    for half, d in ((disparity[4:-4, 4:34], 2.0), (disparity[4:-4, 46:76], 5.0)):
        assert np.isfinite(half).all()
        assert float(np.median(half)) == d
        assert np.mean(np.abs(half - d) <= 0.125) > 0.99
        assert np.abs(half - d).max() <= 0.25
    np.testing.assert_array_equal(disparity[np.isfinite(disparity)] * 8,
                                  np.round(disparity[np.isfinite(disparity)] * 8))
    assert score[4:-4, 4:34].min() > 0.999 and score[4:-4, 46:76].min() > 0.999
    assert np.isnan(disparity[:4]).all() and np.isnan(disparity[-4:]).all()
    assert np.isnan(disparity[:, :4]).all() and np.isnan(disparity[:, -4:]).all()
    near, _ = match_reference(image, ref, d_min=-4, d_max=4, ref_offset=m)
    assert float(np.nanmedian(near[4:-4, 4:34])) == 2.0
    assert np.isnan(near[4:-4, 46:76]).all()
    flat, _ = match_reference(np.full((60, 80), 0.5), ref, d_min=-4, d_max=8, ref_offset=m)
    assert np.isnan(flat).all()
    with pytest.raises(InputError, match="too narrow"):
        match_reference(image, ref, d_min=-4, d_max=12, ref_offset=m)
    with pytest.raises(InputError, match="odd"):
        match_reference(image, ref, d_min=-4, d_max=8, ref_offset=m, window=8)


def test_match_reference_recovers_a_sub_pixel_depth(small_pattern):
    """A plane at 4/3 m (d = 2.5 px) rendered through the pattern: the
    disparity is 2.5 within 1/8 px everywhere it is valid (90 % exactly), and
    :func:`disparity_to_depth` turns its median back into 4/3 m."""
    pattern, ref = small_pattern
    seen = render_pattern(*_plane(4.0 / 3.0), np.ones((60, 80), bool), pattern, _CAM,
                          baseline_m=_B)
    disparity, _ = match_reference(seen, ref, d_min=-4, d_max=8, ref_offset=_MARGIN)
    inner = disparity[4:-4, 4:-4]
    assert np.isfinite(inner).all()
    assert np.abs(inner - 2.5).max() <= 0.125
    assert np.mean(inner == 2.5) > 0.85
    z = disparity_to_depth(np.median(inner), focal_px=_CAM.fx, baseline_m=_B,
                           reference_depth_m=_Z0)
    assert float(z) == pytest.approx(4.0 / 3.0, rel=1e-9)


def test_expose_counts_electrons_with_shot_and_read_noise():
    """Half a full well (20 000 e-): mean 0.5, σ = √(20 000 + 20²)/40 000 (shot
    and read noise; the 1/1023 ADC step adds 0.3 %), levels on the 10-bit
    grid; more than a full well saturates at 1, nothing without read noise
    reads 0."""
    rng = np.random.default_rng(0)
    image = expose(np.full((100, 100), 20_000.0), rng=rng)
    assert image.dtype == np.float32
    assert float(image.mean()) == pytest.approx(0.5, abs=2e-4)
    assert float(image.std()) == pytest.approx(np.sqrt(20_400.0) / 40_000.0, rel=0.03)
    levels = image.astype(np.float64) * 1023
    np.testing.assert_allclose(levels, np.round(levels), atol=1e-3)
    assert (expose(np.full((4, 4), 1e6), rng=rng) == 1.0).all()
    assert (expose(np.zeros((4, 4)), rng=rng, read_noise_e=0.0) == 0.0).all()
