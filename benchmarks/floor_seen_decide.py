"""Decide again on the scenes ``floor_seen_scenes.py`` kept, with the bumper on
the path, and compare with the decision as rendered (the bumper of then).

    PYTHONPATH=src python benchmarks/floor_seen_decide.py OUT_DIR [GLOB]

Prints per scene and sensor: before → now, the floor's seen-to distance
(:func:`bumperlab.bumper.floor_seen.floor_seen`), the drop-off (if any) and
the reason now; then a tally of the changes.
"""

from __future__ import annotations

import collections
import pickle
import sys
from pathlib import Path

from bumperlab.bumper.floor_seen import floor_seen
from bumperlab.bumper.frame import bumper_decision
from bumperlab.bumper.stopping import from_vehicle
from bumperlab.bumper.volume import DetectionVolume
from bumperlab.pipeline import (NOMINAL_TIMING, STREAM_DETECT, make_sensor, sensor_key,
                                stream)
from bumperlab.sensors.base import DepthCapture, ScanCapture
from bumperlab.bumper.settings import BumperSettings, SensorView


def decide(sc, name, sensor, o):
    cfg, cap = sensor.config, o["capture"]
    rate, latency = NOMINAL_TIMING[sensor.kind]
    latency = latency if cfg.latency_s is None else cfg.latency_s
    stamp = getattr(cap, "timestamp_s", None)
    scan = isinstance(cap, ScanCapture)
    return bumper_decision(o['cloud'], sc.vehicle, detector_latency_s=latency, frame_rate_hz=cfg.frame_rate_hz or rate, rng=stream(sc.seed, STREAM_DETECT, sensor_key(name)), timestamp_s=stamp, images=cap, clock=None if stamp is None else lambda: stamp + latency, settings=BumperSettings(min_cluster_points=2 if scan else 10, min_cluster_extent_m=0.0 if scan else 0.05, min_points=0 if scan else 100), view=SensorView(range_m=sensor.max_range_m, in_view=sensor.in_view, distance=sensor.distance_m, min_range_m=sensor.min_range_m, scan_plane=sensor.scan_plane, dense=isinstance(cap, DepthCapture)))[0]


def main(out: str, pattern: str = "*.pkl") -> None:
    tally = collections.Counter()
    for f in sorted(Path(out).glob(pattern)):
        d = pickle.loads(f.read_bytes())
        sc = d["scenario"]
        for i, cfg in enumerate(sc.sensors):
            name = sc.sensor_name(i)
            o = d["outputs"][name]
            sensor = make_sensor(name, cfg)
            now = decide(sc, name, sensor, o)
            before = o["decision"]
            rate, latency = NOMINAL_TIMING[sensor.kind]
            vol = DetectionVolume.from_vehicle(sc.vehicle, stop_length_m=from_vehicle(
                sc.vehicle, detector_latency_s=latency, frame_rate_hz=rate))
            seen = floor_seen(o["capture"], vol)
            to = "  -  " if seen is None else f"{seen.seen_to_m:5.2f}"
            drop = sc.environment.drop_off_m
            change = f"{before.decision.value}->{now.decision.value}"
            same_reason = before.reason == now.reason
            tally[(change, same_reason)] += 1
            print(f"{sc.name:38s} {name:10s} {change:11s} seen-to {to} drop {drop} "
                  f"{'' if same_reason else now.reason[:90]}", flush=True)
    for (change, same), n in sorted(tally.items()):
        print(f"  {change:11s} {'same reason' if same else 'new reason':11s} {n}")


if __name__ == "__main__":
    main(*sys.argv[1:])
