"""Numbers of docs/decisions/003-floor-held-to-the-mount.md.

``python benchmarks/floor_prior.py synthetic``: low plates across the path
(6/10/16 cm at 2.5/4/6 m, 2x to 60x the floor's points, seeds 100-109, not the
tests' seeds) → share of STOP; real floors within the mount's tolerance
(random offset, tilt and direction) → share of CLEAR.

``python benchmarks/floor_prior.py scenes OUT.json``: the demo's 9 scenes and
the 12 empty scenes (4 presets x seeds 0-2, ``rig.model: none``, trinocular):
every sensor's decision, points and per-item TPR. Run it once with the
sources of the code before (``PYTHONPATH=…/src``) and once after, and compare.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np


def synthetic() -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "bumper"))
    from test_floor_prior import _plate_scene

    from bumperlab.bumper import Decision, bumper_decision
    from bumperlab.geometry import PointCloud
    from bumperlab.scenario import Vehicle

    vehicle = Vehicle(speed_mps=2.78, braking_distance_m=5.0, width_m=1.0, height_m=2.0)

    def decide(p, seed):
        return bumper_decision(PointCloud(p, np.array([0.0, 0.0, 0.9])), vehicle,
                               detector_latency_s=0.1, frame_rate_hz=25.0,
                               rng=np.random.default_rng(seed))[0].decision

    for sigma in (0.01, 0.02):
        for ratio, n_floor in ((2, 1000), (3, 1000), (10, 1000), (60, 40)):
            stops = [decide(_plate_scene(np.random.default_rng(seed), height_m=h, front_m=d,
                                         ratio=ratio, n_floor=n_floor, sigma=sigma), seed)
                     is Decision.STOP
                     for h in (0.06, 0.10, 0.16) for d in (2.5, 4.0, 6.0)
                     for seed in range(100, 110)]
            print(f"plate sigma {sigma} ratio {ratio} n_floor {n_floor}: "
                  f"STOP {sum(stops)}/{len(stops)}")
    rng = np.random.default_rng(7)
    for lim_off, lim_tilt in ((0.015, 0.6), (0.03, 1.0)):
        for sigma in (0.01, 0.02):
            clear = []
            for seed in range(60):
                off = rng.uniform(-lim_off, lim_off)
                tilt = np.tan(np.radians(rng.uniform(0, lim_tilt)))
                az = rng.uniform(0, 2 * np.pi)
                r = np.random.default_rng(seed)
                f = np.column_stack([r.uniform(1.3, 12, 4000), r.uniform(-3, 3, 4000),
                                     r.normal(0, sigma, 4000)])
                f[:, 2] += off + tilt * (np.cos(az) * f[:, 0] + np.sin(az) * f[:, 1])
                clear.append(decide(f, seed) is Decision.CLEAR)
            print(f"real floor |offset| <= {lim_off} m, tilt <= {lim_tilt} deg, sigma {sigma}: "
                  f"CLEAR {sum(clear)}/{len(clear)}")


def scenes(out: str) -> None:
    from bumperlab.campaign.demo import demo_scenarios
    from bumperlab.pipeline import evaluate
    from bumperlab.scenario import parse_scenario

    empty = [parse_scenario({"version": 1, "name": f"empty-{preset}-{seed}", "seed": seed,
                             "environment": {"preset": preset}, "rig": {"model": "none"},
                             "sensors": [{"kind": "trinocular"}]}, source="floor_prior")
             for preset in ("corridor", "workshop", "basement", "open-hall") for seed in (0, 1, 2)]
    rows = {}
    for sc in demo_scenarios() + empty:
        res, _, _ = evaluate(sc)
        rows[sc.name] = {"fused": res["bumper"]["decision"], "sensors": {
            name: {"decision": e["bumper"]["decision"], "points": e["points"],
                   "reason": e["bumper"]["reason"],
                   "tpr": {k: v["tpr"] for k, v in e["objects"].items()}}
            for name, e in res["sensors"].items()}}
        print(sc.name, rows[sc.name]["fused"],
              {k: v["decision"] for k, v in rows[sc.name]["sensors"].items()}, flush=True)
    Path(out).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    if sys.argv[1:2] == ["synthetic"]:
        synthetic()
    elif sys.argv[1:2] == ["scenes"] and len(sys.argv) == 3:
        scenes(sys.argv[2])
    else:
        sys.exit("usage: floor_prior.py synthetic | scenes OUT.json")
