"""RECORDING.yaml, and the real-data commands: decide, bag-info, replay (in-process CLI)."""

import json
import signal

import numpy as np
import pytest
from bagmaker import IMAGE, INFO, PC2, SCAN, TF, cloud_msg, image_msg, info_msg, scan_msg, \
    tf_msg, write_bag
from pypcd4 import PointCloud as Pcd

from bumperlab import cli
from bumperlab.errors import InputError
from bumperlab.scenario.recording import DEFAULT_TIMING, load_recording, parse_recording

HEIGHT_M = 0.9
RECORDING = f"""version: 1
name: my-truck
sensors:
  - {{name: front, kind: pointcloud, topic: /cloud, frame: body,
     mount: {{height_m: {HEIGHT_M}, tilt_deg: 0.0, yaw_deg: 0.0, mount_x_m: 0.0}}}}
vehicle: {{speed_mps: 2.78, braking_distance_m: 5.0, width_m: 1.0, height_m: 2.0}}
rig: {{model: paper4}}
ground_truth: {{kind: lidar, topic: /scan}}
"""


def _floor(rng=None):
    """A floor seen from a sensor HEIGHT_M up, body frame, 0.3..9 m ahead."""
    x, y = np.meshgrid(np.linspace(0.3, 9.0, 90), np.linspace(-2.0, 2.0, 41))
    pts = np.stack([x.ravel(), y.ravel(), np.full(x.size, -HEIGHT_M)], axis=1)
    return pts if rng is None else pts + rng.normal(0.0, 0.002, pts.shape)


def _box(front_m=2.0):
    """A 0.4 x 0.6 x 0.75 m box on that floor, its front ``front_m`` ahead."""
    x, y, z = np.meshgrid(np.linspace(front_m, front_m + 0.4, 5), np.linspace(-0.3, 0.3, 13),
                          np.linspace(-HEIGHT_M + 0.05, -0.1, 16))
    return np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)


@pytest.fixture
def restore_sigterm():
    old = signal.getsignal(signal.SIGTERM)
    yield
    signal.signal(signal.SIGTERM, old)


def _main(capsys, *args):
    with pytest.raises(SystemExit) as exc:
        cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def test_recording_example_validates_and_errors_name_every_key(tmp_path):
    p = tmp_path / "RECORDING.yaml"
    p.write_text(RECORDING)
    rec = load_recording(p)
    s = rec.sensors[0]
    assert (s.name, s.kind, s.topic, s.sensor_frame, s.mount.height_m) == (
        "front", "pointcloud", "/cloud", "body", 0.9)
    assert s.timing == DEFAULT_TIMING["pointcloud"] and rec.rig.model == "paper4"
    depth = parse_recording({"version": 1, "name": "d", "sensors": [
        {"name": "cam", "kind": "depth", "topic": "/d", "info_topic": "/i",
         "frame_rate_hz": 15}]})
    assert depth.sensors[0].sensor_frame == "optical" and depth.sensors[0].timing == (15, 0.05)
    with pytest.raises(InputError) as exc:
        parse_recording({"version": 1, "name": "x", "bogus": 1, "sensors": [
            {"name": "a", "kind": "depth", "topic": "/d", "frame": "side"},
            {"name": "a", "kind": "stereo", "topics": ["/l"]},
            {"name": "b", "kind": "pointcloud", "mount": {"height_m": float("nan")}}]}, "R.yaml")
    assert str(exc.value) == (
        "R.yaml: sensors[0].frame: must be one of 'body' or 'optical' (got 'side'); "
        "sensors[1]: a stereo sensor needs 'topics': 2 image topics; "
        "sensors[2].mount.height_m: must be a finite number (got nan); bogus: unknown key")
    with pytest.raises(InputError, match=r"R.yaml: version: unsupported version 2"):
        parse_recording({"version": 2, "name": "x", "sensors": []}, "R.yaml")
    with pytest.raises(InputError, match=r"R.yaml: sensors\[0\]: a depth sensor needs 'info_topic'"):
        parse_recording({"version": 1, "name": "x", "sensors": [
            {"name": "a", "kind": "depth", "topic": "/d"}]}, "R.yaml")
    with pytest.raises(InputError, match=r"sensor names must be unique; repeated: a"):
        parse_recording({"version": 1, "name": "x", "sensors": [
            {"name": "a", "kind": "laserscan", "topic": "/s"}] * 2}, "R.yaml")


@pytest.fixture
def recording(tmp_path):
    p = tmp_path / "RECORDING.yaml"
    p.write_text(RECORDING)
    return p


def test_decide_stops_for_a_box_2_m_ahead_not_for_the_floor(tmp_path, recording, capsys,
                                                            restore_sigterm):
    rng = np.random.default_rng(3)
    Pcd.from_xyz_points(np.vstack([_floor(rng), _box(2.0)]).astype(np.float32)).save(
        tmp_path / "box.pcd")
    code, out, _ = _main(capsys, "decide", tmp_path / "box.pcd", "--config", recording, "--json")
    res = json.loads(out)
    assert code == 0 and list(res)[:4] == ["decision", "points", "nearest_obstacle_m", "reason"]
    assert res["decision"] == "stop" and res["points"] == 90 * 41 + 5 * 13 * 16
    assert res["nearest_obstacle_m"] == pytest.approx(2.0, abs=0.01)
    Pcd.from_xyz_points(_floor(rng).astype(np.float32)).save(tmp_path / "floor.pcd")
    code, out, _ = _main(capsys, "decide", tmp_path / "floor.pcd", "--config", recording, "--json")
    res = json.loads(out)
    assert code == 0 and res["decision"] != "stop" and res["nearest_obstacle_m"] is None
    # the same box 1 m further, in an optical frame (z forward, x right, y down), as .npy
    body = np.vstack([_floor(rng), _box(3.0)])
    np.save(tmp_path / "opt.npy", np.stack([-body[:, 1], -body[:, 2], body[:, 0]], axis=1))
    recording.write_text(RECORDING.replace("frame: body", "frame: optical"))
    code, out, _ = _main(capsys, "decide", tmp_path / "opt.npy", "--config", recording, "--json")
    res = json.loads(out)
    assert res["decision"] == "stop" and res["nearest_obstacle_m"] == pytest.approx(3.0, abs=0.01)


def test_decide_does_not_vouch_for_a_path_the_cloud_does_not_show(tmp_path, recording,
                                                                   capsys, restore_sigterm):
    # a recorded sensor's field of view is unknown: without floor returns in
    # the path out to the stop zone's end it cannot say CLEAR (found by a review:
    # a cloud all behind the sensor, or floor only 1 m ahead, gave CLEAR)
    floor = _floor(np.random.default_rng(4))
    code, out, _ = _main(capsys, "decide", _save(tmp_path, "floor.npy", floor), "--config",
                         recording, "--json")
    assert code == 0 and json.loads(out)["decision"] == "clear"
    for name, cloud in (("behind.npy", floor * [-1, 1, 1]),
                        ("beside.npy", floor + [0, 3.0, 0]),
                        ("near.npy", floor[floor[:, 0] < 1.0])):
        code, out, _ = _main(capsys, "decide", _save(tmp_path, name, cloud), "--config",
                             recording, "--json")
        res = json.loads(out)
        assert code == 0 and res["decision"] == "slow", (name, res)
        assert "floor return(s) in the path from x = " in res["reason"]


def _save(folder, name, points):
    np.save(folder / name, np.asarray(points, dtype=np.float64))
    return folder / name


@pytest.mark.parametrize("content,why", [
    ("VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\n", "not a readable PCD file"),
    ("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
     "POINTS 2\nDATA ascii\nnan nan nan\nnan 0 0\n", "none of the 2 points is finite"),
    ("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 0\nHEIGHT 1\n"
     "POINTS 0\nDATA ascii\n", "no points"),
])
def test_decide_bad_cloud_exit_2_one_line(tmp_path, recording, capsys, restore_sigterm,
                                          content, why):
    p = tmp_path / "bad.pcd"
    p.write_text(content)
    code, out, err = _main(capsys, "decide", p, "--config", recording, "--json")
    assert code == 2 and out == ""
    assert len(err.splitlines()) == 1 and err.startswith(f"bumperlab: error: {p}: ")
    assert why in err
    recording.write_text(RECORDING.replace(", frame: body,\n     mount: {height_m: 0.9, "
                                           "tilt_deg: 0.0, yaw_deg: 0.0, mount_x_m: 0.0}", ""))
    np.save(tmp_path / "ok.npy", _floor())
    code, _, err = _main(capsys, "decide", tmp_path / "ok.npy", "--config", recording)
    assert code == 2 and err == (f"bumperlab: error: {recording}: sensor 'front' has no 'mount' "
                                 "(height_m, tilt_deg, ...) and no base_footprint tf places it\n")


def _cloud_records(points):
    rec = np.zeros(len(points), [("x", "<f4"), ("y", "<f4"), ("z", "<f4")])
    rec["x"], rec["y"], rec["z"] = np.asarray(points).T
    return rec


def test_bag_info_json_and_bad_bags_exit_2(tmp_path, capsys, restore_sigterm):
    rng = np.random.default_rng(0)
    bag = write_bag(tmp_path / "b", "mcap", [
        ("/cloud", PC2, 0.1 * i, cloud_msg(_cloud_records(_floor(rng)), stamp_s=0.1 * i))
        for i in range(4)])
    code, out, _ = _main(capsys, "bag-info", bag, "--json")
    info = json.loads(out)
    assert code == 0 and info["topics"]["/cloud"]["type"] == "sensor_msgs/msg/PointCloud2"
    assert info["topics"]["/cloud"]["count"] == 4
    assert info["topics"]["/cloud"]["rate_hz"] == pytest.approx(10.0)
    code, out, _ = _main(capsys, "bag-info", bag)
    assert code == 0 and "/cloud  sensor_msgs/msg/PointCloud2  4  10.00 Hz" in out
    (tmp_path / "cut.bag").write_bytes(b"#ROSBAG V2.0\n" + b"\0" * 40)
    code, out, err = _main(capsys, "bag-info", tmp_path / "cut.bag", "--json")
    assert code == 2 and out == "" and len(err.splitlines()) == 1
    assert err.startswith(f"bumperlab: error: {tmp_path / 'cut.bag'}: not a readable bag (")


def _replay_bag(tmp_path, fmt="ros1"):
    """Floor clouds at 10 Hz; a box at 1.0 s; a gap 0.3 → 0.9 s; a frozen repeat; a stale frame."""
    rng = np.random.default_rng(5)
    msgs = [("/tf_static", TF, 0.0, tf_msg("base_footprint", "lidar", (0, 0, HEIGHT_M),
                                           (0, 0, 0, 1)))]
    for t in (0.0, 0.1, 0.2, 0.3, 0.9, 1.0, 1.1):
        pts = np.vstack([_floor(rng), _box(2.0)]) if t == 1.0 else _floor(rng)
        msgs.append(("/cloud", PC2, t + 0.05, cloud_msg(_cloud_records(pts), stamp_s=t,
                                                        frame="lidar")))
    frozen = _cloud_records(_floor(rng))
    msgs += [("/cloud", PC2, 1.25, cloud_msg(frozen, stamp_s=1.2, frame="lidar")),
             ("/cloud", PC2, 1.35, cloud_msg(frozen, stamp_s=1.3, frame="lidar")),
             ("/cloud", PC2, 2.0, cloud_msg(_cloud_records(_floor(rng)), stamp_s=1.4,
                                            frame="lidar"))]
    return write_bag(tmp_path / "drive", fmt, msgs)


@pytest.mark.parametrize("fmt", ["ros1", "sqlite3"])
def test_replay_frame_by_frame_stale_frozen_and_dropped_stop(tmp_path, recording, capsys,
                                                              restore_sigterm, fmt):
    bag = _replay_bag(tmp_path, fmt)
    # no mount: the bag's base_footprint → lidar tf places the sensor
    recording.write_text(RECORDING.replace(",\n     mount: {height_m: 0.9, tilt_deg: 0.0, "
                                           "yaw_deg: 0.0, mount_x_m: 0.0}", ""))
    code, _, err = _main(capsys, "replay", bag, "--config", recording, "--out", tmp_path / "out")
    assert code == 0, err
    doc = json.loads((tmp_path / "out" / "replay.json").read_text())
    assert doc["schema"] == "bumperlab.replay/1"
    frames = doc["frames"]
    assert all(list(f)[:6] == ["stamp_s", "sensor", "points", "decision", "nearest_obstacle_m",
                               "reason"] for f in frames)
    got = [(round(f["stamp_s"], 3), f["decision"], f["reason"].split(":")[1].strip()
            if f["decision"] == "stop" and f["reason"].startswith("sensor fault") else "")
           for f in frames]
    assert got == [(0.0, "clear", ""), (0.1, "clear", ""), (0.2, "clear", ""),
                   (0.3, "clear", ""), (0.6, "stop", "missing"), (0.9, "clear", ""),
                   (1.0, "stop", ""), (1.1, "clear", ""), (1.2, "clear", ""),
                   (1.3, "stop", "frozen"), (1.4, "stop", "stale")]
    assert frames[6]["nearest_obstacle_m"] == pytest.approx(2.0, abs=0.01)
    assert frames[4]["watchdog"] is True and frames[4]["points"] == 0
    assert frames[0]["points"] == 90 * 41


def test_replay_depth_and_laserscan_sensors(tmp_path, capsys, restore_sigterm):
    # a 64 x 48 depth camera 0.9 m up looking ahead (f = 40 px): the floor below
    # the horizon, and at 0.2 s a wall patch 2 m ahead; a scan 0.2 m up, with a
    # return from a leg 2 m ahead at 0.2 s
    f, w, h = 40.0, 64, 48
    v = np.arange(h, dtype=float)[:, None] - (h - 1) / 2
    floor = np.where(v > 0, HEIGHT_M * f / np.where(v > 0, v, 1), 0.0) * np.ones((1, w))
    floor[floor > 10.0] = 0.0          # beyond the camera's range: no return
    wall = floor.copy()
    wall[10:30, 22:42] = 2.0
    msgs = [("/info", INFO, 0.0, info_msg(w, h, f, (w - 1) / 2, (h - 1) / 2))]
    angles = np.linspace(-0.5, 0.5, 41)
    for i, t in enumerate((0.0, 0.033, 0.066)):
        depth = (wall if i == 2 else floor) * (1.0 + 1e-4 * i)
        msgs.append(("/depth", IMAGE, t + 0.01, image_msg(np.round(depth * 1000).astype(np.uint16),
                                                           "16UC1", stamp_s=t)))
        ranges = np.full(41, np.inf)
        if i == 2:
            ranges[19:22] = 2.0 / np.cos(angles[19:22])
        msgs.append(("/scan", SCAN, t + 0.01, scan_msg(ranges + 1e-4 * i, -0.5, 0.025,
                                                       stamp_s=t)))
    bag = write_bag(tmp_path / "dl", "mcap", msgs)
    rec = tmp_path / "R.yaml"
    rec.write_text("version: 1\nname: dl\nsensors:\n"
                   "  - {name: cam, kind: depth, topic: /depth, info_topic: /info,\n"
                   f"     mount: {{height_m: {HEIGHT_M}}}}}\n"
                   "  - {name: scan, kind: laserscan, topic: /scan, frame_rate_hz: 30,\n"
                   "     mount: {height_m: 0.15}}\n")
    code, _, err = _main(capsys, "replay", bag, "--config", rec, "--out", tmp_path / "out")
    assert code == 0, err
    frames = json.loads((tmp_path / "out" / "replay.json").read_text())["frames"]
    cam = [(f["decision"], f["nearest_obstacle_m"]) for f in frames if f["sensor"] == "cam"]
    scan = [(f["decision"], f["nearest_obstacle_m"]) for f in frames if f["sensor"] == "scan"]
    assert [d for d, _ in cam[:2]] == ["clear", "clear"] and cam[2][0] == "stop"
    assert cam[2][1] == pytest.approx(2.0, abs=0.02)
    assert [d for d, _ in scan[:2]] == ["clear", "clear"] and scan[2][0] == "stop"
    assert scan[2][1] == pytest.approx(2.0, abs=0.02)


def test_replay_bad_topic_exit_2_nothing_written(tmp_path, recording, capsys, restore_sigterm):
    bag = _replay_bag(tmp_path)
    recording.write_text(RECORDING.replace("topic: /cloud", "topic: /points"))
    out = tmp_path / "out"
    code, _, err = _main(capsys, "replay", bag, "--config", recording, "--out", out)
    assert code == 2 and len(err.splitlines()) == 1
    assert err.startswith(f"bumperlab: error: {bag}: no topic '/points' in the bag (topics: ")
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == [
        "RECORDING.yaml", "drive.bag"]
    recording.write_text(RECORDING.replace("kind: pointcloud, topic: /cloud",
                                           "kind: laserscan, topic: /cloud"))
    code, _, err = _main(capsys, "replay", bag, "--config", recording, "--out", out)
    assert code == 2 and "topic '/cloud' is sensor_msgs/msg/PointCloud2, expected " \
                          "sensor_msgs/msg/LaserScan" in err and not out.exists()
