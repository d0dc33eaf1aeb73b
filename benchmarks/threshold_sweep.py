"""Canny thresholds fixed or relative to the image noise, on one campaign's jobs (issue 14).

Each job's images are rendered once (as a run renders them: same seed and
streams); then, for every setting, the trinocular matcher, the bumper and the
evaluation run on those images. Settings: ``fixed`` (50 / 145, today's) and
``k<K>``: ``canny_high = K · σ_g``, ``canny_low = 0.345 · canny_high`` (today's
ratio), σ_g the noise σ of the gradient Canny thresholds — the Left image's
noise (Immerkær's estimate) times the noise gain of the smoothing and Sobel
filters (measured on white noise). One JSON row per job and setting.

    PYTHONPATH=src python benchmarks/threshold_sweep.py examples/campaigns/tuning.yaml \
        --set sensors.0.auto_exposure=true --k 4 5 6 --out /tmp/sweep.jsonl
    PYTHONPATH=src python benchmarks/threshold_sweep.py --summary /tmp/sweep.jsonl

Choose on a tuning campaign only (README, "Which scenes chose what").
"""

from __future__ import annotations

import argparse
import functools
import json
from pathlib import Path
from unittest import mock

import numpy as np
from item_contrast import noise_sigma as immerkaer_sigma   # benchmarks/, beside this script

ITEMS = "ABCDEF"
LOW_RATIO = 50.0 / 145.0


@functools.lru_cache(maxsize=1)
def gradient_noise_gain() -> float:
    """σ of one Sobel component after the edge map's smoothing, per unit image noise σ."""
    from bumperlab.stereo.edges import EDGE_DEFAULTS, smooth, sobel_gradients

    noise = np.random.default_rng(0).normal(128, 10, (480, 640)).clip(0, 255).astype(np.uint8)
    gx, _ = sobel_gradients(smooth(noise, EDGE_DEFAULTS["smoothing_sigma"]))
    return float(np.std(gx[5:-5, 5:-5])) / immerkaer_sigma(noise)


def thresholds(setting: str, left: np.ndarray) -> dict:
    if setting == "fixed":
        return {}
    high = float(setting[1:]) * immerkaer_sigma(left) * gradient_noise_gain()
    return {"canny_low": LOW_RATIO * high, "canny_high": high}


def _set(doc: dict, dotted: str, value) -> None:
    keys = dotted.split(".")
    for k in keys[:-1]:
        doc = doc[int(k)] if isinstance(doc, list) else doc.setdefault(k, {})
    doc[keys[-1]] = value


def run(campaign_file: str, out: Path, settings: list[str], overrides: list[str],
        limit: int | None) -> None:
    import yaml

    from bumperlab import pipeline
    from bumperlab.campaign.spec import load_campaign
    from bumperlab.scenario import parse_scenario
    from bumperlab.stereo import methods

    done = set()
    if out.exists():
        done = {(r["job_id"], r["setting"]) for r in map(json.loads, out.read_text().splitlines())}
    _, jobs = load_campaign(campaign_file)
    match = methods.match_capture
    for job in jobs[:limit]:
        doc = json.loads(json.dumps(job.document))
        for o in overrides:
            key, _, value = o.partition("=")
            _set(doc, key, yaml.safe_load(value))
        scenario = parse_scenario(doc)
        todo = [s for s in settings if (job.job_id, s) not in done]
        if not todo:
            continue
        sim = pipeline.build(scenario)
        captures = {n: o.capture for n, o in pipeline.capture_all(sim).items()}

        def cached(sim_, progress=None):
            return {n: pipeline.SensorOutput(sim_.sensors[n], c) for n, c in captures.items()}

        for setting in todo:
            def with_thresholds(capture, **kw):
                opts = {**(kw.pop("options", None) or {}),
                        **thresholds(setting, capture.images["left"].image)}
                return match(capture, options=opts, **kw)

            with (mock.patch.object(pipeline, "capture_all", cached),
                  mock.patch.object(methods, "match_capture", with_thresholds)):
                results, _, outputs = pipeline.evaluate(scenario)
            name = next(n for n, o in outputs.items() if o.sensor.kind == "trinocular")
            entry = results["sensors"][name]
            row = {"job_id": job.job_id, "setting": setting, **job.params,
                   "sigma_dn": round(immerkaer_sigma(captures[name].images["left"].image), 3),
                   "points": entry["points"], "decision": entry["bumper"]["decision"],
                   "nearest_m": entry["bumper"]["nearest_obstacle_m"],
                   "tpr": {i: o["tpr"] for i, o in entry["objects"].items()},
                   "fpr": {i: o["fpr"] for i, o in entry["objects"].items()}}
            with out.open("a") as f:
                f.write(json.dumps(row) + "\n")
            print(job.job_id, setting, row["decision"],
                  {i: round(v, 2) for i, v in row["tpr"].items() if i in ITEMS and v is not None},
                  flush=True)


def summary(path: Path) -> None:
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    settings = sorted({r["setting"] for r in rows}, key=lambda s: (s != "fixed", s))
    jobs = set.intersection(*({r["job_id"] for r in rows if r["setting"] == s} for s in settings))
    print(f"{len(jobs)} jobs with every setting")
    for surface in sorted({r.get("rig.surface") for r in rows} - {None}) or [None]:
        print(f"\n### {surface or 'empty scenes'}\n")
        print("| setting | " + " | ".join(f"TPR {i}" for i in ITEMS) + " | mean FPR | STOP | points |")
        print("|---" * (len(ITEMS) + 4) + "|")
        for s in settings:
            rs = [r for r in rows if r["setting"] == s and r["job_id"] in jobs
                  and r.get("rig.surface") == surface]
            tpr = [np.nanmean([r["tpr"].get(i) if r["tpr"].get(i) is not None else np.nan
                               for r in rs]) if rs else np.nan for i in ITEMS]
            fpr = [v for r in rs for i, v in r["fpr"].items() if i in ITEMS and v is not None]
            stops = sum(r["decision"] == "stop" for r in rs)
            print(f"| {s} | " + " | ".join(f"{t:.2f}" for t in tpr)
                  + f" | {np.mean(fpr) if fpr else float('nan'):.3f} | {stops}/{len(rs)} | "
                  f"{np.median([r['points'] for r in rs]) if rs else 0:.0f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("campaign", nargs="?")
    ap.add_argument("--out", type=Path)
    ap.add_argument("--k", type=float, nargs="*", default=[4.0, 5.0, 6.0])
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--limit", type=int)
    ap.add_argument("--summary", type=Path)
    a = ap.parse_args()
    if a.summary:
        summary(a.summary)
    else:
        run(a.campaign, a.out, ["fixed"] + [f"k{k:g}" for k in a.k], a.overrides, a.limit)


if __name__ == "__main__":
    main()
