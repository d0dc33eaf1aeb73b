"""Done-when check of issue 12 item 5: a EUR pallet across the path at 3 m → STOP (CLI)."""

import json
import subprocess
import sys

import pytest


@pytest.mark.parametrize("preset", ["workshop", "basement"])
def test_a_pallet_across_the_path_at_3m_stops(tmp_path, preset):
    scenario = tmp_path / "pallet.yaml"
    scenario.write_text(
        "version: 1\nname: pallet-3m\nseed: 3\n"
        f"environment: {{preset: {preset}}}\n"
        "rig: {model: pallet, distance_m: 3}\n"
        "sensors: [{kind: trinocular}, {kind: kinect}, {kind: tof}]\n")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "bumperlab.cli", "run", str(scenario), "--out",
                           str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads((out / "results.json").read_text())
    assert res["bumper"]["decision"] == "stop"
    for name, sensor in res["sensors"].items():
        assert sensor["bumper"]["decision"] == "stop", (name, sensor["bumper"]["reason"])
        assert sensor["objects"]["pallet"]["tpr"] > 0.2, name    # its deck is no floor
    # the pallet's front, not a far wall (the TOF stops in every scene for
    # returns 3-14 cm ahead of the truck, as on the code before: not the pallet)
    assert res["sensors"]["kinect"]["bumper"]["nearest_obstacle_m"] == pytest.approx(3.0, abs=0.35)
    # the trinocular's nearest may be a phantom of the pallet's like boards
    # and blocks matched one period off (README, known limits), never beyond it
    assert res["sensors"]["trinocular"]["bumper"]["nearest_obstacle_m"] <= 3.35
    # the lidar ground truth found the pallet's reflector beside it
    assert res["ground_truth"]["method"] == "lidar"
    assert res["ground_truth"]["pose_xyyaw"][0] == pytest.approx(3.0, abs=0.05)
