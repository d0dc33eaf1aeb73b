"""Calibration drift sweep: from which drift the calibration-health check fires,
and from which the trinocular rates fall (docs/decisions/001-calibration-health.md).

Each row is one ``bumperlab run`` (``pipeline.evaluate``) of the paper4 rig
with a trinocular sensor whose Right camera is pitched or rolled, or whose Up
camera is yawed, by ``angle_deg``; it records the mean TPR over items A–F, the
points, the bumper's decision and reason, the decision the bumper would give
without the calibration check, and the check's measured offsets.

    PYTHONPATH=src python benchmarks/calibration_health.py --out /tmp/calib.jsonl --images /tmp/img
    PYTHONPATH=src python benchmarks/calibration_health.py --summary /tmp/calib.jsonl
    # after a change of the check only: judge the kept images again
    PYTHONPATH=src python benchmarks/calibration_health.py --healthy   # healthy margins
    PYTHONPATH=src python benchmarks/calibration_health.py --near      # near content
    PYTHONPATH=src python benchmarks/calibration_health.py --agreement # disparity agreement
    PYTHONPATH=src python benchmarks/calibration_health.py --out /tmp/calib.jsonl --images /tmp/img --rejudge

Scenes: ``choice`` (the threshold was chosen on these) and ``verify`` (looked
at only afterwards). Rows are appended as JSON lines, so an interrupted sweep
resumes where it stopped.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from unittest import mock

import numpy as np

#: (set, preset, distance_m, seed)
SCENES = [("choice", "workshop", 3.0, 0), ("choice", "workshop", 4.0, 0),
          ("choice", "workshop", 5.0, 0),
          ("verify", "basement", 4.0, 1), ("verify", "open-hall", 5.0, 2),
          ("verify", "corridor", 3.0, 1)]
#: (camera, angle key)
DRIFTS = [("right", "pitch_deg"), ("right", "roll_deg"), ("up", "yaw_deg")]
ANGLES_DEG = [0.025, 0.05, 0.075, 0.1, 0.15, 0.2, 0.3, 0.45, 0.6]
ITEMS = "ABCDEF"
#: Where to keep each row's images (``--images``); None: not kept.
IMAGES_DIR = None


def scenario(preset, distance_m, seed, camera=None, key=None, angle=0.0):
    from bumperlab.scenario import parse_scenario

    sensor = {"kind": "trinocular", "name": "trino"}
    if camera is not None:
        sensor["miscalibration"] = [{"camera": camera, key: angle}]
    return parse_scenario({"version": 1, "name": f"{preset}-{distance_m:g}m", "seed": seed,
                           "environment": {"preset": preset},
                           "rig": {"model": "paper4", "distance_m": distance_m},
                           "sensors": [sensor], "ground_truth": "exact"})


def one_row(preset, distance_m, seed, camera=None, key=None, angle=0.0) -> dict:
    from bumperlab import pipeline
    from bumperlab.bumper import image_checks
    from bumperlab.bumper.calibration import epipolar_offsets

    sc = scenario(preset, distance_m, seed, camera, key, angle)
    # the sensor's rates and the decision without the calibration check (as
    # the code was before it): a fault empties the obstacle cloud the
    # evaluation rates, so the rates are measured with the check off
    with mock.patch.object(image_checks, "calibration_faults", lambda images: []):
        results, _sim, outputs = pipeline.evaluate(sc)
    out = outputs["trino"]
    if IMAGES_DIR is not None:            # for re-judging without rendering again
        tag = _tag(preset, distance_m, seed, camera, key, angle)
        np.savez_compressed(IMAGES_DIR / f"{tag}.npz",
                            **{k: v.image for k, v in out.capture.images.items()})
    entry = results["sensors"]["trino"]
    tprs = [entry["objects"][k]["tpr"] for k in ITEMS if k in entry["objects"]]
    tprs = [t for t in tprs if t is not None]
    without = entry["bumper"]
    # with the check: the bumper's image checks (image_checks.frame_image_faults)
    # come before any processing; a fault is STOP, else the decision is as above
    faults = image_checks.frame_image_faults(out.capture)
    decision = ("stop", "sensor fault: " + faults[0]) if faults else (without["decision"],
                                                                       without["reason"])
    return {"preset": preset, "distance_m": distance_m, "seed": seed,
            "camera": camera, "key": key, "angle_deg": angle,
            "points": entry["points"], "mean_tpr": float(np.mean(tprs)) if tprs else None,
            "decision": decision[0], "reason": decision[1],
            "decision_without_check": without["decision"],
            "reason_without_check": without["reason"],
            "offsets": {po.pair: {"strips_px": po.strip_px, "line_px": po.line_px,
                                  "offset_px": po.offset_px,
                                  "matches": po.matches, "corners": po.corners}
                        for po in epipolar_offsets(out.capture)}}


def _tag(preset, distance_m, seed, camera, key, angle) -> str:
    return f"{preset}-{distance_m:g}-{seed}-{camera}-{key}-{angle:g}"


def rejudge(path: Path, images: Path) -> None:
    """Judge each row's kept images again with the check as it is now
    (rates and the decision without the check do not depend on it)."""
    from bumperlab.bumper import image_checks
    from bumperlab.bumper.calibration import epipolar_offsets
    from bumperlab.geometry import PinholeCamera
    from bumperlab.sensors.base import CameraImage, StereoCapture

    cam = PinholeCamera.from_focal(640, 480, 500.0)    # the default trinocular camera
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    for r in rows:
        z = np.load(images / (_tag(r["preset"], r["distance_m"], r["seed"], r["camera"],
                                   r["key"], r["angle_deg"]) + ".npz"))
        cap = StereoCapture({k: CameraImage(z[k], cam, np.eye(4)) for k in z.files}, 0.2, 0.2)
        faults = image_checks.frame_image_faults(cap)
        r["decision"], r["reason"] = (("stop", "sensor fault: " + faults[0]) if faults else
                                      (r["decision_without_check"], r["reason_without_check"]))
        r["offsets"] = {po.pair: {"strips_px": po.strip_px, "line_px": po.line_px,
                                  "offset_px": po.offset_px, "matches": po.matches,
                                  "corners": po.corners} for po in epipolar_offsets(cap)}
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))


def sweep(path: Path) -> None:
    done = set()
    if path.exists():
        for line in path.read_text().splitlines():
            r = json.loads(line)
            done.add((r["preset"], r["distance_m"], r["seed"], r["camera"], r["key"],
                      r["angle_deg"]))
    jobs = []
    for _set, preset, dist, seed in SCENES:
        jobs.append((preset, dist, seed, None, None, 0.0))
        jobs += [(preset, dist, seed, cam, key, a) for cam, key in DRIFTS for a in ANGLES_DEG]
    with path.open("a") as f:
        for job in jobs:
            if job in done:
                continue
            row = one_row(*job)
            f.write(json.dumps(row) + "\n")
            f.flush()
            print(job, row["mean_tpr"], row["decision"], row["decision_without_check"],
                  {k: round(v["offset_px"], 2) for k, v in row["offsets"].items()}, flush=True)


def summary(path: Path) -> None:
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    sets = {(p, d, s): name for name, p, d, s in SCENES}
    print("Cells: mean TPR over A–F, decision with / without the check (S, L = slow, C), "
          "the check's offset of the drifted pair, px.")
    print()
    print("| set | scene | drift | " + " | ".join(f"{a:g}°" for a in [0.0] + ANGLES_DEG) + " |")
    print("|---|---|---|" + "---|" * (len(ANGLES_DEG) + 1))
    for (p, d, s), name in sets.items():
        base = [r for r in rows if (r["preset"], r["distance_m"], r["seed"]) == (p, d, s)]
        zero = next((r for r in base if r["camera"] is None), None)
        for cam, key in DRIFTS:
            cells = []
            for a in [0.0] + ANGLES_DEG:
                r = zero if a == 0.0 else next(
                    (r for r in base if r["camera"] == cam and r["key"] == key
                     and r["angle_deg"] == a), None)
                if r is None:
                    cells.append("–")
                    continue
                pair = "Left–Right" if cam == "right" else "Up–Left"
                off = r["offsets"].get(pair, {}).get("offset_px", float("nan"))
                tpr = "n/a" if r["mean_tpr"] is None else f"{r['mean_tpr']:.2f}"
                abbr = {"stop": "S", "slow": "L", "clear": "C"}
                dec = abbr[r["decision"]] + "/" + abbr[r["decision_without_check"]]
                cells.append(f"{tpr} {dec} {off:+.1f}")
            print(f"| {name} | {p} {d:g} m s{s} | {cam} {key[:-4]} | " + " | ".join(cells) + " |")
    print()
    print("| set | scene | drift | check fires from | mean TPR < 0.8 from | CLEAR with check "
          "| CLEAR without check | healthy offset (0°) |")
    print("|---|---|---|---|---|---|---|---|")
    for (p, d, s), name in sets.items():
        base = [r for r in rows if (r["preset"], r["distance_m"], r["seed"]) == (p, d, s)]
        zero = next((r for r in base if r["camera"] is None), None)
        for cam, key in DRIFTS:
            drift = sorted((r for r in base if r["camera"] == cam and r["key"] == key),
                           key=lambda r: r["angle_deg"])
            fires = next((r["angle_deg"] for r in drift if r["reason"].startswith(
                "sensor fault: implausible: " + ("Left–Right" if cam == "right" else "Up–Left"))),
                None)
            falls = next((r["angle_deg"] for r in drift
                          if r["mean_tpr"] is not None and r["mean_tpr"] < 0.8), None)
            clear = [r["angle_deg"] for r in drift if r["decision"] == "clear"]
            clear0 = [r["angle_deg"] for r in drift if r["decision_without_check"] == "clear"]
            pair = "Left–Right" if cam == "right" else "Up–Left"
            h = "–" if zero is None else f"{zero['offsets'][pair]['offset_px']:+.2f} px"
            fmt = lambda a: "never" if a is None else f"{a:g}°"  # noqa: E731
            print(f"| {name} | {p} {d:g} m s{s} | {cam} {key[:-4]} | {fmt(fires)} | {fmt(falls)} "
                  f"| {', '.join(f'{a:g}°' for a in clear) or 'none'} "
                  f"| {', '.join(f'{a:g}°' for a in clear0) or 'none'} | {h} |")


def healthy_scenarios() -> list:
    """(set, scenario): the demo's 9 scenes and the 12 empty scenes (the check's
    values were chosen looking at these), then 16 scenes of other seeds,
    empty and with the rig at 6 m, that no choice looked at."""
    from bumperlab.campaign.demo import demo_scenarios
    from bumperlab.scenario import parse_scenario

    def one(preset, seed, model, dist=5.0):
        return parse_scenario({"version": 1, "name": f"{preset}-{model}-s{seed}", "seed": seed,
                               "environment": {"preset": preset},
                               "rig": {"model": model, "distance_m": dist},
                               "sensors": [{"kind": "trinocular"}]})

    presets = ("corridor", "workshop", "basement", "open-hall")
    out = [("demo", s) for s in demo_scenarios()]
    out += [("empty", one(p, seed, "none")) for p in presets for seed in (0, 1, 2)]
    out += [("unseen", one(p, seed, model, 6.0)) for p in presets for seed in (3, 4)
            for model in ("none", "paper4")]
    return out


def near_scenarios() -> list:
    """(set, scenario): healthy rigs with near content, 0.6–1 m ahead or a frame
    0.7 m ahead and 0.6 m beside the path (disparities of 100–167 px, beyond
    LK's pyramid); ``GUIDED_LK_LEVELS`` was chosen on the first one."""
    from bumperlab.scenario import parse_scenario

    def one(preset, seed, model, dist, lateral=0.0):
        return parse_scenario({"version": 1, "name": f"{preset}-{model}-{dist:g}m-s{seed}",
                               "seed": seed, "environment": {"preset": preset},
                               "rig": {"model": model, "distance_m": dist, "lateral_m": lateral},
                               "sensors": [{"kind": "trinocular"}]})

    return [("near", one(*a)) for a in (("workshop", 0, "paper3", 0.6),
                                          ("corridor", 0, "paper3", 0.6),
                                          ("basement", 0, "paper3", 0.6),
                                          ("workshop", 0, "paper3", 1.0),
                                          ("open-hall", 1, "paper3", 1.0),
                                          ("workshop", 0, "paper4", 0.7, 0.6))]


def healthy(scenarios=None) -> None:
    """Per healthy scene: the check's largest offset and the largest share of
    salt-and-pepper pixels of its camera images (same images as ``bumperlab run``)."""
    from bumperlab import pipeline
    from bumperlab.bumper import image_checks
    from bumperlab.bumper.calibration import MAX_EPIPOLAR_OFFSET_PX, epipolar_offsets
    from bumperlab.bumper.image_checks import MAX_IMPULSE_FRACTION, impulse_fraction

    print("| set | scene | largest offset, px | largest median offset magnitude, px "
          "| smallest share found | faults | largest salt-and-pepper share |")
    print("|---|---|---|---|---|---|---|")
    worst: dict = {}
    for name, sc in scenarios or healthy_scenarios():
        sim = pipeline.build(sc)
        rngs = pipeline._sensor_rngs(sim)
        for sname, sensor in sim.sensors.items():
            if sensor.kind != "trinocular":
                continue
            cap = sensor.capture(sim.scene, rngs[sname])
            pos = epipolar_offsets(cap)
            offs = [abs(po.offset_px) for po in pos if np.isfinite(po.offset_px)]
            off = max(offs, default=float("nan"))
            med = max((getattr(po, "median_abs_px", float("nan")) for po in pos),
                      default=float("nan"))
            found = min((po.matches / po.corners for po in pos if po.corners), default=1.0)
            share = max(impulse_fraction(c.image) for c in cap.images.values())
            faults = image_checks.frame_image_faults(cap)
            w = worst.setdefault(name, [0.0, 0.0, 0, 0.0, 1.0])
            w[0], w[1], w[2] = max(w[0], off), max(w[1], share), w[2] + bool(faults)
            w[3], w[4] = np.nanmax([w[3], med]), min(w[4], found)
            print(f"| {name} | {sc.name} | {off:.2f} | {med:.2f} | {found:.0%} | {len(faults)} "
                  f"| {share:.4%} |", flush=True)
    for name, (off, share, n, med, found) in worst.items():
        print(f"{name}: largest offset {off:.2f} px (threshold {MAX_EPIPOLAR_OFFSET_PX} px, "
              f"margin x{MAX_EPIPOLAR_OFFSET_PX / off:.1f}); largest median offset magnitude {med:.2f} px; "
              f"smallest share of corners found {found:.0%}; largest salt-and-pepper share "
              f"{share:.4%} (threshold {MAX_IMPULSE_FRACTION:.2%}); frames with an image "
              f"fault: {n}")


def agreement_drifts() -> list:
    """(set, scenario): epipolar-preserving drifts (Right's yaw, Up's pitch)
    of ±0.3° and 0.1°, alone, and both at 0.3° (unseen by design)."""
    from bumperlab.scenario import parse_scenario

    def one(preset, model, dist, seed, mis):
        tag = "+".join(f"{m['camera']}-{k}{v:+g}" for m in mis for k, v in m.items()
                       if k != "camera")
        return ("drift", parse_scenario({
            "version": 1, "name": f"{preset}-{dist:g}m-{tag}", "seed": seed,
            "environment": {"preset": preset}, "rig": {"model": model, "distance_m": dist},
            "sensors": [{"kind": "trinocular", "name": "trino", "miscalibration": mis}],
            "ground_truth": "exact"}))

    out = []
    for scene in (("workshop", "paper4", 4.0, 0), ("basement", "pallet", 6.0, 1)):
        for cam, key in (("right", "yaw_deg"), ("up", "pitch_deg")):
            out += [one(*scene, [{"camera": cam, key: a}]) for a in (0.3, -0.3, 0.1)]
    out.append(one("basement", "pallet", 6.0, 1,
                   [{"camera": "right", "yaw_deg": 0.3}, {"camera": "up", "pitch_deg": 0.3}]))
    return out


def agreement() -> None:
    """Per scene: the disparity disagreement of Left–Right and Up–Left (median,
    standard error, corners matched in both), healthy scenes then drifts."""
    from bumperlab import pipeline
    from bumperlab.bumper.calibration import epipolar_offsets
    from bumperlab.bumper.disparity_agreement import disparity_disagreement

    print("| set | scene | disagreement, px | standard error, px | corners in both |")
    print("|---|---|---|---|---|")
    for name, sc in healthy_scenarios() + near_scenarios() + agreement_drifts():
        sim = pipeline.build(sc)
        rngs = pipeline._sensor_rngs(sim)
        for sname, sensor in sim.sensors.items():
            if sensor.kind != "trinocular":
                continue
            lr, ul = epipolar_offsets(sensor.capture(sim.scene, rngs[sname]))
            med, se, n = disparity_disagreement(lr.along_px, ul.along_px, lr.fb_px, ul.fb_px)
            print(f"| {name} | {sc.name} | {med:+.2f} | {se:.2f} | {n} |", flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, help="append the sweep's rows to this JSON-lines file")
    ap.add_argument("--summary", type=Path, help="print the table of a sweep's rows")
    ap.add_argument("--images", type=Path, help="keep each row's camera images here (.npz)")
    ap.add_argument("--healthy", action="store_true",
                    help="the check on the healthy scenes (demo, empty, unseen seeds)")
    ap.add_argument("--near", action="store_true",
                    help="the check on healthy rigs with near content (0.6–1 m)")
    ap.add_argument("--rejudge", action="store_true",
                    help="judge the rows of --out again from the images of --images")
    ap.add_argument("--agreement", action="store_true",
                    help="the disparity agreement on healthy and drifted scenes")
    args = ap.parse_args()
    if args.images:
        args.images.mkdir(parents=True, exist_ok=True)
        IMAGES_DIR = args.images
    if args.out and args.rejudge:
        rejudge(args.out, args.images)
    elif args.out:
        sweep(args.out)
    if args.summary:
        summary(args.summary)
    if args.healthy:
        healthy()
    if args.near:
        healthy(near_scenarios())
    if args.agreement:
        agreement()
