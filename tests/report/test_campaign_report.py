"""The campaign report: charts per sensor, decisions, splits, worst jobs with
thumbnails, failed jobs; offline, no JavaScript error, small."""

import numpy as np
import pytest

from bumperlab.campaign.summary import summarise_campaign
from bumperlab.report.campaign import build_campaign_report, worst_jobs, write_campaign_report

PRESETS = ("corridor", "workshop", "basement", "open-hall")
ITEMS = "ABCDEFGHIJ"


def _jpeg(rng, width=240, height=180):
    import cv2

    img = np.clip(rng.normal(120, 40, (height, width)), 0, 255).astype(np.uint8)
    return cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 80])[1].tobytes()


def make_store(root, n_jobs, *, sensors=("trinocular",), n_failed=1, seed=0):
    """A store's rows and thumbnails: jobs with the rig (every 5th empty), one
    row per sensor × item, TPR falling with distance and in basements; the
    last ``n_failed`` jobs failed."""
    rng = np.random.default_rng(seed)
    rows = []
    for j in range(n_jobs):
        job = f"{j:04d}"
        params = {"environment.preset": PRESETS[j % 4],
                  "environment.illumination": round(float(rng.uniform(0.3, 1.5)), 3),
                  "rig.distance_m": round(float(rng.uniform(3.0, 7.0)), 3),
                  "rig.yaw_deg": round(float(rng.uniform(-20, 20)), 3),
                  "rig.model": "none" if j % 5 == 4 else "paper4"}
        if j >= n_jobs - n_failed:
            rows.append({"job_id": job, "error": "RuntimeError: boom\nsecond line",
                         "traceback": "Traceback (most recent call last):\n" + "  x\n" * 2000,
                         **params})
            continue
        empty = params["rig.model"] == "none"
        dist = None if empty else params["rig.distance_m"]
        for n, sensor in enumerate(sensors):
            (root / "thumbs" / job).mkdir(parents=True, exist_ok=True)
            (root / "thumbs" / job / f"{n}.jpg").write_bytes(_jpeg(rng))
            base = {"job_id": job, "seed": j, "distance_m": dist, "fused_decision": "stop",
                    "sensor": sensor, "kind": sensor, "points": 1000,
                    "decision": "stop" if not empty and j % 3 else "clear",
                    "nearest_obstacle_m": None if empty else dist - 0.0371863,
                    "reason": "", "thumbnail": f"{n}.jpg", "error": None, "traceback": None,
                    **params}
            if empty:
                rows.append({**base, "item": None})
                continue
            p = np.clip(1.2 - 0.12 * dist - (0.4 if params["environment.preset"] == "basement"
                                              else 0.0), 0.0, 1.0)
            for item in ITEMS:
                tp = int(rng.binomial(40, p))
                fp = int(rng.binomial(40, 0.05))
                rows.append({**base, "item": item, "tp": tp, "fn": 40 - tp, "fp": fp,
                             "tn": 40 - fp, "tpr": tp / 40, "fpr": fp / 40,
                             "matched_points": tp})
    from bumperlab.evaluation.splits import STORE_COLUMNS

    # as read from the store: every column on every row (null where unset)
    rows = [{**dict.fromkeys(sorted(STORE_COLUMNS)), **r} for r in rows]
    rows.sort(key=lambda r: r["job_id"])
    summary = summarise_campaign(rows, campaign="synthetic", jobs_total=n_jobs,
                                 bins={"rig.distance_m": [3, 4, 5, 6, 7]})
    return summary, rows


@pytest.fixture()
def store(tmp_path):
    return tmp_path, *make_store(tmp_path, 24, sensors=("trinocular", "kinect"))


def test_campaign_report_loads_in_headless_chromium(store, dump_dom):
    root, summary, rows = store
    page = write_campaign_report(root, summary, rows)
    assert page == root / "report.html"
    dom = dump_dom(page)
    assert dom.count('class="main-svg"') >= 2               # a rates figure per sensor
    for k in (0, 1):
        assert f'id="rates-{k}"' in dom
    assert dom.count('<img class="thumb"') == 10
    assert "RuntimeError: boom" in dom


def test_campaign_report_contents(store):
    import re

    from plotly.offline import get_plotlyjs

    root, summary, rows = store
    text = build_campaign_report(root, summary, rows)
    assert text.count(get_plotlyjs()[:500]) == 1                     # plotly.js once
    assert not re.search(r"<script[^>]*\ssrc=|<link[^>]*\shref=|src=\"http", text)  # offline
    assert text.count('<img class="thumb" alt="') == text.count("data:image/jpeg;base64,") == 10
    for what in ("environment.preset", "environment.illumination", "rig.yaw_deg",
                 "every STOP is false", "rig in view", "RuntimeError: boom"):
        assert what in text
    # what a reader sees (outside the scripts and images): rates to 2 decimals,
    # distances to 0.01 m, no long fractions
    shown = re.sub(r"<script.*?</script>|data:image/jpeg;base64,[^\"]*", "", text, flags=re.S)
    assert "nearest 3." in shown or "nearest 4." in shown
    assert not re.search(r"\d\.\d{3,}", shown), re.search(r".{80}\d\.\d{3,}.{20}", shown)
    assert write_campaign_report(root, summary, rows).read_text() == text     # same bytes


def test_worst_jobs_are_the_summarys_lowest_pooled_tpr_first():
    def row(job, sensor, item, tp):
        return {"job_id": job, "sensor": sensor, "item": item, "tp": tp, "fn": 10 - tp,
                "fp": 0, "tn": 10, "tpr": tp / 10, "error": None}
    rows = [row("a", "s", "A", 2), row("a", "s", "B", 8),      # pooled 0.5
            row("b", "s", "A", 1), row("b", "s", "B", 1),      # pooled 0.1
            row("c", "s", "A", 9), row("c", "s", "B", 9),      # 0.9, not named
            row("c", "t", "A", 0), row("c", "t", "B", 3)]      # 0.15
    summary = {"rows": [{"sensor": "s", "worst_jobs": ["b", "a"]},
                        {"sensor": "s", "worst_jobs": ["a"]},
                        {"sensor": "t", "worst_jobs": ["c"]}]}
    got = worst_jobs(summary, rows)
    assert [(e["job_id"], e["sensor"]) for e in got] == [("b", "s"), ("c", "t"), ("a", "s")]
    assert [e["tpr"] for e in got] == pytest.approx([0.1, 0.15, 0.5])
    assert (got[1]["worst_item"], got[1]["worst_item_tpr"]) == ("A", 0.0)
    assert len(worst_jobs(summary, rows, n=2)) == 2


def test_a_240_job_report_stays_under_10_mb(tmp_path):
    """240 jobs of three sensors, ten items each, 20 failed with long
    tracebacks: the report stays far under 10 MB (plotly.js is 4.7 of it)."""
    summary, rows = make_store(tmp_path, 240, sensors=("kinect", "tof", "trinocular"),
                               n_failed=20)
    size = write_campaign_report(tmp_path, summary, rows).stat().st_size
    assert size < 10e6, size


def test_rates_figure_draws_a_panel_per_item_with_its_bands():
    """Two items × two bins: four bands (TPR and FPR of each item), one line
    per rate and item, the hover text rounded; a row without an interval
    (the demo's) gets a line and no band."""
    from bumperlab.report.charts import rates_figure

    def row(item, lo, hi, dist, tpr, ci):
        return {"object": item, "bin": [lo, hi], "distance_m": dist, "tpr_mean": tpr,
                "tpr_ci": ci, "fpr_mean": 0.05, "fpr_ci": [0.01, 0.1], "n_jobs": 5,
                "share_tpr_below_0_5": 0.4}
    rows = [row("A", 3, 4, 3.4567, 0.6234, [0.57, 0.67]), row("A", 4, 5, 4.5, 0.5, [0.4, 0.6]),
            row("B", 3, 4, 3.5, 0.9, [0.8, 0.95]), row("B", 4, 5, 4.5, 0.7, [0.6, 0.8])]
    text = rates_figure(rows, "trino", "rates-0")
    assert text.count('"fill":"toself"') == 4 and text.count('"mode":"lines+markers"') == 4
    assert "A 3.00\\u20134.00 m: TPR 0.62 [0.57, 0.67], 5 jobs; 40% of jobs below 0.5" in text
    assert '"x":[3.46,4.5]' in text and 'id="rates-0"' in text
    demo = [{"object": "A", "distance_m": 3.0, "tpr_mean": 0.8, "tpr_std": 0.1,
             "fpr_mean": 0.0, "fpr_std": 0.0, "n_scenes": 3}]
    text = rates_figure(demo, "kinect", "d")
    assert '"fill":"toself"' not in text and "A 3.00 m: TPR 0.80 \\u00b10.10, 3 scenes" in text
