"""One scenario, end to end: the API behind ``render``, ``detect`` and ``run``.

The CLI is a thin layer over :func:`render`, :func:`detect` and :func:`run`;
each validates the whole scenario first, works in memory, and writes its
output folder in one atomic step (:func:`bumperlab.io.atomic.staged_output`).
"""

from __future__ import annotations

import hashlib
import time
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from bumperlab.errors import InputError
from bumperlab.geometry import PointCloud
from bumperlab.io.atomic import json_dumps, staged_output, write_text_atomic
# the --out check lives where the folder is replaced; the CLI calls it early too
from bumperlab.io.outdir import check_out_dir  # noqa: F401  (pipeline.check_out_dir)
from bumperlab.io.images import depth_to_mm16, disparity_to_u16, unit_to_u8, write_png
from bumperlab.io.pointcloud import write_ply
from bumperlab.scenario import Scenario, load_scenario, resolved_dict
from bumperlab.sensors import make_sensor
from bumperlab.sensors.base import DepthCapture, ScanCapture, StereoCapture

RESULTS_SCHEMA = "bumperlab.results/1"

# Independent random streams of one scenario seed, keyed by purpose and, per
# sensor, by the sensor's name (:func:`sensor_key`): adding, removing or
# reordering sensors, or a stage, never changes another's numbers.
STREAM_SENSOR, STREAM_DETECT, STREAM_EVALUATE, STREAM_GROUND_TRUTH = range(4)


def stream(seed: int, *key: int) -> np.random.Generator:
    """The Generator of one purpose (``key``) derived from a scenario's seed."""
    return np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=key))


def sensor_key(name: str) -> int:
    """A sensor's part of its streams' key: the first 8 bytes of the SHA-256 of
    its name (stable across runs and machines, unlike the salted ``hash()``)."""
    return int.from_bytes(hashlib.sha256(name.encode("utf-8")).digest()[:8], "little")


@dataclass
class SimulatedScene:
    """A scenario made concrete: the rig placed, the world built, sensors made."""

    scenario: Scenario
    rig: object
    scene: object
    sensors: dict


@dataclass
class SensorOutput:
    """What one sensor captured and what the detector made of it."""

    sensor: object
    capture: object
    cloud: PointCloud | None = None
    obstacles: PointCloud | None = None
    stereo: object = None
    decision: object = None
    timing_ms: dict = field(default_factory=dict)

    @property
    def evaluated_cloud(self) -> PointCloud | None:
        """The points the evaluation judges: the obstacle points, floor removed.

        The evaluation rates what the detector hands the bumper (SPEC §7: the
        sensor's 3D points of the rig). With the floor left in, floor returns
        within 0.25 m of the forks (8 cm above it) or of the lying cylinder
        would count as seeing them, for every sensor alike.
        """
        return self.obstacles if self.obstacles is not None else self.cloud


def _progress():
    try:
        from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn
    except ImportError:  # pragma: no cover
        return nullcontext(None)
    import sys

    from rich.console import Console

    return Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
                    console=Console(stderr=True), transient=True,
                    disable=not sys.stderr.isatty())


def build(scenario: Scenario) -> SimulatedScene:
    """Place the rig, build the world and the sensors of a scenario."""
    from bumperlab.rig.catalogue import build_rig
    from bumperlab.world import build_scene

    r = scenario.rig
    rig = build_rig(r.model, distance_m=r.distance_m, lateral_m=r.lateral_m,
                    yaw_rad=float(np.deg2rad(r.yaw_deg)), surface=r.surface,
                    path_width_m=scenario.vehicle.width_m + 0.5)
    drop = scenario.environment.drop_off_m
    if drop is not None and rig is not None:
        far = max(float(item.bounds()[1][0]) for item in rig.items)
        if far > drop:
            raise InputError(f"rig: the {r.model} rig reaches to x = {far:.2f} m, beyond "
                             f"environment.drop_off_m ({drop:g} m): it must stand on the floor "
                             "before the edge")
    scene = build_scene(scenario.environment, rig)
    sensors = {scenario.sensor_name(i): make_sensor(scenario.sensor_name(i), cfg)
               for i, cfg in enumerate(scenario.sensors)}
    return SimulatedScene(scenario, rig, scene, sensors)


def _sensor_rngs(sim: SimulatedScene) -> dict:
    """One independent Generator per sensor, all from the scenario's seed and
    keyed by the sensor's name, so adding a sensor (before or after) does not
    change the others' noise."""
    return {name: stream(sim.scenario.seed, STREAM_SENSOR, sensor_key(name))
            for name in sim.sensors}


def capture_all(sim: SimulatedScene, progress=None) -> dict:
    """Capture one frame from every sensor; returns name → SensorOutput."""
    outputs = {}
    rngs = _sensor_rngs(sim)
    for name, sensor in sim.sensors.items():
        task = progress.add_task(f"capturing {name}", total=None) if progress else None
        t0 = time.perf_counter()
        cap = sensor.capture(sim.scene, rngs[name])
        outputs[name] = SensorOutput(sensor, cap, timing_ms={
            "capture": (time.perf_counter() - t0) * 1e3})
        if progress:
            progress.remove_task(task)
    return outputs


#: Nominal frame rate (Hz) and exposure-to-decision latency (s) per sensor
#: kind, where the scenario gives none. The bumper's stopping distance uses
#: these, never the measured run time, so the same scenario gives the same
#: decision on any machine (measured times go to ``timing_ms``).
NOMINAL_TIMING = {"trinocular": (30.0, 0.05), "stereo": (30.0, 0.05), "kinect": (30.0, 0.033),
                  "tof": (25.0, 0.05), "lidar2d": (37.5, 0.027)}


def detect_sensor(out: SensorOutput, scenario: Scenario, rng: np.random.Generator) -> None:
    """Turn a capture into points and obstacle points, and decide; in place."""
    from bumperlab.bumper.cluster import MIN_CLUSTER_EXTENT_M
    from bumperlab.bumper.monitor import MIN_3D_POINTS
    from bumperlab.bumper.pipeline import bumper_decision

    cfg = out.sensor.config
    cap = out.capture
    t0 = time.perf_counter()
    if isinstance(cap, StereoCapture):
        from bumperlab.stereo.methods import match_capture

        out.stereo = match_capture(cap, method=cfg.method,
                                   pairs=getattr(cfg, "pairs", "horizontal"), config=cfg)
        out.cloud = out.stereo.points
    elif isinstance(cap, DepthCapture):
        from bumperlab.sensors.base import depth_to_points

        out.cloud = depth_to_points(cap.depth, cap.camera, cap.T_vehicle_sensor)
    elif isinstance(cap, ScanCapture):
        from bumperlab.sensors.lidar2d import scan_points

        out.cloud = scan_points(cap)
    else:  # pragma: no cover - every sensor returns one of the above
        raise TypeError(f"unknown capture type {type(cap).__name__}")
    rate, latency = NOMINAL_TIMING[out.sensor.kind]
    latency = latency if cfg.latency_s is None else cfg.latency_s
    stamp = getattr(cap, "timestamp_s", None)
    out.decision, out.obstacles = bumper_decision(
        out.cloud, scenario.vehicle, detector_latency_s=latency,
        frame_rate_hz=cfg.frame_rate_hz or rate, rng=rng, timestamp_s=stamp, images=cap,
        # the simulated clock: the decision lands the nominal latency after the
        # capture on any machine (the measured times go to timing_ms)
        clock=None if stamp is None else (lambda: stamp + latency),
        # a planar lidar sees a 70 mm leg at 4 m with 2–3 beams, 3.5 cm apart,
        # and may see nothing at all in an open hall
        min_cluster_points=2 if isinstance(cap, ScanCapture) else 10,
        min_cluster_extent_m=0.0 if isinstance(cap, ScanCapture) else MIN_CLUSTER_EXTENT_M,
        min_points=0 if isinstance(cap, ScanCapture) else MIN_3D_POINTS,
        sensor_range_m=out.sensor.max_range_m, in_view=out.sensor.in_view,
        distance=out.sensor.distance_m, min_range_m=out.sensor.min_range_m,
        scan_plane=out.sensor.scan_plane, dense=isinstance(cap, DepthCapture))
    out.timing_ms["detect"] = (time.perf_counter() - t0) * 1e3


def write_captures(stage: Path, sim: SimulatedScene, outputs: dict) -> None:
    """Raw sensor data as CONTRACT's render layout."""
    from bumperlab.io.calibration import calibration_dict

    for name, out in outputs.items():
        cap = out.capture
        d = stage / name
        if isinstance(cap, StereoCapture):
            for cam, img in cap.images.items():
                write_png(d / f"{cam}.png", img.image)
        elif isinstance(cap, DepthCapture):
            write_png(d / "depth.png", depth_to_mm16(cap.depth))
            write_png(d / f"{cap.intensity_name}.png", unit_to_u8(cap.intensity))
        elif isinstance(cap, ScanCapture):
            rows = ["angle_rad,range_m,intensity"]
            rows += [f"{a:.6f},{r:.4f},{i:.4f}" for a, r, i in
                     zip(cap.angles, cap.ranges, cap.intensities)]
            write_text_atomic(d / "scan.csv", "\n".join(rows) + "\n")
    write_text_atomic(stage / "calibration.yaml",
                      yaml.safe_dump(calibration_dict(sim.sensors), sort_keys=False))
    write_ground_truth_files(stage, sim)


def ground_truth_item(item, T_world_rig) -> dict:
    """One rig item as ``ground_truth.json`` lists it (CONTRACT: name, shape,
    dimensions, pose).

    Parameters
    ----------
    item : bumperlab.rig.items.RigItem
        The item, its parts in the world frame.
    T_world_rig : (4, 4) array_like
        The rig's pose; orients the frame of a tube or of an item of several
        parts.

    Returns
    -------
    dict
        ``name``; ``shape``: the part's (``box``, ``cylinder``, ``tube``) or
        ``compound`` for an item of several parts; ``pose``: ``T_world_item``,
        a 4x4 homogeneous transform as nested lists (rows), world frame;
        ``dimensions`` in that frame, metres:

        - box: the box's own pose; ``size``, its edges along the pose's x, y, z;
        - cylinder: origin at its centre, z along its axis; ``radius`` and
          ``length`` (along z);
        - tube and compound: oriented as the rig, origin at the centre of the
          item's bounding box in that orientation; ``size``, that box's edges
          (the parts' own bounds: a tube's is its centre line's box grown by
          its radius); a tube adds its ``radius`` and its centre line's
          ``length``.

        Then the item's own keys, unchanged: ``description``, ``surface``,
        ``evaluated`` and ``parts`` (each part's shape and geometry, world
        frame).
    """
    from bumperlab.rig.primitives import Box, Cylinder, Tube, _frame_from_axis

    parts = item.parts
    single = parts[0] if len(parts) == 1 else None
    if isinstance(single, Box):
        shape, T = "box", np.asarray(single.pose, float)
        dims = {"size": [float(v) for v in single.size]}
    elif isinstance(single, Cylinder):
        T = np.eye(4)
        # the frame the cylinder's mesh is built in
        T[:3, :3] = _frame_from_axis(np.asarray(single.axis, float))
        T[:3, 3] = single.center
        shape, dims = "cylinder", {"radius": float(single.radius), "length": float(single.length)}
    else:
        shape = single.to_dict()["shape"] if single is not None else "compound"
        R = np.asarray(T_world_rig, float)[:3, :3]
        # bounds of the parts in the rig's orientation
        T_rot_inv = np.eye(4)
        T_rot_inv[:3, :3] = R.T
        b = np.stack([p.transformed(T_rot_inv).bounds() for p in parts])
        lo, hi = b[:, 0].min(axis=0), b[:, 1].max(axis=0)
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = R @ ((lo + hi) / 2.0)
        dims = {"size": [float(v) for v in hi - lo]}
        if isinstance(single, Tube):
            path = np.asarray(single.path, float)
            dims = {"radius": float(single.radius),
                    "length": float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()),
                    **dims}
    T[3] = (0.0, 0.0, 0.0, 1.0)
    return {"name": item.name, "shape": shape, "dimensions": dims,
            "pose": [[float(v) + 0.0 for v in row] for row in T],  # + 0.0: no -0.0
            **{k: v for k, v in item.to_dict().items() if k != "name"}}


def write_ground_truth_files(stage: Path, sim: SimulatedScene) -> None:
    """``ground_truth.json`` (every rig item: :func:`ground_truth_item`) and
    ``ground_truth.ply`` (the rig's surfaces as one mesh, world frame)."""
    import trimesh

    items = list(sim.rig.items) if sim.rig is not None else []
    gt = {"rig": sim.scenario.rig.model,
          "T_world_rig": None if sim.rig is None else [list(r) for r in sim.rig.T_world_rig],
          "items": [ground_truth_item(it, sim.rig.T_world_rig) for it in items]}
    write_text_atomic(stage / "ground_truth.json", json_dumps(gt))
    if items:
        mesh = trimesh.util.concatenate([it.to_mesh() for it in items])
        write_ply(stage / "ground_truth.ply", mesh.vertices, faces=mesh.faces)
    else:
        write_ply(stage / "ground_truth.ply", np.zeros((0, 3)), faces=np.zeros((0, 3), int))


def write_detections(stage: Path, outputs: dict) -> None:
    for name, out in outputs.items():
        d = stage / name
        pts = out.obstacles.points if out.obstacles is not None else np.zeros((0, 3))
        write_ply(d / "points.ply", pts)
        st = out.stereo
        if st is not None:
            for key, disp in (("disparity_lr", st.disparity_lr), ("disparity_ul", st.disparity_ul),
                              ("disparity", st.disparity)):
                if disp is not None:
                    arr = getattr(disp, "disparity", disp)
                    write_png(d / f"{key}.png", disparity_to_u16(arr))


@contextmanager
def _about(scenario_path):
    """Name the scenario file in an :class:`InputError` raised while running it.

    Some bad input shows only once the scenario runs (a disparity range no
    matcher can search, a rig too far for the lidar to find its reflector);
    the stage that finds it names the sensor or the key, and this adds the
    file, as every message about bad input names one.
    """
    try:
        yield
    except InputError as exc:
        raise type(exc)(f"{scenario_path}: {exc}") from None


def render(scenario_path: str | Path, out_dir: str | Path) -> Path:
    """``bumperlab render``: what every sensor captured, before any processing."""
    scenario = load_scenario(scenario_path)
    with staged_output(out_dir) as stage, _about(scenario_path), _progress() as progress:
        sim = build(scenario)
        outputs = capture_all(sim, progress)
        write_captures(stage, sim, outputs)
        write_text_atomic(stage / "scenario.resolved.yaml",
                          yaml.safe_dump(resolved_dict(scenario), sort_keys=False))
    return Path(out_dir)


def simulate_and_detect(scenario: Scenario, progress=None):
    """Build, capture and detect; returns (sim, outputs)."""
    sim = build(scenario)
    outputs = capture_all(sim, progress)
    for name, out in outputs.items():
        task = progress.add_task(f"detecting {name}", total=None) if progress else None
        detect_sensor(out, scenario, stream(scenario.seed, STREAM_DETECT, sensor_key(name)))
        if progress:
            progress.remove_task(task)
    return sim, outputs


def detect(scenario_path: str | Path, out_dir: str | Path) -> Path:
    """``bumperlab detect``: render, then obstacle points and disparity maps."""
    scenario = load_scenario(scenario_path)
    with staged_output(out_dir) as stage, _about(scenario_path), _progress() as progress:
        sim, outputs = simulate_and_detect(scenario, progress)
        write_captures(stage, sim, outputs)
        write_detections(stage, outputs)
        write_text_atomic(stage / "scenario.resolved.yaml",
                          yaml.safe_dump(resolved_dict(scenario), sort_keys=False))
    return Path(out_dir)


def evaluate(scenario: Scenario, progress=None) -> tuple[dict, SimulatedScene, dict]:
    """Simulate, detect, build the ground truth and evaluate every sensor.

    Returns
    -------
    results : dict
        CONTRACT's ``results.json`` document.
    sim : SimulatedScene
    outputs : dict of SensorOutput
    """
    from bumperlab.bumper.decision import fuse_decisions
    from bumperlab.evaluation.evaluate import evaluate_sensor

    sim, outputs = simulate_and_detect(scenario, progress)
    truth = None
    if sim.rig is not None:
        truth = make_ground_truth(scenario, sim, outputs)
    sensors = {}
    for name, out in outputs.items():
        t0 = time.perf_counter()
        entry = {"kind": out.sensor.kind, "points": int(len(out.cloud)), "objects": {}}
        if truth is not None:
            ev = evaluate_sensor(out.evaluated_cloud, truth,
                                 angular_resolution=out.sensor.angular_resolution,
                                 settings=scenario.evaluation,
                                 rng=stream(scenario.seed, STREAM_EVALUATE, sensor_key(name)))
            entry["objects"] = ev.to_dict()
            out.evaluation = ev
        out.timing_ms["evaluate"] = (time.perf_counter() - t0) * 1e3
        entry["timing_ms"] = {k: round(v, 3) for k, v in out.timing_ms.items()}
        entry["bumper"] = out.decision.to_dict()
        sensors[name] = entry
    fused = fuse_decisions({name: o.decision for name, o in outputs.items()})
    results = {
        "schema": RESULTS_SCHEMA,
        "scenario": {"name": scenario.name, "seed": scenario.seed,
                     "distance_m": None if sim.rig is None else scenario.rig.distance_m},
        "ground_truth": None if truth is None else {
            "method": truth.method, "pose_xyyaw": [float(v) for v in truth.pose_xyyaw],
            "position_sigma_m": truth.position_sigma_m()},
        "sensors": sensors,
        "bumper": fused.to_dict(),
    }
    return results, sim, outputs


def make_ground_truth(scenario: Scenario, sim: SimulatedScene, outputs: dict):
    """The ground truth the scenario asks for.

    ``exact`` takes the simulator's own rig pose. ``lidar`` follows the thesis:
    the first ``lidar2d`` sensor of the scenario measures the reflector; when
    the scenario lists none, a default LMS200 at the vehicle front does (its
    noise drawn from its own stream of the scenario's seed).
    """
    from bumperlab.groundtruth.build import ground_truth_exact, ground_truth_from_lidar

    if scenario.ground_truth == "exact":
        return ground_truth_exact(sim.rig)
    lidar = next((o for o in outputs.values() if isinstance(o.capture, ScanCapture)), None)
    if lidar is not None:
        name, scan, config = lidar.sensor.name, lidar.capture, lidar.sensor.config
    else:
        # The thesis' LMS200 at its finest step: at 0.5° a 7 m scan can miss a leg.
        from bumperlab.scenario import Lidar2dConfig

        name, config = "ground-truth-lidar", Lidar2dConfig(kind="lidar2d", resolution_deg=0.25)
        scan = make_sensor(name, config).capture(sim.scene,
                                                 stream(scenario.seed, STREAM_GROUND_TRUTH))
    return ground_truth_from_lidar(scan, rig_model=scenario.rig.model,
                                   surface=scenario.rig.surface, lidar_config=config,
                                   source=f"sensor '{name}'")


def run(scenario_path: str | Path, out_dir: str | Path) -> dict:
    """``bumperlab run``: evaluate every sensor; writes ``results.json``."""
    scenario = load_scenario(scenario_path)
    with staged_output(out_dir) as stage, _about(scenario_path), _progress() as progress:
        results, _sim, _outputs = evaluate(scenario, progress)
        write_text_atomic(stage / "results.json", json_dumps(results))
        write_text_atomic(stage / "scenario.resolved.yaml",
                          yaml.safe_dump(resolved_dict(scenario), sort_keys=False))
    return results
