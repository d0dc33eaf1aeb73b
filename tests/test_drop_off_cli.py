"""Issue 12, item 6, through the CLI: a loading-dock edge in the stop zone is never CLEAR."""

import json
import subprocess
import sys

import pytest


def _scenario(tmp_path, preset, *, rig="{model: none}", drop=3.0,
              sensors="{kind: trinocular}, {kind: kinect}, {kind: tof}"):
    p = tmp_path / f"{preset}.yaml"
    p.write_text(f"version: 1\nname: dock-{preset}\nenvironment: {{preset: {preset}, "
                 f"drop_off_m: {drop}}}\nrig: {rig}\nsensors: [{sensors}]\n")
    return p


def _run(*args):
    return subprocess.run([sys.executable, "-m", "bumperlab.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("preset", ["corridor", "open-hall"])
def test_a_drop_off_at_3_m_is_not_clear(tmp_path, preset):
    """Empty room, the floor ends at 3 m (default truck: stop zone to 6.3 m).
    The trinocular bumper sees the lower ground through where the floor should
    be: STOP, the reason names the drop-off (baafd19: CLEAR in the corridor, a
    calibration fault in the open hall). The Kinect (range 4 m) says SLOW for
    its range and the TOF STOP for phase-wrapped returns of the far lower
    ground: neither is CLEAR, neither names the drop (see the decision note)."""
    r = _run("run", _scenario(tmp_path, preset), "--out", tmp_path / "o")
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "o" / "results.json").read_text())
    trino = res["sensors"]["trinocular"]["bumper"]
    assert trino["decision"] == "stop", trino
    assert "floor missing/drop-off at x ≈" in trino["reason"]
    assert 3.0 <= trino["nearest_obstacle_m"] <= 4.5
    for name in ("kinect", "tof"):
        assert res["sensors"][name]["bumper"]["decision"] != "clear"
    assert res["bumper"]["decision"] == "stop"


def test_a_rig_beyond_the_edge_is_refused(tmp_path):
    p = _scenario(tmp_path, "workshop", rig="{model: paper4, distance_m: 5.0}", drop=4.0,
                  sensors="{kind: kinect}")
    r = _run("render", p, "--out", tmp_path / "o")
    assert r.returncode == 2
    (line,) = r.stderr.strip().splitlines()
    assert line.startswith(f"bumperlab: error: {p}: rig: the paper4 rig reaches to x = ")
    assert line.endswith(" m, beyond environment.drop_off_m (4 m): it must stand on the floor "
                         "before the edge")
    assert not (tmp_path / "o").exists()
