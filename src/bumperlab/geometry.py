"""Frames, poses and the pinhole camera.

Conventions (CONTRACT): the world/vehicle frame follows ROS REP 103 (x forward,
y left, z up, origin on the floor under the sensor mount); camera optical
frames have x right, y down, z forward. A pose is a 4x4 homogeneous transform
``T_parent_child`` that maps points in the child frame into the parent frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from bumperlab.errors import InputError

#: Rotation from a camera's optical frame (x right, y down, z forward) to a
#: REP 103 body frame (x forward, y left, z up) that looks along body +x.
R_BODY_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def make_pose(rotation: np.ndarray | None = None, translation=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Build a 4x4 homogeneous transform.

    Parameters
    ----------
    rotation : (3, 3) float, optional
        Rotation matrix; identity when omitted.
    translation : (3,) float
        Translation in metres.

    Returns
    -------
    T : (4, 4) float
    """
    T = np.eye(4)
    if rotation is not None:
        T[:3, :3] = rotation
    T[:3, 3] = np.asarray(translation, dtype=float)
    return T


def rot_x(angle: float) -> np.ndarray:
    """Rotation about x by ``angle`` radians, (3, 3).

    Parameters
    ----------
    angle : float
        Radians; positive turns counter-clockwise seen from +x (right-handed).

    Returns
    -------
    R : (3, 3) float64
        Maps a vector's coordinates in the turned frame into the fixed one.
    """
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """Rotation about y by ``angle`` radians, (3, 3).

    Parameters
    ----------
    angle : float
        Radians; positive turns counter-clockwise seen from +y (right-handed).

    Returns
    -------
    R : (3, 3) float64
        Maps a vector's coordinates in the turned frame into the fixed one.
    """
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """Rotation about z by ``angle`` radians, (3, 3).

    Parameters
    ----------
    angle : float
        Radians; positive turns counter-clockwise seen from +z (right-handed).

    Returns
    -------
    R : (3, 3) float64
        Maps a vector's coordinates in the turned frame into the fixed one.
    """
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def invert_pose(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform (exact, no general matrix inverse).

    Parameters
    ----------
    T : (4, 4) float
        ``T_parent_child``; its rotation block must be orthonormal (it is
        transposed, not inverted).

    Returns
    -------
    T_child_parent : (4, 4) float64
        ``[R.T, −R.T·t; 0, 1]``; translation in the units of ``T``'s (metres).
    """
    R = T[:3, :3]
    Ti = np.eye(4)
    Ti[:3, :3] = R.T
    Ti[:3, 3] = -R.T @ T[:3, 3]
    return Ti


def transform_points(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 transform to (n, 3) points; returns (n, 3) float.

    Parameters
    ----------
    T : (4, 4) float
        ``T_parent_child`` (its last row is not read).
    points : (n, 3) array_like
        Points in the child frame, metres.

    Returns
    -------
    points_parent : (n, 3) float64
        ``R·p + t`` for every point.
    """
    points = np.asarray(points, dtype=float)
    return points @ T[:3, :3].T + T[:3, 3]


def sensor_mount_pose(height_m: float, *, tilt_deg: float = 0.0, yaw_deg: float = 0.0,
                      x_m: float = 0.0, y_m: float = 0.0, optical: bool = True) -> np.ndarray:
    """Pose ``T_vehicle_optical`` of a forward-looking optical frame.

    Parameters
    ----------
    height_m : float
        Height of the optical centre above the floor, metres.
    tilt_deg : float
        Downward pitch in degrees (positive looks at the floor).
    yaw_deg : float
        Rotation about the vehicle's z axis in degrees (positive turns left).
    x_m, y_m : float
        Position of the optical centre in the vehicle frame, metres.
    optical : bool
        True: the optical frame (x right, y down, z forward). False: the
        REP 103 body frame at the same place (x forward, y left, z up), e.g.
        the scan frame of a planar lidar.

    Returns
    -------
    T_vehicle_optical : (4, 4) float
        ``T_vehicle_body`` when ``optical`` is False.
    """
    # Pitch down = positive rotation about the body's y axis (REP 103: y left).
    R_vehicle_body = rot_z(np.deg2rad(yaw_deg)) @ rot_y(np.deg2rad(tilt_deg))
    if not optical:
        return make_pose(R_vehicle_body, (x_m, y_m, height_m))
    return make_pose(R_vehicle_body @ R_BODY_OPTICAL, (x_m, y_m, height_m))


def grid_side(n: int) -> int | None:
    """Side ``k`` of a ``k x k`` grid of ``n`` samples; None when ``n`` is not a square.

    Parameters
    ----------
    n : int
        Number of samples (of a pixel, a beam).

    Returns
    -------
    int or None
        ``k`` with ``k·k == n`` (0 for 0); None otherwise.
    """
    k = int(round(np.sqrt(n)))
    return k if k * k == n else None


def _rays_kernel(ju, jv, off_u, off_v, cx, cy, fx, fy, R, out):  # pragma: no cover - numba
    h, w, s = ju.shape
    for r in range(h):
        for c in range(w):
            for k in range(s):
                x = ((c + off_u[k]) + ju[r, c, k] - cx) / fx
                y = ((r + off_v[k]) + jv[r, c, k] - cy) / fy
                norm = np.sqrt(x * x + y * y + 1.0)
                x /= norm
                y /= norm
                z = 1.0 / norm
                i = (r * w + c) * s + k
                out[i, 0] = R[0, 0] * x + R[0, 1] * y + R[0, 2] * z
                out[i, 1] = R[1, 0] * x + R[1, 1] * y + R[1, 2] * z
                out[i, 2] = R[2, 0] * x + R[2, 1] * y + R[2, 2] * z


@lru_cache(maxsize=None)
def _jit_rays_kernel():
    """:func:`_rays_kernel` compiled by numba (or loaded from its cache) on first
    use, so that importing this module does not import numba."""
    from numba import njit

    return njit(cache=True)(_rays_kernel)


@dataclass(frozen=True)
class PinholeCamera:
    """An ideal (rectified) pinhole camera.

    Attributes
    ----------
    width, height : int
        Image size in pixels.
    fx, fy : float
        Focal lengths in pixels.
    cx, cy : float
        Principal point in pixels (pixel centres at integer coordinates).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_focal(cls, width: int, height: int, focal_px: float) -> "PinholeCamera":
        """Square pixels, principal point at the image centre.

        Parameters
        ----------
        width, height : int
            Image size, pixels.
        focal_px : float
            Focal length, pixels (``fx = fy``).

        Returns
        -------
        PinholeCamera
            ``cx = (width − 1)/2``, ``cy = (height − 1)/2`` (pixel centres at
            integer coordinates).
        """
        return cls(width, height, focal_px, focal_px, (width - 1) / 2.0, (height - 1) / 2.0)

    @classmethod
    def from_fov(cls, width: int, height: int, hfov_deg: float) -> "PinholeCamera":
        """Square pixels from a horizontal field of view in degrees.

        Parameters
        ----------
        width, height : int
            Image size, pixels.
        hfov_deg : float
            Horizontal field of view, degrees (edge to edge of the image).

        Returns
        -------
        PinholeCamera
            ``f = (width/2) / tan(hfov/2)`` pixels, as :meth:`from_focal`.
        """
        f = (width / 2.0) / np.tan(np.deg2rad(hfov_deg) / 2.0)
        return cls.from_focal(width, height, f)

    @property
    def K(self) -> np.ndarray:
        """(3, 3) intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def pixel_pitch(self) -> tuple[float, float]:
        """(1/fx, 1/fy): the angle between neighbouring pixels at the image
        centre, radians."""
        return (1.0 / self.fx, 1.0 / self.fy)

    @property
    def hfov(self) -> float:
        """Horizontal field of view, radians."""
        return 2.0 * np.arctan(self.width / (2.0 * self.fx))

    @property
    def vfov(self) -> float:
        """Vertical field of view, radians."""
        return 2.0 * np.arctan(self.height / (2.0 * self.fy))

    def project(self, points_optical: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project (n, 3) optical-frame points; returns ((n, 2) pixels, (n,) depth z).

        Parameters
        ----------
        points_optical : (n, 3) array_like
            Points in the optical frame (x right, y down, z forward), metres.

        Returns
        -------
        uv : (n, 2) float64
            ``(fx·x/z + cx, fy·y/z + cy)``, pixels; inf or nan where z = 0, and
            mirrored (not masked) behind the camera.
        z : (n,) float64
            Depth along the optical axis, metres.
        """
        p = np.asarray(points_optical, dtype=float)
        z = p[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = self.fx * p[:, 0] / z + self.cx
            v = self.fy * p[:, 1] / z + self.cy
        return np.stack([u, v], axis=1), z

    def in_image(self, points_optical: np.ndarray) -> np.ndarray:
        """(n,) bool: which optical-frame points lie in front of the camera and
        project inside the image: pixel centres lie at integer coordinates, so
        the image spans ``-0.5 <= u <= width - 0.5``, ``-0.5 <= v <= height - 0.5``.

        Parameters
        ----------
        points_optical : (n, 3) array_like
            Points in the optical frame, metres.

        Returns
        -------
        inside : (n,) bool
            ``z > 0`` and the projection (:meth:`project`, pixels) within the
            bounds above; False for nan.
        """
        uv, z = self.project(points_optical)
        with np.errstate(invalid="ignore"):
            return ((z > 0) & (uv[:, 0] >= -0.5) & (uv[:, 0] <= self.width - 0.5)
                    & (uv[:, 1] >= -0.5) & (uv[:, 1] <= self.height - 0.5))

    def pixel_rays(self, samples_per_pixel: int = 1, rng: np.random.Generator | None = None,
                   *, rotation: np.ndarray | None = None) -> np.ndarray:
        """Unit ray directions in the optical frame.

        Parameters
        ----------
        samples_per_pixel : int
            Rays per pixel. 1 gives the pixel centre; n > 1 a stratified
            sqrt(n) x sqrt(n) grid (n must be a square), jittered when ``rng``
            is given, so a sub-pixel object covers part of a pixel.
        rng : numpy.random.Generator, optional
            Jitter source (two arrays of ``(height, width, samples_per_pixel)``
            uniforms, u then v; none at one sample per pixel); without it the
            strata centres are used.
        rotation : (3, 3) float, optional
            ``R_parent_optical``: the rays are returned rotated into the parent
            frame (computed in the same pass).

        Returns
        -------
        dirs : (height, width, samples_per_pixel, 3) float64
            C-contiguous: ``dirs.reshape(-1, 3)`` is raster order with the
            samples of a pixel consecutive.
        """
        k = grid_side(samples_per_pixel)
        if k is None:
            raise ValueError(f"samples_per_pixel must be a square, got {samples_per_pixel}")
        R = np.eye(3) if rotation is None else np.ascontiguousarray(rotation, dtype=np.float64)
        if R.shape != (3, 3):
            raise ValueError(f"rotation must be (3, 3), got {R.shape}")
        strata = (np.arange(k) + 0.5) / k - 0.5
        sv, su = np.meshgrid(strata, strata, indexing="ij")
        shape = (self.height, self.width, k * k)
        if rng is not None and k > 1:
            ju = rng.uniform(-0.5 / k, 0.5 / k, size=shape)
            jv = rng.uniform(-0.5 / k, 0.5 / k, size=shape)
        else:
            ju = jv = np.zeros(shape)
        out = np.empty((self.height * self.width * k * k, 3))
        # One fused pass without temporaries (640x480x4 with jitter: 18 ms, the
        # numpy form took 83 ms). The identity rotation is exact (x·1 + y·0 + z·0).
        _jit_rays_kernel()(ju, jv, su.ravel(), sv.ravel(), float(self.cx), float(self.cy),
                           float(self.fx), float(self.fy), R, out)
        return out.reshape(shape + (3,))

    def to_dict(self) -> dict:
        """Plain-dict form for calibration files (Python ints and floats).

        Returns
        -------
        dict
            ``width``, ``height`` (int, pixels), ``fx``, ``fy``, ``cx``, ``cy``
            (float, pixels).
        """
        return {"width": int(self.width), "height": int(self.height), "fx": float(self.fx),
                "fy": float(self.fy), "cx": float(self.cx), "cy": float(self.cy)}


@dataclass(frozen=True)
class PointCloud:
    """3D points with the origin they were seen from.

    Attributes
    ----------
    points : (n, 3) float
        Points in the vehicle/world frame, metres (finite).
    origin : (3,) float
        Sensor origin in the same frame, metres (the evaluator draws free
        space along the ray from here).
    """

    points: np.ndarray
    origin: np.ndarray

    def __post_init__(self):
        p = np.asarray(self.points, dtype=float)
        # (n, 3) only: reshaping an (n, 4) XYZI or (n, 2) array would scramble it
        if p.size == 0:
            p = p.reshape(0, 3)
        elif p.shape == (3,):
            p = p.reshape(1, 3)
        elif p.ndim != 2 or p.shape[1] != 3:
            raise InputError(f"point cloud: points must be (n, 3), got shape {p.shape}")
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "origin", np.asarray(self.origin, dtype=float).reshape(3))

    def __len__(self) -> int:
        return len(self.points)

    def select(self, mask: np.ndarray) -> "PointCloud":
        """The points where ``mask`` is True.

        Parameters
        ----------
        mask : (n,) bool or index array
            Which points to keep (anything numpy indexes rows with).

        Returns
        -------
        PointCloud
            The selected (m, 3) points, same ``origin``.
        """
        return PointCloud(self.points[mask], self.origin)
