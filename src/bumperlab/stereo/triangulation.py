"""Rectified pinhole triangulation: disparity → depth → 3D points.

Z = f·B / d (SPEC (2.6)), X = (u − cx)·Z / fx, Y = (v − cy)·Z / fy in the
reference (Left) camera's optical frame (x right, y down, z forward), then
into the vehicle frame with the camera's pose ``T_vehicle_camera``. The
point cloud's origin is the Left camera's centre, where the evaluator's
free-space rays start.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from bumperlab.geometry import PinholeCamera, PointCloud, transform_points


def points_from_inverse_depth(inverse_depth: np.ndarray, camera: PinholeCamera
                              ) -> tuple[np.ndarray, np.ndarray]:
    """Back-project an inverse-depth map into the camera's optical frame.

    Parameters
    ----------
    inverse_depth : (h, w) float
        1/Z in 1/m; ``nan`` or <= 0 = no point.
    camera : PinholeCamera
        The reference camera (its size must match the map).

    Returns
    -------
    points_optical : (n, 3) float
        Metres, optical frame.
    pixels : (n, 2) int
        (row, column) of each point.
    """
    rho = np.asarray(inverse_depth)
    if rho.shape != (camera.height, camera.width):
        raise ValueError(f"triangulate: map is {rho.shape[1]}x{rho.shape[0]}, camera "
                         f"{camera.width}x{camera.height}")
    rho = np.ascontiguousarray(rho, dtype=np.float32)
    n = _count(rho)
    points = np.empty((n, 3), np.float64)
    pixels = np.empty((n, 2), np.int64)
    _back_project(rho, camera.fx, camera.fy, camera.cx, camera.cy, points, pixels)
    return points, pixels


@njit(cache=True)
def _count(rho):
    n = 0
    for v in range(rho.shape[0]):
        for u in range(rho.shape[1]):
            if rho[v, u] > 0:       # false for nan
                n += 1
    return n


@njit(cache=True)
def _back_project(rho, fx, fy, cx, cy, points, pixels):
    i = 0
    for v in range(rho.shape[0]):
        for u in range(rho.shape[1]):
            r = rho[v, u]
            if r > 0:
                z = 1.0 / r
                points[i, 0] = (u - cx) / fx * z
                points[i, 1] = (v - cy) / fy * z
                points[i, 2] = z
                pixels[i, 0] = v
                pixels[i, 1] = u
                i += 1


def triangulate_inverse_depth(inverse_depth: np.ndarray, *, camera: PinholeCamera,
                              T_vehicle_camera: np.ndarray
                              ) -> tuple[PointCloud, np.ndarray, np.ndarray]:
    """Inverse depth → points in the vehicle frame.

    Parameters
    ----------
    inverse_depth : (h, w) float
        1/Z along the optical axis, 1/m, on the camera's grid; ``nan`` or
        <= 0 = no point (computed in float32).
    camera : PinholeCamera
        The reference camera; its size must match the map.
    T_vehicle_camera : (4, 4) float
        Pose of the camera's optical frame (x right, y down, z forward) in
        the vehicle frame.

    Returns
    -------
    cloud : PointCloud
        Vehicle frame, metres; origin = the camera centre (``T[:3, 3]``).
    points_optical : (n, 3) float64
        The same points in the optical frame, metres:
        ``((u − cx)/fx · Z, (v − cy)/fy · Z, Z)``.
    pixels : (n, 2) int64
        (row, column) of each point, row-major order.

    Raises
    ------
    ValueError
        ``T_vehicle_camera`` not 4x4, or a map of another size.
    """
    T = np.asarray(T_vehicle_camera, dtype=float)
    if T.shape != (4, 4):
        raise ValueError(f"triangulate: T_vehicle_camera must be 4x4, got {T.shape}")
    p_opt, pixels = points_from_inverse_depth(inverse_depth, camera)
    return PointCloud(transform_points(T, p_opt), T[:3, 3]), p_opt, pixels


def triangulate(disparity: np.ndarray, *, camera: PinholeCamera, baseline_m: float,
                T_vehicle_camera: np.ndarray, focal_px: float | None = None) -> PointCloud:
    """Disparity map → point cloud in the vehicle frame (Z = f·B / d).

    Parameters
    ----------
    disparity : (h, w) float
        Pixels, ``nan`` or <= 0 = no point.
    camera : PinholeCamera
        Reference camera.
    baseline_m : float
        The pair's baseline, metres.
    T_vehicle_camera : (4, 4) float
        Pose of the reference camera's optical frame in the vehicle frame.
    focal_px : float, optional
        Focal length along the pair's search axis (default ``camera.fx``;
        give ``camera.fy`` for a vertical pair).

    Returns
    -------
    PointCloud

    Examples
    --------
    >>> cam = PinholeCamera.from_focal(4, 3, 100.0)
    >>> d = np.full((3, 4), np.nan); d[1, 1] = 10.0        # f·B/d = 100·0.2/10 = 2 m
    >>> cloud = triangulate(d, camera=cam, baseline_m=0.2, T_vehicle_camera=np.eye(4))
    >>> cloud.points.round(3).tolist()
    [[-0.01, 0.0, 2.0]]
    """
    if not baseline_m > 0:
        raise ValueError(f"triangulate: baseline_m must be > 0, got {baseline_m}")
    f = camera.fx if focal_px is None else focal_px
    rho = np.asarray(disparity, dtype=np.float64) / (f * baseline_m)
    return triangulate_inverse_depth(rho, camera=camera, T_vehicle_camera=T_vehicle_camera)[0]
