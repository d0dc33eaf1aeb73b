"""The campaign store (one Parquet file per job) and the summary built from it."""

import json

import pytest

from bumperlab.campaign.job import result_rows, run_job
from bumperlab.campaign.store import (StoreError, job_path, open_store, read_job,
                                      scan_store, write_job)
from bumperlab.campaign.summary import summarise_campaign
from bumperlab.errors import InputError


class _Job:
    def __init__(self, job_id, digest="d"):
        self.job_id, self.digest = job_id, digest


def _rows(tpr_counts, decision="stop", distance=4.0):
    """Rows of one job: item -> (tp, fn, fp, tn)."""
    out = []
    for item, (tp, fn, fp, tn) in tpr_counts.items():
        out.append({"seed": 1, "distance_m": distance, "fused_decision": decision,
                    "sensor": "trino", "kind": "trinocular", "item": item, "tp": tp, "fn": fn,
                    "fp": fp, "tn": tn, "tpr": tp / (tp + fn) if tp + fn else None,
                    "fpr": fp / (fp + tn) if fp + tn else None, "decision": decision})
    return out


def test_write_read_round_trip_and_parameters_as_columns(tmp_path):
    out = open_store(tmp_path / "s", "c")
    write_job(out, "0001", "abc", {"rig.distance_m": 4.25, "environment.preset": "corridor"},
              _rows({"A": (3, 1, 0, 4)}), {"0.jpg": b"\xff\xd8jpeg"})
    rows = read_job(job_path(out, "0001"), "0001", "abc")
    assert len(rows) == 1
    r = rows[0]
    assert (r["job_id"], r["tp"], r["tpr"], r["rig.distance_m"], r["environment.preset"]) == \
        ("0001", 3, 0.75, 4.25, "corridor")
    assert (out / "thumbs" / "0001" / "0.jpg").read_bytes() == b"\xff\xd8jpeg"
    with pytest.raises(StoreError, match="another version"):
        read_job(job_path(out, "0001"), "0001", "xyz")


@pytest.mark.parametrize("damage", ["truncate", "garbage", "empty", "other-job"])
def test_damaged_job_file_is_named_and_not_done(tmp_path, damage):
    out = open_store(tmp_path / "s", "c")
    for jid in ("0000", "0001"):
        write_job(out, jid, "d", {}, _rows({"A": (1, 1, 0, 1)}))
    p = job_path(out, "0001")
    data = p.read_bytes()
    if damage == "truncate":
        p.write_bytes(data[: len(data) // 2])
    elif damage == "garbage":
        p.write_bytes(b"x" * len(data))
    elif damage == "empty":
        p.write_bytes(b"")
    else:
        p.write_bytes(job_path(out, "0000").read_bytes())
    done, bad = scan_store(out, [_Job("0000"), _Job("0001"), _Job("0002")])
    assert sorted(done) == ["0000"]
    assert len(bad) == 1 and bad[0][0] == str(p) and bad[0][1]


def test_store_refuses_foreign_and_other_campaigns_folder(tmp_path):
    (tmp_path / "f").mkdir()
    (tmp_path / "f" / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="not a campaign's store"):
        open_store(tmp_path / "f", "c")
    open_store(tmp_path / "s", "c")
    with pytest.raises(InputError, match="store of campaign 'c', not 'd'"):
        open_store(tmp_path / "s", "d")
    (tmp_path / "s" / "jobs" / ".0001.parquet.x.tmp").write_bytes(b"half")
    open_store(tmp_path / "s", "c")          # a killed write's leftover is removed
    assert not list((tmp_path / "s" / "jobs").iterdir())


def test_summary_pools_counts_and_ranks_the_worst_jobs():
    rows = []
    for jid, (tp, fn), dist in [("0000", (90, 10), 3.5), ("0001", (10, 90), 3.7),
                                ("0002", (50, 50), 5.5), ("0003", (45, 55), 8.0)]:
        rows += [{**r, "job_id": jid, "rig.distance_m": dist}
                 for r in _rows({"A": (tp, fn, 1, 99)}, distance=dist)]
    rows.append({"job_id": "0004", "error": "RuntimeError: boom", "traceback": "..."})
    s = summarise_campaign(rows, campaign="c", jobs_total=6, bins={"rig.distance_m": [3, 5, 7]})
    assert (s["jobs_total"], s["jobs_done"], s["jobs_failed"]) == (6, 5, 1)
    assert s["failed_jobs"] == [{"job_id": "0004", "error": "RuntimeError: boom"}]
    by_bin = {None if r["bin"] is None else tuple(r["bin"]): r for r in s["rows"]}
    assert set(by_bin) == {None, (3, 5), (5, 7)}      # 8.0 m lies outside the edges
    near = by_bin[(3, 5)]
    assert (near["tp"], near["fn"], near["n_jobs"]) == (100, 100, 2)
    assert near["tpr_mean"] == 0.5 and near["tpr_std"] == 0.4
    assert near["share_tpr_below_0_5"] == 0.5 and near["worst_jobs"] == ["0001", "0000"]
    lo, hi = near["tpr_ci"]
    # two jobs that disagree (0.9, 0.1): far wider than Wilson on 200 pooled points (0.43-0.57)
    assert lo < 0.2 and hi > 0.8
    assert near["distance_m"] == 3.6
    assert s["decisions"]["trino"]["stop"] == 4
    assert s["decisions"]["trino"]["stop_rate_ci"][1] == 1.0
    assert s["decisions"]["trino"]["empty_scenes"]["n_jobs"] == 0


def test_summary_counts_empty_scene_stops_as_false():
    rows = []
    for i, d in enumerate(["stop", "clear", "clear", "slow"]):
        rows.append({"job_id": f"{i:04d}", "distance_m": None, "fused_decision": d,
                     "sensor": "k", "kind": "kinect", "item": None, "decision": d})
    s = summarise_campaign(rows, campaign="e", jobs_total=4)
    e = s["decisions"]["k"]["empty_scenes"]
    assert (e["stop"], e["slow"], e["clear"], e["n_jobs"]) == (1, 1, 2, 4)
    assert e["stop_rate"] == 0.25 and 0.04 < e["stop_rate_ci"][0] < 0.05
    assert s["rows"] == []


def test_summary_does_not_depend_on_row_order():
    rows = []
    for jid in ("0000", "0001", "0002"):
        rows += [{**r, "job_id": jid} for r in _rows({"A": (int(jid) + 1, 2, 0, 3),
                                                      "B": (2, 1, 1, 3)})]
    a = summarise_campaign(rows, campaign="c", jobs_total=3)
    b = summarise_campaign(rows[::-1], campaign="c", jobs_total=3)
    assert json.dumps(a) == json.dumps(b)


def test_a_job_that_raises_is_returned_with_its_error():
    res = run_job("0007", '{"not": "a scenario"}')
    assert res["job_id"] == "0007" and res["thumbnails"] == {}
    (row,) = res["rows"]
    assert row["error"].startswith("ValidationError") and "Traceback" in row["traceback"]
    assert row["job_s"] >= 0


def test_result_rows_one_per_sensor_and_item():
    results = {"scenario": {"seed": 3, "distance_m": 4.0}, "bumper": {"decision": "stop"},
               "sensors": {"t": {"kind": "trinocular", "points": 9, "timing_ms": {"capture": 1.0},
                                 "objects": {"A": {"tp": 1, "fn": 0, "fp": 0, "tn": 2,
                                                   "tpr": 1.0, "fpr": 0.0,
                                                   "matched_points": 4}},
                                 "bumper": {"decision": "stop", "nearest_obstacle_m": 3.9,
                                            "reason": "obstacle"}},
                           "l": {"kind": "lidar2d", "points": 5, "objects": {},
                                 "bumper": {"decision": "clear", "nearest_obstacle_m": None}}}}
    rows = result_rows(results, {"0.jpg": b""})
    assert [(r["sensor"], r["item"], r["thumbnail"]) for r in rows] == \
        [("t", "A", "0.jpg"), ("l", None, None)]
    assert rows[0]["capture_ms"] == 1.0 and rows[0]["nearest_obstacle_m"] == 3.9


def test_sweep_values_get_rows_and_decisions_of_their_own():
    rows = []
    for i, (method, tp) in enumerate([("a", 9), ("b", 1), ("a", 8), ("b", 2)]):
        rows += [{**r, "job_id": f"{i // 2:04d}-{i % 2}", "m": method}
                 for r in _rows({"A": (tp, 10 - tp, 0, 10)}, decision="stop" if tp > 5 else "clear")]
    s = summarise_campaign(rows, campaign="c", jobs_total=4, sweep_keys=("m",))
    by = {r["sweep"]["m"]: r for r in s["rows"]}
    assert by["a"]["tpr_mean"] == 0.85 and by["b"]["tpr_mean"] == 0.15
    assert [r["sweep"] for r in s["rows"]] == [{"m": "a"}, {"m": "b"}]
    split = {d["sweep"]["m"]: d for d in s["decisions"]["trino"]["by_sweep"]}
    assert (split["a"]["stop"], split["b"]["clear"]) == (2, 2)
    assert s["decisions"]["trino"]["stop"] == 2 and s["sweep_keys"] == ["m"]
