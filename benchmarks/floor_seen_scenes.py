"""Render the trinocular scenes of docs/decisions/004-drop-offs.md, "Floor
seen only so far", once and keep each capture and cloud, so the floor-seen
rule can be judged again without rendering.

    PYTHONPATH=src python benchmarks/floor_seen_scenes.py OUT_DIR [GROUP ...]

Groups: ``tune`` (seeds 0-2: the scenes the numbers were chosen on: drops at
2-5 m in the four presets, textured and plain floors, the corridor's dock at 3
m with auto exposure, and the four presets empty, textured and plain),
``check`` (the same kinds of scene on seeds 5-9, rendered after the numbers
were fixed), ``empty`` (the 12 empty scenes: 4 presets x seeds 0-2),
``demo`` (the demo's 9 scenes, all three sensors), ``empty-more`` (the four
presets empty on seeds 7-9, after the numbers were fixed). Writes
``OUT_DIR/<scene>.pkl`` (scenario, and per sensor: capture, cloud, the
decision as rendered); prints each sensor's decision.
"""

from __future__ import annotations

import pickle
import sys
import time
from pathlib import Path

from bumperlab.campaign.demo import demo_scenarios
from bumperlab.pipeline import simulate_and_detect
from bumperlab.scenario import PRESETS, parse_scenario

DROPS = (2.0, 2.5, 3.0, 3.5, 4.0, 5.0)


def _sc(name, seed, preset, drop=None, auto=False, **env):
    environment = {"preset": preset, **env}
    if drop is not None:
        environment["drop_off_m"] = drop
    sensor = {"kind": "trinocular", **({"auto_exposure": True} if auto else {})}
    return parse_scenario({"version": 1, "name": name, "seed": seed, "environment": environment,
                           "rig": {"model": "none"}, "sensors": [sensor]}, source=name)


def _drops(tag, seeds):
    """Every preset x drop x floor (preset's own, plain), one seed each, in turn."""
    out, i = [], 0
    for p in PRESETS:
        for d in DROPS:
            for floor in (None, "plain"):
                s = seeds[i % len(seeds)]
                i += 1
                env = {} if floor is None else {"floor_texture": floor}
                out.append(_sc(f"{tag}-{p}-{d:g}m-{floor or 'own'}-s{s}", s, p, d, **env))
    return out


def _extra(tag, seeds):
    auto = [_sc(f"{tag}-auto-corridor-3m-s{s}", s, "corridor", 3.0, auto=True) for s in seeds]
    auto += [_sc(f"{tag}-auto-{p}-3m-s{seeds[k % len(seeds)]}", seeds[k % len(seeds)], p, 3.0,
                 auto=True) for k, p in enumerate(PRESETS) if p != "corridor"]
    empty = [_sc(f"{tag}-empty-{p}-{floor or 'own'}-s{s}", s, p,
                 **({} if floor is None else {"floor_texture": floor}))
             for p in PRESETS for floor in (None, "plain") for s in seeds[:2]]
    empty += [_sc(f"{tag}-empty-auto-{p}-s{seeds[0]}", seeds[0], p, auto=True) for p in PRESETS]
    return auto + empty


def groups():
    return {
        "tune": _drops("tune", (0, 1, 2)) + _extra("tune", (0, 1, 2)),
        "empty": [_sc(f"empty-{p}-{s}", s, p) for p in PRESETS for s in range(3)],
        "check": _drops("check", (5, 6, 7, 8, 9)) + _extra("check", (5, 6, 7, 8, 9)),
        "demo": demo_scenarios(),
        "empty-more": [_sc(f"more-empty-{p}-s{s}", s, p) for p in PRESETS for s in (7, 8, 9)],
    }


def main(out: str, names: list[str]) -> None:
    todo = groups()
    Path(out).mkdir(parents=True, exist_ok=True)
    for g in names or list(todo):
        for sc in todo[g]:
            f = Path(out) / f"{sc.name}.pkl"
            if f.exists():
                continue
            t0 = time.process_time()
            _, outputs = simulate_and_detect(sc)
            keep = {name: {"capture": o.capture, "cloud": o.cloud, "decision": o.decision}
                    for name, o in outputs.items()}
            tmp = f.with_suffix(".tmp")
            tmp.write_bytes(pickle.dumps({"scenario": sc, "outputs": keep}))
            tmp.replace(f)
            for name, o in outputs.items():
                print(f"{sc.name:36s} {name:10s} {o.decision.decision.value:5s} "
                      f"{o.decision.reason[:100]}", flush=True)
            print(f"  ({time.process_time() - t0:.1f} s CPU)", flush=True)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
