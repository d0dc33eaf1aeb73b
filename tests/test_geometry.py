"""Frames, poses and the pinhole camera."""

import numpy as np
import pytest

from bumperlab.geometry import (R_BODY_OPTICAL, PinholeCamera, PointCloud, grid_side,
                                invert_pose, make_pose, rot_x, rot_y, rot_z, sensor_mount_pose,
                                transform_points)


def test_rotations_are_right_handed():
    assert np.allclose(rot_z(np.pi / 2) @ [1, 0, 0], [0, 1, 0])
    assert np.allclose(rot_x(np.pi / 2) @ [0, 1, 0], [0, 0, 1])
    assert np.allclose(rot_y(np.pi / 2) @ [0, 0, 1], [1, 0, 0])


def test_pose_inverse_and_transform():
    T = make_pose(rot_z(0.3) @ rot_x(-0.2), (1.0, -2.0, 0.5))
    p = np.random.default_rng(0).normal(size=(20, 3))
    back = transform_points(invert_pose(T), transform_points(T, p))
    assert np.allclose(back, p)
    assert np.allclose(invert_pose(T) @ T, np.eye(4))


def test_optical_frame_convention():
    # optical z (forward) is vehicle x; optical x (right) is vehicle -y; optical y (down) is -z
    assert np.allclose(R_BODY_OPTICAL @ [0, 0, 1], [1, 0, 0])
    assert np.allclose(R_BODY_OPTICAL @ [1, 0, 0], [0, -1, 0])
    assert np.allclose(R_BODY_OPTICAL @ [0, 1, 0], [0, 0, -1])


def test_mount_pose_height_tilt_yaw():
    T = sensor_mount_pose(0.9, tilt_deg=10.0)
    assert np.allclose(T[:3, 3], [0, 0, 0.9])
    forward = T[:3, :3] @ [0, 0, 1]
    assert np.isclose(np.degrees(np.arcsin(-forward[2])), 10.0)  # looks 10° down
    T = sensor_mount_pose(1.0, yaw_deg=90.0)
    assert np.allclose(T[:3, :3] @ [0, 0, 1], [0, 1, 0])  # looks left


def test_body_frame_mount_pose():
    """``optical=False`` gives the REP 103 body frame at the same place."""
    kw = dict(tilt_deg=12.5, yaw_deg=-20.0, x_m=0.4, y_m=-0.25)
    body = sensor_mount_pose(0.2, optical=False, **kw)
    expected = make_pose(rot_z(np.deg2rad(-20.0)) @ rot_y(np.deg2rad(12.5)), (0.4, -0.25, 0.2))
    assert body.tobytes() == expected.tobytes()
    np.testing.assert_allclose(sensor_mount_pose(0.2, **kw)[:3, :3], body[:3, :3] @ R_BODY_OPTICAL,
                               atol=1e-15)


def test_grid_side():
    assert [grid_side(n) for n in (1, 4, 9, 16, 2, 3, 15)] == [1, 2, 3, 4, None, None, None]


def test_pinhole_projection_and_fov():
    cam = PinholeCamera.from_focal(640, 480, 500.0)
    assert cam.cx == 319.5 and cam.cy == 239.5
    uv, z = cam.project(np.array([[0.2, -0.1, 5.0]]))
    assert np.allclose(uv, [[319.5 + 20.0, 239.5 - 10.0]]) and z[0] == 5.0
    assert np.isclose(cam.hfov, 2 * np.arctan(320 / 500))
    assert np.isclose(PinholeCamera.from_fov(640, 480, 57.0).hfov, np.radians(57.0))
    assert cam.to_dict()["fx"] == 500.0 and np.allclose(cam.K[0], [500, 0, 319.5])


def test_pixel_rays_hit_their_pixels():
    cam = PinholeCamera.from_focal(8, 6, 10.0)
    d = cam.pixel_rays(1)
    assert d.shape == (6, 8, 1, 3)
    uv, _ = cam.project(d.reshape(-1, 3))
    vv, uu = np.mgrid[0:6, 0:8]
    assert np.allclose(uv, np.stack([uu.ravel(), vv.ravel()], 1))
    d4 = cam.pixel_rays(4, rng=np.random.default_rng(1))
    uv4, _ = cam.project(d4.reshape(-1, 3))
    centre = np.repeat(np.stack([uu.ravel(), vv.ravel()], 1), 4, axis=0)
    assert np.all(np.abs(uv4 - centre) <= 0.5)  # every sample inside its own pixel
    assert np.allclose(np.linalg.norm(d4, axis=-1), 1.0)
    with pytest.raises(ValueError):
        cam.pixel_rays(3)


def _numpy_pixel_rays(cam, n, rng):
    """The plain numpy form of :meth:`PinholeCamera.pixel_rays` (its first
    implementation), the reference for the fused kernel."""
    k = int(round(np.sqrt(n)))
    strata = (np.arange(k) + 0.5) / k - 0.5
    sv, su = np.meshgrid(strata, strata, indexing="ij")
    offs = np.stack([su.ravel(), sv.ravel()], axis=1)
    vv, uu = np.mgrid[0:cam.height, 0:cam.width].astype(float)
    u = uu[:, :, None] + offs[None, None, :, 0]
    v = vv[:, :, None] + offs[None, None, :, 1]
    if rng is not None and k > 1:
        u = u + rng.uniform(-0.5 / k, 0.5 / k, size=u.shape)
        v = v + rng.uniform(-0.5 / k, 0.5 / k, size=v.shape)
    d = np.stack([(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones_like(u)], axis=-1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


@pytest.mark.parametrize("n, seed", [(1, None), (1, 2), (4, None), (4, 3), (9, 4), (16, 5)])
def test_pixel_rays_are_the_numpy_formula_to_the_bit(n, seed):
    """Same values bit for bit and the same draws from ``rng`` (so same-seed
    renders stay byte-identical), with and without a rotation."""
    cam = PinholeCamera(37, 23, 41.0, 44.0, 17.3, 12.1)
    rngs = [None if seed is None else np.random.default_rng(seed) for _ in range(3)]
    ref = _numpy_pixel_rays(cam, n, rngs[0])
    fast = cam.pixel_rays(n, rngs[1])
    assert fast.shape == (23, 37, n, 3) and fast.flags.c_contiguous
    assert fast.tobytes() == ref.tobytes()
    R = rot_z(0.4) @ rot_x(-0.3)
    turned = cam.pixel_rays(n, rngs[2], rotation=R)
    np.testing.assert_allclose(turned, ref @ R.T, rtol=0, atol=1e-13)
    if seed is not None:
        states = [r.bit_generator.state for r in rngs]
        assert states[0] == states[1] == states[2]
    with pytest.raises(ValueError, match="rotation"):
        cam.pixel_rays(n, rotation=np.eye(4))


def test_point_cloud_select():
    pc = PointCloud(np.arange(12.0).reshape(4, 3), [0, 0, 1])
    sub = pc.select(pc.points[:, 0] > 3)
    assert len(sub) == 2 and np.allclose(sub.origin, [0, 0, 1])


def test_point_cloud_takes_n_by_3_only():
    from bumperlab.errors import InputError

    assert PointCloud(np.zeros((0, 4)), np.zeros(3)).points.shape == (0, 3)   # empty: any shape
    assert PointCloud(np.array([1.0, 2.0, 3.0]), np.zeros(3)).points.shape == (1, 3)
    for bad in (np.ones((300, 4)), np.ones((10, 2)), np.ones((2, 3, 3))):
        # reshaping an XYZI or XY array would scramble it into wrong points
        with pytest.raises(InputError, match="must be \\(n, 3\\)"):
            PointCloud(bad, np.zeros(3))


def test_in_image_and_pixel_pitch():
    """640x480, f = 500 px, points at z = 5 m: u = 100·x + 319.5, v = 100·y + 239.5.
    In: the principal point, the image's corners (u, v) = (0, 0) and (639, 479),
    and u = -0.2 (the first pixel spans -0.5 to 0.5). Out: u = 639.9 (past the
    last pixel's edge at 639.5), a pixel beyond each edge, behind the camera,
    on the camera plane, nan."""
    cam = PinholeCamera.from_focal(640, 480, 500.0)
    pts = np.array([[0.0, 0.0, 5.0], [-3.195, -2.395, 5.0], [3.195, 2.395, 5.0],
                    [-3.197, 0.0, 5.0], [3.204, 0.0, 5.0],
                    [-3.215, 0.0, 5.0], [3.215, 0.0, 5.0], [0.0, -2.405, 5.0],
                    [0.0, 2.415, 5.0], [0.0, 0.0, -5.0], [0.1, 0.0, 0.0], [np.nan, 0.0, 5.0]])
    np.testing.assert_allclose(cam.project(pts[1:3])[0], [[0.0, 0.0], [639.0, 479.0]], atol=1e-9)
    assert cam.in_image(pts).tolist() == [True, True, True, True] + [False] * 8
    odd = PinholeCamera(64, 48, 400.0, 500.0, 31.5, 23.5)
    assert odd.pixel_pitch == (pytest.approx(0.0025), pytest.approx(0.002))
