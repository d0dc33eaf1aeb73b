"""Decide again on the clouds benchmarks/drop_off_scenes.py kept (no rendering).

    PYTHONPATH=src python benchmarks/drop_off_decide.py OUT_DIR [GLOB]

Runs :func:`bumperlab.bumper.bumper_decision` with the arguments
:func:`bumperlab.pipeline.detect_sensor` gives it (without the images, so
without the image checks) and prints one line per scene and sensor.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from bumperlab.bumper import bumper_decision
from bumperlab.geometry import PointCloud
from bumperlab.pipeline import NOMINAL_TIMING, STREAM_DETECT, stream
from bumperlab.scenario import Scenario
from bumperlab.sensors import make_sensor


def main(out: str, pattern: str = "*") -> None:
    for d in sorted(Path(out).glob(pattern)):
        if not (d / "scenario.json").exists():
            continue
        sc = Scenario.model_validate_json((d / "scenario.json").read_text())
        for i, cfg in enumerate(sc.sensors):
            name = sc.sensor_name(i)
            sensor = make_sensor(name, cfg)
            z = np.load(d / f"{name}.npz")
            rate, latency = NOMINAL_TIMING[sensor.kind]
            dec, _ = bumper_decision(
                PointCloud(z["points"], z["origin"]), sc.vehicle, detector_latency_s=latency,
                frame_rate_hz=rate, rng=stream(sc.seed, STREAM_DETECT, i),
                min_cluster_points=10, sensor_range_m=sensor.max_range_m,
                in_view=sensor.in_view, dense=sensor.kind in ("kinect", "tof"))
            print(f"{d.name:32s} {name:10s} {dec.decision.value:5s} {dec.reason[:120]}")


if __name__ == "__main__":
    main(*sys.argv[1:])
