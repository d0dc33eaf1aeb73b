"""Done-when of issue 12, item 1, through the CLI: a decalibrated trinocular
rig never says CLEAR, and says why."""

import json
import subprocess
import sys


def _run_drifted(tmp_path, *, preset, seed, rig, drift):
    """``bumperlab run`` of a trinocular named ``trino`` with one camera's
    ``miscalibration`` entry; returns (results.json, the resolved scenario)."""
    sc = tmp_path / "drift.yaml"
    sc.write_text(f"version: 1\nname: drift\nseed: {seed}\nenvironment: {{preset: {preset}}}\n"
                  f"rig: {rig}\n"
                  f"sensors: [{{kind: trinocular, name: trino, miscalibration: [{drift}]}}]\n"
                  "ground_truth: exact\n")
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "bumperlab.cli", "run", str(sc), "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return (json.loads((out / "results.json").read_text()),
            (out / "scenario.resolved.yaml").read_text())


def test_run_with_the_right_camera_pitched_is_not_clear_and_names_calibration(tmp_path):
    res, resolved = _run_drifted(tmp_path, preset="workshop", seed=0,
                                 rig="{model: paper4, distance_m: 4.0}",
                                 drift="{camera: right, pitch_deg: 0.3}")
    trino = res["sensors"]["trino"]["bumper"]
    assert trino["decision"] == "stop" and res["bumper"]["decision"] == "stop"
    assert "Left–Right vertical offset" in trino["reason"] and "calibration" in trino["reason"]
    # the offset measured is what 0.3° does at f = 500 px: 500·tan(0.3°) = 2.6 px
    offset = float(trino["reason"].split("offset ")[1].split(" px")[0])
    assert -3.0 < offset < -2.2
    assert "pitch_deg: 0.3" in resolved          # the resolved scenario keeps the key


def test_run_with_the_right_camera_yawed_is_not_clear_and_names_the_disparities(tmp_path):
    # Right yawed 0.3° keeps the epipolar lines and shifts every Left–Right
    # disparity by 500·tan(0.3°) = 2.6 px (depths biased): before the
    # disparity agreement check nothing saw it (the decision came from the
    # biased cloud); now a sensor fault names it
    res, _ = _run_drifted(tmp_path, preset="basement", seed=1,
                          rig="{model: pallet, distance_m: 6.0}",
                          drift="{camera: right, yaw_deg: 0.3}")
    trino = res["sensors"]["trino"]["bumper"]
    assert trino["decision"] == "stop" and res["bumper"]["decision"] == "stop"
    assert "disparities disagree" in trino["reason"] and "calibration" in trino["reason"]
    by = float(trino["reason"].split("disagree by ")[1].split(" px")[0])
    assert 2.0 < abs(by) < 3.3
