"""The ``sensors`` entries of a scenario: one strict model per ``kind``.

Every model parameter of a simulated sensor may be overridden here; the
sensor reads nothing that is not a key of its model.
"""

from __future__ import annotations

from math import ceil, floor, prod, radians
from typing import Annotated, ClassVar, Literal, Union, get_args

from pydantic import (AfterValidator, AliasChoices, BeforeValidator, Field, field_validator,
                      model_validator)

from bumperlab.registry import STEREO_METHODS
from bumperlab.scenario.fields import (MAX_DISPARITIES, MAX_RAYS_PER_CAST,
                                       SEARCH_MAX_DISTANCE_M, Baseline,
                                       MountOffset, SquareCount, _Strict, _list_as_tuple, _odd,
                                       _resolution, _upto, registered)

# -- sensors: one model per kind; every model parameter may be overridden ----
class _SensorBase(_Strict):
    """The keys every sensor has: its name and its mount on the vehicle.

    The mount height is the key ``height_m`` in a scenario file (CONTRACT's
    spelling, and what :func:`resolved_dict` writes); ``mount_height_m``, as
    the attribute is called, is taken too (the spelling of ``mount_x_m`` and
    ``mount_y_m``), but not both in one sensor.
    """

    # a folder name under --out: letters, digits, '-', '_', '.'; not hidden
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}$")] | None = None
    mount_height_m: Annotated[float, Field(gt=0, le=5)] | None = Field(
        None, validation_alias=AliasChoices("height_m", "mount_height_m"),
        serialization_alias="height_m")
    mount_x_m: MountOffset = 0.0
    mount_y_m: MountOffset = 0.0
    tilt_deg: Annotated[float, Field(ge=-60, le=60)] | None = None
    yaw_deg: Annotated[float, Field(ge=-180, le=180)] = 0.0
    frame_rate_hz: Annotated[float, Field(ge=0.1, le=1000)] | None = None
    # exposure-to-decision latency of the sensor and its detector, seconds
    latency_s: Annotated[float, Field(ge=0, le=5)] | None = None

    #: The keys that set :attr:`rays_per_cast`, named when it is too large; by
    #: default it is their product (a ``resolution`` counts its pixels).
    RAY_KEYS: ClassVar[tuple[str, ...]] = ()

    @model_validator(mode="before")
    @classmethod
    def _one_height_key(cls, data):
        if isinstance(data, dict) and "height_m" in data and "mount_height_m" in data:
            raise ValueError("height_m and mount_height_m are one key (the mount's height "
                             "above the floor, metres) given twice; give height_m only")
        return data

    @property
    def rays_per_cast(self) -> int:
        """Rays the sensor casts at once (see :data:`MAX_RAYS_PER_CAST`)."""
        return prod(prod(v) if isinstance(v, tuple) else v
                    for v in (getattr(self, key) for key in self.RAY_KEYS))

    @model_validator(mode="after")
    def _rays_fit_in_memory(self):
        n = self.rays_per_cast
        if n > MAX_RAYS_PER_CAST:
            raise ValueError(f"{' x '.join(self.RAY_KEYS)} make {n:,} rays cast at once, more "
                             f"than the {MAX_RAYS_PER_CAST:,} that fit in memory; lower "
                             f"{' or '.join(self.RAY_KEYS)}")
        return self


#: Largest miscalibration angle a scenario may give, degrees: a drift of a
#: few tenths of a degree already blinds the matcher (SPEC: f = 500 px, 0.3°
#: is 2.6 px); beyond this it is no drift but a camera knocked off its mount.
MAX_MISCALIBRATION_DEG = 10.0
MiscalibrationAngle = Annotated[float, Field(ge=-MAX_MISCALIBRATION_DEG,
                                             le=MAX_MISCALIBRATION_DEG)]


class Miscalibration(_Strict):
    """One entry of ``sensors[].miscalibration``: a camera turned away from the
    pose its calibration gives (:mod:`bumperlab.sensors.trinocular`).

    The images are rendered from the turned camera; intrinsics,
    ``T_vehicle_camera``, rectification, triangulation and
    ``calibration.yaml`` keep the nominal pose. The rotation is about the
    camera's optical centre, in its optical frame (x right, y down, z
    forward), applied yaw, then pitch, then roll.

    Attributes
    ----------
    camera : {"right", "up", "left"}
        Which camera (a ``stereo`` pair has no ``up``).
    roll_deg : float
        About the optical axis, degrees; positive turns the camera's x axis
        towards its y axis (clockwise seen from behind the camera).
    pitch_deg : float
        About the camera's horizontal (x) axis, degrees; positive is nose
        down (as ``tilt_deg``): the image content moves up by ~f·tan(pitch).
    yaw_deg : float
        About the camera's vertical (y) axis, degrees; positive turns left
        (as the mount's ``yaw_deg``): the content moves right by ~f·tan(yaw).
        Each angle in [−10, 10] (:data:`MAX_MISCALIBRATION_DEG`), default 0.
    """

    camera: Literal["right", "up", "left"]
    roll_deg: MiscalibrationAngle = 0.0
    pitch_deg: MiscalibrationAngle = 0.0
    yaw_deg: MiscalibrationAngle = 0.0


def _one_entry_per_camera(entries: tuple, cameras: tuple[str, ...]) -> tuple:
    names = [e.camera for e in entries]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"camera(s) {', '.join(dup)} named more than once; give each camera "
                         "one entry with all its angles")
    other = sorted(set(names) - set(cameras))
    if other:
        raise ValueError(f"this sensor has no camera {', '.join(other)}; its cameras are "
                         f"{', '.join(cameras)}")
    return entries


def _entry_list(value):
    if isinstance(value, dict):
        raise ValueError("must be a list of entries such as [{camera: right, pitch_deg: 0.3}]")
    return _list_as_tuple(value)


Miscalibrations = Annotated[tuple[Miscalibration, ...], BeforeValidator(_entry_list)]


class _StereoOptions(_Strict):
    method: registered(STEREO_METHODS) = "sparse-edge"
    resolution: _resolution(32) = (640, 480)
    focal_px: _upto(20_000) = 500.0
    baseline_m: Baseline = 0.2
    rays_per_pixel: Annotated[SquareCount, Field(ge=1, le=64)] = 4
    exposure: _upto(1000) = 1.0
    gamma: _upto(10) = 2.2
    noise_a: _upto(1000, zero=True) = 0.4    # Poisson part of σ² = a·y + b (y in DN)
    noise_b: _upto(1e6, zero=True) = 1.0     # read-noise variance, DN²
    vignetting: bool = True
    max_gain: Annotated[float, Field(ge=1, le=1000)] = 16.0   # analogue gain limit (24 dB)
    num_disparities: Annotated[int, Field(ge=16, le=512)] | None = None
    block_size: Annotated[int, Field(ge=1, le=31), AfterValidator(_odd)] | None = None
    uniqueness_ratio: _upto(100, zero=True) | None = None
    min_distance_m: _upto(100) = 1.0
    max_distance_m: _upto(100) = 10.0

    RAY_KEYS: ClassVar[tuple[str, ...]] = ("resolution", "rays_per_pixel")

    @model_validator(mode="after")
    def _distances_ordered(self):
        if not self.min_distance_m < self.max_distance_m:
            raise ValueError(f"min_distance_m must be below max_distance_m (got "
                             f"{self.min_distance_m} and {self.max_distance_m})")
        return self

    def _pair_baselines(self) -> dict[str, float]:
        """The matched pairs' baselines, metres, by key (a pair: Left–Right only)."""
        pairs = getattr(self, "pairs", "horizontal")
        vertical = getattr(self, "vertical_baseline_m", None) or self.baseline_m
        out = {"baseline_m": self.baseline_m} if pairs in ("both", "horizontal") else {}
        if pairs in ("both", "vertical"):
            out["vertical_baseline_m"] = vertical
        return out

    @model_validator(mode="after")
    def _disparities_searchable(self):
        # the range the matchers search, as bumperlab.stereo.methods.pair_ranges
        # sets it: from the disparity at SEARCH_MAX_DISTANCE_M to that at
        # min_distance_m; num_disparities, when given, replaces its count
        if self.num_disparities is not None or not self.min_distance_m < self.max_distance_m:
            return self
        far = max(SEARCH_MAX_DISTANCE_M, self.max_distance_m)
        for key, baseline in self._pair_baselines().items():
            fb = self.focal_px * baseline
            d_far = floor(fb / far)
            n = ceil(fb / self.min_distance_m) - d_far + 1
            if n > MAX_DISPARITIES:
                nearest = ceil(fb / (MAX_DISPARITIES - 1 + d_far) * 1000) / 1000
                raise ValueError(
                    f"focal_px {self.focal_px:g} x {key} {baseline:g} m make {n} disparities "
                    f"from {far:g} m to min_distance_m {self.min_distance_m:g} m, more than "
                    f"the {MAX_DISPARITIES} the matchers search; raise min_distance_m to at "
                    f"least {nearest:g}, lower focal_px or {key}, or set num_disparities")
        return self


class TrinocularConfig(_StereoOptions, _SensorBase):
    """A ``kind: trinocular`` sensor entry
    (:class:`~bumperlab.sensors.trinocular.TrinocularCamera`).

    Attributes
    ----------
    name, height_m (``mount_height_m``), mount_x_m, mount_y_m, tilt_deg, yaw_deg
        The mount: metres and degrees; ``height_m`` and ``tilt_deg`` None =
        the sensor's default (0.9 m, 0°).
    frame_rate_hz, latency_s : float, optional
        Frames per second and exposure-to-decision latency, seconds, for the
        bumper's reaction time; None = the kind's nominal.
    method : str
        Stereo method, a name of :data:`~bumperlab.registry.STEREO_METHODS`.
    resolution : (int, int)
        (width, height), pixels; ``focal_px`` pixels; ``baseline_m`` and
        ``vertical_baseline_m`` (None = ``baseline_m``) metres.
    rays_per_pixel : int
        A square number, 1–64.
    exposure, gamma, noise_a, noise_b, vignetting, auto_exposure, max_gain
        The image chain (:mod:`bumperlab.sensors.camera`): noise σ² = a·g·y + b·g²,
        y in DN, b in DN², g the analogue gain: what the exposure needs beyond
        4x the nominal integration time, up to ``max_gain``
        (:mod:`bumperlab.sensors.exposure`).
    num_disparities, block_size, uniqueness_ratio : optional
        Matcher overrides: disparities searched, window side (pixels, odd),
        least (C2 − C1)/C1 cost margin; None = the method's own.
    min_distance_m, max_distance_m : float
        Distances of interest the matcher keeps, metres (min < max).
    pairs : {"both", "horizontal", "vertical"}
        Which pairs are matched.
    miscalibration : tuple of Miscalibration
        Cameras whose images come from a pose turned away from the
        calibrated one (at most one entry per camera); empty = none.
    """

    kind: Literal["trinocular"]
    pairs: Literal["both", "horizontal", "vertical"] = "both"
    vertical_baseline_m: Baseline | None = None  # default: baseline_m
    auto_exposure: bool = False      # exposure from the Left image's median radiance
    # cameras rendered turned away from their calibration (Miscalibration)
    miscalibration: Miscalibrations = ()

    @field_validator("miscalibration")
    @classmethod
    def _miscalibrated_cameras(cls, entries):
        return _one_entry_per_camera(entries, ("left", "right", "up"))


class StereoConfig(_StereoOptions, _SensorBase):
    """A ``kind: stereo`` sensor entry (:class:`~bumperlab.sensors.trinocular.StereoCamera`):
    the keys of :class:`TrinocularConfig` without ``pairs`` and
    ``vertical_baseline_m`` (a pair has no Up camera).
    """

    kind: Literal["stereo"]
    auto_exposure: bool = False      # exposure from the Left image's median radiance
    # cameras rendered turned away from their calibration (Miscalibration)
    miscalibration: Miscalibrations = ()

    @field_validator("miscalibration")
    @classmethod
    def _miscalibrated_cameras(cls, entries):
        return _one_entry_per_camera(entries, ("left", "right"))


class KinectConfig(_SensorBase):
    """A ``kind: kinect`` sensor entry (:class:`~bumperlab.sensors.kinect.Kinect`).

    Attributes
    ----------
    name, height_m, mount_x_m, mount_y_m, tilt_deg, yaw_deg, frame_rate_hz, latency_s
        As :class:`TrinocularConfig`.
    resolution : (int, int)
        (width, height) of the IR camera, pixels.
    focal_px : float
        Pixels. ``baseline_m``: projector to the right of the camera, metres.
    near_mode : bool
        The device's range 0.4–3.0 m instead of 0.8–4.0 m.
    min_range_m, max_range_m : float, optional
        Override the reported depth range, metres (see :attr:`range_m`).
    window : int
        Odd ZNCC window side, pixels, 3–31.
    subpixel : int
        Disparity steps per pixel.
    pattern_seed : int
        Seed of the device's dot pattern.
    """

    kind: Literal["kinect"]
    resolution: _resolution(32) = (640, 480)
    focal_px: _upto(20_000) = 580.0
    baseline_m: Baseline = 0.075
    near_mode: bool = False
    min_range_m: _upto(100) | None = None
    max_range_m: _upto(100) | None = None
    window: Annotated[int, Field(ge=3, le=31), AfterValidator(_odd)] = 9
    subpixel: Annotated[int, Field(ge=1, le=64)] = 8
    # seed of the device's fixed dot pattern (bumperlab.sensors.kinect)
    pattern_seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 20101104

    #: (min, max) depth the device reports, metres, by ``near_mode``, where
    #: ``min_range_m`` / ``max_range_m`` are not given.
    DEVICE_RANGE_M: ClassVar[dict[bool, tuple[float, float]]] = {False: (0.8, 4.0),
                                                                 True: (0.4, 3.0)}
    # one ray per pixel (the projector's shadow rays are cast apart)
    RAY_KEYS: ClassVar[tuple[str, ...]] = ("resolution",)

    @property
    def range_m(self) -> tuple[float, float]:
        """(min, max) depth reported, metres: the keys, else :attr:`DEVICE_RANGE_M`."""
        lo, hi = self.DEVICE_RANGE_M[self.near_mode]
        return (float(lo if self.min_range_m is None else self.min_range_m),
                float(hi if self.max_range_m is None else self.max_range_m))

    @model_validator(mode="after")
    def _range_ordered(self):
        lo, hi = self.range_m
        if not lo < hi:
            raise ValueError(f"min_range_m must be below max_range_m (got {lo} and {hi}; "
                             f"a key not given is the device's, near_mode {self.near_mode})")
        return self


class TofConfig(_SensorBase):
    """A ``kind: tof`` sensor entry (:class:`~bumperlab.sensors.tof.TofCamera`).

    Attributes
    ----------
    name, height_m, mount_x_m, mount_y_m, tilt_deg, yaw_deg, frame_rate_hz, latency_s
        As :class:`TrinocularConfig`.
    resolution : (int, int)
        (width, height), pixels; ``hfov_deg`` the horizontal field of view,
        degrees.
    modulation_hz : float
        Modulation frequency, Hz (the unambiguous range is c/(2·f)).
    subrays : int
        Rays per pixel, a square number, 1–256.
    amplitude_threshold : float, optional
        Smallest valid amplitude, 0–1 of a saturating return; None = the
        device's default.
    median_filter, scattering : bool, optional
        The driver's 3x3 median of the distance image, and the in-camera
        scattering (:mod:`bumperlab.sensors.tof_optics`); None = the
        device's default (median on, scattering off).
    """

    kind: Literal["tof"]
    resolution: _resolution(16) = (176, 144)
    hfov_deg: Annotated[float, Field(gt=1, lt=179)] = 47.5
    modulation_hz: _upto(1e9) = 20e6
    subrays: Annotated[SquareCount, Field(ge=1, le=256)] = 16
    amplitude_threshold: _upto(1, zero=True) | None = None
    median_filter: bool | None = None
    scattering: bool | None = None

    RAY_KEYS: ClassVar[tuple[str, ...]] = ("resolution", "subrays")


class Lidar2dConfig(_SensorBase):
    """A ``kind: lidar2d`` sensor entry (:class:`~bumperlab.sensors.lidar2d.Lidar2D`;
    its module documents the LMS200 values).

    Attributes
    ----------
    name, height_m, mount_x_m, mount_y_m, tilt_deg, yaw_deg, frame_rate_hz, latency_s
        As :class:`TrinocularConfig`.
    fov_deg, resolution_deg : float
        Scan field and beam step, degrees (:attr:`n_beams` beams).
    max_range_m, range_resolution_m, range_sigma_m, pulse_length_m : float
        Metres: the largest range, the range quantum, the 1-σ range error and
        the separation below which two returns merge.
    beam_divergence_deg : float, optional
        Full divergence, degrees; None = the device's.
    exit_diameter_m : float
        Beam diameter at the front screen, metres.
    subrays : int
        Rays per beam.
    detection_threshold : float
        Least echo energy detected (1 = a white Lambertian target filling
        the spot, face on, at 1 m).
    """

    kind: Literal["lidar2d"]
    fov_deg: Annotated[float, Field(gt=0, le=360)] = 180.0
    # no safety scanner steps finer than 0.1° (the LMS200: 0.25°); and the
    # evaluation samples the rig on a lattice at this step in both directions
    # (~5e5 beams over the rig at 3 m at 0.05°, 1e9 and gigabytes at 0.001°)
    resolution_deg: Annotated[float, Field(ge=0.05, le=5)] = 0.5
    max_range_m: _upto(500) = 8.0
    range_resolution_m: _upto(1) = 0.001
    beam_divergence_deg: _upto(10, zero=True) | None = None
    subrays: Annotated[int, Field(ge=1, le=64)] = 9
    # LMS200 model (bumperlab.sensors.lidar2d documents each value)
    exit_diameter_m: _upto(1, zero=True) = 0.01   # beam diameter at the front screen
    range_sigma_m: _upto(1, zero=True) = 0.005    # statistical range error, 1 σ
    pulse_length_m: _upto(10) = 0.3               # returns closer than this merge
    detection_threshold: _upto(1) = 2.5e-4        # least echo energy detected

    RAY_KEYS: ClassVar[tuple[str, ...]] = ("fov_deg / resolution_deg", "subrays")  # see below

    @property
    def n_beams(self) -> int:
        """Beams of one scan: ``fov_deg`` in ``resolution_deg`` steps, both ends
        included, except on a full turn (where they are one beam)."""
        full_turn = self.fov_deg >= 360.0 - 1e-9
        # in radians, as the scanner's angles are (a half step rounds alike)
        steps = radians(self.fov_deg) / radians(self.resolution_deg)
        return int(round(steps)) + (0 if full_turn else 1)

    @property
    def rays_per_cast(self) -> int:
        """Rays of one scan: beams x ``subrays``."""
        return self.n_beams * self.subrays


SensorConfig = Annotated[
    Union[TrinocularConfig, StereoConfig, KinectConfig, TofConfig, Lidar2dConfig],
    Field(discriminator="kind"),
]
#: The kinds, as each model's ``kind`` spells them (the sensor classes are
#: registered under the same names in :data:`bumperlab.registry.SENSORS`).
SENSOR_KINDS = tuple(get_args(model.model_fields["kind"].annotation)[0]
                     for model in get_args(get_args(SensorConfig)[0]))
