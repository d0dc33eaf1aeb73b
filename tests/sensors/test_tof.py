"""SR3000 TOF model: Lange's noise, wrap-around, mixed pixels, saturation."""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest

from bumperlab.geometry import make_pose
from bumperlab.rig.primitives import Box, Tube, pose_tuple
from bumperlab.scenario import TofConfig
from bumperlab.sensors import make_sensor
from bumperlab.sensors import tof as tof_module
from bumperlab.sensors.tof import (
    DARKEST_TARGET_REFLECTANCE,
    MEDIAN_KERNEL_PX,
    TofCamera,
    median_filter_range,
)
from bumperlab.sensors.tof_demodulation import (
    demodulate,
    lange_sigma,
    sample_correlation,
    unambiguous_range,
)
from bumperlab.sensors.tof_optics import (
    SCATTER_ENERGY_SHARE,
    SCATTER_KERNELS,
    scatter,
    scattering_kernel,
)
from bumperlab.world.scene import Material, SceneObject


@pytest.fixture(scope="module")
def wall(ir):
    """The TOF tests' wall (:func:`conftest.wall`), 40 m wide and 10 m high."""
    return partial(ir.wall, size_m=(0.1, 40.0, 10.0))


@pytest.fixture(scope="module")
def tof() -> TofCamera:
    return make_sensor("tof", TofConfig(kind="tof"))


@pytest.fixture(scope="module")
def tof_raw() -> TofCamera:
    """The same camera without the driver's 3x3 median filter: each pixel's
    own distance, the quantity Lange's noise model describes."""
    return TofCamera(name="tof", config=TofConfig(kind="tof"), median_filter=False)


def test_registry_builds_a_tof(tof):
    assert isinstance(tof, TofCamera)
    assert tof.kind == "tof"
    assert tof.camera.width == 176 and tof.camera.height == 144
    assert np.rad2deg(tof.camera.vfov) == pytest.approx(39.6, abs=0.05)
    assert tof.unambiguous_range_m == pytest.approx(7.49, abs=0.01)


@pytest.mark.parametrize("z", [1.0, 2.0, 3.0])
@pytest.mark.parametrize("light", ["indoor", "daylight"])
def test_depth_noise_follows_lange(tof_raw, z, light, ir, wall):
    tof = tof_raw
    frame = tof.measure(ir.scene(wall(z), ambient_ir=ir.AMBIENT_IR[light]),
                        np.random.default_rng(3))
    sl = (slice(42, 102), slice(58, 118))
    depth = frame.depth[sl]
    assert np.isfinite(depth).all()
    sigma = np.std(depth - z)     # a fronto-parallel wall: z-depth is z everywhere
    z_cos = tof.camera.pixel_rays()[sl][..., 0, 2]
    model = lange_sigma(frame.amplitude_e[sl], frame.offset_e[sl],
                        modulation_hz=tof.modulation_hz) * z_cos
    model_rms = np.sqrt(np.mean(model ** 2))
    assert abs(sigma / model_rms - 1.0) < 0.3, (z, sigma, model_rms)
    assert abs(np.mean(depth) - z) < 0.3 * model_rms + 0.002


def test_daylight_raises_the_noise(tof, ir, wall):
    indoor = tof.measure(ir.scene(wall(3.0)), np.random.default_rng(4))
    sunny = tof.measure(ir.scene(wall(3.0), ambient_ir=ir.AMBIENT_IR["daylight"]),
                        np.random.default_rng(4))
    sl = (slice(42, 102), slice(58, 118))
    assert np.std(sunny.depth[sl]) > 2.0 * np.std(indoor.depth[sl])
    assert np.median(sunny.offset_e[sl]) > 4.0 * np.median(indoor.offset_e[sl])


def test_target_beyond_unambiguous_range_wraps(tof, ir, wall):
    frame = tof.measure(ir.scene(wall(9.0, material=ir.WHITE)), np.random.default_rng(5))
    cx, cy = 87, 71
    r = frame.range_m[cy - 5:cy + 5, cx - 5:cx + 5]
    assert np.isfinite(r).all()
    assert np.median(r) == pytest.approx(9.0 - unambiguous_range(20e6), abs=0.1)  # ≈ 1.5 m


def _cable_frame(ir, wall, tof, offset_px, rng):
    """A 13 mm cable 2.5 m away, its axis ``offset_px`` right of the border
    between the two central pixel columns, before a wall at 3 m."""
    cam = tof.camera
    y = -(offset_px / cam.fx) * 2.5
    cable = SceneObject(Tube(((2.5, y, 0.3), (2.5, y, 1.5)), 0.0065).to_mesh(), ir.GREY)
    return tof.measure(ir.scene(wall(3.0), cable), rng)


def test_cable_in_front_of_wall_gives_flying_pixels(tof, tof_raw, ir, wall):
    """Pixels that see part of the cable and part of the wall read a distance
    between the two, which neither surface has (the footprint at 2.5 m,
    12.5 mm, is about the cable's width, so no pixel sees the cable alone)."""
    z_cable, z_wall, sigma = 2.5, 3.0, 0.03     # sigma > 1σ of either surface
    cam = tof.camera
    rows = slice(int(cam.cy) - 30, int(cam.cy) + 30)
    u = int(cam.cx)                              # 87 | 88: the cable's columns
    frame = _cable_frame(ir, wall, tof, 0.0, np.random.default_rng(6))
    depth = frame.depth[rows, u - 4:u + 6]
    mixed = (depth > z_cable + 3 * sigma) & (depth < z_wall - 3 * sigma)
    assert mixed.any(axis=1).mean() > 0.8          # most rows have a flying pixel
    assert np.all(depth > z_cable - 3 * sigma)     # nothing reads nearer than the cable
    side = frame.depth[rows, u + 10:u + 30]        # away from the cable: the wall
    assert np.all(np.abs(side - z_wall) < 5 * sigma)
    # 0.3 px to the right: column 88 sees ~80 % cable, column 87 ~20 %; each
    # pixel's mixed distance follows its share (in the raw image: the 3x3
    # median gives both columns the same middle value, cable 0.3 px off or not)
    frame = _cable_frame(ir, wall, tof_raw, 0.3, np.random.default_rng(7))
    mostly_cable = np.mean(frame.depth[rows, u + 1])
    little_cable = np.mean(frame.depth[rows, u])
    assert z_cable < mostly_cable < little_cable < z_wall - sigma


def test_median_filter_drops_one_pixel_lines_keeps_two():
    """Mesa's AM_MEDIAN (3x3): a line one pixel wide is replaced by its
    surroundings, one two pixels wide and a straight depth edge stay."""
    assert MEDIAN_KERNEL_PX == 3
    img = np.full((9, 11), 3.0)
    img[:, 5] = 2.5                                    # one column
    img[4, 2] = 1.0                                    # an isolated outlier
    out = median_filter_range(img)
    np.testing.assert_allclose(out, 3.0)
    img[:, 6] = 2.5                                    # now two columns
    out = median_filter_range(img)
    np.testing.assert_allclose(out[:, 5:7], 2.5)
    np.testing.assert_allclose(out[:, :4], 3.0)
    edge = np.where(np.arange(11) < 5, 2.0, 4.0)[None, :].repeat(9, 0)
    edge[:, 5] = 3.0                                   # a column of flying pixels
    np.testing.assert_allclose(median_filter_range(edge), edge)
    np.testing.assert_allclose(median_filter_range(img, 1), img)


def test_median_filter_lowers_the_noise_of_a_wall(tof, tof_raw, ir, wall):
    """On a flat wall the pixels' noise is independent, so the filtered
    image's σ is that of the median of nine samples: 0.41 of one pixel's."""
    sl = (slice(42, 102), slice(58, 118))
    raw = tof_raw.measure(ir.scene(wall(3.0)), np.random.default_rng(11)).depth[sl]
    med = tof.measure(ir.scene(wall(3.0)), np.random.default_rng(11)).depth[sl]
    ratio = np.std(med - 3.0) / np.std(raw - 3.0)
    assert ratio == pytest.approx(0.41, abs=0.06)
    assert abs(np.mean(med) - 3.0) < 0.2 * np.std(raw)


def test_cable_inside_one_pixel_column_is_filtered_out(tof, tof_raw, ir, wall):
    """A 13 mm cable 3 m away, centred on one pixel column (0.93 px wide),
    before a wall at 3.5 m: the raw image has a column of near-cable
    distances in every row; the camera's 3x3 median replaces that column by
    the wall (its window holds three cable values and six near-wall ones)."""
    cam = tof.camera
    u = int(cam.cx) + 1                           # column 88, centre at cx + 0.5
    y = -((u - cam.cx) / cam.fx) * 3.0
    cable = SceneObject(Tube(((3.0, y, 0.3), (3.0, y, 1.5)), 0.0065).to_mesh(), ir.GREY)
    scene = ir.scene(wall(3.5), cable)
    rows = slice(int(cam.cy) - 30, int(cam.cy) + 30)
    raw = tof_raw.measure(scene, np.random.default_rng(12)).depth[rows, u - 4:u + 5]
    med = tof.measure(scene, np.random.default_rng(12)).depth[rows, u - 4:u + 5]
    nearer = 3.25                                 # halfway between cable and wall
    assert (raw < nearer).any(axis=1).mean() > 0.9
    assert (raw < nearer).sum(axis=1).max() <= 2  # the cable fills one column
    assert (med < nearer).any(axis=1).mean() < 0.05
    assert np.all(np.abs(med - 3.5) < 0.1)


def test_short_range_saturates(tof, ir, wall):
    frame = tof.measure(ir.scene(wall(0.4, material=ir.WHITE)), np.random.default_rng(7))
    assert frame.saturated.mean() > 0.9
    assert np.isnan(frame.depth[frame.saturated]).all()
    ok = tof.measure(ir.scene(wall(1.0, material=ir.WHITE)), np.random.default_rng(7))
    assert not ok.saturated.any()


def test_dark_far_pixels_fall_below_the_threshold(tof, ir, wall):
    black = Material("black", albedo=0.04, ir_albedo=0.02)
    frame = tof.measure(ir.scene(wall(40.0, material=black)), np.random.default_rng(8))
    assert np.isfinite(frame.depth).mean() < 0.01
    assert np.isfinite(frame.depth).sum() == np.count_nonzero(
        frame.amplitude >= tof.amplitude_threshold)


def test_four_sample_demodulation_recovers_phase_and_amplitude():
    rng = np.random.default_rng(0)
    L = unambiguous_range(20e6)
    r_true = np.array([0.5, 2.0, 5.0, 7.0])
    A, B = 5e4, 1.2e5
    phasor = A * np.exp(1j * 2 * np.pi * r_true / L)
    samples, sat = sample_correlation(phasor, np.full(4, B), rng=rng)
    r, amp, off = demodulate(samples, modulation_hz=20e6)
    assert not sat.any()
    np.testing.assert_allclose(r, r_true, atol=5 * lange_sigma(A, B, modulation_hz=20e6))
    np.testing.assert_allclose(amp, A, rtol=0.02)
    np.testing.assert_allclose(off, B, rtol=0.01)


def test_calibration_and_resolution(tof):
    assert tof.calibration()["intrinsics"]["width"] == 176
    h, v = tof.angular_resolution
    assert np.rad2deg(h) == pytest.approx(0.2865, abs=0.001)


def test_unambiguous_range_is_c_over_twice_the_modulation():
    assert unambiguous_range(20e6) == pytest.approx(299_792_458.0 / 4e7, rel=1e-12)  # 7.4948 m
    assert unambiguous_range(10e6) == pytest.approx(2.0 * unambiguous_range(20e6), rel=1e-12)


class _SwitchingConfig(TofConfig):
    """A scenario schema that has the ``median_filter`` / ``scattering`` keys."""

    median_filter: bool | None = None
    scattering: bool | None = None


def test_median_filter_and_scattering_switches_and_their_precedence(tof):
    """Defaults: 3x3 median on, scattering off; the constructor's fields
    switch them; a scenario key that is not None overrides the field; the
    calibration records the median kernel (1 = off)."""
    assert (tof.median_filtered, tof.scatters) == (True, False)
    assert tof.calibration()["median_filter_px"] == MEDIAN_KERNEL_PX == 3
    raw = TofCamera(name="tof", config=TofConfig(kind="tof"), median_filter=False, scattering=True)
    assert (raw.median_filtered, raw.scatters) == (False, True)
    assert raw.calibration()["median_filter_px"] == 1
    keyed = TofCamera(name="tof", config=_SwitchingConfig(kind="tof", median_filter=False,
                                                          scattering=True))
    assert (keyed.median_filtered, keyed.scatters) == (False, True)
    unset = TofCamera(name="tof", config=_SwitchingConfig(kind="tof"), median_filter=False)
    assert (unset.median_filtered, unset.scatters) == (False, False)


def test_subrays_must_be_square():
    # the sub-rays lie on a k x k grid; the scenario refuses any other count
    from bumperlab.errors import ScenarioError
    from bumperlab.scenario import parse_scenario

    with pytest.raises(ScenarioError, match=r"sensors\[0\]\.subrays: must be a square number"):
        parse_scenario({"version": 1, "name": "t", "sensors": [{"kind": "tof", "subrays": 20}]})


# -- scattering inside the lens and housing (Mure-Dubois & Hügli 2007) --------

def test_scattering_kernel_is_the_published_sr3000_list():
    """libSRPLscat's SR3000 kernel list: weights 0.03 + 0.035 + 0.035 + 0.06
    = 0.16 of unit Gaussians, cut at ±48 or ±80 taps without renormalising:
    each keeps erf(half-width/(σ√2)) per axis, 11.4 % in all."""
    from scipy.special import erf

    assert sum(k[4] for k in SCATTER_KERNELS) == pytest.approx(0.16)
    kept = sum(w * erf((th // 2 + 0.5) / (sh * np.sqrt(2))) * erf((tv // 2 + 0.5) / (sv * np.sqrt(2)))
               for sh, sv, th, tv, w in SCATTER_KERNELS)
    k = scattering_kernel()
    assert k.shape == (161, 161)
    assert k.sum() == pytest.approx(kept, rel=2e-3)
    assert SCATTER_ENERGY_SHARE == pytest.approx(0.114, abs=0.001)
    # symmetric, peaked at the centre, wider along the rows than the columns
    # (the 48x16 px kernel)
    np.testing.assert_allclose(k, k[::-1, ::-1])
    assert k.argmax() == k.size // 2
    assert k[80, 80 + 40] > k[80 + 40, 80]


def test_scatter_adds_the_kernel_share_and_keeps_a_phase():
    """A uniform phasor image gains the kernel's share at the centre (all of
    the kernel lands on the 176x144 sensor there), less at the corners (the
    light scattered off the sensor is lost); one phase stays that phase."""
    img = np.full((144, 176), 1000.0 * np.exp(1j * 1.2))
    out = scatter(img)
    centre_share = scattering_kernel()[8:-9, :].sum()   # the rows that land
    assert abs(out[72, 88]) == pytest.approx(1000.0 * (1.0 + centre_share), rel=1e-6)
    assert abs(out[0, 0]) < abs(out[72, 88]) - 50.0
    np.testing.assert_allclose(np.angle(out), 1.2, atol=1e-9)
    np.testing.assert_allclose(scatter(img, np.zeros((1, 1))), img)  # no kernel: no change


def test_scattering_off_is_the_ideal_camera(ir, wall, monkeypatch):
    """``scattering=False`` gives exactly the frame of a camera whose
    scattering is the identity, and on a flat wall the effect is small."""
    scene = ir.scene(wall(2.0))
    off = TofCamera(name="tof", config=TofConfig(kind="tof"), scattering=False)
    on = TofCamera(name="tof", config=TofConfig(kind="tof"), scattering=True)
    ref = off.measure(scene, np.random.default_rng(21))
    with monkeypatch.context() as m:
        m.setattr(tof_module, "scatter", lambda image, kernel=None: image)
        ident = on.measure(scene, np.random.default_rng(21))
    for name in ("range_m", "amplitude_e", "offset_e"):
        np.testing.assert_array_equal(getattr(ident, name), getattr(ref, name))
    # the real effect on a uniform wall, as the published model predicts it
    # from the scattering-free frame (its complex image plus its convolution
    # with the kernel): more light in the centre, and the distance pulled
    # toward the farther rest of the wall
    sc = on.measure(scene, np.random.default_rng(21))
    L = unambiguous_range(TofConfig(kind="tof").modulation_hz)
    ideal = ref.amplitude_e.astype(float) * np.exp(2j * np.pi * ref.range_m.astype(float) / L)
    predicted = scatter(ideal)
    sl = (slice(62, 82), slice(78, 98))
    gain = np.median(sc.amplitude_e[sl]) / np.median(ref.amplitude_e[sl])
    predicted_gain = np.median(np.abs(predicted[sl])) / np.median(np.abs(ideal[sl]))
    assert predicted_gain > 1.05                        # the effect is there
    assert gain == pytest.approx(predicted_gain, rel=0.01)
    pull = np.mean(sc.range_m[sl]) - np.mean(ref.range_m[sl])
    predicted_pull = np.mean(np.mod(np.angle(predicted[sl]), 2 * np.pi) / (2 * np.pi) * L
                             - ref.range_m[sl])
    assert predicted_pull > 0.001
    assert pull == pytest.approx(predicted_pull, abs=0.002)


def test_bright_near_plate_pulls_a_dark_far_wall_toward_it(ir, wall):
    """A white plate 1 m away fills the left half of the image, a black
    (IR 0.1) wall 3 m away the right half. The plate's pixels are ~75x
    brighter; the light they scatter dominates the dark pixels near the
    edge, which read much nearer than 3 m. The measured distances follow the
    published model: the scattering-free camera's complex image, convolved
    with the kernel and added, predicts them to a centimetre."""
    black = Material("black", albedo=0.1, ir_albedo=0.1)
    plate = SceneObject(Box(pose_tuple(make_pose(np.eye(3), [1.05, 2.5, 1.0])),
                            (0.1, 5.0, 8.0)).to_mesh(), ir.WHITE)
    scene = ir.scene(wall(3.0, material=black), plate)
    cfg = TofConfig(kind="tof")
    ideal = TofCamera(name="tof", config=cfg, median_filter=False, scattering=False)
    real = TofCamera(name="tof", config=cfg, median_filter=False, scattering=True)
    f0 = ideal.measure(scene, np.random.default_rng(22))
    f1 = real.measure(scene, np.random.default_rng(23))
    L = unambiguous_range(cfg.modulation_hz)
    predicted = scatter(f0.amplitude_e.astype(float)
                        * np.exp(2j * np.pi * f0.range_m.astype(float) / L))
    predicted = np.mod(np.angle(predicted), 2 * np.pi) / (2 * np.pi) * L
    rows, u0 = slice(42, 102), int(ideal.camera.cx)
    z_cos = ideal.camera.pixel_rays()[..., 0, 2]
    for du in (5, 20, 40, 60):                   # columns right of the edge
        c = u0 + du
        measured, before = np.mean(f1.range_m[rows, c]), np.mean(f0.range_m[rows, c])
        assert before == pytest.approx(np.mean(3.0 / z_cos[rows, c]), abs=0.02)
        assert measured == pytest.approx(np.mean(predicted[rows, c]), abs=0.01), du
    near, far = np.mean(f1.range_m[rows, u0 + 5]), np.mean(f1.range_m[rows, u0 + 60])
    assert near < 1.6                            # 3 m read as < 1.6 m beside the plate
    assert near < far < 3.0                      # the pull fades away from the plate
    plate_px = np.mean(f1.range_m[rows, u0 - 20]) - np.mean(f0.range_m[rows, u0 - 20])
    assert abs(plate_px) < 0.01                  # the bright plate itself barely moves


def test_sample_correlation_takes_a_single_pixel_as_plain_numbers():
    """One pixel given as a complex and a float (no arrays): four samples whose
    demodulation returns the planted phase; B = 1000 e-, A = 100 e-, φ = 0."""
    samples, saturated = sample_correlation(100.0 + 0.0j, 1000.0, rng=np.random.default_rng(0),
                                            read_noise_e=0.0)
    assert samples.shape == (4,) and not saturated
    ideal = 1000.0 + (2.0 / np.pi) * 100.0 * np.cos(np.arange(4) * np.pi / 2)
    assert np.all(np.abs(samples - ideal) < 6 * np.sqrt(ideal))    # shot noise only


def test_detection_range_is_where_a_6_percent_target_falls_below_the_threshold(ir, wall):
    """With the threshold raised so that a 6 % black target's range is 3.0 m, a
    black wall facing the camera at 2.6 m is valid in the image's centre and
    one at 3.5 m is not (amplitude ±33 % / −27 % of the threshold); the camera
    vouches for free space no further (``max_range_m``)."""
    base = TofCamera(name="tof", config=TofConfig(kind="tof"))
    assert base.detection_range_m() == pytest.approx(8.89, abs=0.01)
    assert base.max_range_m == pytest.approx(base.unambiguous_range_m)    # 8.9 > 7.5 m
    threshold = base.amplitude_threshold * (base.detection_range_m() / 3.0) ** 2
    tof = TofCamera(name="tof", config=TofConfig(kind="tof", amplitude_threshold=threshold))
    assert tof.detection_range_m() == pytest.approx(3.0) and tof.max_range_m == pytest.approx(3.0)
    black = Material("black-6", albedo=0.04, ir_albedo=DARKEST_TARGET_REFLECTANCE)
    centre = (slice(62, 82), slice(78, 98))
    near = tof.measure(ir.scene(wall(2.6, material=black)), np.random.default_rng(1))
    far = tof.measure(ir.scene(wall(3.5, material=black)), np.random.default_rng(1))
    assert np.isfinite(near.depth[centre]).mean() > 0.95
    assert np.isfinite(far.depth[centre]).mean() < 0.05


def test_scattering_and_the_median_are_scenario_keys():
    from bumperlab.scenario import parse_scenario
    from bumperlab.sensors import make_sensor

    sc = parse_scenario({"version": 1, "name": "t", "sensors": [
        {"kind": "tof", "scattering": True, "median_filter": False}, {"kind": "tof", "name": "d"}]})
    on, default = (make_sensor(sc.sensor_name(i), c) for i, c in enumerate(sc.sensors))
    assert on.scatters and not on.median_filtered
    assert not default.scatters and default.median_filtered
