"""The floor-disparity check on rendered scenes (docs/decisions/001-calibration-health.md,
section "The floor against the mount").

Each row is one rendered frame of one sensor named ``cam`` (``stereo`` or
``trinocular``), healthy (no rig, a pallet at 5.5 m or 8 m, paper4 at 4 m) or
with the Right camera yawed (a trinocular's Up pitched alike, so its two
pairs still agree) before a pallet at 5.5 m; it records the floor's offset in
each pair and the bumper's decision without the floor check (as main gave it)
and with it, on the same images.

    PYTHONPATH=src python benchmarks/floor_disparity.py --set choice --out /tmp/floor.jsonl
    PYTHONPATH=src python benchmarks/floor_disparity.py --set verify --out /tmp/floor.jsonl
    PYTHONPATH=src python benchmarks/floor_disparity.py --summary /tmp/floor.jsonl
    PYTHONPATH=src python benchmarks/floor_disparity.py --official   # the 12 empty scenes
    PYTHONPATH=src python benchmarks/floor_disparity.py --cost       # ms a frame

Sets: ``choice`` (healthy seeds 3–5, drift seeds 3–4: the gates were chosen
on these) and ``verify`` (healthy seeds 6–8, drift seeds 5–6, looked at only
afterwards). Rows are appended, so an interrupted run resumes.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from unittest import mock

import numpy as np

PRESETS = ("workshop", "corridor", "basement", "open-hall")
RIGS = (None, {"model": "pallet", "distance_m": 5.5}, {"model": "paper4", "distance_m": 4.0},
        {"model": "pallet", "distance_m": 8.0})
ANGLES_DEG = (0.1, 0.2, 0.25, 0.3, 0.5, 1.0, 2.0, -0.2, -0.3, -1.0)
SETS = {"choice": ((3, 4, 5), (3, 4)), "verify": ((6, 7, 8), (5, 6))}


def jobs(which):
    healthy, drift = SETS[which]
    for seed in healthy:
        for preset in PRESETS:
            for kind in ("stereo", "trinocular"):
                for rig in RIGS:
                    yield preset, seed, kind, rig, None
    for seed in drift:
        for preset in PRESETS:
            for a in ANGLES_DEG:
                for kind in ("stereo", "trinocular"):
                    turn = [{"camera": "right", "yaw_deg": a}]
                    if kind == "trinocular":
                        turn.append({"camera": "up", "pitch_deg": a})
                    yield preset, seed, kind, {"model": "pallet", "distance_m": 5.5}, turn


def tag(preset, seed, kind, rig, drift):
    r = "none" if rig is None else f"{rig['model']}{rig['distance_m']:g}"
    d = "ok" if not drift else f"yaw{drift[0]['yaw_deg']:+g}"
    return f"{preset}-s{seed}-{kind}-{r}-{d}"


def scenario(preset, seed, kind, rig, drift):
    from bumperlab.scenario import parse_scenario

    sensor = {"kind": kind, "name": "cam"}
    if drift:
        sensor["miscalibration"] = drift
    return parse_scenario({"version": 1, "name": "floor", "seed": seed,
                           "environment": {"preset": preset},
                           "rig": rig or {"model": "none"}, "sensors": [sensor],
                           "ground_truth": "exact"}, source="benchmark")


def one_row(preset, seed, kind, rig, drift) -> dict:
    from bumperlab.bumper import frame
    from bumperlab.bumper.floor_disparity import floor_disparities
    from bumperlab.pipeline import (STREAM_DETECT, build, capture_all, detect_sensor,
                                    sensor_key, stream)

    sc = scenario(preset, seed, kind, rig, drift)
    out = capture_all(build(sc))["cam"]
    rng = lambda: stream(sc.seed, STREAM_DETECT, sensor_key("cam"))  # noqa: E731
    with mock.patch.object(frame, "floor_disparities", lambda images, **kw: []):
        detect_sensor(out, sc, rng())
    before = out.decision
    detect_sensor(out, sc, rng())
    floors = floor_disparities(out.capture)
    return {"tag": tag(preset, seed, kind, rig, drift), "preset": preset, "seed": seed,
            "kind": kind, "rig": rig, "yaw_deg": drift[0]["yaw_deg"] if drift else 0.0,
            "before": before.decision.value, "before_reason": before.reason,
            "after": out.decision.decision.value, "after_reason": out.decision.reason,
            "pairs": [{"pair": f.pair, "offset_px": f.offset_px, "se_px": f.se_px,
                       "tiles": f.tiles, "inliers": f.inliers, "rows": f.rows,
                       "tolerance_px": f.tolerance_px} for f in floors]}


def judge(row):
    """The row's pairs as FloorDisparity (the current gates), and the decision
    with the check from the one without it (what bumper_decision does)."""
    from bumperlab.bumper.floor_disparity import FloorDisparity, floor_unvouched_reason

    keys = ("pair", "offset_px", "se_px", "tiles", "inliers", "rows", "tolerance_px")
    floors = [FloorDisparity(*(p[k] for k in keys)) for p in row["pairs"]]
    if any(f.fault for f in floors):
        return floors, "stop"
    if row["before"] == "clear" and floor_unvouched_reason(floors):
        return floors, "slow"
    return floors, row["before"]


def run(which, path, only=None):
    path = Path(path)
    done = set()
    if path.exists():
        done = {json.loads(line)["tag"] for line in path.read_text().splitlines() if line}
    for job in jobs(which):
        if tag(*job) in done or (only and only not in tag(*job)):
            continue
        row = one_row(*job)
        row["set"] = which
        with path.open("a") as f:
            f.write(json.dumps(row) + "\n")
        print(row["tag"], row["before"], "->", row["after"], flush=True)


def _cell(row):
    marks = [f"{f.offset_px:+.1f}" + ("!" if f.fault else "" if f.vouches else
                                       "~" if f.judged else "?") for f in row["floors"]]
    letter = {"stop": "S", "slow": "L", "clear": "C"}
    return "/".join(marks) + f" {letter[row['before']]}→{letter[row['after']]}"


def summary(path):
    rows = [json.loads(line) for line in Path(path).read_text().splitlines() if line]
    stale = 0
    for r in rows:
        r["floors"], after = judge(r)
        stale += after != r["after"]
        r["after"] = after
    if stale:
        print(f"({stale} rows were run with other gates; their decisions are judged again)")
    for which in SETS:
        rs = [r for r in rows if r["set"] == which]
        if not rs:
            continue
        healthy = [r for r in rs if r["yaw_deg"] == 0.0]
        print(f"\n## {which}: healthy ({len(healthy)} frames)\n")
        print("| preset | pair | judged | vouch | largest \\|offset\\|, px | largest SE, px "
              "| smallest inlier share | tolerance, px |")
        print("|---|---|---|---|---|---|---|---|")
        for preset in PRESETS:
            for pair in ("Left–Right", "Up–Left"):
                fs = [f for r in healthy if r["preset"] == preset for f in r["floors"]
                      if f.pair == pair]
                if not fs:
                    continue
                j = [f for f in fs if f.judged]
                big = max((abs(f.offset_px) for f in j), default=float("nan"))
                se = max((f.se_px for f in j), default=float("nan"))
                share = min((f.inliers / f.tiles for f in j), default=float("nan"))
                print(f"| {preset} | {pair} | {len(j)}/{len(fs)} | "
                      f"{sum(f.vouches for f in fs)}/{len(fs)} | {big:.2f} | {se:.2f} | "
                      f"{share:.2f} | {fs[0].tolerance_px:.2f} |")
        changed = {}
        for r in healthy:
            changed.setdefault((r["before"], r["after"]), []).append(r["tag"])
        print("\nHealthy decisions, without → with the check:")
        for (b, a), tags in sorted(changed.items()):
            print(f"- {b} → {a}: {len(tags)}" + ("" if a == b else f" ({', '.join(tags)})"))
        drift = [r for r in rs if r["yaw_deg"] != 0.0]
        if not drift:
            continue
        angles = sorted({r["yaw_deg"] for r in drift})
        print(f"\n## {which}: drifted, pallet at 5.5 m (cell: offset per pair, px; "
              "! fault, ~ judged but too near the tolerance to vouch, ? not judged; "
              "decision without → with the check: S stop, L slow, C clear)\n")
        print("| preset | sensor | seed | " + " | ".join(f"{a:+g}°" for a in angles) + " |")
        print("|---|---|---|" + "---|" * len(angles))
        for preset in PRESETS:
            for kind in ("stereo", "trinocular"):
                for seed in SETS[which][1]:
                    cells = []
                    for a in angles:
                        r = [x for x in drift if x["preset"] == preset and x["kind"] == kind
                             and x["seed"] == seed and x["yaw_deg"] == a]
                        cells.append(_cell(r[0]) if r else "")
                    print(f"| {preset} | {kind} | {seed} | " + " | ".join(cells) + " |")
        clear = [r["tag"] for r in drift if r["after"] == "clear"]
        print(f"\nDrifted frames CLEAR with the check: {len(clear)} {clear}; without: "
              f"{sum(r['before'] == 'clear' for r in drift)}")


def official():
    """The 12 empty scenes (4 presets x seeds 0–2, trinocular, default name)."""
    from bumperlab.bumper.floor_disparity import floor_disparities
    from bumperlab.pipeline import simulate_and_detect
    from bumperlab.scenario import parse_scenario

    for preset in ("corridor", "workshop", "basement", "open-hall"):
        for seed in range(3):
            sc = parse_scenario({"version": 1, "name": f"empty-{preset}-{seed}", "seed": seed,
                                 "environment": {"preset": preset}, "rig": {"model": "none"},
                                 "sensors": [{"kind": "trinocular"}], "ground_truth": "exact"},
                                source="benchmark")
            _, outs = simulate_and_detect(sc)
            o = outs["trinocular"]
            fl = floor_disparities(o.capture)
            print(f"| {preset} | {seed} | {o.decision.decision.value} | " + " | ".join(
                f"{f.offset_px:+.2f} ({f.se_px:.2f}, {f.inliers}/{f.tiles}"
                f"{'' if f.judged else ', not judged'})" for f in fl) + " |", flush=True)


def cost(repeats=30):
    """CPU time of the floor check and of the calibration check on one frame each."""
    from bumperlab.bumper.calibration import calibration_faults
    from bumperlab.bumper.floor_disparity import floor_disparities
    from bumperlab.pipeline import build, capture_all
    from bumperlab.stereo.middlebury import single_thread

    for preset, kind in (("workshop", "trinocular"), ("workshop", "stereo"),
                         ("basement", "trinocular")):
        cap = capture_all(build(scenario(preset, 0, kind, RIGS[1], None)))["cam"].capture
        with single_thread():
            for name, f in (("floor", floor_disparities), ("calibration", calibration_faults)):
                f(cap)
                cpu = []
                for _ in range(repeats):
                    t = time.process_time()
                    f(cap)
                    cpu.append(time.process_time() - t)
                print(f"{preset} {kind} pallet 5.5 m, {name}: CPU best {min(cpu) * 1e3:.2f} ms, "
                      f"median {np.median(cpu) * 1e3:.2f} ms (single thread)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--set", choices=tuple(SETS))
    ap.add_argument("--out")
    ap.add_argument("--summary")
    ap.add_argument("--official", action="store_true")
    ap.add_argument("--cost", action="store_true")
    ap.add_argument("--only", help="run only the jobs whose tag holds this")
    a = ap.parse_args()
    if a.summary:
        summary(a.summary)
    elif a.official:
        official()
    elif a.cost:
        cost()
    else:
        run(a.set, a.out, a.only)


if __name__ == "__main__":
    main()
