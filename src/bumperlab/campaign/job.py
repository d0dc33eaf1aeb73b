"""One campaign job on a worker: evaluate its scenario, return its rows.

The worker only computes; the client writes the store, so workers on other
machines need no shared file system.
"""

from __future__ import annotations

import time
import traceback

import numpy as np

#: Width of a job's thumbnails, px (JPEG; the report shows the worst jobs').
THUMB_WIDTH = 240
THUMB_QUALITY = 80


def _jpeg(image: np.ndarray) -> bytes:
    import cv2

    h, w = image.shape[:2]
    small = cv2.resize(image, (THUMB_WIDTH, max(1, round(h * THUMB_WIDTH / w))),
                       interpolation=cv2.INTER_AREA)
    ok, buf = cv2.imencode(".jpg", small, [cv2.IMWRITE_JPEG_QUALITY, THUMB_QUALITY])
    return buf.tobytes()


def thumbnails(outputs: dict) -> dict[str, bytes]:
    """A small JPEG per camera-like sensor: the Left image, or the depth map.

    Parameters
    ----------
    outputs : dict
        Sensor name → :class:`~bumperlab.pipeline.SensorOutput`.

    Returns
    -------
    dict of str to bytes
        ``<n>.jpg`` (n the sensor's position) → JPEG, :data:`THUMB_WIDTH` px wide;
        a planar lidar has none.
    """
    from bumperlab.campaign.artifacts import colourised
    from bumperlab.sensors.base import DepthCapture, StereoCapture

    out = {}
    for n, (name, o) in enumerate(outputs.items()):
        cap = o.capture
        if isinstance(cap, StereoCapture):
            out[f"{n}.jpg"] = _jpeg(cap.images["left"].image)
        elif isinstance(cap, DepthCapture):
            out[f"{n}.jpg"] = _jpeg(colourised(cap.depth, 0.0, 8.0))
    return out


def result_rows(results: dict, thumbs: dict[str, bytes]) -> list[dict]:
    """The store's rows of one ``results.json`` document.

    Parameters
    ----------
    results : dict
        CONTRACT's ``results.json``.
    thumbs : dict of str to bytes
        As :func:`thumbnails` (only the names are used).

    Returns
    -------
    list of dict
        One row per sensor × item (one per sensor where the scene has no rig).
    """
    rows = []
    base = {"seed": results["scenario"]["seed"],
            "distance_m": results["scenario"]["distance_m"],
            "fused_decision": results["bumper"]["decision"]}
    for n, (name, s) in enumerate(results["sensors"].items()):
        b, t = s["bumper"], s.get("timing_ms", {})
        sensor = {**base, "sensor": name, "kind": s["kind"], "points": s["points"],
                  "decision": b["decision"], "nearest_obstacle_m": b["nearest_obstacle_m"],
                  "reason": b.get("reason", ""),
                  "thumbnail": f"{n}.jpg" if f"{n}.jpg" in thumbs else None,
                  "capture_ms": t.get("capture"), "detect_ms": t.get("detect"),
                  "evaluate_ms": t.get("evaluate")}
        objects = s["objects"] or {None: {}}
        thesis = s.get("objects_by_occupancy", {}).get("thesis", {})
        for item, o in objects.items():
            t = thesis.get(item, {})
            rows.append({**sensor, "item": item, "occupancy": s.get("occupancy"),
                         **{k: o.get(k) for k in ("tp", "fn", "fp", "tn", "tpr", "fpr",
                                                  "matched_points")},
                         **{f"thesis_{k}": t.get(k) for k in ("tp", "fn", "fp", "tn", "tpr",
                                                              "fpr")}})
    return rows


def run_job(job_id: str, scenario_json: str) -> dict:
    """Evaluate one job (on a Dask worker); never raises for the job's own faults.

    Parameters
    ----------
    job_id : str
    scenario_json : str
        The job's :class:`~bumperlab.scenario.Scenario` as JSON.

    Returns
    -------
    dict
        ``job_id``, ``rows`` (:func:`result_rows`, ``job_s`` set), ``thumbnails``;
        for a job that raised, one row with ``error`` (``Type: message``) and
        ``traceback``, and no thumbnails.
    """
    from bumperlab.pipeline import evaluate
    from bumperlab.scenario import Scenario

    t0 = time.perf_counter()
    try:
        scenario = Scenario.model_validate_json(scenario_json)
        results, _sim, outputs = evaluate(scenario)
        thumbs = thumbnails(outputs)
        rows = result_rows(results, thumbs)
    except Exception as exc:  # the campaign goes on; the store keeps the error
        rows = [{"error": f"{type(exc).__name__}: {exc}"[:2000],
                 "traceback": traceback.format_exc()[-20000:]}]
        thumbs = {}
    job_s = time.perf_counter() - t0
    return {"job_id": job_id, "rows": [{**r, "job_s": job_s} for r in rows],
            "thumbnails": thumbs}
