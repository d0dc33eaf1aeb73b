"""The demo campaign: scenarios, summary.json per CONTRACT, report, tables."""

import json

import numpy as np
from rich.console import Console

from bumperlab.campaign.demo import (DEMO_DISTANCES, DEMO_PRESETS, demo_scenarios, load_summary,
                                     run_demo)
from bumperlab.scenario import parse_scenario


def test_demo_scenarios_cover_the_thesis_comparison():
    scs = demo_scenarios()
    assert len(scs) == len(DEMO_PRESETS) * len(DEMO_DISTANCES) == 9
    assert {s.rig.distance_m for s in scs} == {3.0, 5.0, 7.0}
    assert {s.environment.preset for s in scs} == set(DEMO_PRESETS)
    for s in scs:
        assert [c.kind for c in s.sensors] == ["trinocular", "kinect", "tof"]
        assert s.ground_truth == "lidar" and s.rig.model == "paper4"
    assert len({s.seed for s in scs}) == 9
    assert len(demo_scenarios(quick=True)) == 3


def test_run_demo_writes_summary_and_report(tmp_path, capsys):
    tiny = [parse_scenario({
        "version": 1, "name": f"tiny-{d:g}m", "seed": i,
        "environment": {"preset": "workshop"}, "rig": {"model": "paper4", "distance_m": d},
        "sensors": [{"kind": "tof"}], "ground_truth": "exact"}) for i, d in enumerate((3.0, 5.0))]
    console = Console(file=open(tmp_path / "console.txt", "w"), width=200)
    summary = run_demo(tmp_path / "demo", scenarios=tiny, workers=1, console=console)
    assert load_summary(tmp_path / "demo") == summary
    assert summary["schema"] == "bumperlab.summary/1"
    row = next(r for r in summary["rows"] if r["object"] == "A" and r["distance_m"] == 3.0)
    assert row["sensor"] == "tof" and row["n_scenes"] == 1
    assert set(row) == {"sensor", "kind", "distance_m", "object", "tpr_mean", "tpr_std",
                        "fpr_mean", "fpr_std", "n_scenes", "thesis_tpr_mean", "thesis_tpr_std",
                        "thesis_fpr_mean", "thesis_fpr_std"}
    text = capsys.readouterr().out          # the tables go to stdout
    assert "occupancy rule: item" in text and "occupancy rule: thesis" in text
    assert "development scenes" in text
    assert 0.0 <= row["tpr_mean"] <= 1.0 and row["tpr_std"] == 0.0
    html = (tmp_path / "demo" / "report.html").read_text()
    assert html.count('<table class="rates"') == 4
    for name in ("tiny-3m", "tiny-5m"):
        scene = tmp_path / "demo" / "scenes" / name
        results = json.loads((scene / "results.json").read_text())
        assert results["scenario"]["name"] == name
        view = json.loads((scene / "view3d.json").read_text())
        points, matched = view["sensors"]["tof"]["points"], view["sensors"]["tof"]["matched"]
        assert 0 < len(points) <= 4000 and len(matched) == len(points)
        assert any(matched) and view["rig"] is not None   # the TOF sees the paper4 rig
        assert (scene / "tof" / "depth.png").exists()
        assert (scene / "tof" / "preview" / "depth.png").exists()


# -- what a campaign keeps of a scene ------------------------------------------------
def test_view3d_decimates_evenly_and_keeps_each_points_flag_and_class():
    """10 001 points (x = i mm + 0.4 mm, y = 0, z = 1 m, matched when i % 3 == 0)
    → 2000 kept, the first and last among them, 5–6 apart, rounded to 1 mm,
    each with its own flag; classed as on the item (a box whose top is at
    z = 1 m for x in 2.95–3.05 m) within 0.25 m of it, on the scene within
    0.25 m of a wall at x = 7.95–8.05 m, else free; a sensor without an
    evaluation is all unmatched; the rig's box mesh keeps its 8 corners and
    12 triangles."""
    from types import SimpleNamespace

    from bumperlab.campaign.artifacts import VIEW_MAX_POINTS, view3d
    from bumperlab.geometry import PointCloud, make_pose
    from bumperlab.rig.items import RigItem
    from bumperlab.rig.primitives import Box, pose_tuple

    i = np.arange(10_001)
    cloud = PointCloud(np.column_stack([i * 1e-3 + 4e-4, np.zeros(len(i)), np.ones(len(i))]),
                       np.zeros(3))
    outputs = {
        "trino": SimpleNamespace(evaluated_cloud=cloud,
                                 evaluation=SimpleNamespace(point_matched=i % 3 == 0)),
        "tof": SimpleNamespace(evaluated_cloud=PointCloud(np.ones((5, 3)), np.zeros(3)),
                               evaluation=None)}
    item = RigItem("A", "box", (Box(pose_tuple(make_pose(None, (3.0, 0.0, 0.5))),
                                    (0.1, 1.0, 1.0)),))
    wall = Box(pose_tuple(make_pose(None, (8.0, 0.0, 1.0))), (0.1, 2.0, 2.0)).to_mesh()
    sim = SimpleNamespace(rig=SimpleNamespace(items=[item]), scene=SimpleNamespace(mesh=wall))
    view = view3d(sim, outputs)
    pts = np.array(view["sensors"]["trino"]["points"])
    assert len(pts) == VIEW_MAX_POINTS == 2000
    kept = np.rint(pts[:, 0] * 1000).astype(int)
    np.testing.assert_allclose(pts[:, 0], kept / 1000.0, atol=1e-12)   # 0.4 mm rounded off
    assert kept[0] == 0 and kept[-1] == 10_000 and set(np.diff(kept)) == {5, 6}
    assert view["sensors"]["trino"]["matched"] == (kept % 3 == 0).tolist()
    assert view["point_classes"] == ["item", "frame", "scene", "free"]
    cls = np.array(view["sensors"]["trino"]["point_class"])
    x = pts[:, 0]
    assert (cls[(x > 2.71) & (x < 3.29)] == 0).all()
    assert (cls[(x > 7.71) & (x < 8.29)] == 2).all()
    far = (x < 2.69) | ((x > 3.31) & (x < 7.69)) | (x > 8.31)
    assert (cls[far] == 3).all() and np.isin(cls, [0, 2, 3]).all()
    assert view["sensors"]["tof"] == {"points": [[1.0, 1.0, 1.0]] * 5, "matched": [False] * 5,
                                      "point_class": [3] * 5}
    rig = np.array(view["rig"]["vertices"])
    assert rig.shape == (8, 3) and len(view["rig"]["faces"]) == 12
    np.testing.assert_allclose([rig.min(0), rig.max(0)], [[2.95, -0.5, 0.0], [3.05, 0.5, 1.0]])
    assert view3d(SimpleNamespace(rig=None), {})["rig"] is None


def test_write_previews_colours_disparity_from_zero_to_its_maximum(tmp_path):
    """Disparities 0, 5 and 10 px (maximum 10) take TURBO levels 1, 128 and
    255; nan is black; a map given as a result with ``.disparity`` works the
    same; a missing map writes nothing."""
    import cv2
    from types import SimpleNamespace

    from bumperlab.campaign.artifacts import write_previews

    lr = np.array([[np.nan, 0.0, 5.0, 10.0]])
    ul = SimpleNamespace(disparity=np.array([[2.0, np.nan, 1.0, 0.0]]))
    out = SimpleNamespace(capture=None, stereo=SimpleNamespace(disparity_lr=lr, disparity_ul=ul,
                                                               disparity=None))
    write_previews(tmp_path, {"trino": out})
    folder = tmp_path / "trino" / "preview"
    assert sorted(p.name for p in folder.iterdir()) == ["disparity_lr.png", "disparity_ul.png"]
    turbo = cv2.applyColorMap(np.array([[1, 128, 255]], np.uint8), cv2.COLORMAP_TURBO)[0]
    img = cv2.imread(str(folder / "disparity_lr.png"), cv2.IMREAD_UNCHANGED)
    assert img.shape == (1, 4, 3) and img.dtype == np.uint8
    assert img[0].tolist() == [[0, 0, 0], *turbo.tolist()]
    img = cv2.imread(str(folder / "disparity_ul.png"), cv2.IMREAD_UNCHANGED)
    assert img[0].tolist() == [turbo[2].tolist(), [0, 0, 0], turbo[1].tolist(),
                               turbo[0].tolist()]


def test_scene_folders_stay_inside_the_output_and_are_unique():
    from bumperlab.campaign.demo import scene_folders

    names = ["corridor-3m", "../../x", "/etc/passwd", "corridor-3m", "", "...", "a b"]
    folders = scene_folders(names)
    assert folders[0] == "corridor-3m" and folders[3] == "corridor-3m-2"
    assert len(set(folders)) == len(names)
    for f in folders:
        assert "/" not in f and not f.startswith(".") and 0 < len(f) <= 64
