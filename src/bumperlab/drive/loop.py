"""A drive, frame by frame: render at the truck's true pose, decide, move.

The scene is built once; per frame every sensor is rendered from where the
truck truly stands (``T_world_vehicle``; only the sensors move), judged by its
single-frame bumper (faults, coverage and floor rules included, with a fault
monitor kept across frames), passed through the temporal stage
(:mod:`bumperlab.drive.filtering`) and fused; the fused decision commands
the truck (:mod:`bumperlab.drive.motion`), which then drives one frame
period. The bumper never sees the true pose nor the ground truth: the
odometry's pose (:mod:`bumperlab.drive.odometry`) is what it may use.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from bumperlab import pipeline
from bumperlab.bumper.decision import BumperDecision, fuse_decisions
from bumperlab.bumper.monitor import FaultMonitor
from bumperlab.bumper.stopping import from_vehicle
from bumperlab.bumper.temporal import TemporalFilter, TemporalSettings, temporal_stopping_distance
from bumperlab.bumper.volume import PATH_MARGIN_M, DetectionVolume, Zone
from bumperlab.drive.filtering import SensorFrame, guard_faults, temporal_stage
from bumperlab.drive.motion import (TruckState, advance, braking_deceleration, command,
                                    standstill)
from bumperlab.drive.odometry import OdometryPose, odometry_step
from bumperlab.drive.truth import path_surfaces
from bumperlab.pipeline import STREAM_DETECT, STREAM_SENSOR, SensorOutput, sensor_key, stream
from bumperlab.scenario import Scenario

#: The odometry's random stream of a scenario seed (after pipeline's four).
STREAM_ODOMETRY = 4
#: Points of the detection volume kept per frame for the player.
PLAYER_POINTS = 400


@dataclass
class SensorSetup:
    """One sensor's fixed part of a drive: timing, stopping distance, volume, monitor."""

    latency_s: float
    stopping_distance_m: float
    volume: DetectionVolume
    monitor: FaultMonitor
    temporal: TemporalSettings | None = None
    memory: object = None           # the temporal stage's state (its filter)


@dataclass
class DriveRun:
    """A finished drive: ``drive.json``'s document, the player's frames, CPU times."""

    document: dict
    player: list = field(default_factory=list)
    #: CPU seconds (time.process_time, all threads) spent rendering and in
    #: the bumper over the drive, and per frame (render + bumper)
    cpu_s: dict = field(default_factory=lambda: {"render": 0.0, "bumper": 0.0})
    frame_cpu_s: list = field(default_factory=list)


def placed(scenario: Scenario) -> Scenario:
    """The scenario as built for a drive: the rig ``rig.distance_m`` ahead of
    the truck's start (``motion.start_m``), the room where it is."""
    start = scenario.motion.start_m
    if start == 0:
        return scenario
    rig = scenario.rig.model_copy(update={"distance_m": scenario.rig.distance_m + start})
    return scenario.model_copy(update={"rig": rig})


def sensor_setups(sim: pipeline.SimulatedScene, frame_rate_hz: float) -> dict:
    """Each sensor's :class:`SensorSetup` at the drive's frame rate, with the
    temporal filter (``motion.temporal``) and its latency in S."""
    vehicle = sim.scenario.vehicle
    setups = {}
    for name, sensor in sim.sensors.items():
        _rate, latency = pipeline.sensor_timing(sensor)
        temporal = None
        if sim.scenario.motion.temporal:
            # a planar lidar sees a thin leg with one or two beams a cell
            temporal = TemporalSettings.at_rate(frame_rate_hz, min_cell_points=(
                1 if sensor.kind == "lidar2d" else 2))
            s = temporal_stopping_distance(vehicle, temporal, detector_latency_s=latency,
                                           frame_rate_hz=frame_rate_hz)
        else:
            s = from_vehicle(vehicle, detector_latency_s=latency, frame_rate_hz=frame_rate_hz)
        setups[name] = SensorSetup(
            latency, s, DetectionVolume.from_vehicle(vehicle, stop_length_m=s),
            FaultMonitor(frame_rate_hz=frame_rate_hz, latency_s=latency), temporal,
            None if temporal is None else TemporalFilter(temporal))
    return setups


def sense(sim, setups: dict, k: int, t_s: float, T_world_vehicle: np.ndarray,
          cpu_s: dict) -> dict:
    """Frame ``k`` of every sensor, rendered at ``T_world_vehicle`` and judged.

    Returns
    -------
    dict of str to SensorOutput
        Captures stamped ``t_s``; decisions made by the single-frame bumper
        with this sensor's monitor, at the drive's frame rate.
    """
    sc, outputs = sim.scenario, {}
    rate = sc.motion.frame_rate_hz
    for name, sensor in sim.sensors.items():
        c0 = time.process_time()
        cap = sensor.capture(sim.scene, stream(sc.seed, STREAM_SENSOR, sensor_key(name), k),
                             T_world_vehicle=T_world_vehicle)
        out = SensorOutput(sensor, replace(cap, timestamp_s=t_s))
        c1 = time.process_time()
        pipeline.detect_sensor(out, sc, stream(sc.seed, STREAM_DETECT, sensor_key(name), k),
                               monitor=setups[name].monitor, frame_rate_hz=rate,
                               temporal=setups[name].temporal)
        cpu_s["render"] += c1 - c0
        cpu_s["bumper"] += time.process_time() - c1
        outputs[name] = out
    return outputs


def _round(v, nd: int = 4):
    return None if v is None else round(float(v), nd)


def filter_sensors(outputs: dict, setups: dict, t_s: float, pose: OdometryPose) -> dict:
    """Each sensor's decision after the temporal stage (fault STOPs unchanged)."""
    decided = {}
    for name, out in outputs.items():
        frame = SensorFrame(t_s, out.decision, out.obstacles, pose)
        filtered, setups[name].memory = temporal_stage(frame, setups[name].memory, out.sensor)
        decided[name] = guard_faults(out.decision, filtered)
    return decided


def frame_record(t_s: float, truck: TruckState, pose: OdometryPose, fused: BumperDecision,
                 raw_fused: BumperDecision, truth_x, outputs: dict, decided: dict) -> dict:
    """One entry of ``drive.json``'s ``frames`` (CONTRACT 1.1)."""
    return {"t_s": _round(t_s), "x_m": _round(truck.x_m), "speed_mps": _round(truck.speed_mps),
            "decision": fused.decision.value,
            "nearest_obstacle_m": _round(fused.nearest_obstacle_m),
            "nearest_obstacle_raw_m": _round(raw_fused.nearest_obstacle_m),
            "truth_nearest_m": None if truth_x is None else _round(truth_x - truck.x_m),
            "odometry": {"x_m": _round(pose.x_m), "y_m": _round(pose.y_m),
                         "yaw_deg": _round(math.degrees(pose.yaw_rad))},
            "sensors": {name: {"decision": d.decision.value,
                               "nearest_obstacle_m": _round(d.nearest_obstacle_m),
                               "nearest_obstacle_raw_m": _round(
                                   outputs[name].decision.nearest_obstacle_m),
                               "reason": d.reason} for name, d in decided.items()}}


def player_frame(outputs: dict, setups: dict, fused: BumperDecision) -> dict:
    """What the player shows of a frame: a camera image, the obstacle points
    in the detection volume (vehicle x, y, m; heights above z = 0), the decision."""
    from bumperlab.sensors.base import DepthCapture, StereoCapture

    image, points = None, []
    for name, out in outputs.items():
        cap = out.capture
        if image is None and isinstance(cap, StereoCapture):
            image = cap.images["left"].image
        elif image is None and isinstance(cap, DepthCapture):
            image = np.nan_to_num(np.clip(cap.depth / 8.0, 0.0, 1.0))
        p = out.obstacles.points
        points.append(p[setups[name].volume.contains(p) > Zone.OUTSIDE][:, :2])
    pts = np.concatenate(points) if points else np.zeros((0, 2))
    step = max(1, math.ceil(len(pts) / PLAYER_POINTS))
    return {"image": image, "points": np.round(pts[::step], 2).tolist(),
            "decision": fused.decision.value}


@dataclass
class DriveSetup:
    """What a drive fixes before its first frame.

    Attributes
    ----------
    sim : bumperlab.pipeline.SimulatedScene
        The scene, built once (the rig placed ahead of the start).
    sensors : dict of str to SensorSetup
    decel_mps2 : float
        The truck's rate of change of speed (:func:`braking_deceleration`).
    truth : PathSurfaces
        The rig's surfaces in the path: for judging the run, never for the bumper.
    latency_s : float
        The fused decision's latency: the slowest sensor's.
    """

    sim: pipeline.SimulatedScene
    sensors: dict
    decel_mps2: float
    truth: object
    latency_s: float


def setup_drive(scenario: Scenario) -> DriveSetup:
    """Build the scene and everything fixed over a drive of ``scenario``."""
    motion, vehicle = scenario.motion, scenario.vehicle
    sim = pipeline.build(placed(scenario))
    sensors = sensor_setups(sim, motion.frame_rate_hz)
    truth = path_surfaces(sim.rig, vehicle, from_x_m=motion.start_m + FRONT_X_M,
                          path_width_m=vehicle.width_m + PATH_MARGIN_M)
    return DriveSetup(sim, sensors,
                      braking_deceleration(vehicle.speed_mps, vehicle.braking_distance_m),
                      truth, max(s.latency_s for s in sensors.values()))


def drive_frame(ds: DriveSetup, run: DriveRun, k: int, truck: TruckState,
                pose: OdometryPose, odo_rng: np.random.Generator):
    """Frame ``k``: sense at the true pose, decide, command, drive one period.

    Returns
    -------
    (TruckState, OdometryPose)
        After the frame period; the frame's record and player entry are
        appended to ``run``.
    """
    sc = ds.sim.scenario
    motion, dt = sc.motion, 1.0 / sc.motion.frame_rate_hz
    t = k * dt
    spent = sum(run.cpu_s.values())
    outputs = sense(ds.sim, ds.sensors, k, t, OdometryPose(truck.x_m, 0.0, 0.0).matrix(),
                    run.cpu_s)
    run.frame_cpu_s.append(sum(run.cpu_s.values()) - spent)
    decided = filter_sensors(outputs, ds.sensors, t, pose)
    fused = fuse_decisions(decided)
    raw = fuse_decisions({name: out.decision for name, out in outputs.items()})
    run.document["frames"].append(frame_record(t, truck, pose, fused, raw, ds.truth.path_x_m,
                                               outputs, decided))
    run.player.append(player_frame(outputs, ds.sensors, fused))
    truck = command(truck, fused.decision.value, at_s=t + ds.latency_s, motion=motion,
                    reaction_s=sc.vehicle.truck_reaction_s)
    moved = advance(truck, t, dt, ds.decel_mps2)
    odo = motion.odometry
    pose = odometry_step(pose, moved.x_m - truck.x_m, sigma_per_m=odo.sigma_per_m,
                         yaw_sigma_rad_per_m=math.radians(odo.yaw_sigma_deg_per_m), rng=odo_rng)
    return moved, pose


def drive(scenario: Scenario, progress=None) -> DriveRun:
    """Drive a scenario with a ``motion`` block; returns the run (nothing written).

    Parameters
    ----------
    scenario : Scenario
        Validated, ``motion`` given.
    progress : rich.progress.Progress, optional
        Advanced once per frame.

    Returns
    -------
    DriveRun
        Ends at ``motion.end_s``, at standstill after a STOP (``until: stop``),
        or when the truck's front reaches a rig surface (contact).
    """
    motion = scenario.motion
    ds = setup_drive(scenario)
    truck = TruckState(motion.start_m, motion.speed_mps, motion.speed_mps)
    pose = OdometryPose(motion.start_m, 0.0, 0.0)
    odo_rng = stream(scenario.seed, STREAM_ODOMETRY)
    run, contact = DriveRun(document={"frames": []}), False
    task = progress.add_task("driving", total=motion.n_frames) if progress else None
    for k in range(motion.n_frames):
        if motion.until == "stop" and standstill(truck):
            break
        truck, pose = drive_frame(ds, run, k, truck, pose, odo_rng)
        if progress:
            progress.advance(task)
        body = ds.truth.body_x_m
        if body is not None and truck.x_m + FRONT_X_M >= body:
            contact = True
            break
    run.document = drive_document(ds, run.document["frames"], truck, contact)
    return run


#: x of the vehicle's front in the vehicle frame, metres (the bumper's
#: detection volume starts there: :class:`DetectionVolume` ``front_x_m``).
FRONT_X_M = 0.0


def drive_result(frames: list, truck: TruckState, truth, contact: bool) -> dict:
    """``drive.json``'s ``result`` (CONTRACT 1.1)."""
    stopped = standstill(truck) and not contact
    share = {d: _round(sum(f["decision"] == d for f in frames) / max(1, len(frames)))
             for d in ("stop", "slow", "clear")}
    return {"stopped": bool(stopped), "stop_x_m": _round(truck.x_m) if stopped else None,
            "clearance_m": (None if truth.path_x_m is None
                            else _round(truth.path_x_m - (truck.x_m + FRONT_X_M))),
            "contact": bool(contact), "frames": len(frames), "decision_share": share}


def drive_document(ds: DriveSetup, frames: list, truck: TruckState, contact: bool) -> dict:
    """The whole ``drive.json`` (schema ``bumperlab.drive/1``): the drive's
    fixed figures, the frames and the result."""
    sim, setups, decel, truth = ds.sim, ds.sensors, ds.decel_mps2, ds.truth
    sc = sim.scenario
    return {"schema": DRIVE_SCHEMA,
            "scenario": {"name": sc.name, "seed": sc.seed},
            "drive": {"frame_rate_hz": sc.motion.frame_rate_hz,
                      "braking_deceleration_mps2": _round(decel, 6),
                      "truck_reaction_s": sc.vehicle.truck_reaction_s,
                      "front_x_m": FRONT_X_M,
                      "path_width_m": sc.vehicle.width_m + PATH_MARGIN_M,
                      "truth_path_x_m": _round(truth.path_x_m),
                      "truth_body_x_m": _round(truth.body_x_m),
                      "sensors": {name: {"kind": sim.sensors[name].kind,
                                         "latency_s": s.latency_s,
                                         "stopping_distance_m": _round(s.stopping_distance_m)}
                                  for name, s in setups.items()}},
            "frames": frames,
            "result": drive_result(frames, truck, truth, contact)}


DRIVE_SCHEMA = "bumperlab.drive/1"
