"""The scenario file (CONTRACT, version 1): pydantic models and the loader.

Every key is checked before any work starts; all problems are gathered and
reported in one line that names the file, each key and what is allowed.
Degrees appear only here (keys ending in ``_deg``); the rest of the code works
in radians.

Validation is strict (CONTRACT: wrong types are refused): an integer key
takes an integer only (not ``3.0``, ``"3"`` or ``true``), a boolean key
``true`` or ``false`` only, a text key text only; a number key takes an
integer or a decimal. YAML has lists, not tuples: a list validates as a
tuple key (``resolution: [640, 480]``), item by item. A YAML mapping that
repeats a key is refused too (YAML 1.2 forbids it; PyYAML keeps the last).

Besides each key's own range, the models refuse what no stage could run:
a vehicle no taller than the floor margin (:data:`FLOOR_MARGIN_M`), a
stopping distance of 0, more rays in one cast than :data:`MAX_RAYS_PER_CAST`,
and ranges whose minimum is not below their maximum.
"""

from __future__ import annotations

from math import prod, radians
from pathlib import Path
from typing import Annotated, ClassVar, Literal, Union

import yaml
from pydantic import (AfterValidator, AliasChoices, BaseModel, BeforeValidator, ConfigDict,
                      Field, ValidationError, field_validator, model_validator)

from bumperlab import yaml12
from bumperlab.errors import InputError, ScenarioError
from bumperlab.geometry import grid_side
from bumperlab.text import shorten
from bumperlab.yaml12 import Yaml12Loader, read_text_file

PRESETS = ("corridor", "workshop", "basement", "open-hall")
WALL_TEXTURES = ("brick", "gravel", "grass", "concrete", "plain", "none")
FLOOR_TEXTURES = ("concrete", "tiles", "plain")
RIG_MODELS = ("paper4", "paper3", "en1525", "b56.5-2012", "iso3691-4", "pallet", "none")
STEREO_METHODS = ("sparse-edge", "dense", "dense-rowcol", "poi-ssd", "poi-vnc", "poi-ssd-vnc")

#: Points up to this height above the fitted floor are taken as floor and
#: removed (:mod:`bumperlab.bumper.floor`), metres. Defined here, the lowest
#: stage, because it bounds ``vehicle.height_m``: the detection volume spans
#: from this margin up to the vehicle's height, so the vehicle must be taller.
FLOOR_MARGIN_M = 0.05

#: Most rays one sensor casts at once: one camera image (pixels x
#: ``rays_per_pixel``), one TOF frame (pixels x ``subrays``), one lidar scan
#: (beams x ``subrays``). They are held in memory together, up to ~250 bytes
#: a ray (the TOF's peak), so ~4 GB at this cap; 2**24 is also one ray per
#: pixel of the largest image (4096 x 4096).
MAX_RAYS_PER_CAST = 2**24

#: Most the sensor mounts may lie from the vehicle origin along x and y,
#: metres: a sensor sits on the truck (``vehicle.width_m`` <= 10 m).
MAX_MOUNT_OFFSET_M = 10.0


class _Strict(BaseModel):
    """Unknown keys, wrong types, NaN and infinity are refused (module notes)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)


def _list_as_tuple(value):
    # YAML reads a sequence as a list; strict mode takes only a tuple for a
    # tuple key, so a list is turned into one here and its items still
    # validated strictly (anything else, e.g. a YAML set, stays refused).
    return tuple(value) if isinstance(value, list) else value


def _odd(value: int | None) -> int | None:
    if value is not None and value % 2 == 0:
        raise ValueError("must be odd")
    return value


def _square(value: int) -> int:
    # samples are laid on a k x k stratified grid (bumperlab.geometry.grid_side)
    if grid_side(value) is None:
        raise ValueError("must be a square number: 1, 4, 9, 16, 25, ...")
    return value


PositiveFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]


def _upto(hi: float, *, zero: bool = False):
    """The type of a number key in (0, hi], or [0, hi] with ``zero``.

    Every number key has an upper bound that a truck's sensor or a truck
    could have, so that no quantity derived from it (a stopping distance, a
    frame period, a ray count) overflows or exhausts memory.
    """
    return Annotated[float, Field(ge=0, le=hi) if zero else Field(gt=0, le=hi)]


#: A distance between two cameras (or a camera and a projector) on the truck.
Baseline = Annotated[float, Field(gt=0, le=MAX_MOUNT_OFFSET_M)]
MountOffset = Annotated[float, Field(ge=-MAX_MOUNT_OFFSET_M, le=MAX_MOUNT_OFFSET_M)]
SquareCount = Annotated[int, AfterValidator(_square)]


def _resolution(min_px: int):
    """The type of a ``resolution`` key: (width, height) pixels, each in [min_px, 4096]."""
    side = Annotated[int, Field(ge=min_px, le=4096)]
    return Annotated[tuple[side, side], BeforeValidator(_list_as_tuple)]


#: Farthest ``environment.drop_off_m``, metres: every preset's floor reaches
#: beyond it (the workshop's ends at 12 m).
DROP_OFF_MAX_M = 10.0


class Environment(_Strict):
    """The ``environment`` block: the room around the rig
    (:func:`bumperlab.world.environments.build_environment`).

    Attributes
    ----------
    preset : {"corridor", "workshop", "basement", "open-hall"}
    wall_texture, floor_texture : str, optional
        None: the preset's own; wall ``"none"`` builds no walls.
    illumination : float
        Factor on every lamp and the ambient light, in (0, 10].
    daylight : bool
        Sunlight through windows (visible and near-infrared ambient).
    drop_off_m : float, optional
        The floor ends at this x (a loading-dock edge, a 1.2 m drop beyond),
        metres, in (0, :data:`DROP_OFF_MAX_M`] (see
        :mod:`bumperlab.world.drop_off`); None: no edge.
    """

    preset: Literal["corridor", "workshop", "basement", "open-hall"] = "workshop"
    wall_texture: Literal["brick", "gravel", "grass", "concrete", "plain", "none"] | None = None
    floor_texture: Literal["concrete", "tiles", "plain"] | None = None
    illumination: Annotated[float, Field(gt=0, le=10)] = 1.0
    daylight: bool = False
    drop_off_m: Annotated[float, Field(gt=0, le=DROP_OFF_MAX_M)] | None = None


class RigPlacement(_Strict):
    """The ``rig`` block: which test rig stands where
    (:func:`bumperlab.rig.catalogue.build_rig`).

    Attributes
    ----------
    model : {"paper4", "paper3", "en1525", "b56.5-2012", "iso3691-4", "pallet", "none"}
        ``"none"``: an empty scene; ``"pallet"``: a EUR pallet lying across the path.
    distance_m : float
        Sensor origin to the rig's front plane along x, metres, in (0.3, 30].
    lateral_m : float
        The front plane centre's y, metres, in [−10, 10].
    yaw_deg : float
        Turn of the rig about the vertical, degrees (positive: left), in [−180, 180].
    surface : {"black", "grey", "white"}
        Surface class of the test items.
    """

    model: Literal["paper4", "paper3", "en1525", "b56.5-2012", "iso3691-4", "pallet",
                   "none"] = "paper4"
    distance_m: Annotated[float, Field(gt=0.3, le=30)] = 5.0
    lateral_m: Annotated[float, Field(ge=-10, le=10)] = 0.0
    yaw_deg: Annotated[float, Field(ge=-180, le=180)] = 0.0
    surface: Literal["black", "grey", "white"] = "black"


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
    method: Literal["sparse-edge", "dense", "dense-rowcol", "poi-ssd", "poi-vnc",
                    "poi-ssd-vnc"] = "sparse-edge"
    resolution: _resolution(32) = (640, 480)
    focal_px: _upto(20_000) = 500.0
    baseline_m: Baseline = 0.2
    rays_per_pixel: Annotated[SquareCount, Field(ge=1, le=64)] = 4
    exposure: _upto(1000) = 1.0
    gamma: _upto(10) = 2.2
    noise_a: _upto(1000, zero=True) = 0.4    # Poisson part of σ² = a·y + b (y in DN)
    noise_b: _upto(1e6, zero=True) = 1.0     # read-noise variance, DN²
    vignetting: bool = True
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
        Stereo method (:data:`STEREO_METHODS`).
    resolution : (int, int)
        (width, height), pixels; ``focal_px`` pixels; ``baseline_m`` and
        ``vertical_baseline_m`` (None = ``baseline_m``) metres.
    rays_per_pixel : int
        A square number, 1–64.
    exposure, gamma, noise_a, noise_b, vignetting, auto_exposure
        The image chain (:mod:`bumperlab.sensors.camera`): noise σ² = a·y + b,
        y in DN, b in DN².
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
    """

    kind: Literal["tof"]
    resolution: _resolution(16) = (176, 144)
    hfov_deg: Annotated[float, Field(gt=1, lt=179)] = 47.5
    modulation_hz: _upto(1e9) = 20e6
    subrays: Annotated[SquareCount, Field(ge=1, le=256)] = 16
    amplitude_threshold: _upto(1, zero=True) | None = None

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
SENSOR_KINDS = ("trinocular", "stereo", "kinect", "tof", "lidar2d")
#: Names an output folder already uses for its own files.
RESERVED_NAMES = {"results.json", "summary.json", "report.html", "calibration.yaml",
                  "ground_truth.json", "ground_truth.ply", "scenario.resolved.yaml", "scenes",
                  "preview"}


class Evaluation(_Strict):
    """The ``evaluation`` block: how a sensor's cloud is scored
    (:mod:`bumperlab.evaluation.evaluate`).

    Attributes
    ----------
    model : {"grid", "ndt"}
        Occupancy grid or 3D-NDT.
    cell_m : float
        Cell edge, metres, in (0.01, 2].
    occupied_fraction : float
        Share of a cell's maximum count that makes it occupied, in (0, 1].
    match_radius_m : float
        Sensor points farther than this from every rig item are false, metres.
    """

    model: Literal["grid", "ndt"] = "grid"
    cell_m: Annotated[float, Field(gt=0.01, le=2)] = 0.15
    occupied_fraction: Annotated[float, Field(gt=0, le=1)] = 0.1
    match_radius_m: Annotated[float, Field(gt=0, le=2)] = 0.25


#: Most the truck's part of the stopping distance S may be (w·(v·t2 + B) + ZM +
#: F, without the sensor's reaction time), metres: 20 m/s, 50 m braking and a
#: 0.5 s reaction give 66 m.
MAX_VEHICLE_STOPPING_M = 100.0


class Vehicle(_Strict):
    """The ``vehicle`` block: speed, braking and size for the stopping
    distance S and the detection volume (:mod:`bumperlab.bumper`).

    Attributes
    ----------
    speed_mps : float
        Maximum speed, m/s.
    braking_distance_m : float
        Maximum braking distance B, metres.
    width_m, height_m : float
        The detection volume's width and top above the floor, metres
        (``height_m`` above :data:`FLOOR_MARGIN_M`).
    truck_reaction_s : float
        Truck reaction time t2, seconds, in [0, 10].
    measuring_error_m, foot_clearance_m : float
        ZM and F of the stopping distance, metres, each in [0, 5]; the
        truck's part of S at most :data:`MAX_VEHICLE_STOPPING_M`.
    """

    speed_mps: Annotated[float, Field(ge=0, le=20)] = 2.78
    braking_distance_m: Annotated[float, Field(ge=0, le=50)] = 5.0
    width_m: Annotated[float, Field(gt=0, le=10)] = 1.0
    height_m: Annotated[float, Field(gt=FLOOR_MARGIN_M, le=10)] = 2.0  # above the floor margin
    truck_reaction_s: _upto(10, zero=True) = 0.1
    measuring_error_m: _upto(5, zero=True) = 0.1    # ZM
    foot_clearance_m: _upto(5, zero=True) = 0.15    # F

    @model_validator(mode="after")
    def _stopping_distance_positive(self):
        # S = w·(speed·(t1 + t2) + braking) + ZM + F (bumperlab.bumper.stopping):
        # the sensor's reaction time t1 is > 0 for every sensor (a finite frame
        # rate), so S > 0 unless the speed and all three distances are 0.
        if self.speed_mps == 0 and (self.braking_distance_m + self.measuring_error_m
                                    + self.foot_clearance_m) == 0:
            raise ValueError("the stopping distance S is 0: give speed_mps, braking_distance_m, "
                             "measuring_error_m or foot_clearance_m a value > 0")
        # the truck's own part of S (t1 = 0, brake wear 1.1) is bounded too: no
        # truck needs more than MAX_VEHICLE_STOPPING_M to stop, and the sensors'
        # t1 (<= 5 s latency + 10 s frame period) keeps the whole S finite
        s_truck = (1.1 * (self.speed_mps * self.truck_reaction_s + self.braking_distance_m)
                   + self.measuring_error_m + self.foot_clearance_m)
        if s_truck > MAX_VEHICLE_STOPPING_M:
            raise ValueError(f"the stopping distance S is {s_truck:.4g} m before the sensor's "
                             f"reaction time, more than the {MAX_VEHICLE_STOPPING_M:g} m a truck "
                             "could need; lower speed_mps, truck_reaction_s or braking_distance_m")
        return self


class Scenario(_Strict):
    """A whole scenario file (CONTRACT version 1)."""

    version: Annotated[int, Field(ge=1, le=1)]  # the only version (parse_scenario names others)
    name: Annotated[str, Field(min_length=1)]
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0
    environment: Environment = Environment()
    rig: RigPlacement = RigPlacement()
    sensors: Annotated[list[SensorConfig], Field(min_length=1)]
    ground_truth: Literal["lidar", "exact"] = "lidar"
    evaluation: Evaluation = Evaluation()
    vehicle: Vehicle = Vehicle()

    @field_validator("sensors")
    @classmethod
    def _unique_names(cls, sensors):
        names = [s.name or s.kind for s in sensors]
        reserved = sorted(set(names) & RESERVED_NAMES)
        if reserved:
            raise ValueError(f"sensor name(s) {', '.join(reserved)} clash with output files; "
                             "choose another 'name'")
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"sensor names must be unique (give each a 'name'); repeated: {', '.join(dup)}")
        return sensors

    def sensor_name(self, index: int) -> str:
        """The name of ``sensors[index]``: its ``name``, else its ``kind``.

        Parameters
        ----------
        index : int
            Position in :attr:`sensors`.

        Returns
        -------
        str
            The sensor's output folder name.
        """
        s = self.sensors[index]
        return s.name or s.kind


def _loc(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in SENSOR_KINDS:  # pydantic's discriminated-union tag; not a key
            continue
        else:
            out += ("." if out else "") + str(part)
    return shorten(out) if out else "(top level)"


#: YAML 1.1's booleans, text in YAML 1.2 (:mod:`bumperlab.yaml12`).
_YAML11_BOOLS = {"yes", "no", "on", "off", "y", "n"}


def _describe(err: dict) -> str:
    kind = err["type"]
    ctx = err.get("ctx") or {}
    got = err.get("input")
    # a bad value is named, cut to a readable length (a 10 MB string is not echoed)
    got_s = "" if isinstance(got, (dict, list)) else f" (got {shorten(repr(got))})"
    if kind == "bool_type" and isinstance(got, str) and got.lower() in _YAML11_BOOLS:
        return f"must be true or false{got_s}; YAML 1.2 reads {got} as text"
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
    if kind in ("literal_error", "union_tag_invalid"):
        expected = ctx.get("expected") or ctx.get("expected_tags")
        return f"must be one of {expected}{got_s}"
    if kind == "union_tag_not_found":
        return f"needs 'kind', one of {', '.join(SENSOR_KINDS)}"
    if kind == "finite_number":
        return f"must be a finite number{got_s}"
    # pydantic's "Input should be ..." read as a rule about the key
    msg = err["msg"].removeprefix("Value error, ").replace("Input should be", "must be", 1)
    return f"{msg}{got_s}"


def parse_scenario(data, source: str = "<scenario>") -> Scenario:
    """Validate a parsed YAML document.

    Parameters
    ----------
    data : object
        What ``yaml.safe_load`` returned.
    source : str
        File name used in messages.

    Returns
    -------
    Scenario
        The validated, frozen scenario with defaults filled in.

    Raises
    ------
    ScenarioError
        With every problem in one line.
    """
    if not isinstance(data, dict):
        what = "empty" if data is None else f"a {type(data).__name__}, not a mapping of keys"
        raise ScenarioError(f"{source}: the scenario is {what}; expected keys such as "
                            "'version: 1', 'name', 'sensors'")
    version = data.get("version")
    # another integer is a version this bumperlab does not know; any other
    # type is refused by the model like every key's wrong type
    if isinstance(version, int) and not isinstance(version, bool) and version != 1:
        raise ScenarioError(f"{source}: version: unsupported version {version!r}; "
                            "this bumperlab reads version 1")
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        parts = []
        for e in exc.errors():
            loc = _loc(e["loc"]) + (".kind" if e["type"] == "union_tag_invalid" else "")
            parts.append(f"{loc}: {_describe(e)}")
        raise ScenarioError(f"{source}: " + "; ".join(parts)) from None


#: The loader of scenario files: YAML 1.2 core schema, no repeated key, bounded
#: nesting (:mod:`bumperlab.yaml12`).
_ScenarioLoader = Yaml12Loader
#: Largest scenario file read, bytes (the examples are ~1 kB).
MAX_SCENARIO_BYTES = 1 << 20


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or Path
        A UTF-8 YAML 1.2 file (core schema: ``010`` is ten, ``yes`` is text,
        no repeated key), a regular file of at most :data:`MAX_SCENARIO_BYTES`.

    Returns
    -------
    Scenario
        As :func:`parse_scenario`, messages naming ``path``.

    Raises
    ------
    ScenarioError
        The file is missing, unreadable, not a regular file, too large, not
        YAML (a repeated key or too deep a nesting included), or does not
        validate.
    """
    path = Path(path)
    try:
        text = read_text_file(path, max_bytes=MAX_SCENARIO_BYTES, what="a YAML scenario")
    except InputError as exc:
        raise ScenarioError(str(exc)) from None
    try:
        data = yaml12.load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(f"{path}: broken YAML{where}: {shorten(problem, 200)}") from None
    return parse_scenario(data, str(path))


def resolved_dict(scenario: Scenario) -> dict:
    """The scenario with every default filled in (written into ``--out``).

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.

    Returns
    -------
    dict
        A scenario document that validates again as the same scenario: keys
        spelled as CONTRACT spells them (a sensor's mount height as
        ``height_m``), and each sensor's effective ``name`` (its ``kind``
        where the file gave none, as the output folders are named).
    """
    d = scenario.model_dump(mode="json", by_alias=True)
    for i, sensor in enumerate(d["sensors"]):
        sensor["name"] = scenario.sensor_name(i)
    return d

