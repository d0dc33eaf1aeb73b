"""Camera rays' first hits by rasterisation: what Scene.cast finds."""

import numpy as np
import pytest
import trimesh

from bumperlab.geometry import PinholeCamera, sensor_mount_pose
from bumperlab.world.raster import camera_first_hits
from bumperlab.world.scene import Material, Scene, SceneObject, ray_threads, set_ray_threads

MAT = Material("m", albedo=0.5, ir_albedo=0.5)
CAM = PinholeCamera.from_focal(96, 72, 80.0)


def _scene(small_rig):
    from bumperlab.world.build import rig_objects

    # a floor and a wall far larger than the view: triangles reach behind the camera
    shift = trimesh.transformations.translation_matrix
    floor = trimesh.creation.box(extents=(40, 40, 0.1), transform=shift((0, 0, -0.05)))
    wall = trimesh.creation.box(extents=(0.1, 40, 8), transform=shift((9, 0, 4)))
    ball = trimesh.creation.icosphere(subdivisions=2, radius=0.3)
    ball.apply_translation((3.5, 0.6, 0.3))
    objs = [SceneObject(m, Material(f"m{i}", 0.3 + 0.1 * i, 0.5))
            for i, m in enumerate((floor, wall, ball))]
    return Scene.from_objects(objs + rig_objects(small_rig(x=5.0)))


@pytest.mark.parametrize("tilt_deg, yaw_deg", [(0.0, 0.0), (12.0, -20.0)])
def test_first_hits_are_what_scene_cast_finds(small_rig, tilt_deg, yaw_deg):
    sc = _scene(small_rig)
    T = sensor_mount_pose(0.9, tilt_deg=tilt_deg, yaw_deg=yaw_deg)
    rays = CAM.pixel_rays(4, np.random.default_rng(3), rotation=T[:3, :3]).reshape(-1, 3)
    ref = sc.cast(T[:3, 3], rays)
    per_row = CAM.width * 4
    parts = [camera_first_hits(sc, CAM, T, rays[r * per_row:(r + 30) * per_row], row0=r,
                               samples_per_pixel=4) for r in range(0, CAM.height, 30)]
    got = {f: np.concatenate([getattr(p, f) for p in parts])
           for f in ("distance", "points", "normals", "material")}
    assert len(got["material"]) == len(rays) and (ref.material >= 0).all()
    same = got["material"] == ref.material
    # rays where the two may differ: at an edge, within float32 precision
    assert same.mean() > 0.9995
    assert len(np.unique(ref.material)) >= 4          # floor, wall, ball, rig
    for field in ("distance", "points", "normals"):   # to the last bit
        np.testing.assert_array_equal(got[field][same], getattr(ref, field)[same])


def test_rays_through_a_shared_edge_never_slip_between_the_triangles():
    quad = trimesh.Trimesh(vertices=[[4, -1, -1], [4, 1, -1], [4, 1, 1], [4, -1, 1]],
                           faces=[[0, 1, 2], [0, 2, 3]])
    sc = Scene.from_objects([SceneObject(quad, MAT)])
    cam = PinholeCamera.from_focal(41, 41, 20.0)
    T = sensor_mount_pose(0.0)                      # at the origin, looking along +x
    rays = cam.pixel_rays(1, rotation=T[:3, :3]).reshape(-1, 3)
    # the diagonal of the quad runs through pixel centres (row = column)
    hits = camera_first_hits(sc, cam, T, rays)
    on_quad = np.abs(rays[:, 1] / rays[:, 0]) < 0.25 - 1e-9
    on_quad &= np.abs(rays[:, 2] / rays[:, 0]) < 0.25 - 1e-9
    assert on_quad.sum() == 81
    diagonal = np.array([r * 41 + r for r in range(16, 25)])
    assert on_quad[diagonal].all()
    outside = np.abs(rays[:, 1] / rays[:, 0]) > 0.26
    assert hits.hit[on_quad].all() and not hits.hit[outside].any()
    np.testing.assert_allclose(hits.distance[on_quad], 4.0 / rays[on_quad, 0], rtol=1e-12)


def test_threads_and_row_blocks_do_not_change_the_hits(small_rig):
    sc = _scene(small_rig)
    T = sensor_mount_pose(0.9)
    rays = CAM.pixel_rays(4, np.random.default_rng(1), rotation=T[:3, :3]).reshape(-1, 3)
    before = ray_threads()
    try:
        out = []
        for n in (1, 2):
            set_ray_threads(n)
            out.append(camera_first_hits(sc, CAM, T, rays, samples_per_pixel=4).distance)
    finally:
        set_ray_threads(before)
    np.testing.assert_array_equal(out[0], out[1])


def test_directions_must_be_whole_rows_of_the_image():
    sc = Scene.from_objects([SceneObject(trimesh.creation.box(), MAT)])
    rays = CAM.pixel_rays(1).reshape(-1, 3)
    with pytest.raises(ValueError):
        camera_first_hits(sc, CAM, np.eye(4), rays[:-1])
    with pytest.raises(ValueError):
        camera_first_hits(sc, CAM, np.eye(4), rays, row0=1)
    empty = camera_first_hits(Scene.from_objects([]), CAM, np.eye(4), rays)
    assert not empty.hit.any() and np.isinf(empty.distance).all()
