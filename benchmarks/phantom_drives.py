"""Issue 15's "phantoms gone" check: drives toward the paper4 rig, temporal vs single frame.

Drives at 1.0 m/s toward the rig 8 m ahead (trinocular, 15 Hz, ``until:
stop``) in every environment preset, three seeds each (31–33; no parameter
was chosen on them). Per drive: from the third frame on (the rig is within the
trinocular's 10 m from the start), the share of frames whose nearest obstacle
lies within 0.3 m of the true nearest rig surface, for the temporal bumper
(``nearest_obstacle_m``) and for the single frame (``nearest_obstacle_raw_m``);
the first STOP's nearest obstacle and truth; stop position and contact.

    PYTHONPATH=src python benchmarks/phantom_drives.py --out /tmp/phantoms.jsonl [--jobs 2]
    PYTHONPATH=src python benchmarks/phantom_drives.py --summary /tmp/phantoms.jsonl
"""

from __future__ import annotations

import argparse
import json
from multiprocessing import Pool
from pathlib import Path

PRESETS = ("corridor", "workshop", "basement", "open-hall", "warehouse")
SEEDS = (31, 32, 33)
TOLERANCE_M = 0.3


def scenario(preset: str, seed: int) -> dict:
    return {"version": 1, "name": f"phantoms-{preset}-{seed}", "seed": seed,
            "environment": {"preset": preset}, "rig": {"model": "paper4", "distance_m": 8.0},
            "sensors": [{"kind": "trinocular", "name": "trino"}], "ground_truth": "exact",
            "motion": {"speed_mps": 1.0, "until": "stop", "duration_s": 12.0,
                       "frame_rate_hz": 15}}


def within(frames, key: str) -> tuple[int, int]:
    ok = [f[key] is not None and f["truth_nearest_m"] is not None
          and abs(f[key] - f["truth_nearest_m"]) <= TOLERANCE_M for f in frames]
    return sum(ok), len(ok)


def one(args) -> dict:
    from bumperlab.drive import loop
    from bumperlab.scenario import parse_scenario

    preset, seed = args
    doc = loop.drive(parse_scenario(scenario(preset, seed), "phantoms")).document
    frames = doc["frames"][2:]
    stop = next((f for f in doc["frames"] if f["decision"] == "stop"), None)
    return {"preset": preset, "seed": seed, "frames": len(frames),
            "temporal": within(frames, "nearest_obstacle_m"),
            "single": within(frames, "nearest_obstacle_raw_m"),
            "first_stop": None if stop is None else {
                "t_s": stop["t_s"], "nearest_m": stop["nearest_obstacle_m"],
                "raw_m": stop["nearest_obstacle_raw_m"], "truth_m": stop["truth_nearest_m"]},
            "result": doc["result"]}


def summary(path: Path) -> None:
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    print("| environment | drives | temporal within 0.3 m | single frame | first STOP for the rig | contact |")
    print("|---|---|---|---|---|---|")
    for preset in PRESETS:
        rs = [r for r in rows if r["preset"] == preset]
        if not rs:
            continue
        t = [sum(r["temporal"][i] for r in rs) for i in (0, 1)]
        s = [sum(r["single"][i] for r in rs) for i in (0, 1)]
        rig = sum(r["first_stop"] is not None and r["first_stop"]["nearest_m"] is not None
                  and abs(r["first_stop"]["nearest_m"] - r["first_stop"]["truth_m"]) <= 0.5
                  for r in rs)
        contact = sum(r["result"]["contact"] for r in rs)
        print(f"| {preset} | {len(rs)} | {t[0]}/{t[1]} ({t[0] / max(t[1], 1):.0%}) | "
              f"{s[0]}/{s[1]} ({s[0] / max(s[1], 1):.0%}) | {rig} of {len(rs)} | {contact} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--summary", type=Path)
    a = ap.parse_args()
    if a.summary:
        summary(a.summary)
        return
    done = set()
    if a.out.exists():
        done = {(r["preset"], r["seed"]) for r in map(json.loads, a.out.read_text().splitlines())}
    todo = [(p, s) for p in PRESETS for s in SEEDS if (p, s) not in done]
    with Pool(a.jobs) as pool:
        for row in pool.imap_unordered(one, todo):
            with a.out.open("a") as f:
                f.write(json.dumps(row) + "\n")
            print(row["preset"], row["seed"], row["temporal"], row["single"], flush=True)


if __name__ == "__main__":
    main()
