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

The package: :mod:`~bumperlab.scenario.fields` (shared key types and limits),
:mod:`~bumperlab.scenario.sensors` (one model per sensor kind),
:mod:`~bumperlab.scenario.models` (the other blocks and the whole file) and
:mod:`~bumperlab.scenario.loader` (YAML, validation, messages); every public
name is importable from ``bumperlab.scenario``.
"""

from bumperlab.registry import RIG_MODELS, STEREO_METHODS
from bumperlab.scenario.fields import (DROP_OFF_MAX_M, FLOOR_MARGIN_M, FLOOR_TEXTURES,
                                       MAX_MOUNT_OFFSET_M, MAX_RAYS_PER_CAST, PRESETS,
                                       WALL_TEXTURES)
from bumperlab.scenario.loader import (MAX_SCENARIO_BYTES, load_scenario, parse_scenario,
                                       resolved_dict)
from bumperlab.scenario.models import (MAX_VEHICLE_STOPPING_M, RESERVED_NAMES, Environment,
                                       Evaluation, RigPlacement, Scenario, Vehicle)
from bumperlab.scenario.motion import (MAX_DRIVE_FRAMES, MAX_DURATION_S, Motion, Odometry,
                                       motion_faults)
from bumperlab.scenario.sensors import (MAX_MISCALIBRATION_DEG, SENSOR_KINDS, KinectConfig,
                                        Lidar2dConfig, Miscalibration, SensorConfig,
                                        StereoConfig, TofConfig, TrinocularConfig)

__all__ = ["DROP_OFF_MAX_M", "FLOOR_MARGIN_M", "FLOOR_TEXTURES", "MAX_MOUNT_OFFSET_M",
           "MAX_RAYS_PER_CAST", "PRESETS", "RIG_MODELS", "STEREO_METHODS", "WALL_TEXTURES",
           "MAX_SCENARIO_BYTES", "load_scenario", "parse_scenario", "resolved_dict",
           "MAX_VEHICLE_STOPPING_M", "RESERVED_NAMES", "Environment", "Evaluation",
           "RigPlacement", "Scenario", "Vehicle", "MAX_MISCALIBRATION_DEG", "SENSOR_KINDS",
           "KinectConfig", "Lidar2dConfig", "Miscalibration", "SensorConfig", "StereoConfig",
           "TofConfig", "TrinocularConfig", "MAX_DRIVE_FRAMES", "MAX_DURATION_S", "Motion",
           "Odometry", "motion_faults"]
