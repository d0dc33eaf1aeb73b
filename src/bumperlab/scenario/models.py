"""The scenario's blocks (environment, rig, evaluation, vehicle) and the whole file."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from bumperlab.registry import ENVIRONMENT_PRESETS, EVALUATION_MODELS, RIG_MODELS
from bumperlab.scenario.fields import (DROP_OFF_MAX_M, FLOOR_MARGIN_M, _Strict, _upto,
                                       registered)
from bumperlab.scenario.motion import Motion, motion_faults
from bumperlab.scenario.sensors import SensorConfig

class Environment(_Strict):
    """The ``environment`` block: the room around the rig
    (:func:`bumperlab.world.environments.build_environment`).

    Attributes
    ----------
    preset : str
        A name of :data:`~bumperlab.registry.ENVIRONMENT_PRESETS` (corridor,
        workshop, basement, open-hall, and any registered).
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

    preset: registered(ENVIRONMENT_PRESETS) = "workshop"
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
    model : str
        A name of :data:`~bumperlab.registry.RIG_MODELS`; ``"none"``: an empty scene; ``"pallet"``: a EUR pallet lying across the path.
    distance_m : float
        Sensor origin to the rig's front plane along x, metres, in (0.3, 30].
    lateral_m : float
        The front plane centre's y, metres, in [−10, 10].
    yaw_deg : float
        Turn of the rig about the vertical, degrees (positive: left), in [−180, 180].
    surface : {"black", "grey", "white"}
        Surface class of the test items.
    """

    model: registered(RIG_MODELS) = "paper4"
    distance_m: Annotated[float, Field(gt=0.3, le=30)] = 5.0
    lateral_m: Annotated[float, Field(ge=-10, le=10)] = 0.0
    yaw_deg: Annotated[float, Field(ge=-180, le=180)] = 0.0
    surface: Literal["black", "grey", "white"] = "black"


#: Names an output folder already uses for its own files.
RESERVED_NAMES = {"results.json", "summary.json", "report.html", "calibration.yaml",
                  "ground_truth.json", "ground_truth.ply", "scenario.resolved.yaml", "scenes",
                  "preview", "drive.json", "drive.html"}


class Evaluation(_Strict):
    """The ``evaluation`` block: how a sensor's cloud is scored
    (:mod:`bumperlab.evaluation.evaluate`).

    Attributes
    ----------
    model : str
        A name of :data:`~bumperlab.registry.EVALUATION_MODELS`: ``grid``
        (occupancy grid) or ``ndt`` (3D-NDT).
    cell_m : float
        Cell edge, metres, in (0.01, 2].
    occupied_fraction : float
        Share of a cell's maximum count that makes it occupied, in (0, 1].
    match_radius_m : float
        Sensor points farther than this from every rig item are false, metres.
    occupancy : {"item", "thesis"}
        Which rule ``objects`` follows: ``item`` (a cell's maximum count capped
        by the item's own samples, an item judged by its own points) or
        ``thesis`` (the face-on count from the angular resolution for every
        cell, the whole cloud). Both are computed and reported.
    """

    model: registered(EVALUATION_MODELS) = "grid"
    occupancy: Literal["item", "thesis"] = "item"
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
    motion: Motion | None = None

    @model_validator(mode="after")
    def _drive_runs(self):
        # what the drive derives from motion and vehicle together; each text
        # starts with its key (the loader prints it in place of "(top level)")
        faults = ([] if self.motion is None else
                  motion_faults(self.motion, self.vehicle, self.environment))
        if faults:
            raise ValueError("; ".join(faults))
        return self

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
