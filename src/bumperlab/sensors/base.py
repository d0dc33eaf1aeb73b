"""What every simulated sensor hands over, and the sensor base class.

A sensor sees the world only through :meth:`bumperlab.world.scene.Scene.cast`
(distances, normals, materials) and the scene's lights: never through the
owner of a hit. Its failures come from its physics.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from bumperlab.geometry import PinholeCamera, PointCloud, sensor_mount_pose


@dataclass(frozen=True)
class CameraImage:
    """One 8-bit grey image with its camera.

    Attributes
    ----------
    image : (height, width) uint8
    camera : PinholeCamera
        Rectified intrinsics.
    T_vehicle_camera : (4, 4) float
        Pose of the optical frame in the vehicle frame.
    """

    image: np.ndarray
    camera: PinholeCamera
    T_vehicle_camera: np.ndarray


@dataclass(frozen=True)
class StereoCapture:
    """A synchronised, rectified camera set (``left``, ``right`` and, for a
    trinocular rig, ``up``).

    Attributes
    ----------
    images : dict of str to CameraImage
    baseline_lr_m : float
        Left→Right baseline, metres (Right is to the right of Left).
    baseline_lu_m : float or None
        Left→Up baseline, metres (Up is above Left); None for a pair.
    timestamp_s : float
    shutter, gain : float
        The rig's one exposure: integration time relative to the nominal,
        and analogue gain (:mod:`bumperlab.sensors.exposure`).
    """

    images: dict
    baseline_lr_m: float
    baseline_lu_m: float | None = None
    timestamp_s: float = 0.0
    shutter: float = 1.0
    gain: float = 1.0


@dataclass(frozen=True)
class DepthCapture:
    """A depth image (Kinect, TOF).

    Attributes
    ----------
    depth : (height, width) float32
        Depth along the optical axis (z), metres; ``nan`` = no return.
    intensity : (height, width) float32
        The sensor's second image: IR image (Kinect) or amplitude (TOF), 0–1.
    intensity_name : str
        ``"ir"`` or ``"amplitude"`` (the PNG name).
    camera : PinholeCamera
    T_vehicle_sensor : (4, 4) float
    timestamp_s : float
    """

    depth: np.ndarray
    intensity: np.ndarray
    intensity_name: str
    camera: PinholeCamera
    T_vehicle_sensor: np.ndarray
    timestamp_s: float = 0.0


@dataclass(frozen=True)
class ScanCapture:
    """A planar lidar scan.

    Attributes
    ----------
    angles : (n,) float
        Beam angles in the sensor's x–y plane, radians (0 = forward, + = left).
    ranges : (n,) float
        Metres; ``nan`` = no return.
    intensities : (n,) float
        Return intensity, 0–1 for Lambertian surfaces, higher for reflectors.
    T_vehicle_sensor : (4, 4) float
    timestamp_s : float
    """

    angles: np.ndarray
    ranges: np.ndarray
    intensities: np.ndarray
    T_vehicle_sensor: np.ndarray
    timestamp_s: float = 0.0


@dataclass(frozen=True)
class Sensor(ABC):
    """A simulated sensor mounted on the vehicle.

    Attributes
    ----------
    name : str
    config : pydantic model
        The scenario's entry for this sensor, defaults filled in.
    """

    name: str
    config: object
    kind: str = field(default="", init=False)

    @property
    @abstractmethod
    def T_vehicle_sensor(self) -> np.ndarray:
        """(4, 4) pose of the sensor's reference frame in the vehicle frame."""

    @property
    @abstractmethod
    def angular_resolution(self) -> tuple[float, float]:
        """(horizontal, vertical) angle between neighbouring measurements,
        radians; the evaluator derives the expected points per cell from it."""

    @property
    @abstractmethod
    def max_range_m(self) -> float:
        """The farthest distance this sensor measures, metres (the bumper
        compares it with the stopping distance)."""

    @property
    def min_range_m(self) -> float:
        """The nearest distance this sensor measures, metres, in the metric
        of :meth:`distance_m` (0: it measures from its lens on). Nearer than
        this, an obstacle returns nothing: the bumper asks the sensor to
        measure the end of its stop zone (:mod:`bumperlab.bumper.coverage`)."""
        return 0.0

    def distance_m(self, points: np.ndarray) -> np.ndarray:
        """The distance of (n, 3) vehicle-frame points, (n,) metres, in the
        metric the sensor's range limits (:attr:`min_range_m`,
        :attr:`max_range_m`) apply to: the depth along the optical axis
        (camera z) for a sensor with a ``camera``, else the distance from
        :meth:`origin`."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        T = self.T_vehicle_sensor
        if getattr(self, "camera", None) is None:
            return np.linalg.norm(p - T[:3, 3], axis=1)
        return (p - T[:3, 3]) @ T[:3, 2]

    @abstractmethod
    def capture(self, scene, rng: np.random.Generator, *, T_world_vehicle=None):
        """Measure the scene once; returns the sensor's capture type.

        ``T_world_vehicle`` (4, 4), optional: where the vehicle stands in the
        scene (a drive); None: world frame = vehicle frame. The capture's
        poses stay in the vehicle frame either way (:func:`in_world`).
        """

    @abstractmethod
    def calibration(self) -> dict:
        """Intrinsics and ``T_vehicle_sensor`` as plain data (calibration.yaml)."""

    def origin(self) -> np.ndarray:
        """(3,) sensor origin in the vehicle frame, metres."""
        return self.T_vehicle_sensor[:3, 3].copy()

    def in_view(self, points: np.ndarray) -> np.ndarray | None:
        """Which vehicle-frame points lie in this sensor's field of view.

        Parameters
        ----------
        points : (n, 3) float
            Vehicle frame, metres.

        Returns
        -------
        (n,) bool or None
            For a sensor with a ``camera`` (pinhole intrinsics of the frame
            ``T_vehicle_sensor``): in front of it and inside its image. None
            for a sensor without one: what it measures is unknown, and the
            bumper does not take its CLEAR (a planar lidar gives its own).
        """
        camera = getattr(self, "camera", None)
        if camera is None:
            return None
        T = self.T_vehicle_sensor
        optical = (np.asarray(points, dtype=float).reshape(-1, 3) - T[:3, 3]) @ T[:3, :3]
        return camera.in_image(optical)

    def scan_plane(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Where a planar scanner's beams pass over vehicle-frame floor positions.

        Parameters
        ----------
        xy : (n, 2) float
            Vehicle-frame (x, y), metres.

        Returns
        -------
        (height_m, half_spot_m) of (n,) float, or None
            For a planar scanner: the height (vehicle-frame z) at which its
            scan plane crosses the vertical line through each (x, y), and
            half the beam spot's diameter there, metres. None for a sensor
            that measures a volume (cameras, depth cameras), the default.
        """
        return None

    def _calibration(self, **fields) -> dict:
        """``kind``, then ``fields``, then ``T_vehicle_sensor`` (nested lists):
        the frame of a :meth:`calibration`."""
        return {"kind": self.kind, **fields, "T_vehicle_sensor": self.T_vehicle_sensor.tolist()}


@dataclass(frozen=True)
class DepthCamera(Sensor):
    """A sensor that returns a depth image and a second, intensity image
    (Kinect: IR; TOF: amplitude), one depth per pixel.

    Subclasses give ``camera``, ``measure(scene, rng)`` returning a frame with
    ``depth`` and the attribute named by ``intensity_name``, and their mount
    height.
    """

    #: The capture's second image: the frame attribute and the PNG name.
    intensity_name: ClassVar[str] = ""
    #: Mount height when the scenario gives none, metres (level, at the front).
    default_mount_height_m: ClassVar[float] = 0.9

    @property
    @abstractmethod
    def camera(self) -> PinholeCamera:
        """The depth image's pinhole model."""

    @abstractmethod
    def measure(self, scene, rng: np.random.Generator, *, T_world_vehicle=None):
        """One frame with the sensor's intermediate images (``T_world_vehicle``
        as in :meth:`Sensor.capture`)."""

    @property
    def T_vehicle_sensor(self) -> np.ndarray:
        """Pose of the depth camera's optical frame."""
        return mount_pose(self.config, default_height_m=self.default_mount_height_m)

    @property
    def angular_resolution(self) -> tuple[float, float]:
        """The pixel pitch, radians: one depth per pixel bounds the points
        per cell."""
        return self.camera.pixel_pitch

    def capture(self, scene, rng: np.random.Generator, *,
                T_world_vehicle=None) -> DepthCapture:
        """One depth frame (float32 metres, nan = none) with its intensity image
        (``T_world_vehicle`` as in :meth:`Sensor.capture`)."""
        frame = self.measure(scene, rng, T_world_vehicle=T_world_vehicle)
        return DepthCapture(depth=frame.depth, intensity=getattr(frame, self.intensity_name),
                            intensity_name=self.intensity_name, camera=self.camera,
                            T_vehicle_sensor=self.T_vehicle_sensor)


def in_world(T_world_vehicle, T_vehicle_frame: np.ndarray) -> np.ndarray:
    """A sensor frame's pose in the scene when the vehicle stands at ``T_world_vehicle``.

    Parameters
    ----------
    T_world_vehicle : (4, 4) array_like or None
        The vehicle's pose in the world frame (metres); None: the vehicle
        frame is the world frame (a still scene).
    T_vehicle_frame : (4, 4) float
        The frame's pose on the vehicle (a mount, an optical frame).

    Returns
    -------
    T_world_frame : (4, 4) float
        What the sensor casts its rays from. Only the rays move: the capture
        keeps ``T_vehicle_frame``, so its points come out in the vehicle frame.
    """
    T = np.asarray(T_vehicle_frame, dtype=float)
    if T_world_vehicle is None:
        return T
    W = np.asarray(T_world_vehicle, dtype=float)
    if W.shape != (4, 4) or not np.isfinite(W).all():
        raise ValueError(f"T_world_vehicle must be a finite (4, 4) transform, got {W.shape}")
    return W @ T


def mount_settings(config, *, default_height_m: float, default_tilt_deg: float = 0.0) -> dict:
    """A sensor's mount keys from its scenario entry, the sensor's defaults filled in.

    Parameters
    ----------
    config : pydantic model
        The scenario's entry for the sensor (``mount_height_m`` and
        ``tilt_deg`` may be None: the sensor's default).
    default_height_m : float
        The sensor's mount height when the scenario gives none, metres.
    default_tilt_deg : float
        The sensor's downward tilt when the scenario gives none, degrees.

    Returns
    -------
    dict
        ``mount_height_m``, ``mount_x_m``, ``mount_y_m``, ``tilt_deg`` and
        ``yaw_deg``.
    """
    c = config
    return {"mount_height_m": default_height_m if c.mount_height_m is None else c.mount_height_m,
            "mount_x_m": c.mount_x_m, "mount_y_m": c.mount_y_m,
            "tilt_deg": default_tilt_deg if c.tilt_deg is None else c.tilt_deg,
            "yaw_deg": c.yaw_deg}


def mount_pose(config, *, default_height_m: float, default_tilt_deg: float = 0.0,
               optical: bool = True) -> np.ndarray:
    """``T_vehicle_sensor`` of a forward-looking sensor from its scenario entry.

    Parameters
    ----------
    config : pydantic model
        The scenario's entry for the sensor.
    default_height_m, default_tilt_deg : float
        The sensor's defaults (see :func:`mount_settings`).
    optical : bool
        True: the optical frame (x right, y down, z forward); False: the body
        frame (x forward, y left, z up) (see
        :func:`bumperlab.geometry.sensor_mount_pose`).

    Returns
    -------
    T_vehicle_sensor : (4, 4) float
    """
    m = mount_settings(config, default_height_m=default_height_m,
                       default_tilt_deg=default_tilt_deg)
    return sensor_mount_pose(m["mount_height_m"], tilt_deg=m["tilt_deg"], yaw_deg=m["yaw_deg"],
                             x_m=m["mount_x_m"], y_m=m["mount_y_m"], optical=optical)


def depth_to_points(depth: np.ndarray, camera: PinholeCamera,
                    T_vehicle_sensor: np.ndarray) -> PointCloud:
    """Back-project a depth image into a vehicle-frame point cloud.

    Parameters
    ----------
    depth : (h, w) float
        z-depth in metres, ``nan`` or 0 = no return.
    camera : PinholeCamera
    T_vehicle_sensor : (4, 4) float
        Pose of the optical frame.

    Returns
    -------
    PointCloud
    """
    v, u = np.nonzero(np.isfinite(depth) & (depth > 0))
    z = depth[v, u].astype(float)
    x = (u - camera.cx) / camera.fx * z
    y = (v - camera.cy) / camera.fy * z
    p = np.stack([x, y, z], axis=1) @ T_vehicle_sensor[:3, :3].T + T_vehicle_sensor[:3, 3]
    return PointCloud(p, T_vehicle_sensor[:3, 3])
