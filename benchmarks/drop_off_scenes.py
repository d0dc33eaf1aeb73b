"""Render the scenes of docs/decisions/004-drop-offs.md once and keep each
sensor's cloud, so the floor-gap rule can be judged without rendering again.

    PYTHONPATH=src python benchmarks/drop_off_scenes.py OUT_DIR [GROUP ...]

Groups: ``empty`` (the 12 empty scenes: 4 presets x seeds 0-2, trinocular),
``demo`` (the demo's 9), ``tune`` (a drop at 3 m in every preset, and the
empty presets, with all three sensors, seed 0: the scenes the thresholds were
chosen on), ``verify`` (drops at 2.5-6 m, other seeds and floor textures; looked at once,
while the first version of the rule was tried), ``verify2`` (other drops and
seeds, and empty scenes with all three sensors: run after the numbers were
fixed, never used to choose them), ``draws`` (the trinocular three times
with other noise draws, sensor names ``trinocular``, ``tri-b``, ``tri-c``:
drops at 2.5, 3 and 3.5 m in the corridor and the open hall, seeds 0-4; the
surface rule's numbers were chosen on seeds 0-1 and checked on 2-4),
``empty-draws`` (the same three draws, the four presets empty, seeds 0-5).
Writes ``OUT_DIR/<scene>/<sensor>.npz`` (points, origin) and
``OUT_DIR/<scene>/scenario.json``; prints each sensor's decision.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from bumperlab.campaign.demo import demo_scenarios
from bumperlab.pipeline import simulate_and_detect
from bumperlab.scenario import PRESETS, parse_scenario

ALL = [{"kind": "trinocular", "method": "sparse-edge", "pairs": "both"},
       {"kind": "kinect"}, {"kind": "tof"}]


def _sc(name, seed, preset, sensors, drop=None, **env):
    environment = {"preset": preset, **env}
    if drop is not None:
        environment["drop_off_m"] = drop
    return parse_scenario({"version": 1, "name": name, "seed": seed, "environment": environment,
                           "rig": {"model": "none"}, "sensors": sensors}, source=name)


#: The trinocular three times: each name keys its own noise (pipeline.sensor_key).
DRAWS = [{"kind": "trinocular"}, {"kind": "trinocular", "name": "tri-b"},
         {"kind": "trinocular", "name": "tri-c"}]


def groups():
    return {
        "empty": [_sc(f"empty-{p}-{s}", s, p, [{"kind": "trinocular"}])
                  for p in PRESETS for s in range(3)],
        "demo": demo_scenarios(),
        "tune": [_sc(f"tune-{p}-3m", 0, p, ALL, 3.0) for p in PRESETS]
        + [_sc(f"tune-empty-{p}", 0, p, ALL) for p in PRESETS],
        "verify": [_sc(f"verify-{p}-{d:g}m-s{s}", s, p, ALL, d, **env)
                   for p, d, s, env in (("corridor", 4.5, 1, {}), ("workshop", 2.5, 2, {}),
                                        ("basement", 6.0, 1, {}), ("open-hall", 4.5, 2, {}),
                                        ("workshop", 4.0, 1, {"floor_texture": "plain"}),
                                        ("corridor", 3.0, 2, {"floor_texture": "plain"}))],
        "verify2": [_sc(f"verify2-{p}-{d:g}m-s{s}", s, p, ALL, d, **env)
                    for p, d, s, env in (("corridor", 2.0, 3, {}), ("open-hall", 3.5, 4, {}),
                                         ("basement", 3.0, 5, {"floor_texture": "tiles"}),
                                         ("corridor", 4.0, 4, {}),
                                         ("open-hall", 2.5, 5, {"daylight": True}))]
        + [_sc(f"verify2-empty-{p}-s{s}", s, p, ALL) for p in PRESETS for s in (3, 4)],
        "draws": [_sc(f"draws-{p}-{d:g}m-s{s}", s, p, DRAWS, d) for p in ("corridor", "open-hall")
                  for d in (2.5, 3.0, 3.5) for s in range(5)],
        "empty-draws": [_sc(f"empty-draws-{p}-s{s}", s, p, DRAWS) for p in PRESETS
                        for s in range(6)],
    }


def main(out: str, names: list[str]) -> None:
    todo = groups()
    for g in names or list(todo):
        for sc in todo[g]:
            d = Path(out) / sc.name
            if (d / "scenario.json").exists():
                continue
            t0 = time.perf_counter()
            _, outputs = simulate_and_detect(sc)
            d.mkdir(parents=True, exist_ok=True)
            for name, o in outputs.items():
                np.savez(d / f"{name}.npz", points=o.cloud.points, origin=o.cloud.origin)
                print(f"{sc.name:32s} {name:10s} {o.decision.decision.value:5s} "
                      f"{len(o.cloud):6d} {o.decision.reason[:110]}", flush=True)
            (d / "scenario.json").write_text(sc.model_dump_json())
            print(f"  ({time.perf_counter() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
