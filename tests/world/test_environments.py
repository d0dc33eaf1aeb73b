"""Environment presets: built, deterministic, the truck's path kept free."""

import numpy as np
import pytest

from bumperlab.scenario import Environment
from bumperlab.world import build_scene
from bumperlab.world.environments import (DAYLIGHT_AMBIENT_IR, PRESETS, build_environment)
from bumperlab.world.scene import Scene
from bumperlab.world.shading import shade_visible


def _scene(preset, **kw):
    parts = build_environment(preset, **kw)
    return Scene.from_objects(parts.objects, lights=parts.lights, ambient=parts.ambient,
                              ambient_ir=parts.ambient_ir)


def _grid(*axes):
    return np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], 1)


@pytest.mark.parametrize("preset", PRESETS)
def test_the_path_is_free_but_for_the_floor(preset):
    sc = _scene(preset)
    side = 1.4 if preset == "corridor" else 1.5
    # along the path: rays from x = -1 forward, nothing before x = 9.5
    o = _grid(np.array([-1.0]), np.linspace(-1.2, 1.2, 9), np.linspace(0.06, 2.1, 12))
    h = sc.cast(o, np.tile([1.0, 0, 0], (len(o), 1)))
    assert np.all(h.distance > 10.5)
    # down from 2.1 m: the first thing is the floor, z = 0
    o = _grid(np.linspace(-1, 9.5, 43), np.linspace(-1.2, 1.2, 9), np.array([2.1]))
    h = sc.cast(o, np.tile([0, 0, -1.0], (len(o), 1)))
    np.testing.assert_allclose(h.distance, 2.1, atol=1e-9)
    # up from 5 cm: nothing below 2.2 m
    o[:, 2] = 0.05
    h = sc.cast(o, np.tile([0, 0, 1.0], (len(o), 1)))
    assert np.all(h.distance > 2.15)
    # sideways from the centre line: nothing closer than the side limit
    o = _grid(np.linspace(-1, 9.5, 43), np.array([0.0]), np.linspace(0.06, 2.1, 12))
    for dy in (1.0, -1.0):
        h = sc.cast(o, np.tile([0, dy, 0], (len(o), 1)))
        assert np.all(h.distance >= side)


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("wall", ["brick", "gravel", "grass", "concrete", "plain", "none"])
def test_every_wall_texture_builds(preset, wall):
    parts = build_environment(preset, wall_texture=wall, floor_texture="tiles")
    names = {o.material.name for o in parts.objects}
    assert "floor-tiles" in names or "floor-tiles-glossy" in names
    if wall == "none":
        assert not any(n.startswith("wall-") for n in names)
    else:
        assert f"wall-{wall}" in names
    assert all(o.owner == "background" for o in parts.objects)
    assert len(parts.lights) >= 2


def test_no_walls_means_open_space():
    walled = _scene("corridor")
    open_ = _scene("corridor", wall_texture="none")
    o = np.array([[5.0, 0.0, 1.0]])
    assert walled.cast(o, np.array([[0, 1.0, 0]])).distance[0] == pytest.approx(1.45)
    assert np.isinf(open_.cast(o, np.array([[0, 1.0, 0]])).distance[0])


def test_defaults_and_determinism():
    a = build_environment("workshop")
    b = build_environment("workshop", wall_texture="brick", floor_texture="concrete")
    assert len(a.objects) == len(b.objects)
    for oa, ob in zip(a.objects, b.objects):
        assert oa.material == ob.material
        assert oa.mesh.vertices.tobytes() == ob.mesh.vertices.tobytes()
    assert a.lights == b.lights and a.ambient == b.ambient
    with pytest.raises(ValueError):
        build_environment("garden")


def test_daylight_raises_ambient_infrared():
    indoor = build_environment("open-hall")
    day = build_environment("open-hall", daylight=True)
    dim_day = build_environment("open-hall", daylight=True, illumination=0.3)
    assert day.ambient_ir >= 100 * indoor.ambient_ir
    assert day.ambient_ir == pytest.approx(indoor.ambient_ir + DAYLIGHT_AMBIENT_IR)
    assert day.ambient > indoor.ambient
    # sunlight does not dim with the lamps
    assert dim_day.ambient_ir == pytest.approx(0.3 * indoor.ambient_ir + DAYLIGHT_AMBIENT_IR)


def _camera_rays(n_side=40):
    az = np.linspace(-0.5, 0.5, n_side)
    el = np.linspace(-0.35, 0.3, n_side)
    A, E = np.meshgrid(az, el)
    d = np.stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], -1).reshape(-1, 3)
    return np.array([0.0, 0.0, 0.8]), d


@pytest.mark.parametrize("preset", PRESETS)
def test_illumination_scales_radiance_linearly(preset, small_rig):
    o, d = _camera_rays()
    rad = {}
    for level in (1.0, 0.3):
        sc = build_scene(Environment(preset=preset, illumination=level), small_rig())
        h = sc.cast(o, d)
        rad[level] = shade_visible(sc, h, d, pixel_angle_rad=0.01)
    assert rad[1.0].max() > 0.2
    np.testing.assert_allclose(rad[0.3], 0.3 * rad[1.0], rtol=1e-9, atol=1e-12)


def test_corridor_walls_get_shadows_of_the_rig(small_rig):
    """The left post of the frame (x = 5, y = 0.9) throws the shadow of the
    lamp at (6, -0.7, 2.7) onto the left wall."""
    lamp = np.array([6.0, -0.7, 2.7])
    post = np.array([5.0, 0.9, 1.0])
    t = (1.45 - lamp[1]) / (post - lamp)[1]
    wall_point = lamp + t * (post - lamp)
    assert 0.15 < wall_point[2] < 2.0
    origin = np.array([0.0, 0.0, 0.8])
    d = (wall_point - origin) / np.linalg.norm(wall_point - origin)
    with_rig = build_scene(Environment(preset="corridor"), small_rig())
    without = build_scene(Environment(preset="corridor"), None)
    shaded = [shade_visible(sc, sc.cast(origin, d[None]), d[None])[0]
              for sc in (with_rig, without)]
    assert shaded[0] < 0.8 * shaded[1]


def test_the_warehouse_is_an_aisle_of_racks_with_a_cross_aisle_and_a_rack_at_its_end():
    sc = _scene("warehouse")
    xs = np.linspace(-5.0, 20.5, 256)
    rows = ((xs > -5.9) & (xs < 9.9)) | ((xs > 13.1) & (xs < 21.0))
    cross = (xs > 10.2) & (xs < 12.8)

    def sideways(z, dy):
        o = np.column_stack([xs, np.zeros_like(xs), np.full_like(xs, z)])
        return sc.cast(o, np.tile([0, dy, 0], (len(o), 1))).distance

    for dy in (1.0, -1.0):
        beam = sideways(1.44, dy)            # the first beam level, 1.38-1.5 m
        np.testing.assert_allclose(beam[rows], 1.6, atol=1e-6)
        assert np.all(beam[cross] > 5.0)     # the cross aisle is open
        loads = sideways(0.5, dy)            # pallets on the floor, 0.8 m each, some places empty
        share = np.mean(loads[rows] < 2.8)
        assert 0.5 < share < 0.95
    ahead = sc.cast(np.array([[0.0, 0.0, 1.44]]), np.array([[1.0, 0.0, 0.0]])).distance[0]
    assert ahead == pytest.approx(22.0, abs=1e-6)   # the rack across the aisle's end
