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
from typing import TYPE_CHECKING

import numpy as np

from bumperlab.errors import InputError
from bumperlab.geometry import PointCloud
from bumperlab.io.atomic import json_dumps, staged_output, write_text_atomic
# the --out check lives where the folder is replaced; the CLI calls it early too
from bumperlab.io.outdir import check_out_dir  # noqa: F401  (pipeline.check_out_dir)
from bumperlab.io.outputs import write_captures, write_detections, write_resolved_scenario
from bumperlab.scenario import Scenario, load_scenario
from bumperlab.sensors import make_sensor
from bumperlab.sensors.base import DepthCapture, ScanCapture, Sensor, StereoCapture

if TYPE_CHECKING:       # the stages these types come from load only when used
    from bumperlab.bumper.decision import BumperDecision
    from bumperlab.evaluation.evaluate import SensorEvaluation
    from bumperlab.rig.items import Rig
    from bumperlab.stereo.types import StereoResult
    from bumperlab.world.scene import Scene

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
    """A scenario made concrete: the rig placed (None: an empty scene), the
    world built, the sensors made (by name)."""

    scenario: Scenario
    rig: Rig | None
    scene: Scene
    sensors: dict[str, Sensor]


@dataclass
class SensorOutput:
    """What one sensor captured, what the detector made of it (``stereo`` for
    a camera rig), the bumper's decision and, with a ground truth, the
    evaluation (:func:`evaluate`)."""

    sensor: Sensor
    capture: StereoCapture | DepthCapture | ScanCapture
    cloud: PointCloud | None = None
    obstacles: PointCloud | None = None
    stereo: StereoResult | None = None
    decision: BumperDecision | None = None
    evaluation: SensorEvaluation | None = None
    timing_ms: dict[str, float] = field(default_factory=dict)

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


def sensor_timing(sensor: Sensor) -> tuple[float, float]:
    """A sensor's nominal (frame rate, Hz; latency, s): its scenario keys, else
    :data:`NOMINAL_TIMING` of its kind."""
    cfg = sensor.config
    rate, latency = NOMINAL_TIMING[sensor.kind]
    return (cfg.frame_rate_hz or rate), (latency if cfg.latency_s is None else cfg.latency_s)


def detect_sensor(out: SensorOutput, scenario: Scenario, rng: np.random.Generator, *,
                  monitor=None, frame_rate_hz: float | None = None, temporal=None) -> None:
    """Turn a capture into points and obstacle points, and decide; in place.

    ``monitor`` (a :class:`~bumperlab.bumper.monitor.FaultMonitor` kept
    across frames), ``frame_rate_hz`` (the rate frames really arrive at, a
    drive's) and ``temporal`` (the :class:`~bumperlab.bumper.temporal.TemporalSettings`
    of a filter over the frames: its confirmation frames and processing time
    enter S) are for a sequence of frames; by default one still frame at the
    sensor's nominal rate (:func:`sensor_timing`).
    """
    from bumperlab.bumper.frame import bumper_decision
    from bumperlab.bumper.settings import BumperSettings, SensorView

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
    rate, latency = sensor_timing(out.sensor)
    frames = 1 if temporal is None else temporal.confirm_frames
    latency += 0.0 if temporal is None else temporal.processing_s
    stamp = getattr(cap, "timestamp_s", None)
    out.decision, out.obstacles = bumper_decision(
        out.cloud, scenario.vehicle, detector_latency_s=latency,
        frame_rate_hz=frame_rate_hz or rate, rng=rng, timestamp_s=stamp, images=cap,
        monitor=monitor,
        # the simulated clock: the decision lands the nominal latency after the
        # capture on any machine (the measured times go to timing_ms)
        clock=None if stamp is None else (lambda: stamp + latency),
        settings=BumperSettings.for_planar(isinstance(cap, ScanCapture), detection_frames=frames),
        view=SensorView.of(out.sensor, dense=isinstance(cap, DepthCapture)))
    out.timing_ms["detect"] = (time.perf_counter() - t0) * 1e3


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
        write_resolved_scenario(stage, scenario)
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
        write_resolved_scenario(stage, scenario)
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
            entry["occupancy"] = ev.occupancy
            entry["objects_by_occupancy"] = ev.objects_by_occupancy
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
        write_resolved_scenario(stage, scenario)
    return results
