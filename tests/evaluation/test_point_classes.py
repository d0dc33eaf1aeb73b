"""What each sensor point lies on: a test item, the rig's frame, the scene or
free space (planted points at known distances)."""

import numpy as np
import pytest

from bumperlab.evaluation import point_classes as pc
from bumperlab.evaluation.point_classes import (FRAME, FREE, ITEM, POINT_CLASSES, SCENE,
                                                classify_points, distance_to_triangles)
from bumperlab.geometry import make_pose
from bumperlab.rig.items import RigItem
from bumperlab.rig.primitives import Box, pose_tuple


def _box(centre, size):
    return Box(pose_tuple(make_pose(None, centre)), size)


#: One triangle in the plane z = 0: corners (0, 0), (1, 0), (0, 1).
TRI = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])


def test_distance_to_a_triangle_from_its_face_edge_and_corner():
    pts = np.array([[0.25, 0.25, 0.3],      # above the face: 0.3
                    [0.5, -0.4, 0.0],       # beside the edge y = 0: 0.4
                    [1.3, -0.4, 0.0],       # beyond the corner (1, 0): 0.5
                    [0.5, 0.5, 0.2],        # above the hypotenuse: 0.2
                    [0.25, 0.25, -0.45]])   # below the face: 0.45
    np.testing.assert_allclose(distance_to_triangles(pts, TRI, max_m=1.0),
                               [0.3, 0.4, 0.5, 0.2, 0.45], atol=1e-12)
    d = distance_to_triangles(pts, TRI, max_m=0.42)
    assert np.isinf(d[[2, 4]]).all() and np.isfinite(d[[0, 1, 3]]).all()
    assert np.isinf(distance_to_triangles(np.array([[5.0, 5.0, 5.0]]), TRI, max_m=1.0)).all()
    assert distance_to_triangles(np.zeros((0, 3)), TRI, max_m=1.0).shape == (0,)
    assert np.isinf(distance_to_triangles(pts, np.zeros((0, 3, 3)), max_m=1.0)).all()


def test_distance_to_triangles_is_the_brute_force_minimum_in_chunks(monkeypatch):
    """Random points around a box: the distance to its 12 triangles, measured
    in chunks of a few points, is the minimum over every triangle of each
    point's exact distance (up to max_m)."""
    from trimesh.triangles import closest_point

    tri = np.asarray(_box((3.0, 0.0, 0.5), (0.4, 1.0, 1.0)).to_mesh().triangles)
    pts = np.random.default_rng(1).uniform([2.3, -0.9, -0.4], [3.7, 0.9, 1.4], (300, 3))
    brute = np.array([np.linalg.norm(closest_point(tri, np.repeat(p[None], 12, 0)) - p,
                                     axis=1).min() for p in pts])
    monkeypatch.setattr(pc, "_PAIRS_PER_CHUNK", 5 * len(tri))
    got = distance_to_triangles(pts, tri, max_m=0.3)
    near = brute <= 0.3
    assert 20 < near.sum() < 280                            # both kinds are present
    np.testing.assert_allclose(got[near], brute[near], atol=1e-12)
    assert np.isinf(got[~near]).all()


@pytest.fixture()
def world():
    """Item A (0.1 m thick box, front face at x = 2.95), the frame (a bar at
    y = 1.5) and a wall whose face is the plane x = 5.95."""
    items = [RigItem("A", "test piece", (_box((3.0, 0.0, 0.5), (0.1, 1.0, 1.0)),)),
             RigItem("frame", "bar", (_box((3.0, 1.5, 0.5), (0.1, 0.1, 1.0)),),
                     surface="frame", evaluated=False)]
    wall = _box((6.0, 0.0, 1.5), (0.1, 8.0, 3.0)).to_mesh()
    tri = np.concatenate([np.asarray(wall.triangles)]
                         + [np.asarray(it.to_mesh().triangles) for it in items])
    return items, tri


def test_points_on_an_item_the_frame_the_wall_and_in_free_space(world):
    items, tri = world
    pts = np.array([[2.95, 0.0, 0.5],       # on A's face
                    [2.75, 0.0, 0.5],       # 0.20 m in front of A: within the radius
                    [2.65, 0.0, 0.5],       # 0.30 m in front of A, 3.3 m from the wall
                    [2.95, 1.5, 0.5],       # on the frame's bar
                    [5.95, 2.0, 1.5],       # on the wall
                    [5.75, -3.0, 0.2],      # 0.20 m from the wall
                    [5.65, 2.0, 1.5],       # 0.30 m from the wall
                    [4.5, 0.0, 1.0]])       # between rig and wall
    got = classify_points(pts, items, tri)
    assert got.dtype == np.int8
    assert got.tolist() == [ITEM, ITEM, FREE, FRAME, SCENE, SCENE, FREE, FREE]
    assert [POINT_CLASSES[k] for k in got[[0, 3, 4, 7]]] == ["item", "frame", "scene", "free"]
    # a wider radius takes the 0.30 m points in
    assert classify_points(pts[[2, 6]], items, tri, radius_m=0.35).tolist() == [ITEM, SCENE]


def test_an_empty_scene_has_only_scene_and_free_points(world):
    _items, tri = world
    pts = np.array([[2.95, 0.0, 0.5], [5.95, 0.0, 1.0], [4.0, 0.0, 1.0]])
    assert classify_points(pts, [], tri[:12]).tolist() == [FREE, SCENE, FREE]
    assert classify_points(np.zeros((0, 3)), [], tri).shape == (0,)
