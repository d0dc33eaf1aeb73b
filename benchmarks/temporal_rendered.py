"""Check set of the temporal bumper: rendered trinocular drives toward the paper4 rig.

Not a tuning set (the defaults came from benchmarks/temporal_tuning.py):
each frame renders the scene with the rig where it stands relative to the
truck (1 m/s, 15 Hz, from ``START_M`` to ``END_M``; the environment is
rebuilt around the rig, so only the rig comes closer), runs the trinocular
bumper, and the temporal stage with exact odometry. Per drive it prints the
share of frames, from the third in which the rig is in range, whose nearest
obstacle lies within 0.3 m of the rig's nearest surface, single-frame and
temporal, and the decisions.

``python benchmarks/temporal_rendered.py [ENV ...]`` (default: workshop corridor);
it leaves ``drive-ENV.pkl`` (each frame's decision and obstacle cloud) in
the working directory.
"""

from __future__ import annotations

import json
import pickle
import sys

import numpy as np

from bumperlab import pipeline
from bumperlab.bumper.frame import bumper_decision
from bumperlab.bumper.temporal import TemporalFilter, TemporalSettings, temporal_decision
from bumperlab.scenario import parse_scenario
from bumperlab.bumper.settings import BumperSettings, SensorView

RATE_HZ = 15.0
SPEED_MPS = 1.0
START_M, END_M = 4.5, 2.5
SEED = 11
LATENCY_S = 0.05
TOLERANCE_M = 0.3


def frame(env: str, distance_m: float, k: int):
    """One rendered trinocular frame: (cloud, sensor, scenario, nearest rig x)."""
    scenario = parse_scenario({
        "version": 1, "name": f"drive-{env}", "seed": SEED, "environment": {"preset": env},
        "rig": {"model": "paper4", "distance_m": float(distance_m)},
        "sensors": [{"kind": "trinocular", "name": "trino"}], "ground_truth": "exact",
        "vehicle": {"speed_mps": SPEED_MPS}})
    sim = pipeline.build(scenario)
    sensor = sim.sensors["trino"]
    cap = sensor.capture(sim.scene, pipeline.stream(SEED, pipeline.STREAM_SENSOR, k))
    out = pipeline.SensorOutput(sensor, cap)
    pipeline.detect_sensor(out, scenario, pipeline.stream(SEED, pipeline.STREAM_DETECT, k))
    nearest = min(float(item.bounds()[0][0]) for item in sim.rig.items)
    return out, scenario, nearest


def drive(env: str, settings: TemporalSettings, *, keep: str | None = None) -> dict:
    """One drive's figures; ``keep``: pickle every frame's decision and
    obstacle cloud there (to replay the temporal stage with other settings)."""
    f = TemporalFilter(settings)
    frames = []
    n = int(round((START_M - END_M) / (SPEED_MPS / RATE_HZ))) + 1
    rows = []
    for k in range(n):
        x, t = k * SPEED_MPS / RATE_HZ, k / RATE_HZ
        out, scenario, truth = frame(env, START_M - x, k)
        sensor = out.sensor
        d, obstacles = bumper_decision(out.cloud, scenario.vehicle, detector_latency_s=LATENCY_S + settings.processing_s, frame_rate_hz=RATE_HZ, rng=pipeline.stream(SEED, pipeline.STREAM_DETECT, k), images=out.capture, settings=BumperSettings(detection_frames=settings.confirm_frames), view=SensorView(range_m=sensor.max_range_m, in_view=sensor.in_view, distance=sensor.distance_m, min_range_m=sensor.min_range_m))
        td = temporal_decision(d, obstacles, None, f, (x, 0.0, 0.0), t,
                               range_m=sensor.max_range_m, in_view=sensor.in_view)
        frames.append((d, obstacles, (x, 0.0, 0.0), t, truth))
        rows.append({"k": k, "rig_m": round(truth, 3), "single": d.decision.value,
                     "single_nearest_m": d.nearest_obstacle_m, "temporal": td.decision.value,
                     "temporal_nearest_m": td.nearest_obstacle_m})
        print(json.dumps({"env": env, **rows[-1]}), flush=True)

    if keep:
        with open(keep, "wb") as fh:
            pickle.dump(frames, fh)

    def share(key):
        judged = rows[2:]      # the rig is in range from the first frame
        ok = [r[key] is not None and abs(r[key] - r["rig_m"]) <= TOLERANCE_M for r in judged]
        return round(float(np.mean(ok)), 3)

    return {"env": env, "frames": n, "single_within_0.3m": share("single_nearest_m"),
            "temporal_within_0.3m": share("temporal_nearest_m")}


if __name__ == "__main__":
    envs = sys.argv[1:] or ["workshop", "corridor"]
    for env in envs:
        print(json.dumps({"summary": drive(env, TemporalSettings(), keep=f"drive-{env}.pkl")}),
              flush=True)
