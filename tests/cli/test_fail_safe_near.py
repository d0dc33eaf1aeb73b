"""Issue 12, item 2 through the CLI: a rig nearer than the sensors' minimum
range, or below their view, with a slow truck whose stop zone ends there."""

import json
import subprocess
import sys

#: The slow truck: with the trinocular's nominal timing (30 Hz, 50 ms) S =
#: 1.1·(0.1·(0.05 + 0.033 + 0.1) + 0.37) + 0.25 = 0.677 m; the Kinect's 0.675 m.
SLOW_TRUCK = "vehicle: {speed_mps: 0.1, braking_distance_m: 0.37}\n"


def _run(tmp_path, rig, distance_m, sensors):
    scenario = tmp_path / "near.yaml"
    scenario.write_text(f"version: 1\nname: near\nseed: 0\nenvironment: {{preset: workshop}}\n"
                        f"rig: {{model: {rig}, distance_m: {distance_m}}}\n"
                        f"sensors: [{sensors}]\nground_truth: exact\n" + SLOW_TRUCK)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "bumperlab.cli", "run", str(scenario), "--out",
                        str(out)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    return json.loads((out / "results.json").read_text())


def test_paper3_at_0_6_m_with_a_slow_truck_is_not_clear(tmp_path):
    # the hose hangs at 0.61 m; the matcher starts at 1 m, the Kinect at 0.8 m:
    # both said CLEAR, and so did the fused decision
    res = _run(tmp_path, "paper3", 0.6, "{kind: trinocular}, {kind: kinect}")
    assert res["bumper"]["decision"] == "stop"
    for name, min_range in (("trinocular", "1.00"), ("kinect", "0.80")):
        bumper = res["sensors"][name]["bumper"]
        assert bumper["decision"] == "stop", bumper["reason"]
        assert "does not measure the end of its stop zone (x = 0.67..0.68 m)" in bumper["reason"]
        assert f"25 lie nearer than its minimum range ({min_range} m)" in bumper["reason"]


def test_the_en1525_pieces_at_0_5_m_with_a_slow_truck_are_not_clear(tmp_path):
    # the pieces lie below the view (and nearer than the matcher's 1 m)
    res = _run(tmp_path, "en1525", 0.5, "{kind: trinocular}")
    bumper = res["sensors"]["trinocular"]["bumper"]
    assert res["bumper"]["decision"] == "stop" and bumper["decision"] == "stop"
    assert "23 outside its field of view" in bumper["reason"]
