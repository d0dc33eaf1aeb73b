"""How much edge each rig item shows the trinocular's Left camera (issue 14).

For every job of a campaign file, renders the trinocular's images as a run
does (same seed and streams), labels the Left image's pixels by the rig item
their centre ray hits (the evaluator's lookup: this script is analysis, not
a sensor), and measures per item A–F:

- ``contrast_dn``: |median of the item's pixels − median of a 3 px ring of
  background around it|, 8-bit DN;
- ``grad_p90``: the 90th percentile, over the item's outline, of the largest
  Sobel L2 gradient within 1 px of it, on the image smoothed as ``edge_map``
  smooths it (what Canny thresholds; defaults 50 / 145);
- ``share_high`` / ``share_low``: share of the outline with such a gradient
  ≥ ``canny_high`` / ≥ ``canny_low``;
- ``noise_dn``: the image's noise σ (Immerkær's Laplacian estimate), DN;

and, with ``--store``, the item's TPR from that campaign's job file.

    PYTHONPATH=src python benchmarks/item_contrast.py examples/campaigns/tuning.yaml \
        --out /tmp/contrast.jsonl [--store DIR] [--limit N]
    PYTHONPATH=src python benchmarks/item_contrast.py --summary /tmp/contrast.jsonl

Use it on a tuning campaign only (README, "Which scenes chose what").
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np

ITEMS = "ABCDEF"


def noise_sigma(image: np.ndarray) -> float:
    """Immerkær's fast noise estimate of an image, DN (J. Immerkær, CVIU 1996)."""
    k = np.array([[1, -2, 1], [-2, 4, -2], [1, -2, 1]], np.float64)
    conv = cv2.filter2D(image.astype(np.float64), -1, k, borderType=cv2.BORDER_REFLECT)
    h, w = image.shape
    return float(np.sqrt(np.pi / 2) * np.abs(conv[1:-1, 1:-1]).sum() / (6 * (w - 2) * (h - 2)))


def left_owners(sim, sensor) -> np.ndarray:
    """(h, w) owner name of each Left pixel's centre ray (analysis only)."""
    from bumperlab.sensors.camera import camera_rays

    T = sensor.true_poses["left"]
    cam = sensor.camera
    dirs = camera_rays(cam, T[:3, :3], 1)
    origins = np.broadcast_to(T[:3, 3], dirs.shape)
    _, owner = sim.scene.cast_owner(np.ascontiguousarray(origins), dirs)
    return owner.reshape(cam.height, cam.width)


def measure(image: np.ndarray, owners: np.ndarray, *, canny_low=50.0, canny_high=145.0) -> dict:
    from bumperlab.stereo.edges import EDGE_DEFAULTS, smooth, sobel_gradients

    img = smooth(image, EDGE_DEFAULTS["smoothing_sigma"])
    gx, gy = sobel_gradients(img)
    grad = np.hypot(gx.astype(np.float64), gy.astype(np.float64))
    grad_near = cv2.dilate(grad, np.ones((3, 3), np.uint8))
    out = {"noise_dn": round(noise_sigma(image), 3)}
    background = ~np.isin(owners, list(ITEMS) + ["G", "H", "I", "J", "frame", "mount",
                                                 "reflector"])
    for item in ITEMS:
        mask = (owners == item).astype(np.uint8)
        n = int(mask.sum())
        if n == 0:
            continue
        outline = (mask - cv2.erode(mask, np.ones((3, 3), np.uint8))) > 0
        ring = (cv2.dilate(mask, np.ones((7, 7), np.uint8)) > 0) & background
        g = grad_near[outline]
        row = {"pixels": n,
               "contrast_dn": (round(float(abs(np.median(image[mask > 0]) - np.median(image[ring]))), 2)
                               if ring.any() else None),
               "grad_p90": round(float(np.percentile(g, 90)), 1),
               "share_high": round(float(np.mean(g >= canny_high)), 3),
               "share_low": round(float(np.mean(g >= canny_low)), 3)}
        out[item] = row
    return out


def tprs(store: Path, job_id: str) -> dict:
    import pyarrow.parquet as pq

    path = store / "jobs" / f"{job_id}.parquet"
    if not path.exists():
        return {}
    return {r["item"]: r["tpr"] for r in pq.read_table(path).to_pylist()
            if r["sensor"] == "trinocular" and r["item"] in ITEMS}


def run(campaign_file: str, out: Path, store: Path | None, limit: int | None) -> None:
    from bumperlab.campaign.spec import load_campaign
    from bumperlab.pipeline import _sensor_rngs, build

    done = {json.loads(line)["job_id"] for line in out.read_text().splitlines()} if out.exists() else set()
    _, jobs = load_campaign(campaign_file)
    for job in jobs[:limit]:
        if job.job_id in done:
            continue
        sim = build(job.scenario)
        name, sensor = next((n, s) for n, s in sim.sensors.items()
                            if type(s).__name__ == "TrinocularCamera")
        cap = sensor.capture(sim.scene, _sensor_rngs(sim)[name])
        row = {"job_id": job.job_id, **{k: v for k, v in job.params.items()},
               "shutter": cap.shutter, "gain": cap.gain,
               **measure(cap.images["left"].image, left_owners(sim, sensor))}
        if store is not None:
            row["tpr"] = tprs(store, job.job_id)
        with out.open("a") as f:
            f.write(json.dumps(row) + "\n")
        print(job.job_id, {i: row.get(i, {}).get("share_high") for i in ITEMS}, flush=True)


def summary(path: Path) -> None:
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    print(f"{len(rows)} jobs; noise σ median {np.median([r['noise_dn'] for r in rows]):.2f} DN")
    print("| surface | item | jobs | contrast DN (median) | grad p90 (median) | outline ≥ high | outline ≥ low | mean TPR |")
    print("|---|---|---|---|---|---|---|---|")
    for surface in ("black", "grey"):
        for item in ITEMS:
            rs = [r for r in rows if r.get("rig.surface") == surface and item in r]
            if not rs:
                continue
            t = [r["tpr"][item] for r in rs if r.get("tpr", {}).get(item) is not None]
            c = [r[item]["contrast_dn"] for r in rs if r[item]["contrast_dn"] is not None]
            print(f"| {surface} | {item} | {len(rs)} | {np.median(c):.1f} | "
                  f"{np.median([r[item]['grad_p90'] for r in rs]):.0f} | "
                  f"{np.mean([r[item]['share_high'] for r in rs]):.2f} | "
                  f"{np.mean([r[item]['share_low'] for r in rs]):.2f} | "
                  f"{(np.mean(t) if t else float('nan')):.2f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("campaign", nargs="?")
    ap.add_argument("--out", type=Path)
    ap.add_argument("--store", type=Path)
    ap.add_argument("--limit", type=int)
    ap.add_argument("--summary", type=Path)
    a = ap.parse_args()
    if a.summary:
        summary(a.summary)
    else:
        run(a.campaign, a.out, a.store, a.limit)


if __name__ == "__main__":
    main()
