"""Decide again on the clouds benchmarks/drop_off_scenes.py kept (no rendering).

    PYTHONPATH=src python benchmarks/drop_off_decide.py OUT_DIR [GLOB] [--rates]

Runs :func:`bumperlab.bumper.bumper_decision` with the arguments
:func:`bumperlab.pipeline.detect_sensor` gives it (without the images, so
without the image checks) and prints one line per scene and sensor; with
``--rates``, per scene group (the scene's name without its seed) and seed
set (0-1: chosen on, 2-5: checked), how many frames name the drop-off and
how many are not CLEAR.
"""

from __future__ import annotations

import collections
import re
import sys
from pathlib import Path

import numpy as np

from bumperlab.bumper import bumper_decision
from bumperlab.geometry import PointCloud
from bumperlab.pipeline import NOMINAL_TIMING, STREAM_DETECT, sensor_key, stream
from bumperlab.scenario import Scenario
from bumperlab.sensors import make_sensor
from bumperlab.bumper.settings import BumperSettings, SensorView


def main(out: str, pattern: str = "*", rates: bool = False) -> None:
    counts = collections.defaultdict(collections.Counter)
    for d in sorted(Path(out).glob(pattern)):
        if not (d / "scenario.json").exists():
            continue
        sc = Scenario.model_validate_json((d / "scenario.json").read_text())
        for i, cfg in enumerate(sc.sensors):
            name = sc.sensor_name(i)
            sensor = make_sensor(name, cfg)
            z = np.load(d / f"{name}.npz")
            rate, latency = NOMINAL_TIMING[sensor.kind]
            dec, _ = bumper_decision(PointCloud(z['points'], z['origin']), sc.vehicle, detector_latency_s=latency, frame_rate_hz=rate, rng=stream(sc.seed, STREAM_DETECT, sensor_key(name)), settings=BumperSettings(min_cluster_points=10), view=SensorView(range_m=sensor.max_range_m, in_view=sensor.in_view, dense=sensor.kind in ('kinect', 'tof')))
            if not rates:
                print(f"{d.name:32s} {name:10s} {dec.decision.value:5s} {dec.reason[:120]}")
            group = (f"{re.sub(r'-s[0-9]+$', '', d.name)} {sensor.kind}",
                     "seeds 0-1" if sc.seed < 2 else "seeds 2-5")
            c = counts[group]
            c["frames"] += 1
            c["drop-off"] += "drop-off" in dec.reason
            c["not clear"] += dec.decision.value != "clear"
    for (group, seeds), c in sorted(counts.items()) if rates else ():
        print(f"{group:40s} {seeds}: {c['drop-off']:2d} of {c['frames']:2d} name the drop-off, "
              f"{c['not clear']:2d} not CLEAR")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--rates"]
    main(*args, rates="--rates" in sys.argv[1:])
