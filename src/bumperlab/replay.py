"""Real data through the bumper: ``decide`` (one cloud file) and ``replay`` (a bag).

A recorded sensor's points are placed on the vehicle by its mount (the
RECORDING.yaml's, or the bag's ``base_footprint`` tf), then go through the
same :func:`~bumperlab.bumper.frame.bumper_decision` as a simulated sensor's.
``replay`` decides frame by frame with one
:class:`~bumperlab.bumper.monitor.FaultMonitor` per sensor, judging each
frame's age by the bag's stamps: the header's capture stamp against the time
the bag recorded the message. A gap in a topic longer than the monitor's
frame age limit (dropped frames) is a watchdog STOP at the moment the next
frame was due.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bumperlab.errors import InputError
from bumperlab.geometry import PointCloud, sensor_mount_pose, transform_points

REPLAY_SCHEMA = "bumperlab.replay/1"
#: The recorded sensor kinds ``replay`` reads.
REPLAY_KINDS = ("pointcloud", "depth", "laserscan")
#: The tf frame of the vehicle (REP 105's ``base_footprint``: the vehicle's
#: frame with its origin on the floor, as bumperlab's vehicle frame).
VEHICLE_FRAME = "base_footprint"
#: Seed of the floor fit's RANSAC: the same cloud always gets the same decision.
FLOOR_SEED = 0


def mount_transform(sensor, *, optical: bool | None = None, source: str) -> np.ndarray:
    """``T_vehicle_sensor`` of a recorded sensor from its ``mount`` entry.

    Parameters
    ----------
    sensor : bumperlab.scenario.recording.RecordedSensor
    optical : bool, optional
        The sensor's frame is optical (z forward); default its ``frame``.
    source : str
        The RECORDING.yaml, named in the message.

    Returns
    -------
    numpy.ndarray
        (4, 4) float64, metres.

    Raises
    ------
    InputError
        The entry has no ``mount``.
    """
    if sensor.mount is None:
        raise InputError(f"{source}: sensor '{sensor.name}' has no 'mount' (height_m, "
                         f"tilt_deg, ...) and no {VEHICLE_FRAME} tf places it")
    m = sensor.mount
    if optical is None:
        optical = sensor.sensor_frame == "optical"
    return sensor_mount_pose(m.height_m, tilt_deg=m.tilt_deg, yaw_deg=m.yaw_deg,
                             x_m=m.mount_x_m, y_m=m.mount_y_m, optical=optical)


def _scan_plane(T: np.ndarray):
    """A planar scanner's plane over vehicle (x, y) (half spot 0: its beam is not known)."""
    normal, origin = T[:3, 2], T[:3, 3]

    def plane(xy):
        q = np.asarray(xy, dtype=float).reshape(-1, 2)
        with np.errstate(divide="ignore", invalid="ignore"):
            h = (normal @ origin - q @ normal[:2]) / normal[2]
        return h, np.zeros(len(q))
    return plane


def decide_points(points_vehicle: np.ndarray, T: np.ndarray, sensor, vehicle, *,
                  monitor=None, timestamp_s=None, now_s=None):
    """The bumper's decision for one recorded frame, vehicle frame.

    Parameters
    ----------
    points_vehicle : (n, 3) float
        Finite points, metres, vehicle frame.
    T : (4, 4) float
        ``T_vehicle_sensor`` (its origin is the cloud's; a laserscan's z
        axis is its plane's normal).
    sensor : RecordedSensor
        Its kind and timing (:attr:`RecordedSensor.timing`), ``max_range_m``.
    vehicle : bumperlab.scenario.Vehicle
    monitor, timestamp_s, now_s
        As :func:`bumperlab.bumper.frame.bumper_decision` (seconds).

    Returns
    -------
    BumperDecision
    """
    from bumperlab.bumper.coverage import END_BAND_M, END_BAND_POINTS, floor_returns_at_end
    from bumperlab.bumper.decision import BumperDecision, Decision
    from bumperlab.bumper.frame import bumper_decision
    from bumperlab.bumper.settings import BumperSettings, SensorView

    rate, latency = sensor.timing
    planar = sensor.kind == "laserscan"
    decision, _obstacles = bumper_decision(
        PointCloud(points_vehicle, T[:3, 3]), vehicle, detector_latency_s=latency,
        frame_rate_hz=rate, rng=np.random.default_rng(FLOOR_SEED), monitor=monitor,
        timestamp_s=timestamp_s, now_s=now_s,
        settings=BumperSettings.for_planar(planar),
        view=SensorView(range_m=sensor.max_range_m,
                        scan_plane=_scan_plane(T) if planar else None))
    if decision.decision is Decision.CLEAR and not planar:
        # its field of view is not known: the cloud itself must show the
        # path's floor where the stop zone ends
        volume = decision.obstacle_rule.volume
        n = floor_returns_at_end(points_vehicle, volume)
        if n < END_BAND_POINTS:
            end = volume.stop_end_x_m
            decision = BumperDecision(
                Decision.SLOW, None, 0,
                f"{n} floor return(s) in the path from x = {end - END_BAND_M:.2f} m on (the "
                f"stop zone ends at {end:.2f} m; {END_BAND_POINTS} needed): it does not show "
                "that it measures the path out to there, so it cannot vouch for a clear path")
    return decision


def _entry(stamp_s, sensor_name, points, decision) -> dict:
    d = decision.to_dict()
    return {"stamp_s": float(stamp_s), "sensor": sensor_name, "points": int(points),
            "decision": d["decision"], "nearest_obstacle_m": d["nearest_obstacle_m"],
            "reason": d["reason"]}


def decide_cloud(cloud_path: str | Path, config_path: str | Path) -> dict:
    """``bumperlab decide``: the bumper's decision for one point-cloud file.

    Parameters
    ----------
    cloud_path : str or Path
        A ``.pcd``, ``.ply`` or ``.npy`` cloud in the frame of the config's
        first sensor (:func:`bumperlab.io.pointcloud.read_cloud`), metres.
    config_path : str or Path
        A RECORDING.yaml: the first sensor's ``frame``, ``mount`` and timing,
        and the ``vehicle``.

    Returns
    -------
    dict
        ``{"decision", "points" (finite points read), "nearest_obstacle_m"
        (along x from the vehicle front, metres, or None), "reason",
        "sensor", "cloud"}``.

    Raises
    ------
    InputError
        A bad config or cloud, or a first sensor without a mount.
    """
    from bumperlab.io.pointcloud import read_cloud
    from bumperlab.scenario.recording import load_recording

    recording = load_recording(config_path)
    sensor = recording.sensors[0]
    T = mount_transform(sensor, source=str(config_path))
    points = read_cloud(cloud_path)
    decision = decide_points(transform_points(T, points), T, sensor, recording.vehicle)
    d = decision.to_dict()
    return {"decision": d["decision"], "points": int(len(points)),
            "nearest_obstacle_m": d["nearest_obstacle_m"], "reason": d["reason"],
            "sensor": sensor.name, "cloud": str(cloud_path)}


def _sensor_frames(bag: Path, sensor, transforms: dict, source: str):
    """(stamp_s, received_s, (n, 3) vehicle points, T) of every frame of one sensor."""
    from bumperlab.io import bags
    from bumperlab.sensors.base import depth_to_points

    def pose(frame_id: str, optical: bool) -> np.ndarray:
        if sensor.mount is not None:
            return mount_transform(sensor, optical=optical, source=source)
        T = bags.lookup_transform(transforms, VEHICLE_FRAME, frame_id)
        if T is None:
            mount_transform(sensor, source=source)   # raises: neither mount nor tf
        return T

    if sensor.kind == "depth":
        camera = bags.read_camera_info(bag, sensor.info_topic)
        for f in bags.read_depth_images(bag, sensor.topic):
            if f.value.shape != (camera.height, camera.width):
                raise InputError(f"{bag} {sensor.topic}: depth image {f.value.shape[1]}x"
                                 f"{f.value.shape[0]}, CameraInfo {camera.width}x"
                                 f"{camera.height}")
            T = pose(f.frame_id, True)
            yield f.stamp_s, f.received_s, depth_to_points(f.value, camera, T).points, T
        return
    read = bags.read_clouds if sensor.kind == "pointcloud" else bags.read_scans
    for f in read(bag, sensor.topic):
        T = pose(f.frame_id, sensor.sensor_frame == "optical")
        yield f.stamp_s, f.received_s, transform_points(T, f.value), T


def replay_sensor(bag: Path, sensor, vehicle, transforms: dict, source: str) -> list[dict]:
    """The replay entries of one sensor: one per frame, plus watchdog STOPs for gaps.

    Parameters
    ----------
    bag : Path
    sensor : RecordedSensor
        Of a kind in :data:`REPLAY_KINDS`.
    vehicle : bumperlab.scenario.Vehicle
    transforms : dict
        The bag's static transforms (:func:`bumperlab.io.bags.read_transforms`).
    source : str
        The RECORDING.yaml, for messages.

    Returns
    -------
    list of dict
        CONTRACT's replay frames (``stamp_s``, ``sensor``, ``points``,
        ``decision``, ``nearest_obstacle_m``, ``reason``) in bag order;
        a watchdog entry has ``points`` 0 and ``"watchdog": true``.
    """
    from bumperlab.bumper.decision import stop_for_faults
    from bumperlab.bumper.monitor import FaultMonitor

    rate, latency = sensor.timing
    monitor = FaultMonitor(frame_rate_hz=rate, latency_s=latency)
    entries, last = [], None
    for stamp, received, points, T in _sensor_frames(bag, sensor, transforms, source):
        if last is not None and stamp - last > monitor.max_age_s:
            # the truck heard nothing for longer than a frame may be old: the
            # watchdog stops it when the frame is overdue, whatever comes next
            gap = stamp - last
            dropped = max(int(round(gap * rate)) - 1, 1)
            stop = stop_for_faults([f"missing: no frame for {gap:.3f} s after {last:.3f} s "
                                    f"(~{dropped} frame(s) dropped at {rate:g} Hz; a frame "
                                    f"older than {monitor.max_age_s:.3f} s is stale)"])
            entries.append({**_entry(last + monitor.max_age_s, sensor.name, 0, stop),
                            "watchdog": True})
        last = stamp if last is None else max(last, stamp)
        decision = decide_points(points, T, sensor, vehicle, monitor=monitor,
                                 timestamp_s=stamp, now_s=received)
        entries.append(_entry(stamp, sensor.name, len(points), decision))
    if not entries:
        raise InputError(f"{bag}: topic '{sensor.topic}' of sensor '{sensor.name}' has no "
                         "messages")
    return entries


def replay(bag_path: str | Path, config_path: str | Path, out_dir: str | Path) -> dict:
    """``bumperlab replay``: every frame of the recording's sensors through the bumper.

    Parameters
    ----------
    bag_path : str or Path
        The bag (:func:`bumperlab.io.bags.open_bag`).
    config_path : str or Path
        The RECORDING.yaml; its sensors must be of :data:`REPLAY_KINDS`.
    out_dir : str or Path
        Gets ``replay.json`` (CONTRACT 1.1), written atomically.

    Returns
    -------
    dict
        The replay.json document: ``schema``, ``recording``, ``bag``,
        ``frames`` (all sensors, by stamp) and ``decision_share`` per sensor.

    Raises
    ------
    InputError
        A bad config or bag, a sensor of another kind; nothing is written.
    """
    from bumperlab.io import bags
    from bumperlab.io.atomic import json_dumps, staged_output, write_text_atomic
    from bumperlab.scenario.recording import load_recording

    bag = Path(bag_path)
    recording = load_recording(config_path)
    other = [f"{s.name} ({s.kind})" for s in recording.sensors if s.kind not in REPLAY_KINDS]
    if other:
        raise InputError(f"{config_path}: replay reads {', '.join(REPLAY_KINDS)} sensors; "
                         f"not yet {', '.join(other)}")
    transforms = bags.read_transforms(bag)
    frames = []
    for sensor in recording.sensors:
        frames += replay_sensor(bag, sensor, recording.vehicle, transforms, str(config_path))
    frames.sort(key=lambda f: f["stamp_s"])    # stable: a sensor's own order kept
    share = {}
    for s in recording.sensors:
        mine = [f["decision"] for f in frames if f["sensor"] == s.name]
        share[s.name] = {d: mine.count(d) / len(mine) for d in ("stop", "slow", "clear")}
    doc = {"schema": REPLAY_SCHEMA, "recording": recording.name, "bag": str(bag),
           "frames": frames, "decision_share": share}
    with staged_output(out_dir) as stage:
        write_text_atomic(stage / "replay.json", json_dumps(doc))
    return doc
