"""A sensor on a moved vehicle (``T_world_vehicle``, a drive) sees what the same
sensor sees of the scene moved the other way: only the rays move, the
capture stays in the vehicle frame."""

import numpy as np
import pytest

from bumperlab.geometry import make_pose
from bumperlab.rig.primitives import Box, pose_tuple
from bumperlab.scenario import KinectConfig, Lidar2dConfig, StereoConfig, TofConfig
from bumperlab.sensors import make_sensor
from bumperlab.sensors.base import in_world
from bumperlab.world.scene import Scene, SceneObject

SHIFT = np.array([1.5, -0.2, 0.0])


def _scene(ir, offset):
    """A wall 3.5 m ahead and a white post 2.5 m ahead, 0.2 m left, moved by ``offset``."""
    post = SceneObject(Box(pose_tuple(make_pose(np.eye(3), [2.5, 0.2, 1.0])),
                           (0.1, 0.1, 2.0)).to_mesh(), ir.WHITE)
    objs = [ir.wall(3.5, material=ir.GREY), post]
    for obj in objs:
        obj.mesh.apply_translation(offset)
    return Scene.from_objects(objs, ambient_ir=0.01)


CONFIGS = {
    "lidar2d": Lidar2dConfig(kind="lidar2d"),
    "tof": TofConfig(kind="tof", subrays=4),
    "kinect": KinectConfig(kind="kinect"),
    "stereo": StereoConfig(kind="stereo", resolution=(160, 120), rays_per_pixel=1),
}


def _measured(cap):
    """The capture's measurement as float: ranges, depth, or the images' grey levels."""
    if hasattr(cap, "ranges"):
        return cap.ranges.astype(float)
    if hasattr(cap, "depth"):
        return cap.depth.astype(float)
    return np.stack([img.image for img in cap.images.values()]).astype(float)


@pytest.mark.parametrize("kind", sorted(CONFIGS))
def test_moving_the_vehicle_is_moving_the_scene_the_other_way(ir, kind):
    sensor = make_sensor(kind, CONFIGS[kind])
    T = make_pose(np.eye(3), SHIFT)
    moved = _measured(sensor.capture(_scene(ir, SHIFT), np.random.default_rng(5),
                                     T_world_vehicle=T))
    still = _measured(sensor.capture(_scene(ir, np.zeros(3)), np.random.default_rng(5)))
    assert np.array_equal(np.isfinite(moved), np.isfinite(still))
    ok = np.isfinite(moved)
    assert ok.mean() > 0.5
    # the same measurement up to float rounding of the moved geometry
    assert np.abs(moved[ok] - still[ok]).max() <= 2e-3
    # ... and not because the pose was ignored: the moved scene seen from the
    # origin is another view
    unmoved = _measured(sensor.capture(_scene(ir, SHIFT), np.random.default_rng(5)))
    both = ok & np.isfinite(unmoved)
    assert np.abs(unmoved[both] - still[both]).max() > 0.1 or both.sum() < ok.sum() * 0.9


def test_in_world_composes_and_refuses_a_bad_pose():
    T = make_pose(np.eye(3), [0.0, 0.0, 0.9])
    assert in_world(None, T) is not None and np.array_equal(in_world(None, T), T)
    assert np.allclose(in_world(make_pose(np.eye(3), SHIFT), T)[:3, 3], SHIFT + [0, 0, 0.9])
    with pytest.raises(ValueError):
        in_world(np.full((4, 4), np.nan), T)
