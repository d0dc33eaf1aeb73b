"""End to end: render, detect and run on small scenarios, through the CLI."""

import json
import subprocess
import sys

import cv2
import numpy as np
import pytest

from bumperlab import pipeline
from bumperlab.bumper.decision import Decision
from bumperlab.io.pointcloud import read_ply_points

SMALL_TRINO = "{kind: trinocular, resolution: [320, 240], focal_px: 250, rays_per_pixel: 1}"
#: The bumper's tests run the real camera (640x480, 4 rays per pixel): the
#: matcher's support and third-view rules are tuned at that resolution.
TRINO = "{kind: trinocular}"


def _scenario(tmp_path, name, *, seed=0, rig="paper4", distance=5.0, sensors=SMALL_TRINO,
              preset="workshop", extra=""):
    p = tmp_path / f"{name}.yaml"
    p.write_text(f"version: 1\nname: {name}\nseed: {seed}\n"
                 f"environment: {{preset: {preset}}}\n"
                 f"rig: {{model: {rig}, distance_m: {distance}}}\n"
                 f"sensors: [{sensors}]\n{extra}")
    return p


def _cli(*args):
    r = subprocess.run([sys.executable, "-m", "bumperlab.cli", *map(str, args)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return r


def test_render_same_seed_same_bytes_other_seed_other_noise(tmp_path):
    a = _scenario(tmp_path, "a", seed=7)
    b = _scenario(tmp_path, "b", seed=8)
    _cli("render", a, "--out", tmp_path / "a1")
    _cli("render", a, "--out", tmp_path / "a2")
    _cli("render", b, "--out", tmp_path / "b1")
    for cam in ("left", "right", "up"):
        one = (tmp_path / "a1" / "trinocular" / f"{cam}.png").read_bytes()
        assert one == (tmp_path / "a2" / "trinocular" / f"{cam}.png").read_bytes()
        assert one != (tmp_path / "b1" / "trinocular" / f"{cam}.png").read_bytes()
    img = cv2.imread(str(tmp_path / "a1" / "trinocular" / "left.png"), cv2.IMREAD_UNCHANGED)
    assert img.shape == (240, 320) and img.dtype == np.uint8
    gt = json.loads((tmp_path / "a1" / "ground_truth.json").read_text())
    names = {it["name"] for it in gt["items"]}
    assert set("ABCDEFGHIJ") <= names
    assert (tmp_path / "a1" / "ground_truth.ply").read_bytes().startswith(b"ply")
    assert "trinocular" in (tmp_path / "a1" / "calibration.yaml").read_text()


def test_render_depth_sensors_and_lidar(tmp_path):
    sc = _scenario(tmp_path, "d", distance=3.0,
                   sensors="{kind: kinect}, {kind: tof}, {kind: lidar2d}")
    _cli("render", sc, "--out", tmp_path / "o")
    depth = cv2.imread(str(tmp_path / "o" / "kinect" / "depth.png"), cv2.IMREAD_UNCHANGED)
    assert depth.dtype == np.uint16 and depth.shape == (480, 640)
    valid = depth[depth > 0]
    assert valid.size > 1000 and 800 <= np.median(valid) <= 4000  # millimetres, in range
    tof = cv2.imread(str(tmp_path / "o" / "tof" / "depth.png"), cv2.IMREAD_UNCHANGED)
    assert tof.shape == (144, 176)
    assert (tmp_path / "o" / "tof" / "amplitude.png").exists()
    assert (tmp_path / "o" / "kinect" / "ir.png").exists()
    rows = (tmp_path / "o" / "lidar2d" / "scan.csv").read_text().splitlines()
    assert rows[0] == "angle_rad,range_m,intensity" and len(rows) == 362  # 180°/0.5° + 1


def test_detect_writes_points_and_disparities(tmp_path):
    sc = _scenario(tmp_path, "det", distance=4.0)
    _cli("detect", sc, "--out", tmp_path / "o")
    d = tmp_path / "o" / "trinocular"
    for name in ("points.ply", "disparity_lr.png", "disparity_ul.png", "disparity.png"):
        assert (d / name).exists(), name
    pts = read_ply_points(d / "points.ply")
    assert len(pts) > 50
    assert np.percentile(pts[:, 2], 5) > 0.0  # floor removed


def test_run_results_contract_and_decisions(tmp_path):
    stop = _scenario(tmp_path, "stop", distance=4.0, sensors=TRINO, extra=(
        "ground_truth: exact\nvehicle: {speed_mps: 2.78, braking_distance_m: 5.0}\n"))
    res = json.loads(json.dumps(_run(tmp_path, stop)))
    assert res["schema"] == "bumperlab.results/1"
    assert res["scenario"] == {"name": "stop", "seed": 0, "distance_m": 4.0}
    s = res["sensors"]["trinocular"]
    assert s["kind"] == "trinocular" and s["points"] > 0
    assert set("ABCDEF") <= set(s["objects"])
    row = s["objects"]["A"]
    assert set(row) >= {"tp", "fn", "fp", "tn", "tpr", "fpr", "matched_points"}
    assert set(s["timing_ms"]) >= {"capture", "detect", "evaluate"}
    assert res["bumper"]["decision"] == "stop"
    # (the nearest obstacle is not always the rig's front at 4 m yet: the
    # frame's front and back bars alias into phantoms at 1–2.5 m; issue 3)
    assert res["bumper"]["nearest_obstacle_m"] < 5.0


# The corridor's tiled floor leaves a compact 13-point clump (a tile joint
# meeting the skirting board, matched one period off) that the third camera
# cannot refute; the cluster-extent rule drops it (bumperlab.bumper.cluster).
@pytest.mark.parametrize("preset, seed", [("workshop", 0), ("open-hall", 0), ("corridor", 0),
                                          ("corridor", 1), ("corridor", 2)])
def test_empty_scene_is_clear(tmp_path, preset, seed):
    # 3 m braking: stop zone ~4.2 m, slow zone to ~8.3 m. The open hall has a
    # real rack 10.2 m ahead, which the default 13 m slow zone rightly sees.
    empty = _scenario(tmp_path, f"empty-{preset}-{seed}", rig="none", preset=preset, seed=seed,
                      sensors=TRINO,
                      extra="vehicle: {speed_mps: 2.78, braking_distance_m: 3.0}\n")
    res = _run(tmp_path, empty)
    assert res["sensors"]["trinocular"]["objects"] == {}
    assert res["bumper"]["decision"] == "clear", res["bumper"]


def _run(tmp_path, scenario):
    out = tmp_path / f"out-{scenario.stem}"
    _cli("run", scenario, "--out", out)
    return json.loads((out / "results.json").read_text())


@pytest.mark.parametrize("model", ["en1525", "b56.5-2012", "iso3691-4", "paper3"])
def test_other_rigs_render(tmp_path, model):
    sc = _scenario(tmp_path, model.replace(".", ""), rig=model, distance=4.0,
                   sensors="{kind: lidar2d}")
    _cli("render", sc, "--out", tmp_path / "o")
    gt = json.loads((tmp_path / "o" / "ground_truth.json").read_text())
    assert gt["rig"] == model and len(gt["items"]) >= 2


def test_evaluation_judges_the_obstacle_points_not_the_floor():
    """Floor returns within 0.25 m of the forks (8 cm above the floor) must not
    count as seeing them: the evaluator rates the floor-removed cloud."""
    from bumperlab import pipeline
    from bumperlab.scenario import parse_scenario

    sc = parse_scenario({"version": 1, "name": "floor", "seed": 1,
                         "environment": {"preset": "workshop"},
                         "rig": {"model": "paper4", "distance_m": 3.0},
                         "sensors": [{"kind": "tof"}], "ground_truth": "exact"})
    results, _, outputs = pipeline.evaluate(sc)
    out = outputs["tof"]
    assert out.evaluation.n_points == len(out.obstacles) < len(out.cloud)
    ev_z = out.evaluated_cloud.points[:, 2]
    assert np.percentile(ev_z, 1) > 0.03           # the floor (z = 0) is gone
    names = out.evaluation.item_names
    on_e = out.evaluation.point_item == names.index("E")
    assert on_e.sum() > 0 and ev_z[on_e].min() > 0.03
    assert results["sensors"]["tof"]["points"] == len(out.cloud)


@pytest.mark.parametrize("mount", [{"yaw_deg": 90.0}, {"tilt_deg": 60.0}, {"mount_height_m": 5.0}])
def test_a_sensor_that_does_not_see_the_path_stops(mount):
    # a plausible cloud from a sensor turned away: its CLEAR would vouch for
    # space it never looked at (the rig 3 m ahead is out of its view)
    from bumperlab.scenario import parse_scenario

    sc = parse_scenario({"version": 1, "name": "fov", "seed": 2,
                         "rig": {"model": "paper4", "distance_m": 3.0},
                         "sensors": [{"kind": "tof", **mount}], "ground_truth": "exact"})
    _, outputs = pipeline.simulate_and_detect(sc)
    d = outputs["tof"].decision
    assert d.decision is Decision.STOP and "25 outside its field of view" in d.reason


def _in_frame(T, points):
    """(n, 3) world points in the frame of the 4x4 pose T."""
    T = np.asarray(T, float)
    return (np.asarray(points, float) - T[:3, 3]) @ T[:3, :3]


def test_ground_truth_items_have_shape_dimensions_and_pose(tmp_path):
    import trimesh

    from bumperlab.rig.catalogue import build_rig
    from bumperlab.rig.primitives import Box, Cylinder, Tube

    sc = tmp_path / "gt.yaml"
    sc.write_text("version: 1\nname: gt\nrig: {model: paper4, distance_m: 4.0, yaw_deg: 30, "
                  "lateral_m: 0.3}\nsensors: [{kind: lidar2d}]\n")
    _cli("render", sc, "--out", tmp_path / "o")
    gt = json.loads((tmp_path / "o" / "ground_truth.json").read_text())
    rig = build_rig("paper4", distance_m=4.0, lateral_m=0.3, yaw_rad=np.deg2rad(30.0))
    assert [it["name"] for it in gt["items"]] == [it.name for it in rig.items]
    shapes = {}
    for entry, item in zip(gt["items"], rig.items):
        # the keys that were there are kept as they were
        assert {k: entry[k] for k in ("description", "surface", "evaluated", "parts")} == \
            json.loads(json.dumps({k: v for k, v in item.to_dict().items() if k != "name"}))
        T = np.array(entry["pose"])
        assert T.shape == (4, 4) and T[3].tolist() == [0, 0, 0, 1]
        assert np.allclose(T[:3, :3].T @ T[:3, :3], np.eye(3)) and np.isclose(np.linalg.det(T[:3, :3]), 1)
        part = item.parts[0]
        shapes[entry["name"]] = entry["shape"]
        if entry["shape"] == "box":
            assert isinstance(part, Box) and len(item.parts) == 1
            assert np.allclose(T, np.asarray(part.pose)) and entry["dimensions"]["size"] == list(part.size)
        elif entry["shape"] == "cylinder":
            assert isinstance(part, Cylinder) and len(item.parts) == 1
            assert np.allclose(T[:3, 3], part.center)
            assert np.allclose(T[:3, 2], np.asarray(part.axis) / np.linalg.norm(part.axis))
            assert entry["dimensions"] == {"radius": part.radius, "length": part.length}
        else:
            assert entry["shape"] == ("tube" if isinstance(part, Tube) else "compound")
            assert entry["shape"] != "compound" or len(item.parts) > 1
            # oriented as the rig; the item's mesh fills the box of `size` about the origin
            assert np.allclose(T[:3, :3], np.asarray(rig.T_world_rig)[:3, :3])
            local = _in_frame(T, trimesh.util.concatenate([p.to_mesh() for p in item.parts]).vertices)
            half = np.array(entry["dimensions"]["size"]) / 2
            reach = np.abs(local).max(axis=0)
            # (a tube's mitred bends may stand out of its box by a few µm)
            assert np.all(reach <= half + 1e-5)
            if entry["shape"] == "compound":  # bars: the box is exact
                assert np.allclose(reach, half, atol=1e-9)
            else:  # a tube's box is its centre line's, grown by its radius (flat ends)
                r = entry["dimensions"]["radius"]
                assert np.all(reach >= half - r - 1e-9) and np.isclose(reach.min(), r, rtol=0.05)
    assert shapes["A"] == shapes["B"] == "cylinder" and shapes["C"] == "box"
    assert shapes["F"] == shapes["J"] == "tube" and shapes["frame"] == "compound"
    # the cable's centre line: as long as its mesh between its ends
    F = next(e for e in gt["items"] if e["name"] == "F")
    path = np.array(F["parts"][0]["path"])
    assert np.isclose(F["dimensions"]["length"], np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    assert F["dimensions"]["length"] > np.linalg.norm(path[-1] - path[0]) > 0.5
    # the resolved scenario names the sensor as its folder is named
    import yaml

    resolved = yaml.safe_load((tmp_path / "o" / "scenario.resolved.yaml").read_text())
    assert [s["name"] for s in resolved["sensors"]] == ["lidar2d"]
    assert (tmp_path / "o" / "lidar2d" / "scan.csv").exists()


def test_run_writes_each_sensors_effective_name(tmp_path):
    import yaml

    sc = tmp_path / "n.yaml"
    sc.write_text("version: 1\nname: n\nrig: {distance_m: 3.0}\n"
                  "sensors: [{kind: lidar2d}, {kind: lidar2d, name: low, height_m: 0.15}]\n")
    _cli("run", sc, "--out", tmp_path / "o")
    resolved = yaml.safe_load((tmp_path / "o" / "scenario.resolved.yaml").read_text())
    assert [(s["name"], s["height_m"]) for s in resolved["sensors"]] == [("lidar2d", None),
                                                                          ("low", 0.15)]
    res = json.loads((tmp_path / "o" / "results.json").read_text())
    assert list(res["sensors"]) == ["lidar2d", "low"]
    # the resolved file is a scenario that validates again
    from bumperlab.scenario import load_scenario

    load_scenario(tmp_path / "o" / "scenario.resolved.yaml")


@pytest.mark.parametrize("errno_, reason", [
    (13, "permission denied in {parent}"),
    (30, "{parent} is on a read-only file system"),
    (2, "{parent} is not writable (No such file or directory)"),
])
def test_check_out_dir_names_why_no_folder_can_be_made(tmp_path, monkeypatch, errno_, reason):
    import os
    import tempfile

    from bumperlab.errors import InputError

    def refuse(*args, **kwargs):
        raise OSError(errno_, os.strerror(errno_))

    monkeypatch.setattr(tempfile, "mkdtemp", refuse)
    out = tmp_path / "new" / "out"
    with pytest.raises(InputError) as exc:
        pipeline.check_out_dir(out)
    assert str(exc.value) == f"{out}: --out cannot be written: " + reason.format(parent=tmp_path)
    assert list(tmp_path.iterdir()) == []
