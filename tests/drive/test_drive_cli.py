"""``bumperlab drive``: drive.json per CONTRACT 1.1, bytes, bad input, a real stop."""

import json
import subprocess
import sys

import pytest

from bumperlab.scenario import parse_scenario

#: The paper4 rig 8 m ahead, a planar lidar (fast), 5 frames a second.
TOWARD_RIG = """version: 1
name: toward-rig
seed: 4
environment: {preset: workshop}
rig: {model: paper4, distance_m: 8.0}
sensors: [{kind: lidar2d, name: lidar}]
ground_truth: exact
motion: {speed_mps: 1.0, until: stop, duration_s: 20.0, frame_rate_hz: 5}
"""

FRAME_KEYS = {"t_s", "x_m", "speed_mps", "decision", "nearest_obstacle_m",
              "nearest_obstacle_raw_m", "truth_nearest_m", "sensors"}
RESULT_KEYS = {"stopped", "stop_x_m", "clearance_m", "contact", "frames", "decision_share"}


def _bumperlab(*args):
    return subprocess.run([sys.executable, "-m", "bumperlab.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def toward_rig(tmp_path_factory):
    d = tmp_path_factory.mktemp("drive")
    (d / "s.yaml").write_text(TOWARD_RIG)
    r = _bumperlab("drive", d / "s.yaml", "--out", d / "out")
    assert r.returncode == 0, r.stderr
    return d


def test_drive_json_follows_the_contract(toward_rig):
    doc = json.loads((toward_rig / "out" / "drive.json").read_text())
    assert doc["schema"] == "bumperlab.drive/1"
    assert doc["frames"] and all(FRAME_KEYS <= set(f) for f in doc["frames"])
    f0 = doc["frames"][0]
    assert (f0["t_s"], f0["x_m"], f0["speed_mps"]) == (0.0, 0.0, 1.0)
    assert f0["truth_nearest_m"] == pytest.approx(8.0, abs=0.01)
    assert set(f0["sensors"]["lidar"]) >= {"decision", "nearest_obstacle_m", "reason"}
    res = doc["result"]
    assert RESULT_KEYS <= set(res) and res["frames"] == len(doc["frames"])
    assert set(res["decision_share"]) == {"stop", "slow", "clear"}
    assert sum(res["decision_share"].values()) == pytest.approx(1.0, abs=1e-3)
    times = [f["t_s"] for f in doc["frames"]]
    assert times == pytest.approx([k / 5 for k in range(len(times))])
    html = (toward_rig / "out" / "drive.html").read_text()
    assert 'id="frames-data"' in html and 'id="drive-curves"' in html


def test_a_drive_toward_the_rig_stops_short_of_it(toward_rig):
    doc = json.loads((toward_rig / "out" / "drive.json").read_text())
    res = doc["result"]
    assert res["stopped"] and not res["contact"] and res["clearance_m"] > 0
    assert res["stop_x_m"] > 0.5                      # it drove before it stopped
    stop = next(f for f in doc["frames"] if f["decision"] == "stop")
    # ... and stopped for the rig: its nearest obstacle is the rig's front
    assert stop["nearest_obstacle_m"] == pytest.approx(stop["truth_nearest_m"], abs=0.1)
    s = doc["drive"]["sensors"]["lidar"]["stopping_distance_m"]
    assert stop["truth_nearest_m"] <= s + 0.25
    # standstill: the clearance is the truth at the last frame minus what was driven after
    assert res["clearance_m"] == pytest.approx(doc["drive"]["truth_path_x_m"] - res["stop_x_m"])


def test_by_default_each_frame_decides_alone_and_the_temporal_filter_lengthens_s(toward_rig):
    from bumperlab.bumper.temporal import TemporalSettings

    d = toward_rig
    alone = json.loads((d / "out" / "drive.json").read_text())
    assert all(f["nearest_obstacle_m"] == f["nearest_obstacle_raw_m"] for f in alone["frames"])
    (d / "filtered.yaml").write_text(TOWARD_RIG.replace("frame_rate_hz: 5}",
                                                        "frame_rate_hz: 5, temporal: true}"))
    r = _bumperlab("drive", d / "filtered.yaml", "--out", d / "filtered")
    assert r.returncode == 0, r.stderr
    with_filter = json.loads((d / "filtered" / "drive.json").read_text())
    assert not with_filter["result"]["contact"]
    t = TemporalSettings.at_rate(5.0)
    added = 1.1 * 2.78 * (t.confirm_frames / 5.0 - 1 / 5.0 + t.processing_s)   # rated speed
    s_alone = alone["drive"]["sensors"]["lidar"]["stopping_distance_m"]
    s_filter = with_filter["drive"]["sensors"]["lidar"]["stopping_distance_m"]
    assert s_filter - s_alone == pytest.approx(added, abs=2e-3)


def test_the_same_seed_gives_the_same_bytes(toward_rig):
    r = _bumperlab("drive", toward_rig / "s.yaml", "--out", toward_rig / "again")
    assert r.returncode == 0, r.stderr
    for name in ("drive.json", "drive.html"):
        assert (toward_rig / "again" / name).read_bytes() == (toward_rig / "out" / name).read_bytes()


BAD_MOTION = {
    "above-rated": ("{speed_mps: 3.0, until: stop}", "motion.speed_mps: 3 m/s is above"),
    "no-end": ("{speed_mps: 1.0}", "motion: give duration_s (seconds) or until: stop"),
    "unknown-key": ("{speed_mps: 1.0, until: stop, sped: 2}", "motion.sped: unknown key"),
    "slow-above": ("{speed_mps: 1.0, slow_speed_mps: 1.5, until: stop}",
                   "slow_speed_mps (1.5 m/s) must not exceed"),
    "zero-rate": ("{speed_mps: 1.0, until: stop, frame_rate_hz: 0}", "motion.frame_rate_hz"),
    "too-many-frames": ("{speed_mps: 1.0, duration_s: 600, frame_rate_hz: 60}",
                        "36000 frames"),
    "bad-odometry": ("{speed_mps: 1.0, until: stop, odometry: {sigma_per_m: -1}}",
                     "motion.odometry.sigma_per_m"),
    "until-what": ("{speed_mps: 1.0, until: crash}", "motion.until: must be"),
}


@pytest.mark.parametrize("case", sorted(BAD_MOTION))
def test_a_bad_motion_block_is_exit_2_one_line_nothing_written(tmp_path, case):
    block, expected = BAD_MOTION[case]
    p = tmp_path / "bad.yaml"
    p.write_text(TOWARD_RIG.replace(TOWARD_RIG.splitlines()[-1], f"motion: {block}"))
    r = _bumperlab("drive", p, "--out", tmp_path / "out")
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert str(p) in lines[0] and expected in lines[0], lines[0]
    assert not (tmp_path / "out").exists()


def test_a_start_beyond_the_drop_off_is_refused(tmp_path):
    # found by a review: the truck could start in the void beyond the dock edge
    p = tmp_path / "void.yaml"
    p.write_text(TOWARD_RIG.replace("environment: {preset: workshop}",
                                    "environment: {preset: workshop, drop_off_m: 9.5}")
                 .replace("until: stop,", "until: stop, start_m: 9.6,"))
    r = _bumperlab("drive", p, "--out", tmp_path / "out")
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert "motion.start_m: the truck would start at x = 9.6 m, at or beyond " in lines[0]
    assert not (tmp_path / "out").exists()


def test_braking_needs_a_braking_distance(tmp_path):
    text = TOWARD_RIG + "vehicle: {braking_distance_m: 0.0, measuring_error_m: 0.5}\n"
    with pytest.raises(Exception, match="vehicle.braking_distance_m > 0"):
        parse_scenario(__import__("yaml").safe_load(text), "s.yaml")


def test_a_drive_needs_a_motion_block(tmp_path):
    p = tmp_path / "still.yaml"
    p.write_text(TOWARD_RIG.replace(TOWARD_RIG.splitlines()[-1], ""))
    r = _bumperlab("drive", p, "--out", tmp_path / "out")
    assert r.returncode == 2 and "a drive needs a 'motion' block" in r.stderr
    assert not (tmp_path / "out").exists()


def test_the_player_runs_in_a_browser_and_shows_the_first_frame(toward_rig, dump_dom):
    dom = dump_dom(toward_rig / "out" / "drive.html")
    assert "frame 0 · t = 0 s · x = 0 m" in dom
    assert ">SLOW</b>" in dom                   # the first frame's fused decision
    assert "js-plotly-plot" in dom              # the speed and distance curves drew
