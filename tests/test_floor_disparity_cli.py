"""Issue 12's last calibration hole, through the CLI: a camera turned about its
pair's epipolar direction (Right yawed; in a trinocular Up pitched alike, so
the pairs still agree) biases every depth, and with a pallet 5.5 m ahead in
the stop zone (S = 6.31 m) the bumper said CLEAR. The floor's disparity
against the mount's prior now names the pair and its offset."""

import json
import subprocess
import sys

import pytest


def _run(tmp_path, *, preset, seed, kind, drift=None):
    """``bumperlab run`` of one sensor named ``cam`` before a pallet at 5.5 m;
    returns its bumper entry of results.json."""
    mis = f", miscalibration: [{drift}]" if drift else ""
    sc = tmp_path / "yaw.yaml"
    sc.write_text(f"version: 1\nname: yaw\nseed: {seed}\nenvironment: {{preset: {preset}}}\n"
                  "rig: {model: pallet, distance_m: 5.5}\n"
                  f"sensors: [{{kind: {kind}, name: cam{mis}}}]\nground_truth: exact\n")
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "bumperlab.cli", "run", str(sc), "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    res = json.loads((out / "results.json").read_text())
    assert res["bumper"]["decision"] == res["sensors"]["cam"]["bumper"]["decision"]
    return res["sensors"]["cam"]["bumper"]


def _offset(reason, pair):
    return float(reason.split(f"{pair} floor disparity ")[1].split(" px")[0])


def test_a_stereo_pair_with_its_right_camera_yawed_stops_and_names_the_floor(tmp_path):
    # before: CLEAR, the pallet read 6.4 m off and below the floor margin
    b = _run(tmp_path, preset="workshop", seed=0, kind="stereo",
             drift="{camera: right, yaw_deg: 0.3}")
    assert b["decision"] == "stop", b["reason"]
    assert "Left–Right floor disparity" in b["reason"] and "calibration" in b["reason"]
    # 0.3° farther: −500·tan(0.3°) = −2.62 px; 1° of the mount's pitch gives 1.94 px
    assert -3.2 < _offset(b["reason"], "Left–Right") < -2.0


def test_a_trinocular_drifted_in_proportion_stops_though_its_pairs_agree(tmp_path):
    b = _run(tmp_path, preset="workshop", seed=0, kind="trinocular",
             drift="{camera: right, yaw_deg: 0.3}, {camera: up, pitch_deg: 0.3}")
    assert b["decision"] == "stop", b["reason"]
    assert "floor disparity" in b["reason"] and "disagree" not in b["reason"]
    pair = "Left–Right" if "Left–Right floor" in b["reason"] else "Up–Left"
    assert -3.4 < _offset(b["reason"], pair) < -2.0


@pytest.mark.parametrize("kind", ["stereo", "trinocular"])
def test_the_same_rigs_healthy_decide_as_before(tmp_path, kind):
    # as main decides: an obstacle stops the truck (the pallet's front is at
    # 5.5 m; the pair finds a cluster at 4.0 m), no floor fault
    b = _run(tmp_path, preset="workshop", seed=0, kind=kind)
    assert b["decision"] == "stop" and b["reason"].startswith("obstacle"), b["reason"]
    assert 3.5 < b["nearest_obstacle_m"] < 5.6
