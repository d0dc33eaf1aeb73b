"""The trinocular camera (three cameras in an L) and the plain stereo pair.

Geometry (Paper IV, SPEC §3): identical, rectified pinhole cameras, coplanar
and with the same orientation: **Left**; **Right** ``baseline_m`` to the right
of Left; **Up** ``vertical_baseline_m`` above Left (default: ``baseline_m``).
The Left–Right pair is centred on the mount point (``mount_y_m``; 0 = the
vehicle's axis): with yaw 0 Left sits at y = +B/2, Right at y = −B/2. Because
the cameras share one orientation and their centres differ only along the
optical x and y axes, a world point projects to the same row in Left and Right
(disparity ``u_L − u_R = f·B/Z``) and to the same column in Left and Up
(disparity ``v_U − v_L = f·B_v/Z``), for any tilt and yaw.

Defaults and why:

- 640 x 480, ``focal_px`` 500: the thesis' 1/3" CCD (4.8 mm x 3.6 mm, 7.5 µm
  pixels) behind a 3.6 mm lens gives f = 3.6 / 0.0075 = 480 px; 500 px keeps
  the thesis' design numbers: a one-pixel disparity error at 5 m is
  Z²/(f·B) = 25 / (500·0.2) = 0.25 m, and a 10 cm object at 5 m spans
  500·0.1/5 = 10 px (the thesis says 11). Field of view 65.2° x 51.3°. The
  13 mm cable F spans 2.2 px at 3 m, 1.3 px at 5 m, 0.93 px at 7 m.
- Left camera 0.9 m above the floor at the front (``mount_x_m`` 0), tilt 0°,
  yaw 0: low at the front as in Paper IV, yet the vertical half-angle of
  atan(240/500) = 25.6° covers z ∈ [0.9 − 3·0.48, 0.9 + 3·0.48] =
  [−0.54, 2.34] m at 3 m (Up: [−0.34, 2.54] m), so every camera sees the floor
  under the forks and the top bar of a 1.8 m rig at 3 m; the horizontal
  half-angle (32.6°) covers ±1.92 m there, the whole 1.8 m frame.

A scenario's ``miscalibration`` turns a camera away from this geometry
about its optical centre (:func:`miscalibration_rotation`): its images are
rendered from the turned pose while the capture, the calibration and so the
rectification and triangulation keep the nominal one, as a camera knocked
after calibration does.

The sensor's reference frame (:attr:`T_vehicle_sensor`) is the Left camera's
optical frame. Random draws come from the rng in a fixed order: the ray jitter
of Left, Right, Up, then the sensor noise of Left, Right, Up, so the same seed
gives the same bytes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from time import perf_counter
from typing import ClassVar

import numpy as np

from bumperlab.geometry import PinholeCamera, make_pose, rot_x, rot_y, rot_z, sensor_mount_pose
from bumperlab.sensors.base import (CameraImage, Sensor, StereoCapture, in_world,
                                    mount_settings)
from bumperlab.sensors.exposure import split_exposure
from bumperlab.sensors.camera import (auto_exposure_value, cos4_vignetting, render_radiance,
                                      sensor_image)

#: Default height of the Left camera's optical centre above the floor, metres.
DEFAULT_MOUNT_HEIGHT_M = 0.9

#: Default downward tilt, degrees.
DEFAULT_TILT_DEG = 0.0

#: Camera names in the order their random draws are made.
TRINOCULAR_CAMERAS = ("left", "right", "up")
STEREO_CAMERAS = ("left", "right")


def l_shaped_poses(*, mount_height_m: float = DEFAULT_MOUNT_HEIGHT_M, mount_x_m: float = 0.0,
                   mount_y_m: float = 0.0, tilt_deg: float = DEFAULT_TILT_DEG,
                   yaw_deg: float = 0.0, baseline_m: float = 0.2,
                   vertical_baseline_m: float | None = None,
                   cameras: tuple = TRINOCULAR_CAMERAS) -> dict:
    """Poses of the rectified cameras of an L-shaped rig.

    Parameters
    ----------
    mount_height_m : float
        Height of the Left camera's optical centre, metres.
    mount_x_m, mount_y_m : float
        Position of the Left–Right pair's centre in the vehicle frame, metres.
    tilt_deg, yaw_deg : float
        Downward pitch and left turn of the whole rig, degrees.
    baseline_m : float
        Left→Right distance, metres (Right is to the right of Left).
    vertical_baseline_m : float, optional
        Left→Up distance, metres (Up is above Left); default ``baseline_m``.
    cameras : tuple of str
        Which of ``"left"``, ``"right"``, ``"up"`` to return.

    Returns
    -------
    poses : dict of str to (4, 4) float
        ``T_vehicle_camera`` of each optical frame, in the order of ``cameras``.
    """
    if not baseline_m > 0:
        raise ValueError(f"baseline_m must be positive, got {baseline_m}")
    bv = baseline_m if vertical_baseline_m is None else vertical_baseline_m
    if not bv > 0:
        raise ValueError(f"vertical_baseline_m must be positive, got {bv}")
    unknown = set(cameras) - set(TRINOCULAR_CAMERAS)
    if unknown:
        raise ValueError(f"unknown camera names {sorted(unknown)}; "
                         f"allowed: {', '.join(TRINOCULAR_CAMERAS)}")
    T_centre = sensor_mount_pose(mount_height_m, tilt_deg=tilt_deg, yaw_deg=yaw_deg,
                                 x_m=mount_x_m, y_m=mount_y_m)
    # Offsets in the optical frame: x right, y down. Tilt turns about the
    # optical x axis, so Left stays at the mount height.
    T_left = T_centre @ make_pose(translation=(-baseline_m / 2.0, 0.0, 0.0))
    offsets = {"left": (0.0, 0.0, 0.0), "right": (baseline_m, 0.0, 0.0), "up": (0.0, -bv, 0.0)}
    return {name: T_left @ make_pose(translation=offsets[name]) for name in cameras}


def miscalibration_rotation(*, roll_deg: float = 0.0, pitch_deg: float = 0.0,
                            yaw_deg: float = 0.0) -> np.ndarray:
    """Rotation of a miscalibrated camera's true optical frame in its nominal one.

    Parameters
    ----------
    roll_deg, pitch_deg, yaw_deg : float
        Degrees, as :class:`bumperlab.scenario.Miscalibration` defines them:
        roll about the optical axis z (x towards y positive), pitch about x
        (nose down positive), yaw about y (left positive); applied yaw, then
        pitch, then roll (intrinsic).

    Returns
    -------
    R_nominal_true : (3, 3) float
        ``T_vehicle_true = T_vehicle_nominal @ make_pose(R_nominal_true)``:
        the turn is about the optical centre, which stays where it is.
    """
    # optical frame: y down, so nose down is a negative turn about x, and a
    # left turn a negative one about y
    return (rot_y(-np.deg2rad(yaw_deg)) @ rot_x(-np.deg2rad(pitch_deg))
            @ rot_z(np.deg2rad(roll_deg)))


@dataclass(frozen=True)
class StereoCamera(Sensor):
    """A rectified horizontal stereo pair (Left, Right).

    Parameters
    ----------
    name : str
        The sensor's name in the scenario.
    config : bumperlab.scenario.StereoConfig
        Overrides: ``mount_height_m`` (default 0.9), ``mount_x_m``,
        ``mount_y_m``, ``tilt_deg`` (default 0), ``yaw_deg``, ``resolution``
        (width, height), ``focal_px``, ``baseline_m``, ``rays_per_pixel``,
        ``exposure``, ``auto_exposure``, ``gamma``, ``noise_a``, ``noise_b``,
        ``vignetting``.

    Notes
    -----
    See the module docstring for the geometry and the defaults.
    """

    kind: str = field(default="stereo", init=False)
    camera_names: ClassVar[tuple] = STEREO_CAMERAS
    _camera: PinholeCamera = field(default=None, init=False, repr=False, compare=False)
    _poses: dict = field(default=None, init=False, repr=False, compare=False)
    _true_poses: dict = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        cfg = self.config
        width, height = cfg.resolution
        camera = PinholeCamera.from_focal(int(width), int(height), float(cfg.focal_px))
        poses = l_shaped_poses(
            **mount_settings(cfg, default_height_m=DEFAULT_MOUNT_HEIGHT_M,
                             default_tilt_deg=DEFAULT_TILT_DEG),
            baseline_m=cfg.baseline_m, vertical_baseline_m=self._vertical_baseline(),
            cameras=self.camera_names)
        turned = {m.camera: m for m in getattr(cfg, "miscalibration", ())}
        true_poses = {}
        for name, T in poses.items():
            m = turned.get(name)
            true_poses[name] = T if m is None else T @ make_pose(miscalibration_rotation(
                roll_deg=m.roll_deg, pitch_deg=m.pitch_deg, yaw_deg=m.yaw_deg))
        for T in (*poses.values(), *true_poses.values()):
            T.setflags(write=False)
        object.__setattr__(self, "_camera", camera)
        object.__setattr__(self, "_poses", poses)
        object.__setattr__(self, "_true_poses", true_poses)

    def _vertical_baseline(self) -> float | None:
        return None

    # -- geometry ------------------------------------------------------------
    @property
    def camera(self) -> PinholeCamera:
        """The (shared) rectified intrinsics of every camera."""
        return self._camera

    @property
    def poses(self) -> dict:
        """``T_vehicle_camera`` (4, 4) of each camera as calibrated, in draw
        order (read-only arrays)."""
        return dict(self._poses)

    @property
    def true_poses(self) -> dict:
        """The poses the images are rendered from: :attr:`poses`, turned by the
        scenario's ``miscalibration`` (:func:`miscalibration_rotation`)."""
        return dict(self._true_poses)

    @property
    def baseline_lr_m(self) -> float:
        """Left→Right baseline, metres."""
        return float(self.config.baseline_m)

    @property
    def baseline_lu_m(self) -> float | None:
        """Left→Up baseline, metres; None for a pair."""
        return None

    @property
    def T_vehicle_sensor(self) -> np.ndarray:
        """(4, 4) pose of the Left camera's optical frame in the vehicle frame."""
        return self._poses["left"].copy()

    @property
    def max_range_m(self) -> float:
        """The far end of the distances of interest the matcher keeps, metres."""
        return float(self.config.max_distance_m)

    @property
    def min_range_m(self) -> float:
        """The nearest depth (optical axis) the matcher measures, metres.

        Its disparity search reaches at least f·B / ``min_distance_m``
        (:func:`bumperlab.stereo.constraints.disparity_range`), so that is
        the nearest depth it vouches for; a ``num_disparities`` override may
        search less: at least disparity ``num_disparities − 1`` (the search
        starts at 0 or more), i.e. depth f·B / (num_disparities − 1), in
        each matched pair.
        """
        near = float(self.config.min_distance_m)
        n = self.config.num_disparities
        if n is None:
            return near
        pairs = getattr(self.config, "pairs", "horizontal")
        fbs = []
        if pairs in ("both", "horizontal"):
            fbs.append(self._camera.fx * self.baseline_lr_m)
        if pairs in ("both", "vertical") and self.baseline_lu_m:
            fbs.append(self._camera.fy * self.baseline_lu_m)
        return max([near] + [fb / (int(n) - 1) for fb in fbs])

    def in_view(self, points: np.ndarray) -> np.ndarray:
        """Which vehicle-frame points the matcher can measure: inside the Left
        image and inside the image of a camera it is matched with (Right for
        the horizontal pair, Up for the vertical one; either with ``both``).

        A point only Left sees has no match, so no depth: near the edge of
        Left's image facing away from the partner lies a strip f·B/Z pixels
        wide that Left sees and the matcher never measures (a stereo pair
        yawed 26° right saw the path's left edge at its stop zone's end only
        with Left). Calibrated poses, as the matcher assumes them. Parameters
        and result as :meth:`Sensor.in_view <bumperlab.sensors.base.Sensor.in_view>`.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        pairs = getattr(self.config, "pairs", "horizontal")
        partners = [name for name, used in (("right", pairs in ("both", "horizontal")),
                                            ("up", pairs in ("both", "vertical")))
                    if used and name in self._poses]
        matched = np.zeros(len(p), bool)
        for name in partners:
            T = self._poses[name]
            matched |= self._camera.in_image((p - T[:3, 3]) @ T[:3, :3])
        return super().in_view(p) & matched

    @property
    def angular_resolution(self) -> tuple[float, float]:
        """(1/fx, 1/fy) radians: the angle between neighbouring pixels on the axis."""
        return self._camera.pixel_pitch

    # -- measurement ---------------------------------------------------------
    def capture(self, scene, rng: np.random.Generator, *, timings: dict | None = None,
                T_world_vehicle=None) -> StereoCapture:
        """Render one synchronised, rectified image set.

        Parameters
        ----------
        scene : bumperlab.world.scene.Scene
            World frame = vehicle frame.
        rng : numpy.random.Generator
            Draws, in order: the ray jitter of each camera, then the sensor
            noise of each camera (cameras in :attr:`camera_names` order).
        timings : dict, optional
            When given, milliseconds per stage are added to it: ``"rays"``,
            ``"cast"``, ``"shade"`` and ``"sensor"`` (vignetting, exposure,
            noise, encoding).
        T_world_vehicle : (4, 4) array_like, optional
            Where the vehicle stands in the scene (see
            :func:`~bumperlab.sensors.base.in_world`); None: at the origin.

        Returns
        -------
        StereoCapture
            ``images`` holds a :class:`CameraImage` per camera name, rendered
            from :attr:`true_poses`, carrying the calibrated pose. With
            ``auto_exposure`` the exposure is set from the Left image and
            shared by all cameras (master–slave, as synchronised cameras do);
            shutter first, then gain up to ``max_gain``
            (:func:`~bumperlab.sensors.exposure.split_exposure`), the gain
            amplifying the noise; the capture keeps both.
        """
        cfg = self.config
        # rendered from the true poses; the capture carries the calibrated ones
        radiance = {name: render_radiance(scene, self._camera, in_world(T_world_vehicle, T),
                                          rays_per_pixel=cfg.rays_per_pixel, rng=rng,
                                          timings=timings)
                    for name, T in self._true_poses.items()}
        t0 = perf_counter()
        vig = cos4_vignetting(self._camera) if cfg.vignetting else None
        exposure = cfg.exposure
        if cfg.auto_exposure:
            exposure = auto_exposure_value(radiance["left"], vignetting=vig)
        # one shutter and gain for the rig (synchronised cameras, matched pairs)
        shutter, gain = split_exposure(exposure, max_gain=cfg.max_gain)
        images = {}
        for name, T in self._poses.items():
            img = sensor_image(radiance[name], exposure=shutter * gain, vignetting=vig,
                               gamma=cfg.gamma, noise_a=cfg.noise_a, noise_b=cfg.noise_b,
                               rng=rng, gain=gain)
            images[name] = CameraImage(image=img, camera=self._camera, T_vehicle_camera=T.copy())
        if timings is not None:
            timings["sensor"] = timings.get("sensor", 0.0) + 1e3 * (perf_counter() - t0)
        return StereoCapture(images=images, baseline_lr_m=self.baseline_lr_m,
                             baseline_lu_m=self.baseline_lu_m, shutter=shutter, gain=gain)

    def calibration(self) -> dict:
        """Intrinsics, poses and baselines as plain data (calibration.yaml).

        Returns
        -------
        dict
            ``kind``, ``T_vehicle_sensor`` (Left optical frame, nested lists),
            ``angular_resolution_rad``, ``baseline_lr_m``, ``baseline_lu_m``
            (None for a pair), ``rectified`` (True) and ``cameras``: per camera
            ``intrinsics`` (:meth:`PinholeCamera.to_dict`) and
            ``T_vehicle_camera``.
        """
        return self._calibration(
            rectified=True,
            angular_resolution_rad=[float(a) for a in self.angular_resolution],
            baseline_lr_m=self.baseline_lr_m,
            baseline_lu_m=self.baseline_lu_m,
            cameras={name: {"intrinsics": self._camera.to_dict(), "T_vehicle_camera": T.tolist()}
                     for name, T in self._poses.items()},
        )


@dataclass(frozen=True)
class TrinocularCamera(StereoCamera):
    """Three rectified cameras in an L: Left, Right (``baseline_m`` to the
    right) and Up (``vertical_baseline_m`` above Left).

    Parameters
    ----------
    name : str
    config : bumperlab.scenario.TrinocularConfig
        As :class:`StereoCamera`, plus ``vertical_baseline_m`` (default
        ``baseline_m``).

    Examples
    --------
    >>> from bumperlab.scenario import TrinocularConfig
    >>> cam = TrinocularCamera(name="trino", config=TrinocularConfig(kind="trinocular"))
    >>> cam.kind, cam.camera_names, cam.baseline_lu_m
    ('trinocular', ('left', 'right', 'up'), 0.2)
    """

    kind: str = field(default="trinocular", init=False)
    camera_names: ClassVar[tuple] = TRINOCULAR_CAMERAS

    def _vertical_baseline(self) -> float | None:
        return self.config.vertical_baseline_m

    @property
    def baseline_lu_m(self) -> float:
        """Left→Up baseline, metres."""
        bv = self.config.vertical_baseline_m
        return float(self.config.baseline_m if bv is None else bv)
