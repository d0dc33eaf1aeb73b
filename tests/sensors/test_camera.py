"""The camera image chain: supersampling, vignetting, exposure, noise, encoding."""

import cv2
import numpy as np
import pytest

from bumperlab.geometry import PinholeCamera, make_pose, sensor_mount_pose
from bumperlab.rig.primitives import Box, Tube
from bumperlab.geometry import rot_x, rot_z
from bumperlab.sensors.camera import (AUTO_EXPOSURE_LIMITS, AUTO_EXPOSURE_TARGET_DN,
                                      DN_PER_RADIANCE, add_sensor_noise, auto_exposure_value,
                                      camera_rays, cos4_vignetting, encode_8bit, radiance_to_dn,
                                      render_image, render_radiance, sensor_image)
from bumperlab.world.scene import Material, PointLight, Scene, SceneObject

HEIGHT = 0.9  # camera height in these scenes, metres
NOISE_FREE = dict(noise_a=0.0, noise_b=0.0)
LINEAR = dict(gamma=1.0, vignetting=False)


def _wall(x_m, albedo, *, z_lo=-5.0, z_hi=6.0, name="wall"):
    """A wall facing the camera, its front face at x = x_m."""
    box = Box(make_pose(translation=(x_m + 0.05, 0.0, (z_lo + z_hi) / 2)), (0.1, 40.0, z_hi - z_lo))
    return SceneObject(box.to_mesh(), Material(name, albedo, albedo))


def _striped_wall(x_m, *, stripe_m=0.05, albedos=(0.55, 0.85)):
    """A textured wall: horizontal stripes of alternating albedo (texture-free materials)."""
    edges = np.arange(-1.0, 3.0 + 1e-9, stripe_m)
    return [_wall(x_m, albedos[i % 2], z_lo=lo, z_hi=hi, name=f"stripe{i % 2}")
            for i, (lo, hi) in enumerate(zip(edges[:-1], edges[1:]))]


def _cable(x_m, y_m=0.0):
    """The rig's 13 mm hanging cable F (black), from 1.8 m down to 0.3 m."""
    tube = Tube(((x_m, y_m, 1.8), (x_m, y_m, 0.3)), 0.0065)
    return SceneObject(tube.to_mesh(), Material("black", 0.04, 0.04))


def _crop(width, height, focal=500.0):
    """A window of the 640x480 / f=500 camera around its principal point."""
    return PinholeCamera(width, height, focal, focal, (width - 1) / 2.0, (height - 1) / 2.0)


# -- the cable F against a textured wall ------------------------------------
@pytest.mark.parametrize("distance_m", [3.0, 5.0, 7.0])
def test_thin_cable_is_a_dark_line(distance_m):
    # The lamp is straight above the camera, so the cable's shadow on the wall
    # hides behind the cable and the neighbouring columns are plain wall.
    scene = Scene.from_objects(_striped_wall(distance_m + 2.0) + [_cable(distance_m)],
                               lights=[PointLight((0.0, 0.0, 2.5), 20.0)], ambient=0.3)
    camera = _crop(96, 64)
    img = render_image(scene, camera, sensor_mount_pose(HEIGHT),
                       rng=np.random.default_rng(1)).astype(float)
    width_px = 500.0 * 0.013 / distance_m
    u = camera.cx  # the cable is on the optical axis: between columns 47 and 48
    cable_cols = img[:, int(np.floor(u)) - 1:int(np.ceil(u)) + 2]
    neighbours = np.hstack([img[:, 30:40], img[:, 56:66]])
    sigma = (neighbours - neighbours.mean(axis=1, keepdims=True)).std()
    deficit = neighbours.mean(axis=1) - cable_cols.min(axis=1)
    # Per row, the darkest of the cable's columns is far below the wall.
    assert 2.0 < sigma < 8.0
    assert np.median(deficit) > 5.0 * sigma, (width_px, np.median(deficit), sigma)
    assert np.mean(deficit > 3.0 * sigma) > 0.95
    # ... and the darkest column of a wide window is the cable's in almost all rows.
    darkest = np.argmin(img[:, 20:76], axis=1) + 20
    assert np.mean(np.abs(darkest - u) <= 1.5) > 0.95


def test_cable_contrast_falls_with_distance_as_its_pixel_coverage():
    """Sub-pixel widths give partial contrast (0.93 px at 7 m), not a gap."""
    deficits = []
    for d in (3.0, 7.0):
        scene = Scene.from_objects([_wall(d + 2.0, 0.8), _cable(d, y_m=0.0)], ambient=1.0)
        camera = PinholeCamera(65, 20, 500.0, 500.0, 32.0, 9.5)  # cable centred on column 32
        img = render_image(scene, camera, sensor_mount_pose(HEIGHT), rays_per_pixel=16,
                           rng=np.random.default_rng(3), **NOISE_FREE, **LINEAR).astype(float)
        wall = img[:, :20].mean()
        deficits.append((wall - img[:, 32]).mean() / wall)
    # 2.17 px wide at 3 m covers column 32 completely; 0.93 px at 7 m ~93 % of it.
    assert deficits[0] > 0.92
    assert 0.80 < deficits[1] < 0.96


# -- supersampling ------------------------------------------------------------
@pytest.mark.parametrize("n, seed", [(1, None), (4, None), (4, 3), (9, 4)])
def test_camera_rays_are_pixel_rays_rotated(n, seed):
    camera = PinholeCamera(37, 23, 41.0, 44.0, 17.3, 12.1)
    R = rot_z(0.4) @ rot_x(-0.3)
    fast = camera_rays(camera, R, n, None if seed is None else np.random.default_rng(seed))
    ref = camera.pixel_rays(n, None if seed is None else np.random.default_rng(seed))
    np.testing.assert_allclose(fast, ref.reshape(-1, 3) @ R.T, rtol=0, atol=1e-13)


@pytest.mark.parametrize("rays, lo, hi", [(4, 0.42, 0.58), (16, 0.45, 0.55), (1, 0.97, 1.01)])
def test_half_pixel_bar_gives_half_contrast(rays, lo, hi):
    Z = 4.0
    bar = Box(make_pose(translation=(Z + 0.001, 0.0, HEIGHT)), (0.002, 0.5 * Z / 500.0, 3.0))
    scene = Scene.from_objects([_wall(6.0, 0.8), SceneObject(bar.to_mesh(), Material("ink", 0.0, 0.0))],
                               ambient=1.0)
    camera = PinholeCamera(65, 200, 500.0, 500.0, 32.0, 99.5)  # bar centred on column 32
    img = render_image(scene, camera, sensor_mount_pose(HEIGHT), rays_per_pixel=rays,
                       rng=np.random.default_rng(5) if rays > 1 else None,
                       **NOISE_FREE, **LINEAR).astype(float)
    wall = img[:, :25].mean()
    contrast = 1.0 - img.mean(axis=0) / wall
    # One ray per pixel aliases: the bar is all or nothing; supersampling
    # gives the area it covers (half the pixel).
    assert lo < contrast[32] < hi
    assert abs(contrast[31]) < 0.02 and abs(contrast[33]) < 0.02


# -- vignetting ---------------------------------------------------------------
def test_cos4_vignetting_map_is_analytic():
    camera = PinholeCamera.from_focal(640, 480, 500.0)
    v = cos4_vignetting(camera)
    assert v.shape == (480, 640) and not v.flags.writeable
    corner = 1.0 / (1.0 + (319.5**2 + 239.5**2) / 500.0**2) ** 2
    assert v[0, 0] == pytest.approx(corner, rel=1e-12)
    assert v[240, 320] == pytest.approx(1.0 / (1.0 + 0.5 / 500.0**2) ** 2, rel=1e-12)
    assert v[0, 0] == pytest.approx(0.3728, abs=1e-4)


def test_rendered_corner_over_centre_is_cos4():
    scene = Scene.from_objects([_wall(8.0, 1.0, z_lo=-10.0, z_hi=12.0)], ambient=1.2)
    camera = PinholeCamera.from_focal(640, 480, 500.0)
    kw = dict(rays_per_pixel=1, rng=None, gamma=1.0, **NOISE_FREE)
    img = render_image(scene, camera, sensor_mount_pose(HEIGHT), vignetting=True, **kw)
    flat = render_image(scene, camera, sensor_mount_pose(HEIGHT), vignetting=False, **kw)
    centre = float(img[239:241, 319:321].mean())
    assert centre == pytest.approx(240.0, abs=1.0)  # 1.2 · 1.0 · 200 DN on the axis
    expected = cos4_vignetting(camera)
    for r, c in [(0, 0), (0, 639), (479, 0), (479, 639), (0, 320), (240, 0)]:
        assert img[r, c] / centre == pytest.approx(expected[r, c], abs=0.006)
    assert np.ptp(flat) == 0


# -- noise --------------------------------------------------------------------
@pytest.mark.parametrize("y, a, b", [(100.0, 0.4, 1.0), (10.0, 0.4, 1.0), (60.0, 1.5, 4.0)])
def test_noise_variance_is_a_y_plus_b(y, a, b):
    dn = np.full((300, 300), y)
    noisy = add_sensor_noise(dn, noise_a=a, noise_b=b, rng=np.random.default_rng(0))
    assert noisy.var() == pytest.approx(a * y + b, rel=0.05)
    assert noisy.mean() == pytest.approx(y, abs=0.1)


def test_noise_of_a_rendered_flat_patch():
    scene = Scene.from_objects([_wall(5.0, 0.8)], ambient=0.5)
    camera = _crop(128, 96)
    img = render_image(scene, camera, sensor_mount_pose(HEIGHT), noise_a=0.4, noise_b=1.0,
                       rng=np.random.default_rng(2), **LINEAR).astype(float)
    y = 0.8 * 0.5 * DN_PER_RADIANCE  # 80 DN
    assert img.mean() == pytest.approx(y, abs=0.5)
    # + 1/12: the 8-bit quantisation step.
    assert img.var() == pytest.approx(0.4 * y + 1.0 + 1.0 / 12.0, rel=0.25)
    assert img.var() == pytest.approx(0.4 * y + 1.0 + 1.0 / 12.0, rel=0.08)


def test_same_seed_same_png_other_seed_other_noise():
    scene = Scene.from_objects([_wall(6.0, 0.8), _cable(4.0)], ambient=0.5)
    camera = _crop(80, 60)

    def png(seed):
        img = render_image(scene, camera, sensor_mount_pose(HEIGHT), rng=np.random.default_rng(seed))
        return img, cv2.imencode(".png", img)[1].tobytes()

    a, pa = png(11)
    b, pb = png(11)
    c, pc = png(12)
    assert pa == pb
    assert pa != pc
    # Away from the cable the two images differ by noise only: √2 · σ, σ the
    # sensor noise of the wall (80 DN linear) carried through the gamma curve.
    diff = (a.astype(float) - c.astype(float))[:, :30]
    y = 0.8 * 0.5 * DN_PER_RADIANCE
    slope = (1 / 2.2) * (y / 255.0) ** (1 / 2.2 - 1)
    sigma = np.sqrt(0.4 * y + 1.0) * slope
    assert np.mean(diff != 0) > 0.5
    assert diff.std() == pytest.approx(np.sqrt(2.0) * sigma, rel=0.15)


def test_no_rng_needs_noise_free():
    scene = Scene.from_objects([_wall(5.0, 0.8)])
    with pytest.raises(ValueError, match="rng"):
        render_image(scene, _crop(8, 8), sensor_mount_pose(HEIGHT), rng=None)


# -- exposure and encoding ----------------------------------------------------
def test_default_exposure_gives_mid_grey_without_saturation():
    # A grey wall (albedo 0.3) and a white one, nominally lit (radiance = albedo).
    camera = _crop(64, 48)
    out = {}
    for albedo in (0.3, 1.0):
        scene = Scene.from_objects([_wall(5.0, albedo)], ambient=1.0)
        out[albedo] = render_image(scene, camera, sensor_mount_pose(HEIGHT),
                                   rng=np.random.default_rng(0))
    assert 115 < np.median(out[0.3]) < 145
    assert np.median(out[1.0]) < 245 and np.mean(out[1.0] == 255) < 0.01


def test_auto_exposure_puts_the_median_at_18_percent_grey():
    dim = Scene.from_objects([_wall(5.0, 0.5)], ambient=0.05)  # 5 DN linear at exposure 1
    camera = _crop(64, 48)
    plain = render_image(dim, camera, sensor_mount_pose(HEIGHT), rng=None, **NOISE_FREE)
    auto = render_image(dim, camera, sensor_mount_pose(HEIGHT), rng=None, auto_exposure=True,
                        **NOISE_FREE)
    target = 255.0 * (AUTO_EXPOSURE_TARGET_DN / 255.0) ** (1 / 2.2)  # ≈ 117
    assert np.median(auto) == pytest.approx(target, abs=1.5)
    assert np.median(plain) < 45


def test_encode_gamma_and_clipping():
    dn = np.array([[-5.0, 0.0, 63.75, 255.0, 400.0]])
    assert encode_8bit(dn, gamma=1.0).tolist() == [[0, 0, 64, 255, 255]]
    assert encode_8bit(dn, gamma=2.0).tolist() == [[0, 0, 128, 255, 255]]


def test_render_radiance_of_an_empty_scene_is_zero_and_checks_input():
    scene = Scene.from_objects([])
    r = render_radiance(scene, _crop(10, 6), sensor_mount_pose(HEIGHT), rays_per_pixel=4,
                        rng=np.random.default_rng(0))
    assert r.shape == (6, 10) and np.all(r == 0.0)
    with pytest.raises(ValueError, match="square number"):
        render_radiance(scene, _crop(10, 6), sensor_mount_pose(HEIGHT), rays_per_pixel=3)
    with pytest.raises(ValueError, match="4, 4"):
        render_radiance(scene, _crop(10, 6), np.eye(3))


# -- the chain's steps on planted radiance maps ------------------------------------
def test_radiance_to_dn_is_exposure_times_200_times_vignetting():
    radiance = np.array([[0.0, 0.5], [1.0, 2.0]])
    vig = np.array([[1.0, 0.25], [0.5, 1.0]])
    y = radiance_to_dn(radiance, exposure=2.0, vignetting=vig)
    np.testing.assert_allclose(y, [[0.0, 50.0], [200.0, 800.0]], rtol=1e-12)  # not clipped
    np.testing.assert_allclose(radiance_to_dn(radiance), radiance * DN_PER_RADIANCE, rtol=1e-12)
    with pytest.raises(ValueError, match="exposure"):
        radiance_to_dn(radiance, exposure=0.0)
    with pytest.raises(ValueError, match=r"\(h, w\)"):
        radiance_to_dn(np.ones(3))


def test_auto_exposure_value_from_the_median_after_vignetting():
    """Median radiance 0.2 → 40 DN at exposure 1, so 45.9 DN (18 % of 255)
    needs 1.1475; vignetting 0.5 everywhere halves the median and doubles
    the exposure; a tiny or empty median is clipped or gives 1."""
    radiance = np.array([[0.1, 0.2, 0.9], [0.2, 0.2, 0.05]])   # median 0.2
    assert auto_exposure_value(radiance) == pytest.approx(AUTO_EXPOSURE_TARGET_DN / 40.0,
                                                          rel=1e-12)
    half = np.full(radiance.shape, 0.5)
    assert auto_exposure_value(radiance, vignetting=half) == pytest.approx(
        AUTO_EXPOSURE_TARGET_DN / 20.0, rel=1e-12)
    assert auto_exposure_value(radiance, target_dn=80.0) == pytest.approx(2.0, rel=1e-12)
    assert auto_exposure_value(np.full((2, 2), 1e-6)) == AUTO_EXPOSURE_LIMITS[1]
    assert auto_exposure_value(np.full((2, 2), 1e3)) == AUTO_EXPOSURE_LIMITS[0]
    assert auto_exposure_value(np.array([[0.0, 0.0, 5.0]])) == 1.0


def test_sensor_image_is_the_chain_of_its_steps():
    """Noise-free and linear, radiance 0.5 is 100 DN; gamma 2.2 gives
    255·(100/255)^(1/2.2) = 166.6 → 167; 2.0 saturates at 255. With noise the image
    is, draw for draw, encode(add_noise(radiance_to_dn)) of the same rng."""
    radiance = np.array([[0.5, 2.0, 0.0]])
    assert sensor_image(radiance, gamma=1.0, rng=None, **NOISE_FREE).tolist() == [[100, 255, 0]]
    assert sensor_image(radiance, rng=None, **NOISE_FREE).tolist() == [[167, 255, 0]]
    vig = np.array([[0.5, 0.5, 0.5]])
    assert sensor_image(radiance, vignetting=vig, exposure=1.5, gamma=1.0, rng=None,
                        **NOISE_FREE).tolist() == [[75, 255, 0]]   # 300 DN clipped
    flat = np.full((32, 32), 0.4)
    noisy = sensor_image(flat, rng=np.random.default_rng(3))
    expected = encode_8bit(add_sensor_noise(radiance_to_dn(flat), rng=np.random.default_rng(3)))
    np.testing.assert_array_equal(noisy, expected)
    assert noisy.std() > 0
    with pytest.raises(ValueError, match="rng"):
        sensor_image(flat, rng=None)


def test_gain_amplifies_the_noise_as_the_signal():
    """σ² = a·g·y + b·g²: the same output level reached by gain 4 is twice as noisy
    in its read-noise part and √4 in its shot part."""
    from bumperlab.sensors.exposure import split_exposure

    y = np.full((200, 200), 50.0)
    plain = add_sensor_noise(y, noise_a=0.4, noise_b=1.0, rng=np.random.default_rng(1))
    gained = add_sensor_noise(y, noise_a=0.4, noise_b=1.0, rng=np.random.default_rng(1), gain=4.0)
    assert np.std(plain) == pytest.approx(np.sqrt(0.4 * 50 + 1), rel=0.02)
    assert np.std(gained) == pytest.approx(np.sqrt(0.4 * 4 * 50 + 16), rel=0.02)
    assert split_exposure(2.0) == (2.0, 1.0)
    assert split_exposure(8.0) == (4.0, 2.0)
    assert split_exposure(1e4, max_gain=8.0) == (4.0, 8.0)       # the limit darkens
    with pytest.raises(ValueError):
        split_exposure(0.0)
    with pytest.raises(ValueError):
        add_sensor_noise(y, rng=np.random.default_rng(1), gain=0.5)


def test_a_dim_scene_brightened_by_auto_exposure_is_noisier():
    """The trinocular's one exposure: in a dim scene auto exposure reaches its
    shutter limit and adds gain; the three images share it."""
    from bumperlab.rig.catalogue import build_rig
    from bumperlab.scenario import Environment, TrinocularConfig
    from bumperlab.sensors.trinocular import TrinocularCamera
    from bumperlab.world import build_scene

    rig = build_rig("paper4", distance_m=4.0)
    cfg = dict(kind="trinocular", resolution=(160, 120), focal_px=125.0, rays_per_pixel=1,
               auto_exposure=True)
    bright = build_scene(Environment(preset="workshop", illumination=1.0), rig)
    dim = build_scene(Environment(preset="basement", illumination=0.3), rig)
    cam = TrinocularCamera(name="t", config=TrinocularConfig(**cfg))
    a = cam.capture(bright, np.random.default_rng(0))
    b = cam.capture(dim, np.random.default_rng(0))
    assert a.gain == 1.0 and b.shutter == 4.0 and b.gain > 1.0
    capped = TrinocularCamera(name="t", config=TrinocularConfig(**cfg, max_gain=1.0))
    c = capped.capture(dim, np.random.default_rng(0))
    assert c.gain == 1.0
    # capped at no gain, the dim image stays darker
    assert np.median(c.images["left"].image) < np.median(b.images["left"].image)


def test_render_radiance_is_the_cast_and_shading_of_its_rays():
    """The renderer finds first hits by rasterisation; per ray it is what
    Scene.cast + shade_visible give (the slow path), to the last bit where
    both find the same triangle (all rays here but a few at an edge)."""
    from bumperlab.world.shading import shade_visible
    from bumperlab.world.textures import DEFAULT_SCALE_M

    floor = Box(make_pose(translation=(0.0, 0.0, -0.05)), (40.0, 40.0, 0.1))
    floor_mat = Material("floor", 0.35, 0.35, texture="concrete",
                         texture_scale_m=DEFAULT_SCALE_M["concrete"], mirror=0.03)
    scene = Scene.from_objects([*_striped_wall(6.0), _cable(4.0),
                                SceneObject(floor.to_mesh(), floor_mat)],
                               lights=[PointLight((2.0, 0.5, 3.0), 9.0)], ambient=0.2)
    camera = _crop(80, 60)
    T = sensor_mount_pose(HEIGHT, tilt_deg=8.0)
    fast = render_radiance(scene, camera, T, rays_per_pixel=4, rng=np.random.default_rng(7))
    rays = camera_rays(camera, T[:3, :3], 4, np.random.default_rng(7))
    hits = scene.cast(T[:3, 3], rays)
    slow = shade_visible(scene, hits, rays, pixel_angle_rad=1.0 / (camera.fx * 2.0))
    slow = slow.reshape(camera.height, camera.width, 4).mean(axis=2)
    assert slow.std() > 0.05
    assert (fast == slow).mean() > 0.99
    np.testing.assert_allclose(fast, slow, atol=0.05)


@pytest.mark.parametrize("samples", [1, 4, 9, 16])
def test_pixel_means_are_numpy_means_to_the_bit(samples):
    from bumperlab.sensors.camera import _pixel_means

    rng = np.random.default_rng(samples)
    rays = rng.random(12 * 10 * samples) * rng.choice([1e-3, 1.0, 1e3], 12 * 10 * samples)
    np.testing.assert_array_equal(_pixel_means(rays, 12, 10),
                                  rays.reshape(12, 10, samples).mean(axis=2))
