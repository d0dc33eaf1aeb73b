"""The HTML report: self-contained, every table, no JavaScript error in a real
headless browser."""

import json
import re
import shutil

import numpy as np
import pytest

from bumperlab.campaign.summary import summarise_results
from bumperlab.io.images import write_png
from bumperlab.report.html import build_report, write_report
from bumperlab.report.tables import format_cell, table_rows


def _results(name, dist, tpr_a, fpr_a):
    obj = {"A": {"tp": 8, "fn": 2, "fp": 1, "tn": 9, "tpr": tpr_a, "fpr": fpr_a,
                 "matched_points": 50},
           "F": {"tp": 0, "fn": 0, "fp": 0, "tn": 0, "tpr": None, "fpr": None,
                 "matched_points": 0}}
    return {"schema": "bumperlab.results/1",
            "scenario": {"name": name, "seed": 1, "distance_m": dist},
            "sensors": {"trino": {"kind": "trinocular", "points": 10, "objects": obj,
                                  "timing_ms": {}, "bumper": {"decision": "stop",
                                                              "nearest_obstacle_m": dist}}},
            "bumper": {"decision": "stop", "nearest_obstacle_m": dist}}


@pytest.fixture()
def campaign(tmp_path):
    results = [_results("s1-3m", 3.0, 0.8, 0.1), _results("s2-3m", 3.0, 0.6, 0.3),
               _results("s1-5m", 5.0, 0.5, 0.2)]
    (tmp_path / "summary.json").write_text(json.dumps(summarise_results(results)))
    for res in results:
        d = tmp_path / "scenes" / res["scenario"]["name"]
        (d / "trino").mkdir(parents=True)
        (d / "results.json").write_text(json.dumps(res))
        write_png(d / "trino" / "left.png", np.full((48, 64), 128, np.uint8))
        view = {"rig": {"vertices": [[3, 0, 0], [3, 1, 0], [3, 0, 1]], "faces": [[0, 1, 2]]},
                "sensors": {"trino": {"points": [[3, 0.1, 0.1], [4, 2, 1]],
                                      "matched": [True, False]}}}
        (d / "view3d.json").write_text(json.dumps(view))
    return tmp_path


def test_summary_mean_and_std():
    s = summarise_results([_results("a", 3.0, 0.8, 0.1), _results("b", 3.0, 0.6, 0.3)])
    row = next(r for r in s["rows"] if r["object"] == "A")
    assert row["tpr_mean"] == pytest.approx(0.7) and row["tpr_std"] == pytest.approx(0.1)
    assert row["fpr_mean"] == pytest.approx(0.2) and row["n_scenes"] == 2
    f = next(r for r in s["rows"] if r["object"] == "F")
    assert f["tpr_mean"] is None and f["n_scenes"] == 2


def test_tables_carry_thesis_numbers(campaign):
    summary = json.loads((campaign / "summary.json").read_text())
    rows = table_rows(summary, "tpr", 3.0)
    cell = rows[0]["cells"]["A"]
    assert cell["thesis"] == 0.43  # Table 3.1, trinocular, A
    assert format_cell(cell) == "0.70±0.10 (0.43)"


def test_report_is_self_contained(campaign):
    text = build_report(campaign)
    assert text.count('<table class="rates"') == 4  # TPR/FPR × 3 m/5 m
    assert "data:image/png;base64," in text
    assert "src=\"http" not in text and "cdn.plot.ly" not in text.split("<script>")[0]


def test_report_loads_in_headless_chromium(campaign, dump_dom):
    dom = dump_dom(write_report(campaign, campaign / "report.html"))
    assert dom.count('class="rates"') == 4
    assert dom.count("plot-container") >= 1 + 3  # rates of the one sensor + a 3D view per scene


def test_two_sensors_of_one_kind_stay_apart():
    a = _results("s", 3.0, 0.8, 0.1)
    a["sensors"]["wide"] = json.loads(json.dumps(a["sensors"]["trino"]))
    a["sensors"]["wide"]["objects"]["A"]["tpr"] = 0.2
    rows = [r for r in summarise_results([a])["rows"] if r["object"] == "A"]
    assert {(r["sensor"], r["kind"], r["tpr_mean"], r["n_scenes"]) for r in rows} == {
        ("trino", "trinocular", 0.8, 1), ("wide", "trinocular", 0.2, 1)}


def test_report_is_the_same_bytes_every_time(campaign, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(campaign, copy)
    first = write_report(campaign, tmp_path / "one.html").read_bytes()
    assert write_report(copy, tmp_path / "two.html").read_bytes() == first
    text = first.decode()
    # Each chart's div has a fixed id that its script draws into.
    ids = ["tpr-vs-distance-0", "view3d-0", "view3d-1", "view3d-2"]
    for div_id in ids:
        assert text.count(f'id="{div_id}"') == 1 and f'getElementById("{div_id}")' in text
    assert not re.search(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}", text)


def _summary():
    """A hand-made summary: one trinocular and one lidar sensor at 3 m, one at 7 m."""
    def row(sensor, kind, obj, dist, tpr, fpr):
        return {"sensor": sensor, "kind": kind, "object": obj, "distance_m": dist,
                "tpr_mean": tpr, "tpr_std": 0.05, "fpr_mean": fpr, "fpr_std": 0.0,
                "n_scenes": 2}
    return {"rows": [row("scan", "lidar2d", "A", 3.0, 0.9, 0.0),
                     row("trino", "trinocular", "A", 3.0, 0.83, 0.1),
                     row("trino", "trinocular", "A", 7.0, 0.5, 0.2)]}


def test_thesis_value_and_distances():
    from bumperlab.report.tables import distances
    from bumperlab.report.thesis import thesis_value

    assert thesis_value("tpr", 3.0, "trinocular", "A") == 0.43     # Table 3.1
    assert thesis_value("fpr", 5, "tof", "D") == 0.13
    assert thesis_value("tpr", 7.0, "trinocular", "A") is None      # not tabulated
    assert thesis_value("tpr", 3.0, "trinocular", "G") is None
    assert thesis_value("tpr", 3.0, "lidar2d", "A") is None
    assert distances(_summary()) == [3.0, 7.0]


def test_table_rows_order_sensors_by_kind():
    rows = table_rows(_summary(), "tpr", 3.0)
    assert [r["sensor"] for r in rows] == ["trino", "scan"]      # trinocular before lidar2d
    assert rows[0]["cells"]["A"] == {"mean": 0.83, "std": 0.05, "thesis": 0.43}
    assert rows[0]["cells"]["B"] == {"mean": None, "std": None, "thesis": 0.61}
    assert format_cell(rows[0]["cells"]["B"]) == "– (0.61)"
    assert format_cell(rows[1]["cells"]["A"]) == "0.90±0.05"


def test_print_tables_prints_every_metric_and_distance():
    from rich.console import Console

    from bumperlab.report.tables import print_tables

    console = Console(record=True, width=200)
    print_tables(_summary(), console=console)
    text = console.export_text()
    for title in ("TPR at 3 m", "TPR at 7 m", "FPR at 3 m", "FPR at 7 m"):
        assert title in text
    assert "0.83±0.05 (0.43)" in text and "0.10±0.00 (0.37)" in text
    assert "0.50±0.05" in text and "(0.73)" not in text            # no thesis value at 7 m


# -- what the demo report embeds -----------------------------------------------------
def test_embedded_images_are_scaled_and_take_the_smaller_encoding(tmp_path):
    """A noisy 640×480 camera image embeds as a 480×360 JPEG several times
    smaller than its PNG; a sparse disparity preview (black but for a few
    dots) as PNG; a small image keeps its size."""
    import cv2

    from bumperlab.report.html import EMBED_WIDTH, embedded_image

    rng = np.random.default_rng(0)
    photo = np.clip(rng.normal(128, 20, (480, 640)) + np.linspace(0, 80, 640), 0, 255)
    write_png(tmp_path / "left.png", photo.astype(np.uint8))
    data, mime = embedded_image(tmp_path / "left.png")
    assert mime == "image/jpeg" and EMBED_WIDTH == 480
    assert cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED).shape == (360, 480)
    assert len(data) < (tmp_path / "left.png").stat().st_size / 3

    sparse = np.zeros((480, 640, 3), np.uint8)
    sparse[rng.integers(0, 480, 40), rng.integers(0, 640, 40)] = (0, 200, 255)
    cv2.imwrite(str(tmp_path / "disparity.png"), sparse)
    data, mime = embedded_image(tmp_path / "disparity.png")
    assert mime == "image/png"
    assert cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED).shape == (360, 480, 3)

    write_png(tmp_path / "tof.png", photo[:144, :176].astype(np.uint8))
    data, _ = embedded_image(tmp_path / "tof.png")
    assert cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED).shape == (144, 176)


def test_3d_view_colours_points_by_what_they_lie_on(campaign):
    """With classes, one legend entry per class present, with its count; a
    view3d.json without classes falls back to matched / unmatched."""
    from bumperlab.report.html import _view3d

    view = {"rig": None, "point_classes": ["item", "frame", "scene", "free"],
            "sensors": {"kinect": {"points": [[3, 0, 0.1], [3, 0.1, 0.2], [6, 2, 1],
                                              [6, 2.5, 1], [6, 3, 1], [4.5, 0, 1]],
                                   "matched": [True, True, False, False, False, False],
                                   "point_class": [0, 0, 2, 2, 2, 3]}}}
    text = _view3d(view, "t", "v")
    assert "kinect: on a test item (2)" in text
    assert "kinect: on the scene (walls, floor, fixtures) (3)" in text
    assert "kinect: in free space (phantom) (1)" in text
    assert "on the rig's frame" not in text        # no point on it: no legend entry
    assert "green" in text and "darkgoldenrod" in text and "red" in text
    old = build_report(campaign)
    assert "trino: matched (1)" in old and "trino: unmatched (1)" in old


def test_scene_text_rounds_the_nearest_obstacle(campaign):
    res_path = campaign / "scenes" / "s1-3m" / "results.json"
    res = json.loads(res_path.read_text())
    res["bumper"]["nearest_obstacle_m"] = 0.03718635439872742
    res_path.write_text(json.dumps(res))
    text = build_report(campaign)
    assert "nearest obstacle 0.04 m" in text and "0.0371" not in text
