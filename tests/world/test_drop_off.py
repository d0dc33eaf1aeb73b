"""``environment.drop_off_m``: the floor ends there, a lower ground 1.2 m below beyond."""

import numpy as np
import pytest

from bumperlab.errors import ScenarioError
from bumperlab.scenario import Environment, parse_scenario
from bumperlab.world import build_scene
from bumperlab.world.drop_off import DROP_M
from bumperlab.world.environments import PRESETS, build_environment


def _grid(*axes):
    return np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], 1)


@pytest.mark.parametrize("preset", PRESETS)
def test_the_floor_ends_at_the_drop_off(preset):
    """Rays straight down from 2.1 m across the path: the floor (z = 0) up to
    the edge at 3 m, the lower ground (z = −1.2) beyond it, to 9.5 m."""
    scene = build_scene(Environment(preset=preset, drop_off_m=3.0))
    o = _grid(np.linspace(-0.9, 9.5, 105), np.linspace(-1.2, 1.2, 7), np.array([2.1]))
    h = scene.cast(o, np.tile([0.0, 0.0, -1.0], (len(o), 1)))
    z = h.points[:, 2]
    np.testing.assert_allclose(z[o[:, 0] < 3.0], 0.0, atol=1e-9)
    np.testing.assert_allclose(z[o[:, 0] > 3.0], -DROP_M, atol=1e-9)


def test_the_walls_reach_down_and_what_stands_beyond_is_lowered():
    """Corridor, edge at 3 m: beyond it a ray sideways 0.6 m below the floor
    meets the wall (y = ±1.45); the door at x = 12 m (0–2.05 m) now stands on
    the lower ground; what hangs (the lamps) and the ceiling stay."""
    plain = build_environment("corridor")
    drop = build_environment("corridor", drop_off_m=3.0)
    scene = build_scene(Environment(preset="corridor", drop_off_m=3.0))
    o = _grid(np.linspace(3.5, 9.5, 13), np.array([0.0]), np.array([-0.6]))
    for dy in (1.0, -1.0):
        h = scene.cast(o, np.tile([0.0, dy, 0.0], (len(o), 1)))
        np.testing.assert_allclose(h.distance, 1.45, atol=0.031)  # wall or its skirting
    bounds = {tuple(np.round(ob.mesh.bounds.ravel(), 6)) for ob in drop.objects}
    door = (12.0, 1.42, 0.0, 12.9, 1.45, 2.05)
    assert door in {tuple(np.round(ob.mesh.bounds.ravel(), 6)) for ob in plain.objects}
    assert door not in bounds
    assert (12.0, 1.42, -DROP_M, 12.9, 1.45, round(2.05 - DROP_M, 6)) in bounds
    assert drop.lights == plain.lights
    assert len(drop.objects) == len(plain.objects) + 1     # the slab: dock + lower ground


def test_no_drop_off_leaves_the_room_as_it_was():
    a = build_environment("workshop")
    b = build_environment("workshop", drop_off_m=None)
    assert [o.mesh.bounds.tolist() for o in a.objects] == [o.mesh.bounds.tolist()
                                                           for o in b.objects]


@pytest.mark.parametrize("value", [0, -1.0, 10.5, "3", True])
def test_drop_off_m_out_of_range_is_refused(value):
    with pytest.raises(ScenarioError, match="environment.drop_off_m"):
        parse_scenario({"version": 1, "name": "t", "environment": {"drop_off_m": value},
                        "sensors": [{"kind": "trinocular"}]}, source="t.yaml")


def test_drop_off_m_default_is_none_and_accepts_a_distance():
    assert Environment().drop_off_m is None
    assert Environment(drop_off_m=3).drop_off_m == 3.0
