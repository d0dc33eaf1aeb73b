"""Shading: Lambert with inverse square, hard shadows, highlights, mirror bounce."""

import numpy as np
import pytest
import trimesh

from bumperlab.world.scene import Hits, Material, PointLight, Scene, SceneObject
from bumperlab.world.shading import (IR_TEXTURE_CONTRAST, SURFACE_OFFSET_M, albedo_at,
                                     shade_visible)

T = trimesh.transformations.translation_matrix
MATTE = Material("matte", albedo=0.5, ir_albedo=0.6)


def _floor(material=MATTE, size=40.0):
    return SceneObject(trimesh.creation.box(extents=(size, size, 0.1), transform=T((0, 0, -0.05))),
                       material)


def _look_at(sc, origin, targets, **kw):
    origin = np.asarray(origin, float)
    d = np.asarray(targets, float) - origin
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    h = sc.cast(origin, d)
    return h, shade_visible(sc, h, d, **kw)


def test_lambert_inverse_square_known_answer():
    lamp = PointLight((1.0, 2.0, 3.0), 5.0)
    sc = Scene.from_objects([_floor()], lights=[lamp], ambient=0.1)
    targets = np.array([[1.0, 2.0, 0.0], [3.0, -1.0, 0.0], [-2.0, 0.5, 0.0]])
    h, rad = _look_at(sc, (0, 0, 1.5), targets)
    to_l = np.asarray(lamp.position) - targets
    r = np.linalg.norm(to_l, axis=1)
    expected = 0.5 * (0.1 + 5.0 * (to_l[:, 2] / r) / r**2)
    np.testing.assert_allclose(rad, expected, rtol=1e-9)


def test_radiance_scale_white_wall_about_one():
    # a white wall 2 m from a lamp of intensity 4 (irradiance 1.0) + ambient 0.25
    wall = SceneObject(trimesh.creation.box(extents=(0.1, 10, 10), transform=T((5.05, 0, 0))),
                       Material("white", 0.8, 0.85))
    sc = Scene.from_objects([wall], lights=[PointLight((3.0, 0.0, 0.0), 4.0)], ambient=0.25)
    _, rad = _look_at(sc, (0, 0, 0), [[5.0, 0, 0]])
    assert rad[0] == pytest.approx(1.0)


def test_lamp_shadow_behind_an_occluder():
    occluder = SceneObject(trimesh.creation.box(extents=(0.4, 0.4, 0.4), transform=T((3, 0, 1.5))),
                           MATTE)
    lamp = PointLight((3.0, 0.0, 3.0), 9.0)
    sc = Scene.from_objects([_floor(), occluder], lights=[lamp], ambient=0.2)
    # floor under the box (in its shadow) and 1.5 m beside it (lit)
    targets = np.array([[3.0, 0.0, 0.0], [3.0, 1.5, 0.0], [3.0, 0.1, 0.0]])
    h, rad = _look_at(sc, (0, 0, 1.0), targets)
    assert h.hit.all() and np.allclose(h.points[:, 2], 0, atol=1e-9)
    assert rad[0] == pytest.approx(0.5 * 0.2, rel=1e-9)  # ambient only
    assert rad[2] == pytest.approx(0.5 * 0.2, rel=1e-9)
    lit = 0.5 * (0.2 + 9.0 * 3.0 / np.hypot(1.5, 3.0) ** 3)
    assert rad[1] == pytest.approx(lit, rel=1e-9)
    _, unshadowed = _look_at(sc, (0, 0, 1.0), targets, shadows=False)
    assert unshadowed[0] == pytest.approx(0.5 * (0.2 + 1.0), rel=1e-9)


def test_the_two_strongest_lamps_cast_shadows():
    # three lamps above one occluder; a floor point under it is shadowed from
    # the two strongest (directly above) and lit by the weak far one
    occluder = SceneObject(trimesh.creation.box(extents=(1.0, 1.0, 0.05), transform=T((3, 0, 1.0))),
                           MATTE)
    lamps = [PointLight((3.0, 0.0, 3.0), 9.0), PointLight((3.1, 0.0, 3.0), 9.0),
             PointLight((-5.0, 0.0, 3.0), 30.0)]
    sc = Scene.from_objects([_floor(), occluder], lights=lamps, ambient=0.0)
    p = np.array([[3.0, 0.0, 0.0]])
    _, rad = _look_at(sc, (0, 0, 0.5), p)
    far = lamps[2]
    to_far = np.asarray(far.position) - p[0]
    expected = 0.5 * far.intensity * to_far[2] / np.linalg.norm(to_far) ** 3
    assert rad[0] == pytest.approx(expected, rel=1e-9)


def test_blinn_phong_highlight_at_the_mirror_direction():
    glossy = Material("glossy", albedo=0.1, ir_albedo=0.1, specular=0.5, shininess=50.0)
    lamp = PointLight((6.0, 0.0, 2.0), 10.0)
    sc = Scene.from_objects([_floor(glossy)], lights=[lamp], ambient=0.1)
    # camera at height 1: the lamp's mirror point is at x = 6 * 1 / 3 = 2
    targets = np.array([[2.0, 0.0, 0.0], [2.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    _, rad = _look_at(sc, (0, 0, 1.0), targets)
    _, matte = _look_at(Scene.from_objects([_floor(Material("m", 0.1, 0.1))], lights=[lamp],
                                           ambient=0.1), (0, 0, 1.0), targets)
    r2 = np.sum((np.asarray(lamp.position) - targets[0]) ** 2)
    assert rad[0] - matte[0] == pytest.approx(0.5 * 10.0 / r2, rel=1e-6)  # n.h = 1
    assert rad[1] - matte[1] < 0.01 * (rad[0] - matte[0])


def test_glossy_floor_mirrors_an_object():
    floor = Material("glossy floor", albedo=0.3, ir_albedo=0.3, mirror=0.03)
    box = SceneObject(trimesh.creation.box(extents=(0.2, 1.0, 1.0), transform=T((6, 0, 0.6))),
                      Material("white", 0.8, 0.8))
    lamp = PointLight((2.0, 0.0, 3.0), 9.0)
    sc = Scene.from_objects([_floor(floor), box], lights=[lamp], ambient=0.3)
    # camera 0.5 m high; the box's front face point (5.9, 0, 0.6) mirrored is
    # (5.9, 0, -0.6): the ray towards it crosses the floor at x = 5.9 * 0.5 / 1.1
    x_refl = 5.9 * 0.5 / 1.1
    targets = np.array([[x_refl, 0.0, 0.0], [x_refl, 3.0, 0.0]])  # beside: mirrors empty space
    h, with_refl = _look_at(sc, (0, 0, 0.5), targets)
    _, without = _look_at(sc, (0, 0, 0.5), targets, reflections=False)
    d = targets[0] - [0, 0, 0.5]
    cos_i = 0.5 / np.linalg.norm(d)
    fresnel = 0.03 + 0.97 * (1 - cos_i) ** 5
    # the box is matte: the mirror sees the radiance the camera sees directly
    _, box_front = _look_at(sc, (0, 0, 0.5), [[5.9, 0.0, 0.6]])
    # (rel 1e-4: the mirror ray starts SURFACE_OFFSET_M above the floor)
    assert with_refl[0] == pytest.approx((1 - fresnel) * without[0] + fresnel * box_front[0],
                                         rel=1e-4)
    assert with_refl[0] > without[0] + 0.05
    # where the mirror ray leaves the scene only the (1 - F) diffuse part stays
    assert with_refl[1] < without[1]


def test_albedo_bands_and_textures():
    wall = Material("wall", albedo=0.5, ir_albedo=0.7, texture="gravel", texture_scale_m=0.5)
    sc = Scene.from_objects([_floor(wall)])
    rng = np.random.default_rng(3)
    targets = np.stack([rng.uniform(1, 6, 3000), rng.uniform(-3, 3, 3000), np.zeros(3000)], 1)
    d = targets - [0, 0, 1.0]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    h = sc.cast(np.array([0, 0, 1.0]), d)
    vis = albedo_at(sc, h, "visible")
    ir = albedo_at(sc, h, "ir")
    assert vis.mean() == pytest.approx(0.5, abs=0.03)
    assert ir.mean() == pytest.approx(0.7, abs=0.03)
    ratio = (ir / 0.7).std() / (vis / 0.5).std()
    assert ratio == pytest.approx(IR_TEXTURE_CONTRAST, abs=0.08)
    with pytest.raises(ValueError):
        albedo_at(sc, h, "uv")


def test_misses_shade_to_zero_and_filtering_smooths():
    wall = Material("wall", albedo=0.5, ir_albedo=0.5, texture="brick", texture_scale_m=0.75)
    sc = Scene.from_objects([_floor(wall, size=200.0)], lights=[PointLight((0, 0, 5), 20.0)],
                            ambient=0.2)
    d = np.stack([np.ones(4000), np.linspace(-0.3, 0.3, 4000), np.full(4000, -0.1)], 1)
    d = np.vstack([d, [[0.0, 0.0, 1.0]]])  # one ray into the sky
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    h = sc.cast(np.array([0, 0, 1.0]), d)
    sharp = shade_visible(sc, h, d)
    smooth = shade_visible(sc, h, d, pixel_angle_rad=0.6 / 4000)
    assert sharp[-1] == 0.0 and smooth[-1] == 0.0
    # 10 m away one ray covers ~1.5 cm of bricks: filtering removes the grain
    # between neighbouring rays
    assert np.abs(np.diff(smooth[:-1])).mean() < 0.5 * np.abs(np.diff(sharp[:-1])).mean()


def test_shadow_rays_leave_thin_objects():
    # a lit 13 mm cable: its lit side must not shadow itself
    from bumperlab.rig.primitives import Tube

    cable = SceneObject(Tube(((5, 0, 2), (5, 0, 0.5)), 0.0065).to_mesh(), MATTE)
    sc = Scene.from_objects([cable], lights=[PointLight((0.0, 0.0, 1.2), 4.0)], ambient=0.0)
    h, rad = _look_at(sc, (0, 0, 1.2), [[5.0, 0.0, 1.2]])
    assert h.hit.all()
    # lit (a facet of the 11-sided tube is at most 16 degrees off the lamp)
    assert rad[0] > 0.95 * 0.5 * 4.0 / h.distance[0] ** 2
    assert SURFACE_OFFSET_M < 0.0065 / 10


def test_shade_checks_lengths():
    sc = Scene.from_objects([_floor()])
    h = sc.cast(np.zeros(3), np.array([[0, 0, -1.0]]))
    with pytest.raises(ValueError):
        shade_visible(sc, h, np.zeros((2, 3)))
    assert isinstance(h, Hits)


def test_threads_do_not_change_radiance():
    from bumperlab.world import scene as scene_mod

    floor = Material("glossy tiles", albedo=0.4, ir_albedo=0.4, texture="tiles",
                     texture_scale_m=2.4, mirror=0.03, specular=0.3, shininess=100.0)
    occluder = SceneObject(trimesh.creation.box(extents=(0.5, 0.5, 1.0), transform=T((4, 0, 0.5))),
                           MATTE)
    sc = Scene.from_objects([_floor(floor), occluder],
                            lights=[PointLight((3, 1, 2.5), 6.0), PointLight((6, -1, 2.5), 6.0)],
                            ambient=0.2)
    rng = np.random.default_rng(5)
    d = rng.normal(size=(50000, 3)) * [0.3, 0.5, 0.3] + [1, 0, -0.2]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    before = scene_mod.ray_threads()
    try:
        out = []
        for n in (1, 2):
            scene_mod.set_ray_threads(n)
            h = sc.cast(np.array([0, 0, 0.8]), d)
            out.append(shade_visible(sc, h, d, pixel_angle_rad=2e-3))
            out.append(albedo_at(sc, h, "ir"))
    finally:
        scene_mod.set_ray_threads(before)
    assert out[0].std() > 0.02
    np.testing.assert_array_equal(out[0], out[2])
    np.testing.assert_array_equal(out[1], out[3])


@pytest.mark.parametrize("exponent", [0.0, 1.0, 20.0, 30.0, 80.0, 37.5, 2000.0])
def test_power_is_x_to_the_exponent(exponent):
    from bumperlab.world.shading import _power

    for x in (0.0, 0.3, 0.97, 1.0):
        assert _power(x, exponent) == pytest.approx(x ** exponent, rel=1e-13, abs=1e-300)
