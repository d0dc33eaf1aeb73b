"""Assemble a scene from a scenario's environment and a placed rig."""

from __future__ import annotations

from bumperlab.scenario import Environment
from bumperlab.world.environments import build_environment
from bumperlab.world.materials import material_for_surface
from bumperlab.world.scene import Scene, SceneObject


def rig_objects(rig) -> list:
    """The rig's items as scene objects.

    Parameters
    ----------
    rig : bumperlab.rig.items.Rig or None

    Returns
    -------
    list of SceneObject
        One per item: its mesh, the material of its surface class, and the
        item's name as owner (for the evaluator only).
    """
    if rig is None:
        return []
    return [SceneObject(item.to_mesh(), material_for_surface(item.surface), owner=item.name)
            for item in rig.items]


def build_scene(environment: Environment | None, rig=None) -> Scene:
    """The simulated world of a scenario: environment preset plus rig.

    Parameters
    ----------
    environment : bumperlab.scenario.Environment or None
        The scenario's ``environment`` block; None = its defaults.
    rig : bumperlab.rig.items.Rig or None
        The placed rig (world frame); None = an empty scene (``model: none``).

    Returns
    -------
    Scene
        Deterministic: the same inputs give the same meshes, materials and
        lights.
    """
    env = Environment() if environment is None else environment
    parts = build_environment(env.preset, wall_texture=env.wall_texture,
                              floor_texture=env.floor_texture,
                              illumination=env.illumination, daylight=env.daylight,
                              drop_off_m=env.drop_off_m)
    return Scene.from_objects(list(parts.objects) + rig_objects(rig), lights=parts.lights,
                              ambient=parts.ambient, ambient_ir=parts.ambient_ir)
